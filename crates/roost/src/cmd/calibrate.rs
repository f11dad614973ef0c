//! `roost calibrate`: which of the documented settings (docs/MODEL.md §8)
//! produced the published figures? Screening, refinement, confirmation and
//! the held-out check, each a resumable sweep under `--out`. The work is
//! `roost_pipeline::calibrate`; this module maps the flags onto its options.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use roost_pipeline::CalibrateOptions;
use roost_report::calibrate::Reading;

use super::report::command_line;
use crate::error::{Error, Result};

/// Flags of `roost calibrate`.
#[derive(Args)]
pub struct CalibrateArgs {
    /// Folder for the stage stores and the results.
    #[arg(long, value_name = "DIR", default_value = "roost-out/calibration")]
    pub out: PathBuf,
    /// The results to fit (TOML, as crates/roost-report/data/published.toml);
    /// default: the paper's published counts and claims, built in.
    #[arg(long, value_name = "FILE")]
    pub target: Option<PathBuf>,
    /// Runs per cell in the screening stage.
    #[arg(long, default_value_t = 20)]
    pub screen_runs: u32,
    /// Runs per cell in the refinement stage.
    #[arg(long, default_value_t = 40)]
    pub refine_runs: u32,
    /// Runs per cell in the confirmation and held-out stages.
    #[arg(long, default_value_t = 60)]
    pub confirm_runs: u32,
    /// Factors freed in the refinement stage.
    #[arg(long, default_value_t = 4)]
    pub refine_factors: usize,
    /// The reading of the published claims that ranks the configurations;
    /// both are scored and written.
    #[arg(long, value_enum, default_value = "drawn")]
    pub reading: ReadingArg,
    /// Run length, ticks (shorter only for a trial of the pipeline).
    #[arg(long, default_value_t = 100_000)]
    pub ticks: u64,
    /// Worker threads; 0 = all cores; at most 4 per core (and 1024).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub jobs: usize,
    /// No progress bar or log lines.
    #[arg(long)]
    pub quiet: bool,
    /// Score the configurations of stores already swept (any plan with the
    /// fit's arena I cells), both readings with 90 % intervals, instead of
    /// calibrating; writes nothing.
    #[arg(long, value_name = "STORE", num_args = 1.., conflicts_with_all = ["out", "screen_runs", "refine_runs", "confirm_runs", "refine_factors", "reading", "ticks", "jobs"])]
    pub score: Vec<PathBuf>,
}

/// How the published claims are read (docs/VALIDATION.md §2).
#[derive(Clone, Copy, ValueEnum)]
pub enum ReadingArg {
    /// As the authors' plotting script counts and draws them.
    Drawn,
    /// "More than 90 %" and "every run", as the text says them.
    Strict,
}

/// Runs `roost calibrate`.
pub fn main(a: CalibrateArgs) -> Result<()> {
    if !a.score.is_empty() {
        let (_, text) = roost_pipeline::score_stores(&a.score, a.target.as_deref())?;
        super::out_raw(&text)?;
        return Ok(());
    }
    let opts = CalibrateOptions {
        out: a.out,
        target: a.target,
        screen_runs: a.screen_runs,
        refine_runs: a.refine_runs,
        confirm_runs: a.confirm_runs,
        refine_factors: a.refine_factors,
        reading: match a.reading {
            ReadingArg::Drawn => Reading::Drawn,
            ReadingArg::Strict => Reading::Strict,
        },
        ticks: a.ticks,
        jobs: a.jobs,
        command: command_line(),
    };
    let observe = crate::progress::on_stderr(a.quiet);
    let c = roost_pipeline::calibrate(&opts, &observe, &crate::signal::interrupt_token())?;
    if c.interrupted {
        return Err(Error::interrupted(
            "calibration interrupted; rerun the same command to continue",
        ));
    }
    super::out_raw(&c.summary)?;
    Ok(())
}
