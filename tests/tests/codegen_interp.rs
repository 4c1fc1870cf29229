//! The generated f64 code (math through libm) returns exactly, bit for bit, what the IR
//! interpreter returns on the unoptimized JSON graph: the passes are exact, hoisting computes
//! the same operations in the same precision, and the emitter writes the same operations.
//! The f32 twin agrees to f32 accuracy on the well-conditioned quantities.

use controller::model::{f32 as m32, f64 as m64};
use idapbc_codegen::parse;

fn model() -> idapbc_codegen::Model {
    parse(
        &std::fs::read(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../controller/model/uips.json"
        ))
        .unwrap(),
    )
    .unwrap()
}

fn states() -> Vec<[f64; 5]> {
    let mut v = Vec::new();
    for th in [-1.3, -0.6, -0.1, 0.0, 0.05, 0.3, 0.9, 1.45] {
        for x in [-1.0, 0.0, 0.4] {
            for (xd, thd) in [(0.0, 0.0), (1.5, -4.0), (-0.3, 2.0)] {
                for zeta in [-5.0, 0.0, 12.0] {
                    v.push([x, th, xd, thd, zeta]);
                }
            }
        }
    }
    v
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

#[test]
fn generated_f64_equals_the_interpreter_bit_for_bit() {
    let json = model();
    let p = m64::Params::DEFAULT;
    let params = p.to_array().to_vec();
    assert_eq!(params, json.default_params());
    let m = m64::Model::new(&p);
    let ev = |name: &str, inputs: &[f64]| -> Vec<f64> {
        json.eval(name, inputs, &params)
            .unwrap()
            .into_iter()
            .flatten()
            .collect()
    };
    let mut checked = 0;
    for s in states() {
        let [x, th, xd, thd, z] = s;
        let q = [x, th];
        let qp = [x, th, xd, thd];
        let cases: Vec<(&str, Vec<f64>, Vec<f64>)> = vec![
            (
                "M_d",
                m.M_d(x, th).into_iter().flatten().collect(),
                ev("M_d", &q),
            ),
            (
                "M_d_inv",
                m.M_d_inv(x, th).into_iter().flatten().collect(),
                ev("M_d_inv", &q),
            ),
            ("Omega_d", vec![m.Omega_d(x, th)], ev("Omega_d", &q)),
            ("g_d", vec![m.g_d(x, th)], ev("g_d", &q)),
            ("H_d", vec![m.H_d(x, th, xd, thd)], ev("H_d", &qp)),
            (
                "J2",
                m.J2(x, th, xd, thd).into_iter().flatten().collect(),
                ev("J2", &qp),
            ),
            (
                "grad_H_d",
                m.grad_H_d(x, th, xd, thd).to_vec(),
                ev("grad_H_d", &qp),
            ),
            ("u_es", vec![m.u_es(x, th, xd, thd)], ev("u_es", &qp)),
            (
                "voltage",
                vec![m.voltage(x, th, xd, thd, z)],
                ev("voltage", &s),
            ),
            (
                "iida_step",
                {
                    let o = m.iida_step(x, th, xd, thd, z);
                    vec![o.v, o.zeta_dot, o.u1, o.H_d]
                },
                ev("iida_step", &s),
            ),
            ("dv_dzeta", vec![m.dv_dzeta()], ev("dv_dzeta", &[])),
        ];
        for (name, got, want) in cases {
            assert_eq!(got.len(), want.len(), "{name}");
            for (g, w) in got.iter().zip(&want) {
                assert!(
                    same(*g, *w),
                    "{name} at {s:?}: generated {g:e}, interpreter {w:e}"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 1000);
}

#[test]
fn generated_f32_agrees_to_f32_accuracy() {
    let m = m64::Model::new(&m64::Params::DEFAULT);
    let m32 = m32::Model::new(&m32::Params::DEFAULT);
    let rel = |a: f64, b: f32| (a - f64::from(b)).abs() / a.abs().max(1e-6);
    for s in states() {
        let [x, th, xd, thd, _] = s;
        let (xf, thf, xdf, thdf) = (x as f32, th as f32, xd as f32, thd as f32);
        let a = m.M_d(x, th);
        let b = m32.M_d(xf, thf);
        for i in 0..2 {
            for j in 0..2 {
                assert!(rel(a[i][j], b[i][j]) < 1e-5, "M_d at {s:?}");
            }
        }
        assert!(rel(m.g_d(x, th), m32.g_d(xf, thf)) < 1e-5, "g_d at {s:?}");
        if th.abs() < 1.0 {
            let h = m.H_d(x, th, xd, thd);
            assert!(rel(h, m32.H_d(xf, thf, xdf, thdf)) < 1e-4, "H_d at {s:?}");
        }
    }
}
