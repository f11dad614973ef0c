//! Flocking against a reference simulator (docs/VALIDATION.md §4): a
//! store's runs of the `flocking` controller against ARGoS running
//! argos3-examples' foot-bot flocking (scripts/argos/flocking.py), with the
//! aggregation comparison's tests and criterion:
//!
//! - the share of runs whose centroid reaches the light within the run:
//!   Fisher's exact test, and the difference with its 90 % Newcombe
//!   interval, equivalent within ±10 pp ([`SHARE_MARGIN`]);
//! - the time to reach it: a permutation Kolmogorov–Smirnov test ("never"
//!   is one tied value after the end) and the difference in the
//!   Kaplan–Meier restricted mean over the run, equivalent within ±10 % of
//!   the run ([`TIME_MARGIN`]);
//! - the final polarisation and cohesion: permutation KS tests and the
//!   difference in means (Welch, 90 %), equivalent within ±0.1 for
//!   polarisation (a quantity in [0, 1], like a share) and ±10 % of the
//!   reference's mean cohesion (a length, like a time).
//!
//! A condition is *different* when any test of no difference has
//! p < 0.01, *equivalent* when every interval lies within its margin,
//! *undecided* otherwise.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::compare::{CompareError, SIGNIFICANCE};
use crate::equivalence::{
    ks_permutation, restricted_mean_difference, share_difference, Interval, Permutation, Survival,
    Verdict, PERMUTATIONS, SHARE_MARGIN, TIME_MARGIN, Z90,
};
use crate::markup::Table;
use crate::reference::{condition_name, parse_lines, ReferenceError};
use crate::stats::fisher_exact;

/// The margin for the difference in mean final polarisation.
pub const POLARISATION_MARGIN: f64 = 0.10;
/// The margin for the difference in mean final cohesion, as a share of the
/// reference's mean.
pub const COHESION_MARGIN: f64 = 0.10;

const PERMUTATION_SEED: u64 = 0x666c_6f63;

/// The light of a flocking reference set-up.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceLight {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// Height, m.
    pub height: f64,
    /// Intensity.
    pub intensity: f64,
    /// The reach that counts as reaching it, m.
    pub reach: f64,
}

/// The start rectangle of a flocking reference set-up.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceStart {
    /// Left, m.
    pub x_min: f64,
    /// Bottom, m.
    pub y_min: f64,
    /// Right, m.
    pub x_max: f64,
    /// Top, m.
    pub y_max: f64,
}

/// The set-up line of a flocking reference file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlockSetup {
    /// The reference simulator.
    pub simulator: String,
    /// "flocking".
    pub behaviour: String,
    /// The controller's source.
    pub controller: String,
    /// The experiment template.
    pub template: String,
    /// The loop functions.
    pub loop_functions: String,
    /// N.
    pub robots: u32,
    /// Where the robots start.
    pub start: ReferenceStart,
    /// The light.
    pub light: ReferenceLight,
    /// Run length, ticks.
    pub ticks: u64,
    /// Sampling period, ticks.
    pub sample_every: u64,
    /// Period of the stored distance series, ticks.
    pub distance_series_every: u64,
    /// The camera's aperture, degrees.
    pub camera_aperture: f64,
    /// ARGoS's threads.
    pub threads: u32,
}

/// One reference run.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlockRun {
    /// Its seed.
    pub seed: u64,
    /// First sampled tick with the centroid within reach (`None`: never).
    pub reach_tick: Option<u64>,
    /// Final distance from the centroid to the light, m.
    pub light_distance: f64,
    /// Final polarisation.
    pub polarisation: f64,
    /// Final cohesion, m.
    pub cohesion: f64,
    /// Final number of groups.
    pub groups: u32,
    /// Final share in the largest.
    pub largest_group: f64,
    /// The distance every `distance_series_every` ticks, m.
    pub distance_series: Vec<f64>,
    /// Wall time, s.
    pub wall_seconds: Option<f64>,
}

/// A flocking reference file.
#[derive(Clone, Debug, PartialEq)]
pub struct FlockReference {
    /// The file.
    pub path: PathBuf,
    /// The condition's name.
    pub name: String,
    /// The set-up.
    pub setup: FlockSetup,
    /// The runs.
    pub runs: Vec<FlockRun>,
}

/// Whether the reference file at `path` holds flocking runs (its set-up
/// line says `"behaviour": "flocking"`).
pub fn is_flocking(path: &Path) -> bool {
    let Ok(text) = roost_io::read_text(path) else {
        return false;
    };
    let first = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
    serde_json::from_str::<serde_json::Value>(first)
        .ok()
        .and_then(|v| {
            v.get("setup")?
                .get("behaviour")?
                .as_str()
                .map(|b| b == "flocking")
        })
        .unwrap_or(false)
}

