//! Descriptive statistics the figures and tables rest on: quartiles (R's
//! type 7, the default of R and of the authors' scripts), Tukey box-plot
//! summaries, Wilson score intervals for proportions, and fixed-width
//! histogram bins. Pure functions on slices, tested against hand-computed
//! values.

/// z for a two-sided 95 % interval: the 0.975 quantile of the standard normal.
pub const Z95: f64 = 1.959_963_984_540_054;

/// Quantile of *sorted* data by R's type 7 (linear interpolation between
/// order statistics, h = (n − 1) p): the definition R's `quantile()` and
/// `boxplot.stats()`'s neighbours use by default, so our boxes match what
/// the authors' R scripts would draw. `None` for empty data.
pub fn quantile_sorted(sorted: &[f64], p: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    debug_assert!((0.0..=1.0).contains(&p));
    debug_assert!(sorted.windows(2).all(|w| w[0] <= w[1]));
    let h = (n - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// Sorts a copy of `data` (total order, so NaN cannot panic the sort).
pub fn sorted(data: &[f64]) -> Vec<f64> {
    let mut v = data.to_vec();
    v.sort_by(f64::total_cmp);
    v
}

/// Tukey box-plot summary: quartiles by type 7, whiskers at the most extreme
/// data points within 1.5 IQR of the box, everything beyond as outliers.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxStats {
    /// Number of values.
    pub n: usize,
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Lower whisker end: the smallest value ≥ q1 − 1.5 IQR.
    pub whisker_lo: f64,
    /// Upper whisker end: the largest value ≤ q3 + 1.5 IQR.
    pub whisker_hi: f64,
    /// Values outside the whiskers, ascending.
    pub outliers: Vec<f64>,
}

impl BoxStats {
    /// Summary of `data` (any order); `None` when empty.
    pub fn new(data: &[f64]) -> Option<BoxStats> {
        let s = sorted(data);
        let q1 = quantile_sorted(&s, 0.25)?;
        let median = quantile_sorted(&s, 0.5)?;
        let q3 = quantile_sorted(&s, 0.75)?;
        let iqr = q3 - q1;
        let (fence_lo, fence_hi) = (q1 - 1.5 * iqr, q3 + 1.5 * iqr);
        // Some value always lies inside the fences (the quartiles are
        // interpolated between data points inside the box), so the
        // fallbacks never apply; they only keep this total.
        let whisker_lo = s.iter().copied().find(|&x| x >= fence_lo).unwrap_or(q1);
        let whisker_hi = s
            .iter()
            .rev()
            .copied()
            .find(|&x| x <= fence_hi)
            .unwrap_or(q3);
        let outliers = s
            .iter()
            .copied()
            .filter(|&x| x < fence_lo || x > fence_hi)
            .collect();
        Some(BoxStats {
            n: s.len(),
            q1,
            median,
            q3,
            whisker_lo,
            whisker_hi,
            outliers,
        })
    }
}

/// A proportion k/n with its Wilson score 95 % interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proportion {
    /// Successes.
    pub k: u64,
    /// Trials.
    pub n: u64,
}

impl Proportion {
    /// k successes out of n trials.
    pub fn new(k: u64, n: u64) -> Proportion {
        debug_assert!(k <= n);
        Proportion { k, n }
    }

    /// Counts the values for which `pred` holds.
    pub fn count<T>(items: impl IntoIterator<Item = T>, mut pred: impl FnMut(&T) -> bool) -> Self {
        let (mut k, mut n) = (0, 0);
        for x in items {
            n += 1;
            if pred(&x) {
                k += 1;
            }
        }
        Proportion { k, n }
    }

    /// k/n; `None` without trials.
    pub fn estimate(&self) -> Option<f64> {
        (self.n > 0).then(|| self.k as f64 / self.n as f64)
    }

    /// Wilson score 95 % interval; `None` without trials. Chosen over the
    /// normal (Wald) interval because it stays inside [0, 1] and keeps its
    /// coverage at 0 % and 100 %, where most of our cells sit.
    pub fn wilson(&self) -> Option<(f64, f64)> {
        wilson(self.k, self.n, Z95)
    }

    /// "k/n = p % [lo, hi] %", or "no runs".
    pub fn describe(&self) -> String {
        match (self.estimate(), self.wilson()) {
            (Some(p), Some((lo, hi))) => format!(
                "{}/{} = {:.1} % [{:.1}, {:.1}] %",
                self.k,
                self.n,
                100.0 * p,
                100.0 * lo,
                100.0 * hi
            ),
            _ => "no runs".to_string(),
        }
    }
}

