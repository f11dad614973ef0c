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
//! Safety of the outputs: both paths are resolved first (symbolic links
//! followed; for an output that does not exist yet, its folder), and the
//! export is refused, before anything is written, if either resolves to the
//! store itself (or its `-wal`, `-shm` or `-journal` file), to the other
//! output, or to an existing SQLite database (its first 16 bytes are
//! `SQLite format 3\0`). Each table is written to a temporary file beside
//! its output and renamed into place once both are complete, so an existing
//! output is never truncated: it is either replaced whole or left as it was.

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
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Writes the store at `store` as two tables (see the module docs).
pub fn export(store: &Path, format: Format, out: &Path) -> Result<ExportSummary, ExportError> {
    let reader = roost_store::Reader::open(store)?;
    let series_out = series_path(out);
    let (runs_dest, series_dest) = check_outputs(store, out, &series_out)?;
    let rows = reader.runs()?;
    let table = tidy_runs(&rows);
    let kinds = kind_names(&rows);
    let max_sites = rows.iter().map(|r| r.final_counts.len()).max().unwrap_or(0);
    let (runs_tmp, runs_file) = Staged::new(&runs_dest, out)?;
    let (series_tmp, series_file) = Staged::new(&series_dest, &series_out)?;
    let samples = match format {
        Format::Csv => {
            write_runs_csv(&table, rows.len(), runs_file, out)?;
            write_series_csv(&reader, &rows, &kinds, max_sites, series_file, &series_out)?
        }
        #[cfg(feature = "parquet")]
        Format::Parquet => {
            write_runs_parquet(&table, runs_file, out)?;
            write_series_parquet(&reader, &rows, &kinds, max_sites, series_file, &series_out)?
        }
    };
    // Both tables are complete: only now does either replace an output.
    runs_tmp.commit()?;
    series_tmp.commit()?;
    Ok(ExportSummary {
        runs_path: out.to_path_buf(),
        series_path: series_out,
        runs: rows.len() as u64,
        samples,
    })
}

/// The 16-byte header of every SQLite 3 database file.
const SQLITE_HEADER: &[u8; 16] = b"SQLite format 3\0";

/// Where writing `path` would land: the path with every symbolic link
/// followed, or, for a path that does not exist yet (or a link to one), its
/// folder's real path joined with its name.
fn resolve(path: &Path) -> std::io::Result<PathBuf> {
    if let Ok(real) = path.canonicalize() {
        return Ok(real);
    }
    let mut target = path.to_path_buf();
    // A dangling link: follow it by hand (bounded, as the kernel does).
    for _ in 0..40 {
        match std::fs::read_link(&target) {
            Ok(next) => {
                target = match target.parent() {
                    Some(dir) if next.is_relative() => dir.join(next),
                    _ => next,
                }
            }
            Err(_) => break,
        }
    }
    let name = target
        .file_name()
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name"))?;
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok(dir.canonicalize()?.join(name))
}

fn is_sqlite(path: &Path) -> bool {
    use std::io::Read;
    let mut head = [0u8; 16];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok_and(|()| &head == SQLITE_HEADER)
}

/// Resolves both outputs and refuses any that would overwrite the store, a
/// file of the store, another SQLite database or the other output.
fn check_outputs(
    store: &Path,
    out: &Path,
    series_out: &Path,
) -> Result<(PathBuf, PathBuf), ExportError> {
    let store_real = store.canonicalize().map_err(|cause| ExportError::Io {
        path: store.display().to_string(),
        cause,
    })?;
    let mut resolved = Vec::new();
    for given in [out, series_out] {
        let refuse = |why: String| ExportError::Refused {
            path: given.display().to_string(),
            why,
        };
        let real = resolve(given).map_err(io_err(given))?;
        let shown = if real.as_path() == given {
            String::new()
        } else {
            format!(" (it resolves to {})", real.display())
        };
        if real == store_real {
            return Err(refuse(format!(
                "it is the store being exported{shown}; choose another --out"
            )));
        }
        for suffix in ["-wal", "-shm", "-journal"] {
            let mut part = store_real.clone().into_os_string();
            part.push(suffix);
            if real.as_os_str() == part {
                return Err(refuse(format!(
                    "it is the {suffix} file of the store being exported{shown}; choose another --out"
                )));
            }
        }
        if real.is_dir() {
            return Err(refuse(format!(
                "it is a folder{shown}; choose a file for --out"
            )));
        }
        if is_sqlite(&real) {
            return Err(refuse(format!(
                "it is an SQLite database{shown}, which export never overwrites; choose another --out"
            )));
        }
        resolved.push(real);
    }
    let series_real = resolved.pop().expect("two outputs");
    let runs_real = resolved.pop().expect("two outputs");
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
    Ok((runs_real, series_real))
}

/// An output being written: a temporary file beside its destination,
/// renamed over it by [`Staged::commit`], removed if dropped before.
struct Staged {
    tmp: PathBuf,
    dest: PathBuf,
    /// The path as the user gave it, for messages.
    shown: PathBuf,
    done: bool,
}

impl Staged {
    /// Creates the temporary file (never an existing one) for `dest`.
    fn new(dest: &Path, shown: &Path) -> Result<(Staged, std::fs::File), ExportError> {
        let name = dest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let dir = dest.parent().unwrap_or(Path::new("."));
        let mut k = 0u32;
        loop {
            let tmp = dir.join(format!(".{name}.roost-tmp-{}-{k}", std::process::id()));
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&tmp)
            {
                Ok(f) => {
                    let staged = Staged {
                        tmp,
                        dest: dest.to_path_buf(),
                        shown: shown.to_path_buf(),
                        done: false,
                    };
                    return Ok((staged, f));
                }
                Err(err) if err.kind() == std::io::ErrorKind::AlreadyExists && k < 100 => k += 1,
                Err(err) => return Err(io_err(shown)(err)),
            }
        }
    }

    /// Flushes the temporary file to disk and renames it into place.
    fn commit(mut self) -> Result<(), ExportError> {
        let e = io_err(&self.shown);
        std::fs::File::open(&self.tmp)
            .and_then(|f| f.sync_all())
            .map_err(&e)?;
        std::fs::rename(&self.tmp, &self.dest).map_err(&e)?;
        self.done = true;
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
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
    file: std::fs::File,
    out: &Path,
) -> Result<(), ExportError> {
    let mut w = std::io::BufWriter::new(file);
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
    file: std::fs::File,
    out: &Path,
) -> Result<u64, ExportError> {
    let mut w = std::io::BufWriter::new(file);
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
fn parquet_writer(
    file: std::fs::File,
    out: &Path,
    schema: Arc<Schema>,
) -> Result<parquet::arrow::ArrowWriter<std::fs::File>, ExportError> {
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
    file: std::fs::File,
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
    file: std::fs::File,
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
            ExportError::Refused { .. } => ErrorClass::Input,
        }
    }

    fn io_error(&self) -> Option<&std::io::Error> {
        match self {
            ExportError::Store(e) => roost_core::Classify::io_error(e),
            ExportError::Io { cause, .. } => roost_core::Classify::io_error(cause),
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
