//! The run record: one table, [`RUN_COLUMNS`], of the columns a finished
//! run is stored as. Each entry gives the column's name, its SQL type and
//! domain, where its value comes from and how it appears in the tidy runs
//! table; everything else is derived from the table:
//!
//! - the `runs` table of a new store (`CREATE TABLE`, [`create_runs_sql`]),
//!   and the columns an older store lacks (`ALTER TABLE … ADD COLUMN`);
//! - the insert of a run, and the check of every value read back (the
//!   domain, with a message naming the run and the column);
//! - the tidy runs table ([`tidy_runs`]) that `roost export` writes as CSV
//!   and Parquet and the Python package turns into a DataFrame;
//! - the columns merge compares between shards.
//!
//! **Adding a per-run metric** is one entry with [`Source::Metric`] (a
//! function of the run's [`RunResult`]) plus its computation in roost-core:
//! the metric is then stored (a nullable column, added to older stores when
//! a sweep resumes them), read back into [`RunRow::metrics`], exported and
//! seen from Python. The crate's feature `test-metric` adds such an entry
//! (`test_double_ticks`) for the test that proves it.

use roost_core::RunResult;
use serde_json::Value as Json;

use crate::{KindStat, RunRow};

/// One value of a column, as the record carries it.
#[derive(Clone, Debug, PartialEq)]
pub enum Datum {
    /// SQL NULL (an empty cell of the tidy table).
    Null,
    /// A signed integer.
    Int(i64),
    /// An unsigned integer (stored as the i64 of its bit pattern where it
    /// exceeds i64, as seeds do).
    UInt(u64),
    /// A real number.
    Real(f64),
    /// Text (also JSON text).
    Text(String),
}

impl Datum {
    fn uint(&self) -> Option<u64> {
        match self {
            Datum::UInt(v) => Some(*v),
            Datum::Int(v) if *v >= 0 => Some(*v as u64),
            _ => None,
        }
    }

    fn real(&self) -> Option<f64> {
        match self {
            Datum::Real(v) => Some(*v),
            _ => None,
        }
    }

    fn text(&self) -> Option<&str> {
        match self {
            Datum::Text(t) => Some(t),
            _ => None,
        }
    }
}

/// What a column may hold; checked on every read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Domain {
    /// An unsigned integer in `lo..=hi` (`hi = u64::MAX`: any bit
    /// pattern, as a seed).
    UInt {
        /// The smallest value.
        lo: u64,
        /// The largest value.
        hi: u64,
    },
    /// A finite real in `[lo, hi]` (`hi` infinite: at least `lo`).
    Real {
        /// The smallest value.
        lo: f64,
        /// The largest value.
        hi: f64,
    },
    /// UTF-8 text.
    Text,
    /// JSON text of the shape the column's reader expects.
    Json,
}

impl Domain {
    /// The SQL type of the column.
    pub fn sql_type(self) -> &'static str {
        match self {
            Domain::UInt { .. } => "INTEGER",
            Domain::Real { .. } => "REAL",
            Domain::Text | Domain::Json => "TEXT",
        }
    }
}

/// Where a column's value comes from.
#[derive(Clone, Copy)]
pub enum Source {
    /// A field of [`RunRow`].
    Field {
        /// The field's value.
        get: fn(&RunRow) -> Datum,
        /// Sets the field from a value already checked against the domain.
        set: fn(&mut RunRow, Datum) -> Result<(), String>,
    },
    /// A per-run metric computed from the result; kept in
    /// [`RunRow::metrics`] under the column's name. Always nullable: stores
    /// made before the metric existed hold NULL.
    Metric {
        /// The metric of a finished run.
        of: fn(&RunResult) -> Datum,
    },
    /// Written by the store itself: the run key (given to the insert) or
    /// the time of the insert.
    Store,
}

