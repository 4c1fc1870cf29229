//! The command line's own refusals of its arguments: a value that parses but means nothing
//! (or something else than it says). Each is one line, said once, exit 2.

use std::fmt;

/// An argument the command refuses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum InputError {
    /// `codegen --float f64 --math kernels`: the float-only kernels are f32 functions.
    KernelsNeedF32,
    /// `simulate --csv-every 0`: every N-th row needs N ≥ 1.
    CsvEveryZero,
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InputError::KernelsNeedF32 => f.write_str(
                "--math kernels is for --float f32 only (the kernels are f32 functions): \
                 use --float f32, or --math libm (the f64 default) or std",
            ),
            InputError::CsvEveryZero => f.write_str(
                "--csv-every must be at least 1 (1 writes every output step, N every N-th), not 0",
            ),
        }
    }
}

impl std::error::Error for InputError {}
