//! The inertia-wheel pendulum's generated M_d, V_d, J_2, g_d, p = M q̇ and the predictions
//! (controller::systems::iwp::f64) against the closed forms of docs/math/iwp.md, typed here
//! independently, to a relative 1e-12.

use controller::systems::iwp::f64::{Model, Params};

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(f64::MIN_POSITIVE)
}

fn sets() -> [Params; 2] {
    [
        Params::DEFAULT,
        Params {
            I1: 0.06,
            I2: 0.003,
            a1: 2.0,
            a2: -5.0,
            a3: 20.0,
            P: 1e-4,
            ..Params::DEFAULT
        },
    ]
}

#[test]
fn inertia_potential_and_j2() {
    for p in sets() {
        let m = Model::new(&p);
        // γ = G⊥ M_d M⁻¹ and z of section 2.
        let (g1, g2) = ((p.a1 + p.a2) / p.I1, (p.a2 + p.a3) / p.I2);
        assert!(g1 < 0.0, "the origin is a minimum only for a1 + a2 < 0");
        for i in 0..=40 {
            let th = -1.5 + 0.075 * f64::from(i);
            for phi in [-60.0, -3.0, 0.0, 0.7, 45.0] {
                let md = m.M_d(th, phi);
                assert_eq!(md, [[p.a1, p.a2], [p.a2, p.a3]]);
                let z = phi - g2 / g1 * th;
                // iwp.md's V_d less its value m3/γ1 at q*: the engine puts V_d(q*) = 0.
                let vd = p.m3 / g1 * (th.cos() - 1.0) + p.P / 2.0 * z * z;
                let scale = (p.m3 / g1).abs() + (p.P / 2.0 * z * z).abs();
                assert!(rel(m.V_d(th, phi), vd, scale) < 1e-12, "V_d at {th}, {phi}");
                for (thd, phd) in [(0.0, 0.0), (1.5, -200.0), (-4.0, 350.0)] {
                    // Constant M and M_d: the kinetic PDE holds with J_2 = 0.
                    assert_eq!(m.J2(th, phi, thd, phd), [[0.0; 2]; 2]);
                    assert_eq!(m.g_d(th, phi), 1.0);
                    assert_eq!(m.M(th, phi), [[p.I1, 0.0], [0.0, p.I2]]);
                }
            }
        }
    }
}

#[test]
fn predictions_are_section_3() {
    for p in sets() {
        let m = Model::new(&p);
        for d in [0.1, 0.23, -0.05] {
            let o = m.predictions(d);
            let det = p.a1 * p.a3 - p.a2 * p.a2;
            let phi = -p.I2 * (p.a1 + p.a2) * d / (p.P * det);
            assert_eq!(o.x_ida[0], 0.0);
            assert!(
                rel(o.x_ida[1], phi, phi.abs()) < 1e-14,
                "{} vs {phi}",
                o.x_ida[1]
            );
            assert_eq!(o.x_iida, [0.0; 4]);
            assert!(rel(o.zeta_star, d / (p.c1 * p.c3), d.abs()) < 1e-14);
            assert_eq!(o.u_star, d);
            assert!(rel(o.v_star, p.R / p.kt * d, d.abs()) < 1e-14);
        }
    }
}

#[test]
fn the_voltage_is_the_feedback_equivalence() {
    // v = (R/kt) u1 + kt (φ̇ − θ̇), section 1.
    let p = Params::DEFAULT;
    let m = Model::new(&p);
    for s in [[0.1, 0.4, -0.3, 12.0], [-0.7, 30.0, 2.0, -150.0]] {
        let o = m.law_step(&s, 0.02);
        let v = p.R / p.kt * o.u1 + p.kt * (s[3] - s[2]);
        assert!(rel(o.v, v, v.abs().max(1.0)) < 1e-12, "{} vs {v}", o.v);
    }
}