/// How a column appears in the tidy runs table ([`tidy_runs`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tidy {
    /// One column of the same name.
    Scalar,
    /// One column of the same name, left out when no run has a value (a
    /// behaviour's metrics, such as flocking's, in a store of another).
    IfAny,
    /// Not in the tidy table (timestamps, JSON the table expands).
    Hidden,
    /// The run key, `<cell>;rep=<replicate>`.
    RunKey,
    /// One column per plan axis beyond the fixed ones, named by its key.
    Axes,
    /// The final count of each site: `site_0`, `site_1`, ….
    Sites,
    /// The kind of each site, `black;white;…`, as `site_colours`.
    SiteKinds,
    /// Per kind met in the store: `phi_<kind>` and `largest_<kind>`.
    Kinds,
}

/// One column of the run record.
#[derive(Clone, Copy)]
pub struct Column {
    /// Its name in the store (and, for [`Tidy::Scalar`], in the exports).
    pub name: &'static str,
    /// What it holds.
    pub domain: Domain,
    /// May be NULL.
    pub nullable: bool,
    /// Timing, not result: left out when shards are compared and when two
    /// stores are checked to hold the same bits.
    pub timing: bool,
    /// Where its value comes from.
    pub source: Source,
    /// How it appears in the tidy table.
    pub tidy: Tidy,
    /// The name of the column in a version-1 store, where it differs.
    pub v1_name: Option<&'static str>,
    /// What it means, with its unit.
    pub doc: &'static str,
}

/// The most robots a stored run may have (the simulator's own bound).
const MAX_ROBOTS: u64 = roost_core::scenario::MAX_ROBOTS as u64;
const U32: u64 = u32::MAX as u64;
const I64: u64 = i64::MAX as u64;

const fn field(
    name: &'static str,
    domain: Domain,
    get: fn(&RunRow) -> Datum,
    set: fn(&mut RunRow, Datum) -> Result<(), String>,
    doc: &'static str,
) -> Column {
    Column {
        name,
        domain,
        nullable: false,
        timing: false,
        source: Source::Field { get, set },
        tidy: Tidy::Scalar,
        v1_name: None,
        doc,
    }
}

const fn nullable(mut c: Column) -> Column {
    c.nullable = true;
    c
}

/// A behaviour's per-run metric ([`Source::Metric`]): nullable, one tidy
/// column where some run has it ([`Tidy::IfAny`]).
const fn metric(
    name: &'static str,
    domain: Domain,
    of: fn(&RunResult) -> Datum,
    doc: &'static str,
) -> Column {
    Column {
        name,
        domain,
        nullable: true,
        timing: false,
        source: Source::Metric { of },
        tidy: Tidy::IfAny,
        v1_name: None,
        doc,
    }
}

/// A flocking metric of a run: NULL in a run without lights.
fn flock(r: &RunResult, f: impl Fn(&roost_core::flock::FlockResult) -> Datum) -> Datum {
    r.flock.as_ref().map_or(Datum::Null, f)
}

/// A flocking metric of a run's last sample.
fn flock_last(r: &RunResult, f: impl Fn(&roost_core::flock::Snapshot) -> Datum) -> Datum {
    flock(r, |fl| fl.last().map_or(Datum::Null, &f))
}

const fn tidy(mut c: Column, tidy: Tidy) -> Column {
    c.tidy = tidy;
    c
}

const fn store_written(
    name: &'static str,
    domain: Domain,
    tidy: Tidy,
    doc: &'static str,
) -> Column {
    Column {
        name,
        domain,
        nullable: false,
        timing: false,
        source: Source::Store,
        tidy,
        v1_name: None,
        doc,
    }
}

fn uint(v: &Datum) -> u64 {
    v.uint().unwrap_or_default()
}

fn real(v: &Datum) -> f64 {
    v.real().unwrap_or_default()
}

fn text(v: Datum) -> String {
    match v {
        Datum::Text(t) => t,
        _ => String::new(),
    }
}

fn opt_text(v: Datum) -> Option<String> {
    match v {
        Datum::Text(t) => Some(t),
        _ => None,
    }
}

fn json<T: serde::de::DeserializeOwned>(v: Datum) -> Result<T, String> {
    serde_json::from_str(v.text().unwrap_or("")).map_err(|e| e.to_string())
}

