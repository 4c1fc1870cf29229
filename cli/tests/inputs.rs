//! Every bad input a new user met (issue 28) exits non-zero with one named message, said once:
//! one line on standard error, no usage text, no traceback. And every argument of every
//! subcommand has a help line.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use clap::CommandFactory;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn model(name: &str) -> String {
    root()
        .join(format!("controller/model/{name}.json"))
        .display()
        .to_string()
}

fn idapbc_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_idapbc"))
        .args(args)
        .current_dir(dir)
        .env_remove("IDAPBC_DESIGN")
        .output()
        .unwrap()
}

fn idapbc(args: &[&str]) -> Output {
    idapbc_in(&root(), args)
}

/// The one line a refused input gives: exit 2, nothing on stdout, one line on stderr.
fn refused(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "one line, said once:\n{err}");
    for foreign in [
        "Traceback",
        "usage:",
        "Usage:",
        "refused",
        "Some(",
        "exit status",
    ] {
        assert!(!err.contains(foreign), "{foreign:?} in\n{err}");
    }
    assert!(
        out.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    err.trim_end().to_string()
}

#[test]
fn codegen_refuses_kernels_in_f64() {
    let dir = tempfile::tempdir().unwrap();
    let rs = dir.path().join("m.rs");
    let out = idapbc(&[
        "codegen",
        "--model",
        &model("uips"),
        "--float",
        "f64",
        "--math",
        "kernels",
        "--out",
        rs.to_str().unwrap(),
    ]);
    assert_eq!(
        refused(&out),
        "idapbc: error: --math kernels is for --float f32 only (the kernels are f32 functions): \
         use --float f32, or --math libm (the f64 default) or std"
    );
    assert!(!rs.exists());
    // The two meant combinations still work.
    for float in ["f32", "f64"] {
        let out = idapbc(&["codegen", "--model", &model("uips"), "--float", float]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn simulate_refuses_csv_every_0_and_a_directory() {
    let dir = tempfile::tempdir().unwrap();
    let out = idapbc_in(
        dir.path(),
        &["simulate", "cs1", "--case", "4", "--csv-every", "0"],
    );
    assert_eq!(
        refused(&out),
        "idapbc: error: --csv-every must be at least 1 (1 writes every output step, N every \
         N-th), not 0"
    );
    assert!(!dir.path().join("out").exists(), "nothing written");
    let scenarios = root().join("scenarios/uips");
    let out = idapbc(&["simulate", scenarios.to_str().unwrap()]);
    let err = refused(&out);
    assert!(
        err.starts_with(&format!(
            "idapbc: error: scenario {} is a directory, not a scenario file: give one of its \
             .toml files (cs1.toml, cs2.toml",
            scenarios.display()
        )),
        "{err}"
    );
    // A directory of the working directory, named without a slash, and an empty one.
    std::fs::create_dir(dir.path().join("mine")).unwrap();
    let out = idapbc_in(dir.path(), &["simulate", "mine"]);
    assert_eq!(
        refused(&out),
        "idapbc: error: scenario mine is a directory, not a scenario file, and it holds no \
         .toml file"
    );
}

#[test]
fn reproduce_refuses_one_scenario_twice_before_writing_anything() {
    let dir = tempfile::tempdir().unwrap();
    let out = idapbc_in(dir.path(), &["reproduce", "cs1", "cs1", "--out", "rep"]);
    assert_eq!(
        refused(&out),
        "idapbc: error: scenario cs1 is given twice to reproduce (by name or in two files); \
         each needs its own name"
    );
    assert!(!dir.path().join("rep").exists(), "nothing written");
}

#[test]
fn verify_refuses_no_points() {
    let out = idapbc(&["verify", "--model", &model("uips"), "--points", "0"]);
    assert_eq!(
        refused(&out),
        "idapbc: error: --points: the sampled checks need at least 1 point, not 0: a sample of \
         no points checks nothing"
    );
}

#[test]
fn verify_refuses_total_boxes_0_and_total_boxes_without_the_real_loop() {
    let m = model("iwp");
    let out = idapbc(&[
        "verify",
        "--model",
        &m,
        "--certify",
        "--loop",
        "real",
        "--total-boxes",
        "0",
    ]);
    assert_eq!(
        refused(&out),
        "idapbc: error: --total-boxes must be at least 1 (the most boxes of the whole real-loop \
         search)"
    );
    let out = idapbc(&["verify", "--model", &m, "--certify", "--total-boxes", "5"]);
    assert_eq!(
        refused(&out),
        "idapbc: error: --total-boxes applies only with --loop real"
    );
}

#[test]
fn a_version_written_as_a_string_says_it_must_be_the_integer_2() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(model("uips")).unwrap();
    assert_eq!(text.matches("\"version\": 2,").count(), 1);
    let bad = dir.path().join("v.json");
    std::fs::write(
        &bad,
        text.replacen("\"version\": 2,", "\"version\": \"2\",", 1),
    )
    .unwrap();
    let bad = bad.to_str().unwrap();
    let want = format!(
        "idapbc: error: {bad}: version: the version must be the integer 2, not the string \"2\""
    );
    for args in [
        vec!["codegen", "--model", bad],
        vec!["verify", "--model", bad],
        vec![
            "eval",
            "--model",
            bad,
            "--function",
            "M_d",
            "--at",
            "x=0,theta=0",
        ],
    ] {
        assert_eq!(refused(&idapbc(&args)), want, "{args:?}");
    }
}

#[test]
fn an_inputs_csv_with_a_byte_order_mark_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.csv");
    let bom = dir.path().join("bom.csv");
    let csv = "x,theta\n0,0.1\n0.2,-0.3\n";
    std::fs::write(&plain, csv).unwrap();
    std::fs::write(&bom, format!("\u{feff}{csv}")).unwrap();
    let run = |p: &Path| {
        let out = idapbc(&[
            "eval",
            "--model",
            &model("uips"),
            "--function",
            "M_d",
            "--inputs",
            p.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        out.stdout
    };
    let want = run(&plain);
    assert_eq!(String::from_utf8_lossy(&want).lines().count(), 3);
    assert_eq!(run(&bom), want);
}

#[test]
fn a_negative_number_is_a_value_with_a_space_as_with_an_equals_sign() {
    let dir = tempfile::tempdir().unwrap();
    let mc = |spread: &[&str]| {
        let mut args = vec!["montecarlo", "cs2", "--runs", "2", "--quiet", "--out", "mc"];
        args.extend_from_slice(spread);
        refused(&idapbc_in(dir.path(), &args))
    };
    let want = "idapbc: error: spread -0.1 must be in [0, 1): a parameter must keep its sign";
    assert_eq!(mc(&["--spread", "-0.1"]), want);
    assert_eq!(mc(&["--spread=-0.1"]), want);
    let out = idapbc(&[
        "verify",
        "--model",
        &model("uips"),
        "--certify",
        "--time",
        "-1",
    ]);
    assert_eq!(
        refused(&out),
        "idapbc: error: --time must be a positive number of seconds, not -1"
    );
}

#[test]
fn every_argument_of_every_subcommand_has_a_help_line() {
    let cli = idapbc::app::Cli::command();
    let mut missing = Vec::new();
    let mut seen = 0;
    for sub in cli.get_subcommands() {
        for arg in sub.get_arguments() {
            let id = arg.get_id().as_str();
            if id == "help" || id == "version" {
                continue;
            }
            seen += 1;
            let help = arg.get_help().map(|h| h.to_string()).unwrap_or_default();
            if help.trim().is_empty() {
                missing.push(format!("{} --{id}", sub.get_name()));
            }
        }
    }
    assert!(seen > 60, "only {seen} arguments walked");
    assert!(
        missing.is_empty(),
        "arguments without a help line: {missing:?}"
    );
    let sub = |name: &str| {
        cli.get_subcommands()
            .find(|s| s.get_name() == name)
            .unwrap()
            .clone()
    };
    let tune = sub("tune");
    let check_runs = tune
        .get_arguments()
        .find(|a| a.get_id() == "check_runs")
        .unwrap();
    assert!(
        check_runs
            .get_help()
            .unwrap()
            .to_string()
            .contains("Only with `--robust`"),
        "{:?}",
        check_runs.get_help()
    );
    // `eval`'s usage line shows both ways of giving the states.
    let usage = sub("eval").render_usage().to_string();
    assert!(
        usage.contains("--inputs") && usage.contains("--at"),
        "{usage}"
    );
}

#[test]
fn eval_without_states_names_both_ways() {
    let out = idapbc(&["eval", "--model", &model("uips"), "--function", "M_d"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(err.contains("<--inputs <INPUTS>|--at <AT>>"), "{err}");
}

/// A shipped module copied out of the package and renamed, its relative imports made
/// absolute, as a module outside the package writes them.
fn module_copy(dir: &Path, name: &str) -> PathBuf {
    let text =
        std::fs::read_to_string(root().join("python-design/idapbc_design/systems/iwp.py")).unwrap();
    let text = text.replace("\nfrom ..", "\nfrom idapbc_design.");
    assert!(!text.contains("from .."));
    let path = dir.join(format!("{name}.py"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn design_of_a_module_anywhere_writes_under_out_design() {
    let dir = tempfile::tempdir().unwrap();
    module_copy(dir.path(), "rig");
    let out = idapbc_in(dir.path(), &["design", "rig.py"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json = dir.path().join("out/design/rig.json");
    let fresh: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let shipped: serde_json::Value =
        serde_json::from_slice(&std::fs::read(model("iwp")).unwrap()).unwrap();
    assert_eq!(fresh["functions"], shipped["functions"]);
    assert!(dir.path().join("out/design/rig.design.md").is_file());
    // The model file it wrote is one the other commands take.
    let out = idapbc_in(
        dir.path(),
        &["verify", "--model", "out/design/rig.json", "--points", "50"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

#[test]
fn design_refusals_are_one_line_naming_the_file_or_the_system() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("nosys.py"), "import idapbc_design\nX = 1\n").unwrap();
    std::fs::write(
        d.join("boom.py"),
        "import idapbc_design\nimport no_such_package\n",
    )
    .unwrap();
    let nosys = d.join("nosys.py");
    assert_eq!(
        refused(&idapbc_in(d, &["design", "nosys.py"])),
        format!(
            "idapbc_design: error: {}: defines no SYSTEM (a system module binds SYSTEM = \
             System(...), see the shipped idapbc_design/systems/*.py)",
            nosys.display()
        )
    );
    assert_eq!(
        refused(&idapbc_in(d, &["design", "boom.py"])),
        format!(
            "idapbc_design: error: {}:2: cannot import: ModuleNotFoundError: No module named \
             'no_such_package'",
            d.join("boom.py").display()
        )
    );
    // The shipped systems, by name: the registry's.
    let mut shipped: Vec<&str> = idapbc_experiment::SYSTEMS.iter().map(|s| s.name).collect();
    shipped.sort_unstable();
    assert_eq!(
        refused(&idapbc_in(d, &["design", "--model", "nosuch"])),
        format!(
            "idapbc_design: error: no shipped system named 'nosuch'; the shipped systems are \
             {} (or give a system module's path)",
            shipped.join(", ")
        )
    );
    // An output under a regular file cannot be written: said before the design runs.
    std::fs::write(d.join("file"), "").unwrap();
    assert_eq!(
        refused(&idapbc_in(
            d,
            &["design", "--model", "iwp", "--out", "file/iwp.json"]
        )),
        format!(
            "idapbc_design: error: cannot write {}: {} is not a directory",
            d.join("file/iwp.json").display(),
            d.join("file").display()
        )
    );
    assert!(!d.join("out").exists(), "nothing written");
}
