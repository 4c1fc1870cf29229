//! The f64 and interval linear algebra of the construction (docs/math/certificate.md §8,
//! step 3): the Lyapunov equation by its Kronecker form, Cholesky factorisations (the
//! interval one certifies positive definiteness), Gaussian elimination, Jacobi rotations and
//! an enclosure of an inverse.

use crate::interval::{next_down, next_up, Interval};

use super::DIM;

/// The eigenvectors (columns) of a symmetric matrix, by cyclic Jacobi rotations.
pub(super) fn jacobi_eigenvectors(mut a: [[f64; DIM]; DIM]) -> [[f64; DIM]; DIM] {
    let mut v = [[0.0; DIM]; DIM];
    for (i, r) in v.iter_mut().enumerate() {
        r[i] = 1.0;
    }
    for _ in 0..100 {
        let off: f64 = (0..DIM)
            .flat_map(|i| (0..DIM).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        let diag: f64 = (0..DIM).map(|i| a[i][i] * a[i][i]).sum();
        if off <= 1e-30 * diag {
            break;
        }
        for p in 0..DIM {
            for q in p + 1..DIM {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..DIM {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..DIM {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in v.iter_mut() {
                    let (vp, vq) = (row[p], row[q]);
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    v
}

/// An enclosure of `M⁻¹` from an approximate inverse `R`: with `E = I − R M`, `β = ‖E‖∞ < 1`,
/// `‖M⁻¹ − R‖∞ ≤ ‖R‖∞ β / (1 − β)` (the Neumann series of `(R M)⁻¹`), which bounds every entry.
pub(super) fn enclose_inverse(
    m: &[[f64; DIM]; DIM],
    r: &[[f64; DIM]; DIM],
) -> Option<[[Interval; DIM]; DIM]> {
    let mut beta = Interval::ZERO;
    let mut rn = Interval::ZERO;
    for i in 0..DIM {
        let mut row = Interval::ZERO;
        let mut rrow = Interval::ZERO;
        for j in 0..DIM {
            let mut e = if i == j {
                Interval::ONE
            } else {
                Interval::ZERO
            };
            for k in 0..DIM {
                e = e.sub(Interval::point(r[i][k]).mul(Interval::point(m[k][j])));
            }
            row = row.add(Interval::point(e.mag()));
            rrow = rrow.add(Interval::point(r[i][j].abs()));
        }
        beta = Interval::point(beta.hi.max(row.hi));
        rn = Interval::point(rn.hi.max(rrow.hi));
    }
    if !(beta.hi < 1.0) {
        return None;
    }
    let delta = rn.mul(beta).div(Interval::ONE.sub(beta)).hi;
    Some(core::array::from_fn(|i| {
        core::array::from_fn(|j| {
            Interval::new(next_down(r[i][j] - delta), next_up(r[i][j] + delta))
        })
    }))
}

/// Cholesky in f64 (`None` if a pivot is not positive).
pub(super) fn cholesky(p: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = p.len();
    let mut l = vec![vec![0.0; n]; n];
    for j in 0..n {
        let mut s = p[j][j];
        for k in 0..j {
            s -= l[j][k] * l[j][k];
        }
        if !(s > 0.0) {
            return None;
        }
        l[j][j] = s.sqrt();
        for i in j + 1..n {
            let mut t = p[i][j];
            for k in 0..j {
                t -= l[i][k] * l[j][k];
            }
            l[i][j] = t / l[j][j];
        }
    }
    Some(l)
}

/// Interval Cholesky of the lower triangle of `m`: `Some(smallest pivot²'s lower bound)` when
/// every pivot is certified positive, so that every symmetric matrix whose lower triangle lies
/// in `m`'s is positive definite (inclusion monotonicity: its own pivots lie in these).
pub(super) fn interval_cholesky(m: &[[Interval; DIM]; DIM]) -> Result<f64, (usize, Interval)> {
    let mut l = [[Interval::ZERO; DIM]; DIM];
    let mut least = f64::INFINITY;
    for j in 0..DIM {
        let mut s = m[j][j];
        for k in 0..j {
            s = s.sub(l[j][k].sq());
        }
        if !(s.lo > 0.0) {
            return Err((j, s));
        }
        least = least.min(s.lo);
        let d = s.sqrt();
        l[j][j] = d;
        for i in j + 1..DIM {
            let mut t = m[i][j];
            for k in 0..j {
                t = t.sub(l[i][k].mul(l[j][k]));
            }
            l[i][j] = t.div(d);
        }
    }
    Ok(least)
}

/// Solves `a x = b` by Gaussian elimination with partial pivoting (`None` if singular).
pub(super) fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    let scale = a
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(1e-300);
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if !(a[piv][col].abs() > 1e-13 * scale) {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for i in col + 1..n {
            let f = a[i][col] / a[col][col];
            if f != 0.0 {
                for k in col..n {
                    a[i][k] -= f * a[col][k];
                }
                b[i] -= f * b[col];
            }
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let mut t = b[i];
        for k in i + 1..n {
            t -= a[i][k] * x[k];
        }
        x[i] = t / a[i][i];
    }
    Some(x)
}

/// `AᵀP + PA = −diag(q)` by its Kronecker form `(I ⊗ Aᵀ + Aᵀ ⊗ I) vec P = −vec diag(q)`.
pub fn lyapunov(a: &[[f64; DIM]; DIM], q: &[f64; DIM]) -> Option<[[f64; DIM]; DIM]> {
    let n = DIM;
    let mut k = vec![vec![0.0; n * n]; n * n];
    // vec P column-major: index i + n j for P_ij. (AᵀP)_ij = Σ_k A_ki P_kj; (PA)_ij = Σ_k P_ik A_kj.
    for i in 0..n {
        for j in 0..n {
            let row = i + n * j;
            for kk in 0..n {
                k[row][kk + n * j] += a[kk][i];
                k[row][i + n * kk] += a[kk][j];
            }
        }
    }
    let mut rhs = vec![0.0; n * n];
    for i in 0..n {
        rhs[i + n * i] = -q[i];
    }
    let x = solve(k, rhs)?;
    let mut p = [[0.0; DIM]; DIM];
    for i in 0..n {
        for j in 0..n {
            p[i][j] = 0.5 * (x[i + n * j] + x[j + n * i]);
        }
    }
    Some(p)
}
