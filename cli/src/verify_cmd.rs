//! `idapbc verify`: the arguments and the printing (the certificate's text and JSON are
//! `idapbc_report::verify`'s). The checks are `idapbc_verify`'s: the
//! sampled ones by default, the certificate over the whole domain with `--certify`
//! (docs/certificate.md).

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result};
use idapbc_verify::{Damping, Law, Options, RealLoopOptions, Status, REL_TOL};

/// `idapbc verify`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A model file's path, or a shipped system's name (its model file, as compiled in).
    #[arg(long, default_value = "uips")]
    pub model: PathBuf,
    /// A TOML table `name = value` overriding the JSON's parameter defaults.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Points of the domain to evaluate each residual at (sampled checks; at least 1).
    #[arg(long, default_value_t = 4096, allow_negative_numbers = true)]
    pub points: usize,
    /// Seed of the point generator (printed, so a run can be repeated).
    #[arg(long, default_value_t = 20250612, allow_negative_numbers = true)]
    pub seed: u64,
    /// Prove the closed loop's conditions over the whole domain instead of sampling, and
    /// state a region of attraction.
    #[arg(long)]
    pub certify: bool,
    /// With --certify: write the certificate (JSON) here.
    #[arg(long, requires = "certify")]
    pub out: Option<PathBuf>,
    /// With --certify: the most boxes one check may evaluate.
    #[arg(long, requires = "certify", default_value_t = Options::default().max_boxes, allow_negative_numbers = true)]
    pub max_boxes: u64,
    /// With --certify: the most boxes a residual's bound may evaluate.
    #[arg(long, requires = "certify", default_value_t = Options::default().residual_boxes, allow_negative_numbers = true)]
    pub residual_boxes: u64,
    /// With --certify --loop real: the most boxes of the whole search, over every level (a
    /// limit that gives the same region on every machine; without it the time limit ends it).
    #[arg(long, requires = "certify")]
    pub total_boxes: Option<u64>,
    /// With --certify: the time limit of the whole certificate, in seconds.
    #[arg(long, requires = "certify", default_value_t = Options::default().time.as_secs_f64(), allow_negative_numbers = true)]
    pub time: f64,
    /// With --certify: `model` (the friction as given) or `none` (the plant's friction
    /// parameters set to 0, a stated assumption).
    #[arg(long, requires = "certify", value_enum, default_value_t = DampingArg::Model)]
    pub damping: DampingArg,
    /// With --certify: `ida` (plain IDA-PBC, (16)) or `iida` (the integral law with the
    /// parameters' c1, c2, c3 and K_v_hat: Proposition 2).
    #[arg(long, requires = "certify", value_enum, default_value_t = LawArg::Ida)]
    pub law: LawArg,
    /// With --certify: `model` (the conditions of IDA-PBC and a region of H_d, as the model
    /// states them) or `real` (a region of attraction of the loop as it runs: iida_step with
    /// ζ on the model's plant with its friction, |v| below the rig's supply; --max-boxes is
    /// then per level of the search).
    #[arg(long = "loop", requires = "certify", value_enum, default_value_t = LoopArg::Model)]
    pub loop_kind: LoopArg,
}

/// `--loop`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoopArg {
    /// The model's conditions (today's certificate).
    Model,
    /// The loop as it runs.
    Real,
}

/// `--law`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum LawArg {
    /// Plain IDA-PBC.
    Ida,
    /// iIDA-PBC.
    Iida,
}

/// `--damping`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DampingArg {
    /// The model's friction.
    Model,
    /// No plant friction.
    None,
}

fn load(
    model_path: &Path,
    params_path: Option<&Path>,
) -> Result<(idapbc_codegen::Model, Vec<f64>)> {
    let (bytes, shown) = crate::output::read_model(model_path)?;
    let model = idapbc_codegen::schema::parse(&bytes).with_context(|| shown)?;
    let values = match params_path {
        None => model.default_params(),
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read {}", p.display()))?;
            idapbc_verify::params::from_toml(&model, &text, &p.display().to_string())?
        }
    };
    Ok((model, values))
}

/// The `idapbc verify` command: true when every check passed (or was proved).
pub fn run(args: &Args) -> Result<bool> {
    if args.certify {
        let (model, values) = load(&args.model, args.params.as_deref())?;
        if !(args.time.is_finite() && args.time > 0.0) {
            anyhow::bail!(
                "--time must be a positive number of seconds, not {}",
                args.time
            );
        }
        match (args.total_boxes, args.loop_kind) {
            (Some(0), _) => anyhow::bail!(
                "--total-boxes must be at least 1 (the most boxes of the whole real-loop search)"
            ),
            (Some(_), k) if k != LoopArg::Real => {
                anyhow::bail!("--total-boxes applies only with --loop real")
            }
            _ => {}
        }
        if args.loop_kind == LoopArg::Real {
            let opts = RealLoopOptions {
                max_boxes: args.max_boxes,
                total_boxes: args.total_boxes.unwrap_or(u64::MAX),
                time: Duration::from_secs_f64(args.time),
                ..RealLoopOptions::default()
            };
            let region = idapbc_verify::certify_real_loop(&model, &values, &opts)?;
            println!(
                "idapbc verify --certify --loop real: {} ({})",
                args.model.display(),
                model.name
            );
            print!("{}", region.summary());
            if let Some(out) = &args.out {
                let text = serde_json::to_string_pretty(&region).context("the region as JSON")?;
                idapbc_report::write_file(out, &format!("{text}\n"))?;
                println!("wrote {}", out.display());
            }
            return Ok(region.status == Status::Proved);
        }
        let opts = Options {
            max_boxes: args.max_boxes,
            residual_boxes: args.residual_boxes,
            time: Duration::from_secs_f64(args.time),
            damping: match args.damping {
                DampingArg::Model => Damping::Model,
                DampingArg::None => Damping::None,
            },
            law: match args.law {
                LawArg::Ida => Law::Ida,
                LawArg::Iida => Law::Iida,
            },
        };
        let cert = idapbc_verify::certify(&model, &values, &opts)?;
        print!("{}", idapbc_report::verify::summary(&args.model, &cert));
        if let Some(out) = &args.out {
            idapbc_report::write_file(out, &idapbc_report::verify::json(&cert)?)?;
            println!("wrote {}", out.display());
        }
        return Ok(cert.all_proved());
    }
    check(&args.model, args.params.as_deref(), args.points, args.seed)
}

/// The sampled checks: prints the table, and whether every check passed.
pub fn check(
    model_path: &Path,
    params_path: Option<&Path>,
    points: usize,
    seed: u64,
) -> Result<bool> {
    if points == 0 {
        return Err(anyhow::Error::new(idapbc_verify::VerifyError::NoPoints).context("--points"));
    }
    let (model, values) = load(model_path, params_path)?;
    let report = idapbc_verify::verify(&model, &values, points, seed)?;
    println!(
        "idapbc verify: {} ({}), {} points, seed {}, relative tolerance {:.0e}",
        model_path.display(),
        model.name,
        points,
        seed,
        REL_TOL
    );
    print!("{}", report.table());
    let failed = report.failed();
    if failed.is_empty() {
        println!("all {} checks pass", report.rows.len());
        Ok(true)
    } else {
        let names: Vec<String> = failed
            .iter()
            .map(|r| format!("{} {}", r.name, r.equation))
            .collect();
        eprintln!("idapbc verify: FAILED: {}", names.join(", "));
        Ok(false)
    }
}