impl FlockReference {
    /// Reads and checks a flocking reference file.
    pub fn read(path: &Path) -> Result<FlockReference, ReferenceError> {
        let text = roost_io::read_text(path).map_err(|e| ReferenceError {
            path: path.to_path_buf(),
            message: format!("cannot read: {e}"),
        })?;
        let (setup, runs) =
            parse_lines(&text, path, check_setup, check_run, |r: &FlockRun| r.seed)?;
        Ok(FlockReference {
            path: path.to_path_buf(),
            name: condition_name(path),
            setup,
            runs,
        })
    }
}

fn check_setup(s: &FlockSetup) -> Result<(), String> {
    if s.robots == 0 || s.ticks == 0 || s.sample_every == 0 {
        return Err(format!(
            "robots = {}, ticks = {}, sample_every = {}: expected each ≥ 1",
            s.robots, s.ticks, s.sample_every
        ));
    }
    Ok(())
}

fn check_run(run: &FlockRun, setup: &FlockSetup) -> Result<(), String> {
    if let Some(t) = run.reach_tick.filter(|&t| t > setup.ticks) {
        return Err(format!(
            "reach_tick = {t}: expected a tick ≤ {}",
            setup.ticks
        ));
    }
    if !(0.0..=1.0).contains(&run.polarisation) || !run.cohesion.is_finite() || run.cohesion < 0.0 {
        return Err(format!(
            "polarisation = {}, cohesion = {}: expected a polarisation in [0, 1] and a cohesion ≥ 0",
            run.polarisation, run.cohesion
        ));
    }
    Ok(())
}

/// What one flocking run ended with, in either simulator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlockOutcome {
    /// First sampled tick the centroid was within the light's reach.
    pub reach_tick: Option<u64>,
    /// Final polarisation.
    pub polarisation: f64,
    /// Final cohesion, m.
    pub cohesion: f64,
}

/// One flocking condition: a reference file against the store's cell.
#[derive(Clone, Debug)]
pub struct FlockComparison {
    /// The condition.
    pub name: String,
    /// The reference simulator.
    pub simulator: String,
    /// The store's cell key.
    pub cell: String,
    /// Run length, ticks.
    pub ticks: u64,
    /// Sample period, ticks.
    pub sample_every: u64,
    /// roost's runs.
    pub roost: Vec<FlockOutcome>,
    /// The reference runs.
    pub reference: Vec<FlockOutcome>,
    /// Mean wall time of a reference run, s.
    pub reference_seconds: Option<f64>,
    /// Mean wall time of a roost run, s.
    pub roost_seconds: Option<f64>,
}

/// A difference in means with its interval and tests.
#[derive(Clone, Copy, Debug)]
pub struct MeanDifference {
    /// The means: roost, reference.
    pub means: (f64, f64),
    /// roost's minus the reference's, 90 % Welch interval.
    pub difference: Interval,
    /// The permutation KS test.
    pub ks: Permutation,
}

/// What a flocking comparison measured and tested.
#[derive(Clone, Copy, Debug)]
pub struct FlockTests {
    /// Fisher's exact test on the share reaching the light.
    pub reach: f64,
    /// roost's share minus the reference's, 90 % interval.
    pub reach_difference: Option<Interval>,
    /// Permutation KS on the time to reach.
    pub time: Permutation,
    /// Restricted mean time to reach, difference with 90 % interval, p.
    pub restricted_mean: (Interval, f64),
    /// The restricted means, ticks: roost, reference.
    pub restricted_means: (f64, f64),
    /// Final polarisation.
    pub polarisation: MeanDifference,
    /// Final cohesion.
    pub cohesion: MeanDifference,
    /// The run length, ticks.
    pub window: f64,
}

fn mean_var(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, var)
}

fn none() -> Permutation {
    Permutation {
        statistic: 0.0,
        p: 1.0,
        permutations: 0,
    }
}

/// The difference in means of `x` and `y` (Welch, 90 %) and their
/// permutation KS test.
pub fn mean_difference(x: &[f64], y: &[f64]) -> MeanDifference {
    let ((mx, vx), (my, vy)) = (mean_var(x), mean_var(y));
    let se = (vx / x.len().max(1) as f64 + vy / y.len().max(1) as f64).sqrt();
    let d = mx - my;
    MeanDifference {
        means: (mx, my),
        difference: Interval {
            estimate: d,
            lo: d - Z90 * se,
            hi: d + Z90 * se,
        },
        ks: ks_permutation(x, y, PERMUTATIONS, PERMUTATION_SEED).unwrap_or_else(none),
    }
}

