//! An interpreter of the IR in f64.
//!
//! The op semantics here are the crate's one definition of what each op computes (constant
//! folding uses them too). Math functions go through `libm`, as the generated code does by
//! default, so in f64 with `math = libm` the generated code returns exactly what [`eval`]
//! returns: every pass preserves values bit for bit, and hoisting computes the same operations
//! in the same precision.

use crate::error::Error;
use crate::ir::{BinOp, Function, Graph, Node, UnOp};
use crate::Program;

/// `op(x)` in f64.
pub fn apply_unary(op: UnOp, x: f64) -> f64 {
    match op {
        UnOp::Neg => -x,
        UnOp::Sq => x * x,
        UnOp::Twice => x + x,
        UnOp::Inv => 1.0 / x,
        UnOp::Sqrt => libm::sqrt(x),
        UnOp::Exp => libm::exp(x),
        UnOp::Log => libm::log(x),
        UnOp::Sin => libm::sin(x),
        UnOp::Cos => libm::cos(x),
        UnOp::Tan => libm::tan(x),
        UnOp::Asin => libm::asin(x),
        UnOp::Acos => libm::acos(x),
        UnOp::Atan => libm::atan(x),
        UnOp::Sinh => libm::sinh(x),
        UnOp::Cosh => libm::cosh(x),
        UnOp::Tanh => libm::tanh(x),
        UnOp::Fabs => libm::fabs(x),
        // CasADi: x < 0 ? -1 : x > 0 ? 1 : x (so ±0 and NaN pass through).
        UnOp::Sign => {
            if x < 0.0 {
                -1.0
            } else if x > 0.0 {
                1.0
            } else {
                x
            }
        }
        UnOp::Floor => libm::floor(x),
        UnOp::Ceil => libm::ceil(x),
        UnOp::Not => bool_to_f64(x == 0.0),
        UnOp::Asinh => libm::asinh(x),
        UnOp::Acosh => libm::acosh(x),
        UnOp::Atanh => libm::atanh(x),
        UnOp::Log1p => libm::log1p(x),
        UnOp::Expm1 => libm::expm1(x),
        UnOp::Erf => libm::erf(x),
    }
}

/// `op(a, b)` in f64.
pub fn apply_binary(op: BinOp, a: f64, b: f64) -> f64 {
    match op {
        BinOp::Add => a + b,
        BinOp::Sub => a - b,
        BinOp::Mul => a * b,
        BinOp::Div => a / b,
        BinOp::Pow | BinOp::ConstPow => libm::pow(a, b),
        BinOp::Atan2 => libm::atan2(a, b),
        BinOp::Fmin => libm::fmin(a, b),
        BinOp::Fmax => libm::fmax(a, b),
        BinOp::Fmod => libm::fmod(a, b),
        BinOp::Copysign => libm::copysign(a, b),
        BinOp::Hypot => libm::hypot(a, b),
        BinOp::Lt => bool_to_f64(a < b),
        BinOp::Le => bool_to_f64(a <= b),
        BinOp::Eq => bool_to_f64(a == b),
        BinOp::Ne => bool_to_f64(a != b),
        // As in C: any nonzero (NaN included) is true.
        BinOp::And => bool_to_f64(a != 0.0 && b != 0.0),
        BinOp::Or => bool_to_f64(a != 0.0 || b != 0.0),
        BinOp::IfElseZero => {
            if a != 0.0 {
                b
            } else {
                0.0
            }
        }
    }
}

