//! Interval (and jet) evaluation of any function of the graph format, over a box of its
//! inputs, for the parameter values given.
//!
//! Every node gets a [`Slot`]: its jet, whether it is *defined* on the whole box (every
//! operation's argument inside its domain: a denominator excluding 0, a logarithm's argument
//! above 0, …, and every value finite) and whether it is *smooth* there (C², so that the
//! Taylor forms of [`crate::jet::taylor`] apply; `fabs` is smooth where its argument keeps one
//! sign, a comparison where it is decided). A node that is not defined has the whole line as its
//! value, and so has everything that depends on it.
//!
//! What is certified is the real-valued function the graph denotes, with its `f64` constants
//! and parameter values taken exactly; not the rounding of any particular `f64` evaluation.

use idapbc_codegen::ir::{BinOp, Function, Model, Node, UnOp};

use crate::error::VerifyError;
use crate::interval::{may_contain_tan_pole, Interval, PI_IV};
use crate::jet::{taylor, Jet};

/// 2/√π (the derivative of erf at 0) enclosed: the f64 nearest, one ulp either side.
const TWO_OVER_SQRT_PI: Interval = Interval {
    lo: 1.128_379_167_095_512_3,
    hi: 1.128_379_167_095_512_8,
};

/// One node's enclosure over a box.
#[derive(Clone, Copy, Debug)]
pub struct Slot<const N: usize> {
    /// The jet (value, gradient, Hessian with respect to the first `N` inputs).
    pub j: Jet<N>,
    /// Defined and finite at every point of the box.
    pub ok: bool,
    /// Also C² on the box.
    pub smooth: bool,
}

impl<const N: usize> Slot<N> {
    fn bad() -> Self {
        Slot {
            j: Jet::entire(),
            ok: false,
            smooth: false,
        }
    }
}

/// A function ready for interval evaluation: its graph, the parameter values as point
/// intervals, and which inputs each node depends on.
#[derive(Clone, Debug)]
pub struct Tape<'m> {
    /// The function.
    pub f: &'m Function,
    params: Vec<Interval>,
    /// Per node: the bit set of the function's input positions it depends on.
    pub deps: Vec<u32>,
}

