//! The sampled verification as a library (`idapbc_verify::verify`): the committed model
//! passes, a doctored one fails by name.
//! The command's exit codes and parameter files are tested in `cli/tests/verify.rs`.

use std::path::PathBuf;

fn committed() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../controller/model/uips.json")
}

fn load(bytes: &[u8]) -> idapbc_codegen::ir::Model {
    idapbc_codegen::schema::parse(bytes).expect("a valid model")
}

#[test]
fn the_committed_model_passes_every_check() {
    let model = load(&std::fs::read(committed()).unwrap());
    let report = idapbc_verify::verify(&model, &model.default_params(), 1000, 1).unwrap();
    let names: Vec<&str> = report.rows.iter().map(|r| r.name.as_str()).collect();
    for want in [
        "res_kinetic",
        "res_potential",
        "res_inertia",
        "res_matching",
        "M_d > 0",
        "equilibrium_check",
    ] {
        assert!(names.contains(&want), "missing check {want}: {names:?}");
    }
    assert!(report.failed().is_empty(), "{}", report.table());
    // Residuals are at rounding level, far inside the tolerance.
    for r in report.rows.iter().filter(|r| r.name.starts_with("res_")) {
        assert!(r.max_rel < 1e-11, "{}", report.table());
    }
}

/// Replace the constant 3 of M_d₂₂ = k cos³θ / (3 l²) by 3.3 in the residual graphs.
fn doctored() -> String {
    let mut doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(committed()).unwrap()).unwrap();
    let mut changed = 0;
    for f in doc["functions"].as_array_mut().unwrap() {
        for n in f["nodes"].as_array_mut().unwrap() {
            if n["op"] == "const" && n["value"].as_f64() == Some(3.0) {
                n["value"] = serde_json::json!(3.3);
                changed += 1;
            }
        }
    }
    assert!(changed > 0, "the model has no constant 3 to doctor");
    serde_json::to_string(&doc).unwrap()
}

#[test]
fn a_doctored_inertia_fails_the_matching_pdes_by_name() {
    let model = load(doctored().as_bytes());
    let report = idapbc_verify::verify(&model, &model.default_params(), 500, 1).unwrap();
    let failed: Vec<&str> = report.failed().iter().map(|r| r.name.as_str()).collect();
    assert!(
        failed.contains(&"res_kinetic") || failed.contains(&"res_potential"),
        "failed: {failed:?}\n{}",
        report.table()
    );
}
