//! `idapbc verify --certify`: the closed loop's conditions proved over the whole domain box
//! of the `q` inputs by interval branch and bound, and a region of attraction
//! (docs/certificate.md; the mathematics in docs/math/certificate.md).
//!
//! Each check proves its condition, refutes it with a witness point, or leaves it unknown
//! within the limits:
//!
//! * `M_d_positive`: trace and determinant of `M_d(q)` with certified positive lower bounds;
//!   the margin is the smallest certified lower bound of `λ_min(M_d)`.
//! * `denominators_nonzero`: every operation of the law's functions (role `control`) stays in
//!   its domain and every value is finite, at every state of the declared domain.
//! * `potential_minimum`: `∇V_d(q*) ∋ 0`, `∇²V_d > 0` on a box `B` around `q*` (strictly
//!   convex there), and `V_d > V_d(q*)` on the rest of the domain.
//! * `dissipation`: `R_d = K_v G Gᵀ + sym(D M⁻¹ M_d) ⪰ 0`, so that `Ḣ_d = −yᵀ R_d y ≤ 0` with
//!   `y = M_d⁻¹ p` along (16) (docs/math/general.md §3).
//! * `critical_points`: `∇V_d ≠ 0` on the region of attraction's sublevel set outside `B`.
//! * each residual function: proved by the design engine (`identically_zero`), or zero in
//!   the graph, or else bounded (`unknown`, with the bound reached) or refuted where its
//!   relative residual is certainly above 1e-9.
//!
//! With the first four proved, the region of attraction: the largest `c` with `V_d ≥ c` on
//! the domain's boundary, and the largest rest displacement of the guarded input inside it.

use std::time::{Duration, Instant};

use idapbc_codegen::interface;
use idapbc_codegen::ir::{BinOp, Function, InputId, InputRole, Model, Node, ParamKind, Role, UnOp};
use serde::ser::SerializeMap;
use serde::Serialize;

use crate::bnb::{self, Boxn, Limits, Proof, Step};
use crate::error::VerifyError;
use crate::interval::Interval;
use crate::jet::{taylor, Jet};
use crate::sampled::{residual_outputs, REL_TOL};
use crate::tape::{self, Slot, Tape};

/// The `format` of a certificate file.
pub const FORMAT: &str = "idapbc-certificate";
/// Its `version`.
pub const VERSION: u32 = 1;
/// The name of the function the dissipation check reads (docs/graph-format.md).
pub const R_D: &str = "R_d";
/// The standard desired potential.
pub const V_D: &str = "V_d";

/// The damping the certificate assumes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Damping {
    /// The model's friction, as given.
    Model,
    /// No plant friction: every physical parameter of `R_d`'s `friction` that may be 0 is set
    /// to 0 (a stated assumption, never a silent one).
    None,
}

/// The limits of a certificate.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// The most boxes one check may evaluate.
    pub max_boxes: u64,
    /// The most boxes a residual's bound may evaluate.
    pub residual_boxes: u64,
    /// The time limit of the whole certificate.
    pub time: Duration,
    /// The damping assumed.
    pub damping: Damping,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            max_boxes: 1_000_000,
            residual_boxes: 20_000,
            time: Duration::from_secs(600),
            damping: Damping::Model,
        }
    }
}

/// A check's result.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Holds at every point of the domain.
    Proved,
    /// Fails at the witness.
    Refuted,
    /// Neither, within the limits.
    Unknown,
}

/// Named coordinates, written as a JSON object in the model's order.
#[derive(Clone, Debug, PartialEq)]
pub struct Named(pub Vec<(String, f64)>);

impl Serialize for Named {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

/// Where a condition fails.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Witness {
    /// The state (the function's inputs, by name).
    pub point: Named,
    /// For `dissipation`: the direction `y = M_d⁻¹ p` in which `Ḣ_d > 0`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub direction: Option<Vec<f64>>,
    /// For `denominators_nonzero`: the function and node.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub function: Option<String>,
    /// Its node index in the JSON.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub node: Option<usize>,
    /// A certified enclosure of the failing quantity at the point.
    pub value: [f64; 2],
    /// What the value is.
    pub detail: String,
}

/// One condition.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Check {
    /// Its name.
    pub name: String,
    /// What it states.
    pub statement: String,
    /// Proved, refuted or unknown.
    pub status: Status,
    /// A certified number that says how strongly it holds (per check: docs/certificate.md).
    pub margin: Option<f64>,
    /// Where it fails, if refuted.
    pub witness: Option<Witness>,
    /// What the result means.
    pub message: String,
    /// Boxes evaluated.
    pub boxes: u64,
    /// Seconds spent.
    pub seconds: f64,
}

/// An input's declared domain.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DomainEntry {
    /// The input.
    pub name: String,
    /// Its role.
    pub role: String,
    /// Its unit.
    pub unit: String,
    /// `[lo, hi]`.
    pub domain: [f64; 2],
}

/// `rest_bound`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RestBound {
    /// The guarded input.
    pub input: String,
    /// From rest, with the other coordinates at `q*`, every `|input − q*| ≤ value` starts
    /// inside the region of attraction.
    pub value: f64,
}

/// What the region of attraction rests on.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Roa {
    /// `V_d(q*)`, enclosed: the level of the equilibrium itself.
    pub v_d_star: [f64; 2],
    /// The smallest value of `V_d` found on the boundary (an upper bound of its minimum
    /// there; `roa_level` is the certified lower bound).
    pub boundary_min_upper: f64,
    /// Where.
    pub boundary_min_at: Named,
    /// Whether convergence to `(q*, 0)` is proved, or rests on an assumption (stated).
    pub convergence: String,
    /// Whether the closed loop is (16): the residual checks' verdict. The region is a
    /// statement about (16), which the law gives where the matching residuals vanish.
    pub matching: String,
}

/// A parameter value the certificate used.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParamValue {
    /// The parameter.
    pub name: String,
    /// Its value.
    pub value: f64,
}

/// The certificate (`CERT.json`, docs/certificate.schema.json).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Certificate {
    /// Always [`FORMAT`].
    pub format: &'static str,
    /// Always [`VERSION`].
    pub version: u32,
    /// The model's name.
    pub model: String,
    /// The design sources' hash the model file records.
    pub script_sha256: String,
    /// The model file's own hash.
    pub model_sha256: String,
    /// The damping assumed.
    pub damping: Damping,
    /// The parameters set to 0 by `--damping none`.
    pub zeroed_parameters: Vec<String>,
    /// Every parameter value used.
    pub parameters: Vec<ParamValue>,
    /// The inputs' declared domains (the box the certificate covers).
    pub domain: Vec<DomainEntry>,
    /// The equilibrium.
    pub q_star: Named,
    /// The conditions.
    pub checks: Vec<Check>,
    /// The region of attraction's level `c`, if certified: every state in the domain with
    /// `H_d < c` and `q` in the component of `{V_d < c}` that contains `q*` stays in it.
    pub roa_level: Option<f64>,
    /// Its meaning from rest.
    pub rest_bound: Option<RestBound>,
    /// What the region of attraction rests on.
    pub roa: Option<Roa>,
    /// The limits it ran with.
    pub max_boxes: u64,
    /// The residual bounds' box limit.
    pub residual_boxes: u64,
    /// The time limit, in seconds.
    pub time_limit: f64,
    /// Boxes evaluated, in all.
    pub boxes: u64,
    /// Seconds, in all.
    pub seconds: f64,
}

impl Certificate {
    /// True when every condition is proved.
    pub fn all_proved(&self) -> bool {
        self.checks.iter().all(|c| c.status == Status::Proved)
    }

    /// The check of that name.
    pub fn check(&self, name: &str) -> Option<&Check> {
        self.checks.iter().find(|c| c.name == name)
    }
}

/// A quantity over a box `X` and at its center `c`: both jets, whether it is defined on `X`
/// and at `c`, and whether it is C² on `X`.
#[derive(Clone, Copy, Debug)]
struct Q {
    x: Jet<2>,
    c: Jet<2>,
    ok_x: bool,
    ok_c: bool,
    smooth: bool,
}

