//! Mutation testing of the certificate (docs/certificate.md, "What a certificate is worth"):
//! every constant node of every function the law runs or the certificate proves, in every
//! shipped model, perturbed one at a time (×1.01, and its sign flipped). A mutant whose
//! functions differ from the original's somewhere must never be certified "every condition
//! is proved".
//!
//! Each mutant is certified twice:
//! * **stale**: the file as a hand edit leaves it, the design's content hashes unchanged;
//! * **forged**: every function's `sha256` and every proof's `covers` recomputed for the
//!   mutated graphs, as a tool that rewrites the file would. Only the certificate's own
//!   mathematics (the ties of the law to the plant and the compositions) can catch these.
//!
//! A mutant is *equivalent* when every function of the scope gives the original's outputs
//! (bit for bit, or both undefined) at 48 pseudo-random points of its inputs' domain; a
//! proof of an equivalent mutant is no false proof. The sampled `verify` gets the same
//! mutants; sampling cannot be complete, and its detection rate is printed, not asserted.

use std::time::Duration;

use idapbc_codegen::interface::{self, derived, primitive};
use idapbc_codegen::ir::{Model, Role};
use idapbc_verify::certify::{Damping, Options};
use idapbc_verify::REL_TOL;
use serde_json::Value;

/// The functions the law runs or the certificate proves (and the residuals, whose proofs it
/// takes): the mutation scope. Two are not in it. `predictions`: the certificate reads only
/// q* from it, and proves q* the strict minimum of V_d itself (a wrong q* is refuted, never
/// proved); its other outputs (the equilibria under a disturbance) are not certified. `V`:
/// the certificate reads nothing from it (the law's potential shaping is tied to the plant
/// through `res_closed_loop`, which does not go through V).
fn in_scope(name: &str, role: Role) -> bool {
    role == Role::Residual
        || [
            primitive::M,
            primitive::G,
            primitive::G_PERP,
            primitive::D,
            primitive::G_D,
            primitive::M_D,
            primitive::V_D,
            primitive::J2,
            primitive::PLANT,
            derived::M_D_INV,
            derived::H_D,
            derived::GRAD_H_D,
            derived::R_D,
            derived::U_ES,
            derived::U_DI,
            derived::U1,
            derived::VOLTAGE,
            "u_c",
            "zeta_dot",
            interface::STEP,
            interface::DIAG,
            interface::DV_DZETA,
        ]
        .contains(&name)
}

fn parse(v: &Value) -> Model {
    idapbc_codegen::schema::parse(serde_json::to_string(v).unwrap().as_bytes()).unwrap()
}

/// The file with every function's hash and every proof's covers recomputed.
fn forge(v: &Value) -> Value {
    let model = parse(v);
    let mut v = v.clone();
    let hash = |name: &str| model.function(name).unwrap().content_sha256(&model);
    for f in v["functions"].as_array_mut().unwrap() {
        let name = f["name"].as_str().unwrap().to_string();
        f["sha256"] = Value::String(hash(&name));
        if let Some(Value::Object(covers)) = f.get_mut("covers") {
            for (k, h) in covers.iter_mut() {
                *h = Value::String(hash(k));
            }
        }
    }
    v
}

/// Deterministic points of a function's input box.
fn points(model: &Model, name: &str) -> Vec<Vec<f64>> {
    let f = model.function(name).unwrap();
    let mut rng = idapbc_rng::SplitMix64::new(0x6d75_7461);
    (0..48)
        .map(|_| {
            f.inputs
                .iter()
                .map(|&i| {
                    let [lo, hi] = model.input(i).domain;
                    lo + (hi - lo) * rng.next_f64()
                })
                .collect()
        })
        .collect()
}

/// Every in-scope function's outputs at its points (`None` where undefined), compared as
/// numbers (so −0 = 0), `G⊥` up to a nonzero factor. A residual by where it vanishes
/// (within 1e-9 of its scale), its only claim.
fn signature(model: &Model, params: &[f64]) -> Vec<Option<Vec<f64>>> {
    let mut out = Vec::new();
    for f in model.functions.iter().filter(|f| in_scope(&f.name, f.role)) {
        for x in points(model, &f.name) {
            out.push(model.eval(&f.name, &x, params).ok().and_then(|o| {
                let mut flat: Vec<f64> = if f.role == Role::Residual {
                    // A residual's claim is that it vanishes: 1 where |residual| ≤ 1e-9 scale.
                    let (r, sc) = (&o[0], &o[1]);
                    r.iter()
                        .zip(sc)
                        .map(|(r, s)| f64::from(u8::from(r.abs() <= REL_TOL * s.abs())))
                        .collect()
                } else {
                    o.into_iter().flatten().collect()
                };
                if f.name == primitive::G_PERP {
                    // G⊥ is any full-rank left annihilator of G: defined up to a factor.
                    let big =
                        flat.iter()
                            .copied()
                            .fold(0.0f64, |a, v| if v.abs() > a.abs() { v } else { a });
                    if big != 0.0 {
                        flat.iter_mut().for_each(|v| *v /= big);
                    }
                }
                flat.iter().all(|v| v.is_finite()).then_some(flat)
            }));
        }
    }
    out
}

