//! The boundary: serde types that mirror `docs/graph-format.schema.json` and nothing else,
//! and their validation into the IR ([`crate::ir`]). This is the only module that knows serde.
//!
//! A node is read as one struct with the optional fields of every kind of node (`args`,
//! `name`, `value`); which of them an op needs is checked here, against the table of
//! graph-format.md, so that every mistake gets a named [`Error`] and a JSON path rather than
//! serde's "data did not match any variant".

use std::collections::HashMap;

use serde::Deserialize;
use sha2::{Digest, Sha256};

use crate::error::{f64Display, Error};
use crate::ir::{
    BinOp, Const, Constraint, Convention, Function, Generator, Graph, InputDecl, Model, Node,
    Output, ParamDecl, ParamKind, Role, UnOp,
};

/// A `T` that must be written as a JSON object. serde's derived structs also accept an array
/// of their fields in order; the schema does not, so neither does this reader.
#[derive(Debug)]
struct Obj<T>(T);

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Obj<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(core::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> serde::de::Visitor<'de> for V<T> {
            type Value = Obj<T>;
            fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.write_str("a JSON object")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<Obj<T>, A::Error> {
                T::deserialize(serde::de::value::MapAccessDeserializer::new(map)).map(Obj)
            }
        }
        d.deserialize_map(V(core::marker::PhantomData))
    }
}

impl<T> core::ops::Deref for Obj<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}

/// The top level.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawFile {
    #[allow(dead_code)]
    format: String,
    #[allow(dead_code)]
    version: serde_json::Number,
    model: String,
    convention: RawConvention,
    #[serde(default)]
    spec: Option<String>,
    generator: Obj<RawGenerator>,
    inputs: Vec<Obj<RawInput>>,
    parameters: Vec<Obj<RawParam>>,
    functions: Vec<Obj<RawFunction>>,
}

#[derive(Deserialize, Debug, Clone, Copy)]
enum RawConvention {
    #[serde(rename = "paper")]
    Paper,
    #[serde(rename = "first-principles")]
    FirstPrinciples,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawGenerator {
    name: String,
    version: String,
    casadi: String,
    script_sha256: String,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawInput {
    name: String,
    unit: String,
    doc: String,
    domain: [f64; 2],
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawParam {
    name: String,
    unit: String,
    doc: String,
    default: f64,
    kind: RawKind,
    #[serde(default)]
    constraint: RawConstraint,
}

#[derive(Deserialize, Debug, Clone, Copy, Default)]
enum RawConstraint {
    #[serde(rename = "positive")]
    Positive,
    #[serde(rename = "nonnegative")]
    Nonnegative,
    #[serde(rename = "any")]
    #[default]
    Any,
}

#[derive(Deserialize, Debug, Clone, Copy)]
enum RawKind {
    #[serde(rename = "physical")]
    Physical,
    #[serde(rename = "gain")]
    Gain,
}

#[derive(Deserialize, Debug, Clone, Copy)]
enum RawRole {
    #[serde(rename = "model")]
    Model,
    #[serde(rename = "control")]
    Control,
    #[serde(rename = "residual")]
    Residual,
    #[serde(rename = "check")]
    Check,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawFunction {
    name: String,
    doc: String,
    equation: String,
    role: RawRole,
    inputs: Vec<String>,
    outputs: Vec<Obj<RawOutput>>,
    nodes: Vec<Obj<RawNode>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawOutput {
    name: String,
    shape: [u64; 2],
    nodes: Vec<u64>,
}

/// Any node: `op` and, by op, `args`, `name` or `value`.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawNode {
    op: String,
    #[serde(default)]
    args: Option<Vec<u64>>,
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    value: Option<f64>,
}

/// Rust's strict and reserved keywords (2015–2024 editions), and `_`.
const KEYWORDS: &[&str] = &[
    "_", "abstract", "as", "async", "await", "become", "box", "break", "const", "continue",
    "crate", "do", "dyn", "else", "enum", "extern", "false", "final", "fn", "for", "gen", "if",
    "impl", "in", "let", "loop", "macro", "match", "mod", "move", "mut", "override", "priv", "pub",
    "ref", "return", "self", "Self", "static", "struct", "super", "trait", "true", "try", "type",
    "typeof", "unsafe", "unsized", "use", "virtual", "where", "while", "yield",
];

/// Method names of the generated `Model` that a function may not take.
pub(crate) const RESERVED_FUNCTION_NAMES: &[&str] = &["new", "params", "set_params", "default"];

/// Checks `[A-Za-z_][A-Za-z0-9_]*`, not a keyword.
pub(crate) fn check_ident(name: &str, path: &str) -> Result<(), Error> {
    let bad = |reason| Error::InvalidName {
        path: path.to_string(),
        name: name.to_string(),
        reason,
    };
    let mut chars = name.chars();
    match chars.next() {
        Some(c) if c.is_ascii_alphabetic() || c == '_' => {}
        _ => return Err(bad("not an identifier ([A-Za-z_][A-Za-z0-9_]*)")),
    }
    if !chars.all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(bad("not an identifier ([A-Za-z_][A-Za-z0-9_]*)"));
    }
    if KEYWORDS.contains(&name) {
        return Err(bad("a Rust keyword"));
    }
    Ok(())
}

fn check_finite(v: f64, path: impl FnOnce() -> String) -> Result<(), Error> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFiniteConstant {
            path: path(),
            value: f64Display(v),
        })
    }
}

