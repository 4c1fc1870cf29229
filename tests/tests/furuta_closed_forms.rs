//! The rotary pendulum's generated M(α), M_d(α), V_d, J_2 and predictions
//! (controller::systems::furuta::f64) against docs/math/furuta.md, computed here independently:
//! J_2 = (α₁ y₁ + α₂ y₂) W with y = M_d⁻¹ p and α = (S₁₁/2, S₁₂),
//! S = M_d (dM⁻¹/dα) M_d + γ2 dM_d/dα, the derivatives by central differences of the closed
//! forms. (The domain guard: tests/tests/controller_guard.rs, for every system.)

use controller::systems::furuta::f64::{Model, Params};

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
    /// (J0, Js, Ja, K, mgl) of section 1.
    fn consts(&self) -> [f64; 5] {
        let p = &self.p;
        let jr = p.Mr * p.Lr * p.Lr / 12.0;
        let jp = p.Mp * p.Lp * p.Lp / 12.0;
        [
            jr + p.Mp * p.Lr * p.Lr,
            p.Mp * p.Lp * p.Lp / 4.0,
            jp + p.Mp * p.Lp * p.Lp / 4.0,
            p.Mp * p.Lr * p.Lp / 2.0,
            p.Mp * p.g * p.Lp / 2.0,
        ]
    }
    fn m(&self, al: f64) -> M2 {
        let [j0, js, ja, k, _] = self.consts();
        let (s, c) = al.sin_cos();
        [[j0 + js * s * s, -k * c], [-k * c, ja]]
    }
    fn gamma1(&self, al: f64) -> f64 {
        let [_, js, _, k, _] = self.consts();
        let kappa = js / (k * self.p.g_g);
        al.cos() / (kappa * al.cos().powi(2) - kappa - self.p.A)
    }
    fn md(&self, al: f64) -> M2 {
        let [j0, js, ja, k, _] = self.consts();
        let (s, c) = al.sin_cos();
        let g1 = self.gamma1(al);
        let b = (j0 + js * s * s) * g1 + k * self.p.g_g * c;
        let cc = -k * c * g1 - ja * self.p.g_g;
        [[self.p.a, b], [b, cc]]
    }
    fn v_d(&self, th: f64, al: f64) -> f64 {
        let [_, js, _, k, mgl] = self.consts();
        let (gg, a) = (self.p.g_g, self.p.A);
        let kappa = js / (k * gg);
        let z = th - (al.sin() * (kappa / a).sqrt()).atan() / (gg * (a * kappa).sqrt());
        mgl / gg * (1.0 - al.cos()) + self.p.P / 2.0 * z * z
    }
    /// α = (S₁₁/2, S₁₂).
    fn alpha(&self, al: f64) -> [f64; 2] {
        let h = 1e-5;
        let d = |f: &dyn Fn(f64) -> M2| -> M2 {
            let (a, b) = (f(al + h), f(al - h));
            [
                [
                    (a[0][0] - b[0][0]) / (2.0 * h),
                    (a[0][1] - b[0][1]) / (2.0 * h),
                ],
                [
                    (a[1][0] - b[1][0]) / (2.0 * h),
                    (a[1][1] - b[1][1]) / (2.0 * h),
                ],
            ]
        };
        let dminv = d(&|x| inv(self.m(x)));
        let dmd = d(&|x| self.md(x));
        let md = self.md(al);
        let t = mul(mul(md, dminv), md);
        let g2 = -self.p.g_g;
        let s = |i: usize, j: usize| t[i][j] + g2 * dmd[i][j];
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
    for i in 0..=36 {
        let al = -0.45 + 0.025 * f64::from(i);
        for th in [-1.2, 0.0, 0.7] {
            let (a, b) = (m.M(th, al), cf.m(al));
            let (c, d) = (m.M_d(th, al), cf.md(al));
            for r in 0..2 {
                for k in 0..2 {
                    assert!(rel(a[r][k], b[r][k], b[0][0].abs()) < 1e-13, "M at {al}");
                    assert!(rel(c[r][k], d[r][k], d[0][0].abs()) < 1e-12, "M_d at {al}");
                }
            }
            let v = cf.v_d(th, al);
            assert!(
                rel(m.V_d(th, al), v, v.abs().max(1e-12)) < 1e-11,
                "V_d at {th}, {al}"
            );
        }
    }
}

#[test]
fn j2_is_the_solution_s11_half_s12_and_not_zero() {
    let cf = Cf { p: Params::DEFAULT };
    let m = Model::new(&cf.p);
    println!("  alpha    a (derived)     S11/2          b (derived)     S12");
    for al in [-0.45, -0.3, -0.1, 0.0, 0.05, 0.2, 0.45] {
        let [s11, s12] = cf.alpha(al);
        // J_2 = (a y₁ + b y₂) W: read a and b back from J_2 at p = M_d e_i (y = e_i).
        let md = cf.md(al);
        let j2_at = |y: [f64; 2]| {
            let p = [
                md[0][0] * y[0] + md[0][1] * y[1],
                md[1][0] * y[0] + md[1][1] * y[1],
            ];
            // The generated J2 takes q̇ = M⁻¹ p.
            let mi = inv(cf.m(al));
            let qd = [
                mi[0][0] * p[0] + mi[0][1] * p[1],
                mi[1][0] * p[0] + mi[1][1] * p[1],
            ];
            m.J2(0.3, al, qd[0], qd[1])[0][1]
        };
        let (a, b) = (j2_at([1.0, 0.0]), j2_at([0.0, 1.0]));
        println!("  {al:+.2}  {a:+.6e}  {s11:+.6e}  {b:+.6e}  {s12:+.6e}");
        let scale = s11.abs().max(s12.abs());
        assert!((a - s11).abs() <= 1e-6 * scale, "a at {al}: {a} vs {s11}");
        assert!((b - s12).abs() <= 1e-6 * scale, "b at {al}: {b} vs {s12}");
        if al != 0.0 {
            assert!(b.abs() > 1e-3 * scale, "J2 is not zero at {al}");
        }
    }
}

#[test]
fn predictions_are_section_3() {
    let cf = Cf { p: Params::DEFAULT };
    let m = Model::new(&cf.p);
    // β = e1ᵀ M_d M⁻¹ (1, −γ1/γ2)ᵀ at α = 0; θ* = −g_d d/(P β).
    let (md, mi) = (cf.md(0.0), inv(cf.m(0.0)));
    let t = mul(md, mi);
    let r = [1.0, -cf.gamma1(0.0) / -cf.p.g_g];
    let beta = t[0][0] * r[0] + t[0][1] * r[1];
    for d in [0.005, 0.0025] {
        let o = m.predictions(d);
        let th = -d / (cf.p.P * beta);
        assert!(
            rel(o.x_ida[0], th, th.abs()) < 1e-12,
            "{} vs {th}",
            o.x_ida[0]
        );
        assert_eq!(o.x_ida[1..], [0.0; 3]);
        assert!(rel(o.v_star, cf.p.Rm / cf.p.kt * d, d) < 1e-14);
    }
    // The documented value: θ* ≈ 1.0695 rad for d = 0.005 N m.
    assert!((m.predictions(0.005).x_ida[0] - 1.0695).abs() < 5e-4);
}
