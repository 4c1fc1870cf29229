//! Robustness of the JSON path, by proptest (issue "Robustness", the codegen part).
//!
//! * Random **valid** graph files (every op of the table, all shapes up to 3×3, names that
//!   clash with the temporaries `t<k>` and hoisted fields `h<k>`, constants from subnormals to
//!   ±1e308): codegen never panics and never refuses them, in every float/math/pass
//!   configuration; the emitted file parses with `syn`; and hoisting with CSE alone, and
//!   hoisting with all the default passes, preserve the value of every output, checked with
//!   the IR interpreter against the unoptimised graph to a relative 1e-12 at random inputs
//!   and parameters (NaN must stay NaN).
//! * Random **invalid** mutations of those files, each of which must be refused with its own
//!   named [`Error`] variant and the JSON path of the mutated value: a dangling index (an
//!   argument or an output entry past the end, or an argument that is not earlier), an unknown
//!   op, a wrong arity, a non-finite constant (`NaN`, `Infinity`, `-Infinity` as Python's
//!   `json` writes them, or `1e999`), a duplicate name, a version or format mismatch.
//!
//! The deterministic, hand-picked cases of each error are in `codegen/tests/boundary.rs`;
//! the byte-level fuzzing is `fuzz/` (see `fuzz/README.md`).

use idapbc_codegen::ir::{BinOp, UnOp};
use std::panic::{catch_unwind, AssertUnwindSafe};

use idapbc_codegen::{
    compile, eval, eval_program, generate, parse, CompileOptions, EmitOptions, Error, Float,
    Identities, Math, Options, PassOptions,
};
use proptest::prelude::*;
use proptest::sample::select;
use serde_json::{json, Value};

/// Cases of each property (each case is a whole graph file).
const VALID_CASES: u32 = 512;
const INVALID_CASES: u32 = 1024;

/// `t0` clashes with the emitter's temporaries, `h0` with the hoisted fields.
const INPUTS: [&str; 4] = ["x", "theta", "t0", "x_dot"];
const PARAMS: [&str; 4] = ["k", "l", "h0", "K_v"];

/// One node, with its arguments as selectors (taken modulo the number of earlier nodes).
#[derive(Clone, Debug)]
enum N {
    Input(usize),
    Param(usize),
    Const(f64),
    Un(usize, usize),
    Bin(usize, usize, usize),
    ConstPow(usize, f64),
}

#[derive(Clone, Debug)]
struct FnSpec {
    inputs_mask: u8,
    nodes: Vec<N>,
    /// (rows, cols, entry selectors).
    outputs: Vec<(usize, usize, Vec<usize>)>,
    role: usize,
}

#[derive(Clone, Debug)]
struct Spec {
    n_inputs: usize,
    defaults: Vec<f64>,
    functions: Vec<FnSpec>,
}

fn constant() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => select(vec![
            0.0, -0.0, 1.0, -1.0, 0.5, 2.0, 3.0, -2.5, 1e308, -1e308, 5e-324, 1e-300,
            std::f64::consts::PI,
        ]),
        3 => -10.0f64..10.0,
        1 => any::<f64>().prop_filter("finite", |v| v.is_finite()),
    ]
}

fn node() -> impl Strategy<Value = N> {
    prop_oneof![
        2 => (0..4usize).prop_map(N::Input),
        2 => (0..4usize).prop_map(N::Param),
        2 => constant().prop_map(N::Const),
        5 => (0..UnOp::ALL.len(), any::<usize>()).prop_map(|(o, a)| N::Un(o, a)),
        6 => (0..BinOp::ALL.len(), any::<usize>(), any::<usize>()).prop_map(|(o, a, b)| N::Bin(o, a, b)),
        1 => (any::<usize>(), select(vec![2.0, 3.0, 4.0, 0.5, -1.0, 1.0, 0.0]))
            .prop_map(|(a, e)| N::ConstPow(a, e)),
    ]
}

fn function() -> impl Strategy<Value = FnSpec> {
    (
        any::<u8>(),
        prop::collection::vec(node(), 1..48),
        prop::collection::vec(
            (
                1..=3usize,
                1..=3usize,
                prop::collection::vec(any::<usize>(), 9),
            ),
            1..=2,
        ),
        0..4usize,
    )
        .prop_map(|(inputs_mask, nodes, outputs, role)| FnSpec {
            inputs_mask,
            nodes,
            outputs,
            role,
        })
}

