// The body of benches/step.rs and benches/step_recip.rs, which set `GROUP` and `RECIP`
// (`include!`d: each bench binary compiles only its own implementations, so that libm's `log`
// keeps a single f64 caller and LLVM inlines it as in a firmware; see examples/callgrind.rs).

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

use criterion::{BenchmarkGroup, Criterion};
use idapbc_bench::{casadi, handwritten, states, states_f32, Impls, NAMES, N_STATES};

/// Times `step` on the benchmark states, one state per iteration, the next one each time.
fn bench_one<T: Copy, O>(
    g: &mut BenchmarkGroup<'_, criterion::measurement::WallTime>,
    ran: &mut Vec<&'static str>,
    name: &'static str,
    st: &[[T; 5]],
    step: impl Fn(&[T; 5]) -> O,
) {
    let mut i = 0usize;
    g.bench_function(name, |b| {
        b.iter(|| {
            let s = black_box(&st[i & (N_STATES - 1)]);
            i = i.wrapping_add(1);
            step(s)
        })
    });
    ran.push(name);
}

fn benches(c: &mut Criterion) -> Vec<&'static str> {
    let imps = Impls::new();
    let s64 = states(N_STATES);
    let s32 = states_f32(N_STATES);
    let mut ran = Vec::new();
    let mut g = c.benchmark_group(GROUP);
    g.warm_up_time(Duration::from_secs(2))
        .measurement_time(Duration::from_secs(4));
    if RECIP {
        bench_one(&mut g, &mut ran, NAMES[4], &s64, |s| {
            imps.fast_f64.iida_step(s[0], s[1], s[2], s[3], s[4])
        });
        bench_one(&mut g, &mut ran, NAMES[5], &s32, |s| {
            imps.fast_f32.iida_step(s[0], s[1], s[2], s[3], s[4])
        });
    } else {
        bench_one(&mut g, &mut ran, NAMES[0], &s64, |s| {
            imps.gen_f64.iida_step(s[0], s[1], s[2], s[3], s[4])
        });
        bench_one(&mut g, &mut ran, NAMES[1], &s32, |s| {
            imps.gen_f32.iida_step(s[0], s[1], s[2], s[3], s[4])
        });
        bench_one(&mut g, &mut ran, NAMES[2], &s64, |s| {
            imps.std_f64.iida_step(s[0], s[1], s[2], s[3], s[4])
        });
        bench_one(&mut g, &mut ran, NAMES[3], &s32, |s| {
            imps.std_f32.iida_step(s[0], s[1], s[2], s[3], s[4])
        });
        bench_one(&mut g, &mut ran, NAMES[6], &s64, |s| {
            handwritten::iida_step(&imps.params, *s)
        });
    }
    match (&imps.casadi, &imps.casadi_hoisted) {
        (Ok(full), Ok(hoisted)) => {
            bench_one(&mut g, &mut ran, NAMES[7], &s64, |s| full.step(s));
            bench_one(&mut g, &mut ran, NAMES[8], &s64, |s| hoisted.step(s));
        }
        (Err(why), _) | (_, Err(why)) => {
            println!("{GROUP}/casadi_c: skipped: {why}");
            println!("{GROUP}/casadi_c_hoisted: skipped: {why}");
        }
    }
    g.finish();
    ran
}

/// Criterion's directory: `$CRITERION_HOME`, else `<target dir>/criterion` (this binary is
/// `<target dir>/<profile>/deps/step-…`).
fn criterion_dir() -> PathBuf {
    if let Some(h) = std::env::var_os("CRITERION_HOME") {
        return PathBuf::from(h);
    }
    if let Some(t) = std::env::var_os("CARGO_TARGET_DIR") {
        return PathBuf::from(t).join("criterion");
    }
    std::env::current_exe()
        .ok()
        .and_then(|e| Some(e.parent()?.parent()?.parent()?.join("criterion")))
        .unwrap_or_else(|| PathBuf::from("target/criterion"))
}

