//! `idapbc`: the command line of the toolchain (see README.md and ARCHITECTURE.md).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use idapbc::{codegen_cmd, design_cmd, reproduce_cmd, simulate_cmd, verify_cmd};

#[derive(Parser)]
#[command(
    name = "idapbc",
    version,
    about = "IDA-PBC / iIDA-PBC toolchain for the UIPS cart-pole"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the CasADi design script: build, check the matching residuals, write the JSON.
    Design {
        /// Model name known to the design script.
        #[arg(long, default_value = "uips")]
        model: String,
        /// `paper` (the spec's default) or `first-principles`.
        #[arg(long, default_value = "paper")]
        convention: String,
        /// Where to write the JSON.
        #[arg(long, default_value = "controller/model/uips.json")]
        out: PathBuf,
    },
    /// Write the generated model code as a standalone Rust file (needs only `core` and `libm`).
    Codegen {
        /// The model JSON.
        #[arg(long, default_value = "controller/model/uips.json")]
        model: PathBuf,
        /// Float type of the generated code: f64 or f32.
        #[arg(long, default_value = "f64")]
        float: codegen_cmd::Float,
        /// Math functions: `kernels` (f32 only: float-only sin, cos, log, atan emitted into the
        /// file, `libm` for the rest; the default for f32), `libm` (no_std; the default for
        /// f64) or `std`.
        #[arg(long)]
        math: Option<codegen_cmd::Math>,
        /// Output file; standard output if omitted.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Check the matching conditions of a model numerically: one row per residual.
    Verify {
        /// The model JSON.
        #[arg(long, default_value = "controller/model/uips.json")]
        model: PathBuf,
        /// A TOML table `name = value` overriding the JSON's parameter defaults.
        #[arg(long)]
        params: Option<PathBuf>,
        /// Points of the domain to evaluate each residual at.
        #[arg(long, default_value_t = 4096)]
        points: usize,
        /// Seed of the point generator (printed, so a run can be repeated).
        #[arg(long, default_value_t = 20250612)]
        seed: u64,
    },
    /// Simulate one scenario with the generated controller: a CSV per case and a summary.
    Simulate {
        /// A scenario name (`scenarios/<name>.toml`, e.g. `cs2`) or a TOML file path.
        scenario: String,
        /// Only this case (its `compare_to` partner is run too, for the metrics).
        #[arg(long)]
        case: Option<u32>,
        /// Where to write `<scenario>-case<N>.csv`.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Replace the scenario's actuator preset.
        #[arg(long, value_enum)]
        actuator: Option<simulate_cmd::ActuatorChoice>,
        /// `text` (a table, then the JSON summary) or `json` (the JSON only).
        #[arg(long, value_enum, default_value = "text")]
        format: simulate_cmd::Format,
    },
    /// Run every case study of the paper: CSVs, SVG figures and report.md.
    Reproduce {
        /// Output directory.
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Design {
            model,
            convention,
            out,
        } => design_cmd::run(&model, &convention, &out),
        Command::Codegen {
            model,
            float,
            math,
            out,
        } => codegen_cmd::run(
            &model,
            float,
            math.unwrap_or(codegen_cmd::Math::default_for(float)),
            out.as_deref(),
        )
        .map(|()| ExitCode::SUCCESS),
        Command::Verify {
            model,
            params,
            points,
            seed,
        } => verify_cmd::run(&model, params.as_deref(), points, seed).map(|ok| {
            if ok {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            }
        }),
        Command::Simulate {
            scenario,
            case,
            out,
            actuator,
            format,
        } => simulate_cmd::run(&scenario, case, &out, actuator, format).map(|()| ExitCode::SUCCESS),
        Command::Reproduce { out } => reproduce_cmd::run(&out).map(|()| ExitCode::SUCCESS),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("idapbc: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
