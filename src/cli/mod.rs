//! The command line: clap derive definitions, validated into configurations, and dispatch.
//!
//! Errors print as `morphmatch: context: cause`; exit codes are [`EXIT_OK`], [`EXIT_NOT_FOUND`]
//! and [`EXIT_ERROR`]. A closed stdout pipe exits quietly.

pub mod args;
pub mod bench;
pub mod commands;
pub mod demo;
pub mod latency;
pub mod soak;
pub mod tour;

use std::io::{self, Write};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::error::Error;

/// Success.
pub const EXIT_OK: u8 = 0;
/// Nothing found, where that is meaningful.
pub const EXIT_NOT_FOUND: u8 = 1;
/// An error.
pub const EXIT_ERROR: u8 = 2;

/// Motion matching by Earth Mover's Distance over Douglas-Peucker key points.
///
/// With no command, runs the demo: the bundled templates watch the bundled recording
/// (data/demo) in real time, events print as they fire, then the summary and the score.
#[derive(Debug, Parser)]
#[command(name = "morphmatch", version, about, long_about = None,
          args_conflicts_with_subcommands = true)]
pub struct Cli {
    /// The command to run; none runs the demo.
    #[command(subcommand)]
    pub command: Option<Command>,

    /// The demo: replay the recording as fast as possible instead of in real time.
    #[arg(long)]
    pub fast: bool,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Benchmarks that print figures.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// Describe motion files: format, joints, channels, frames, frame rate, duration.
    Info(crate::cli::commands::info::InfoArgs),
    /// Douglas-Peucker key points and features of each joint of a motion file.
    Features(crate::cli::commands::features::FeaturesArgs),
    /// Write a motion file's frames as delimited text (`joint.channel` header, time column).
    Convert(crate::cli::commands::convert::ConvertArgs),
    /// The k nearest clips of a database to a query clip (EMD, DTW or Uniform Scaling).
    Search(crate::cli::commands::search::SearchArgs),
    /// Spot gestures in a recording with a template pack: events as they would fire live.
    Spot(crate::cli::commands::spot::SpotArgs),
    /// Watch a live stream (stdin, a serial port or a file) for gestures: one JSON line per event.
    Watch(crate::cli::commands::watch::WatchArgs),
    /// Score spotting against truth action points: precision, recall, F1, latency.
    EvalSpot(crate::cli::commands::eval_spot::EvalSpotArgs),
    /// The paper's experiments on a manifest: similarity matrices, precision-recall, timings.
    Eval(crate::cli::commands::eval::EvalArgs),
    /// 1-NN classification (UCR TSV sets or manifests): accuracy and confusion matrix.
    Classify(crate::cli::commands::classify::ClassifyArgs),
    /// Template packs: build one from labelled examples, show one.
    #[command(subcommand)]
    Templates(crate::cli::commands::templates::TemplatesCommand),
    /// Prepare the Cortex-M firmware example's inputs: pack, frames and the expected events.
    Embed(crate::cli::commands::embed::EmbedArgs),
    /// A tour of the bundled clips: key points, EMD distances, nearest neighbours.
    Tour,
}

/// Parse the process's arguments, run, and map the outcome to an exit code.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            if is_broken_pipe(&e) {
                return ExitCode::from(EXIT_OK);
            }
            let _ = writeln!(io::stderr(), "morphmatch: {e:#}");
            ExitCode::from(EXIT_ERROR)
        }
    }
}

/// Run one parsed command line.
pub fn run(cli: Cli) -> Result<u8, Error> {
    match cli.command {
        None => crate::cli::demo::run(cli.fast),
        Some(Command::Tour) => crate::cli::tour::run(),
        Some(Command::Bench(b)) => bench::run(b),
        Some(Command::Info(a)) => crate::cli::commands::info::run(&a),
        Some(Command::Features(a)) => crate::cli::commands::features::run(&a),
        Some(Command::Convert(a)) => crate::cli::commands::convert::run(&a),
        Some(Command::Search(a)) => crate::cli::commands::search::run(&a),
        Some(Command::Spot(a)) => crate::cli::commands::spot::run(&a),
        Some(Command::Watch(a)) => crate::cli::commands::watch::run(&a),
        Some(Command::EvalSpot(a)) => crate::cli::commands::eval_spot::run(&a),
        Some(Command::Eval(a)) => crate::cli::commands::eval::run(&a),
        Some(Command::Classify(a)) => crate::cli::commands::classify::run(&a),
        Some(Command::Templates(c)) => crate::cli::commands::templates::run(&c),
        Some(Command::Embed(a)) => crate::cli::commands::embed::run(&a),
    }
}

fn is_broken_pipe(e: &Error) -> bool {
    e.cause()
        .downcast_ref::<io::Error>()
        .is_some_and(|io| io.kind() == io::ErrorKind::BrokenPipe)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_debug_assert() {
        Cli::command().debug_assert();
    }
}
