//! The cart-pole's generated M_d, M_d⁻¹, V_d (Ω_d), H_d, J_2 and g_d
//! (controller::systems::uips::f64, expanded from controller/model/uips.json) against the
//! closed forms of docs/math/uips.md, typed here independently, on a
//! grid of θ, x and p, to a relative 1e-12.
//!
//! "Relative" is taken against the magnitude of the quantity: for a matrix, its largest
//! entry; for J_2, whose entries vanish with sin θ, the magnitude of a(θ)/sin θ · pᵀM_d⁻¹G
//! (the same expression without its vanishing factor).

use controller::systems::uips::f64::{Model, Params};

const TOL: f64 = 1e-12;

struct Cf {
    p: Params,
}

impl Cf {
    fn md(&self, th: f64) -> [[f64; 2]; 2] {
        let (k, l, c) = (self.p.k, self.p.l, th.cos());
        // Spec section 3, Table II step 2.
        [
            [k * c, k / (2.0 * l) * c * c],
            [k / (2.0 * l) * c * c, k / (3.0 * l * l) * c * c * c],
        ]
    }
    fn md_inv(&self, th: f64) -> [[f64; 2]; 2] {
        let (k, l, c) = (self.p.k, self.p.l, th.cos());
        let det = k * k * c.powi(4) / (12.0 * l * l);
        [
            [
                k / (3.0 * l * l) * c.powi(3) / det,
                -k / (2.0 * l) * c * c / det,
            ],
            [-k / (2.0 * l) * c * c / det, k * c / det],
        ]
    }
    fn omega_d(&self, x: f64, th: f64) -> f64 {
        let (g, l, k, pp) = (self.p.g, self.p.l, self.p.k, self.p.P);
        let sec = 1.0 / th.cos();
        let z = x - 3.0 * l * (sec + th.tan()).ln();
        (3.0 * g * l / k) * (sec * sec - 1.0) + pp / 2.0 * z * z
    }
    fn h_d(&self, x: f64, th: f64, p: [f64; 2]) -> f64 {
        let mi = self.md_inv(th);
        let kin =
            p[0] * (mi[0][0] * p[0] + mi[0][1] * p[1]) + p[1] * (mi[1][0] * p[0] + mi[1][1] * p[1]);
        0.5 * kin + self.omega_d(x, th)
    }
    /// J_2 = a(θ) (pᵀ M_d⁻¹ G) W, and the scale of its entries without the factor sin θ.
    fn j2(&self, th: f64, p: [f64; 2]) -> ([[f64; 2]; 2], f64) {
        let (k, l) = (self.p.k, self.p.l);
        let mi = self.md_inv(th);
        let gv = [1.0, th.cos() / l];
        let s = p[0] * (mi[0][0] * gv[0] + mi[0][1] * gv[1])
            + p[1] * (mi[1][0] * gv[0] + mi[1][1] * gv[1]);
        let a_over_sin = k * k / (12.0 * l * l) * th.cos().powi(3);
        let a = a_over_sin * th.sin();
        ([[0.0, a * s], [-a * s, 0.0]], (a_over_sin * s).abs())
    }
    fn g_d(&self, th: f64) -> f64 {
        let p = &self.p;
        1.0 / (p.M + p.J / p.r + p.m * th.sin() * th.sin())
    }
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(f64::MIN_POSITIVE)
}

fn mat_rel(a: [[f64; 2]; 2], b: [[f64; 2]; 2], scale: f64) -> f64 {
    let mut worst = 0.0f64;
    for i in 0..2 {
        for j in 0..2 {
            worst = worst.max(rel(a[i][j], b[i][j], scale));
        }
    }
    worst
}

fn mat_scale(m: [[f64; 2]; 2]) -> f64 {
    m.iter().flatten().fold(0.0f64, |s, v| s.max(v.abs()))
}

