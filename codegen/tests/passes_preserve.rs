//! Property tests: every pass, and the whole pipeline with hoisting, preserves every output
//! value bit for bit (NaN equal to NaN), on random graphs and on the real model.

use idapbc_codegen::ir::{
    BinOp, Const, Function, Graph, InputId, Node, Output, ParamId, Role, UnOp,
};
use idapbc_codegen::passes::{cse, dce, fold, hoist, identities, Identities};
use idapbc_codegen::{compile, eval, eval_program, parse, CompileOptions, Model, PassOptions};

/// The model whose ids the random graphs use (two inputs `x`, `theta`; parameters `k`, `l`,
/// `K_v`, of which the graphs read the first two): ids come from a model, never from thin air.
fn ids() -> (Model, [InputId; 2], [ParamId; 2]) {
    let m = parse(include_bytes!("fixtures/tiny.json")).unwrap();
    let i = [m.input_id("x").unwrap(), m.input_id("theta").unwrap()];
    let p = [m.param_id("k").unwrap(), m.param_id("l").unwrap()];
    (m, i, p)
}

/// xorshift64*: deterministic, no dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

const SPECIAL: [f64; 10] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    2.0,
    0.5,
    3.0,
    f64::INFINITY,
    f64::NAN,
    -1e-300,
];

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// A random function of two inputs and two parameters, biased towards the shapes the
/// identities look for (constants 0, -0, 1, -1, negations, squares).
fn random_function(rng: &mut Rng, size: usize) -> Function {
    let (_, [x, theta], [k, l]) = ids();
    let mut g = Graph::new();
    g.push(Node::Input(x)).unwrap();
    g.push(Node::Input(theta)).unwrap();
    g.push(Node::Param(k)).unwrap();
    g.push(Node::Param(l)).unwrap();
    while g.len() < size {
        let n = g.len();
        let pick = |rng: &mut Rng| g.id(rng.below(n)).unwrap();
        let node = match rng.below(10) {
            0 => Node::Const(Const::new(SPECIAL[rng.below(SPECIAL.len())])),
            1 => Node::Const(Const::new(rng.unit() * 4.0 - 2.0)),
            2..=4 => Node::Unary(UnOp::ALL[rng.below(UnOp::ALL.len())], pick(rng)),
            5 => Node::Unary(
                [UnOp::Neg, UnOp::Sq, UnOp::Twice, UnOp::Inv][rng.below(4)],
                pick(rng),
            ),
            6 => Node::Binary(
                [BinOp::Add, BinOp::Sub, BinOp::Mul, BinOp::Div][rng.below(4)],
                pick(rng),
                pick(rng),
            ),
            _ => {
                let op = BinOp::ALL[rng.below(BinOp::ALL.len())];
                let a = pick(rng);
                let b = pick(rng);
                if op == BinOp::ConstPow {
                    let e = [2.0, 3.0, 0.5, -1.0][rng.below(4)];
                    let b = g.push(Node::Const(Const::new(e))).unwrap();
                    Node::Binary(op, a, b)
                } else {
                    Node::Binary(op, a, b)
                }
            }
        };
        g.push(node).unwrap();
    }
    let outs: Vec<_> = (0..4).map(|_| g.id(rng.below(g.len())).unwrap()).collect();
    Function {
        name: "r".into(),
        doc: String::new(),
        equation: String::new(),
        role: Role::Check,
        identically_zero: None,
        covers: Vec::new(),
        sha256: None,
        inputs: vec![x, theta],
        outputs: vec![Output {
            name: "o".into(),
            rows: 4,
            cols: 1,
            nodes: outs,
            unit: None,
        }],
        json_nodes: g.len(),
        graph: g,
        json_index: 0,
    }
}

fn assert_same_values(a: &Function, b: &Function, what: &str, rng: &mut Rng) {
    for _ in 0..12 {
        let mut pick = || {
            if rng.below(3) == 0 {
                SPECIAL[rng.below(SPECIAL.len())]
            } else {
                rng.unit() * 6.0 - 3.0
            }
        };
        let inputs = [pick(), pick()];
        let params = [pick(), pick()];
        let va = eval(a, &inputs, &params).unwrap();
        let vb = eval(b, &inputs, &params).unwrap();
        for (x, y) in va.iter().flatten().zip(vb.iter().flatten()) {
            assert!(same(*x, *y), "{what}: {x} vs {y} at {inputs:?} {params:?}");
        }
    }
}

#[test]
fn each_pass_preserves_values_on_random_graphs() {
    let mut rng = Rng(idapbc_rng::GAMMA);
    for case in 0..300 {
        let size = 6 + rng.below(40);
        let f = random_function(&mut rng, size);
        let what = |p: &str| format!("case {case}, {p}");
        assert_same_values(&f, &cse::run(&f), &what("cse"), &mut rng);
        assert_same_values(&f, &fold::run(&f), &what("fold"), &mut rng);
        assert_same_values(
            &f,
            &identities::run(&f, Identities::Exact),
            &what("identities"),
            &mut rng,
        );
        assert_same_values(&f, &dce::run(&f), &what("dce"), &mut rng);
        let all = idapbc_codegen::optimize(&f, &PassOptions::default());
        assert_same_values(&f, &all, &what("optimize"), &mut rng);
        assert!(all.graph.len() <= f.graph.len() + 1, "{}", what("size"));
    }
}

