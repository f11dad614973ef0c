//! `roost merge`: join shard stores of one plan into one store.

use std::path::PathBuf;

use crate::bail;
use crate::error::Result;
use clap::Args;

/// `roost merge` options.
#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The merged store (created if absent; an existing one must be of the
    /// same plan and gains what it lacks).
    #[arg(long, value_name = "FILE.sqlite")]
    pub out: PathBuf,
    /// Fail (exit 2) if any run of the plan is missing after the merge.
    #[arg(long)]
    pub complete: bool,
    /// Shard stores to merge.
    #[arg(value_name = "IN.sqlite", required = true)]
    pub inputs: Vec<PathBuf>,
}

pub fn main(args: MergeArgs) -> Result<()> {
    let r = roost_sweep::merge(&args.out, &args.inputs)?;
    let have = r.total_runs - r.missing.len() as u64;
    note!(
        "merge: {} stores into {}: {have}/{} runs ({} added now, {} duplicated and identical, {} missing)",
        r.inputs,
        args.out.display(),
        r.total_runs,
        r.added,
        r.duplicated,
        r.missing.len()
    );
    if !r.missing.is_empty() {
        let shown: Vec<String> = r.missing.iter().take(20).map(u64::to_string).collect();
        let more = if r.missing.len() > 20 { ", ..." } else { "" };
        note!("merge: missing run ids: {}{more}", shown.join(", "));
        if args.complete {
            bail!(
                "{} runs of the plan are missing from {}",
                r.missing.len(),
                args.out.display()
            );
        }
    }
    Ok(())
}
