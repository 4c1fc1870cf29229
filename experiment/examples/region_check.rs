//! The real loop's region of the shipped systems named on the command line (default: all
//! four), at the supervisor's limits (`swingup::real_loop_options`), with the simulation check
//! of `experiment/tests/region.rs`'s `--ignored` test for one system at a time:
//! `cargo run --release -p idapbc-experiment --example region_check -- [--runs=N] [NAME…]`.

use idapbc_experiment::region::{check_region, measure_basin};
use idapbc_experiment::{lookup, swingup};
use idapbc_verify::{certify_real_loop, Status};

fn main() {
    let mut runs = 1000;
    let mut names = Vec::new();
    for a in std::env::args().skip(1) {
        if let Some(v) = a.strip_prefix("--runs=") {
            runs = v.parse().expect("a number");
        } else {
            names.push(a);
        }
    }
    if names.is_empty() {
        names = ["uips", "furuta", "iwp", "nxt"].map(String::from).to_vec();
    }
    for name in names {
        let s = lookup(&name).expect("a shipped system");
        let m = s.model();
        let r = certify_real_loop(m, &m.default_params(), &swingup::real_loop_options())
            .expect("a 2-DOF model with a rig");
        println!("== {name}\n{}", r.summary());
        for l in &r.levels {
            println!(
                "    level c = {:.4e}, r = {:.3e}: {} boxes, {:.1} s: {}",
                l.c, l.r, l.boxes, l.seconds, l.message
            );
        }
        let b = measure_basin(s, &r, 14, 30.0).expect("runs");
        if let Some(b) = &b {
            println!(
                "  measured basin of {}: +{:.6e} / −{:.6e}, {} runs, {:.1} s",
                b.coordinate, b.plus, b.minus, b.runs, b.seconds
            );
        }
        if r.status != Status::Proved {
            println!("  not proved: no simulation check of a region");
            continue;
        }
        if let (Some(b), Some(bound)) = (&b, r.bound_from_rest) {
            println!(
                "  certified bound from rest {bound:.6e}: certified/measured = {:.4}",
                bound / b.offset
            );
        }
        let c = check_region(s, &r, r.c, runs, 20260612, 30.0).expect("runs");
        println!(
            "  {runs} runs: {} converged, passed {}, max V/c {:.6}, worst final V/c {:.3e}, max |v| {:.4} V (certified ≤ {:.4}, supply {}), {:.1} s; failures {:?}",
            c.converged, c.passed(), c.max_v_ratio, c.worst_final_ratio, c.max_abs_v, r.v_max, c.supply, c.seconds, c.failures
        );
    }
}