impl Q {
    fn of(sx: &Slot<2>, sc: &Slot<2>) -> Q {
        Q {
            x: sx.j,
            c: sc.j,
            ok_x: sx.ok,
            ok_c: sc.ok,
            smooth: sx.smooth,
        }
    }
    fn zip(&self, o: &Q, f: impl Fn(&Jet<2>, &Jet<2>) -> Jet<2>) -> Q {
        Q {
            x: f(&self.x, &o.x),
            c: f(&self.c, &o.c),
            ok_x: self.ok_x && o.ok_x,
            ok_c: self.ok_c && o.ok_c,
            smooth: self.smooth && o.smooth,
        }
    }
    fn add(&self, o: &Q) -> Q {
        self.zip(o, |a, b| a.add(b))
    }
    fn sub(&self, o: &Q) -> Q {
        self.zip(o, |a, b| a.sub(b))
    }
    fn mul(&self, o: &Q) -> Q {
        self.zip(o, |a, b| a.mul(b))
    }
    fn sq(&self) -> Q {
        let mut q = self.mul(self);
        q.x.v = self.x.v.sq();
        q.c.v = self.c.v.sq();
        q
    }
    fn scale(&self, k: f64) -> Q {
        let k = Interval::point(k);
        Q {
            x: self.x.scale(k),
            c: self.c.scale(k),
            ..*self
        }
    }
    /// The enclosure over the box `b` (center `c`).
    fn enclose(&self, b: &[Interval], c: &[f64]) -> Interval {
        if !self.ok_x {
            return Interval::ENTIRE;
        }
        if self.smooth && self.ok_c {
            taylor(&self.x, &self.c, &[b[0], b[1]], &[c[0], c[1]])
        } else {
            self.x.v
        }
    }
}

/// The smallest eigenvalue of a symmetric 2×2 with trace `≤ t_hi` and determinant `≥ d_lo > 0`,
/// bounded below: `λ_min = det/λ_max`, and `λ_max` grows with the trace and falls with the
/// determinant.
fn lambda_min_lo(t_hi: f64, d_lo: f64) -> f64 {
    let t = Interval::point(t_hi);
    let half = t.mul(Interval::point(0.5));
    let disc = half.sq().sub(Interval::point(d_lo));
    let disc = Interval::new(disc.lo.max(0.0), disc.hi.max(0.0));
    let lmax = half.add(disc.sqrt());
    Interval::point(d_lo).div(Interval::point(lmax.hi)).lo
}

fn point_box(c: &[f64]) -> Boxn {
    c.iter().map(|&v| Interval::point(v)).collect()
}

fn iv(x: Interval) -> [f64; 2] {
    [x.lo, x.hi]
}

fn inside(b: &[Interval], outer: &[Interval]) -> bool {
    b.iter()
        .zip(outer)
        .all(|(x, o)| o.lo <= x.lo && x.hi <= o.hi)
}

/// Everything the checks share.
struct Ctx<'m> {
    model: &'m Model,
    params: Vec<f64>,
    q: Vec<InputId>,
    qdom: Boxn,
    start: Instant,
    deadline: Instant,
    opts: Options,
}

impl<'m> Ctx<'m> {
    fn limits(&self, max_boxes: u64) -> Limits {
        Limits {
            max_boxes,
            deadline: self.deadline,
        }
    }

    fn named(&self, f: &Function, c: &[f64]) -> Named {
        Named(
            f.inputs
                .iter()
                .zip(c)
                .map(|(&i, &v)| (self.model.input(i).name.clone(), v))
                .collect(),
        )
    }

    /// The function `name`, whose inputs must be the `q` inputs.
    fn q_function(&self, name: &str, why: &str) -> Result<&'m Function, VerifyError> {
        let f = self
            .model
            .function(name)
            .ok_or_else(|| VerifyError::MissingFunction {
                name: name.into(),
                why: why.into(),
            })?;
        if f.inputs != self.q {
            return Err(VerifyError::BadFunction {
                function: name.into(),
                reason: "its inputs must be the model's q inputs, in order".into(),
            });
        }
        Ok(f)
    }

    fn tape(&self, f: &'m Function) -> Result<Tape<'m>, VerifyError> {
        Tape::new(self.model, f, &self.params)
    }
}

/// The output `name` of shape `rows × cols`.
fn output(t: &Tape, name: &str, rows: u32, cols: u32) -> Result<usize, VerifyError> {
    let k = t.output(name).ok_or_else(|| VerifyError::BadFunction {
        function: t.f.name.clone(),
        reason: format!("needs an output `{name}`"),
    })?;
    let o = &t.f.outputs[k];
    if (o.rows, o.cols) != (rows, cols) {
        return Err(VerifyError::BadFunction {
            function: t.f.name.clone(),
            reason: format!(
                "output `{name}` must be {rows}×{cols}, not {}×{}",
                o.rows, o.cols
            ),
        });
    }
    Ok(k)
}

/// Evaluates a `q` function over `b` and at its center; returns both slot vectors.
fn eval_xc(t: &Tape, b: &[Interval]) -> (Vec<Slot<2>>, Vec<Slot<2>>, Vec<f64>) {
    let c = bnb::center(b);
    let (mut sx, mut sc) = (Vec::new(), Vec::new());
    t.eval::<2>(&point_box(&c), &mut sc);
    t.eval_centered::<2>(b, &c, &sc, &mut sx);
    (sx, sc, c)
}

fn entry(t: &Tape, k: usize, i: usize, sx: &[Slot<2>], sc: &[Slot<2>]) -> Q {
    let id = t.f.outputs[k].nodes[i].index();
    Q::of(&sx[id], &sc[id])
}

struct Timer(Instant);
impl Timer {
    fn secs(&self) -> f64 {
        self.0.elapsed().as_secs_f64()
    }
}

fn unknown_message(why: &str, b: &[Interval], names: &[String]) -> String {
    let at: Vec<String> = names
        .iter()
        .zip(b)
        .map(|(n, x)| format!("{n} ∈ [{:.6}, {:.6}]", x.lo, x.hi))
        .collect();
    format!("unknown: {why}, undecided near {}", at.join(", "))
}

/// `M_d_positive`.
fn check_md(ctx: &Ctx) -> Result<Check, VerifyError> {
    let timer = Timer(Instant::now());
    let f = ctx.q_function(interface::M_D, "M_d_positive checks it")?;
    let t = ctx.tape(f)?;
    let k = output(&t, interface::M_D, 2, 2)?;
    let deps = t.output_deps(k);
    let names = q_names(ctx);
    let (proof, boxes) = bnb::prove(ctx.qdom.clone(), ctx.limits(ctx.opts.max_boxes), |b| {
        let (sx, sc, c) = eval_xc(&t, b);
        let m = |i| entry(&t, k, i, &sx, &sc);
        let (a, d) = (m(0), m(3));
        let off = m(1).add(&m(2)).scale(0.5);
        let tr = a.add(&d);
        let det = a.mul(&d).sub(&off.sq());
        let (te, de) = (tr.enclose(b, &c), det.enclose(b, &c));
        if te.lo > 0.0 && de.lo > 0.0 {
            return Step::Done(lambda_min_lo(te.hi, de.lo));
        }
        if det.ok_c && tr.ok_c && (det.c.v.hi <= 0.0 || tr.c.v.hi <= 0.0) {
            return Step::Refuted(Witness {
                point: ctx.named(f, &c),
                direction: None,
                function: None,
                node: None,
                value: iv(det.c.v),
                detail: "det M_d (≤ 0: M_d is not positive definite here)".into(),
            });
        }
        Step::Split(deps)
    });
    let statement = "M_d(q) > 0 at every q of the domain: trace and determinant have certified positive lower bounds".to_string();
    Ok(match proof {
        Proof::Proved(m) => Check {
            name: "M_d_positive".into(),
            statement,
            status: Status::Proved,
            margin: Some(m),
            witness: None,
            message: format!("proved: λ_min(M_d) ≥ {m:.6e} on the whole domain"),
            boxes,
            seconds: timer.secs(),
        },
        Proof::Refuted(w) => Check {
            name: "M_d_positive".into(),
            statement,
            status: Status::Refuted,
            margin: Some(w.value[1]),
            message: format!(
                "refuted: det M_d ∈ [{:.6e}, {:.6e}] at {}",
                w.value[0],
                w.value[1],
                show(&w.point)
            ),
            witness: Some(w),
            boxes,
            seconds: timer.secs(),
        },
        Proof::Unknown(why, b) => Check {
            name: "M_d_positive".into(),
            statement,
            status: Status::Unknown,
            margin: None,
            witness: None,
            message: unknown_message(&why, &b, &names),
            boxes,
            seconds: timer.secs(),
        },
    })
}

