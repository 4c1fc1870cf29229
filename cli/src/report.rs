//! `report.md` of `idapbc reproduce`: the predictions of (21) and Remark 6 beside the simulated
//! values, the metric tables of the paper (NMAE, NRMSE as plain fractions), the residual
//! oscillation amplitudes, the actuator comparison of EXP, and the figures by relative path.
//!
//! Deterministic: the same runs give the same bytes (no dates, no timings).

use std::fmt::Write as _;

use plant::ControlMode;

use crate::simulate_cmd::{fmt, fmt_num, CaseSummary, Num, Summary, Variant};

fn signal_name(s: &str) -> &str {
    match s {
        "theta" => "θ",
        "zeta" => "ζ",
        other => other,
    }
}

fn cell(n: Option<&Num>) -> String {
    n.map(fmt_num).unwrap_or_else(|| "—".into())
}

/// `|` in labels would break a table row.
fn esc(s: &str) -> String {
    s.replace('|', "\\|")
}

fn row(o: &mut String, cells: &[String]) {
    let _ = writeln!(o, "| {} |", cells.join(" | "));
}

fn header(o: &mut String, cells: &[&str]) {
    let _ = writeln!(o, "| {} |", cells.join(" | "));
    let _ = writeln!(
        o,
        "|{}|",
        cells.iter().map(|_| "---").collect::<Vec<_>>().join("|")
    );
}

fn uses_mean(s: &Summary) -> bool {
    s.actuator != "ideal"
}

/// Which value a prediction is compared with: the final one, or for a non-ideal actuator (which
/// keeps oscillating) the mean over the steady-state window.
fn simulated(s: &Summary, c: &CaseSummary, sig: &str) -> Option<f64> {
    if uses_mean(s) {
        c.steady_state.get(sig).and_then(Num::value)
    } else {
        Some(match sig {
            "x" => c.finals.x,
            "theta" => c.finals.theta,
            "zeta" => c.finals.zeta,
            "u1" => c.finals.u1,
            _ => return None,
        })
    }
}

fn opt(v: Option<f64>) -> String {
    v.map(fmt).unwrap_or_else(|| "—".into())
}

fn predictions(o: &mut String, summaries: &[Summary]) {
    let _ = writeln!(o, "## Predictions of (21) and Remark 6\n");
    let _ = writeln!(
        o,
        "Predicted by the generated code's `predictions` function (from the design script): with a \
         constant matched disturbance d, plain IDA-PBC settles at x* = 2 g_d(0) d/(P k), θ* = 0 (21); \
         iIDA-PBC returns to x = θ = 0 with ζ* = d/(c1 c3) (Remark 6); in every case u1 → u* = g_d(0) d. \
         A voltage offset v_d is d = −(kt/R) v_d. The simulated value is the one at t = T with an ideal \
         actuator, and the mean over the scenario's steady-state window with the rig's (it keeps \
         oscillating).\n"
    );
    let mut any = false;
    for s in summaries {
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
        header(
            o,
            &[
                "case",
                "label",
                "d",
                "x* [m]",
                "x [m]",
                "θ [rad]",
                "ζ* [m/s]",
                "ζ [m/s]",
                "u* [m/s²]",
                "u1 [m/s²]",
            ],
        );
        for c in &s.cases {
            let Some(p) = &c.predictions else { continue };
            row(
                o,
                &[
                    c.case.to_string(),
                    esc(&c.label),
                    fmt(p.d),
                    fmt(p.x),
                    opt(simulated(s, c, "x")),
                    opt(simulated(s, c, "theta")),
                    opt(p.zeta),
                    opt(simulated(s, c, "zeta")),
                    fmt(p.u1),
                    opt(simulated(s, c, "u1")),
                ],
            );
        }
        let _ = writeln!(o);
    }
    if !any {
        let _ = writeln!(o, "No scenario has a constant disturbance.\n");
    }
}

