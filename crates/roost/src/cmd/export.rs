//! `roost export`: a store as tidy CSV or Parquet tables (runs, and series
//! in the file named like OUT with `.series` before the extension).

use std::path::PathBuf;

use crate::error::{Context, Result};
use clap::{Args, ValueEnum};
use roost_sweep::export::{export, Format};

/// Output formats, as the command line spells them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// Comma-separated values.
    Csv,
    /// Apache Parquet.
    Parquet,
}

/// `roost export` options.
#[derive(Args, Debug)]
pub struct ExportArgs {
    /// The results store to read.
    #[arg(long, value_name = "FILE.sqlite")]
    pub store: PathBuf,
    /// Output format.
    #[arg(long, value_enum)]
    pub format: FormatArg,
    /// The runs table; the series table goes to OUT with `.series` inserted
    /// before the extension.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

pub fn main(args: ExportArgs) -> Result<()> {
    let format = match args.format {
        FormatArg::Csv => Format::Csv,
        FormatArg::Parquet => Format::Parquet,
    };
    let s = export(&args.store, format, &args.out)
        .with_context(|| format!("exporting {}", args.store.display()))?;
    note!(
        "export: {} runs to {}, {} samples to {}",
        s.runs,
        s.runs_path.display(),
        s.samples,
        s.series_path.display()
    );
    Ok(())
}
