//! The one error type of the crate.
//!
//! Every variant is named after what went wrong and carries `path`, the JSON path of the
//! offending value in the input file, written like `functions[3].nodes[17].args[1]`
//! (`.` for the document itself). Errors that are not about a place in the JSON (I/O, a bad
//! call of [`crate::eval`]) still carry the path of the function or file they concern.

use thiserror::Error;

/// What went wrong, and where in the JSON.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum Error {
    /// The file could not be read. `path` is the file-system path.
    #[error("{path}: cannot read: {message}")]
    Io {
        /// File-system path.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// Not JSON at all (a syntax error), at `line`:`column`.
    #[error("{path}: JSON syntax error at line {line}, column {column}: {message}")]
    Syntax {
        /// The JSON path reached when the error happened.
        path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// serde_json's message.
        message: String,
    },
    /// JSON, but not of the schema: a missing or unknown field, a wrong type.
    #[error("{path}: does not match the idapbc-graph schema: {message}")]
    Schema {
        /// JSON path.
        path: String,
        /// serde's message.
        message: String,
    },
    /// `format` is not `"idapbc-graph"`.
    #[error("{path}: unknown format {found:?}, expected \"idapbc-graph\"")]
    UnknownFormat {
        /// JSON path (`format`).
        path: String,
        /// What the file says.
        found: String,
    },
    /// `version` is not `2` (version 1 included: there is no silent upgrade).
    #[error("{path}: unknown version {found}, this reader knows only version 2")]
    UnknownVersion {
        /// JSON path (`version`).
        path: String,
        /// What the file says.
        found: String,
    },
    /// `version` is not an integer: a string (`"2"`), a fraction, an array, `null`.
    #[error("{path}: the version must be the integer 2, not {found}")]
    VersionNotInteger {
        /// JSON path (`version`).
        path: String,
        /// What the file says, described (`the string "2"`, `2.5`).
        found: String,
    },
    /// An `op` outside the table of graph-format.md.
    #[error("{path}: unknown op {op:?}")]
    UnknownOp {
        /// JSON path of the node's `op`.
        path: String,
        /// The op.
        op: String,
    },
    /// `args` has the wrong length for the op.
    #[error("{path}: op {op:?} takes {expected} argument(s), found {found}")]
    WrongArity {
        /// JSON path of the node's `args`.
        path: String,
        /// The op.
        op: String,
        /// Its arity.
        expected: usize,
        /// The length of `args`.
        found: usize,
    },
    /// A node field that its op requires is missing (`value` of a `const`, `name` of an
    /// `input`, `args` of an operation).
    #[error("{path}: op {op:?} requires the field `{field}`")]
    MissingField {
        /// JSON path of the node.
        path: String,
        /// The op.
        op: String,
        /// The missing field.
        field: &'static str,
    },
    /// A node field that its op does not take (e.g. `args` on a `const`).
    #[error("{path}: op {op:?} does not take the field `{field}`")]
    UnexpectedField {
        /// JSON path of the field.
        path: String,
        /// The op.
        op: String,
        /// The field.
        field: &'static str,
    },
    /// An `args` index that is not earlier than its node, but inside the list.
    #[error(
        "{path}: forward reference to node {index} from node {node} (arguments must come earlier)"
    )]
    ForwardReference {
        /// JSON path of the argument.
        path: String,
        /// The referenced index.
        index: u64,
        /// The referencing node's index.
        node: usize,
    },
    /// An index past the end of the node list (in `args` or in an output's `nodes`).
    #[error("{path}: reference to node {index}, but the function has {len} node(s)")]
    OutOfRange {
        /// JSON path of the index.
        path: String,
        /// The index.
        index: u64,
        /// The number of nodes.
        len: usize,
    },
    /// A name given twice where names must be unique (functions; inputs and parameters
    /// together; outputs of one function; inputs of one function).
    #[error("{path}: duplicate name {name:?} (first at {first})")]
    DuplicateName {
        /// JSON path of the second occurrence.
        path: String,
        /// The name.
        name: String,
        /// JSON path of the first occurrence.
        first: String,
    },
    /// A name that is not a usable Rust identifier (`[A-Za-z_][A-Za-z0-9_]*`, no keyword),
    /// or that the generated API reserves.
    #[error("{path}: invalid name {name:?}: {reason}")]
    InvalidName {
        /// JSON path of the name.
        path: String,
        /// The name.
        name: String,
        /// Why.
        reason: &'static str,
    },
    /// An `input`/`param` node, or a function's `inputs` entry, naming nothing declared.
    #[error("{path}: unknown {kind} {name:?}")]
    UnknownName {
        /// JSON path of the name.
        path: String,
        /// `"input"`, `"parameter"` or `"function"`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// An `input` node naming a top-level input that its function does not declare.
    #[error("{path}: input {name:?} is not in this function's `inputs`")]
    UndeclaredInput {
        /// JSON path of the node's `name`.
        path: String,
        /// The input.
        name: String,
    },
    /// A function's `inputs` is not a subsequence of the top-level `inputs` in their order.
    #[error("{path}: input {name:?} is out of the top-level order")]
    InputOrder {
        /// JSON path of the entry.
        path: String,
        /// The input.
        name: String,
    },
    /// An input `domain` whose lower bound is above its upper bound.
    #[error("{path}: the domain of input {name:?} is empty: {lo} > {hi}")]
    EmptyDomain {
        /// JSON path of the domain (`inputs[i].domain`).
        path: String,
        /// The input.
        name: String,
        /// The lower bound.
        lo: f64Display,
        /// The upper bound.
        hi: f64Display,
    },
    /// Some inputs have a `role` and others not: roles go on every input or on none.
    #[error(
        "{path}: input {name:?} has no role, but {first} declares one (roles go on every input or on none)"
    )]
    MixedRoles {
        /// JSON path of the input without a role.
        path: String,
        /// The input.
        name: String,
        /// JSON path of the first role.
        first: String,
    },
    /// A role set with the wrong number of inputs of one role: `q` needs n ≥ 1 inputs,
    /// `q_dot` exactly n, `zeta` exactly one, `d` at most one.
    #[error("{path}: {found} input(s) of role {role:?}, expected {expected}")]
    RoleCount {
        /// JSON path of the first input too many (`inputs[i].role`), or `inputs` when too few.
        path: String,
        /// The role.
        role: &'static str,
        /// How many inputs have it.
        found: usize,
        /// How many it needs.
        expected: String,
    },
    /// `"guarded": true` on an input that is not a `q` or `q_dot` input.
    #[error("{path}: input {name:?} (role {role}) is guarded, but only a q or q_dot input can be")]
    GuardedInput {
        /// JSON path of `guarded`.
        path: String,
        /// The input.
        name: String,
        /// Its role (`none` without one).
        role: &'static str,
    },
    /// A parameter of role `integral` that cannot be one: its constraint excludes 0, or the
    /// model has no roles (so no integral state).
    #[error("{path}: parameter {name:?} cannot have role \"integral\": {reason}")]
    IntegralGain {
        /// JSON path of the parameter's `role`.
        path: String,
        /// The parameter.
        name: String,
        /// Why.
        reason: &'static str,
    },
    /// A law function (`iida_step`, `iida_diag`) of a model with roles declares an input
    /// that is neither in the state (`q`, `q_dot`) nor `zeta`.
    #[error(
        "{path}: {function} takes input {name:?} of role {role}, but a law takes only the state (q, q_dot) and zeta"
    )]
    LawInput {
        /// JSON path of the entry in the function's `inputs`.
        path: String,
        /// The function.
        function: &'static str,
        /// The input.
        name: String,
        /// Its role.
        role: &'static str,
    },
    /// A `swingup` function without the scalar output the controllers read.
    #[error("{path}: the swing-up has no scalar output `{output}` (docs/math/swingup.md: v, a, E, E_star, E_hang)")]
    SwingUpOutput {
        /// JSON path of the function's `outputs`.
        path: String,
        /// The missing output.
        output: &'static str,
    },
    /// A `const` (or a parameter default or domain bound) that is NaN or infinite.
    #[error("{path}: non-finite number {value}")]
    NonFiniteConstant {
        /// JSON path of the number.
        path: String,
        /// The value.
        value: f64Display,
    },
    /// A parameter default outside the parameter's own `constraint`.
    #[error("{path}: default of parameter `{name}` is {value}, but it must be {requirement}")]
    DefaultOutOfRange {
        /// JSON path of the default.
        path: String,
        /// The parameter.
        name: String,
        /// The default.
        value: f64Display,
        /// What the constraint requires.
        requirement: &'static str,
    },
    /// `identically_zero` on a function whose role is not `residual`: only a residual has an
    /// output that the design engine can prove identically zero.
    #[error("{path}: `identically_zero: \"{proof}\"` on function `{function}` of role `{role}`; only a `residual` function can carry it")]
    ZeroProofRole {
        /// JSON path of the key.
        path: String,
        /// The function.
        function: String,
        /// The proof it names.
        proof: &'static str,
        /// The function's role.
        role: &'static str,
    },
    /// An output whose `nodes` has not `rows*cols` entries, or whose shape has a zero.
    #[error("{path}: output of shape {rows}x{cols} needs {expected} node(s), found {found}")]
    ShapeMismatch {
        /// JSON path of the output's `nodes` (or `shape`).
        path: String,
        /// Rows.
        rows: u64,
        /// Columns.
        cols: u64,
        /// `rows*cols` (saturating).
        expected: u64,
        /// The length of `nodes`.
        found: usize,
    },
    /// A `constpow` whose exponent is not a `const` node.
    #[error("{path}: the exponent of `constpow` must be a `const` node")]
    ConstPowExponent {
        /// JSON path of the exponent argument.
        path: String,
    },
    /// A function or graph too large for this implementation (over 2^32 - 1 nodes).
    #[error("{path}: too large ({len} entries)")]
    TooLarge {
        /// JSON path.
        path: String,
        /// The size.
        len: usize,
    },
    /// [`crate::eval`] called with the wrong number of inputs or parameters.
    #[error("{path}: expected {expected} {what}, got {found}")]
    EvalArity {
        /// JSON path of the function (`functions[3]`).
        path: String,
        /// `"inputs"` or `"parameters"`.
        what: &'static str,
        /// Needed.
        expected: usize,
        /// Given.
        found: usize,
    },
    /// f64 code with the float-only kernels asked for: they exist in f32 only
    /// (docs/kernels.md), so the code would call `libm` under a header that says otherwise.
    #[error("the math kernels are f32 functions: f64 code takes libm or std, or generate f32")]
    KernelsNeedF32,
    /// A bug in this crate, caught by an external check: generated tokens that `syn` does not
    /// parse, or a float literal that `proc-macro2` does not lex. Please report.
    #[error("{path}: internal error: {message}")]
    Internal {
        /// Where (a function's JSON path, or `.`).
        path: String,
        /// What.
        message: String,
    },
}

