//! The boundary: serde types that mirror `docs/graph-format.schema.json` and nothing else,
//! and their validation into the IR ([`crate::ir`]). This is the only module that knows serde.
//!
//! A node is read as one struct with the optional fields of every kind of node (`args`,
//! `name`, `value`); which of them an op needs is checked here, against the table of
//! graph-format.md, so that every mistake gets a named [`Error`] and a JSON path rather than
//! serde's "data did not match any variant".

use std::collections::{BTreeMap, HashMap};

use serde::Deserialize;
use sha2::{Digest, Sha256};

use crate::error::{f64Display, Error};
use crate::ir::{
    BinOp, Const, Constraint, Function, Generator, Graph, Id, InputDecl, InputId, InputRole, Model,
    Node, Op, Output, ParamDecl, ParamId, ParamKind, ParamRole, Role, ZeroProof,
};

/// The one version of the format this reader knows.
pub const VERSION: u64 = 2;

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
    options: RawOptions,
    #[serde(default)]
    spec: Option<String>,
    generator: Obj<RawGenerator>,
    inputs: Vec<Obj<RawInput>>,
    parameters: Vec<Obj<RawParam>>,
    #[serde(default)]
    rig: Option<Obj<RawRig>>,
    functions: Vec<Obj<RawFunction>>,
}

/// `rig`: the hardware the firmware runs on (graph-format.md, "Rig").
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawRig {
    what: String,
    supply: f64,
    rate_hz: f64,
    counts_per_rev: Vec<u32>,
    per_rev: Vec<f64>,
    max_rate: Vec<f64>,
    #[serde(default)]
    dead_zone: Option<f64>,
}

/// The rig, checked: one entry per configuration coordinate (the inputs of role `q`), every
/// number finite and positive, a dead zone in [0, supply).
fn validate_rig(raw: RawRig, n_q: usize) -> Result<crate::ir::Rig, Error> {
    let bad = |field: &str, message: String| Error::Schema {
        path: format!("rig.{field}"),
        message,
    };
    for (field, len) in [
        ("counts_per_rev", raw.counts_per_rev.len()),
        ("per_rev", raw.per_rev.len()),
        ("max_rate", raw.max_rate.len()),
    ] {
        if len != n_q {
            return Err(bad(
                field,
                format!("{len} entries for {n_q} configuration coordinates (inputs of role q)"),
            ));
        }
    }
    let positive = |field: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(bad(field, format!("must be finite and > 0, got {v}")))
        }
    };
    positive("supply", raw.supply)?;
    positive("rate_hz", raw.rate_hz)?;
    for &v in raw.per_rev.iter().chain(&raw.max_rate) {
        positive("per_rev/max_rate", v)?;
    }
    if raw.counts_per_rev.contains(&0) {
        return Err(bad("counts_per_rev", "a count of 0".into()));
    }
    if let Some(dz) = raw.dead_zone {
        if !(dz.is_finite() && (0.0..raw.supply).contains(&dz)) {
            return Err(bad(
                "dead_zone",
                format!("must be in [0, supply), got {dz}"),
            ));
        }
    }
    Ok(crate::ir::Rig {
        what: raw.what,
        supply: raw.supply,
        rate_hz: raw.rate_hz,
        counts_per_rev: raw.counts_per_rev,
        per_rev: raw.per_rev,
        max_rate: raw.max_rate,
        dead_zone: raw.dead_zone,
    })
}

/// `options`: an object of strings, read in order and with any repeated key, so that a
/// repeated key is refused by name instead of silently replaced.
#[derive(Debug)]
struct RawOptions(Vec<(String, String)>);

