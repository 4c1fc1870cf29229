//! Step 4 of docs/math/certificate.md §8, the level: the largest `c` of a decreasing ladder,
//! then refined by bisection, that one of the two arguments proves after the samples of
//! `{V ≤ c}` have not refuted it; and what the result says of the levels tried.

use std::time::Instant;

use idapbc_rng::SplitMix64;

use crate::bnb::Proof;
use crate::interval::{next_down, Interval};

use super::boxes::sum_sq;
use super::quadratic_v::Coords;
use super::shell::Quad;
use super::sys::{Sys, Work};
use super::{LevelTry, LoopWitness, RealLoop, RealLoopOptions, Status, DIM};

/// What every level's search reads: the loop in the coordinates `y`, the quadratic part of
/// `V̇` at `x*`, the limits, the supply, and `|ẏ(0)|`.
pub(super) struct Search<'a, 'm> {
    pub(super) sys: &'a Sys<'m>,
    pub(super) cs: &'a Coords,
    pub(super) quad: &'a Quad,
    pub(super) opts: &'a RealLoopOptions,
    pub(super) deadline: Instant,
    pub(super) supply: f64,
    /// `|ẏ(0)|`, enclosed upwards ([`super::contraction::ydot_at_rest`]).
    pub(super) yd0: f64,
    /// The state's names, for the messages.
    pub(super) names: &'a [String],
}

/// A level's outcome: its status, its witness if refuted, the inner level `r` and the bound of
/// `|v|` on `{V ≤ c}` if proved (0 otherwise).
type Outcome = (Status, Option<LoopWitness>, f64, f64);

/// The levels tried: the largest proved (`c`, `r`, `|v|`'s bound), the smallest not proved
/// above it, and the status of the last level of the ladder.
pub(super) struct Found {
    best: Option<(f64, f64, f64)>,
    failed: Option<f64>,
    last_status: Status,
}

/// A level's entry in [`RealLoop::levels`]: its `c` and the time it was started, so that every
/// way a level ends is logged alike.
struct LevelLog {
    c: f64,
    t0: Instant,
}

impl LevelLog {
    /// Adds the level's boxes to the total and its entry to the levels tried.
    fn push(&self, out: &mut RealLoop, r: f64, status: Status, boxes: u64, message: String) {
        out.boxes += boxes;
        out.levels.push(LevelTry {
            c: self.c,
            r,
            status,
            boxes,
            seconds: self.t0.elapsed().as_secs_f64(),
            message,
        });
    }
}

impl Search<'_, '_> {
    /// Whether the search's budget is spent: the total of boxes (a limit that depends on the
    /// model alone), or the time limit (marked in `out`, since it depends on the machine).
    fn spent(&self, out: &mut RealLoop) -> bool {
        if out.boxes >= self.opts.total_boxes {
            return true;
        }
        if Instant::now() > self.deadline {
            out.time_limited = true;
            return true;
        }
        false
    }

