//! The iIDA-PBC law written by hand from `docs/math/uips.md`, with nalgebra's
//! `Matrix2`/`Vector2`, an inverse and matrix products: the way a user would write it first.
//! It is a benchmark baseline, not part of the product (which runs the generated code).
//!
//! Everything is computed at every call from the parameters, as such a first version does:
//! no hoisting, no fusing beyond what the formulas share by name.

use controller::systems::uips::f64::Params;
use nalgebra::{Matrix2, Vector2};

/// `(v, ζ̇, u1, H_d)` of one iIDA-PBC step at `(x, θ, ẋ, θ̇, ζ)`: (10), (17), (24), (25), (37).
///
/// `None` outside the domain where M_d is invertible (|θ| ≥ π/2).
#[must_use]
pub fn iida_step(p: &Params, s: [f64; 5]) -> Option<[f64; 4]> {
    let [x, th, xd, thd, zeta] = s;
    let (sin, cos) = (th.sin(), th.cos());
    let l = p.l;

    // Plant (9), the paper's convention (J/r, B/r, kt/R).
    let delta = p.M + p.J / p.r + p.m * sin * sin;
    let b_x = p.b1 + p.B / p.r + p.kt * (p.kt / p.R) / p.r;
    let grav = p.m * p.g * l * sin - p.b2 * thd;
    let f1 = (-p.m * l * thd * thd * sin - b_x * xd + cos * grav / l) / delta;
    let g1 = (p.kt / p.R) / delta;
    let g_d = 1.0 / delta;

    // PCH form (12), M_t = I.
    let q_p = Vector2::new(xd, thd);
    let g = Vector2::new(1.0, cos / l);
    let grad_q_h = Vector2::new(0.0, -p.g / l * sin);
    let d = Matrix2::new(0.0, 0.0, 0.0, p.b2 / (p.m * l * l));

    // Table II: M_d(θ), its θ-derivative, Ω_d(q).
    let m12 = p.k / (2.0 * l) * cos * cos;
    let md = Matrix2::new(p.k * cos, m12, m12, p.k / (3.0 * l * l) * cos * cos * cos);
    let md_inv = md.try_inverse()?;
    let dm12 = -p.k / l * cos * sin;
    let dmd = Matrix2::new(-p.k * sin, dm12, dm12, -p.k / (l * l) * cos * cos * sin);
    let md_inv_p = md_inv * q_p;
    let sec = 1.0 / cos;
    let tan = th.tan();
    let z = x - 3.0 * l * (sec + tan).ln();
    let omega_d = 3.0 * p.g * l / p.k * (sec * sec - 1.0) + p.P / 2.0 * z * z;

    // H_d (17) and ∇_q H_d: ∂θ(½ pᵀ M_d⁻¹ p) = −½ (M_d⁻¹ p)ᵀ (dM_d/dθ) (M_d⁻¹ p).
    let h_d = 0.5 * q_p.dot(&md_inv_p) + omega_d;
    let dkin = -0.5 * md_inv_p.dot(&(dmd * md_inv_p));
    let domega_dth = 3.0 * p.g * l / p.k * 2.0 * sec * sec * tan - p.P * z * 3.0 * l * sec;
    let grad_q_hd = Vector2::new(p.P * z, domega_dth + dkin);

    // J_2 (Table II step 5).
    let a = p.k * p.k / (12.0 * l * l) * sin * cos * cos * cos;
    let w = Matrix2::new(0.0, 1.0, -1.0, 0.0);
    let j2 = a * md_inv_p.dot(&g) * w;

    // (13), (5), (24), (37), (10).
    let g_plus = g.transpose() / g.norm_squared();
    let u_es = (g_plus * (grad_q_h - md * grad_q_hd + j2 * md_inv_p))[0];
    let u_di = -p.K_v * g.dot(&md_inv_p);
    let u_c = -p.c1 * p.c3 * g_d * (p.c2 * g.dot(&q_p) - zeta);
    let u1 = u_es + u_di + u_c;
    let v = (u1 - f1) / g1;

    // (25), expanded.
    let lower = j2 - p.K_v_hat * g * g.transpose() - d * md;
    let zeta_dot = p.c2 * g.dot(&(-md * grad_q_hd + lower * md_inv_p))
        - p.c1 * g_d * g.dot(&md_inv_p)
        - p.c2 * sin / l * thd * thd;
    Some([v, zeta_dot, u1, h_d])
}
