//! The other shipped systems on x86 (iwp, furuta, nxt): CasADi's own C of each one's
//! `iida_step` (`bench/build.rs`, `bench/casadi_c.py --system <name>`, the parameters passed at
//! every call as for the cart-pole's `casadi_c`), and the benchmark states over each one's
//! input domain. The drivers are `examples/x86_<name>.rs` (one binary per system, so that each
//! libm function keeps the callers it has in a firmware), through [`x86_driver!`](crate::x86_driver).

/// The half-widths of the states: the cart-pole's are the host benchmark's ([`crate::states`]);
/// the others, their JSON's input domains (as in `bench/m4/src/lib.rs`).
pub const HALF_UIPS: [f64; 5] = [0.5, 1.2, 2.0, 6.0, 20.0];
/// iwp: (θ, φ, θ̇, φ̇, ζ).
pub const HALF_IWP: [f64; 5] = [1.5, 100.0, 10.0, 400.0, 5.0];
/// Furuta: (θ, α, θ̇, α̇, ζ).
pub const HALF_FURUTA: [f64; 5] = [1.5, 0.45, 10.0, 10.0, 1.0];
/// NXT: (φ, ψ, φ̇, ψ̇, ζ).
pub const HALF_NXT: [f64; 5] = [20.0, 0.98, 20.0, 10.0, 1.0];

