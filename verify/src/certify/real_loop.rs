//! `idapbc verify --certify --loop real`: a certified region of attraction of the loop as it
//! runs (docs/math/certificate.md, "The loop as it runs").
//!
//! The state is `x = (q, q̇, ζ) ∈ R⁵` and the closed loop `ẋ = F(x) = (q̇, f + g v, ζ̇)`, with
//! `f`, `g` the model file's `plant` (its friction as given, `d = 0`) and `v`, `ζ̇` its
//! `iida_step` (the default gains, the integral state included). The certificate:
//!
//! 1. `x*`: Newton on `F = 0` from `(q*, 0, 0)`; `F(x*)` enclosed.
//! 2. `A = ∂F/∂x(x*)` from forward-mode jets at the point.
//! 3. `P` from `(A + αI)ᵀP + P(A + αI) = −Q` (the Kronecker form, in f64; `Q` the identity in
//!    the coordinates scaled by the domain, `α` half the linearised loop's decay rate), `P ≻ 0`
//!    by an interval Cholesky factorisation; if it is not, `A` is not Hurwitz and the result
//!    is `refuted`. The search runs in `y = M (x − x*)`, `V = |y|²`, `P = MᵀM`.
//! 4. The largest level `c` of a decreasing ladder (then refined by bisection) that one of two
//!    arguments proves, after 4,000 samples of `{V ≤ c}` that may refute it. (a) Contraction
//!    on the whole ball: over every box of a cover of `{V ≤ c}`, the law defined and C²,
//!    `|v| < supply`, and every symmetric `−(J_y + J_yᵀ) − 2μI` positive definite (interval
//!    Cholesky; `J_y` the interval Jacobian of `ẏ`, `μ = 2|ẏ(0)|/√c`): then `V̇ < 0` on
//!    `{V = c}` and the loop contracts in `|·|_P` on the convex invariant set `{V ≤ c}`, so
//!    it holds exactly one equilibrium, to which every solution in it converges. (b) Where a
//!    sample contradicts (a): on the shell `{r ≤ V ≤ c}`, `V̇ = 2(x − x*)ᵀP F(x) < 0` (the
//!    smaller of its Taylor form and that of its exact quadratic part at `x*` plus the rest),
//!    `|v| < supply` and the law defined; and (a) with `μ = 0` on the inner set `{V ≤ r}`,
//!    which is forward invariant (`V̇ < 0` on `V = r`). The ellipsoid lies inside every
//!    input's domain (by the choice of the ladder's top).
//!
//! What the supervisor reads: [`RealLoop::value`], [`RealLoop::contains`].

// Matrix code: indices read as the formulas do, and `!(x > 0.0)` refuses NaN on purpose.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use std::cell::Cell;
use std::time::{Duration, Instant};

use idapbc_codegen::interface::{self, primitive};
use idapbc_codegen::ir::Model;
use idapbc_rng::SplitMix64;
use serde::Serialize;

use crate::bnb::{self, Boxn, Limits, Proof, Step};
use crate::error::VerifyError;
use crate::interval::{next_down, next_up, Interval};
use crate::jet::{taylor, Jet};
use crate::tape::{Slot, Tape};

use super::Status;

/// The dimension of the loop's state: two `q`, two `q̇`, `ζ`.
pub const DIM: usize = 5;
type J5 = Jet<DIM>;

/// The relative margin of [`RealLoop::contains`], `V < c (1 − margin)`: it absorbs the f64
/// evaluation of `V`, so that a state said inside is inside the proved region.
pub const CONTAINS_MARGIN: f64 = 1e-9;

/// The format name of a real-loop region.
pub const REAL_LOOP_FORMAT: &str = "idapbc-real-loop-region";

/// The limits of [`certify_real_loop`].
#[derive(Clone, Copy, Debug)]
pub struct RealLoopOptions {
    /// The most boxes one level's branch and bound may evaluate.
    pub max_boxes: u64,
    /// The time limit of the whole search.
    pub time: Duration,
    /// Bisection steps between the largest level proved and the smallest one that was not.
    pub refine: u32,
    /// Random points of each level's shell evaluated before its branch and bound (a cheap
    /// refutation of a level that is too large).
    pub samples: usize,
    /// Tighten every node of the law and the plant by its Taylor forms around the box's
    /// centre ([`Tape::eval_centered`]), not only `V̇` at the end: fewer boxes, each dearer.
    pub node_taylor: bool,
    /// `Q = diag(1/wᵢ²)` (`wᵢ` the half-width of input `i`'s domain: the identity in the
    /// coordinates scaled by the domain) rather than `Q = I`.
    pub domain_scaled_q: bool,
    /// `P` solves `(A + αI)ᵀP + P(A + αI) = −Q` with `α` this fraction of the linearised
    /// loop's decay rate (0: the plain Lyapunov equation), so that `V̇ ≤ −2αV` near `x*`.
    pub shift: f64,
    /// The most boxes the inner contraction argument may evaluate for one inner level.
    pub inner_boxes: u64,
    /// The first level tried, if not the largest the domain allows.
    pub c_start: Option<f64>,
    /// Bound `V̇` on a box of the shell as its quadratic part at `x*` (exactly) plus the Taylor
    /// forms of the rest, as well as by the Taylor forms of `V̇` itself (docs §8).
    pub quadratic_split: bool,
    /// Bisect a box of the shell along the coordinate whose width contributes most to the
    /// Taylor form of the condition that failed, rather than the widest.
    pub smart_split: bool,
    /// Try the contraction argument on the whole of `{V ≤ c}` first (no shell), when no
    /// sample contradicts it, with up to `max_boxes` boxes.
    pub whole_ball: bool,
    /// Abandon a level's branch and bound once it projects more than `max_boxes` (from
    /// the volume it has decided after a tenth of them), so that the budget reaches lower
    /// levels.
    pub abandon: bool,
    /// The ratio between a level of the ladder and the next one down.
    pub ladder: f64,
}

impl Default for RealLoopOptions {
    fn default() -> Self {
        RealLoopOptions {
            max_boxes: 2_000_000,
            time: Duration::from_secs(600),
            refine: 4,
            samples: 4000,
            node_taylor: true,
            domain_scaled_q: true,
            shift: 0.5,
            inner_boxes: 200,
            c_start: None,
            quadratic_split: true,
            smart_split: true,
            whole_ball: true,
            abandon: true,
            ladder: 0.25,
        }
    }
}

/// One level of the search.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LevelTry {
    /// The level `c`.
    pub c: f64,
    /// The inner level `r`.
    pub r: f64,
    /// Proved, refuted (a point of the shell where a condition fails), or unknown.
    pub status: Status,
    /// Boxes evaluated.
    pub boxes: u64,
    /// Seconds.
    pub seconds: f64,
    /// What happened.
    pub message: String,
}

/// A point where a condition fails.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LoopWitness {
    /// The state, in [`RealLoop::state`]'s order.
    pub x: Vec<f64>,
    /// `V(x)`.
    pub v_level: f64,
    /// What fails there, with its certified enclosure.
    pub detail: String,
}