    /// The largest level proved: down the ladder from the first level until one is proved,
    /// then `refine` bisection steps (geometric) between it and the smallest one that was
    /// not (§8, step 4). The last witness goes into `out.witness`.
    pub(super) fn levels(&self, c_dom: f64, out: &mut RealLoop, w: &mut Work) -> Found {
        let mut rng = SplitMix64(0x5eed_4ea1_100b);
        let mut c = self.opts.c_start.map_or(c_dom, |s| s.min(c_dom));
        let mut best: Option<(f64, f64, f64)> = None;
        let mut failed: Option<f64> = None;
        let mut last_witness = None;
        let mut last_status = Status::Unknown;
        for _ in 0..60 {
            if self.spent(out) {
                break;
            }
            let (s, wit, r, vm) = self.attempt(c, &mut rng, out, w);
            last_status = s;
            if wit.is_some() {
                last_witness = wit;
            }
            if s == Status::Proved {
                best = Some((c, r, vm));
                break;
            }
            failed = Some(c);
            c *= if self.opts.ladder > 0.0 && self.opts.ladder < 1.0 {
                self.opts.ladder
            } else {
                0.5
            };
        }
        if let (Some(_), Some(mut hi)) = (best, failed) {
            for _ in 0..self.opts.refine {
                if self.spent(out) {
                    break;
                }
                let lo = best.expect("proved").0;
                let mid = (lo * hi).sqrt();
                let (s, wit, r, vm) = self.attempt(mid, &mut rng, out, w);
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
        // A branch and bound the clock cut short ends its level as unknown: mark it too.
        if Instant::now() > self.deadline {
            out.time_limited = true;
        }
        Found {
            best,
            failed,
            last_status,
        }
    }

    /// One level `c`: the samples first (a cheap refutation), then argument (a) on the whole
    /// ball, else (b): an inner level `r` and the shell `{r ≤ V ≤ c}` (§8, step 4). Logged in
    /// `out.levels` however it ends.
    fn attempt(&self, c: f64, rng: &mut SplitMix64, out: &mut RealLoop, w: &mut Work) -> Outcome {
        let log = LevelLog {
            c,
            t0: Instant::now(),
        };
        let sampled = match self.sample(c, rng, w) {
            Ok(s) => s,
            Err(wit) => {
                log.push(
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
        };
        if let Some(decided) = self.whole_ball(c, sampled.lam_ball, &sampled.text, &log, out, w) {
            return decided;
        }
        let (r, inner_v) = match self.inner_level(c, &log, out, w) {
            Ok(found) => found,
            Err(unknown) => return unknown,
        };
        // Branch and bound over the shell.
        let (proof, boxes, vmax) = self.shell(c, r, inner_v, w);
        self.shell_outcome(proof, boxes, r, vmax, &sampled.text, &log, out)
    }

    /// Argument (a) at the level `c`, when the samples allow it: `Some` when it decides the
    /// level (proved; or, with `abandon`, out of reach, and then so is (b)), `None` to go on
    /// to (b) (§8, step 4).
    fn whole_ball(
        &self,
        c: f64,
        lam_ball: f64,
        sampled: &str,
        log: &LevelLog,
        out: &mut RealLoop,
        w: &mut Work,
    ) -> Option<Outcome> {
        let (opts, supply) = (self.opts, self.supply);
        // The whole ball {V ≤ c} by the contraction argument, if no sample of it contradicts
        // that (the largest sampled eigenvalue of sym ∂ẏ/∂y is below −μ): then there is no
        // shell, and {V ≤ c} is invariant because |ẏ(0)| < μ √c (docs §8, (C5)).
        let mu_c = Interval::point(self.yd0)
            .div(Interval::point(c).sqrt())
            .twice()
            .hi;
        if opts.whole_ball && lam_ball < -mu_c && mu_c.is_finite() {
            let (res, n) = self.contraction(c, mu_c, opts.max_boxes, w);
            match res {
                Ok(vm) => {
                    log.push(
                        out,
                        c,
                        Status::Proved,
                        n,
                        format!("proved: −(J_y + J_yᵀ) ≻ 2μI with μ = {mu_c:.3e} > |ẏ(0)|/√c on the whole of {{V ≤ c}} ({n} boxes), |v| ≤ {vm:.6e} V < {supply} V ({sampled})"),
                    );
                    return Some((Status::Proved, None, c, vm));
                }
                // The contraction argument needs first derivatives over the boxes, the
                // shell's V̇ second ones: where the whole ball is out of reach, so is the
                // shell (a choice of where the budget goes, not a claim).
                Err(why) if opts.abandon => {
                    log.push(out, c, Status::Unknown, n, format!("unknown: the contraction argument on the whole of {{V ≤ c}}: {why} ({sampled})"));
                    return Some((Status::Unknown, None, 0.0, 0.0));
                }
                Err(_) => out.boxes += n,
            }
        }
        None
    }

    /// The inner level of argument (b): `Ok((r, |v|'s bound on {V ≤ r}))` for the largest `r`
    /// tried on which the loop contracts (§8, step 4 (b)); `Err` (logged, `unknown`) if none.
    fn inner_level(
        &self,
        c: f64,
        log: &LevelLog,
        out: &mut RealLoop,
        w: &mut Work,
    ) -> Result<(f64, f64), Outcome> {
        let opts = self.opts;
        let mut inner_boxes = 0;
        // r: the largest of c/2, c/8, … for which the inner argument holds.
        let mut r = c / 2.0;
        let mut inner_v = None;
        let mut why = String::new();
        for _ in 0..40 {
            let (res, n) = self.contraction(r, 0.0, opts.inner_boxes, w);
            inner_boxes += n;
            match res {
                Ok(vm) => {
                    inner_v = Some(vm);
                    break;
                }
                Err(e) => why = e,
            }
            if Instant::now() > self.deadline {
                out.time_limited = true;
                break;
            }
            r /= 4.0;
        }
        out.boxes += inner_boxes;
        let Some(inner_v) = inner_v else {
            log.push(out, r, Status::Unknown, 0, format!("unknown: the inner contraction argument fails for every r tried ({inner_boxes} boxes): {why}"));
            return Err((Status::Unknown, None, 0.0, 0.0));
        };
        Ok((r, inner_v))
    }

    /// The level's outcome from its shell's branch and bound, logged with what it proved, the
    /// witness that refuted it, or where it gave up.
    #[allow(clippy::too_many_arguments)]
    fn shell_outcome(
        &self,
        proof: Proof<LoopWitness>,
        boxes: u64,
        r: f64,
        vmax: f64,
        sampled: &str,
        log: &LevelLog,
        out: &mut RealLoop,
    ) -> Outcome {
        let supply = self.supply;
        match proof {
            Proof::Proved(m) => {
                log.push(
                    out,
                    r,
                    Status::Proved,
                    boxes,
                    format!("proved: V̇ ≤ −{m:.3e} on the shell, |v| ≤ {vmax:.6e} V < {supply} V ({sampled})"),
                );
                (Status::Proved, None, r, vmax)
            }
            Proof::Refuted(wit) => {
                log.push(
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
                let x = self.cs.x_of(&y);
                let at: Vec<String> = x
                    .iter()
                    .zip(self.names)
                    .map(|(v, n)| format!("{n} ≈ {v:.4e}"))
                    .collect();
                log.push(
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
    }
}

impl Found {
    /// The result's status and message (and, if a level was proved, its `c`, `r`, `|v|`'s
    /// bound and the bound from rest into `out`): proved by the largest level proved; refuted
    /// only if the last level of the ladder was; unknown otherwise.
    pub(super) fn conclude(
        self,
        out: &mut RealLoop,
        pcert: &[[Interval; DIM]; DIM],
        guarded: Option<usize>,
        fmax: f64,
        supply: f64,
    ) -> (Status, String) {
        let Found {
            best,
            failed,
            last_status,
        } = self;
        match best {
            Some((c, r, vm)) => {
                out.c = c;
                out.r = r;
                out.v_max = vm;
                out.bound_from_rest =
                    guarded.map(|u| next_down(Interval::point(c).div(pcert[u][u]).sqrt().lo));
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
                (Status::Proved, msg)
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
                        if out.time_limited {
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
                (s, msg)
            }
        }
    }
}
