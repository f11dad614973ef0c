//! The little dense linear algebra the analysis needs: systems of at most
//! four unknowns (three states plus ρ in the continuation), determinants and
//! the eigenvalues of 2×2 and 3×3 Jacobians. Written out rather than pulled
//! from a crate because the sizes are tiny and fixed.

/// Largest system solved: [`crate::model::MAX_DIM`] states plus one parameter.
pub const N: usize = 4;
/// A square matrix of at most `N` rows; only the leading `n × n` block is used.
pub type Sq = [[f64; N]; N];

/// Solves `a x = b` for the leading `n × n` block by Gaussian elimination
/// with partial pivoting. Returns `None` when the matrix is singular to
/// working precision.
pub fn solve(mut a: Sq, mut b: [f64; N], n: usize) -> Option<[f64; N]> {
    let scale = a
        .iter()
        .take(n)
        .flat_map(|r| r.iter().take(n))
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return None;
    }
    for col in 0..n {
        let piv = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        if a[piv][col].abs() <= 1e-300 + scale * 1e-17 {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for r in col + 1..n {
            let f = a[r][col] / a[col][col];
            for c in col..n {
                a[r][c] -= f * a[col][c];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = [0.0; N];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|c| a[r][c] * x[c]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    Some(x)
}

/// Determinant of the leading `n × n` block (n ≤ 3), by cofactors: exact
/// enough and branch-free, which keeps its sign change at folds clean.
pub fn det(a: &[[f64; 3]; 3], n: usize) -> f64 {
    match n {
        1 => a[0][0],
        2 => a[0][0] * a[1][1] - a[0][1] * a[1][0],
        _ => {
            a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
                - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
                + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
        }
    }
}

/// A complex number (re, im).
pub type Complex = (f64, f64);

/// Eigenvalues of the leading `n × n` block (n ≤ 3), sorted by real part,
/// largest first.
pub fn eigenvalues(a: &[[f64; 3]; 3], n: usize) -> Vec<Complex> {
    let mut ev = match n {
        1 => vec![(a[0][0], 0.0)],
        2 => quadratic(-(a[0][0] + a[1][1]), det(a, 2)),
        _ => {
            // Characteristic polynomial λ³ + c2 λ² + c1 λ + c0.
            let tr = a[0][0] + a[1][1] + a[2][2];
            let m2 = a[0][0] * a[1][1] - a[0][1] * a[1][0] + a[0][0] * a[2][2] - a[0][2] * a[2][0]
                + a[1][1] * a[2][2]
                - a[1][2] * a[2][1];
            cubic(-tr, m2, -det(a, 3))
        }
    };
    ev.sort_by(|x, y| y.0.total_cmp(&x.0));
    ev
}

/// Roots of λ² + b λ + c, computed without cancellation.
fn quadratic(b: f64, c: f64) -> Vec<Complex> {
    let disc = b * b - 4.0 * c;
    if disc >= 0.0 {
        let q = -0.5 * (b + b.signum() * disc.sqrt());
        if q == 0.0 {
            return vec![(0.0, 0.0), (0.0, 0.0)];
        }
        vec![(q, 0.0), (c / q, 0.0)]
    } else {
        let im = 0.5 * (-disc).sqrt();
        vec![(-0.5 * b, im), (-0.5 * b, -im)]
    }
}

/// Roots of λ³ + b λ² + c λ + d: one real root by safeguarded Newton (a real
/// cubic always has one), then the quadratic left after deflation.
fn cubic(b: f64, c: f64, d: f64) -> Vec<Complex> {
    let p = |x: f64| ((x + b) * x + c) * x + d;
    // Cauchy's bound holds every root.
    let bound = 1.0 + b.abs().max(c.abs()).max(d.abs());
    let (mut lo, mut hi) = (-bound, bound);
    let mut x = 0.0;
    for _ in 0..200 {
        let fx = p(x);
        if fx == 0.0 {
            break;
        }
        if fx < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let dfx = (3.0 * x + 2.0 * b) * x + c;
        let mut nx = x - fx / dfx;
        if !(nx > lo && nx < hi) {
            nx = 0.5 * (lo + hi);
        }
        if (nx - x).abs() <= 1e-16 * (1.0 + x.abs()) {
            x = nx;
            break;
        }
        x = nx;
    }
    // Deflate: λ³ + bλ² + cλ + d = (λ − x)(λ² + (b + x)λ + (c + x(b + x))).
    let b2 = b + x;
    let c2 = c + x * b2;
    let mut r = quadratic(b2, c2);
    r.push((x, 0.0));
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_pivoting_system() {
        let mut a = [[0.0; N]; N];
        a[0] = [0.0, 2.0, 1.0, 0.0];
        a[1] = [1.0, 1.0, 0.0, 0.0];
        a[2] = [3.0, 0.0, 1.0, 0.0];
        let x = solve(a, [5.0, 3.0, 5.0, 0.0], 3).unwrap();
        for (r, want) in [(0, 5.0), (1, 3.0), (2, 5.0)] {
            let got: f64 = (0..3).map(|c| a[r][c] * x[c]).sum();
            assert!((got - want).abs() < 1e-14);
        }
        let mut s = [[0.0; N]; N];
        s[0] = [1.0, 2.0, 0.0, 0.0];
        s[1] = [2.0, 4.0, 0.0, 0.0];
        assert!(solve(s, [1.0, 1.0, 0.0, 0.0], 2).is_none());
    }

    #[test]
    fn eigenvalues_of_known_matrices() {
        // Upper triangular: the diagonal.
        let a = [[-1.0, 5.0, 2.0], [0.0, -3.0, 7.0], [0.0, 0.0, 2.0]];
        let ev = eigenvalues(&a, 3);
        for (got, want) in ev.iter().zip([2.0, -1.0, -3.0]) {
            assert!(
                (got.0 - want).abs() < 1e-12 && got.1.abs() < 1e-12,
                "{ev:?}"
            );
        }
        // A rotation-like block: ±i plus a real -0.5.
        let r = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -0.5]];
        let ev = eigenvalues(&r, 3);
        assert!(
            ev[0].0.abs() < 1e-12 && (ev[0].1.abs() - 1.0).abs() < 1e-12,
            "{ev:?}"
        );
        assert!((ev[2].0 + 0.5).abs() < 1e-12);
        let q = eigenvalues(&[[1e-5, 0.0, 0.0], [0.0, -2e-3, 0.0], [0.0; 3]], 2);
        assert!((q[0].0 - 1e-5).abs() < 1e-18 && (q[1].0 + 2e-3).abs() < 1e-17);
    }
}
