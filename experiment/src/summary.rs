//! The numbers of a run: final and steady-state values, the paper's metrics (NMAE, NRMSE),
//! settling, overshoot, oscillation amplitude, and the predicted equilibria of the model file
//! (Remark 6 and the system's closed form for plain IDA-PBC). Never a NaN: an undefined
//! metric is a [`Num::Undefined`] with its reason.

use std::collections::BTreeMap;

use crate::error::{Error, Result};
use plant::Disturbance;
use serde::{Serialize, Serializer};

use crate::metrics::{self, MetricError};
use crate::run::Prepared;
use crate::scenario::Case;
use crate::sim::ControlMode;
use crate::trajectory::Trajectory;

/// A metric's value, or why it is undefined. JSON: a number, or `{"undefined": "why"}`.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Num {
    Value(f64),
    Undefined { undefined: String },
}

impl Num {
    pub fn of(r: Result<f64, MetricError>) -> Num {
        match r {
            Ok(v) if v.is_finite() => Num::Value(v),
            Ok(v) => Num::Undefined {
                undefined: format!("non-finite result {v}"),
            },
            Err(e) => Num::Undefined {
                undefined: e.to_string(),
            },
        }
    }

    /// The value plus `dt`; an undefined value stays as it is.
    pub fn shifted(self, dt: f64) -> Num {
        match self {
            Num::Value(v) => Num::Value(v + dt),
            u => u,
        }
    }

    pub fn value(&self) -> Option<f64> {
        match self {
            Num::Value(v) => Some(*v),
            Num::Undefined { .. } => None,
        }
    }
}

/// Values by name, in a fixed order (serialised as a JSON object in that order).
#[derive(Clone, Debug, PartialEq)]
pub struct Named<V>(pub Vec<(String, V)>);

impl<V> Default for Named<V> {
    fn default() -> Self {
        Named(Vec::new())
    }
}

impl<V> Named<V> {
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
    pub fn get(&self, name: &str) -> Option<&V> {
        self.0.iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }
    fn push(&mut self, name: &str, v: V) {
        self.0.push((name.to_string(), v));
    }
}

impl<V: Serialize> Serialize for Named<V> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

/// NMAE and NRMSE of one signal against its reference.
#[derive(Clone, Debug, Serialize)]
pub struct SignalMetrics {
    pub signal: String,
    /// `"set point q*"` or `"case N"`.
    pub reference: String,
    pub nmae: Num,
    pub nrmse: Num,
}

/// The reference name of metrics against the design's equilibrium.
pub const SET_POINT: &str = "set point q*";

/// Overshoot past the final value (see [`metrics::overshoot`]).
#[derive(Clone, Debug, Serialize)]
pub struct OvershootOut {
    pub absolute: Num,
    pub fraction: Num,
}

/// The predicted equilibrium of a case under a constant d, from the model file's
/// `predictions` function.
#[derive(Clone, Debug, Serialize)]
pub struct Predictions {
    /// The constant matched disturbance (a voltage offset v_d is d = −k v_d).
    pub d: f64,
    /// The configuration q it settles at: plain IDA-PBC's shifted equilibrium, or q* for
    /// iIDA-PBC (Remark 6).
    pub q: Named<f64>,
    /// ζ* = d/(c1 c3), only for iIDA-PBC.
    pub zeta: Option<f64>,
    /// u1 tends to u* = g_d(q*) d in every case.
    pub u1: f64,
    /// … and the voltage to v*.
    pub v: f64,
}

/// A physical quantity of the plant that is not a state coordinate (its
/// [`plant::PlantModel::observables`], such as a wheeled robot's travel), over one run.
#[derive(Clone, Debug, Serialize)]
pub struct ObservableSummary {
    pub unit: String,
    pub doc: String,
    /// Its value at the predicted equilibrium (the predictions' q, at rest), when the
    /// scenario has a constant d.
    pub predicted: Option<f64>,
    /// At t = T.
    #[serde(rename = "final")]
    pub last: f64,
    pub max_abs: f64,
    /// As [`CaseSummary::settling_time`] and [`CaseSummary::settling_after_disturbance`].
    pub settling_time: Num,
    pub settling_after_disturbance: Option<Num>,
}

