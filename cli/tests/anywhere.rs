//! The installed binary works from any directory: the shipped scenarios are embedded, and the
//! design script is found in the repository it was built from.

use std::process::Command;

fn idapbc(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_idapbc"))
        .args(args)
        .current_dir(dir)
        .env_remove("IDAPBC_DESIGN")
        .output()
        .unwrap()
}

#[test]
fn a_shipped_scenario_runs_outside_the_repository() {
    let dir = tempfile::tempdir().unwrap();
    let out = idapbc(
        dir.path(),
        &[
            "simulate", "cs1", "--case", "4", "--out", "o", "--format", "json",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.path().join("o/cs1-case4.csv")).unwrap();
    assert_eq!(
        csv.lines().next(),
        Some("t,x,theta,x_dot,theta_dot,zeta,u1,v,d")
    );
    assert_eq!(csv.lines().count(), 1 + 15_001);
    let out = idapbc(dir.path(), &["simulate", "nope"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("shipped scenarios: cs1"));
}

#[test]
fn design_finds_its_script_or_says_in_one_line_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    // A folder that is not the design script's: one line naming the fix, no traceback.
    let out = idapbc(dir.path(), &["design", "--list", "--design-dir", "."]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("is not the design script's folder"), "{err}");
    assert!(!err.contains("Traceback"), "{err}");
}
