//! Step 3 of docs/math/certificate.md §8, the Lyapunov function: `P` from the Lyapunov
//! equation of the linearisation `(A + αI)ᵀP + P(A + αI) = −Q`, certified positive definite;
//! the coordinates `y = M (x − x*)` in which `V = |y|²`; and the largest level `c_dom` whose
//! ellipsoid stays inside every input's domain (step 4).

use crate::interval::Interval;

use super::linalg::{cholesky, enclose_inverse, interval_cholesky, jacobi_eigenvectors, lyapunov};
use super::{RealLoop, RealLoopOptions, Status, Stop, DIM, J5};

/// The coordinates of the search: `y = M (x − x*)` with `M` an f64 matrix taken exactly, so
/// that `V = |y|²` with `P := MᵀM`; `x = x* + M⁻¹ y` with `M⁻¹` enclosed (`t`).
pub(super) struct Coords {
    /// `x*`.
    xs: [f64; DIM],
    /// `M⁻¹`, enclosed.
    t: [[Interval; DIM]; DIM],
    /// `M`, an f64 matrix taken exactly.
    pub(super) m: [[f64; DIM]; DIM],
}

impl Coords {
    /// The inputs' jets over the box `yb` of `y`: value `x*ₖ + Σⱼ (M⁻¹)ₖⱼ yⱼ`, gradient row
    /// `k` of `M⁻¹`.
    pub(super) fn seeds(&self, yb: &[Interval; DIM]) -> [J5; DIM] {
        core::array::from_fn(|k| {
            let mut v = Interval::point(self.xs[k]);
            let mut j = J5::constant(Interval::ZERO);
            for (m, y) in yb.iter().enumerate() {
                v = v.add(self.t[k][m].mul(*y));
                j.g[m] = self.t[k][m];
            }
            j.v = v;
            j
        })
    }

    /// `ẏ = M F` as jets in `y`.
    pub(super) fn ydot(&self, f: &[J5; DIM]) -> [J5; DIM] {
        core::array::from_fn(|i| {
            let mut a = J5::constant(Interval::ZERO);
            for (j, fj) in f.iter().enumerate() {
                if self.m[i][j] != 0.0 {
                    a = a.add(&fj.scale(Interval::point(self.m[i][j])));
                }
            }
            a
        })
    }

    /// `x = x* + M⁻¹ y` at the point `y`, with `M⁻¹`'s midpoints (a witness's or a report's
    /// state, not a claim).
    pub(super) fn x_of(&self, y: &[f64]) -> Vec<f64> {
        (0..DIM)
            .map(|k| self.xs[k] + (0..DIM).map(|m| self.t[k][m].mid() * y[m]).sum::<f64>())
            .collect()
    }
}

/// `Q = diag(1/wᵢ²)`, `wᵢ` the half-width of input `i`'s domain (the identity in the
/// coordinates scaled by the domain), or `Q = I`: raw units would weigh the coordinates
/// arbitrarily (§8, step 3).
pub(super) fn q_diag(dom: &[[f64; 2]], opts: &RealLoopOptions) -> [f64; DIM] {
    core::array::from_fn(|i| {
        if opts.domain_scaled_q {
            let h = 0.5 * (dom[i][1] - dom[i][0]);
            if h > 0.0 {
                1.0 / (h * h)
            } else {
                1.0
            }
        } else {
            1.0
        }
    })
}

