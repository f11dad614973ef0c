//! `roost sweep`: run a preset or a plan file into a results store,
//! resuming whatever is already there.

use std::path::PathBuf;

use clap::Args;
use roost_input::plan::{Plan, PlanSource};
use roost_pipeline::SweepRequest;

use super::report::command_line;
use crate::bail;
use crate::cmd::run::ProfileArg;
use crate::error::{Error, Result};

/// Where a sweep's runs come from: a named preset or a plan file.
#[derive(Args, Clone, Debug)]
pub struct PlanArgs {
    /// The study grid of the paper: `paper` (19,800 runs) or `quick` (20
    /// runs per cell, 1,980 runs).
    #[arg(
        long,
        value_name = "NAME",
        required_unless_present = "plan",
        conflicts_with = "plan"
    )]
    pub preset: Option<String>,
    /// A plan file (TOML): base scenario, axes, replicates, master seed.
    #[arg(long, value_name = "FILE.toml")]
    pub plan: Option<PathBuf>,
    /// Parameter profile of every run [default: paper, or the plan's].
    #[arg(long, value_enum)]
    pub profile: Option<ProfileArg>,
    /// The plan's quick variant (its `[quick]` section).
    #[arg(long, requires = "plan")]
    pub quick: bool,
}

impl PlanArgs {
    /// The validated plan (loaded as Python's `roost.sweep` loads it).
    pub fn plan(&self) -> Result<Plan> {
        let source = match (&self.preset, &self.plan) {
            (Some(name), _) => PlanSource::Preset(name.clone()),
            (None, Some(path)) => PlanSource::File(path.clone()),
            (None, None) => bail!("give --preset paper|quick or --plan FILE.toml"),
        };
        Ok(source.load(self.profile.map(Into::into), self.quick)?)
    }
}

/// `I/K`: shard I of K.
pub fn parse_shard(s: &str) -> std::result::Result<(u32, u32), String> {
    let bad = || format!("`{s}`: expected I/K with 0 <= I < K, e.g. 0/4");
    let (i, k) = s.split_once('/').ok_or_else(bad)?;
    let i: u32 = i.trim().parse().map_err(|_| bad())?;
    let k: u32 = k.trim().parse().map_err(|_| bad())?;
    if k == 0 || i >= k {
        return Err(bad());
    }
    Ok((i, k))
}

/// `roost sweep` options.
#[derive(Args, Debug)]
pub struct SweepArgs {
    #[command(flatten)]
    pub plan: PlanArgs,
    /// The results store (SQLite); created if absent, resumed if present.
    #[arg(
        long,
        value_name = "FILE.sqlite",
        default_value = "roost-out/roost.sqlite"
    )]
    pub store: PathBuf,
    /// Worker threads; 0 = all cores; at most 4 per core (and 1024).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub jobs: usize,
    /// Run only shard I of K (run ids congruent to I modulo K).
    #[arg(long, value_name = "I/K", value_parser = parse_shard)]
    pub shard: Option<(u32, u32)>,
    /// No progress bar or log lines.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `roost sweep`.
pub fn main(args: SweepArgs) -> Result<()> {
    let plan = args.plan.plan()?;
    let req = SweepRequest {
        jobs: args.jobs,
        shard: args.shard,
        command: command_line(),
    };
    let observe = crate::progress::on_stderr(args.quiet);
    let s = roost_pipeline::sweep(
        &plan,
        &args.store,
        &req,
        &observe,
        &crate::signal::interrupt_token(),
    )?;
    if !args.quiet {
        let shard = args
            .shard
            .map_or(String::new(), |(i, k)| format!(" of shard {i}/{k}"));
        note!(
            "sweep: {}/{} runs{shard} in {} ({} now, {} already there) in {:.1} s",
            s.already_present + s.done_now,
            s.total,
            args.store.display(),
            s.done_now,
            s.already_present,
            s.wall_seconds
        );
    }
    if s.interrupted {
        return Err(Error::interrupted(format!(
            "sweep interrupted; rerun the same command to run the {} missing runs",
            s.total - s.already_present - s.done_now
        )));
    }
    Ok(())
}
