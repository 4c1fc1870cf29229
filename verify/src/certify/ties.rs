//! The graphs tied to the law that runs, to the plant, and to each other
//! (docs/math/certificate.md §6).
//!
//! The certificate proves conditions of the closed loop (16). Nothing in a model file makes
//! its `M_d`, `V_d` or `R_d` graphs the ones its law and its plant use, so the verifier
//! composes what it needs from the file's *primitive* graphs (`M`, `M_d`, `V_d`, `J2`, `G`,
//! `D`, `g_d` and the parameters `K_v`, `K̂_v`, c1, c2, c3) with its own differentiation, and
//! ties the law to the plant through them:
//!
//! * `closed_loop`: the plant's own graph under the law that runs (`iida_step`'s `v` with
//!   c1 = c2 = c3 = 0) is q̈ of (16): `f + g v = M⁻¹ (ṗ_cl − Ṁ q̇)`,
//!   `ṗ_cl = −M_d M⁻¹ ∇_q H_d + (J₂ − K_v G Gᵀ − D M⁻¹ M_d) M_d⁻¹ p`;
//! * `closed_loop_iida` (for `--law iida`): the same under the integral law, plus M⁻¹ G u of
//!   (24), and `iida_step`'s ζ̇ is (25);
//! * `compositions`: every derived graph the file carries (`R_d`, `H_d`, `grad_H_d`,
//!   `M_d_inv`, `u_es`, `u_di`, `u1`, `voltage`, `u_c`, `zeta_dot`, `iida_diag`) equals its
//!   definition. The certificate never uses these graphs; it uses its own compositions.
//!
//! Interval arithmetic cannot prove an identity, so each tie is evaluated, enclosed, at a
//! deterministic set of points of the domain (a grid and pseudo-random points): it is
//! refuted where the difference is certainly above 1e-9 of the magnitudes involved. A tie is
//! proved only by the design engine's proof of the same composition (`res_closed_loop`,
//! `res_closed_loop_iida`), taken only for the exact graphs it covers: their content hashes
//! are recomputed here ([`proof_accepted`]).

use std::time::Instant;

use idapbc_codegen::interface::{self, derived, primitive};
use idapbc_codegen::ir::{Function, InputId, InputRole, Model};

use crate::interval::Interval;
use crate::sampled::REL_TOL;
use crate::tape::{Slot, Tape};

use super::common::*;
use super::*;

type I = Interval;

/// Points per tie: a grid of 3 per coordinate of `(q, q̇)` (81 points), then this many
/// pseudo-random points of the whole domain (ζ included), so that no special value (q = 0,
/// where sines vanish) can hide a difference.
const RANDOM_POINTS: usize = 96;
/// All points: the grid and the pseudo-random ones.
const POINTS: usize = 81 + RANDOM_POINTS;

