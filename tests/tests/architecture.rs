//! ARCHITECTURE.md's table of the files a system needs ("A system is one folder (or file) per
//! layer") stays true: every registered system has each file of the table's "every system"
//! column and each registration of its last column, and every per-system file in the tree (a
//! path with a component named after a system: `<name>`, `<name>_…`, `…_<name>`) is one of
//! the table's. It adds no system: it reads the tree as it is.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The table's rows, each as its cells.
fn rows() -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    let start = text
        .find("## A system is one folder (or file) per layer")
        .expect("ARCHITECTURE.md has the section");
    let section = &text[start..];
    let section = &section[..section[3..].find("\n## ").map_or(section.len(), |e| e + 3)];
    let rows: Vec<Vec<String>> = section
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| layer"))
        .map(|l| {
            l.trim_matches('|')
                .split(" | ")
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect();
    assert!(rows.len() >= 7, "the table has its rows: {rows:?}");
    for r in &rows {
        assert_eq!(r.len(), 4, "four columns: {r:?}");
    }
    rows
}

/// The `code` spans of a cell.
fn spans(cell: &str) -> Vec<&str> {
    cell.split('`').skip(1).step_by(2).collect()
}

/// The per-system path patterns of a cell (`plant/src/systems/<name>.rs`).
fn patterns(cell: &str) -> Vec<String> {
    spans(cell)
        .into_iter()
        .filter(|s| s.contains("<name>") && s.contains('/'))
        .map(str::to_string)
        .collect()
}

/// (file, text it must contain) of a registration cell: each path followed by the first span
/// that names `<name>`.
fn registrations(cell: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut file: Option<&str> = None;
    for s in spans(cell) {
        if s.contains('/') && !s.contains("<name>") {
            file = Some(s);
        } else if let (Some(f), true) = (file, s.contains("<name>")) {
            out.push((f.to_string(), s.to_string()));
            file = None;
        }
    }
    out
}

/// Whether `path` matches `pattern`, where `*` is any run of characters but `/`.
fn glob(pattern: &str, path: &str) -> bool {
    match pattern.split_once('*') {
        None => pattern == path,
        Some((head, tail)) => {
            path.starts_with(head) && path.len() >= head.len() + tail.len() && {
                let rest = &path[head.len()..];
                (0..=rest.len()).any(|i| {
                    rest.is_char_boundary(i) && !rest[..i].contains('/') && glob(tail, &rest[i..])
                })
            }
        }
    }
}

fn files(dir: &Path, rel: &str, out: &mut Vec<String>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if name.starts_with('.')
            || ["target", "__pycache__", "node_modules"].contains(&name.as_str())
        {
            continue;
        }
        let r = if rel.is_empty() {
            name.clone()
        } else {
            format!("{rel}/{name}")
        };
        if e.file_type().unwrap().is_dir() {
            files(&e.path(), &r, out);
        } else {
            out.push(r);
        }
    }
}

/// The system a path belongs to, if a component is named after one.
fn owner<'a>(path: &str, systems: &[&'a str]) -> Option<&'a str> {
    path.split('/').find_map(|c| {
        let stem = c.split('.').next().unwrap_or(c);
        systems.iter().copied().find(|n| {
            stem == *n || stem.starts_with(&format!("{n}_")) || stem.ends_with(&format!("_{n}"))
        })
    })
}

#[test]
fn every_system_has_the_files_and_registrations_of_the_table() {
    let systems = idapbc_experiment::system::names();
    let mut tree = Vec::new();
    files(&root(), "", &mut tree);
    let mut missing = Vec::new();
    for r in rows() {
        for n in &systems {
            for p in patterns(&r[1]) {
                let p = p.replace("<name>", n);
                if !tree.iter().any(|f| glob(&p, f)) {
                    missing.push(p);
                }
            }
            for (file, text) in registrations(&r[3]) {
                let body = std::fs::read_to_string(root().join(&file))
                    .unwrap_or_else(|e| panic!("{file}: {e}"));
                let text = text.replace("<name>", n);
                if !body.contains(&text) {
                    missing.push(format!("{file}: `{text}`"));
                }
            }
        }
    }
    assert!(missing.is_empty(), "missing: {missing:#?}");
}

#[test]
fn every_per_system_file_in_the_tree_is_in_the_table() {
    let systems = idapbc_experiment::system::names();
    let rows = rows();
    let allowed: Vec<String> = rows
        .iter()
        .flat_map(|r| patterns(&r[1]).into_iter().chain(patterns(&r[2])))
        .collect();
    let mut tree = Vec::new();
    files(&root(), "", &mut tree);
    let mut seen = 0;
    let stray: Vec<&String> = tree
        .iter()
        .filter(|f| {
            owner(f, &systems).is_some_and(|n| {
                seen += 1;
                !allowed.iter().any(|p| glob(&p.replace("<name>", n), f))
            })
        })
        .collect();
    assert!(seen > 40, "found {seen} per-system files");
    assert!(
        stray.is_empty(),
        "per-system files the table lacks: {stray:#?}"
    );
}

