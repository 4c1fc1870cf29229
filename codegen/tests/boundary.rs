//! The boundary: every kind of bad file gives its named error, with the JSON path.

use idapbc_codegen::{parse, Error};
use serde_json::{json, Value};

const TINY: &str = include_str!("fixtures/tiny.json");

fn tiny() -> Value {
    serde_json::from_str(TINY).unwrap()
}

fn parse_value(v: &Value) -> Result<idapbc_codegen::Model, Error> {
    parse(serde_json::to_string(v).unwrap().as_bytes())
}

/// Mutates tiny.json, parses it, and returns the error (which must name `path`).
fn err(path: &str, f: impl FnOnce(&mut Value)) -> Error {
    let mut v = tiny();
    f(&mut v);
    let e = parse_value(&v).expect_err("the mutated file must be refused");
    assert_eq!(e.path(), path, "{e}");
    assert!(e.to_string().starts_with(path), "{e}");
    e
}

#[test]
fn tiny_fixture_parses() {
    let m = parse(TINY.as_bytes()).unwrap();
    assert_eq!(m.name, "tiny");
    assert_eq!(m.functions.len(), 5);
    assert_eq!(m.params.len(), 3);
    assert_eq!(m.sha256.len(), 64);
    assert_eq!(m.function("M").unwrap().json_nodes, 16);
}

#[test]
fn unknown_format() {
    let e = err("format", |v| v["format"] = json!("other-graph"));
    assert!(matches!(e, Error::UnknownFormat { found, .. } if found == "other-graph"));
}

#[test]
fn unknown_version_is_checked_before_the_schema() {
    let e = err("version", |v| {
        v["version"] = json!(2);
        v["new_field_of_version_2"] = json!(true);
    });
    assert!(matches!(e, Error::UnknownVersion { found, .. } if found == "2"));
    let e = err("version", |v| v["version"] = json!(1.5));
    assert!(matches!(e, Error::UnknownVersion { .. }));
}

#[test]
fn unknown_op() {
    let e = err("functions[0].nodes[2].op", |v| {
        v["functions"][0]["nodes"][2]["op"] = json!("cosine")
    });
    assert!(matches!(e, Error::UnknownOp { op, .. } if op == "cosine"));
}

#[test]
fn wrong_arity() {
    let e = err("functions[0].nodes[3].args", |v| {
        v["functions"][0]["nodes"][3]["args"] = json!([1])
    });
    assert!(matches!(
        e,
        Error::WrongArity {
            expected: 2,
            found: 1,
            ..
        }
    ));
    let e = err("functions[0].nodes[2].args", |v| {
        v["functions"][0]["nodes"][2]["args"] = json!([0, 1])
    });
    assert!(matches!(
        e,
        Error::WrongArity {
            expected: 1,
            found: 2,
            ..
        }
    ));
}

#[test]
fn forward_reference() {
    let e = err("functions[0].nodes[3].args[1]", |v| {
        v["functions"][0]["nodes"][3]["args"] = json!([1, 5])
    });
    assert!(matches!(
        e,
        Error::ForwardReference {
            index: 5,
            node: 3,
            ..
        }
    ));
    // A node referring to itself is a forward reference too.
    let e = err("functions[0].nodes[3].args[0]", |v| {
        v["functions"][0]["nodes"][3]["args"] = json!([3, 2])
    });
    assert!(matches!(e, Error::ForwardReference { index: 3, .. }));
}

#[test]
fn out_of_range_reference() {
    let e = err("functions[3].nodes[17].args[1]", |v| {
        let nodes = v["functions"][3]["nodes"].as_array_mut().unwrap();
        while nodes.len() < 18 {
            nodes.push(json!({ "op": "const", "value": 1.0 }));
        }
        nodes[17] = json!({ "op": "add", "args": [0, 1000] });
    });
    assert!(matches!(
        e,
        Error::OutOfRange {
            index: 1000,
            len: 18,
            ..
        }
    ));
    let e = err("functions[0].outputs[0].nodes[0]", |v| {
        v["functions"][0]["outputs"][0]["nodes"] = json!([8])
    });
    assert!(matches!(
        e,
        Error::OutOfRange {
            index: 8,
            len: 8,
            ..
        }
    ));
}

