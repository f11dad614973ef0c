//! Evidence that two simulators agree, not only that no test told them
//! apart: intervals for differences, two one-sided tests (TOST) against a
//! stated margin, the power a sample size has, a stratified (Mantel–Haenszel)
//! analysis pooled over conditions, a permutation Kolmogorov–Smirnov test
//! that is exact under ties, and Kaplan–Meier curves with restricted mean
//! times for times that a run may never reach (censored at its end).
//!
//! A difference is *equivalent to zero* at margin m when its 90 % interval
//! lies inside (−m, m): the two one-sided tests at 5 % each reject. It is
//! *different* when a test of no difference has p < α (the caller's level).
//! Otherwise the sample cannot tell: *undecided*.

use roost_core::rng::Pcg32;

use crate::stats::{fisher_exact_with, ln_factorials, wilson};

/// The normal quantile of the two one-sided 5 % tests (a 90 % interval).
pub const Z90: f64 = 1.644_853_626_951_472_2;

/// The default equivalence margin for a share: ±10 percentage points.
pub const SHARE_MARGIN: f64 = 0.10;

/// The margin for a share pooled over conditions: ±5 percentage points.
pub const POOLED_MARGIN: f64 = 0.05;

/// The margin for a restricted mean time, as a share of the window it is
/// restricted to. The restricted mean divided by the window is the average,
/// over the window, of the share of runs still without the event, so ±10 %
/// of the window is the shares' own ±10 pp, averaged over time.
pub const TIME_MARGIN: f64 = 0.10;

/// Permutations drawn by [`ks_permutation`] for the comparisons: a p-value
/// of 0.01 has a Monte Carlo standard error of 0.001 at this number.
pub const PERMUTATIONS: u32 = 10_000;

/// What a sample says about a difference.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Inside the margin, by two one-sided tests.
    Equivalent,
    /// A test of no difference rejects.
    Different,
    /// Neither: the sample is too small to tell.
    Undecided,
}

impl Verdict {
    /// The word used in tables.
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Equivalent => "equivalent",
            Verdict::Different => "different",
            Verdict::Undecided => "undecided",
        }
    }

    /// The verdict of several differences taken together: different if
    /// one is, equivalent if all are, undecided otherwise.
    pub fn all(verdicts: impl IntoIterator<Item = Verdict>) -> Verdict {
        let mut all_equivalent = true;
        for v in verdicts {
            match v {
                Verdict::Different => return Verdict::Different,
                Verdict::Undecided => all_equivalent = false,
                Verdict::Equivalent => {}
            }
        }
        if all_equivalent {
            Verdict::Equivalent
        } else {
            Verdict::Undecided
        }
    }
}

/// An estimate with its interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// The point estimate.
    pub estimate: f64,
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// Whether the interval lies strictly inside (−margin, margin).
    pub fn within(&self, margin: f64) -> bool {
        -margin < self.lo && self.hi < margin
    }

    /// The verdict: equivalent when this (90 %) interval is within the
    /// margin, different when `p` (a test of no difference) is below
    /// `alpha`, undecided otherwise. A difference flagged by the test wins
    /// over equivalence: a real difference smaller than the margin is
    /// still a difference, and the table says so.
    pub fn verdict(&self, margin: f64, p: f64, alpha: f64) -> Verdict {
        if p < alpha {
            Verdict::Different
        } else if self.within(margin) {
            Verdict::Equivalent
        } else {
            Verdict::Undecided
        }
    }

    /// "+7.2 [1.8, 12.6]" with the values scaled by `scale`.
    pub fn describe(&self, scale: f64, decimals: usize) -> String {
        format!(
            "{:+.d$} [{:.d$}, {:.d$}]",
            scale * self.estimate,
            scale * self.lo,
            scale * self.hi,
            d = decimals
        )
    }
}

/// The difference of two shares, a/n1 − c/n2, with Newcombe's hybrid score
/// interval (his method 10, from the two Wilson intervals at quantile z):
/// it keeps its coverage at shares of 0 and 1, where the Wald interval
/// collapses. `None` if a sample is empty.
pub fn share_difference(a: u64, n1: u64, c: u64, n2: u64, z: f64) -> Option<Interval> {
    let (l1, u1) = wilson(a, n1, z)?;
    let (l2, u2) = wilson(c, n2, z)?;
    let (p1, p2) = (a as f64 / n1 as f64, c as f64 / n2 as f64);
    let d = p1 - p2;
    Some(Interval {
        estimate: d,
        lo: d - ((p1 - l1).powi(2) + (u2 - p2).powi(2)).sqrt(),
        hi: d + ((u1 - p1).powi(2) + (p2 - l2).powi(2)).sqrt(),
    })
}

