//! Scenarios the tools write for `idapbc simulate` to replay: a tune's (the tuned gains beside
//! the baseline, [`tuned_scenario`]) and a Monte Carlo run's (the case on that run's plant,
//! [`replay_scenario`]), and their TOML ([`to_toml`]).

use crate::error::{Error, Result};
use crate::montecarlo::McRun;
use crate::run::Prepared;
use crate::scenario::{ActuatorSpec, Case, Scenario};

/// The tuned scenario: `cases` in order, renumbered 1, 2, … (the tuned gains first, then the
/// baseline and the cases compared against), on the named actuator preset if one replaced
/// the scenario's.
pub fn tuned_scenario(
    v: &Prepared,
    actuator: Option<&str>,
    cases: &[Case],
    notes: String,
) -> Scenario {
    let mut sc = v.scenario.clone();
    sc.name = format!("{}-tuned", v.scenario.name);
    sc.description = format!("{}, tuned by idapbc tune", v.scenario.description);
    sc.notes = notes;
    if let Some(a) = actuator {
        sc.actuator = ActuatorSpec {
            preset: Some(a.to_string()),
            v_max: None,
            v_dz: None,
        };
    }
    sc.reproduce.actuators.clear();
    sc.cases = renumbered(cases);
    sc
}

/// `cases` in order, numbered 1, 2, … and compared to nothing: the cases of a scenario
/// written from cases of another.
pub fn renumbered(cases: &[Case]) -> Vec<Case> {
    cases
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut c = c.clone();
            c.number = i as u32 + 1;
            c.compare_to = None;
            c
        })
        .collect()
}

/// The scenario that replays a Monte Carlo run: the case alone, on that run's plant.
pub fn replay_scenario(v: &Prepared, case: &Case, run: &McRun, notes: String) -> Scenario {
    let mut sc = v.scenario.clone();
    sc.name = format!("{}-mc{}", v.scenario.name, run.index);
    sc.description = format!(
        "{}, case {} on Monte Carlo run {}'s plant",
        v.scenario.description, case.number, run.index
    );
    sc.notes = notes;
    sc.plant = crate::draws::perturbed_spec(v, &run.params);
    // The controller keeps the nominal model.
    if sc.controller.model.is_none() {
        sc.controller.model = Some(v.scenario.plant.clone());
    }
    sc.reproduce.actuators.clear();
    let mut c = case.clone();
    c.number = 1;
    c.compare_to = None;
    sc.cases = vec![c];
    sc
}

/// A scenario file's text: the `header` comment line, then the scenario as TOML, checked to
/// parse back (`what` names the scenario in an error).
pub fn to_toml(sc: &Scenario, header: &str, what: &'static str) -> Result<String> {
    let text = toml::to_string(sc).map_err(|cause| Error::ScenarioToml { what, cause })?;
    let text = format!("{header}\n{text}");
    Scenario::from_toml_str(&text).map_err(|cause| Error::ScenarioRoundTrip {
        what,
        cause: Box::new(cause),
    })?;
    Ok(text)
}
