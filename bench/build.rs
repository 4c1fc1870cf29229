//! Asks the design script for CasADi's own C of `iida_step` (`bench/casadi_c.py`) and
//! compiles it with `-O3` through the `cc` crate.
//!
//! It degrades instead of failing: without Python, casadi or a C compiler the crate builds
//! without the C side, and the benchmarks print `skipped: <why>`. Set
//! `IDAPBC_BENCH_NO_CASADI=1` to skip on purpose, `IDAPBC_PYTHON` to choose the interpreter
//! (default: the workspace's `.venv/bin/python` from `scripts/setup-python.sh`, else
//! `python3`).
//!
//! Writes `$OUT_DIR/casadi_gen.rs` (the skip reason, the compiler command, CasADi's counts)
//! and sets `cfg(casadi_c)` when the C is linked. Then the same for the other shipped systems'
//! `iida_step` (iwp, furuta, nxt; `cfg(casadi_c_systems)`, for `examples/x86_<system>.rs`).
//! Cheap: four Python runs (≈ 0.5 s each) and four C files, only when the script or the design
//! package changes.

use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    println!("cargo::rustc-check-cfg=cfg(casadi_c)");
    println!("cargo::rustc-check-cfg=cfg(casadi_c_systems)");
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-changed=casadi_c.py");
    println!("cargo::rerun-if-env-changed=IDAPBC_PYTHON");
    println!("cargo::rerun-if-env-changed=IDAPBC_BENCH_NO_CASADI");
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let root = manifest.parent().unwrap_or(&manifest).to_path_buf();
    let pkg = root.join("python-design").join("idapbc_design");
    if let Ok(rd) = std::fs::read_dir(&pkg) {
        let mut files: Vec<PathBuf> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "py"))
            .collect();
        files.sort();
        for f in files {
            println!("cargo::rerun-if-changed={}", f.display());
        }
    }
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it"));
    let dir = out.join("casadi");
    generate_fast(&root, &out);

    let result = generate_and_compile(&manifest, &root, &dir);
    let (skip, stats, cc_cmd) = match result {
        Ok((stats, cc_cmd)) => {
            println!("cargo::rustc-cfg=casadi_c");
            (String::new(), stats, cc_cmd)
        }
        Err(why) => {
            println!("cargo::warning=idapbc-bench: CasADi's C is skipped: {why}");
            (why, String::new(), String::new())
        }
    };
    if skip.is_empty() {
        match generate_systems(&manifest, &root, &out.join("casadi_systems")) {
            Ok(()) => println!("cargo::rustc-cfg=casadi_c_systems"),
            Err(why) => {
                println!(
                    "cargo::warning=idapbc-bench: the other systems' CasADi C is skipped: {why}"
                )
            }
        }
    }
    let n_hoisted = stat(&stats, "n_hoisted").unwrap_or(0);
    let gen = format!(
        "/// Why the CasADi C benchmarks are skipped (empty when they run).\n\
         pub const SKIP: &str = {skip:?};\n\
         /// `key=value` lines from `bench/casadi_c.py` (instruction and op counts).\n\
         pub const STATS: &str = {stats:?};\n\
         /// The C compiler command the CasADi C was compiled with.\n\
         pub const CC_COMMAND: &str = {cc_cmd:?};\n\
         /// How many parameter-only values `extract_parametric` took out.\n\
         pub const N_HOISTED: usize = {n_hoisted};\n"
    );
    std::fs::write(out.join("casadi_gen.rs"), gen).expect("write casadi_gen.rs");
}

/// `iida_step` of `controller/model/uips.json` generated with the (inexact, opt-in)
/// `reciprocals` pass, in f64 and f32 with libm: `$OUT_DIR/uips_fast_{f64,f32}.rs`.
fn generate_fast(root: &Path, out: &Path) {
    use idapbc_codegen::{CompileOptions, EmitOptions, Float, Math, Options, PassOptions};
    let json = root.join("controller").join("model").join("uips.json");
    println!("cargo::rerun-if-changed={}", json.display());
    for (float, name) in [
        (Float::F64, "uips_fast_f64.rs"),
        (Float::F32, "uips_fast_f32.rs"),
    ] {
        let opts = Options {
            compile: CompileOptions {
                passes: PassOptions {
                    reciprocals: true,
                    ..PassOptions::default()
                },
                functions: Some(vec!["iida_step".into()]),
            },
            emit: EmitOptions {
                float,
                math: Math::Libm,
            },
        };
        let src = idapbc_codegen::generate_from_path(&json, &opts)
            .unwrap_or_else(|e| panic!("generating {name} from {}: {e}", json.display()));
        std::fs::write(out.join(name), src).expect("write the generated file");
    }
}