/// The median (ns) criterion wrote for `name` in this run.
fn median_ns(dir: &std::path::Path, name: &str) -> Option<f64> {
    let path = dir
        .join(GROUP)
        .join(name)
        .join("new")
        .join("estimates.json");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(path).ok()?).ok()?;
    v["median"]["point_estimate"].as_f64()
}

fn print_ratios(dir: &std::path::Path, ran: &[&str]) {
    let base = ran
        .contains(&"casadi_c")
        .then(|| median_ns(dir, "casadi_c"))
        .flatten();
    println!();
    println!("{GROUP}: medians and ratios against CasADi's C (casadi_c)");
    println!(
        "{:<22} {:>12} {:>10}",
        "implementation", "median ns", "ratio"
    );
    for name in ran {
        let Some(m) = median_ns(dir, name) else {
            continue;
        };
        let ratio = base.map_or("n/a".to_string(), |b| format!("{:.3}", m / b));
        println!("{name:<22} {m:>12.2} {ratio:>10}");
    }
    if base.is_none() {
        println!(
            "(no ratios: casadi_c {})",
            match casadi::available() {
                Ok(()) => "was filtered out of this run".to_string(),
                Err(why) => format!("skipped: {why}"),
            }
        );
    }
}

/// One timed batch: `BATCH` steps of `step` over the states, in ns per step.
const BATCH: usize = 4096;
fn batch<T: Copy, O>(st: &[[T; 5]], step: &dyn Fn(&[T; 5]) -> O) -> f64 {
    let t = std::time::Instant::now();
    for i in 0..BATCH {
        black_box(step(black_box(&st[i & (N_STATES - 1)])));
    }
    t.elapsed().as_nanos() as f64 / BATCH as f64
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A timed batch of one implementation, boxed.
type Timed<'a> = Box<dyn Fn() -> f64 + 'a>;

/// Interleaved timing: `ROUNDS` rounds, each timing one batch of every implementation in
/// turn, so that a change of the machine's load (other builds share its 2 cores) hits all of
/// them alike. Prints the median per step and the median over rounds of each round's ratio
/// to `casadi_c`: less sensitive to drifting load than ratios of separate criterion runs.
fn interleaved() {
    const ROUNDS: usize = 600;
    let imps = Impls::new();
    let s64 = states(N_STATES);
    let s32 = states_f32(N_STATES);
    let g64 = |s: &[f64; 5]| imps.gen_f64.iida_step(s[0], s[1], s[2], s[3], s[4]);
    let g32 = |s: &[f32; 5]| imps.gen_f32.iida_step(s[0], s[1], s[2], s[3], s[4]);
    let d64 = |s: &[f64; 5]| imps.std_f64.iida_step(s[0], s[1], s[2], s[3], s[4]);
    let d32 = |s: &[f32; 5]| imps.std_f32.iida_step(s[0], s[1], s[2], s[3], s[4]);
    let r64 = |s: &[f64; 5]| imps.fast_f64.iida_step(s[0], s[1], s[2], s[3], s[4]);
    let r32 = |s: &[f32; 5]| imps.fast_f32.iida_step(s[0], s[1], s[2], s[3], s[4]);
    let hw = |s: &[f64; 5]| handwritten::iida_step(&imps.params, *s);
    let mut runs: Vec<(&str, Timed<'_>)> = if RECIP {
        vec![
            (NAMES[4], Box::new(|| batch(&s64, &r64))),
            (NAMES[5], Box::new(|| batch(&s32, &r32))),
        ]
    } else {
        vec![
            (NAMES[0], Box::new(|| batch(&s64, &g64))),
            (NAMES[1], Box::new(|| batch(&s32, &g32))),
            (NAMES[2], Box::new(|| batch(&s64, &d64))),
            (NAMES[3], Box::new(|| batch(&s32, &d32))),
            (NAMES[6], Box::new(|| batch(&s64, &hw))),
        ]
    };
    if let (Ok(full), Ok(hoisted)) = (&imps.casadi, &imps.casadi_hoisted) {
        let (s, f, h) = (&s64, full, hoisted);
        runs.push((
            NAMES[7],
            Box::new(move || batch(s, &|x: &[f64; 5]| f.step(x))),
        ));
        runs.push((
            NAMES[8],
            Box::new(move || batch(s, &|x: &[f64; 5]| h.step(x))),
        ));
    }
    let mut t = vec![Vec::with_capacity(ROUNDS); runs.len()];
    for _ in 0..ROUNDS {
        for (k, (_, run)) in runs.iter().enumerate() {
            t[k].push(run());
        }
    }
    let base = runs.iter().position(|(n, _)| *n == "casadi_c");
    println!();
    println!("{GROUP}: interleaved, {ROUNDS} rounds of {BATCH} steps each");
    println!(
        "{:<22} {:>12} {:>16}",
        "implementation", "median ns", "median ratio"
    );
    for (k, (name, _)) in runs.iter().enumerate() {
        let m = median(&mut t[k].clone());
        let r = base.map_or("n/a".to_string(), |b| {
            let mut r: Vec<f64> = t[k].iter().zip(&t[b]).map(|(a, c)| a / c).collect();
            format!("{:.3}", median(&mut r))
        });
        println!("{name:<22} {m:>12.2} {r:>16}");
    }
}

/// Operations per step: the generated code (after the passes and hoisting) against CasADi's
/// `n_instructions()` for the same function.
fn op_counts() {
    use idapbc_codegen::ir::{BinOp, Node};
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../controller/model/uips.json");
    let counts = std::fs::read(path)
        .ok()
        .and_then(|b| idapbc_codegen::parse(&b).ok())
        .and_then(|m| {
            let opts = idapbc_codegen::CompileOptions {
                passes: idapbc_codegen::PassOptions {
                    reciprocals: RECIP,
                    ..Default::default()
                },
                functions: None,
            };
            idapbc_codegen::compile(&m, &opts).ok()
        })
        .and_then(|p| {
            let c = idapbc_codegen::op_count(&p, "iida_step")?;
            let f = p.functions.iter().find(|f| f.name == "iida_step")?;
            let divs = f
                .graph
                .nodes()
                .iter()
                .filter(|n| matches!(n, Node::Binary(BinOp::Div, _, _)))
                .count();
            Some((c, divs))
        });
    println!();
    println!("{GROUP}: operations per step");
    if let Some((c, divs)) = counts {
        println!(
            "generated (after hoisting)  {} ops ({} math calls, {divs} divisions); JSON {} ops, \
             {} hoisted values ({} ops, once per parameter change)",
            c.step_ops, c.step_calls, c.json_ops, c.hoisted_values, c.hoisted_ops
        );
    }
    let st = |k: &str| casadi::stat(k).unwrap_or("?");
    match casadi::available() {
        Ok(()) => {
            println!(
                "casadi_c                    n_instructions {} ({} ops, {} calls, {} divisions)",
                st("full_n_instructions"),
                st("full_ops"),
                st("full_calls"),
                st("full_divisions")
            );
            println!(
                "casadi_c_hoisted            n_instructions {} ({} ops, {} divisions) per step, \
                 + {} ({} ops) once",
                st("hoisted_n_instructions"),
                st("hoisted_ops"),
                st("hoisted_divisions"),
                st("pre_n_instructions"),
                st("pre_ops")
            );
            if let (Some((c, _)), Some(n)) = (
                counts,
                casadi::stat("full_n_instructions").and_then(|v| v.parse::<f64>().ok()),
            ) {
                println!(
                    "ratio: generated ops / CasADi n_instructions = {:.3}",
                    c.step_ops as f64 / n
                );
            }
            println!("CasADi C compiled with: {}", casadi::CC_COMMAND);
        }
        Err(why) => println!("casadi_c: skipped: {why}"),
    }
}

fn main() {
    let dir = criterion_dir();
    let mut c = Criterion::default()
        .output_directory(&dir)
        .configure_from_args();
    let ran = benches(&mut c);
    c.final_summary();
    // `cargo test --benches` runs each once in test mode: no estimates, no table.
    if std::env::args().any(|a| a == "--bench") {
        print_ratios(&dir, &ran);
        interleaved();
        op_counts();
    }
}
