//! Codegen time for `controller/model/uips.json` (target: ≤ 50 ms for the whole of
//! bytes → formatted file). `cargo bench -p idapbc-codegen --bench codegen`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use idapbc_codegen::{
    compile, emit_file, emit_tokens, generate, parse, CompileOptions, EmitOptions, Float, Options,
};

fn uips() -> Vec<u8> {
    std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../controller/model/uips.json"
    ))
    .expect("controller/model/uips.json")
}

fn bench(c: &mut Criterion) {
    let json = uips();
    let model = parse(&json).expect("valid model");
    let program = compile(&model, &CompileOptions::default()).expect("compiles");
    let mut g = c.benchmark_group("uips");
    g.sample_size(30);
    g.bench_function("generate_f64 (parse+passes+hoist+emit+format)", |b| {
        b.iter(|| generate(black_box(&json), &Options::default()).expect("generates"))
    });
    let f32_opts = Options {
        emit: EmitOptions {
            float: Float::F32,
            ..EmitOptions::default()
        },
        ..Options::default()
    };
    g.bench_function("generate_f32", |b| {
        b.iter(|| generate(black_box(&json), &f32_opts).expect("generates"))
    });
    g.bench_function("parse", |b| {
        b.iter(|| parse(black_box(&json)).expect("parses"))
    });
    g.bench_function("compile (passes+hoist)", |b| {
        b.iter(|| compile(black_box(&model), &CompileOptions::default()).expect("compiles"))
    });
    g.bench_function("emit_tokens (what model! expands to)", |b| {
        b.iter(|| emit_tokens(black_box(&program), &EmitOptions::default()).expect("emits"))
    });
    g.bench_function("emit_file (tokens+syn+prettyplease)", |b| {
        b.iter(|| emit_file(black_box(&program), &EmitOptions::default()).expect("emits"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