#[test]
fn hoisting_preserves_values_on_random_graphs() {
    let mut rng = Rng(12345);
    for case in 0..200 {
        let fs: Vec<Function> = (0..3)
            .map(|_| {
                let size = 6 + rng.below(30);
                random_function(&mut rng, size)
            })
            .collect();
        let h = hoist::run(&fs);
        for (k, (f, step)) in fs.iter().zip(&h.functions).enumerate() {
            // No parameter-only operation is left in a per-step graph.
            let mut dep = vec![false; step.graph.len()];
            for (id, n) in step.graph.iter() {
                dep[id.index()] = match n {
                    Node::Input(_) => true,
                    Node::Unary(_, a) => dep[a.index()],
                    Node::Binary(_, a, b) => dep[a.index()] || dep[b.index()],
                    _ => false,
                };
                assert!(n.is_leaf() || dep[id.index()], "case {case} fn {k}: {n:?}");
            }
            for _ in 0..8 {
                let inputs = [rng.unit() * 4.0 - 2.0, SPECIAL[rng.below(SPECIAL.len())]];
                let params = [rng.unit() * 4.0 - 2.0, rng.unit() * 4.0 - 2.0];
                let a = eval(f, &inputs, &params).unwrap();
                let hoisted = eval_prelude(&h, &params);
                let b = eval_step(step, &inputs, &params, &hoisted);
                for (x, y) in a.iter().flatten().zip(b.iter().flatten()) {
                    assert!(same(*x, *y), "case {case} fn {k}: {x} vs {y}");
                }
            }
        }
    }
}

fn eval_prelude(h: &hoist::Hoisted, params: &[f64]) -> Vec<f64> {
    // Evaluate the prelude as a function whose outputs are the slots.
    let f = Function {
        name: "prelude".into(),
        doc: String::new(),
        equation: String::new(),
        role: Role::Check,
        identically_zero: None,
        covers: Vec::new(),
        sha256: None,
        inputs: vec![],
        outputs: vec![Output {
            name: "h".into(),
            rows: h.slots.len().max(1) as u32,
            cols: 1,
            nodes: h.slots.clone(),
            unit: None,
        }],
        json_nodes: h.prelude.len(),
        graph: h.prelude.clone(),
        json_index: 0,
    };
    eval(&f, &[], params).unwrap().remove(0)
}

fn eval_step(step: &Function, inputs: &[f64], params: &[f64], hoisted: &[f64]) -> Vec<Vec<f64>> {
    let mut vals: Vec<f64> = Vec::new();
    for n in step.graph.nodes() {
        let v = match *n {
            Node::Const(c) => c.value(),
            Node::Input(i) => inputs[step.input_position(i).unwrap()],
            Node::Param(p) => params[p.index()],
            Node::Hoisted(h) => hoisted[h.index()],
            Node::Unary(op, a) => idapbc_codegen::interp::apply_unary(op, vals[a.index()]),
            Node::Binary(op, a, b) => {
                idapbc_codegen::interp::apply_binary(op, vals[a.index()], vals[b.index()])
            }
        };
        vals.push(v);
    }
    step.outputs
        .iter()
        .map(|o| o.nodes.iter().map(|id| vals[id.index()]).collect())
        .collect()
}

/// Every real model file (`controller/model/*.json`).
fn real_models() -> Vec<String> {
    let dir = format!("{}/../controller/model", env!("CARGO_MANIFEST_DIR"));
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "json")
                .then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    v.sort();
    v
}

#[test]
fn the_compiled_real_models_evaluate_like_the_json() {
    for name in real_models() {
        let path = format!(
            "{}/../controller/model/{name}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let model = parse(&std::fs::read(path).unwrap()).unwrap();
        let program = compile(&model, &CompileOptions::default()).unwrap();
        let params = model.default_params();
        let mut rng = Rng(7);
        for (k, f) in model.functions.iter().enumerate() {
            for _ in 0..50 {
                let inputs: Vec<f64> = f
                    .inputs
                    .iter()
                    .map(|&g| {
                        let [lo, hi] = model.input(g).domain;
                        lo + (hi - lo) * rng.unit()
                    })
                    .collect();
                let a = eval(f, &inputs, &params).unwrap();
                let b = eval_program(&program, k, &inputs, &params).unwrap();
                for (x, y) in a.iter().flatten().zip(b.iter().flatten()) {
                    assert!(same(*x, *y), "{name} {}: {x} vs {y} at {inputs:?}", f.name);
                }
            }
        }
    }
}

#[test]
fn hoisted_slots_are_typed_in_prelude_order_and_all_used() {
    for name in real_models() {
        let path = format!(
            "{}/../controller/model/{name}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let model = parse(&std::fs::read(path).unwrap()).unwrap();
        let program = compile(&model, &CompileOptions::default()).unwrap();
        // Slot k holds a prelude operation; the slots follow the prelude order.
        assert!(program.hoisted.windows(2).all(|w| w[0] < w[1]), "{name}");
        for &id in &program.hoisted {
            assert!(!program.prelude[id].is_leaf(), "{name}: a stored leaf");
        }
        // Every slot is read by some per-step graph, and every read names a slot.
        let mut read = vec![false; program.hoisted.len()];
        for f in &program.functions {
            for n in f.graph.nodes() {
                if let Node::Hoisted(s) = *n {
                    read[s.index()] = true;
                    assert_eq!(program.slot(s), program.hoisted[s.index()]);
                }
            }
        }
        assert!(read.iter().all(|&r| r), "{name}: a slot nobody reads");
    }
}