fn to_json<T: serde::Serialize>(v: &T) -> Datum {
    Datum::Text(serde_json::to_string(v).unwrap_or_default())
}

/// The run record, in the order of the tidy table (the `runs` table of a
/// new store has the same order; older stores are read by name).
pub const RUN_COLUMNS: &[Column] = &[
    field(
        "run_id",
        Domain::UInt { lo: 0, hi: I64 },
        |r| Datum::UInt(r.run_id),
        |r, v| {
            r.run_id = uint(&v);
            Ok(())
        },
        "the run's index in the plan",
    ),
    store_written(
        "run_key",
        Domain::Text,
        Tidy::RunKey,
        "the run's identity, `<cell>;rep=<replicate>`, from which its seed derives",
    ),
    field(
        "cell",
        Domain::Text,
        |r| Datum::Text(r.cell.clone()),
        |r, v| {
            r.cell = text(v);
            Ok(())
        },
        "the cell key, e.g. `arena=I;robots=20;informed=0.1`",
    ),
    nullable(field(
        "arena",
        Domain::Text,
        |r| r.arena.clone().map_or(Datum::Null, Datum::Text),
        |r, v| {
            r.arena = opt_text(v);
            Ok(())
        },
        "I, II or III, or empty for a custom arena",
    )),
    field(
        "robots",
        Domain::UInt {
            lo: 1,
            hi: MAX_ROBOTS,
        },
        |r| Datum::UInt(r.robots.into()),
        |r, v| {
            r.robots = uint(&v) as u32;
            Ok(())
        },
        "swarm size N",
    ),
    field(
        "informed",
        Domain::Real { lo: 0.0, hi: 1.0 },
        |r| Datum::Real(r.informed),
        |r, v| {
            r.informed = real(&v);
            Ok(())
        },
        "ρ_I, the proportion of informed robots",
    ),
    field(
        "informed_count",
        Domain::UInt {
            lo: 0,
            hi: MAX_ROBOTS,
        },
        |r| Datum::UInt(r.informed_count.into()),
        |r, v| {
            r.informed_count = uint(&v) as u32;
            Ok(())
        },
        "round(ρ_I N), the informed robots",
    ),
    field(
        "profile",
        Domain::Text,
        |r| Datum::Text(r.profile.clone()),
        |r, v| {
            r.profile = text(v);
            Ok(())
        },
        "the parameter profile",
    ),
    field(
        "replicate",
        Domain::UInt { lo: 0, hi: U32 },
        |r| Datum::UInt(r.replicate.into()),
        |r, v| {
            r.replicate = uint(&v) as u32;
            Ok(())
        },
        "the replicate within the cell, from 0",
    ),
    field(
        "seed",
        Domain::UInt {
            lo: 0,
            hi: u64::MAX,
        },
        |r| Datum::UInt(r.seed),
        |r, v| {
            r.seed = uint(&v);
            Ok(())
        },
        "the run's seed (u64; the store keeps its bit pattern as a signed integer)",
    ),
    field(
        "ticks",
        Domain::UInt { lo: 1, hi: I64 },
        |r| Datum::UInt(r.ticks),
        |r, v| {
            r.ticks = uint(&v);
            Ok(())
        },
        "ticks simulated (0.1 s each)",
    ),
    field(
        "sample_every",
        Domain::UInt { lo: 1, hi: I64 },
        |r| Datum::UInt(r.sample_every),
        |r, v| {
            r.sample_every = uint(&v);
            Ok(())
        },
        "the metric sampling period, ticks",
    ),
    tidy(
        field(
            "params_json",
            Domain::Json,
            |r| Datum::Text(r.params.to_string()),
            |r, v| {
                r.params = json::<Json>(v)?;
                Ok(())
            },
            "the cell's axis values (JSON object)",
        ),
        Tidy::Axes,
    ),
    field(
        "phi_b",
        Domain::Real { lo: 0.0, hi: 1.0 },
        |r| Datum::Real(r.phi_b),
        |r, v| {
            r.phi_b = real(&v);
            Ok(())
        },
        "Φ_b at the last tick: the largest aggregate on a black site over N",
    ),
    field(
        "phi_w",
        Domain::Real { lo: 0.0, hi: 1.0 },
        |r| Datum::Real(r.phi_w),
        |r, v| {
            r.phi_w = real(&v);
            Ok(())
        },
        "Φ_w at the last tick",
    ),
    nullable(field(
        "first_tick_over_90",
        Domain::UInt { lo: 1, hi: I64 },
        |r| r.first_tick_over_90.map_or(Datum::Null, Datum::UInt),
        |r, v| {
            r.first_tick_over_90 = v.uint();
            Ok(())
        },
        "the first sampled tick with an aggregate of more than 90 % of the swarm, empty if never",
    )),
    nullable(field(
        "winner",
        Domain::Text,
        |r| r.winner.clone().map_or(Datum::Null, Datum::Text),
        |r, v| {
            r.winner = opt_text(v);
            Ok(())
        },
        "the kind of a > 90 % aggregate at the last tick, empty for none",
    )),
    Column {
        v1_name: None,
        ..nullable(tidy(
            field(
                "kinds_json",
                Domain::Json,
                |r| to_json(&r.kinds),
                |r, v| {
                    if v != Datum::Null {
                        r.kinds = json::<Vec<KindStat>>(v)?;
                    }
                    Ok(())
                },
                "per kind of the arena: name, reading, largest aggregate and Φ (JSON)",
            ),
            Tidy::Kinds,
        ))
    },
    tidy(
        field(
            "final_counts",
            Domain::Json,
            |r| to_json(&r.final_counts),
            |r, v| {
                r.final_counts = json(v)?;
                Ok(())
            },
            "robots resting on each site at the last tick (JSON array)",
        ),
        Tidy::Sites,
    ),
    Column {
        v1_name: Some("site_colours"),
        ..tidy(
            field(
                "site_kinds",
                Domain::Json,
                |r| to_json(&r.site_kinds),
                |r, v| {
                    r.site_kinds = json(v)?;
                    Ok(())
                },
                "the kind of each site (JSON array)",
            ),
            Tidy::SiteKinds,
        )
    },
    metric(
        "flock_light",
        Domain::UInt { lo: 0, hi: 255 },
        |r| flock(r, |f| f.reached.map_or(Datum::Null, |l| Datum::UInt(u64::from(l)))),
        "the light whose reach the centroid entered first (index into the arena's lights; NULL: none, or no lights)",
    ),
    metric(
        "flock_reach_tick",
        Domain::UInt { lo: 0, hi: I64 },
        |r| flock(r, |f| f.reach_tick.map_or(Datum::Null, Datum::UInt)),
        "the first sampled tick the centroid was within a light's reach (NULL: never, or no lights)",
    ),
    metric(
        "flock_light_distance",
        Domain::Real { lo: 0.0, hi: f64::INFINITY },
        |r| flock_last(r, |s| s.light_distance.first().map_or(Datum::Null, |&d| Datum::Real(d))),
        "the centroid's distance to light 0 at the last tick, m",
    ),
    metric(
        "flock_polarisation",
        Domain::Real { lo: 0.0, hi: 1.0 },
        |r| flock_last(r, |s| Datum::Real(s.polarisation.clamp(0.0, 1.0))),
        "|mean heading vector| at the last tick, 0 to 1",
    ),
    metric(
        "flock_cohesion",
        Domain::Real { lo: 0.0, hi: f64::INFINITY },
        |r| flock_last(r, |s| Datum::Real(s.cohesion)),
        "mean distance to the centroid at the last tick, m",
    ),
    metric(
        "flock_bearing",
        Domain::Real { lo: -180.0, hi: 180.0 },
        |r| flock(r, |f| f.bearing().map_or(Datum::Null, Datum::Real)),
        "the direction the centroid moved in from the start to the last tick, degrees counter-clockwise from +x",
    ),
    metric(
        "flock_groups",
        Domain::UInt { lo: 0, hi: I64 },
        |r| flock_last(r, |s| Datum::UInt(u64::from(s.groups))),
        "connected components at camera range at the last tick",
    ),
    metric(
        "flock_largest_group",
        Domain::Real { lo: 0.0, hi: 1.0 },
        |r| flock_last(r, |s| Datum::Real(s.largest_group)),
        "the share of the swarm in the largest of them",
    ),
    #[cfg(feature = "test-metric")]
    Column {
        name: "test_double_ticks",
        domain: Domain::UInt { lo: 0, hi: I64 },
        nullable: true,
        timing: false,
        source: Source::Metric {
            of: |r| Datum::UInt(2 * r.ticks),
        },
        tidy: Tidy::Scalar,
        v1_name: None,
        doc: "twice the ticks: the dummy metric of the test that adding a column is one entry",
    },
    Column {
        timing: true,
        tidy: Tidy::Hidden,
        ..store_written(
            "finished_at",
            Domain::Text,
            Tidy::Hidden,
            "when the run was stored (UTC, RFC 3339)",
        )
    },
    Column {
        timing: true,
        ..field(
            "wall_seconds",
            Domain::Real {
                lo: 0.0,
                hi: f64::INFINITY,
            },
            |r| Datum::Real(r.wall_seconds),
            |r, v| {
                r.wall_seconds = real(&v);
                Ok(())
            },
            "wall time of the stepping, s (timing, not result)",
        )
    },
];

