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

/// The bytes of the model a `--model` argument names, and how to name it in messages. One
/// rule in every command: an argument that is a shipped system's name (`uips`, `iwp`, …)
/// with no `/` and no `.` is that system's model file, as compiled into this binary (so the
/// command runs from any directory); anything else is a path, from the working directory.
pub fn read_model(
    arg: &std::path::Path,
) -> anyhow::Result<(std::borrow::Cow<'static, [u8]>, String)> {
    use anyhow::Context as _;
    let text = arg.to_string_lossy();
    if !text.contains(['/', '\\', '.']) {
        if let Some(json) = idapbc_experiment::lookup(&text)
            .ok()
            .and_then(|s| s.shipped_json())
        {
            return Ok((
                std::borrow::Cow::Borrowed(json),
                format!("{text} (shipped)"),
            ));
        }
    }
    if arg.is_dir() {
        anyhow::bail!("{}: is a directory, not a model file", arg.display());
    }
    let bytes = std::fs::read(arg).with_context(|| {
        format!(
            "cannot read {} (--model takes a model file's path or a shipped system: {})",
            arg.display(),
            idapbc_experiment::system::names().join(", ")
        )
    })?;
    Ok((std::borrow::Cow::Owned(bytes), arg.display().to_string()))
}
