//! `roost study`: a plan's whole study in one command — the sweep
//! (resumable: rerunning continues where it stopped) and the report, whose
//! study page draws what the plan varies, under one folder. The example
//! studies of plans/ (best-of-n, conflict, perception-leave) run this way,
//! `--quick` with their `[quick]` sections. The work is
//! `roost_pipeline::study`.

use std::path::PathBuf;

use clap::Args;
use roost_input::plan::Plan;
use roost_pipeline::StudyOptions;

use super::report::{command_line, print_summary};
use crate::error::{Error, Result};

/// Flags of `roost study`.
#[derive(Args)]
pub struct StudyArgs {
    /// The plan file (TOML).
    #[arg(long, value_name = "FILE.toml")]
    pub plan: PathBuf,
    /// The plan's quick variant: its `[quick]` section (fewer runs per
    /// cell, the first replicates of the full study).
    #[arg(long)]
    pub quick: bool,
    /// Output folder: roost.sqlite and report/.
    #[arg(long, value_name = "DIR", default_value = "roost-out/study")]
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
    /// Skip the sweep and only rebuild the report from what the store holds.
    #[arg(long)]
    pub report_only: bool,
    /// No progress bar or log lines.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `roost study`.
pub fn main(a: StudyArgs) -> Result<()> {
    let mut plan = Plan::from_file(&a.plan)?;
    if a.quick {
        plan = plan.quick()?;
    }
    let name = plan.name.clone().unwrap_or_else(|| "plan".into());
    let opts = StudyOptions {
        plan,
        out: a.out,
        jobs: a.jobs,
        report_only: a.report_only,
        command: command_line(),
    };
    let observe = crate::progress::on_stderr(a.quiet);
    let outcome = roost_pipeline::study(&opts, &observe, &crate::signal::interrupt_token())?;
    if outcome.interrupted() {
        return Err(Error::interrupted(
            "study interrupted; rerun the same command to continue",
        ));
    }
    if let Some(summary) = &outcome.report {
        print_summary(summary)?;
    }
    if !a.quiet {
        note!("roost study {name}: {:.1} s in all", outcome.seconds);
    }
    Ok(())
}