impl<'m> Tape<'m> {
    /// The tape of `f` (a function of `model`) with the parameter values `params` (the
    /// model's, in order).
    pub fn new(model: &Model, f: &'m Function, params: &[f64]) -> Result<Tape<'m>, VerifyError> {
        if params.len() != model.params.len() {
            return Err(VerifyError::BadFunction {
                function: f.name.clone(),
                reason: format!(
                    "{} parameter values for {} parameters",
                    params.len(),
                    model.params.len()
                ),
            });
        }
        if f.inputs.len() > 32 {
            return Err(VerifyError::BadFunction {
                function: f.name.clone(),
                reason: format!(
                    "{} inputs; the interval evaluator takes at most 32",
                    f.inputs.len()
                ),
            });
        }
        let mut deps = Vec::with_capacity(f.graph.len());
        for n in f.graph.nodes() {
            let d = match *n {
                Node::Input(id) => f.input_position(id).map_or(0, |k| 1u32 << k),
                Node::Unary(_, a) => deps[a.index()],
                Node::Binary(_, a, b) => deps[a.index()] | deps[b.index()],
                _ => 0,
            };
            deps.push(d);
        }
        Ok(Tape {
            f,
            params: params.iter().map(|&p| Interval::point(p)).collect(),
            deps,
        })
    }

    /// The union of the dependencies of output `k`.
    pub fn output_deps(&self, k: usize) -> u32 {
        self.f.outputs[k]
            .nodes
            .iter()
            .fold(0, |m, id| m | self.deps[id.index()])
    }

    /// The position of the output named `name`.
    pub fn output(&self, name: &str) -> Option<usize> {
        self.f.outputs.iter().position(|o| o.name == name)
    }

    /// Evaluates every node over the box `x` (one interval per declared input). Input `k` is
    /// jet variable `k` when `k < N`, a constant otherwise.
    pub fn eval<const N: usize>(&self, x: &[Interval], out: &mut Vec<Slot<N>>) {
        self.eval_inner(x, None, None, None, out);
    }

    /// [`Tape::eval`], with every node's value tightened by its mean-value and second-order
    /// Taylor forms around `c` (the first `N` coordinates; see [`center_box`]), whose slots
    /// `at_c` are [`Tape::eval`] over [`center_box`]`(x, c)`. Intermediate enclosures shrink
    /// with the box instead of keeping the dependency of the plain evaluation, so that, for
    /// example, a determinant computed as `ad − bc` excludes 0 on boxes that are not tiny.
    pub fn eval_centered<const N: usize>(
        &self,
        x: &[Interval],
        c: &[f64],
        at_c: &[Slot<N>],
        out: &mut Vec<Slot<N>>,
    ) {
        self.eval_inner(x, Some((c, at_c)), None, None, out);
    }

    /// Evaluates every node with input `k`'s jet given by `seeds[k]`: the jet variables are
    /// then whatever the seeds differentiate with respect to (an affine change of coordinates
    /// `x = x₀ + T y` seeds input `k` with value `x₀ₖ + Σⱼ Tₖⱼ yⱼ` over the box of `y` and
    /// gradient row `Tₖ`). With `centered = Some((y_box, y_c, at_c))`, every node's value is
    /// tightened by its Taylor forms in `y` around `y_c`, `at_c` the seeded slots at `y_c`, and
    /// its gradient by the gradient's mean-value form (`∇φ(c) + ∇²φ(Y)(Y − c)`).
    pub fn eval_seeded<const N: usize>(
        &self,
        seeds: &[Jet<N>],
        centered: Option<(&[Interval; N], &[f64; N], &[Slot<N>])>,
        out: &mut Vec<Slot<N>>,
    ) {
        let x: Vec<Interval> = seeds.iter().map(|j| j.v).collect();
        match centered {
            None => self.eval_inner(&x, None, Some(seeds), None, out),
            Some((yb, yc, at_c)) => {
                self.eval_inner(&x, Some((&yc[..], at_c)), Some(seeds), Some(yb), out)
            }
        }
    }

    fn eval_inner<const N: usize>(
        &self,
        x: &[Interval],
        centered: Option<(&[f64], &[Slot<N>])>,
        seeds: Option<&[Jet<N>]>,
        ybox: Option<&[Interval; N]>,
        out: &mut Vec<Slot<N>>,
    ) {
        let xa: [Interval; N] = match ybox {
            Some(y) => *y,
            None => core::array::from_fn(|i| x.get(i).copied().unwrap_or(Interval::ZERO)),
        };
        let ca: [f64; N] =
            core::array::from_fn(|i| centered.and_then(|(c, _)| c.get(i).copied()).unwrap_or(0.0));
        out.clear();
        out.reserve(self.f.graph.len());
        for n in self.f.graph.nodes() {
            let s = match *n {
                Node::Const(c) => leaf(Interval::point(c.value())),
                Node::Param(p) => leaf(self.params[p.index()]),
                Node::Input(id) => match self
                    .f
                    .input_position(id)
                    .and_then(|k| x.get(k).map(|v| (k, *v)))
                {
                    Some((k, v)) if v.is_finite() => Slot {
                        j: match seeds {
                            Some(sd) => sd[k],
                            None => Jet::var(v, k),
                        },
                        ok: true,
                        smooth: true,
                    },
                    _ => Slot::bad(),
                },
                Node::Hoisted(_) => Slot::bad(),
                Node::Unary(op, a) => unary(op, &out[a.index()]),
                Node::Binary(op, a, b) => {
                    let exponent = match op {
                        BinOp::ConstPow => match self.f.graph[b] {
                            Node::Const(c) => Some(c.value()),
                            _ => None,
                        },
                        _ => None,
                    };
                    binary(op, &out[a.index()], &out[b.index()], exponent)
                }
            };
            let mut s = s;
            if let Some((_, at_c)) = centered {
                let pc = &at_c[out.len()];
                if N > 0 && s.ok && s.smooth && pc.ok {
                    s.j.v = taylor(&s.j, &pc.j, &xa, &ca);
                    if ybox.is_some() {
                        tighten_gradient(&mut s.j, &pc.j, &xa, &ca);
                    }
                }
            }
            let s = if s.ok && !s.j.v.is_finite() {
                Slot::bad()
            } else {
                s
            };
            out.push(s);
        }
    }

    /// Where an evaluation fails: the inputs on which the arguments of the first node that is
    /// not defined (while its arguments are) depend; `None` if every node is defined.
    pub fn culprit_mask<const N: usize>(&self, slots: &[Slot<N>]) -> Option<u32> {
        self.f.graph.nodes().iter().enumerate().find_map(|(i, n)| {
            (!slots[i].ok && n.children().all(|c| slots[c.index()].ok))
                .then(|| n.children().fold(0, |m, c| m | self.deps[c.index()]))
        })
    }

    /// Output `k`'s slots, row-major.
    pub fn output_slots<'s, const N: usize>(
        &self,
        k: usize,
        slots: &'s [Slot<N>],
    ) -> Vec<&'s Slot<N>> {
        self.f.outputs[k]
            .nodes
            .iter()
            .map(|id| &slots[id.index()])
            .collect()
    }
}

