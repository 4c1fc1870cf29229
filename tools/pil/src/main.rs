//! `pil`: a scenario case with the firmware in the loop (`scripts/pil.sh` builds the image and
//! runs this). Writes `<out>/<scenario>-case<N>.csv` with the columns of `idapbc simulate`,
//! prints what ran, and as its last line the largest voltage difference against the host's
//! software in the loop (the same f32 loop built for the host).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;
use idapbc_pil::harness::{self, Options};
use idapbc_pil::Firmware;

/// A scenario case with the firmware (QEMU, Cortex-M4F) in the loop.
#[derive(Parser, Debug)]
#[command(name = "pil", version)]
struct Args {
    /// A shipped scenario's name (`cs2`, `exp`, `furuta-cs2`, …) or a TOML file path.
    scenario: String,
    /// The case.
    #[arg(long)]
    case: u32,
    /// Only the first this many seconds (the scenario's duration by default).
    #[arg(long)]
    duration: Option<f64>,
    /// Where to write `<scenario>-case<N>.csv`.
    #[arg(long)]
    out: PathBuf,
    /// Replace the scenario's actuator by a preset of its system (`ideal`, `rig`, …).
    #[arg(long)]
    actuator: Option<String>,
    /// The sample rate (Hz): the scenario's if it is sampled, else 1000.
    #[arg(long)]
    rate: Option<f64>,
    /// The firmware image (`scripts/cross.sh` builds it).
    #[arg(long)]
    elf: Option<PathBuf>,
}

fn run(a: &Args) -> Result<()> {
    let opts = Options {
        scenario: a.scenario.clone(),
        case: a.case,
        duration: a.duration,
        actuator: a.actuator.clone(),
        rate_hz: a.rate,
        elf: a.elf.clone().unwrap_or_else(Firmware::default_elf),
    };
    let r = harness::run(&opts)?;
    let p = &r.prepared;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let path = a.out.join(r.csv_name());
    r.pil
        .write_csv_file(&path, 1)
        .with_context(|| format!("cannot write {}", path.display()))?;
    let c = &p.config;
    println!(
        "pil: {} case {} ({}), system {}, {} s at {} Hz, {} actuator",
        p.variant.name,
        p.case,
        p.variant.case(p.case)?.label,
        p.variant.system.name,
        p.sim.duration,
        c.rate_hz,
        p.variant.actuator
    );
    println!(
        "pil: rig: {}; encoders {:?} counts/rev, v_max {} V",
        p.rig.what,
        p.sim.sensor.counts_per_rev.map(|n| n.unwrap_or(0)),
        c.v_max
    );
    if let Some(sw) = &p.swingup {
        // The guarded angle's final value, as the loop saw it (wrapped).
        let last = |name: &str| {
            r.sil
                .column(name)
                .and_then(|c| c.last().copied())
                .unwrap_or(f64::NAN)
        };
        let q = &p.variant.system.state;
        println!(
            "pil: swing-up: the certified region c = {:.4e} (verify --certify --loop real), hand-over below {} c; {}; at the end {} = {:.3e}, {} = {:.3e}",
            sw.c,
            sw.handover,
            match r.handover {
                Some(t) => format!("hand-over at t = {t} s"),
                None => "no hand-over".to_string(),
            },
            q[0],
            last(&q[0]),
            q[1],
            last(&q[1]),
        );
    }
    let tick = |q: usize| r.ticks.get(q).copied().unwrap_or(0);
    println!(
        "pil: {} periods ({} saturated); SysTick ticks per period: median {}, max {}",
        r.periods,
        r.saturated,
        tick(r.ticks.len() / 2),
        tick(r.ticks.len().saturating_sub(1))
    );
    println!(
        "pil: wall time {:.3} s in the loop (QEMU), {:.3} s on the host",
        r.wall_pil.as_secs_f64(),
        r.wall_sil.as_secs_f64()
    );
    match r.first_mismatch {
        None => println!(
            "pil: lock step on the same counts: every period's voltage bit-identical to the host's"
        ),
        Some((seq, q, h)) => println!(
            "pil: lock step on the same counts: first difference at period {seq} (QEMU {q} V, host {h} V), max |dv| {} V",
            r.lockstep_max
        ),
    }
    println!(
        "pil: trajectories {} the host's; wrote {}",
        if r.identical {
            "bit-identical to"
        } else {
            "differ from"
        },
        path.display()
    );
    println!("max |v_PIL - v_SIL| = {} V", r.max_dv);
    Ok(())
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pil: {e:#}");
            ExitCode::FAILURE
        }
    }
}
