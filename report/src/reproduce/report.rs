//! `report.md` of `idapbc reproduce`, for every system: the predicted equilibria (the model
//! file's `predictions`: the system's closed form for plain IDA-PBC, Remark 6 for iIDA-PBC)
//! beside the simulated values, the metric tables of the paper (NMAE, NRMSE as plain
//! fractions), settling, overshoot, the residual oscillation amplitudes, the comparison of a
//! scenario run with several actuators, the figures by relative path, and each system's
//! certificate summary (`idapbc verify --certify`).
//!
//! Deterministic: the same runs give the same bytes (no dates, no timings).

use std::fmt::Write as _;

use idapbc_experiment::summary::{fmt, fmt_metric, CaseSummary, Num, Summary, SET_POINT};
use idapbc_experiment::{ControlMode, Prepared, System};
use idapbc_verify::certify::{Certificate, Damping, Law, Status};

use crate::text::{esc, header, row, symbol, unit};

fn cell(n: Option<&Num>) -> String {
    n.map(fmt_metric).unwrap_or_else(|| "—".into())
}

fn uses_mean(s: &Summary) -> bool {
    s.actuator != "ideal"
}

/// `name [unit]` for a table header.
fn with_unit(system: &System, name: &str, shown: &str) -> String {
    format!("{shown} [{}]", unit(system.unit(name)))
}

/// Which value a prediction is compared with: the final one, or for a non-ideal actuator (which
/// keeps oscillating) the mean over the steady-state window.
fn simulated(s: &Summary, c: &CaseSummary, sig: &str) -> Option<f64> {
    if uses_mean(s) {
        c.steady_state.get(sig).and_then(Num::value)
    } else {
        c.finals.get(sig).copied()
    }
}

fn opt(v: Option<f64>) -> String {
    v.map(fmt).unwrap_or_else(|| "—".into())
}

fn predictions(o: &mut String, system: &System, group: &[(&Prepared, &Summary)]) {
    let q = [system.state[0], system.state[1]];
    let _ = writeln!(o, "### Predicted and simulated equilibria\n");
    let _ = writeln!(
        o,
        "Predicted by the model file's `predictions` function (from the design script): with a \
         constant matched disturbance d, plain IDA-PBC settles at the system's shifted \
         equilibrium, iIDA-PBC returns to q* with ζ* = d/(c1 c3) (Remark 6); in every case \
         u1 → u* = g_d(q*) d and the voltage → v*. A voltage offset v_d is d = −k v_d. The \
         simulated value is the one at t = T with an ideal actuator, and the mean over the \
         scenario's steady-state window otherwise (it keeps oscillating).\n"
    );
    let mut any = false;
    for (_, s) in group {
        if s.cases.iter().all(|c| c.predictions.is_none()) {
            continue;
        }
        any = true;
        let w = s
            .cases
            .first()
            .map(|c| c.steady_state_window)
            .unwrap_or(0.0);
        let at = if uses_mean(s) {
            format!("mean of the last {} s", fmt(w))
        } else {
            format!("at T = {} s", fmt(s.duration))
        };
        let _ = writeln!(
            o,
            "**{}** ({} actuator; simulated: {at})\n",
            s.scenario, s.actuator
        );
        let mut cols = vec!["case".to_string(), "label".into(), "d".into()];
        for n in q {
            cols.push(with_unit(system, n, &format!("{}*", symbol(n))));
            cols.push(with_unit(system, n, &symbol(n)));
        }
        cols.push(with_unit(system, "zeta", "ζ*"));
        cols.push(with_unit(system, "zeta", "ζ"));
        cols.push(with_unit(system, "u1", "u*"));
        cols.push(with_unit(system, "u1", "u1"));
        cols.push(with_unit(system, "v", "v*"));
        cols.push(with_unit(system, "v", "v"));
        header(o, &cols);
        for c in &s.cases {
            let Some(p) = &c.predictions else { continue };
            let mut cells = vec![c.case.to_string(), esc(&c.label), fmt(p.d)];
            for n in q {
                cells.push(opt(p.q.get(n).copied()));
                cells.push(opt(simulated(s, c, n)));
            }
            cells.push(opt(p.zeta));
            cells.push(opt(simulated(s, c, "zeta")));
            cells.push(fmt(p.u1));
            cells.push(opt(simulated(s, c, "u1")));
            cells.push(fmt(p.v));
            cells.push(opt(simulated(s, c, "v")));
            row(o, &cells);
        }
        let _ = writeln!(o);
    }
    if !any {
        let _ = writeln!(
            o,
            "No scenario of this system has a constant disturbance.\n"
        );
    }
}

