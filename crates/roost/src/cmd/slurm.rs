//! `roost slurm`: write (and optionally submit) an sbatch job array that
//! runs a plan as K shards, one array task each.

use std::path::PathBuf;

use crate::error::{Context, Result};
use clap::Args;
use roost_sweep::slurm::{job_name, submit, write_job, SlurmJob};

use crate::cmd::sweep::PlanArgs;

/// `roost slurm` options.
#[derive(Args, Debug)]
pub struct SlurmArgs {
    #[command(flatten)]
    pub plan: PlanArgs,
    /// Number of shards (array tasks 0..K-1), from 1 to the plan's runs.
    #[arg(long, value_name = "K", allow_negative_numbers = true)]
    pub shards: u32,
    /// Folder for the plan, the script, the shard stores and the logs.
    #[arg(long, value_name = "DIR", default_value = "roost-out/slurm")]
    pub store_dir: PathBuf,
    /// CPUs per array task (the sweep's --jobs inside the task), at least 1.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub cpus_per_task: u32,
    /// Slurm partition (letters, digits, '.', '_', '-'; several
    /// comma-separated).
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit per task, in a Slurm format: minutes, minutes:seconds,
    /// hours:minutes:seconds, days-hours, days-hours:minutes or
    /// days-hours:minutes:seconds (e.g. 02:00:00).
    #[arg(long)]
    pub time: Option<String>,
    /// Submit the script with sbatch and print the job id.
    #[arg(long)]
    pub submit: bool,
    /// With --submit: wait until every task has ended (sbatch --wait);
    /// fails if any task failed.
    #[arg(long, requires = "submit")]
    pub wait: bool,
}

pub fn main(args: SlurmArgs) -> Result<()> {
    if args.shards == 0 {
        crate::bail!("--shards 0: expected at least 1");
    }
    let plan = args.plan.plan()?;
    let cwd = std::env::current_dir().context("cannot read the current folder")?;
    let dir = cwd.join(&args.store_dir);
    let roost = std::env::current_exe()
        .and_then(|p| p.canonicalize())
        .context("cannot locate the roost binary")?;
    let job = SlurmJob {
        dir,
        shards: args.shards,
        roost,
        cpus_per_task: args.cpus_per_task,
        partition: args.partition.clone(),
        time: args.time.clone(),
        job_name: plan
            .name
            .as_deref()
            .map_or("roost-sweep".into(), |n| job_name(&format!("roost-{n}"))),
    };
    let files = write_job(&plan, &job)?;
    note!(
        "slurm: {} runs in {} shards: {} (logs in {}/logs)",
        plan.total_runs(),
        args.shards,
        files.script.display(),
        files.dir.display()
    );
    note!("slurm: after the job, merge with: {}", files.merge_command);
    if args.submit {
        let id = submit(&files.script, args.wait)?;
        out!("{id}");
    } else {
        note!("slurm: submit with: sbatch {}", files.script.display());
    }
    Ok(())
}
