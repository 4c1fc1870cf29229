//! JSON expression graphs (the `idapbc-graph` format, version 2, `docs/graph-format.md`) to
//! allocation-free, `no_std` Rust.
//!
//! # Pipeline
//!
//! ```text
//! bytes ──schema::parse──▶ ir::Model ──passes::optimize (per function)──▶ ──passes::hoist──▶
//!   Program ──emit::emit_tokens──▶ TokenStream ──syn::File + prettyplease──▶ String
//! ```
//!
//! * [`schema`], the boundary: serde types that mirror the JSON schema, checked into the IR
//!   with a named [`Error`] and a JSON path for every mistake (roles included:
//!   [`interface`]).
//! * [`ir`]: flat node lists with typed indices, children first; inputs, parameters and
//!   hoisted values by typed ids ([`InputId`], [`ParamId`], [`Slot`]) that only the model
//!   (or hoisting) hands out, so that looking one up cannot fail.
//! * [`interface`]: the standard names (`iida_step`, `iida_diag`, `dv_dzeta`, `predictions`,
//!   the roles) and the resolved roles of a model ([`Interface`]).
//! * [`passes`]: [`passes::cse`], [`passes::fold`], [`passes::identities`] (exact in IEEE
//!   arithmetic unless asked otherwise), [`passes::dce`], [`passes::hoist`].
//! * [`interp`]: an f64 interpreter of the IR ([`eval`]).
//! * [`mod@render`]: a readable infix rendering ([`render()`]).
//! * [`emit`]: Rust code ([`emit_file`], [`emit_tokens`]); [`kernels`]: the float-only f32
//!   math kernels that [`Math::Kernels`] emits.
//!
//! No input makes any of these panic: every failure is an [`Error`].
//!
//! # The generated API
//!
//! For a model file with parameters `g, r, …` and functions `M_d, …, iida_step`:
//!
//! ```text
//! pub struct Params { pub g: T, pub r: T, … }     // one field per JSON parameter, same names
//! impl Params {
//!     pub const DEFAULT: Params;                  // the JSON defaults
//!     pub const NAMES: [&str; N];                 // the names, in JSON order
//!     pub const fn to_array(&self) -> [T; N];
//!     pub const fn from_array(a: [T; N]) -> Params;
//!     pub fn get(&self, name: &str) -> Option<T>; // by name (as in NAMES); None if unknown
//!     pub fn set(&mut self, name: &str, value: T) -> Result<(), UnknownParam>;
//!     pub fn validate(&self) -> Result<(), InvalidParam>;  // every JSON `constraint`
//! }
//! impl Default for Params                         // Params::DEFAULT
//! pub struct InvalidParam { pub name: &'static str, pub value: T, pub requirement: &'static str }
//! pub struct UnknownParam;                        // Display: "no parameter of that name"
//! pub struct Model { /* the parameters and the hoisted values */ }
//! impl Model {
//!     pub fn new(params: &Params) -> Model;       // computes the hoisted values, once
//!     pub fn params(&self) -> &Params;
//!     pub fn set_params(&mut self, params: &Params);
//!     // one method per JSON function, its declared `inputs` as scalars:
//!     pub fn g_d(&self, theta: T) -> T;                     // one 1×1 output: a scalar
//!     pub fn grad(&self, x: T, theta: T) -> [T; 2];         // one n×1 output: [T; n]
//!     pub fn M_d(&self, theta: T) -> [[T; c]; r];           // one r×c output: [[T; c]; r]
//!     pub fn iida_step(&self, …) -> iida_stepOut;           // several outputs: a struct
//! }
//! impl Default for Model                          // Model::new(&Params::DEFAULT)
//! pub struct iida_stepOut { pub u1: T, … }        // `<Name>Out`, one field per output
//! ```
//!
//! ## The standard interface
//!
//! When the model's inputs declare roles (graph-format.md, "Roles": n ≥ 1 `q` inputs,
//! n `q_dot`, one `zeta`, at most one `d`), also:
//!
//! ```text
//! pub type Scalar = T;
//! pub const STATE_LEN: usize = 2n;
//! pub const STATE: [&str; STATE_LEN];             // the q inputs, then the q_dot inputs (JSON order)
//! pub const GUARD: [[Scalar; 2]; STATE_LEN];      // a guarded input's domain; [-inf, inf] otherwise
//! pub const INTEGRAL_GAINS: [&str; K];            // the parameters of role `integral`
//! impl Params {
//!     pub const fn without_integral(&self) -> Params;   // those set to 0: plain IDA-PBC
//! }
//! impl Model {                                    // for each of iida_step, iida_diag emitted:
//!     pub fn law_step(&self, state: &[Scalar; STATE_LEN], zeta: Scalar) -> iida_stepOut;
//!     pub fn law_diag(&self, state: &[Scalar; STATE_LEN], zeta: Scalar) -> iida_diagOut;
//! }
//! ```
//!
//! `law_step` destructures `state` (`let [x, theta, x_dot, theta_dot] = *state;`, `_` for an
//! entry the function does not read) and calls `iida_step` with its declared inputs, in its
//! order, ζ from the argument: no indexing, so no panic. With [`Float::F32`], a `GUARD` bound
//! that has no exact f32 is rounded inward (the guard never admits a value outside the
//! domain). The names are in [`interface`].
//!
//! `T` is `f64` or `f32` ([`Float`]). Names keep the JSON's case (`R`, `K_v_hat`, `M_d`);
//! the generated items allow `non_snake_case`. The names `Params`, `Model`, `Hoisted`
//! (private), `InvalidParam`, `UnknownParam`, `Scalar`, `STATE_LEN`, `STATE`, `GUARD`,
//! `INTEGRAL_GAINS` and `<Name>Out` are taken, as are the method names `new`, `params`,
//! `set_params`, `default`, `law_step` and `law_diag` (a JSON function may not use them).
//!
//! With [`Float::F32`], parameters, constants and the per-step arithmetic are `f32`, but the
//! hoisted values are computed in `f64` from the `f32` parameters and then rounded to `f32`
//! once: one rounding instead of one per operation, at the cost of `f64` arithmetic in
//! `Model::new` only (never per step).

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod emit;
pub mod error;
pub mod interface;
pub mod interp;
pub mod ir;
pub mod kernels;
pub mod meta;
pub mod passes;
pub mod render;
pub mod schema;

