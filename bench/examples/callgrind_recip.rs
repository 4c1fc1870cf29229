//! The callgrind driver of the `reciprocals` variants (`generated_f64_recip`,
//! `generated_f32_recip`): `callgrind_recip <implementation> <n>`, as `examples/callgrind.rs`
//! (a binary of its own, so that libm's `log` keeps a single caller; see there).

use std::hint::black_box;

use idapbc_bench::{states, states_f32, Impls, N_STATES};

#[inline(never)]
fn run<T: Copy + Into<f64>>(st: &[[T; 5]], n: usize, step: impl Fn(&[T; 5]) -> [T; 4]) -> f64 {
    let mut acc = 0.0f64;
    for i in 0..n {
        let s = black_box(&st[i & (N_STATES - 1)]);
        let o = step(s);
        acc += o[0].into() + o[1].into() + o[2].into() + o[3].into();
    }
    acc
}

fn main() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let usage =
        || "usage: callgrind_recip <empty|generated_f64_recip|generated_f32_recip> <n>".to_string();
    let name = args.next().ok_or_else(usage)?;
    let n: usize = args.next().and_then(|s| s.parse().ok()).ok_or_else(usage)?;
    let imps = black_box(Impls::new());
    let s64 = states(N_STATES);
    let s32 = states_f32(N_STATES);
    let acc = match name.as_str() {
        "empty" => run(&s64, n, |s| [s[0], s[1], s[2], s[3]]),
        "generated_f64_recip" => run(&s64, n, |s| {
            let o = imps.fast_f64.iida_step(s[0], s[1], s[2], s[3], s[4]);
            [o.v, o.zeta_dot, o.u1, o.H_d]
        }),
        "generated_f32_recip" => run(&s32, n, |s| {
            let o = imps.fast_f32.iida_step(s[0], s[1], s[2], s[3], s[4]);
            [o.v, o.zeta_dot, o.u1, o.H_d]
        }),
        _ => return Err(usage()),
    };
    println!("{name} {n} {acc}");
    Ok(())
}
