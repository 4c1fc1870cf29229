//! A 1,000-run Monte Carlo of `cs2` case 5 (every physical parameter within ±20 %) through the
//! runtime path (the cart-pole's model file: its law on idapbc-runtime's tapes, its plant
//! function) against the compiled path (the generated law on the hand-written plant), in the
//! same run: three rounds, alternating, the median wall time of each. Both use every core
//! (rayon), as `idapbc montecarlo` does.
//!
//! `cargo bench -p idapbc-bench --bench runtime_mc` (BENCHMARKS.md, "The runtime path").

use std::path::Path;
use std::time::Instant;

use idapbc_experiment::montecarlo::{montecarlo, McSpec};
use idapbc_experiment::{load_scenario, Prepared};

const RUNS: usize = 1000;
const ROUNDS: usize = 3;

fn main() {
    let json = Path::new(env!("CARGO_MANIFEST_DIR")).join("../controller/model/uips.json");
    let shipped = load_scenario("cs2").expect("cs2 is shipped");
    let file = shipped
        .through_model_file(&json)
        .expect("cs2 restated for the model file");
    let compiled = Prepared::new("cs2", shipped, None).expect("cs2 prepares");
    let runtime = Prepared::new("cs2", file, None).expect("the restated cs2 prepares");
    let spec = McSpec::new(5, 0.2, RUNS, 1);
    let mut times = [Vec::new(), Vec::new()];
    let mut stable = [0.0; 2];
    for _ in 0..ROUNDS {
        for (k, v) in [&compiled, &runtime].into_iter().enumerate() {
            let t0 = Instant::now();
            let r = montecarlo(v, &spec, &|| {}).expect("the Monte Carlo runs");
            times[k].push(t0.elapsed().as_secs_f64());
            stable[k] = r.fraction(|run| run.stable());
        }
    }
    let median = |t: &mut Vec<f64>| {
        t.sort_by(f64::total_cmp);
        t[t.len() / 2]
    };
    let (c, r) = (median(&mut times[0]), median(&mut times[1]));
    println!("cs2 case 5, {RUNS} runs, ±20 %: compiled {c:.3} s, runtime {r:.3} s (median of {ROUNDS}); ratio {:.3}", r / c);
    println!(
        "stable fraction: compiled {:.4}, runtime {:.4}",
        stable[0], stable[1]
    );
}
