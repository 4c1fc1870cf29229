//! Properties of the cart-pole's generated controller against hand-written evaluations of
//! docs/math/uips.md.

use controller::systems::uips::f64::{Model, Params};
use nalgebra::{Matrix2, Vector2};
use plant::PlantModel;
use proptest::prelude::*;

/// The spec's formulas (sections 1, 3, 4), written out by hand, for the property tests only.
struct Spec {
    p: Params,
}

struct SpecOut {
    f1: f64,
    g1: f64,
    g_d: f64,
    u_es: f64,
    u_di: f64,
    u_c: f64,
    zeta_dot: f64,
}

impl Spec {
    fn eval(&self, x: f64, th: f64, xd: f64, thd: f64, zeta: f64) -> SpecOut {
        let p = &self.p;
        let (s, c) = th.sin_cos();
        let delta = p.M + p.J / p.r + p.m * s * s;
        let b_x = p.b1 + p.B / p.r + p.kt * p.kt / (p.R * p.r);
        let f1 = (-p.m * p.l * thd * thd * s - b_x * xd
            + c * (p.m * p.g * p.l * s - p.b2 * thd) / p.l)
            / delta;
        let g1 = (p.kt / p.R) / delta;
        let g_d = 1.0 / delta;
        let (k, l) = (p.k, p.l);
        let gv = Vector2::new(1.0, c / l);
        let md = Matrix2::new(
            k * c,
            k / (2.0 * l) * c * c,
            k / (2.0 * l) * c * c,
            k / (3.0 * l * l) * c * c * c,
        );
        let mdi = md
            .try_inverse()
            .expect("M_d is invertible for |theta| < pi/2");
        let pv = Vector2::new(xd, thd);
        let w = Matrix2::new(0.0, 1.0, -1.0, 0.0);
        let a = k * k / (12.0 * l * l) * s * c.powi(3);
        let j2 = w * (a * (pv.transpose() * mdi * gv)[0]);
        let dmd = -k * s * gv * gv.transpose(); // inertia ODE: dM_d/dθ = −k sin θ G Gᵀ
        let sec = 1.0 / c;
        let z = x - 3.0 * l * (sec + th.tan()).ln();
        let grad_q_omega_d = Vector2::new(
            p.P * z,
            6.0 * p.g * l / k * sec * sec * th.tan() - 3.0 * l * p.P * z * sec,
        );
        let mdi_p = mdi * pv;
        let grad_q_kin = Vector2::new(0.0, -0.5 * (mdi_p.transpose() * dmd * mdi_p)[0]);
        let grad_q_hd = grad_q_kin + grad_q_omega_d;
        let grad_q_h = Vector2::new(0.0, -p.g / l * s);
        let g_plus = gv.transpose() / gv.norm_squared();
        let u_es = (g_plus * (grad_q_h - md * grad_q_hd + j2 * mdi_p))[0];
        let gt_mdi_p = (gv.transpose() * mdi_p)[0];
        let u_di = -p.K_v * gt_mdi_p;
        let gt_p = xd + c / l * thd;
        let u_c = -p.c1 * p.c3 * g_d * (p.c2 * gt_p - zeta);
        let dmat = Matrix2::new(0.0, 0.0, 0.0, p.b2 / (p.m * l * l));
        let inner = -md * grad_q_hd + (j2 - p.K_v_hat * gv * gv.transpose() - dmat * md) * mdi_p;
        let zeta_dot =
            p.c2 * (gv.transpose() * inner)[0] - p.c1 * g_d * gt_mdi_p - p.c2 * s / l * thd * thd;
        SpecOut {
            f1,
            g1,
            g_d,
            u_es,
            u_di,
            u_c,
            zeta_dot,
        }
    }
}

fn close(a: f64, b: f64, scale: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * scale.max(1e-300)
}