/// The lower-case hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    let mut s = String::with_capacity(64);
    for b in digest {
        s.push(char::from_digit(u32::from(b >> 4), 16).unwrap_or('0'));
        s.push(char::from_digit(u32::from(b & 15), 16).unwrap_or('0'));
    }
    s
}

/// Parses and validates a model file.
///
/// `format` and `version` are checked first, on their own, so that a file of another format
/// or version is refused as such, whatever the rest of it looks like.
pub fn parse(bytes: &[u8]) -> Result<Model, Error> {
    let Obj(header): Obj<RawHeader> = match deserialize(bytes) {
        Ok(h) => h,
        // The header pass skips everything but `format` and `version`, so a syntax error
        // inside a skipped value only gets its top-level key as a path; the full reading
        // reaches it with the whole path (`functions[0].nodes[4].value`).
        Err(e @ (Error::Syntax { .. } | Error::NonFiniteConstant { .. })) => {
            return Err(match deserialize::<Obj<RawFile>>(bytes) {
                Err(deep @ (Error::Syntax { .. } | Error::NonFiniteConstant { .. })) => deep,
                _ => e,
            })
        }
        Err(e) => return Err(e),
    };
    match header.format {
        Some(serde_json::Value::String(s)) if s == "idapbc-graph" => {}
        Some(other) => {
            return Err(Error::UnknownFormat {
                path: "format".into(),
                found: match other {
                    serde_json::Value::String(s) => s,
                    v => v.to_string(),
                },
            })
        }
        None => {
            return Err(Error::Schema {
                path: ".".into(),
                message: "missing field `format`".into(),
            })
        }
    }
    match header.version {
        Some(v) if v.as_u64() == Some(1) => {}
        Some(v) => {
            return Err(Error::UnknownVersion {
                path: "version".into(),
                found: v.to_string(),
            })
        }
        None => {
            return Err(Error::Schema {
                path: ".".into(),
                message: "missing field `version`".into(),
            })
        }
    }
    let Obj(raw): Obj<RawFile> = deserialize(bytes)?;
    validate(raw, sha256_hex(bytes))
}

/// `format` and `version` only; everything else is skipped.
#[derive(Deserialize, Debug)]
struct RawHeader {
    #[serde(default)]
    format: Option<serde_json::Value>,
    #[serde(default)]
    version: Option<serde_json::Value>,
}

fn deserialize<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, Error> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = match e.path().to_string() {
            p if p.is_empty() || p == "?" => ".".to_string(),
            p => p,
        };
        let inner = e.into_inner();
        if inner.to_string().starts_with("number out of range") {
            // A number too large for an f64 (`1e999`): what it reads as is infinite.
            Error::NonFiniteConstant {
                path,
                value: f64Display(f64::INFINITY),
            }
        } else if let Some(v) = non_finite_token(bytes, inner.line(), inner.column()) {
            // `NaN`, `Infinity`, `-Infinity`: not JSON, but what Python's `json` writes.
            Error::NonFiniteConstant {
                path,
                value: f64Display(v),
            }
        } else if inner.is_syntax() || inner.is_eof() || inner.is_io() {
            Error::Syntax {
                path,
                line: inner.line(),
                column: inner.column(),
                message: serde_message(&inner),
            }
        } else {
            Error::Schema {
                path,
                message: if inner.line() > 0 {
                    format!(
                        "{} (line {}, column {})",
                        serde_message(&inner),
                        inner.line(),
                        inner.column()
                    )
                } else {
                    serde_message(&inner)
                },
            }
        }
    })?;
    de.end().map_err(|inner| Error::Syntax {
        path: ".".to_string(),
        line: inner.line(),
        column: inner.column(),
        message: serde_message(&inner),
    })?;
    Ok(value)
}

