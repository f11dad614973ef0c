//! Pseudo-arclength continuation of equilibrium branches in ρ, with fold
//! (saddle-node) detection and refinement.
//!
//! The unknowns are z = (u, ρ). From an equilibrium z₀ with unit tangent t₀
//! (the kernel of [J | ∂f/∂ρ]), the predictor z₀ + h t₀ is corrected by Newton
//! on { f(z) = 0, t₀·(z − z₀) = h }, which stays regular through folds where
//! J alone is singular. The step h adapts: halved when Newton struggles or the
//! tangent turns by more than [`Settings::max_turn`], grown after easy steps,
//! never above [`Settings::h_max`] (the safeguard against stepping over a
//! pair of close folds; see docs/ODE.md §5). A fold is where the ρ-component
//! of the tangent changes sign; it is refined by Newton on the extended
//! system { f(u, ρ) = 0, det J(u, ρ) = 0 }.

use crate::equilibria::{classify, Stability};
use crate::linalg::{det, solve, N};
use crate::model::{State, System, MAX_DIM};

/// Step-size controls, in units of arclength in (state, ρ) space.
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    /// First step. Default 0.002.
    pub h0: f64,
    /// Smallest step before giving up. Default 1e-9.
    pub h_min: f64,
    /// Largest step. Default 0.01.
    pub h_max: f64,
    /// Largest angle between successive tangents, radians. Default 0.1.
    pub max_turn: f64,
    /// Steps before giving up on a branch. Default 20,000.
    pub max_steps: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            h0: 0.002,
            h_min: 1e-9,
            h_max: 0.01,
            max_turn: 0.1,
            max_steps: 20_000,
        }
    }
}

/// A point on a branch.
#[derive(Clone, Debug)]
pub struct Point {
    /// Proportion of informed robots.
    pub rho: f64,
    /// State at that ρ.
    pub state: State,
    /// Linear stability.
    pub stability: Stability,
}

/// A refined saddle-node point.
#[derive(Clone, Debug)]
pub struct Fold {
    /// Critical ρ.
    pub rho: f64,
    /// State at the fold.
    pub state: State,
}

/// How a traced branch ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// Left the ρ window through its lower end.
    RhoMin,
    /// Left the ρ window through its upper end.
    RhoMax,
    /// Came back to its starting point (an isola or closed loop).
    Closed,
    /// The step size collapsed or the step budget ran out.
    Failed,
}

/// A traced branch: points in order of arclength, the folds on it, and how
/// it ended.
#[derive(Clone, Debug)]
pub struct Branch {
    /// Points, folds included at their refined positions.
    pub points: Vec<Point>,
    /// Folds in the order met.
    pub folds: Vec<Fold>,
    /// Why tracing stopped.
    pub end: End,
}

type Z = [f64; N];

fn pack(u: &State, rho: f64, n: usize) -> Z {
    let mut z = [0.0; N];
    z[..n].copy_from_slice(&u[..n]);
    z[n] = rho;
    z
}

fn unpack(z: &Z, n: usize) -> (State, f64) {
    let mut u = [0.0; MAX_DIM];
    u[..n].copy_from_slice(&z[..n]);
    (u, z[n])
}

fn dot(a: &Z, b: &Z, m: usize) -> f64 {
    (0..m).map(|i| a[i] * b[i]).sum()
}

fn norm(a: &Z, m: usize) -> f64 {
    dot(a, a, m).sqrt()
}

/// The bordered matrix [[J, f_ρ], [row]].
fn bordered<S: System>(s: &S, z: &Z, row: &Z) -> [[f64; N]; N] {
    let n = s.dim();
    let (u, rho) = unpack(z, n);
    let j = s.jacobian(&u, rho);
    let fr = s.d_rho(&u, rho);
    let mut a = [[0.0; N]; N];
    for r in 0..n {
        a[r][..n].copy_from_slice(&j[r][..n]);
        a[r][n] = fr[r];
    }
    a[n][..=n].copy_from_slice(&row[..=n]);
    a
}