fn spec() -> impl Strategy<Value = Spec> {
    (
        1..=INPUTS.len(),
        prop::collection::vec(constant(), 0..=PARAMS.len()),
        prop::collection::vec(function(), 1..=3),
    )
        .prop_map(|(n_inputs, defaults, functions)| Spec {
            n_inputs,
            defaults,
            functions,
        })
}

/// The graph file of `spec`: valid by construction.
fn to_json(spec: &Spec) -> Value {
    let n_par = spec.defaults.len();
    let inputs: Vec<Value> = INPUTS[..spec.n_inputs]
        .iter()
        .map(|n| json!({ "name": n, "unit": "1", "doc": "an input", "domain": [-1.0, 1.25] }))
        .collect();
    let params: Vec<Value> = PARAMS[..n_par]
        .iter()
        .zip(&spec.defaults)
        .map(|(n, d)| {
            json!({ "name": n, "unit": "1", "doc": "a parameter", "default": d,
                    "kind": "gain", "constraint": "any" })
        })
        .collect();
    let functions: Vec<Value> = spec
        .functions
        .iter()
        .enumerate()
        .map(|(fi, f)| {
            let declared: Vec<&str> = INPUTS[..spec.n_inputs]
                .iter()
                .enumerate()
                .filter(|(i, _)| f.inputs_mask & (1 << i) != 0)
                .map(|(_, n)| *n)
                .collect();
            let mut nodes: Vec<Value> = Vec::new();
            for n in &f.nodes {
                let len = nodes.len();
                let leaf_const = |v: f64| json!({ "op": "const", "value": v });
                let v = match *n {
                    N::Input(i) if !declared.is_empty() => {
                        json!({ "op": "input", "name": declared[i % declared.len()] })
                    }
                    N::Param(p) if n_par > 0 => json!({ "op": "param", "name": PARAMS[p % n_par] }),
                    N::Input(_) | N::Param(_) => leaf_const(1.25),
                    N::Const(c) => leaf_const(c),
                    _ if len == 0 => leaf_const(0.75),
                    N::Un(o, a) => json!({ "op": UnOp::ALL[o].name(), "args": [a % len] }),
                    N::Bin(o, a, b) if BinOp::ALL[o].name() != "constpow" => {
                        json!({ "op": BinOp::ALL[o].name(), "args": [a % len, b % len] })
                    }
                    N::Bin(_, a, _) => json!({ "op": "pow", "args": [a % len, len - 1] }),
                    N::ConstPow(a, e) => {
                        nodes.push(leaf_const(e));
                        json!({ "op": "constpow", "args": [a % len, len] })
                    }
                };
                nodes.push(v);
            }
            let len = nodes.len();
            let outputs: Vec<Value> = f
                .outputs
                .iter()
                .enumerate()
                .map(|(oi, (r, c, sel))| {
                    let ids: Vec<usize> = sel[..r * c].iter().map(|s| s % len).collect();
                    json!({ "name": format!("out{oi}"), "shape": [r, c], "nodes": ids })
                })
                .collect();
            let role = ["model", "control", "residual", "check"][f.role];
            json!({
                "name": format!("f{fi}"),
                "doc": "a random function",
                "equation": "(0)",
                "role": role,
                "inputs": declared,
                "outputs": outputs,
                "nodes": nodes,
            })
        })
        .collect();
    json!({
        "format": "idapbc-graph",
        "version": 2,
        "model": "random",
        "options": {},
        "spec": "tests/tests/codegen_robust.rs",
        "generator": { "name": "proptest", "version": "0", "casadi": "none",
                       "script_sha256": "0" },
        "inputs": inputs,
        "parameters": params,
        "functions": functions,
    })
}

fn configurations() -> Vec<Options> {
    let mut v = Vec::new();
    for (passes, float, math) in [
        (PassOptions::default(), Float::F64, Math::Libm),
        (PassOptions::default(), Float::F32, Math::Libm),
        (PassOptions::NONE, Float::F64, Math::Std),
        (
            PassOptions {
                identities: Identities::Relaxed,
                ..PassOptions::default()
            },
            Float::F32,
            Math::Std,
        ),
    ] {
        v.push(Options {
            compile: CompileOptions {
                passes,
                functions: None,
            },
            emit: EmitOptions { float, math },
        });
    }
    v
}

