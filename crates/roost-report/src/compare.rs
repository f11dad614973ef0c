//! roost set against reference runs of another simulator, condition by
//! condition: for each reference file, the store's cell with the same
//! set-up, and four two-sample tests on what a run ends with and how fast
//! it gets there.
//!
//! - Fisher's exact test on the share of runs ending with a > 90 %
//!   aggregate, and on the share ending with > 90 % on black;
//! - Kolmogorov–Smirnov on the first tick with a > 90 % aggregate (a run
//!   that never gets one counts as one sample period after the end), and
//!   on the final largest aggregate max(Phi_b, Phi_w).
//!
//! A condition is *consistent* when every p-value is at least
//! [`SIGNIFICANCE`]: at that level each test wrongly flags one identical
//! pair of simulators in a hundred.

use std::path::{Path, PathBuf};

use crate::study::StudyCell;
use roost_core::params::StartArea;
use roost_core::scenario::Scenario;

use crate::figures::ecdf_figure;
use crate::markup::Table;
use crate::reference::{Reference, ReferenceSetup};
use crate::stats::{fisher_exact, ks_two_sample, KsTest, Proportion};
use crate::tables::above;
use crate::ReportError;

/// The level below which a p-value flags a difference.
pub const SIGNIFICANCE: f64 = 0.01;

/// What one run ended with, in either simulator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// The largest aggregate holds more than 90 % of the swarm at the end.
    pub consensus: bool,
    /// More than 90 % of the swarm on black at the end.
    pub black: bool,
    /// First logged tick with a > 90 % aggregate; `None`: never.
    pub first_over_90: Option<u64>,
    /// max(Phi_b, Phi_w) at the end.
    pub largest: f64,
}

impl Outcome {
    /// What a run of `robots` robots ended with.
    pub fn new(phi_b: f64, phi_w: f64, first: Option<u64>, robots: u32) -> Outcome {
        let largest = phi_b.max(phi_w);
        Outcome {
            consensus: above(largest, robots, 0.9),
            black: above(phi_b, robots, 0.9),
            first_over_90: first,
            largest,
        }
    }
}

/// One condition: a reference file against the store's matching cell.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// The reference condition (file name without `.jsonl`).
    pub name: String,
    /// The reference file.
    pub reference_path: PathBuf,
    /// The reference simulator.
    pub simulator: String,
    /// The store's cell key.
    pub cell: String,
    /// Its profile.
    pub profile: String,
    /// Run length, ticks (for "never").
    pub ticks: u64,
    /// Sample period, ticks.
    pub sample_every: u64,
    /// roost's runs.
    pub roost: Vec<Outcome>,
    /// The reference runs.
    pub reference: Vec<Outcome>,
    /// Mean wall time of a reference run, s (if the file says).
    pub reference_seconds: Option<f64>,
}

/// The four tests of a comparison.
#[derive(Clone, Copy, Debug)]
pub struct Tests {
    /// Fisher's exact test on the > 90 % share.
    pub consensus: f64,
    /// Fisher's exact test on the > 90 %-on-black share.
    pub black: f64,
    /// KS on the time to a > 90 % aggregate.
    pub time: KsTest,
    /// KS on the final largest aggregate.
    pub largest: KsTest,
}

impl Tests {
    /// The smallest p-value.
    pub fn min_p(&self) -> f64 {
        self.consensus
            .min(self.black)
            .min(self.time.p)
            .min(self.largest.p)
    }

    /// Whether no test flags a difference.
    pub fn consistent(&self) -> bool {
        self.min_p() >= SIGNIFICANCE
    }
}

fn count(v: &[Outcome], f: impl Fn(&Outcome) -> bool) -> (u64, u64) {
    (v.iter().filter(|o| f(o)).count() as u64, v.len() as u64)
}