pub use emit::{emit_file, emit_tokens, EmitOptions, Float, Math, GENERATOR_VERSION};
pub use error::Error;
pub use interface::Interface;
pub use interp::{eval, eval_hoisted, eval_program};
pub use ir::{Function, Graph, Id, InputId, Model, Node, ParamId, Slot};
pub use passes::{optimize, Identities, PassOptions};
pub use render::{render, render_program};
pub use schema::parse;

/// A model after the passes and hoisting: what [`emit_file`] turns into Rust.
#[derive(Clone, PartialEq, Debug)]
pub struct Program {
    /// The model as parsed (all its functions, before any pass).
    pub model: Model,
    /// The selected functions after [`optimize`], before hoisting.
    pub optimized: Vec<Function>,
    /// The parameter-only nodes of all selected functions (see [`passes::hoist`]).
    pub prelude: Graph,
    /// The hoisted values: slot `k` (the generated field `h<k>`) holds `prelude[hoisted[k]]`
    /// ([`Program::slot`]).
    pub hoisted: Vec<Id>,
    /// The per-step graphs of the selected functions (same order as `optimized`).
    pub functions: Vec<Function>,
}

impl Program {
    /// The prelude node that hoisted value `slot` holds (a slot of this program's hoisting).
    #[inline]
    pub fn slot(&self, slot: Slot) -> Id {
        self.hoisted[slot.index()]
    }
}

/// What [`compile`] does.
#[derive(Clone, PartialEq, Eq, Debug, Default)]
pub struct CompileOptions {
    /// The passes.
    pub passes: PassOptions,
    /// The functions to keep, by name, in the order given; `None` keeps all, in JSON order.
    pub functions: Option<Vec<String>>,
}

/// Everything [`generate`] needs.
#[derive(Clone, PartialEq, Eq, Debug, Default)]
pub struct Options {
    /// Passes and function selection.
    pub compile: CompileOptions,
    /// Float type and math backend.
    pub emit: EmitOptions,
}

