//! The callgrind driver: `callgrind <implementation> <n>` runs `n` iIDA-PBC steps of one
//! implementation over the benchmark states (cycling through `idapbc_bench::N_STATES` of
//! them) and prints a checksum. `bench/callgrind.sh` runs it under
//! `valgrind --tool=callgrind` at two values of `n` and divides the difference of the
//! instruction counts by the difference of `n` (which cancels start-up and set-up), then
//! subtracts the same figure for `empty` (the loop alone: load a state, add four numbers).
//!
//! Implementations: `empty` and those of `idapbc_bench::NAMES` but the `_recip` ones, which
//! `examples/callgrind_recip.rs` runs: with one caller of libm's `log` (and `logf`) per
//! binary, LLVM inlines it into each as it would into a firmware's single call site; with
//! two, it calls it, and the spills around the call add some 40 instructions per step.

use std::hint::black_box;

use idapbc_bench::{casadi, handwritten, states, states_f32, Impls, NAMES, N_STATES};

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
    let usage = || format!("usage: callgrind <empty|{}> <n>", NAMES.join("|"));
    let name = args.next().ok_or_else(usage)?;
    let n: usize = args.next().and_then(|s| s.parse().ok()).ok_or_else(usage)?;
    let imps = black_box(Impls::new());
    let s64 = states(N_STATES);
    let s32 = states_f32(N_STATES);
    let acc = match name.as_str() {
        "empty" => run(&s64, n, |s| [s[0], s[1], s[2], s[3]]),
        "generated_f64_libm" => run(&s64, n, |s| {
            let o = imps.gen_f64.iida_step(s[0], s[1], s[2], s[3], s[4]);
            [o.v, o.zeta_dot, o.u1, o.H_d]
        }),
        "generated_f32_libm" => run(&s32, n, |s| {
            let o = imps.gen_f32.iida_step(s[0], s[1], s[2], s[3], s[4]);
            [o.v, o.zeta_dot, o.u1, o.H_d]
        }),
        "generated_f64_std" => run(&s64, n, |s| {
            let o = imps.std_f64.iida_step(s[0], s[1], s[2], s[3], s[4]);
            [o.v, o.zeta_dot, o.u1, o.H_d]
        }),
        "generated_f32_std" => run(&s32, n, |s| {
            let o = imps.std_f32.iida_step(s[0], s[1], s[2], s[3], s[4]);
            [o.v, o.zeta_dot, o.u1, o.H_d]
        }),
        "nalgebra_f64" => run(&s64, n, |s| {
            handwritten::iida_step(&imps.params, *s).unwrap_or([f64::NAN; 4])
        }),
        "casadi_c" => {
            let c = imps.casadi.as_ref().map_err(|e| format!("skipped: {e}"))?;
            run(&s64, n, |s| c.step(s))
        }
        "casadi_c_hoisted" => {
            let c = imps
                .casadi_hoisted
                .as_ref()
                .map_err(|e| format!("skipped: {e}"))?;
            run(&s64, n, |s| c.step(s))
        }
        _ => return Err(usage()),
    };
    let _ = casadi::STATS;
    println!("{name} {n} {acc}");
    Ok(())
}
