//! The search space of a tune: which gains, from where, within which bounds, on which scale
//! (log for a gain that must be > 0 or >= 0), checked against the model's gains and
//! constraints; and the case with a candidate's gains set.

use idapbc_codegen::ir::{Constraint, ParamKind, ParamRole};

use super::TuneSpec;
use crate::error::{Error, Result};
use crate::params::ControllerParams;
use crate::run::Prepared;
use crate::scenario::Case;
use crate::sim::ContinuousController;

/// One tuned gain: its search interval and how it is searched.
#[derive(Debug, Clone, PartialEq)]
pub struct Dimension {
    pub name: String,
    pub start: f64,
    pub lo: f64,
    pub hi: f64,
    /// Searched as ln(gain) (gains that must be > 0 or ≥ 0), or linearly.
    pub log: bool,
}

impl Dimension {
    pub(crate) fn to_search(&self, g: f64) -> f64 {
        if self.log {
            g.ln()
        } else {
            g
        }
    }
    pub(crate) fn gain_of(&self, x: f64) -> f64 {
        if self.log {
            x.exp()
        } else {
            x
        }
    }
    pub(crate) fn bounds(&self) -> (f64, f64) {
        (self.to_search(self.lo), self.to_search(self.hi))
    }
}

/// The gains tuned when none are named: for a plain IDA-PBC case, the non-integral gains the
/// law's voltage depends on (read from the model: each is perturbed at a few states); for an
/// iIDA-PBC case, the integral gains.
pub fn default_gains(v: &Prepared, case: &Case) -> Result<Vec<String>> {
    let system = v.system;
    let integral = system.integral_gains();
    if !case.is_plain_ida_pbc(system) {
        return Ok(integral.iter().map(|s| s.to_string()).collect());
    }
    let base = v.params(case)?;
    let states: Vec<plant::State> = (1..=3)
        .map(|k| {
            let f = 0.1 * f64::from(k);
            std::array::from_fn(|i| {
                let [lo, hi] = system.guard[i];
                if lo.is_finite() && hi.is_finite() {
                    f * (hi - lo) / 2.0
                } else {
                    f
                }
            })
        })
        .collect();
    // The law's unsaturated voltage at those states, ζ = 0.
    let v_of = |params: &ControllerParams| -> Result<Vec<f64>> {
        let mut law = system.law(params, controller::Config::default())?;
        states
            .iter()
            .map(|s| {
                ContinuousController::eval(&mut law, 0.0, *s, 0.0)
                    .map(|o| o.v)
                    .map_err(|e| Error::Space(format!("the law at {s:?}: {e}")))
            })
            .collect()
    };
    let v0 = v_of(&base)?;
    let mut used = Vec::new();
    for (id, decl, val) in base.iter() {
        if decl.kind != ParamKind::Gain || decl.role == Some(ParamRole::Integral) {
            continue;
        }
        let moved = base.with_gains(&[(id, if val == 0.0 { 1.0 } else { 1.5 * val })])?;
        if v_of(&moved)? != v0 {
            used.push(decl.name.clone());
        }
    }
    Ok(used)
}

/// The search space of a spec, checked against the model's gains and constraints.
pub fn dimensions(v: &Prepared, spec: &TuneSpec) -> Result<Vec<Dimension>> {
    let case = v.case(spec.case)?;
    let names = if spec.gains.is_empty() {
        default_gains(v, case)?
    } else {
        spec.gains.clone()
    };
    if names.is_empty() {
        return Err(Error::Space("no gains to tune".into()));
    }
    if case.is_plain_ida_pbc(v.system) {
        if let Some(g) = names
            .iter()
            .find(|n| v.system.integral_gains().contains(&n.as_str()))
        {
            return Err(Error::Space(format!("case {} is plain IDA-PBC (integral gains 0): tuning {g} alone would mix the two designs; tune an iIDA-PBC case", case.number)));
        }
    }
    let model = v.system.meta();
    let mut dims: Vec<Dimension> = Vec::new();
    for name in &names {
        let p = model
            .params
            .iter()
            .find(|p| &p.name == name)
            .ok_or_else(|| {
                Error::Space(format!(
                    "{}: unknown gain {name:?}; the model's gains are {}",
                    v.system.name,
                    v.system.gains().join(", ")
                ))
            })?;
        if p.kind != ParamKind::Gain {
            return Err(Error::Space(format!(
                "{name} is a physical parameter of {}, not a gain",
                v.system.name
            )));
        }
        if dims.iter().any(|d| &d.name == name) {
            return Err(Error::Space(format!("gain {name} is named twice")));
        }
        let start = spec
            .start
            .get(name)
            .copied()
            .unwrap_or_else(|| case.gain_of(p));
        if !p.constraint.holds(start) {
            return Err(Error::Space(format!(
                "start value {name} = {start} must be {}",
                p.constraint.requirement()
            )));
        }
        let log = p.constraint != Constraint::Any;
        if log && start <= 0.0 {
            return Err(Error::Space(format!("start value {name} = {start}: a gain searched on a log scale must start > 0 (give --start {name}=…)")));
        }
        let (lo, hi) = match spec.bounds.get(name) {
            Some(&b) => b,
            None if log => (start / 100.0, start * 100.0),
            None => {
                return Err(Error::Space(format!(
                    "{name} may be any number: give its bounds (--bounds {name}=lo:hi)"
                )))
            }
        };
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(Error::Space(format!(
                "bounds of {name} [{lo}, {hi}] must be finite with lo < hi"
            )));
        }
        if log && lo <= 0.0 {
            return Err(Error::Space(format!(
                "bounds of {name} [{lo}, {hi}]: the lower bound must be > 0"
            )));
        }
        if !(lo <= start && start <= hi) {
            return Err(Error::Space(format!(
                "start value {name} = {start} is outside its bounds [{lo}, {hi}]"
            )));
        }
        dims.push(Dimension {
            name: name.clone(),
            start,
            lo,
            hi,
            log,
        });
    }
    for n in spec.start.keys().chain(spec.bounds.keys()) {
        if !names.contains(n) {
            return Err(Error::Space(format!(
                "a start or bounds for {n}, which is not tuned (tuned: {})",
                names.join(", ")
            )));
        }
    }
    for (follower, leader) in &spec.ties {
        if !names.contains(leader) {
            return Err(Error::Space(format!(
                "tie {follower}={leader}: {leader} is not tuned"
            )));
        }
        if names.contains(follower) {
            return Err(Error::Space(format!(
                "tie {follower}={leader}: {follower} is tuned itself"
            )));
        }
        if !v.system.gains().contains(&follower.as_str()) {
            return Err(Error::Space(format!(
                "tie {follower}={leader}: {follower} is not a gain of {}",
                v.system.name
            )));
        }
    }
    Ok(dims)
}

/// The case with these gains (and the ties) set; label as given.
pub fn with_gains(
    case: &Case,
    values: &[(String, f64)],
    ties: &[(String, String)],
    label: String,
) -> Case {
    let mut c = case.clone();
    c.label = label;
    for (n, val) in values {
        c.gains.insert(n.clone(), *val);
    }
    for (follower, leader) in ties {
        if let Some((_, val)) = values.iter().find(|(n, _)| n == leader) {
            c.gains.insert(follower.clone(), *val);
        }
    }
    c
}