#[derive(Default, Debug)]
struct Counts {
    mutants: usize,
    equivalent: usize,
    refuted: usize,
    unknown: usize,
    false_proofs: Vec<String>,
    sampled_detected: usize,
    sampled_different: usize,
}

fn run(system: &str) -> (Counts, Counts) {
    let path = format!(
        "{}/../controller/model/{system}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let doc: Value = serde_json::from_str(&text).unwrap();
    let original = parse(&doc);
    let opts = Options {
        max_boxes: 50_000,
        residual_boxes: 50,
        time: Duration::from_secs(60),
        damping: Damping::None,
        ..Options::default()
    };
    // The parameters the certificate uses: the friction set to 0.
    let friction = idapbc_verify::certify::friction_parameters(&original);
    let params_of = |m: &Model| -> Vec<f64> {
        m.params
            .iter()
            .zip(m.default_params())
            .map(|(p, v)| if friction.contains(&p.name) { 0.0 } else { v })
            .collect()
    };
    let base = signature(&original, &params_of(&original));
    let cert = idapbc_verify::certify(&original, &params_of(&original), &opts).unwrap();
    assert!(cert.all_proved(), "{system}: the original is not certified");

    let (mut stale, mut forged) = (Counts::default(), Counts::default());
    let nf = doc["functions"].as_array().unwrap().len();
    for fi in 0..nf {
        let name = doc["functions"][fi]["name"].as_str().unwrap().to_string();
        let role = original.function(&name).unwrap().role;
        if !in_scope(&name, role) {
            continue;
        }
        let nn = doc["functions"][fi]["nodes"].as_array().unwrap().len();
        for ni in 0..nn {
            let node = &doc["functions"][fi]["nodes"][ni];
            if node["op"] != "const" {
                continue;
            }
            let v = node["value"].as_f64().unwrap();
            for (how, nv) in [("×1.01", v * 1.01), ("sign flipped", -v)] {
                let mut m = doc.clone();
                m["functions"][fi]["nodes"][ni]["value"] = serde_json::json!(nv);
                let what = format!("{system}: {name} node {ni} ({v:e} {how})");
                let different = {
                    let model = parse(&m);
                    signature(&model, &params_of(&model)) != base
                };
                for (counts, file) in [(&mut stale, m.clone()), (&mut forged, forge(&m))] {
                    counts.mutants += 1;
                    if !different {
                        counts.equivalent += 1;
                        continue;
                    }
                    let model = parse(&file);
                    let params = params_of(&model);
                    let c = idapbc_verify::certify(&model, &params, &opts).unwrap();
                    use idapbc_verify::Status;
                    if c.all_proved() {
                        counts.false_proofs.push(what.clone());
                    } else if c.checks.iter().any(|k| k.status == Status::Refuted) {
                        counts.refuted += 1;
                    } else {
                        counts.unknown += 1;
                    }
                    counts.sampled_different += 1;
                    let r = idapbc_verify::verify(&model, &params, 256, 20250612).unwrap();
                    if !r.failed().is_empty() {
                        counts.sampled_detected += 1;
                    }
                }
            }
        }
    }
    (stale, forged)
}

#[test]
fn no_mutant_of_a_shipped_model_is_certified() {
    // Every shipped model file, by name.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../controller/model");
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert!(names.len() >= 4, "the shipped models: {names:?}");
    let systems: Vec<&str> = names.iter().map(String::as_str).collect();
    let results: Vec<(&str, (Counts, Counts))> = std::thread::scope(|s| {
        let handles: Vec<_> = systems
            .chunks(2)
            .map(|chunk| s.spawn(move || chunk.iter().map(|&n| (n, run(n))).collect::<Vec<_>>()))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    println!("model   hashes  mutants  equivalent  refuted  unknown  false proofs  sampled verify detects");
    let mut failures = Vec::new();
    for (name, (stale, forged)) in &results {
        for (kind, c) in [("stale", stale), ("forged", forged)] {
            println!(
                "{name:<7} {kind:<7} {:>7}  {:>10}  {:>7}  {:>7}  {:>12}  {} of {}",
                c.mutants,
                c.equivalent,
                c.refuted,
                c.unknown,
                c.false_proofs.len(),
                c.sampled_detected,
                c.sampled_different
            );
            assert!(
                c.mutants > 0 && c.refuted + c.unknown > 0,
                "{name}: no mutant was made or caught"
            );
            failures.extend(c.false_proofs.iter().map(|w| format!("{kind}: {w}")));
        }
    }
    assert!(
        failures.is_empty(),
        "certified mutants (false proofs):\n{}",
        failures.join("\n")
    );
}
