//! The command line's parser (every subcommand and its arguments) and the dispatch. In the
//! library, so that a test can walk every argument of every subcommand (`Cli::command()`).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::{
    codegen_cmd, design_cmd, eval_cmd, montecarlo_cmd, reproduce_cmd, simulate_cmd, tune_cmd,
    verify_cmd,
};

/// `idapbc`.
#[derive(Parser)]
#[command(
    name = "idapbc",
    version,
    about = "IDA-PBC / iIDA-PBC toolchain for 2-DOF, one-actuator underactuated systems"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Command {
    /// Run the design script: derive M_d, V_d, J_2 and the domain, check, write the JSON and its report.
    Design(design_cmd::Args),
    /// Write the generated model code as a standalone Rust file (needs only `core` and `libm`).
    Codegen(codegen_cmd::Args),
    /// Check the matching conditions of a model numerically: one row per residual.
    Verify(verify_cmd::Args),
    /// Evaluate any function of a model file at given states (CSV in, CSV out).
    Eval(eval_cmd::Args),
    /// Simulate one scenario with the generated controller: a CSV per case and a summary.
    Simulate(simulate_cmd::Args),
    /// Run every shipped case study: CSVs, SVG figures and report.md.
    Reproduce(reproduce_cmd::Args),
    /// Tune some gains of a case by a CMA-ES search, each evaluation a simulation.
    Tune(Box<tune_cmd::Args>),
    /// Run a case on plants drawn around the nominal (the controller nominal): robustness.
    Montecarlo(montecarlo_cmd::Args),
}

/// Runs a parsed command line: the exit status, with the error (if any) printed on one line
/// as `idapbc: error: <message>: <cause>: …`.
pub fn run(cli: Cli) -> ExitCode {
    let result = match cli.command {
        Command::Design(a) => design_cmd::run(&a),
        Command::Codegen(a) => codegen_cmd::run(&a).map(|()| ExitCode::SUCCESS),
        Command::Verify(a) => verify_cmd::run(&a).map(|ok| {
            if ok {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            }
        }),
        Command::Eval(a) => eval_cmd::run(&a).map(|()| ExitCode::SUCCESS),
        Command::Simulate(a) => simulate_cmd::run(&a).map(|()| ExitCode::SUCCESS),
        Command::Reproduce(a) => reproduce_cmd::run(&a).map(|()| ExitCode::SUCCESS),
        Command::Tune(a) => tune_cmd::run(&a).map(|()| ExitCode::SUCCESS),
        Command::Montecarlo(a) => montecarlo_cmd::run(&a).map(|()| ExitCode::SUCCESS),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("idapbc: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