/// Unit tangent at z, oriented to have a positive product with `prev`.
fn tangent<S: System>(s: &S, z: &Z, prev: &Z) -> Option<Z> {
    let n = s.dim();
    let mut rhs = [0.0; N];
    rhs[n] = 1.0;
    let mut t = solve(bordered(s, z, prev), rhs, n + 1)?;
    let l = norm(&t, n + 1);
    for v in t.iter_mut().take(n + 1) {
        *v /= l;
    }
    if dot(&t, prev, n + 1) < 0.0 {
        for v in t.iter_mut().take(n + 1) {
            *v = -*v;
        }
    }
    Some(t)
}

/// Newton on { f(z) = 0, t·(z − z0) = h } from the predictor. Returns the
/// corrected point and the number of iterations.
fn correct<S: System>(s: &S, z0: &Z, t: &Z, h: f64) -> Option<(Z, usize)> {
    let n = s.dim();
    let mut z = [0.0; N];
    for i in 0..=n {
        z[i] = z0[i] + h * t[i];
    }
    for it in 1..=8 {
        let (u, rho) = unpack(&z, n);
        let f = s.rhs(&u, rho);
        let mut rhs = [0.0; N];
        for r in 0..n {
            rhs[r] = -f[r];
        }
        let mut dz0 = [0.0; N];
        for i in 0..=n {
            dz0[i] = z[i] - z0[i];
        }
        rhs[n] = -(dot(t, &dz0, n + 1) - h);
        let dz = solve(bordered(s, &z, t), rhs, n + 1)?;
        for i in 0..=n {
            z[i] += dz[i];
        }
        if !z.iter().all(|v| v.is_finite()) {
            return None;
        }
        if norm(&dz, n + 1) < 1e-13 {
            return Some((z, it));
        }
    }
    None
}

/// Newton on the extended system { f(u, ρ) = 0, det J(u, ρ) = 0 } from a
/// guess near a fold. The gradient of det J is taken by central differences
/// of the analytic Jacobian: that only slows Newton's convergence, the
/// solution is the exact zero of the residuals.
pub fn refine_fold<S: System>(s: &S, guess: &State, rho: f64) -> Option<Fold> {
    let n = s.dim();
    let mut z = pack(guess, rho, n);
    let detj = |z: &Z| {
        let (u, r) = unpack(z, n);
        det(&s.jacobian(&u, r), n)
    };
    for _ in 0..40 {
        let (u, r) = unpack(&z, n);
        let f = s.rhs(&u, r);
        let j = s.jacobian(&u, r);
        let fr = s.d_rho(&u, r);
        let mut a = [[0.0; N]; N];
        let mut rhs = [0.0; N];
        for i in 0..n {
            a[i][..n].copy_from_slice(&j[i][..n]);
            a[i][n] = fr[i];
            rhs[i] = -f[i];
        }
        for c in 0..=n {
            let h = 1e-7 * (1.0 + z[c].abs());
            let (mut zp, mut zm) = (z, z);
            zp[c] += h;
            zm[c] -= h;
            a[n][c] = (detj(&zp) - detj(&zm)) / (2.0 * h);
        }
        rhs[n] = -detj(&z);
        let dz = solve(a, rhs, n + 1)?;
        for i in 0..=n {
            z[i] += dz[i];
        }
        if !z.iter().all(|v| v.is_finite()) {
            return None;
        }
        if dz[n].abs() < 1e-14 && norm(&dz, n) < 1e-13 {
            let (state, rho) = unpack(&z, n);
            return Some(Fold { rho, state });
        }
    }
    None
}

