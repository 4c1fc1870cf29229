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
use idapbc_codegen::ir::{InputRole, Model, Node, ParamKind, Role};
use serde::ser::SerializeMap;
use serde::Serialize;

use crate::bnb::Boxn;
use crate::error::VerifyError;
use crate::interval::Interval;

mod common;
mod denominators;
mod dissipation;
mod friction;
mod iida;
mod md;
mod potential;
pub mod real_loop;
mod residual;
mod roa;
mod ties;

use common::*;
use denominators::check_denominators;
use dissipation::{check_dissipation, Dissipation, Gain};
use md::check_md;
use potential::check_potential;
use residual::check_residual;

pub use friction::{FrictionCase, FrictionKind};
pub use real_loop::{certify_real_loop, LevelTry, LoopWitness, RealLoop, RealLoopOptions};
use roa::region_of_attraction;

/// The `format` of a certificate file.
pub const FORMAT: &str = "idapbc-certificate";
/// Its `version`.
pub const VERSION: u32 = 1;
use idapbc_codegen::interface::primitive;
pub(crate) use primitive::V_D;

/// The statement of `dissipation`.
const DISSIPATION: &str = "R_d(q) = sym(K_v G Gᵀ + D M⁻¹ M_d) ⪰ 0 at every q of the domain, composed from the file's G, D, M and M_d graphs, so that Ḣ_d = −yᵀ R_d y ≤ 0 (y = M_d⁻¹ p) along the closed loop (16) of plain IDA-PBC";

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

/// The law the certificate is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Law {
    /// Plain IDA-PBC, (16): the region is a sublevel set of `H_d`.
    #[default]
    Ida,
    /// iIDA-PBC, (24)–(25) with the file's c1, c2, c3 and `K̂_v`: Proposition 2, and a
    /// sublevel set of `L = H_d + ½ c3 ε̃²`.
    Iida,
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
    /// The law certified.
    pub law: Law,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            max_boxes: 1_000_000,
            residual_boxes: 20_000,
            time: Duration::from_secs(600),
            damping: Damping::Model,
            law: Law::Ida,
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
    /// The Lyapunov function whose sublevel set the region is: `H_d`, or `L` for iIDA-PBC.
    pub lyapunov: String,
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
    /// The law certified.
    pub law: Law,
    /// Whether a damping gain can make the friction dissipative (with `--damping model`).
    pub friction: Option<FrictionCase>,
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

