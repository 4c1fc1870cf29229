//! The oracles of the fuzz targets, shared by both (and by nothing else).
//!
//! [`check_bytes`] runs the whole pipeline of `idapbc-codegen` on one input and panics (which
//! libFuzzer reports as a crash) when the pipeline does something it promises not to:
//!
//! * panic anywhere (parse, passes, hoisting, emission, formatting);
//! * refuse an input with an error without a JSON path, or with [`Error::Internal`] (a bug by
//!   definition);
//! * refuse, after a successful parse, to compile or emit (the boundary must have caught
//!   anything the back end cannot handle);
//! * emit code that `syn` does not parse (`emit_file` checks it; we check again);
//! * leave out the standard interface of a model with roles (`STATE`, and `law_step` /
//!   `law_diag` for each law function the model has);
//! * change a value: with the default passes (exact identities), the hoisted program must
//!   evaluate bit for bit like the graph as parsed (NaN equal to NaN), at the parameter
//!   defaults and a few inputs per function.
//!
//! [`graph_json`] turns arbitrary bytes into a (nearly always) valid graph file, so that the
//! structured target spends its time in the passes and the emitter instead of in the parser;
//! one file in three has roles (with `guarded` inputs, integral gains and the law functions),
//! so that the standard interface is emitted too.

use idapbc_codegen::interface;
use idapbc_codegen::ir::{BinOp, UnOp};
use idapbc_codegen::{
    compile, emit_file, eval, eval_program, parse, CompileOptions, EmitOptions, Error, Float,
    Identities, Math, PassOptions,
};
use serde_json::{json, Value};

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// Runs bytes → JSON → IR → passes → hoisting → Rust, and the value check.
pub fn check_bytes(data: &[u8]) {
    let model = match parse(data) {
        Ok(m) => m,
        Err(e) => {
            assert!(!e.path().is_empty(), "an error without a path: {e:?}");
            assert!(!matches!(e, Error::Internal { .. }), "internal error: {e}");
            // Every error displays (and the display starts with its path).
            let shown = e.to_string();
            assert!(shown.starts_with(e.path()), "{shown}");
            return;
        }
    };
    // The default passes always, for the value check (compiling is cheap); one emission per
    // input, in a configuration chosen by the input's length (emission and formatting are
    // most of the cost: three of them per input would cut the executions by three).
    let program = compile(&model, &CompileOptions::default())
        .unwrap_or_else(|e| panic!("a parsed model does not compile: {e}"));
    check_values(&model, &program);
    let configs: [(PassOptions, EmitOptions); 4] = [
        (
            PassOptions::default(),
            EmitOptions {
                float: Float::F64,
                math: Math::Libm,
            },
        ),
        (
            PassOptions::NONE,
            EmitOptions {
                float: Float::F32,
                math: Math::Std,
            },
        ),
        (
            PassOptions {
                identities: Identities::Relaxed,
                ..PassOptions::default()
            },
            EmitOptions {
                float: Float::F32,
                math: Math::Libm,
            },
        ),
        (
            PassOptions::default(),
            EmitOptions {
                float: Float::F64,
                math: Math::Std,
            },
        ),
    ];
    let (passes, emit) = configs[data.len() % configs.len()];
    let program = if passes == PassOptions::default() {
        program
    } else {
        compile(
            &model,
            &CompileOptions {
                passes,
                functions: None,
            },
        )
        .unwrap_or_else(|e| panic!("a parsed model does not compile with {passes:?}: {e}"))
    };
    let code = emit_file(&program, &emit)
        .unwrap_or_else(|e| panic!("a parsed model does not emit ({emit:?}): {e}"));
    // `emit_file` has parsed the tokens with syn before formatting them; parse the formatted
    // text too, on one small input in four (it costs as much as the emission).
    if data.len() <= 16 * 1024 && (data.len() / 4) % 4 == 0 {
        if let Err(e) = syn::parse_file(&code) {
            panic!("emitted code does not parse: {e}");
        }
    }
    // The standard interface, when the model has roles.
    if let Some(ifc) = &model.interface {
        assert!(
            code.contains("pub const STATE: [&str; STATE_LEN]"),
            "a model with roles without STATE"
        );
        for law in &ifc.laws {
            let sig = format!("pub fn {}(", law.method);
            assert!(
                code.contains(&sig),
                "no {} for {}",
                law.method,
                law.function
            );
        }
    } else {
        assert!(!code.contains("pub const STATE:"), "STATE without roles");
    }
}