/// Runs the passes on the selected functions of `model`, then hoists.
pub fn compile(model: &Model, opts: &CompileOptions) -> Result<Program, Error> {
    let selected: Vec<&Function> = match &opts.functions {
        None => model.functions.iter().collect(),
        Some(names) => {
            let mut v = Vec::with_capacity(names.len());
            for (k, n) in names.iter().enumerate() {
                let f = model.function(n).ok_or_else(|| Error::UnknownName {
                    path: format!("functions[?] (selection entry {k})"),
                    kind: "function",
                    name: n.clone(),
                })?;
                if v.iter().any(|g: &&Function| g.name == f.name) {
                    return Err(Error::DuplicateName {
                        path: format!("selection entry {k}"),
                        name: n.clone(),
                        first: f.json_path(),
                    });
                }
                v.push(f);
            }
            v
        }
    };
    let optimized: Vec<Function> = selected.iter().map(|f| optimize(f, &opts.passes)).collect();
    let h = passes::hoist::run(&optimized);
    Ok(Program {
        model: model.clone(),
        optimized,
        prelude: h.prelude,
        hoisted: h.slots,
        functions: h.functions,
    })
}

/// Parses `json`, compiles it and emits a formatted Rust file.
pub fn generate(json: &[u8], opts: &Options) -> Result<String, Error> {
    let model = parse(json)?;
    let program = compile(&model, &opts.compile)?;
    emit_file(&program, &opts.emit)
}

/// Reads the file at `path` and [`generate`]s.
pub fn generate_from_path(path: &std::path::Path, opts: &Options) -> Result<String, Error> {
    let bytes = std::fs::read(path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    generate(&bytes, opts)
}

/// Operation counts of one function, before and after the passes and hoisting.
///
/// An *operation* is a node that is not a leaf (not a constant, input, parameter or hoisted
/// value); a *call* is an operation that calls a math function (`sin`, `sqrt`, `pow`, …).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct OpCount {
    /// Nodes in the JSON (leaves included).
    pub json_nodes: usize,
    /// Operations in the JSON.
    pub json_ops: usize,
    /// Operations after the passes, before hoisting.
    pub optimized_ops: usize,
    /// Hoisted values this function reads.
    pub hoisted_values: usize,
    /// Operations of the prelude this function's hoisted values need (done once per
    /// parameter change, possibly shared with other functions).
    pub hoisted_ops: usize,
    /// Operations per call, after hoisting.
    pub step_ops: usize,
    /// Of which math-function calls, as emitted: a `sin` and a `cos` of the same argument
    /// are one `sincos` call ([`emit::sin_cos_pairs`]).
    pub step_calls: usize,
}

/// The [`OpCount`] of the function `name` of `program`.
pub fn op_count(program: &Program, name: &str) -> Option<OpCount> {
    let k = program.functions.iter().position(|f| f.name == name)?;
    let step = program.functions.get(k)?;
    let opt = program.optimized.get(k)?;
    let src = program.model.function(name)?;
    let slots: Vec<Id> = step
        .graph
        .nodes()
        .iter()
        .filter_map(|n| match *n {
            Node::Hoisted(h) => Some(program.slot(h)),
            _ => None,
        })
        .collect();
    let live = passes::dce::live(&program.prelude, slots.iter().copied());
    let hoisted_ops = program
        .prelude
        .iter()
        .filter(|(id, n)| live[id.index()] && !n.is_leaf())
        .count();
    Some(OpCount {
        json_nodes: src.json_nodes,
        json_ops: src.graph.op_count(),
        optimized_ops: opt.graph.op_count(),
        hoisted_values: slots.len(),
        hoisted_ops,
        step_ops: step.graph.op_count(),
        step_calls: step.graph.nodes().iter().filter(|n| n.is_call()).count()
            - emit::sin_cos_pairs(&step.graph, &vec![true; step.graph.len()]).len(),
    })
}

impl Model {
    /// [`eval`] of the function `name`, checking that `params` has one value per parameter.
    pub fn eval(&self, name: &str, inputs: &[f64], params: &[f64]) -> Result<Vec<Vec<f64>>, Error> {
        let f = self.function(name).ok_or_else(|| Error::UnknownName {
            path: "functions".into(),
            kind: "function",
            name: name.into(),
        })?;
        if params.len() != self.params.len() {
            return Err(Error::EvalArity {
                path: f.json_path(),
                what: "parameters",
                expected: self.params.len(),
                found: params.len(),
            });
        }
        eval(f, inputs, params)
    }
}