/// Wilson score interval for k successes in n trials at normal quantile z.
pub fn wilson(k: u64, n: u64, z: f64) -> Option<(f64, f64)> {
    if n == 0 {
        return None;
    }
    let n_f = n as f64;
    let p = k as f64 / n_f;
    let z2 = z * z;
    let denom = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denom;
    let half = z * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt() / denom;
    // At k = 0 (k = n) the lower (upper) end is exactly 0 (1) in theory;
    // set it so, rather than leave a rounding residue.
    let lo = if k == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if k == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    Some((lo, hi))
}

/// Bin index of x in `bins` equal bins over [0, 1]: bin k holds
/// [k/bins, (k+1)/bins), the last bin also holds 1. Our values are
/// fractions m/N, which floating-point division can put a hair below a bin
/// edge (0.9 / 0.05 = 17.999…), so a tolerance of 1e-9 moves exact edges
/// into the bin they open, as the half-open convention says.
pub fn bin_of(x: f64, bins: usize) -> usize {
    debug_assert!(bins > 0);
    let k = (x * bins as f64 + 1e-9).floor();
    if k < 0.0 {
        0
    } else {
        (k as usize).min(bins - 1)
    }
}

/// Histogram of values in [0, 1] over `bins` equal bins (see [`bin_of`]).
pub fn histogram(values: &[f64], bins: usize) -> Vec<u64> {
    let mut h = vec![0; bins];
    for &x in values {
        h[bin_of(x, bins)] += 1;
    }
    h
}

/// Spearman rank correlation of paired data (average ranks for ties);
/// `None` with fewer than two pairs or a constant variable.
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 2 {
        return None;
    }
    let (rx, ry) = (ranks(x), ranks(y));
    let n = x.len() as f64;
    let (mx, my) = (rx.iter().sum::<f64>() / n, ry.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// Ranks 1..n, ties sharing their average rank.
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            r[k] = avg;
        }
        i = j + 1;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn type7_quartiles_match_hand_computation() {
        // x = 1..=10: h = 9p. Q1: h = 2.25 → 3 + 0.25 = 3.25; median 5.5;
        // Q3: h = 6.75 → 7.75 (R: quantile(1:10) gives 3.25 5.50 7.75).
        let s: Vec<f64> = (1..=10).map(f64::from).collect();
        assert!(close(quantile_sorted(&s, 0.25).unwrap(), 3.25));
        assert!(close(quantile_sorted(&s, 0.5).unwrap(), 5.5));
        assert!(close(quantile_sorted(&s, 0.75).unwrap(), 7.75));
        assert_eq!(quantile_sorted(&s, 0.0), Some(1.0));
        assert_eq!(quantile_sorted(&s, 1.0), Some(10.0));
        assert_eq!(quantile_sorted(&[4.0], 0.25), Some(4.0));
        assert_eq!(quantile_sorted(&[], 0.5), None);
    }

    #[test]
    fn tukey_whiskers_stop_at_the_last_point_inside_the_fences() {
        // 1..=9 and 30: Q1 = 3.25, Q3 = 7.75 (h = 2.25, 6.75), IQR 4.5,
        // fences -3.5 and 14.5: whiskers 1 and 9, 30 is an outlier.
        let mut d: Vec<f64> = (1..=9).map(f64::from).collect();
        d.push(30.0);
        let b = BoxStats::new(&d).unwrap();
        assert!(close(b.q1, 3.25) && close(b.q3, 7.75) && close(b.median, 5.5));
        assert_eq!((b.whisker_lo, b.whisker_hi), (1.0, 9.0));
        assert_eq!(b.outliers, vec![30.0]);
        // A constant sample: zero-width box, no outliers.
        let b = BoxStats::new(&[0.5; 7]).unwrap();
        assert_eq!(
            (b.q1, b.q3, b.whisker_lo, b.whisker_hi),
            (0.5, 0.5, 0.5, 0.5)
        );
        assert!(b.outliers.is_empty());
        // Values equal to a fence are inside it: IQR 0, fences at 0.
        let b = BoxStats::new(&[0.0, 0.0, 0.0, 0.0, 1.0]).unwrap();
        assert_eq!(
            (b.q1, b.q3, b.whisker_lo, b.whisker_hi),
            (0.0, 0.0, 0.0, 0.0)
        );
        assert_eq!(b.outliers, vec![1.0]);
        assert!(BoxStats::new(&[]).is_none());
    }

    #[test]
    fn wilson_intervals_match_hand_computation() {
        // 5/10: centre 0.5, half = 1.96·sqrt(0.025 + 0.0096)/1.384 = 0.2634.
        let (lo, hi) = wilson(5, 10, Z95).unwrap();
        assert!((lo - 0.236_593).abs() < 1e-5 && (hi - 0.763_407).abs() < 1e-5);
        // 0/10: [0, z²/(n + z²)] = [0, 3.8415/13.8415] = [0, 0.27753].
        let (lo, hi) = wilson(0, 10, Z95).unwrap();
        assert_eq!(lo, 0.0);
        assert!((hi - 0.277_533).abs() < 1e-5);
        // 10/10 mirrors 0/10.
        let (lo, hi) = wilson(10, 10, Z95).unwrap();
        assert!((lo - 0.722_467).abs() < 1e-5 && hi == 1.0);
        // 150/200 (N = 100's published 75 %): centre 0.7596/1.0192 = 0.74529,
        // half 1.96 · sqrt(0.0009375 + 0.0000240)/1.0192 = 0.05963.
        let (lo, hi) = wilson(150, 200, Z95).unwrap();
        assert!((lo - 0.685_66).abs() < 1e-4 && (hi - 0.804_92).abs() < 1e-4);
        assert_eq!(wilson(0, 0, Z95), None);
        assert_eq!(Proportion::new(0, 0).describe(), "no runs");
        assert_eq!(
            Proportion::new(5, 10).describe(),
            "5/10 = 50.0 % [23.7, 76.3] %"
        );
    }

    #[test]
    fn histogram_bins_are_half_open_with_the_last_closed() {
        assert_eq!(bin_of(0.0, 20), 0);
        assert_eq!(bin_of(0.049, 20), 0);
        assert_eq!(bin_of(0.05, 20), 1);
        // 18/20 = 0.9 opens bin 18 although 0.9 · 20 = 17.999… in floating point.
        assert_eq!(bin_of(18.0 / 20.0, 20), 18);
        assert_eq!(bin_of(0.9, 20), 18);
        assert_eq!(bin_of(0.95, 20), 19);
        assert_eq!(bin_of(1.0, 20), 19);
        assert_eq!(
            histogram(&[0.0, 0.1, 0.15, 0.5, 1.0, 1.0], 10),
            vec![1, 2, 0, 0, 0, 1, 0, 0, 0, 2]
        );
    }

    #[test]
    fn spearman_sees_monotone_trends_and_ties() {
        let x = [0.0, 0.1, 0.2, 0.3];
        assert!(close(spearman(&x, &[1.0, 2.0, 3.0, 9.0]).unwrap(), 1.0));
        assert!(close(spearman(&x, &[9.0, 3.0, 2.0, 1.0]).unwrap(), -1.0));
        // ranks of y = (1.5, 1.5, 3, 4): rho = 4.5/sqrt(5 · 4.5) = 0.9487.
        assert!((spearman(&x, &[1.0, 1.0, 2.0, 3.0]).unwrap() - 0.948_683).abs() < 1e-6);
        assert_eq!(spearman(&x, &[1.0; 4]), None);
    }
}

