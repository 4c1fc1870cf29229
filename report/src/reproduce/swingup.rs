//! `reproduce`'s swing-up section (docs/math/swingup.md), written from what
//! `idapbc_experiment::reproduce::swingups` ran: each shipped swing-up scenario's runs from
//! hanging (its CSV with the `mode` column, its figure), the swing-up metrics, and the real
//! loop's certificate each run handed over into (`certificates/<system>-real-loop.json`, with
//! its seconds; the markdown has no timings, so that it stays deterministic).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use idapbc_experiment::reproduce::SwingUps;
use idapbc_experiment::summary::fmt;
use idapbc_experiment::swingup;
use idapbc_experiment::{System, SYSTEMS};

use crate::figures::{self, Line};
use crate::text::{esc, symbol, unit};
use crate::{create_dir, write_csv, write_file, Error, Result};

/// What the section wrote.
#[derive(Debug, Default)]
pub struct Output {
    pub markdown: String,
    pub figures: Vec<PathBuf>,
    pub csvs: Vec<PathBuf>,
    pub certificates: Vec<PathBuf>,
}

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map(|x| format!("{} {unit}", fmt(x)).trim_end().to_string())
        .unwrap_or_else(|| "—".into())
}

/// The panels of a swing-up figure: the two coordinates, the voltage and the mode.
fn panels(system: &System) -> Vec<(String, String)> {
    let mut p: Vec<(String, String)> = system.state[..2]
        .iter()
        .map(|q| {
            (
                q.to_string(),
                format!("{} [{}]", symbol(q), unit(system.unit(q))),
            )
        })
        .collect();
    p.push((
        "v".into(),
        format!("v (commanded) [{}]", unit(system.unit("v"))),
    ));
    p.push((
        idapbc_experiment::trajectory::MODE.into(),
        "mode (0: swing-up, 1: iIDA-PBC)".into(),
    ));
    p
}

