//! Two-parameter continuation of the saddle-node: the critical ρ_I as a
//! function of γ, of μ (read as μ/ε) or of σ — where informed robots can and
//! cannot flip the swarm.
//!
//! The method is natural-parameter continuation with a complete re-count at
//! every step: at each value of the varied parameter the certified search
//! returns *every* fold in ρ ∈ [0, 1] (each a solution of the extended system
//! R′(x) = 0, ρ = R(x), polished to machine precision), and folds are linked
//! to the curve they continue by proximity. Two folds meeting and vanishing
//! (a cusp) ends two curves; a cusp appearing starts two. Unlike a
//! pseudo-arclength run along one curve this cannot miss a curve that does
//! not pass through the starting value.

use serde::Serialize;

use crate::equilibria::{roots, Target};
use crate::error::OdeError;
use crate::model::{Model, ModelKind, Params, System};

/// Which parameter the fold curve varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Vary {
    /// γ.
    Gamma,
    /// μ, with ε fixed (so μ/ε varies).
    Mu,
    /// σ.
    Sigma,
}

impl Vary {
    /// The flag spelling.
    pub fn name(self) -> &'static str {
        match self {
            Vary::Gamma => "gamma",
            Vary::Mu => "mu",
            Vary::Sigma => "sigma",
        }
    }
    fn set(self, p: &Params, v: f64) -> Params {
        let mut q = *p;
        match self {
            Vary::Gamma => q.gamma = v,
            Vary::Mu => q.mu = v,
            Vary::Sigma => q.sigma = v,
        }
        q
    }
}

/// One point of a fold curve.
#[derive(Clone, Debug, Serialize)]
pub struct FoldCurvePoint {
    /// Value of the varied parameter.
    pub value: f64,
    /// μ/ε at this point (differs from the base only when μ varies).
    pub mu_over_eps: f64,
    /// Critical ρ_I.
    pub rho: f64,
    /// φ_b at the fold.
    pub phi_b: f64,
    /// φ_w at the fold.
    pub phi_w: f64,
}

/// The fold curves over a parameter range, as printed with `--json`.
#[derive(Clone, Debug, Serialize)]
pub struct FoldCurve {
    /// Model variant name.
    pub model: &'static str,
    /// Varied parameter.
    pub vary: Vary,
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// The fixed parameters (the varied one shows its base value).
    pub base: Params,
    /// Continuous pieces of fold curves, each in order of the parameter.
    pub curves: Vec<Vec<FoldCurvePoint>>,
}

/// The most values of the varied parameter a fold curve takes: each is a
/// continuation, so even this many take hours.
pub const MAX_POINTS: usize = 100_000;

/// Computes the fold curves over `points` values from `from` to `to`
/// (geometrically spaced: the parameters act on log scales), at most
/// [`MAX_POINTS`].
pub fn fold_curve(
    kind: ModelKind,
    base: Params,
    vary: Vary,
    from: f64,
    to: f64,
    points: usize,
) -> Result<FoldCurve, OdeError> {
    for (name, v) in [("from", from), ("to", to)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(OdeError::invalid(
                name,
                v,
                format!("{} must be > 0 and finite", vary.name()),
            ));
        }
    }
    if from == to {
        return Err(OdeError::invalid("to", to, "must differ from --from"));
    }
    if points > MAX_POINTS {
        return Err(OdeError::invalid(
            "points",
            points,
            format!("at most {MAX_POINTS} values of the varied parameter"),
        ));
    }
    base.validate()?;
    let n = points.max(2);
    let mut curves: Vec<Vec<FoldCurvePoint>> = Vec::new();
    // Curves still alive after the previous parameter value, by index.
    let mut open: Vec<usize> = Vec::new();
    for j in 0..n {
        let v = from * (to / from).powf(j as f64 / (n - 1) as f64);
        let p = vary.set(&base, v);
        let m = Model::new(kind, p)?;
        let folds: Vec<FoldCurvePoint> = roots(&m, Target::Critical { lo: 0.0, hi: 1.0 })
            .into_iter()
            .map(|x| {
                let rho = m.reduce(x).rho;
                let (phi_b, phi_w) = m.phi(&m.state_at(x, rho));
                FoldCurvePoint {
                    value: v,
                    mu_over_eps: p.mu / p.eps,
                    rho,
                    phi_b,
                    phi_w,
                }
            })
            .collect();
        // Link folds to open curve ends by their position in (φ_b, φ_w),
        // which moves slowly along a fold curve even where ρ races (near a
        // cusp): closest pairs first, each end and fold used once.
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for (k, &c) in open.iter().enumerate() {
            let l = curves[c].last().unwrap();
            for (i, f) in folds.iter().enumerate() {
                let d = (l.phi_b - f.phi_b).abs() + (l.phi_w - f.phi_w).abs();
                if d < 0.08 {
                    pairs.push((d, k, i));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut end_used = vec![false; open.len()];
        let mut target: Vec<Option<usize>> = vec![None; folds.len()];
        for (_, k, i) in pairs {
            if !end_used[k] && target[i].is_none() {
                end_used[k] = true;
                target[i] = Some(open[k]);
            }
        }
        let mut next_open = Vec::new();
        for (f, t) in folds.into_iter().zip(target) {
            match t {
                Some(c) => {
                    curves[c].push(f);
                    next_open.push(c);
                }
                None => {
                    curves.push(vec![f]);
                    next_open.push(curves.len() - 1);
                }
            }
        }
        open = next_open;
    }
    Ok(FoldCurve {
        model: kind.name(),
        vary,
        from,
        to,
        base,
        curves,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn critical_rho_falls_with_gamma_and_matches_single_panels() {
        let c = fold_curve(
            ModelKind::Paper,
            Params::default(),
            Vary::Gamma,
            200.0,
            5000.0,
            200,
        )
        .unwrap();
        let pts: usize = c.curves.iter().map(Vec::len).sum();
        assert!(pts >= 200, "{pts}");
        // The main curve passes through gamma = 1667 at the panel's fold.
        let main = c.curves.iter().max_by_key(|c| c.len()).unwrap();
        let (lo, hi) = main
            .windows(2)
            .map(|w| (&w[0], &w[1]))
            .find(|(a, b)| a.value <= 1667.0 && b.value >= 1667.0)
            .unwrap();
        let t = (1667.0f64.ln() - lo.value.ln()) / (hi.value.ln() - lo.value.ln());
        let rho = lo.rho + t * (hi.rho - lo.rho);
        assert!((rho - 0.791).abs() < 0.01, "{rho}");
        // Stronger cohesion (larger gamma) needs more informed robots.
        assert!(main.windows(2).all(|w| w[1].rho >= w[0].rho - 1e-12));
        assert!(fold_curve(
            ModelKind::Paper,
            Params::default(),
            Vary::Sigma,
            -1.0,
            2.0,
            10
        )
        .is_err());
    }
}