impl<'de> Deserialize<'de> for RawOptions {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = RawOptions;
            fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.write_str("an object of strings")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<RawOptions, A::Error> {
                let mut v = Vec::new();
                while let Some(entry) = map.next_entry::<String, String>()? {
                    v.push(entry);
                }
                Ok(RawOptions(v))
            }
        }
        d.deserialize_map(V)
    }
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
    #[serde(default)]
    symbol: Option<String>,
    unit: String,
    doc: String,
    domain: [f64; 2],
    #[serde(default)]
    role: Option<RawInputRole>,
    #[serde(default)]
    guarded: bool,
}

// The names are those of `interface::role` (a unit test checks that they agree).
#[derive(Deserialize, Debug, Clone, Copy)]
enum RawInputRole {
    #[serde(rename = "q")]
    Q,
    #[serde(rename = "q_dot")]
    QDot,
    #[serde(rename = "zeta")]
    Zeta,
    #[serde(rename = "d")]
    D,
}

#[derive(Deserialize, Debug, Clone, Copy)]
enum RawParamRole {
    #[serde(rename = "integral")]
    Integral,
    #[serde(rename = "swingup")]
    SwingUp,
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
    #[serde(default)]
    role: Option<RawParamRole>,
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

#[derive(Deserialize, Debug, Clone, Copy)]
enum RawZeroProof {
    #[serde(rename = "structural")]
    Structural,
    #[serde(rename = "sympy")]
    Sympy,
    #[serde(rename = "sympy_defaults")]
    SympyAtDefaults,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawFunction {
    name: String,
    doc: String,
    equation: String,
    role: RawRole,
    #[serde(default)]
    identically_zero: Option<RawZeroProof>,
    #[serde(default)]
    covers: Option<BTreeMap<String, String>>,
    #[serde(default)]
    sha256: Option<String>,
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
    #[serde(default)]
    unit: Option<String>,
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
pub(crate) const RESERVED_FUNCTION_NAMES: &[&str] = &[
    "new",
    "params",
    "set_params",
    "default",
    crate::interface::LAW_STEP,
    crate::interface::LAW_DIAG,
];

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
        Some(v) if v.as_u64() == Some(VERSION) => {}
        Some(serde_json::Value::Number(n)) if n.is_u64() || n.is_i64() => {
            return Err(Error::UnknownVersion {
                path: "version".into(),
                found: n.to_string(),
            })
        }
        Some(v) => {
            return Err(Error::VersionNotInteger {
                path: "version".into(),
                found: match v {
                    serde_json::Value::String(s) => format!("the string {s:?}"),
                    v => v.to_string(),
                },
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

    let mut options = BTreeMap::new();
    for (k, v) in &raw.options.0 {
        let path = format!("options.{k}");
        if options.insert(k.clone(), v.clone()).is_some() {
            return Err(Error::DuplicateName {
                first: path.clone(),
                path,
                name: k.clone(),
            });
        }
    }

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
        let [lo, hi] = inp.domain;
        if lo > hi {
            return Err(Error::EmptyDomain {
                path: format!("inputs[{i}].domain"),
                name: inp.name.clone(),
                lo: f64Display(lo),
                hi: f64Display(hi),
            });
        }
        inputs.push(InputDecl {
            name: inp.name.clone(),
            symbol: inp.symbol.clone(),
            unit: inp.unit.clone(),
            doc: inp.doc.clone(),
            domain: inp.domain,
            role: inp.role.map(|r| match r {
                RawInputRole::Q => InputRole::Q,
                RawInputRole::QDot => InputRole::QDot,
                RawInputRole::Zeta => InputRole::Zeta,
                RawInputRole::D => InputRole::D,
            }),
            guarded: inp.guarded,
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
            role: p.role.map(|r| match r {
                RawParamRole::Integral => ParamRole::Integral,
                RawParamRole::SwingUp => ParamRole::SwingUp,
            }),
        });
    }
    // From here on every input and parameter position fits an id.
    u32::try_from(inputs.len().max(params.len())).map_err(|_| Error::TooLarge {
        path: ".".into(),
        len: inputs.len().max(params.len()),
    })?;
    let input_index: HashMap<&str, InputId> = raw
        .inputs
        .iter()
        .enumerate()
        .map(|(i, inp)| (inp.name.as_str(), InputId::new(i)))
        .collect();
    let param_index: HashMap<&str, ParamId> = raw
        .parameters
        .iter()
        .enumerate()
        .map(|(i, p)| (p.name.as_str(), ParamId::new(i)))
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
    // A proof record's `covers` names functions of this file, the residual itself among them.
    for (fi, f) in raw.functions.iter().enumerate() {
        let Some(covers) = &f.0.covers else { continue };
        let path = format!("functions[{fi}].covers");
        if functions[fi].identically_zero.is_none() {
            return Err(Error::Schema {
                path,
                message:
                    "`covers` belongs to a proof record: the function has no `identically_zero`"
                        .into(),
            });
        }
        if !covers.contains_key(&f.0.name) {
            return Err(Error::Schema {
                path,
                message: format!(
                    "a proof record covers its own graph: `{}` is missing",
                    f.0.name
                ),
            });
        }
        let mut resolved = Vec::with_capacity(covers.len());
        for (name, hash) in covers {
            let Some(k) = raw.functions.iter().position(|g| &g.0.name == name) else {
                return Err(Error::Schema {
                    path: format!("{path}.{name}"),
                    message: format!("names no function of this file: `{name}`"),
                });
            };
            resolved.push((crate::ir::FunctionId::new(k), hash.clone()));
        }
        functions[fi].covers = resolved;
    }

    let interface = crate::interface::resolve(&inputs, &params, &functions)?;
    let n_q = inputs
        .iter()
        .filter(|i| i.role == Some(crate::ir::InputRole::Q))
        .count();
    let rig = raw.rig.map(|r| validate_rig(r.0, n_q)).transpose()?;

    Ok(Model {
        name: raw.model,
        options,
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
        interface,
        rig,
        sha256,
    })
}

fn validate_function(
    fi: usize,
    f: &RawFunction,
    input_index: &HashMap<&str, InputId>,
    param_index: &HashMap<&str, ParamId>,
) -> Result<Function, Error> {
    let fp = format!("functions[{fi}]");

    // Declared inputs: known, unique, in the top-level order.
    let mut declared: Vec<InputId> = Vec::with_capacity(f.inputs.len());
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
    // JSON node `i` becomes graph node `i`: `graph.id(i)` is its id once it is pushed.
    let mut graph = Graph::new();
    for (ni, n) in f.nodes.iter().enumerate() {
        let np = format!("{fp}.nodes[{ni}]");
        let cx = NodeCtx {
            len,
            graph: &graph,
            declared: &declared,
            input_index,
            param_index,
        };
        let node = validate_node(&np, ni, n, &cx)?;
        // Its arguments are ids of this graph (`NodeCtx::arg`), and the length fits u32.
        graph.push_trusted(node);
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
        let (Ok(r32), Ok(c32), Ok(_)) = (
            u32::try_from(rows),
            u32::try_from(cols),
            u32::try_from(expected),
        ) else {
            return Err(Error::ShapeMismatch {
                path: format!("{op}.shape"),
                rows,
                cols,
                expected,
                found: o.nodes.len(),
            });
        };
        if rows == 0 || cols == 0 {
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
                .and_then(|i| graph.id(i))
                .ok_or_else(|| Error::OutOfRange {
                    path: format!("{op}.nodes[{k}]"),
                    index: ix,
                    len,
                })?;
            onodes.push(id);
        }
        outputs.push(Output {
            name: o.name.clone(),
            rows: r32,
            cols: c32,
            nodes: onodes,
            unit: o.unit.clone(),
        });
    }

    let role = match f.role {
        RawRole::Model => Role::Model,
        RawRole::Control => Role::Control,
        RawRole::Residual => Role::Residual,
        RawRole::Check => Role::Check,
    };
    let identically_zero = f.identically_zero.map(|p| match p {
        RawZeroProof::Structural => ZeroProof::Structural,
        RawZeroProof::Sympy => ZeroProof::Sympy,
        RawZeroProof::SympyAtDefaults => ZeroProof::SympyAtDefaults,
    });
    if let (Some(proof), false) = (identically_zero, role == Role::Residual) {
        return Err(Error::ZeroProofRole {
            path: format!("{fp}.identically_zero"),
            function: f.name.clone(),
            proof: proof.name(),
            role: role.name(),
        });
    }

    Ok(Function {
        name: f.name.clone(),
        doc: f.doc.clone(),
        equation: f.equation.clone(),
        role,
        identically_zero,
        covers: Vec::new(),
        sha256: f.sha256.clone(),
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
    /// The nodes before this one.
    graph: &'a Graph,
    declared: &'a [InputId],
    input_index: &'a HashMap<&'a str, InputId>,
    param_index: &'a HashMap<&'a str, ParamId>,
}

impl NodeCtx<'_> {
    /// The id of argument `k`, JSON index `ix`, of a node: an earlier node of the graph.
    fn arg(&self, np: &str, ni: usize, k: usize, ix: u64) -> Result<Id, Error> {
        let path = format!("{np}.args[{k}]");
        match usize::try_from(ix) {
            // The graph holds exactly the nodes before this one.
            Ok(i) => match self.graph.id(i) {
                Some(id) => Ok(id),
                None if i < self.len => Err(Error::ForwardReference {
                    path,
                    index: ix,
                    node: ni,
                }),
                None => Err(Error::OutOfRange {
                    path,
                    index: ix,
                    len: self.len,
                }),
            },
            Err(_) => Err(Error::OutOfRange {
                path,
                index: ix,
                len: self.len,
            }),
        }
    }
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
            let Some(kind) = Op::from_name(op) else {
                return Err(Error::UnknownOp {
                    path: format!("{np}.op"),
                    op: op.to_string(),
                });
            };
            if n.name.is_some() {
                return Err(unexpected("name"));
            }
            if n.value.is_some() {
                return Err(unexpected("value"));
            }
            let args = n.args.as_deref().ok_or_else(|| missing("args"))?;
            match (kind, args) {
                (Op::Unary(u), &[x]) => Ok(Node::Unary(u, cx.arg(np, ni, 0, x)?)),
                (Op::Binary(b), &[x, y]) => {
                    let (x, y) = (cx.arg(np, ni, 0, x)?, cx.arg(np, ni, 1, y)?);
                    if b == BinOp::ConstPow && !matches!(cx.graph.get(y), Some(Node::Const(_))) {
                        return Err(Error::ConstPowExponent {
                            path: format!("{np}.args[1]"),
                        });
                    }
                    Ok(Node::Binary(b, x, y))
                }
                (kind, _) => Err(Error::WrongArity {
                    path: format!("{np}.args"),
                    op: op.to_string(),
                    expected: kind.arity(),
                    found: args.len(),
                }),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{RawInputRole, RawParamRole};
    use crate::ir::{InputRole, ParamRole};

    /// The serde names of the roles are the names of `interface::role`.
    #[test]
    fn role_names_agree_with_the_interface_module() {
        for (raw, role) in [
            (RawInputRole::Q, InputRole::Q),
            (RawInputRole::QDot, InputRole::QDot),
            (RawInputRole::Zeta, InputRole::Zeta),
            (RawInputRole::D, InputRole::D),
        ] {
            let json = format!("\"{}\"", role.name());
            let back: RawInputRole = serde_json::from_str(&json).unwrap();
            assert_eq!(format!("{back:?}"), format!("{raw:?}"));
        }
        let json = format!("\"{}\"", ParamRole::Integral.name());
        let back: RawParamRole = serde_json::from_str(&json).unwrap();
        assert!(matches!(back, RawParamRole::Integral));
        assert_eq!(InputRole::ALL.len(), 4);
    }
}