/// Writes the section into `out`.
pub fn write(out: &Path, csv_every: usize, ran: &SwingUps) -> Result<Output> {
    let mut o = Output::default();
    let md = &mut o.markdown;
    let _ = writeln!(
        md,
        "## From hanging to balanced\n\n\
         Each run starts hanging at rest with a small offset, under the model file's energy \
         swing-up (`swingup`, docs/math/swingup.md (S1)-(S4)); the supervisor hands the loop over \
         to the case's iIDA-PBC when the measured state, with ζ = ζ*, enters the region that \
         `idapbc verify --certify --loop real` proved for the loop with the plant's friction, the \
         integral state and the supply (below), and at no other time; leaving the region after \
         that is an error of the run. The guarded angle is logged wrapped into (−π, π]; the CSVs' \
         `mode` column is 0 under the swing-up, 1 under iIDA-PBC. Settled: the first time from \
         which the guarded angle stays within the scenario's `settling_band` × π of the upright \
         with the law in the loop. Travel: the actuated coordinate's largest excursion from its \
         start.\n"
    );
    let _ = writeln!(
        md,
        "| scenario | case | hand-over [s] | settled [s] | max \\|v\\| [V] | travel | balanced |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    for (v, runs) in ran.plan.iter().zip(&ran.runs) {
        let mut lines_of = Vec::new();
        for r in runs {
            match &r.outcome {
                Ok((traj, m)) => {
                    let name = v.csv_name(r.case);
                    o.csvs.push(write_csv(out, &name, traj, csv_every)?);
                    let a = v.system.state[(0..2)
                        .find(|&i| !v.system.guard[i].iter().all(|b| b.is_finite()))
                        .unwrap_or(0)];
                    let _ = writeln!(
                        md,
                        "| [{}](figures/{}.svg) | {}: {} | {} | {} | {} | {} {} ({}) | {} |",
                        v.name,
                        v.name,
                        r.case,
                        esc(&r.label),
                        opt(m.handover, ""),
                        opt(m.settle, ""),
                        fmt(m.v_max),
                        fmt(m.travel),
                        unit(v.system.unit(a)),
                        symbol(a),
                        if m.balanced { "yes" } else { "no" }
                    );
                    lines_of.push((r, traj));
                }
                Err(e) => {
                    let _ = writeln!(
                        md,
                        "| {} | {}: {} | — | — | — | — | failed: {} |",
                        v.name,
                        r.case,
                        esc(&r.label),
                        esc(e)
                    );
                }
            }
        }
        if !lines_of.is_empty() {
            create_dir(&out.join("figures"))?;
            let fig = out.join("figures").join(format!("{}.svg", v.name));
            let lines: Vec<Line> = lines_of
                .iter()
                .enumerate()
                .map(|(i, (r, traj))| Line {
                    label: format!("{}: {}", r.case, r.label),
                    traj,
                    color: i,
                    dashed: false,
                })
                .collect();
            figures::scenario_figure(&fig, &v.description, &panels(v.system), &lines).map_err(
                |source| Error::Figure {
                    what: v.name.clone(),
                    source,
                },
            )?;
            o.figures.push(fig);
        }
    }
    for s in SYSTEMS.iter() {
        if !swingup::can_swing_up(s) {
            let _ = writeln!(
                md,
                "| — | {}: its model has no swing-up: a two-wheeled robot rests on the ground and has no hanging equilibrium to swing up from | — | — | — | — | — |",
                s.name
            );
        }
    }
    let _ = writeln!(
        md,
        "\n### The real loop's certified regions\n\n\
         `idapbc verify --certify --loop real` at the parameters each run used (a system without \
         a swing-up run: its model's defaults). The region is {{V < c}}, V the quadratic \
         Lyapunov function of the loop linearised at its equilibrium; on it |v| stays below the \
         supply. Bound from rest: the largest offset of the guarded coordinate from the \
         upright, the rest of the state at the equilibrium, inside the region. The seconds are \
         in `certificates/<system>-real-loop.json`. Measured basin: the largest offset of the \
         guarded coordinate from rest from which the law, sampled at 1 kHz and saturated at the \
         supply, still balances the hand-written plant (`idapbc_experiment::region::measure_basin`, \
         14 bisection steps of 30 s runs each way); certified / measured is the certificate's \
         conservatism.\n"
    );
    let _ = writeln!(
        md,
        "| system | status | c | bound from rest | measured basin | certified / measured | max \\|v\\| on it [V] | supply [V] | boxes |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    let dir = out.join("certificates");
    create_dir(&dir)?;
    for (k, region) in ran.regions.iter().enumerate() {
        let (s, cert) = (region.system, &region.cert);
        let name = if ran.regions[..k].iter().any(|c| std::ptr::eq(c.system, s)) {
            format!("{}-real-loop-{k}.json", s.name)
        } else {
            format!("{}-real-loop.json", s.name)
        };
        let json = serde_json::to_string_pretty(&**cert).map_err(|source| Error::Json {
            what: "a real-loop certificate",
            source,
        })?;
        let path = dir.join(&name);
        write_file(&path, &json)?;
        o.certificates.push(path);
        let basin = &region.basin;
        let measured = basin
            .as_ref()
            .map(|b| format!("±{}", fmt(b.offset)))
            .unwrap_or_else(|| "—".into());
        let ratio = match (basin, cert.bound_from_rest) {
            (Some(b), Some(c))
                if cert.status == idapbc_verify::certify::Status::Proved && b.offset > 0.0 =>
            {
                fmt(c / b.offset)
            }
            _ => "—".into(),
        };
        let _ = writeln!(
            md,
            "| {} | {:?} | {} | {} | {} | {} | {} | {} | {} |",
            s.name,
            cert.status,
            if cert.status == idapbc_verify::certify::Status::Proved {
                fmt(cert.c)
            } else {
                "—".into()
            },
            cert.bound_from_rest
                .map(|b| format!(
                    "{} {} ({})",
                    fmt(b),
                    unit(s.unit(cert.guarded.as_deref().unwrap_or(""))),
                    symbol(cert.guarded.as_deref().unwrap_or("")),
                ))
                .filter(|_| cert.status == idapbc_verify::certify::Status::Proved)
                .unwrap_or_else(|| "—".into()),
            measured,
            ratio,
            if cert.v_max.is_finite() {
                fmt(cert.v_max)
            } else {
                "—".into()
            },
            fmt(cert.supply),
            cert.boxes
        );
    }
    let _ = writeln!(md);
    for f in &o.figures {
        if let Some(n) = f.file_name().and_then(|n| n.to_str()) {
            let _ = writeln!(md, "![{n}](figures/{n})\n");
        }
    }
    Ok(o)
}
