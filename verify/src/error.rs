//! The errors of the verifier: a bad parameter file, a model that lacks what a check needs.

use thiserror::Error;

/// Why a verification could not run (a condition that fails is a result, not an error).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum VerifyError {
    /// A parameter file that is not a TOML table.
    #[error("{origin}: not a TOML table of parameters: {message}")]
    ParamsSyntax {
        /// Where the text came from (a file name).
        origin: String,
        /// The TOML parser's message.
        message: String,
    },
    /// A parameter file naming a parameter the model does not have.
    #[error("{origin}: unknown parameter `{name}`; the model has: {known}")]
    UnknownParam {
        /// Where the text came from.
        origin: String,
        /// The name.
        name: String,
        /// The model's parameters, comma-separated.
        known: String,
    },
    /// A parameter value that is not a number.
    #[error("{origin}: parameter `{name}` must be a number, not {found}")]
    ParamNotNumber {
        /// Where the text came from.
        origin: String,
        /// The parameter.
        name: String,
        /// What the file gives.
        found: String,
    },
    /// A parameter value outside the model's `constraint`.
    #[error(
        "{origin}: parameter refused: parameter `{name}` = {value} must be {requirement} ({doc})"
    )]
    ParamRefused {
        /// Where the value came from.
        origin: String,
        /// The parameter.
        name: String,
        /// The value.
        value: f64,
        /// What its constraint requires.
        requirement: &'static str,
        /// The parameter's description.
        doc: String,
    },
    /// The model lacks a function a check needs.
    #[error("the model has no function `{name}`: {why}")]
    MissingFunction {
        /// The function.
        name: String,
        /// What needs it.
        why: String,
    },
    /// A function without the shape or inputs a check needs.
    #[error("function `{function}`: {reason}")]
    BadFunction {
        /// The function.
        function: String,
        /// What is wrong.
        reason: String,
    },
    /// A model that `--certify` does not handle (no roles, not two `q` inputs).
    #[error("--certify: {reason}")]
    Unsupported {
        /// Why.
        reason: String,
    },
    /// `--loop real` needs the rig's supply (the saturation it proves is never reached).
    #[error("--loop real: the model `{model}` declares no `rig` with a positive `supply`: the real loop's region keeps |v| below the supply, so it needs one")]
    NoRig {
        /// The model's name.
        model: String,
    },
    /// A sampled verification asked for no points: it would check nothing.
    #[error(
        "the sampled checks need at least 1 point, not 0: a sample of no points checks nothing"
    )]
    NoPoints,
    /// The interpreter refused an evaluation.
    #[error(transparent)]
    Eval(#[from] idapbc_codegen::Error),
}
