//! The real loop's region of every model file given on the command line (default: the four
//! shipped 2-DOF systems): `cargo run --release -p idapbc-verify --example real_loop -- [--c=C]
//! [--max-boxes=N] [--time=S] [--refine=N] [--shift=A] [--samples=N] [--inner-boxes=N]
//! [--q-identity] [--plain-nodes] [--no-quadratic-split] [--widest-split] [FILE…]`.

use idapbc_verify::{certify_real_loop, RealLoopOptions};

fn main() {
    let mut opts = RealLoopOptions::default();
    let mut files = Vec::new();
    for a in std::env::args().skip(1) {
        if let Some(v) = a.strip_prefix("--c=") {
            opts.c_start = Some(v.parse().expect("a number"));
        } else if let Some(v) = a.strip_prefix("--max-boxes=") {
            opts.max_boxes = v.parse().expect("a number");
        } else if let Some(v) = a.strip_prefix("--time=") {
            opts.time = std::time::Duration::from_secs_f64(v.parse().expect("a number"));
        } else if let Some(v) = a.strip_prefix("--refine=") {
            opts.refine = v.parse().expect("a number");
        } else if let Some(v) = a.strip_prefix("--shift=") {
            opts.shift = v.parse().expect("a number");
        } else if a == "--q-identity" {
            opts.domain_scaled_q = false;
        } else if let Some(v) = a.strip_prefix("--samples=") {
            opts.samples = v.parse().expect("a number");
        } else if let Some(v) = a.strip_prefix("--inner-boxes=") {
            opts.inner_boxes = v.parse().expect("a number");
        } else if a == "--no-quadratic-split" {
            opts.quadratic_split = false;
        } else if a == "--widest-split" {
            opts.smart_split = false;
        } else if a == "--plain-nodes" {
            opts.node_taylor = false;
        } else {
            files.push(a);
        }
    }
    for f in &mut files {
        if !f.contains('/') && !f.ends_with(".json") {
            *f = format!(
                "{}/../controller/model/{f}.json",
                env!("CARGO_MANIFEST_DIR")
            );
        }
    }
    if files.is_empty() {
        files = ["uips", "furuta", "iwp", "nxt"]
            .iter()
            .map(|s| {
                format!(
                    "{}/../controller/model/{s}.json",
                    env!("CARGO_MANIFEST_DIR")
                )
            })
            .collect();
    }
    for f in files {
        let bytes = std::fs::read(&f).expect("readable");
        let m = idapbc_codegen::parse(&bytes).expect("a valid model");
        let r =
            certify_real_loop(&m, &m.default_params(), &opts).expect("a 2-DOF model with a rig");
        println!("== {}", m.name);
        print!("{}", r.summary());
        for l in &r.levels {
            println!(
                "    level c = {:.4e}, r = {:.3e}: {} boxes, {:.2} s: {}",
                l.c, l.r, l.boxes, l.seconds, l.message
            );
        }
        println!("  A = {:?}", r.a);
        println!("  P = {:?}", r.p);
    }
}
