//! docs/errors.md catalogues every error the tools can return. This test reads the error types
//! from the sources with `syn`, so it cannot go stale: every public `enum …Error` of codegen,
//! controller, plant, experiment, report, derive, cli, verify, the runtime and the PIL host (tools/pil) must have each of its variants in the catalogue as `` `crate::path::Enum::Variant` ``,
//! every public `struct …Error` as `` `crate::path::Struct` ``, every Python exception
//! class of the design script as `` `Name` ``, and every exception class of the Python package
//! (python/: its extension module's and its Python modules') as `` `idapbc.Name` ``.
//! Conversely, every `### \`…\`` heading of the catalogue must name something that exists.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// (directory, crate name as written in Rust paths).
const CRATES: [(&str, &str); 10] = [
    ("codegen", "idapbc_codegen"),
    ("controller", "controller"),
    ("plant", "plant"),
    ("experiment", "idapbc_experiment"),
    ("report", "idapbc_report"),
    ("derive", "idapbc_derive"),
    ("cli", "idapbc"),
    ("tools/pil", "idapbc_pil"),
    ("verify", "idapbc_verify"),
    ("runtime", "idapbc_runtime"),
];

/// Types that are not named `…Error` but belong in the catalogue.
const ALSO: [&str; 1] = ["UnknownParam"];

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The identifiers that the crate root re-exports with `pub use`.
fn reexports(lib: &Path) -> BTreeSet<String> {
    fn walk(t: &syn::UseTree, out: &mut BTreeSet<String>) {
        match t {
            syn::UseTree::Path(p) => walk(&p.tree, out),
            syn::UseTree::Name(n) => {
                out.insert(n.ident.to_string());
            }
            syn::UseTree::Rename(r) => {
                out.insert(r.rename.to_string());
            }
            syn::UseTree::Group(g) => g.items.iter().for_each(|t| walk(t, out)),
            syn::UseTree::Glob(_) => {}
        }
    }
    let mut out = BTreeSet::new();
    let Ok(text) = std::fs::read_to_string(lib) else {
        return out;
    };
    let file = syn::parse_file(&text).unwrap();
    for item in &file.items {
        if let syn::Item::Use(u) = item {
            if matches!(u.vis, syn::Visibility::Public(_)) {
                walk(&u.tree, &mut out);
            }
        }
    }
    out
}

/// The module path of `file` inside `src` (`integrate.rs` → `["integrate"]`).
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap();
    let mut parts: Vec<String> = rel
        .iter()
        .map(|c| c.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap();
    let stem = last.trim_end_matches(".rs");
    if !matches!(stem, "lib" | "main" | "mod") {
        parts.push(stem.to_string());
    }
    parts
}

struct Found {
    /// `crate::…::Enum::Variant` and `crate::…::Struct`.
    required: Vec<String>,
    /// Every enum and struct path (for the reverse check).
    known: BTreeSet<String>,
    variants: usize,
}

fn collect() -> Found {
    let mut found = Found {
        required: Vec::new(),
        known: BTreeSet::new(),
        variants: 0,
    };
    for (dir, krate) in CRATES {
        let src = root().join(dir).join("src");
        let lib = src.join("lib.rs");
        let exported = reexports(&lib);
        let mut files = Vec::new();
        rs_files(&src, &mut files);
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            let file = syn::parse_file(&text).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            let module = module_of(&src, &f);
            let path_of = |name: &str| {
                if exported.contains(name) || module.is_empty() {
                    format!("{krate}::{name}")
                } else {
                    format!("{krate}::{}::{name}", module.join("::"))
                }
            };
            for item in &file.items {
                match item {
                    syn::Item::Enum(e) if matches!(e.vis, syn::Visibility::Public(_)) => {
                        let name = e.ident.to_string();
                        if !(name.ends_with("Error") || ALSO.contains(&name.as_str())) {
                            continue;
                        }
                        let p = path_of(&name);
                        found.known.insert(p.clone());
                        for v in &e.variants {
                            let vp = format!("{p}::{}", v.ident);
                            found.known.insert(vp.clone());
                            found.required.push(vp);
                            found.variants += 1;
                        }
                    }
                    syn::Item::Struct(s) if matches!(s.vis, syn::Visibility::Public(_)) => {
                        let name = s.ident.to_string();
                        if name.ends_with("Error") || ALSO.contains(&name.as_str()) {
                            let p = path_of(&name);
                            found.known.insert(p.clone());
                            found.required.push(p);
                        }
                    }
                    _ => {}
                }
            }
        }
    }
    found
}