/// `n` states uniform in [−half, half] (the generator and order of [`crate::states`]).
#[must_use]
pub fn states_in(half: [f64; 5], n: usize) -> Vec<[f64; 5]> {
    let mut rng = idapbc_rng::SplitMix64::new(0x1da9_bc00_5eed_0001);
    let mut next = move || (rng.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0;
    (0..n)
        .map(|_| {
            let mut s = [0.0; 5];
            for (v, h) in s.iter_mut().zip(half) {
                *v = h * next();
            }
            s
        })
        .collect()
}

/// Whether the other systems' C is linked.
#[must_use]
pub fn available() -> bool {
    cfg!(casadi_c_systems)
}

macro_rules! casadi_fn {
    ($($sys:ident => $f:ident),*) => {
        #[cfg(casadi_c_systems)]
        extern "C" {
            $(fn $f(
                arg: *const *const f64,
                res: *const *mut f64,
                iw: *mut i64,
                w: *mut f64,
                mem: core::ffi::c_int,
            ) -> core::ffi::c_int;)*
        }
        $(
            /// CasADi's `iida_step` of this system: `[v, ζ̇, u1, H_d]` at state `s`, with the
            /// parameters `p` (the JSON order) passed at this call.
            #[inline]
            #[must_use]
            pub fn $sys(p: &[f64; controller::systems::$sys::f64::Params::NAMES.len()], s: &[f64; 5]) -> [f64; 4] {
                #[cfg(casadi_c_systems)]
                {
                    let mut out = [0.0f64; 4];
                    let o = out.as_mut_ptr();
                    let arg = [s.as_ptr(), p.as_ptr()];
                    // SAFETY: the generated signature is (x[5], p[N]) -> four scalars; SX
                    // functions need no work vectors (sz_iw = sz_w = 0).
                    unsafe {
                        let res = [o, o.add(1), o.add(2), o.add(3)];
                        $f(arg.as_ptr(), res.as_ptr(), core::ptr::null_mut(), core::ptr::null_mut(), 0);
                    }
                    out
                }
                #[cfg(not(casadi_c_systems))]
                {
                    let _ = (p, s);
                    [f64::NAN; 4]
                }
            }
        )*
    };
}

/// CasADi's C per system (the cart-pole's is `crate::casadi`'s `casadi_iida_step`).
pub mod casadi {
    casadi_fn!(iwp => casadi_iwp_iida_step, furuta => casadi_furuta_iida_step, nxt => casadi_nxt_iida_step);

    /// The cart-pole's `casadi_c`, in the signature of the others.
    #[inline]
    #[must_use]
    pub fn uips(
        p: &[f64; controller::systems::uips::f64::Params::NAMES.len()],
        s: &[f64; 5],
    ) -> [f64; 4] {
        crate::casadi::step_with(p, s)
    }
}

/// The body of `examples/x86_<name>.rs`: `x86_<name> interleaved` times ours (the product's
/// f64 step, libm) and CasADi's C of the same system in turn (300 rounds of 4096 steps each,
/// the median per step and the median of the rounds' ratios); `x86_<name> <ours|casadi|empty>
/// <n>` runs `n` steps for `bench/callgrind.sh`'s method (Ir(N2) − Ir(N1)).
#[macro_export]
macro_rules! x86_driver {
    ($sys:ident, $half:expr) => {
        use std::hint::black_box;
        use controller::systems::$sys::f64::{Model, Params};

        #[inline(never)]
        fn run(st: &[[f64; 5]], n: usize, step: impl Fn(&[f64; 5]) -> [f64; 4]) -> f64 {
            let mut acc = 0.0f64;
            for i in 0..n {
                let s = black_box(&st[i & 1023]);
                let o = step(s);
                acc += o[0] + o[1] + o[2] + o[3];
            }
            acc
        }

        /// The one caller of `iida_step` in the binary (as a firmware's step function is), so
        /// that LLVM's inlining of libm's functions into it does not depend on how many places
        /// the driver steps from.
        #[inline(never)]
        fn ours_step(m: &Model, s: &[f64; 5]) -> [f64; 4] {
            let o = m.iida_step(s[0], s[1], s[2], s[3], s[4]);
            [o.v, o.zeta_dot, o.u1, o.H_d]
        }

        const BATCH: usize = 4096;
        fn batch(st: &[[f64; 5]], step: &dyn Fn(&[f64; 5]) -> [f64; 4]) -> f64 {
            let t = std::time::Instant::now();
            for i in 0..BATCH {
                black_box(step(black_box(&st[i & 1023])));
            }
            t.elapsed().as_nanos() as f64 / BATCH as f64
        }

        /// The same steps as a dependent chain: θ (input 1) of each step is its state's θ plus
        /// 0 × the previous step's outputs (`x * 0.0` is not folded in IEEE arithmetic), so a
        /// step cannot start before the previous one ends: the time is the step's latency.
        fn chain(st: &[[f64; 5]], step: &dyn Fn(&[f64; 5]) -> [f64; 4]) -> f64 {
            let t = std::time::Instant::now();
            let mut prev = 0.0f64;
            for i in 0..BATCH {
                let mut s = *black_box(&st[i & 1023]);
                s[1] += prev * 0.0;
                let o = step(&s);
                prev = o[0] + o[1] + o[2] + o[3];
            }
            black_box(prev);
            t.elapsed().as_nanos() as f64 / BATCH as f64
        }

        fn median(v: &mut [f64]) -> f64 {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        }

        fn main() -> Result<(), String> {
            let sys = stringify!($sys);
            if !$crate::systems::available() {
                return Err(format!("skipped: the other systems' CasADi C is not built"));
            }
            let mut args = std::env::args().skip(1);
            let usage = || format!("usage: x86_{sys} interleaved | <ours|casadi|empty> <n>");
            let mode = args.next().ok_or_else(usage)?;
            let m = black_box(Model::new(&Params::DEFAULT));
            let p = black_box(Params::DEFAULT.to_array());
            let st = $crate::systems::states_in($half, 1024);
            let ours = |s: &[f64; 5]| ours_step(&m, s);
            let theirs = |s: &[f64; 5]| $crate::systems::casadi::$sys(&p, s);
            // The two agree (relative 1e-9) before anything is timed.
            for s in &st {
                let (a, b) = (ours(s), theirs(s));
                for k in 0..4 {
                    if (a[k] - b[k]).abs() > 1e-9 * a[k].abs().max(1.0) {
                        return Err(format!("{sys}: output {k} at {s:?}: {} vs {}", a[k], b[k]));
                    }
                }
            }
            if mode == "interleaved" {
                const ROUNDS: usize = 300;
                let (mut to, mut tc, mut lo, mut lc) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
                for _ in 0..ROUNDS {
                    to.push(batch(&st, &ours));
                    tc.push(batch(&st, &theirs));
                    lo.push(chain(&st, &ours));
                    lc.push(chain(&st, &theirs));
                }
                let ratio = |a: &[f64], c: &[f64]| {
                    let mut r: Vec<f64> = a.iter().zip(c).map(|(a, c)| a / c).collect();
                    median(&mut r)
                };
                println!(
                    "{sys}: interleaved, {ROUNDS} rounds of {BATCH}: independent steps: ours {:.2} ns, casadi_c {:.2} ns, median ratio {:.3}; \
                     chained steps (latency): ours {:.2} ns, casadi_c {:.2} ns, median ratio {:.3}; chained/independent: ours {:.3}, casadi_c {:.3}",
                    median(&mut to.clone()),
                    median(&mut tc.clone()),
                    ratio(&to, &tc),
                    median(&mut lo.clone()),
                    median(&mut lc.clone()),
                    ratio(&lo, &lc),
                    ratio(&lo, &to),
                    ratio(&lc, &tc),
                );
                return Ok(());
            }
            let n: usize = args.next().and_then(|s| s.parse().ok()).ok_or_else(usage)?;
            let acc = match mode.as_str() {
                "empty" => run(&st, n, |s| [s[0], s[1], s[2], s[3]]),
                "ours" => run(&st, n, ours),
                "casadi" => run(&st, n, theirs),
                _ => return Err(usage()),
            };
            println!("{sys} {mode} {n} {acc}");
            Ok(())
        }
    };
}