impl Check {
    /// The check with its witness.
    pub(crate) fn with_witness(mut self, w: Witness) -> Self {
        self.witness = Some(w);
        self
    }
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

/// The physical parameters of the friction graph `D` whose constraint admits 0: the plant's
/// friction, which `--damping none` sets to 0.
pub fn friction_parameters(model: &Model) -> Vec<String> {
    let Some(f) = model.function(primitive::D) else {
        return Vec::new();
    };
    let Some(k) = f.outputs.iter().position(|o| o.name == primitive::D) else {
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
            if model.function(primitive::D).is_none() {
                return Err(VerifyError::MissingFunction {
                    name: primitive::D.into(),
                    why: "--damping none finds the friction parameters in it".into(),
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

    let kv = ctx
        .param(interface::K_V)
        .ok_or_else(|| VerifyError::Unsupported {
            reason: format!(
                "the model has no parameter `{}`, the damping gain the dissipation needs",
                interface::K_V
            ),
        })?;

    let md = check_md(&ctx)?;
    let (den, rates) = check_denominators(&ctx)?;
    let (pot, ball) = check_potential(&ctx, &qstar)?;
    // The energy's rate: R_d ⪰ 0 for plain IDA-PBC; Proposition 2's matrix, with λ, for iIDA-PBC.
    let gains = match opts.law {
        Law::Ida => None,
        Law::Iida => Some(iida::Gains::of(&ctx)?),
    };
    let (diss, kind, mismatch) = match &gains {
        None => {
            let (c, k) = check_dissipation(
                &ctx,
                "dissipation",
                DISSIPATION.to_string(),
                Gain::Plain(kv),
            )?;
            (c, k, None)
        }
        Some(g) => {
            let (m, _) = iida::check_mismatch(&ctx, g)?;
            let (c, k, _) = iida::check_condition(&ctx, g)?;
            (c, k, Some(m))
        }
    };
    let friction = (opts.damping == Damping::Model)
        .then(|| friction::friction_case(&ctx, kv))
        .flatten();
    let mut residuals = Vec::new();
    for f in model.functions.iter().filter(|f| f.role == Role::Residual) {
        residuals.push(check_residual(&ctx, f)?);
    }
    let mut ties = vec![ties::check_closed_loop(&ctx, &residuals)];
    if gains.is_some() {
        ties.push(ties::check_closed_loop_iida(&ctx, &residuals));
    }
    ties.push(ties::check_compositions(&ctx));
    let refuted_ties: Vec<&str> = residuals
        .iter()
        .chain(&ties)
        .filter(|c| c.status == Status::Refuted)
        .map(|c| c.name.as_str())
        .collect();
    let pre = if !refuted_ties.is_empty() {
        Err(format!(
            "{} refuted: the law in the file does not give the closed loop (16)",
            refuted_ties.join(", ")
        ))
    } else if md.status != Status::Proved {
        Err("M_d_positive is not proved".to_string())
    } else if den.status != Status::Proved {
        Err("denominators_nonzero is not proved".to_string())
    } else if rates {
        Err("a domain condition of the law depends on a rate or ζ, which the region of attraction does not bound".to_string())
    } else if pot.status != Status::Proved {
        Err("potential_minimum is not proved".to_string())
    } else if diss.status != Status::Proved {
        Err(match diss.status {
            Status::Refuted => format!(
                "{} is refuted; --damping none certifies the frictionless plant",
                diss.name
            ),
            _ => format!("{} is not proved", diss.name),
        })
    } else {
        Ok(kind)
    };
    let roa = region_of_attraction(&ctx, &qstar, ball.as_ref(), pre)?;
    let mut roa_info = roa.roa;
    if let Some(r) = roa_info.as_mut() {
        let open: Vec<&str> = residuals
            .iter()
            .chain(ties.iter().filter(|t| t.name != "compositions"))
            .filter(|k| k.status != Status::Proved)
            .map(|k| k.name.as_str())
            .collect();
        let tie = if gains.is_some() {
            "closed_loop, closed_loop_iida"
        } else {
            "closed_loop"
        };
        r.matching = if open.is_empty() {
            format!("proved: the plant under the law that runs is the closed loop ({tie}), and every matching residual is proved zero")
        } else {
            format!(
                "assumed: the law gives the closed loop where the matching residuals vanish, and {} {} not proved, only bounded or checked at points (none is refuted)",
                open.join(", "),
                if open.len() == 1 { "is" } else { "are" }
            )
        };
        if gains.is_some() {
            // L ≥ H_d and L = H_d at ε̃ = 0: the same level c bounds {L < c} inside {H_d < c},
            // and from rest (p = 0, ζ = ζ*) L = V_d, so the rest bound is plain IDA-PBC's.
            r.lyapunov =
                "L = H_d + ½ c3 ε̃², ε̃ = c2 Gᵀ p − ζ − ε* (ε* = 0 at d = 0; ζ* of Remark 6)".into();
            r.convergence = match kind {
                Dissipation::Definite if r.convergence.starts_with("proved") => "proved: L̇ < 0 unless p = 0 and ε̃ = 0, and q* is V_d's only critical point in the set, so by LaSalle every solution that starts in it converges to (q*, 0, ζ*)".into(),
                Dissipation::RankOne if !r.convergence.starts_with("the set") => "LaSalle: every solution that starts in the set stays in it and converges to the largest invariant set in {Gᵀ M_d⁻¹ p = 0, ε̃ = 0}; that this set is {(q*, 0, ζ*)} (the detectability of the passive output) is assumed, not proved".into(),
                _ => "the set is positively invariant (L does not increase in it); convergence is not proved: critical_points is not proved".into(),
            };
        }
    }
    let mut checks = vec![md, den, pot, diss];
    checks.extend(mismatch);
    checks.push(roa.critical);
    checks.extend(ties);
    checks.extend(residuals);
    let boxes = checks.iter().map(|c| c.boxes).sum();
    Ok(Certificate {
        format: FORMAT,
        version: VERSION,
        model: model.name.clone(),
        script_sha256: model.generator.script_sha256.clone(),
        model_sha256: model.sha256.clone(),
        damping: opts.damping,
        law: opts.law,
        friction,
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