/// Newton for f(u, ρ) = 0 at fixed ρ (used to end a branch exactly on the
/// window's edge).
fn solve_at_rho<S: System>(s: &S, guess: &State, rho: f64) -> Option<State> {
    let n = s.dim();
    let mut u = *guess;
    for _ in 0..50 {
        let f = s.rhs(&u, rho);
        let j = s.jacobian(&u, rho);
        let mut a = [[0.0; N]; N];
        let mut b = [0.0; N];
        for r in 0..n {
            a[r][..n].copy_from_slice(&j[r][..n]);
            b[r] = -f[r];
        }
        let du = solve(a, b, n)?;
        let mut step = 0.0f64;
        for i in 0..n {
            u[i] += du[i];
            step = step.max(du[i].abs());
        }
        if step < 1e-14 {
            return Some(u);
        }
    }
    None
}

fn point<S: System>(s: &S, z: &Z) -> Point {
    let (state, rho) = unpack(z, s.dim());
    let (_, stability) = classify(s, &state, rho);
    Point {
        rho,
        state,
        stability,
    }
}

/// Traces the branch through the equilibrium `start` at `rho0`, leaving in
/// the direction in which ρ grows if `dir > 0` (shrinks otherwise), until it
/// leaves the window [lo, hi], closes, or fails.
pub fn trace<S: System>(
    s: &S,
    start: &State,
    rho0: f64,
    dir: f64,
    (lo, hi): (f64, f64),
    set: &Settings,
) -> Branch {
    let n = s.dim();
    let m = n + 1;
    let z_start = pack(start, rho0, n);
    let mut prev = [0.0; N];
    prev[n] = dir.signum();
    let mut z = z_start;
    let mut points = vec![point(s, &z)];
    let mut folds = Vec::new();
    let Some(mut t) = tangent(s, &z, &prev) else {
        return Branch {
            points,
            folds,
            end: End::Failed,
        };
    };
    let mut h = set.h0;
    let mut travelled = 0.0;
    let cos_max = set.max_turn.cos();
    for _ in 0..set.max_steps {
        let step = correct(s, &z, &t, h).and_then(|(z1, it)| {
            let t1 = tangent(s, &z1, &t)?;
            (dot(&t, &t1, m) >= cos_max).then_some((z1, t1, it))
        });
        let Some((z1, t1, it)) = step else {
            h *= 0.5;
            if h < set.h_min {
                break;
            }
            continue;
        };
        if t[n] * t1[n] < 0.0 {
            // The ρ-component of the tangent changed sign: a fold lies
            // between z and z1. Start Newton where it vanishes linearly.
            let w = t[n] / (t[n] - t1[n]);
            let mut g = [0.0; N];
            for i in 0..m {
                g[i] = z[i] + w * (z1[i] - z[i]);
            }
            let (gu, gr) = unpack(&g, n);
            if let Some(f) = refine_fold(s, &gu, gr) {
                let fz = pack(&f.state, f.rho, n);
                let mut d = [0.0; N];
                for i in 0..m {
                    d[i] = fz[i] - g[i];
                }
                // Accept only a fold near the step; else keep the guess's
                // position (never observed, but never drop a fold).
                if norm(&d, m) < 2.0 * h {
                    points.push(point(s, &fz));
                    folds.push(f);
                } else {
                    folds.push(Fold { rho: gr, state: gu });
                }
            } else {
                folds.push(Fold { rho: gr, state: gu });
            }
        }
        // Leaving the window: end exactly on its edge.
        if z1[n] > hi || z1[n] < lo {
            let edge = if z1[n] > hi { hi } else { lo };
            let w = (edge - z[n]) / (z1[n] - z[n]);
            let mut g = [0.0; N];
            for i in 0..m {
                g[i] = z[i] + w * (z1[i] - z[i]);
            }
            let (gu, _) = unpack(&g, n);
            let u = solve_at_rho(s, &gu, edge).unwrap_or(gu);
            points.push(point(s, &pack(&u, edge, n)));
            let end = if edge == hi { End::RhoMax } else { End::RhoMin };
            return Branch { points, folds, end };
        }
        let mut d = [0.0; N];
        for i in 0..m {
            d[i] = z1[i] - z_start[i];
        }
        travelled += h;
        points.push(point(s, &z1));
        if travelled > 4.0 * set.h_max && norm(&d, m) < 0.5 * h {
            return Branch {
                points,
                folds,
                end: End::Closed,
            };
        }
        z = z1;
        t = t1;
        if it <= 3 {
            h = (h * 1.5).min(set.h_max);
        }
    }
    Branch {
        points,
        folds,
        end: End::Failed,
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::num::Scalar;

    /// A synthetic system with known folds: u₀′ = p(u₀) − ρ, u₁′ = u₀/2 − u₁,
    /// where p(x) = ρ₀ − (δ/4)(t³ − 3t), t = (x − x₀)/w. p has a minimum
    /// ρ₀ − δ/2 at x₀ − w and a maximum ρ₀ + δ/2 at x₀ + w: two folds δ apart.
    pub struct TwoFolds {
        pub rho0: f64,
        pub delta: f64,
        pub x0: f64,
        pub w: f64,
    }

    impl TwoFolds {
        fn p<T: Scalar>(&self, x: T) -> T {
            let t = (x - T::cst(self.x0)) / T::cst(self.w);
            T::cst(self.rho0) - T::cst(self.delta / 4.0) * (t * t * t - T::cst(3.0) * t)
        }
        fn dp(&self, x: f64) -> f64 {
            let t = (x - self.x0) / self.w;
            -(self.delta / 4.0) * (3.0 * t * t - 3.0) / self.w
        }
    }

    impl System for TwoFolds {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, u: &State, rho: f64) -> State {
            [self.p(u[0]) - rho, 0.5 * u[0] - u[1], 0.0]
        }
        fn jacobian(&self, u: &State, _rho: f64) -> [[f64; 3]; 3] {
            [[self.dp(u[0]), 0.0, 0.0], [0.5, -1.0, 0.0], [0.0; 3]]
        }
        fn d_rho(&self, _u: &State, _rho: f64) -> State {
            [-1.0, 0.0, 0.0]
        }
        fn x_range(&self) -> (f64, f64) {
            (0.0, 1.0)
        }
        fn reduce<T: Scalar>(&self, x: T) -> crate::model::Reduction<T> {
            crate::model::Reduction {
                rho: self.p(x),
                slack: [T::cst(1.0), T::cst(1.0)],
            }
        }
        fn state_at(&self, x: f64, _rho: f64) -> State {
            [x, 0.5 * x, 0.0]
        }
        fn phi(&self, u: &State) -> (f64, f64) {
            (u[0], u[1])
        }
    }

    #[test]
    fn two_folds_half_a_hundredth_apart_near_both_ends_are_found() {
        let s = TwoFolds {
            rho0: 0.5,
            delta: 0.005,
            x0: 0.5,
            w: 0.1,
        };
        // Window ends 0.0075 from each fold.
        let (lo, hi) = (0.49, 0.51);
        let eq = crate::equilibria::equilibria(&s, lo);
        assert_eq!(eq.len(), 1);
        let mut u = [0.0; 3];
        u[..2].copy_from_slice(&eq[0].state);
        let b = trace(&s, &u, lo, 1.0, (lo, hi), &Settings::default());
        assert_eq!(b.end, End::RhoMax);
        assert_eq!(b.folds.len(), 2, "{:?}", b.folds);
        let want = [(0.5025, 0.6), (0.4975, 0.4)];
        for (f, (r, x)) in b.folds.iter().zip(want) {
            assert!((f.rho - r).abs() < 1e-9, "{f:?}");
            assert!((f.state[0] - x).abs() < 1e-6, "{f:?}");
        }
        // The middle piece between the folds is the unstable one.
        for p in &b.points {
            let x = p.state[0];
            if (x - 0.5).abs() < 0.09 {
                assert_eq!(p.stability, Stability::Unstable, "{p:?}");
            } else if (x - 0.5).abs() > 0.11 {
                assert_eq!(p.stability, Stability::Stable, "{p:?}");
            }
        }
    }
}
