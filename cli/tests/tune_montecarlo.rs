//! `idapbc tune` and `idapbc montecarlo` from the command line, on short budgets: the files
//! they promise, a tuned scenario and a worst run that `simulate` replays, named errors.

use std::path::Path;
use std::process::{Command, Output};

fn idapbc(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_idapbc"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn failed(o: &Output) -> String {
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_20_evaluation_tune_writes_a_scenario_that_simulate_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = ok(&idapbc(
        dir.path(),
        &[
            "tune",
            "cs1",
            "--case",
            "1",
            "--gains",
            "k,P,K_v",
            "--budget",
            "20",
            "--seed",
            "3",
            "--v-limit",
            "12",
            "--compare",
            "4",
            "--out",
            "t",
            "--quiet",
        ],
    ));
    assert!(out.contains("idapbc tune: cs1 case 1:"), "{out}");
    for f in ["tuned.toml", "tune.md", "tune.svg", "history.svg"] {
        assert!(dir.path().join("t").join(f).is_file(), "{f} missing");
    }
    let md = std::fs::read_to_string(dir.path().join("t/tune.md")).unwrap();
    for want in [
        "**Objective.**",
        "| tuned |",
        "| baseline |",
        "| case 4 |",
        "NMAE x",
        "history.svg",
    ] {
        assert!(md.contains(want), "tune.md lacks {want}:\n{md}");
    }
    let toml = std::fs::read_to_string(dir.path().join("t/tuned.toml")).unwrap();
    assert!(toml.starts_with("# Written by `idapbc tune cs1"), "{toml}");
    // Case 1 tuned, case 2 the baseline (1, 1, 1), case 3 the compared case 4.
    let sim = ok(&idapbc(
        dir.path(),
        &["simulate", "t/tuned.toml", "--out", "s", "--format", "json"],
    ));
    let json: serde_json::Value = serde_json::from_str(&sim).unwrap();
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 3);
    assert!(cases[0]["label"].as_str().unwrap().starts_with("tuned: k="));
    assert_eq!(cases[1]["gains"]["k"], 1.0);
    assert_eq!(cases[2]["gains"]["P"], 5.0);
    assert!(dir.path().join("s/cs1-tuned-case1.csv").is_file());
}

#[test]
fn a_20_run_monte_carlo_writes_its_report_and_a_replayable_worst_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = ok(&idapbc(
        dir.path(),
        &[
            "montecarlo",
            "cs2",
            "--case",
            "5",
            "--spread",
            "0.2",
            "--runs",
            "20",
            "--seed",
            "2",
            "--out",
            "m",
            "--quiet",
        ],
    ));
    assert!(out.contains("20 runs in"), "{out}");
    for f in ["montecarlo.md", "runs.csv", "histograms.svg", "worst.toml"] {
        assert!(dir.path().join("m").join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.path().join("m/runs.csv")).unwrap();
    assert_eq!(csv.lines().count(), 21);
    assert!(csv.lines().next().unwrap().starts_with("run,g,r,R,"));
    let md = std::fs::read_to_string(dir.path().join("m/montecarlo.md")).unwrap();
    assert!(
        md.contains("| in the domain for the whole run and settled (stable) |"),
        "{md}"
    );
    assert!(md.contains("**Worst run**"));
    let sim = ok(&idapbc(
        dir.path(),
        &["simulate", "m/worst.toml", "--out", "w", "--format", "json"],
    ));
    assert!(sim.contains("\"scenario\": \"cs2-mc"), "{sim}");
}

#[test]
fn bad_requests_are_named_errors() {
    let dir = tempfile::tempdir().unwrap();
    let e = failed(&idapbc(
        dir.path(),
        &["tune", "cs1", "--gains", "kk", "--budget", "20"],
    ));
    assert!(e.contains("unknown gain \"kk\""), "{e}");
    let e = failed(&idapbc(
        dir.path(),
        &["tune", "cs1", "--bounds", "k=1", "--budget", "20"],
    ));
    assert!(e.contains("expected lo:hi"), "{e}");
    let e = failed(&idapbc(
        dir.path(),
        &["tune", "cs1", "--criterion", "fast", "--budget", "20"],
    ));
    assert!(
        e.contains("known criteria are itae, iae, ise, amplitude"),
        "{e}"
    );
    let e = failed(&idapbc(
        dir.path(),
        &["tune", "cs1", "--start", "k=abc", "--budget", "20"],
    ));
    assert!(e.contains("is not a number"), "{e}");
    let e = failed(&idapbc(
        dir.path(),
        &["montecarlo", "cs2", "--spread", "1.5", "--runs", "2"],
    ));
    assert!(e.contains("spread 1.5 must be in [0, 1)"), "{e}");
    let e = failed(&idapbc(
        dir.path(),
        &["montecarlo", "cs2", "--case", "9", "--runs", "2"],
    ));
    assert!(e.contains("no case 9"), "{e}");
}
