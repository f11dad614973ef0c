//! Fitting the model's rates to simulated runs (docs/ODE.md §10), by two
//! routes:
//!
//! - **time courses**: conditional least squares. Every sampled state of
//!   every run is a starting point; the ODE, integrated by the Rosenbrock
//!   solver ([`crate::integrate::flow`]), predicts the state `horizon`
//!   samples later, and the squared differences to what the run did are
//!   summed. Each run is followed from its own states, so the symmetry
//!   breaking at ρ_I = 0 (half the runs go black, half white), which no
//!   single ODE trajectory from (0, 0) shows, costs the fit nothing: the
//!   fit estimates the drift of the counts, which is what the ODE claims to
//!   be. Transitions from the same state at the same ρ_I share one
//!   integration (states are integer counts), which keeps a fit of 200 runs
//!   of 1,000 samples per cell to a few thousand integrations per
//!   evaluation. Fitted: μ, ε, γ, and σ where it is identifiable.
//! - **final states**: each run's last (Φ_b, Φ_w) against the nearest stable
//!   equilibrium of the model at its ρ_I. Equilibria see μ and ε only
//!   through μ/ε (docs/ODE.md §3), so this route fits μ/ε and γ and reads μ
//!   at a given ε.
//!
//! Confidence intervals come from the bootstrap over runs, resampled within
//! each ρ_I cell: runs are independent, the samples within a run are not,
//! so runs are the unit of resampling. For the time courses each replicate
//! is one Gauss–Newton step from the full-data estimate (the integrations
//! at the estimate are reused, so a replicate costs no integration); for
//! the final states each replicate is refitted.

use std::collections::HashMap;

use serde::Serialize;

use crate::bifurcation::PAPER_PANELS;
use crate::error::OdeError;
use crate::integrate::{flow, flow_fixed, Tolerances};
use crate::linalg::eigenvalues;
use crate::model::{Model, ModelKind, Params, State, System, MAX_DIM};

/// One simulated run as a fit sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// Proportion of informed robots.
    pub rho: f64,
    /// (N_b, N_w) at t = dt, 2 dt, … (regularly spaced samples only); at
    /// t = 0 every robot is in random walk, so the state is (0, 0).
    pub counts: Vec<[u16; 2]>,
    /// (N_b, N_w) at the end of the run.
    pub last: [u16; 2],
}

/// The runs of one condition (one swarm size, one variant, every ρ_I).
#[derive(Clone, Debug, PartialEq)]
pub struct Data {
    /// Swarm size N.
    pub robots: u32,
    /// Seconds between samples.
    pub dt: f64,
    /// The runs.
    pub runs: Vec<Run>,
}

impl Data {
    /// Whether any run has a time course to fit.
    pub fn has_courses(&self) -> bool {
        self.runs.iter().any(|r| r.counts.len() > 1)
    }

    /// The distinct ρ_I values (to 10⁻⁶), sorted, and each run's index among them.
    pub fn strata(&self) -> (Vec<f64>, Vec<usize>) {
        let key = |r: f64| (r * 1e6).round() as i64;
        let mut keys: Vec<i64> = self.runs.iter().map(|r| key(r.rho)).collect();
        keys.sort_unstable();
        keys.dedup();
        let idx = self
            .runs
            .iter()
            .map(|r| keys.binary_search(&key(r.rho)).unwrap_or(0))
            .collect();
        (keys.iter().map(|&k| k as f64 / 1e6).collect(), idx)
    }
}

/// Which route a fit took.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Route {
    /// Conditional least squares on the time courses.
    TimeCourses,
    /// Least squares of the final states against the nearest stable equilibrium.
    FinalStates,
}

impl Route {
    /// Name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Route::TimeCourses => "time-courses",
            Route::FinalStates => "final-states",
        }
    }
}

/// A rate parameter of the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Param {
    /// μ, s⁻¹.
    Mu,
    /// ε, s⁻¹.
    Eps,
    /// γ.
    Gamma,
    /// σ = S/N.
    Sigma,
}

impl Param {
    /// Name as in the flags.
    pub fn name(self) -> &'static str {
        match self {
            Param::Mu => "mu",
            Param::Eps => "eps",
            Param::Gamma => "gamma",
            Param::Sigma => "sigma",
        }
    }
    fn get(self, p: &Params) -> f64 {
        match self {
            Param::Mu => p.mu,
            Param::Eps => p.eps,
            Param::Gamma => p.gamma,
            Param::Sigma => p.sigma,
        }
    }
    fn set(self, p: &mut Params, v: f64) {
        match self {
            Param::Mu => p.mu = v,
            Param::Eps => p.eps = v,
            Param::Gamma => p.gamma = v,
            Param::Sigma => p.sigma = v,
        }
    }
    /// The search range (natural units); estimates on its ends are flagged.
    pub fn bounds(self) -> (f64, f64) {
        match self {
            Param::Mu | Param::Eps => (1e-7, 1e3),
            Param::Gamma => (1e-3, 1e7),
            Param::Sigma => (1.0, 100.0),
        }
    }
}

/// What became of a parameter in a fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Estimated, with a bootstrap interval narrower than a factor
    /// [`IDENTIFIED_FACTOR`] either side.
    Fitted,
    /// Tried, but the data do not pin it down (a wide interval, or the
    /// estimate on the end of its range): held at its given value instead.
    NotIdentifiable,
    /// Not part of this route: held at its given value (σ unless asked for;
    /// ε in the final-state route, which sees only μ/ε).
    Fixed,
}

/// A parameter counts as identified when the 95 % bootstrap interval of its
/// logarithm lies within ln(this) of the estimate on both sides.
pub const IDENTIFIED_FACTOR: f64 = 10.0;

/// One parameter's estimate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Estimate {
    /// Which parameter.
    pub param: Param,
    /// Estimate (or the held value).
    pub value: f64,
    /// 2.5 % bootstrap quantile, when estimated.
    pub lo: Option<f64>,
    /// 97.5 % bootstrap quantile, when estimated.
    pub hi: Option<f64>,
    /// What the fit did with it.
    pub status: Status,
}

/// Fit settings.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Model variant fitted.
    pub kind: ModelKind,
    /// Starting point, and the values of parameters that are held.
    pub start: Params,
    /// Try to estimate σ as well (time-course route).
    pub fit_sigma: bool,
    /// Prediction horizon of the time-course route, in samples.
    pub horizon: usize,
    /// Bootstrap replicates (0: no intervals).
    pub bootstrap: usize,
    /// Seed of the bootstrap.
    pub seed: u64,
    /// Iteration limit of the optimiser (Levenberg–Marquardt iterations, or
    /// Nelder–Mead evaluations / 20 for the final states).
    pub max_iterations: usize,
    /// Worker threads for the integrations (≥ 1).
    pub threads: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            kind: ModelKind::Paper,
            start: Params::default(),
            fit_sigma: true,
            horizon: 1,
            bootstrap: 400,
            seed: 1,
            max_iterations: 500,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get().min(8)),
        }
    }
}

