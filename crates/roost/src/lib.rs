//! `roost`: the command-line front end, as a library so that a program
//! can register its own controllers ([`roost_core::registry`]) and then
//! be the whole of `roost` ([`main`]): `examples/beeclust` does this. Thin by design: every subcommand parses
//! its flags into a validated settings value and hands it to a library crate.
//! Errors are printed once, as a chain, and end the process with the code
//! of ARCHITECTURE.md's error policy, which each error's class decides
//! (`error::Error::code`); nothing here panics on bad input or on a
//! failed stderr.
#![forbid(unsafe_code)]
// The doc comments of the flag structs are clap's `--help` text, written
// for a terminal (`[::1]`, `<vary>`), not rustdoc's Markdown.
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]

/// `eprintln!` that never panics: a failed stderr (`2>/dev/full`, a full
/// log file system under Slurm) must not stop a command or lose its
/// results, so messages to it are best effort.
macro_rules! note {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($arg)*);
    }};
}

mod cmd;
mod error;
mod progress;
mod signal;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// roost: self-organised aggregation of foot-bot swarms with informed robots.
#[derive(Parser)]
#[command(name = "roost", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate one run and print its result.
    Run(cmd::run::RunArgs),
    /// Analyse the macroscopic ODE model (equilibria, bifurcations, fold curves).
    #[command(subcommand)]
    Ode(cmd::ode::OdeCommand),
    /// Watch and steer a run live in the browser, or replay a recorded one.
    View(cmd::view::ViewArgs),
    /// Render a run to an animated GIF (and PNG frames), without a display.
    Render(cmd::render::RenderArgs),
    /// Run the whole study: sweep, ODE diagrams and report (resumable).
    Paper(cmd::paper::PaperArgs),
    /// Run a plan's study: sweep and report with its study page (resumable).
    Study(cmd::study::StudyArgs),
    /// Build the HTML report (figures, tables, validation) of a results store.
    Report(cmd::report::ReportArgs),
    /// Set a store's runs against reference runs (ARGoS), condition by condition.
    Compare(cmd::compare::CompareArgs),
    /// Which documented settings produced the published figures (screening, refinement, held-out check).
    Calibrate(cmd::calibrate::CalibrateArgs),
    /// Measure simulator speed on this machine (use a release build).
    Bench(cmd::bench::BenchArgs),
    /// Run a sweep (preset study grid or plan file) into a resumable results store.
    Sweep(cmd::sweep::SweepArgs),
    /// Export a results store as tidy CSV or Parquet tables.
    Export(cmd::export::ExportArgs),
    /// Merge shard stores of one plan into one store.
    Merge(cmd::merge::MergeArgs),
    /// Write (and optionally submit) a Slurm job array running a plan in shards.
    Slurm(cmd::slurm::SlurmArgs),
}

/// The `roost` command line: parses the process's arguments, runs the
/// subcommand and returns its exit code (ARCHITECTURE.md's error policy).
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => cmd::run::main(args),
        Command::Ode(args) => cmd::ode::main(args),
        Command::View(args) => cmd::view::main(args),
        Command::Render(args) => cmd::render::main(args),
        Command::Paper(args) => cmd::paper::main(args),
        Command::Study(args) => cmd::study::main(args),
        Command::Report(args) => cmd::report::main(args),
        Command::Compare(args) => cmd::compare::main(args),
        Command::Calibrate(args) => cmd::calibrate::main(args),
        Command::Bench(args) => cmd::bench::main(args),
        Command::Sweep(args) => cmd::sweep::main(args),
        Command::Export(args) => cmd::export::main(args),
        Command::Merge(args) => cmd::merge::main(args),
        Command::Slurm(args) => cmd::slurm::main(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            let code = err.code();
            if code != 0 {
                note!("error: {err}");
            }
            ExitCode::from(code)
        }
    }
}
