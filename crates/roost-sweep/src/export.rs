//! Export of a store as tidy tables for tools that do not read SQLite:
//! `runs` (one row per run) to OUT and `series` (one row per run × sample)
//! to OUT with `.series` inserted before the extension (`out.csv` →
//! `out.series.csv`, `out.parquet` → `out.series.parquet`).
//!
//! Runs columns: run_id, run_key, cell, arena, robots, informed,
//! informed_count, profile, replicate, seed, ticks, sample_every, one column
//! per further axis (named by its key), phi_b, phi_w, first_tick_over_90
//! (empty if never), winner (the kind of a > 90 % aggregate at the end,
//! empty for none), then per kind met in the store (in order of first
//! appearance) `phi_<kind>` and `largest_<kind>` (empty where a run's arena
//! lacks the kind), site_0.. (final counts; empty where an arena has fewer
//! sites), site_colours (the kind of each site, `black;white;...`; the name kept from before kinds), wall_seconds (last, so that
//! timing is easy to drop when comparing exports).
//! Series columns: run_id, tick, phi_b, phi_w, `phi_<kind>`..., site_0...
//!
//! Safety of the outputs: both go through roost-io's output guard, before
//! anything is written: never the store or another SQLite database (nor a
//! journal of one), a device, a FIFO, a socket or a folder, links followed;
//! and the two may not land on one file. Each table is written to a
//! temporary file beside its output and renamed into place once both are
//! complete, so an existing output is either replaced whole or left as it
//! was.

use std::io::Write;
use std::path::{Path, PathBuf};
#[cfg(feature = "parquet")]
use std::sync::Arc;

#[cfg(feature = "parquet")]
use arrow_array::builder::{Float64Builder, UInt32Builder, UInt64Builder};
#[cfg(feature = "parquet")]
use arrow_array::{ArrayRef, RecordBatch};
#[cfg(feature = "parquet")]
use arrow_schema::{DataType, Field, Schema};

#[cfg(feature = "parquet")]
use roost_store::record::TidyData;
use roost_store::record::{kind_names, tidy_runs, TidyColumn};
use roost_store::{RunRow, StoreError};

/// Output formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Comma-separated values with a header row.
    Csv,
    /// Apache Parquet (Snappy-compressed; the `parquet` feature).
    #[cfg(feature = "parquet")]
    Parquet,
}

/// What an export wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExportSummary {
    /// The runs table.
    pub runs_path: PathBuf,
    /// The series table.
    pub series_path: PathBuf,
    /// Rows in the runs table.
    pub runs: u64,
    /// Rows in the series table.
    pub samples: u64,
}

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// Reading the store failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// Writing an output file failed.
    #[error("cannot write {path}: {cause}")]
    Io {
        /// The output file.
        path: String,
        /// The operating system's error.
        cause: std::io::Error,
    },
    /// Parquet encoding failed.
    #[error("cannot write {path}: {message}")]
    Parquet {
        /// The output file.
        path: String,
        /// The encoder's message.
        message: String,
    },
    /// An output refused by the output guard, or an operating-system
    /// failure while writing it.
    #[error(transparent)]
    Output(#[from] roost_io::IoError),
    /// An output path that must not be written (the store, another
    /// database, the other output): nothing was written.
    #[error("refusing to write {path}: {why}")]
    Refused {
        /// The output path as given.
        path: String,
        /// What it resolves to and why that is refused.
        why: String,
    },
}

/// `out` with `.series` inserted before its extension.
pub fn series_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match out.extension() {
        Some(ext) => format!("{stem}.series.{}", ext.to_string_lossy()),
        None => format!("{stem}.series"),
    };
    out.with_file_name(name)
}

/// The largest count over the sites of kind `name` (`None`: no such site).
fn largest_of(counts: &[u32], site_kinds: &[String], name: &str) -> Option<u32> {
    counts
        .iter()
        .zip(site_kinds)
        .filter(|(_, k)| k.as_str() == name)
        .map(|(&c, _)| c)
        .max()
}