fn python_exceptions() -> Vec<String> {
    let dir = root().join("python-design/idapbc_design");
    let mut names = Vec::new();
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "py"))
    {
        for line in std::fs::read_to_string(p).unwrap().lines() {
            if let Some(rest) = line.strip_prefix("class ") {
                if let Some((name, bases)) = rest.split_once('(') {
                    if bases.contains("Exception") || bases.contains("Error") {
                        names.push(name.trim().to_string());
                    }
                }
            }
        }
    }
    names
}

/// The Python package's exception classes, as `idapbc.Name`: those its extension module creates
/// (`create_exception!(idapbc, Name, Base, "doc")` in python/src/lib.rs) and those its Python
/// modules define (`class Name(Base)` with an `…Error` or `Exception` base, python/python/idapbc).
fn package_exceptions() -> Vec<String> {
    let mut names = Vec::new();
    let lib = root().join("python/src/lib.rs");
    let text = std::fs::read_to_string(&lib).unwrap();
    let file = syn::parse_file(&text).unwrap_or_else(|e| panic!("{}: {e}", lib.display()));
    for item in &file.items {
        if let syn::Item::Macro(m) = item {
            if m.mac.path.is_ident("create_exception") {
                let tokens: Vec<String> = m
                    .mac
                    .tokens
                    .clone()
                    .into_iter()
                    .map(|t| t.to_string())
                    .collect();
                assert_eq!(
                    tokens.first().map(String::as_str),
                    Some("idapbc"),
                    "{tokens:?}"
                );
                names.push(format!("idapbc.{}", tokens[2]));
            }
        }
    }
    let dir = root().join("python/python/idapbc");
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "py"))
    {
        for line in std::fs::read_to_string(p).unwrap().lines() {
            if let Some((name, bases)) = line.strip_prefix("class ").and_then(|r| r.split_once('('))
            {
                if bases.contains("Exception") || bases.contains("Error") {
                    names.push(format!("idapbc.{}", name.trim()));
                }
            }
        }
    }
    names
}

fn catalogue() -> String {
    std::fs::read_to_string(root().join("docs/errors.md")).unwrap()
}

#[test]
fn every_error_variant_is_in_the_catalogue() {
    let doc = catalogue();
    let found = collect();
    let missing: Vec<&String> = found
        .required
        .iter()
        .filter(|p| !doc.contains(&format!("`{p}`")))
        .collect();
    assert!(
        missing.is_empty(),
        "docs/errors.md lacks {} of the {} error variants/types; add a `### \\`path\\`` \
         entry (what it means, how to fix it) for each of:\n{}",
        missing.len(),
        found.required.len(),
        missing
            .iter()
            .map(|m| format!("  {m}"))
            .collect::<Vec<_>>()
            .join("\n")
    );
    // The enums the issue names are all there (a sanity check of the scan itself).
    for e in [
        "idapbc_codegen::Error",
        "controller::StepError",
        "controller::ParamError",
        "idapbc_experiment::SimError",
        "idapbc_experiment::ScenarioError",
        "idapbc_experiment::LawError",
        "plant::IntegrateError",
        "idapbc_experiment::metrics::MetricError",
        "plant::PlantError",
        "plant::ActuatorError",
        "plant::SensorError",
        "plant::DisturbanceError",
    ] {
        assert!(found.known.contains(e), "the scan did not find {e}");
    }
    let py = python_exceptions();
    assert!(
        py.contains(&"DesignError".to_string()) && py.contains(&"ExportError".to_string()),
        "{py:?}"
    );
    for name in &py {
        assert!(
            doc.contains(&format!("### `{name}`")),
            "docs/errors.md lacks the Python {name}"
        );
    }
    let package = package_exceptions();
    for name in [
        "idapbc.IdapbcError",
        "idapbc.ModelError",
        "idapbc.DesignError",
    ] {
        assert!(
            package.iter().any(|p| p == name),
            "the scan of python/ did not find {name}: {package:?}"
        );
    }
    for name in &package {
        assert!(
            doc.contains(&format!("### `{name}`")),
            "docs/errors.md lacks the Python package's {name}"
        );
    }
    eprintln!(
        "docs/errors.md catalogues {} variants of the error enums, {} error types in all, \
         {} Python exceptions of the design script and {} of the Python package",
        found.variants,
        found.required.len(),
        py.len(),
        package.len()
    );
}

#[test]
fn every_catalogue_heading_names_an_existing_error() {
    let doc = catalogue();
    let found = collect();
    let mut py = python_exceptions();
    py.extend(package_exceptions());
    let mut stale = Vec::new();
    for line in doc.lines() {
        let Some(rest) = line.strip_prefix("### `") else {
            continue;
        };
        let name = rest.trim_end().trim_end_matches('`');
        if !(found.known.contains(name) || py.iter().any(|p| p == name)) {
            stale.push(name.to_string());
        }
    }
    assert!(
        stale.is_empty(),
        "docs/errors.md names errors that do not exist: {stale:?}"
    );
}
