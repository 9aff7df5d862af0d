//! Argument definitions and dispatch; exit status 2 for bad input.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "pneuma",
    version,
    about = "Design-space sweeps of two-cylinder servo-pneumatic positioners"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Simulate one design (the paper's level-2 design without a config).
    Simulate(crate::simulate::SimulateArgs),
    /// Run a study (design of experiments) and analyse it.
    Sweep(crate::sweep::SweepArgs),
    /// Analyse responses measured elsewhere on an orthogonal array.
    Analyze(crate::analyze::AnalyzeArgs),
}

/// An error of the user's input (exit 2) or of the run itself (exit 1).
pub enum Failure {
    Input(anyhow::Error),
    Run(anyhow::Error),
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure::Run(e.into())
    }
}

pub fn run(cli: Cli) -> ExitCode {
    let result = match cli.command {
        Command::Simulate(args) => crate::simulate::run(args),
        Command::Sweep(args) => crate::sweep::run(args),
        Command::Analyze(args) => crate::analyze::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
        Err(Failure::Run(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