/// The other shipped systems (the cart-pole is [`generate_and_compile`]'s): CasADi's C of each
/// one's `iida_step` (`bench/casadi_c.py --system <name>`), its exported names prefixed with
/// the system's (`casadi_<name>_iida_step`, …) so that the four link into one crate, compiled
/// like the cart-pole's into `libidapbc_casadi_c_<name>.a`. For `examples/x86_<name>.rs`.
fn generate_systems(manifest: &Path, root: &Path, dir: &Path) -> Result<(), String> {
    let py = python(root);
    for sys in ["iwp", "furuta", "nxt"] {
        let d = dir.join(sys);
        let run = Command::new(&py)
            .arg(manifest.join("casadi_c.py"))
            .args(["--system", sys, "--out"])
            .arg(&d)
            .env("PYTHONDONTWRITEBYTECODE", "1")
            .output()
            .map_err(|e| format!("cannot run {}: {e}", py.display()))?;
        if !run.status.success() {
            return Err(format!(
                "bench/casadi_c.py --system {sys} failed: {}",
                String::from_utf8_lossy(&run.stderr)
                    .lines()
                    .last()
                    .unwrap_or("")
            ));
        }
        let c = std::fs::read_to_string(d.join("iida_step_casadi.c"))
            .map_err(|e| format!("{sys}: {e}"))?
            .replace("iida_step_casadi_", &format!("{sys}_iida_step_casadi_"))
            .replace("casadi_iida", &format!("casadi_{sys}_iida"));
        let file = d.join(format!("{sys}_casadi.c"));
        std::fs::write(&file, c).map_err(|e| format!("{sys}: {e}"))?;
        cc::Build::new()
            .file(&file)
            .include(&d)
            .define("CODEGEN_PREFIX", format!("{sys}_casadi_").as_str())
            .opt_level(3)
            .debug(false)
            .warnings(false)
            .cargo_warnings(false)
            .try_compile(&format!("idapbc_casadi_c_{sys}"))
            .map_err(|e| format!("compiling {sys}'s CasADi C failed: {e}"))?;
    }
    Ok(())
}

fn stat(stats: &str, key: &str) -> Option<usize> {
    stats
        .lines()
        .find_map(|l| l.strip_prefix(key)?.strip_prefix('=')?.trim().parse().ok())
}

fn python(root: &Path) -> PathBuf {
    if let Some(p) = std::env::var_os("IDAPBC_PYTHON") {
        return PathBuf::from(p);
    }
    let venv = root.join(".venv").join("bin").join("python");
    if venv.exists() {
        venv
    } else {
        PathBuf::from("python3")
    }
}

fn generate_and_compile(
    manifest: &Path,
    root: &Path,
    dir: &Path,
) -> Result<(String, String), String> {
    if std::env::var_os("IDAPBC_BENCH_NO_CASADI").is_some() {
        return Err("IDAPBC_BENCH_NO_CASADI is set".into());
    }
    let py = python(root);
    let run = Command::new(&py)
        .arg(manifest.join("casadi_c.py"))
        .arg("--out")
        .arg(dir)
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .output()
        .map_err(|e| {
            format!(
                "cannot run {} ({e}); run scripts/setup-python.sh, or set IDAPBC_PYTHON",
                py.display()
            )
        })?;
    if !run.status.success() {
        let err = String::from_utf8_lossy(&run.stderr);
        let last = err
            .lines()
            .last()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .map_or_else(|| format!("{} and no message", run.status), str::to_owned);
        let hint = if err.contains("No module named 'casadi'") {
            " (casadi is not installed for this Python: run scripts/setup-python.sh)"
        } else {
            ""
        };
        return Err(format!(
            "{} bench/casadi_c.py failed: {last}{hint}",
            py.display()
        ));
    }
    let stats = std::fs::read_to_string(dir.join("stats.txt"))
        .map_err(|e| format!("bench/casadi_c.py wrote no stats.txt: {e}"))?;
    let c = dir.join("iida_step_casadi.c");
    let mut build = cc::Build::new();
    build
        .file(&c)
        .include(dir)
        .opt_level(3)
        .debug(false)
        .warnings(false)
        .cargo_warnings(false);
    let cmd = build
        .try_get_compiler()
        .map(|t| {
            let mut s = t.path().display().to_string();
            for a in t.args() {
                s.push(' ');
                s.push_str(&a.to_string_lossy());
            }
            s
        })
        .map_err(|e| format!("no C compiler: {e}"))?;
    let version = Command::new(
        build
            .try_get_compiler()
            .map(|t| t.path().to_path_buf())
            .unwrap_or_else(|_| "cc".into()),
    )
    .arg("--version")
    .output()
    .ok()
    .and_then(|o| String::from_utf8(o.stdout).ok())
    .and_then(|s| s.lines().next().map(str::to_owned))
    .unwrap_or_default();
    build
        .try_compile("idapbc_casadi_c")
        .map_err(|e| format!("compiling CasADi's C failed: {e}"))?;
    Ok((stats, format!("{cmd} ({version})")))
}