fn q_names(ctx: &Ctx) -> Vec<String> {
    ctx.q
        .iter()
        .map(|&i| ctx.model.input(i).name.clone())
        .collect()
}

fn show(p: &Named) -> String {
    p.0.iter()
        .map(|(n, v)| format!("{n} = {v:.9}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The arguments of a node whose op has a restricted domain, if it has one.
fn domain_args(n: &Node, f: &Function) -> Option<Vec<usize>> {
    match *n {
        Node::Unary(
            UnOp::Inv | UnOp::Log | UnOp::Sqrt | UnOp::Asin | UnOp::Acos | UnOp::Tan,
            a,
        ) => Some(vec![a.index()]),
        Node::Binary(op, a, b) => match op {
            BinOp::Div | BinOp::Fmod => Some(vec![b.index()]),
            BinOp::Pow | BinOp::Atan2 => Some(vec![a.index(), b.index()]),
            BinOp::ConstPow => match f.graph[b] {
                Node::Const(e) if e.value() >= 0.0 && e.value() == e.value().trunc() => None,
                _ => Some(vec![a.index()]),
            },
            _ => None,
        },
        _ => None,
    }
}

fn surely_undefined(n: &Node, s: &[Slot<0>]) -> bool {
    match *n {
        Node::Unary(op, a) => s[a.index()].ok && tape::surely_undefined_unary(op, s[a.index()].j.v),
        Node::Binary(op, a, b) => {
            s[a.index()].ok
                && s[b.index()].ok
                && tape::surely_undefined_binary(op, s[a.index()].j.v, s[b.index()].j.v)
        }
        _ => false,
    }
}

fn op_name(n: &Node) -> &'static str {
    match *n {
        Node::Unary(op, _) => op.name(),
        Node::Binary(op, _, _) => op.name(),
        _ => "leaf",
    }
}

/// `denominators_nonzero`; also whether some domain condition of the law depends on an input
/// that is not a `q` (then the region of attraction would need that input bounded too).
fn check_denominators(ctx: &Ctx) -> Result<(Check, bool), VerifyError> {
    let timer = Timer(Instant::now());
    let mut boxes = 0;
    let mut margin = f64::INFINITY;
    let mut depends_on_rates = false;
    let statement = "every operation of the law's functions (role control) stays in its domain (denominators ≠ 0, logarithm arguments > 0, square-root arguments ≥ 0, …) and every value is finite, at every state of the declared domain".to_string();
    let laws: Vec<&Function> = ctx
        .model
        .functions
        .iter()
        .filter(|f| f.role == Role::Control)
        .collect();
    if laws.is_empty() {
        return Err(VerifyError::MissingFunction {
            name: "(any of role control)".into(),
            why: "denominators_nonzero checks the law".into(),
        });
    }
    for f in laws {
        let t = ctx.tape(f)?;
        let qmask: u32 = f
            .inputs
            .iter()
            .enumerate()
            .filter(|(_, i)| ctx.q.contains(i))
            .fold(0, |m, (k, _)| m | (1 << k));
        for n in f.graph.nodes() {
            if let Some(args) = domain_args(n, f) {
                if args.iter().any(|&a| t.deps[a] & !qmask != 0) {
                    depends_on_rates = true;
                }
            }
        }
        let root: Boxn = f
            .inputs
            .iter()
            .map(|&i| {
                let [lo, hi] = ctx.model.input(i).domain;
                Interval::new(lo, hi)
            })
            .collect();
        let names: Vec<String> = f
            .inputs
            .iter()
            .map(|&i| ctx.model.input(i).name.clone())
            .collect();
        let outs: Vec<usize> = f
            .outputs
            .iter()
            .flat_map(|o| o.nodes.iter().map(|id| id.index()))
            .collect();
        let (proof, n) = bnb::prove(root, ctx.limits(ctx.opts.max_boxes), |b| {
            let mut s = Vec::new();
            t.eval::<0>(b, &mut s);
            if outs.iter().all(|&o| s[o].ok) {
                let m = f
                    .graph
                    .nodes()
                    .iter()
                    .filter_map(|n| match *n {
                        Node::Binary(BinOp::Div, _, d) | Node::Unary(UnOp::Inv, d) => {
                            Some(s[d.index()].j.v.mig())
                        }
                        _ => None,
                    })
                    .fold(f64::INFINITY, f64::min);
                return Step::Done(m);
            }
            // The first node that fails while its arguments are fine.
            let culprit = f
                .graph
                .nodes()
                .iter()
                .enumerate()
                .find(|(i, n)| !s[*i].ok && n.children().all(|c| s[c.index()].ok));
            let Some((ci, cn)) = culprit else {
                return Step::Split(u32::MAX);
            };
            let mask = cn.children().fold(0u32, |m, c| m | t.deps[c.index()]);
            // A witness: the center, a corner, or a sign change of the denominator.
            if let Some(w) = undefined_witness(ctx, f, &t, b, ci) {
                return Step::Refuted(w);
            }
            Step::Split(mask)
        });
        boxes += n;
        match proof {
            Proof::Proved(m) => margin = margin.min(m),
            Proof::Refuted(w) => {
                return Ok((
                    Check {
                        name: "denominators_nonzero".into(),
                        statement,
                        status: Status::Refuted,
                        margin: None,
                        message: format!(
                            "refuted: in `{}`, node {} ({}) leaves its domain at {}: {}",
                            f.name,
                            w.node.unwrap_or(0),
                            w.detail,
                            show(&w.point),
                            format_args!("[{:.6e}, {:.6e}]", w.value[0], w.value[1])
                        ),
                        witness: Some(w),
                        boxes,
                        seconds: timer.secs(),
                    },
                    depends_on_rates,
                ))
            }
            Proof::Unknown(why, b) => {
                return Ok((
                    Check {
                        name: "denominators_nonzero".into(),
                        statement,
                        status: Status::Unknown,
                        margin: None,
                        witness: None,
                        message: format!("in `{}`: {}", f.name, unknown_message(&why, &b, &names)),
                        boxes,
                        seconds: timer.secs(),
                    },
                    depends_on_rates,
                ))
            }
        }
    }
    Ok((
        Check {
            name: "denominators_nonzero".into(),
            statement,
            status: Status::Proved,
            margin: Some(margin),
            witness: None,
            message: format!(
                "proved for every function of role control; every |denominator| ≥ {margin:.6e}{}",
                if depends_on_rates {
                    " (some domain condition depends on a rate or ζ: proved on their declared domains only)"
                } else {
                    " (every domain condition depends on q only)"
                }
            ),
            boxes,
            seconds: timer.secs(),
        },
        depends_on_rates,
    ))
}

/// A point of `b` where node `ci` of `f` is surely undefined: the center, a corner, or (for
/// a denominator that is continuous on `b` and has opposite signs at two points) a point by
/// bisection where it changes sign, which the intermediate value theorem makes a zero.
fn undefined_witness(
    ctx: &Ctx,
    f: &Function,
    t: &Tape,
    b: &[Interval],
    ci: usize,
) -> Option<Witness> {
    let node = f.graph.nodes()[ci];
    let mut s = Vec::new();
    let at = |p: &[f64], s: &mut Vec<Slot<0>>| {
        t.eval::<0>(&point_box(p), s);
    };
    let mut pts = vec![bnb::center(b)];
    let dims: Vec<usize> = (0..b.len())
        .filter(|&i| {
            b[i].width() > 0.0 && node.children().any(|c| t.deps[c.index()] & (1 << i) != 0)
        })
        .collect();
    if dims.len() <= 4 {
        for mask in 0..(1u32 << dims.len()) {
            let mut p = bnb::center(b);
            for (k, &d) in dims.iter().enumerate() {
                p[d] = if mask & (1 << k) != 0 {
                    b[d].hi
                } else {
                    b[d].lo
                };
            }
            pts.push(p);
        }
    }
    let wit = |p: &[f64], v: Interval, detail: String| Witness {
        point: ctx.named(f, p),
        direction: None,
        function: Some(f.name.clone()),
        node: Some(ci),
        value: iv(v),
        detail,
    };
    let arg = |s: &[Slot<0>]| {
        node.children()
            .last()
            .map_or(Interval::ENTIRE, |c| s[c.index()].j.v)
    };
    for p in &pts {
        at(p, &mut s);
        if surely_undefined(&node, &s) {
            return Some(wit(
                p,
                arg(&s),
                format!("`{}` of an argument outside its domain", op_name(&node)),
            ));
        }
    }
    // A sign change of a denominator that is continuous on the box.
    let den = match node {
        Node::Binary(BinOp::Div | BinOp::Fmod, _, d) | Node::Unary(UnOp::Inv, d) => d.index(),
        _ => return None,
    };
    let mut sb = Vec::new();
    t.eval::<0>(b, &mut sb);
    if !(sb[den].ok && sb[den].smooth) {
        return None;
    }
    let sign = |p: &[f64], s: &mut Vec<Slot<0>>| -> Option<bool> {
        at(p, s);
        let v = s[den].j.v;
        (s[den].ok && !v.contains_zero()).then_some(v.lo > 0.0)
    };
    let signed: Vec<(Vec<f64>, bool)> = pts
        .iter()
        .filter_map(|p| sign(p, &mut s).map(|g| (p.clone(), g)))
        .collect();
    let pos = signed.iter().find(|(_, g)| *g)?;
    let neg = signed.iter().find(|(_, g)| !*g)?;
    // Bisect the segment between a point where the denominator is < 0 and one where it is
    // > 0; it keeps a point of each sign, so a zero stays between them.
    let (mut lo, mut hi) = (neg.0.clone(), pos.0.clone());
    for _ in 0..80 {
        let mid: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| 0.5 * a + 0.5 * b).collect();
        if mid == lo || mid == hi {
            break;
        }
        match sign(&mid, &mut s) {
            Some(true) => hi = mid,
            Some(false) => lo = mid,
            None => break,
        }
    }
    let mid: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| 0.5 * a + 0.5 * b).collect();
    at(&mid, &mut s);
    let v = s[den].j.v;
    let gap = lo
        .iter()
        .zip(&hi)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    Some(wit(
        &mid,
        v,
        format!(
            "`{}` whose denominator is continuous on a box of the domain and has opposite signs at two points {gap:.1e} apart around this one: it is 0 between them",
            op_name(&node)
        ),
    ))
}