fn metrics_table(o: &mut String, system: &System, s: &Summary) {
    let q = [system.state[0], system.state[1]];
    let mut signals: Vec<String> = Vec::new();
    for c in &s.cases {
        for m in &c.metrics {
            if !signals.contains(&m.signal) {
                signals.push(m.signal.clone());
            }
        }
    }
    let mut cols: Vec<String> = vec!["case".into(), "label".into(), "reference".into()];
    for sig in &signals {
        cols.push(format!("NMAE {}", symbol(sig)));
        cols.push(format!("NRMSE {}", symbol(sig)));
    }
    let after = s
        .cases
        .iter()
        .any(|c| c.settling_after_disturbance.is_some());
    for n in q {
        cols.push(format!("t_s {} [s]", symbol(n)));
    }
    if after {
        for n in q {
            cols.push(format!("t_s,d {} [s]", symbol(n)));
        }
    }
    cols.push(with_unit(
        system,
        q[0],
        &format!("overshoot {}", symbol(q[0])),
    ));
    cols.push(with_unit(system, "v", "max \\|v\\|"));
    header(o, &cols);
    // With partners (CS3), the table is of the compared runs; the partners' own are in summary.json.
    let paired = s
        .cases
        .iter()
        .any(|c| c.metrics.first().is_some_and(|m| m.reference != SET_POINT));
    for c in &s.cases {
        if paired && c.metrics.first().is_some_and(|m| m.reference == SET_POINT) {
            continue;
        }
        let reference = c
            .metrics
            .first()
            .map(|m| m.reference.clone())
            .unwrap_or_else(|| "—".into());
        let mut cells = vec![c.case.to_string(), esc(&c.label), reference];
        for sig in &signals {
            let m = c.metrics.iter().find(|m| &m.signal == sig);
            cells.push(cell(m.map(|m| &m.nmae)));
            cells.push(cell(m.map(|m| &m.nrmse)));
        }
        for n in q {
            cells.push(cell(c.settling_time.get(n)));
        }
        if after {
            let a = c.settling_after_disturbance.as_ref();
            for n in q {
                cells.push(cell(a.and_then(|a| a.get(n))));
            }
        }
        cells.push(cell(c.overshoot.get(q[0]).map(|o| &o.absolute)));
        cells.push(fmt(c.max_abs_v));
        row(o, &cells);
    }
    let _ = writeln!(o);
}

/// The plant's observables (`PlantModel::observables`, e.g. a wheeled robot's travel), when
/// it declares any: each at the predicted equilibrium and at T, its largest magnitude, and its
/// settling times as in the metrics table.
fn observables_table(o: &mut String, s: &Summary) {
    let Some(first) = s.cases.iter().find(|c| !c.observables.is_empty()) else {
        return;
    };
    let decl: Vec<(&str, &str, &str)> = first
        .observables
        .0
        .iter()
        .map(|(n, x)| (n.as_str(), x.unit.as_str(), x.doc.as_str()))
        .collect();
    let docs: Vec<String> = decl
        .iter()
        .map(|(n, _, doc)| format!("{}: {doc}", symbol(n)))
        .collect();
    let _ = writeln!(o, "The plant's observables ({}):\n", docs.join("; "));
    let predicted = s
        .cases
        .iter()
        .any(|c| c.observables.0.iter().any(|(_, x)| x.predicted.is_some()));
    let after = s.cases.iter().any(|c| {
        c.observables
            .0
            .iter()
            .any(|(_, x)| x.settling_after_disturbance.is_some())
    });
    let mut cols = vec!["case".to_string(), "label".into()];
    for (n, u, _) in &decl {
        let (n, u) = (symbol(n), unit(u));
        if predicted {
            cols.push(format!("{n}* [{u}]"));
        }
        cols.push(format!("{n}(T) [{u}]"));
        cols.push(format!("max \\|{n}\\| [{u}]"));
        cols.push(format!("t_s {n} [s]"));
        if after {
            cols.push(format!("t_s,d {n} [s]"));
        }
    }
    header(o, &cols);
    for c in &s.cases {
        let mut cells = vec![c.case.to_string(), esc(&c.label)];
        for (n, _, _) in &decl {
            let x = c.observables.get(n);
            if predicted {
                cells.push(opt(x.and_then(|x| x.predicted)));
            }
            cells.push(opt(x.map(|x| x.last)));
            cells.push(opt(x.map(|x| x.max_abs)));
            cells.push(cell(x.map(|x| &x.settling_time)));
            if after {
                cells.push(cell(x.and_then(|x| x.settling_after_disturbance.as_ref())));
            }
        }
        row(o, &cells);
    }
    let _ = writeln!(o);
}