/// The box of the center evaluation for [`Tape::eval_centered`]: `c` in the first `N`
/// coordinates (the jet's variables), the whole of `x` in the others (held constant by the
/// jet, so they must keep their range).
pub fn center_box(x: &[Interval], c: &[f64], n: usize) -> Vec<Interval> {
    x.iter()
        .enumerate()
        .map(|(i, xi)| if i < n { Interval::point(c[i]) } else { *xi })
        .collect()
}

/// The mean-value form of the gradient, `∇φ(X) ⊆ ∇φ(c) + ∇²φ(X)(X − c)` (Taylor's theorem
/// for each `∂ᵢφ` along the segments from `c` in the convex box), intersected with the plain
/// enclosure. `at_x` must be the jet of a function that is C² on the box `x`.
fn tighten_gradient<const N: usize>(
    at_x: &mut Jet<N>,
    at_c: &Jet<N>,
    x: &[Interval; N],
    c: &[f64; N],
) {
    let d: [Interval; N] = core::array::from_fn(|i| x[i].sub(Interval::point(c[i])));
    for i in 0..N {
        let mut g = at_c.g[i];
        for (h, dj) in at_x.h[i].iter().zip(&d) {
            g = g.add(h.mul(*dj));
        }
        if let Some(t) = at_x.g[i].intersect(g) {
            at_x.g[i] = t;
        }
    }
}

fn leaf<const N: usize>(v: Interval) -> Slot<N> {
    Slot {
        j: Jet::constant(v),
        ok: v.is_finite(),
        smooth: true,
    }
}

fn with<const N: usize>(j: Jet<N>, ok: bool, smooth: bool) -> Slot<N> {
    if ok {
        Slot { j, ok, smooth }
    } else {
        Slot::bad()
    }
}

/// A value that does not vary smoothly (a comparison not decided on the box): no derivatives.
fn rough<const N: usize>(v: Interval, ok: bool) -> Slot<N> {
    with(Jet::constant(v), ok, false)
}

/// Whether `op` is surely undefined at every point of `a` (so a point where it is, is a
/// witness that the function leaves its domain).
pub fn surely_undefined_unary(op: UnOp, a: Interval) -> bool {
    match op {
        UnOp::Inv => a.is_zero(),
        UnOp::Log => a.hi <= 0.0,
        UnOp::Sqrt => a.hi < 0.0,
        UnOp::Asin | UnOp::Acos => a.lo > 1.0 || a.hi < -1.0,
        UnOp::Acosh => a.hi < 1.0,
        UnOp::Atanh => a.lo >= 1.0 || a.hi <= -1.0,
        UnOp::Log1p => a.hi <= -1.0,
        _ => false,
    }
}

/// As [`surely_undefined_unary`], for a binary op.
pub fn surely_undefined_binary(op: BinOp, a: Interval, b: Interval) -> bool {
    match op {
        BinOp::Div | BinOp::Fmod => b.is_zero(),
        BinOp::Pow => a.hi < 0.0 || (a.is_zero() && b.hi <= 0.0),
        BinOp::Atan2 => a.is_zero() && b.is_zero(),
        _ => false,
    }
}