/// The summary of one case.
#[derive(Clone, Debug, Serialize)]
pub struct CaseSummary {
    pub case: u32,
    pub label: String,
    /// Every gain of the controller (the case's, and the model's defaults for the others).
    pub gains: Named<f64>,
    /// The CSV written, if any.
    pub csv: Option<String>,
    pub rows: usize,
    /// The values at t = T (`t`, the state, ζ, u1, v, d).
    #[serde(rename = "final")]
    pub finals: Named<f64>,
    /// Mean over the last `steady_state_window` seconds.
    pub steady_state: Named<Num>,
    pub steady_state_window: f64,
    pub metrics: Vec<SignalMetrics>,
    /// Of the initial transient (up to the disturbance onset, if any): into the band
    /// `settling_band` × (largest deviation) around the steady state before the onset.
    pub settling_time: Named<Num>,
    /// The same for the response to the disturbance, in seconds after its onset.
    pub settling_after_disturbance: Option<Named<Num>>,
    /// Of the initial transient, past its steady state, away from the initial value.
    pub overshoot: Named<OvershootOut>,
    /// max |v| of the commanded voltage, and of the motor voltage after the actuator.
    pub max_abs_v: f64,
    pub max_abs_v_motor: f64,
    /// (max − min)/2 over the last `oscillation_window` seconds, if the scenario asks.
    pub oscillation_amplitude: Option<Named<Num>>,
    pub predictions: Option<Predictions>,
    /// The plant's observables, by name (absent for a plant that declares none).
    #[serde(skip_serializing_if = "Named::is_empty")]
    pub observables: Named<ObservableSummary>,
}

/// The summary of a run of a scenario variant.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub scenario: String,
    pub system: String,
    pub description: String,
    pub actuator: String,
    pub control: String,
    pub duration: f64,
    pub cases: Vec<CaseSummary>,
}

fn col<'a>(t: &'a Trajectory, name: &str) -> Result<&'a [f64]> {
    t.column(name)
        .ok_or_else(|| Error::Internal(format!("no trajectory column {name}")))
}

/// The constant matched disturbance of a scenario, if it has one (step or voltage offset).
pub fn constant_d(v: &Prepared) -> Option<f64> {
    match v.config.disturbance {
        Disturbance::Step { d, .. } => Some(d),
        Disturbance::VoltageOffset { v_d, .. } => Some(-v.config.plant.voltage_to_d() * v_d),
        Disturbance::None | Disturbance::Sine { .. } => None,
    }
}

/// The outputs of the model file's `predictions(d)` for a case's parameters.
pub fn predictions_of(v: &Prepared, case: &Case, d: f64) -> Result<Predictions> {
    let params = v.params(case)?;
    let p = v.system.predictions(&params, d)?;
    let plain = case.is_plain_ida_pbc(v.system);
    let x = if plain { &p.x_ida } else { &p.x_iida };
    let mut q = Named::default();
    for (name, value) in v.system.state[..2].iter().zip(x) {
        q.push(name, *value);
    }
    Ok(Predictions {
        d,
        q,
        zeta: if plain { None } else { Some(p.zeta_star) },
        u1: p.u_star,
        v: p.v_star,
    })
}

/// The design's equilibrium q* (`x_iida` of `predictions` at d = 0).
pub fn q_star(v: &Prepared, case: &Case) -> Result<[f64; 2]> {
    let p = predictions_of(v, case, 0.0)?;
    // For a plain case q_ida at d = 0 is q* as well.
    Ok([p.q.0[0].1, p.q.0[1].1])
}

/// A settling time within the last `window` of the segment only means the signal happened to
/// be in the band at the end (an oscillation): not settled.
fn settled(ts: Result<f64, MetricError>, t: &[f64], window: f64) -> Num {
    match (ts, t.last()) {
        (Ok(ts), Some(&end)) if ts > end - window => Num::Undefined {
            undefined: format!(
                "not settled: in the band only from t = {ts} s, within the last {window} s"
            ),
        },
        (r, _) => Num::of(r),
    }
}