/// Two-sided p-value of Fisher's exact test on the 2 × 2 table
/// [[a, b], [c, d]] (rows: samples, columns: success / failure): the
/// probability, under independence with the margins fixed, of a table at
/// most as likely as the observed one (R's `fisher.test`, with its relative
/// tolerance of 1e-7 for ties in likelihood).
pub fn fisher_exact(a: u64, b: u64, c: u64, d: u64) -> f64 {
    fisher_exact_with(&ln_factorials(a + b + c + d), a, b, c, d)
}

/// [`fisher_exact`] with ln k! for k = 0..=a+b+c+d given (from
/// [`ln_factorials`]), for callers that test many tables of one size.
pub(crate) fn fisher_exact_with(ln_fact: &[f64], a: u64, b: u64, c: u64, d: u64) -> f64 {
    let row1 = a + b;
    let col1 = a + c;
    let n = a + b + c + d;
    if n == 0 {
        return 1.0;
    }
    let ln_choose =
        |n: u64, k: u64| ln_fact[n as usize] - ln_fact[k as usize] - ln_fact[(n - k) as usize];
    let lo = col1.saturating_sub(c + d);
    let hi = row1.min(col1);
    // log P(X = x) for the hypergeometric X = top-left cell.
    let log_p = |x: u64| ln_choose(row1, x) + ln_choose(n - row1, col1 - x) - ln_choose(n, col1);
    let observed = log_p(a);
    let mut p = 0.0;
    for x in lo..=hi {
        let lp = log_p(x);
        if lp <= observed + 1e-7_f64.ln_1p() {
            p += lp.exp();
        }
    }
    p.min(1.0)
}