fn amplitude_table(o: &mut String, system: &System, s: &Summary, window: f64) {
    let q = [system.state[0], system.state[1]];
    let _ = writeln!(
        o,
        "Residual oscillation amplitude, (max − min)/2 over the last {} s:\n",
        fmt(window)
    );
    let integral = system.integral_gains();
    let mut cols = vec!["case".to_string(), "label".into()];
    cols.extend(integral.iter().map(|g| g.to_string()));
    for n in q {
        cols.push(with_unit(system, n, &symbol(n)));
    }
    cols.push(with_unit(system, "zeta", "ζ"));
    cols.push(with_unit(system, "u1", "u1"));
    header(o, &cols);
    for c in &s.cases {
        let a = c.oscillation_amplitude.as_ref();
        let mut cells = vec![c.case.to_string(), esc(&c.label)];
        for g in &integral {
            cells.push(c.gains.get(g).copied().map(fmt).unwrap_or_default());
        }
        for n in [q[0], q[1], "zeta", "u1"] {
            cells.push(cell(a.and_then(|a| a.get(n))));
        }
        row(o, &cells);
    }
    let _ = writeln!(o);
}

/// A column's name and how a run fills it.
type Which<'a> = (&'a str, &'a dyn Fn(&Prepared, &Summary) -> String);

/// Runs of the same cases side by side, one row per case and run: the variants of one
/// scenario file with different actuators (EXP), or a scenario and the one it names in
/// `[reproduce] side_by_side` (EXP-COMPENSATED beside EXP). `which` names a run's column.
fn side_by_side(
    o: &mut String,
    system: &System,
    title: &str,
    which: Which,
    group: &[(&Prepared, &Summary)],
) {
    let q = [system.state[0], system.state[1]];
    let base = &group[0].0.scenario;
    let _ = writeln!(o, "### {title}\n");
    let w = base.metrics.steady_state_window;
    let _ = writeln!(
        o,
        "Means over the last {} s; amplitude: (max − min)/2 over the last {} s (— when the \
         scenario sets no window).\n",
        fmt(w),
        base.metrics
            .oscillation_window
            .map(fmt)
            .unwrap_or_else(|| "—".into())
    );
    let mut cols = vec!["case".to_string(), "label".into(), which.0.into()];
    for n in q {
        cols.push(with_unit(system, n, &format!("mean {}", symbol(n))));
    }
    cols.push(with_unit(system, q[0], &format!("{}*", symbol(q[0]))));
    for n in q {
        cols.push(with_unit(system, n, &format!("amplitude {}", symbol(n))));
    }
    cols.push(with_unit(system, "v", "max \\|v\\|"));
    cols.push(with_unit(system, "v", "max \\|v_motor\\|"));
    header(o, &cols);
    for c in &base.cases {
        for (v, s) in group {
            let Some(cs) = s.cases.iter().find(|k| k.case == c.number) else {
                continue;
            };
            let a = cs.oscillation_amplitude.as_ref();
            let mut cells = vec![c.number.to_string(), esc(&cs.label), which.1(v, s)];
            for n in q {
                cells.push(cell(cs.steady_state.get(n)));
            }
            cells.push(opt(cs
                .predictions
                .as_ref()
                .and_then(|p| p.q.get(q[0]).copied())));
            for n in q {
                cells.push(cell(a.and_then(|a| a.get(n))));
            }
            cells.push(fmt(cs.max_abs_v));
            cells.push(fmt(cs.max_abs_v_motor));
            row(o, &cells);
        }
    }
    let _ = writeln!(o);
}

fn variant_section(o: &mut String, system: &System, v: &Prepared, s: &Summary) {
    let _ = writeln!(
        o,
        "<a id=\"{}\"></a>\n\n### {}: {}\n",
        v.name, v.name, v.description
    );
    let control = match v.config.mode {
        ControlMode::Continuous => {
            "continuous control (the law inside the ODE right-hand side)".to_string()
        }
        ControlMode::Sampled { fs } => {
            format!("sampled control at {} Hz (zero-order hold)", fmt(fs))
        }
    };
    let _ = writeln!(
        o,
        "{} actuator, {control}, {} s.\n",
        s.actuator,
        fmt(s.duration)
    );
    if !v.scenario.notes.trim().is_empty() {
        let _ = writeln!(o, "{}\n", v.scenario.notes.trim());
    }
    let _ = writeln!(o, "![{} trajectories](figures/{}.svg)\n", v.name, v.name);
    let partner = s
        .cases
        .iter()
        .any(|c| c.metrics.first().is_some_and(|m| m.reference != SET_POINT));
    let q: Vec<String> = system.state[..2].iter().map(|n| symbol(n)).collect();
    if partner {
        let _ = writeln!(
            o,
            "Metrics of each run against its partner (`compare_to`; same colour, dashed in the figure):\n"
        );
    } else {
        let _ = writeln!(
            o,
            "Metrics of {} against the set point q*:\n",
            q.join(" and ")
        );
    }
    metrics_table(o, system, s);
    observables_table(o, s);
    if let Some(w) = v.scenario.metrics.oscillation_window {
        amplitude_table(o, system, s, w);
    }
}

