//! The outputs of `idapbc simulate`: the table of a summary, and the summary as JSON.

use std::fmt::Write as _;

use idapbc_experiment::summary::{fmt, fmt_metric, SignalMetrics, Summary, SET_POINT};
use idapbc_experiment::{Num, Prepared};

use crate::text::symbol;
use crate::{Error, Result};

/// The human-readable table of a summary.
pub fn table(s: &Summary, v: &Prepared) -> String {
    let q = [v.system.state[0], v.system.state[1]];
    let unit = |n: &str| v.system.unit(n).to_string();
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{}: {} ({} actuator, {} control, {} s)",
        s.scenario, s.description, s.actuator, s.control, s.duration
    );
    let mut head = vec!["case".to_string(), "label".into()];
    for n in q {
        head.push(format!("{}(T) {}", symbol(n), unit(n)));
    }
    head.extend(["ζ(T)".into(), "u1(T)".into()]);
    for n in q {
        head.push(format!("NMAE {}", symbol(n)));
        head.push(format!("NRMSE {}", symbol(n)));
    }
    head.extend([format!("ts {} s", symbol(q[0])), "max|v| V".into()]);
    let row = |cells: &[String]| {
        let mut line = format!("{:>4}  {:<36}", cells[0], cells[1]);
        for c in &cells[2..] {
            let _ = write!(line, " {c:>10}");
        }
        line
    };
    let _ = writeln!(o, "{}", row(&head));
    for c in &s.cases {
        let metric = |sig: &str, f: fn(&SignalMetrics) -> &Num| {
            c.metrics
                .iter()
                .find(|m| m.signal == sig)
                .map(|m| fmt_metric(f(m)))
                .unwrap_or_else(|| "—".into())
        };
        let fin = |n: &str| c.finals.get(n).copied().map(fmt).unwrap_or_default();
        let mut cells = vec![c.case.to_string(), c.label.chars().take(36).collect()];
        for n in q {
            cells.push(fin(n));
        }
        cells.extend([fin("zeta"), fin("u1")]);
        for n in q {
            cells.push(metric(n, |m| &m.nmae));
            cells.push(metric(n, |m| &m.nrmse));
        }
        cells.push(
            c.settling_time
                .get(q[0])
                .map(fmt_metric)
                .unwrap_or_default(),
        );
        cells.push(fmt(c.max_abs_v));
        let _ = writeln!(o, "{}", row(&cells));
    }
    let refs: Vec<String> = s
        .cases
        .iter()
        .filter_map(|c| {
            c.metrics
                .first()
                .filter(|m| m.reference != SET_POINT)
                .map(|m| format!("{} vs {}", c.case, m.reference))
        })
        .collect();
    if !refs.is_empty() {
        let _ = writeln!(o, "metrics against the partner run: {}", refs.join(", "));
    }
    for c in &s.cases {
        if let Some(p) = &c.predictions {
            let zeta = match p.zeta {
                Some(z) => format!(
                    ", ζ* {} (ζ(T) {})",
                    fmt(z),
                    fmt(c.finals.get("zeta").copied().unwrap_or(f64::NAN))
                ),
                None => String::new(),
            };
            let qs: Vec<String> =
                p.q.0
                    .iter()
                    .map(|(n, x)| {
                        format!(
                            "{}* {} ({}(T) {})",
                            symbol(n),
                            fmt(*x),
                            symbol(n),
                            fmt(c.finals.get(n).copied().unwrap_or(f64::NAN))
                        )
                    })
                    .collect();
            let _ = writeln!(
                o,
                "case {}: predicted (d = {}) {}{zeta}, u* {} (u1(T) {}), v* {} (v(T) {})",
                c.case,
                fmt(p.d),
                qs.join(", "),
                fmt(p.u1),
                fmt(c.finals.get("u1").copied().unwrap_or(f64::NAN)),
                fmt(p.v),
                fmt(c.finals.get("v").copied().unwrap_or(f64::NAN)),
            );
        }
    }
    o
}

/// The summary as JSON (as `reproduce`'s `summary.json` holds it).
pub fn json(s: &Summary) -> Result<String> {
    serde_json::to_string_pretty(s).map_err(|source| Error::Json {
        what: "the summary",
        source,
    })
}