/// Equal to a relative 1e-12, infinities equal only to themselves, NaN only to NaN.
fn close(a: f64, b: f64) -> bool {
    if a.is_nan() || b.is_nan() {
        return a.is_nan() && b.is_nan();
    }
    if a.is_infinite() || b.is_infinite() {
        return a == b;
    }
    a == b || (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -3.0f64..3.0,
        1 => select(vec![0.0, -0.0, 1.0, -1.0, 1.5, 1e300, -1e-310, f64::INFINITY, f64::NAN]),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: VALID_CASES, ..ProptestConfig::default() })]

    /// Valid graphs: no panic, no refusal, code that parses, values preserved.
    #[test]
    fn valid_graphs_compile_emit_and_keep_their_values(
        spec in spec(),
        points in prop::collection::vec(
            (prop::collection::vec(value(), INPUTS.len()), prop::collection::vec(value(), PARAMS.len())),
            4,
        ),
    ) {
        let bytes = serde_json::to_vec(&to_json(&spec)).unwrap();
        for opts in configurations() {
            let out = catch_unwind(AssertUnwindSafe(|| generate(&bytes, &opts)));
            let code = match out {
                Ok(Ok(code)) => code,
                Ok(Err(e)) => return Err(TestCaseError::fail(format!("refused a valid graph: {e}"))),
                Err(_) => return Err(TestCaseError::fail("codegen panicked")),
            };
            prop_assert!(syn::parse_file(&code).is_ok(), "the emitted code does not parse");
        }
        let model = parse(&bytes).unwrap();
        let cse_only = PassOptions { cse: true, ..PassOptions::NONE };
        for passes in [cse_only, PassOptions::default()] {
            let program = compile(&model, &CompileOptions { passes, functions: None }).unwrap();
            for (k, f) in model.functions.iter().enumerate() {
                for (inputs, params) in &points {
                    let params = &params[..model.params.len()];
                    let args: Vec<f64> = f.inputs.iter().map(|&g| inputs[g.index()]).collect();
                    let want = eval(f, &args, params).unwrap();
                    let got = eval_program(&program, k, &args, params).unwrap();
                    prop_assert_eq!(want.len(), got.len());
                    for (o, (w, g)) in want.iter().zip(&got).enumerate() {
                        for (i, (a, b)) in w.iter().zip(g).enumerate() {
                            prop_assert!(
                                close(*a, *b),
                                "{}: output {} entry {}: {:?} unoptimised, {:?} hoisted ({:?}) at {:?} {:?}",
                                f.name, o, i, a, b, passes, args, params
                            );
                        }
                    }
                }
            }
        }
    }
}

