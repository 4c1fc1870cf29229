//! The outputs of `idapbc montecarlo`: `montecarlo.md`, `runs.csv` and `histograms.svg`
//! (the worst run's `worst.toml` is `idapbc_experiment::replay`'s).

use std::fmt::Write as _;
use std::path::Path;

use idapbc_experiment::catch::Catch;
use idapbc_experiment::montecarlo::{Ending, McResult, McRun, McSpec};
use idapbc_experiment::summary::fmt;
use idapbc_experiment::trajectory::csv_num;
use idapbc_experiment::{Case, Prepared};

use crate::figures::{self, FigureError, Histogram};
use crate::text::{symbol, unit};

/// How a run ended, in words.
pub fn ending_word(r: &McRun) -> String {
    match &r.ending {
        Ending::Completed { settled } => match settled {
            [true, true] => "stable".into(),
            _ => "not settled".into(),
        },
        Ending::LeftDomain { t, .. } => format!("left the domain at t = {}", fmt(*t)),
        Ending::Failed { t, what } => format!(
            "failed{}: {what}",
            t.map(|t| format!(" at t = {}", fmt(t))).unwrap_or_default()
        ),
    }
}

/// `runs.csv`: one row per run, its draws, outcome, finals and (with the catch test) catch.
pub fn runs_csv(res: &McResult, v: &Prepared) -> String {
    let q = [v.system.state[0], v.system.state[1]];
    let state = &v.system.state[..4];
    let mut o = String::from("run");
    for (n, _) in &res.nominal {
        let _ = write!(o, ",{n}");
    }
    let _ = write!(o, ",in_domain,settled_{},settled_{}", q[0], q[1]);
    for s in state {
        let _ = write!(o, ",{s}_final");
    }
    let _ = write!(
        o,
        ",zeta_final,max_abs_v,amplitude_{},amplitude_{},badness",
        q[0], q[1]
    );
    let catch = res.catch.is_some();
    let _ = writeln!(
        o,
        "{}",
        if catch {
            ",catchable,catch_t,catch_peak"
        } else {
            ""
        }
    );
    for r in &res.runs {
        let _ = write!(o, "{}", r.index);
        for (_, v, _) in &r.params {
            let _ = write!(o, ",{}", csv_num(*v));
        }
        let settled = match r.ending {
            Ending::Completed { settled } => settled,
            _ => [false, false],
        };
        let _ = write!(o, ",{},{},{}", r.in_domain(), settled[0], settled[1]);
        for v in r.finals {
            let _ = write!(o, ",{}", csv_num(v));
        }
        let _ = write!(
            o,
            ",{},{},{},{},{}",
            csv_num(r.zeta),
            csv_num(r.max_abs_v),
            csv_num(r.amplitude[0]),
            csv_num(r.amplitude[1]),
            csv_num(r.badness)
        );
        // The catch: whether, when and how far from the equilibrium the full voltage took the
        // unactuated coordinate (empty when not caught or not bounded).
        match r.catch {
            Some(Catch::Caught { t, peak, .. }) => {
                let _ = writeln!(o, ",true,{},{}", csv_num(t), csv_num(peak));
            }
            Some(c) => {
                let _ = writeln!(o, ",{},,", c.catchable());
            }
            None if catch => {
                let _ = writeln!(o, ",,,");
            }
            None => {
                let _ = writeln!(o);
            }
        }
    }
    o
}

/// A Monte Carlo and what it was run with, for its outputs.
pub struct McReport<'a> {
    pub v: &'a Prepared,
    pub case: &'a Case,
    pub spec: &'a McSpec,
    pub res: &'a McResult,
    /// The command's scenario argument (a name or a path), as given.
    pub scenario: &'a str,
    /// Wall time of the runs.
    pub seconds: f64,
}

/// The values of the runs that completed, per histogram.
struct Completed<'a> {
    done: Vec<&'a McRun>,
    finals: [Vec<f64>; 2],
    amps: [Vec<f64>; 2],
    zetas: Vec<f64>,
    vmax: Vec<f64>,
    /// Per completed run: it did not settle (drawn red).
    unsettled: Vec<bool>,
}

