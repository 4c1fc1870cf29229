//! What the checks share: quantities over a box and at its center, the context, and the
//! small helpers of the messages.

use std::time::Instant;

use idapbc_codegen::ir::{Function, InputId, Model};

use crate::bnb::{self, Boxn, Limits};
use crate::error::VerifyError;
use crate::interval::Interval;
use crate::jet::{taylor, Jet};
use crate::tape::{Slot, Tape};

use super::*;

/// A quantity over a box `X` and at its center `c`: both jets, whether it is defined on `X`
/// and at `c`, and whether it is C² on `X`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Q {
    pub(crate) x: Jet<2>,
    pub(crate) c: Jet<2>,
    pub(crate) ok_x: bool,
    pub(crate) ok_c: bool,
    pub(crate) smooth: bool,
}

impl Q {
    pub(crate) fn of(sx: &Slot<2>, sc: &Slot<2>) -> Q {
        Q {
            x: sx.j,
            c: sc.j,
            ok_x: sx.ok,
            ok_c: sc.ok,
            smooth: sx.smooth,
        }
    }
    pub(crate) fn zip(&self, o: &Q, f: impl Fn(&Jet<2>, &Jet<2>) -> Jet<2>) -> Q {
        Q {
            x: f(&self.x, &o.x),
            c: f(&self.c, &o.c),
            ok_x: self.ok_x && o.ok_x,
            ok_c: self.ok_c && o.ok_c,
            smooth: self.smooth && o.smooth,
        }
    }
    pub(crate) fn add(&self, o: &Q) -> Q {
        self.zip(o, |a, b| a.add(b))
    }
    pub(crate) fn sub(&self, o: &Q) -> Q {
        self.zip(o, |a, b| a.sub(b))
    }
    pub(crate) fn mul(&self, o: &Q) -> Q {
        self.zip(o, |a, b| a.mul(b))
    }
    pub(crate) fn sq(&self) -> Q {
        let mut q = self.mul(self);
        q.x.v = self.x.v.sq();
        q.c.v = self.c.v.sq();
        q
    }
    /// A constant (exact, smooth, defined everywhere).
    pub(crate) fn constant(v: f64) -> Q {
        let j = Jet::constant(Interval::point(v));
        Q {
            x: j,
            c: j,
            ok_x: true,
            ok_c: true,
            smooth: true,
        }
    }
    /// `self / o`, defined where the denominator's enclosure excludes 0.
    pub(crate) fn div(&self, o: &Q) -> Q {
        let mut r = self.zip(o, |a, b| a.div(b));
        r.ok_x &= !o.x.v.contains_zero();
        r.ok_c &= !o.c.v.contains_zero();
        r.smooth &= r.ok_x;
        r
    }
    pub(crate) fn scale(&self, k: f64) -> Q {
        let k = Interval::point(k);
        Q {
            x: self.x.scale(k),
            c: self.c.scale(k),
            ..*self
        }
    }
    /// The enclosure over the box `b` (center `c`).
    pub(crate) fn enclose(&self, b: &[Interval], c: &[f64]) -> Interval {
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
pub(crate) fn lambda_min_lo(t_hi: f64, d_lo: f64) -> f64 {
    let t = Interval::point(t_hi);
    let half = t.mul(Interval::point(0.5));
    let disc = half.sq().sub(Interval::point(d_lo));
    let disc = Interval::new(disc.lo.max(0.0), disc.hi.max(0.0));
    let lmax = half.add(disc.sqrt());
    Interval::point(d_lo).div(Interval::point(lmax.hi)).lo
}

pub(crate) fn point_box(c: &[f64]) -> Boxn {
    c.iter().map(|&v| Interval::point(v)).collect()
}

pub(crate) fn iv(x: Interval) -> [f64; 2] {
    [x.lo, x.hi]
}

pub(crate) fn inside(b: &[Interval], outer: &[Interval]) -> bool {
    b.iter()
        .zip(outer)
        .all(|(x, o)| o.lo <= x.lo && x.hi <= o.hi)
}

/// The boxes one check may still evaluate, all its searches together: `--max-boxes` is a
/// strict limit per check.
pub(crate) struct Budget {
    left: std::cell::Cell<u64>,
}

impl Budget {
    pub(crate) fn new(max: u64) -> Budget {
        Budget {
            left: std::cell::Cell::new(max),
        }
    }
    /// The limit of the next search: at most `n`, at most what is left.
    pub(crate) fn take(&self, n: u64) -> u64 {
        n.min(self.left.get())
    }
    /// A search evaluated `n` boxes.
    pub(crate) fn spend(&self, n: u64) {
        self.left.set(self.left.get().saturating_sub(n));
    }
}

/// Everything the checks share.
pub(crate) struct Ctx<'m> {
    pub(crate) model: &'m Model,
    pub(crate) params: Vec<f64>,
    pub(crate) q: Vec<InputId>,
    pub(crate) qdom: Boxn,
    pub(crate) start: Instant,
    pub(crate) deadline: Instant,
    pub(crate) opts: Options,
}

impl<'m> Ctx<'m> {
    pub(crate) fn limits(&self, max_boxes: u64) -> Limits {
        Limits {
            max_boxes,
            deadline: self.deadline,
        }
    }

