//! `idapbc montecarlo`: a case on plants drawn around the nominal, the controller nominal
//! (`idapbc_experiment::montecarlo`), and its outputs: `montecarlo.md`, `runs.csv`,
//! `histograms.svg`, and `worst.toml`, the worst run as a scenario that `simulate` replays.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};

use idapbc_experiment::catch::Catch;
use idapbc_experiment::montecarlo::{self, Ending, McResult, McRun, McSpec};
use idapbc_experiment::summary::fmt;
use idapbc_experiment::trajectory::fmt_num;
use idapbc_experiment::{load_scenario, Prepared, Scenario};

use crate::figures::{self, Histogram};
use crate::output::{print_out, symbol, unit};

/// `idapbc montecarlo`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A shipped scenario's name (`cs2`, …) or a TOML file path.
    pub scenario: String,
    #[arg(long, default_value_t = 1)]
    pub case: u32,
    /// Each physical parameter of the plant is drawn uniformly within ±spread of nominal.
    #[arg(long, default_value_t = 0.2)]
    pub spread: f64,
    #[arg(long, default_value_t = 1000)]
    pub runs: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Physical parameters kept at their nominal values, e.g. `g`.
    #[arg(long, value_delimiter = ',')]
    pub keep: Vec<String>,
    /// Output grid of each run (s). Default: 10 ms, or the scenario's if that is coarser.
    #[arg(long)]
    pub output_dt: Option<f64>,
    /// Replace the scenario's actuator by a preset of its system.
    #[arg(long)]
    pub actuator: Option<String>,
    /// Also classify each plant as catchable or not, whatever the gains: can the supply's full
    /// voltage, held in one direction from the start, bring the unactuated coordinate to its
    /// equilibrium before it leaves its domain (the physical bound, docs/tuning.md)?
    #[arg(long)]
    pub catchable: bool,
    #[arg(long, default_value = "out/montecarlo")]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

