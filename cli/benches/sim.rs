//! Simulation benchmarks: one CS2 case (30 s, 1 ms output; target ≤ 5 ms) and the whole
//! `idapbc reproduce` (every shipped run, CSVs, figures, report), both with the generated
//! controller on the plant.
//!
//! `cargo bench -p idapbc --bench sim`

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use idapbc::reproduce_cmd;
use idapbc_experiment::{load_scenario, run_variant_case, Prepared};

fn cs2_case(c: &mut Criterion) {
    let sc = load_scenario("cs2").expect("the shipped cs2");
    let v = Prepared::new("cs2", sc, None).expect("cs2 settings");
    let case = v.scenario.case(3).expect("case 3");
    c.bench_function("cs2 case 3, 30 s, 1 ms output (Dopri5, continuous)", |b| {
        b.iter(|| {
            let t = run_variant_case(black_box(&v), black_box(case)).expect("simulation");
            assert_eq!(t.len(), 30_001);
            t
        })
    });
}

fn reproduce(c: &mut Criterion) {
    let plan = reproduce_cmd::default_plan().expect("the scenarios");
    let out = std::env::temp_dir().join(format!("idapbc-bench-reproduce-{}", std::process::id()));
    let mut g = c.benchmark_group("reproduce");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(20))
        .warm_up_time(Duration::from_secs(2));
    g.bench_function("all scenarios and cases, CSVs, SVGs, report.md", |b| {
        b.iter(|| {
            reproduce_cmd::reproduce(
                black_box(&plan),
                &out,
                reproduce_cmd::DEFAULT_CSV_EVERY,
                false,
                false,
            )
            .expect("reproduce")
        })
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&out);
}

criterion_group!(benches, cs2_case, reproduce);
criterion_main!(benches);
