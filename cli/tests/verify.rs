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
