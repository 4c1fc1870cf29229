//! `idapbc design`: a thin wrapper around `python -m idapbc_design`.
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
    /// A system registered in the design script (`python -m idapbc_design --list`).
    #[arg(long, default_value = "uips")]
    pub model: String,
    /// A model option, `KEY=VALUE` (e.g. `convention=first-principles` for uips).
    #[arg(long = "option", value_name = "KEY=VALUE")]
    pub options: Vec<String>,
    /// Where to write the JSON; default `controller/model/<model>.json` of the repository.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The `python-design` folder of the idapbc repository (else `IDAPBC_DESIGN`, else the
    /// repository this binary was built from).
    #[arg(long)]
    pub design_dir: Option<PathBuf>,
    /// Print the registered systems and exit.
    #[arg(long)]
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
        let out = match &args.out {
            Some(p) => std::env::current_dir()?.join(p),
            None => repo
                .join("controller/model")
                .join(format!("{}.json", args.model)),
        };
        cmd.args(["--model", &args.model]);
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
        Some(2) => bail!("the design script refused the design (see its message above)"),
        other => bail!("the design script failed (exit {other:?})"),
    }
}