/// The most bootstrap replicates a fit makes: each holds a fitted parameter
/// set, and even this many take hours; a larger request is refused before
/// anything is allocated.
pub const MAX_BOOTSTRAP: usize = 100_000;

impl Settings {
    /// Refuses settings that would allocate or iterate without bound,
    /// before any work: at most [`MAX_BOOTSTRAP`] replicates.
    pub fn check(&self) -> Result<(), OdeError> {
        if self.bootstrap > MAX_BOOTSTRAP {
            return Err(OdeError::invalid(
                "bootstrap",
                self.bootstrap,
                format!("expected at most {MAX_BOOTSTRAP} bootstrap replicates"),
            ));
        }
        Ok(())
    }
}

/// The result of one route on one condition.
#[derive(Clone, Debug, Serialize)]
pub struct Fit {
    /// Route.
    pub route: Route,
    /// Model variant.
    pub model: &'static str,
    /// Swarm size N.
    pub robots: u32,
    /// The fitted rates (held ones at their values).
    pub params: Params,
    /// Per parameter: estimate, interval, status.
    pub estimates: Vec<Estimate>,
    /// Residual sum of squares (fractions of N squared).
    pub ssr: f64,
    /// Observations: transitions (time courses) or runs (final states).
    pub observations: usize,
    /// Root mean squared error per coordinate, fractions of N.
    pub rmse: f64,
    /// Runs used.
    pub runs: usize,
    /// Optimiser iterations (or evaluations for Nelder–Mead).
    pub iterations: usize,
    /// Bootstrap replicates behind the intervals.
    pub bootstrap: usize,
}

impl Fit {
    /// The estimate of `p`.
    pub fn estimate(&self, p: Param) -> Option<&Estimate> {
        self.estimates.iter().find(|e| e.param == p)
    }
}

/// SplitMix64: the bootstrap's generator, specified here so that intervals
/// are the same on every platform.
#[derive(Clone, Debug)]
pub struct SplitMix(pub u64);

impl SplitMix {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in 0..n (n ≥ 1).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n - 1)
    }
}

/// Bootstrap weights: each run's multiplicity when the runs of every ρ_I
/// cell are resampled with replacement within the cell.
fn resample(strata: &[usize], rng: &mut SplitMix) -> Vec<f64> {
    let cells = strata.iter().copied().max().map_or(0, |m| m + 1);
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); cells];
    for (i, &s) in strata.iter().enumerate() {
        members[s].push(i);
    }
    let mut w = vec![0.0; strata.len()];
    for m in &members {
        for _ in 0..m.len() {
            w[m[rng.below(m.len())]] += 1.0;
        }
    }
    w
}

/// Empirical quantile (type 7) of sorted data.
fn quantile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * p;
    let (i, f) = (h.floor() as usize, h - h.floor());
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] + f * (sorted[j] - sorted[i])
}

/// Maps the free parameters' logarithms to model parameters.
#[derive(Clone, Debug)]
struct Space {
    free: Vec<Param>,
    base: Params,
}

impl Space {
    fn params(&self, theta: &[f64]) -> Params {
        let mut p = self.base;
        for (k, &q) in self.free.iter().enumerate() {
            let (lo, hi) = q.bounds();
            q.set(&mut p, theta[k].exp().clamp(lo, hi));
        }
        p
    }
    fn theta(&self, p: &Params) -> Vec<f64> {
        self.free.iter().map(|q| q.get(p).ln()).collect()
    }
    fn clamp(&self, theta: &mut [f64]) {
        for (k, q) in self.free.iter().enumerate() {
            let (lo, hi) = q.bounds();
            theta[k] = theta[k].clamp(lo.ln(), hi.ln());
        }
    }
    fn at_bound(&self, theta: &[f64]) -> Option<Param> {
        self.free.iter().enumerate().find_map(|(k, q)| {
            let (lo, hi) = q.bounds();
            ((theta[k] - lo.ln()).abs() < 1e-3 || (theta[k] - hi.ln()).abs() < 1e-3).then_some(*q)
        })
    }
}

fn model_of(kind: ModelKind, p: Params) -> Model {
    // Parameters are clamped to their (valid) ranges by `Space`.
    Model { kind, params: p }
}

fn start_state(kind: ModelKind, phi: [f64; 2], rho: f64) -> State {
    let m = Model {
        kind,
        params: Params::default(),
    };
    // A sampled state always lies in the simplex; in the two-population
    // model a white share above 1 - ρ is impossible and is clamped.
    let w = match kind {
        ModelKind::Paper => phi[1],
        ModelKind::TwoPopulation => phi[1].min(1.0 - rho),
    };
    m.state_from_phi(phi[0], w, rho)
        .unwrap_or([phi[0], phi[1], 0.0])
}

// ---------------------------------------------------------------------------
// Time courses

/// The transitions of the time-course route, grouped by start state.
struct Transitions {
    /// Per group: ρ and start (Φ_b, Φ_w).
    start: Vec<(f64, [f64; 2])>,
    /// Per group totals: count, Σ end, Σ |end|².
    n: Vec<f64>,
    s1: Vec<[f64; 2]>,
    s2: Vec<f64>,
    /// Per run: (group, count, Σ end) of its transitions.
    per_run: Vec<Vec<(u32, f64, [f64; 2])>>,
    strata: Vec<usize>,
    horizon_s: f64,
}

impl Transitions {
    fn new(data: &Data, horizon: usize) -> Transitions {
        let (_, strata) = data.strata();
        let nf = f64::from(data.robots);
        let mut ids: HashMap<(u64, u16, u16), u32> = HashMap::new();
        let mut t = Transitions {
            start: Vec::new(),
            n: Vec::new(),
            s1: Vec::new(),
            s2: Vec::new(),
            per_run: Vec::with_capacity(data.runs.len()),
            strata,
            horizon_s: horizon as f64 * data.dt,
        };
        let mut ends: Vec<(u32, [u16; 2])> = Vec::new();
        for r in &data.runs {
            ends.clear();
            let at = |j: usize| if j == 0 { [0, 0] } else { r.counts[j - 1] };
            let k = r.counts.len();
            for j in 0..(k + 1).saturating_sub(horizon) {
                let (a, b) = (at(j), at(j + horizon));
                let key = (r.rho.to_bits(), a[0], a[1]);
                let g = *ids.entry(key).or_insert_with(|| {
                    t.start
                        .push((r.rho, [f64::from(a[0]) / nf, f64::from(a[1]) / nf]));
                    t.n.push(0.0);
                    t.s1.push([0.0; 2]);
                    t.s2.push(0.0);
                    (t.start.len() - 1) as u32
                });
                ends.push((g, b));
            }
            ends.sort_unstable_by_key(|e| e.0);
            let mut mine: Vec<(u32, f64, [f64; 2])> = Vec::new();
            for &(g, b) in ends.iter() {
                let y = [f64::from(b[0]) / nf, f64::from(b[1]) / nf];
                let gi = g as usize;
                t.n[gi] += 1.0;
                t.s1[gi][0] += y[0];
                t.s1[gi][1] += y[1];
                t.s2[gi] += y[0] * y[0] + y[1] * y[1];
                match mine.last_mut() {
                    Some(e) if e.0 == g => {
                        e.1 += 1.0;
                        e.2[0] += y[0];
                        e.2[1] += y[1];
                    }
                    _ => mine.push((g, 1.0, y)),
                }
            }
            t.per_run.push(mine);
        }
        t
    }

