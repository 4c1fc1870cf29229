//! The two-wheeled robot's generated M(ψ), M_d(ψ), V_d, J_2 and predictions
//! (controller::systems::nxt::f64) against docs/math/nxt.md, computed here independently from
//! Yamamoto's parameters: M = Tᵀ E T, the K1 closed forms of section 2, and
//! J_2 = (α₁ y₁ + α₂ y₂) W with y = M_d⁻¹ p and α = (S₁₁/2, S₁₂),
//! S = M_d (dM⁻¹/dψ) M_d + γ_ψ dM_d/dψ, the derivatives by central differences. (The domain
//! guard: tests/tests/controller_guard.rs, for every system.)

use controller::systems::nxt::f64::{Model, Params};

struct Cf {
    p: Params,
}

type M2 = [[f64; 2]; 2];

fn mul(a: M2, b: M2) -> M2 {
    let mut c = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j];
        }
    }
    c
}

fn inv(a: M2) -> M2 {
    let d = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    [[a[1][1] / d, -a[0][1] / d], [-a[1][0] / d, a[0][0] / d]]
}

impl Cf {
    /// Yamamoto's E(ψ) on (θ, ψ).
    fn e(&self, psi: f64) -> M2 {
        let p = &self.p;
        let (jw, l) = (p.m * p.R * p.R / 2.0, p.H / 2.0);
        let jpsi = p.M * l * l / 3.0;
        let njm = p.n * p.n * p.J_m;
        let e11 = (2.0 * p.m + p.M) * p.R * p.R + 2.0 * jw + 2.0 * njm;
        let e12 = p.M * l * p.R * psi.cos() - 2.0 * njm;
        let e22 = p.M * l * l + jpsi + 2.0 * njm;
        [[e11, e12], [e12, e22]]
    }
    /// M = Tᵀ E T, T = [1 1; 0 1] (φ = θ − ψ).
    fn m(&self, psi: f64) -> M2 {
        let (t, tt) = ([[1.0, 1.0], [0.0, 1.0]], [[1.0, 0.0], [1.0, 1.0]]);
        mul(mul(tt, self.e(psi)), t)
    }
    fn md(&self, psi: f64) -> M2 {
        let [[m11, m12], [_, m22]] = self.m(psi);
        let (c, gg, a) = (self.p.C, self.p.g_g, self.p.a);
        let b = m12 * (c * m11 - gg);
        [[a, b], [b, c * m12 * m12 - gg * m22]]
    }
    fn v_d(&self, phi: f64, psi: f64) -> f64 {
        let p = &self.p;
        let (jw, l) = (p.m * p.R * p.R / 2.0, p.H / 2.0);
        let c0 = (2.0 * p.m + p.M) * p.R * p.R + 2.0 * jw;
        let z = phi + p.C / p.g_g * (c0 * psi + p.M * l * p.R * psi.sin());
        p.M * p.g * l / p.g_g * (1.0 - psi.cos()) + p.P / 2.0 * z * z
    }
    /// α = (S₁₁/2, S₁₂).
    fn alpha(&self, psi: f64) -> [f64; 2] {
        let h = 1e-5;
        let d = |f: &dyn Fn(f64) -> M2| -> M2 {
            let (a, b) = (f(psi + h), f(psi - h));
            let q = |i: usize, j: usize| (a[i][j] - b[i][j]) / (2.0 * h);
            [[q(0, 0), q(0, 1)], [q(1, 0), q(1, 1)]]
        };
        let dminv = d(&|x| inv(self.m(x)));
        let dmd = d(&|x| self.md(x));
        let md = self.md(psi);
        let t = mul(mul(md, dminv), md);
        let s = |i: usize, j: usize| t[i][j] - self.p.g_g * dmd[i][j];
        [s(0, 0) / 2.0, s(0, 1)]
    }
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(f64::MIN_POSITIVE)
}