/// An `f64` that compares by bits, so that [`enum@Error`] can be `Eq`. Displays as the number.
#[allow(non_camel_case_types)]
#[derive(Debug, Clone, Copy)]
pub struct f64Display(pub f64);

impl PartialEq for f64Display {
    fn eq(&self, other: &Self) -> bool {
        self.0.to_bits() == other.0.to_bits()
    }
}
impl Eq for f64Display {}

impl core::fmt::Display for f64Display {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{:?}", self.0)
    }
}

impl Error {
    /// The JSON path (or, for [`Error::Io`], the file path) the error is about.
    pub fn path(&self) -> &str {
        match self {
            Error::Io { path, .. }
            | Error::Syntax { path, .. }
            | Error::Schema { path, .. }
            | Error::UnknownFormat { path, .. }
            | Error::UnknownVersion { path, .. }
            | Error::VersionNotInteger { path, .. }
            | Error::UnknownOp { path, .. }
            | Error::WrongArity { path, .. }
            | Error::MissingField { path, .. }
            | Error::UnexpectedField { path, .. }
            | Error::ForwardReference { path, .. }
            | Error::OutOfRange { path, .. }
            | Error::DuplicateName { path, .. }
            | Error::InvalidName { path, .. }
            | Error::UnknownName { path, .. }
            | Error::UndeclaredInput { path, .. }
            | Error::InputOrder { path, .. }
            | Error::EmptyDomain { path, .. }
            | Error::MixedRoles { path, .. }
            | Error::RoleCount { path, .. }
            | Error::GuardedInput { path, .. }
            | Error::IntegralGain { path, .. }
            | Error::LawInput { path, .. }
            | Error::SwingUpOutput { path, .. }
            | Error::NonFiniteConstant { path, .. }
            | Error::DefaultOutOfRange { path, .. }
            | Error::ZeroProofRole { path, .. }
            | Error::ShapeMismatch { path, .. }
            | Error::ConstPowExponent { path }
            | Error::TooLarge { path, .. }
            | Error::EvalArity { path, .. }
            | Error::Internal { path, .. } => path,
            // An option, not a place in the file.
            Error::KernelsNeedF32 => ".",
        }
    }
}