/// The number that the token `NaN`, `Infinity` or `-Infinity` at the 1-based `line`:`column`
/// (in bytes, as serde_json counts) of `bytes` stands for, if there is one there.
fn non_finite_token(bytes: &[u8], line: usize, column: usize) -> Option<f64> {
    let start: usize = bytes
        .split(|&b| b == b'\n')
        .take(line.checked_sub(1)?)
        .map(|l| l.len() + 1)
        .sum();
    let at = start.checked_add(column.checked_sub(1)?)?;
    let rest = bytes.get(at..)?;
    let minus = at.checked_sub(1).and_then(|i| bytes.get(i)) == Some(&b'-');
    if rest.starts_with(b"NaN") {
        Some(f64::NAN)
    } else if rest.starts_with(b"-Infinity") || (minus && rest.starts_with(b"Infinity")) {
        Some(f64::NEG_INFINITY)
    } else if rest.starts_with(b"Infinity") {
        Some(f64::INFINITY)
    } else {
        None
    }
}

/// serde_json's message without its " at line L column C" (the error says where itself).
fn serde_message(e: &serde_json::Error) -> String {
    let s = e.to_string();
    match s.rfind(" at line ") {
        Some(i) if e.line() > 0 => s[..i].to_string(),
        _ => s,
    }
}

fn validate(raw: RawFile, sha256: String) -> Result<Model, Error> {
    check_ident(&raw.model, "model")?;

    // Inputs and parameters share one name space.
    let mut names: HashMap<&str, String> = HashMap::new();
    let mut inputs = Vec::with_capacity(raw.inputs.len());
    for (i, inp) in raw.inputs.iter().enumerate() {
        let path = format!("inputs[{i}].name");
        check_ident(&inp.name, &path)?;
        if let Some(first) = names.insert(&inp.name, path.clone()) {
            return Err(Error::DuplicateName {
                path,
                name: inp.name.clone(),
                first,
            });
        }
        for (j, &d) in inp.domain.iter().enumerate() {
            check_finite(d, || format!("inputs[{i}].domain[{j}]"))?;
        }
        inputs.push(InputDecl {
            name: inp.name.clone(),
            unit: inp.unit.clone(),
            doc: inp.doc.clone(),
            domain: inp.domain,
        });
    }
    let mut params = Vec::with_capacity(raw.parameters.len());
    for (i, p) in raw.parameters.iter().enumerate() {
        let path = format!("parameters[{i}].name");
        check_ident(&p.name, &path)?;
        if let Some(first) = names.insert(&p.name, path.clone()) {
            return Err(Error::DuplicateName {
                path,
                name: p.name.clone(),
                first,
            });
        }
        check_finite(p.default, || format!("parameters[{i}].default"))?;
        let constraint = match p.constraint {
            RawConstraint::Positive => Constraint::Positive,
            RawConstraint::Nonnegative => Constraint::Nonnegative,
            RawConstraint::Any => Constraint::Any,
        };
        if !constraint.holds(p.default) {
            return Err(Error::DefaultOutOfRange {
                path: format!("parameters[{i}].default"),
                name: p.name.clone(),
                value: f64Display(p.default),
                requirement: constraint.requirement(),
            });
        }
        params.push(ParamDecl {
            name: p.name.clone(),
            unit: p.unit.clone(),
            doc: p.doc.clone(),
            default: p.default,
            kind: match p.kind {
                RawKind::Physical => ParamKind::Physical,
                RawKind::Gain => ParamKind::Gain,
            },
            constraint,
        });
    }
    u32::try_from(inputs.len().max(params.len())).map_err(|_| Error::TooLarge {
        path: ".".into(),
        len: inputs.len().max(params.len()),
    })?;
    let input_index: HashMap<&str, u32> = raw
        .inputs
        .iter()
        .enumerate()
        .map(|(i, inp)| (inp.name.as_str(), i as u32))
        .collect();
    let param_index: HashMap<&str, u32> = raw
        .parameters
        .iter()
        .enumerate()
        .map(|(i, p)| (p.name.as_str(), i as u32))
        .collect();

    let mut fnames: HashMap<&str, String> = HashMap::new();
    let mut functions = Vec::with_capacity(raw.functions.len());
    for (fi, f) in raw.functions.iter().enumerate() {
        let path = format!("functions[{fi}].name");
        check_ident(&f.name, &path)?;
        if RESERVED_FUNCTION_NAMES.contains(&f.name.as_str()) {
            return Err(Error::InvalidName {
                path,
                name: f.name.clone(),
                reason: "reserved for a method of the generated `Model`",
            });
        }
        if let Some(first) = fnames.insert(&f.name, path.clone()) {
            return Err(Error::DuplicateName {
                path,
                name: f.name.clone(),
                first,
            });
        }
        functions.push(validate_function(fi, f, &input_index, &param_index)?);
    }

    Ok(Model {
        name: raw.model,
        convention: match raw.convention {
            RawConvention::Paper => Convention::Paper,
            RawConvention::FirstPrinciples => Convention::FirstPrinciples,
        },
        spec: raw.spec,
        generator: Generator {
            name: raw.generator.0.name,
            version: raw.generator.0.version,
            casadi: raw.generator.0.casadi,
            script_sha256: raw.generator.0.script_sha256,
        },
        inputs,
        params,
        functions,
        sha256,
    })
}

