//! Random numbers: PCG-XSH-RR 64/32 ("pcg32", O'Neill 2014), one stream per
//! robot, plus the samplers the controller needs.
//!
//! The generator is written out here rather than taken from a crate so that
//! its output can never change with a dependency upgrade: a run is a pure
//! function of (scenario, seed) for as long as this file is unchanged. Each
//! robot draws only from its own stream, so the order in which robots are
//! visited (or the thread that visits them) cannot change any draw.

use std::f64::consts::PI;

const PCG_MULTIPLIER: u64 = 6_364_136_223_846_793_005;

/// The PCG-XSH-RR output of a state.
#[inline(always)]
fn output(old: u64) -> u32 {
    let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
    let rot = (old >> 59) as u32;
    xorshifted.rotate_right(rot)
}

/// A threshold p for uniforms drawn by [`Pcg32::uniform`], in the form
/// that compares with their high output: u ≥ p is bits ≥ ⌈p 2⁵³⌉ (the
/// uniform is bits × 2⁻⁵³, and p × 2⁵³ is exact), and bits is the high
/// output × 2²¹ plus the low output's top 21 bits, so the high output
/// decides unless it equals the threshold's top 32 bits.
#[derive(Clone, Copy, Debug)]
pub struct Threshold {
    /// ⌈p 2⁵³⌉, clamped to 0..=2⁵³.
    bits: u64,
}

/// What the high output of a uniform says about u ≥ p.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HighSays {
    /// u ≥ p.
    AtLeast,
    /// u < p.
    Below,
    /// The low output decides ([`Threshold::decide`]).
    Undecided,
}

impl Threshold {
    /// The threshold p.
    pub fn new(p: f64) -> Threshold {
        const SCALE: f64 = (1u64 << 53) as f64;
        let bits = if p * SCALE <= 0.0 {
            0
        } else if p >= 1.0 {
            1 << 53
        } else {
            (p * SCALE).ceil() as u64
        };
        Threshold { bits }
    }

    /// What a uniform's high output `hi` says.
    #[inline(always)]
    pub fn high(&self, hi: u32) -> HighSays {
        match u64::from(hi).cmp(&(self.bits >> 21)) {
            std::cmp::Ordering::Greater => HighSays::AtLeast,
            std::cmp::Ordering::Less => HighSays::Below,
            std::cmp::Ordering::Equal if self.bits & ((1 << 21) - 1) == 0 => HighSays::AtLeast,
            std::cmp::Ordering::Equal => HighSays::Undecided,
        }
    }

    /// Whether u ≥ p, from both outputs.
    pub fn decide(&self, hi: u32, lo: u32) -> bool {
        (u64::from(hi) << 21 | u64::from(lo) >> 11) >= self.bits
    }
}

/// PCG-XSH-RR with 64-bit state and 32-bit output.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pcg32 {
    state: u64,
    increment: u64,
}

impl Pcg32 {
    /// The reference seeding procedure (`pcg32_srandom_r`): `init_state`
    /// picks the position, `stream` one of 2^63 independent sequences.
    pub fn new(init_state: u64, stream: u64) -> Pcg32 {
        let mut rng = Pcg32 {
            state: 0,
            increment: (stream << 1) | 1,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(init_state);
        rng.next_u32();
        rng
    }

    /// The stream of robot `index` in a run seeded with `seed`: its own
    /// increment and its own starting state, both from the identity. (PCG
    /// streams that share a state and differ only in the increment are
    /// affinely related sequences; a distinct state removes that link.)
    pub fn for_robot(seed: u64, index: u32) -> Pcg32 {
        let run = mix64(seed ^ 0x726f_6f73_7400_0000);
        Pcg32::new(mix64(run ^ mix64(u64::from(index))), u64::from(index))
    }

    /// A stream for a run-level purpose (placement, …), distinct from every
    /// robot stream.
    pub fn for_purpose(seed: u64, purpose: u64) -> Pcg32 {
        Pcg32::new(mix64(seed.wrapping_add(purpose)), (1u64 << 62) + purpose)
    }

    /// Skips `delta` outputs of [`Pcg32::next_u32`] in O(log delta) steps
    /// (Brown's jump-ahead for linear congruential generators, as the PCG
    /// reference's `pcg32_advance_r`): the same state as drawing them.
    pub fn advance(&mut self, delta: u64) {
        let (mut acc_mult, mut acc_plus) = (1u64, 0u64);
        let (mut cur_mult, mut cur_plus) = (PCG_MULTIPLIER, self.increment);
        let mut d = delta;
        while d > 0 {
            if d & 1 == 1 {
                acc_mult = acc_mult.wrapping_mul(cur_mult);
                acc_plus = acc_plus.wrapping_mul(cur_mult).wrapping_add(cur_plus);
            }
            cur_plus = cur_mult.wrapping_add(1).wrapping_mul(cur_plus);
            cur_mult = cur_mult.wrapping_mul(cur_mult);
            d >>= 1;
        }
        self.state = acc_mult.wrapping_mul(self.state).wrapping_add(acc_plus);
    }

    /// Skips `n` draws of [`Pcg32::uniform`] (two outputs each).
    pub fn skip_uniforms(&mut self, n: u64) {
        self.advance(2 * n);
    }

    /// Next 32 random bits.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old
            .wrapping_mul(PCG_MULTIPLIER)
            .wrapping_add(self.increment);
        output(old)
    }