fn check_values(model: &idapbc_codegen::Model, program: &idapbc_codegen::Program) {
    let params = model.default_params();
    for (k, f) in model.functions.iter().enumerate() {
        // Bounded work per input: skip huge graphs' value check beyond a few points.
        let points: [&dyn Fn(usize, [f64; 2]) -> f64; 4] = [
            &|_, [lo, hi]| 0.5 * (lo + hi),
            &|_, [lo, _]| lo,
            &|_, [_, hi]| hi,
            &|i, _| [0.0, -0.0, 1e300, f64::NAN, -3.5][i % 5],
        ];
        for p in points {
            let inputs: Vec<f64> = f
                .inputs
                .iter()
                .enumerate()
                .map(|(i, &g)| p(i, model.input(g).domain))
                .collect();
            let a = eval(f, &inputs, &params).expect("eval of a parsed function");
            let b = eval_program(program, k, &inputs, &params).expect("eval of the program");
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().flatten().zip(b.iter().flatten()) {
                assert!(
                    same(*x, *y),
                    "function {} changed value: {x:?} -> {y:?} at {inputs:?}",
                    f.name
                );
            }
        }
    }
}

/// Reads bytes as a stream of choices; zeros once exhausted.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn byte(&mut self) -> u8 {
        match self.0.split_first() {
            Some((&b, rest)) => {
                self.0 = rest;
                b
            }
            None => 0,
        }
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            usize::from(self.byte()) % n
        }
    }
    fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
    fn f64(&mut self) -> f64 {
        const NICE: [f64; 14] = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            2.0,
            3.0,
            -2.5,
            1e308,
            -1e308,
            5e-324,
            1e-300,
            core::f64::consts::PI,
            0.1,
        ];
        let k = self.byte();
        if k < 200 {
            NICE[usize::from(k) % NICE.len()]
        } else {
            let mut b = [0u8; 8];
            for x in &mut b {
                *x = self.byte();
            }
            let v = f64::from_le_bytes(b);
            if v.is_finite() {
                v
            } else {
                1.5
            }
        }
    }
}

/// Input names; `zeta` and `state` clash with the arguments of the generated `law_step`, `t1`
/// with the emitter's temporaries.
const INPUTS: [&str; 6] = ["x", "theta", "x_dot", "t1", "zeta", "state"];
const PARAMS: [&str; 5] = ["k", "l", "K_v", "t0", "h0"];

