//! A store's runs against reference runs of another simulator (ARGoS
//! running the authors' code), condition by condition.

use std::path::PathBuf;

use roost_report::compare::{
    comparison_table, comparison_text, pooled, pooled_table, write_comparison, Comparison,
};
use roost_report::flock_compare::{compare_flocking, flock_table, is_flocking, FlockComparison};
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
    /// One comparison per aggregation reference file and matching cell.
    pub comparisons: Vec<Comparison>,
    /// Their per-condition table.
    pub table: Table,
    /// The conditions pooled by profile (compare-pooled.csv).
    pub pooled: Table,
    /// One comparison per flocking reference file and matching cell.
    pub flocking: Vec<FlockComparison>,
    /// Their table (compare-flocking.csv).
    pub flocking_table: Table,
    /// The per-condition and pooled tables as text (compare.txt).
    pub text: String,
    /// The files written under `out`.
    pub files: Vec<PathBuf>,
}

/// Compares every reference file with the store's cells of the same set-up:
/// aggregation references (scripts/argos/harness.py) and flocking ones
/// (scripts/argos/flocking.py, told apart by their set-up line), each with
/// its own tests.
pub fn compare(opts: &CompareOptions, _observe: Observer) -> Result<Comparisons> {
    if let Some(out) = &opts.out {
        check_writable(out)?;
    }
    let (flock_refs, aggregation_refs): (Vec<PathBuf>, Vec<PathBuf>) =
        (opts.references.iter().cloned()).partition(|p| is_flocking(p));
    let comparisons = if aggregation_refs.is_empty() {
        Vec::new()
    } else {
        roost_report::compare::compare(&opts.store, &aggregation_refs)?
    };
    let flocking = if flock_refs.is_empty() {
        Vec::new()
    } else {
        compare_flocking(&opts.store, &flock_refs)?
    };
    let table = comparison_table(&comparisons);
    let pooled = pooled_table(&pooled(&comparisons));
    let flocking_table = flock_table(&flocking);
    let mut text = String::new();
    if !comparisons.is_empty() {
        text.push_str(&comparison_text(&comparisons));
    }
    if !flocking.is_empty() {
        if !text.is_empty() {
            text.push('\n');
        }
        text.push_str(&flocking_table.to_text());
    }
    let mut files = Vec::new();
    if let Some(out) = &opts.out {
        if !comparisons.is_empty() {
            files.extend(write_comparison(&comparisons, out)?);
        }
        if !flocking.is_empty() {
            roost_io::check_folder(out).map_err(roost_report::ReportError::from)?;
            std::fs::create_dir_all(out).map_err(|cause| roost_report::ReportError::Io {
                path: out.clone(),
                cause,
            })?;
            for (name, body) in [
                ("compare-flocking.txt", flocking_table.to_text()),
                ("compare-flocking.csv", flocking_table.to_csv()),
            ] {
                let path = out.join(name);
                roost_io::write(&path, body).map_err(roost_report::ReportError::from)?;
                files.push(path);
            }
        }
    }
    Ok(Comparisons {
        comparisons,
        table,
        pooled,
        flocking,
        flocking_table,
        text,
        files,
    })
}