/// ln Γ(x) for x > 0: Stirling's series to the x⁻⁹ term from x ≥ 10,
/// shifted up by the recurrence Γ(x + 1) = x Γ(x) below (truncation
/// error below 1e-13).
pub fn ln_gamma(x: f64) -> f64 {
    let mut shift = 0.0;
    let mut x = x;
    while x < 10.0 {
        shift += x.ln();
        x += 1.0;
    }
    let y = 1.0 / (x * x);
    let series =
        (1.0 / 12.0 - y * (1.0 / 360.0 - y * (1.0 / 1260.0 - y * (1.0 / 1680.0 - y / 1188.0)))) / x;
    (x - 0.5) * x.ln() - x + 0.5 * (2.0 * std::f64::consts::PI).ln() + series - shift
}

/// ln B(a, b), the beta function.
pub fn ln_beta(a: f64, b: f64) -> f64 {
    ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b)
}

/// ln k! for k = 0..=n, as [`ln_factorial`] gives them.
pub(crate) fn ln_factorials(n: u64) -> Vec<f64> {
    let mut sum = 0.0;
    (0..=n)
        .map(|k| {
            if k < 256 {
                if k >= 2 {
                    sum += (k as f64).ln();
                }
                sum
            } else {
                ln_factorial(k)
            }
        })
        .collect()
}

/// ln n!, exact summation below 256 and Stirling's series above (error
/// far below 1e-12 there).
fn ln_factorial(n: u64) -> f64 {
    if n < 256 {
        (2..=n).map(|k| (k as f64).ln()).sum()
    } else {
        let x = n as f64 + 1.0;
        (x - 0.5) * x.ln() - x + 0.5 * (2.0 * std::f64::consts::PI).ln() + 1.0 / (12.0 * x)
            - 1.0 / (360.0 * x.powi(3))
            + 1.0 / (1260.0 * x.powi(5))
    }
}

/// The two-sample Kolmogorov–Smirnov test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KsTest {
    /// D = sup |F_x − F_y| over the pooled values.
    pub d: f64,
    /// Two-sided p-value P(D ≥ d) under equal distributions.
    pub p: f64,
    /// Whether `p` is exact (lattice-path count) or asymptotic.
    pub exact: bool,
}

/// Two-sample Kolmogorov–Smirnov test of `x` against `y`. The p-value is
/// exact (the count of lattice paths, as R's `psmirnov`) when
/// |x| · |y| ≤ 10⁶, else Kolmogorov's limit. With ties (a run that never
/// aggregates counts as one tied value after the end) the exact p-value of
/// the continuous case is conservative. `None` if a sample is empty or
/// holds a NaN.
pub fn ks_two_sample(x: &[f64], y: &[f64]) -> Option<KsTest> {
    if x.is_empty() || y.is_empty() || x.iter().chain(y).any(|v| v.is_nan()) {
        return None;
    }
    let xs = sorted(x);
    let ys = sorted(y);
    let (m, n) = (xs.len(), ys.len());
    let (mut i, mut j) = (0, 0);
    let mut d: f64 = 0.0;
    while i < m && j < n {
        let v = xs[i].min(ys[j]);
        while i < m && xs[i] == v {
            i += 1;
        }
        while j < n && ys[j] == v {
            j += 1;
        }
        d = d.max((i as f64 / m as f64 - j as f64 / n as f64).abs());
    }
    let exact = (m as u64) * (n as u64) <= 1_000_000;
    let p = if exact {
        1.0 - smirnov_below(d, m, n)
    } else {
        let ne = (m * n) as f64 / (m + n) as f64;
        kolmogorov_tail(d * ne.sqrt())
    };
    Some(KsTest {
        d,
        p: p.clamp(0.0, 1.0),
        exact,
    })
}

/// P(D < d) for samples of sizes m and n under the null (R's
/// `psmirnov2x`): the share of monotone lattice paths from (0, 0) to
/// (m, n) that keep |i/m − j/n| < d, counted with normalised weights.
fn smirnov_below(d: f64, m: usize, n: usize) -> f64 {
    let (m, n) = if m > n { (n, m) } else { (m, n) };
    let (md, nd) = (m as f64, n as f64);
    let q = (0.5 + (d * md * nd - 1e-7).floor()) / (md * nd);
    let mut u: Vec<f64> = (0..=n)
        .map(|j| if j as f64 / nd > q { 0.0 } else { 1.0 })
        .collect();
    for i in 1..=m {
        let w = i as f64 / (i + n) as f64;
        u[0] = if i as f64 / md > q { 0.0 } else { w * u[0] };
        for j in 1..=n {
            u[j] = if (i as f64 / md - j as f64 / nd).abs() > q {
                0.0
            } else {
                w * u[j] + u[j - 1]
            };
        }
    }
    u[n]
}