#[test]
fn duplicate_names() {
    let e = err("functions[1].name", |v| {
        v["functions"][1]["name"] = json!("scale")
    });
    assert!(matches!(e, Error::DuplicateName { name, first, .. }
        if name == "scale" && first == "functions[0].name"));
    // Inputs and parameters share one name space.
    let e = err("parameters[0].name", |v| {
        v["parameters"][0]["name"] = json!("x")
    });
    assert!(matches!(e, Error::DuplicateName { first, .. } if first == "inputs[0].name"));
    let e = err("functions[3].outputs[1].name", |v| {
        v["functions"][3]["outputs"][1]["name"] = json!("a")
    });
    assert!(matches!(e, Error::DuplicateName { .. }));
    let e = err("functions[1].inputs[1]", |v| {
        v["functions"][1]["inputs"] = json!(["x", "x"])
    });
    assert!(matches!(e, Error::DuplicateName { .. }));
}

#[test]
fn non_finite_constant() {
    // JSON has no NaN or infinity; a number too large for an f64 is the way to write one.
    let text = TINY.replacen("\"value\": 1.0", "\"value\": 1e999", 1);
    let e = parse(text.as_bytes()).unwrap_err();
    assert!(matches!(e, Error::NonFiniteConstant { .. }), "{e}");
    assert_eq!(e.path(), "functions[0].nodes[4].value");
    let text = TINY.replacen("\"default\": 5.0", "\"default\": -1e400", 1);
    let e = parse(text.as_bytes()).unwrap_err();
    assert!(matches!(e, Error::NonFiniteConstant { .. }), "{e}");
    assert_eq!(e.path(), "parameters[0].default");
}

#[test]
fn output_shape_mismatch() {
    let e = err("functions[0].outputs[0].nodes", |v| {
        v["functions"][0]["outputs"][0]["shape"] = json!([2, 1])
    });
    assert!(matches!(
        e,
        Error::ShapeMismatch {
            rows: 2,
            cols: 1,
            expected: 2,
            found: 1,
            ..
        }
    ));
    let e = err("functions[0].outputs[0].shape", |v| {
        v["functions"][0]["outputs"][0]["shape"] = json!([0, 1])
    });
    assert!(matches!(e, Error::ShapeMismatch { .. }));
    let e = err("functions[0].outputs[0].shape", |v| {
        v["functions"][0]["outputs"][0]["shape"] = json!([4294967296u64, 4294967296u64])
    });
    assert!(matches!(e, Error::ShapeMismatch { .. }));
}

#[test]
fn unknown_and_undeclared_names() {
    let e = err("functions[0].nodes[0].name", |v| {
        v["functions"][0]["nodes"][0]["name"] = json!("y")
    });
    assert!(matches!(e, Error::UnknownName { kind: "input", .. }));
    let e = err("functions[0].nodes[1].name", |v| {
        v["functions"][0]["nodes"][1]["name"] = json!("q")
    });
    assert!(matches!(
        e,
        Error::UnknownName {
            kind: "parameter",
            ..
        }
    ));
    // `x` exists, but `scale` declares only `theta`.
    let e = err("functions[0].nodes[0].name", |v| {
        v["functions"][0]["nodes"][0]["name"] = json!("x")
    });
    assert!(matches!(e, Error::UndeclaredInput { .. }));
    let e = err("functions[1].inputs[0]", |v| {
        v["functions"][1]["inputs"] = json!(["y", "theta"])
    });
    assert!(matches!(e, Error::UnknownName { kind: "input", .. }));
    let e = err("functions[1].inputs[1]", |v| {
        v["functions"][1]["inputs"] = json!(["theta", "x"])
    });
    assert!(matches!(e, Error::InputOrder { .. }));
}

#[test]
fn invalid_names() {
    for bad in ["fn", "1abc", "a-b", "", "_", "self", "é"] {
        let e = err("functions[0].name", |v| {
            v["functions"][0]["name"] = json!(bad)
        });
        assert!(matches!(e, Error::InvalidName { .. }), "{bad}: {e}");
    }
    for reserved in ["new", "params", "set_params", "default"] {
        let e = err("functions[0].name", |v| {
            v["functions"][0]["name"] = json!(reserved)
        });
        assert!(matches!(e, Error::InvalidName { .. }));
    }
    let e = err("parameters[1].name", |v| {
        v["parameters"][1]["name"] = json!("type")
    });
    assert!(matches!(e, Error::InvalidName { .. }));
    let e = err("functions[3].outputs[0].name", |v| {
        v["functions"][3]["outputs"][0]["name"] = json!("a b")
    });
    assert!(matches!(e, Error::InvalidName { .. }));
}