impl Comparison {
    /// roost's `runs` (any source: a store, or runs made in memory) against
    /// the reference file `reference`.
    pub fn new(
        reference: &Reference,
        cell: &str,
        profile: &str,
        roost: Vec<Outcome>,
    ) -> Comparison {
        let setup = &reference.setup;
        let seconds: Vec<f64> = reference
            .runs
            .iter()
            .filter_map(|r| r.wall_seconds)
            .collect();
        Comparison {
            name: reference.name.clone(),
            reference_path: reference.path.clone(),
            simulator: setup.simulator.clone(),
            cell: cell.to_string(),
            profile: profile.to_string(),
            ticks: setup.ticks,
            sample_every: setup.sample_every,
            roost,
            reference: reference
                .runs
                .iter()
                .map(|r| Outcome::new(r.phi_b, r.phi_w, r.first_tick_over_90, setup.robots))
                .collect(),
            reference_seconds: (!seconds.is_empty())
                .then(|| seconds.iter().sum::<f64>() / seconds.len() as f64),
        }
    }

    /// Times to a > 90 % aggregate, ticks; "never" is one sample period
    /// after the end.
    pub fn times(&self, reference: bool) -> Vec<f64> {
        let runs = if reference {
            &self.reference
        } else {
            &self.roost
        };
        let never = (self.ticks + self.sample_every) as f64;
        runs.iter()
            .map(|o| o.first_over_90.map_or(never, |t| t as f64))
            .collect()
    }

    /// The tests.
    pub fn tests(&self) -> Tests {
        let fisher = |f: fn(&Outcome) -> bool| {
            let (a, n1) = count(&self.roost, f);
            let (c, n2) = count(&self.reference, f);
            fisher_exact(a, n1 - a, c, n2 - c)
        };
        let largest = |v: &[Outcome]| v.iter().map(|o| o.largest).collect::<Vec<_>>();
        let none = KsTest {
            d: 0.0,
            p: 1.0,
            exact: true,
        };
        Tests {
            consensus: fisher(|o| o.consensus),
            black: fisher(|o| o.black),
            time: ks_two_sample(&self.times(false), &self.times(true)).unwrap_or(none),
            largest: ks_two_sample(&largest(&self.roost), &largest(&self.reference))
                .unwrap_or(none),
        }
    }
}