/// Why a design proof is not taken for the graphs in the file, or `Ok` when it is: every graph
/// it covers has the content hash it records (recomputed here).
pub(crate) fn proof_accepted(model: &Model, f: &Function) -> Result<(), String> {
    if f.covers.is_empty() {
        return Err(format!(
            "the proof record of `{}` names no graph hashes (a file written before proof records): regenerate it",
            f.name
        ));
    }
    for (id, recorded) in &f.covers {
        let g = model.function_by_id(*id);
        let actual = g.content_sha256(model);
        if &actual != recorded {
            return Err(format!(
                "the graph `{}` is not the one the design proved: its content hash is {}…, the proof of `{}` records {}…",
                g.name,
                &actual[..12],
                f.name,
                &recorded[..recorded.len().min(12)]
            ));
        }
    }
    Ok(())
}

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
    fn new(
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

    fn out(&self, name: &str, rows: u32, cols: u32) -> Result<usize, String> {
        output(&self.t, name, rows, cols).map_err(|e| e.to_string())
    }

    /// Every node at the state, with jets in `q`.
    fn at(&self, model: &Model, s: &State, slots: &mut Vec<Slot<2>>) {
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
    fn get(&self, k: usize, slots: &[Slot<2>]) -> Option<Vec<(I, [I; 2])>> {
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
    model: &'m Model,
    m: (G<'m>, usize),
    md: (G<'m>, usize),
    vd: (G<'m>, usize),
    j2: (G<'m>, usize),
    g: (G<'m>, usize),
    d: (G<'m>, usize),
    gd: (G<'m>, usize),
    plant: (G<'m>, usize, usize),
    /// `iida_step` with the file's gains, and with c1 = c2 = c3 = 0; outputs v, ζ̇, u1, H_d.
    step: (G<'m>, [usize; 4]),
    step0: G<'m>,
    kv: f64,
    kv_hat: f64,
    c: [f64; 3],
}

fn find<'m>(model: &'m Model, name: &str) -> Result<&'m Function, String> {
    model.function(name).ok_or_else(|| {
        format!("the file has no graph `{name}` (the design engine writes it): regenerate it")
    })
}

fn param(model: &Model, params: &[f64], name: &str) -> Result<f64, String> {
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
            Law {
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
struct Prims {
    m: Vec<I>,
    dm: [Vec<I>; 2],
    md: Vec<I>,
    dmd: [Vec<I>; 2],
    grad_vd: [I; 2],
    vd: I,
    j2: Vec<I>,
    g: Vec<I>,
    dg: [Vec<I>; 2],
    d: Vec<I>,
    gd: I,
    f: Vec<I>,
    pg: Vec<I>,
}

/// The law's outputs at a state.
struct Law {
    v: I,
    zeta_dot: I,
    u1: I,
    h_d: I,
    v0: I,
    u10: I,
}

/// A quantity with the sum of the magnitudes of its terms: the scale of a relative
/// difference.
#[derive(Clone, Copy, Debug)]
pub(crate) struct T {
    pub(crate) v: I,
    pub(crate) s: f64,
}

impl T {
    fn of(v: I) -> T {
        T { v, s: v.mag() }
    }
    fn add(self, o: T) -> T {
        T {
            v: self.v.add(o.v),
            s: self.s + o.s,
        }
    }
    fn sub(self, o: T) -> T {
        T {
            v: self.v.sub(o.v),
            s: self.s + o.s,
        }
    }
    fn mul(self, o: T) -> T {
        T {
            v: self.v.mul(o.v),
            s: self.s * o.s,
        }
    }
    fn scale(self, k: f64) -> T {
        T {
            v: self.v.mul(I::point(k)),
            s: self.s * k.abs(),
        }
    }
}

fn ts(v: &[I]) -> Vec<T> {
    v.iter().map(|&x| T::of(x)).collect()
}

/// `a (r×k) · b (k×c)`, row-major.
fn mm(a: &[T], b: &[T], r: usize, k: usize, c: usize) -> Vec<T> {
    (0..r * c)
        .map(|ij| {
            let (i, j) = (ij / c, ij % c);
            (1..k).fold(a[i * k].mul(b[j]), |acc, l| {
                acc.add(a[i * k + l].mul(b[l * c + j]))
            })
        })
        .collect()
}

fn inv2(a: &[T]) -> Vec<T> {
    let det = a[0].mul(a[3]).sub(a[1].mul(a[2]));
    let r = |x: T| T {
        v: x.v.div(det.v),
        s: x.v.div(det.v).mag(),
    };
    vec![r(a[3]), r(a[1].scale(-1.0)), r(a[2].scale(-1.0)), r(a[0])]
}

/// Everything the ties and the conditions read, composed at one state.
pub(crate) struct At {
    /// q̈ of (16) (plain law), and the plant under the plain law's voltage.
    pub(crate) qdd_cl: [T; 2],
    pub(crate) qdd_law0: [T; 2],
    /// The same under the integral law: (16) plus M⁻¹ G u_c, and the plant under its v.
    pub(crate) qdd_cl_i: [T; 2],
    pub(crate) qdd_law: [T; 2],
    /// ζ̇ of (25), composed, and the law's.
    pub(crate) zdot_cl: T,
    pub(crate) zdot_law: T,
    /// H_d composed, and the law's.
    pub(crate) h_d: T,
    pub(crate) h_d_law: T,
    /// u1 of the plain law (iida_step at c = 0), u_di composed, u_c composed.
    pub(crate) u1_plain: T,
    pub(crate) u_di: T,
    pub(crate) u_c: T,
    pub(crate) u1_law: T,
    pub(crate) v_law: T,
    /// M_d⁻¹, ∇H_d = (∇_q H_d, y), and R_d's parts: G, sym(D M⁻¹ M_d), G⊥-free.
    pub(crate) md_inv: Vec<T>,
    pub(crate) grad_h_d: [T; 4],
    pub(crate) g: [T; 2],
    pub(crate) friction: [T; 4],
    pub(crate) d: Vec<T>,
}

impl At {
    fn compose(
        s: &State,
        p: Prims,
        law: Law,
        (kv, kv_hat, [c1, c2, c3]): (f64, f64, [f64; 3]),
    ) -> At {
        let qd = [T::of(I::point(s.qd[0])), T::of(I::point(s.qd[1]))];
        let m = ts(&p.m);
        let minv = inv2(&m);
        let pv = mm(&m, &qd, 2, 2, 1);
        let md = ts(&p.md);
        let mdinv = inv2(&md);
        let y = mm(&mdinv, &pv, 2, 2, 1);
        // ∇_q H_d = ∇V_d − ½ yᵀ (∂M_d/∂q_i) y at fixed p.
        let grad_q: Vec<T> = (0..2)
            .map(|i| {
                let dmd = ts(&p.dmd[i]);
                let q = mm(&mm(&[y[0], y[1]], &dmd, 1, 2, 2), &y, 1, 2, 1)[0];
                T::of(p.grad_vd[i]).sub(q.scale(0.5))
            })
            .collect();
        let g = ts(&p.g);
        let d = ts(&p.d);
        let mdm = mm(&md, &minv, 2, 2, 2);
        let dmm = mm(&d, &mm(&minv, &md, 2, 2, 2), 2, 2, 2);
        let j2 = ts(&p.j2);
        let gty = g[0].mul(y[0]).add(g[1].mul(y[1]));
        // ṗ of (16) with damping gain k.
        let pdot = |k: f64| -> Vec<T> {
            let a = mm(&mdm, &grad_q, 2, 2, 1);
            let jy = mm(&j2, &y, 2, 2, 1);
            let dy = mm(&dmm, &y, 2, 2, 1);
            (0..2)
                .map(|i| jy[i].sub(a[i]).sub(g[i].mul(gty).scale(k)).sub(dy[i]))
                .collect()
        };
        let mdot_qd: Vec<T> = (0..2)
            .map(|r| {
                (0..2).fold(T::of(I::ZERO), |acc, i| {
                    let dm = ts(&p.dm[i]);
                    acc.add(
                        dm[r * 2]
                            .mul(qd[0])
                            .add(dm[r * 2 + 1].mul(qd[1]))
                            .mul(qd[i]),
                    )
                })
            })
            .collect();
        let pd = pdot(kv);
        let rhs: Vec<T> = (0..2).map(|i| pd[i].sub(mdot_qd[i])).collect();
        let qdd_cl = mm(&minv, &rhs, 2, 2, 1);
        let f = ts(&p.f);
        let pg = ts(&p.pg);
        let (v0, v) = (T::of(law.v0), T::of(law.v));
        let qdd_law0 = [f[0].add(pg[0].mul(v0)), f[1].add(pg[1].mul(v0))];
        let qdd_law = [f[0].add(pg[0].mul(v)), f[1].add(pg[1].mul(v))];
        // u of (24): −c1 c3 g_d (c2 Gᵀp − ζ).
        let gtp = g[0].mul(pv[0]).add(g[1].mul(pv[1]));
        let eps = gtp.scale(c2).sub(T::of(I::point(s.zeta)));
        let u_c = T::of(p.gd).mul(eps).scale(-c1 * c3);
        let mgu = mm(&minv, &[g[0].mul(u_c), g[1].mul(u_c)], 2, 2, 1);
        let qdd_cl_i = [qdd_cl[0].add(mgu[0]), qdd_cl[1].add(mgu[1])];
        // ζ̇ of (25): c2 Gᵀ ṗ(K̂_v) − c1 g_d Gᵀ y + c2 (dG/dt)ᵀ p.
        let pdh = pdot(kv_hat);
        let gdot: Vec<T> = (0..2)
            .map(|r| {
                let (a, b) = (T::of(p.dg[0][r]), T::of(p.dg[1][r]));
                a.mul(qd[0]).add(b.mul(qd[1]))
            })
            .collect();
        let zdot_cl = g[0]
            .mul(pdh[0])
            .add(g[1].mul(pdh[1]))
            .scale(c2)
            .sub(T::of(p.gd).mul(gty).scale(c1))
            .add(gdot[0].mul(pv[0]).add(gdot[1].mul(pv[1])).scale(c2));
        let h_d = mm(&[pv[0], pv[1]], &mm(&mdinv, &pv, 2, 2, 1), 1, 2, 1)[0]
            .scale(0.5)
            .add(T::of(p.vd));
        let sym = |a: &[T]| {
            [
                a[0],
                a[1].add(a[2]).scale(0.5),
                a[1].add(a[2]).scale(0.5),
                a[3],
            ]
        };

        At {
            qdd_cl: [qdd_cl[0], qdd_cl[1]],
            qdd_law0,
            qdd_cl_i,
            qdd_law,
            zdot_cl,
            zdot_law: T::of(law.zeta_dot),
            h_d,
            h_d_law: T::of(law.h_d),
            u1_plain: T::of(law.u10),
            u_di: gty.scale(-kv),
            u_c,
            u1_law: T::of(law.u1),
            v_law: v,
            md_inv: mdinv,
            grad_h_d: [grad_q[0], grad_q[1], y[0], y[1]],
            g: [g[0], g[1]],
            friction: sym(&dmm),
            d,
        }
    }
}

/// A difference certainly above [`REL_TOL`] of the magnitudes involved: `(lower bound of the
/// relative difference)`.
fn off(a: T, b: T) -> Option<f64> {
    let diff = a.v.sub(b.v);
    let scale = a.s + b.s + a.v.mag() + b.v.mag();
    (diff.mig() > REL_TOL * scale).then(|| I::point(diff.mig()).div(I::point(scale)).lo)
}

/// The largest relative difference seen (midpoints), for the message of a consistent tie.
fn rel(a: T, b: T) -> f64 {
    let scale = a.s + b.s + a.v.mag() + b.v.mag();
    if scale > 0.0 {
        (a.v.mid() - b.v.mid()).abs() / scale
    } else {
        0.0
    }
}

/// The tie's points: a grid of 3 per coordinate of `(q, q̇)` (ζ at the middle of its domain),
/// then pseudo-random points of the whole domain.
pub(crate) fn points(model: &Model) -> Vec<State> {
    let dom = |role| -> Vec<[f64; 2]> {
        model
            .inputs
            .iter()
            .filter(|i| i.role == Some(role))
            .map(|i| i.domain)
            .collect()
    };
    let (q, qd, z) = (
        dom(InputRole::Q),
        dom(InputRole::QDot),
        dom(InputRole::Zeta),
    );
    let z = z.first().copied().unwrap_or([0.0, 0.0]);
    let at = |d: [f64; 2], u: f64| d[0] + (d[1] - d[0]) * u;
    let mut out = Vec::new();
    for k in 0..81usize {
        let u = [k % 3, (k / 3) % 3, (k / 9) % 3, k / 27].map(|j| j as f64 * 0.5);
        out.push(State {
            q: [at(q[0], u[0]), at(q[1], u[1])],
            qd: [at(qd[0], u[2]), at(qd[1], u[3])],
            zeta: at(z, 0.5),
        });
    }
    let mut rng = idapbc_rng::SplitMix64::new(0x7135_2026);
    for _ in 0..RANDOM_POINTS {
        let mut u = || rng.next_f64();
        out.push(State {
            q: [at(q[0], u()), at(q[1], u())],
            qd: [at(qd[0], u()), at(qd[1], u())],
            zeta: at(z, u()),
        });
    }
    out
}

/// How a tie came out over the points.
enum Scan {
    /// Certainly off at this point.
    Off {
        at: State,
        what: String,
        rel: f64,
        diff: I,
    },
    /// Within [`REL_TOL`] wherever decided.
    Consistent {
        worst: f64,
        points: usize,
        undefined: usize,
    },
}

/// Runs `pairs` (what, the file's value, the composition) at every point.
fn scan(
    graphs: &Graphs,
    pts: &[State],
    mut pairs: impl FnMut(&State, &At) -> Vec<(String, T, T)>,
) -> Scan {
    let (mut worst, mut undefined) = (0.0f64, 0);
    for s in pts {
        let Some(at) = graphs.at(s) else {
            undefined += 1;
            continue;
        };
        for (what, a, b) in pairs(s, &at) {
            if let Some(rel) = off(a, b) {
                return Scan::Off {
                    at: s.clone(),
                    what,
                    rel,
                    diff: a.v.sub(b.v),
                };
            }
            worst = worst.max(rel(a, b));
        }
    }
    Scan::Consistent {
        worst,
        points: pts.len() - undefined,
        undefined,
    }
}

fn named_state(model: &Model, s: &State) -> Named {
    let mut v = Vec::new();
    let (mut qi, mut di) = (0, 0);
    for i in &model.inputs {
        match i.role {
            Some(InputRole::Q) => {
                v.push((i.name.clone(), s.q[qi]));
                qi += 1;
            }
            Some(InputRole::QDot) => {
                v.push((i.name.clone(), s.qd[di]));
                di += 1;
            }
            Some(InputRole::Zeta) => v.push((i.name.clone(), s.zeta)),
            _ => {}
        }
    }
    Named(v)
}

/// The graphs a design proof of a tie must cover.
const CLOSED_LOOP_COVERS: [&str; 8] = [
    primitive::PLANT,
    interface::STEP,
    primitive::M,
    primitive::M_D,
    primitive::V_D,
    primitive::J2,
    primitive::G,
    primitive::D,
];

/// A tie's check: refuted at a point, proved by the design's proof `residual` (its check
/// `proof`, run with the residuals), or unknown.
#[allow(clippy::too_many_arguments)]
fn tie_check(
    ctx: &Ctx,
    name: &str,
    statement: String,
    residual: &str,
    extra_cover: &[&str],
    proofs: &[Check],
    scanned: Result<Scan, String>,
    timer: &Timer,
) -> Check {
    let mk = |status, margin, witness, message: String| Check {
        name: name.into(),
        statement: statement.clone(),
        status,
        margin,
        witness,
        message,
        boxes: 0,
        seconds: timer.secs(),
    };
    let scan = match scanned {
        Ok(s) => s,
        Err(why) => return mk(Status::Unknown, None, None, format!("unknown: {why}")),
    };
    match scan {
        Scan::Off {
            at,
            what,
            rel,
            diff,
        } => {
            let w = Witness {
                point: named_state(ctx.model, &at),
                direction: None,
                function: None,
                node: None,
                value: iv(diff),
                detail: format!("{what}: the file's graph minus its composition, enclosed"),
            };
            mk(
                Status::Refuted,
                Some(rel),
                None,
                format!(
                    "refuted: {what} differs by ≥ {rel:.3e} of the magnitudes involved (> {REL_TOL:e}) at {}: the graphs are not one design",
                    show(&w.point)
                ),
            )
            .with_witness(w)
        }
        Scan::Consistent {
            worst,
            points,
            undefined,
        } => {
            let seen = format!(
                "consistent at {points} enclosed points (largest relative difference {worst:.1e}{})",
                if undefined > 0 { format!("; {undefined} points outside a graph's domain") } else { String::new() }
            );
            if undefined > 0 {
                return mk(Status::Unknown, Some(worst), None, format!("unknown: {seen}: a graph the tie needs is not defined (enclosed) at {undefined} points of the domain, where the law must run"));
            }
            let Some(f) = ctx.model.function(residual) else {
                return mk(Status::Unknown, Some(worst), None, format!("unknown: {seen}; not proved: the file has no `{residual}`, the design engine's proof of this identity (regenerate it)"));
            };
            let covered: Vec<&str> = f
                .covers
                .iter()
                .map(|(id, _)| ctx.model.function_by_id(*id).name.as_str())
                .collect();
            let missing: Vec<&str> = CLOSED_LOOP_COVERS
                .iter()
                .chain(extra_cover)
                .copied()
                .filter(|n| !covered.contains(n))
                .collect();
            let proof = proofs.iter().find(|c| c.name == residual);
            match proof {
                Some(p) if p.status == Status::Proved && missing.is_empty() => mk(
                    Status::Proved,
                    Some(worst),
                    None,
                    format!("proved by the design: `{residual}` is identically 0 for exactly these graphs ({}: their hashes recomputed); {seen}", covered.join(", ")),
                ),
                Some(p) if p.status == Status::Proved => mk(Status::Unknown, Some(worst), None, format!("unknown: {seen}; not proved: the proof of `{residual}` does not cover {}", missing.join(", "))),
                Some(p) => mk(Status::Unknown, Some(worst), None, format!("unknown: {seen}; not proved: {}", p.message)),
                None => mk(Status::Unknown, Some(worst), None, format!("unknown: {seen}; not proved: `{residual}` was not checked")),
            }
        }
    }
}

/// `closed_loop`: the plant under the plain law that runs is (16).
pub(crate) fn check_closed_loop(ctx: &Ctx, proofs: &[Check]) -> Check {
    let timer = Timer(Instant::now());
    let statement = "the plant's own graph under the law that runs (iida_step's v at c1 = c2 = c3 = 0, d = 0) is the closed loop (16) composed from M, M_d, V_d, J2, G, K_v and D: f + g v = M⁻¹ (ṗ_cl − Ṁ q̇) at every state of the domain".to_string();
    let pts = points(ctx.model);
    let scanned = Graphs::new(ctx).map(|g| {
        scan(&g, &pts, |_, a| {
            (0..2)
                .map(|i| {
                    (
                        format!("q̈_{} of the plant under the law", i + 1),
                        a.qdd_law0[i],
                        a.qdd_cl[i],
                    )
                })
                .collect()
        })
    });
    tie_check(
        ctx,
        "closed_loop",
        statement,
        interface::RES_CLOSED_LOOP,
        &[],
        proofs,
        scanned,
        &timer,
    )
}

/// `closed_loop_iida`: the plant under the integral law that runs is (16) plus M⁻¹ G u of
/// (24), and its ζ̇ is (25).
pub(crate) fn check_closed_loop_iida(ctx: &Ctx, proofs: &[Check]) -> Check {
    let timer = Timer(Instant::now());
    let statement = "the plant's own graph under the integral law that runs (iida_step's v and ζ̇ at the gains used) is (16) plus M⁻¹ G u of (24), and its ζ̇ is (25), composed from M, M_d, V_d, J2, G, K_v, K̂_v, D and g_d, at every state of the domain".to_string();
    let pts = points(ctx.model);
    let scanned = Graphs::new(ctx).map(|g| {
        scan(&g, &pts, |_, a| {
            let mut v: Vec<(String, T, T)> = (0..2)
                .map(|i| {
                    (
                        format!("q̈_{} of the plant under the integral law", i + 1),
                        a.qdd_law[i],
                        a.qdd_cl_i[i],
                    )
                })
                .collect();
            v.push(("ζ̇ of the law against (25)".into(), a.zdot_law, a.zdot_cl));
            v
        })
    });
    tie_check(
        ctx,
        "closed_loop_iida",
        statement,
        interface::RES_CLOSED_LOOP_IIDA,
        &[primitive::G_D],
        proofs,
        scanned,
        &timer,
    )
}

/// `compositions`: every derived graph of the file equals its definition.
pub(crate) fn check_compositions(ctx: &Ctx) -> Check {
    let timer = Timer(Instant::now());
    let statement = format!("every derived graph the file carries (R_d, H_d, grad_H_d, M_d_inv, u_es, u_di, u_c, u1, voltage, zeta_dot, iida_diag, dv_dzeta, iida_step's u1 and H_d) equals its definition from the primitive graphs, within {REL_TOL:e}, at {} enclosed points of the domain; the certificate uses its own compositions, never these graphs", POINTS);
    let mk = |status, margin, witness, message: String| Check {
        name: "compositions".into(),
        statement: statement.clone(),
        status,
        margin,
        witness,
        message,
        boxes: 0,
        seconds: timer.secs(),
    };
    let graphs = match Graphs::new(ctx) {
        Ok(g) => g,
        Err(why) => return mk(Status::Unknown, None, None, format!("unknown: {why}")),
    };
    // The derived graphs present, as tapes (inputs checked: q first).
    let mut present: Vec<(&str, G)> = Vec::new();
    let mut missing = Vec::new();
    for name in [
        derived::R_D,
        derived::H_D,
        derived::GRAD_H_D,
        derived::M_D_INV,
        derived::U_ES,
        derived::U_DI,
        derived::U1,
        derived::VOLTAGE,
        "u_c",
        "zeta_dot",
        interface::DIAG,
        primitive::G_PERP,
    ] {
        match ctx
            .model
            .function(name)
            .map(|f| G::new(ctx.model, f, &ctx.params, &ctx.q))
        {
            Some(Ok(g)) => present.push((name, g)),
            Some(Err(e)) => return mk(Status::Unknown, None, None, format!("unknown: {e}")),
            None => missing.push(name),
        }
    }
    // dv_dzeta has no inputs: one value.
    let dv_dzeta: Option<I> = ctx.model.function(interface::DV_DZETA).and_then(|f| {
        let t = Tape::new(ctx.model, f, &ctx.params).ok()?;
        let mut sl: Vec<Slot<0>> = Vec::new();
        t.eval::<0>(&[], &mut sl);
        let id = f.outputs.first()?.nodes.first()?;
        let x = &sl[id.index()];
        x.ok.then_some(x.j.v)
    });
    if dv_dzeta.is_none() {
        missing.push(interface::DV_DZETA);
    }
    let pts = points(ctx.model);
    let mut sl = Vec::new();
    let mut bad_shape = None;
    let mut undefined_graph: Option<(String, State)> = None;
    let scanned = scan(&graphs, &pts, |s, a| {
        let mut out: Vec<(String, T, T)> = Vec::new();
        let mut vals: Vec<(&str, Vec<Vec<I>>)> = Vec::new();
        for (name, g) in &present {
            g.at(ctx.model, s, &mut sl);
            let o: Option<Vec<Vec<I>>> = (0..g.t.f.outputs.len())
                .map(|k| g.get(k, &sl).map(|v| v.into_iter().map(|e| e.0).collect()))
                .collect();
            match o {
                Some(o) => vals.push((name, o)),
                None => {
                    if undefined_graph.is_none() {
                        undefined_graph = Some((name.to_string(), s.clone()));
                    }
                }
            }
        }
        let get = |name: &str| vals.iter().find(|(n, _)| *n == name).map(|(_, o)| o);
        let out_of = |f: &str, o: &str| {
            ctx.model
                .function(f)
                .and_then(|f| f.outputs.iter().position(|x| x.name == o))
        };
        let push = |what: String, file: Option<I>, comp: T, out: &mut Vec<(String, T, T)>| {
            if let Some(v) = file {
                out.push((what, T::of(v), comp));
            }
        };
        let entry = |f: &str, o: &str, i: usize| -> Option<I> {
            let k = out_of(f, o)?;
            get(f)?.get(k)?.get(i).copied()
        };
        let kv = T::of(I::point(graphs.kv));
        for i in 0..4 {
            push(
                format!("M_d_inv[{i}]"),
                entry(derived::M_D_INV, derived::M_D_INV, i),
                a.md_inv[i],
                &mut out,
            );
            push(
                format!("grad_H_d[{i}]"),
                entry(derived::GRAD_H_D, derived::GRAD_H_D, i),
                a.grad_h_d[i],
                &mut out,
            );
            push(
                format!("R_d.friction[{i}]"),
                entry(derived::R_D, "friction", i),
                a.friction[i],
                &mut out,
            );
        }
        push(
            "R_d.damping_gain".into(),
            entry(derived::R_D, "damping_gain", 0),
            kv,
            &mut out,
        );
        for i in 0..2 {
            push(
                format!("R_d.G[{i}]"),
                entry(derived::R_D, "G", i),
                a.g[i],
                &mut out,
            );
            // G⊥ D, from the G⊥ graph and D.
            if let (Some(file), Some(g0), Some(g1)) = (
                entry(derived::R_D, "G_perp_D", i),
                entry(primitive::G_PERP, primitive::G_PERP, 0),
                entry(primitive::G_PERP, primitive::G_PERP, 1),
            ) {
                let comp = T::of(g0).mul(a.d[i]).add(T::of(g1).mul(a.d[2 + i]));
                out.push((format!("R_d.G_perp_D[{i}]"), T::of(file), comp));
            }
        }
        push(
            "H_d".into(),
            entry(derived::H_D, derived::H_D, 0),
            a.h_d,
            &mut out,
        );
        // G⊥ annihilates G.
        if let (Some(g0), Some(g1)) = (
            entry(primitive::G_PERP, primitive::G_PERP, 0),
            entry(primitive::G_PERP, primitive::G_PERP, 1),
        ) {
            let (g0, g1) = (T::of(g0), T::of(g1));
            let z = g0.mul(a.g[0]).add(g1.mul(a.g[1]));
            out.push(("G⊥ G against 0".into(), z, T { v: I::ZERO, s: 0.0 }));
        }

        out.push(("iida_step's H_d".into(), a.h_d_law, a.h_d));
        let u_es_comp = a.u1_plain.sub(a.u_di);
        if let (Some(es), Some(di)) = (
            entry(derived::U_ES, derived::U_ES, 0),
            entry(derived::U_DI, derived::U_DI, 0),
        ) {
            out.push((
                "u_es + u_di against iida_step's u1 at c1 = c2 = c3 = 0".into(),
                T::of(es).add(T::of(di)),
                a.u1_plain,
            ));
        }
        push(
            "u_di against −K_v Gᵀ M_d⁻¹ p".into(),
            entry(derived::U_DI, derived::U_DI, 0),
            a.u_di,
            &mut out,
        );
        push(
            "u_c against (24)".into(),
            entry("u_c", "u_c", 0),
            a.u_c,
            &mut out,
        );
        push(
            "u1 against iida_step's".into(),
            entry(derived::U1, derived::U1, 0),
            a.u1_law,
            &mut out,
        );
        out.push((
            "iida_step's u1 against u_es + u_di + u_c".into(),
            a.u1_law,
            a.u1_plain.add(a.u_c),
        ));
        push(
            "voltage against iida_step's v".into(),
            entry(derived::VOLTAGE, "v", 0),
            a.v_law,
            &mut out,
        );
        push(
            "zeta_dot against iida_step's".into(),
            entry("zeta_dot", "zeta_dot", 0),
            a.zdot_law,
            &mut out,
        );
        push(
            "iida_diag's u_es".into(),
            entry(interface::DIAG, "u_es", 0),
            u_es_comp,
            &mut out,
        );
        push(
            "iida_diag's u_di".into(),
            entry(interface::DIAG, "u_di", 0),
            a.u_di,
            &mut out,
        );
        push(
            "iida_diag's u_c".into(),
            entry(interface::DIAG, "u_c", 0),
            a.u_c,
            &mut out,
        );
        push(
            "iida_diag's H_d".into(),
            entry(interface::DIAG, "H_d", 0),
            a.h_d,
            &mut out,
        );
        // dv_dzeta (the anti-windup's slope): v is affine in ζ, so v(ζ + 1) − v(ζ).
        if let Some(slope) = &dv_dzeta {
            let s1 = State {
                zeta: s.zeta + 1.0,
                ..s.clone()
            };
            if let Some(a1) = graphs.at(&s1) {
                out.push((
                    "dv_dzeta against v(ζ + 1) − v(ζ) of iida_step".into(),
                    T::of(*slope),
                    a1.v_law.sub(a.v_law),
                ));
            }
        }
        if out.is_empty() {
            bad_shape = Some(());
        }
        out
    });
    let _ = bad_shape;
    if let (Scan::Consistent { .. }, Some((name, at))) = (&scanned, &undefined_graph) {
        return mk(Status::Unknown, None, None, format!("unknown: the file's graph `{name}` is not defined (enclosed) at {}, where its definition is", show(&named_state(ctx.model, at))));
    }
    match scanned {
        Scan::Off { at, what, rel, diff } => {
            let w = Witness {
                point: named_state(ctx.model, &at),
                direction: None,
                function: None,
                node: None,
                value: iv(diff),
                detail: format!("{what}: the file's graph minus its definition, enclosed"),
            };
            mk(Status::Refuted, Some(rel), None, format!("refuted: {what} differs from its definition by ≥ {rel:.3e} of the magnitudes involved (> {REL_TOL:e}) at {}", show(&w.point))).with_witness(w)
        }
        Scan::Consistent { worst, points, undefined } if undefined > 0 => mk(
            Status::Unknown,
            Some(worst),
            None,
            format!("unknown: consistent at {points} enclosed points, but a primitive graph is not defined at {undefined} points of the domain"),
        ),
        Scan::Consistent { worst, points, undefined } => mk(
            Status::Proved,
            Some(worst),
            None,
            format!(
                "proved at {points} enclosed points{}: every derived graph equals its definition (largest relative difference {worst:.1e}){}",
                if undefined > 0 { format!(" ({undefined} outside a graph's domain)") } else { String::new() },
                if missing.is_empty() { String::new() } else { format!("; not in the file: {}", missing.join(", ")) }
            ),
        ),
    }
}
