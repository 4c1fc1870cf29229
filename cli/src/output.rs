//! Writing to standard output (a closed pipe is not an error).

use anyhow::{Context, Result};

pub use idapbc_report::text::{symbol, unit};
pub use idapbc_report::write_csv;

/// Writes `text` to standard output; a closed pipe (`| head`) is not an error.
pub fn print_out(text: &str) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r.context("cannot write to standard output"),
    }
}