/// One way of breaking a valid file, with the selectors it needs.
#[derive(Clone, Debug)]
enum Mutation {
    /// An argument index past the end of the node list.
    DanglingArg { f: usize, k: usize },
    /// An argument that refers to its own node or a later one.
    ForwardArg { f: usize, k: usize },
    /// An output entry past the end of the node list.
    DanglingOutput {
        f: usize,
        o: usize,
        e: usize,
        k: usize,
    },
    /// An `op` outside the table.
    UnknownOp { f: usize, n: usize, op: String },
    /// A unary op with 0 or 2 arguments, a binary one with 1 or 3.
    WrongArity { f: usize, n: usize, many: bool },
    /// A `const` written `NaN`, `Infinity`, `-Infinity` or `1e999`.
    NonFiniteConst { f: usize, token: &'static str },
    /// A parameter default or an input domain bound written so.
    NonFiniteDecl { which: usize, token: &'static str },
    /// Two functions, an input and a parameter, or two outputs of one function, named alike.
    DuplicateName { kind: usize, f: usize },
    /// `version` other than 2.
    Version(Value),
    /// `format` other than "idapbc-graph".
    Format(String),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let token = || select(vec!["NaN", "Infinity", "-Infinity", "1e999", "-1e999"]);
    prop_oneof![
        (any::<usize>(), 0..1000usize).prop_map(|(f, k)| Mutation::DanglingArg { f, k }),
        (any::<usize>(), 0..3usize).prop_map(|(f, k)| Mutation::ForwardArg { f, k }),
        (any::<usize>(), any::<usize>(), any::<usize>(), 0..1000usize)
            .prop_map(|(f, o, e, k)| Mutation::DanglingOutput { f, o, e, k }),
        (any::<usize>(), any::<usize>(), "[a-z_]{1,10}")
            .prop_filter("not an op", |(_, _, op)| {
                UnOp::from_name(op).is_none()
                    && BinOp::from_name(op).is_none()
                    && !["const", "input", "param"].contains(&op.as_str())
            })
            .prop_map(|(f, n, op)| Mutation::UnknownOp { f, n, op }),
        (any::<usize>(), any::<usize>(), any::<bool>())
            .prop_map(|(f, n, many)| Mutation::WrongArity { f, n, many }),
        (any::<usize>(), token()).prop_map(|(f, token)| Mutation::NonFiniteConst { f, token }),
        (any::<usize>(), token())
            .prop_map(|(which, token)| Mutation::NonFiniteDecl { which, token }),
        (0..4usize, any::<usize>()).prop_map(|(kind, f)| Mutation::DuplicateName { kind, f }),
        select(vec![
            json!(0),
            json!(1),
            json!(3),
            json!(2.5),
            json!("2"),
            json!(-1),
            json!([1])
        ])
        .prop_map(Mutation::Version),
        "[a-z-]{0,12}"
            .prop_filter("not the format", |s| s != "idapbc-graph")
            .prop_map(Mutation::Format),
    ]
}

/// A number that no generated file contains, replaced in the text by a non-JSON token.
const SENTINEL: f64 = 7.297_352_569_3e77;

/// Applies `m` to `v` and returns the bytes and the expected (variant, JSON path).
fn apply(v: &mut Value, m: &Mutation) -> (Vec<u8>, &'static str, String) {
    let n_fn = v["functions"].as_array().unwrap().len();
    let text = |v: &Value| serde_json::to_vec(v).unwrap();
    match m {
        Mutation::DanglingArg { f, k } => {
            let fi = f % n_fn;
            let nodes = v["functions"][fi]["nodes"].as_array_mut().unwrap();
            let len = nodes.len() + 1;
            nodes.push(json!({ "op": "add", "args": [0, len + k] }));
            let path = format!("functions[{fi}].nodes[{}].args[1]", len - 1);
            (text(v), "OutOfRange", path)
        }
        Mutation::ForwardArg { f, k } => {
            let fi = f % n_fn;
            let nodes = v["functions"][fi]["nodes"].as_array_mut().unwrap();
            let at = nodes.len();
            // Refer to itself, or to one of two nodes pushed after it.
            nodes.push(json!({ "op": "sin", "args": [at + k] }));
            nodes.push(json!({ "op": "const", "value": 1.0 }));
            nodes.push(json!({ "op": "const", "value": 2.0 }));
            (
                text(v),
                "ForwardReference",
                format!("functions[{fi}].nodes[{at}].args[0]"),
            )
        }
        Mutation::DanglingOutput { f, o, e, k } => {
            let fi = f % n_fn;
            let len = v["functions"][fi]["nodes"].as_array().unwrap().len();
            let outs = v["functions"][fi]["outputs"].as_array_mut().unwrap();
            let oi = o % outs.len();
            let entries = outs[oi]["nodes"].as_array_mut().unwrap();
            let ei = e % entries.len();
            entries[ei] = json!(len + k);
            (
                text(v),
                "OutOfRange",
                format!("functions[{fi}].outputs[{oi}].nodes[{ei}]"),
            )
        }
        Mutation::UnknownOp { f, n, op } => {
            let fi = f % n_fn;
            let nodes = v["functions"][fi]["nodes"].as_array_mut().unwrap();
            let ni = n % nodes.len();
            nodes[ni]["op"] = json!(op);
            (
                text(v),
                "UnknownOp",
                format!("functions[{fi}].nodes[{ni}].op"),
            )
        }
        Mutation::WrongArity { f, n, many } => {
            let fi = f % n_fn;
            let nodes = v["functions"][fi]["nodes"].as_array_mut().unwrap();
            let ops: Vec<usize> = (0..nodes.len())
                .filter(|&i| nodes[i].get("args").is_some())
                .collect();
            let ni = if ops.is_empty() {
                nodes.push(json!({ "op": "neg", "args": [0] }));
                nodes.len() - 1
            } else {
                ops[n % ops.len()]
            };
            let unary = nodes[ni]["args"].as_array().unwrap().len() == 1;
            nodes[ni]["args"] = match (unary, many) {
                (true, false) => json!([]),
                (true, true) => json!([0, 0]),
                (false, false) => json!([0]),
                (false, true) => json!([0, 0, 0]),
            };
            (
                text(v),
                "WrongArity",
                format!("functions[{fi}].nodes[{ni}].args"),
            )
        }
        Mutation::NonFiniteConst { f, token } => {
            let fi = f % n_fn;
            let nodes = v["functions"][fi]["nodes"].as_array_mut().unwrap();
            nodes.push(json!({ "op": "const", "value": SENTINEL }));
            let path = format!("functions[{fi}].nodes[{}].value", nodes.len() - 1);
            (with_token(v, token), "NonFiniteConstant", path)
        }
        Mutation::NonFiniteDecl { which, token } => {
            let n_par = v["parameters"].as_array().unwrap().len();
            let n_in = v["inputs"].as_array().unwrap().len();
            let path = if n_par > 0 && which % 2 == 0 {
                let p = (which / 2) % n_par;
                v["parameters"][p]["default"] = json!(SENTINEL);
                format!("parameters[{p}].default")
            } else {
                let i = (which / 2) % n_in;
                let j = which % 2;
                v["inputs"][i]["domain"][j] = json!(SENTINEL);
                format!("inputs[{i}].domain[{j}]")
            };
            (with_token(v, token), "NonFiniteConstant", path)
        }
        Mutation::DuplicateName { kind, f } => {
            let fi = f % n_fn;
            let path = match kind {
                0 if n_fn > 1 => {
                    // A later function named like an earlier one.
                    let (a, b) = (fi.min(n_fn - 2), fi.min(n_fn - 2) + 1);
                    v["functions"][b]["name"] = v["functions"][a]["name"].clone();
                    format!("functions[{b}].name")
                }
                1 if !v["parameters"].as_array().unwrap().is_empty() => {
                    // Inputs and parameters share one name space.
                    v["parameters"][0]["name"] = v["inputs"][0]["name"].clone();
                    "parameters[0].name".to_string()
                }
                2 if !v["functions"][fi]["inputs"].as_array().unwrap().is_empty() => {
                    let ins = v["functions"][fi]["inputs"].as_array_mut().unwrap();
                    let first = ins[0].clone();
                    ins.insert(1, first);
                    format!("functions[{fi}].inputs[1]")
                }
                _ => {
                    let outs = v["functions"][fi]["outputs"].as_array_mut().unwrap();
                    let first = outs[0].clone();
                    outs.push(first);
                    format!("functions[{fi}].outputs[{}].name", outs.len() - 1)
                }
            };
            (text(v), "DuplicateName", path)
        }
        Mutation::Version(ver) => {
            v["version"] = ver.clone();
            let kind = if ver.is_i64() || ver.is_u64() {
                "UnknownVersion"
            } else {
                "VersionNotInteger"
            };
            (text(v), kind, "version".to_string())
        }
        Mutation::Format(f) => {
            v["format"] = json!(f);
            (text(v), "UnknownFormat", "format".to_string())
        }
    }
}

/// The file's text with [`SENTINEL`] written as `token`.
fn with_token(v: &Value, token: &str) -> Vec<u8> {
    let s = serde_json::to_string(v).unwrap();
    let needle = serde_json::to_string(&SENTINEL).unwrap();
    assert_eq!(s.matches(&needle).count(), 1, "the sentinel must be unique");
    s.replacen(&needle, token, 1).into_bytes()
}

fn variant(e: &Error) -> &'static str {
    match e {
        Error::OutOfRange { .. } => "OutOfRange",
        Error::ForwardReference { .. } => "ForwardReference",
        Error::UnknownOp { .. } => "UnknownOp",
        Error::WrongArity { .. } => "WrongArity",
        Error::NonFiniteConstant { .. } => "NonFiniteConstant",
        Error::DuplicateName { .. } => "DuplicateName",
        Error::UnknownVersion { .. } => "UnknownVersion",
        Error::VersionNotInteger { .. } => "VersionNotInteger",
        Error::UnknownFormat { .. } => "UnknownFormat",
        _ => "another variant",
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: INVALID_CASES, ..ProptestConfig::default() })]

    /// Invalid mutations: the named error, at the mutated value's JSON path, never a panic.
    #[test]
    fn each_mutation_gives_its_named_error_and_json_path(spec in spec(), m in mutation()) {
        let mut v = to_json(&spec);
        let (bytes, want, path) = apply(&mut v, &m);
        let got = catch_unwind(AssertUnwindSafe(|| parse(&bytes)));
        let e = match got {
            Ok(Err(e)) => e,
            Ok(Ok(_)) => return Err(TestCaseError::fail(format!("{m:?} was accepted"))),
            Err(_) => return Err(TestCaseError::fail(format!("{m:?} made parse panic"))),
        };
        prop_assert_eq!(variant(&e), want, "{:?}: {}", m, e);
        prop_assert_eq!(e.path(), path.as_str(), "{:?}: {}", m, e);
        prop_assert!(e.to_string().starts_with(&path), "{}", e);
        // And the whole pipeline refuses it the same way, without panicking.
        let full = catch_unwind(AssertUnwindSafe(|| generate(&bytes, &Options::default())));
        prop_assert!(matches!(full, Ok(Err(ref f)) if *f == e));
    }
}