    fn observations(&self) -> usize {
        self.n.iter().sum::<f64>() as usize
    }

    /// The predicted end state of every group under `p`.
    fn predict(
        &self,
        kind: ModelKind,
        p: Params,
        threads: usize,
        how: How,
    ) -> Result<Vec<[f64; 2]>, OdeError> {
        let m = model_of(kind, p);
        let one = |&(rho, phi): &(f64, [f64; 2])| -> Result<[f64; 2], OdeError> {
            let u = start_state(kind, phi, rho);
            let e = match how {
                How::Euler => {
                    let f = m.rhs(&u, rho);
                    let mut e = u;
                    for i in 0..MAX_DIM {
                        e[i] += self.horizon_s * f[i];
                    }
                    e
                }
                How::Steps(k) => flow_fixed(&m, &u, rho, self.horizon_s, k)?,
            };
            let (b, w) = m.phi(&e);
            Ok([b, w])
        };
        par_map(&self.start, threads, one)
    }

    /// The Rosenbrock steps per horizon for `p`: enough that h |λ| ≤ 0.25
    /// for the fastest eigenvalue λ at the groups' start states (at least
    /// 8, at most 64; the method is L-stable, so a faster transient is
    /// damped, not amplified).
    fn steps_for(&self, kind: ModelKind, p: Params) -> How {
        let m = model_of(kind, p);
        let stride = (self.start.len() / 64).max(1);
        let mut fastest = 0.0f64;
        for &(rho, phi) in self.start.iter().step_by(stride) {
            let u = start_state(kind, phi, rho);
            for e in eigenvalues(&m.jacobian(&u, rho), m.dim()) {
                fastest = fastest.max(e.0.hypot(e.1));
            }
        }
        How::Steps(((self.horizon_s * fastest / 0.25).ceil() as usize).clamp(8, 64))
    }

    fn ssr(&self, pred: &[[f64; 2]]) -> f64 {
        let mut s = 0.0;
        for g in 0..pred.len() {
            let m = pred[g];
            s += self.s2[g] - 2.0 * (m[0] * self.s1[g][0] + m[1] * self.s1[g][1])
                + self.n[g] * (m[0] * m[0] + m[1] * m[1]);
        }
        s.max(0.0)
    }
}

/// Maps `f` over `items` on up to `threads` scoped threads, in order.
fn par_map<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&T) -> Result<R, OdeError> + Sync,
) -> Result<Vec<R>, OdeError> {
    let threads = threads.max(1).min(items.len().max(1));
    if threads == 1 || items.len() < 64 {
        return items.iter().map(&f).collect();
    }
    let chunk = items.len().div_ceil(threads);
    let parts: Vec<Result<Vec<R>, OdeError>> = std::thread::scope(|s| {
        let hs: Vec<_> = items
            .chunks(chunk)
            .map(|c| s.spawn(|| c.iter().map(&f).collect::<Result<Vec<R>, OdeError>>()))
            .collect();
        hs.into_iter()
            .map(|h| match h.join() {
                Ok(r) => r,
                Err(p) => std::panic::resume_unwind(p),
            })
            .collect()
    });
    let mut out = Vec::with_capacity(items.len());
    for p in parts {
        out.extend(p?);
    }
    Ok(out)
}

/// How the time-course route predicts a transition.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum How {
    /// x + T f(x): gradient matching, only to find a starting point.
    Euler,
    /// That many Rosenbrock steps over the horizon.
    Steps(usize),
}

/// Forward-difference step in the logarithm of a parameter.
const FD_STEP: f64 = 1e-4;

