//! `idapbc design`: a thin wrapper around `python -m idapbc_design`.
//!
//! `idapbc design --model NAME` designs a shipped system, `idapbc design PATH/module.py` a
//! system module anywhere on disk (a file that imports `idapbc_design` and binds `SYSTEM`).
//! It writes where `--out` says, or else `out/design/<name>.json` (and `<name>.design.md`
//! beside it) under the working directory, `<name>` being the system's or the module file's
//! name: it writes into the repository's tracked files (`controller/model/`) only when `--out`
//! names them. A refusal or an input the script cannot use is its one line on standard error,
//! and exit status 2.
//!
//! The math lives in the design script only; this finds the script (`--design-dir`,
//! `IDAPBC_DESIGN`, or the repository this binary was built from) and a Python with the pinned
//! casadi (`IDAPBC_PYTHON`, or the repository's `.venv`, which it creates with
//! `scripts/setup-python.sh` when it is missing).

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use anyhow::{bail, Context, Result};

/// `idapbc design`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A system module anywhere on disk: a .py file that imports `idapbc_design` and binds
    /// `SYSTEM` (instead of --model).
    #[arg(value_name = "MODULE.py", conflicts_with_all = ["model", "list"])]
    pub module: Option<PathBuf>,
    /// A shipped system (`idapbc design --list`); default uips.
    #[arg(long)]
    pub model: Option<String>,
    /// A model option, `KEY=VALUE` (e.g. `convention=first-principles` for uips).
    #[arg(long = "option", value_name = "KEY=VALUE")]
    pub options: Vec<String>,
    /// Where to write the JSON (its design report goes beside it); default
    /// `out/design/<name>.json` of the working directory. Give
    /// `--out controller/model/<name>.json` to update the repository's committed file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The `python-design` folder of the idapbc repository (else `IDAPBC_DESIGN`, else the
    /// repository this binary was built from).
    #[arg(long)]
    pub design_dir: Option<PathBuf>,
    /// Print the shipped systems and exit.
    #[arg(long, conflicts_with = "model")]
    pub list: bool,
    /// Solve every ODE and quadrature of the construction by its Chebyshev series
    /// (docs/math/constructive.md §4.2) instead of a closed form.
    #[arg(long)]
    pub numeric: bool,
}

/// The design script's folder, or a one-line reason why there is none.
pub fn design_dir(arg: Option<&Path>) -> Result<PathBuf> {
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("../python-design");
    let candidates: Vec<(PathBuf, &str)> = match arg {
        Some(p) => vec![(p.to_owned(), "--design-dir")],
        None => match std::env::var_os("IDAPBC_DESIGN") {
            Some(p) => vec![(PathBuf::from(p), "IDAPBC_DESIGN")],
            None => vec![(built, "the repository idapbc was built from")],
        },
    };
    for (dir, from) in &candidates {
        if dir.join("idapbc_design").join("__main__.py").is_file() {
            return Ok(dir.clone());
        }
        if arg.is_some() || std::env::var_os("IDAPBC_DESIGN").is_some() {
            bail!(
                "{} ({from}) is not the design script's folder: it has no idapbc_design/__main__.py",
                dir.display()
            );
        }
    }
    bail!(
        "cannot find the design script: pass --design-dir DIR or set IDAPBC_DESIGN to the \
         python-design folder of the idapbc repository"
    )
}

/// `IDAPBC_PYTHON`, else the repository's `.venv` (created by `scripts/setup-python.sh` if
/// missing), else `python3`.
pub fn python(repo: &Path) -> Result<PathBuf> {
    if let Some(p) = std::env::var_os("IDAPBC_PYTHON") {
        return Ok(PathBuf::from(p));
    }
    let venv = repo.join(".venv/bin/python");
    let setup = repo.join("scripts/setup-python.sh");
    if !venv.exists() && setup.is_file() {
        eprintln!(
            "idapbc design: creating the pinned Python environment ({})",
            setup.display()
        );
        let status = Command::new(&setup)
            .status()
            .with_context(|| format!("cannot run {}", setup.display()))?;
        if !status.success() {
            bail!(
                "{} failed ({status}); run it by hand to see why",
                setup.display()
            );
        }
    }
    Ok(if venv.exists() {
        venv
    } else {
        PathBuf::from("python3")
    })
}

/// Fails with one line when `py` cannot import casadi.
fn check_casadi(py: &Path, repo: &Path) -> Result<()> {
    let ok = Command::new(py)
        .args(["-c", "import casadi"])
        .output()
        .map(|o| o.status.success())
        .with_context(|| format!("cannot start {} (set IDAPBC_PYTHON)", py.display()))?;
    if !ok {
        bail!(
            "{} cannot import casadi: run {}/scripts/setup-python.sh, or set IDAPBC_PYTHON to a \
             Python with casadi 3.8.2",
            py.display(),
            repo.display()
        );
    }
    Ok(())
}

pub fn run(args: &Args) -> Result<ExitCode> {
    let dir = design_dir(args.design_dir.as_deref())?;
    let repo = dir.join("..");
    let py = python(&repo)?;
    check_casadi(&py, &repo)?;
    let mut cmd = Command::new(&py);
    cmd.args(["-m", "idapbc_design"]).current_dir(&dir);
    if args.list {
        cmd.arg("--list");
    } else {
        let cwd = std::env::current_dir().context("cannot read the working directory")?;
        let name = match &args.module {
            Some(m) => {
                cmd.arg("--module").arg(cwd.join(m));
                m.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "module".into())
            }
            None => {
                let model = args.model.as_deref().unwrap_or("uips");
                cmd.args(["--model", model]);
                model.to_string()
            }
        };
        let out = cwd.join(match &args.out {
            Some(p) => p.clone(),
            None => default_out(&name),
        });
        for o in &args.options {
            cmd.args(["--option", o]);
        }
        if args.numeric {
            cmd.arg("--numeric");
        }
        cmd.arg("--out").arg(&out);
    }
    let status = cmd
        .status()
        .with_context(|| format!("cannot start {}", py.display()))?;
    match status.code() {
        Some(0) => Ok(ExitCode::SUCCESS),
        // A refusal, or an input it cannot use: the script said why, in one line.
        Some(2) => Ok(ExitCode::from(2)),
        Some(code) => bail!("the design script failed (exit status {code})"),
        None => bail!("the design script was stopped by a signal ({status})"),
    }
}

/// Where `design` writes without `--out`: `out/design/<name>.json`, relative to the working
/// directory (never the repository's `controller/model/`, unless `--out` says so).
pub fn default_out(name: &str) -> PathBuf {
    Path::new("out/design").join(format!("{name}.json"))
}
