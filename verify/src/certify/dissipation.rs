//! `dissipation`: `R_d ⪰ 0` on the domain (docs/math/certificate.md §2), with `R_d` composed
//! here from the primitive graphs, `R_d = sym(k G Gᵀ + D M⁻¹ M_d)`, never read from the
//! file's `R_d` graph. The gain `k` is `K_v` for plain IDA-PBC, and `K_v − κ(q)` for
//! Proposition 2 (docs/math/certificate.md §7), where the same matrix decides `L̇ ≤ 0`.

use std::time::Instant;

use idapbc_codegen::interface::primitive;

use crate::bnb::{self, Proof, Step};
use crate::error::VerifyError;
use crate::interval::Interval;
use crate::tape::{Slot, Tape};

use super::common::*;
use super::*;

/// What `dissipation` established.
#[derive(Clone, Copy, PartialEq, Debug)]
pub(crate) enum Dissipation {
    /// `R_d > 0`: `Ḣ_d < 0` unless `p = 0`.
    Definite,
    /// `R_d = k G Gᵀ ⪰ 0`, rank one: `Ḣ_d = 0` along `Gᵀ y = 0`.
    RankOne,
    /// Not proved.
    No,
}

/// The damping gain of the matrix checked.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Gain {
    /// `K_v`: the dissipation of (16).
    Plain(f64),
    /// `K_v − κ(q)`, `κ = c2 (K̂_v − K_v)² GᵀG / (4 c1 g_d)`: Proposition 2's `R_c ⪰ 0`
    /// reduced by its Schur complement (docs/math/certificate.md §7).
    Iida {
        kv: f64,
        c1: f64,
        c2: f64,
        delta: f64,
    },
}