/// The shift `α_s` of the Lyapunov equation: without it the slowest mode's margin is too
/// small against the others' for the interval bounds of step 4 (§8, step 3).
pub(super) fn decay_shift(a: &[[f64; DIM]; DIM], qd: &[f64; DIM], opts: &RealLoopOptions) -> f64 {
    // The decay rate: the largest α ≤ 1e3 with A + αI Hurwitz (P(α) ≻ 0), by bisection; the
    // shift α_s = shift · α makes V̇ ≤ −2α_s V near x*, a margin in every direction.
    let pd = |alpha: f64| -> bool {
        let mut ash = *a;
        for (i, r) in ash.iter_mut().enumerate() {
            r[i] += alpha;
        }
        lyapunov(&ash, qd)
            .is_some_and(|p| cholesky(&p.iter().map(|r| r.to_vec()).collect::<Vec<_>>()).is_some())
    };
    let mut alpha_s = 0.0;
    if opts.shift > 0.0 && pd(0.0) {
        let (mut lo, mut hi) = (0.0f64, 1e3f64);
        if pd(hi) {
            lo = hi;
        } else {
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if pd(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
        }
        alpha_s = opts.shift * lo;
    }
    alpha_s
}

/// `P` from `(A + αI)ᵀP + P(A + αI) = −Q` (into `out.p`), and `P ≻ 0` certified by interval
/// Cholesky: if it is not, `A` is not Hurwitz and the loop's equilibrium is not asymptotically
/// stable, a result (`refuted`, or `unknown` if the pivot is not certainly negative).
pub(super) fn certified_p(
    a: &[[f64; DIM]; DIM],
    alpha_s: f64,
    qd: &[f64; DIM],
    out: &mut RealLoop,
) -> Result<(), Stop> {
    let mut ash = *a;
    for (i, r) in ash.iter_mut().enumerate() {
        r[i] += alpha_s;
    }
    let Some(p) = lyapunov(&ash, qd) else {
        return Err((
            Status::Unknown,
            "unknown: the Lyapunov equation (A + αI)ᵀP + P(A + αI) = −Q is singular (two eigenvalues of A + αI sum to 0): A is not certified Hurwitz".into(),
        ));
    };
    out.p = p.iter().map(|r| r.to_vec()).collect();
    let pi: [[Interval; DIM]; DIM] =
        core::array::from_fn(|i| core::array::from_fn(|j| Interval::point(p[i][j])));
    if let Err((k, s)) = interval_cholesky(&pi) {
        let (status, why) = if s.hi < 0.0 {
            (Status::Refuted, "refuted")
        } else {
            (Status::Unknown, "unknown")
        };
        return Err((
            status,
            format!("{why}: A = ∂F/∂x(x*) is not Hurwitz: the solution P of AᵀP + PA = −Q is not positive definite (Cholesky pivot {k} ∈ [{:.3e}, {:.3e}]); the equilibrium of the real loop is not asymptotically stable", s.lo, s.hi),
        ));
    }
    Ok(())
}

/// The coordinates of the search, `y = M (x − x*)` with `M = Uᵀ Lᵀ` (`P ≈ L Lᵀ`, `U` a
/// rotation), so that the region `{V < c}` is the ball `|y|² < c` (§8, step 3); `M` into
/// `out.t_inv` and the `P` the region is of, `MᵀM`, into `out.p` (its enclosure returned).
pub(super) fn search_coordinates(
    x: &[f64],
    qd: &[f64; DIM],
    out: &mut RealLoop,
) -> Result<(Coords, [[Interval; DIM]; DIM]), Stop> {
    // The coordinates y: x = x* + T y, T = L⁻ᵀ (upper triangular), T⁻¹ enclosed by interval
    // back substitution (T z = e_j).
    let pv: Vec<Vec<f64>> = out.p.clone();
    let Some(l) = cholesky(&pv) else {
        return Err((
            Status::Unknown,
            "unknown: P has no f64 Cholesky factor".into(),
        ));
    };
    let (mm, rr) = rotated_factor(&l, qd);
    let Some(tiv) = enclose_inverse(&mm, &rr) else {
        return Err((
            Status::Unknown,
            "unknown: the inverse of the change of coordinates could not be enclosed".into(),
        ));
    };
    let xs: [f64; DIM] = core::array::from_fn(|i| x[i]);
    let cs = Coords { xs, t: tiv, m: mm };
    // The P the region is of: Mᵀ M (the Lyapunov equation's solution up to rounding).
    let pcert: [[Interval; DIM]; DIM] = core::array::from_fn(|i| {
        core::array::from_fn(|j| {
            (0..DIM).fold(Interval::ZERO, |a, k| {
                a.add(Interval::point(mm[k][i]).mul(Interval::point(mm[k][j])))
            })
        })
    });
    out.p = pcert
        .iter()
        .map(|r| r.iter().map(|v| v.mid()).collect())
        .collect();
    out.t_inv = mm.iter().map(|r| r.to_vec()).collect();
    Ok((cs, pcert))
}

/// `M = Uᵀ Lᵀ` and its approximate inverse `T U` (`T = L⁻ᵀ`) from the f64 Cholesky factor
/// `L` of `P`: the rotation `U` keeps the Taylor form of `V̇` over a box from mixing a weak
/// direction with a strong one (§8, step 3).
fn rotated_factor(l: &[Vec<f64>], qd: &[f64; DIM]) -> ([[f64; DIM]; DIM], [[f64; DIM]; DIM]) {
    // T = L⁻ᵀ: solve Lᵀ T = I column by column (f64; T is then taken exactly).
    let mut t = [[0.0; DIM]; DIM];
    for j in 0..DIM {
        for i in (0..DIM).rev() {
            let mut s = if i == j { 1.0 } else { 0.0 };
            for k in i + 1..DIM {
                s -= l[k][i] * t[k][j];
            }
            t[i][j] = s / l[i][i];
        }
    }
    // Rotate y to the eigenvectors of the symmetric part of the linearised loop in y, TᵀQT
    // (J_y + J_yᵀ = −TᵀQT at x*), so that V̇ is close to a diagonal form in the boxes' axes:
    // y = M (x − x*) with M = Uᵀ Lᵀ, taken exactly; M⁻¹ ≈ T U enclosed.
    let mut sq = [[0.0; DIM]; DIM];
    for i in 0..DIM {
        for j in 0..DIM {
            sq[i][j] = (0..DIM).map(|k| t[k][i] * qd[k] * t[k][j]).sum();
        }
    }
    let u = jacobi_eigenvectors(sq);
    let mut mm = [[0.0; DIM]; DIM];
    let mut rr = [[0.0; DIM]; DIM];
    for i in 0..DIM {
        for j in 0..DIM {
            // (Uᵀ Lᵀ)_ij = Σ_k U_ki L_jk; (T U)_ij = Σ_k T_ik U_kj.
            mm[i][j] = (0..DIM).map(|k| u[k][i] * l[j][k]).sum();
            rr[i][j] = (0..DIM).map(|k| t[i][k] * u[k][j]).sum();
        }
    }
    (mm, rr)
}

/// `c_dom` (into `out.c_domain`), the top of the ladder of levels: the largest `c` whose
/// ellipsoid `{V ≤ c}` lies inside every input's domain (certified), the set the model's
/// graphs are given on (§8, step 4). `x*` on the domain's boundary leaves no level.
pub(super) fn domain_level(
    x: &[f64],
    dom: &[[f64; 2]],
    cs: &Coords,
    out: &mut RealLoop,
) -> Result<f64, Stop> {
    // The ellipsoid {|y|² ≤ c} spans x*_i ± sqrt(c Σ_j (M⁻¹)_ij²): c_dom keeps it in the domain.
    let mut c_dom = f64::INFINITY;
    for i in 0..DIM {
        let room = Interval::point(dom[i][1])
            .sub(Interval::point(x[i]))
            .min(Interval::point(x[i]).sub(Interval::point(dom[i][0])));
        let n2 = (0..DIM).fold(Interval::ZERO, |a, k| a.add(cs.t[i][k].sq()));
        c_dom = c_dom.min(room.sq().div(n2).lo);
    }
    out.c_domain = c_dom;
    if !(c_dom > 0.0) {
        return Err((
            Status::Unknown,
            "unknown: x* is on the boundary of the domain".into(),
        ));
    }
    Ok(c_dom)
}
