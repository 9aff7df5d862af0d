//! `pneuma`: simulate one design, sweep a study, analyze responses.

mod analyze;
mod cli;
mod plot;
mod simulate;
mod sweep;

use clap::Parser;

fn main() -> std::process::ExitCode {
    cli::run(cli::Cli::parse())
}
