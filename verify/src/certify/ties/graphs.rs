//! The graphs a tie evaluates: the primitive ones, the law with its gains and with c = 0, and
//! their values at a state (docs/math/certificate.md §6).

use idapbc_codegen::ir::{Function, InputId, InputRole, Model};

use crate::tape::{Slot, Tape};

use super::super::common::*;
use super::super::*;
use super::*;

/// A point of the state: `q`, `q̇` and ζ.
#[derive(Clone, Debug)]
pub(crate) struct State {
    pub(crate) q: [f64; 2],
    pub(crate) qd: [f64; 2],
    pub(crate) zeta: f64,
}

/// A graph ready to be evaluated at a state, with the output positions the ties read.
pub(crate) struct G<'m> {
    pub(crate) t: Tape<'m>,
}

impl<'m> G<'m> {
    pub(super) fn new(
        model: &'m Model,
        f: &'m Function,
        params: &[f64],
        q: &[InputId],
    ) -> Result<G<'m>, String> {
        if f.inputs.len() < 2 || f.inputs[..2] != q[..2] {
            return Err(format!(
                "`{}`: its first inputs must be the q inputs",
                f.name
            ));
        }
        Tape::new(model, f, params)
            .map(|t| G { t })
            .map_err(|e| e.to_string())
    }

    pub(super) fn out(&self, name: &str, rows: u32, cols: u32) -> Result<usize, String> {
        output(&self.t, name, rows, cols).map_err(|e| e.to_string())
    }

    /// Every node at the state, with jets in `q`.
    pub(super) fn at(&self, model: &Model, s: &State, slots: &mut Vec<Slot<2>>) {
        let b: Vec<I> = self
            .t
            .f
            .inputs
            .iter()
            .map(|&i| {
                let d = model.input(i);
                let pos = |role| {
                    model
                        .inputs
                        .iter()
                        .filter(|x| x.role == Some(role))
                        .position(|x| x.name == d.name)
                        .unwrap_or(0)
                };
                I::point(match d.role {
                    Some(InputRole::Q) => s.q[pos(InputRole::Q)],
                    Some(InputRole::QDot) => s.qd[pos(InputRole::QDot)],
                    Some(InputRole::Zeta) => s.zeta,
                    _ => 0.0,
                })
            })
            .collect();
        self.t.eval::<2>(&b, slots);
    }

    /// Output `k`'s entries: value and gradient in `q`; `None` where one is undefined.
    pub(super) fn get(&self, k: usize, slots: &[Slot<2>]) -> Option<Vec<(I, [I; 2])>> {
        self.t.f.outputs[k]
            .nodes
            .iter()
            .map(|id| {
                let s = &slots[id.index()];
                s.ok.then_some((s.j.v, s.j.g))
            })
            .collect()
    }
}