impl FlockTests {
    /// The p-values of the tests of no difference.
    pub fn p_values(&self) -> [f64; 5] {
        [
            self.reach,
            self.restricted_mean.1,
            self.time.p,
            self.polarisation.ks.p,
            self.cohesion.ks.p,
        ]
    }

    /// The quantities whose 90 % interval is not inside its margin.
    pub fn outside_margins(&self) -> Vec<&'static str> {
        let within = [
            (
                "reached",
                self.reach_difference
                    .is_some_and(|d| d.within(SHARE_MARGIN)),
            ),
            (
                "time to reach",
                self.restricted_mean.0.within(TIME_MARGIN * self.window),
            ),
            (
                "polarisation",
                self.polarisation.difference.within(POLARISATION_MARGIN),
            ),
            (
                "cohesion",
                self.cohesion
                    .difference
                    .within(COHESION_MARGIN * self.cohesion.means.1),
            ),
        ];
        within
            .iter()
            .filter(|(_, w)| !w)
            .map(|(name, _)| *name)
            .collect()
    }

    /// Different, equivalent or undecided (the module's criterion).
    pub fn verdict(&self) -> Verdict {
        if self.p_values().iter().any(|&p| p < SIGNIFICANCE) {
            Verdict::Different
        } else if self.outside_margins().is_empty() {
            Verdict::Equivalent
        } else {
            Verdict::Undecided
        }
    }
}

impl FlockComparison {
    /// roost's `runs` against `reference`.
    pub fn new(
        reference: &FlockReference,
        cell: &str,
        roost: Vec<FlockOutcome>,
        roost_seconds: Option<f64>,
    ) -> FlockComparison {
        let seconds: Vec<f64> = reference
            .runs
            .iter()
            .filter_map(|r| r.wall_seconds)
            .collect();
        FlockComparison {
            name: reference.name.clone(),
            simulator: reference.setup.simulator.clone(),
            cell: cell.to_string(),
            ticks: reference.setup.ticks,
            sample_every: reference.setup.sample_every,
            roost,
            reference: reference
                .runs
                .iter()
                .map(|r| FlockOutcome {
                    reach_tick: r.reach_tick,
                    polarisation: r.polarisation,
                    cohesion: r.cohesion,
                })
                .collect(),
            reference_seconds: (!seconds.is_empty())
                .then(|| seconds.iter().sum::<f64>() / seconds.len() as f64),
            roost_seconds,
        }
    }

    fn runs(&self, reference: bool) -> &[FlockOutcome] {
        if reference {
            &self.reference
        } else {
            &self.roost
        }
    }

    /// The tests.
    pub fn tests(&self) -> FlockTests {
        let reached =
            |v: &[FlockOutcome]| v.iter().filter(|o| o.reach_tick.is_some()).count() as u64;
        let (a, n1) = (reached(&self.roost), self.roost.len() as u64);
        let (c, n2) = (reached(&self.reference), self.reference.len() as u64);
        let never = (self.ticks + self.sample_every) as f64;
        let times = |v: &[FlockOutcome]| -> Vec<f64> {
            v.iter()
                .map(|o| o.reach_tick.map_or(never, |t| t as f64))
                .collect()
        };
        let window = self.ticks as f64;
        let survival = |reference: bool| {
            let t: Vec<Option<f64>> = self
                .runs(reference)
                .iter()
                .map(|o| o.reach_tick.map(|t| t as f64))
                .collect();
            Survival::new(&t, window).restricted_mean(window)
        };
        let (rs, rr) = (survival(false), survival(true));
        let field =
            |v: &[FlockOutcome], f: fn(&FlockOutcome) -> f64| v.iter().map(f).collect::<Vec<f64>>();
        FlockTests {
            reach: fisher_exact(a, n1 - a, c, n2 - c),
            reach_difference: share_difference(a, n1, c, n2, Z90),
            time: ks_permutation(
                &times(&self.roost),
                &times(&self.reference),
                PERMUTATIONS,
                PERMUTATION_SEED,
            )
            .unwrap_or_else(none),
            restricted_mean: restricted_mean_difference(rs, rr, Z90),
            restricted_means: (rs.0, rr.0),
            polarisation: mean_difference(
                &field(&self.roost, |o| o.polarisation),
                &field(&self.reference, |o| o.polarisation),
            ),
            cohesion: mean_difference(
                &field(&self.roost, |o| o.cohesion),
                &field(&self.reference, |o| o.cohesion),
            ),
            window,
        }
    }
}