fn unary<const N: usize>(op: UnOp, a: &Slot<N>) -> Slot<N> {
    if !a.ok {
        return Slot::bad();
    }
    let u = &a.j;
    let x = u.v;
    let sm = a.smooth;
    match op {
        UnOp::Neg => with(u.neg(), true, sm),
        UnOp::Sq => with(u.sq(), true, sm),
        UnOp::Twice => with(u.scale(Interval::point(2.0)), true, sm),
        UnOp::Inv => {
            let ok = !x.contains_zero();
            let f0 = x.inv();
            with(u.chain(f0, f0.sq().neg(), f0.sq().mul(f0).twice()), ok, sm)
        }
        UnOp::Sqrt => {
            let ok = x.lo >= 0.0;
            let f0 = x.sqrt();
            let f1 = f0.twice().inv();
            let f2 = f1.div(x.twice()).neg();
            with(u.chain(f0, f1, f2), ok, sm && x.lo > 0.0)
        }
        UnOp::Exp => {
            let f0 = x.exp();
            with(u.chain(f0, f0, f0), true, sm)
        }
        UnOp::Log => {
            let ok = x.lo > 0.0;
            let f1 = x.inv();
            with(u.chain(x.log(), f1, f1.sq().neg()), ok, sm)
        }
        UnOp::Sin => {
            let (s, c) = (x.sin(), x.cos());
            with(u.chain(s, c, s.neg()), true, sm)
        }
        UnOp::Cos => {
            let (s, c) = (x.sin(), x.cos());
            with(u.chain(c, s.neg(), c.neg()), true, sm)
        }
        UnOp::Tan => {
            let ok = !may_contain_tan_pole(x);
            let t = x.tan();
            let f1 = Interval::ONE.add(t.sq());
            with(u.chain(t, f1, t.mul(f1).twice()), ok, sm)
        }
        UnOp::Asin | UnOp::Acos => {
            let ok = x.lo >= -1.0 && x.hi <= 1.0;
            let inner = x.lo > -1.0 && x.hi < 1.0;
            let f0 = if op == UnOp::Asin { x.asin() } else { x.acos() };
            // 1/√(1 − x²), with 1 − x² as (1 − x)(1 + x).
            let r = Interval::ONE.sub(x).mul(Interval::ONE.add(x)).sqrt().inv();
            let (f1, f2) = (r, x.mul(r.sq().mul(r)));
            let (f1, f2) = if op == UnOp::Asin {
                (f1, f2)
            } else {
                (f1.neg(), f2.neg())
            };
            if inner {
                with(u.chain(f0, f1, f2), ok, sm)
            } else {
                rough(f0, ok)
            }
        }
        UnOp::Atan => {
            let f1 = Interval::ONE.add(x.sq()).inv();
            with(
                u.chain(x.atan(), f1, x.mul(f1.sq()).twice().neg()),
                true,
                sm,
            )
        }
        UnOp::Sinh => {
            let (s, c) = (x.sinh(), x.cosh());
            with(u.chain(s, c, s), true, sm)
        }
        UnOp::Cosh => {
            let (s, c) = (x.sinh(), x.cosh());
            with(u.chain(c, s, c), true, sm)
        }
        UnOp::Tanh => {
            let t = x.tanh();
            let f1 = Interval::ONE.sub(t.sq());
            with(u.chain(t, f1, t.mul(f1).twice().neg()), true, sm)
        }
        UnOp::Fabs => {
            if x.lo >= 0.0 {
                *a
            } else if x.hi <= 0.0 {
                with(u.neg(), true, sm)
            } else {
                rough(x.abs(), true)
            }
        }
        UnOp::Sign => {
            if x.lo > 0.0 {
                with(Jet::flat(Interval::ONE), true, true)
            } else if x.hi < 0.0 {
                with(Jet::flat(Interval::point(-1.0)), true, true)
            } else if x.is_zero() {
                with(Jet::flat(Interval::ZERO), true, true)
            } else {
                rough(
                    Interval::new(
                        if x.lo < 0.0 { -1.0 } else { 0.0 },
                        if x.hi > 0.0 { 1.0 } else { 0.0 },
                    ),
                    true,
                )
            }
        }
        UnOp::Floor | UnOp::Ceil => {
            let f = if op == UnOp::Floor {
                libm::floor
            } else {
                libm::ceil
            };
            let (l, h) = (f(x.lo), f(x.hi));
            // Both ends on the same step: constant on the box.
            if l == h {
                with(Jet::flat(Interval::point(l)), true, true)
            } else {
                rough(Interval::new(l, h), true)
            }
        }
        UnOp::Asinh => {
            // 1/√(1 + x²), and its derivative −x/(1 + x²)^{3/2}.
            let r = Interval::ONE.add(x.sq()).sqrt().inv();
            with(u.chain(x.asinh(), r, x.mul(r.sq().mul(r)).neg()), true, sm)
        }
        UnOp::Acosh => {
            // Defined for x ≥ 1, smooth for x > 1: 1/√(x² − 1), with x² − 1 as (x − 1)(x + 1).
            let ok = x.lo >= 1.0;
            let f0 = x.acosh();
            if x.lo > 1.0 {
                let r = x.sub(Interval::ONE).mul(x.add(Interval::ONE)).sqrt().inv();
                with(u.chain(f0, r, x.mul(r.sq().mul(r)).neg()), ok, sm)
            } else {
                rough(f0, ok)
            }
        }
        UnOp::Atanh => {
            // Defined (finite) for |x| < 1: 1/(1 − x²) as 1/((1 − x)(1 + x)), then 2x/(1 − x²)².
            let ok = x.lo > -1.0 && x.hi < 1.0;
            let f1 = Interval::ONE.sub(x).mul(Interval::ONE.add(x)).inv();
            with(u.chain(x.atanh(), f1, x.mul(f1.sq()).twice()), ok, sm)
        }
        UnOp::Log1p => {
            let ok = x.lo > -1.0;
            let f1 = Interval::ONE.add(x).inv();
            with(u.chain(x.log1p(), f1, f1.sq().neg()), ok, sm)
        }
        UnOp::Expm1 => {
            let e = x.exp();
            with(u.chain(x.expm1(), e, e), true, sm)
        }
        UnOp::Erf => {
            // (2/√π) e^{−x²}, then −2x times that.
            let f1 = TWO_OVER_SQRT_PI.mul(x.sq().neg().exp());
            with(u.chain(x.erf(), f1, x.mul(f1).twice().neg()), true, sm)
        }
        UnOp::Not => truth(x).map_or(rough(Interval::new(0.0, 1.0), true), |t| {
            with(
                Jet::flat(if t { Interval::ZERO } else { Interval::ONE }),
                true,
                true,
            )
        }),
    }
}