#[test]
fn node_fields_by_op() {
    let e = err("functions[0].nodes[4]", |v| {
        v["functions"][0]["nodes"][4] = json!({ "op": "const" })
    });
    assert!(matches!(e, Error::MissingField { field: "value", .. }));
    let e = err("functions[0].nodes[4].args", |v| {
        v["functions"][0]["nodes"][4] = json!({ "op": "const", "value": 1.0, "args": [0] })
    });
    assert!(matches!(e, Error::UnexpectedField { field: "args", .. }));
    let e = err("functions[0].nodes[2]", |v| {
        v["functions"][0]["nodes"][2] = json!({ "op": "cos" })
    });
    assert!(matches!(e, Error::MissingField { field: "args", .. }));
    let e = err("functions[0].nodes[2].name", |v| {
        v["functions"][0]["nodes"][2] = json!({ "op": "cos", "args": [0], "name": "x" })
    });
    assert!(matches!(e, Error::UnexpectedField { field: "name", .. }));
    let e = err("functions[0].nodes[0]", |v| {
        v["functions"][0]["nodes"][0] = json!({ "op": "input" })
    });
    assert!(matches!(e, Error::MissingField { field: "name", .. }));
}

#[test]
fn constpow_needs_a_const_exponent() {
    let e = err("functions[2].nodes[14].args[1]", |v| {
        v["functions"][2]["nodes"][14]["args"] = json!([3, 2])
    });
    assert!(matches!(e, Error::ConstPowExponent { .. }));
}

#[test]
fn schema_errors_carry_paths() {
    let e = err("functions[0].nodes[3].args[1]", |v| {
        v["functions"][0]["nodes"][3]["args"] = json!([1, -2])
    });
    assert!(matches!(e, Error::Schema { .. }), "{e}");
    let e = err("functions[0].nodes[3].colour", |v| {
        v["functions"][0]["nodes"][3]["colour"] = json!("red")
    });
    assert!(matches!(e, Error::Schema { .. }), "{e}");
    let e = err("functions[0].role", |v| {
        v["functions"][0]["role"] = json!("other")
    });
    assert!(matches!(e, Error::Schema { .. }), "{e}");
    let e = err("functions[0].outputs", |v| {
        v["functions"][0]["outputs"] = json!([])
    });
    assert!(matches!(e, Error::Schema { .. }), "{e}");
}

#[test]
fn syntax_errors() {
    let e = parse(&TINY.as_bytes()[..TINY.len() / 2]).unwrap_err();
    assert!(matches!(e, Error::Syntax { .. }), "{e}");
    let e = parse(b"{\"format\": \"idapbc-graph\", \"version\": 1} trailing").unwrap_err();
    assert!(
        matches!(e, Error::Syntax { .. } | Error::Schema { .. }),
        "{e}"
    );
    let e = parse(b"").unwrap_err();
    assert!(matches!(e, Error::Syntax { .. }), "{e}");
    let e = parse(b"[1, 2]").unwrap_err();
    assert!(matches!(e, Error::Schema { .. }), "{e}");
}

#[test]
fn constants_parse_exactly() {
    // Shortest round-trip decimals (Python's repr) must come back as the same f64.
    for v in [
        0.1f64,
        1.0 / 3.0,
        2.0887e-05,
        5e-324,
        1.7976931348623157e308,
        -0.0,
    ] {
        let text = TINY.replacen("\"value\": 1.0", &format!("\"value\": {v:?}"), 1);
        let m = parse(text.as_bytes()).unwrap();
        let f = m.function("scale").unwrap();
        let got = match f.graph.nodes()[4] {
            idapbc_codegen::Node::Const(c) => c.value(),
            _ => panic!("node 4 is a const"),
        };
        assert_eq!(got.to_bits(), v.to_bits(), "{v:?}");
    }
}

#[test]
fn the_real_model_parses() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../controller/model/uips.json");
    let bytes = std::fs::read(path).unwrap();
    let m = parse(&bytes).unwrap();
    assert_eq!(m.name, "uips");
    assert!(m.function("iida_step").is_some());
}
