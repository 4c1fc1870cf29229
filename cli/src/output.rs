//! Writing: standard output (a closed pipe is not an error) and CSV files.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use idapbc_experiment::Trajectory;

/// Writes `text` to standard output; a closed pipe (`| head`) is not an error.
pub fn print_out(text: &str) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r.context("cannot write to standard output"),
    }
}

/// Writes a trajectory's CSV into `dir` (created), every `every`-th row.
pub fn write_csv(dir: &Path, name: &str, traj: &Trajectory, every: usize) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let path = dir.join(name);
    traj.write_csv_file(&path, every)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(path)
}

/// A state or law column's name as a symbol (`theta` → `θ`), for tables and axes: the
/// symbol the model files give it ([`idapbc_experiment::system::symbol`]).
pub fn symbol(name: &str) -> String {
    idapbc_experiment::system::symbol(name).to_string()
}

/// A unit as the model file writes it (`m/s^2`, `N*m`), for a reader (`m/s²`, `N·m`).
pub fn unit(u: &str) -> String {
    u.replace("^2", "²").replace("^3", "³").replace('*', "·")
}