/// Levenberg–Marquardt on the grouped residuals; returns θ, the
/// predictions at θ, their derivatives, the SSR and the iterations.
#[allow(clippy::type_complexity)]
fn levenberg_marquardt(
    tr: &Transitions,
    kind: ModelKind,
    space: &Space,
    theta0: Vec<f64>,
    set: &Settings,
    euler: bool,
) -> Result<(Vec<f64>, Vec<[f64; 2]>, Vec<Vec<[f64; 2]>>, f64, usize), OdeError> {
    let p = space.free.len();
    let mut theta = theta0;
    space.clamp(&mut theta);
    // One step count for the whole run, so that the SSR is one smooth
    // function of θ.
    let how = if euler {
        How::Euler
    } else {
        tr.steps_for(kind, space.params(&theta))
    };
    let mut pred = tr.predict(kind, space.params(&theta), set.threads, how)?;
    let mut ssr = tr.ssr(&pred);
    let mut lambda = 1e-3;
    let jac = |theta: &[f64], pred: &[[f64; 2]]| -> Result<Vec<Vec<[f64; 2]>>, OdeError> {
        let mut d = Vec::with_capacity(p);
        for k in 0..p {
            let mut t2 = theta.to_vec();
            t2[k] += FD_STEP;
            let q = tr.predict(kind, space.params(&t2), set.threads, how)?;
            d.push(
                q.iter()
                    .zip(pred)
                    .map(|(a, b)| [(a[0] - b[0]) / FD_STEP, (a[1] - b[1]) / FD_STEP])
                    .collect(),
            );
        }
        Ok(d)
    };
    let mut d = jac(&theta, &pred)?;
    for it in 1..=set.max_iterations {
        // Normal equations A Δ = −g of the grouped problem.
        let mut a = vec![vec![0.0; p]; p];
        let mut g = vec![0.0; p];
        for gi in 0..pred.len() {
            let n = tr.n[gi];
            let r = [
                n * pred[gi][0] - tr.s1[gi][0],
                n * pred[gi][1] - tr.s1[gi][1],
            ];
            for i in 0..p {
                g[i] += d[i][gi][0] * r[0] + d[i][gi][1] * r[1];
                for j in 0..p {
                    a[i][j] += n * (d[i][gi][0] * d[j][gi][0] + d[i][gi][1] * d[j][gi][1]);
                }
            }
        }
        let mut improved = false;
        for _ in 0..12 {
            let mut m = a.clone();
            for i in 0..p {
                m[i][i] += lambda * a[i][i].max(1e-12);
            }
            let Some(step) = solve_dense(m, g.iter().map(|v| -v).collect()) else {
                lambda *= 10.0;
                continue;
            };
            let mut t2: Vec<f64> = theta.iter().zip(&step).map(|(t, s)| t + s).collect();
            space.clamp(&mut t2);
            let q = tr.predict(kind, space.params(&t2), set.threads, how)?;
            let s2 = tr.ssr(&q);
            if s2 <= ssr {
                let moved = t2
                    .iter()
                    .zip(&theta)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                let gain = (ssr - s2) / ssr.max(1e-300);
                theta = t2;
                pred = q;
                ssr = s2;
                lambda = (lambda * 0.3).max(1e-12);
                improved = true;
                if moved < 1e-7 || gain < 1e-12 {
                    let d = jac(&theta, &pred)?;
                    return Ok((theta, pred, d, ssr, it));
                }
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            // No step lowers the SSR: θ is a minimum to working precision.
            return Ok((theta, pred, d, ssr, it));
        }
        d = jac(&theta, &pred)?;
    }
    Err(OdeError::NoConvergence {
        route: Route::TimeCourses.name(),
        why: format!(
            "Levenberg-Marquardt did not converge in {} iterations (raise --max-iterations)",
            set.max_iterations
        ),
    })
}

/// Solves a small dense system by Gaussian elimination with pivoting.
fn solve_dense(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for c in 0..n {
        let piv = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[piv][c].abs() < 1e-300 || !a[piv][c].is_finite() {
            return None;
        }
        a.swap(c, piv);
        b.swap(c, piv);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            for k in c..n {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// One-step bootstrap of the time-course fit: per replicate, the
/// Gauss–Newton step from θ̂ for the resampled runs.
fn bootstrap_courses(
    tr: &Transitions,
    theta: &[f64],
    pred: &[[f64; 2]],
    d: &[Vec<[f64; 2]>],
    set: &Settings,
) -> Vec<Vec<f64>> {
    let p = theta.len();
    let groups = pred.len();
    let mut rng = SplitMix(set.seed ^ 0x7469_6D65);
    let mut out = Vec::with_capacity(set.bootstrap);
    let (mut n, mut s1) = (vec![0.0; groups], vec![[0.0; 2]; groups]);
    for _ in 0..set.bootstrap {
        let w = resample(&tr.strata, &mut rng);
        n.iter_mut().for_each(|v| *v = 0.0);
        s1.iter_mut().for_each(|v| *v = [0.0; 2]);
        for (r, entries) in tr.per_run.iter().enumerate() {
            if w[r] == 0.0 {
                continue;
            }
            for &(g, c, y) in entries {
                let g = g as usize;
                n[g] += w[r] * c;
                s1[g][0] += w[r] * y[0];
                s1[g][1] += w[r] * y[1];
            }
        }
        let mut a = vec![vec![0.0; p]; p];
        let mut g = vec![0.0; p];
        for gi in 0..groups {
            if n[gi] == 0.0 {
                continue;
            }
            let r = [
                n[gi] * pred[gi][0] - s1[gi][0],
                n[gi] * pred[gi][1] - s1[gi][1],
            ];
            for i in 0..p {
                g[i] += d[i][gi][0] * r[0] + d[i][gi][1] * r[1];
                for j in 0..p {
                    a[i][j] += n[gi] * (d[i][gi][0] * d[j][gi][0] + d[i][gi][1] * d[j][gi][1]);
                }
            }
        }
        if let Some(step) = solve_dense(a, g.iter().map(|v| -v).collect()) {
            out.push(theta.iter().zip(&step).map(|(t, s)| t + s).collect());
        }
    }
    out
}

/// Percentile intervals of each coordinate of the replicates (logarithms).
fn intervals(reps: &[Vec<f64>], p: usize) -> Vec<Option<(f64, f64)>> {
    (0..p)
        .map(|k| {
            let mut v: Vec<f64> = reps
                .iter()
                .map(|r| r[k])
                .filter(|x| x.is_finite())
                .collect();
            if v.len() < 10 {
                return None;
            }
            v.sort_by(f64::total_cmp);
            Some((quantile(&v, 0.025), quantile(&v, 0.975)))
        })
        .collect()
}

fn identified(theta: f64, ci: Option<(f64, f64)>) -> bool {
    ci.is_some_and(|(lo, hi)| {
        let w = IDENTIFIED_FACTOR.ln();
        theta - lo < w && hi - theta < w
    })
}

/// Fits the time courses of `data` (conditional least squares, horizon
/// `set.horizon` samples). μ, ε and γ are fitted; σ too when
/// `set.fit_sigma`, and if it then turns out not identifiable it is held at
/// `set.start.sigma` and the others refitted.
pub fn fit_time_courses(data: &Data, set: &Settings) -> Result<Fit, OdeError> {
    set.check()?;
    if !data.has_courses() {
        return Err(OdeError::NoData {
            why: format!(
                "N = {}: no run has a time course (the store keeps final states only); fit the final states instead",
                data.robots
            ),
        });
    }
    if set.horizon == 0 {
        return Err(OdeError::invalid("horizon", 0, "must be >= 1 sample"));
    }
    set.start.validate()?;
    let tr = Transitions::new(data, set.horizon);
    if tr.observations() == 0 {
        return Err(OdeError::NoData {
            why: format!(
                "N = {}: the runs are shorter than the horizon of {} samples",
                data.robots, set.horizon
            ),
        });
    }
    let mut free = vec![Param::Mu, Param::Eps, Param::Gamma];
    if set.fit_sigma {
        free.push(Param::Sigma);
    }
    let mut statuses: HashMap<&'static str, Status> = HashMap::new();
    let mut carry: Option<Params> = None;
    loop {
        let space = Space {
            free: free.clone(),
            base: set.start,
        };
        // Start from the best of a few points: the given start and the
        // paper's panels at ε = 0.01 (the SSR surface has long valleys).
        let mut starts = vec![space.theta(&carry.unwrap_or(set.start))];
        for &(mu, gamma) in &PAPER_PANELS {
            starts.push(space.theta(&Params {
                mu,
                gamma,
                ..set.start
            }));
        }
        // The starts are compared, and the best refined, by gradient
        // matching (x + T f(x), no integration); Levenberg–Marquardt on the
        // integrated predictions goes on from there.
        let mut best: Option<(f64, Vec<f64>)> = None;
        for s in starts {
            let q = tr.predict(set.kind, space.params(&s), set.threads, How::Euler)?;
            let v = tr.ssr(&q);
            if best.as_ref().is_none_or(|b| v < b.0) {
                best = Some((v, s));
            }
        }
        let theta0 = best.map(|b| b.1).unwrap_or_else(|| space.theta(&set.start));
        let t0 = std::time::Instant::now();
        let theta0 = match levenberg_marquardt(&tr, set.kind, &space, theta0.clone(), set, true) {
            Ok(r) if space.at_bound(&r.0).is_none() => r.0,
            _ => theta0,
        };
        let (theta, pred, d, ssr, iterations) =
            levenberg_marquardt(&tr, set.kind, &space, theta0, set, false)?;
        if std::env::var_os("ROOST_FIT_DEBUG").is_some() {
            eprintln!(
                "N={} groups={} obs={} free={} iters={} lm={:.2}s",
                data.robots,
                tr.start.len(),
                tr.observations(),
                free.len(),
                iterations,
                t0.elapsed().as_secs_f64()
            );
        }
        let reps = bootstrap_courses(&tr, &theta, &pred, &d, set);
        let cis = intervals(&reps, theta.len());
        let bound = space.at_bound(&theta);
        // σ that the data do not pin down is held and the rest refitted.
        if let Some(k) = free.iter().position(|&q| q == Param::Sigma) {
            if !identified(theta[k], cis[k]) || bound == Some(Param::Sigma) {
                free.remove(k);
                carry = Some(Params {
                    sigma: set.start.sigma,
                    ..space.params(&theta)
                });
                statuses.insert("sigma", Status::NotIdentifiable);
                continue;
            }
        }
        if let Some(q) = bound {
            return Err(OdeError::NoConvergence {
                route: Route::TimeCourses.name(),
                why: format!(
                    "{} ran to the end of its range {:?}: the time courses do not determine it",
                    q.name(),
                    q.bounds()
                ),
            });
        }
        let params = space.params(&theta);
        let mut estimates = Vec::new();
        for q in [Param::Mu, Param::Eps, Param::Gamma, Param::Sigma] {
            match free.iter().position(|&f| f == q) {
                Some(k) => {
                    let ci = cis[k];
                    estimates.push(Estimate {
                        param: q,
                        value: q.get(&params),
                        lo: ci.map(|c| c.0.exp()),
                        hi: ci.map(|c| c.1.exp()),
                        status: if set.bootstrap == 0 || identified(theta[k], ci) {
                            Status::Fitted
                        } else {
                            Status::NotIdentifiable
                        },
                    });
                }
                None => estimates.push(Estimate {
                    param: q,
                    value: q.get(&params),
                    lo: None,
                    hi: None,
                    status: statuses.get(q.name()).copied().unwrap_or(Status::Fixed),
                }),
            }
        }
        let obs = tr.observations();
        return Ok(Fit {
            route: Route::TimeCourses,
            model: set.kind.name(),
            robots: data.robots,
            params,
            estimates,
            ssr,
            observations: obs,
            rmse: (ssr / (2.0 * obs as f64)).sqrt(),
            runs: data.runs.len(),
            iterations,
            bootstrap: reps.len(),
        });
    }
}

// ---------------------------------------------------------------------------
// Equilibria on a grid (fast, for fitting and distances)

/// Points of the reduction grid of [`stable_states`].
pub const GRID: usize = 1500;

/// The stable equilibria (Φ_b, Φ_w) of `s` at each ρ of `rhos`, found as the
/// sign changes of R(x) − ρ on a grid of [`GRID`] points refined by
/// bisection. Not certified (a pair of roots closer than a grid cell is
/// missed, which only happens within about 10⁻⁶ of a fold): this is the
/// fast search a fit evaluates thousands of times; reported diagrams use
/// the certified one.
pub fn stable_states<S: System>(s: &S, rhos: &[f64]) -> Vec<Vec<[f64; 2]>> {
    let (x0, x1) = s.x_range();
    let xs: Vec<f64> = (0..=GRID)
        .map(|i| x0 + (x1 - x0) * (i as f64 / GRID as f64).powi(2))
        .collect();
    let red: Vec<(f64, bool)> = xs
        .iter()
        .map(|&x| {
            let r = s.reduce(x);
            (
                r.rho,
                r.slack.iter().all(|&v| v >= 0.0) && r.rho.is_finite(),
            )
        })
        .collect();

    let feasible = |x: f64| {
        let r = s.reduce(x);
        r.slack.iter().all(|&v| v >= 0.0) && r.rho.is_finite()
    };
    // A cell with one feasible end: move the other end onto the edge of
    // the physical domain (W = 0 or W = σ), found by bisection, so that a
    // root next to the simplex boundary (the black state at large ρ) is
    // seen.
    let cells: Vec<Option<(f64, f64, f64, f64)>> = (0..GRID)
        .map(|i| {
            let ((ra, oka), (rb, okb)) = (red[i], red[i + 1]);
            let (mut a, mut b) = (xs[i], xs[i + 1]);
            match (oka, okb) {
                (true, true) => Some((a, ra, b, rb)),
                (false, false) => None,
                (true, false) | (false, true) => {
                    let inside_a = oka;
                    for _ in 0..60 {
                        let m = 0.5 * (a + b);
                        if feasible(m) == inside_a {
                            a = m;
                        } else {
                            b = m;
                        }
                    }
                    let edge = if inside_a { a } else { b };
                    let re = s.reduce(edge).rho;
                    if inside_a {
                        Some((xs[i], ra, edge, re))
                    } else {
                        Some((edge, re, xs[i + 1], rb))
                    }
                }
            }
        })
        .collect();
    rhos.iter()
        .map(|&rho| {
            let mut roots: Vec<f64> = Vec::new();
            for c in cells.iter() {
                let Some((a0, ra, b0, rb)) = *c else {
                    continue;
                };
                // Within rounding of ρ counts as a root (the black state
                // at ρ = 1 lies on the boundary W = 0 itself).
                let snap = |r: f64| if (r - rho).abs() < 1e-10 { rho } else { r };
                let (ra, rb) = (snap(ra), snap(rb));
                if (ra - rho) * (rb - rho) > 0.0 || ra == rb {
                    continue;
                }
                let (mut a, mut b) = (a0, b0);
                let fa = ra - rho;
                for _ in 0..60 {
                    let m = 0.5 * (a + b);
                    let fm = s.reduce(m).rho - rho;
                    if (fm < 0.0) == (fa < 0.0) {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                let x = if ra == rho {
                    a0
                } else if rb == rho {
                    b0
                } else {
                    0.5 * (a + b)
                };
                // A root on a grid point is met by both of its cells.
                if !roots.iter().any(|&r| (r - x).abs() < 1e-12) {
                    roots.push(x);
                }
            }
            let mut out = Vec::new();
            for x in roots {
                let u = s.state_at(x, rho);
                let j = s.jacobian(&u, rho);
                let ev = eigenvalues(&j, s.dim());
                if ev.iter().all(|e| e.0 < 0.0) {
                    let (pb, pw) = s.phi(&u);
                    out.push([pb, pw]);
                }
            }
            out.sort_by(|p, q| p[0].total_cmp(&q[0]));
            out
        })
        .collect()
}

// ---------------------------------------------------------------------------
// Final states

struct Finals {
    rhos: Vec<f64>,
    /// Per run: stratum and final (Φ_b, Φ_w).
    runs: Vec<(usize, [f64; 2])>,
    strata: Vec<usize>,
}

impl Finals {
    fn new(data: &Data) -> Finals {
        let (rhos, strata) = data.strata();
        let nf = f64::from(data.robots);
        let runs = data
            .runs
            .iter()
            .zip(&strata)
            .map(|(r, &s)| (s, [f64::from(r.last[0]) / nf, f64::from(r.last[1]) / nf]))
            .collect();
        Finals { rhos, runs, strata }
    }

    fn ssr(&self, kind: ModelKind, p: Params, w: Option<&[f64]>) -> f64 {
        let st = stable_states(&model_of(kind, p), &self.rhos);
        let mut s = 0.0;
        for (i, &(c, y)) in self.runs.iter().enumerate() {
            let wi = w.map_or(1.0, |w| w[i]);
            if wi == 0.0 {
                continue;
            }
            let d = st[c]
                .iter()
                .map(|e| (e[0] - y[0]).powi(2) + (e[1] - y[1]).powi(2))
                .fold(f64::INFINITY, f64::min);
            s += wi * if d.is_finite() { d } else { 2.0 };
        }
        s
    }
}

/// Nelder–Mead on `f`; returns the best point, its value and the
/// evaluations, or `None` if the simplex did not shrink below `tol` in
/// `max_evals` evaluations.
fn nelder_mead(
    f: &dyn Fn(&[f64]) -> f64,
    x0: &[f64],
    step: f64,
    tol: f64,
    max_evals: usize,
) -> Option<(Vec<f64>, f64, usize)> {
    let n = x0.len();
    let mut pts: Vec<Vec<f64>> = vec![x0.to_vec()];
    for i in 0..n {
        let mut p = x0.to_vec();
        p[i] += step;
        pts.push(p);
    }
    let mut vals: Vec<f64> = pts.iter().map(|p| f(p)).collect();
    let mut evals = n + 1;
    while evals < max_evals {
        let mut idx: Vec<usize> = (0..=n).collect();
        idx.sort_by(|&a, &b| vals[a].total_cmp(&vals[b]));
        pts = idx.iter().map(|&i| pts[i].clone()).collect();
        vals = idx.iter().map(|&i| vals[i]).collect();
        let size = pts[1..]
            .iter()
            .flat_map(|p| p.iter().zip(&pts[0]).map(|(a, b)| (a - b).abs()))
            .fold(0.0f64, f64::max);
        if size < tol {
            return Some((pts[0].clone(), vals[0], evals));
        }
        let c: Vec<f64> = (0..n)
            .map(|k| pts[..n].iter().map(|p| p[k]).sum::<f64>() / n as f64)
            .collect();
        let along = |t: f64| -> Vec<f64> {
            c.iter()
                .zip(&pts[n])
                .map(|(ci, wi)| ci + t * (wi - ci))
                .collect()
        };
        let xr = along(-1.0);
        let fr = f(&xr);
        evals += 1;
        if fr < vals[0] {
            let xe = along(-2.0);
            let fe = f(&xe);
            evals += 1;
            if fe < fr {
                pts[n] = xe;
                vals[n] = fe;
            } else {
                pts[n] = xr;
                vals[n] = fr;
            }
        } else if fr < vals[n - 1] {
            pts[n] = xr;
            vals[n] = fr;
        } else {
            let xc = if fr < vals[n] {
                along(-0.5)
            } else {
                along(0.5)
            };
            let fc = f(&xc);
            evals += 1;
            if fc < vals[n].min(fr) {
                pts[n] = xc;
                vals[n] = fc;
            } else {
                for i in 1..=n {
                    let p: Vec<f64> = pts[i]
                        .iter()
                        .zip(&pts[0])
                        .map(|(a, b)| b + 0.5 * (a - b))
                        .collect();
                    vals[i] = f(&p);
                    pts[i] = p;
                    evals += 1;
                }
            }
        }
    }
    None
}

/// Fits the final states of `data`: μ/ε and γ (σ held at `set.start.sigma`,
/// ε at `set.start.eps`, so μ is read at that ε).
pub fn fit_final_states(data: &Data, set: &Settings) -> Result<Fit, OdeError> {
    set.check()?;
    if data.runs.is_empty() {
        return Err(OdeError::NoData {
            why: format!("N = {}: no runs", data.robots),
        });
    }
    set.start.validate()?;
    let fin = Finals::new(data);
    let space = Space {
        free: vec![Param::Mu, Param::Gamma],
        base: set.start,
    };
    let kind = set.kind;
    let objective = |t: &[f64], w: Option<&[f64]>| {
        let mut t = t.to_vec();
        space.clamp(&mut t);
        fin.ssr(kind, space.params(&t), w)
    };
    let max_evals = 20 * set.max_iterations.max(1);
    let f = |t: &[f64]| objective(t, None);
    // Several starts: the given one and the paper's six panels (at the
    // given ε, so in μ/ε).
    let mut starts = vec![space.theta(&set.start)];
    for &(mu, gamma) in &PAPER_PANELS {
        let p = Params {
            mu: mu / 0.01 * set.start.eps,
            gamma,
            ..set.start
        };
        starts.push(space.theta(&p));
    }
    let mut best: Option<(Vec<f64>, f64, usize)> = None;
    let mut evals = 0;
    for s in &starts {
        let Some((x, v, e)) = nelder_mead(&f, s, 0.5, 1e-4, max_evals) else {
            return Err(OdeError::NoConvergence {
                route: Route::FinalStates.name(),
                why: format!(
                    "Nelder-Mead did not converge in {max_evals} evaluations (raise --max-iterations)"
                ),
            });
        };
        evals += e;
        if best.as_ref().is_none_or(|b| v < b.1) {
            best = Some((x, v, e));
        }
    }
    let (mut theta, ssr, _) = best.expect("at least one start");
    space.clamp(&mut theta);
    if let Some(q) = space.at_bound(&theta) {
        return Err(OdeError::NoConvergence {
            route: Route::FinalStates.name(),
            why: format!(
                "{} ran to the end of its range {:?}: the final states do not determine it",
                q.name(),
                q.bounds()
            ),
        });
    }
    let mut rng = SplitMix(set.seed ^ 0x6669_6E61);
    let mut reps = Vec::new();
    for _ in 0..set.bootstrap {
        let w = resample(&fin.strata, &mut rng);
        let g = |t: &[f64]| objective(t, Some(&w));
        if let Some((x, _, _)) = nelder_mead(&g, &theta, 0.2, 1e-3, max_evals) {
            reps.push(x);
        }
    }
    let cis = intervals(&reps, 2);
    let params = space.params(&theta);
    let est = |q: Param, k: Option<usize>| match k {
        Some(k) => Estimate {
            param: q,
            value: q.get(&params),
            lo: cis[k].map(|c| c.0.exp()),
            hi: cis[k].map(|c| c.1.exp()),
            status: if set.bootstrap == 0 || identified(theta[k], cis[k]) {
                Status::Fitted
            } else {
                Status::NotIdentifiable
            },
        },
        None => Estimate {
            param: q,
            value: q.get(&params),
            lo: None,
            hi: None,
            status: Status::Fixed,
        },
    };
    Ok(Fit {
        route: Route::FinalStates,
        model: kind.name(),
        robots: data.robots,
        params,
        estimates: vec![
            est(Param::Mu, Some(0)),
            est(Param::Eps, None),
            est(Param::Gamma, Some(1)),
            est(Param::Sigma, None),
        ],
        ssr,
        observations: fin.runs.len(),
        rmse: (ssr / (2.0 * fin.runs.len() as f64)).sqrt(),
        runs: fin.runs.len(),
        iterations: evals,
        bootstrap: reps.len(),
    })
}

// ---------------------------------------------------------------------------
// Distances to the paper's panels

/// How far a fit lies from one of the paper's six panels.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct PanelDistance {
    /// The panel's μ, s⁻¹.
    pub mu: f64,
    /// The panel's γ.
    pub gamma: f64,
    /// √((log₁₀ μ − log₁₀ μ_p)² + (log₁₀ γ − log₁₀ γ_p)²): decades in the
    /// (μ, γ) plane.
    pub log_distance: f64,
    /// Mean over ρ_I ∈ {0, 0.01, …, 1} of the Hausdorff distance between
    /// the sets of stable Φ_b of the fit and of the panel (ε = 0.01, σ = 2).
    pub diagram_distance: f64,
}

/// The distance of `p` (fitted with `kind`) to each of the paper's panels,
/// in the order of [`PAPER_PANELS`].
pub fn panel_distances(kind: ModelKind, p: &Params) -> Vec<PanelDistance> {
    let rhos: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
    let mine = stable_states(&model_of(kind, *p), &rhos);
    PAPER_PANELS
        .iter()
        .map(|&(mu, gamma)| {
            let q = Params {
                mu,
                gamma,
                ..Params::default()
            };
            let theirs = stable_states(&model_of(kind, q), &rhos);
            let mut sum = 0.0;
            for (a, b) in mine.iter().zip(&theirs) {
                sum += hausdorff(a, b);
            }
            PanelDistance {
                mu,
                gamma,
                log_distance: ((p.mu.log10() - mu.log10()).powi(2)
                    + (p.gamma.log10() - gamma.log10()).powi(2))
                .sqrt(),
                diagram_distance: sum / rhos.len() as f64,
            }
        })
        .collect()
}

fn hausdorff(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    if a.is_empty() && b.is_empty() {
        return 0.0;
    }
    if a.is_empty() || b.is_empty() {
        return 1.0;
    }
    let one = |x: &[[f64; 2]], y: &[[f64; 2]]| {
        x.iter()
            .map(|p| {
                y.iter()
                    .map(|q| (p[0] - q[0]).abs())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0f64, f64::max)
    };
    one(a, b).max(one(b, a))
}

/// The index in [`PAPER_PANELS`] of the nearest panel by `key`.
pub fn nearest(d: &[PanelDistance], key: impl Fn(&PanelDistance) -> f64) -> usize {
    (0..d.len())
        .min_by(|&i, &j| key(&d[i]).total_cmp(&key(&d[j])))
        .unwrap_or(0)
}

// ---------------------------------------------------------------------------
// Predictions compared with simulation

/// A model's time course from a start, sampled every `dt` seconds up to
/// `t_end`: (t, Φ_b, Φ_w).
pub fn course<S: System>(
    s: &S,
    start: State,
    rho: f64,
    dt: f64,
    t_end: f64,
) -> Result<Vec<[f64; 3]>, OdeError> {
    let tol = Tolerances::default();
    let mut u = start;
    let (b, w) = s.phi(&u);
    let mut out = vec![[0.0, b, w]];
    let steps = (t_end / dt).round().max(1.0) as usize;
    for k in 1..=steps {
        u = flow(s, &u, rho, dt, &tol)?;
        let (b, w) = s.phi(&u);
        out.push([k as f64 * dt, b, w]);
    }
    Ok(out)
}

/// The first time the largest aggregate of a course exceeds `share`, s.
pub fn first_over(course: &[[f64; 3]], share: f64) -> Option<f64> {
    course.iter().find(|p| p[1].max(p[2]) > share).map(|p| p[0])
}

/// Unused state entries are zero; a helper for callers building states.
pub fn state2(b: f64, w: f64) -> State {
    let mut u = [0.0; MAX_DIM];
    u[0] = b;
    u[1] = w;
    u
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Synthetic data made by the ODE itself with noise: each sample is the
    /// ODE's flow over one sampling period from the previous sample, plus
    /// Gaussian noise, rounded to counts.
    fn synthetic(
        p: Params,
        robots: u32,
        runs_per_rho: usize,
        samples: usize,
        noise: f64,
        seed: u64,
    ) -> Data {
        let m = Model::new(ModelKind::Paper, p).unwrap();
        let mut rng = SplitMix(seed);
        let mut gauss = move || {
            let (u, v) = (rng.unit().max(1e-300), rng.unit());
            (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
        };
        let nf = f64::from(robots);
        let dt = 10.0;
        let tol = Tolerances::default();
        let mut runs = Vec::new();
        for k in 0..=10 {
            let rho = k as f64 / 10.0;
            for _ in 0..runs_per_rho {
                let mut u = [0.0; MAX_DIM];
                let mut counts = Vec::new();
                for _ in 0..samples {
                    let e = flow(&m, &u, rho, dt, &tol).unwrap();
                    let mut b = (e[0] + noise * gauss()).clamp(0.0, 1.0);
                    let mut w = (e[1] + noise * gauss()).clamp(0.0, 1.0);
                    if b + w > 1.0 {
                        let s = b + w;
                        b /= s;
                        w /= s;
                    }
                    let c = [(b * nf).round() as u16, (w * nf).round() as u16];
                    let c = [c[0], c[1].min(robots as u16 - c[0])];
                    counts.push(c);
                    u = [f64::from(c[0]) / nf, f64::from(c[1]) / nf, 0.0];
                }
                let last = *counts.last().unwrap();
                runs.push(Run { rho, counts, last });
            }
        }
        Data { robots, dt, runs }
    }

    #[test]
    fn time_courses_recover_known_rates_within_their_intervals() {
        let truth = Params {
            mu: 0.02,
            eps: 0.05,
            gamma: 300.0,
            sigma: 2.0,
        };
        let data = synthetic(truth, 100, 6, 120, 0.01, 3);
        let set = Settings {
            start: Params::default(),
            fit_sigma: false,
            bootstrap: 300,
            ..Settings::default()
        };
        let fit = fit_time_courses(&data, &set).unwrap();
        for q in [Param::Mu, Param::Eps, Param::Gamma] {
            let e = fit.estimate(q).unwrap();
            let (lo, hi) = (e.lo.unwrap(), e.hi.unwrap());
            let t = q.get(&truth);
            assert!(
                lo <= t && t <= hi,
                "{q:?}: {t} not in [{lo}, {hi}] ({})",
                e.value
            );
            assert!(hi / lo < 3.0, "{q:?}: interval [{lo}, {hi}] too wide");
            assert_eq!(e.status, Status::Fitted);
        }
    }

    #[test]
    fn intervals_shrink_with_more_runs() {
        let truth = Params {
            mu: 0.02,
            eps: 0.05,
            gamma: 300.0,
            sigma: 2.0,
        };
        let set = Settings {
            fit_sigma: false,
            bootstrap: 200,
            ..Settings::default()
        };
        let width = |runs: usize| {
            let fit = fit_time_courses(&synthetic(truth, 100, runs, 60, 0.01, 21), &set).unwrap();
            [Param::Mu, Param::Eps, Param::Gamma].map(|q| {
                let e = fit.estimate(q).unwrap();
                (e.hi.unwrap() / e.lo.unwrap()).ln()
            })
        };
        // Runs are resampled within their ρ_I cell, so one run per cell
        // gives no interval at all and two give one too narrow (the
        // bootstrap variance is (n − 1)/n of the true one); from four on,
        // four times the runs halve the width (1/√4; measured 0.50–0.57).
        assert_eq!(width(1), [0.0; 3]);
        let (few, many) = (width(4), width(16));
        for i in 0..3 {
            assert!(
                many[i] < 0.7 * few[i] && many[i] > 0.3 * few[i],
                "parameter {i}: 4 runs -> {}, 16 runs -> {}",
                few[i],
                many[i]
            );
        }
    }

    #[test]
    fn stable_states_on_the_grid_agree_with_the_certified_search() {
        use crate::equilibria::{equilibria, Stability};
        for (mu, gamma) in PAPER_PANELS {
            let m = Model::new(
                ModelKind::Paper,
                Params {
                    mu,
                    gamma,
                    ..Params::default()
                },
            )
            .unwrap();
            let rhos = [0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 1.0];
            let fast = stable_states(&m, &rhos);
            for (k, &rho) in rhos.iter().enumerate() {
                let exact: Vec<_> = equilibria(&m, rho)
                    .into_iter()
                    .filter(|e| e.stability == Stability::Stable)
                    .collect();
                assert_eq!(fast[k].len(), exact.len(), "{mu} {gamma} rho={rho}");
                for (a, e) in fast[k].iter().zip(&exact) {
                    assert!((a[0] - e.phi_b).abs() < 1e-9 && (a[1] - e.phi_w).abs() < 1e-9);
                }
            }
        }
    }

    #[test]
    fn panel_distance_is_zero_at_the_panel() {
        let p = Params {
            mu: 1.5,
            gamma: 50.0,
            ..Params::default()
        };
        let d = panel_distances(ModelKind::Paper, &p);
        let i = nearest(&d, |x| x.log_distance);
        assert_eq!(PAPER_PANELS[i], (1.5, 50.0));
        assert!(d[i].log_distance < 1e-12 && d[i].diagram_distance < 1e-12);
        assert_eq!(nearest(&d, |x| x.diagram_distance), i);
    }

    #[test]
    fn final_states_recover_the_ratio_and_gamma() {
        // Final states at the stable equilibria of a known model, split
        // between the branches where it is bistable, plus a little noise.
        let truth = Params {
            mu: 0.001,
            eps: 0.01,
            gamma: 1667.0,
            sigma: 2.0,
        };
        let m = Model::new(ModelKind::Paper, truth).unwrap();
        let rhos: Vec<f64> = (0..=10).map(|k| k as f64 / 10.0).collect();
        let st = stable_states(&m, &rhos);
        let mut rng = SplitMix(9);
        let mut runs = Vec::new();
        for (k, &rho) in rhos.iter().enumerate() {
            for i in 0..20 {
                let e = st[k][i % st[k].len()];
                let jig = |v: f64, r: &mut SplitMix| {
                    ((v + 0.01 * (r.unit() - 0.5)) * 100.0)
                        .round()
                        .clamp(0.0, 100.0) as u16
                };
                let last = [jig(e[0], &mut rng), jig(e[1], &mut rng)];
                runs.push(Run {
                    rho,
                    counts: vec![],
                    last,
                });
            }
        }
        let data = Data {
            robots: 100,
            dt: 10.0,
            runs,
        };
        let set = Settings {
            bootstrap: 50,
            ..Settings::default()
        };
        let fit = fit_final_states(&data, &set).unwrap();
        let mu = fit.estimate(Param::Mu).unwrap();
        let g = fit.estimate(Param::Gamma).unwrap();
        assert!((mu.value / 0.001 - 1.0).abs() < 0.3, "{mu:?}");
        assert!((g.value / 1667.0 - 1.0).abs() < 0.3, "{g:?}");
        assert!(mu.lo.unwrap() <= 0.001 && 0.001 <= mu.hi.unwrap(), "{mu:?}");
        assert!(g.lo.unwrap() <= 1667.0 && 1667.0 <= g.hi.unwrap(), "{g:?}");
        // No time courses: the time-course route says so.
        assert!(matches!(
            fit_time_courses(&data, &set),
            Err(OdeError::NoData { .. })
        ));
    }

    #[test]
    fn an_iteration_limit_too_small_is_reported_as_non_convergence() {
        let truth = Params {
            mu: 0.02,
            eps: 0.05,
            gamma: 300.0,
            sigma: 2.0,
        };
        let data = synthetic(truth, 50, 2, 40, 0.01, 5);
        let set = Settings {
            max_iterations: 1,
            fit_sigma: false,
            bootstrap: 0,
            ..Settings::default()
        };
        let e = fit_time_courses(&data, &set).unwrap_err();
        assert!(matches!(e, OdeError::NoConvergence { .. }), "{e}");
    }
}