/// The whole report; figures are at `figures/<variant>.svg`, CSVs beside the report.
/// The certificates' section: per system and damping, each check's status and margin, and the
/// region of attraction. No seconds: the report is deterministic.
/// `files`: the plan has a model file's system (its full run names the file).
fn certificates(o: &mut String, certs: &[Certificate], residual_boxes: u64, files: bool) {
    let file = if files {
        "<the model file>"
    } else {
        "controller/model/<system>.json"
    };
    if certs.is_empty() {
        return;
    }
    let _ = writeln!(
        o,
        "## Certificates over the whole domain
"
    );
    let _ = writeln!(
        o,
        "Made by `idapbc verify --certify` (docs/certificate.md in the repository) on each \
         system's model file with its default parameters: each condition is proved over the whole \
         domain box, refuted with a witness, or unknown within the limits (the residuals' bounds \
         here at {residual_boxes} boxes each; the full runs are `idapbc verify --model \
         {file} --certify [--law iida]`). Each system has two: plain \
         IDA-PBC, and the integral law at the model's default gains by Proposition 2 (`--law \
         iida`: the mismatch bound λ, the condition on c1/c2, and a sublevel set of \
         L = H_d + ½ c3 ε̃²). Where the model's own friction makes the energy's decrease fail, \
         the frictionless plant's certificate (`--damping none`) follows.\n"
    );
    for c in certs {
        let _ = writeln!(
            o,
            "### `{}`, {}, {}\n",
            c.model,
            match c.law {
                Law::Ida => "plain IDA-PBC",
                Law::Iida => "iIDA-PBC (Proposition 2)",
            },
            match c.damping {
                Damping::Model => "damping as in the model".to_string(),
                Damping::None => format!("damping none ({} = 0)", c.zeroed_parameters.join(", ")),
            }
        );
        header(
            o,
            &[
                "check".into(),
                "status".into(),
                "margin".into(),
                "boxes".into(),
            ],
        );
        for k in &c.checks {
            row(
                o,
                &[
                    format!("`{}`", k.name),
                    match k.status {
                        Status::Proved => "proved".into(),
                        Status::Refuted => "**refuted**".into(),
                        Status::Unknown => "unknown".into(),
                    },
                    k.margin.map_or("—".into(), |m| format!("{m:.4e}")),
                    k.boxes.to_string(),
                ],
            );
        }
        let _ = writeln!(o);
        for k in c.checks.iter().filter(|k| k.status == Status::Refuted) {
            let _ = writeln!(o, "- `{}`: {}", k.name, esc(&k.message));
        }
        match (c.roa_level, &c.rest_bound, &c.roa) {
            (Some(level), rest, Some(roa)) => {
                let _ = writeln!(
                    o,
                    "- Region of attraction: `{} < {level:.6e}`{} (`V_d(q*)` = {:.6e}){}. Convergence: {}. Matching: {}.",
                    if roa.lyapunov == "H_d" { "H_d" } else { "L" },
                    if roa.lyapunov == "H_d" { String::new() } else { format!(" with {}", roa.lyapunov) },
                    roa.v_d_star[1],
                    rest.as_ref().map_or(String::new(), |r| format!(
                        "; from rest, every `|{} − {}*| ≤ {:.4}` is inside",
                        r.input, r.input, r.value
                    )),
                    roa.convergence,
                    roa.matching
                );
            }
            _ => {
                let why = c
                    .check("critical_points")
                    .map(|k| k.message.trim_start_matches("not computed: ").to_string())
                    .unwrap_or_default();
                let _ = writeln!(o, "- Region of attraction: not certified ({why}).");
            }
        }
        if let Some(f) = &c.friction {
            let _ = writeln!(o, "- Friction: {}.", esc(&f.message));
        }
        for k in c.checks.iter().filter(|k| {
            k.name == "mismatch_bound"
                || (k.name == "iida_condition" && k.status != Status::Refuted)
        }) {
            let _ = writeln!(o, "- `{}`: {}", k.name, esc(&k.message));
        }
        let _ = writeln!(o);
    }
}