/// The primitive graphs and the law, resolved once: a missing one is the reason a tie is not
/// decided.
pub(crate) struct Graphs<'m> {
    pub(super) model: &'m Model,
    pub(super) m: (G<'m>, usize),
    pub(super) md: (G<'m>, usize),
    pub(super) vd: (G<'m>, usize),
    pub(super) j2: (G<'m>, usize),
    pub(super) g: (G<'m>, usize),
    pub(super) d: (G<'m>, usize),
    pub(super) gd: (G<'m>, usize),
    pub(super) plant: (G<'m>, usize, usize),
    /// `iida_step` with the file's gains, and with c1 = c2 = c3 = 0; outputs v, ζ̇, u1, H_d.
    pub(super) step: (G<'m>, [usize; 4]),
    pub(super) step0: G<'m>,
    pub(super) kv: f64,
    pub(super) kv_hat: f64,
    pub(super) c: [f64; 3],
}

pub(super) fn find<'m>(model: &'m Model, name: &str) -> Result<&'m Function, String> {
    model.function(name).ok_or_else(|| {
        format!("the file has no graph `{name}` (the design engine writes it): regenerate it")
    })
}

pub(super) fn param(model: &Model, params: &[f64], name: &str) -> Result<f64, String> {
    model
        .params
        .iter()
        .position(|p| p.name == name)
        .map(|i| params[i])
        .ok_or_else(|| format!("the file has no parameter `{name}`"))
}

impl<'m> Graphs<'m> {
    pub(crate) fn new(ctx: &Ctx<'m>) -> Result<Graphs<'m>, String> {
        let (model, p, q) = (ctx.model, &ctx.params[..], &ctx.q[..]);
        let g = |name: &str| -> Result<G<'m>, String> { G::new(model, find(model, name)?, p, q) };
        let one = |name: &str, rows, cols| -> Result<(G<'m>, usize), String> {
            let x = g(name)?;
            let k = x.out(name, rows, cols)?;
            Ok((x, k))
        };
        let iface = model
            .interface
            .as_ref()
            .ok_or("the inputs declare no roles")?;
        let mut p0 = p.to_vec();
        for &i in &iface.integral {
            p0[i.index()] = 0.0;
        }
        let integral: Vec<f64> = iface.integral.iter().map(|&i| p[i.index()]).collect();
        let [c1, c2, c3] = integral[..] else {
            return Err(format!(
                "{} integral gains; iIDA-PBC has three (c1, c2, c3)",
                integral.len()
            ));
        };
        let plant = g(primitive::PLANT)?;
        let (kf, kg) = (plant.out("f", 2, 1)?, plant.out("g", 2, 1)?);
        let step = g(interface::STEP)?;
        let ks = [
            step.out("v", 1, 1)?,
            step.out("zeta_dot", 1, 1)?,
            step.out("u1", 1, 1)?,
            step.out("H_d", 1, 1)?,
        ];
        Ok(Graphs {
            model,
            m: one(primitive::M, 2, 2)?,
            md: one(primitive::M_D, 2, 2)?,
            vd: one(primitive::V_D, 1, 1)?,
            j2: one(primitive::J2, 2, 2)?,
            g: one(primitive::G, 2, 1)?,
            d: one(primitive::D, 2, 2)?,
            gd: one(primitive::G_D, 1, 1)?,
            plant: (plant, kf, kg),
            step: (step, ks),
            step0: G::new(model, find(model, interface::STEP)?, &p0, q)?,
            kv: param(model, p, interface::K_V)?,
            kv_hat: param(model, p, interface::K_V_HAT)?,
            c: [c1, c2, c3],
        })
    }

    /// The composition at a state; `None` where a graph is undefined there.
    pub(crate) fn at(&self, s: &State) -> Option<At> {
        let mut sl = Vec::new();
        let mut get = |g: &(G<'m>, usize)| {
            g.0.at(self.model, s, &mut sl);
            g.0.get(g.1, &sl)
        };
        let m = get(&self.m)?;
        let md = get(&self.md)?;
        let vd = get(&self.vd)?;
        let j2 = get(&self.j2)?;
        let gv = get(&self.g)?;
        let d = get(&self.d)?;
        let gd = get(&self.gd)?;
        let (plant, kf, kg) = &self.plant;
        plant.at(self.model, s, &mut sl);
        let f = plant.get(*kf, &sl)?;
        let pg = plant.get(*kg, &sl)?;
        let (step, ks) = &self.step;
        step.at(self.model, s, &mut sl);
        let law: Vec<I> = ks
            .iter()
            .map(|&k| step.get(k, &sl).map(|v| v[0].0))
            .collect::<Option<_>>()?;
        self.step0.at(self.model, s, &mut sl);
        let v0 = self.step0.get(ks[0], &sl)?[0].0;
        let u10 = self.step0.get(ks[2], &sl)?[0].0;
        let val = |x: &[(I, [I; 2])]| x.iter().map(|e| e.0).collect::<Vec<I>>();
        let der = |x: &[(I, [I; 2])], i: usize| x.iter().map(|e| e.1[i]).collect::<Vec<I>>();
        Some(At::compose(
            s,
            Prims {
                m: val(&m),
                dm: [der(&m, 0), der(&m, 1)],
                md: val(&md),
                dmd: [der(&md, 0), der(&md, 1)],
                grad_vd: [vd[0].1[0], vd[0].1[1]],
                vd: vd[0].0,
                j2: val(&j2),
                g: val(&gv),
                dg: [der(&gv, 0), der(&gv, 1)],
                d: val(&d),
                gd: gd[0].0,
                f: val(&f),
                pg: val(&pg),
            },
            LawOutputs {
                v: law[0],
                zeta_dot: law[1],
                u1: law[2],
                h_d: law[3],
                v0,
                u10,
            },
            (self.kv, self.kv_hat, self.c),
        ))
    }
}

/// The primitive graphs' values (and `q` derivatives) at a state.
pub(super) struct Prims {
    pub(super) m: Vec<I>,
    pub(super) dm: [Vec<I>; 2],
    pub(super) md: Vec<I>,
    pub(super) dmd: [Vec<I>; 2],
    pub(super) grad_vd: [I; 2],
    pub(super) vd: I,
    pub(super) j2: Vec<I>,
    pub(super) g: Vec<I>,
    pub(super) dg: [Vec<I>; 2],
    pub(super) d: Vec<I>,
    pub(super) gd: I,
    pub(super) f: Vec<I>,
    pub(super) pg: Vec<I>,
}

/// The law's outputs at a state.
pub(super) struct LawOutputs {
    pub(super) v: I,
    pub(super) zeta_dot: I,
    pub(super) u1: I,
    pub(super) h_d: I,
    pub(super) v0: I,
    pub(super) u10: I,
}
