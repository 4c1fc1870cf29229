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

use std::time::{Duration, Instant};

use idapbc_codegen::ir::Model;
use idapbc_rng::SplitMix64;
use serde::Serialize;

use crate::error::VerifyError;
use crate::jet::Jet;

use super::Status;

mod boxes;
mod contraction;
mod equilibrium;
mod level;
mod linalg;
mod quadratic_v;
mod samples;
mod shell;
mod sys;

pub use linalg::lyapunov;

use equilibrium::equilibrium;
use linalg::solve;
use quadratic_v::{certified_p, decay_shift, domain_level, q_diag, search_coordinates};
use shell::Quad;
use sys::{Loop, Work};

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
    /// The most boxes of the whole search, over every level: a level starts only while fewer
    /// have been evaluated (and stops at `max_boxes`). What the search proves then depends on
    /// the model and these limits alone, not on the machine. `u64::MAX`: no such limit.
    pub total_boxes: u64,
    /// The time limit of the whole search. A search it stops is marked
    /// ([`RealLoop::time_limited`]): what it proved then depends on the machine and its load.
    pub time: Duration,
    /// Bisection steps between the largest level proved and the smallest one that was not.
    pub refine: u32,
    /// Random points of each level's shell evaluated before its branch and bound (a cheap
    /// refutation of a level that is too large).
    pub samples: usize,
    /// Tighten every node of the law and the plant by its Taylor forms around the box's
    /// centre ([`Tape::eval_centered`](crate::tape::Tape::eval_centered)), not only `V̇` at
    /// the end: fewer boxes, each dearer.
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
            total_boxes: u64::MAX,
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
    /// True if the time limit ([`RealLoopOptions::time`]) stopped the search before its box
    /// limits did: another machine, or the same under another load, may prove another level.
    pub time_limited: bool,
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
        if self.time_limited {
            s.push_str(
                "  the time limit stopped the search: another machine, or this one under another \
                 load, may prove another level (--total-boxes gives a limit that does not depend \
                 on the machine)\n",
            );
        }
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

/// Why the construction stopped before it had a level to try: the result's status and
/// message (a result, not an error: the model is one the construction applies to).
type Stop = (Status, String);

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
    let lp = Loop::load(model, params)?;
    let mut out = unproved_region(model, &lp);
    let (status, message) = match construct(model, params, opts, deadline, &lp, &mut out) {
        Ok(done) | Err(done) => done,
    };
    Ok(finish(out, start, status, message))
}

/// The region before anything is computed: what the model says of the loop (its state, the
/// guarded coordinate, the supply) and what the proof assumes of it, nothing proved yet.
fn unproved_region(model: &Model, lp: &Loop) -> RealLoop {
    let mut assumptions = vec![
        "the controller's command equals iida_step's v: no dead-zone compensation (controller::Config::dead_zone = None) and a motor without dead zone; saturation and anti-windup configured at the supply never act, since |v| < supply on the region".to_string(),
        "continuous control (the law evaluated at the state, ζ integrated exactly), no disturbance (d = 0), the plant as the model file's `plant` with its friction at the parameter values".to_string(),
    ];
    if let Some(dz) = lp.dead_zone {
        assumptions.push(format!(
            "this rig declares a dead zone of {dz} V: the region is for the loop without it (compensation off and a motor without dead zone), not for the rig as configured with it"
        ));
    }
    RealLoop {
        format: REAL_LOOP_FORMAT.into(),
        model: model.name.clone(),
        state: lp.names.clone(),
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
        guarded: lp.guarded.map(|g| lp.names[g].clone()),
        bound_from_rest: None,
        v_max: f64::NAN,
        supply: lp.supply,
        assumptions,
        levels: Vec::new(),
        boxes: 0,
        seconds: 0.0,
        time_limited: false,
        status: Status::Unknown,
        message: String::new(),
        witness: None,
    }
}

/// The result as it stands: its status and message, and the seconds since `start`.
fn finish(mut o: RealLoop, start: Instant, status: Status, message: String) -> RealLoop {
    o.status = status;
    o.message = message;
    o.seconds = start.elapsed().as_secs_f64();
    o
}

/// Steps 1–4 of docs/math/certificate.md §8 in order, each writing what it finds into `out`,
/// so that a construction stopped early (`Err`: no equilibrium, `A` not Hurwitz, …) still
/// reports what it got to; the status and message of the result.
fn construct(
    model: &Model,
    params: &[f64],
    opts: &RealLoopOptions,
    deadline: Instant,
    lp: &Loop,
    out: &mut RealLoop,
) -> Result<(Status, String), Stop> {
    let mut w = Work::default();
    // 1. The equilibrium: Newton on F = 0 from (q*, 0, 0).
    let eq = equilibrium(model, params, &lp.sys, &lp.dom, &mut w, out)?;
    // 2–3. P from the Lyapunov equation, P ≻ 0 certified.
    let qd = q_diag(&lp.dom, opts);
    out.q_diag = qd.to_vec();
    let alpha_s = decay_shift(&eq.a, &qd, opts);
    out.shift = alpha_s;
    certified_p(&eq.a, alpha_s, &qd, out)?;
    let (cs, pcert) = search_coordinates(&eq.x, &qd, out)?;
    let c_dom = domain_level(&eq.x, &lp.dom, &cs, out)?;
    let yd0 = contraction::ydot_at_rest(&cs, &eq.e);
    let quad = Quad::at_rest(&lp.sys, &cs, &mut w);
    // 4. The levels.
    let search = level::Search {
        sys: &lp.sys,
        cs: &cs,
        quad: &quad,
        opts,
        deadline,
        supply: lp.supply,
        yd0,
        names: &lp.names,
    };
    let found = search.levels(c_dom, out, &mut w);
    Ok(found.conclude(out, &pcert, lp.guarded, eq.fmax, lp.supply))
}