prop_compose! {
    fn gains()(k in 0.5f64..10.0, pp in 1.0f64..20.0, kv in 0.0f64..30.0, kvh in 0.0f64..30.0,
               c1 in 0.0f64..1.0, c2 in 0.0f64..1.0, c3 in 0.0f64..2.0) -> Params {
        Params { k, P: pp, K_v: kv, K_v_hat: kvh, c1, c2, c3, ..Params::DEFAULT }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// The generated u1 (37) and voltage (10) equal the spec's formulas by hand.
    #[test]
    fn u1_and_voltage_equal_the_spec(p in gains(), x in -1.0f64..1.0, th in -1.45f64..1.45,
                                     xd in -2.0f64..2.0, thd in -6.0f64..6.0, zeta in -20.0f64..20.0) {
        let m = Model::new(&p);
        let spec = Spec { p }.eval(x, th, xd, thd, zeta);
        let u1 = spec.u_es + spec.u_di + spec.u_c;
        let scale = spec.u_es.abs() + spec.u_di.abs() + spec.u_c.abs();
        let got = m.iida_step(x, th, xd, thd, zeta);
        prop_assert!(close(got.u1, u1, scale, 1e-9), "u1 {} vs {}", got.u1, u1);
        prop_assert!(close(m.u1(x, th, xd, thd, zeta), u1, scale, 1e-9));
        let v = (u1 - spec.f1) / spec.g1;
        let vscale = (scale + spec.f1.abs()) / spec.g1;
        prop_assert!(close(got.v, v, vscale, 1e-9), "v {} vs {}", got.v, v);
        prop_assert!(close(m.voltage(x, th, xd, thd, zeta), v, vscale, 1e-9));
        prop_assert!(close(m.g_d(x, th), spec.g_d, spec.g_d, 1e-14));
        prop_assert!(close(got.zeta_dot, spec.zeta_dot, spec.zeta_dot.abs() + scale, 1e-8),
                     "zeta_dot {} vs {}", got.zeta_dot, spec.zeta_dot);
    }

    /// With D = 0 (b2 = 0), u = 0 and d = 0: dH_d/dt = −K_v (Gᵀ M_d⁻¹ p)² along the closed
    /// loop (16). The accelerations come from the independent plant (9) driven by the
    /// generated voltage.
    #[test]
    fn energy_decreases_by_the_injected_damping(k in 0.5f64..10.0, pp in 1.0f64..20.0, kv in 0.0f64..30.0,
                                                x in -1.0f64..1.0, th in -1.45f64..1.45,
                                                xd in -2.0f64..2.0, thd in -6.0f64..6.0) {
        let p = Params { b2: 0.0, k, P: pp, K_v: kv, c1: 0.0, c2: 0.0, c3: 0.0, ..Params::DEFAULT };
        let m = Model::new(&p);
        let v = m.voltage(x, th, xd, thd, 0.0);
        let pl = plant::systems::uips::UipsParams { b2: 0.0, ..plant::systems::uips::UipsParams::paper() };
        let plant = plant::systems::uips::Uips::new(pl, plant::systems::uips::Convention::Paper).unwrap();
        let [xdd, thdd] = plant.accel(&[x, th, xd, thd], v, 0.0);
        let grad = m.grad_H_d(x, th, xd, thd);
        let rate = [xd, thd, xdd, thdd];
        let dhd: f64 = grad.iter().zip(rate).map(|(g, r)| g * r).sum();
        let scale: f64 = grad.iter().zip(rate).map(|(g, r)| (g * r).abs()).sum();
        let gt_mdi_p = grad[2] + th.cos() / p.l * grad[3];
        let expected = -kv * gt_mdi_p * gt_mdi_p;
        prop_assert!(close(dhd, expected, scale, 1e-8), "dH_d/dt {} vs {} (scale {})", dhd, expected, scale);
    }
}

/// At rest at the origin with d = 0: ζ̇ = 0 and v = 0, for any gains.
#[test]
fn rest_at_the_origin_is_an_equilibrium() {
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    runner
        .run(&gains(), |p| {
            let out = Model::new(&p).iida_step(0.0, 0.0, 0.0, 0.0, 0.0);
            prop_assert_eq!(out.zeta_dot, 0.0);
            prop_assert_eq!(out.v, 0.0);
            prop_assert_eq!(out.H_d, 0.0);
            Ok(())
        })
        .unwrap();
}