fn validate_function(
    fi: usize,
    f: &RawFunction,
    input_index: &HashMap<&str, u32>,
    param_index: &HashMap<&str, u32>,
) -> Result<Function, Error> {
    let fp = format!("functions[{fi}]");

    // Declared inputs: known, unique, in the top-level order.
    let mut declared: Vec<u32> = Vec::with_capacity(f.inputs.len());
    for (k, name) in f.inputs.iter().enumerate() {
        let path = format!("{fp}.inputs[{k}]");
        let Some(&gi) = input_index.get(name.as_str()) else {
            return Err(Error::UnknownName {
                path,
                kind: "input",
                name: name.clone(),
            });
        };
        if let Some(prev) = declared.iter().position(|&g| g == gi) {
            return Err(Error::DuplicateName {
                path,
                name: name.clone(),
                first: format!("{fp}.inputs[{prev}]"),
            });
        }
        if declared.last().is_some_and(|&last| last > gi) {
            return Err(Error::InputOrder {
                path,
                name: name.clone(),
            });
        }
        declared.push(gi);
    }

    let len = f.nodes.len();
    if u32::try_from(len).is_err() {
        return Err(Error::TooLarge {
            path: format!("{fp}.nodes"),
            len,
        });
    }
    let mut graph = Graph::new();
    let mut ids = Vec::with_capacity(len);
    for (ni, n) in f.nodes.iter().enumerate() {
        let np = format!("{fp}.nodes[{ni}]");
        let cx = NodeCtx {
            len,
            graph: &graph,
            ids: &ids,
            declared: &declared,
            input_index,
            param_index,
        };
        let node = validate_node(&np, ni, n, &cx)?;
        let id = graph.push(node).map_err(|_| Error::Internal {
            path: np.clone(),
            message: "node refused by the graph".into(),
        })?;
        ids.push(id);
    }

    let mut outputs = Vec::with_capacity(f.outputs.len());
    let mut onames: HashMap<&str, String> = HashMap::new();
    if f.outputs.is_empty() {
        return Err(Error::Schema {
            path: format!("{fp}.outputs"),
            message: "a function needs at least one output".into(),
        });
    }
    for (oi, o) in f.outputs.iter().enumerate() {
        let op = format!("{fp}.outputs[{oi}]");
        let name_path = format!("{op}.name");
        check_ident(&o.name, &name_path)?;
        if let Some(first) = onames.insert(&o.name, name_path.clone()) {
            return Err(Error::DuplicateName {
                path: name_path,
                name: o.name.clone(),
                first,
            });
        }
        let [rows, cols] = o.shape;
        let expected = rows.saturating_mul(cols);
        let shape_ok = rows >= 1
            && cols >= 1
            && u32::try_from(rows).is_ok()
            && u32::try_from(cols).is_ok()
            && u32::try_from(expected).is_ok();
        if !shape_ok {
            return Err(Error::ShapeMismatch {
                path: format!("{op}.shape"),
                rows,
                cols,
                expected,
                found: o.nodes.len(),
            });
        }
        if o.nodes.len() as u64 != expected {
            return Err(Error::ShapeMismatch {
                path: format!("{op}.nodes"),
                rows,
                cols,
                expected,
                found: o.nodes.len(),
            });
        }
        let mut onodes = Vec::with_capacity(o.nodes.len());
        for (k, &ix) in o.nodes.iter().enumerate() {
            let id = usize::try_from(ix)
                .ok()
                .and_then(|i| ids.get(i).copied())
                .ok_or_else(|| Error::OutOfRange {
                    path: format!("{op}.nodes[{k}]"),
                    index: ix,
                    len,
                })?;
            onodes.push(id);
        }
        outputs.push(Output {
            name: o.name.clone(),
            rows: rows as u32,
            cols: cols as u32,
            nodes: onodes,
        });
    }

    Ok(Function {
        name: f.name.clone(),
        doc: f.doc.clone(),
        equation: f.equation.clone(),
        role: match f.role {
            RawRole::Model => Role::Model,
            RawRole::Control => Role::Control,
            RawRole::Residual => Role::Residual,
            RawRole::Check => Role::Check,
        },
        inputs: declared,
        outputs,
        graph,
        json_index: fi,
        json_nodes: len,
    })
}

