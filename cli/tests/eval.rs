//! `idapbc eval` as a command, and through it the comparison the constructive engine was held
//! to: the engine's models give the same functions as the hand designs they replace (main at
//! a2ab466, kept in `tests/fixtures/hand-designs/`) to 1e-10 relative over the domain; the
//! potentials up to their additive constant (the engine puts V_d(q*) = 0,
//! docs/math/constructive.md §3).

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn eval(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_idapbc"))
        .arg("eval")
        .args(args)
        .output()
        .unwrap()
}

/// The CSV `idapbc eval` printed: its header and rows.
fn table(out: &std::process::Output) -> (Vec<String>, Vec<Vec<f64>>) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// States spread over a model's declared domains (a deterministic LCG), as a CSV.
fn states(model: &Path, n: usize, dir: &Path) -> PathBuf {
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(model).unwrap()).unwrap();
    let inputs: Vec<(String, f64, f64)> = doc["inputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| {
            let d = i["domain"].as_array().unwrap();
            (
                i["name"].as_str().unwrap().to_string(),
                d[0].as_f64().unwrap(),
                d[1].as_f64().unwrap(),
            )
        })
        .collect();
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut unit = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut csv = inputs
        .iter()
        .map(|(n, ..)| n.as_str())
        .collect::<Vec<_>>()
        .join(",");
    csv.push('\n');
    for _ in 0..n {
        let row: Vec<String> = inputs
            .iter()
            .map(|(_, lo, hi)| format!("{:?}", lo + (hi - lo) * unit()))
            .collect();
        csv.push_str(&row.join(","));
        csv.push('\n');
    }
    let path = dir.join(format!(
        "{}.csv",
        model.file_stem().unwrap().to_str().unwrap()
    ));
    std::fs::write(&path, csv).unwrap();
    path
}

fn worst_relative(a: &[Vec<f64>], b: &[Vec<f64>], col: usize, shift: f64) -> f64 {
    let scale = a
        .iter()
        .map(|r| r[col].abs())
        .fold(0.0, f64::max)
        .max(1e-300);
    a.iter()
        .zip(b)
        .map(|(x, y)| (x[col] - (y[col] + shift)).abs())
        .fold(0.0, f64::max)
        / scale
}

#[test]
fn the_engines_models_give_the_hand_designs_functions() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["uips", "iwp", "furuta"] {
        let hand = root().join(format!("cli/tests/fixtures/hand-designs/{name}.json"));
        let engine = root().join(format!("controller/model/{name}.json"));
        let csv = states(&hand, 2000, dir.path());
        let csv = csv.to_str().unwrap();
        let run = |model: &Path, function: &str| {
            table(&eval(&[
                "--model",
                model.to_str().unwrap(),
                "--function",
                function,
                "--inputs",
                csv,
            ]))
        };
        // The potentials' constant: V_d(q*) of each (q* = 0 in every shipped system).
        let v0 = |model: &Path| {
            let q: Vec<String> = ["x", "theta", "phi", "alpha"]
                .iter()
                .filter(|n| {
                    let doc: serde_json::Value =
                        serde_json::from_slice(&std::fs::read(model).unwrap()).unwrap();
                    doc["inputs"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .any(|i| i["name"] == **n)
                })
                .map(|n| format!("{n}=0"))
                .collect();
            table(&eval(&[
                "--model",
                model.to_str().unwrap(),
                "--function",
                "V_d",
                "--at",
                &q.join(","),
            ]))
            .1[0][0]
        };
        let shift = v0(&hand) - v0(&engine);
        for function in [
            "iida_step",
            "M_d",
            "M_d_inv",
            "V_d",
            "H_d",
            "J2",
            "u1",
            "zeta_dot",
        ] {
            let (ha, a) = run(&hand, function);
            let (hb, b) = run(&engine, function);
            assert_eq!(ha, hb, "{name} {function}: columns");
            for (col, c) in ha.iter().enumerate() {
                let s = if c.starts_with("V_d") || c.starts_with("H_d") {
                    shift
                } else {
                    0.0
                };
                let rel = worst_relative(&a, &b, col, s);
                eprintln!("{name} {function} {c}: worst relative difference {rel:.3e}");
                assert!(rel <= 1e-10, "{name} {function} {c}: {rel:.3e}");
            }
        }
    }
}

#[test]
fn columns_are_named_by_shape_and_one_point_evaluates() {
    let model = root().join("controller/model/furuta.json");
    let (h, rows) = table(&eval(&[
        "--model",
        model.to_str().unwrap(),
        "--function",
        "M_d",
        "--at",
        "theta=0.3,alpha=0.1",
    ]));
    assert_eq!(h, ["M_d[0][0]", "M_d[0][1]", "M_d[1][0]", "M_d[1][1]"]);
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0][1], rows[0][2]);
    let (h, _) = table(&eval(&[
        "--model",
        model.to_str().unwrap(),
        "--function",
        "iida_step",
        "--at",
        "theta=0,alpha=0.1,theta_dot=0,alpha_dot=0,zeta=0",
    ]));
    assert_eq!(h, ["v", "zeta_dot", "u1", "H_d"]);
    let (h, _) = table(&eval(&[
        "--model",
        model.to_str().unwrap(),
        "--function",
        "grad_H_d",
        "--at",
        "theta=0,alpha=0.1,theta_dot=0,alpha_dot=0",
    ]));
    assert_eq!(
        h,
        ["grad_H_d[0]", "grad_H_d[1]", "grad_H_d[2]", "grad_H_d[3]"]
    );
}

#[test]
fn a_parameter_set_by_name_changes_the_value() {
    let model = root().join("controller/model/uips.json");
    let m = model.to_str().unwrap();
    let at = ["--function", "M_d", "--at", "x=0,theta=0"];
    let (_, k5) = table(&eval(&[&["--model", m][..], &at].concat()));
    let (_, k2) = table(&eval(&[&["--model", m, "--set", "k=2"][..], &at].concat()));
    assert_eq!(k5[0][0], 5.0); // M_d₁₁ = k cos θ
    assert_eq!(k2[0][0], 2.0);
}

#[test]
fn bad_input_is_a_named_error() {
    let model = root().join("controller/model/uips.json");
    let m = model.to_str().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("s.csv");
    std::fs::write(&csv, "x,extra\n0.1,5\n").unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--function", "M_d", "--inputs", csv.to_str().unwrap()],
            "has no input `theta` (function `M_d` needs x, theta)",
        ),
        (
            vec!["--function", "nope", "--at", "x=0"],
            "no function `nope`; it has: ",
        ),
        (
            vec!["--function", "M_d", "--at", "x=0,theta=0", "--set", "q=1"],
            "unknown parameter `q`",
        ),
        (
            vec!["--function", "M_d", "--at", "x=0,theta=0", "--set", "k=-1"],
            "parameter `k` = -1 must be",
        ),
        (
            vec!["--function", "M_d", "--at", "x=0,theta=zero"],
            "`theta` is not a number",
        ),
        (
            vec!["--function", "M_d_inv", "--at", "x=0,theta=NaN"],
            "is NaN at x=0, theta=NaN: outside the function's domain",
        ),
    ];
    for (args, message) in cases {
        let out = eval(&[&["--model", m][..], &args].concat());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(message), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}: nothing on stdout");
    }
}