#[test]
fn inertia_and_potential() {
    let cf = Cf { p: Params::DEFAULT };
    let m = Model::new(&cf.p);
    for i in 0..=40 {
        let psi = -1.0 + 0.05 * f64::from(i);
        for phi in [-5.0, 0.0, 0.7] {
            let (a, b) = (m.M(phi, psi), cf.m(psi));
            let (c, d) = (m.M_d(phi, psi), cf.md(psi));
            for r in 0..2 {
                for k in 0..2 {
                    assert!(rel(a[r][k], b[r][k], b[1][1].abs()) < 1e-13, "M at {psi}");
                    assert!(rel(c[r][k], d[r][k], d[1][1].abs()) < 1e-12, "M_d at {psi}");
                }
            }
            let v = cf.v_d(phi, psi);
            assert!(
                rel(m.V_d(phi, psi), v, v.abs().max(1e-12)) < 1e-11,
                "V_d at {phi}, {psi}"
            );
        }
    }
}

#[test]
fn j2_is_the_solution_s11_half_s12_and_not_zero() {
    let cf = Cf { p: Params::DEFAULT };
    let m = Model::new(&cf.p);
    println!("  psi    a (derived)     S11/2          b (derived)     S12");
    for psi in [-1.0, -0.6, -0.1, 0.0, 0.05, 0.3, 1.0] {
        let [s11, s12] = cf.alpha(psi);
        // J_2 = (a y₁ + b y₂) W: read a and b back from J_2 at p = M_d e_i (y = e_i).
        let md = cf.md(psi);
        let j2_at = |y: [f64; 2]| {
            let p = [
                md[0][0] * y[0] + md[0][1] * y[1],
                md[1][0] * y[0] + md[1][1] * y[1],
            ];
            // The generated J2 takes q̇ = M⁻¹ p.
            let mi = inv(cf.m(psi));
            let qd = [
                mi[0][0] * p[0] + mi[0][1] * p[1],
                mi[1][0] * p[0] + mi[1][1] * p[1],
            ];
            m.J2(0.3, psi, qd[0], qd[1])[0][1]
        };
        let (a, b) = (j2_at([1.0, 0.0]), j2_at([0.0, 1.0]));
        println!("  {psi:+.2}  {a:+.6e}  {s11:+.6e}  {b:+.6e}  {s12:+.6e}");
        let scale = s11.abs().max(s12.abs());
        assert!((a - s11).abs() <= 1e-6 * scale, "a at {psi}: {a} vs {s11}");
        assert!((b - s12).abs() <= 1e-6 * scale, "b at {psi}: {b} vs {s12}");
        if psi != 0.0 {
            assert!(b.abs() > 1e-3 * scale, "J2 is not zero at {psi}");
        }
    }
}

#[test]
fn predictions_are_section_3() {
    let cf = Cf { p: Params::DEFAULT };
    let m = Model::new(&cf.p);
    // β₀ = e1ᵀ M_d M⁻¹ (1, C M12(0)/g_g)ᵀ at ψ = 0; φ* = θ* = −d/(P β₀).
    let (md, mm) = (cf.md(0.0), cf.m(0.0));
    let t = mul(md, inv(mm));
    let r = [1.0, cf.p.C * mm[0][1] / cf.p.g_g];
    let beta = t[0][0] * r[0] + t[0][1] * r[1];
    let alpha = cf.p.n * cf.p.K_t / cf.p.R_m;
    for d in [0.02, 0.047_384_155_455_904_33] {
        let o = m.predictions(d);
        let phi = -d / (cf.p.P * beta);
        assert!(
            rel(o.x_ida[0], phi, phi.abs()) < 1e-12,
            "{} vs {phi}",
            o.x_ida[0]
        );
        assert_eq!(o.x_ida[1..], [0.0; 3]);
        assert!(rel(o.v_star, d / (2.0 * alpha), d) < 1e-14);
        assert!(rel(o.zeta_star, d / (cf.p.c1 * cf.p.c3), d) < 1e-15);
    }
    // The documented values: β₀ = −15.447, φ* = 0.2590 rad for d = 0.02 N m.
    assert!((beta + 15.447).abs() < 1e-3);
    assert!((m.predictions(0.02).x_ida[0] - 0.2590).abs() < 5e-5);
}