/// Φ of kind `name` in one sample; Phi_b and Phi_w are 0 without sites.
fn phi_of(counts: &[u32], r: &RunRow, name: &str) -> Option<f64> {
    largest_of(counts, &r.site_kinds, name).map(|c| f64::from(c) / f64::from(r.robots))
}

fn csv_field(s: &str) -> String {
    roost_io::csv_cell(s)
}

/// Writes the store at `store` as two tables (see the module docs).
pub fn export(store: &Path, format: Format, out: &Path) -> Result<ExportSummary, ExportError> {
    let reader = roost_store::Reader::open(store)?;
    let series_out = series_path(out);
    check_outputs(store, out, &series_out)?;
    let rows = reader.runs()?;
    let table = tidy_runs(&rows);
    let kinds = kind_names(&rows);
    let max_sites = rows.iter().map(|r| r.final_counts.len()).max().unwrap_or(0);
    let mut runs_file = roost_io::OutputFile::create(out)?;
    let mut series_file = roost_io::OutputFile::create(&series_out)?;
    let samples = match format {
        Format::Csv => {
            write_runs_csv(&table, rows.len(), &mut runs_file, out)?;
            write_series_csv(
                &reader,
                &rows,
                &kinds,
                max_sites,
                &mut series_file,
                &series_out,
            )?
        }
        #[cfg(feature = "parquet")]
        Format::Parquet => {
            write_runs_parquet(&table, &mut runs_file, out)?;
            write_series_parquet(
                &reader,
                &rows,
                &kinds,
                max_sites,
                &mut series_file,
                &series_out,
            )?
        }
    };
    // Both tables are complete: only now does either replace an output.
    runs_file.commit()?;
    series_file.commit()?;
    Ok(ExportSummary {
        runs_path: out.to_path_buf(),
        series_path: series_out,
        runs: rows.len() as u64,
        samples,
    })
}

/// Checks both outputs through the output guard (roost-io: never a
/// store, another database, a device, a FIFO or a folder) and refuses two
/// outputs that land on one file.
fn check_outputs(store: &Path, out: &Path, series_out: &Path) -> Result<(), ExportError> {
    // The store itself, first, with the plainest message.
    let store_real = roost_io::resolve(store).ok();
    for given in [out, series_out] {
        let real = roost_io::resolve(given).ok();
        if real.is_some() && real == store_real {
            let shown = match &real {
                Some(r) if r.as_path() != given => format!(" (it resolves to {})", r.display()),
                _ => String::new(),
            };
            return Err(ExportError::Refused {
                path: given.display().to_string(),
                why: format!("it is the store being exported{shown}; choose another --out"),
            });
        }
    }
    let runs_real = roost_io::check_file(out)?;
    let series_real = roost_io::check_file(series_out)?;
    if runs_real == series_real {
        return Err(ExportError::Refused {
            path: series_out.display().to_string(),
            why: format!(
                "the runs table goes to {} too (both resolve to {}); choose another --out",
                out.display(),
                runs_real.display()
            ),
        });
    }
    Ok(())
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> ExportError + '_ {
    move |cause| ExportError::Io {
        path: path.display().to_string(),
        cause,
    }
}

/// The tidy runs table (roost_store::record::tidy_runs) as CSV.
fn write_runs_csv(
    table: &[TidyColumn],
    rows: usize,
    w: &mut roost_io::OutputFile,
    out: &Path,
) -> Result<(), ExportError> {
    let e = io_err(out);
    let header: Vec<String> = table.iter().map(|c| csv_field(&c.name)).collect();
    writeln!(w, "{}", header.join(",")).map_err(&e)?;
    for i in 0..rows {
        let f: Vec<String> = table.iter().map(|c| csv_field(&c.data.csv(i))).collect();
        writeln!(w, "{}", f.join(",")).map_err(&e)?;
    }
    w.flush().map_err(&e)
}