/// What `potential_minimum` established about the neighbourhood of `q*`.
struct Ball {
    /// The box `B` around `q*` on which `∇²V_d > 0`.
    b: Boxn,
    /// `V_d(q*)`, enclosed.
    vstar: Interval,
}

/// `potential_minimum`.
fn check_potential(ctx: &Ctx, qstar: &[f64]) -> Result<(Check, Option<Ball>), VerifyError> {
    let timer = Timer(Instant::now());
    let f = ctx.q_function(V_D, "potential_minimum checks it")?;
    let t = ctx.tape(f)?;
    let k = output(&t, V_D, 1, 1)?;
    let id = f.outputs[k].nodes[0].index();
    let deps = t.output_deps(k);
    let statement = "q* is the strict minimum of V_d on the domain: ∇V_d(q*) = 0, ∇²V_d > 0 on a box B around q* (so V_d is strictly convex there) and V_d(q) > V_d(q*) on the rest of the domain".to_string();
    let names = q_names(ctx);
    let mk = |status, margin, witness, message: String, boxes| Check {
        name: "potential_minimum".into(),
        statement: statement.clone(),
        status,
        margin,
        witness,
        message,
        boxes,
        seconds: timer.secs(),
    };
    if !inside(&point_box(qstar), &ctx.qdom) {
        return Ok((
            mk(
                Status::Refuted,
                None,
                None,
                "refuted: q* is outside the domain".into(),
                0,
            ),
            None,
        ));
    }
    let mut s = Vec::new();
    t.eval::<2>(&point_box(qstar), &mut s);
    let at = s[id];
    let wit = |v: Interval, detail: &str| Witness {
        point: ctx.named(f, qstar),
        direction: None,
        function: None,
        node: None,
        value: iv(v),
        detail: detail.into(),
    };
    if !at.ok {
        return Ok((
            mk(
                Status::Unknown,
                None,
                None,
                "unknown: V_d could not be evaluated at q*".into(),
                1,
            ),
            None,
        ));
    }
    for g in at.j.g {
        if !g.contains_zero() {
            return Ok((
                mk(
                    Status::Refuted,
                    None,
                    Some(wit(g, "a component of ∇V_d(q*)")),
                    format!(
                        "refuted: ∇V_d(q*) has a component in [{:.3e}, {:.3e}]",
                        g.lo, g.hi
                    ),
                    1,
                ),
                None,
            ));
        }
    }
    let h = at.j.h;
    let hdet = h[0][0].mul(h[1][1]).sub(h[0][1].sq());
    if h[0][0].hi <= 0.0 || hdet.hi <= 0.0 {
        return Ok((
            mk(
                Status::Refuted,
                None,
                Some(wit(hdet, "det ∇²V_d(q*)")),
                "refuted: ∇²V_d(q*) is not positive definite".into(),
                1,
            ),
            None,
        ));
    }
    let grad_exact = at.j.g.iter().all(|g| g.is_zero());
    let mut boxes = 1;
    // The largest box around q* on which the Hessian is certified positive definite.
    let widths: Vec<f64> = ctx.qdom.iter().map(|x| x.width()).collect();
    let mut ball = None;
    for shift in [4, 6, 8, 10, 12, 14, 16] {
        let rho = f64::from(1u32 << shift).recip();
        let b: Boxn = ctx
            .qdom
            .iter()
            .zip(qstar)
            .zip(&widths)
            .map(|((d, &q), &w)| Interval::new((q - rho * w).max(d.lo), (q + rho * w).min(d.hi)))
            .collect();
        let (p, n) = bnb::prove::<()>(b.clone(), ctx.limits(4096), |x| {
            let mut s = Vec::new();
            t.eval::<2>(x, &mut s);
            let v = s[id];
            if !v.ok || !v.smooth {
                return Step::Split(deps);
            }
            let h = v.j.h;
            let d = h[0][0].mul(h[1][1]).sub(h[0][1].sq());
            if h[0][0].lo > 0.0 && d.lo > 0.0 {
                Step::Done(lambda_min_lo(h[0][0].add(h[1][1]).hi, d.lo))
            } else {
                Step::Split(deps)
            }
        });
        boxes += n;
        if let Proof::Proved(l) = p {
            ball = Some((b, rho, l));
            break;
        }
    }
    let Some((bball, rho, curv)) = ball else {
        return Ok((
            mk(
                Status::Unknown,
                None,
                None,
                "unknown: ∇²V_d > 0 could not be proved on any box around q*".into(),
                boxes,
            ),
            None,
        ));
    };
    let vstar = at.j.v;
    let (proof, n) = bnb::prove(ctx.qdom.clone(), ctx.limits(ctx.opts.max_boxes), |b| {
        if inside(b, &bball) {
            return Step::Done(f64::INFINITY);
        }
        let (sx, sc, c) = eval_xc(&t, b);
        let v = Q::of(&sx[id], &sc[id]);
        let e = v.enclose(b, &c);
        if e.lo > vstar.hi {
            return Step::Done(Interval::point(e.lo).sub(Interval::point(vstar.hi)).lo);
        }
        let cb = point_box(&c);
        if v.ok_c && v.c.v.hi < vstar.lo && !inside(&cb, &bball) {
            return Step::Refuted(Witness {
                point: ctx.named(f, &c),
                direction: None,
                function: None,
                node: None,
                value: iv(v.c.v),
                detail: "V_d here, below V_d(q*)".into(),
            });
        }
        Step::Split(deps)
    });
    boxes += n;
    let ball_desc = format!(
        "B = q* ± {rho} × the domain's widths, on which λ_min(∇²V_d) ≥ {curv:.3e}; ∇V_d(q*) {}",
        if grad_exact {
            "= 0 exactly"
        } else {
            "∋ 0 (enclosed)"
        }
    );
    Ok(match proof {
        // With ∇V_d(q*) only enclosed around 0, V_d's minimum is in B but not proved at q*.
        Proof::Proved(m) if !grad_exact => (
            mk(
                Status::Unknown,
                Some(m),
                None,
                format!("unknown: V_d − V_d(q*) ≥ {m:.6e} outside B and V_d is strictly convex on B, but ∇V_d(q*) is not proved 0, so the minimum in B may be beside q*; {ball_desc}"),
                boxes,
            ),
            None,
        ),
        Proof::Proved(m) => (
            mk(
                Status::Proved,
                Some(m),
                None,
                format!("proved: V_d − V_d(q*) ≥ {m:.6e} outside B; {ball_desc}"),
                boxes,
            ),
            Some(Ball { b: bball, vstar }),
        ),
        Proof::Refuted(w) => (
            mk(
                Status::Refuted,
                Some(w.value[1] - vstar.lo),
                None,
                format!(
                    "refuted: V_d ∈ [{:.6e}, {:.6e}] < V_d(q*) at {}",
                    w.value[0],
                    w.value[1],
                    show(&w.point)
                ),
                boxes,
            ),
            None,
        )
            .map_witness(w),
        Proof::Unknown(why, b) => (
            mk(
                Status::Unknown,
                None,
                None,
                unknown_message(&why, &b, &names),
                boxes,
            ),
            None,
        ),
    })
}

