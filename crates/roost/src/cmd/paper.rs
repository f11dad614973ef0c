//! `roost paper`: the whole study in one command — the sweep of docs/MODEL.md §6
//! (resumable: rerunning continues where it stopped), the ODE bifurcation
//! diagrams of docs/MODEL.md §7, and the report with the validation of the
//! published claims, all under one folder. The work is
//! `roost_pipeline::paper`; this module maps the flags onto its options.

use std::path::PathBuf;

use clap::Args;
use roost_pipeline::PaperOptions;

use super::report::{command_line, print_summary};
use super::run::ProfileArg;
use crate::error::{Error, Result};

/// Flags of `roost paper`.
#[derive(Args)]
pub struct PaperArgs {
    /// The quick study: the same grid with 20 runs per cell (1,980 runs)
    /// instead of 200 (19,800).
    #[arg(long)]
    pub quick: bool,
    /// Parameter profile.
    #[arg(long, value_enum, default_value = "paper")]
    pub profile: ProfileArg,
    /// Output folder: roost.sqlite, ode/, report/.
    #[arg(long, value_name = "DIR", default_value = "roost-out")]
    pub out: PathBuf,
    /// Worker threads for the sweep; 0 = all cores; at most 4 per core
    /// (and 1024).
    #[arg(
        long,
        value_name = "J",
        default_value_t = 0,
        allow_negative_numbers = true
    )]
    pub jobs: usize,
    /// Skip the sweep and only rebuild the ODE diagrams and the report from
    /// what the store holds.
    #[arg(long)]
    pub report_only: bool,
    /// Bootstrap replicates of the ODE page's fits.
    #[arg(long, value_name = "B", default_value_t = 200)]
    pub ode_bootstrap: usize,
    /// Runs per cell instead of the grid's: a trial of the whole pipeline
    /// (the runs are the first replicates of the full study).
    #[arg(long, value_name = "R")]
    pub runs: Option<u32>,
    /// Run length in ticks instead of 100,000: a trial of the pipeline.
    #[arg(long, value_name = "T")]
    pub ticks: Option<u64>,
    /// No progress bar or log lines.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `roost paper`.
pub fn main(a: PaperArgs) -> Result<()> {
    let opts = PaperOptions {
        quick: a.quick,
        profile: a.profile.into(),
        out: a.out,
        jobs: a.jobs,
        report_only: a.report_only,
        ode_bootstrap: a.ode_bootstrap,
        runs_per_cell: a.runs,
        ticks: a.ticks,
        command: command_line(),
    };
    let observe = crate::progress::on_stderr(a.quiet);
    let outcome = roost_pipeline::paper(&opts, &observe, &crate::signal::interrupt_token())?;
    if outcome.interrupted() {
        return Err(Error::interrupted(
            "study interrupted; rerun the same command to continue",
        ));
    }
    if let Some(summary) = &outcome.report {
        print_summary(summary)?;
    }
    if !a.quiet {
        note!("roost paper: {:.1} s in all", outcome.seconds);
    }
    Ok(())
}