/// The store's flocking cells against each flocking reference file: a cell
/// matches when it runs the `flocking` controller with the reference's N,
/// run length, sampling, start rectangle, light and camera aperture.
pub fn compare_flocking(
    store: &Path,
    references: &[PathBuf],
) -> Result<Vec<FlockComparison>, CompareError> {
    let study = crate::load::load_study(store, |_| false)?;
    let rows = roost_store::read_runs(store).map_err(|e| crate::ReportError::Store {
        path: store.to_path_buf(),
        cause: Box::new(e),
    })?;
    let mut out = Vec::new();
    for path in references {
        let reference = FlockReference::read(path)?;
        let setup = &reference.setup;
        let mut matched = false;
        let mut nearest = None;
        for cell in &study.cells {
            let Some(s) = cell.scenario() else { continue };
            match flock_setup_difference(&s, setup) {
                Some(d) => {
                    nearest.get_or_insert((cell.key.clone(), d));
                    continue;
                }
                None => matched = true,
            }
            let runs: Vec<&roost_store::RunRow> =
                rows.iter().filter(|r| r.cell == cell.key).collect();
            let metric = |r: &roost_store::RunRow, name: &str| {
                r.metrics
                    .iter()
                    .find(|(n, _)| *n == name)
                    .map(|(_, v)| v.clone())
            };
            let real = |r: &roost_store::RunRow, name: &str| match metric(r, name) {
                Some(roost_store::record::Datum::Real(x)) => x,
                _ => f64::NAN,
            };
            let roost: Vec<FlockOutcome> = runs
                .iter()
                .map(|r| FlockOutcome {
                    reach_tick: match metric(r, "flock_reach_tick") {
                        Some(roost_store::record::Datum::UInt(t)) => Some(t),
                        _ => None,
                    },
                    polarisation: real(r, "flock_polarisation"),
                    cohesion: real(r, "flock_cohesion"),
                })
                .collect();
            if roost.is_empty() || roost.iter().any(|o| o.polarisation.is_nan()) {
                return Err(CompareError::NoRuns {
                    reference: path.display().to_string(),
                    cell: cell.key.clone(),
                });
            }
            let seconds = runs.iter().map(|r| r.wall_seconds).sum::<f64>() / runs.len() as f64;
            out.push(FlockComparison::new(
                &reference,
                &cell.key,
                roost,
                Some(seconds),
            ));
        }
        if !matched {
            return Err(CompareError::NoMatch {
                reference: path.display().to_string(),
                store: store.display().to_string(),
                detail: match nearest {
                    Some((cell, d)) => {
                        format!("the first flocking-capable cell, {cell}, differs in {d}")
                    }
                    None => "the store has no cells".into(),
                },
            });
        }
    }
    Ok(out)
}

/// How a scenario differs from a flocking reference set-up, if it does.
pub fn flock_setup_difference(s: &roost_core::Scenario, r: &FlockSetup) -> Option<String> {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * a.abs().max(b.abs()).max(1.0);
    if s.controller.name != roost_core::flocking::FLOCKING {
        return Some(format!(
            "controller: {} here, flocking there",
            s.controller.name
        ));
    }
    if s.robots != r.robots {
        return Some(format!("robots: {} here, {} there", s.robots, r.robots));
    }
    if s.ticks != r.ticks || s.sample_every != r.sample_every {
        return Some(format!(
            "ticks: {} every {} here, {} every {} there",
            s.ticks, s.sample_every, r.ticks, r.sample_every
        ));
    }
    let aperture = match s.controller.get("camera_aperture") {
        Some(roost_core::ParamValue::Number(a)) => *a,
        _ => 80.0,
    };
    if !close(aperture, r.camera_aperture) {
        return Some(format!(
            "camera_aperture: {aperture} here, {} there",
            r.camera_aperture
        ));
    }
    let start = r.start;
    match s.start {
        roost_core::params::StartArea::Rect {
            x_min,
            y_min,
            x_max,
            y_max,
        } if close(x_min, start.x_min)
            && close(y_min, start.y_min)
            && close(x_max, start.x_max)
            && close(y_max, start.y_max) => {}
        other => return Some(format!("start: {other:?} here, {start:?} there")),
    }
    let l = &r.light;
    match s.arena.lights.as_slice() {
        [light]
            if close(light.x, l.x)
                && close(light.y, l.y)
                && close(light.height, l.height)
                && close(light.intensity, l.intensity)
                && close(light.reach, l.reach)
                && light.seen_by.as_ref().is_none_or(|_| s.informed == 1.0) => {}
        other => {
            return Some(format!(
                "lights: {other:?} here, {l:?} there (every robot sensing it)"
            ))
        }
    }
    None
}