#[test]
fn the_glob_and_the_owner_rule() {
    assert!(glob("scenarios/iwp/*.toml", "scenarios/iwp/iwp-cs2.toml"));
    assert!(!glob("scenarios/iwp/*.toml", "scenarios/iwp/x/y.toml"));
    assert!(!glob("scenarios/iwp/*.toml", "scenarios/iwp/a.json"));
    let s = ["uips", "iwp"];
    assert_eq!(owner("tests/tests/iwp_closed_forms.rs", &s), Some("iwp"));
    assert_eq!(
        owner("python-design/tests/systems/test_uips.py", &s),
        Some("uips")
    );
    assert_eq!(owner("controller/model/uips.design.md", &s), Some("uips"));
    assert_eq!(owner("tests/tests/case_studies.rs", &s), None);
    assert_eq!(owner("scenarios/uips/cs1.toml", &s), Some("uips"));
}

/// The crates whose `[dependencies]` (not dev or build) name `dep`, among the workspace's
/// members and the crates kept out of it (the Python package, the board, the M4 benchmark).
fn depending_on(dep: &str) -> Vec<String> {
    let manifest = std::fs::read_to_string(root().join("Cargo.toml")).unwrap();
    let members = manifest
        .split("members = [")
        .nth(1)
        .and_then(|m| m.split(']').next())
        .expect("the workspace lists its members");
    let mut crates: Vec<String> = members
        .split(',')
        .map(|m| m.trim().trim_matches('"').to_string())
        .filter(|m| !m.is_empty())
        .collect();
    crates.extend(["python", "examples/board-mps2", "bench/m4"].map(String::from));
    let mut found: Vec<String> = crates
        .into_iter()
        .filter(|c| {
            let Ok(text) = std::fs::read_to_string(root().join(c).join("Cargo.toml")) else {
                return false;
            };
            let mut in_deps = false;
            text.lines().any(|l| {
                let l = l.trim();
                if l.starts_with('[') {
                    in_deps = l == "[dependencies]";
                    return false;
                }
                in_deps
                    && l.split(['=', ' ', '.'])
                        .next()
                        .is_some_and(|name| name == dep)
            })
        })
        .collect();
    found.sort();
    found
}

/// ARCHITECTURE.md's invariants on error handling and parallelism: `anyhow` only in the
/// binaries' crates (the command, the PIL tool), the libraries' errors typed; rayon only
/// where runs are planned and run (experiment, and report's reproduce plan and figures),
/// never in the command, which is dispatch.
#[test]
fn anyhow_and_rayon_are_where_the_map_says() {
    assert_eq!(depending_on("anyhow"), ["cli", "tools/pil"]);
    assert_eq!(depending_on("rayon"), ["experiment", "report"]);
    // Not vacuous: the scan sees the dependencies every crate has.
    assert!(depending_on("idapbc-codegen").len() >= 5);
}

/// The calls that run something: a simulation, a search, a Monte Carlo, a certificate.
const RUNS: [&str; 14] = [
    "run_variant_case(",
    "run_variant(",
    "run_case(",
    "run_plan(",
    "run_all(",
    "montecarlo(",
    "certify(",
    "certify_real_loop(",
    "real_loop(",
    "measure_basin(",
    "swingups(",
    "reproduce(",
    "tune_with(",
    "session(",
];

#[test]
fn the_report_crate_runs_nothing_it_is_not_handed() {
    let mut rs = Vec::new();
    files(&root().join("report/src"), "", &mut rs);
    let rs: Vec<String> = rs.into_iter().filter(|f| f.ends_with(".rs")).collect();
    assert!(rs.len() >= 8, "the scan sees report's files: {rs:?}");
    let mut found = Vec::new();
    for f in &rs {
        let text = std::fs::read_to_string(root().join("report/src").join(f)).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for call in RUNS {
                // A call, not a definition or a method of the same name on a value.
                let at = code.find(call);
                if at.is_some_and(|i| !code[..i].ends_with("fn ") && !code[..i].ends_with('.')) {
                    found.push(format!("report/src/{f}:{}: {}", n + 1, line.trim()));
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "report runs these itself:\n{}",
        found.join("\n")
    );
    // Not vacuous: the same scan finds the runs where they are.
    let text = std::fs::read_to_string(root().join("experiment/src/reproduce.rs")).unwrap();
    assert!(RUNS.iter().any(|c| text.contains(c)));
}