/// Exact power of Fisher's two-sided test at level `alpha`, for samples of
/// n1 and n2 runs whose true shares are p1 and p2: the probability of the
/// tables it rejects.
pub fn fisher_power(p1: f64, n1: u64, p2: f64, n2: u64, alpha: f64) -> f64 {
    FisherRejections::new(n1, n2, alpha).power(p1, p2)
}

/// The tables Fisher's test rejects for two sample sizes.
struct FisherRejections {
    n1: u64,
    n2: u64,
    /// reject[a * (n2 + 1) + c]: the table (a of n1, c of n2) is rejected.
    reject: Vec<bool>,
}

impl FisherRejections {
    fn new(n1: u64, n2: u64, alpha: f64) -> FisherRejections {
        let ln_fact = ln_factorials(n1 + n2);
        let mut reject = Vec::with_capacity(((n1 + 1) * (n2 + 1)) as usize);
        for a in 0..=n1 {
            for c in 0..=n2 {
                reject.push(fisher_exact_with(&ln_fact, a, n1 - a, c, n2 - c) < alpha);
            }
        }
        FisherRejections { n1, n2, reject }
    }

    fn power(&self, p1: f64, p2: f64) -> f64 {
        let b1 = binomial_pmf(self.n1, p1);
        let b2 = binomial_pmf(self.n2, p2);
        let mut power = 0.0;
        for (a, &pa) in b1.iter().enumerate() {
            let row = &self.reject[a * (self.n2 as usize + 1)..][..=self.n2 as usize];
            power += pa
                * row
                    .iter()
                    .zip(&b2)
                    .filter(|(&r, _)| r)
                    .map(|(_, &pc)| pc)
                    .sum::<f64>();
        }
        power.min(1.0)
    }
}

/// P(X = k), k = 0..=n, for X ~ Binomial(n, p).
pub(crate) fn binomial_pmf(n: u64, p: f64) -> Vec<f64> {
    let n_us = n as usize;
    if p <= 0.0 || p >= 1.0 {
        let mut v = vec![0.0; n_us + 1];
        v[if p <= 0.0 { 0 } else { n_us }] = 1.0;
        return v;
    }
    let (lp, lq) = (p.ln(), (-p).ln_1p());
    let mut ln_choose = 0.0;
    (0..=n)
        .map(|k| {
            if k > 0 {
                ln_choose += ((n - k + 1) as f64).ln() - (k as f64).ln();
            }
            (ln_choose + k as f64 * lp + (n - k) as f64 * lq).exp()
        })
        .collect()
}

/// The smallest difference between two shares that Fisher's test at level
/// `alpha` detects with probability `power`, for samples of n1 and n2 runs
/// and shares around `centre` (the pair centre ∓ δ/2, moved inside [0, 1]
/// where it would leave it), in both directions (the smaller power of the
/// two orders counts). `None` if even δ = 1 falls short.
pub fn detectable_difference(centre: f64, n1: u64, n2: u64, alpha: f64, power: f64) -> Option<f64> {
    if n1 == 0 || n2 == 0 {
        return None;
    }
    let rejections = FisherRejections::new(n1, n2, alpha);
    let power_at = |delta: f64| {
        let lo = (centre - delta / 2.0).clamp(0.0, 1.0 - delta);
        let hi = lo + delta;
        rejections.power(lo, hi).min(rejections.power(hi, lo))
    };
    if power_at(1.0) < power {
        return None;
    }
    let (mut below, mut above) = (0.0, 1.0);
    while above - below > 1e-4 {
        let mid = 0.5 * (below + above);
        if power_at(mid) >= power {
            above = mid;
        } else {
            below = mid;
        }
    }
    Some(above)
}

/// One stratum (condition) of a pooled comparison of two shares: a of n1
/// runs in the first sample, c of n2 in the second.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stratum {
    /// Successes in the first sample.
    pub a: u64,
    /// Runs in the first sample.
    pub n1: u64,
    /// Successes in the second sample.
    pub c: u64,
    /// Runs in the second sample.
    pub n2: u64,
}

