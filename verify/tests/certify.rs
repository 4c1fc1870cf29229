//! `idapbc_verify::certify` on the shipped models (every `controller/model/*.json`), on
//! models whose conditions fail (a widened domain, a doctored M_d), and on the design's record
//! of identically zero residuals.

use std::path::PathBuf;
use std::time::Duration;

use idapbc_codegen::ir::Model;
use idapbc_verify::certify::{friction_parameters, Certificate, Damping, Options, Status};
use serde_json::{json, Value};

fn model_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../controller/model")
}

/// Every shipped model file, sorted by name.
fn shipped() -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(model_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .map(|p| {
            (
                p.file_stem().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    assert!(v.len() >= 3, "the shipped models");
    v
}

fn parse(bytes: &[u8]) -> Model {
    idapbc_codegen::parse(bytes).expect("a valid model")
}

fn json_of(name: &str) -> Value {
    serde_json::from_slice(&std::fs::read(model_dir().join(format!("{name}.json"))).unwrap())
        .unwrap()
}

/// Limits for the tests that are not the full run: the closed-loop checks in full, the
/// residual bounds short.
fn limited(damping: Damping) -> Options {
    Options {
        max_boxes: 200_000,
        residual_boxes: 200,
        time: Duration::from_secs(120),
        damping,
        ..Options::default()
    }
}

fn run(m: &Model, o: &Options) -> Certificate {
    idapbc_verify::certify(m, &m.default_params(), o).expect("the certificate runs")
}

fn status(c: &Certificate, name: &str) -> Status {
    c.check(name)
        .unwrap_or_else(|| panic!("{}: no check {name}", c.model))
        .status
}

#[test]
fn every_shipped_model_has_m_d_and_the_law_proved_and_every_condition_decided() {
    for (name, bytes) in shipped() {
        let m = parse(&bytes);
        for damping in [Damping::Model, Damping::None] {
            let c = run(&m, &limited(damping));
            let ctx = format!("{name} ({damping:?}): {:#?}", c.checks);
            for must in ["M_d_positive", "denominators_nonzero", "potential_minimum"] {
                assert_eq!(status(&c, must), Status::Proved, "{must}: {ctx}");
            }
            let m_d = c.check("M_d_positive").unwrap();
            assert!(m_d.margin.unwrap() > 0.0, "{ctx}");
            // Dissipation is decided either way; refuted only with a witness.
            let d = c.check("dissipation").unwrap();
            assert_ne!(d.status, Status::Unknown, "{ctx}");
            assert_eq!(d.status == Status::Refuted, d.witness.is_some(), "{ctx}");
            // Without friction it holds, and the region of attraction follows.
            if damping == Damping::None {
                assert_eq!(d.status, Status::Proved, "{ctx}");
                assert_eq!(c.zeroed_parameters, friction_parameters(&m), "{ctx}");
            }
            if d.status == Status::Proved {
                assert_eq!(status(&c, "critical_points"), Status::Proved, "{ctx}");
                let level = c.roa_level.expect("a region of attraction");
                let roa = c.roa.as_ref().unwrap();
                assert!(level > roa.v_d_star[1], "{ctx}");
                // The level is below what V_d reaches on the boundary.
                assert!(level <= roa.boundary_min_upper, "{ctx}");
                // From rest along the first guarded q input, if the model guards one.
                let guarded = m
                    .interface
                    .as_ref()
                    .unwrap()
                    .q
                    .iter()
                    .any(|&i| m.input(i).guarded);
                assert_eq!(c.rest_bound.is_some(), guarded, "{ctx}");
                if let Some(rest) = &c.rest_bound {
                    assert!(rest.value > 0.0, "{ctx}");
                }
            } else {
                assert!(c.roa_level.is_none(), "{ctx}");
            }
            // Nothing is proved that is only bounded: a residual is proved only if it is 0 in
            // the graph, or the file carries the design engine's proof of it.
            for k in c.checks.iter().filter(|k| k.name.starts_with("res_")) {
                if k.status == Status::Proved {
                    let claimed = m.function(&k.name).unwrap().identically_zero.is_some();
                    assert!(
                        k.message.contains("constant 0 in the graph")
                            || (claimed && k.message.starts_with("proved by the design")),
                        "{ctx}: {}",
                        k.message
                    );
                }
            }
            assert_eq!(
                c.all_proved(),
                c.checks.iter().all(|k| k.status == Status::Proved)
            );
        }
    }
}

/// The f64 value of `R_d`'s outputs at `q`.
fn r_d_at(m: &Model, q: &[f64], params: &[f64]) -> ([[f64; 2]; 2], [f64; 2]) {
    let f = m.function("R_d").unwrap();
    let out = idapbc_codegen::interp::eval(f, q, params).unwrap();
    let (k, g, fr, gpd) = (out[0][0], &out[1], &out[2], &out[3]);
    let r = [
        [
            k * g[0] * g[0] + fr[0],
            k * g[0] * g[1] + 0.5 * (fr[1] + fr[2]),
        ],
        [
            k * g[1] * g[0] + 0.5 * (fr[1] + fr[2]),
            k * g[1] * g[1] + fr[3],
        ],
    ];
    (r, [gpd[0], gpd[1]])
}

#[test]
fn a_refuted_dissipation_names_a_direction_where_h_d_grows_and_whether_the_friction_is_matched() {
    let mut refuted = 0;
    for (name, bytes) in shipped() {
        let m = parse(&bytes);
        let c = run(&m, &limited(Damping::Model));
        let d = c.check("dissipation").unwrap();
        let Some(w) = &d.witness else { continue };
        refuted += 1;
        let q: Vec<f64> = w.point.0.iter().map(|(_, v)| *v).collect();
        let y = w.direction.as_ref().unwrap();
        // Checked again, independently, with codegen's f64 interpreter.
        let (r, gpd) = r_d_at(&m, &q, &m.default_params());
        let quad =
            y[0] * (r[0][0] * y[0] + r[0][1] * y[1]) + y[1] * (r[1][0] * y[0] + r[1][1] * y[1]);
        assert!(
            quad < 0.0 && quad >= w.value[0] - 1e-12 && quad <= w.value[1] + 1e-12,
            "{name}: {quad} {w:?}"
        );
        // G⊥ D at the witness decides the message: 0 (matched, along G) or not.
        if gpd.iter().any(|v| *v != 0.0) {
            assert!(
                d.message.contains("is not matched"),
                "{name}: {}",
                d.message
            );
        } else {
            assert!(d.message.contains("is matched"), "{name}: {}", d.message);
        }
    }
    assert!(refuted > 0, "some shipped model has pivot friction");
}

#[test]
fn damping_none_zeroes_exactly_the_friction_parameters() {
    for (name, bytes) in shipped() {
        let m = parse(&bytes);
        let zeroed = friction_parameters(&m);
        let mut p = m.default_params();
        for z in &zeroed {
            let d = m.params.iter().find(|q| &q.name == z).unwrap();
            assert!(d.constraint.holds(0.0) && d.kind == idapbc_codegen::ir::ParamKind::Physical);
            p[m.params.iter().position(|q| &q.name == z).unwrap()] = 0.0;
        }
        let f = m.function("R_d").unwrap();
        let dom: Vec<[f64; 2]> = f.inputs.iter().map(|&i| m.input(i).domain).collect();
        let mut nonzero_before = false;
        for k in 0..50 {
            let u = (k as f64 + 0.5) / 50.0;
            let q: Vec<f64> = dom
                .iter()
                .enumerate()
                .map(|(j, d)| d[0] + (d[1] - d[0]) * ((u * (j as f64 + 1.7)).fract()))
                .collect();
            let after = idapbc_codegen::interp::eval(f, &q, &p).unwrap();
            assert!(
                after[2].iter().all(|v| *v == 0.0),
                "{name}: friction with {zeroed:?} = 0"
            );
            let before = idapbc_codegen::interp::eval(f, &q, &m.default_params()).unwrap();
            nonzero_before |= before[2].iter().any(|v| *v != 0.0);
        }
        // The parameters found are the friction's: with friction, there are some.
        assert_eq!(nonzero_before, !zeroed.is_empty(), "{name}: {zeroed:?}");
    }
}

#[test]
fn a_residual_the_design_proved_is_reported_as_proved_by_the_design() {
    for (name, _) in shipped() {
        let mut doc = json_of(&name);
        let mut marked = Vec::new();
        for (i, f) in doc["functions"]
            .as_array_mut()
            .unwrap()
            .iter_mut()
            .enumerate()
        {
            if f["role"] == "residual" {
                let proof = if i % 2 == 0 { "sympy" } else { "structural" };
                f.as_object_mut()
                    .unwrap()
                    .insert("identically_zero".into(), json!(proof));
                marked.push((f["name"].as_str().unwrap().to_string(), proof));
            }
        }
        let m = parse(serde_json::to_string(&doc).unwrap().as_bytes());
        let c = run(&m, &limited(Damping::Model));
        for (res, proof) in marked {
            let k = c.check(&res).unwrap();
            assert_eq!(k.status, Status::Proved, "{name} {res}");
            assert!(
                k.message.starts_with("proved by the design"),
                "{}",
                k.message
            );
            let word = if proof == "sympy" {
                "sympy"
            } else {
                "structural"
            };
            assert!(k.message.contains(word), "{}", k.message);
            assert_eq!(k.boxes, 0, "{name} {res}: nothing to search");
        }
    }
}

#[test]
fn furuta_widened_past_its_inertia_limit_is_refuted_inside_the_band() {
    // M_d > 0 holds up to |α| ≈ 0.494 (docs/math/furuta.md §2); the domain says 0.45.
    let mut doc = json_of("furuta");
    let alpha = doc["inputs"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|i| i["name"] == "alpha")
        .unwrap();
    alpha["domain"] = json!([-0.52, 0.52]);
    let m = parse(serde_json::to_string(&doc).unwrap().as_bytes());
    let c = run(&m, &limited(Damping::Model));
    for name in ["M_d_positive", "denominators_nonzero"] {
        let k = c.check(name).unwrap();
        assert_eq!(k.status, Status::Refuted, "{name}: {k:#?}");
        let w = k.witness.as_ref().unwrap();
        let a = w.point.0.iter().find(|(n, _)| n == "alpha").unwrap().1;
        assert!(a.abs() > 0.45 && a.abs() <= 0.52, "{name}: α = {a}");
        if name == "M_d_positive" {
            // Past the limit, and confirmed by the interpreter.
            assert!(a.abs() > 0.49, "α = {a}");
            let q: Vec<f64> = w.point.0.iter().map(|(_, v)| *v).collect();
            let md =
                idapbc_codegen::interp::eval(m.function("M_d").unwrap(), &q, &m.default_params())
                    .unwrap();
            let det = md[0][0] * md[0][3] - md[0][1] * md[0][2];
            assert!(det <= 0.0, "det M_d = {det} at α = {a}");
        }
    }
    assert!(c.roa_level.is_none());
}

#[test]
fn a_doctored_m_d_entry_is_refuted_with_a_witness() {
    // uips: M_d₂₂ = k cos³θ / (3 l²); with 30 instead of 3, det M_d = k² cos⁴θ (1/30 − 1/4)/l² < 0.
    let mut doc = json_of("uips");
    let md = doc["functions"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|f| f["name"] == "M_d")
        .unwrap();
    let mut changed = 0;
    for n in md["nodes"].as_array_mut().unwrap() {
        if n["op"] == "const" && n["value"].as_f64() == Some(3.0) {
            n["value"] = json!(30.0);
            changed += 1;
        }
    }
    assert_eq!(changed, 1, "M_d has one constant 3");
    let m = parse(serde_json::to_string(&doc).unwrap().as_bytes());
    let c = run(&m, &limited(Damping::Model));
    let k = c.check("M_d_positive").unwrap();
    assert_eq!(k.status, Status::Refuted, "{k:#?}");
    let w = k.witness.as_ref().unwrap();
    assert!(w.value[1] <= 0.0, "det M_d at the witness: {:?}", w.value);
}

#[test]
fn a_doctored_design_refutes_the_matching_residuals() {
    // The constant 3 of M_d₂₂ changed in every graph: the kinetic PDE (14) fails by O(1).
    let mut doc = json_of("uips");
    for f in doc["functions"].as_array_mut().unwrap() {
        for n in f["nodes"].as_array_mut().unwrap() {
            if n["op"] == "const" && n["value"].as_f64() == Some(3.0) {
                n["value"] = json!(3.3);
            }
        }
    }
    let m = parse(serde_json::to_string(&doc).unwrap().as_bytes());
    let c = run(&m, &limited(Damping::Model));
    let refuted: Vec<&str> = c
        .checks
        .iter()
        .filter(|k| k.name.starts_with("res_") && k.status == Status::Refuted)
        .map(|k| k.name.as_str())
        .collect();
    assert!(
        refuted.contains(&"res_kinetic") || refuted.contains(&"res_potential"),
        "{:#?}",
        c.checks
    );
    // The file still carries the design's identically_zero claims: they are for other graphs
    // (their content hashes differ), so they are not taken.
    assert!(
        c.checks
            .iter()
            .filter(|k| k.name.starts_with("res_") && k.status == Status::Refuted)
            .all(|k| k.message.contains("the design's proof is not taken")
                && k.message.contains("is not the one the design proved")),
        "{:#?}",
        c.checks
    );
    for k in c
        .checks
        .iter()
        .filter(|k| k.status == Status::Refuted && k.name.starts_with("res_"))
    {
        assert!(
            k.witness.as_ref().unwrap().value[0] > idapbc_verify::REL_TOL,
            "{k:#?}"
        );
    }
}

#[test]
fn iwp_certificate_in_full() {
    // The one full run of the test command (the others use `limited`): the inertia-wheel
    // pendulum, whose friction R_d dominates as given. Its time is in docs/certificate.md.
    let (_, bytes) = shipped().into_iter().find(|(n, _)| n == "iwp").unwrap();
    let m = parse(&bytes);
    let c = run(&m, &Options::default());
    for must in [
        "M_d_positive",
        "denominators_nonzero",
        "potential_minimum",
        "dissipation",
        "critical_points",
    ] {
        assert_eq!(status(&c, must), Status::Proved, "{must}: {:#?}", c.checks);
    }
    assert!(
        c.check("dissipation").unwrap().margin.unwrap() > 0.0,
        "R_d > 0"
    );
    assert!(c.roa.as_ref().unwrap().convergence.starts_with("proved"));
    let rest = c.rest_bound.as_ref().unwrap();
    assert_eq!(rest.input, "theta");
    // The case studies start from θ = 0.3 (docs/math/iwp.md §4): inside.
    assert!(rest.value > 0.3, "{rest:?}");
    // Serialised, it has the fields of docs/certificate.schema.json.
    let v = serde_json::to_value(&c).unwrap();
    for key in [
        "model",
        "script_sha256",
        "domain",
        "checks",
        "roa_level",
        "rest_bound",
        "boxes",
        "seconds",
    ] {
        assert!(v.get(key).is_some(), "{key}");
    }
    assert_eq!(v["rest_bound"]["input"], "theta");
    println!(
        "iwp, full certificate: {} boxes in {:.2} s",
        c.boxes, c.seconds
    );
}

#[test]
fn the_certificate_has_the_fields_of_its_schema() {
    let schema: Value = serde_json::from_str(
        &std::fs::read_to_string(
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../docs/certificate.schema.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let keys = |v: &Value| -> Vec<String> {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    let names = |v: &Value| -> Vec<String> {
        let mut k: Vec<String> = v
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_str().unwrap().to_string())
            .collect();
        k.sort();
        k
    };
    // A certificate with a refutation (uips: dissipation) and a region (--damping none).
    let m = parse(&std::fs::read(model_dir().join("uips.json")).unwrap());
    for damping in [Damping::Model, Damping::None] {
        let c = serde_json::to_value(run(&m, &limited(damping))).unwrap();
        assert_eq!(keys(&c), names(&schema["required"]));
        assert_eq!(keys(&c), keys(&schema["properties"]));
        let check = &schema["$defs"]["check"];
        for k in c["checks"].as_array().unwrap() {
            assert_eq!(keys(k), names(&check["required"]));
            let status = k["status"].as_str().unwrap();
            assert!(["proved", "refuted", "unknown"].contains(&status));
            if let Some(w) = k["witness"].as_object() {
                let allowed = keys(&schema["$defs"]["witness"]["properties"]);
                assert!(w.keys().all(|key| allowed.contains(key)), "{w:?}");
                for r in names(&schema["$defs"]["witness"]["required"]) {
                    assert!(w.contains_key(&r), "{r}");
                }
            }
        }
        if damping == Damping::None {
            assert_eq!(
                keys(&c["roa"]),
                names(&schema["properties"]["roa"]["oneOf"][1]["required"])
            );
        }
    }
}

#[test]
fn a_proof_at_the_default_parameters_holds_there_only() {
    // The Furuta's kinetic and matching residuals are too large for sympy with symbolic
    // parameters: the engine proved them at the defaults (`sympy_defaults`).
    let m = parse(&serde_json::to_vec(&json_of("furuta")).unwrap());
    let f = m.function("res_kinetic").unwrap();
    assert_eq!(
        f.identically_zero,
        Some(idapbc_codegen::ir::ZeroProof::SympyAtDefaults)
    );
    for damping in [Damping::Model, Damping::None] {
        // Damping none sets the friction to 0, which the design's proof keeps symbolic.
        let at = run(&m, &limited(damping));
        let k = at.check("res_kinetic").unwrap();
        assert_eq!(k.status, Status::Proved, "{k:#?}");
        assert!(k.message.contains("at its default"), "{}", k.message);
    }
    // With another parameter the claim does not apply: the residual is bounded, not proved.
    let mut params = m.default_params();
    let i = m.params.iter().position(|p| p.name == "Mr").unwrap();
    params[i] *= 1.1;
    let other = idapbc_verify::certify(&m, &params, &limited(Damping::Model)).unwrap();
    let k = other.check("res_kinetic").unwrap();
    assert_ne!(k.status, Status::Proved, "{k:#?}");
    assert!(
        !k.message.starts_with("proved by the design"),
        "{}",
        k.message
    );
}

#[test]
fn max_boxes_is_a_strict_limit_of_every_check() {
    for (name, json) in shipped() {
        let m = parse(&json);
        for max in [1, 30, 200] {
            let o = Options {
                max_boxes: max,
                residual_boxes: max,
                time: Duration::from_secs(60),
                damping: Damping::None,
                ..Options::default()
            };
            let c = run(&m, &o);
            for k in &c.checks {
                assert!(
                    k.boxes <= max,
                    "{name}: {} evaluated {} boxes with --max-boxes {max}",
                    k.name,
                    k.boxes
                );
            }
        }
    }
}

/// `R(K) = K G Gᵀ + sym(D M⁻¹ M_d)` at `q`, from the file's graphs by the interpreter (an
/// evaluation independent of the certificate's interval code): (r00, r01, r11).
fn r_of(m: &Model, q: &[f64], k: f64) -> [f64; 3] {
    let p = m.default_params();
    let ev = |name: &str| {
        m.eval(name, q, &p)
            .unwrap()
            .into_iter()
            .flatten()
            .collect::<Vec<f64>>()
    };
    let (mm, md, g, d) = (ev("M"), ev("M_d"), ev("G"), ev("D"));
    let det = mm[0] * mm[3] - mm[1] * mm[2];
    let minv = [mm[3] / det, -mm[1] / det, -mm[2] / det, mm[0] / det];
    let mul = |a: &[f64], b: &[f64]| {
        [
            a[0] * b[0] + a[1] * b[2],
            a[0] * b[1] + a[1] * b[3],
            a[2] * b[0] + a[3] * b[2],
            a[2] * b[1] + a[3] * b[3],
        ]
    };
    let f = mul(&d, &mul(&minv, &md));
    [
        k * g[0] * g[0] + f[0],
        k * g[0] * g[1] + 0.5 * (f[1] + f[2]),
        k * g[1] * g[1] + f[3],
    ]
}

fn lambda_min(r: [f64; 3]) -> f64 {
    let (a, b, d) = (r[0], r[1], r[2]);
    0.5 * (a + d) - (0.25 * (a - d) * (a - d) + b * b).sqrt()
}

#[test]
fn the_friction_case_holds_in_an_independent_evaluation() {
    use idapbc_verify::certify::FrictionKind;
    for (name, json) in shipped() {
        let m = parse(&json);
        let c = run(&m, &limited(Damping::Model));
        let f = c
            .friction
            .as_ref()
            .expect("a friction case with --damping model");
        match f.case {
            FrictionKind::Structural => {
                // No gain, however large, makes R ⪰ 0 at the named point.
                let q: Vec<f64> = f
                    .point
                    .as_ref()
                    .unwrap()
                    .0
                    .iter()
                    .map(|(_, v)| *v)
                    .collect();
                for k in [0.0, f.k_v, 1e2 * f.k_v, 1e6 * f.k_v] {
                    assert!(
                        lambda_min(r_of(&m, &q, k)) < 0.0,
                        "{name}: K = {k} gives R ⪰ 0 at {q:?}"
                    );
                }
            }
            FrictionKind::Gain => {
                // The certified gain gives R ⪰ 0 on a grid; a gain 1 % below the attained
                // value does not, somewhere on it.
                let [lo, hi] = f.k_v_min.unwrap();
                let dom: Vec<[f64; 2]> = c
                    .domain
                    .iter()
                    .filter(|d| d.role == "q")
                    .map(|d| d.domain)
                    .collect();
                let grid: Vec<Vec<f64>> = (0..41 * 41)
                    .map(|i| {
                        let u = [(i % 41) as f64 / 40.0, (i / 41) as f64 / 40.0];
                        (0..2)
                            .map(|j| dom[j][0] + (dom[j][1] - dom[j][0]) * u[j])
                            .collect()
                    })
                    .collect();
                for q in &grid {
                    let r = r_of(&m, q, hi);
                    assert!(
                        lambda_min(r) >= -1e-12 * (r[0].abs() + r[2].abs()),
                        "{name}: K_v = {hi} leaves R indefinite at {q:?}"
                    );
                }
                assert!(
                    grid.iter()
                        .any(|q| lambda_min(r_of(&m, q, 0.99 * lo)) < 0.0),
                    "{name}: 0.99 × {lo} already suffices"
                );
            }
            other => panic!("{name}: friction case {other:?}: {}", f.message),
        }
    }
}
