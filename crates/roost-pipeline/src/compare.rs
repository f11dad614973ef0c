//! A store's runs against reference runs of another simulator (ARGoS
//! running the authors' code), condition by condition.

use std::path::PathBuf;

use roost_report::compare::{
    comparison_table, comparison_text, pooled, pooled_table, write_comparison, Comparison,
};
use roost_report::Table;

use crate::{check_writable, Observer, Result};

/// What to compare.
#[derive(Clone, Debug, Default)]
pub struct CompareOptions {
    /// The results store holding roost's runs of the conditions.
    pub store: PathBuf,
    /// Reference files (JSON Lines, one per condition).
    pub references: Vec<PathBuf>,
    /// Folder for compare.txt, compare.csv and the ECDF figures, if any.
    pub out: Option<PathBuf>,
}

/// What [`compare`] found and wrote.
#[derive(Clone, Debug)]
pub struct Comparisons {
    /// One comparison per reference file and matching cell.
    pub comparisons: Vec<Comparison>,
    /// Their per-condition table.
    pub table: Table,
    /// The conditions pooled by profile (compare-pooled.csv).
    pub pooled: Table,
    /// The per-condition and pooled tables as text (compare.txt).
    pub text: String,
    /// The files written under `out`.
    pub files: Vec<PathBuf>,
}

/// Compares every reference file with the store's cells of the same set-up.
pub fn compare(opts: &CompareOptions, _observe: Observer) -> Result<Comparisons> {
    if let Some(out) = &opts.out {
        check_writable(out)?;
    }
    let comparisons = roost_report::compare::compare(&opts.store, &opts.references)?;
    let table = comparison_table(&comparisons);
    let text = comparison_text(&comparisons);
    let pooled = pooled_table(&pooled(&comparisons));
    let files = match &opts.out {
        Some(out) => write_comparison(&comparisons, out)?,
        None => Vec::new(),
    };
    Ok(Comparisons {
        comparisons,
        table,
        pooled,
        text,
        files,
    })
}