    /// Draws what one [`Pcg32::uniform`] draws, but computes only its high
    /// output (see [`Threshold`]).
    #[inline(always)]
    pub fn uniform_high(&mut self) -> u32 {
        let hi = self.next_u32();
        self.state = self
            .state
            .wrapping_mul(PCG_MULTIPLIER)
            .wrapping_add(self.increment);
        hi
    }

    /// Uniform in [0, 1) with 53 random bits (two outputs): the high
    /// output's 32 bits, then the low output's top 21.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        let hi = u64::from(self.next_u32());
        let lo = u64::from(self.next_u32());
        let bits = ((hi << 32) | lo) >> 11;
        bits as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform integer in `lo..=hi` (Lemire's unbiased method).
    #[inline]
    pub fn range_inclusive(&mut self, lo: u32, hi: u32) -> u32 {
        debug_assert!(lo <= hi);
        let span = u64::from(hi - lo) + 1;
        if span > u64::from(u32::MAX) {
            return self.next_u32();
        }
        let span = span as u32;
        let threshold = span.wrapping_neg() % span;
        loop {
            let m = u64::from(self.next_u32()) * u64::from(span);
            if (m as u32) >= threshold {
                return lo + (m >> 32) as u32;
            }
        }
    }

    /// True with probability `p`.
    #[inline]
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform() < p
    }

    /// A fair coin.
    #[inline]
    pub fn coin(&mut self) -> bool {
        self.next_u32() & 1 == 1
    }

    /// Standard normal (Box–Muller; one value per call, for the rare RAB noise).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(2.0 * PI * u2)
    }
}

/// SplitMix64's finaliser: a bijective 64-bit mixer used to derive seeds.
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A sample of the wrapped Cauchy distribution with mean 0 and
/// concentration `rho` in [0, 1), in (−pi, pi], by inverting its CDF
/// F(theta) = 1/2 + atan(((1+rho)/(1−rho)) tan(theta/2)) / pi.
pub fn wrapped_cauchy(rng: &mut Pcg32, rho: f64) -> f64 {
    let u = rng.uniform();
    wrapped_cauchy_quantile(u, rho)
}

/// The quantile function of the wrapped Cauchy distribution (mean 0).
pub fn wrapped_cauchy_quantile(u: f64, rho: f64) -> f64 {
    let scale = (1.0 - rho) / (1.0 + rho);
    2.0 * libm::atan(scale * libm::tan(PI * (u - 0.5)))
}

