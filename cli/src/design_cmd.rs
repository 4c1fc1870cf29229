//! `idapbc design`: a thin wrapper around `python -m idapbc_design`.
//!
//! The math lives in the design script only; this finds the script and a
//! Python with the pinned casadi (`.venv`, made by `scripts/setup-python.sh`).

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use anyhow::{bail, Context, Result};

/// The workspace root, where `python-design/` and `.venv/` live.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `IDAPBC_PYTHON`, else the workspace venv, else `python3` on the PATH.
pub fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("IDAPBC_PYTHON") {
        return PathBuf::from(p);
    }
    let venv = workspace_root().join(".venv/bin/python");
    if venv.exists() {
        venv
    } else {
        PathBuf::from("python3")
    }
}

pub fn run(model: &str, convention: &str, out: &Path) -> Result<ExitCode> {
    let out = std::env::current_dir()?.join(out);
    let py = python();
    let status = Command::new(&py)
        .args([
            "-m",
            "idapbc_design",
            "--model",
            model,
            "--convention",
            convention,
            "--out",
        ])
        .arg(&out)
        .current_dir(workspace_root().join("python-design"))
        .status()
        .with_context(|| {
            format!(
                "cannot start {} (run scripts/setup-python.sh, or set IDAPBC_PYTHON)",
                py.display()
            )
        })?;
    match status.code() {
        Some(0) => Ok(ExitCode::SUCCESS),
        Some(2) => bail!("the design script refused the design (see its message above)"),
        other => bail!("the design script failed (exit {other:?})"),
    }
}
