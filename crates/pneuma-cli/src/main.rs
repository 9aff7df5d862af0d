//! `pneuma`: simulate one design, sweep a study, analyze responses.

mod cli;
mod plot;
mod simulate;

use clap::Parser;

fn main() -> std::process::ExitCode {
    cli::run(cli::Cli::parse())
}
