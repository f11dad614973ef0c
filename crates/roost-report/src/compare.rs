//! roost set against reference runs of another simulator, condition by
//! condition and pooled: for each reference file, the store's cell with
//! the same set-up, the differences in what a run ends with and how fast
//! it gets there, with their intervals, and tests (see [`crate::equivalence`]).
//!
//! For each condition:
//! - the share of runs ending with a > 90 % aggregate, and with > 90 % on
//!   black: the difference with its 90 % Newcombe interval, Fisher's
//!   exact test, and the smallest difference the sample sizes detect with
//!   80 % power;
//! - the time to a > 90 % aggregate (censored at the run's end: a run that
//!   never gets one): Kaplan–Meier, the restricted mean over the run with
//!   its 90 % interval, and the permutation Kolmogorov–Smirnov test;
//! - the final largest aggregate max(Phi_b, Phi_w): the permutation KS test.
//!
//! A condition's verdict is *different* when a test has p < [`SIGNIFICANCE`],
//! *equivalent* when the two share differences lie within ±[`SHARE_MARGIN`]
//! and the restricted mean within ±[`TIME_MARGIN`] of the run by two
//! one-sided tests, and *undecided* otherwise. Pooled over the conditions
//! of one profile, the Mantel–Haenszel difference of each share is set
//! against ±[`POOLED_MARGIN`], with the Cochran–Mantel–Haenszel test.

use std::path::{Path, PathBuf};

use crate::study::StudyCell;
use roost_core::params::StartArea;
use roost_core::scenario::Scenario;

use crate::equivalence::{
    detectable_difference, ks_permutation, mantel_haenszel, restricted_mean_difference,
    share_difference, Interval, Permutation, Pooled, Stratum, Survival, Verdict, PERMUTATIONS,
    POOLED_MARGIN, SHARE_MARGIN, TIME_MARGIN, Z90,
};
use crate::figures::ecdf_figure;
use crate::markup::Table;
use crate::reference::{Reference, ReferenceSetup};
use crate::stats::{fisher_exact, Proportion, Z95};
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

/// The power a comparison's sample sizes are judged at.
pub const POWER: f64 = 0.8;

/// The seed of the permutation tests' stream: fixed, so that a comparison
/// gives the same p-values every time.
const PERMUTATION_SEED: u64 = 0x7065_726d;

/// What a comparison measured and tested.
#[derive(Clone, Copy, Debug)]
pub struct Tests {
    /// Fisher's exact test on the > 90 % share.
    pub consensus: f64,
    /// Fisher's exact test on the > 90 %-on-black share.
    pub black: f64,
    /// Permutation KS on the time to a > 90 % aggregate ("never" is one
    /// tied value after the end: censored there).
    pub time: Permutation,
    /// Permutation KS on the final largest aggregate.
    pub largest: Permutation,
    /// roost's > 90 % share minus the reference's, 90 % interval.
    pub consensus_difference: Option<Interval>,
    /// The same for > 90 % on black.
    pub black_difference: Option<Interval>,
    /// roost's restricted mean time to a > 90 % aggregate over the run
    /// minus the reference's, ticks, 90 % interval; and its z test's p.
    pub restricted_mean: (Interval, f64),
    /// The restricted means, ticks: roost, reference.
    pub restricted_means: (f64, f64),
    /// The smallest difference in the > 90 % share that Fisher's test at
    /// [`SIGNIFICANCE`] detects with [`POWER`] at these sample sizes,
    /// around the pooled share (`None`: not even 100 pp).
    pub detectable: Option<f64>,
    /// The window of the restricted means, ticks (the run length).
    pub window: f64,
}

impl Tests {
    /// The p-values of the tests of no difference: Fisher on the two
    /// shares, the restricted mean's z test, the two permutation KS tests.
    pub fn p_values(&self) -> [f64; 5] {
        [
            self.consensus,
            self.black,
            self.restricted_mean.1,
            self.time.p,
            self.largest.p,
        ]
    }

