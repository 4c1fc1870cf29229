//! `idapbc`: the command line of the toolchain. Only argument parsing and dispatch: the parser
//! is `idapbc::app`, the work in the library (`idapbc::*_cmd`, on top of `idapbc-experiment`).

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    idapbc::app::run(idapbc::app::Cli::parse())
}
