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
    let robust = |extra: &[&str]| {
        let mut a = vec!["tune", "cs1", "--budget", "4", "--robust", "0.2"];
        a.extend_from_slice(extra);
        failed(&idapbc(dir.path(), &a))
    };
    let e = robust(&["--risk", "median"]);
    assert!(e.contains("expected mean, worst or cvar:Q"), "{e}");
    let e = robust(&["--risk", "cvar:1.2"]);
    assert!(e.contains("Q must be in [0, 1)"), "{e}");
    let e = robust(&["--check-seed", "1"]);
    assert!(e.contains("is the search's seed"), "{e}");
    let e = robust(&["--draws", "0"]);
    assert!(e.contains("draws must be at least 1"), "{e}");
}

#[test]
fn a_20_candidate_robust_tune_reports_the_check_and_its_command_reproduces_it() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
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
        "--robust",
        "0.2",
        "--draws",
        "4",
        "--check-runs",
        "8",
        "--out",
        "r",
        "--quiet",
    ];
    let out = ok(&idapbc(dir.path(), &args));
    assert!(out.contains("robust evaluations in"), "{out}");
    assert!(out.contains("nominal search: "), "{out}");
    let md = std::fs::read_to_string(dir.path().join("r/tune.md")).unwrap();
    for want in [
        "**Robust objective.** the mean of J over the draws, J on each of 4 plants",
        "**On the nominal plant:**",
        "Nominal performance lost against the nominal winner",
        "**On a fresh Monte Carlo:** 8 plants, every physical parameter within ±20.00 % of nominal, seed 4 (the search used seed 3)",
        "| run | stable | catchable | stable / catchable | stable, not catchable | median J | 95th percentile J |",
        "| robust |",
        "| nominal winner |",
        "| baseline |",
    ] {
        assert!(md.contains(want), "tune.md lacks {want}:\n{md}");
    }
    // tuned.toml: the robust winner, the nominal winner, the baseline; its first line is the
    // command with the spread, the draws, the risk and the seed.
    let toml = std::fs::read_to_string(dir.path().join("r/tuned.toml")).unwrap();
    let first = toml.lines().next().unwrap();
    let command = first
        .strip_prefix("# Written by `")
        .and_then(|l| l.split('`').next())
        .unwrap();
    assert!(
        command.contains("--seed 3") && command.contains("--robust 0.2 --draws 4 --risk mean"),
        "{command}"
    );
    let sim = ok(&idapbc(
        dir.path(),
        &["simulate", "r/tuned.toml", "--out", "s", "--format", "json"],
    ));
    let json: serde_json::Value = serde_json::from_str(&sim).unwrap();
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 3);
    assert!(cases[0]["label"]
        .as_str()
        .unwrap()
        .starts_with("robust-tuned: k="));
    assert!(cases[1]["label"]
        .as_str()
        .unwrap()
        .starts_with("nominal-tuned: k="));
    assert_eq!(cases[2]["gains"]["k"], 1.0);
    // The recorded command reproduces the search.
    let mut again: Vec<&str> = command.split_whitespace().skip(1).collect();
    again.extend(["--check-runs", "8", "--out", "r2", "--quiet"]);
    ok(&idapbc(dir.path(), &again));
    let toml2 = std::fs::read_to_string(dir.path().join("r2/tuned.toml")).unwrap();
    assert_eq!(toml, toml2);
}

#[test]
fn montecarlo_classifies_the_plants_by_the_catch_test() {
    let dir = tempfile::tempdir().unwrap();
    let out = ok(&idapbc(
        dir.path(),
        &[
            "montecarlo",
            "cs2",
            "--case",
            "6",
            "--runs",
            "10",
            "--catchable",
            "--out",
            "m",
            "--quiet",
        ],
    ));
    // CS2's actuator is ideal: no supply, every plant catchable.
    assert!(out.contains("catchable 1.000"), "{out}");
    let csv = std::fs::read_to_string(dir.path().join("m/runs.csv")).unwrap();
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .ends_with(",badness,catchable,catch_t,catch_peak"));
    assert!(csv.lines().skip(1).all(|l| l.ends_with(",true,,")), "{csv}");
    let md = std::fs::read_to_string(dir.path().join("m/montecarlo.md")).unwrap();
    assert!(md.contains("**The physical bound.** Stable"), "{md}");
    assert!(md.contains("the actuator does not saturate"), "{md}");
}