fn write_series_csv(
    reader: &roost_store::Reader,
    rows: &[RunRow],
    kinds: &[String],
    max_sites: usize,
    w: &mut roost_io::OutputFile,
    out: &Path,
) -> Result<u64, ExportError> {
    let e = io_err(out);
    write!(w, "run_id,tick,phi_b,phi_w").map_err(&e)?;
    for k in kinds {
        write!(w, ",{}", csv_field(&format!("phi_{k}"))).map_err(&e)?;
    }
    for k in 0..max_sites {
        write!(w, ",site_{k}").map_err(&e)?;
    }
    writeln!(w).map_err(&e)?;
    let mut n = 0;
    for r in rows {
        let s = reader.series(r.run_id)?;
        for i in 0..s.len() {
            let counts = s.sample(i);
            let b = phi_of(counts, r, "black").unwrap_or(0.0);
            let p = phi_of(counts, r, "white").unwrap_or(0.0);
            write!(w, "{},{},{b:?},{p:?}", r.run_id, s.ticks[i]).map_err(&e)?;
            for k in kinds {
                match phi_of(counts, r, k) {
                    Some(v) => write!(w, ",{v:?}"),
                    None => write!(w, ","),
                }
                .map_err(&e)?;
            }
            for k in 0..max_sites {
                match counts.get(k) {
                    Some(c) => write!(w, ",{c}"),
                    None => write!(w, ","),
                }
                .map_err(&e)?;
            }
            writeln!(w).map_err(&e)?;
            n += 1;
        }
    }
    w.flush().map_err(&e)?;
    Ok(n)
}

#[cfg(feature = "parquet")]
fn pq_err(path: &Path) -> impl Fn(parquet::errors::ParquetError) -> ExportError + '_ {
    move |err| ExportError::Parquet {
        path: path.display().to_string(),
        message: err.to_string(),
    }
}

#[cfg(feature = "parquet")]
fn arrow_err(path: &Path) -> impl Fn(arrow_schema::ArrowError) -> ExportError + '_ {
    move |err| ExportError::Parquet {
        path: path.display().to_string(),
        message: err.to_string(),
    }
}

#[cfg(feature = "parquet")]
fn parquet_writer<'a>(
    file: &'a mut roost_io::OutputFile,
    out: &Path,
    schema: Arc<Schema>,
) -> Result<parquet::arrow::ArrowWriter<&'a mut roost_io::OutputFile>, ExportError> {
    let props = parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::SNAPPY)
        .build();
    parquet::arrow::ArrowWriter::try_new(file, schema, Some(props)).map_err(pq_err(out))
}

/// The tidy runs table (roost_store::record::tidy_runs) as Parquet: each
/// column typed by its data, nullable where any run lacks a value.
#[cfg(feature = "parquet")]
fn write_runs_parquet(
    table: &[TidyColumn],
    file: &mut roost_io::OutputFile,
    out: &Path,
) -> Result<(), ExportError> {
    let mut fields = Vec::with_capacity(table.len());
    let mut cols: Vec<ArrayRef> = Vec::with_capacity(table.len());
    for c in table {
        let (kind, array): (DataType, ArrayRef) = match &c.data {
            TidyData::U32(v) => (
                DataType::UInt32,
                Arc::new(arrow_array::UInt32Array::from(v.clone())),
            ),
            TidyData::U64(v) => (
                DataType::UInt64,
                Arc::new(arrow_array::UInt64Array::from(v.clone())),
            ),
            TidyData::F64(v) => (
                DataType::Float64,
                Arc::new(arrow_array::Float64Array::from(v.clone())),
            ),
            TidyData::Num(v) => (
                DataType::Float64,
                Arc::new(arrow_array::Float64Array::from(
                    v.iter()
                        .map(|x| x.as_ref().and_then(serde_json::Number::as_f64))
                        .collect::<Vec<_>>(),
                )),
            ),
            TidyData::Text(v) => (
                DataType::Utf8,
                Arc::new(arrow_array::StringArray::from(v.clone())),
            ),
        };
        fields.push(Field::new(&c.name, kind, c.data.has_gaps()));
        cols.push(array);
    }
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(Arc::clone(&schema), cols).map_err(arrow_err(out))?;
    let mut w = parquet_writer(file, out, schema)?;
    w.write(&batch).map_err(pq_err(out))?;
    w.close().map_err(pq_err(out))?;
    Ok(())
}