trait MapWitness {
    fn map_witness(self, w: Witness) -> Self;
}
impl MapWitness for (Check, Option<Ball>) {
    fn map_witness(mut self, w: Witness) -> Self {
        self.0.witness = Some(w);
        self
    }
}

/// What `dissipation` established.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Dissipation {
    /// `R_d > 0`: `Ḣ_d < 0` unless `p = 0`.
    Definite,
    /// `R_d = K_v G Gᵀ ⪰ 0`, rank one: `Ḣ_d = 0` along `Gᵀ y = 0`.
    RankOne,
    /// Not proved.
    No,
}

/// `dissipation`.
fn check_dissipation(ctx: &Ctx) -> Result<(Check, Dissipation), VerifyError> {
    let timer = Timer(Instant::now());
    let statement = "R_d(q) = K_v G Gᵀ + sym(D M⁻¹ M_d) ⪰ 0 at every q of the domain, so that Ḣ_d = −yᵀ R_d y ≤ 0 (y = M_d⁻¹ p) along the closed loop (16) of plain IDA-PBC".to_string();
    let names = q_names(ctx);
    let mk = |status, margin, witness, message: String, boxes| Check {
        name: "dissipation".into(),
        statement: statement.clone(),
        status,
        margin,
        witness,
        message,
        boxes,
        seconds: timer.secs(),
    };
    let Some(f) = ctx.model.function(R_D) else {
        return Ok((
            mk(Status::Unknown, None, None, format!("unknown: the model file has no function `{R_D}` (written by the design engine since it exports the dissipation of (16)): regenerate it"), 0),
            Dissipation::No,
        ));
    };
    let f = ctx.q_function(&f.name, "dissipation")?;
    let t = ctx.tape(f)?;
    let kg = output(&t, "damping_gain", 1, 1)?;
    let kgv = output(&t, "G", 2, 1)?;
    let kf = output(&t, "friction", 2, 2)?;
    let kp = output(&t, "G_perp_D", 1, 2)?;
    let deps = t.output_deps(kg) | t.output_deps(kgv) | t.output_deps(kf);
    // Is the friction exactly 0 on the whole domain, is it matched (G⊥ D = 0)? Decided on
    // boxes, since a single enclosure of the whole domain may not be defined.
    let val = |k: usize, i: usize, s: &[Slot<0>]| s[t.f.outputs[k].nodes[i].index()].j.v;
    let zero_everywhere = |k: usize, n: usize| -> (bool, u64) {
        let (p, boxes) = bnb::prove::<()>(
            ctx.qdom.clone(),
            ctx.limits(ctx.opts.max_boxes.min(4096)),
            |b| {
                let mut s = Vec::new();
                t.eval::<0>(b, &mut s);
                let ok = t.f.outputs[k].nodes.iter().all(|id| s[id.index()].ok);
                if ok && (0..n).all(|i| val(k, i, &s).is_zero()) {
                    Step::Done(0.0)
                } else if ok {
                    Step::Refuted(())
                } else {
                    Step::Split(t.culprit_mask(&s).unwrap_or(u32::MAX))
                }
            },
        );
        (matches!(p, Proof::Proved(_)), boxes)
    };
    let (frictionless, b1) = zero_everywhere(kf, 4);
    let (matched, b2) = zero_everywhere(kp, 2);
    let mut s0 = Vec::new();
    t.eval::<0>(&point_box(&bnb::center(&ctx.qdom)), &mut s0);
    let gain = val(kg, 0, &s0);
    // K_v is a parameter: one value, wherever it is read.
    if frictionless && t.output_deps(kg) == 0 {
        return Ok(if gain.lo >= 0.0 {
            (
                mk(Status::Proved, Some(0.0), None, format!("proved: the friction is 0, so R_d = K_v G Gᵀ ⪰ 0 with K_v ∈ [{:.6e}, {:.6e}]: Ḣ_d = −K_v (Gᵀ y)² ≤ 0 (rank one: no decrease along Gᵀ y = 0)", gain.lo, gain.hi), b1 + b2),
                Dissipation::RankOne,
            )
        } else {
            (
                mk(Status::Refuted, None, None, "refuted: K_v < 0".into(), 1),
                Dissipation::No,
            )
        });
    }
    let friction_note = if matched {
        "the friction is matched (G⊥ D = 0: along G), so the law could cancel it with G⁺ D M⁻¹ p; the law is the design's and is not changed".to_string()
    } else {
        "the plant's friction is not matched (G⊥ D ≠ 0): it acts in the coordinate the actuator cannot reach, where damping injection adds nothing (a known obstacle of IDA-PBC, docs/math/certificate.md); `--damping none` certifies the frictionless plant".to_string()
    };
    let (proof, boxes) = bnb::prove(ctx.qdom.clone(), ctx.limits(ctx.opts.max_boxes), |b| {
        let (sx, sc, c) = eval_xc(&t, b);
        let e = |k, i| entry(&t, k, i, &sx, &sc);
        let (g, g1, g2) = (e(kg, 0), e(kgv, 0), e(kgv, 1));
        let f01 = e(kf, 1).add(&e(kf, 2)).scale(0.5);
        let r00 = g.mul(&g1.sq()).add(&e(kf, 0));
        let r01 = g.mul(&g1.mul(&g2)).add(&f01);
        let r11 = g.mul(&g2.sq()).add(&e(kf, 3));
        let tr = r00.add(&r11);
        let det = r00.mul(&r11).sub(&r01.sq());
        let (te, de) = (tr.enclose(b, &c), det.enclose(b, &c));
        if te.lo > 0.0 && de.lo > 0.0 {
            return Step::Done(lambda_min_lo(te.hi, de.lo));
        }
        if r00.ok_c && r01.ok_c && r11.ok_c {
            // Candidate directions: the f64 eigenvector of the smaller eigenvalue, and G⊥ᵀ.
            let (a, bb, d) = (r00.c.v.mid(), r01.c.v.mid(), r11.c.v.mid());
            let (gm1, gm2) = (g1.c.v.mid(), g2.c.v.mid());
            let lmin = 0.5 * (a + d) - (0.25 * (a - d) * (a - d) + bb * bb).sqrt();
            let eig = if bb.abs() > 0.0 {
                [bb, lmin - a]
            } else if a <= d {
                [1.0, 0.0]
            } else {
                [0.0, 1.0]
            };
            for y in [eig, [-gm2, gm1]] {
                let n = (y[0] * y[0] + y[1] * y[1]).sqrt();
                if !(n > 0.0 && n.is_finite()) {
                    continue;
                }
                let y = [y[0] / n, y[1] / n];
                let (y0, y1) = (Interval::point(y[0]), Interval::point(y[1]));
                let quad = y0
                    .sq()
                    .mul(r00.c.v)
                    .add(y0.mul(y1).mul(r01.c.v).twice())
                    .add(y1.sq().mul(r11.c.v));
                if quad.hi < 0.0 {
                    let mut sp = Vec::new();
                    t.eval::<0>(&point_box(&c), &mut sp);
                    let gpd: Vec<String> = (0..2)
                        .map(|i| {
                            let v = val(kp, i, &sp);
                            format!("{:.3e}", v.mid())
                        })
                        .collect();
                    return Step::Refuted(Witness {
                        point: ctx.named(f, &c),
                        direction: Some(y.to_vec()),
                        function: None,
                        node: None,
                        value: iv(quad),
                        detail: format!("yᵀ R_d y for |y| = 1 (< 0: Ḣ_d > 0 for p = M_d y); Gᵀ y = {:.3e}, G⊥ D = ({})", gm1 * y[0] + gm2 * y[1], gpd.join(", ")),
                    });
                }
            }
        }
        Step::Split(deps)
    });
    Ok(match proof {
        Proof::Proved(m) => (
            mk(Status::Proved, Some(m), None, format!("proved: λ_min(R_d) ≥ {m:.6e} > 0 on the whole domain: Ḣ_d < 0 unless p = 0; {friction_note}"), boxes + b1 + b2),
            Dissipation::Definite,
        ),
        Proof::Refuted(w) => (
            mk(
                Status::Refuted,
                Some(w.value[1]),
                None,
                format!("refuted: yᵀ R_d y ∈ [{:.6e}, {:.6e}] at {} with y = ({:.6}, {:.6}); {}", w.value[0], w.value[1], show(&w.point), w.direction.as_ref().map_or(0.0, |d| d[0]), w.direction.as_ref().map_or(0.0, |d| d[1]), friction_note),
                boxes + b1 + b2,
            )
            .with_witness(w),
            Dissipation::No,
        ),
        Proof::Unknown(why, b) => (mk(Status::Unknown, None, None, format!("{}; {friction_note}", unknown_message(&why, &b, &names)), boxes + b1 + b2), Dissipation::No),
    })
}