/// A graph file built from `data`: up to 6 inputs, 5 parameters, 3 functions of up to 96
/// nodes each, every op of the table, shapes up to 3×3; one in three with roles (n = 1 or 2
/// coordinates, their rates, ζ and maybe d; some state inputs guarded, some parameters
/// integral gains, the first two functions possibly `iida_step` and `iida_diag`). Valid by
/// construction, except that a final flag byte may apply one of a few mutations (to keep the
/// error paths covered too).
pub fn graph_json(data: &[u8]) -> Vec<u8> {
    let mut b = Bytes(data);
    let with_roles = b.below(3) == 0;
    // With roles: q = the first n inputs, q_dot the next n, then zeta, then maybe d.
    let (n_in, n_q) = if with_roles {
        let n = 1 + b.below(2);
        (2 * n + 1 + b.below(2), n)
    } else {
        (1 + b.below(INPUTS.len()), 0)
    };
    let role_of = |i: usize| match i {
        _ if i < n_q => "q",
        _ if i < 2 * n_q => "q_dot",
        _ if i == 2 * n_q => "zeta",
        _ => "d",
    };
    let n_par = b.below(PARAMS.len() + 1);
    let inputs: Vec<Value> = INPUTS[..n_in]
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let mut v = json!({ "name": n, "unit": "1", "doc": "in", "domain": [-1.0, 1.5] });
            if with_roles {
                v["role"] = json!(role_of(i));
                if i < 2 * n_q && b.below(3) == 0 {
                    v["guarded"] = json!(true);
                }
            }
            v
        })
        .collect();
    let params: Vec<Value> = PARAMS[..n_par]
        .iter()
        .map(|n| {
            let d = b.f64();
            let mut v = json!({ "name": n, "unit": "1", "doc": "p", "default": d, "kind": "gain",
                                "constraint": "any" });
            if with_roles && b.below(2) == 0 {
                v["role"] = json!("integral");
            }
            v
        })
        .collect();
    let n_fn = 1 + b.below(3);
    let mut functions = Vec::new();
    for fi in 0..n_fn {
        let mask = b.byte();
        // With roles, the first two functions may be the laws, which do not read d.
        let name = match fi {
            0 if with_roles && b.below(2) == 0 => interface::STEP.to_string(),
            1 if with_roles && b.below(2) == 0 => interface::DIAG.to_string(),
            _ => format!("f{fi}"),
        };
        let is_law = name == interface::STEP || name == interface::DIAG;
        let declared: Vec<&str> = INPUTS[..n_in]
            .iter()
            .enumerate()
            .filter(|(i, _)| mask & (1 << i) != 0 && !(is_law && role_of(*i) == "d"))
            .map(|(_, n)| *n)
            .collect();
        let mut nodes: Vec<Value> = Vec::new();
        let mut is_const: Vec<bool> = Vec::new();
        let size = 1 + b.below(96);
        while nodes.len() < size && !(b.is_empty() && !nodes.is_empty()) {
            let n = nodes.len();
            let pick = b.byte();
            let leaf = n == 0 || pick < 40;
            if leaf {
                match pick % 3 {
                    0 if !declared.is_empty() => {
                        let name = declared[b.below(declared.len())];
                        nodes.push(json!({ "op": "input", "name": name }));
                        is_const.push(false);
                    }
                    1 if n_par > 0 => {
                        let name = PARAMS[b.below(n_par)];
                        nodes.push(json!({ "op": "param", "name": name }));
                        is_const.push(false);
                    }
                    _ => {
                        nodes.push(json!({ "op": "const", "value": b.f64() }));
                        is_const.push(true);
                    }
                }
            } else if pick < 150 {
                let op = UnOp::ALL[b.below(UnOp::ALL.len())].name();
                let a = b.below(n);
                nodes.push(json!({ "op": op, "args": [a] }));
                is_const.push(false);
            } else {
                let op = BinOp::ALL[b.below(BinOp::ALL.len())].name();
                let a = b.below(n);
                let mut c = b.below(n);
                if op == "constpow" && !is_const[c] {
                    let e = [2.0, 3.0, 0.5, -1.0, 4.0][b.below(5)];
                    nodes.push(json!({ "op": "const", "value": e }));
                    is_const.push(true);
                    c = nodes.len() - 1;
                }
                nodes.push(json!({ "op": op, "args": [a, c] }));
                is_const.push(false);
            }
        }
        let len = nodes.len();
        let n_out = 1 + b.below(2);
        let outputs: Vec<Value> = (0..n_out)
            .map(|oi| {
                let (r, c) = (1 + b.below(3), 1 + b.below(3));
                // Bias towards the last nodes, which use the most of the graph.
                let ids: Vec<usize> = (0..r * c).map(|_| len - 1 - b.below(len.min(8))).collect();
                let mut o = json!({ "name": format!("o{oi}"), "shape": [r, c], "nodes": ids });
                if b.below(4) == 0 {
                    o["unit"] = json!("V");
                }
                o
            })
            .collect();
        functions.push(json!({
            "name": name, "doc": "fuzz", "equation": "(0)", "role": "model",
            "inputs": declared, "outputs": outputs, "nodes": nodes,
        }));
    }
    let options = if b.below(2) == 0 {
        json!({})
    } else {
        json!({ "convention": "paper" })
    };
    let mut file = json!({
        "format": "idapbc-graph", "version": 2, "model": "fuzz", "options": options,
        "generator": { "name": "fuzz", "version": "0", "casadi": "none", "script_sha256": "0" },
        "inputs": inputs, "parameters": params, "functions": functions,
    });
    // One optional mutation, chosen by the next byte (most values: none).
    let f0 = &mut file["functions"][0];
    match b.byte() {
        245 => file["inputs"][0]["domain"] = json!([1.0, -1.0]),
        246 => file["inputs"][n_in - 1]["guarded"] = json!(true),
        247 => file["inputs"][0]["role"] = json!("zeta"),
        248 => {
            if let Some(o) = file["inputs"][n_in - 1].as_object_mut() {
                o.remove("role");
            }
        }
        249 => file["inputs"][0]["role"] = json!("d"),
        250 => f0["nodes"][0]["args"] = json!([0]),
        251 => f0["outputs"][0]["nodes"][0] = json!(100_000),
        252 => f0["nodes"][0]["op"] = json!("bogus"),
        253 => file["version"] = json!(1),
        254 => file["functions"][0]["name"] = json!("new"),
        255 => file["functions"][0]["inputs"] = json!(["x", "x"]),
        _ => {}
    }
    serde_json::to_vec(&file).unwrap_or_default()
}