impl<'a> McReport<'a> {
    fn completed(&self) -> Completed<'a> {
        let done: Vec<&McRun> = self.res.runs.iter().filter(|r| r.in_domain()).collect();
        let col = |f: &dyn Fn(&McRun) -> f64| done.iter().map(|r| f(r)).collect::<Vec<f64>>();
        Completed {
            finals: [col(&|r| r.finals[0]), col(&|r| r.finals[1])],
            amps: [col(&|r| r.amplitude[0]), col(&|r| r.amplitude[1])],
            zetas: col(&|r| r.zeta),
            vmax: col(&|r| r.max_abs_v),
            unsettled: done.iter().map(|r| !r.stable()).collect(),
            done,
        }
    }

    /// The command that reproduces the runs.
    pub fn command(&self) -> String {
        format!(
            "idapbc montecarlo {} --case {} --spread {} --runs {} --seed {}",
            self.scenario, self.spec.case, self.spec.spread, self.spec.runs, self.spec.seed
        )
    }

    /// The worst run's scenario notes.
    pub fn worst_notes(&self, worst: &McRun) -> String {
        format!(
            "Monte Carlo run {} of `{}`: the worst run ({}; badness {}). The plant's parameters are that run's draw; the controller keeps the nominal model ([controller] model).",
            worst.index,
            self.command(),
            ending_word(worst),
            fmt(worst.badness)
        )
    }

    /// The worst run's scenario file's first line.
    pub fn worst_header(&self) -> String {
        format!(
            "# The worst run of `idapbc montecarlo {}`: replay with `idapbc simulate <this file>`.",
            self.scenario
        )
    }

    /// Writes `histograms.svg` of the runs that completed; `false` when none did (no file).
    pub fn histograms(&self, path: &Path) -> Result<bool, FigureError> {
        let (v, res, case) = (self.v, self.res, self.case);
        let c = self.completed();
        if c.done.is_empty() {
            return Ok(false);
        }
        let q = [v.system.state[0], v.system.state[1]];
        let mut panels = Vec::new();
        for (i, &n) in q.iter().enumerate() {
            panels.push(Histogram {
                label: format!(
                    "{}(T) [{}] (line: nominal prediction)",
                    symbol(n),
                    unit(v.system.unit(n))
                ),
                values: &c.finals[i],
                reference: Some(res.q_final[i]),
                flagged: Some(&c.unsettled),
            });
        }
        if !case.is_plain_ida_pbc(v.system) {
            panels.push(Histogram {
                label: format!("ζ(T) [{}] (line: nominal ζ*)", unit(v.system.unit("zeta"))),
                values: &c.zetas,
                reference: res.zeta_star,
                flagged: Some(&c.unsettled),
            });
        }
        for (i, &n) in q.iter().enumerate() {
            panels.push(Histogram {
                label: format!(
                    "oscillation amplitude of {} [{}]",
                    symbol(n),
                    unit(v.system.unit(n))
                ),
                values: &c.amps[i],
                reference: None,
                flagged: Some(&c.unsettled),
            });
        }
        panels.push(Histogram {
            label: "max |v| [V]".into(),
            values: &c.vmax,
            reference: None,
            flagged: Some(&c.unsettled),
        });
        figures::histogram_figure(
            path,
            &format!(
                "{} case {}: {} runs, parameters ±{} %, seed {}; red: {} not settled; {} left the domain (not binned)",
                v.name,
                case.number,
                res.runs.len(),
                100.0 * self.spec.spread,
                self.spec.seed,
                c.unsettled.iter().filter(|&&u| u).count(),
                res.runs.len() - c.done.len()
            ),
            &panels,
            40,
        )?;
        Ok(true)
    }

    /// `montecarlo.md`; `worst` is the worst run's scenario file.
    pub fn markdown(&self, worst_path: &Path) -> String {
        let (v, res, case, spec) = (self.v, self.res, self.case, self.spec);
        let q = [v.system.state[0], v.system.state[1]];
        let c = self.completed();
        let Some(worst) = res.worst() else {
            return String::new();
        };
        let n = res.runs.len();
        let stable = res.fraction(McRun::stable);
        let mut md = String::new();
        let _ = writeln!(
            md,
            "# Monte Carlo: {} case {} ({})\n",
            v.name, case.number, case.label
        );
        let _ = writeln!(
            md,
            "{n} runs, every physical parameter of the plant drawn uniformly within ±{} % of nominal{}, seed {}; the controller keeps the nominal values. {} actuator, output grid {} s. {:.2} s wall.\n",
            100.0 * spec.spread,
            if spec.keep.is_empty() {
                String::new()
            } else {
                format!(" (kept nominal: {})", spec.keep.join(", "))
            },
            spec.seed,
            v.actuator,
            spec.output_dt.unwrap_or(v.config.output_dt),
            self.seconds
        );
        let _ = writeln!(md, "| outcome | runs | fraction |\n|---|---|---|");
        let count = |f: &dyn Fn(&McRun) -> bool| res.runs.iter().filter(|r| f(r)).count();
        let rows: [(&str, usize); 4] = [
            (
                "in the domain for the whole run and settled (stable)",
                count(&|r| r.stable()),
            ),
            (
                "in the domain, not settled (e.g. a limit cycle)",
                count(&|r| r.in_domain() && !r.stable()),
            ),
            (
                "left the domain",
                count(&|r| matches!(r.ending, Ending::LeftDomain { .. })),
            ),
            (
                "failed otherwise",
                count(&|r| matches!(r.ending, Ending::Failed { .. })),
            ),
        ];
        for (what, k) in rows {
            let _ = writeln!(md, "| {what} | {k} | {} |", fmt(k as f64 / n as f64));
        }
        let _ = writeln!(
            md,
            "\nSettled: each configuration coordinate inside the band of {} of its largest deviation from its final value (the mean over the last {} s) before that last window.\n",
            v.scenario.metrics.settling_band, v.scenario.metrics.steady_state_window
        );
        if let Some(ct) = &res.catch {
            let catchable = count(&|r| r.catchable() == Some(true));
            let both = count(&|r| r.stable() && r.catchable() == Some(true));
            let beyond = count(&|r| r.stable() && r.catchable() == Some(false));
            let _ = writeln!(
                md,
                "**The physical bound.** Stable {} against catchable {} ({catchable} of {n} plants): the case keeps {} of the plants any controller could catch ({both} of {catchable}). Stable runs on plants called not catchable (runs that beat the bound): {beyond}.\n\nA plant is {}. It depends on the plant only, not on the gains (docs/tuning.md).\n",
                fmt(stable),
                fmt(catchable as f64 / n as f64),
                if catchable > 0 { fmt(both as f64 / catchable as f64) } else { "—".into() },
                ct.describe(),
            );
        }
        let stats = |x: &[f64]| -> String {
            if x.is_empty() {
                return "—".into();
            }
            let mut s = x.to_vec();
            s.sort_by(f64::total_cmp);
            let mean = s.iter().sum::<f64>() / s.len() as f64;
            format!(
                "min {}, median {}, mean {}, max {}",
                fmt(s[0]),
                fmt(s[s.len() / 2]),
                fmt(mean),
                fmt(s[s.len() - 1])
            )
        };
        let _ = writeln!(md, "Of the {} runs that completed:\n", c.done.len());
        for (i, &n) in q.iter().enumerate() {
            let _ = writeln!(
                md,
                "- {}(T): {} (nominal prediction {})",
                symbol(n),
                stats(&c.finals[i]),
                fmt(res.q_final[i])
            );
        }
        if let Some(z) = res.zeta_star {
            if !case.is_plain_ida_pbc(v.system) {
                let rel: Vec<f64> = c.zetas.iter().map(|x| x / z).collect();
                let _ = writeln!(
                    md,
                    "- ζ(T): {} (nominal ζ* {}); ζ(T)/ζ*: {}",
                    stats(&c.zetas),
                    fmt(z),
                    stats(&rel)
                );
            }
        }
        for (i, &n) in q.iter().enumerate() {
            let _ = writeln!(
                md,
                "- oscillation amplitude of {}: {}",
                symbol(n),
                stats(&c.amps[i])
            );
        }
        let _ = writeln!(md, "- max |v|: {}\n", stats(&c.vmax));
        // What breaks it: against not being stable, or, when no run is stable (a limit cycle
        // everywhere, as EXP with the dead zone), against not completing in the domain.
        type Outcome<'a> = (&'a str, &'a dyn Fn(&McRun) -> bool);
        let outcomes: [Outcome; 2] = [
            ("not being stable", &|r| !r.stable()),
            ("leaving the domain or failing", &|r| !r.in_domain()),
        ];
        for (what, bad) in outcomes {
            let k = count(bad);
            if k == 0 || k == n {
                continue;
            }
            let _ = writeln!(md, "**What breaks it.** Correlation of each parameter's draw (−1: −{0} %, +1: +{0} %) with {what} ({k} of {n} runs), largest first:\n", 100.0 * spec.spread);
            for (p, r) in res.sensitivity(bad).iter().take(5) {
                let _ = writeln!(md, "- `{p}`: {}", fmt(*r));
            }
            let _ = writeln!(md);
            break;
        }
        let _ = writeln!(
            md,
            "**Worst run** (largest ITAE objective about q* with the tuner's penalties): run {}, {}. Its parameters (relative draw in brackets):\n",
            worst.index,
            ending_word(worst)
        );
        for ((n, x, u), (_, nom)) in worst.params.iter().zip(&res.nominal) {
            let _ = writeln!(
                md,
                "- `{n}` = {} (nominal {}, {:+.1} %)",
                fmt(*x),
                fmt(*nom),
                100.0 * spec.spread * u
            );
        }
        let _ = writeln!(md, "\nReplay: `idapbc simulate {}`\n", worst_path.display());
        if !c.done.is_empty() {
            let _ = writeln!(md, "![histograms](histograms.svg)\n");
        }
        let _ = writeln!(md, "Every run: `runs.csv`.");
        md
    }

    /// The command's one-line summary.
    pub fn summary_line(&self, md_path: &Path) -> String {
        let res = self.res;
        let catchable = match &res.catch {
            Some(_) => format!(
                "; catchable {}",
                fmt(res.fraction(|r| r.catchable() == Some(true)))
            ),
            None => String::new(),
        };
        let (index, word) = res
            .worst()
            .map(|w| (w.index.to_string(), ending_word(w)))
            .unwrap_or_default();
        format!(
            "idapbc montecarlo: {} case {}: {} runs in {:.2} s; stable {} ({} in the domain{catchable}); worst run {index} ({word}); wrote {}, runs.csv, histograms.svg, worst.toml\n",
            self.v.name,
            self.case.number,
            res.runs.len(),
            self.seconds,
            fmt(res.fraction(McRun::stable)),
            fmt(res.fraction(McRun::in_domain)),
            md_path.display()
        )
    }
}