trait WithWitness {
    fn with_witness(self, w: Witness) -> Self;
}
impl WithWitness for Check {
    fn with_witness(mut self, w: Witness) -> Self {
        self.witness = Some(w);
        self
    }
}

/// A residual function's check.
fn check_residual(ctx: &Ctx, f: &Function) -> Result<Check, VerifyError> {
    let timer = Timer(Instant::now());
    let (kr, ks) = residual_outputs(f)?;
    let statement = format!(
        "{} ({}): every entry of `residual` is identically 0 on the domain",
        f.name, f.equation
    );
    let mk = |status, margin, witness, message: String, boxes| Check {
        name: f.name.clone(),
        statement: statement.clone(),
        status,
        margin,
        witness,
        message,
        boxes,
        seconds: timer.secs(),
    };
    let t = ctx.tape(f)?;
    let root: Boxn = f
        .inputs
        .iter()
        .map(|&i| {
            let [lo, hi] = ctx.model.input(i).domain;
            Interval::new(lo, hi)
        })
        .collect();
    let rnodes: Vec<usize> = f.outputs[kr].nodes.iter().map(|i| i.index()).collect();
    let snodes: Vec<usize> = f.outputs[ks].nodes.iter().map(|i| i.index()).collect();
    // A proof at the defaults holds only there (the friction's parameters, which the design
    // kept symbolic, excepted): with other parameters the residual is bounded like one the
    // design did not prove.
    let friction = friction_parameters(ctx.model);
    let at_defaults = ctx
        .model
        .params
        .iter()
        .zip(ctx.params.iter().zip(ctx.model.default_params()))
        .all(|(p, (v, d))| *v == d || friction.contains(&p.name));
    let claim = match f.identically_zero {
        Some(idapbc_codegen::ir::ZeroProof::SympyAtDefaults) if !at_defaults => None,
        other => other,
    };
    if let Some(p) = claim {
        // The design's proof is of the graph it wrote: a graph changed since (by hand, or by
        // a tool) must not keep the claim. A grid of points, each enclosed, checks it.
        if let Some(w) = contradicted(ctx, f, &t, &root, &rnodes, &snodes) {
            let at = show(&w.point);
            let rel = w.value[0];
            return Ok(mk(
                Status::Refuted,
                Some(rel),
                None,
                format!(
                    "refuted: the file claims `identically_zero`, but the relative residual is ≥ {rel:.3e} > {REL_TOL:e} at {at}: the graph is not the one the design engine proved"
                ),
                0,
            )
            .with_witness(w));
        }
        return Ok(mk(
            Status::Proved,
            None,
            None,
            format!(
                "proved by the design: every entry is identically 0 ({}; consistent at every point of a grid)",
                match p {
                    idapbc_codegen::ir::ZeroProof::Structural =>
                        "a structural zero of CasADi's graph",
                    idapbc_codegen::ir::ZeroProof::Sympy => "sympy simplified it to 0",
                    idapbc_codegen::ir::ZeroProof::SympyAtDefaults =>
                        "sympy simplified it to 0 with every parameter at its default, the parameters here",
                }
            ),
            0,
        ));
    }
    let mut s = Vec::new();
    t.eval::<0>(&root, &mut s);
    if rnodes.iter().all(|&i| s[i].ok && s[i].j.v.is_zero()) {
        return Ok(mk(
            Status::Proved,
            Some(0.0),
            None,
            "proved: every entry of `residual` is the constant 0 in the graph".into(),
            1,
        ));
    }
    let lim = ctx.limits(ctx.opts.residual_boxes.min(ctx.opts.max_boxes));
    let n = f.inputs.len();
    let r = match n {
        1 => bound_residual::<1>(ctx, f, &t, root, &rnodes, &snodes, lim),
        2 => bound_residual::<2>(ctx, f, &t, root, &rnodes, &snodes, lim),
        3 => bound_residual::<3>(ctx, f, &t, root, &rnodes, &snodes, lim),
        4 => bound_residual::<4>(ctx, f, &t, root, &rnodes, &snodes, lim),
        _ => bound_residual::<0>(ctx, f, &t, root, &rnodes, &snodes, lim),
    };
    Ok(match r {
        Bound::Refuted(w, boxes) => mk(Status::Refuted, Some(w.value[0]), None, format!("refuted: the relative residual is ≥ {:.3e} > {REL_TOL:e} at {}", w.value[0], show(&w.point)), boxes).with_witness(w),
        Bound::Bounded { upper, attained, scale, boxes, converged } => mk(
            Status::Unknown,
            Some(upper),
            None,
            format!(
                "bounded, not proved: |residual| ≤ {upper:.3e} on the whole domain (≥ {attained:.3e} attained; the terms that cancel reach {scale:.3e}){}; interval arithmetic cannot prove an identity: the design engine's `identically_zero` does",
                if converged { "" } else { ", the bound at the box limit" }
            ),
            boxes,
        ),
        Bound::Undefined(boxes) => mk(Status::Unknown, None, None, "unknown: the residual could not be evaluated on the whole domain".into(), boxes),
    })
}

enum Bound {
    Refuted(Witness, u64),
    Bounded {
        upper: f64,
        attained: f64,
        scale: f64,
        boxes: u64,
        converged: bool,
    },
    Undefined(u64),
}

/// A point of a grid over the function's box (5 per input for up to 2 inputs, else 3: the
/// ends and the middle) where the residual's enclosure is certainly not 0 relative to its
/// scale, as `bound_residual` refutes: the witness against a stale `identically_zero`.
fn contradicted(
    ctx: &Ctx,
    f: &Function,
    t: &Tape,
    root: &Boxn,
    rnodes: &[usize],
    snodes: &[usize],
) -> Option<Witness> {
    let per: usize = if root.len() <= 2 { 5 } else { 3 };
    let total = per.pow(root.len() as u32);
    let mut s = Vec::new();
    for k in 0..total {
        let mut rest = k;
        let point: Vec<f64> = root
            .iter()
            .map(|iv| {
                let j = rest % per;
                rest /= per;
                iv.lo + (iv.hi - iv.lo) * j as f64 / (per - 1) as f64
            })
            .collect();
        let b: Boxn = point.iter().map(|&x| Interval::point(x)).collect();
        t.eval::<0>(&b, &mut s);
        for (&ri, &si) in rnodes.iter().zip(snodes) {
            let (r, sc) = (&s[ri], &s[si]);
            if r.ok && sc.ok && r.j.v.mig() > REL_TOL * sc.j.v.mag() {
                let rel = Interval::point(r.j.v.mig())
                    .div(Interval::point(sc.j.v.mag()))
                    .lo;
                return Some(Witness {
                    point: ctx.named(f, &point),
                    direction: None,
                    function: None,
                    node: Some(ri),
                    value: [rel, f64::MAX],
                    detail: "relative residual |residual| / scale, enclosed (lower bound)".into(),
                });
            }
        }
    }
    None
}

