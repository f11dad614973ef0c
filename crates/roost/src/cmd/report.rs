//! `roost report`: the HTML report (figures, tables, CSV, validation of the
//! published claims, the ODE page) of any results store. The work is
//! `roost_pipeline::report`; this module parses flags and prints what was
//! written.

use std::path::PathBuf;

use clap::Args;
use roost_core::Experiment;
use roost_pipeline::{ReportRequest, ReportSummary};

use crate::error::Result;

/// Flags of `roost report`.
#[derive(Args)]
pub struct ReportArgs {
    /// The results store (SQLite) of a sweep.
    #[arg(long, value_name = "FILE.sqlite")]
    pub store: PathBuf,
    /// Folder for index.html, figures/ and data/.
    #[arg(long, value_name = "DIR", default_value = "roost-out/report")]
    pub out: PathBuf,
    /// Arena of the time-course figure: I, II or III (or 1, 2, 3).
    #[arg(long, value_name = "ARENA", default_value = "I", value_parser = parse_arena)]
    pub time_course_arena: Experiment,
    /// Swarm size of the time-course figure.
    #[arg(long, value_name = "N", default_value_t = 100)]
    pub time_course_robots: u32,
    /// Leave out the page of the ODE models against the simulation (drawn
    /// when the store covers arena I: fits, FSM model, confrontation).
    #[arg(long)]
    pub no_ode: bool,
    /// Bootstrap replicates of the ODE page's fits.
    #[arg(long, value_name = "B", default_value_t = 200)]
    pub ode_bootstrap: usize,
    /// No log lines.
    #[arg(long)]
    pub quiet: bool,
}

/// Parses "I", "II", "III" or 1, 2, 3.
pub fn parse_arena(s: &str) -> Result<Experiment, String> {
    match s.trim().to_ascii_uppercase().as_str() {
        "I" | "1" => Ok(Experiment::I),
        "II" | "2" => Ok(Experiment::II),
        "III" | "3" => Ok(Experiment::III),
        _ => Err(format!("{s:?}: expected I, II or III")),
    }
}

/// The command line as typed, quoted where a shell would need it.
pub fn command_line() -> String {
    std::env::args()
        .map(|a| {
            if !a.is_empty()
                && a.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+".contains(c))
            {
                a
            } else {
                format!("'{}'", a.replace('\'', "'\\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Prints what a report holds: runs, files and claims, then its page.
pub fn print_summary(summary: &ReportSummary) -> Result<()> {
    out!(
        "report: {} runs, {} files; claims {}",
        summary.runs,
        summary.files.len(),
        roost_report::validate::Tally::both_readings(&summary.checks)
    );
    out!("{}", summary.index.display());
    Ok(())
}

/// Runs `roost report`.
pub fn main(a: ReportArgs) -> Result<()> {
    let req = ReportRequest {
        store: a.store,
        out: a.out,
        time_course_arena: a.time_course_arena,
        time_course_robots: a.time_course_robots,
        ode_page: !a.no_ode,
        ode_bootstrap: a.ode_bootstrap,
        command: command_line(),
    };
    let observe = crate::progress::on_stderr(a.quiet);
    let summary = roost_pipeline::report(&req, &observe)?;
    print_summary(&summary)
}