/// A certified region of attraction `{x : (x − x*)ᵀ P (x − x*) < c}` of the real loop.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RealLoop {
    /// [`REAL_LOOP_FORMAT`].
    pub format: String,
    /// The model's name.
    pub model: String,
    /// The state's names: the `q` inputs, the `q_dot` inputs, `zeta`.
    pub state: Vec<String>,
    /// The equilibrium (Remark 6): `q*`, `q̇ = 0`, the `ζ*` with `v = 0` and `ζ̇ = 0`.
    pub x_star: Vec<f64>,
    /// A certified enclosure of each component of `F(x*)`.
    pub f_star: Vec<[f64; 2]>,
    /// `A = ∂F/∂x(x*)`, row-major `n × n`.
    pub a: Vec<Vec<f64>>,
    /// `Q` in `AᵀP + PA = −Q`, diagonal: `1/wᵢ²` with `wᵢ` the half-width of input `i`'s
    /// domain (the identity in the coordinates scaled by the domain), or all 1.
    pub q_diag: Vec<f64>,
    /// The shift `α` of the Lyapunov equation `(A + αI)ᵀP + P(A + αI) = −Q`.
    pub shift: f64,
    /// `P`, `n × n`, symmetric: `MᵀM` ([`RealLoop::t_inv`]), the Lyapunov equation's solution
    /// up to rounding.
    pub p: Vec<Vec<f64>>,
    /// `M`, row-major `n × n`: `V(x) = |M (x − x*)|²` is what the region is a sublevel set of
    /// (`P = MᵀM`; `M = Uᵀ Lᵀ` with `L` the Cholesky factor of the Lyapunov equation's
    /// solution and `U` a rotation).
    pub t_inv: Vec<Vec<f64>>,
    /// The level: the region is `{V < c}` (0 when nothing is proved).
    pub c: f64,
    /// The inner level of the contraction argument.
    pub r: f64,
    /// The largest level whose ellipsoid's box stays inside every input's domain.
    pub c_domain: f64,
    /// The guarded coordinate.
    pub guarded: Option<String>,
    /// Its largest offset from rest inside the region, `sqrt(c / P_uu)` (the rest of `x` at `x*`).
    pub bound_from_rest: Option<f64>,
    /// A certified upper bound of `|v|` on the region.
    pub v_max: f64,
    /// The supply (V): `|v|` stays below it, so neither saturation nor anti-windup acts.
    pub supply: f64,
    /// What the proof assumes of the loop.
    pub assumptions: Vec<String>,
    /// Every level tried, in order.
    pub levels: Vec<LevelTry>,
    /// Boxes evaluated, over every level.
    pub boxes: u64,
    /// Seconds, over the whole search.
    pub seconds: f64,
    /// Proved (the region is certified), refuted (`A` is not Hurwitz, or a witness at every
    /// level tried), unknown (a limit).
    pub status: Status,
    /// What the result means.
    pub message: String,
    /// The witness of the last level that was refuted, if any.
    pub witness: Option<LoopWitness>,
}

impl RealLoop {
    /// `V(x) = (x − x*)ᵀ P (x − x*)` (NaN for a state of the wrong length).
    pub fn value(&self, x: &[f64]) -> f64 {
        if x.len() != self.x_star.len() {
            return f64::NAN;
        }
        let d: Vec<f64> = x.iter().zip(&self.x_star).map(|(a, b)| a - b).collect();
        if self.t_inv.len() == d.len() {
            // |M d|², the form the proof is about.
            return self
                .t_inv
                .iter()
                .map(|row| row.iter().zip(&d).map(|(a, b)| a * b).sum::<f64>().powi(2))
                .sum();
        }
        let mut s = 0.0;
        for (i, di) in d.iter().enumerate() {
            for (j, dj) in d.iter().enumerate() {
                s += di * self.p[i][j] * dj;
            }
        }
        s
    }

    /// Whether `x` is inside the certified region, `V(x) < c` (false when nothing is proved,
    /// or for a state that is not finite or of the wrong length). `V` is evaluated in f64: a
    /// relative margin of 1e-9 on `c` keeps its rounding on the safe side.
    pub fn contains(&self, x: &[f64]) -> bool {
        self.status == Status::Proved
            && x.iter().all(|v| v.is_finite())
            && self.value(x) < self.c * (1.0 - CONTAINS_MARGIN)
    }

    /// The point of the ellipsoid `{V ≤ level}` that `u` (a point of the unit ball) maps to:
    /// `x* + sqrt(level) M⁻¹ u` (`M` = [`RealLoop::t_inv`]). `None` for a `u` of the wrong
    /// length or a region without `M`.
    pub fn from_unit_ball(&self, u: &[f64], level: f64) -> Option<Vec<f64>> {
        let n = self.x_star.len();
        if u.len() != n || self.t_inv.len() != n {
            return None;
        }
        let s = level.max(0.0).sqrt();
        let d = solve(self.t_inv.clone(), u.iter().map(|v| s * v).collect())?;
        Some(d.iter().zip(&self.x_star).map(|(a, b)| a + b).collect())
    }