/// A share difference pooled over strata.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pooled {
    /// The Mantel–Haenszel common risk difference with its interval (Sato's
    /// variance, consistent both for many small and few large strata).
    pub difference: Interval,
    /// The Mantel–Haenszel common odds ratio (`None`: undefined, a zero
    /// denominator).
    pub odds_ratio: Option<f64>,
    /// The Cochran–Mantel–Haenszel test of no difference (with the
    /// continuity correction, as R's `mantelhaen.test`).
    pub p: f64,
    /// Strata that hold runs in both samples.
    pub strata: usize,
}

/// The Mantel–Haenszel analysis of strata at normal quantile z; `None`
/// if no stratum has runs in both samples.
pub fn mantel_haenszel(strata: &[Stratum], z: f64) -> Option<Pooled> {
    let used: Vec<&Stratum> = strata.iter().filter(|s| s.n1 > 0 && s.n2 > 0).collect();
    if used.is_empty() {
        return None;
    }
    let (mut num, mut w) = (0.0, 0.0);
    let (mut p_sum, mut q_sum) = (0.0, 0.0);
    let (mut or_num, mut or_den) = (0.0, 0.0);
    let (mut observed, mut expected, mut variance) = (0.0, 0.0, 0.0);
    for s in &used {
        let (a, n1, c, n2) = (s.a as f64, s.n1 as f64, s.c as f64, s.n2 as f64);
        let n = n1 + n2;
        let (b, d) = (n1 - a, n2 - c);
        num += (a * n2 - c * n1) / n;
        w += n1 * n2 / n;
        p_sum += (n1 * n1 * c - n2 * n2 * a + n1 * n2 * (n2 - n1) / 2.0) / (n * n);
        q_sum += (a * d + c * b) / (2.0 * n);
        or_num += a * d / n;
        or_den += b * c / n;
        let (m1, m2) = (a + c, b + d);
        observed += a;
        expected += n1 * m1 / n;
        if n > 1.0 {
            variance += n1 * n2 * m1 * m2 / (n * n * (n - 1.0));
        }
    }
    let rd = num / w;
    let var = ((rd * p_sum + q_sum) / (w * w)).max(0.0);
    let half = z * var.sqrt();
    let p = if variance > 0.0 {
        let x = ((observed - expected).abs() - 0.5).max(0.0);
        chi2_one_tail(x * x / variance)
    } else {
        1.0
    };
    Some(Pooled {
        difference: Interval {
            estimate: rd,
            lo: rd - half,
            hi: rd + half,
        },
        odds_ratio: (or_den > 0.0).then(|| or_num / or_den),
        p,
        strata: used.len(),
    })
}

/// P(χ²₁ ≥ x).
fn chi2_one_tail(x: f64) -> f64 {
    libm::erfc((x / 2.0).sqrt())
}

/// The two-sided p-value of a z statistic.
pub fn normal_two_sided(z: f64) -> f64 {
    libm::erfc(z.abs() / std::f64::consts::SQRT_2)
}

/// A permutation test of two samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Permutation {
    /// The observed statistic.
    pub statistic: f64,
    /// (1 + permutations with a statistic at least the observed) /
    /// (1 + permutations): a valid p-value at any sample size, with ties.
    pub p: f64,
    /// Permutations drawn.
    pub permutations: u32,
}

/// The two-sample Kolmogorov–Smirnov statistic D = sup |F_x − F_y| with
/// its permutation p-value: `permutations` random relabellings of the
/// pooled values (from a stream fixed by `seed`), so that ties, such as
/// every run that never reaches a time sharing one value after the run's
/// end, are handled exactly where the continuous formula is conservative.
/// A run censored at the end of a window that both samples share is such a
/// tie, so this is also the KS test of the Kaplan–Meier curves on the
/// window. `None` if a sample is empty or holds a NaN.
pub fn ks_permutation(x: &[f64], y: &[f64], permutations: u32, seed: u64) -> Option<Permutation> {
    if x.is_empty() || y.is_empty() || x.iter().chain(y).any(|v| v.is_nan()) {
        return None;
    }
    let mut pooled: Vec<(f64, bool)> = x
        .iter()
        .map(|&v| (v, true))
        .chain(y.iter().map(|&v| (v, false)))
        .collect();
    pooled.sort_by(|p, q| p.0.total_cmp(&q.0));
    // Ends of the runs of tied values: D is read only there.
    let ends: Vec<usize> = (1..=pooled.len())
        .filter(|&k| k == pooled.len() || pooled[k].0 != pooled[k - 1].0)
        .collect();
    let (m, n) = (x.len() as f64, y.len() as f64);
    let d_of = |labels: &[bool]| {
        let (mut cx, mut start, mut d) = (0usize, 0usize, 0.0f64);
        for &end in &ends {
            cx += labels[start..end].iter().filter(|&&l| l).count();
            let cy = end - cx;
            d = d.max((cx as f64 / m - cy as f64 / n).abs());
            start = end;
        }
        d
    };
    let mut labels: Vec<bool> = pooled.iter().map(|p| p.1).collect();
    let observed = d_of(&labels);
    let mut rng = Pcg32::for_purpose(seed, 0x6b73);
    let mut at_least = 0u32;
    for _ in 0..permutations {
        for i in (1..labels.len()).rev() {
            let j = rng.range_inclusive(0, i as u32) as usize;
            labels.swap(i, j);
        }
        if d_of(&labels) >= observed - 1e-12 {
            at_least += 1;
        }
    }
    Some(Permutation {
        statistic: observed,
        p: f64::from(1 + at_least) / f64::from(1 + permutations),
        permutations,
    })
}