/// `Some(true)` if `x` is surely nonzero, `Some(false)` if surely zero, `None` if either.
fn truth(x: Interval) -> Option<bool> {
    if x.is_zero() {
        Some(false)
    } else if !x.contains_zero() {
        Some(true)
    } else {
        None
    }
}

fn decided<const N: usize>(d: Option<bool>) -> Slot<N> {
    match d {
        Some(t) => with(
            Jet::flat(if t { Interval::ONE } else { Interval::ZERO }),
            true,
            true,
        ),
        None => rough(Interval::new(0.0, 1.0), true),
    }
}

fn binary<const N: usize>(op: BinOp, a: &Slot<N>, b: &Slot<N>, exponent: Option<f64>) -> Slot<N> {
    // if_else_zero ignores its second argument where the first is surely 0.
    if op == BinOp::IfElseZero {
        if !a.ok {
            return Slot::bad();
        }
        return match truth(a.j.v) {
            Some(false) => with(Jet::flat(Interval::ZERO), true, true),
            Some(true) => *b,
            None => rough(b.j.v.hull(Interval::ZERO), b.ok),
        };
    }
    if !a.ok || !b.ok {
        return Slot::bad();
    }
    let sm = a.smooth && b.smooth;
    let (u, w) = (&a.j, &b.j);
    let (x, y) = (u.v, w.v);
    match op {
        BinOp::Add => with(u.add(w), true, sm),
        BinOp::Sub => with(u.sub(w), true, sm),
        BinOp::Mul => with(u.mul(w), true, sm),
        BinOp::Div => with(u.div(w), !y.contains_zero(), sm),
        BinOp::Pow => {
            if x.lo > 0.0 {
                // xʸ = exp(y ln x); the value from the corners is tighter.
                let ln = unary(UnOp::Log, a);
                let e = unary(UnOp::Exp, &with(w.mul(&ln.j), true, sm));
                let mut j = e.j;
                j.v = x.pow(y).intersect(e.j.v).unwrap_or(j.v);
                with(j, true, sm)
            } else if x.lo >= 0.0 && y.lo > 0.0 {
                rough(x.pow(y), true)
            } else {
                Slot::bad()
            }
        }
        BinOp::ConstPow => {
            let Some(e) = exponent else {
                return Slot::bad();
            };
            if e == e.trunc() && e.abs() < 1e9 {
                let n = e as i32;
                let ok = n >= 0 || !x.contains_zero();
                if n == 0 {
                    return with(Jet::flat(Interval::ONE), true, true);
                }
                let f0 = x.powi(n);
                let f1 = x.powi(n - 1).mul(Interval::point(f64::from(n)));
                let f2 = if n == 1 {
                    Interval::ZERO
                } else {
                    x.powi(n - 2)
                        .mul(Interval::point(f64::from(n) * f64::from(n - 1)))
                };
                with(u.chain(f0, f1, f2), ok, sm)
            } else if x.lo > 0.0 {
                let ey = Interval::point(e);
                let f0 = x.pow(ey);
                let f1 = x.pow(Interval::point(e - 1.0)).mul(ey);
                let f2 = x
                    .pow(Interval::point(e - 2.0))
                    .mul(ey.mul(Interval::point(e - 1.0)));
                with(u.chain(f0, f1, f2), true, sm)
            } else if x.lo >= 0.0 && e > 0.0 {
                rough(x.pow(Interval::point(e)), true)
            } else {
                Slot::bad()
            }
        }
        BinOp::Atan2 => {
            // atan2(a, b) is the angle of the point (b, a): here x = a, y = b.
            if y.lo > 0.0 {
                let q = unary(UnOp::Atan, &with(u.div(w), true, sm));
                with(q.j, true, sm)
            } else if x.lo > 0.0 {
                let q = unary(UnOp::Atan, &with(w.div(u), true, sm));
                let half = Jet::constant(PI_IV.mul(Interval::point(0.5)));
                with(half.sub(&q.j), true, sm)
            } else if x.hi < 0.0 {
                let q = unary(UnOp::Atan, &with(w.div(u), true, sm));
                let half = Jet::constant(PI_IV.mul(Interval::point(-0.5)));
                with(half.sub(&q.j), true, sm)
            } else if x.contains_zero() && y.contains_zero() {
                Slot::bad()
            } else {
                // y < 0 with x across 0: the branch cut.
                rough(Interval::new(-PI_IV.hi, PI_IV.hi), true)
            }
        }
        BinOp::Hypot => {
            let v = x.hypot(y);
            if x.contains_zero() && y.contains_zero() {
                // Not differentiable at the origin.
                rough(v, true)
            } else {
                // √(a² + b²) as a jet, its value the tighter enclosure of `Interval::hypot`.
                let s = unary(UnOp::Sqrt, &with(u.sq().add(&w.sq()), true, sm));
                let mut j = s.j;
                j.v = v.intersect(j.v).unwrap_or(v);
                with(j, true, s.smooth)
            }
        }
        BinOp::Fmin | BinOp::Fmax => {
            let min = op == BinOp::Fmin;
            if x.hi <= y.lo {
                if min {
                    *a
                } else {
                    *b
                }
            } else if y.hi <= x.lo {
                if min {
                    *b
                } else {
                    *a
                }
            } else {
                rough(if min { x.min(y) } else { x.max(y) }, true)
            }
        }
        BinOp::Fmod => {
            if y.contains_zero() {
                return Slot::bad();
            }
            let t = x.div(y);
            let (tl, th) = (t.lo.trunc(), t.hi.trunc());
            if y.is_point() && tl == th && t.is_finite() {
                with(u.sub(&w.scale(Interval::point(tl))), true, sm)
            } else {
                let m = y.mag();
                rough(
                    Interval::new(x.lo.max(-m).min(0.0), x.hi.min(m).max(0.0)),
                    true,
                )
            }
        }
        BinOp::Copysign => {
            let abs = unary(UnOp::Fabs, a);
            if y.lo > 0.0 {
                abs
            } else if y.hi < 0.0 {
                with(abs.j.neg(), abs.ok, abs.smooth)
            } else {
                let m = x.mag();
                rough(Interval::new(-m, m), true)
            }
        }
        BinOp::Lt => decided(if x.hi < y.lo {
            Some(true)
        } else if x.lo >= y.hi {
            Some(false)
        } else {
            None
        }),
        BinOp::Le => decided(if x.hi <= y.lo {
            Some(true)
        } else if x.lo > y.hi {
            Some(false)
        } else {
            None
        }),
        BinOp::Eq | BinOp::Ne => {
            let eq = if x.is_point() && y.is_point() && x.lo == y.lo {
                Some(true)
            } else if x.intersect(y).is_none() {
                Some(false)
            } else {
                None
            };
            decided(if op == BinOp::Eq { eq } else { eq.map(|e| !e) })
        }
        BinOp::And => decided(match (truth(x), truth(y)) {
            (Some(false), _) | (_, Some(false)) => Some(false),
            (Some(true), Some(true)) => Some(true),
            _ => None,
        }),
        BinOp::Or => decided(match (truth(x), truth(y)) {
            (Some(true), _) | (_, Some(true)) => Some(true),
            (Some(false), Some(false)) => Some(false),
            _ => None,
        }),
        BinOp::IfElseZero => unreachable!("handled above"),
    }
}