fn grid() -> impl Iterator<Item = (f64, f64, [f64; 2])> {
    let thetas: Vec<f64> = (0..=28).map(|i| -1.4 + 0.1 * f64::from(i)).collect();
    let xs = [-1.0, -0.3, 0.0, 0.25, 1.0];
    let ps = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [-0.7, 2.5], [2.0, -6.0]];
    thetas.into_iter().flat_map(move |th| {
        xs.into_iter()
            .flat_map(move |x| ps.into_iter().map(move |p| (th, x, p)))
    })
}

/// Runs `check` on every grid point for several parameter sets and returns the worst error.
fn worst(check: impl Fn(&Model, &Cf, f64, f64, [f64; 2]) -> f64) -> f64 {
    let sets = [
        Params::DEFAULT,
        Params {
            k: 1.0,
            P: 1.0,
            K_v: 1.0,
            ..Params::DEFAULT
        },
        Params {
            k: 10.0,
            P: 15.0,
            M: 0.1293,
            J: 3.8704e-5,
            kt: 0.065,
            R: 0.7878,
            ..Params::DEFAULT
        },
    ];
    let mut w = 0.0f64;
    for p in sets {
        let m = Model::new(&p);
        let cf = Cf { p };
        for (th, x, pv) in grid() {
            let e = check(&m, &cf, th, x, pv);
            assert!(e.is_finite(), "non-finite error at θ={th} x={x} p={pv:?}");
            w = w.max(e);
        }
    }
    w
}

#[test]
fn m_d() {
    let w = worst(|m, cf, th, x, _| {
        let cf_v = cf.md(th);
        mat_rel(m.M_d(x, th), cf_v, mat_scale(cf_v))
    });
    eprintln!("M_d: worst relative error {w:e}");
    assert!(w <= TOL, "M_d: worst relative error {w:e}");
}

#[test]
fn m_d_inv() {
    let w = worst(|m, cf, th, x, _| {
        let cf_v = cf.md_inv(th);
        mat_rel(m.M_d_inv(x, th), cf_v, mat_scale(cf_v))
    });
    eprintln!("M_d_inv: worst relative error {w:e}");
    assert!(w <= TOL, "M_d_inv: worst relative error {w:e}");
}

#[test]
fn omega_d() {
    let w = worst(|m, cf, th, x, _| {
        let v = cf.omega_d(x, th);
        // Ω_d vanishes at q = 0: measure against its two terms' magnitudes.
        let sec = 1.0 / th.cos();
        let z = x - 3.0 * cf.p.l * (sec + th.tan()).ln();
        let scale = (3.0 * cf.p.g * cf.p.l / cf.p.k * (sec * sec - 1.0)).abs()
            + (cf.p.P / 2.0 * z * z).abs();
        rel(m.V_d(x, th), v, scale.max(v.abs()))
    });
    eprintln!("V_d: worst relative error {w:e}");
    assert!(w <= TOL, "V_d: worst relative error {w:e}");
}

#[test]
fn h_d() {
    let w = worst(|m, cf, th, x, p| {
        let v = cf.h_d(x, th, p);
        let scale = v.abs().max(cf.omega_d(x, th).abs());
        rel(m.H_d(x, th, p[0], p[1]), v, scale)
    });
    eprintln!("H_d: worst relative error {w:e}");
    assert!(w <= TOL, "H_d: worst relative error {w:e}");
}

#[test]
fn j2() {
    let w = worst(|m, cf, th, x, p| {
        let (v, scale) = cf.j2(th, p);
        mat_rel(m.J2(x, th, p[0], p[1]), v, scale.max(mat_scale(v)))
    });
    eprintln!("J2: worst relative error {w:e}");
    assert!(w <= TOL, "J2: worst relative error {w:e}");
}

#[test]
fn g_d() {
    let w = worst(|m, cf, th, x, _| {
        let v = cf.g_d(th);
        rel(m.g_d(x, th), v, v.abs())
    });
    eprintln!("g_d: worst relative error {w:e}");
    assert!(w <= TOL, "g_d: worst relative error {w:e}");
}
