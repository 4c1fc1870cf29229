//! The generated f64 code (math through libm) returns exactly, bit for bit, what the IR
//! interpreter returns on the unoptimized JSON graph: the passes are exact, hoisting computes
//! the same operations in the same precision, and the emitter writes the same operations.
//! For every system, through the standard interface (`law_step`, `law_diag`, `dv_dzeta`); for
//! the cart-pole also function by function. The f32 twin agrees to f32 accuracy on the
//! cart-pole's well-conditioned quantities.

use controller::systems::uips::{f32 as m32, f64 as m64};
use controller::Law;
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
            ("V_d", vec![m.V_d(x, th)], ev("V_d", &q)),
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

fn same_or_both_nan(got: &[f64], want: &[f64], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}");
    for (g, w) in got.iter().zip(want) {
        assert!(same(*g, *w), "{what}: generated {g:e}, interpreter {w:e}");
    }
}

/// Points of every state input's domain (the model file's), on a small Halton set, the
/// guarded inputs also at their edges.
fn domain_points(json: &idapbc_codegen::Model, names: &[&str]) -> Vec<[f64; 5]> {
    let dom = |n: &str| json.inputs.iter().find(|i| i.name == n).unwrap().domain;
    let halton = |mut i: u64, b: u64| {
        let (mut f, mut r) = (1.0, 0.0);
        while i > 0 {
            f /= b as f64;
            r += f * (i % b) as f64;
            i /= b;
        }
        r
    };
    let doms: Vec<[f64; 2]> = names
        .iter()
        .chain(["zeta"].iter())
        .map(|n| dom(n))
        .collect();
    (1..=400u64)
        .map(|k| {
            let mut p = [0.0; 5];
            for (j, (v, [lo, hi])) in p.iter_mut().zip(&doms).enumerate() {
                let u = match k {
                    1 => 0.0,
                    2 => 1.0,
                    _ => halton(k, [2, 3, 5, 7, 11][j]),
                };
                *v = lo + (hi - lo) * u;
            }
            p
        })
        .collect()
}

/// law_step, law_diag and dv_dzeta of a model against the interpreter on its JSON.
fn law_bit_for_bit<M: Law<T = f64, State = [f64; 4]>>(bytes: &[u8]) {
    let json = parse(bytes).unwrap();
    let p = M::default_params();
    let params: Vec<f64> = M::PARAMS.iter().map(|n| M::param(&p, n).unwrap()).collect();
    assert_eq!(params, json.default_params());
    let m = M::build(&p);
    let ev = |name: &str, inputs: &[f64]| -> Vec<f64> {
        json.eval(name, inputs, &params)
            .unwrap()
            .into_iter()
            .flatten()
            .collect()
    };
    for pt in domain_points(&json, M::STATE) {
        let s = [pt[0], pt[1], pt[2], pt[3]];
        let r = m.step(&s, pt[4]);
        same_or_both_nan(
            &[r.v, r.zeta_dot, r.u1, r.h_d],
            &ev(idapbc_codegen::interface::STEP, &pt),
            "law_step",
        );
        let d = m.diag(&s, pt[4]);
        same_or_both_nan(
            &[d.u_es, d.u_di, d.u_c, d.h_d, d.eps],
            &ev(idapbc_codegen::interface::DIAG, &pt),
            "law_diag",
        );
    }
    same_or_both_nan(
        &[m.dv_dzeta()],
        &ev(idapbc_codegen::interface::DV_DZETA, &[]),
        "dv_dzeta",
    );
}

macro_rules! per_system {
    ($($name:ident),*) => {$(
        #[test]
        fn $name() {
            use controller::systems::$name::{f64, MODEL_JSON};
            law_bit_for_bit::<f64::Model>(MODEL_JSON);
        }
    )*};
}

mod law {
    use super::law_bit_for_bit;
    controller::with_systems!(per_system);
}