/// The whole report; `certs` are the systems' certificates (their residual bounds at
/// `residual_boxes` boxes), in the report's order.
pub fn render(
    plan: &[Prepared],
    summaries: &[Summary],
    certs: &[Certificate],
    residual_boxes: u64,
) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "# The case studies, reproduced\n");
    // A plan of the shipped systems only keeps the text it has always had.
    let files = plan.iter().any(|v| v.system.file().is_some());
    let (law, plant) = if files {
        (
            "the system's model file (`controller/model/<system>.json` for a shipped \
             system, the file a scenario's `model =` names otherwise)",
            "the independent, hand-written model of the `plant` crate for a shipped system, and \
             the model file's own `plant` function for a model file's",
        )
    } else {
        (
            "`controller/model/<system>.json`",
            "the independent, hand-written model of the `plant` crate",
        )
    };
    let _ = writeln!(
        o,
        "Made by `idapbc reproduce`. In every run the controller is the generated iIDA-PBC \
         (IDA-PBC when its integral gains are 0) of {law}, on its \
         nominal parameters (the scenario's plant parameters and the case's gains); the plant is \
         {plant}. Each case's trajectory is in \
         `<scenario>-case<N>.csv` beside this file, every number below is also in \
         `summary.json`. NMAE and NRMSE are plain fractions, normalised by the range of the \
         signal under test. Settling time t_s: of the initial transient (up to the disturbance \
         onset, if any), into a band of the scenario's `settling_band` times the largest \
         deviation around the steady state before the onset; t_s,d: the same for the response \
         to the disturbance, counted from its onset (— when not settled). Overshoot: of the \
         initial transient, past that steady state.\n"
    );
    let _ = writeln!(
        o,
        "| scenario | system | description | actuator | control | T [s] | cases |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|---|---|");
    for (v, s) in plan.iter().zip(summaries) {
        let _ = writeln!(
            o,
            "| [{}](#{}) | {} | {} | {} | {} | {} | {} |",
            v.name,
            v.name,
            v.system.name,
            esc(&v.description),
            s.actuator,
            s.control,
            fmt(s.duration),
            s.cases.len()
        );
    }
    let _ = writeln!(o);
    let mut systems: Vec<&'static System> = Vec::new();
    for v in plan {
        if !systems.iter().any(|s| std::ptr::eq(*s, v.system)) {
            systems.push(v.system);
        }
    }
    for system in systems {
        let group: Vec<(&Prepared, &Summary)> = plan
            .iter()
            .zip(summaries)
            .filter(|(v, _)| std::ptr::eq(v.system, system))
            .collect();
        let spec = system.meta().spec.clone().unwrap_or_default();
        let _ = writeln!(o, "## System `{}` ({spec})\n", system.name);
        predictions(&mut o, system, &group);
        let mut done: Vec<&str> = Vec::new();
        for (i, (v, s)) in group.iter().enumerate() {
            variant_section(&mut o, system, v, s);
            // After the last variant of a scenario file run with several actuators: the comparison.
            let base = v.scenario.name.as_str();
            let same: Vec<(&Prepared, &Summary)> = group
                .iter()
                .filter(|(w, _)| w.scenario.name == base)
                .copied()
                .collect();
            let last = group
                .iter()
                .skip(i + 1)
                .all(|(w, _)| w.scenario.name != base);
            if same.len() > 1 && last && !done.contains(&base) {
                done.push(base);
                side_by_side(
                    &mut o,
                    system,
                    &format!("{base}: the actuators side by side"),
                    ("actuator", &|_, s| s.actuator.clone()),
                    &same,
                );
            }
            if let Some(other) = &v.scenario.reproduce.side_by_side {
                if let Some(partner) = group.iter().find(|(w, _)| &w.name == other) {
                    let _ = writeln!(
                        o,
                        "![{other} trajectories](figures/{other}.svg)\n\n![{} trajectories](figures/{}.svg)\n",
                        v.name, v.name
                    );
                    side_by_side(
                        &mut o,
                        system,
                        &format!("{}: side by side with {other}", v.name),
                        ("scenario", &|w, _| w.name.clone()),
                        &[*partner, (*v, *s)],
                    );
                }
            }
        }
    }
    certificates(&mut o, certs, residual_boxes, files);
    o
}
