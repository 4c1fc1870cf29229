//! `idapbc verify` as a command: its table, its exit codes, its parameter files.

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn verify(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_idapbc"))
        .arg("verify")
        .args([
            "--model",
            root().join("controller/model/uips.json").to_str().unwrap(),
            "--points",
            "300",
        ])
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn the_committed_model_prints_its_table_and_exits_0() {
    let out = verify(&[]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for row in [
        "res_kinetic",
        "(14)",
        "res_potential",
        "(15)",
        "res_inertia",
        "res_matching",
        "M_d > 0",
        "seed",
    ] {
        assert!(stdout.contains(row), "missing {row} in\n{stdout}");
    }
    assert!(!stdout.contains("FAIL"));
}

#[test]
fn a_parameter_file_with_k_not_positive_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.toml");
    std::fs::write(&file, "k = 0.0\nP = 10\n").unwrap();
    let out = verify(&["--params", file.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("`k`") && stderr.contains("> 0"), "{stderr}");
}

#[test]
fn unknown_parameters_and_non_numbers_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.toml");
    std::fs::write(&file, "kk = 1.0\n").unwrap();
    let out = verify(&["--params", file.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown parameter `kk`"));
    std::fs::write(&file, "k = \"five\"\n").unwrap();
    let out = verify(&["--params", file.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("`k` must be a number"));
}

#[test]
fn other_parameter_values_still_pass_the_matching_conditions() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("rig.toml");
    std::fs::write(
        &file,
        "M = 0.1293\nJ = 3.8704e-5\nkt = 0.065\nR = 0.7878\nk = 10\nP = 10\n",
    )
    .unwrap();
    let out = verify(&["--params", file.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

#[test]
fn every_committed_model_verifies() {
    let dir = root().join("controller/model");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "json") {
            let out = Command::new(env!("CARGO_BIN_EXE_idapbc"))
                .args(["verify", "--points", "500", "--model", p.to_str().unwrap()])
                .output()
                .unwrap();
            let stdout = String::from_utf8_lossy(&out.stdout);
            assert!(out.status.success(), "{}:\n{stdout}", p.display());
            assert!(
                stdout.contains("res_kinetic") && stdout.contains("res_matching"),
                "{stdout}"
            );
            n += 1;
        }
    }
    assert!(n >= 1);
}

fn certify(model: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_idapbc"))
        .args(["verify", "--certify", "--residual-boxes", "50", "--model"])
        .arg(model)
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn certify_writes_its_certificate_and_exits_1_when_a_condition_is_refuted() {
    // The cart-pole's pivot friction refutes the dissipation (docs/math/certificate.md).
    let dir = tempfile::tempdir().unwrap();
    let cert = dir.path().join("uips.cert.json");
    let out = certify(
        &root().join("controller/model/uips.json"),
        &["--out", cert.to_str().unwrap()],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    for needle in [
        "M_d_positive",
        "proved",
        "dissipation",
        "REFUTED",
        "not every condition is proved",
    ] {
        assert!(stdout.contains(needle), "missing {needle} in\n{stdout}");
    }
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&cert).unwrap()).unwrap();
    assert_eq!(v["format"], "idapbc-certificate");
    assert_eq!(v["model"], "uips");
    let d = v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "dissipation")
        .unwrap();
    assert_eq!(d["status"], "refuted");
    assert!(d["witness"]["direction"].is_array(), "{d}");
    assert!(v["roa_level"].is_null());
}

#[test]
fn certify_with_damping_none_states_the_region_of_attraction() {
    let out = certify(
        &root().join("controller/model/uips.json"),
        &["--damping", "none"],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("damping none (b2 = 0)"), "{stdout}");
    assert!(
        stdout.contains("region of attraction: H_d <") && stdout.contains("from rest, |theta| ≤"),
        "{stdout}"
    );
}

#[test]
fn certify_exits_0_when_every_condition_is_proved() {
    // The inertia-wheel pendulum as given, with its residuals recorded as proved by the design
    // (the key the design engine writes, docs/graph-format.md).
    let mut doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(root().join("controller/model/iwp.json")).unwrap())
            .unwrap();
    for f in doc["functions"].as_array_mut().unwrap() {
        if f["role"] == "residual" {
            f.as_object_mut()
                .unwrap()
                .insert("identically_zero".into(), "sympy".into());
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("iwp.json");
    std::fs::write(&file, serde_json::to_string(&doc).unwrap()).unwrap();
    let out = certify(&file, &[]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(
        stdout.contains("every condition is proved") && !stdout.contains("not every"),
        "{stdout}"
    );
    assert!(stdout.contains("proved by the design"), "{stdout}");
}

#[test]
fn certify_options_need_certify_and_a_positive_time() {
    let model = root().join("controller/model/iwp.json");
    let out = Command::new(env!("CARGO_BIN_EXE_idapbc"))
        .args(["verify", "--max-boxes", "10", "--model"])
        .arg(&model)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--certify"));
    let out = certify(&model, &["--time=0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--time must be a positive"));
}

#[test]
fn certify_loop_real_prints_the_region_writes_it_and_exits_1_unless_proved() {
    // Half a second is not enough to prove the iwp's region (about a minute): the command
    // must say so, write what it has, and exit 1.
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("region.json");
    let out = Command::new(env!("CARGO_BIN_EXE_idapbc"))
        .args([
            "verify",
            "--model",
            "iwp",
            "--certify",
            "--loop",
            "real",
            "--time",
            "0.5",
            "--out",
        ])
        .arg(&json)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for line in [
        "real loop: x = (theta, phi, theta_dot, phi_dot, zeta)",
        // An unproved loop states no region (no c, no bound of |v|).
        "no region proved",
        "boxes ",
        "status: unknown",
        "supply 24 V",
    ] {
        assert!(stdout.contains(line), "no {line:?} in:\n{stdout}");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["format"], "idapbc-real-loop-region");
    assert_eq!(v["status"], "unknown");
    assert_eq!(v["p"].as_array().map(|a| a.len()), Some(5));
}
