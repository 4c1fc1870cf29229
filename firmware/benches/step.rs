//! The time of one f32 control period on the host: `cargo bench -p idapbc-firmware --bench step`.
//!
//! * `control_loop_f32`: [`ControlLoop::step`], what the timer interrupt runs: counts to SI
//!   units, the two rate filters, the domain and finiteness checks, the generated `iida_step`,
//!   saturation and the anti-windup ζ update.
//! * `iida_step_f32` / `iida_step_f64`: the generated law alone, for the overhead and the
//!   f64 cost.
//!
//! The counts walk along a recorded-like path (a slow swing of ±0.3 rad and ±0.1 m), so the
//! branch predictor and the math functions see varied inputs.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use idapbc_firmware::systems::uips::{Model, Params};
use idapbc_firmware::{Config, ControlLoop, Counts};

fn path(n: usize, cfg: &Config) -> Vec<Counts> {
    (0..n)
        .map(|k| {
            let t = k as f64 / 1000.0;
            let theta = 0.3 * (2.0 * t).cos();
            let x = 0.1 * (1.3 * t).sin();
            [
                (x / cfg.per_count[0]).round() as i32,
                (theta / cfg.per_count[1]).round() as i32,
            ]
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    // The cart-pole rig: 4096 counts/rev, x behind the r = 0.019099 m pulley, 12 V.
    let tau = std::f64::consts::TAU;
    let cfg = Config::from_encoders(1000.0, [4096, 4096], [tau * 0.019099, tau], 12.0);
    let counts = path(4096, &cfg);
    let mut g = c.benchmark_group("firmware");

    let mut ctl = ControlLoop::<Model>::new(&Params::DEFAULT, &cfg).expect("valid");
    let mut k = 0usize;
    g.bench_function("control_loop_f32", |b| {
        b.iter(|| {
            k = (k + 1) % counts.len();
            let cmd = ctl.step(black_box(counts[k]));
            if cmd.status.is_fault() {
                ctl.reset();
            }
            cmd.volts
        })
    });

    let m32 = Model::new(&Params::DEFAULT);
    let states: Vec<[f32; 5]> = counts
        .iter()
        .map(|c| {
            let x = c[0] as f32 * cfg.per_count[0] as f32;
            let th = c[1] as f32 * cfg.per_count[1] as f32;
            [x, th, 0.2 * x, -0.5 * th, 0.1]
        })
        .collect();
    let mut k = 0usize;
    g.bench_function("iida_step_f32", |b| {
        b.iter(|| {
            k = (k + 1) % states.len();
            let s = black_box(states[k]);
            m32.iida_step(s[0], s[1], s[2], s[3], s[4]).v
        })
    });

    let p64 = controller::systems::uips::f64::Params::default();
    let m64 = controller::systems::uips::f64::Model::new(&p64);
    let mut k = 0usize;
    g.bench_function("iida_step_f64", |b| {
        b.iter(|| {
            k = (k + 1) % states.len();
            let s = black_box(states[k]).map(f64::from);
            m64.iida_step(s[0], s[1], s[2], s[3], s[4]).v
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
