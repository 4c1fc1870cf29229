//! No input makes the pipeline panic: bytes → JSON → IR → passes → emit, on mutated files.
//! (A poor man's fuzzer, deterministic, so that it can run in every `cargo test`.)

use idapbc_codegen::{generate, CompileOptions, EmitOptions, Float, Math, Options, PassOptions};
use serde_json::{json, Value};

const TINY: &str = include_str!("fixtures/tiny.json");
const INTERFACE: &str = include_str!("fixtures/interface.json");

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn all_options() -> Vec<Options> {
    let mut v = Vec::new();
    for float in [Float::F64, Float::F32] {
        for math in [Math::Libm, Math::Std] {
            for passes in [PassOptions::default(), PassOptions::NONE] {
                v.push(Options {
                    compile: CompileOptions {
                        passes,
                        functions: None,
                    },
                    emit: EmitOptions { float, math },
                });
            }
        }
    }
    v
}

fn run_all(bytes: &[u8], opts: &[Options]) -> usize {
    let mut ok = 0;
    for o in opts {
        let r = std::panic::catch_unwind(|| generate(bytes, o));
        match r {
            Ok(Ok(_)) => ok += 1,
            Ok(Err(e)) => {
                assert!(!e.path().is_empty() || matches!(e, idapbc_codegen::Error::Io { .. }))
            }
            Err(_) => panic!(
                "panic on input:\n{}",
                String::from_utf8_lossy(bytes)
                    .chars()
                    .take(4000)
                    .collect::<String>()
            ),
        }
    }
    ok
}

#[test]
fn byte_mutations_never_panic() {
    let opts = all_options();
    let mut rng = Rng(0xdead_beef);
    let alphabet = b"0123456789-+.eE[]{}\",: abcfnrtu\\x";
    let base = TINY.as_bytes();
    let mut accepted = 0;
    for _ in 0..1000 {
        let mut b = base.to_vec();
        for _ in 0..1 + rng.below(3) {
            let i = rng.below(b.len());
            match rng.below(4) {
                0 => b[i] = alphabet[rng.below(alphabet.len())],
                1 => {
                    let j = (i + rng.below(8)).min(b.len());
                    b.drain(i..j);
                }
                2 => {
                    let j = (i + rng.below(16)).min(b.len());
                    let chunk = b[i..j].to_vec();
                    let at = rng.below(b.len());
                    b.splice(at..at, chunk);
                }
                _ => b[i] = (rng.next() & 0xff) as u8,
            }
        }
        accepted += usize::from(run_all(&b, &opts[..1]) > 0);
    }
    // Some mutations (inside strings, numbers) still give valid models.
    assert!(accepted > 0);
}

const OPS: &[&str] = &[
    "const",
    "input",
    "param",
    "neg",
    "sq",
    "twice",
    "inv",
    "sqrt",
    "exp",
    "log",
    "sin",
    "cos",
    "tan",
    "asin",
    "acos",
    "atan",
    "sinh",
    "cosh",
    "tanh",
    "fabs",
    "sign",
    "floor",
    "ceil",
    "not",
    "add",
    "sub",
    "mul",
    "div",
    "pow",
    "constpow",
    "atan2",
    "fmin",
    "fmax",
    "fmod",
    "copysign",
    "lt",
    "le",
    "eq",
    "ne",
    "and",
    "or",
    "if_else_zero",
    "asinh",
    "acosh",
    "atanh",
    "log1p",
    "expm1",
    "erf",
    "hypot",
    "bogus",
];

fn mutate_structure(v: &mut Value, rng: &mut Rng) {
    let fs = v["functions"].as_array_mut().unwrap();
    let fi = rng.below(fs.len());
    let f = &mut fs[fi];
    let nodes = f["nodes"].as_array_mut().unwrap();
    let n = nodes.len();
    match rng.below(7) {
        0 => {
            let i = rng.below(n);
            nodes[i]["op"] = json!(OPS[rng.below(OPS.len())]);
        }
        1 => {
            let i = rng.below(n);
            let a = rng.below(n + 2);
            let b = rng.below(n + 2);
            nodes[i]["args"] = if rng.below(2) == 0 {
                json!([a])
            } else {
                json!([a, b])
            };
        }
        2 => {
            let a = rng.below(n);
            let b = rng.below(n);
            let op = OPS[3 + rng.below(OPS.len() - 4)];
            nodes.push(json!({ "op": op, "args": [a, b] }));
            nodes.push(json!({ "op": op, "args": [a] }));
        }
        3 => {
            let vals = [0.0, -0.0, 1.0, -1.0, 1e308, -1e-320, 2.0, 0.5];
            nodes.push(json!({ "op": "const", "value": vals[rng.below(vals.len())] }));
        }
        4 => {
            let o = &mut f["outputs"][0];
            let r = 1 + rng.below(3);
            let c = 1 + rng.below(3);
            o["shape"] = json!([r, c]);
            let ids: Vec<usize> = (0..r * c + rng.below(2))
                .map(|_| rng.below(n + 1))
                .collect();
            o["nodes"] = json!(ids);
        }
        5 => {
            let names = ["x", "theta", "k", "l", "K_v", "nope"];
            let i = rng.below(n);
            nodes[i] = json!({ "op": if rng.below(2) == 0 { "input" } else { "param" },
                               "name": names[rng.below(names.len())] });
        }
        _ => {
            // A chain of single-use operations, deep enough to catch any recursion.
            let mut last = 0usize;
            for _ in 0..2000 {
                nodes.push(json!({ "op": "sin", "args": [last] }));
                last = nodes.len() - 1;
            }
            f["outputs"][0]["nodes"][0] = json!(last);
        }
    }
}

