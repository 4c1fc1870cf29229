//! The errors of loading a model file. Every problem of a file is found here, at load time,
//! so that evaluating a loaded model has no error path.

use thiserror::Error;

/// Why a model file cannot be run.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("{path}: cannot read: {message}")]
    Io {
        /// The file-system path.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The file is not a valid model (codegen's parser, with the JSON path of the problem).
    #[error("{0}")]
    Model(#[from] idapbc_codegen::Error),
    /// The inputs declare no roles, so there is no state, no ζ and no law to drive.
    #[error(
        "{model}: the inputs declare no roles (graph-format.md, \"Roles\"): no standard interface"
    )]
    NoRoles {
        /// The model's name.
        model: String,
    },
    /// A standard function the runtime needs is not in the file.
    #[error("{model}: no function `{function}`, which the runtime needs ({why})")]
    MissingFunction {
        /// The model's name.
        model: String,
        /// The function's name.
        function: &'static str,
        /// What it is needed for.
        why: &'static str,
    },
    /// A standard function lacks an output the runtime reads.
    #[error("{path}: function `{function}` has no output `{output}`")]
    MissingOutput {
        /// The function's JSON path.
        path: String,
        /// The function's name.
        function: &'static str,
        /// The output's name.
        output: &'static str,
    },
    /// An output the runtime reads has another shape than the standard one.
    #[error("{path}: output `{output}` of `{function}` is {rows}x{cols}, expected {expected}")]
    OutputShape {
        /// The function's JSON path.
        path: String,
        /// The function's name.
        function: &'static str,
        /// The output's name.
        output: &'static str,
        /// Its rows.
        rows: u32,
        /// Its columns.
        cols: u32,
        /// The standard shape, as text.
        expected: &'static str,
    },
    /// A standard function reads an input it may not (the plant a ζ or a `d`, `dv_dzeta` a
    /// state input).
    #[error("{path}: `{function}` reads input `{input}`, which it may not ({why})")]
    FunctionInput {
        /// The function's JSON path.
        path: String,
        /// The function's name.
        function: &'static str,
        /// The input's name.
        input: String,
        /// What it may read.
        why: &'static str,
    },
    /// The plant interface ([`plant::PlantModel`]) is 2-DOF: `q` has two coordinates.
    #[error("{model}: {n} configuration coordinates; a runtime plant is 2-DOF (plant::State)")]
    NotTwoDof {
        /// The model's name.
        model: String,
        /// Its number of `q` inputs.
        n: usize,
    },
    /// More registers than a tape addresses (`u32`).
    #[error("{model}: too large for a register tape")]
    TooLarge {
        /// The model's name.
        model: String,
    },
}

/// A parameter name the model does not have.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{model}: no parameter named {name:?}; its parameters are {known}")]
pub struct UnknownParam {
    /// The model's name.
    pub model: String,
    /// The name asked for.
    pub name: String,
    /// The model's parameter names, comma-separated.
    pub known: String,
}