/// A Kaplan–Meier curve: the share of runs without the event, a step
/// function, `surviving[k]` from `times[k]` on (1 before the first).
#[derive(Clone, Debug, PartialEq)]
pub struct Survival {
    /// The distinct event times, ascending.
    pub times: Vec<f64>,
    /// The curve just after each.
    pub surviving: Vec<f64>,
    /// At risk just before each.
    pub at_risk: Vec<u64>,
    /// Events at each.
    pub events: Vec<u64>,
}

impl Survival {
    /// The curve of runs whose events came at `times` (`None`: censored at
    /// `censored_at`, the end of the run, or an event after it).
    pub fn new(times: &[Option<f64>], censored_at: f64) -> Survival {
        let mut events: Vec<f64> = times
            .iter()
            .filter_map(|&t| t.filter(|&t| t <= censored_at))
            .collect();
        events.sort_by(f64::total_cmp);
        let mut s = Survival {
            times: Vec::new(),
            surviving: Vec::new(),
            at_risk: Vec::new(),
            events: Vec::new(),
        };
        let mut at_risk = times.len() as u64;
        let mut surviving = 1.0;
        let mut k = 0;
        while k < events.len() {
            let t = events[k];
            let d = events[k..].iter().take_while(|&&e| e == t).count() as u64;
            surviving *= 1.0 - d as f64 / at_risk as f64;
            s.times.push(t);
            s.surviving.push(surviving);
            s.at_risk.push(at_risk);
            s.events.push(d);
            at_risk -= d;
            k += d as usize;
        }
        s
    }

    /// The curve at time t.
    pub fn at(&self, t: f64) -> f64 {
        match self.times.iter().rposition(|&e| e <= t) {
            Some(k) => self.surviving[k],
            None => 1.0,
        }
    }

    /// The median: the first event time at which the curve is at or below
    /// one half (`None` if it never gets there).
    pub fn median(&self) -> Option<f64> {
        self.surviving
            .iter()
            .position(|&v| v <= 0.5)
            .map(|k| self.times[k])
    }

    /// The restricted mean time to the event over [0, tau] (the area
    /// under the curve) and its variance (the Greenwood-type formula:
    /// Σ A_k² d_k / (Y_k (Y_k − d_k)), A_k the area from the k-th event
    /// time to tau).
    pub fn restricted_mean(&self, tau: f64) -> (f64, f64) {
        let used = self.times.iter().take_while(|&&t| t <= tau).count();
        // Area of each step: [times[k], next) at surviving[k].
        let mut edges: Vec<f64> = self.times[..used].to_vec();
        edges.push(tau);
        let mut area_from = vec![0.0; used + 1];
        for k in (0..used).rev() {
            area_from[k] = area_from[k + 1] + self.surviving[k] * (edges[k + 1] - edges[k]);
        }
        let first = self.times.first().map_or(tau, |&t| t.min(tau));
        let mean = first + area_from[0];
        let variance = (0..used)
            .filter(|&k| self.at_risk[k] > self.events[k])
            .map(|k| {
                let (y, d) = (self.at_risk[k] as f64, self.events[k] as f64);
                area_from[k].powi(2) * d / (y * (y - d))
            })
            .sum();
        (mean, variance)
    }
}

