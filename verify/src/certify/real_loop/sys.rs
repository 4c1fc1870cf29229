//! The loop `ẋ = F(x) = (q̇, f + g v, ζ̇)` (docs/math/certificate.md §8, "The loop"): the model
//! file's `iida_step` and `plant` as tapes, checked against the state's order, and evaluated
//! over a box of `y` or at a point.

use idapbc_codegen::interface::{self, primitive};
use idapbc_codegen::ir::Model;

use crate::bnb::Boxn;
use crate::error::VerifyError;
use crate::interval::Interval;
use crate::tape::{Slot, Tape};

use super::quadratic_v::Coords;
use super::{DIM, J5};

/// The model file's loop, checked: its two tapes, the state's order `(q, q̇, ζ)`, and what
/// the region reports of it.
pub(super) struct Loop<'m> {
    pub(super) sys: Sys<'m>,
    /// The state's names, in [`super::RealLoop::state`]'s order.
    pub(super) names: Vec<String>,
    /// Each state's domain, in the same order.
    pub(super) dom: Vec<[f64; 2]>,
    /// The index of the guarded `q`, if any.
    pub(super) guarded: Option<usize>,
    /// The rig's supply (V).
    pub(super) supply: f64,
    /// The rig's dead zone, which the proof leaves out (an assumption says so).
    pub(super) dead_zone: Option<f64>,
}

impl<'m> Loop<'m> {
    /// Every check that makes a model one the construction does not apply to (no roles, not
    /// 2-DOF, no `rig` or supply, no `plant` or `iida_step`, or either with other inputs or
    /// outputs), in this order and before anything is computed: such a model is an error,
    /// not a result.
    pub(super) fn load(model: &'m Model, params: &[f64]) -> Result<Self, VerifyError> {
        let iface = model
            .interface
            .as_ref()
            .ok_or_else(|| VerifyError::Unsupported {
                reason: "the model's inputs declare no roles, so the real loop has no state".into(),
            })?;
        if iface.q.len() != 2 {
            return Err(VerifyError::Unsupported {
                reason: format!(
                    "{} q inputs; the real loop's certificate is for two (2-DOF systems)",
                    iface.q.len()
                ),
            });
        }
        let rig = model.rig.as_ref().ok_or_else(|| VerifyError::NoRig {
            model: model.name.clone(),
        })?;
        let supply = rig.supply;
        if !(supply.is_finite() && supply > 0.0) {
            return Err(VerifyError::NoRig {
                model: model.name.clone(),
            });
        }
        let order: Vec<_> = iface
            .q
            .iter()
            .chain(&iface.q_dot)
            .copied()
            .chain([iface.zeta])
            .collect();
        let step_f =
            model
                .function(interface::STEP)
                .ok_or_else(|| VerifyError::MissingFunction {
                    name: interface::STEP.into(),
                    why: "the real loop's law (v, zeta_dot)".into(),
                })?;
        let plant_f =
            model
                .function(primitive::PLANT)
                .ok_or_else(|| VerifyError::MissingFunction {
                    name: primitive::PLANT.into(),
                    why: "the real loop's plant (f, g)".into(),
                })?;
        if step_f.inputs != order {
            return Err(VerifyError::BadFunction {
                function: step_f.name.clone(),
                reason: "its inputs are not (q, q_dot, zeta) in the model's order".into(),
            });
        }
        if plant_f.inputs[..] != order[..4] {
            return Err(VerifyError::BadFunction {
                function: plant_f.name.clone(),
                reason: "its inputs are not (q, q_dot) in the model's order".into(),
            });
        }
        let step = Tape::new(model, step_f, params)?;
        let plant = Tape::new(model, plant_f, params)?;
        let sys = Sys {
            v: node(&step, "v", 1)?[0],
            zd: node(&step, "zeta_dot", 1)?[0],
            f: node(&plant, "f", 2)?.try_into().expect("2 rows"),
            g: node(&plant, "g", 2)?.try_into().expect("2 rows"),
            step,
            plant,
        };
        let names: Vec<String> = order.iter().map(|&i| model.input(i).name.clone()).collect();
        let dom: Vec<[f64; 2]> = order.iter().map(|&i| model.input(i).domain).collect();
        let guarded = order[..2].iter().position(|&i| model.input(i).guarded);
        Ok(Loop {
            sys,
            names,
            dom,
            guarded,
            supply,
            dead_zone: rig.dead_zone,
        })
    }
}

/// The two functions of the loop, ready for interval evaluation.
pub(super) struct Sys<'m> {
    step: Tape<'m>,
    plant: Tape<'m>,
    v: usize,
    zd: usize,
    f: [usize; 2],
    g: [usize; 2],
}

