//! `roost compare`: a store's runs against reference runs of another
//! simulator (ARGoS running the authors' code), condition by condition,
//! with Fisher and Kolmogorov–Smirnov tests and ECDF figures. The work is
//! `roost_pipeline::compare`.

use std::path::PathBuf;

use clap::Args;
use roost_pipeline::CompareOptions;

use crate::error::Result;

/// Flags of `roost compare`.
#[derive(Args)]
pub struct CompareArgs {
    /// The results store (SQLite) holding roost's runs of the conditions.
    #[arg(long, value_name = "FILE.sqlite")]
    pub store: PathBuf,
    /// Reference files (JSON Lines, one per condition, as
    /// scripts/argos/harness.py writes them).
    #[arg(long = "reference", value_name = "FILE.jsonl", required = true, num_args = 1..)]
    pub references: Vec<PathBuf>,
    /// Folder for compare.txt, compare.csv and the ECDF figures.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Runs `roost compare`.
pub fn main(args: CompareArgs) -> Result<()> {
    let opts = CompareOptions {
        store: args.store,
        references: args.references,
        out: args.out,
    };
    let c = roost_pipeline::compare(&opts, &crate::progress::on_stderr(false))?;
    super::out_raw(&c.text)?;
    if let Some(out) = &opts.out {
        note!(
            "roost compare: wrote {} files to {}",
            c.files.len(),
            out.display()
        );
    }
    Ok(())
}