/// The difference x − y of two restricted means, each given with its
/// variance as [`Survival::restricted_mean`] returns them, with its
/// interval at quantile z and the two-sided p-value of no difference.
pub fn restricted_mean_difference(x: (f64, f64), y: (f64, f64), z: f64) -> (Interval, f64) {
    let ((mx, vx), (my, vy)) = (x, y);
    let d = mx - my;
    let se = (vx + vy).sqrt();
    let p = if se > 0.0 {
        normal_two_sided(d / se)
    } else if d == 0.0 {
        1.0
    } else {
        0.0
    };
    (
        Interval {
            estimate: d,
            lo: d - z * se,
            hi: d + z * se,
        },
        p,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::Z95;

    #[test]
    fn newcombe_interval_matches_his_worked_examples() {
        // Newcombe (1998), Statistics in Medicine 17:873, table II,
        // method 10: 56/70 − 48/80 → 0.2000 [0.0524, 0.3339]; 9/10 − 3/10
        // → 0.6 [0.1705, 0.8090].
        let d = share_difference(56, 70, 48, 80, Z95).unwrap();
        assert!((d.estimate - 0.2).abs() < 1e-12);
        assert!((d.lo - 0.0524).abs() < 1e-4, "{d:?}");
        assert!((d.hi - 0.3339).abs() < 1e-4, "{d:?}");
        let d = share_difference(9, 10, 3, 10, Z95).unwrap();
        assert!((d.lo - 0.1705).abs() < 1e-4, "{d:?}");
        assert!((d.hi - 0.8090).abs() < 1e-4, "{d:?}");
        assert_eq!(share_difference(1, 0, 1, 2, Z95), None);
    }

    #[test]
    fn verdicts_follow_the_interval_and_the_test() {
        let narrow = Interval {
            estimate: 0.01,
            lo: -0.04,
            hi: 0.06,
        };
        assert_eq!(narrow.verdict(0.1, 0.5, 0.01), Verdict::Equivalent);
        assert_eq!(narrow.verdict(0.05, 0.5, 0.01), Verdict::Undecided);
        assert_eq!(narrow.verdict(0.1, 0.001, 0.01), Verdict::Different);
        assert_eq!(
            Verdict::all([Verdict::Equivalent, Verdict::Undecided]),
            Verdict::Undecided
        );
        assert_eq!(
            Verdict::all([Verdict::Undecided, Verdict::Different]),
            Verdict::Different
        );
        assert_eq!(Verdict::all([Verdict::Equivalent; 3]), Verdict::Equivalent);
    }

    #[test]
    fn fisher_power_is_its_size_under_the_null_and_grows_with_the_difference() {
        // Under the null the power is the test's size: at most alpha
        // (Fisher's test is conservative), and not far below at n = 100.
        let size = fisher_power(0.5, 100, 0.5, 100, 0.05);
        assert!(size <= 0.05 && size > 0.02, "{size}");
        // Against 0.5 vs 0.7 with 100 a side, the normal approximation
        // gives 0.83 for the uncorrected test; Fisher's is a little lower.
        let p = fisher_power(0.7, 100, 0.5, 100, 0.05);
        assert!(p > 0.72 && p < 0.83, "{p}");
        assert!(fisher_power(0.9, 100, 0.5, 100, 0.05) > 0.999);
        // The figure: 100 against 40 runs at alpha = 0.01 need
        // about 30 pp for 80 % power around a half.
        let d = detectable_difference(0.5, 100, 40, 0.01, 0.8).unwrap();
        assert!(d > 0.27 && d < 0.36, "{d}");
        // Larger samples detect smaller differences.
        let bigger = detectable_difference(0.5, 100, 200, 0.01, 0.8).unwrap();
        assert!(bigger < d - 0.05, "{bigger} vs {d}");
        assert_eq!(detectable_difference(0.5, 2, 2, 0.01, 0.8), None);
    }

    #[test]
    fn mantel_haenszel_matches_r_on_the_berkeley_admissions() {
        // R: mantelhaen.test(UCBAdmissions) gives X² = 1.4269 (with the
        // continuity correction; 1.5246 without), p = 0.2323, common odds
        // ratio 0.9046968.
        // Strata: departments A–F; first sample men, second women;
        // success: admitted.
        let strata = [
            (512, 825, 89, 108),
            (353, 560, 17, 25),
            (120, 325, 202, 593),
            (138, 417, 131, 375),
            (53, 191, 94, 393),
            (22, 373, 24, 341),
        ]
        .map(|(a, n1, c, n2)| Stratum { a, n1, c, n2 });
        let pooled = mantel_haenszel(&strata, Z95).unwrap();
        assert!((pooled.p - 0.2323).abs() < 5e-5, "{pooled:?}");
        assert!((pooled.odds_ratio.unwrap() - 0.904_696_8).abs() < 1e-7);
        assert_eq!(pooled.strata, 6);
        // One stratum: the MH difference is the plain difference.
        let one = mantel_haenszel(&strata[..1], Z95).unwrap();
        assert!((one.difference.estimate - (512.0 / 825.0 - 89.0 / 108.0)).abs() < 1e-12);
        // Its variance is the unpooled binomial one.
        let (p1, p2): (f64, f64) = (512.0 / 825.0, 89.0 / 108.0);
        let se = (p1 * (1.0 - p1) / 825.0 + p2 * (1.0 - p2) / 108.0).sqrt();
        let half = one.difference.hi - one.difference.estimate;
        assert!(
            (half - Z95 * se).abs() < 1e-3 * half,
            "{half} vs {}",
            Z95 * se
        );
        assert_eq!(mantel_haenszel(&[], Z95), None);
    }

    #[test]
    fn permutation_ks_handles_ties_and_tells_shifted_samples_apart() {
        // Equal samples: D = 0, p = 1.
        let x = [1.0, 2.0, 2.0, 5.0];
        let t = ks_permutation(&x, &x, 999, 1).unwrap();
        assert_eq!(t.statistic, 0.0);
        assert_eq!(t.p, 1.0);
        // Three against three, separated: D = 1 in 2 of the 20
        // labellings, so p is near 0.1.
        let t = ks_permutation(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0], 20_000, 2).unwrap();
        assert_eq!(t.statistic, 1.0);
        assert!((t.p - 0.1).abs() < 0.01, "{t:?}");
        // Heavy ties at one value (runs that never aggregate): the
        // continuous formula's p is far too high, the permutation's is not.
        let mut a = vec![1e9; 30];
        a.extend((0..70).map(f64::from));
        let mut b = vec![1e9; 5];
        b.extend((0..35).map(|i| f64::from(i) * 2.0));
        let perm = ks_permutation(&a, &b, 5_000, 3).unwrap();
        let continuous = crate::stats::ks_two_sample(&a, &b).unwrap();
        assert!((perm.statistic - continuous.d).abs() < 1e-12);
        assert!(perm.p < continuous.p, "{} vs {}", perm.p, continuous.p);
        // Deterministic for a seed.
        assert_eq!(
            ks_permutation(&a, &b, 500, 9),
            ks_permutation(&a, &b, 500, 9)
        );
        assert!(ks_permutation(&[], &[1.0], 10, 1).is_none());
    }

    #[test]
    fn kaplan_meier_and_its_restricted_mean_match_hand_computation() {
        // Events at 1, 2, 2 and two runs censored at 4 (never).
        let s = Survival::new(&[Some(1.0), Some(2.0), Some(2.0), None, None], 4.0);
        assert_eq!(s.times, vec![1.0, 2.0]);
        assert!((s.surviving[0] - 0.8).abs() < 1e-12);
        assert!((s.surviving[1] - 0.4).abs() < 1e-12);
        assert_eq!(s.at(0.5), 1.0);
        assert_eq!(s.at(3.0), 0.4);
        // Area: 1·1 + 0.8·1 + 0.4·2 = 2.6.
        let (mean, var) = s.restricted_mean(4.0);
        assert!((mean - 2.6).abs() < 1e-12, "{mean}");
        // A_1 = 1.6 (from 1), A_2 = 0.8 (from 2): 1.6²·1/(5·4) + 0.8²·2/(4·2).
        let expected = 1.6f64.powi(2) / 20.0 + 0.8f64.powi(2) * 2.0 / 8.0;
        assert!((var - expected).abs() < 1e-12, "{var} vs {expected}");
        // No censoring: the restricted mean is the plain mean of min(T, tau).
        let s = Survival::new(&[Some(1.0), Some(3.0), Some(8.0)], 10.0);
        assert!((s.restricted_mean(5.0).0 - (1.0 + 3.0 + 5.0) / 3.0).abs() < 1e-12);
        // Identical samples differ by nothing.
        let m = s.restricted_mean(5.0);
        let (d, p) = restricted_mean_difference(m, m, Z90);
        assert_eq!(d.estimate, 0.0);
        assert!((p - 1.0).abs() < 1e-12);
    }
}