/// P(K ≥ t) for Kolmogorov's limiting distribution.
fn kolmogorov_tail(t: f64) -> f64 {
    if t <= 0.0 {
        return 1.0;
    }
    let mut sum = 0.0;
    for k in 1..=100 {
        let term = (-2.0 * (k * k) as f64 * t * t).exp();
        sum += if k % 2 == 1 { term } else { -term };
        if term < 1e-16 {
            break;
        }
    }
    (2.0 * sum).clamp(0.0, 1.0)
}

#[cfg(test)]
mod test_tests {
    use super::*;

    #[test]
    fn ln_gamma_matches_known_values() {
        // Γ(1/2) = √π, Γ(5) = 4!, Γ(10.5) = 1133278.3889487856, Γ(1) = 1.
        let pi = std::f64::consts::PI;
        assert!((ln_gamma(0.5) - 0.5 * pi.ln()).abs() < 1e-12);
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
        assert!((ln_gamma(10.5) - 1_133_278.388_948_785_6f64.ln()).abs() < 1e-12);
        assert!(ln_gamma(1.0).abs() < 1e-12);
        // ln k! for k = 300 beside the Stirling series of ln_factorial.
        assert!((ln_gamma(301.0) - ln_factorial(300)).abs() < 1e-9);
        // B(2, 3) = 1!·2!/4! = 1/12.
        assert!((ln_beta(2.0, 3.0) - (1.0f64 / 12.0).ln()).abs() < 1e-12);
    }

    #[test]
    fn fisher_matches_hand_computed_tables() {
        // Lady tasting tea: [[3, 1], [1, 3]], two-sided p = 34/70.
        assert!((fisher_exact(3, 1, 1, 3) - 34.0 / 70.0).abs() < 1e-12);
        // Identical proportions give 1.
        assert!((fisher_exact(5, 5, 5, 5) - 1.0).abs() < 1e-12);
        // [[1, 9], [11, 3]]: P = sum of the tables at most as likely as the
        // observed one, by enumeration of the 11 tables with these margins.
        let p = fisher_exact(1, 9, 11, 3);
        assert!((p - 0.002_759_456).abs() < 1e-8, "{p}");
        // 0/40 against 40/40.
        assert!(fisher_exact(0, 40, 40, 0) < 1e-20);
    }

    #[test]
    fn ks_exact_p_values_match_lattice_path_counts() {
        // Separated samples of 3 and 3: D = 1, only 2 of the C(6, 3) = 20
        // orderings give it.
        let t = ks_two_sample(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]).unwrap();
        assert_eq!(t.d, 1.0);
        assert!((t.p - 0.1).abs() < 1e-12, "{t:?}");
        // D = 2/3: 8 of the 20 paths stay within one step of the diagonal.
        let t = ks_two_sample(&[1.0, 2.0, 5.0], &[3.0, 4.0, 6.0]).unwrap();
        assert!((t.d - 2.0 / 3.0).abs() < 1e-12);
        assert!((t.p - 0.6).abs() < 1e-12, "{t:?}");
        // Interleaved: D = 1/3, p = 1.
        let t = ks_two_sample(&[1.0, 3.0, 5.0], &[2.0, 4.0, 6.0]).unwrap();
        assert!((t.p - 1.0).abs() < 1e-12);
        // Ties are pooled: equal samples give D = 0.
        let t = ks_two_sample(&[1.0, 1.0, 2.0], &[1.0, 2.0, 1.0]).unwrap();
        assert_eq!(t.d, 0.0);
        assert!(ks_two_sample(&[], &[1.0]).is_none());
        assert!(ks_two_sample(&[f64::NAN], &[1.0]).is_none());
    }

    #[test]
    fn kolmogorov_limit_gives_five_percent_at_1_358() {
        assert!((kolmogorov_tail(1.358_1) - 0.05).abs() < 1e-3);
        assert_eq!(kolmogorov_tail(0.0), 1.0);
        // Large samples take the limit and agree with the exact count.
        let x: Vec<f64> = (0..1200).map(|i| i as f64).collect();
        let y: Vec<f64> = (0..1000).map(|i| i as f64 * 1.1 + 30.0).collect();
        let t = ks_two_sample(&x, &y).unwrap();
        assert!(!t.exact);
        let exact = 1.0 - smirnov_below(t.d, 1200, 1000);
        assert!((t.p - exact).abs() < 0.02, "{} vs {exact}", t.p);
    }
}
