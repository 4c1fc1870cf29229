//! `idapbc.tune`: the CMA-ES search of `idapbc tune` on a scenario's case
//! (`idapbc_experiment::tune`). A robust search's draws run on this machine's threads, or, with
//! a Python callable (the package wraps an executor in one), wherever it sends them, batch by
//! batch in index order: the same search either way (`robust::DrawRunner`).

use std::collections::BTreeMap;
use std::ops::Range;
use std::sync::Mutex;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use idapbc_experiment::robust::{DrawRunner, DrawScore, Risk, RobustEval, RobustScore, RobustSpec};
use idapbc_experiment::tune::{self as search, Criterion, Objective, Score, TuneSpec};
use idapbc_experiment::{Case, Error as ExpError, Prepared};

use crate::{exp_err, TuneError};

/// The keys of the spec dict (`idapbc.tune`'s keyword arguments, as `_spec` builds them).
const KEYS: [&str; 17] = [
    "case",
    "gains",
    "start",
    "bounds",
    "ties",
    "budget",
    "seed",
    "population",
    "max_steps",
    "criterion",
    "weights",
    "v_limit",
    "overshoot",
    "settling",
    "robust",
    "draws",
    "risk",
];
/// Keys that may be absent.
const OPTIONAL: [&str; 1] = ["keep"];

fn item<'py, T: FromPyObjectOwned<'py>>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<T> {
    let v = d
        .get_item(key)?
        .ok_or_else(|| TuneError::new_err(format!("tune: the spec has no {key:?}")))?;
    v.extract::<T>().map_err(|e| {
        let e: PyErr = e.into();
        TuneError::new_err(format!("tune: {key}: {e}"))
    })
}

/// The [`TuneSpec`] of a spec dict: what `idapbc tune`'s flags give (`cli/src/tune_cmd.rs`),
/// the voltage limit defaulting to the actuator's saturation.
fn spec_of(v: &Prepared, d: &Bound<'_, PyDict>) -> PyResult<TuneSpec> {
    for k in d.keys() {
        let k: String = k.extract()?;
        if !KEYS.contains(&k.as_str()) && !OPTIONAL.contains(&k.as_str()) {
            return Err(TuneError::new_err(format!(
                "tune: unknown setting {k:?}; the settings are {}",
                KEYS.join(", ")
            )));
        }
    }
    let mut spec = TuneSpec::new(item(d, "case")?);
    spec.gains = item(d, "gains")?;
    spec.start = item(d, "start")?;
    spec.bounds = item(d, "bounds")?;
    spec.ties = item(d, "ties")?;
    spec.budget = item(d, "budget")?;
    spec.seed = item(d, "seed")?;
    spec.population = item(d, "population")?;
    spec.max_steps = item(d, "max_steps")?;
    let criteria: Vec<(String, f64)> = item(d, "criterion")?;
    let v_limit: Option<f64> = item(d, "v_limit")?;
    spec.objective = Objective {
        criteria: criteria
            .iter()
            .map(|(n, w)| Ok((Criterion::parse(n)?, *w)))
            .collect::<Result<_, ExpError>>()
            .map_err(exp_err)?,
        weights: item(d, "weights")?,
        // Infinite: no limit (the CLI's --no-v-limit); absent: the actuator's saturation.
        v_limit: match v_limit {
            Some(l) if l == f64::INFINITY => None,
            Some(l) => Some(l),
            None => v.config.actuator.v_max.filter(|m| m.is_finite()),
        },
        overshoot: item(d, "overshoot")?,
        settling: item(d, "settling")?,
    };
    let spread: Option<f64> = item(d, "robust")?;
    if let Some(spread) = spread {
        let risk: String = item(d, "risk")?;
        spec.robust = Some(RobustSpec {
            spread,
            draws: item(d, "draws")?,
            risk: Risk::parse(&risk).map_err(exp_err)?,
            keep: match d.get_item("keep")? {
                Some(k) => k.extract()?,
                None => Vec::new(),
            },
        });
    }
    Ok(spec)
}

fn prepared(scenario: &str, actuator: Option<&str>) -> PyResult<Prepared> {
    let sc = idapbc_experiment::load_scenario(scenario).map_err(exp_err)?;
    let name = sc.name.clone();
    Prepared::new(&name, sc, actuator).map_err(exp_err)
}

/// One draw as the tuple that crosses the executor: `(index, cost, stable, failure)`.
type DrawRow = (usize, f64, bool, Option<String>);

fn row(d: &DrawScore) -> DrawRow {
    (d.index, d.cost, d.stable, d.failure.clone())
}

/// The draws of a Python callable `f(gains, start, stop) -> [DrawRow]`. The first Python error
/// is kept, so that it reaches the caller as its own class, not as a search failure.
struct PyRunner {
    f: Py<PyAny>,
    error: Mutex<Option<PyErr>>,
}

