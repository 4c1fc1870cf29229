//! The runtime law (`idapbc-runtime`: the model file's `iida_step`, its tape compiled to native
//! code at load time, and the same tape on the interpreter) against the compiled law
//! (`controller::systems::<name>::f64`) of every shipped system, in the same run; and the time
//! to load the largest model file and compile its tapes.
//!
//! `cargo bench -p idapbc-bench --bench runtime` (see BENCHMARKS.md, "The runtime law").
//! Criterion times each row in its own window; the interleaved timing after it (each round a
//! batch of every row in turn) gives the ratios to use on a shared machine.

use std::hint::black_box;
use std::time::{Duration, Instant};

use controller::Law;
use criterion::Criterion;
use idapbc_rng::SplitMix64;
use idapbc_runtime::{Engine, Options, Runtime, RuntimeLaw};

/// The number of benchmark states; a power of two.
const N: usize = 1024;

/// One system's two laws and its states `(q, q̇, ζ)` over the model's domains.
struct Pair {
    name: &'static str,
    json: &'static [u8],
    states: Vec<[f64; 5]>,
    compiled: Box<dyn Fn(&[f64; 5]) -> f64>,
    runtime: Box<dyn Fn(&[f64; 5]) -> f64>,
    interpreter: Box<dyn Fn(&[f64; 5]) -> f64>,
}

fn pair<M: Law<T = f64, State = [f64; 4]> + 'static>(
    name: &'static str,
    json: &'static [u8],
) -> Pair {
    let rt = Runtime::from_json(json, &Options::default()).expect("a shipped model loads");
    let m = rt.model();
    let iface = m.interface.as_ref().expect("roles");
    let mut dom: Vec<[f64; 2]> = iface.state().map(|i| m.input(i).domain).collect();
    dom.push(m.input(iface.zeta).domain);
    let mut r = SplitMix64::new(0xBE7C);
    let states = (0..N)
        .map(|_| {
            let mut s = [0.0; 5];
            for (x, [lo, hi]) in s.iter_mut().zip(&dom) {
                *x = lo + (hi - lo) * r.next_f64();
            }
            s
        })
        .collect();
    assert!(rt.is_native(), "{name}: this host has no native backend");
    let interp = Options {
        engine: Engine::Interpreter,
        ..Options::default()
    };
    let rt_i = Runtime::from_json(json, &interp).expect("a shipped model loads");
    let c = M::build(&M::default_params());
    let l = RuntimeLaw::build(&rt.default_params());
    let li = RuntimeLaw::build(&rt_i.default_params());
    // Every output is used, so that nothing is dropped as dead.
    Pair {
        name,
        json,
        states,
        compiled: Box::new(move |s| {
            let o = c.step(&[s[0], s[1], s[2], s[3]], s[4]);
            o.v + o.zeta_dot + o.u1 + o.h_d
        }),
        runtime: Box::new(move |s| {
            let o = l.step(&s[..4], s[4]);
            o.v + o.zeta_dot + o.u1 + o.h_d
        }),
        interpreter: Box::new(move |s| {
            let o = li.step(&s[..4], s[4]);
            o.v + o.zeta_dot + o.u1 + o.h_d
        }),
    }
}

macro_rules! pairs {
    ($($name:ident),*) => {
        vec![$(pair::<controller::systems::$name::f64::Model>(
            stringify!($name),
            controller::systems::$name::MODEL_JSON,
        )),*]
    };
}

/// ns per step over one batch of the states.
const BATCH: usize = 4096;
fn batch(st: &[[f64; 5]], step: &dyn Fn(&[f64; 5]) -> f64) -> f64 {
    let t = Instant::now();
    for i in 0..BATCH {
        black_box(step(black_box(&st[i & (N - 1)])));
    }
    t.elapsed().as_nanos() as f64 / BATCH as f64
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The model file with the most bytes.
fn largest(pairs: &[Pair]) -> &Pair {
    pairs.iter().max_by_key(|p| p.json.len()).expect("systems")
}

fn criterion_rows(c: &mut Criterion, pairs: &[Pair]) {
    let mut g = c.benchmark_group("runtime_step");
    g.warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    for p in pairs {
        for (kind, f) in [
            ("compiled", &p.compiled),
            ("runtime", &p.runtime),
            ("interpreter", &p.interpreter),
        ] {
            let mut i = 0usize;
            g.bench_function(format!("{}_{kind}", p.name), |b| {
                b.iter(|| {
                    let s = black_box(&p.states[i & (N - 1)]);
                    i = i.wrapping_add(1);
                    f(s)
                })
            });
        }
    }
    g.finish();
    let big = largest(pairs);
    let mut g = c.benchmark_group("runtime_load");
    g.sample_size(20).measurement_time(Duration::from_secs(5));
    g.bench_function(format!("{}_load_and_compile", big.name), |b| {
        b.iter(|| Runtime::from_json(black_box(big.json), &Options::default()))
    });
    g.finish();
}

/// Interleaved: each round times a batch of every row in turn; per system the median time
/// per step and the median over rounds of the runtime/compiled ratio.
fn interleaved(pairs: &[Pair]) {
    const ROUNDS: usize = 300;
    let mut t = vec![(Vec::new(), Vec::new(), Vec::new()); pairs.len()];
    for _ in 0..ROUNDS {
        for (p, (c, r, i)) in pairs.iter().zip(&mut t) {
            c.push(batch(&p.states, &*p.compiled));
            r.push(batch(&p.states, &*p.runtime));
            i.push(batch(&p.states, &*p.interpreter));
        }
    }
    println!();
    println!("runtime_step: interleaved, {ROUNDS} rounds of {BATCH} steps each");
    println!("| system | compiled | runtime (native) | runtime/compiled | interpreter | interpreter/compiled | tape: (instructions, blocks) of prelude, iida_step, iida_diag, plant |");
    println!("|---|---:|---:|---:|---:|---:|---|");
    for (p, (c, r, i)) in pairs.iter().zip(&mut t) {
        let mut ratio: Vec<f64> = r.iter().zip(c.iter()).map(|(r, c)| r / c).collect();
        let mut ratio_i: Vec<f64> = i.iter().zip(c.iter()).map(|(i, c)| i / c).collect();
        let sizes = Runtime::from_json(p.json, &Options::default())
            .map(|rt| rt.tape_sizes())
            .unwrap_or_default();
        println!(
            "| {} | {:.1} ns | {:.1} ns | {:.2} | {:.1} ns | {:.2} | {:?} |",
            p.name,
            median(c),
            median(r),
            median(&mut ratio),
            median(i),
            median(&mut ratio_i),
            sizes
        );
    }
    let big = largest(pairs);
    let mut loads: Vec<f64> = (0..50)
        .map(|_| {
            let t = Instant::now();
            black_box(Runtime::from_json(black_box(big.json), &Options::default()).is_ok());
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    let worst = loads.iter().copied().fold(0.0, f64::max);
    println!(
        "runtime_load: {} ({} bytes): median {:.2} ms, worst {:.2} ms of 50 loads",
        big.name,
        big.json.len(),
        median(&mut loads),
        worst
    );
}

fn main() {
    let pairs: Vec<Pair> = controller::with_systems!(pairs);
    if std::env::var_os("IDAPBC_BENCH_INTERLEAVED_ONLY").is_none() {
        let mut c = Criterion::default().configure_from_args();
        criterion_rows(&mut c, &pairs);
        c.final_summary();
    }
    interleaved(&pairs);
}