#[allow(clippy::too_many_arguments)]
fn bound_residual<const N: usize>(
    ctx: &Ctx,
    f: &Function,
    t: &Tape,
    root: Boxn,
    rnodes: &[usize],
    snodes: &[usize],
    lim: Limits,
) -> Bound {
    let deps = rnodes.iter().fold(0u32, |m, &i| m | t.deps[i]);
    let mut refuted: Option<Witness> = None;
    let mut scale: f64 = 0.0;
    let result = bnb::minimize(
        vec![root],
        lim,
        |lower, upper| -lower <= 2.0 * -upper || -lower <= 1e-300,
        |b| {
            let c = bnb::center(b);
            let (mut sx, mut sc) = (Vec::new(), Vec::new());
            t.eval::<N>(&tape::center_box(b, &c, N), &mut sc);
            t.eval_centered::<N>(b, &c, &sc, &mut sx);
            let mut ub: f64 = 0.0;
            let mut lb: f64 = 0.0;
            for (&ri, &si) in rnodes.iter().zip(snodes) {
                let (x, p) = (&sx[ri], &sc[ri]);
                if !x.ok || !p.ok {
                    let mask = t.culprit_mask(&sx).filter(|&m| m != 0).unwrap_or(deps);
                    return (f64::NEG_INFINITY, f64::INFINITY, c, mask);
                }
                let e = if N > 0 && x.smooth {
                    let bx: [Interval; N] = core::array::from_fn(|i| b[i]);
                    let cx: [f64; N] = core::array::from_fn(|i| c[i]);
                    taylor(&x.j, &p.j, &bx, &cx)
                } else {
                    x.j.v
                };
                ub = ub.max(e.mag());
                lb = lb.max(p.j.v.mig());
                scale = scale.max(sx[si].j.v.mag().min(f64::MAX));
                let sp = sc[si].j.v;
                if sc[si].ok && p.j.v.mig() > REL_TOL * sp.mag() && refuted.is_none() {
                    let rel = Interval::point(p.j.v.mig())
                        .div(Interval::point(sp.mag()))
                        .lo;
                    refuted = Some(Witness {
                        point: ctx.named(f, &c),
                        direction: None,
                        function: None,
                        node: Some(ri),
                        value: [
                            rel,
                            if sp.mig() > 0.0 {
                                Interval::point(p.j.v.mag())
                                    .div(Interval::point(sp.mig()))
                                    .hi
                            } else {
                                f64::MAX
                            },
                        ],
                        detail: "relative residual |residual| / scale, enclosed".into(),
                    });
                    return (f64::NEG_INFINITY, f64::INFINITY, c, 0);
                }
            }
            (-ub, -lb, c, deps)
        },
    );
    if let Some(w) = refuted {
        return Bound::Refuted(w, result.boxes);
    }
    if result.lower == f64::NEG_INFINITY {
        return Bound::Undefined(result.boxes);
    }
    Bound::Bounded {
        upper: -result.lower,
        attained: -result.upper,
        scale,
        boxes: result.boxes,
        converged: result.converged,
    }
}

/// The region of attraction and `critical_points`.
struct RoaResult {
    level: Option<f64>,
    rest: Option<RestBound>,
    roa: Option<Roa>,
    critical: Check,
}

fn region_of_attraction(
    ctx: &Ctx,
    qstar: &[f64],
    ball: Option<&Ball>,
    preconditions: Result<Dissipation, String>,
) -> Result<RoaResult, VerifyError> {
    let timer = Timer(Instant::now());
    let statement = "∇V_d ≠ 0 on the region of attraction's sublevel set {V_d < c} outside B: q* is the only critical point of V_d there".to_string();
    let names = q_names(ctx);
    let mk = |status, margin, message: String, boxes| Check {
        name: "critical_points".into(),
        statement: statement.clone(),
        status,
        margin,
        witness: None,
        message,
        boxes,
        seconds: timer.secs(),
    };
    let none = |why: String| RoaResult {
        level: None,
        rest: None,
        roa: None,
        critical: mk(Status::Unknown, None, format!("not computed: {why}"), 0),
    };
    let (diss, ball) = match (preconditions, ball) {
        (Ok(d), Some(b)) => (d, b),
        (Err(why), _) => return Ok(none(why)),
        (Ok(_), None) => return Ok(none("potential_minimum is not proved".into())),
    };
    let f = ctx.q_function(V_D, "the region of attraction")?;
    let t = ctx.tape(f)?;
    let k = output(&t, V_D, 1, 1)?;
    let id = f.outputs[k].nodes[0].index();
    let deps = t.output_deps(k);
    let vstar = ball.vstar;
    // The level: a certified lower bound of min V_d over the boundary of the domain.
    let mut faces = Vec::new();
    for i in 0..ctx.qdom.len() {
        for end in [ctx.qdom[i].lo, ctx.qdom[i].hi] {
            let mut b = ctx.qdom.clone();
            b[i] = Interval::point(end);
            faces.push(b);
        }
    }
    let enclose = |b: &[Interval]| -> Option<(Interval, Interval, Vec<f64>)> {
        let (sx, sc, c) = eval_xc(&t, b);
        let v = Q::of(&sx[id], &sc[id]);
        (v.ok_x && v.ok_c).then(|| (v.enclose(b, &c), v.c.v, c))
    };
    let min = bnb::minimize(
        faces,
        ctx.limits(ctx.opts.max_boxes),
        |lo, up| up - lo <= 1e-6 * (up - vstar.hi).abs().max(1e-300),
        |b| match enclose(b) {
            Some((e, at_c, c)) => (e.lo, at_c.hi, c, deps),
            None => (f64::NEG_INFINITY, f64::INFINITY, bnb::center(b), deps),
        },
    );
    let mut boxes = min.boxes;
    let c = min.lower;
    if c.partial_cmp(&vstar.hi) != Some(std::cmp::Ordering::Greater) {
        return Ok(RoaResult {
            critical: mk(Status::Unknown, None, format!("not computed: V_d on the domain's boundary is not certified above V_d(q*) (certified ≥ {c:.6e}, V_d(q*) ≤ {:.6e})", vstar.hi), boxes),
            ..none(String::new())
        });
    }
    // critical_points over {V_d < c} outside the ball.
    let (proof, n) = bnb::prove::<()>(ctx.qdom.clone(), ctx.limits(ctx.opts.max_boxes), |b| {
        if inside(b, &ball.b) {
            return Step::Done(f64::INFINITY);
        }
        let (sx, sc, cc) = eval_xc(&t, b);
        let v = Q::of(&sx[id], &sc[id]);
        if v.enclose(b, &cc).lo >= c {
            return Step::Done(f64::INFINITY);
        }
        if v.ok_x && v.ok_c {
            let mut best: f64 = 0.0;
            for i in 0..2 {
                let mut g = v.x.g[i];
                if v.smooth {
                    let mut mv = v.c.g[i];
                    for j in 0..2 {
                        mv = mv.add(v.x.h[i][j].mul(b[j].sub(Interval::point(cc[j]))));
                    }
                    g = g.intersect(mv).unwrap_or(g);
                }
                best = best.max(g.mig());
            }
            if best > 0.0 {
                return Step::Done(best);
            }
        }
        Step::Split(deps)
    });
    boxes += n;
    let critical = match proof {
        Proof::Proved(m) => mk(Status::Proved, Some(m), format!("proved: on {{V_d < {c:.6e}}} outside B, some component of ∇V_d stays ≥ {m:.3e} in magnitude"), boxes),
        Proof::Refuted(()) => unreachable!("critical_points has no refutation"),
        Proof::Unknown(why, b) => mk(Status::Unknown, None, unknown_message(&why, &b, &names), boxes),
    };
    // rest_bound along the first guarded q input.
    let guarded = ctx.q.iter().position(|&i| ctx.model.input(i).guarded);
    let rest = guarded.map(|g| {
        let mut reach = f64::INFINITY;
        for dir in [1.0f64, -1.0] {
            let len = if dir > 0.0 {
                ctx.qdom[g].hi - qstar[g]
            } else {
                qstar[g] - ctx.qdom[g].lo
            };
            let mut certified = 0.0;
            let mut stack = vec![(0.0, len)];
            let mut evals = 0u64;
            while let Some((s0, s1)) = stack.pop() {
                evals += 1;
                let off = Interval::new(s0, s1);
                let mut b = point_box(qstar);
                b[g] = if dir > 0.0 {
                    Interval::point(qstar[g]).add(off)
                } else {
                    Interval::point(qstar[g]).sub(off)
                };
                let b: Boxn = b
                    .iter()
                    .zip(&ctx.qdom)
                    .map(|(x, d)| x.intersect(*d).unwrap_or(*x))
                    .collect();
                match enclose(&b) {
                    Some((e, _, _)) if e.hi < c => {
                        certified = s1;
                        continue;
                    }
                    Some((e, _, _)) if e.lo >= c => break,
                    _ => {}
                }
                if s1 - s0 <= 1e-9 * len || evals > 100_000 {
                    break;
                }
                let m = 0.5 * (s0 + s1);
                stack.push((m, s1));
                stack.push((s0, m));
            }
            reach = reach.min(certified);
        }
        RestBound {
            input: ctx.model.input(ctx.q[g]).name.clone(),
            value: reach,
        }
    });
    let convergence = match (diss, critical.status) {
        (Dissipation::Definite, Status::Proved) => "proved: Ḣ_d < 0 unless p = 0, and q* is V_d's only critical point in the set, so by LaSalle every solution that starts in it converges to (q*, 0)".to_string(),
        (Dissipation::RankOne, Status::Proved) => "LaSalle: every solution that starts in the set stays in it and converges to the largest invariant set in {Gᵀ M_d⁻¹ p = 0}; that this set is {(q*, 0)} (the detectability of the passive output Gᵀ M_d⁻¹ p) is assumed, not proved".to_string(),
        _ => "the set is positively invariant (H_d does not increase in it); convergence is not proved: critical_points is not proved".to_string(),
    };
    Ok(RoaResult {
        level: Some(c),
        rest,
        roa: Some(Roa {
            v_d_star: iv(vstar),
            boundary_min_upper: min.upper,
            boundary_min_at: ctx.named(f, &min.at),
            convergence,
            matching: String::new(),
        }),
        critical,
    })
}