fn bool_to_f64(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

/// The value of every node of `graph`, given how to read the leaves.
fn eval_graph(graph: &Graph, mut leaf: impl FnMut(&Node) -> f64) -> Vec<f64> {
    let mut vals: Vec<f64> = Vec::with_capacity(graph.len());
    for n in graph.nodes() {
        // Children are earlier, so already computed.
        let v = match *n {
            Node::Unary(op, a) => apply_unary(op, vals[a.index()]),
            Node::Binary(op, a, b) => apply_binary(op, vals[a.index()], vals[b.index()]),
            ref l => leaf(l),
        };
        vals.push(v);
    }
    vals
}

fn check_len(f: &Function, what: &'static str, expected: usize, found: usize) -> Result<(), Error> {
    if expected == found {
        Ok(())
    } else {
        Err(Error::EvalArity {
            path: f.json_path(),
            what,
            expected,
            found,
        })
    }
}

/// Evaluates `f` in f64.
///
/// `inputs` are the function's declared inputs, in their order; `params` are all the model's
/// parameters, in the order of the JSON. Returns one vector per output, row-major.
pub fn eval(f: &Function, inputs: &[f64], params: &[f64]) -> Result<Vec<Vec<f64>>, Error> {
    check_len(f, "inputs", f.inputs.len(), inputs.len())?;
    let np = f
        .graph
        .nodes()
        .iter()
        .filter_map(|n| match n {
            Node::Param(p) => Some(p.index() + 1),
            _ => None,
        })
        .max()
        .unwrap_or(0);
    if params.len() < np {
        return Err(Error::EvalArity {
            path: f.json_path(),
            what: "parameters",
            expected: np,
            found: params.len(),
        });
    }
    let vals = eval_graph(&f.graph, |l| match *l {
        Node::Const(c) => c.value(),
        Node::Input(g) => f
            .input_position(g)
            .and_then(|i| inputs.get(i))
            .copied()
            .unwrap_or(f64::NAN),
        Node::Param(p) => params.get(p.index()).copied().unwrap_or(f64::NAN),
        _ => f64::NAN,
    });
    Ok(f.outputs
        .iter()
        .map(|o| o.nodes.iter().map(|id| vals[id.index()]).collect())
        .collect())
}

/// The hoisted values of `program` for `params` (all the model's parameters, in order), as
/// the generated `Model::new` computes them (in f64).
pub fn eval_hoisted(program: &Program, params: &[f64]) -> Result<Vec<f64>, Error> {
    if params.len() != program.model.params.len() {
        return Err(Error::EvalArity {
            path: "parameters".into(),
            what: "parameters",
            expected: program.model.params.len(),
            found: params.len(),
        });
    }
    let vals = eval_graph(&program.prelude, |l| match *l {
        Node::Const(c) => c.value(),
        Node::Param(p) => params.get(p.index()).copied().unwrap_or(f64::NAN),
        _ => f64::NAN,
    });
    Ok(program.hoisted.iter().map(|id| vals[id.index()]).collect())
}

/// Evaluates the hoisted form of function `index` of `program`, as the generated code does:
/// the hoisted values first (in f64), then the per-step graph.
pub fn eval_program(
    program: &Program,
    index: usize,
    inputs: &[f64],
    params: &[f64],
) -> Result<Vec<Vec<f64>>, Error> {
    let Some(sf) = program.functions.get(index) else {
        return Err(Error::UnknownName {
            path: "functions".into(),
            kind: "function",
            name: format!("#{index}"),
        });
    };
    let f = sf;
    check_len(f, "inputs", f.inputs.len(), inputs.len())?;
    let hoisted = eval_hoisted(program, params)?;
    let vals = eval_graph(&f.graph, |l| match *l {
        Node::Const(c) => c.value(),
        Node::Input(g) => f
            .input_position(g)
            .and_then(|i| inputs.get(i))
            .copied()
            .unwrap_or(f64::NAN),
        Node::Param(p) => params.get(p.index()).copied().unwrap_or(f64::NAN),
        Node::Hoisted(h) => hoisted.get(h.index()).copied().unwrap_or(f64::NAN),
        _ => f64::NAN,
    });
    Ok(f.outputs
        .iter()
        .map(|o| o.nodes.iter().map(|id| vals[id.index()]).collect())
        .collect())
}

#[cfg(test)]
mod tests {
    use super::{apply_binary, apply_unary};
    use crate::ir::{BinOp, UnOp};

    /// The ops of the extended vocabulary against values computed independently (mpmath, 30
    /// digits, the f64 nearest), within 2 f64 ulps; and their domains' ends and outsides.
    #[test]
    fn the_extended_vocabulary_has_its_values() {
        let near = |a: f64, b: f64| (a - b).abs() <= 2.0 * f64::EPSILON * b.abs();
        for (op, x, want) in [
            (UnOp::Asinh, 0.5, 0.481_211_825_059_603_47),
            (UnOp::Asinh, -3.0, -1.818_446_459_232_066_8),
            (UnOp::Acosh, 2.0, 1.316_957_896_924_816_8),
            (UnOp::Atanh, 0.5, 0.549_306_144_334_054_9),
            (UnOp::Log1p, 1e-10, 9.999_999_999_500_001e-11),
            (UnOp::Expm1, 1e-10, 1.000_000_000_05e-10),
            (UnOp::Expm1, -2.0, -0.864_664_716_763_387_3),
            (UnOp::Erf, 0.5, 0.520_499_877_813_046_5),
        ] {
            let got = apply_unary(op, x);
            assert!(near(got, want), "{op:?}({x}) = {got}, want {want}");
        }
        assert_eq!(apply_binary(BinOp::Hypot, 3.0, -4.0), 5.0);
        assert_eq!(
            apply_binary(BinOp::Hypot, 1e300, 1e300),
            1.414_213_562_373_095_2e300
        );
        assert_eq!(
            apply_binary(BinOp::Hypot, f64::INFINITY, f64::NAN),
            f64::INFINITY
        );
        assert_eq!(apply_unary(UnOp::Acosh, 1.0), 0.0);
        assert_eq!(apply_unary(UnOp::Atanh, 1.0), f64::INFINITY);
        assert_eq!(apply_unary(UnOp::Log1p, -1.0), f64::NEG_INFINITY);
        assert_eq!(apply_unary(UnOp::Erf, 30.0), 1.0);
        for (op, x) in [(UnOp::Acosh, 0.5), (UnOp::Atanh, 1.5), (UnOp::Log1p, -2.0)] {
            assert!(apply_unary(op, x).is_nan(), "{op:?}({x})");
        }
    }
}