/// The flocking comparisons as a table: per condition the share reaching
/// the light, the restricted mean time, polarisation and cohesion with
/// their differences, and the verdict.
pub fn flock_table(comparisons: &[FlockComparison]) -> Table {
    let mut t = Table::new(
        "Flocking against the reference simulator",
        &[
            "condition",
            "runs (roost / ref)",
            "reached (roost / ref)",
            "Δ reached, pp [90 %]",
            "mean time to reach, s (roost / ref)",
            "Δ time, s [90 %]",
            "polarisation (roost / ref)",
            "Δ polarisation [90 %]",
            "cohesion, m (roost / ref)",
            "Δ cohesion, m [90 %]",
            "min p",
            "verdict",
        ],
    );
    for c in comparisons {
        let x = c.tests();
        let reached = |v: &[FlockOutcome]| v.iter().filter(|o| o.reach_tick.is_some()).count();
        let interval = |i: Interval, scale: f64, digits: usize| {
            format!(
                "{:+.d$} [{:+.d$}, {:+.d$}]",
                scale * i.estimate,
                scale * i.lo,
                scale * i.hi,
                d = digits
            )
        };
        t.rows.push(vec![
            c.name.clone(),
            format!("{} / {}", c.roost.len(), c.reference.len()),
            format!("{} / {}", reached(&c.roost), reached(&c.reference)),
            x.reach_difference
                .map_or("—".into(), |d| interval(d, 100.0, 1)),
            format!(
                "{:.1} / {:.1}",
                x.restricted_means.0 / 10.0,
                x.restricted_means.1 / 10.0
            ),
            interval(x.restricted_mean.0, 0.1, 1),
            format!(
                "{:.3} / {:.3}",
                x.polarisation.means.0, x.polarisation.means.1
            ),
            interval(x.polarisation.difference, 1.0, 3),
            format!("{:.3} / {:.3}", x.cohesion.means.0, x.cohesion.means.1),
            interval(x.cohesion.difference, 1.0, 3),
            format!("{:.3}", x.p_values().iter().fold(1.0f64, |a, &b| a.min(b))),
            x.verdict().word().to_string(),
        ]);
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outcome(t: Option<u64>, p: f64, c: f64) -> FlockOutcome {
        FlockOutcome {
            reach_tick: t,
            polarisation: p,
            cohesion: c,
        }
    }

    fn comparison(roost: Vec<FlockOutcome>, reference: Vec<FlockOutcome>) -> FlockComparison {
        FlockComparison {
            name: "x".into(),
            simulator: "ARGoS".into(),
            cell: "c".into(),
            ticks: 3000,
            sample_every: 10,
            roost,
            reference,
            reference_seconds: None,
            roost_seconds: None,
        }
    }

    #[test]
    fn the_same_large_samples_are_equivalent_and_a_slow_swarm_is_different() {
        let same: Vec<FlockOutcome> = (0..200)
            .map(|k| {
                outcome(
                    Some(1900 + (k % 20) * 10),
                    0.5 + 0.002 * (k % 100) as f64,
                    0.66 + 0.0001 * (k % 50) as f64,
                )
            })
            .collect();
        let c = comparison(same.clone(), same.clone());
        assert_eq!(c.tests().verdict(), Verdict::Equivalent);
        // Twice as slow, half of them never arriving: different.
        let slow: Vec<FlockOutcome> = (0..200)
            .map(|k| outcome((k % 2 == 0).then_some(2800), 0.5, 0.66))
            .collect();
        let c = comparison(slow, same.clone());
        assert_eq!(c.tests().verdict(), Verdict::Different);
        // Five runs each: undecided.
        let c = comparison(same[..5].to_vec(), same[100..105].to_vec());
        assert_eq!(c.tests().verdict(), Verdict::Undecided);
    }

    #[test]
    fn a_difference_in_cohesion_alone_is_found() {
        let a: Vec<FlockOutcome> = (0..100)
            .map(|k| outcome(Some(2000), 0.9, 0.66 + 0.001 * (k % 10) as f64))
            .collect();
        let b: Vec<FlockOutcome> = (0..100)
            .map(|k| outcome(Some(2000), 0.9, 0.80 + 0.001 * (k % 10) as f64))
            .collect();
        let t = comparison(a, b).tests();
        assert!(t.cohesion.ks.p < 0.01 && t.cohesion.difference.hi < 0.0);
        assert_eq!(t.verdict(), Verdict::Different);
    }
}