/// The physical parameters of `R_d`'s `friction` output whose constraint admits 0: the
/// plant's friction, which `--damping none` sets to 0.
pub fn friction_parameters(model: &Model) -> Vec<String> {
    let Some(f) = model.function(R_D) else {
        return Vec::new();
    };
    let Some(k) = f.outputs.iter().position(|o| o.name == "friction") else {
        return Vec::new();
    };
    // The parameters each node depends on.
    let mut deps: Vec<Vec<usize>> = Vec::with_capacity(f.graph.len());
    for n in f.graph.nodes() {
        let d = match *n {
            Node::Param(p) => vec![p.index()],
            Node::Unary(_, a) => deps[a.index()].clone(),
            Node::Binary(_, a, b) => {
                let mut v = deps[a.index()].clone();
                v.extend(&deps[b.index()]);
                v.sort_unstable();
                v.dedup();
                v
            }
            _ => Vec::new(),
        };
        deps.push(d);
    }
    let mut used: Vec<usize> = f.outputs[k]
        .nodes
        .iter()
        .flat_map(|id| deps[id.index()].clone())
        .collect();
    used.sort_unstable();
    used.dedup();
    used.into_iter()
        .filter(|&p| {
            let d = &model.params[p];
            d.kind == ParamKind::Physical && d.constraint.holds(0.0)
        })
        .map(|p| model.params[p].name.clone())
        .collect()
}

/// Runs every check of the certificate for `model` with parameter values `params`.
pub fn certify(model: &Model, params: &[f64], opts: &Options) -> Result<Certificate, VerifyError> {
    let start = Instant::now();
    let iface = model
        .interface
        .as_ref()
        .ok_or_else(|| VerifyError::Unsupported {
            reason: "the model's inputs declare no roles, so it has no q inputs".into(),
        })?;
    if iface.q.len() != 2 {
        return Err(VerifyError::Unsupported {
            reason: format!(
                "{} q inputs; the certificate is for two (2-DOF systems)",
                iface.q.len()
            ),
        });
    }
    let mut params = params.to_vec();
    let zeroed = match opts.damping {
        Damping::Model => Vec::new(),
        Damping::None => {
            if model.function(R_D).is_none() {
                return Err(VerifyError::MissingFunction {
                    name: R_D.into(),
                    why:
                        "--damping none finds the friction parameters through its `friction` output"
                            .into(),
                });
            }
            let z = friction_parameters(model);
            for name in &z {
                if let Some(i) = model.params.iter().position(|p| &p.name == name) {
                    params[i] = 0.0;
                }
            }
            z
        }
    };
    let qdom: Boxn = iface
        .q
        .iter()
        .map(|&i| {
            let [lo, hi] = model.input(i).domain;
            Interval::new(lo, hi)
        })
        .collect();
    let ctx = Ctx {
        model,
        params: params.clone(),
        q: iface.q.clone(),
        qdom,
        start,
        deadline: start + opts.time,
        opts: *opts,
    };
    let qs = crate::sampled::q_star(model, &params);
    if qs.len() != 2 {
        return Err(VerifyError::MissingFunction {
            name: interface::PREDICTIONS.into(),
            why: "q* is its output `x_iida` at d = 0".into(),
        });
    }
    let qstar: Vec<f64> = qs.iter().map(|(_, v)| *v).collect();

    let md = check_md(&ctx)?;
    let (den, rates) = check_denominators(&ctx)?;
    let (pot, ball) = check_potential(&ctx, &qstar)?;
    let (diss, kind) = check_dissipation(&ctx)?;
    let pre = if md.status != Status::Proved {
        Err("M_d_positive is not proved".to_string())
    } else if den.status != Status::Proved {
        Err("denominators_nonzero is not proved".to_string())
    } else if rates {
        Err("a domain condition of the law depends on a rate or ζ, which the region of attraction does not bound".to_string())
    } else if pot.status != Status::Proved {
        Err("potential_minimum is not proved".to_string())
    } else if diss.status != Status::Proved {
        Err(match diss.status {
            Status::Refuted => {
                "dissipation is refuted; --damping none certifies the frictionless plant"
                    .to_string()
            }
            _ => "dissipation is not proved".to_string(),
        })
    } else {
        Ok(kind)
    };
    let roa = region_of_attraction(&ctx, &qstar, ball.as_ref(), pre)?;
    let mut checks = vec![md, den, pot, diss, roa.critical];
    for f in model.functions.iter().filter(|f| f.role == Role::Residual) {
        checks.push(check_residual(&ctx, f)?);
    }
    let mut roa_info = roa.roa;
    if let Some(r) = roa_info.as_mut() {
        let open: Vec<&str> = checks
            .iter()
            .filter(|k| k.name.starts_with("res_") && k.status != Status::Proved)
            .map(|k| k.name.as_str())
            .collect();
        r.matching = if open.is_empty() {
            "proved: every matching residual is proved zero, so the law gives the closed loop (16)"
                .into()
        } else {
            format!(
                "assumed: the law gives the closed loop (16) where the matching residuals vanish, and {} {} bounded here, not proved identically zero (the design engine's identically_zero proves them)",
                open.join(", "),
                if open.len() == 1 { "is" } else { "are" }
            )
        };
    }
    let boxes = checks.iter().map(|c| c.boxes).sum();
    Ok(Certificate {
        format: FORMAT,
        version: VERSION,
        model: model.name.clone(),
        script_sha256: model.generator.script_sha256.clone(),
        model_sha256: model.sha256.clone(),
        damping: opts.damping,
        zeroed_parameters: zeroed,
        parameters: model
            .params
            .iter()
            .zip(&params)
            .map(|(p, &v)| ParamValue {
                name: p.name.clone(),
                value: v,
            })
            .collect(),
        domain: model
            .inputs
            .iter()
            .filter(|i| i.role != Some(InputRole::D))
            .map(|i| DomainEntry {
                name: i.name.clone(),
                role: i.role.map_or("none", InputRole::name).into(),
                unit: i.unit.clone(),
                domain: i.domain,
            })
            .collect(),
        q_star: Named(qs),
        checks,
        roa_level: roa.level,
        rest_bound: roa.rest,
        roa: roa_info,
        max_boxes: opts.max_boxes,
        residual_boxes: opts.residual_boxes,
        time_limit: opts.time.as_secs_f64(),
        boxes,
        seconds: ctx.start.elapsed().as_secs_f64(),
    })
}