fn max_abs(y: &[f64]) -> f64 {
    y.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// The metrics of one case; `reference` is the trajectory of its `compare_to` partner.
pub fn summarize(
    v: &Prepared,
    case: &Case,
    traj: &Trajectory,
    reference: Option<&Trajectory>,
    csv: Option<String>,
) -> Result<CaseSummary> {
    let n = traj.len();
    if n == 0 {
        return Err(Error::Internal(format!(
            "case {}: empty trajectory",
            case.number
        )));
    }
    let last = n - 1;
    let q = traj.q_names();
    let mut finals = Named::default();
    for name in &traj.names()[..9] {
        finals.push(name, col(traj, name)?[last]);
    }
    let m = &v.scenario.metrics;
    let t = &traj.t;
    let mut steady_state = Named::default();
    for s in [q[0], q[1], "zeta", "u1", "v"] {
        steady_state.push(
            s,
            Num::of(metrics::steady_state(
                t,
                col(traj, s)?,
                m.steady_state_window,
            )),
        );
    }
    // Against the partner when there is one (CS3); otherwise the configuration coordinates
    // against the design's equilibrium q* (the paper's set point 0).
    let mut sm = Vec::new();
    let q_ref = q_star(v, case)?;
    let signals: Vec<String> = match reference {
        Some(_) => v
            .scenario
            .signals(v.system)
            .into_iter()
            .filter(|s| s != "t")
            .collect(),
        None => q.iter().map(|s| s.to_string()).collect(),
    };
    for s in &signals {
        let y = col(traj, s)?;
        let (reference_name, nmae, nrmse) = match reference {
            Some(r) => {
                let yr = col(r, s)?;
                (
                    format!("case {}", case.compare_to.unwrap_or(0)),
                    metrics::nmae(y, yr),
                    metrics::nrmse(y, yr),
                )
            }
            None => {
                let sp = q_ref[q.iter().position(|n| n == s).unwrap_or(0)];
                (
                    SET_POINT.to_string(),
                    metrics::nmae_setpoint(y, sp),
                    metrics::nrmse_setpoint(y, sp),
                )
            }
        };
        sm.push(SignalMetrics {
            signal: s.clone(),
            reference: reference_name,
            nmae: Num::of(nmae),
            nrmse: Num::of(nrmse),
        });
    }
    // Settling and overshoot of the initial transient: up to the disturbance onset if there is
    // one inside the run (else the whole run), against the mean over the window before it; and
    // the settling after the onset, counted from the onset.
    let onset = v
        .config
        .disturbance
        .onset()
        .filter(|&t0| t0 > 0.0 && t0 < v.config.duration);
    let split = onset
        .map(|t0| t.partition_point(|&ti| ti < t0))
        .unwrap_or(n);
    // The settling time of a signal before the onset, and after it (counted from the onset).
    let settling = |y: &[f64]| -> (Num, Option<Num>) {
        let (t_a, y_a) = (&t[..split], &y[..split]);
        let ts = metrics::steady_state(t_a, y_a, m.steady_state_window)
            .and_then(|f| metrics::settling_time(t_a, y_a, f, m.settling_band));
        let after = onset.map(|t0| {
            let (t_b, y_b) = (&t[split..], &y[split..]);
            let ts = metrics::steady_state(t_b, y_b, m.steady_state_window)
                .and_then(|f| metrics::settling_time(t_b, y_b, f, m.settling_band));
            settled(ts, t_b, m.steady_state_window).shifted(-t0)
        });
        (settled(ts, t_a, m.steady_state_window), after)
    };
    let mut settling_time = Named::default();
    let mut settling_after = Named::default();
    let mut overshoot = Named::default();
    for s in q {
        let y = col(traj, s)?;
        let (before, after) = settling(y);
        settling_time.push(s, before);
        let y_a = &y[..split];
        let os = metrics::steady_state(&t[..split], y_a, m.steady_state_window)
            .and_then(|f| metrics::overshoot(y_a, f));
        overshoot.push(
            s,
            OvershootOut {
                absolute: Num::of(os.clone().map(|o| o.absolute)),
                fraction: Num::of(os.map(|o| o.fraction)),
            },
        );
        if let Some(after) = after {
            settling_after.push(s, after);
        }
    }
    let oscillation_amplitude = match m.oscillation_window {
        Some(w) => {
            let mut a = Named::default();
            for s in [q[0], q[1], "zeta", "u1"] {
                a.push(
                    s,
                    Num::of(metrics::oscillation_amplitude(t, col(traj, s)?, w)),
                );
            }
            Some(a)
        }
        None => None,
    };
    let predictions = constant_d(v)
        .map(|d| predictions_of(v, case, d))
        .transpose()?;
    let observables = observables(v, traj, predictions.as_ref(), &settling)?;
    let mut gains = Named::default();
    for p in v.system.gain_decls() {
        gains.push(&p.name, case.gain_of(p));
    }
    Ok(CaseSummary {
        case: case.number,
        label: case.label.clone(),
        gains,
        csv,
        rows: n,
        finals,
        steady_state,
        steady_state_window: m.steady_state_window,
        metrics: sm,
        settling_time,
        settling_after_disturbance: onset.map(|_| settling_after),
        overshoot,
        max_abs_v: max_abs(col(traj, "v")?),
        max_abs_v_motor: max_abs(col(traj, crate::trajectory::V_MOTOR)?),
        oscillation_amplitude,
        predictions,
        observables,
    })
}

/// A signal's settling time before the disturbance onset, and after it (if there is one).
type Settling<'a> = dyn Fn(&[f64]) -> (Num, Option<Num>) + 'a;

/// The plant's observables along `traj`: final value, max |·|, settling (by `settling`, the
/// state's own), and the value at the predicted equilibrium.
fn observables(
    v: &Prepared,
    traj: &Trajectory,
    predictions: Option<&Predictions>,
    settling: &Settling,
) -> Result<Named<ObservableSummary>> {
    let plant = &v.config.plant;
    let decl = plant.observables();
    let mut out = Named::default();
    if decl.is_empty() {
        return Ok(out);
    }
    let mut cols: Vec<Vec<f64>> = decl
        .iter()
        .map(|_| Vec::with_capacity(traj.len()))
        .collect();
    for i in 0..traj.len() {
        let s = traj
            .state(i)
            .ok_or_else(|| Error::Internal(format!("no state at row {i}")))?;
        for (c, x) in cols.iter_mut().zip(plant.observe(&s)) {
            c.push(x);
        }
    }
    let at_rest = predictions
        .map(|p| -> Result<Vec<f64>> {
            let q = |k: usize| {
                p.q.0
                    .get(k)
                    .map(|(_, x)| *x)
                    .ok_or_else(|| Error::Internal("predicted q".into()))
            };
            Ok(plant.observe(&[q(0)?, q(1)?, 0.0, 0.0]))
        })
        .transpose()?;
    for (k, (o, y)) in decl.iter().zip(&cols).enumerate() {
        if y.len() != traj.len() {
            return Err(Error::Observe {
                system: v.system.name,
                name: o.name.to_string(),
            });
        }
        let (before, after) = settling(y);
        out.push(
            o.name,
            ObservableSummary {
                unit: o.unit.to_string(),
                doc: o.doc.to_string(),
                predicted: at_rest.as_ref().and_then(|a| a.get(k).copied()),
                last: y[y.len() - 1],
                max_abs: max_abs(y),
                settling_time: before,
                settling_after_disturbance: after,
            },
        );
    }
    Ok(out)
}

/// The summary of the given cases of a variant from their trajectories (and partners').
pub fn summary(
    v: &Prepared,
    cases: &[u32],
    trajs: &BTreeMap<u32, Trajectory>,
    csv: &dyn Fn(u32) -> Option<String>,
) -> Result<Summary> {
    let mut out = Vec::new();
    for n in cases {
        let case = v.case(*n)?;
        let traj = trajs
            .get(n)
            .ok_or_else(|| Error::Internal(format!("case {n} was not run")))?;
        let reference = match case.compare_to {
            Some(r) => Some(
                trajs
                    .get(&r)
                    .ok_or_else(|| Error::Internal(format!("partner case {r} was not run")))?,
            ),
            None => None,
        };
        out.push(summarize(v, case, traj, reference, csv(*n))?);
    }
    Ok(Summary {
        scenario: v.name.clone(),
        system: v.system.name.to_string(),
        description: v.description.clone(),
        actuator: v.actuator.clone(),
        control: match v.config.mode {
            ControlMode::Continuous => "continuous".into(),
            ControlMode::Sampled { fs } => format!("sampled at {fs} Hz"),
        },
        duration: v.config.duration,
        cases: out,
    })
}

/// A number for a table: 4 significant digits, scientific when very small or large.
pub fn fmt(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.3e}")
    } else {
        let digits = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        let s = format!("{v:.digits$}");
        // 9.99996 rounds up to 10.000: one digit fewer then.
        match s.trim_start_matches('-').split('.').next() {
            Some(int) if int.len() + digits > 4 && digits > 0 && int != "0" => {
                let d = digits - 1;
                format!("{v:.d$}")
            }
            _ => s,
        }
    }
}

/// A metric for a table: the number rounded for a reader ([`fmt`]), or `—` when undefined
/// (a CSV cell keeps every digit: [`crate::trajectory::csv_num`]).
pub fn fmt_metric(n: &Num) -> String {
    n.value().map(fmt).unwrap_or_else(|| "—".into())
}