#[cfg(feature = "parquet")]
fn write_series_parquet(
    reader: &roost_store::Reader,
    rows: &[RunRow],
    kinds: &[String],
    max_sites: usize,
    file: &mut roost_io::OutputFile,
    out: &Path,
) -> Result<u64, ExportError> {
    let mut fields = vec![
        Field::new("run_id", DataType::UInt64, false),
        Field::new("tick", DataType::UInt64, false),
        Field::new("phi_b", DataType::Float64, false),
        Field::new("phi_w", DataType::Float64, false),
    ];
    for k in kinds {
        fields.push(Field::new(format!("phi_{k}"), DataType::Float64, true));
    }
    for k in 0..max_sites {
        fields.push(Field::new(format!("site_{k}"), DataType::UInt32, true));
    }
    let schema = Arc::new(Schema::new(fields));
    let mut w = parquet_writer(file, out, Arc::clone(&schema))?;
    let mut n = 0u64;
    // Batches of runs keep memory bounded for the full study.
    for chunk in rows.chunks(256) {
        let (mut id, mut tick, mut pb, mut pw) = (
            UInt64Builder::new(),
            UInt64Builder::new(),
            Float64Builder::new(),
            Float64Builder::new(),
        );
        let mut sites: Vec<UInt32Builder> = (0..max_sites).map(|_| UInt32Builder::new()).collect();
        let mut per_kind: Vec<Float64Builder> =
            kinds.iter().map(|_| Float64Builder::new()).collect();
        for r in chunk {
            let s = reader.series(r.run_id)?;
            for i in 0..s.len() {
                let counts = s.sample(i);
                id.append_value(r.run_id);
                tick.append_value(s.ticks[i]);
                pb.append_value(phi_of(counts, r, "black").unwrap_or(0.0));
                pw.append_value(phi_of(counts, r, "white").unwrap_or(0.0));
                for (k, kb) in kinds.iter().zip(per_kind.iter_mut()) {
                    kb.append_option(phi_of(counts, r, k));
                }
                for (k, sb) in sites.iter_mut().enumerate() {
                    sb.append_option(counts.get(k).copied());
                }
                n += 1;
            }
        }
        let mut cols: Vec<ArrayRef> = vec![
            Arc::new(id.finish()),
            Arc::new(tick.finish()),
            Arc::new(pb.finish()),
            Arc::new(pw.finish()),
        ];
        cols.extend(
            per_kind
                .iter_mut()
                .map(|b| Arc::new(b.finish()) as ArrayRef),
        );
        cols.extend(sites.iter_mut().map(|b| Arc::new(b.finish()) as ArrayRef));
        let batch = RecordBatch::try_new(Arc::clone(&schema), cols).map_err(arrow_err(out))?;
        w.write(&batch).map_err(pq_err(out))?;
    }
    w.close().map_err(pq_err(out))?;
    Ok(n)
}

impl roost_core::Classify for ExportError {
    fn class(&self) -> roost_core::ErrorClass {
        use roost_core::ErrorClass;
        match self {
            ExportError::Store(e) => roost_core::Classify::class(e),
            ExportError::Io { cause, .. } => roost_core::Classify::class(cause),
            ExportError::Parquet { .. } => ErrorClass::Runtime,
            ExportError::Output(e) => roost_core::Classify::class(e),
            ExportError::Refused { .. } => ErrorClass::Input,
        }
    }

    fn io_error(&self) -> Option<&std::io::Error> {
        match self {
            ExportError::Store(e) => roost_core::Classify::io_error(e),
            ExportError::Io { cause, .. } => roost_core::Classify::io_error(cause),
            ExportError::Output(e) => roost_core::Classify::io_error(e),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_path_inserts_before_extension() {
        assert_eq!(
            series_path(Path::new("a/out.csv")),
            Path::new("a/out.series.csv")
        );
        assert_eq!(series_path(Path::new("out")), Path::new("out.series"));
    }
}