/// What can go wrong in a comparison.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// A reference file is malformed.
    #[error(transparent)]
    Reference(#[from] crate::reference::ReferenceError),
    /// No cell of the store has the reference's set-up.
    #[error("{reference}: no cell of the store {store} has this set-up; {detail}")]
    NoMatch {
        /// The reference file.
        reference: String,
        /// The store.
        store: String,
        /// The nearest cell and the field in which it differs.
        detail: String,
    },
    /// The matching cell has no finished runs yet.
    #[error("{reference}: the store's cell {cell} has no finished runs")]
    NoRuns {
        /// The reference file.
        reference: String,
        /// The cell.
        cell: String,
    },
    /// The store could not be read, or an output not written.
    #[error(transparent)]
    Report(#[from] ReportError),
}

/// The first field in which a cell's scenario differs from the reference
/// set-up, with both values; `None` when they match.
pub fn setup_difference(s: &Scenario, r: &ReferenceSetup) -> Option<String> {
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
    let differ = |field: &str, store: String, reference: String| {
        Some(format!(
            "{field}: {store} in the store, {reference} in the reference"
        ))
    };
    if s.robots != r.robots {
        return differ("robots", s.robots.to_string(), r.robots.to_string());
    }
    if s.informed_count() != r.informed_count {
        return differ(
            "informed_count",
            s.informed_count().to_string(),
            r.informed_count.to_string(),
        );
    }
    if s.ticks != r.ticks {
        return differ("ticks", s.ticks.to_string(), r.ticks.to_string());
    }
    if s.sample_every != r.sample_every {
        return differ(
            "sample_every",
            s.sample_every.to_string(),
            r.sample_every.to_string(),
        );
    }
    if s.arena.sites.len() != r.sites.len() {
        return differ(
            "sites",
            format!("{} sites", s.arena.sites.len()),
            format!("{} sites", r.sites.len()),
        );
    }
    for (k, (a, b)) in s.arena.sites.iter().zip(&r.sites).enumerate() {
        let kind = s.arena.kind_name(k);
        let here = |v: &roost_core::Site| format!("{kind} ({}, {}) r = {}", v.x, v.y, v.radius);
        let there = format!("{} ({}, {}) r = {}", b.colour.name(), b.x, b.y, b.radius);
        if kind != b.colour.name()
            || !close(a.x, b.x)
            || !close(a.y, b.y)
            || !close(a.radius, b.radius)
        {
            return differ(&format!("sites[{k}]"), here(a), there);
        }
    }
    if !close(s.arena.radius, r.wall_inner_radius()) {
        return differ(
            "wall (inner face)",
            format!("{} m", s.arena.radius),
            format!("{} m", r.wall_inner_radius()),
        );
    }
    match s.start {
        StartArea::Square { half_side } if close(half_side, r.start_half_side) => None,
        StartArea::Square { half_side } => differ(
            "start square half side",
            format!("{half_side} m"),
            format!("{} m", r.start_half_side),
        ),
        StartArea::Disc => differ(
            "start",
            "the arena disc".into(),
            format!("the square of half side {} m", r.start_half_side),
        ),
    }
}

/// Compares every reference file with the store's cells of the same
/// set-up (one comparison per matching cell: a store may hold the set-up
/// under several profiles or parameter values).
pub fn compare(store: &Path, references: &[PathBuf]) -> Result<Vec<Comparison>, CompareError> {
    let study = crate::load::load_study(store, |_| false)?;
    let scenarios: Vec<(&StudyCell, Option<Scenario>)> =
        study.cells.iter().map(|c| (c, c.scenario())).collect();
    let mut out = Vec::new();
    let labels = distinct_labels(references);
    for (path, label) in references.iter().zip(labels) {
        let mut reference = Reference::read(path)?;
        reference.name = label;
        let setup = &reference.setup;
        let mut matched = Vec::new();
        let mut nearest: Option<(usize, String, String)> = None;
        for (cell, scenario) in &scenarios {
            let Some(s) = scenario else { continue };
            match setup_difference(s, setup) {
                None => matched.push((cell, s)),
                Some(d) => {
                    // Nearest: the cell that differs latest in the list of fields.
                    let rank = FIELD_ORDER
                        .iter()
                        .position(|f| d.starts_with(f))
                        .unwrap_or(0);
                    if nearest.as_ref().is_none_or(|(r, _, _)| rank > *r) {
                        nearest = Some((rank, cell.key.clone(), d));
                    }
                }
            }
        }
        if matched.is_empty() {
            let detail = match nearest {
                Some((_, cell, d)) => format!("the nearest cell, {cell}, differs in {d}"),
                None => "the store has no cells".into(),
            };
            return Err(CompareError::NoMatch {
                reference: path.display().to_string(),
                store: store.display().to_string(),
                detail,
            });
        }
        for (cell, scenario) in matched {
            let roost: Vec<Outcome> = study
                .runs
                .iter()
                .filter(|r| r.cell == cell.key)
                .map(|r| Outcome::new(r.phi_b, r.phi_w, r.first_tick_over_90, r.robots))
                .collect();
            if roost.is_empty() {
                return Err(CompareError::NoRuns {
                    reference: path.display().to_string(),
                    cell: cell.key.clone(),
                });
            }
            out.push(Comparison::new(
                &reference,
                &cell.key,
                scenario.profile.name(),
                roost,
            ));
        }
    }
    Ok(out)
}

/// A label per reference file: its name without `.jsonl`, or, where two
/// files share a name, as many of the folders above it as tell them apart
/// (`a/same`, `b/same`), numbered if even the full paths coincide.
fn distinct_labels(paths: &[PathBuf]) -> Vec<String> {
    let parts = |p: &PathBuf| -> Vec<String> {
        let mut v: Vec<String> = p
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        if let Some(last) = v.last_mut() {
            *last = last.trim_end_matches(".jsonl").to_string();
        }
        v
    };
    let all: Vec<Vec<String>> = paths.iter().map(parts).collect();
    let label = |i: usize, depth: usize| {
        let p = &all[i];
        p[p.len().saturating_sub(depth)..].join("/")
    };
    let mut out = Vec::with_capacity(paths.len());
    for (i, parts) in all.iter().enumerate() {
        let mut depth = 1;
        while depth < parts.len()
            && (0..paths.len()).any(|j| j != i && label(j, depth) == label(i, depth))
        {
            depth += 1;
        }
        out.push(label(i, depth));
    }
    // Identical paths given twice: number the repeats.
    for i in 0..out.len() {
        let repeats = out[..i].iter().filter(|l| **l == out[i]).count();
        if repeats > 0 {
            out[i] = format!("{} #{}", out[i], repeats + 1);
        }
    }
    out
}

/// The fields of [`setup_difference`] in the order it checks them.
const FIELD_ORDER: [&str; 9] = [
    "robots",
    "informed_count",
    "ticks",
    "sample_every",
    "sites:",
    "sites[",
    "wall",
    "start square",
    "start:",
];

fn share(k: u64, n: u64) -> String {
    let p = Proportion::new(k, n);
    match p.wilson() {
        Some((lo, hi)) => format!("{k}/{n} [{:.0}–{:.0} %]", 100.0 * lo, 100.0 * hi),
        None => format!("{k}/{n}"),
    }
}

fn fmt_p(p: f64) -> String {
    if p < 1e-4 {
        format!("{p:.1e}")
    } else {
        format!("{p:.4}")
    }
}

/// One row per comparison: counts with Wilson 95 % intervals, the four
/// p-values and the verdict.
pub fn comparison_table(comparisons: &[Comparison]) -> Table {
    let mut t = Table::new(
        format!(
            "roost against reference runs: a condition is consistent when every p ≥ {SIGNIFICANCE}"
        ),
        &[
            "condition",
            "cell",
            "profile",
            "> 90 % roost",
            "> 90 % reference",
            "p",
            "> 90 % black roost",
            "> 90 % black reference",
            "p",
            "time to 90 %: KS D",
            "p",
            "final largest: KS D",
            "p",
            "median time (s) roost / reference",
            "verdict",
        ],
    );
    for c in comparisons {
        let tests = c.tests();
        let (a, n1) = count(&c.roost, |o| o.consensus);
        let (b, n2) = count(&c.reference, |o| o.consensus);
        let (ab, _) = count(&c.roost, |o| o.black);
        let (bb, _) = count(&c.reference, |o| o.black);
        let median = |v: Vec<f64>| {
            let s = crate::stats::sorted(&v);
            crate::stats::quantile_sorted(&s, 0.5).map_or("–".into(), |m| {
                if m > c.ticks as f64 {
                    "never".to_string()
                } else {
                    format!("{:.0}", m / 10.0)
                }
            })
        };
        t.rows.push(vec![
            c.name.clone(),
            c.cell.clone(),
            c.profile.clone(),
            share(a, n1),
            share(b, n2),
            fmt_p(tests.consensus),
            share(ab, n1),
            share(bb, n2),
            fmt_p(tests.black),
            format!("{:.3}", tests.time.d),
            fmt_p(tests.time.p),
            format!("{:.3}", tests.largest.d),
            fmt_p(tests.largest.p),
            format!("{} / {}", median(c.times(false)), median(c.times(true))),
            if tests.consistent() {
                "consistent"
            } else {
                "differs"
            }
            .to_string(),
        ]);
    }
    t
}

/// Writes the table (text and CSV) and one ECDF figure per comparison
/// (SVG and PNG) into `out`; returns the files written.
pub fn write_comparison(
    comparisons: &[Comparison],
    out: &Path,
) -> Result<Vec<PathBuf>, ReportError> {
    roost_io::check_folder(out)?;
    std::fs::create_dir_all(out).map_err(|cause| ReportError::Io {
        path: out.to_path_buf(),
        cause,
    })?;
    let table = comparison_table(comparisons);
    let mut files = Vec::new();
    for (name, body) in [
        ("compare.txt", table.to_text()),
        ("compare.csv", table.to_csv()),
    ] {
        let path = out.join(name);
        roost_io::write(&path, body)?;
        files.push(path);
    }
    for c in comparisons {
        let stem = out.join(format!(
            "ecdf-{}-{}",
            crate::file_tag(&c.name),
            crate::file_tag(&c.cell)
        ));
        let secs = |v: Vec<f64>| v.into_iter().map(|t| t / 10.0).collect::<Vec<f64>>();
        let title = format!("{} ({}): time to a > 90 % aggregate", c.name, c.profile);
        let reference_label = if c.simulator.is_empty() {
            "reference".to_string()
        } else {
            c.simulator.clone()
        };
        files.extend(ecdf_figure(
            &title,
            &[
                (
                    format!("roost ({} runs)", c.roost.len()),
                    secs(c.times(false)),
                ),
                (
                    format!("{reference_label} ({} runs)", c.reference.len()),
                    secs(c.times(true)),
                ),
            ],
            c.ticks as f64 / 10.0,
            &stem,
        )?);
    }
    Ok(files)
}

impl roost_core::Classify for CompareError {
    fn class(&self) -> roost_core::ErrorClass {
        match self {
            CompareError::Reference(e) => roost_core::Classify::class(e),
            CompareError::Report(e) => roost_core::Classify::class(e),
            CompareError::NoMatch { .. } | CompareError::NoRuns { .. } => {
                roost_core::ErrorClass::Input
            }
        }
    }

    fn io_error(&self) -> Option<&std::io::Error> {
        match self {
            CompareError::Reference(e) => roost_core::Classify::io_error(e),
            CompareError::Report(e) => roost_core::Classify::io_error(e),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn references_with_one_file_name_get_distinct_labels() {
        let p = |s: &str| PathBuf::from(s);
        assert_eq!(
            distinct_labels(&[p("a/same.jsonl"), p("b/same.jsonl"), p("c/other.jsonl")]),
            ["a/same", "b/same", "other"]
        );
        assert_eq!(
            distinct_labels(&[p("x/a/same.jsonl"), p("y/a/same.jsonl")]),
            ["x/a/same", "y/a/same"]
        );
        assert_eq!(
            distinct_labels(&[p("same.jsonl"), p("same.jsonl")]),
            ["same", "same #2"]
        );
    }

    fn outcome(consensus: bool, t: Option<u64>) -> Outcome {
        Outcome {
            consensus,
            black: false,
            first_over_90: t,
            largest: if consensus { 1.0 } else { 0.5 },
        }
    }

    #[test]
    fn identical_samples_are_consistent_and_opposite_ones_differ() {
        let runs: Vec<Outcome> = (0..40)
            .map(|k| outcome(k % 4 != 0, Some(1000 * k + 100)))
            .collect();
        let c = Comparison {
            name: "c".into(),
            reference_path: "c.jsonl".into(),
            simulator: "ARGoS".into(),
            cell: "base".into(),
            profile: "argos-2018".into(),
            ticks: 100_000,
            sample_every: 100,
            roost: runs.clone(),
            reference: runs,
            reference_seconds: None,
        };
        let t = c.tests();
        assert!((t.consensus - 1.0).abs() < 1e-9);
        assert_eq!(t.time.d, 0.0);
        assert!(t.consistent());
        let never: Vec<Outcome> = (0..40).map(|_| outcome(false, None)).collect();
        let c = Comparison { roost: never, ..c };
        let t = c.tests();
        assert!(t.consensus < 1e-10 && t.time.p < 1e-10);
        assert!(!t.consistent());
        assert_eq!(comparison_table(&[c]).rows[0].last().unwrap(), "differs");
    }

    #[test]
    fn never_counts_as_after_the_end() {
        let c = Comparison {
            name: "c".into(),
            reference_path: "c.jsonl".into(),
            simulator: String::new(),
            cell: "base".into(),
            profile: "paper".into(),
            ticks: 1000,
            sample_every: 100,
            roost: vec![outcome(false, None), outcome(true, Some(500))],
            reference: vec![],
            reference_seconds: None,
        };
        assert_eq!(c.times(false), vec![1100.0, 500.0]);
    }
}
