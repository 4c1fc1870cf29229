//! The outputs of the experiments, as files a reader opens: `report.md` of `idapbc
//! reproduce` ([`reproduce`]), `tune.md` ([`tune`]), `montecarlo.md` and `runs.csv`
//! ([`montecarlo`]), `simulate`'s table and JSON ([`simulate`]), `summary.json`, the
//! certificates' text and JSON ([`verify`]), and the SVG figures ([`figures`]). The command line (`idapbc`) parses arguments, calls these and prints; the
//! runs themselves are `idapbc-experiment`'s.
//!
//! The only crate that knows these output formats (markdown, SVG, the JSON of the summaries
//! and certificates); a trajectory's CSV is `idapbc_experiment::Trajectory`'s, a scenario's
//! TOML `idapbc_experiment::scenario`'s.

pub mod figures;
pub mod montecarlo;
pub mod reproduce;
pub mod simulate;
pub mod text;
pub mod tune;
pub mod verify;

use std::path::{Path, PathBuf};

use idapbc_experiment::Trajectory;

pub use figures::FigureError;

/// Why an output was not written.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Experiment(#[from] idapbc_experiment::Error),
    /// A figure that cannot be drawn; `what` names it.
    #[error("figure of {what}")]
    Figure {
        what: String,
        #[source]
        source: FigureError,
    },
    /// A file or directory that cannot be written.
    #[error("cannot {what} {path}")]
    Io {
        what: &'static str,
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// A summary or certificate that does not serialise (a bug).
    #[error("cannot serialise {what}")]
    Json {
        what: &'static str,
        #[source]
        source: serde_json::Error,
    },
}

/// The report crate's results.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Creates a directory and its parents.
pub fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        what: "create",
        path: dir.display().to_string(),
        source,
    })
}

/// Writes a file.
pub fn write_file(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|source| Error::Io {
        what: "write",
        path: path.display().to_string(),
        source,
    })
}

/// Writes a trajectory's CSV into `dir` (created), every `every`-th row.
pub fn write_csv(dir: &Path, name: &str, traj: &Trajectory, every: usize) -> Result<PathBuf> {
    create_dir(dir)?;
    let path = dir.join(name);
    traj.write_csv_file(&path, every)
        .map_err(|source| Error::Io {
            what: "write",
            path: path.display().to_string(),
            source,
        })?;
    Ok(path)
}