impl DrawRunner for PyRunner {
    fn run(&self, case: &Case, draws: Range<usize>) -> idapbc_experiment::Result<Vec<DrawScore>> {
        let got = Python::attach(|py| -> PyResult<Vec<DrawRow>> {
            let gains = PyDict::new(py);
            for (k, v) in &case.gains {
                gains.set_item(k, v)?;
            }
            self.f
                .call1(py, (gains, draws.start, draws.end))?
                .extract(py)
                .map_err(Into::into)
        });
        match got {
            Ok(rows) => Ok(rows
                .into_iter()
                .map(|(index, cost, stable, failure)| DrawScore {
                    index,
                    cost,
                    stable,
                    failure,
                })
                .collect()),
            Err(e) => {
                let msg = e.to_string();
                self.error
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .get_or_insert(e);
                Err(ExpError::Draws(format!(
                    "the draws {}..{} failed where they ran: {msg}",
                    draws.start, draws.end
                )))
            }
        }
    }
}

fn score_dict<'py>(py: Python<'py>, s: &Score) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("cost", s.cost)?;
    d.set_item("criterion", s.criterion)?;
    d.set_item("settling", s.settling.clone())?;
    d.set_item("overshoot", s.overshoot.clone())?;
    d.set_item("max_abs_v", s.max_abs_v)?;
    d.set_item("failure", s.failure.clone())?;
    Ok(d)
}

fn robust_dict<'py>(py: Python<'py>, s: &RobustScore) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("cost", s.cost)?;
    d.set_item("stable_fraction", s.stable_fraction())?;
    d.set_item("abandoned", s.abandoned)?;
    d.set_item("draws", s.draws.iter().map(row).collect::<Vec<_>>())?;
    Ok(d)
}

/// The search of `spec` (a dict of `idapbc.tune`'s settings) on `scenario`'s case: its result
/// as a dict. `score_batch(gains, start, stop)`, if given, runs a robust search's draws.
#[pyfunction]
#[pyo3(signature = (scenario, spec, actuator=None, score_batch=None))]
pub fn tune<'py>(
    py: Python<'py>,
    scenario: &str,
    spec: &Bound<'py, PyDict>,
    actuator: Option<&str>,
    score_batch: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let v = py.detach(|| prepared(scenario, actuator))?;
    let spec = spec_of(&v, spec)?;
    let runner = score_batch.map(|f| PyRunner {
        f,
        error: Mutex::new(None),
    });
    let res = py.detach(|| {
        search::tune_with(
            &v,
            &spec,
            &|_| {},
            runner.as_ref().map(|r| r as &dyn DrawRunner),
        )
    });
    let res = match res {
        Ok(r) => r,
        Err(e) => {
            let kept = runner.and_then(|r| r.error.into_inner().unwrap_or_else(|p| p.into_inner()));
            return Err(kept.unwrap_or_else(|| exp_err(e)));
        }
    };
    let out = PyDict::new(py);
    let gains = |g: &[(String, f64)]| g.iter().cloned().collect::<BTreeMap<String, f64>>();
    out.set_item("best", gains(&res.best))?;
    let start: Vec<(String, f64)> = res.dims.iter().map(|d| (d.name.clone(), d.start)).collect();
    out.set_item("start", gains(&start))?;
    let base = v.case(spec.case).map_err(exp_err)?;
    let tuned = search::with_gains(base, &res.best, &spec.ties, String::new());
    out.set_item("case", tuned.gains.clone())?;
    out.set_item("best_score", score_dict(py, &res.best_score)?)?;
    out.set_item("start_score", score_dict(py, &res.start_score)?)?;
    out.set_item("evals", res.evals)?;
    out.set_item("runs", res.runs)?;
    out.set_item(
        "history",
        res.history
            .iter()
            .map(|h| (h.evals, h.best))
            .collect::<Vec<_>>(),
    )?;
    match &res.robust {
        Some(r) => {
            let d = PyDict::new(py);
            d.set_item("best", robust_dict(py, &r.best)?)?;
            d.set_item("start", robust_dict(py, &r.start)?)?;
            d.set_item("sims", r.sims)?;
            d.set_item("abandoned", r.abandoned)?;
            d.set_item("output_dt", r.output_dt)?;
            d.set_item("max_steps", r.max_steps)?;
            out.set_item("robust", d)?;
        }
        None => out.set_item("robust", py.None())?,
    }
    Ok(out)
}

/// The draws `start..stop` of a robust search's candidate (`gains`: the case's whole gain
/// table), as the search would run them here: what an executor's worker computes.
#[pyfunction]
#[pyo3(signature = (scenario, spec, gains, start, stop, actuator=None))]
pub fn robust_draws(
    py: Python<'_>,
    scenario: &str,
    spec: &Bound<'_, PyDict>,
    gains: BTreeMap<String, f64>,
    start: usize,
    stop: usize,
    actuator: Option<&str>,
) -> PyResult<Vec<DrawRow>> {
    let v = py.detach(|| prepared(scenario, actuator))?;
    let spec = spec_of(&v, spec)?;
    let Some(robust) = spec.robust.as_ref() else {
        return Err(TuneError::new_err(
            "tune: robust_draws needs a robust spec (robust = the spread)",
        ));
    };
    py.detach(|| {
        let eval = RobustEval::new(&v, robust, spec.seed, spec.max_steps).map_err(exp_err)?;
        let mut case = v.case(spec.case).map_err(exp_err)?.clone();
        case.label = String::new();
        case.gains = gains;
        let got = eval
            .run_draws(&spec.objective, &case, start..stop)
            .map_err(exp_err)?;
        Ok(got.iter().map(row).collect())
    })
}
