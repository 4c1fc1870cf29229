//! Every system's checked-in f32 law (`src/systems/<name>.rs`, through `controller::impl_law!`)
//! against its f64 twin (`controller::systems::<name>::f64`, the same JSON through the same
//! codegen) over the model's design domain: the outputs of `law_step` (v, ζ̇, u1, H_d) and
//! `law_diag`. The states are rounded to f32 first and the f64 twin gets exactly those values,
//! so the figures measure the f32 arithmetic alone.
//!
//! The error of an output at a point is |y32 − y64| / max(|y64|, 1 % of the output's median
//! magnitude over the points): relative, except near a zero crossing, where any
//! finite-precision evaluation of a cancelling sum has an unbounded relative error.
//! (`accuracy.rs` checks every function of the cart-pole's file the same way.)

use controller::Law;

const BOUND: f64 = 1e-3;
const FLOOR: f64 = 1e-2;

fn halton(mut i: u64, b: u64) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

/// Outputs of law_step and law_diag, in f32 and f64, at `n` points of the domain.
fn outputs<M32, M64>(json: &[u8], n: u64) -> Vec<(Vec<f64>, Vec<f64>)>
where
    M32: Law<T = f32, State = [f32; 4]>,
    M64: Law<T = f64, State = [f64; 4]>,
{
    let model = idapbc_codegen::parse(json).unwrap();
    let dom: Vec<[f64; 2]> = M64::STATE
        .iter()
        .chain(["zeta"].iter())
        .map(|s| model.inputs.iter().find(|i| i.name == *s).unwrap().domain)
        .collect();
    let (a, b) = (
        M32::build(&M32::default_params()),
        M64::build(&M64::default_params()),
    );
    (1..=n)
        .map(|k| {
            let x: Vec<f32> = dom
                .iter()
                .zip([2, 3, 5, 7, 11])
                .map(|([lo, hi], base)| (lo + (hi - lo) * halton(k, base)) as f32)
                .collect();
            let s32 = [x[0], x[1], x[2], x[3]];
            let s64 = s32.map(f64::from);
            let (r32, d32) = (a.step(&s32, x[4]), a.diag(&s32, x[4]));
            let (r64, d64) = (b.step(&s64, f64::from(x[4])), b.diag(&s64, f64::from(x[4])));
            let f = |v: [f32; 9]| v.map(f64::from).to_vec();
            (
                f([
                    r32.v,
                    r32.zeta_dot,
                    r32.u1,
                    r32.h_d,
                    d32.u_es,
                    d32.u_di,
                    d32.u_c,
                    d32.h_d,
                    d32.eps,
                ]),
                vec![
                    r64.v,
                    r64.zeta_dot,
                    r64.u1,
                    r64.h_d,
                    d64.u_es,
                    d64.u_di,
                    d64.u_c,
                    d64.h_d,
                    d64.eps,
                ],
            )
        })
        .collect()
}

fn worst(rows: &[(Vec<f64>, Vec<f64>)]) -> [f64; 9] {
    let mut w = [0.0f64; 9];
    for j in 0..9 {
        let mut mags: Vec<f64> = rows.iter().map(|r| r.1[j].abs()).collect();
        mags.sort_by(f64::total_cmp);
        let typ = mags[mags.len() / 2];
        for (a, b) in rows {
            assert!(
                a[j].is_finite() && b[j].is_finite(),
                "output {j}: {} vs {}",
                a[j],
                b[j]
            );
            let den = b[j].abs().max(FLOOR * typ);
            if den > 0.0 {
                w[j] = w[j].max((a[j] - b[j]).abs() / den);
            } else {
                assert_eq!(a[j], b[j]);
            }
        }
    }
    w
}

macro_rules! per_system {
    ($($name:ident),*) => {$(
        #[test]
        fn $name() {
            let rows = outputs::<idapbc_firmware::systems::$name::Model, controller::systems::$name::f64::Model>(
                controller::systems::$name::MODEL_JSON,
                20_000,
            );
            let w = worst(&rows);
            let names = ["v", "zeta_dot", "u1", "H_d", "u_es", "u_di", "u_c", "H_d (diag)", "eps"];
            for (n, e) in names.iter().zip(w) {
                eprintln!("{}: {n:10} {e:.2e}", stringify!($name));
            }
            let (j, e) = w.iter().enumerate().fold((0, 0.0f64), |m, (j, &e)| if e > m.1 { (j, e) } else { m });
            assert!(e < BOUND, "{}: f32 relative error {e:e} of {} above {BOUND:e}", stringify!($name), names[j]);
        }
    )*};
}

controller::with_systems!(per_system);