/// The CDF of the wrapped Cauchy distribution (mean 0) on (−pi, pi).
pub fn wrapped_cauchy_cdf(theta: f64, rho: f64) -> f64 {
    let scale = (1.0 + rho) / (1.0 - rho);
    0.5 + libm::atan(scale * libm::tan(theta / 2.0)) / PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advancing_is_drawing() {
        for delta in [0u64, 1, 2, 3, 31, 32, 33, 1000, 123_457] {
            let mut drawn = Pcg32::for_robot(7, 3);
            let mut jumped = drawn.clone();
            for _ in 0..delta {
                drawn.next_u32();
            }
            jumped.advance(delta);
            assert_eq!(drawn, jumped, "delta {delta}");
        }
        let mut a = Pcg32::new(1, 2);
        let mut b = a.clone();
        for _ in 0..5 {
            a.uniform();
        }
        b.skip_uniforms(5);
        assert_eq!(a, b);
    }

    #[test]
    fn pcg32_matches_reference_output() {
        // pcg32-global demo of the reference C implementation: seed 42, stream 54.
        let mut rng = Pcg32::new(42, 54);
        let got: Vec<u32> = (0..6).map(|_| rng.next_u32()).collect();
        assert_eq!(
            got,
            [0xa15c02b7, 0x7b47f409, 0xba1d3330, 0x83d2f293, 0xbfa4784b, 0xcbed606e]
        );
    }

    #[test]
    fn a_threshold_compares_as_the_uniform_does_and_the_high_draw_moves_the_stream_as_it() {
        let mut drawn = Pcg32::for_robot(11, 4);
        let mut high = drawn.clone();
        for k in 0..20_000u32 {
            let mut copy = drawn.clone();
            let (hi, lo) = (copy.next_u32(), copy.next_u32());
            let u = drawn.uniform();
            assert_eq!(high.uniform_high(), hi);
            assert_eq!(drawn, high);
            // Thresholds at, just above and just below the draw, where the
            // low output decides, and far from it.
            for p in [
                u,
                u + f64::EPSILON,
                u - f64::EPSILON,
                0.5,
                1e-9,
                0.0,
                1.0,
                -1.0,
            ] {
                let t = Threshold::new(p);
                let says = match t.high(hi) {
                    HighSays::AtLeast => true,
                    HighSays::Below => false,
                    HighSays::Undecided => t.decide(hi, lo),
                };
                assert_eq!(says, u >= p, "draw {k}: u = {u}, p = {p}");
                assert_eq!(t.decide(hi, lo), u >= p);
            }
        }
    }

    #[test]
    fn uniform_is_in_unit_interval_with_right_mean() {
        let mut rng = Pcg32::for_robot(7, 3);
        let n = 100_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let u = rng.uniform();
            assert!((0.0..1.0).contains(&u));
            sum += u;
        }
        // Standard error of the mean is 1/sqrt(12 n) ≈ 0.0009.
        assert!((sum / n as f64 - 0.5).abs() < 0.005);
    }

    #[test]
    fn range_inclusive_covers_its_bounds_uniformly() {
        let mut rng = Pcg32::for_purpose(1, 1);
        let mut counts = [0u32; 20];
        for _ in 0..200_000 {
            let v = rng.range_inclusive(10, 29);
            counts[(v - 10) as usize] += 1;
        }
        for c in counts {
            // Expected 10,000 each; sd ≈ 97.
            assert!((9_500..10_500).contains(&c), "{counts:?}");
        }
    }

    #[test]
    fn robot_streams_differ() {
        let a: Vec<u32> = {
            let mut r = Pcg32::for_robot(1, 0);
            (0..4).map(|_| r.next_u32()).collect()
        };
        let b: Vec<u32> = {
            let mut r = Pcg32::for_robot(1, 1);
            (0..4).map(|_| r.next_u32()).collect()
        };
        assert_ne!(a, b);
    }

    #[test]
    fn robot_streams_start_where_they_always_did() {
        // Golden outputs: a change here changes every run.
        let first = |seed, id| {
            let mut r = Pcg32::for_robot(seed, id);
            [r.next_u32(), r.next_u32(), r.next_u32()]
        };
        assert_eq!(first(1, 0), GOLDEN_ROBOT_1_0);
        assert_eq!(first(1, 1), GOLDEN_ROBOT_1_1);
        assert_eq!(first(42, 99_999), GOLDEN_ROBOT_42_99999);
        let mut placement = Pcg32::for_purpose(1, 1);
        assert_eq!(placement.next_u32(), GOLDEN_PLACEMENT_1);
    }

    // Computed by a separate transcription of pcg32 and of the derivation
    // (not by this file).
    const GOLDEN_ROBOT_1_0: [u32; 3] = [4_290_135_347, 480_632_206, 2_876_997_954];
    const GOLDEN_ROBOT_1_1: [u32; 3] = [2_896_435_196, 1_512_761_356, 810_608_650];
    const GOLDEN_ROBOT_42_99999: [u32; 3] = [883_178_001, 1_252_481_629, 1_455_065_162];
    const GOLDEN_PLACEMENT_1: u32 = 559_820_771;

    /// Chi-square statistic of counts against equal expectation.
    fn chi_square(counts: &[u64]) -> f64 {
        let e = counts.iter().sum::<u64>() as f64 / counts.len() as f64;
        counts.iter().map(|&c| (c as f64 - e).powi(2) / e).sum()
    }

    #[test]
    fn neighbouring_robot_streams_are_independent() {
        // For pairs of streams (consecutive identities, and far apart ones):
        // the joint distribution of their outputs drawn side by side, in
        // 16 × 16 cells of the top four bits of each, and the top byte of
        // their XOR and of their difference, must be uniform. 255 degrees of
        // freedom: the 99.99 % quantile is 352.
        for (a, b) in [
            (0, 1),
            (1, 2),
            (0, 2),
            (7, 8),
            (0, 1 << 20),
            (12_345, 12_346),
        ] {
            let mut x = Pcg32::for_robot(1, a);
            let mut y = Pcg32::for_robot(1, b);
            let mut joint = [0u64; 256];
            let mut xor = [0u64; 256];
            let mut diff = [0u64; 256];
            for _ in 0..1 << 18 {
                let (u, v) = (x.next_u32(), y.next_u32());
                joint[((u >> 28) << 4 | v >> 28) as usize] += 1;
                xor[((u ^ v) >> 24) as usize] += 1;
                diff[(u.wrapping_sub(v) >> 24) as usize] += 1;
            }
            for (name, counts) in [("joint", joint), ("xor", xor), ("difference", diff)] {
                let chi = chi_square(&counts);
                assert!(
                    chi < 352.0,
                    "streams {a} and {b}: {name} chi-square {chi:.0}"
                );
            }
        }
    }

    /// One-sample Kolmogorov–Smirnov statistic against a CDF.
    fn ks_statistic(mut sample: Vec<f64>, cdf: impl Fn(f64) -> f64) -> f64 {
        sample.sort_by(f64::total_cmp);
        let n = sample.len() as f64;
        sample
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                let f = cdf(x);
                (f - i as f64 / n).abs().max((i as f64 + 1.0) / n - f)
            })
            .fold(0.0, f64::max)
    }

    fn check_wrapped_cauchy(rho: f64, seed: u64) {
        let n = 20_000;
        let mut rng = Pcg32::for_purpose(seed, 99);
        let sample: Vec<f64> = (0..n).map(|_| wrapped_cauchy(&mut rng, rho)).collect();
        assert!(sample.iter().all(|t| t.abs() <= PI));
        let d = ks_statistic(sample, |t| wrapped_cauchy_cdf(t, rho));
        // Critical value at alpha = 0.01: 1.628 / sqrt(n) = 0.0115.
        assert!(d < 1.628 / (n as f64).sqrt(), "rho = {rho}: D = {d}");
    }

    #[test]
    fn wrapped_cauchy_passes_ks_test_rho_half() {
        check_wrapped_cauchy(0.5, 11);
    }

    #[test]
    fn wrapped_cauchy_passes_ks_test_rho_zero_is_uniform() {
        check_wrapped_cauchy(0.0, 12);
        // rho = 0 is the uniform distribution on (−pi, pi).
        for t in [-3.0, -1.0, 0.0, 0.5, 2.0] {
            assert!((wrapped_cauchy_cdf(t, 0.0) - (t + PI) / (2.0 * PI)).abs() < 1e-12);
        }
    }

    #[test]
    fn ks_test_rejects_a_wrong_distribution() {
        // The sampler at rho = 0.5 must fail against the rho = 0 CDF: the
        // test above has power.
        let n = 20_000;
        let mut rng = Pcg32::for_purpose(3, 99);
        let sample: Vec<f64> = (0..n).map(|_| wrapped_cauchy(&mut rng, 0.5)).collect();
        let d = ks_statistic(sample, |t| wrapped_cauchy_cdf(t, 0.0));
        assert!(d > 0.05, "D = {d}");
    }
}