/// What a node's validation needs to know about its function and model.
struct NodeCtx<'a> {
    /// The number of nodes of the function.
    len: usize,
    graph: &'a Graph,
    ids: &'a [crate::ir::Id],
    declared: &'a [u32],
    input_index: &'a HashMap<&'a str, u32>,
    param_index: &'a HashMap<&'a str, u32>,
}

fn validate_node(np: &str, ni: usize, n: &RawNode, cx: &NodeCtx<'_>) -> Result<Node, Error> {
    let op = n.op.as_str();
    let missing = |field| Error::MissingField {
        path: np.to_string(),
        op: op.to_string(),
        field,
    };
    let unexpected = |field: &'static str| Error::UnexpectedField {
        path: format!("{np}.{field}"),
        op: op.to_string(),
        field,
    };
    let arg = |k: usize, ix: u64| -> Result<crate::ir::Id, Error> {
        let path = format!("{np}.args[{k}]");
        match usize::try_from(ix) {
            Ok(i) if i < ni => cx.ids.get(i).copied().ok_or(Error::Internal {
                path,
                message: "argument id missing".into(),
            }),
            Ok(i) if i < cx.len => Err(Error::ForwardReference {
                path,
                index: ix,
                node: ni,
            }),
            _ => Err(Error::OutOfRange {
                path,
                index: ix,
                len: cx.len,
            }),
        }
    };
    match op {
        "const" => {
            if n.args.is_some() {
                return Err(unexpected("args"));
            }
            if n.name.is_some() {
                return Err(unexpected("name"));
            }
            let v = n.value.ok_or_else(|| missing("value"))?;
            check_finite(v, || format!("{np}.value"))?;
            Ok(Node::Const(Const::new(v)))
        }
        "input" | "param" => {
            if n.args.is_some() {
                return Err(unexpected("args"));
            }
            if n.value.is_some() {
                return Err(unexpected("value"));
            }
            let name = n.name.as_deref().ok_or_else(|| missing("name"))?;
            let path = format!("{np}.name");
            if op == "input" {
                let Some(&gi) = cx.input_index.get(name) else {
                    return Err(Error::UnknownName {
                        path,
                        kind: "input",
                        name: name.to_string(),
                    });
                };
                if !cx.declared.contains(&gi) {
                    return Err(Error::UndeclaredInput {
                        path,
                        name: name.to_string(),
                    });
                }
                Ok(Node::Input(gi))
            } else {
                let Some(&pi) = cx.param_index.get(name) else {
                    return Err(Error::UnknownName {
                        path,
                        kind: "parameter",
                        name: name.to_string(),
                    });
                };
                Ok(Node::Param(pi))
            }
        }
        _ => {
            let un = UnOp::from_name(op);
            let bin = BinOp::from_name(op);
            if un.is_none() && bin.is_none() {
                return Err(Error::UnknownOp {
                    path: format!("{np}.op"),
                    op: op.to_string(),
                });
            }
            if n.name.is_some() {
                return Err(unexpected("name"));
            }
            if n.value.is_some() {
                return Err(unexpected("value"));
            }
            let args = n.args.as_deref().ok_or_else(|| missing("args"))?;
            let expected = if un.is_some() { 1 } else { 2 };
            if args.len() != expected {
                return Err(Error::WrongArity {
                    path: format!("{np}.args"),
                    op: op.to_string(),
                    expected,
                    found: args.len(),
                });
            }
            match (un, bin, args) {
                (Some(u), _, &[x]) => Ok(Node::Unary(u, arg(0, x)?)),
                (None, Some(b), &[x, y]) => {
                    let (x, y) = (arg(0, x)?, arg(1, y)?);
                    if b == BinOp::ConstPow && !matches!(cx.graph.get(y), Some(Node::Const(_))) {
                        return Err(Error::ConstPowExponent {
                            path: format!("{np}.args[1]"),
                        });
                    }
                    Ok(Node::Binary(b, x, y))
                }
                _ => Err(Error::Internal {
                    path: np.to_string(),
                    message: "arity".into(),
                }),
            }
        }
    }
}
