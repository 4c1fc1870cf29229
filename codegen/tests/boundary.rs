//! The boundary: every kind of bad file gives its named error, with the JSON path.

use idapbc_codegen::interface::{self, LawArg};
use idapbc_codegen::ir::{InputRole, ParamRole};
use idapbc_codegen::{parse, Error, Node};
use serde_json::{json, Value};

const TINY: &str = include_str!("fixtures/tiny.json");
const INTERFACE: &str = include_str!("fixtures/interface.json");

fn tiny() -> Value {
    serde_json::from_str(TINY).unwrap()
}

fn model_bytes(name: &str) -> Vec<u8> {
    let path = format!(
        "{}/../controller/model/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read(path).unwrap()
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
    assert_eq!(
        m.options.get("convention").map(String::as_str),
        Some("paper")
    );
    // A generic graph: no roles, so no standard interface.
    assert!(m.inputs.iter().all(|i| i.role.is_none() && !i.guarded));
    assert!(m.interface.is_none());
}

#[test]
fn unknown_format() {
    let e = err("format", |v| v["format"] = json!("other-graph"));
    assert!(matches!(e, Error::UnknownFormat { found, .. } if found == "other-graph"));
}

#[test]
fn unknown_version_is_checked_before_the_schema() {
    let e = err("version", |v| {
        v["version"] = json!(3);
        v["new_field_of_version_3"] = json!(true);
    });
    assert!(matches!(e, Error::UnknownVersion { found, .. } if found == "3"));
    let e = err("version", |v| v["version"] = json!(-1));
    assert!(matches!(e, Error::UnknownVersion { found, .. } if found == "-1"));
}

#[test]
fn a_version_that_is_not_an_integer_says_it_must_be_the_integer_2() {
    for (value, found) in [
        (json!("2"), "the string \"2\""),
        (json!(2.0), "2.0"),
        (json!(1.5), "1.5"),
        (json!([2]), "[2]"),
    ] {
        let e = err("version", |v| v["version"] = value.clone());
        assert_eq!(
            e.to_string(),
            format!("version: the version must be the integer 2, not {found}"),
            "{value}"
        );
        assert!(matches!(e, Error::VersionNotInteger { .. }), "{value}");
    }
}

#[test]
fn version_1_is_refused() {
    // A v1 file as v1 wrote it: `convention`, no `options`, no roles.
    let e = err("version", |v| {
        v["version"] = json!(1);
        let o = v.as_object_mut().unwrap();
        o.remove("options");
        o.insert("convention".into(), json!("paper"));
    });
    assert!(
        matches!(e, Error::UnknownVersion { ref found, .. } if found == "1"),
        "{e}"
    );
    assert!(e.to_string().contains("knows only version 2"), "{e}");
    // Whatever else the file holds.
    let text = TINY.replacen("\"version\": 2", "\"version\": 1", 1);
    assert!(matches!(
        parse(text.as_bytes()),
        Err(Error::UnknownVersion { .. })
    ));
}

#[test]
fn options_are_an_object_of_strings() {
    let e = err(".", |v| {
        v.as_object_mut().unwrap().remove("options");
    });
    assert!(
        matches!(e, Error::Schema { ref message, .. } if message.contains("options")),
        "{e}"
    );
    let e = err("options.convention", |v| {
        v["options"]["convention"] = json!(1)
    });
    assert!(matches!(e, Error::Schema { .. }), "{e}");
    let e = err("options", |v| v["options"] = json!(["paper"]));
    assert!(matches!(e, Error::Schema { .. }), "{e}");
    // v1's top-level `convention` is gone.
    let e = err("convention", |v| v["convention"] = json!("paper"));
    assert!(matches!(e, Error::Schema { .. }), "{e}");
    // An empty object is fine, and a repeated key is refused by name (JSON does not forbid
    // it, serde would keep the last).
    let mut v = tiny();
    v["options"] = json!({});
    assert!(parse_value(&v).unwrap().options.is_empty());
    let text = TINY.replacen(
        "\"options\": { \"convention\": \"paper\" }",
        "\"options\": { \"convention\": \"paper\", \"convention\": \"first-principles\" }",
        1,
    );
    let e = parse(text.as_bytes()).unwrap_err();
    assert!(
        matches!(e, Error::DuplicateName { ref name, .. } if name == "convention"),
        "{e}"
    );
    assert_eq!(e.path(), "options.convention");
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
fn every_real_model_parses_as_version_2() {
    let dir = format!("{}/../controller/model", env!("CARGO_MANIFEST_DIR"));
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "json")
                .then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    assert!(names.iter().any(|n| n == "uips"), "{names:?}");
    for name in &names {
        let name = name.as_str();
        let m = parse(&model_bytes(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(m.name, name);
        // Every input has a role: two q, their two rates, ζ and d; only a q may be guarded.
        let roles: Vec<Option<InputRole>> = m.inputs.iter().map(|i| i.role).collect();
        use InputRole::*;
        assert_eq!(
            roles,
            [
                Some(Q),
                Some(Q),
                Some(QDot),
                Some(QDot),
                Some(Zeta),
                Some(D)
            ],
            "{name}"
        );
        assert!(
            m.inputs.iter().any(|i| i.guarded),
            "{name}: a guarded coordinate"
        );
        assert!(
            m.inputs.iter().all(|i| !i.guarded || i.role == Some(Q)),
            "{name}"
        );
        let q: Vec<&str> = m.inputs[..2].iter().map(|i| i.name.as_str()).collect();
        let q_dot: Vec<&str> = m.inputs[2..4].iter().map(|i| i.name.as_str()).collect();
        // c1..c3 are the integral gains.
        let integral: Vec<&str> = m
            .params
            .iter()
            .filter(|p| p.role == Some(ParamRole::Integral))
            .map(|p| p.name.as_str())
            .collect();
        assert_eq!(integral, ["c1", "c2", "c3"], "{name}");
        // Units of outputs are read.
        let step = m.function(interface::STEP).unwrap();
        assert_eq!(step.outputs[0].name, "v");
        assert_eq!(step.outputs[0].unit.as_deref(), Some("V"), "{name}");
        assert_eq!(step.outputs[3].unit, None, "{name}: H_d has no unit");
        // The new function set.
        for f in [
            "plant",
            "M",
            "V_d",
            interface::DIAG,
            interface::DV_DZETA,
            interface::PREDICTIONS,
            interface::M_D,
            interface::EQUILIBRIUM,
        ] {
            assert!(m.function(f).is_some(), "{name}: no {f}");
        }
        assert!(m.function("Omega_d").is_none());
        let pred = m.function(interface::PREDICTIONS).unwrap();
        let shapes: Vec<(&str, u32, u32)> = pred
            .outputs
            .iter()
            .map(|o| (o.name.as_str(), o.rows, o.cols))
            .collect();
        assert_eq!(
            shapes,
            [
                ("x_ida", 4, 1),
                ("x_iida", 4, 1),
                ("zeta_star", 1, 1),
                ("u_star", 1, 1),
                ("v_star", 1, 1)
            ]
        );
        let rk = m.function("res_kinetic").unwrap();
        assert_eq!((rk.outputs[0].rows, rk.outputs[0].cols), (3, 1));
        let rk_inputs: Vec<&str> = rk
            .inputs
            .iter()
            .map(|&i| m.input(i).name.as_str())
            .collect();
        assert_eq!(rk_inputs, q, "{name}: res_kinetic takes the q inputs only");
        // The resolved interface.
        let ifc = m.interface.as_ref().unwrap();
        let state: Vec<&str> = ifc.state().map(|i| m.input(i).name.as_str()).collect();
        let mut expect = q.clone();
        expect.extend(q_dot.iter().copied());
        assert_eq!(state, expect, "{name}");
        assert_eq!(m.input(ifc.zeta).name, "zeta");
        assert_eq!(ifc.d.map(|d| m.input(d).name.as_str()), Some("d"));
        let laws: Vec<&str> = ifc.laws.iter().map(|l| l.method).collect();
        assert_eq!(laws, [interface::LAW_STEP, interface::LAW_DIAG]);
        for law in &ifc.laws {
            let f = m.function(law.function).unwrap();
            assert_eq!(law.args.len(), f.inputs.len());
            for (a, &g) in law.args.iter().zip(&f.inputs) {
                match a {
                    LawArg::State(s) => assert_eq!(*s, g),
                    LawArg::Zeta => assert_eq!(g, ifc.zeta),
                }
            }
        }
    }
}

#[test]
fn typed_ids_come_from_the_model_and_name_its_declarations() {
    let m = parse(INTERFACE.as_bytes()).unwrap();
    let ids: Vec<_> = m.input_ids().map(|(id, _)| id).collect();
    assert_eq!(ids.len(), m.inputs.len());
    for (k, (id, d)) in m.input_ids().enumerate() {
        assert_eq!(id.index(), k);
        assert_eq!(m.input_id(&d.name), Some(id));
        assert_eq!(m.input(id), d);
    }
    for (k, (id, d)) in m.param_ids().enumerate() {
        assert_eq!(id.index(), k);
        assert_eq!(m.param_id(&d.name), Some(id));
        assert_eq!(m.param(id).name, d.name);
    }
    assert_eq!(m.input_id("nope"), None);
    assert_eq!(m.param_id("theta"), None, "inputs are not parameters");
    // Each function's `inputs` and its `input` / `param` nodes use those ids.
    let f = m.function("iida_step").unwrap();
    let names: Vec<&str> = f.inputs.iter().map(|&i| m.input(i).name.as_str()).collect();
    assert_eq!(names, ["theta", "x_dot", "theta_dot", "z"]);
    let theta = m.input_id("theta").unwrap();
    assert_eq!(f.graph.nodes()[0], Node::Input(theta));
    assert_eq!(f.input_position(theta), Some(0));
    assert_eq!(f.input_position(m.input_id("x").unwrap()), None);
    let k = m.param_id("k").unwrap();
    assert_eq!(f.graph.nodes()[4], Node::Param(k));
    assert_eq!(k.to_string(), "param0");
}

/// Mutates interface.json, parses it, and returns the error (which must name `path`).
fn ierr(path: &str, f: impl FnOnce(&mut Value)) -> Error {
    let mut v: Value = serde_json::from_str(INTERFACE).unwrap();
    f(&mut v);
    let e = parse_value(&v).expect_err("the mutated file must be refused");
    assert_eq!(e.path(), path, "{e}");
    assert!(e.to_string().starts_with(path), "{e}");
    e
}

#[test]
fn the_interface_fixture_resolves() {
    let m = parse(INTERFACE.as_bytes()).unwrap();
    let ifc = m.interface.as_ref().unwrap();
    let name = |i| m.input(i).name.as_str();
    assert_eq!(
        ifc.state().map(name).collect::<Vec<_>>(),
        ["x", "theta", "x_dot", "theta_dot"]
    );
    assert_eq!(ifc.state_len(), 4);
    assert_eq!(name(ifc.zeta), "z");
    let gains: Vec<&str> = ifc
        .integral
        .iter()
        .map(|&p| m.param(p).name.as_str())
        .collect();
    assert_eq!(gains, ["c1", "c2"]);
    let step = ifc.law(interface::STEP).unwrap();
    assert_eq!(
        step.args,
        [
            LawArg::State(m.input_id("theta").unwrap()),
            LawArg::State(m.input_id("x_dot").unwrap()),
            LawArg::State(m.input_id("theta_dot").unwrap()),
            LawArg::Zeta
        ]
    );
    assert!(ifc.law("predictions").is_none());
    assert_eq!(m.options.len(), 2);
}

#[test]
fn roles_go_on_every_input_or_on_none() {
    let e = ierr("inputs[2]", |v| {
        v["inputs"][2].as_object_mut().unwrap().remove("role");
    });
    assert!(
        matches!(e, Error::MixedRoles { ref name, ref first, .. }
        if name == "x_dot" && first == "inputs[0].role"),
        "{e}"
    );
    // Without any role the model is a generic graph, if nothing else needs the roles.
    let mut v: Value = serde_json::from_str(INTERFACE).unwrap();
    for i in v["inputs"].as_array_mut().unwrap() {
        let o = i.as_object_mut().unwrap();
        o.remove("role");
        o.remove("guarded");
    }
    for p in v["parameters"].as_array_mut().unwrap() {
        p.as_object_mut().unwrap().remove("role");
    }
    assert!(parse_value(&v).unwrap().interface.is_none());
    // An unknown role is a schema error.
    let e = ierr("inputs[0].role", |v| v["inputs"][0]["role"] = json!("p"));
    assert!(matches!(e, Error::Schema { .. }), "{e}");
    let e = ierr("parameters[1].role", |v| {
        v["parameters"][1]["role"] = json!("gain")
    });
    assert!(matches!(e, Error::Schema { .. }), "{e}");
    let e = ierr("inputs[1].guarded", |v| {
        v["inputs"][1]["guarded"] = json!("yes")
    });
    assert!(matches!(e, Error::Schema { .. }), "{e}");
}

#[test]
fn role_counts_are_checked() {
    // No q at all.
    let e = ierr("inputs", |v| {
        for i in 0..4 {
            v["inputs"][i]["role"] = json!("q_dot");
            v["inputs"][i].as_object_mut().unwrap().remove("guarded");
        }
    });
    assert!(
        matches!(
            e,
            Error::RoleCount {
                role: "q",
                found: 0,
                ..
            }
        ),
        "{e}"
    );
    // Three q, one q_dot: too few q_dot.
    let e = ierr("inputs", |v| v["inputs"][2]["role"] = json!("q"));
    assert!(
        matches!(e, Error::RoleCount { role: "q_dot", found: 1, ref expected, .. }
        if expected.starts_with("3")),
        "{e}"
    );
    // One q, three q_dot: the second q_dot is the first one too many.
    let e = ierr("inputs[2].role", |v| {
        v["inputs"][1]["role"] = json!("q_dot");
        v["inputs"][1].as_object_mut().unwrap().remove("guarded");
        v["inputs"][3].as_object_mut().unwrap().remove("guarded");
    });
    assert!(
        matches!(
            e,
            Error::RoleCount {
                role: "q_dot",
                found: 3,
                ..
            }
        ),
        "{e}"
    );
    // No zeta; two zeta.
    let e = ierr("inputs", |v| v["inputs"][4]["role"] = json!("d"));
    assert!(
        matches!(
            e,
            Error::RoleCount {
                role: "zeta",
                found: 0,
                ..
            }
        ),
        "{e}"
    );
    let e = ierr("inputs[5].role", |v| v["inputs"][5]["role"] = json!("zeta"));
    assert!(
        matches!(
            e,
            Error::RoleCount {
                role: "zeta",
                found: 2,
                ..
            }
        ),
        "{e}"
    );
    // Two d.
    let e = ierr("inputs[6].role", |v| {
        v["inputs"].as_array_mut().unwrap().push(
            json!({ "name": "d2", "unit": "N", "doc": "", "domain": [0.0, 1.0], "role": "d" }),
        );
    });
    assert!(
        matches!(
            e,
            Error::RoleCount {
                role: "d",
                found: 2,
                ..
            }
        ),
        "{e}"
    );
    // No d is fine.
    let mut v: Value = serde_json::from_str(INTERFACE).unwrap();
    v["inputs"].as_array_mut().unwrap().pop();
    v["functions"].as_array_mut().unwrap().pop();
    assert!(parse_value(&v).unwrap().interface.unwrap().d.is_none());
}

#[test]
fn guarded_is_for_state_inputs_only() {
    let e = ierr("inputs[4].guarded", |v| {
        v["inputs"][4]["guarded"] = json!(true)
    });
    assert!(
        matches!(e, Error::GuardedInput { ref name, role: "zeta", .. } if name == "z"),
        "{e}"
    );
    let e = ierr("inputs[5].guarded", |v| {
        v["inputs"][5]["guarded"] = json!(true)
    });
    assert!(matches!(e, Error::GuardedInput { role: "d", .. }), "{e}");
    // Without roles, nothing can be guarded.
    let e = err("inputs[1].guarded", |v| {
        v["inputs"][1]["guarded"] = json!(true)
    });
    assert!(matches!(e, Error::GuardedInput { role: "none", .. }), "{e}");
    // `"guarded": false` is the default, written or not.
    let mut v: Value = serde_json::from_str(INTERFACE).unwrap();
    v["inputs"][4]["guarded"] = json!(false);
    assert!(parse_value(&v).is_ok());
}

#[test]
fn empty_domains_are_refused() {
    let e = ierr("inputs[1].domain", |v| {
        v["inputs"][1]["domain"] = json!([0.5, -0.5])
    });
    assert!(
        matches!(e, Error::EmptyDomain { ref name, .. } if name == "theta"),
        "{e}"
    );
    // A point is a (closed) interval.
    let mut v: Value = serde_json::from_str(INTERFACE).unwrap();
    v["inputs"][1]["domain"] = json!([0.5, 0.5]);
    assert!(parse_value(&v).is_ok());
}

#[test]
fn integral_gains_must_admit_zero_and_need_roles() {
    let e = ierr("parameters[1].role", |v| {
        v["parameters"][1]["constraint"] = json!("positive")
    });
    assert!(
        matches!(e, Error::IntegralGain { ref name, .. } if name == "c1"),
        "{e}"
    );
    let e = err("parameters[2].role", |v| {
        v["parameters"][2]["role"] = json!("integral")
    });
    assert!(
        matches!(e, Error::IntegralGain { ref name, .. } if name == "K_v"),
        "{e}"
    );
}

#[test]
fn a_law_takes_the_state_and_zeta_only() {
    // iida_step reading the disturbance.
    let e = ierr("functions[0].inputs[4]", |v| {
        v["functions"][0]["inputs"] = json!(["theta", "x_dot", "theta_dot", "z", "d"])
    });
    assert!(
        matches!(e, Error::LawInput { function: "iida_step", ref name, role: "d", .. }
        if name == "d"),
        "{e}"
    );
    let e = ierr("functions[1].inputs[1]", |v| {
        v["functions"][1]["inputs"] = json!(["x", "d"]);
        v["functions"][1]["nodes"][1]["name"] = json!("d");
        v["functions"][1]["nodes"][2]["name"] = json!("x");
    });
    assert!(
        matches!(
            e,
            Error::LawInput {
                function: "iida_diag",
                ..
            }
        ),
        "{e}"
    );
    // Any other function may read `d`; and without roles a law function is a function.
    let mut v = tiny();
    v["functions"][0]["name"] = json!("iida_step");
    assert!(parse_value(&v).unwrap().interface.is_none());
}

#[test]
fn law_method_names_are_reserved() {
    for name in [interface::LAW_STEP, interface::LAW_DIAG] {
        let e = err("functions[0].name", |v| {
            v["functions"][0]["name"] = json!(name)
        });
        assert!(matches!(e, Error::InvalidName { .. }), "{e}");
    }
}

#[test]
fn output_units_are_optional_text() {
    let m = parse(INTERFACE.as_bytes()).unwrap();
    let f = m.function("iida_step").unwrap();
    assert_eq!(f.outputs[1].unit.as_deref(), Some("(m/s)/s"));
    assert_eq!(m.function("predictions").unwrap().outputs[0].unit, None);
    let e = ierr("functions[0].outputs[0].unit", |v| {
        v["functions"][0]["outputs"][0]["unit"] = json!(1)
    });
    assert!(matches!(e, Error::Schema { .. }), "{e}");
}

const ZERO_PROOFS: &str = include_str!("fixtures/zero_proofs.json");

#[test]
fn a_residual_may_record_how_the_design_proved_it_identically_zero() {
    use idapbc_codegen::ir::ZeroProof;
    let m = parse(ZERO_PROOFS.as_bytes()).unwrap();
    let proof = |name: &str| m.function(name).unwrap().identically_zero;
    assert_eq!(proof("res_structural"), Some(ZeroProof::Structural));
    assert_eq!(proof("res_sympy"), Some(ZeroProof::Sympy));
    assert_eq!(proof("res_bounded"), None);
    // The proof at the default parameters only (a residual too large for symbolic parameters).
    let mut v: Value = serde_json::from_str(ZERO_PROOFS).unwrap();
    v["functions"][1]["identically_zero"] = json!("sympy_defaults");
    let at = parse_value(&v).unwrap();
    assert_eq!(
        at.function("res_sympy").unwrap().identically_zero,
        Some(ZeroProof::SympyAtDefaults)
    );
    assert_eq!(ZeroProof::SympyAtDefaults.name(), "sympy_defaults");
    // The key survives the passes (the compiled program's functions keep it).
    let p = idapbc_codegen::compile(&m, &idapbc_codegen::CompileOptions::default()).unwrap();
    let kept: Vec<_> = p.optimized.iter().map(|f| f.identically_zero).collect();
    assert_eq!(
        kept,
        [Some(ZeroProof::Structural), Some(ZeroProof::Sympy), None]
    );
}

#[test]
fn identically_zero_is_refused_off_a_residual_and_outside_its_values() {
    let e = err("functions[3].identically_zero", |v| {
        v["functions"][3]["identically_zero"] = json!("sympy")
    });
    assert!(
        matches!(&e, Error::ZeroProofRole { function, proof: "sympy", role: "check", .. } if function == "pair"),
        "{e}"
    );
    let mut v: Value = serde_json::from_str(ZERO_PROOFS).unwrap();
    v["functions"][1]["identically_zero"] = json!("numeric");
    let e = parse_value(&v).unwrap_err();
    assert!(
        matches!(&e, Error::Schema { path, .. } if path == "functions[1].identically_zero"),
        "{e}"
    );
}

#[test]
fn a_rig_is_read_and_checked_per_configuration_coordinate() {
    // The shipped robot's rig, as its module declares it.
    let m = parse(&model_bytes("nxt")).unwrap();
    let rig = m.rig.as_ref().expect("nxt declares its rig");
    assert_eq!(rig.counts_per_rev, [360, 4096]);
    assert_eq!(rig.supply, 8.0);
    let mut v: Value = serde_json::from_slice(&model_bytes("nxt")).unwrap();
    let bad = |v: &Value, path: &str| {
        let e = parse_value(v).expect_err("a bad rig is refused");
        assert_eq!(e.path(), path, "{e}");
    };
    v["rig"]["counts_per_rev"] = json!([360]);
    bad(&v, "rig.counts_per_rev");
    v["rig"]["counts_per_rev"] = json!([360, 0]);
    bad(&v, "rig.counts_per_rev");
    v["rig"]["counts_per_rev"] = json!([360, 4096]);
    v["rig"]["supply"] = json!(-8.0);
    bad(&v, "rig.supply");
    v["rig"]["supply"] = json!(8.0);
    v["rig"]["dead_zone"] = json!(9.0);
    bad(&v, "rig.dead_zone");
    v["rig"]["dead_zone"] = json!(1.0);
    assert_eq!(parse_value(&v).unwrap().rig.unwrap().dead_zone, Some(1.0));
    v["rig"]["extra"] = json!(1);
    assert!(parse_value(&v).is_err(), "an unknown rig field is refused");
}