    /// The value of the parameter of that name.
    pub(crate) fn param(&self, name: &str) -> Option<f64> {
        self.model
            .params
            .iter()
            .position(|p| p.name == name)
            .map(|i| self.params[i])
    }

    /// A point of the `q` inputs, by name.
    pub(crate) fn named_q(&self, c: &[f64]) -> Named {
        Named(
            self.q
                .iter()
                .zip(c)
                .map(|(&i, &v)| (self.model.input(i).name.clone(), v))
                .collect(),
        )
    }

    pub(crate) fn named(&self, f: &Function, c: &[f64]) -> Named {
        Named(
            f.inputs
                .iter()
                .zip(c)
                .map(|(&i, &v)| (self.model.input(i).name.clone(), v))
                .collect(),
        )
    }

    /// The function `name`, whose inputs must be the `q` inputs.
    pub(crate) fn q_function(&self, name: &str, why: &str) -> Result<&'m Function, VerifyError> {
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

    pub(crate) fn tape(&self, f: &'m Function) -> Result<Tape<'m>, VerifyError> {
        Tape::new(self.model, f, &self.params)
    }
}

/// The output `name` of shape `rows × cols`.
pub(crate) fn output(t: &Tape, name: &str, rows: u32, cols: u32) -> Result<usize, VerifyError> {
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
pub(crate) fn eval_xc(t: &Tape, b: &[Interval]) -> (Vec<Slot<2>>, Vec<Slot<2>>, Vec<f64>) {
    let c = bnb::center(b);
    let (mut sx, mut sc) = (Vec::new(), Vec::new());
    t.eval::<2>(&point_box(&c), &mut sc);
    t.eval_centered::<2>(b, &c, &sc, &mut sx);
    (sx, sc, c)
}

pub(crate) fn entry(t: &Tape, k: usize, i: usize, sx: &[Slot<2>], sc: &[Slot<2>]) -> Q {
    let id = t.f.outputs[k].nodes[i].index();
    Q::of(&sx[id], &sc[id])
}

pub(crate) struct Timer(pub(crate) Instant);
impl Timer {
    pub(crate) fn secs(&self) -> f64 {
        self.0.elapsed().as_secs_f64()
    }
}

/// A check begun: its name, its statement and its clock. Every way a check ends builds its
/// [`Check`] here, so that the check modules do not each spell the struct out.
pub(crate) struct Begun {
    name: String,
    statement: String,
    timer: Timer,
}

impl Begun {
    pub(crate) fn new(name: impl Into<String>, statement: String, timer: Timer) -> Self {
        Begun {
            name: name.into(),
            statement,
            timer,
        }
    }

    /// The check's result, with the seconds since it began.
    pub(crate) fn end(
        &self,
        status: Status,
        margin: Option<f64>,
        witness: Option<Witness>,
        message: String,
        boxes: u64,
    ) -> Check {
        Check {
            name: self.name.clone(),
            statement: self.statement.clone(),
            status,
            margin,
            witness,
            message,
            boxes,
            seconds: self.timer.secs(),
        }
    }
}

pub(crate) fn unknown_message(why: &str, b: &[Interval], names: &[String]) -> String {
    let at: Vec<String> = names
        .iter()
        .zip(b)
        .map(|(n, x)| format!("{n} ∈ [{:.6}, {:.6}]", x.lo, x.hi))
        .collect();
    format!("unknown: {why}, undecided near {}", at.join(", "))
}

pub(crate) fn q_names(ctx: &Ctx) -> Vec<String> {
    ctx.q
        .iter()
        .map(|&i| ctx.model.input(i).name.clone())
        .collect()
}

pub(crate) fn show(p: &Named) -> String {
    p.0.iter()
        .map(|(n, v)| format!("{n} = {v:.9}"))
        .collect::<Vec<_>>()
        .join(", ")
}