#[test]
fn structural_mutations_never_panic() {
    let opts = all_options();
    let mut rng = Rng(42);
    let base: Value = serde_json::from_str(TINY).unwrap();
    let mut accepted = 0;
    for round in 0..300 {
        let mut v = base.clone();
        for _ in 0..1 + rng.below(4) {
            mutate_structure(&mut v, &mut rng);
        }
        let bytes = serde_json::to_vec(&v).unwrap();
        let which = if round % 10 == 0 {
            &opts[..]
        } else {
            &opts[..1]
        };
        accepted += run_all(&bytes, which);
    }
    assert!(
        accepted > 50,
        "too few mutations were valid models: {accepted}"
    );
}

#[test]
fn hostile_values_never_panic() {
    let opts = all_options();
    // Extreme constants that fold to infinities, subnormals, signed zeros; f32 overflow.
    let mut v: Value = serde_json::from_str(TINY).unwrap();
    let nodes = v["functions"][0]["nodes"].as_array_mut().unwrap();
    nodes[4] = json!({ "op": "const", "value": 1.7976931348623157e308 });
    nodes[6] = json!({ "op": "const", "value": 5e-324 });
    nodes.push(json!({ "op": "mul", "args": [4, 4] }));
    nodes.push(json!({ "op": "div", "args": [6, 6] }));
    nodes.push(json!({ "op": "const", "value": -1e300 }));
    v["functions"][0]["outputs"][0]["shape"] = json!([1, 4]);
    v["functions"][0]["outputs"][0]["nodes"] = json!([8, 9, 10, 4]);
    v["parameters"][0]["default"] = json!(1e300);
    let bytes = serde_json::to_vec(&v).unwrap();
    assert_eq!(run_all(&bytes, &opts), opts.len());
}

/// Mutations of the roles of interface.json: roles, `guarded`, parameter roles and the law
/// functions' names and inputs, alone and together; every outcome is a model or a named error.
#[test]
fn role_mutations_never_panic() {
    let opts = all_options();
    let mut rng = Rng(0x0011_2233);
    let base: Value = serde_json::from_str(INTERFACE).unwrap();
    let roles = [
        json!("q"),
        json!("q_dot"),
        json!("zeta"),
        json!("d"),
        json!("other"),
        json!(null),
        json!(1),
    ];
    let names = ["x", "theta", "x_dot", "theta_dot", "z", "d"];
    let mut accepted = 0;
    let mut refused = 0;
    for round in 0..400 {
        let mut v = base.clone();
        for _ in 0..1 + rng.below(3) {
            match rng.below(6) {
                0 => {
                    let i = rng.below(6);
                    let r = roles[rng.below(roles.len())].clone();
                    if r.is_null() {
                        v["inputs"][i].as_object_mut().unwrap().remove("role");
                    } else {
                        v["inputs"][i]["role"] = r;
                    }
                }
                1 => {
                    let i = rng.below(6);
                    v["inputs"][i]["guarded"] = json!(rng.below(2) == 0);
                }
                2 => {
                    let p = rng.below(4);
                    let c = ["positive", "nonnegative", "any"][rng.below(3)];
                    v["parameters"][p]["role"] = json!("integral");
                    v["parameters"][p]["constraint"] = json!(c);
                }
                3 => {
                    let fi = rng.below(3);
                    let n = ["iida_step", "iida_diag", "predictions", "law_step", "other"]
                        [rng.below(5)];
                    v["functions"][fi]["name"] = json!(n);
                }
                4 => {
                    // A law function's inputs: a random subsequence of the model's.
                    let fi = rng.below(2);
                    let mask = rng.below(64);
                    let ins: Vec<&str> = names
                        .iter()
                        .enumerate()
                        .filter(|(k, _)| mask & (1 << k) != 0)
                        .map(|(_, n)| *n)
                        .collect();
                    v["functions"][fi]["inputs"] = json!(ins);
                }
                _ => {
                    let i = rng.below(6);
                    let (a, b) = (rng.below(5) as f64 - 2.0, rng.below(5) as f64 - 2.0);
                    v["inputs"][i]["domain"] = json!([a, b]);
                }
            }
        }
        let bytes = serde_json::to_vec(&v).unwrap();
        let which = if round % 20 == 0 {
            &opts[..]
        } else {
            &opts[..1]
        };
        let ok = run_all(&bytes, which);
        // What the boundary accepts, the back end compiles and emits.
        if idapbc_codegen::parse(&bytes).is_ok() {
            assert_eq!(ok, which.len(), "parsed but did not generate");
        }
        if ok > 0 {
            accepted += 1;
        } else {
            refused += 1;
        }
    }
    // Both outcomes are reached.
    assert!(
        accepted > 20 && refused > 20,
        "{accepted} accepted, {refused} refused"
    );
}
