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
use idapbc_codegen::ir::{Function, InputRole, Model};

mod compose;
mod graphs;

use compose::*;
use graphs::*;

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
fn tie_check(
    ctx: &Ctx,
    begun: Begun,
    residual: &str,
    extra_cover: &[&str],
    proofs: &[Check],
    scanned: Result<Scan, String>,
) -> Check {
    let mk =
        |status, margin, witness, message: String| begun.end(status, margin, witness, message, 0);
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
        Begun::new("closed_loop", statement, timer),
        interface::RES_CLOSED_LOOP,
        &[],
        proofs,
        scanned,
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
        Begun::new("closed_loop_iida", statement, timer),
        interface::RES_CLOSED_LOOP_IIDA,
        &[primitive::G_D],
        proofs,
        scanned,
    )
}

/// `compositions`: every derived graph of the file equals its definition.
pub(crate) fn check_compositions(ctx: &Ctx) -> Check {
    let timer = Timer(Instant::now());
    let statement = format!("every derived graph the file carries (R_d, H_d, grad_H_d, M_d_inv, u_es, u_di, u_c, u1, voltage, zeta_dot, iida_diag, dv_dzeta, iida_step's u1 and H_d) equals its definition from the primitive graphs, within {REL_TOL:e}, at {} enclosed points of the domain; the certificate uses its own compositions, never these graphs", POINTS);
    let begun = Begun::new("compositions", statement, timer);
    let mk =
        |status, margin, witness, message: String| begun.end(status, margin, witness, message, 0);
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