/// The loop's quantities over a box (or at a point).
pub(super) struct Eval {
    pub(super) f: [J5; DIM],
    pub(super) v: J5,
    pub(super) ok: bool,
    pub(super) smooth: bool,
}

fn node(t: &Tape, name: &str, rows: u32) -> Result<Vec<usize>, VerifyError> {
    let k = t.output(name).ok_or_else(|| VerifyError::BadFunction {
        function: t.f.name.clone(),
        reason: format!("no output `{name}`, which the real loop needs"),
    })?;
    let o = &t.f.outputs[k];
    if o.rows != rows || o.cols != 1 {
        return Err(VerifyError::BadFunction {
            function: t.f.name.clone(),
            reason: format!(
                "output `{name}` is {}×{}; the real loop needs {rows}×1",
                o.rows, o.cols
            ),
        });
    }
    Ok(o.nodes.iter().map(|id| id.index()).collect())
}

impl<'m> Sys<'m> {
    fn of(slots: (&[Slot<DIM>], &[Slot<DIM>]), seeds: &[J5; DIM], s: &Self) -> Eval {
        let (st, pl) = slots;
        let used = [s.v, s.zd];
        let mut ok = used.iter().all(|&i| st[i].ok);
        let mut smooth = used.iter().all(|&i| st[i].smooth);
        for &i in s.f.iter().chain(&s.g) {
            ok &= pl[i].ok;
            smooth &= pl[i].smooth;
        }
        let v = st[s.v].j;
        let f = [
            seeds[2],
            seeds[3],
            pl[s.f[0]].j.add(&pl[s.g[0]].j.mul(&v)),
            pl[s.f[1]].j.add(&pl[s.g[1]].j.mul(&v)),
            st[s.zd].j,
        ];
        Eval { f, v, ok, smooth }
    }

    /// Over the box `yb` of `y`, every node tightened (if `nodes`) by its Taylor forms around
    /// `yc`; and at `yc`.
    pub(super) fn centered(
        &self,
        cs: &Coords,
        yb: &[Interval; DIM],
        yc: &[f64; DIM],
        w: &mut Work,
        nodes: bool,
    ) -> (Eval, Eval) {
        let sc = cs.seeds(&yc.map(Interval::point));
        let sb = cs.seeds(yb);
        self.step.eval_seeded::<DIM>(&sc, None, &mut w.sc);
        self.plant.eval_seeded::<DIM>(&sc[..4], None, &mut w.pc);
        if nodes {
            self.step
                .eval_seeded::<DIM>(&sb, Some((yb, yc, &w.sc)), &mut w.sx);
            self.plant
                .eval_seeded::<DIM>(&sb[..4], Some((yb, yc, &w.pc)), &mut w.px);
        } else {
            self.step.eval_seeded::<DIM>(&sb, None, &mut w.sx);
            self.plant.eval_seeded::<DIM>(&sb[..4], None, &mut w.px);
        }
        (
            Sys::of((&w.sx, &w.px), &sb, self),
            Sys::of((&w.sc, &w.pc), &sc, self),
        )
    }

    /// At the point `y` (jets seeded in `y`, as at a box's centre in [`Sys::centered`]).
    pub(super) fn point(&self, cs: &Coords, y: &[f64; DIM], w: &mut Work) -> Eval {
        let sc = cs.seeds(&y.map(Interval::point));
        self.step.eval_seeded::<DIM>(&sc, None, &mut w.sc);
        self.plant.eval_seeded::<DIM>(&sc[..4], None, &mut w.pc);
        Sys::of((&w.sc, &w.pc), &sc, self)
    }

    /// At the point `x` (jets with respect to `x` itself).
    pub(super) fn at_point(&self, x: &[f64], w: &mut Work) -> Eval {
        let pc: Boxn = x.iter().map(|&v| Interval::point(v)).collect();
        self.step.eval::<DIM>(&pc, &mut w.sc);
        self.plant.eval::<DIM>(&pc[..4], &mut w.pc);
        let seeds: [J5; DIM] = core::array::from_fn(|i| J5::var(pc[i], i));
        Sys::of((&w.sc, &w.pc), &seeds, self)
    }
}

/// The tapes' slots, reused from one evaluation to the next.
#[derive(Default)]
pub(super) struct Work {
    sc: Vec<Slot<DIM>>,
    sx: Vec<Slot<DIM>>,
    pc: Vec<Slot<DIM>>,
    px: Vec<Slot<DIM>>,
}