/// The primitive graphs `R_d` is composed of, over a box.
pub(crate) struct Parts<'m> {
    m: (Tape<'m>, usize),
    md: (Tape<'m>, usize),
    g: (Tape<'m>, usize),
    d: (Tape<'m>, usize),
    gd: (Tape<'m>, usize),
    gp: Option<(Tape<'m>, usize)>,
}

/// `R_d`'s entries `r00, r01, r11`, the gain and G, as quantities over a box.
pub(crate) struct Rd {
    pub(crate) r: [Q; 3],
    pub(crate) gain: Q,
    pub(crate) g: [Q; 2],
    pub(crate) f: [Q; 3],
}

impl<'m> Parts<'m> {
    pub(crate) fn new(ctx: &Ctx<'m>) -> Result<Parts<'m>, VerifyError> {
        let one = |name: &str, rows, cols, why: &str| -> Result<(Tape<'m>, usize), VerifyError> {
            let f = ctx.q_function(name, why)?;
            let t = ctx.tape(f)?;
            let k = output(&t, name, rows, cols)?;
            Ok((t, k))
        };
        let why = "the dissipation's R_d is composed from it";
        Ok(Parts {
            m: one(primitive::M, 2, 2, why)?,
            md: one(primitive::M_D, 2, 2, why)?,
            g: one(primitive::G, 2, 1, why)?,
            d: one(primitive::D, 2, 2, why)?,
            gd: one(primitive::G_D, 1, 1, why)?,
            gp: one(
                primitive::G_PERP,
                1,
                2,
                "G⊥ D says whether the friction is matched",
            )
            .ok(),
        })
    }

    /// The coordinates any entry depends on.
    pub(crate) fn deps(&self) -> u32 {
        [&self.m, &self.md, &self.g, &self.d, &self.gd]
            .iter()
            .fold(0, |m, (t, k)| m | t.output_deps(*k))
    }

    fn entries(t: &(Tape<'m>, usize), b: &[Interval]) -> Vec<Q> {
        let (sx, sc, _) = eval_xc(&t.0, b);
        (0..t.0.f.outputs[t.1].nodes.len())
            .map(|i| entry(&t.0, t.1, i, &sx, &sc))
            .collect()
    }

    /// `R_d = sym(k G Gᵀ + D M⁻¹ M_d)` over `b`, with `M⁻¹ = adj M / det M`.
    pub(crate) fn rd(&self, b: &[Interval], gain: Gain) -> Rd {
        let m = Self::entries(&self.m, b);
        let md = Self::entries(&self.md, b);
        let g = Self::entries(&self.g, b);
        let d = Self::entries(&self.d, b);
        let det = m[0].mul(&m[3]).sub(&m[1].mul(&m[2]));
        let adj = [m[3], m[1].scale(-1.0), m[2].scale(-1.0), m[0]];
        let mul = |a: &[Q], b: &[Q]| -> [Q; 4] {
            [
                a[0].mul(&b[0]).add(&a[1].mul(&b[2])),
                a[0].mul(&b[1]).add(&a[1].mul(&b[3])),
                a[2].mul(&b[0]).add(&a[3].mul(&b[2])),
                a[2].mul(&b[1]).add(&a[3].mul(&b[3])),
            ]
        };
        let dm = mul(&d, &mul(&adj, &md));
        let f = [
            dm[0].div(&det),
            dm[1].add(&dm[2]).scale(0.5).div(&det),
            dm[3].div(&det),
        ];
        let k = match gain {
            Gain::Plain(kv) => Q::constant(kv),
            Gain::Iida { kv, c1, c2, delta } => {
                let gd = Self::entries(&self.gd, b);
                let gtg = g[0].sq().add(&g[1].sq());
                let kappa = gtg.scale(c2 * delta * delta).div(&gd[0].scale(4.0 * c1));
                Q::constant(kv).sub(&kappa)
            }
        };
        let r = [
            k.mul(&g[0].sq()).add(&f[0]),
            k.mul(&g[0].mul(&g[1])).add(&f[1]),
            k.mul(&g[1].sq()).add(&f[2]),
        ];
        Rd {
            r,
            gain: k,
            g: [g[0], g[1]],
            f,
        }
    }

    /// `G` and `g_d` over `b`, and the coordinates they depend on.
    pub(crate) fn g_and_gd(&self, b: &[Interval]) -> ([Q; 2], Q, u32) {
        let g = Self::entries(&self.g, b);
        let gd = Self::entries(&self.gd, b);
        let deps = self.g.0.output_deps(self.g.1) | self.gd.0.output_deps(self.gd.1);
        ([g[0], g[1]], gd[0], deps)
    }

    /// Is the friction exactly 0 on the whole domain, is it matched (`G⊥ D = 0`)? Decided on
    /// boxes, since a single enclosure of the whole domain may not be defined; with the boxes.
    pub(crate) fn friction_kind(&self, ctx: &Ctx, budget: &Budget) -> (bool, bool, u64) {
        let deps = self.deps();
        let zero_everywhere = |which: fn(
            &(Vec<Slot<0>>, Option<[Interval; 2]>, bool),
        ) -> Option<bool>|
         -> (bool, u64) {
            let (p, boxes) =
                bnb::prove::<()>(ctx.qdom.clone(), ctx.limits(budget.take(4096)), |b| {
                    let at = self.friction_at(b);
                    match which(&at) {
                        Some(true) => Step::Done(0.0),
                        Some(false) => Step::Refuted(()),
                        None => Step::Split(deps),
                    }
                });
            budget.spend(boxes);
            (matches!(p, Proof::Proved(_)), boxes)
        };
        let (frictionless, b1) =
            zero_everywhere(|(d, _, ok)| ok.then(|| d.iter().all(|x| x.j.v.is_zero())));
        let (matched, b2) = if self.gp.is_some() {
            zero_everywhere(|(_, gpd, _)| gpd.map(|g| g.iter().all(|x| x.is_zero())))
        } else {
            (false, 0)
        };
        (frictionless, matched, b1 + b2)
    }

    /// `D` (all four entries) and, if the file has `G⊥`, `G⊥ D`, in plain intervals over `b`.
    fn friction_at(&self, b: &[Interval]) -> (Vec<Slot<0>>, Option<[Interval; 2]>, bool) {
        let mut s = Vec::new();
        self.d.0.eval::<0>(b, &mut s);
        let dv: Vec<Slot<0>> = self.d.0.f.outputs[self.d.1]
            .nodes
            .iter()
            .map(|id| s[id.index()])
            .collect();
        let ok = dv.iter().all(|x| x.ok);
        let gpd = self.gp.as_ref().and_then(|(t, k)| {
            let mut sp = Vec::new();
            t.eval::<0>(b, &mut sp);
            let gp: Vec<Slot<0>> = t.f.outputs[*k]
                .nodes
                .iter()
                .map(|id| sp[id.index()])
                .collect();
            gp.iter().all(|x| x.ok).then(|| {
                [
                    gp[0].j.v.mul(dv[0].j.v).add(gp[1].j.v.mul(dv[2].j.v)),
                    gp[0].j.v.mul(dv[1].j.v).add(gp[1].j.v.mul(dv[3].j.v)),
                ]
            })
        });
        (dv, gpd, ok)
    }
}

/// The check of `R ⪰ 0` for the gain `gain`, named `name`; what it established.
pub(crate) fn check_dissipation(
    ctx: &Ctx,
    name: &str,
    statement: String,
    gain: Gain,
) -> Result<(Check, Dissipation), VerifyError> {
    let timer = Timer(Instant::now());
    let names = q_names(ctx);
    let begun = Begun::new(name, statement, timer);
    let mk = |status, margin, witness, message: String, boxes| {
        begun.end(status, margin, witness, message, boxes)
    };
    let parts = match Parts::new(ctx) {
        Ok(p) => p,
        Err(e) => {
            return Ok((
                mk(Status::Unknown, None, None, format!("unknown: {e}"), 0),
                Dissipation::No,
            ))
        }
    };
    let deps = parts.deps();
    let budget = Budget::new(ctx.opts.max_boxes);
    let (frictionless, matched, b12) = parts.friction_kind(ctx, &budget);
    if frictionless {
        // R = k G Gᵀ: ⪰ 0 exactly when k ≥ 0 on the domain (rank one).
        let (p, boxes) = bnb::prove(
            ctx.qdom.clone(),
            ctx.limits(budget.take(ctx.opts.max_boxes)),
            |b| {
                let c = bnb::center(b);
                let r = parts.rd(b, gain);
                let k = r.gain.enclose(b, &c);
                // Proposition 2 needs the gain strictly positive: then L̇ = 0 only where
                // Gᵀ y = 0 and ε̃ = 0.
                let strict = matches!(gain, Gain::Iida { .. });
                if k.lo > 0.0 || (!strict && k.lo >= 0.0) {
                    return Step::Done(k.lo);
                }
                if r.gain.ok_c && r.gain.c.v.hi < 0.0 {
                    return Step::Refuted(Witness {
                        point: ctx.named_q(&c),
                        direction: None,
                        function: None,
                        node: None,
                        value: iv(r.gain.c.v),
                        detail: "the damping gain of R here (< 0)".into(),
                    });
                }
                Step::Split(deps)
            },
        );
        let boxes = boxes + b12;
        return Ok(match p {
            Proof::Proved(m) => (
                mk(Status::Proved, Some(0.0), None, format!("proved: the friction D is 0, so R = k G Gᵀ ⪰ 0 with the gain k ≥ {m:.6e} on the whole domain: the energy's rate is −k (Gᵀ y)² ≤ 0 (rank one: no decrease along Gᵀ y = 0)"), boxes),
                Dissipation::RankOne,
            ),
            Proof::Refuted(w) => (
                mk(Status::Refuted, Some(w.value[1]), None, format!("refuted: the gain k ∈ [{:.6e}, {:.6e}] < 0 at {}", w.value[0], w.value[1], show(&w.point)), boxes).with_witness(w),
                Dissipation::No,
            ),
            Proof::Unknown(why, b) => (mk(Status::Unknown, None, None, unknown_message(&why, &b, &names), boxes), Dissipation::No),
        });
    }
    let friction_note = if matched {
        "the friction is matched (G⊥ D = 0: along G), so the law could cancel it with G⁺ D M⁻¹ p; the law is the design's and is not changed".to_string()
    } else {
        "the plant's friction is not matched (G⊥ D ≠ 0): it acts in the coordinate the actuator cannot reach, where damping injection adds nothing (a known obstacle of IDA-PBC, docs/math/certificate.md); `--damping none` certifies the frictionless plant".to_string()
    };
    let (proof, boxes) = bnb::prove(
        ctx.qdom.clone(),
        ctx.limits(budget.take(ctx.opts.max_boxes)),
        |b| {
            let c = bnb::center(b);
            let Rd {
                r: [r00, r01, r11],
                g: [g1, g2],
                ..
            } = parts.rd(b, gain);
            let tr = r00.add(&r11);
            let det = r00.mul(&r11).sub(&r01.sq());
            let (te, de) = (tr.enclose(b, &c), det.enclose(b, &c));
            if te.lo > 0.0 && de.lo > 0.0 {
                return Step::Done(lambda_min_lo(te.hi, de.lo));
            }
            if r00.ok_c && r01.ok_c && r11.ok_c && g1.ok_c && g2.ok_c {
                // Candidate directions: the f64 eigenvector of the smaller eigenvalue, and G's
                // perpendicular.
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
                        let (_, gpd, _) = parts.friction_at(&point_box(&c));
                        let gpd = gpd.map_or("not in the file".to_string(), |g| {
                            format!("({:.3e}, {:.3e})", g[0].mid(), g[1].mid())
                        });
                        return Step::Refuted(Witness {
                        point: ctx.named_q(&c),
                        direction: Some(y.to_vec()),
                        function: None,
                        node: None,
                        value: iv(quad),
                        detail: format!("yᵀ R y for |y| = 1 (< 0: the energy grows for p = M_d y); Gᵀ y = {:.3e}, G⊥ D = {gpd}", gm1 * y[0] + gm2 * y[1]),
                    });
                    }
                }
            }
            Step::Split(deps)
        },
    );
    let boxes = boxes + b12;
    Ok(match proof {
        Proof::Proved(m) => (
            mk(Status::Proved, Some(m), None, format!("proved: λ_min ≥ {m:.6e} > 0 on the whole domain: the energy decreases unless p = 0{}", if matched { "; the friction is matched (G⊥ D = 0)" } else { "; the friction is not matched (G⊥ D ≠ 0) but dissipates here" }), boxes),
            Dissipation::Definite,
        ),
        Proof::Refuted(w) => (
            mk(
                Status::Refuted,
                Some(w.value[1]),
                None,
                format!("refuted: yᵀ R y ∈ [{:.6e}, {:.6e}] at {} with y = ({:.6}, {:.6}); {}", w.value[0], w.value[1], show(&w.point), w.direction.as_ref().map_or(0.0, |d| d[0]), w.direction.as_ref().map_or(0.0, |d| d[1]), friction_note),
                boxes,
            )
            .with_witness(w),
            Dissipation::No,
        ),
        Proof::Unknown(why, b) => (mk(Status::Unknown, None, None, format!("{}; {friction_note}", unknown_message(&why, &b, &names)), boxes), Dissipation::No),
    })
}