    /// The smallest of them.
    pub fn min_p(&self) -> f64 {
        self.p_values().into_iter().fold(1.0, f64::min)
    }

    /// Different, equivalent or undecided (see the module docs).
    pub fn verdict(&self) -> Verdict {
        if self.min_p() < SIGNIFICANCE {
            return Verdict::Different;
        }
        let shares = [self.consensus_difference, self.black_difference]
            .map(|d| d.is_some_and(|d| d.within(SHARE_MARGIN)));
        let time = self.restricted_mean.0.within(TIME_MARGIN * self.window);
        if shares.iter().all(|&s| s) && time {
            Verdict::Equivalent
        } else {
            Verdict::Undecided
        }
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
        let never = (self.ticks + self.sample_every) as f64;
        self.runs(reference)
            .iter()
            .map(|o| o.first_over_90.map_or(never, |t| t as f64))
            .collect()
    }

    fn runs(&self, reference: bool) -> &[Outcome] {
        if reference {
            &self.reference
        } else {
            &self.roost
        }
    }

    /// The Kaplan–Meier curve of the time to a > 90 % aggregate, ticks,
    /// censored at the run's end.
    pub fn survival(&self, reference: bool) -> Survival {
        let times: Vec<Option<f64>> = self
            .runs(reference)
            .iter()
            .map(|o| o.first_over_90.map(|t| t as f64))
            .collect();
        Survival::new(&times, self.ticks as f64)
    }

    /// The > 90 % shares as a stratum of a pooled analysis (roost first).
    pub fn stratum(&self, f: fn(&Outcome) -> bool) -> Stratum {
        let (a, n1) = count(&self.roost, f);
        let (c, n2) = count(&self.reference, f);
        Stratum { a, n1, c, n2 }
    }

    /// The tests.
    pub fn tests(&self) -> Tests {
        let fisher = |f: fn(&Outcome) -> bool| {
            let s = self.stratum(f);
            fisher_exact(s.a, s.n1 - s.a, s.c, s.n2 - s.c)
        };
        let difference = |f: fn(&Outcome) -> bool| {
            let s = self.stratum(f);
            share_difference(s.a, s.n1, s.c, s.n2, Z90)
        };
        let largest = |v: &[Outcome]| v.iter().map(|o| o.largest).collect::<Vec<_>>();
        let none = Permutation {
            statistic: 0.0,
            p: 1.0,
            permutations: 0,
        };
        let permutation = |x: &[f64], y: &[f64]| {
            ks_permutation(x, y, PERMUTATIONS, PERMUTATION_SEED).unwrap_or(none)
        };
        let window = self.ticks as f64;
        let roost = self.survival(false).restricted_mean(window);
        let reference = self.survival(true).restricted_mean(window);
        let consensus = self.stratum(|o| o.consensus);
        let pooled_share =
            (consensus.a + consensus.c) as f64 / (consensus.n1 + consensus.n2).max(1) as f64;
        Tests {
            consensus: fisher(|o| o.consensus),
            black: fisher(|o| o.black),
            time: permutation(&self.times(false), &self.times(true)),
            largest: permutation(&largest(&self.roost), &largest(&self.reference)),
            consensus_difference: difference(|o| o.consensus),
            black_difference: difference(|o| o.black),
            restricted_mean: restricted_mean_difference(roost, reference, Z90),
            restricted_means: (roost.0, reference.0),
            detectable: detectable_difference(
                pooled_share,
                consensus.n1,
                consensus.n2,
                SIGNIFICANCE,
                POWER,
            ),
            window,
        }
    }
}

/// The conditions of one profile against one simulator, pooled.
#[derive(Clone, Debug)]
pub struct PooledEvidence {
    /// The profile.
    pub profile: String,
    /// The reference simulator.
    pub simulator: String,
    /// The conditions pooled.
    pub conditions: Vec<String>,
    /// The > 90 % share, 90 % interval.
    pub consensus: Pooled,
    /// The same with a 95 % interval.
    pub consensus_95: Interval,
    /// The > 90 %-on-black share, 90 % interval.
    pub black: Pooled,
}