    /// The region's lines for the command line.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let st = match self.status {
            Status::Proved => "proved",
            Status::Refuted => "refuted",
            Status::Unknown => "unknown",
        };
        s.push_str(&format!(
            "real loop: x = ({}), x* = ({})\n",
            self.state.join(", "),
            self.x_star
                .iter()
                .map(|v| format!("{v:.6e}"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        if self.status == Status::Proved {
            s.push_str(&format!(
                "  region {{(x − x*)ᵀ P (x − x*) < c}}: c = {:.6e}, inner r = {:.6e} (domain allows c ≤ {:.6e})\n",
                self.c, self.r, self.c_domain
            ));
            if let (Some(g), Some(b)) = (&self.guarded, self.bound_from_rest) {
                s.push_str(&format!("  bound from rest: |{g} − {g}*| < {b:.6e}\n"));
            }
            s.push_str(&format!(
                "  |v| ≤ {:.6e} V on the region (supply {} V)\n",
                self.v_max, self.supply
            ));
        } else {
            // Nothing to report of a region: no c, no bound of |v|.
            s.push_str(&format!(
                "  no region proved (the domain allows c ≤ {:.6e}; supply {} V)\n",
                self.c_domain, self.supply
            ));
        }
        for a in &self.assumptions {
            s.push_str(&format!("  assumes: {a}\n"));
        }
        s.push_str(&format!(
            "  boxes {}, {:.2} s, levels tried {}\n",
            self.boxes,
            self.seconds,
            self.levels.len()
        ));
        s.push_str(&format!("  status: {st}\n  {}\n", self.message));
        s
    }
}

/// A point uniform in the unit ball of `R^n` (a Gaussian direction, a radius `U^{1/n}`).
pub fn uniform_in_ball(rng: &mut SplitMix64, n: usize) -> Vec<f64> {
    loop {
        let mut g: Vec<f64> = (0..n)
            .map(|_| {
                // Box–Muller.
                let u1 = rng.next_f64().max(1e-300);
                let u2 = rng.next_f64();
                (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
            })
            .collect();
        let norm = g.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm > 1e-12 {
            let rad = rng.next_f64().powf(1.0 / n as f64);
            for v in &mut g {
                *v *= rad / norm;
            }
            return g;
        }
    }
}

/// The two functions of the loop, ready for interval evaluation.
struct Sys<'m> {
    step: Tape<'m>,
    plant: Tape<'m>,
    v: usize,
    zd: usize,
    f: [usize; 2],
    g: [usize; 2],
}

/// The loop's quantities over a box (or at a point).
struct Eval {
    f: [J5; DIM],
    v: J5,
    ok: bool,
    smooth: bool,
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
    fn centered(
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
    fn point(&self, cs: &Coords, y: &[f64; DIM], w: &mut Work) -> Eval {
        let sc = cs.seeds(&y.map(Interval::point));
        self.step.eval_seeded::<DIM>(&sc, None, &mut w.sc);
        self.plant.eval_seeded::<DIM>(&sc[..4], None, &mut w.pc);
        Sys::of((&w.sc, &w.pc), &sc, self)
    }

    /// At the point `x` (jets with respect to `x` itself).
    fn at_point(&self, x: &[f64], w: &mut Work) -> Eval {
        let pc: Boxn = x.iter().map(|&v| Interval::point(v)).collect();
        self.step.eval::<DIM>(&pc, &mut w.sc);
        self.plant.eval::<DIM>(&pc[..4], &mut w.pc);
        let seeds: [J5; DIM] = core::array::from_fn(|i| J5::var(pc[i], i));
        Sys::of((&w.sc, &w.pc), &seeds, self)
    }
}

#[derive(Default)]
struct Work {
    sc: Vec<Slot<DIM>>,
    sx: Vec<Slot<DIM>>,
    pc: Vec<Slot<DIM>>,
    px: Vec<Slot<DIM>>,
}

/// The coordinates of the search: `y = M (x − x*)` with `M` an f64 matrix taken exactly, so
/// that `V = |y|²` with `P := MᵀM`; `x = x* + M⁻¹ y` with `M⁻¹` enclosed (`t`).
struct Coords {
    xs: [f64; DIM],
    t: [[Interval; DIM]; DIM],
    m: [[f64; DIM]; DIM],
}

impl Coords {
    /// The inputs' jets over the box `yb` of `y`: value `x*ₖ + Σⱼ (M⁻¹)ₖⱼ yⱼ`, gradient row
    /// `k` of `M⁻¹`.
    fn seeds(&self, yb: &[Interval; DIM]) -> [J5; DIM] {
        core::array::from_fn(|k| {
            let mut v = Interval::point(self.xs[k]);
            let mut j = J5::constant(Interval::ZERO);
            for (m, y) in yb.iter().enumerate() {
                v = v.add(self.t[k][m].mul(*y));
                j.g[m] = self.t[k][m];
            }
            j.v = v;
            j
        })
    }

    /// `ẏ = M F` as jets in `y`.
    fn ydot(&self, f: &[J5; DIM]) -> [J5; DIM] {
        core::array::from_fn(|i| {
            let mut a = J5::constant(Interval::ZERO);
            for (j, fj) in f.iter().enumerate() {
                if self.m[i][j] != 0.0 {
                    a = a.add(&fj.scale(Interval::point(self.m[i][j])));
                }
            }
            a
        })
    }

    fn x_of(&self, y: &[f64]) -> Vec<f64> {
        (0..DIM)
            .map(|k| self.xs[k] + (0..DIM).map(|m| self.t[k][m].mid() * y[m]).sum::<f64>())
            .collect()
    }
}

/// The eigenvectors (columns) of a symmetric matrix, by cyclic Jacobi rotations.
fn jacobi_eigenvectors(mut a: [[f64; DIM]; DIM]) -> [[f64; DIM]; DIM] {
    let mut v = [[0.0; DIM]; DIM];
    for (i, r) in v.iter_mut().enumerate() {
        r[i] = 1.0;
    }
    for _ in 0..100 {
        let off: f64 = (0..DIM)
            .flat_map(|i| (0..DIM).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        let diag: f64 = (0..DIM).map(|i| a[i][i] * a[i][i]).sum();
        if off <= 1e-30 * diag {
            break;
        }
        for p in 0..DIM {
            for q in p + 1..DIM {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..DIM {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..DIM {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in v.iter_mut() {
                    let (vp, vq) = (row[p], row[q]);
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    v
}

/// An enclosure of `M⁻¹` from an approximate inverse `R`: with `E = I − R M`, `β = ‖E‖∞ < 1`,
/// `‖M⁻¹ − R‖∞ ≤ ‖R‖∞ β / (1 − β)` (the Neumann series of `(R M)⁻¹`), which bounds every entry.
fn enclose_inverse(m: &[[f64; DIM]; DIM], r: &[[f64; DIM]; DIM]) -> Option<[[Interval; DIM]; DIM]> {
    let mut beta = Interval::ZERO;
    let mut rn = Interval::ZERO;
    for i in 0..DIM {
        let mut row = Interval::ZERO;
        let mut rrow = Interval::ZERO;
        for j in 0..DIM {
            let mut e = if i == j {
                Interval::ONE
            } else {
                Interval::ZERO
            };
            for k in 0..DIM {
                e = e.sub(Interval::point(r[i][k]).mul(Interval::point(m[k][j])));
            }
            row = row.add(Interval::point(e.mag()));
            rrow = rrow.add(Interval::point(r[i][j].abs()));
        }
        beta = Interval::point(beta.hi.max(row.hi));
        rn = Interval::point(rn.hi.max(rrow.hi));
    }
    if !(beta.hi < 1.0) {
        return None;
    }
    let delta = rn.mul(beta).div(Interval::ONE.sub(beta)).hi;
    Some(core::array::from_fn(|i| {
        core::array::from_fn(|j| {
            Interval::new(next_down(r[i][j] - delta), next_up(r[i][j] + delta))
        })
    }))
}

/// At the point `y` (f64 midpoints: a measurement, not a proof): `V̇/V` and the largest
/// eigenvalue of the symmetric part of `∂ẏ/∂y`. `None` where the law is not defined.
fn point_rates(e: &Eval, cs: &Coords, y: &[f64; DIM]) -> Option<(f64, f64)> {
    let yb = y.map(Interval::point);
    if !e.ok {
        return None;
    }
    let yd = cs.ydot(&e.f);
    let vv: f64 = y.iter().map(|v| v * v).sum();
    let rate = vdot(&yb, &yd).v.mid() / vv;
    let sym: [[f64; DIM]; DIM] = core::array::from_fn(|i| {
        core::array::from_fn(|j| 0.5 * (yd[i].g[j].mid() + yd[j].g[i].mid()))
    });
    let u = jacobi_eigenvectors(sym);
    let lam = (0..DIM)
        .map(|k| {
            (0..DIM)
                .map(|i| (0..DIM).map(|j| u[i][k] * sym[i][j] * u[j][k]).sum::<f64>())
                .sum::<f64>()
        })
        .fold(f64::NEG_INFINITY, f64::max);
    Some((rate, lam))
}

/// The quadratic part of `V̇` at `x*`, `q(y) = Σᵢ sᵢ yᵢ²` (`sᵢ` the diagonal of
/// `∂ẏ/∂y + ∂ẏ/∂yᵀ` at `y = 0`, f64 numbers taken exactly), and `s_max = maxᵢ sᵢ`.
struct Quad {
    s: [f64; DIM],
    s_max: f64,
}

impl Quad {
    /// `q` as a jet over `yb` (value, gradient `2 sᵢ yᵢ`, Hessian `2 diag(s)`), exact up to
    /// outward rounding: the value is `Σ sᵢ yᵢ²` with `yᵢ²` the exact range of a square.
    fn jet(&self, yb: &[Interval; DIM]) -> J5 {
        let mut a = J5::constant(Interval::ZERO);
        for i in 0..DIM {
            a = a.add(&J5::var(yb[i], i).sq().scale(Interval::point(self.s[i])));
        }
        a
    }
}

/// An upper bound of `V̇` on the part of the box `yb` where `|y|² ≥ r` (docs §8, the
/// quadratic split): `V̇ = q + N` with `q` the quadratic part at `x*` ([`Quad`]) and `N = V̇ − q`
/// the rest. `q` is bounded exactly (by `Σ sᵢ min yᵢ²`, and, when every `sᵢ < 0`, by
/// `s_max |y|² ≤ s_max max(r, min |y|²)`), `N` by the Taylor forms of its jets (those of `V̇`
/// less `q`'s), whose errors shrink with the nonlinearity and not with the distance to `x*`.
/// Also bounded by the plain Taylor form of `V̇`; the smaller bound is returned.
#[allow(clippy::too_many_arguments)]
fn split_vdot(
    vdx: &J5,
    vdc: &J5,
    yb: &[Interval; DIM],
    yc: &[f64; DIM],
    smooth: bool,
    quad: &Quad,
    vq: Interval,
    r: f64,
) -> f64 {
    let plain = enclose(vdx, vdc, yb, yc, smooth).hi;
    if !smooth {
        return plain;
    }
    let qx = quad.jet(yb);
    let qc = quad.jet(&yc.map(Interval::point));
    let n = taylor(&vdx.sub(&qx), &vdc.sub(&qc), yb, yc);
    let mut qhi = qx.v.hi;
    if quad.s_max < 0.0 {
        let least = Interval::point(vq.lo.max(r));
        qhi = qhi.min(Interval::point(quad.s_max).mul(least).hi);
    }
    plain.min(n.add(Interval::point(qhi)).hi)
}

/// The coordinate whose width contributes most to the second-order Taylor form of `f` over
/// `yb` around `yc` (`|∂ᵢf(c)| hᵢ + ½ Σⱼ |∂ᵢⱼf(Y)| hᵢ hⱼ`, `hᵢ` the half-widths).
fn widest_term(fx: &J5, fc: &J5, yb: &[Interval; DIM], yc: &[f64; DIM]) -> Option<usize> {
    let h: [f64; DIM] = core::array::from_fn(|i| (yb[i].hi - yc[i]).max(yc[i] - yb[i].lo));
    let mut best = None;
    let mut best_t = 0.0;
    for i in 0..DIM {
        let mut t = fc.g[i].mag() * h[i];
        for j in 0..DIM {
            t += 0.5 * fx.h[i][j].mag() * h[i] * h[j];
        }
        if t.is_finite() && t > best_t && h[i] > 0.0 {
            best_t = t;
            best = Some(i);
        }
    }
    best
}

fn volume(b: &[Interval]) -> f64 {
    b.iter().map(|i| i.width()).product()
}

/// Whether a branch and bound that has evaluated `n` boxes and decided the fraction `done`
/// of its root's volume should be abandoned: after a tenth of `max_boxes`, when `n / done`
/// projects more than `max_boxes` (a heuristic that only ever gives up: the level is
/// then `unknown`, and the budget goes to the next level of the ladder).
fn abandon(n: u64, done: f64, opts: &RealLoopOptions) -> Option<String> {
    if !opts.abandon || n < opts.max_boxes / 10 || n == 0 {
        return None;
    }
    let projected = n as f64 / done.max(1e-300);
    (projected > opts.max_boxes as f64).then(|| {
        format!(
            "abandoned after {n} boxes: {:.2}% of the volume decided, about {projected:.3e} boxes projected",
            100.0 * done
        )
    })
}

/// `V̇ = 2 yᵀ ẏ` as a jet in `y` over `yb`.
fn vdot(yb: &[Interval; DIM], ydot: &[J5; DIM]) -> J5 {
    let mut a = J5::constant(Interval::ZERO);
    for i in 0..DIM {
        a = a.add(&J5::var(yb[i], i).mul(&ydot[i]));
    }
    a.scale(Interval::point(2.0))
}

fn sum_sq(yb: &[Interval]) -> Interval {
    yb.iter().fold(Interval::ZERO, |a, y| a.add(y.sq()))
}

fn enclose(x: &J5, c: &J5, b: &[Interval; DIM], cc: &[f64; DIM], smooth: bool) -> Interval {
    if !smooth {
        return x.v;
    }
    taylor(x, c, b, cc)
}

/// Cholesky in f64 (`None` if a pivot is not positive).
fn cholesky(p: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = p.len();
    let mut l = vec![vec![0.0; n]; n];
    for j in 0..n {
        let mut s = p[j][j];
        for k in 0..j {
            s -= l[j][k] * l[j][k];
        }
        if !(s > 0.0) {
            return None;
        }
        l[j][j] = s.sqrt();
        for i in j + 1..n {
            let mut t = p[i][j];
            for k in 0..j {
                t -= l[i][k] * l[j][k];
            }
            l[i][j] = t / l[j][j];
        }
    }
    Some(l)
}

/// Interval Cholesky of the lower triangle of `m`: `Some(smallest pivot²'s lower bound)` when
/// every pivot is certified positive, so that every symmetric matrix whose lower triangle lies
/// in `m`'s is positive definite (inclusion monotonicity: its own pivots lie in these).
fn interval_cholesky(m: &[[Interval; DIM]; DIM]) -> Result<f64, (usize, Interval)> {
    let mut l = [[Interval::ZERO; DIM]; DIM];
    let mut least = f64::INFINITY;
    for j in 0..DIM {
        let mut s = m[j][j];
        for k in 0..j {
            s = s.sub(l[j][k].sq());
        }
        if !(s.lo > 0.0) {
            return Err((j, s));
        }
        least = least.min(s.lo);
        let d = s.sqrt();
        l[j][j] = d;
        for i in j + 1..DIM {
            let mut t = m[i][j];
            for k in 0..j {
                t = t.sub(l[i][k].mul(l[j][k]));
            }
            l[i][j] = t.div(d);
        }
    }
    Ok(least)
}

/// Solves `a x = b` by Gaussian elimination with partial pivoting (`None` if singular).
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    let scale = a
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(1e-300);
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if !(a[piv][col].abs() > 1e-13 * scale) {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for i in col + 1..n {
            let f = a[i][col] / a[col][col];
            if f != 0.0 {
                for k in col..n {
                    a[i][k] -= f * a[col][k];
                }
                b[i] -= f * b[col];
            }
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let mut t = b[i];
        for k in i + 1..n {
            t -= a[i][k] * x[k];
        }
        x[i] = t / a[i][i];
    }
    Some(x)
}

/// `AᵀP + PA = −diag(q)` by its Kronecker form `(I ⊗ Aᵀ + Aᵀ ⊗ I) vec P = −vec diag(q)`.
pub fn lyapunov(a: &[[f64; DIM]; DIM], q: &[f64; DIM]) -> Option<[[f64; DIM]; DIM]> {
    let n = DIM;
    let mut k = vec![vec![0.0; n * n]; n * n];
    // vec P column-major: index i + n j for P_ij. (AᵀP)_ij = Σ_k A_ki P_kj; (PA)_ij = Σ_k P_ik A_kj.
    for i in 0..n {
        for j in 0..n {
            let row = i + n * j;
            for kk in 0..n {
                k[row][kk + n * j] += a[kk][i];
                k[row][i + n * kk] += a[kk][j];
            }
        }
    }
    let mut rhs = vec![0.0; n * n];
    for i in 0..n {
        rhs[i + n * i] = -q[i];
    }
    let x = solve(k, rhs)?;
    let mut p = [[0.0; DIM]; DIM];
    for i in 0..n {
        for j in 0..n {
            p[i][j] = 0.5 * (x[i + n * j] + x[j + n * i]);
        }
    }
    Some(p)
}

/// The certified region of attraction of the real loop: the model file's `iida_step` (the
/// integral state included) on its `plant` (friction as given, `d = 0`), `|v|` below the
/// rig's supply. `params` are the model's, in order (its defaults: `model.default_params()`).
///
/// Errors for a model the construction does not apply to (no roles, not 2-DOF, no `plant`
/// or `iida_step`, no `rig`); a loop that is not stable, or a region that cannot be proved,
/// is a result (`refuted`, `unknown`).
pub fn certify_real_loop(
    model: &Model,
    params: &[f64],
    opts: &RealLoopOptions,
) -> Result<RealLoop, VerifyError> {
    let start = Instant::now();
    let deadline = start + opts.time;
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
    let step_f = model
        .function(interface::STEP)
        .ok_or_else(|| VerifyError::MissingFunction {
            name: interface::STEP.into(),
            why: "the real loop's law (v, zeta_dot)".into(),
        })?;
    let plant_f = model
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
    let mut assumptions = vec![
        "the controller's command equals iida_step's v: no dead-zone compensation (controller::Config::dead_zone = None) and a motor without dead zone; saturation and anti-windup configured at the supply never act, since |v| < supply on the region".to_string(),
        "continuous control (the law evaluated at the state, ζ integrated exactly), no disturbance (d = 0), the plant as the model file's `plant` with its friction at the parameter values".to_string(),
    ];
    if let Some(dz) = rig.dead_zone {
        assumptions.push(format!(
            "this rig declares a dead zone of {dz} V: the region is for the loop without it (compensation off and a motor without dead zone), not for the rig as configured with it"
        ));
    }
    let mut w = Work::default();
    let mut out = RealLoop {
        format: REAL_LOOP_FORMAT.into(),
        model: model.name.clone(),
        state: names.clone(),
        x_star: vec![0.0; DIM],
        f_star: Vec::new(),
        a: Vec::new(),
        q_diag: Vec::new(),
        shift: 0.0,
        p: Vec::new(),
        t_inv: Vec::new(),
        c: 0.0,
        r: 0.0,
        c_domain: 0.0,
        guarded: guarded.map(|g| names[g].clone()),
        bound_from_rest: None,
        v_max: f64::NAN,
        supply,
        assumptions,
        levels: Vec::new(),
        boxes: 0,
        seconds: 0.0,
        status: Status::Unknown,
        message: String::new(),
        witness: None,
    };
    let finish = |mut o: RealLoop, status: Status, message: String| {
        o.status = status;
        o.message = message;
        o.seconds = start.elapsed().as_secs_f64();
        Ok(o)
    };
    // 1. The equilibrium: Newton on F = 0 from (q*, 0, 0).
    let qs = crate::sampled::q_star(model, params);
    let mut x = vec![0.0; DIM];
    for (k, (_, v)) in qs.iter().enumerate().take(2) {
        x[k] = *v;
    }
    let jac = |e: &Eval| -> [[f64; DIM]; DIM] {
        core::array::from_fn(|i| core::array::from_fn(|j| e.f[i].g[j].mid()))
    };
    for _ in 0..50 {
        let e = sys.at_point(&x, &mut w);
        if !e.ok {
            break;
        }
        let fx: Vec<f64> = e.f.iter().map(|j| j.v.mid()).collect();
        let a = jac(&e);
        let Some(dx) = solve(a.iter().map(|r| r.to_vec()).collect(), fx.clone()) else {
            break;
        };
        for (xi, di) in x.iter_mut().zip(&dx) {
            *xi -= di;
        }
        let small = dx
            .iter()
            .zip(&x)
            .all(|(d, xi)| d.abs() <= 1e-15 * (1.0 + xi.abs()));
        if small {
            break;
        }
    }
    out.x_star = x.clone();
    let e = sys.at_point(&x, &mut w);
    if !e.ok || x.iter().zip(&dom).any(|(v, d)| !(*v >= d[0] && *v <= d[1])) {
        return finish(
            out,
            Status::Unknown,
            "unknown: no equilibrium found inside the domain (the law is not defined at Newton's point, or it left the domain)".into(),
        );
    }
    out.f_star = e.f.iter().map(|j| [j.v.lo, j.v.hi]).collect();
    let a = jac(&e);
    out.a = a.iter().map(|r| r.to_vec()).collect();
    let fmax = e.f.iter().fold(0.0f64, |m, j| m.max(j.v.mag()));
    // 2–3. P from the Lyapunov equation, P ≻ 0 certified.
    let qd: [f64; DIM] = core::array::from_fn(|i| {
        if opts.domain_scaled_q {
            let h = 0.5 * (dom[i][1] - dom[i][0]);
            if h > 0.0 {
                1.0 / (h * h)
            } else {
                1.0
            }
        } else {
            1.0
        }
    });
    out.q_diag = qd.to_vec();
    // The decay rate: the largest α ≤ 1e3 with A + αI Hurwitz (P(α) ≻ 0), by bisection; the
    // shift α_s = shift · α makes V̇ ≤ −2α_s V near x*, a margin in every direction.
    let pd = |alpha: f64| -> bool {
        let mut ash = a;
        for (i, r) in ash.iter_mut().enumerate() {
            r[i] += alpha;
        }
        lyapunov(&ash, &qd)
            .is_some_and(|p| cholesky(&p.iter().map(|r| r.to_vec()).collect::<Vec<_>>()).is_some())
    };
    let mut alpha_s = 0.0;
    if opts.shift > 0.0 && pd(0.0) {
        let (mut lo, mut hi) = (0.0f64, 1e3f64);
        if pd(hi) {
            lo = hi;
        } else {
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if pd(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
        }
        alpha_s = opts.shift * lo;
    }
    out.shift = alpha_s;
    let mut ash = a;
    for (i, r) in ash.iter_mut().enumerate() {
        r[i] += alpha_s;
    }
    let Some(p) = lyapunov(&ash, &qd) else {
        return finish(
            out,
            Status::Unknown,
            "unknown: the Lyapunov equation (A + αI)ᵀP + P(A + αI) = −Q is singular (two eigenvalues of A + αI sum to 0): A is not certified Hurwitz".into(),
        );
    };
    out.p = p.iter().map(|r| r.to_vec()).collect();
    let pi: [[Interval; DIM]; DIM] =
        core::array::from_fn(|i| core::array::from_fn(|j| Interval::point(p[i][j])));
    if let Err((k, s)) = interval_cholesky(&pi) {
        let (status, why) = if s.hi < 0.0 {
            (Status::Refuted, "refuted")
        } else {
            (Status::Unknown, "unknown")
        };
        return finish(
            out,
            status,
            format!("{why}: A = ∂F/∂x(x*) is not Hurwitz: the solution P of AᵀP + PA = −Q is not positive definite (Cholesky pivot {k} ∈ [{:.3e}, {:.3e}]); the equilibrium of the real loop is not asymptotically stable", s.lo, s.hi),
        );
    }
    // The coordinates y: x = x* + T y, T = L⁻ᵀ (upper triangular), T⁻¹ enclosed by interval
    // back substitution (T z = e_j).
    let pv: Vec<Vec<f64>> = out.p.clone();
    let Some(l) = cholesky(&pv) else {
        return finish(
            out,
            Status::Unknown,
            "unknown: P has no f64 Cholesky factor".into(),
        );
    };
    // T = L⁻ᵀ: solve Lᵀ T = I column by column (f64; T is then taken exactly).
    let mut t = [[0.0; DIM]; DIM];
    for j in 0..DIM {
        for i in (0..DIM).rev() {
            let mut s = if i == j { 1.0 } else { 0.0 };
            for k in i + 1..DIM {
                s -= l[k][i] * t[k][j];
            }
            t[i][j] = s / l[i][i];
        }
    }
    // Rotate y to the eigenvectors of the symmetric part of the linearised loop in y, TᵀQT
    // (J_y + J_yᵀ = −TᵀQT at x*), so that V̇ is close to a diagonal form in the boxes' axes:
    // y = M (x − x*) with M = Uᵀ Lᵀ, taken exactly; M⁻¹ ≈ T U enclosed.
    let mut sq = [[0.0; DIM]; DIM];
    for i in 0..DIM {
        for j in 0..DIM {
            sq[i][j] = (0..DIM).map(|k| t[k][i] * qd[k] * t[k][j]).sum();
        }
    }
    let u = jacobi_eigenvectors(sq);
    let mut mm = [[0.0; DIM]; DIM];
    let mut rr = [[0.0; DIM]; DIM];
    for i in 0..DIM {
        for j in 0..DIM {
            // (Uᵀ Lᵀ)_ij = Σ_k U_ki L_jk; (T U)_ij = Σ_k T_ik U_kj.
            mm[i][j] = (0..DIM).map(|k| u[k][i] * l[j][k]).sum();
            rr[i][j] = (0..DIM).map(|k| t[i][k] * u[k][j]).sum();
        }
    }
    let Some(tiv) = enclose_inverse(&mm, &rr) else {
        return finish(
            out,
            Status::Unknown,
            "unknown: the inverse of the change of coordinates could not be enclosed".into(),
        );
    };
    let xs: [f64; DIM] = core::array::from_fn(|i| x[i]);
    let cs = Coords { xs, t: tiv, m: mm };
    // The P the region is of: Mᵀ M (the Lyapunov equation's solution up to rounding).
    let pcert: [[Interval; DIM]; DIM] = core::array::from_fn(|i| {
        core::array::from_fn(|j| {
            (0..DIM).fold(Interval::ZERO, |a, k| {
                a.add(Interval::point(mm[k][i]).mul(Interval::point(mm[k][j])))
            })
        })
    });
    out.p = pcert
        .iter()
        .map(|r| r.iter().map(|v| v.mid()).collect())
        .collect();
    out.t_inv = mm.iter().map(|r| r.to_vec()).collect();
    // The ellipsoid {|y|² ≤ c} spans x*_i ± sqrt(c Σ_j (M⁻¹)_ij²): c_dom keeps it in the domain.
    let mut c_dom = f64::INFINITY;
    for i in 0..DIM {
        let room = Interval::point(dom[i][1])
            .sub(Interval::point(x[i]))
            .min(Interval::point(x[i]).sub(Interval::point(dom[i][0])));
        let n2 = (0..DIM).fold(Interval::ZERO, |a, k| a.add(tiv[i][k].sq()));
        c_dom = c_dom.min(room.sq().div(n2).lo);
    }
    out.c_domain = c_dom;
    if !(c_dom > 0.0) {
        return finish(
            out,
            Status::Unknown,
            "unknown: x* is on the boundary of the domain".into(),
        );
    }
    let cube = |c: f64| -> [Interval; DIM] {
        let h = next_up(c.sqrt());
        [Interval::new(-h, h); DIM]
    };
    // The inner set: contraction in |y| on the cube around {|y|² ≤ r}.
    // The inner set: contraction in |y| on every box of a cover of {|y|² ≤ r} (branch and
    // bound: a box of the cube [−√r, √r]⁵ outside the ball is discarded, one where the
    // conditions are undecided is split). Returns |v|'s bound and the boxes.
    // |ẏ(0)| = |M F(x*)|, certified: the margin the inner argument needs to make {V ≤ r}
    // invariant by itself (docs §8, (C5)).
    let yd0 = {
        let f0: [Interval; DIM] = core::array::from_fn(|j| e.f[j].v);
        let n2 = (0..DIM).fold(Interval::ZERO, |a, i| {
            let yi = (0..DIM).fold(Interval::ZERO, |b, j| {
                b.add(Interval::point(mm[i][j]).mul(f0[j]))
            });
            a.add(yi.sq())
        });
        next_up(n2.sqrt().hi)
    };
    let inner = |r: f64, mu: f64, max_boxes: u64, w: &mut Work| -> (Result<f64, String>, u64) {
        let mut vmax: f64 = 0.0;
        let limits = Limits {
            max_boxes,
            deadline,
        };
        // −(J_y + J_yᵀ) − 2μI ≻ 0 on every box: 2μ enclosed upwards.
        let two_mu = Interval::point(mu).twice().hi;
        let vol = Cell::new(0.0);
        let cube_volume = (2.0 * r.sqrt()).powi(DIM as i32);
        let (proof, boxes) = bnb::prove_until::<String>(
            cube(r).to_vec(),
            limits,
            |b| {
                if sum_sq(b).lo > r {
                    vol.set(vol.get() + volume(b));
                    return Step::Done(f64::INFINITY);
                }
                let yb: [Interval; DIM] = core::array::from_fn(|i| b[i]);
                let yc: [f64; DIM] = core::array::from_fn(|i| b[i].mid());
                let (ex, ec) = sys.centered(&cs, &yb, &yc, w, true);
                if !(ex.ok && ex.smooth && ec.ok) {
                    return Step::Split((1 << DIM) - 1);
                }
                let vm = enclose(&ex.v, &ec.v, &yb, &yc, true).mag();
                if !(vm < supply) {
                    return Step::Split((1 << DIM) - 1);
                }
                let yd = cs.ydot(&ex.f);
                let mut m = [[Interval::ZERO; DIM]; DIM];
                for i in 0..DIM {
                    for j in 0..DIM {
                        m[i][j] = yd[i].g[j].add(yd[j].g[i]).neg();
                    }
                    m[i][i] = m[i][i].sub(Interval::point(two_mu));
                }
                match interval_cholesky(&m) {
                    Ok(least) => {
                        vmax = vmax.max(vm);
                        vol.set(vol.get() + volume(b));
                        Step::Done(least)
                    }
                    Err(_) if opts.smart_split => {
                        // Bisect the coordinate whose width widens J_y's entries most:
                        // Σᵢⱼ |∂ⱼₖẏᵢ(Y)| hₖ.
                        let mut best = (0.0, None);
                        for k in 0..DIM {
                            let h = 0.5 * yb[k].width();
                            let t: f64 = (0..DIM)
                                .map(|i| (0..DIM).map(|j| yd[i].h[j][k].mag()).sum::<f64>())
                                .sum::<f64>()
                                * h;
                            if t.is_finite() && t > best.0 && h > 0.0 {
                                best = (t, Some(k));
                            }
                        }
                        Step::Split(best.1.map_or((1 << DIM) - 1, |k| 1 << k))
                    }
                    Err(_) => Step::Split((1 << DIM) - 1),
                }
            },
            |n| abandon(n, vol.get() / cube_volume, opts),
        );
        let res = match proof {
            Proof::Proved(_) => Ok(vmax),
            Proof::Refuted(w) => Err(w),
            Proof::Unknown(why, _) => Err(format!(
                "−(J_y + J_yᵀ) ≻ 0 and |v| < supply not proved on {{V ≤ {r:.3e}}}: {why}"
            )),
        };
        (res, boxes)
    };
    // The quadratic part of V̇ at x*: the diagonal of ∂ẏ/∂y + ∂ẏ/∂yᵀ at y = 0.
    let quad = {
        let z = [0.0; DIM];
        let (_, e0) = sys.centered(&cs, &z.map(Interval::point), &z, &mut w, false);
        let yd = cs.ydot(&e0.f);
        let s: [f64; DIM] = core::array::from_fn(|i| 2.0 * yd[i].g[i].mid());
        let s_max = if s.iter().all(|v| v.is_finite()) {
            s.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        } else {
            0.0
        };
        Quad {
            s: s.map(|v| if v.is_finite() { v } else { 0.0 }),
            s_max,
        }
    };
    let guard_dim = guarded;
    // 4. The levels.
    let mut rng = SplitMix64(0x5eed_4ea1_100b);
    let mut attempt = |c: f64,
                       out: &mut RealLoop,
                       w: &mut Work|
     -> (Status, Option<LoopWitness>, f64, f64) {
        let t0 = Instant::now();
        let log = |out: &mut RealLoop, r: f64, status, boxes, message: String| {
            out.boxes += boxes;
            out.levels.push(LevelTry {
                c,
                r,
                status,
                boxes,
                seconds: t0.elapsed().as_secs_f64(),
                message,
            });
        };
        // A point of {V ≤ c} where a condition surely fails: |v| ≥ supply anywhere, V̇ ≥ 0 in
        // {c/2 ≤ V ≤ c} (inside every shell tried, and where the whole-ball argument implies
        // V̇ < 0).
        let check_point = |y: &[f64; DIM], e: &Eval| -> Option<LoopWitness> {
            let yb = y.map(Interval::point);
            let vv = sum_sq(&yb);
            if vv.hi > c || !e.ok {
                return None;
            }
            let vd = vdot(&yb, &cs.ydot(&e.f)).v;
            let x = cs.x_of(y);
            if vd.lo >= 0.0 && vv.lo >= 0.5 * c {
                return Some(LoopWitness {
                    x,
                    v_level: vv.mid(),
                    detail: format!("V̇ ∈ [{:.6e}, {:.6e}] ≥ 0", vd.lo, vd.hi),
                });
            }
            if e.v.v.mig() >= supply {
                return Some(LoopWitness {
                    x,
                    v_level: vv.mid(),
                    detail: format!(
                        "|v| ∈ [{:.6e}, {:.6e}] ≥ supply {supply}",
                        e.v.v.mig(),
                        e.v.v.mag()
                    ),
                });
            }
            None
        };
        // Samples of the ball, half of them on {V = c}: a cheap refutation. Also measured
        // there (f64 midpoints, a diagnosis, never a claim): the largest V̇/V on {V = c} and
        // in the shell, and the largest eigenvalue of sym(∂ẏ/∂y) on {V = c}.
        let mut rate_top = f64::NEG_INFINITY;
        let mut rate_shell = f64::NEG_INFINITY;
        let mut lam_top = f64::NEG_INFINITY;
        let mut lam_ball = f64::NEG_INFINITY;
        for k in 0..opts.samples {
            let mut u = uniform_in_ball(&mut rng, DIM);
            if k % 2 == 0 {
                let n = u.iter().map(|v| v * v).sum::<f64>().sqrt();
                for v in &mut u {
                    *v /= n * (1.0 + 1e-12);
                }
            }
            let y: [f64; DIM] = core::array::from_fn(|i| u[i] * c.sqrt());
            // One evaluation at the point (jets seeded in y) serves both.
            let e = sys.point(&cs, &y, w);
            if let Some((rate, lam)) = point_rates(&e, &cs, &y) {
                if k % 2 == 0 {
                    rate_top = rate_top.max(rate);
                    lam_top = lam_top.max(lam);
                }
                rate_shell = rate_shell.max(rate);
                lam_ball = lam_ball.max(lam);
            }
            if let Some(wit) = check_point(&y, &e) {
                log(
                    out,
                    0.0,
                    Status::Refuted,
                    0,
                    format!(
                        "refuted by a sample of {{V ≤ c}}: {} at V = {:.6e}",
                        wit.detail, wit.v_level
                    ),
                );
                return (Status::Refuted, Some(wit), 0.0, 0.0);
            }
        }
        let sampled = format!(
            "sampled: max V̇/V {rate_top:.3e} on {{V = c}}, {rate_shell:.3e} in the shell; max λ(sym ∂ẏ/∂y) {lam_top:.3e} on {{V = c}}, {lam_ball:.3e} in the ball"
        );
        // The whole ball {V ≤ c} by the contraction argument, if no sample of it contradicts
        // that (the largest sampled eigenvalue of sym ∂ẏ/∂y is below −μ): then there is no
        // shell, and {V ≤ c} is invariant because |ẏ(0)| < μ √c (docs §8, (C5)).
        let mu_c = Interval::point(yd0)
            .div(Interval::point(c).sqrt())
            .twice()
            .hi;
        if opts.whole_ball && lam_ball < -mu_c && mu_c.is_finite() {
            let (res, n) = inner(c, mu_c, opts.max_boxes, w);
            match res {
                Ok(vm) => {
                    log(
                        out,
                        c,
                        Status::Proved,
                        n,
                        format!("proved: −(J_y + J_yᵀ) ≻ 2μI with μ = {mu_c:.3e} > |ẏ(0)|/√c on the whole of {{V ≤ c}} ({n} boxes), |v| ≤ {vm:.6e} V < {supply} V ({sampled})"),
                    );
                    return (Status::Proved, None, c, vm);
                }
                // The contraction argument needs first derivatives over the boxes, the
                // shell's V̇ second ones: where the whole ball is out of reach, so is the
                // shell (a choice of where the budget goes, not a claim).
                Err(why) if opts.abandon => {
                    log(out, c, Status::Unknown, n, format!("unknown: the contraction argument on the whole of {{V ≤ c}}: {why} ({sampled})"));
                    return (Status::Unknown, None, 0.0, 0.0);
                }
                Err(_) => out.boxes += n,
            }
        }
        let mut inner_boxes = 0;
        // r: the largest of c/2, c/8, … for which the inner argument holds.
        let mut r = c / 2.0;
        let mut inner_v = None;
        let mut why = String::new();
        for _ in 0..40 {
            let (res, n) = inner(r, 0.0, opts.inner_boxes, w);
            inner_boxes += n;
            match res {
                Ok(vm) => {
                    inner_v = Some(vm);
                    break;
                }
                Err(e) => why = e,
            }
            if Instant::now() > deadline {
                break;
            }
            r /= 4.0;
        }
        out.boxes += inner_boxes;
        let Some(inner_v) = inner_v else {
            log(out, r, Status::Unknown, 0, format!("unknown: the inner contraction argument fails for every r tried ({inner_boxes} boxes): {why}"));
            return (Status::Unknown, None, 0.0, 0.0);
        };
        // Branch and bound over the shell.
        let mut vmax = inner_v;
        let limits = Limits {
            max_boxes: opts.max_boxes,
            deadline,
        };
        let vol = Cell::new(0.0);
        let cube_volume = (2.0 * c.sqrt()).powi(DIM as i32);
        let (proof, boxes) = bnb::prove_until::<LoopWitness>(
            cube(c).to_vec(),
            limits,
            |b| {
                let yb: [Interval; DIM] = core::array::from_fn(|i| b[i]);
                let vq = sum_sq(b);
                if vq.hi < r || vq.lo > c {
                    vol.set(vol.get() + volume(b));
                    return Step::Done(f64::INFINITY);
                }
                let yc: [f64; DIM] = core::array::from_fn(|i| b[i].mid());
                let (ex, ec) = sys.centered(&cs, &yb, &yc, w, opts.node_taylor);
                let ycp = yc.map(Interval::point);
                let vdc = if ec.ok {
                    Some(vdot(&ycp, &cs.ydot(&ec.f)))
                } else {
                    None
                };
                if ex.ok {
                    let smooth = ex.smooth && ec.ok;
                    let vdx = vdot(&yb, &cs.ydot(&ex.f));
                    let vdc = vdc.unwrap_or_else(J5::entire);
                    let vd = if opts.quadratic_split {
                        split_vdot(&vdx, &vdc, &yb, &yc, smooth, &quad, vq, r)
                    } else {
                        enclose(&vdx, &vdc, &yb, &yc, smooth).hi
                    };
                    let vv = enclose(&ex.v, &ec.v, &yb, &yc, smooth);
                    if vd < 0.0 && vv.mag() < supply {
                        vmax = vmax.max(vv.mag());
                        vol.set(vol.get() + volume(b));
                        return Step::Done(-vd);
                    }
                    if opts.smart_split && smooth {
                        // Bisect the coordinate whose width contributes most to the Taylor form
                        // of the condition that failed.
                        let (fx, fc) = if vd < 0.0 {
                            (&ex.v, &ec.v)
                        } else {
                            (&vdx, &vdc)
                        };
                        if let Some(i) = widest_term(fx, fc, &yb, &yc) {
                            return Step::Split(1 << i);
                        }
                    }
                }
                // The centre's evaluation is the point's (the same tapes at a point box).
                let vc = sum_sq(&ycp);
                if let (Some(vdc), true) = (vdc, vc.lo >= r && vc.hi <= c) {
                    let x = cs.x_of(&yc);
                    if vdc.v.lo >= 0.0 {
                        return Step::Refuted(LoopWitness {
                            x,
                            v_level: vc.mid(),
                            detail: format!("V̇ ∈ [{:.6e}, {:.6e}] ≥ 0", vdc.v.lo, vdc.v.hi),
                        });
                    }
                    if ec.v.v.mig() >= supply {
                        return Step::Refuted(LoopWitness {
                            x,
                            v_level: vc.mid(),
                            detail: format!(
                                "|v| ∈ [{:.6e}, {:.6e}] ≥ supply {supply}",
                                ec.v.v.mig(),
                                ec.v.v.mag()
                            ),
                        });
                    }
                }
                Step::Split((1 << DIM) - 1)
            },
            |n| abandon(n, vol.get() / cube_volume, opts),
        );
        match proof {
            Proof::Proved(m) => {
                log(
                    out,
                    r,
                    Status::Proved,
                    boxes,
                    format!("proved: V̇ ≤ −{m:.3e} on the shell, |v| ≤ {vmax:.6e} V < {supply} V ({sampled})"),
                );
                (Status::Proved, None, r, vmax)
            }
            Proof::Refuted(wit) => {
                log(
                    out,
                    r,
                    Status::Refuted,
                    boxes,
                    format!(
                        "refuted: {} at V = {:.6e} ({sampled})",
                        wit.detail, wit.v_level
                    ),
                );
                (Status::Refuted, Some(wit), r, 0.0)
            }
            Proof::Unknown(why, b) => {
                let y: Vec<f64> = b.iter().map(|i| i.mid()).collect();
                let x = cs.x_of(&y);
                let at: Vec<String> = x
                    .iter()
                    .zip(&names)
                    .map(|(v, n)| format!("{n} ≈ {v:.4e}"))
                    .collect();
                log(
                    out,
                    r,
                    Status::Unknown,
                    boxes,
                    format!(
                        "unknown: {why} (near {}, V ≈ {:.4e}; {sampled})",
                        at.join(", "),
                        sum_sq(&b).mid()
                    ),
                );
                (Status::Unknown, None, r, 0.0)
            }
        }
    };
    let mut c = opts.c_start.map_or(c_dom, |s| s.min(c_dom));
    let mut best: Option<(f64, f64, f64)> = None;
    let mut failed: Option<f64> = None;
    let mut last_witness = None;
    let mut last_status = Status::Unknown;
    for _ in 0..60 {
        if Instant::now() > deadline {
            break;
        }
        let (s, wit, r, vm) = attempt(c, &mut out, &mut w);
        last_status = s;
        if wit.is_some() {
            last_witness = wit;
        }
        if s == Status::Proved {
            best = Some((c, r, vm));
            break;
        }
        failed = Some(c);
        c *= if opts.ladder > 0.0 && opts.ladder < 1.0 {
            opts.ladder
        } else {
            0.5
        };
    }
    if let (Some(_), Some(mut hi)) = (best, failed) {
        for _ in 0..opts.refine {
            if Instant::now() > deadline {
                break;
            }
            let lo = best.expect("proved").0;
            let mid = (lo * hi).sqrt();
            let (s, wit, r, vm) = attempt(mid, &mut out, &mut w);
            if wit.is_some() {
                last_witness = wit;
            }
            if s == Status::Proved {
                best = Some((mid, r, vm));
            } else {
                hi = mid;
            }
        }
        failed = Some(hi);
    }
    out.witness = last_witness;
    match best {
        Some((c, r, vm)) => {
            out.c = c;
            out.r = r;
            out.v_max = vm;
            out.bound_from_rest =
                guard_dim.map(|u| next_down(Interval::point(c).div(pcert[u][u]).sqrt().lo));
            let tail = match failed {
                None => "the whole ellipsoid that fits the domain".to_string(),
                Some(f) => format!("the next level up, {f:.6e}, was not proved"),
            };
            let shell = if r < c {
                format!("V̇ < 0 on {{{r:.3e} ≤ V ≤ c}}")
            } else {
                "V̇ < 0 on {V = c} by the contraction there".to_string()
            };
            let msg = format!(
                "proved: every solution of the real loop that starts in {{V < {c:.6e}}} stays in it ({shell}) and converges to the loop's unique equilibrium in {{V ≤ {r:.3e}}} (contraction in |·|_P there), x* up to |F(x*)| ≤ {fmax:.3e}; |v| ≤ {vm:.6e} < {supply} V, so saturation and anti-windup never act; {tail}"
            );
            finish(out, Status::Proved, msg)
        }
        None => {
            let last = out
                .levels
                .last()
                .map_or(String::new(), |l| l.message.clone());
            let msg = match last_status {
                Status::Refuted => format!(
                    "refuted at every level tried down to c = {:.3e}: {last}",
                    out.levels.last().map_or(0.0, |l| l.c),
                ),
                _ => format!(
                    "no level proved ({}; last: {last})",
                    if Instant::now() > deadline {
                        "the time limit was reached"
                    } else {
                        "every level tried failed"
                    },
                ),
            };
            let s = if last_status == Status::Refuted {
                Status::Refuted
            } else {
                Status::Unknown
            };
            finish(out, s, msg)
        }
    }
}