fn metrics_table(o: &mut String, s: &Summary) {
    let signals: Vec<String> = {
        let mut v: Vec<String> = Vec::new();
        for c in &s.cases {
            for m in &c.metrics {
                if !v.contains(&m.signal) {
                    v.push(m.signal.clone());
                }
            }
        }
        v
    };
    let mut cols: Vec<String> = vec!["case".into(), "label".into(), "reference".into()];
    for sig in &signals {
        cols.push(format!("NMAE {}", signal_name(sig)));
        cols.push(format!("NRMSE {}", signal_name(sig)));
    }
    let after = s
        .cases
        .iter()
        .any(|c| c.settling_after_disturbance.is_some());
    for c in ["t_s x [s]", "t_s θ [s]"] {
        cols.push(c.into());
    }
    if after {
        cols.push("t_s,d x [s]".into());
        cols.push("t_s,d θ [s]".into());
    }
    for c in ["overshoot x [m]", "max \\|v\\| [V]"] {
        cols.push(c.into());
    }
    let refs: Vec<&str> = cols.iter().map(String::as_str).collect();
    header(o, &refs);
    // With partners (CS3), the table is of the compared runs; the partners' own are in summary.json.
    let paired = s.cases.iter().any(|c| {
        c.metrics
            .first()
            .is_some_and(|m| m.reference != "set point 0")
    });
    for c in &s.cases {
        if paired
            && c.metrics
                .first()
                .is_some_and(|m| m.reference == "set point 0")
        {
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
        cells.push(cell(c.settling_time.get("x")));
        cells.push(cell(c.settling_time.get("theta")));
        if after {
            let a = c.settling_after_disturbance.as_ref();
            cells.push(cell(a.and_then(|a| a.get("x"))));
            cells.push(cell(a.and_then(|a| a.get("theta"))));
        }
        cells.push(cell(c.overshoot.get("x").map(|o| &o.absolute)));
        cells.push(fmt(c.max_abs_v));
        row(o, &cells);
    }
    let _ = writeln!(o);
}

fn amplitude_table(o: &mut String, s: &Summary, window: f64) {
    let _ = writeln!(
        o,
        "Residual oscillation amplitude, (max − min)/2 over the last {} s:\n",
        fmt(window)
    );
    header(
        o,
        &[
            "case",
            "label",
            "c1",
            "c2",
            "c3",
            "x [m]",
            "θ [rad]",
            "ζ [m/s]",
            "u1 [m/s²]",
        ],
    );
    for c in &s.cases {
        let a = c.oscillation_amplitude.as_ref();
        let g = |k: &str| c.gains.get(k).copied().map(fmt).unwrap_or_default();
        row(
            o,
            &[
                c.case.to_string(),
                esc(&c.label),
                g("c1"),
                g("c2"),
                g("c3"),
                cell(a.and_then(|a| a.get("x"))),
                cell(a.and_then(|a| a.get("theta"))),
                cell(a.and_then(|a| a.get("zeta"))),
                cell(a.and_then(|a| a.get("u1"))),
            ],
        );
    }
    let _ = writeln!(o);
}

/// Variants of one scenario file with different actuators, side by side (EXP).
fn actuator_comparison(o: &mut String, group: &[(&Variant, &Summary)]) {
    let base = &group[0].0.scenario;
    let _ = writeln!(o, "## {}: ideal and rig actuator\n", base.name);
    let w = base.metrics.steady_state_window;
    let _ = writeln!(
        o,
        "The same cases with each actuator. x̄, θ̄: mean over the last {} s; amplitude: (max − min)/2 \
         over the last {} s (— when the scenario sets no window).\n",
        fmt(w),
        base.metrics.oscillation_window.map(fmt).unwrap_or_else(|| "—".into())
    );
    header(
        o,
        &[
            "case",
            "label",
            "actuator",
            "x̄ [m]",
            "θ̄ [rad]",
            "x* [m]",
            "amplitude x [m]",
            "amplitude θ [rad]",
            "max \\|v\\| [V]",
            "max \\|v_motor\\| [V]",
        ],
    );
    for c in &base.cases {
        for (_, s) in group {
            let Some(cs) = s.cases.iter().find(|k| k.case == c.number) else {
                continue;
            };
            let a = cs.oscillation_amplitude.as_ref();
            row(
                o,
                &[
                    c.number.to_string(),
                    esc(&c.label),
                    s.actuator.clone(),
                    cell(cs.steady_state.get("x")),
                    cell(cs.steady_state.get("theta")),
                    opt(cs.predictions.as_ref().map(|p| p.x)),
                    cell(a.and_then(|a| a.get("x"))),
                    cell(a.and_then(|a| a.get("theta"))),
                    fmt(cs.max_abs_v),
                    fmt(cs.max_abs_v_motor),
                ],
            );
        }
    }
    let _ = writeln!(o);
}

/// The whole report; figures are at `figures/<variant>.svg`, CSVs beside the report.
pub fn render(plan: &[Variant], summaries: &[Summary]) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "# The paper's case studies, reproduced\n");
    let _ = writeln!(
        o,
        "Made by `idapbc reproduce`. The controller is the generated iIDA-PBC (IDA-PBC when \
         c1 = c2 = c3 = 0) of `controller/model/uips.json`, running on the scenario's own plant \
         parameters; the plant is the independent model (9) of the `plant` crate. Each case's \
         trajectory is in `<scenario>-case<N>.csv` beside this file (a row every output step, \
         0 to T inclusive), every number below is also in `summary.json`. NMAE and NRMSE are plain \
         fractions, normalised by the range of the signal under test (spec section 5). Settling \
         time t_s: of the initial transient (up to the disturbance onset, if any), into a band of \
         the scenario's `settling_band` times the largest deviation around the steady state before \
         the onset; t_s,d: the same for the response to the disturbance, counted from its onset \
         (— when not settled). Overshoot: of the initial transient, past that steady state.\n"
    );
    let _ = writeln!(
        o,
        "Not printed in the paper, so assumed (spec section 5): CS4's c3 list {{0.1, 1, 10}}; \
         EXP's K_v = K̂_v = 25 and c2 = 0.2, its 1 kHz sampled control, and the rig parameters other \
         than M, J, kt, R (the simulation values).\n"
    );
    let _ = writeln!(
        o,
        "| scenario | description | actuator | control | T [s] | cases |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|---|");
    for (v, s) in plan.iter().zip(summaries) {
        let _ = writeln!(
            o,
            "| [{}](#{}) | {} | {} | {} | {} | {} |",
            v.name,
            v.name,
            esc(&v.description),
            s.actuator,
            s.control,
            fmt(s.duration),
            s.cases.len()
        );
    }
    let _ = writeln!(o);
    predictions(&mut o, summaries);

    let mut done_groups: Vec<&str> = Vec::new();
    for (i, (v, s)) in plan.iter().zip(summaries).enumerate() {
        let _ = writeln!(
            o,
            "<a id=\"{}\"></a>\n\n## {}: {}\n",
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
        let _ = writeln!(o, "![{} trajectories](figures/{}.svg)\n", v.name, v.name);
        let partner = s.cases.iter().any(|c| {
            c.metrics
                .first()
                .is_some_and(|m| m.reference != "set point 0")
        });
        if partner {
            let _ = writeln!(
                o,
                "Metrics of each run against its partner (`compare_to`; same colour, dashed in the figure):\n"
            );
        } else {
            let _ = writeln!(o, "Metrics of x and θ against the set point 0:\n");
        }
        metrics_table(&mut o, s);
        if let Some(w) = v.scenario.metrics.oscillation_window {
            amplitude_table(&mut o, s, w);
        }
        // After the last variant of a scenario file run with several actuators: the comparison.
        let base = v.scenario.name.as_str();
        let group: Vec<(&Variant, &Summary)> = plan
            .iter()
            .zip(summaries)
            .filter(|(w, _)| w.scenario.name == base)
            .collect();
        let last_of_group = plan.iter().skip(i + 1).all(|w| w.scenario.name != base);
        if group.len() > 1 && last_of_group && !done_groups.contains(&base) {
            done_groups.push(base);
            actuator_comparison(&mut o, &group);
        }
    }
    o
}