impl PooledEvidence {
    /// Equivalent within ±[`POOLED_MARGIN`], different (CMH p <
    /// [`SIGNIFICANCE`]), or undecided, both shares taken together.
    pub fn verdict(&self) -> Verdict {
        Verdict::all(
            [&self.consensus, &self.black]
                .map(|s| s.difference.verdict(POOLED_MARGIN, s.p, SIGNIFICANCE)),
        )
    }
}

/// Every test of a set of comparisons taken as one family: the smallest
/// p-value after Bonferroni's correction (at most 1), and how many tests
/// there are (five per condition, two per pooled group). Below
/// [`SIGNIFICANCE`], the set differs at that family-wise level: a pair
/// of identical simulators is flagged in at most one set in a hundred,
/// however many conditions it holds.
pub fn family_p(comparisons: &[Comparison]) -> (f64, usize) {
    let mut ps: Vec<f64> = comparisons
        .iter()
        .flat_map(|c| c.tests().p_values())
        .collect();
    ps.extend(
        pooled(comparisons)
            .iter()
            .flat_map(|e| [e.consensus.p, e.black.p]),
    );
    let k = ps.len();
    let min = ps.into_iter().fold(1.0, f64::min);
    ((min * k as f64).min(1.0), k)
}

/// The comparisons pooled by profile and simulator (in order of first
/// appearance), for those with at least one condition of runs.
pub fn pooled(comparisons: &[Comparison]) -> Vec<PooledEvidence> {
    let mut groups: Vec<(&str, &str, Vec<&Comparison>)> = Vec::new();
    for c in comparisons {
        match groups
            .iter_mut()
            .find(|(p, s, _)| *p == c.profile && *s == c.simulator)
        {
            Some(g) => g.2.push(c),
            None => groups.push((&c.profile, &c.simulator, vec![c])),
        }
    }
    groups
        .into_iter()
        .filter_map(|(profile, simulator, members)| {
            let strata = |f: fn(&Outcome) -> bool| -> Vec<Stratum> {
                members.iter().map(|c| c.stratum(f)).collect()
            };
            let consensus = mantel_haenszel(&strata(|o| o.consensus), Z90)?;
            let consensus_95 = mantel_haenszel(&strata(|o| o.consensus), Z95)?.difference;
            let black = mantel_haenszel(&strata(|o| o.black), Z90)?;
            Some(PooledEvidence {
                profile: profile.to_string(),
                simulator: simulator.to_string(),
                conditions: members.iter().map(|c| c.name.clone()).collect(),
                consensus,
                consensus_95,
                black,
            })
        })
        .collect()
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
        StartArea::Rect {
            x_min,
            y_min,
            x_max,
            y_max,
        } => differ(
            "start",
            format!("the rectangle ({x_min}, {y_min}) to ({x_max}, {y_max})"),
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

/// "+7.2 [1.8, 12.6]" in percentage points, or "–".
fn pp(d: Option<Interval>) -> String {
    d.map_or("–".into(), |d| d.describe(100.0, 1))
}

/// One row per comparison: counts with Wilson 95 % intervals, the
/// differences with their 90 % intervals, the tests, the power and the
/// verdict.
pub fn comparison_table(comparisons: &[Comparison]) -> Table {
    let mut t = Table::new(
        format!(
            "roost against reference runs: differences roost − reference with 90 % intervals; \
             equivalent: shares within ±{:.0} pp and restricted mean time within ±{:.0} % of the run \
             (two one-sided tests at 5 %); different: a test at p < {SIGNIFICANCE}; \
             detectable: the difference in the > 90 % share Fisher's test finds with {:.0} % power",
            100.0 * SHARE_MARGIN,
            100.0 * TIME_MARGIN,
            100.0 * POWER
        ),
        &[
            "condition",
            "cell",
            "profile",
            "> 90 % roost",
            "> 90 % reference",
            "difference (pp)",
            "p",
            "detectable (pp)",
            "> 90 % black roost",
            "> 90 % black reference",
            "difference (pp)",
            "p",
            "restricted mean time (s) roost / reference",
            "difference (s)",
            "p",
            "time to 90 %: permutation KS D",
            "p",
            "final largest: permutation KS D",
            "p",
            "verdict",
        ],
    );
    for c in comparisons {
        let tests = c.tests();
        let (a, n1) = count(&c.roost, |o| o.consensus);
        let (b, n2) = count(&c.reference, |o| o.consensus);
        let (ab, _) = count(&c.roost, |o| o.black);
        let (bb, _) = count(&c.reference, |o| o.black);
        let (rm, rm_p) = tests.restricted_mean;
        t.rows.push(vec![
            c.name.clone(),
            c.cell.clone(),
            c.profile.clone(),
            share(a, n1),
            share(b, n2),
            pp(tests.consensus_difference),
            fmt_p(tests.consensus),
            tests
                .detectable
                .map_or("> 100".into(), |d| format!("{:.0}", 100.0 * d)),
            share(ab, n1),
            share(bb, n2),
            pp(tests.black_difference),
            fmt_p(tests.black),
            format!(
                "{:.0} / {:.0}",
                tests.restricted_means.0 / 10.0,
                tests.restricted_means.1 / 10.0
            ),
            rm.describe(0.1, 0),
            fmt_p(rm_p),
            format!("{:.3}", tests.time.statistic),
            fmt_p(tests.time.p),
            format!("{:.3}", tests.largest.statistic),
            fmt_p(tests.largest.p),
            tests.verdict().word().to_string(),
        ]);
    }
    t
}

/// One row per profile: the conditions pooled by Mantel–Haenszel.
pub fn pooled_table(pooled: &[PooledEvidence]) -> Table {
    let mut t = Table::new(
        format!(
            "Pooled over conditions (Mantel–Haenszel, strata = conditions): differences roost − \
             reference; equivalent: 90 % interval within ±{:.0} pp; different: CMH p < {SIGNIFICANCE}",
            100.0 * POOLED_MARGIN
        ),
        &[
            "profile",
            "simulator",
            "conditions",
            "> 90 %: difference (pp) [90 %]",
            "[95 %]",
            "odds ratio",
            "CMH p",
            "> 90 % black: difference (pp) [90 %]",
            "CMH p",
            "verdict",
        ],
    );
    for e in pooled {
        t.rows.push(vec![
            e.profile.clone(),
            e.simulator.clone(),
            e.conditions.len().to_string(),
            e.consensus.difference.describe(100.0, 1),
            format!(
                "[{:.1}, {:.1}]",
                100.0 * e.consensus_95.lo,
                100.0 * e.consensus_95.hi
            ),
            e.consensus
                .odds_ratio
                .map_or("–".into(), |o| format!("{o:.2}")),
            fmt_p(e.consensus.p),
            e.black.difference.describe(100.0, 1),
            fmt_p(e.black.p),
            e.verdict().word().to_string(),
        ]);
    }
    t
}

/// The per-condition table and the pooled one, as text.
pub fn comparison_text(comparisons: &[Comparison]) -> String {
    let mut text = comparison_table(comparisons).to_text();
    text.push('\n');
    text.push_str(&pooled_table(&pooled(comparisons)).to_text());
    let verdicts: Vec<Verdict> = comparisons.iter().map(|c| c.tests().verdict()).collect();
    let of = |v: Verdict| verdicts.iter().filter(|&&x| x == v).count();
    text.push_str(&format!(
        "\nVerdicts: {} equivalent, {} different, {} undecided (of {} conditions)\n",
        of(Verdict::Equivalent),
        of(Verdict::Different),
        of(Verdict::Undecided),
        verdicts.len()
    ));
    let (p, k) = family_p(comparisons);
    text.push_str(&format!(
        "All {k} tests as one family (Bonferroni): smallest corrected p = {}: {}\n",
        fmt_p(p),
        if p < SIGNIFICANCE {
            format!("different at the family-wise level {SIGNIFICANCE}")
        } else {
            format!("no difference at the family-wise level {SIGNIFICANCE}")
        }
    ));
    text
}

/// Writes the tables (text and CSV) and one ECDF figure per comparison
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
    let pooled = pooled_table(&pooled(comparisons));
    let mut files = Vec::new();
    for (name, body) in [
        ("compare.txt", comparison_text(comparisons)),
        ("compare.csv", table.to_csv()),
        ("compare-pooled.csv", pooled.to_csv()),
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
        // With every run censored at one end, the ECDF is 1 − Kaplan–Meier.
        let title = format!(
            "{} ({}): share of runs with a > 90 % aggregate (1 − Kaplan–Meier)",
            c.name, c.profile
        );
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

    fn comparison(name: &str, roost: Vec<Outcome>, reference: Vec<Outcome>) -> Comparison {
        Comparison {
            name: name.into(),
            reference_path: format!("{name}.jsonl").into(),
            simulator: "ARGoS".into(),
            cell: "base".into(),
            profile: "argos-2018".into(),
            ticks: 100_000,
            sample_every: 100,
            roost,
            reference,
            reference_seconds: None,
        }
    }

    fn runs(n: u64) -> Vec<Outcome> {
        (0..n)
            .map(|k| outcome(k % 4 != 0, Some(1000 * (k % 40) + 100)))
            .collect()
    }

    #[test]
    fn identical_samples_are_undecided_when_small_equivalent_when_large_and_opposite_ones_differ() {
        // 40 against 40: no difference, but the interval is wider than the
        // margin.
        let c = comparison("c", runs(40), runs(40));
        let t = c.tests();
        assert!((t.consensus - 1.0).abs() < 1e-9);
        assert_eq!(t.time.statistic, 0.0);
        assert_eq!(t.consensus_difference.unwrap().estimate, 0.0);
        assert!(t.consensus_difference.unwrap().hi > SHARE_MARGIN);
        assert_eq!(t.verdict(), Verdict::Undecided);
        // 400 against 400: equivalent.
        let t = comparison("c", runs(400), runs(400)).tests();
        assert!(t.consensus_difference.unwrap().within(SHARE_MARGIN));
        assert!(t.restricted_mean.0.within(TIME_MARGIN * t.window));
        assert_eq!(t.verdict(), Verdict::Equivalent);
        // A swarm that never aggregates: different.
        let never: Vec<Outcome> = (0..40).map(|_| outcome(false, None)).collect();
        let c = comparison("c", never, runs(40));
        let t = c.tests();
        assert!(t.consensus < 1e-10 && t.time.p < 1e-3, "{t:?}");
        assert_eq!(t.verdict(), Verdict::Different);
        assert_eq!(comparison_table(&[c]).rows[0].last().unwrap(), "different");
    }

    #[test]
    fn pooling_finds_a_difference_each_condition_is_too_small_to_see() {
        // Six conditions, 100 against 40 runs, roost 10 pp above the
        // reference in each: no condition is different, the pool is.
        let with = |n: u64, share: f64| -> Vec<Outcome> {
            let k = (share * n as f64).round() as u64;
            (0..n)
                .map(|i| outcome(i < k, Some(1000 * (i % 40) + 100)))
                .collect()
        };
        let conditions: Vec<Comparison> = (0..6)
            .map(|i| comparison(&format!("c{i}"), with(100, 0.8), with(40, 0.7)))
            .collect();
        for c in &conditions {
            assert_ne!(c.tests().verdict(), Verdict::Different);
        }
        let pooled = pooled(&conditions);
        assert_eq!(pooled.len(), 1);
        let e = &pooled[0];
        assert_eq!(e.conditions.len(), 6);
        assert!((e.consensus.difference.estimate - 0.1).abs() < 1e-9);
        assert!(e.consensus.p < SIGNIFICANCE, "{e:?}");
        assert_eq!(e.verdict(), Verdict::Different);
        let text = comparison_text(&conditions);
        assert!(text.contains("Pooled over conditions"), "{text}");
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