/// The columns of the `runs` table of a new store.
pub fn create_runs_sql() -> String {
    let columns: Vec<String> = RUN_COLUMNS
        .iter()
        .map(|c| {
            let mut d = format!("{} {}", c.name, c.domain.sql_type());
            if c.name == "run_id" {
                d.push_str(" PRIMARY KEY");
            } else if c.name == "run_key" {
                d.push_str(" NOT NULL UNIQUE");
            } else if !c.nullable {
                d.push_str(" NOT NULL");
            }
            d
        })
        .collect();
    format!("CREATE TABLE runs({})", columns.join(", "))
}

/// The column names of the record, in table order, comma-separated.
pub fn column_list() -> String {
    RUN_COLUMNS
        .iter()
        .map(|c| c.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The values of the per-run metrics ([`Source::Metric`]) of a result.
pub fn metrics_of(r: &RunResult) -> Vec<(&'static str, Datum)> {
    RUN_COLUMNS
        .iter()
        .filter_map(|c| match c.source {
            Source::Metric { of } => Some((c.name, of(r))),
            _ => None,
        })
        .collect()
}

/// The value column `c` has in row `r` (`run_key` and `finished_at` are
/// the caller's).
pub(crate) fn value_of(c: &Column, r: &RunRow, run_key: &str, now: &str) -> Datum {
    match c.source {
        Source::Field { get, .. } => get(r),
        Source::Metric { .. } => r
            .metrics
            .iter()
            .find(|(n, _)| *n == c.name)
            .map_or(Datum::Null, |(_, v)| v.clone()),
        Source::Store if c.name == "run_key" => Datum::Text(run_key.to_string()),
        Source::Store => Datum::Text(now.to_string()),
    }
}

/// Checks a value read from column `c` against its domain: `Ok(value)`, or
/// the message `column <name> = <value>: expected <domain>`.
pub(crate) fn check(c: &Column, v: Datum) -> Result<Datum, String> {
    let bad = |shown: String, expected: String| {
        format!("column {} = {shown}: expected {expected}", c.name)
    };
    let shown = |v: &Datum| match v {
        Datum::Null => "NULL".to_string(),
        Datum::Int(i) => i.to_string(),
        Datum::UInt(u) => u.to_string(),
        Datum::Real(x) => x.to_string(),
        Datum::Text(_) => "text".to_string(),
    };
    if v == Datum::Null {
        return if c.nullable {
            Ok(v)
        } else {
            Err(bad("NULL".into(), expected(c.domain)))
        };
    }
    match (c.domain, &v) {
        (Domain::UInt { hi: u64::MAX, .. }, Datum::Int(i)) => Ok(Datum::UInt(*i as u64)),
        (Domain::UInt { lo, hi }, Datum::Int(i)) if *i >= 0 && (lo..=hi).contains(&(*i as u64)) => {
            Ok(Datum::UInt(*i as u64))
        }
        (Domain::UInt { .. }, Datum::Int(i)) => Err(bad(i.to_string(), expected(c.domain))),
        // SQLite may store a whole real as an integer.
        (Domain::Real { lo, hi }, Datum::Int(i)) if (lo..=hi).contains(&(*i as f64)) => {
            Ok(Datum::Real(*i as f64))
        }
        (Domain::Real { lo, hi }, Datum::Real(x)) if x.is_finite() && (lo..=hi).contains(x) => {
            Ok(v)
        }
        (Domain::Real { .. }, Datum::Real(x)) => Err(bad(x.to_string(), expected(c.domain))),
        (Domain::Text | Domain::Json, Datum::Text(_)) => Ok(v),
        (_, other) => Err(bad(shown(other), expected(c.domain))),
    }
}

/// What a domain accepts, in words.
pub(crate) fn expected(d: Domain) -> String {
    match d {
        Domain::UInt { hi: u64::MAX, .. } => "an integer".into(),
        Domain::UInt { lo, hi } if hi == I64 => format!("an integer ≥ {lo}"),
        Domain::UInt { lo, hi } => format!("an integer in {lo}..={hi}"),
        Domain::Real { lo, hi } if hi.is_finite() => format!("a number in [{lo}, {hi}]"),
        Domain::Real { lo, .. } => format!("a finite number ≥ {lo}"),
        Domain::Text => "text".into(),
        Domain::Json => "JSON text".into(),
    }
}

/// Sets the field or metric of column `c` in `row` from a checked value.
pub(crate) fn set(c: &Column, row: &mut RunRow, v: Datum) -> Result<(), String> {
    match c.source {
        Source::Field { set, .. } => set(row, v).map_err(|m| {
            if m.starts_with("column ") {
                m
            } else {
                format!("column {}: {m}", c.name)
            }
        }),
        Source::Metric { .. } => {
            row.metrics.push((c.name, v));
            Ok(())
        }
        Source::Store => Ok(()),
    }
}

/// The data of one column of the tidy runs table.
#[derive(Clone, Debug, PartialEq)]
pub enum TidyData {
    /// Unsigned integers that fit 32 bits (counts, N).
    U32(Vec<Option<u32>>),
    /// Unsigned integers (ids, seeds, ticks).
    U64(Vec<Option<u64>>),
    /// Reals.
    F64(Vec<Option<f64>>),
    /// Numbers as the plan wrote them (axis values): reals to Parquet and
    /// Python, their JSON text to CSV.
    Num(Vec<Option<serde_json::Number>>),
    /// Text.
    Text(Vec<Option<String>>),
}

impl TidyData {
    /// The value of row `i` as the CSV export writes it (empty for none).
    pub fn csv(&self, i: usize) -> String {
        match self {
            TidyData::U32(v) => v[i].map_or(String::new(), |x| x.to_string()),
            TidyData::U64(v) => v[i].map_or(String::new(), |x| x.to_string()),
            TidyData::F64(v) => v[i].map_or(String::new(), |x| format!("{x:?}")),
            TidyData::Num(v) => v[i].as_ref().map_or(String::new(), |x| x.to_string()),
            TidyData::Text(v) => v[i].clone().unwrap_or_default(),
        }
    }

    /// Whether any row lacks a value.
    pub fn has_gaps(&self) -> bool {
        match self {
            TidyData::U32(v) => v.iter().any(Option::is_none),
            TidyData::U64(v) => v.iter().any(Option::is_none),
            TidyData::F64(v) => v.iter().any(Option::is_none),
            TidyData::Num(v) => v.iter().any(Option::is_none),
            TidyData::Text(v) => v.iter().any(Option::is_none),
        }
    }
}

/// One column of the tidy runs table.
#[derive(Clone, Debug, PartialEq)]
pub struct TidyColumn {
    /// Its name.
    pub name: String,
    /// Its values, one per run.
    pub data: TidyData,
    /// A run may lack a value: the record's column is nullable, or an
    /// expansion (a kind, a site) that some run's arena lacks.
    pub nullable: bool,
}

/// The axis keys already given their own record columns.
const FIXED_AXES: [&str; 4] = ["arena", "robots", "informed", "profile"];

/// The tidy runs table of `rows`: one row per run, one column per value,
/// in the order of [`RUN_COLUMNS`] with the expansions of [`Tidy`] (see the
/// module documentation). CSV, Parquet and the Python DataFrame are this
/// table.
pub fn tidy_runs(rows: &[RunRow]) -> Vec<TidyColumn> {
    let mut out = Vec::new();
    for c in RUN_COLUMNS {
        match c.tidy {
            Tidy::Hidden => {}
            Tidy::RunKey => out.push(TidyColumn {
                name: c.name.into(),
                data: TidyData::Text(
                    rows.iter()
                        .map(|r| Some(format!("{};rep={}", r.cell, r.replicate)))
                        .collect(),
                ),
                nullable: false,
            }),
            Tidy::Scalar => out.push(TidyColumn {
                name: c.name.into(),
                data: scalar(c, rows),
                nullable: c.nullable,
            }),
            Tidy::IfAny => {
                let data = scalar(c, rows);
                if (0..rows.len()).any(|i| !data.csv(i).is_empty()) {
                    out.push(TidyColumn {
                        name: c.name.into(),
                        data,
                        nullable: c.nullable,
                    });
                }
            }
            Tidy::Axes => {
                for key in axis_keys(rows) {
                    out.push(axis_column(rows, key));
                }
            }
            Tidy::Kinds => {
                for k in kind_names(rows) {
                    let stat = |r: &RunRow| r.kinds.iter().find(|s| s.name == k).cloned();
                    out.push(gapped(
                        format!("phi_{k}"),
                        TidyData::F64(rows.iter().map(|r| stat(r).map(|s| s.phi)).collect()),
                    ));
                    out.push(gapped(
                        format!("largest_{k}"),
                        TidyData::U32(rows.iter().map(|r| stat(r).map(|s| s.largest)).collect()),
                    ));
                }
            }
            Tidy::Sites => {
                let width = rows.iter().map(|r| r.final_counts.len()).max().unwrap_or(0);
                for k in 0..width {
                    out.push(gapped(
                        format!("site_{k}"),
                        TidyData::U32(
                            rows.iter()
                                .map(|r| r.final_counts.get(k).copied())
                                .collect(),
                        ),
                    ));
                }
            }
            Tidy::SiteKinds => out.push(TidyColumn {
                name: "site_colours".into(),
                data: TidyData::Text(rows.iter().map(|r| Some(r.site_kinds.join(";"))).collect()),
                nullable: false,
            }),
        }
    }
    out
}

/// An expanded column, nullable where some run lacks a value.
fn gapped(name: String, data: TidyData) -> TidyColumn {
    let nullable = data.has_gaps();
    TidyColumn {
        name,
        data,
        nullable,
    }
}

/// A scalar column's tidy data, typed by its domain.
fn scalar(c: &Column, rows: &[RunRow]) -> TidyData {
    let values: Vec<Datum> = rows.iter().map(|r| value_of(c, r, "", "")).collect();
    match c.domain {
        Domain::UInt { hi, .. } if hi <= U32 => {
            TidyData::U32(values.iter().map(|v| v.uint().map(|x| x as u32)).collect())
        }
        Domain::UInt { .. } => TidyData::U64(values.iter().map(Datum::uint).collect()),
        Domain::Real { .. } => TidyData::F64(values.iter().map(Datum::real).collect()),
        Domain::Text | Domain::Json => TidyData::Text(values.into_iter().map(opt_text).collect()),
    }
}

/// The axis keys beyond the fixed columns, in order of first appearance.
fn axis_keys(rows: &[RunRow]) -> Vec<&str> {
    let mut keys: Vec<&str> = Vec::new();
    for r in rows {
        if let Json::Object(m) = &r.params {
            for k in m.keys() {
                if !FIXED_AXES.contains(&k.as_str()) && !keys.contains(&k.as_str()) {
                    keys.push(k);
                }
            }
        }
    }
    keys
}

/// An axis as a column: reals where every value is a number, else text.
fn axis_column(rows: &[RunRow], key: &str) -> TidyColumn {
    let numeric = rows
        .iter()
        .all(|r| r.params.get(key).is_none_or(Json::is_number));
    let data = if numeric {
        TidyData::Num(
            rows.iter()
                .map(|r| match r.params.get(key) {
                    Some(Json::Number(n)) => Some(n.clone()),
                    _ => None,
                })
                .collect(),
        )
    } else {
        TidyData::Text(
            rows.iter()
                .map(|r| match r.params.get(key)? {
                    Json::String(s) => Some(s.clone()),
                    Json::Null => None,
                    v => Some(v.to_string()),
                })
                .collect(),
        )
    };
    gapped(key.to_string(), data)
}

/// The kinds met in the runs, by name, in order of first appearance.
pub fn kind_names(rows: &[RunRow]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for r in rows {
        for k in &r.kinds {
            if !names.contains(&k.name) {
                names.push(k.name.clone());
            }
        }
    }
    names
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_of_a_new_store_follows_the_record() {
        let sql = create_runs_sql();
        assert!(sql.starts_with("CREATE TABLE runs(run_id INTEGER PRIMARY KEY, run_key TEXT NOT NULL UNIQUE, cell TEXT NOT NULL, arena TEXT, "), "{sql}");
        assert!(
            sql.contains("first_tick_over_90 INTEGER, ") && sql.contains("seed INTEGER NOT NULL"),
            "{sql}"
        );
        for c in RUN_COLUMNS {
            assert!(
                sql.contains(&format!("{} {}", c.name, c.domain.sql_type())),
                "{}",
                c.name
            );
            if let Source::Metric { .. } = c.source {
                assert!(
                    c.nullable,
                    "{}: a metric column must be nullable (older stores hold NULL)",
                    c.name
                );
            }
        }
        let mut names: Vec<&str> = RUN_COLUMNS.iter().map(|c| c.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), RUN_COLUMNS.len(), "column names are unique");
    }

    #[test]
    fn values_outside_a_domain_are_named() {
        let col = |name: &str| RUN_COLUMNS.iter().find(|c| c.name == name).unwrap();
        assert_eq!(
            check(col("ticks"), Datum::Int(-1)).unwrap_err(),
            "column ticks = -1: expected an integer ≥ 1"
        );
        assert_eq!(
            check(col("ticks"), Datum::Int(0)).unwrap_err(),
            "column ticks = 0: expected an integer ≥ 1"
        );
        assert_eq!(
            check(col("phi_b"), Datum::Real(1.5)).unwrap_err(),
            "column phi_b = 1.5: expected a number in [0, 1]"
        );
        assert_eq!(
            check(col("cell"), Datum::Null).unwrap_err(),
            "column cell = NULL: expected text"
        );
        assert_eq!(
            check(col("robots"), Datum::Text("x".into())).unwrap_err(),
            format!("column robots = text: expected an integer in 1..={MAX_ROBOTS}")
        );
        assert_eq!(
            check(col("seed"), Datum::Int(-5)).unwrap(),
            Datum::UInt((-5i64) as u64)
        );
        assert_eq!(
            check(col("first_tick_over_90"), Datum::Null).unwrap(),
            Datum::Null
        );
        assert_eq!(
            check(col("wall_seconds"), Datum::Int(3)).unwrap(),
            Datum::Real(3.0)
        );
    }
}