fn ending_word(r: &McRun) -> String {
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

fn runs_csv(res: &McResult, q: [&str; 2], state: [&str; 4]) -> String {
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
            let _ = write!(o, ",{}", fmt_num(*v));
        }
        let settled = match r.ending {
            Ending::Completed { settled } => settled,
            _ => [false, false],
        };
        let _ = write!(o, ",{},{},{}", r.in_domain(), settled[0], settled[1]);
        for v in r.finals {
            let _ = write!(o, ",{}", fmt_num(v));
        }
        let _ = write!(
            o,
            ",{},{},{},{},{}",
            fmt_num(r.zeta),
            fmt_num(r.max_abs_v),
            fmt_num(r.amplitude[0]),
            fmt_num(r.amplitude[1]),
            fmt_num(r.badness)
        );
        // The catch: whether, when and how far from the equilibrium the full voltage took the
        // unactuated coordinate (empty when not caught or not bounded).
        match r.catch {
            Some(Catch::Caught { t, peak, .. }) => {
                let _ = writeln!(o, ",true,{},{}", fmt_num(t), fmt_num(peak));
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

/// The `idapbc montecarlo` command.
pub fn run(args: &Args) -> Result<()> {
    let sc = load_scenario(&args.scenario)?;
    let name = sc.name.clone();
    let v = Prepared::new(&name, sc, args.actuator.as_deref())?;
    let case = v.case(args.case)?.clone();
    let output_dt = args
        .output_dt
        .unwrap_or_else(|| montecarlo::default_output_dt(&v));
    let spec = McSpec {
        case: args.case,
        spread: args.spread,
        runs: args.runs,
        seed: args.seed,
        keep: args.keep.iter().map(|k| k.trim().to_string()).collect(),
        output_dt: Some(output_dt),
        catchable: args.catchable,
        objective: None,
    };
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(args.runs as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} runs")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let t0 = Instant::now();
    let res = montecarlo::montecarlo(&v, &spec, &|| bar.inc(1))?;
    let seconds = t0.elapsed().as_secs_f64();
    bar.finish_and_clear();

    let out = &args.out;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let q = [v.system.state[0], v.system.state[1]];
    let state = [
        v.system.state[0],
        v.system.state[1],
        v.system.state[2],
        v.system.state[3],
    ];
    let csv_path = out.join("runs.csv");
    std::fs::write(&csv_path, runs_csv(&res, q, state))
        .with_context(|| format!("cannot write {}", csv_path.display()))?;

    // Histograms of the runs that completed.
    let done: Vec<&McRun> = res.runs.iter().filter(|r| r.in_domain()).collect();
    let cols: Vec<Vec<f64>> = (0..2)
        .map(|i| done.iter().map(|r| r.finals[i]).collect())
        .collect();
    let amps: Vec<Vec<f64>> = (0..2)
        .map(|i| done.iter().map(|r| r.amplitude[i]).collect())
        .collect();
    let zetas: Vec<f64> = done.iter().map(|r| r.zeta).collect();
    let vmax: Vec<f64> = done.iter().map(|r| r.max_abs_v).collect();
    let mut panels = Vec::new();
    for i in 0..2 {
        panels.push(Histogram {
            label: format!(
                "{}(T) [{}] (line: nominal prediction)",
                symbol(q[i]),
                unit(v.system.unit(q[i]))
            ),
            values: &cols[i],
            reference: Some(res.q_final[i]),
        });
    }
    if !case.is_plain_ida_pbc(v.system) {
        panels.push(Histogram {
            label: format!("ζ(T) [{}] (line: nominal ζ*)", unit(v.system.unit("zeta"))),
            values: &zetas,
            reference: res.zeta_star,
        });
    }
    for i in 0..2 {
        panels.push(Histogram {
            label: format!(
                "oscillation amplitude of {} [{}]",
                symbol(q[i]),
                unit(v.system.unit(q[i]))
            ),
            values: &amps[i],
            reference: None,
        });
    }
    panels.push(Histogram {
        label: "max |v| [V]".into(),
        values: &vmax,
        reference: None,
    });
    let hist_path = out.join("histograms.svg");
    if !done.is_empty() {
        figures::histogram_figure(
            &hist_path,
            &format!(
                "{} case {}: {} runs, every physical parameter ±{} %, seed {}",
                v.name,
                case.number,
                res.runs.len(),
                100.0 * args.spread,
                args.seed
            ),
            &panels,
            40,
        )?;
    }

    // The worst run, as a scenario.
    let worst = res.worst().context("no runs")?;
    let notes = format!(
        "Monte Carlo run {} of `idapbc montecarlo {} --case {} --spread {} --runs {} --seed {}`: the worst run ({}; badness {}). The plant's parameters are that run's draw; the controller keeps the nominal model ([controller] model).",
        worst.index,
        args.scenario,
        args.case,
        args.spread,
        args.runs,
        args.seed,
        ending_word(worst),
        fmt(worst.badness)
    );
    let replay = idapbc_experiment::replay::replay_scenario(&v, &case, worst, notes);
    let text = toml::to_string(&replay).context("cannot serialise the worst run")?;
    let text = format!(
        "# The worst run of `idapbc montecarlo {}`: replay with `idapbc simulate <this file>`.\n{text}",
        args.scenario
    );
    Scenario::from_toml_str(&text)
        .context("internal: the worst-run scenario does not parse back")?;
    let worst_path = out.join("worst.toml");
    std::fs::write(&worst_path, &text)
        .with_context(|| format!("cannot write {}", worst_path.display()))?;

    // The report.
    let n = res.runs.len();
    let stable = res.fraction(McRun::stable);
    let in_domain = res.fraction(McRun::in_domain);
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Monte Carlo: {} case {} ({})\n",
        v.name, case.number, case.label
    );
    let _ = writeln!(
        md,
        "{n} runs, every physical parameter of the plant drawn uniformly within ±{} % of nominal{}, seed {}; the controller keeps the nominal values. {} actuator, output grid {} s. {:.2} s wall.\n",
        100.0 * args.spread,
        if spec.keep.is_empty() {
            String::new()
        } else {
            format!(" (kept nominal: {})", spec.keep.join(", "))
        },
        args.seed,
        v.actuator,
        output_dt,
        seconds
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
    for (what, c) in rows {
        let _ = writeln!(md, "| {what} | {c} | {} |", fmt(c as f64 / n as f64));
    }
    let _ = writeln!(
        md,
        "\nSettled: each configuration coordinate inside the band of {} of its largest deviation from its final value (the mean over the last {} s) before that last window.\n",
        v.scenario.metrics.settling_band, v.scenario.metrics.steady_state_window
    );
    if let Some(c) = &res.catch {
        let catchable = count(&|r| r.catchable() == Some(true));
        let both = count(&|r| r.stable() && r.catchable() == Some(true));
        let beyond = count(&|r| r.stable() && r.catchable() == Some(false));
        let _ = writeln!(
            md,
            "**The physical bound.** Stable {} against catchable {} ({catchable} of {n} plants): the case keeps {} of the plants any controller could catch ({both} of {catchable}). Stable runs on plants called not catchable (runs that beat the bound): {beyond}.\n\nA plant is {}. It depends on the plant only, not on the gains (docs/tuning.md).\n",
            fmt(stable),
            fmt(catchable as f64 / n as f64),
            if catchable > 0 { fmt(both as f64 / catchable as f64) } else { "—".into() },
            c.describe(),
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
    let _ = writeln!(md, "Of the {} runs that completed:\n", done.len());
    for i in 0..2 {
        let _ = writeln!(
            md,
            "- {}(T): {} (nominal prediction {})",
            symbol(q[i]),
            stats(&cols[i]),
            fmt(res.q_final[i])
        );
    }
    if let Some(z) = res.zeta_star {
        if !case.is_plain_ida_pbc(v.system) {
            let rel: Vec<f64> = zetas.iter().map(|x| x / z).collect();
            let _ = writeln!(
                md,
                "- ζ(T): {} (nominal ζ* {}); ζ(T)/ζ*: {}",
                stats(&zetas),
                fmt(z),
                stats(&rel)
            );
        }
    }
    for i in 0..2 {
        let _ = writeln!(
            md,
            "- oscillation amplitude of {}: {}",
            symbol(q[i]),
            stats(&amps[i])
        );
    }
    let _ = writeln!(md, "- max |v|: {}\n", stats(&vmax));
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
        let _ = writeln!(md, "**What breaks it.** Correlation of each parameter's draw (−1: −{0} %, +1: +{0} %) with {what} ({k} of {n} runs), largest first:\n", 100.0 * args.spread);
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
            100.0 * args.spread * u
        );
    }
    let _ = writeln!(md, "\nReplay: `idapbc simulate {}`\n", worst_path.display());
    if !done.is_empty() {
        let _ = writeln!(md, "![histograms](histograms.svg)\n");
    }
    let _ = writeln!(md, "Every run: `runs.csv`.");
    let md_path = out.join("montecarlo.md");
    std::fs::write(&md_path, md).with_context(|| format!("cannot write {}", md_path.display()))?;

    let catchable = match &res.catch {
        Some(_) => format!(
            "; catchable {}",
            fmt(res.fraction(|r| r.catchable() == Some(true)))
        ),
        None => String::new(),
    };
    print_out(&format!(
        "idapbc montecarlo: {} case {}: {n} runs in {seconds:.2} s; stable {} ({} in the domain{catchable}); worst run {} ({}); wrote {}, runs.csv, histograms.svg, worst.toml\n",
        v.name,
        case.number,
        fmt(stable),
        fmt(in_domain),
        worst.index,
        ending_word(worst),
        md_path.display()
    ))
}
