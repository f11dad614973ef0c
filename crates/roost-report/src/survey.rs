//! The study page's data: what a study varies, and per cell the outcomes of
//! its runs, whatever the axes are (docs/MODEL.md §6).
//!
//! A study's *axes* are the keys of its cell keys (`arena`, `robots`,
//! `group.A`, `controller.n_cap`, …) with their values in plan order; an
//! axis *varies* when it has more than one value. Every cell gets:
//!
//! - the share of runs won by each kind (the run ends with its largest
//!   aggregate, over 90 % of the swarm, on a site of that kind), and of
//!   runs with no consensus, each with its Wilson interval;
//! - for each kind that some robots reject (informed robots, groups), the
//!   share of runs won among the robots *eligible* for it: an aggregate on
//!   one of its sites holding over 90 % of the robots that accept it,
//!   Φ_k / (1 − the share rejecting k) > 0.9, so that a dissenting
//!   minority does not make a win impossible by definition;
//! - for each kind with two or more sites, the share of runs that end
//!   with at least two aggregates of that kind of at least 10 % of N each
//!   ("split");
//! - Φ per kind and the time to the first > 90 % aggregate: the median of
//!   the runs that reach one (a conditional description), and the
//!   restricted mean over the run from the Kaplan–Meier curve, which
//!   counts a run that never reaches one as censored at its end (the
//!   measure to compare).
//!
//! [`crate::plots`] draws them by the number of varying axes: one gives
//! lines with intervals and box plots, two a heat map per measure with
//! the run count in each cell, more one heat-map panel per value of the
//! others. The same numbers go to CSV and to the cell table.

use std::collections::BTreeMap;

use crate::equivalence::Survival;
use crate::stats::{quantile_sorted, sorted, BoxStats, Proportion, Z95};
use crate::study::{RunRecord, Study};

/// A split aggregate holds at least this fraction of the swarm.
pub const SPLIT_FRACTION: f64 = 0.1;

/// One axis of a study: its key and its values in plan order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Axis {
    /// The key (`informed`, `group.A`, `rab.range`).
    pub key: String,
    /// Its values as written in cell keys, in plan order.
    pub values: Vec<String>,
}

impl Axis {
    /// The axis's name for labels: `rho_I` for `informed`, `N` for
    /// `robots`, `rho_A` for `group.A`, else the key.
    pub fn label(&self) -> String {
        label_of(&self.key)
    }
}

/// A label for an axis key (see [`Axis::label`]).
pub fn label_of(key: &str) -> String {
    match key {
        "informed" => "ρ_I".to_string(),
        "robots" => "N".to_string(),
        k => match k.strip_prefix("group.") {
            Some(g) => format!("ρ_{g}"),
            None => k.to_string(),
        },
    }
}

/// A measure that is a share of runs.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Share {
    /// Runs won by this kind.
    Wins(String),
    /// Runs with no > 90 % aggregate at the end.
    NoConsensus,
    /// Runs that end with over 90 % of the robots that accept this kind
    /// on one of its sites.
    EligibleWins(String),
    /// Runs ending with two or more aggregates of this kind of at least
    /// 10 % of N each.
    Split(String),
}

impl Share {
    /// "P(black wins)", "P(no consensus)", "P(two black aggregates ≥ 10 %)".
    pub fn label(&self) -> String {
        match self {
            Share::Wins(k) => format!("P({k} wins)"),
            Share::NoConsensus => "P(no consensus)".into(),
            Share::EligibleWins(k) => format!("P({k} wins among eligible)"),
            Share::Split(k) => format!("P(two {k} aggregates ≥ 10 %)"),
        }
    }

    /// A file-name tag: `wins-black`, `no-consensus`, `split-black`.
    pub fn tag(&self) -> String {
        match self {
            Share::Wins(k) => format!("wins-{}", crate::file_tag(k)),
            Share::NoConsensus => "no-consensus".into(),
            Share::EligibleWins(k) => format!("eligible-wins-{}", crate::file_tag(k)),
            Share::Split(k) => format!("split-{}", crate::file_tag(k)),
        }
    }
}

/// The outcomes of the runs of one cell.
#[derive(Clone, Debug, PartialEq)]
pub struct CellStats {
    /// The cell key.
    pub key: String,
    /// The cell's value of each study axis (in [`Survey::axes`] order).
    pub values: Vec<String>,
    /// Runs found.
    pub runs: u64,
    /// Runs planned (`None` if the plan is unknown).
    pub planned: Option<u32>,
    /// Each share of [`Survey::shares`], in that order.
    pub shares: Vec<Proportion>,
    /// Φ of each kind of [`Survey::kinds`] at the end of each run (a kind
    /// the cell's arena lacks has none).
    pub phis: Vec<Vec<f64>>,
    /// Time to the first > 90 % aggregate, s, of the runs that had one.
    pub times: Vec<f64>,
    /// The restricted mean time to the first > 90 % aggregate over the
    /// run, s, with its standard error (Kaplan–Meier, a run without one
    /// censored at its end); `None` without runs.
    pub restricted_mean: Option<(f64, f64)>,
}

impl CellStats {
    /// The median time to a > 90 % aggregate, s.
    pub fn median_time(&self) -> Option<f64> {
        quantile_sorted(&sorted(&self.times), 0.5)
    }

    /// Box summary of Φ of kind `k`.
    pub fn phi_box(&self, k: usize) -> Option<BoxStats> {
        BoxStats::new(&self.phis[k])
    }

    /// Box summary of the times to a > 90 % aggregate.
    pub fn time_box(&self) -> Option<BoxStats> {
        BoxStats::new(&self.times)
    }

    /// The restricted mean time, s.
    pub fn mean_time(&self) -> Option<f64> {
        self.restricted_mean.map(|(m, _)| m)
    }

    /// "4,210 ± 380": the restricted mean time with its 95 % half-width, s.
    pub fn describe_mean_time(&self) -> String {
        self.restricted_mean
            .map_or_else(String::new, |(m, se)| format!("{m:.0} ± {:.0}", Z95 * se))
    }
}

/// What a study varies and what each of its cells gave.
#[derive(Clone, Debug, PartialEq)]
pub struct Survey {
    /// Every axis of the cell keys, in plan order.
    pub axes: Vec<Axis>,
    /// The kinds met in the runs, in order of first appearance, with
    /// their readings.
    pub kinds: Vec<(String, f64)>,
    /// The shares measured in every cell: wins per kind, no consensus,
    /// then splits for the kinds that some arena has twice or more.
    pub shares: Vec<Share>,
    /// The cells, in plan order.
    pub cells: Vec<CellStats>,
}

/// Whether run `r` ends with over 90 % of the robots eligible for `kind`
/// (all but the `rejecting` ones) on one of its sites.
pub fn eligible_win(r: &RunRecord, kind: &str, rejecting: u32) -> bool {
    let eligible = r.robots.saturating_sub(rejecting);
    let best = r
        .final_counts
        .iter()
        .zip(&r.site_kinds)
        .filter(|(_, k)| k.as_str() == kind)
        .map(|(&n, _)| n)
        .max()
        .unwrap_or(0);
    eligible > 0 && f64::from(best) > roost_core::metrics::CONSENSUS_FRACTION * f64::from(eligible)
}

/// The robots of a cell that reject each kind, by kind name, from the
/// cell's scenario (none known: none rejects).
fn rejecting_of(study: &Study) -> BTreeMap<String, BTreeMap<String, u32>> {
    study
        .cells
        .iter()
        .filter_map(|c| {
            let s = c.scenario()?;
            let masks = s.group_masks();
            let by_kind = s
                .arena
                .kinds
                .iter()
                .enumerate()
                .map(|(k, kind)| {
                    let n: u32 = masks
                        .iter()
                        .filter(|(_, mask)| mask & (1 << k) == 0)
                        .map(|(count, _)| count)
                        .sum();
                    (kind.name.clone(), n.min(s.robots))
                })
                .collect();
            Some((c.key.clone(), by_kind))
        })
        .collect()
}

/// Whether run `r` ends with at least two aggregates on sites of kind
/// `kind`, each of at least 10 % of N.
pub fn split(r: &RunRecord, kind: &str) -> bool {
    let min = (f64::from(r.robots) * SPLIT_FRACTION - 1e-9).ceil() as u32;
    r.final_counts
        .iter()
        .zip(&r.site_kinds)
        .filter(|(&n, k)| k.as_str() == kind && n >= min.max(1))
        .count()
        >= 2
}

impl Survey {
    /// The survey of `study`: cells in plan order (the runs' own order when
    /// the plan's cells are unknown).
    pub fn new(study: &Study) -> Survey {
        // Cells in plan order, with the planned replicates and their typed
        // axis values; runs of a cell the plan does not list (a plan-less
        // study) follow, without values.
        let mut order: Vec<(String, Option<u32>)> = study
            .cells
            .iter()
            .map(|c| (c.key.clone(), Some(c.replicates)))
            .collect();
        for r in &study.runs {
            if !order.iter().any(|(k, _)| *k == r.cell) {
                order.push((r.cell.clone(), None));
            }
        }
        let values_of: BTreeMap<&str, Vec<(String, String)>> = study
            .cells
            .iter()
            .map(|c| {
                let v = c.axes.iter().map(|(k, v)| (k.clone(), v.text())).collect();
                (c.key.as_str(), v)
            })
            .collect();
        let mut axes: Vec<Axis> = Vec::new();
        for c in &study.cells {
            for (k, v) in &values_of[c.key.as_str()] {
                match axes.iter_mut().find(|a| a.key == *k) {
                    Some(a) => {
                        if !a.values.contains(v) {
                            a.values.push(v.clone());
                        }
                    }
                    None => axes.push(Axis {
                        key: k.clone(),
                        values: vec![v.clone()],
                    }),
                }
            }
        }
        let mut kinds: Vec<(String, f64)> = Vec::new();
        let mut twice: Vec<String> = Vec::new();
        for r in &study.runs {
            for k in &r.kinds {
                if !kinds.iter().any(|(n, _)| *n == k.name) {
                    kinds.push((k.name.clone(), k.reading));
                }
                let sites = r.site_kinds.iter().filter(|s| **s == k.name).count();
                if sites >= 2 && !twice.contains(&k.name) {
                    twice.push(k.name.clone());
                }
            }
        }
        let rejecting = rejecting_of(study);
        let rejected = |kind: &str| {
            rejecting
                .values()
                .any(|r| r.get(kind).is_some_and(|&n| n > 0))
        };
        let mut shares: Vec<Share> = kinds.iter().map(|(k, _)| Share::Wins(k.clone())).collect();
        shares.push(Share::NoConsensus);
        // Wins among the eligible, for the kinds some robots reject.
        shares.extend(
            kinds
                .iter()
                .filter(|(k, _)| rejected(k))
                .map(|(k, _)| Share::EligibleWins(k.clone())),
        );
        // Splits in kind order.
        shares.extend(
            kinds
                .iter()
                .filter(|(k, _)| twice.contains(k))
                .map(|(k, _)| Share::Split(k.clone())),
        );
        let mut by_cell: BTreeMap<&str, Vec<&RunRecord>> = BTreeMap::new();
        for r in &study.runs {
            by_cell.entry(r.cell.as_str()).or_default().push(r);
        }
        let cells = order
            .iter()
            .map(|(key, planned)| {
                let runs = by_cell.get(key.as_str()).cloned().unwrap_or_default();
                let none = Vec::new();
                let parts = values_of.get(key.as_str()).unwrap_or(&none);
                let values = axes
                    .iter()
                    .map(|a| {
                        parts
                            .iter()
                            .find(|(k, _)| *k == a.key)
                            .map_or_else(String::new, |(_, v)| v.clone())
                    })
                    .collect();
                let shares = shares
                    .iter()
                    .map(|s| {
                        Proportion::count(runs.iter(), |r| match s {
                            Share::Wins(k) => r.winner.as_deref() == Some(k.as_str()),
                            Share::NoConsensus => r.winner.is_none(),
                            Share::EligibleWins(k) => {
                                let n = rejecting
                                    .get(key.as_str())
                                    .and_then(|m| m.get(k))
                                    .copied()
                                    .unwrap_or(0);
                                eligible_win(r, k, n)
                            }
                            Share::Split(k) => split(r, k),
                        })
                    })
                    .collect();
                let phis = kinds
                    .iter()
                    .map(|(k, _)| {
                        runs.iter()
                            .filter_map(|r| r.kinds.iter().find(|x| x.name == *k).map(|x| x.phi))
                            .collect()
                    })
                    .collect();
                let times = runs
                    .iter()
                    .filter_map(|r| r.first_tick_over_90.map(|t| t as f64 / 10.0))
                    .collect();
                // Runs of a cell share their length; the shortest bounds
                // the window if they do not.
                let restricted_mean = runs.iter().map(|r| r.ticks).min().map(|ticks| {
                    let window = ticks as f64 / 10.0;
                    let events: Vec<Option<f64>> = runs
                        .iter()
                        .map(|r| r.first_tick_over_90.map(|t| t as f64 / 10.0))
                        .collect();
                    let (mean, var) = Survival::new(&events, window).restricted_mean(window);
                    (mean, var.sqrt())
                });
                CellStats {
                    key: key.clone(),
                    values,
                    runs: runs.len() as u64,
                    planned: *planned,
                    shares,
                    phis,
                    times,
                    restricted_mean,
                }
            })
            .collect();
        Survey {
            axes,
            kinds,
            shares,
            cells,
        }
    }

    /// Indices into [`Survey::axes`] of the axes with more than one value.
    pub fn varying(&self) -> Vec<usize> {
        (0..self.axes.len())
            .filter(|&a| self.axes[a].values.len() > 1)
            .collect()
    }

    /// The layout of the figures: the two heat-map axes (x, y) when two or
    /// more axes vary — the two with the most values, the first in plan
    /// order on x on a tie — and the panel axes, the others in plan order.
    /// With one varying axis it is x, with no y and no panels.
    pub fn layout(&self) -> Layout {
        let varying = self.varying();
        if varying.len() < 2 {
            return Layout {
                x: varying.first().copied(),
                y: None,
                panels: Vec::new(),
            };
        }
        let mut by_size = varying.clone();
        // Stable: among equals, plan order.
        by_size.sort_by_key(|&a| std::cmp::Reverse(self.axes[a].values.len()));
        let (mut x, mut y) = (by_size[0], by_size[1]);
        if self.axes[x].values.len() == self.axes[y].values.len() && y < x {
            std::mem::swap(&mut x, &mut y);
        }
        Layout {
            x: Some(x),
            y: Some(y),
            panels: varying.into_iter().filter(|&a| a != x && a != y).collect(),
        }
    }

    /// The cell with these values of the axes `which` (the others free):
    /// the first such cell in plan order.
    pub fn find(&self, which: &[(usize, &str)]) -> Option<&CellStats> {
        self.cells
            .iter()
            .find(|c| which.iter().all(|&(a, v)| c.values[a] == v))
    }

    /// The panels of the layout: every combination of the panel axes'
    /// values, in plan order, as (axis, value) pairs.
    pub fn panel_values(&self, layout: &Layout) -> Vec<Vec<(usize, String)>> {
        let mut out: Vec<Vec<(usize, String)>> = vec![Vec::new()];
        for &a in &layout.panels {
            out = out
                .into_iter()
                .flat_map(|p| {
                    self.axes[a].values.iter().map(move |v| {
                        let mut p = p.clone();
                        p.push((a, v.clone()));
                        p
                    })
                })
                .collect();
        }
        out
    }

    /// The share `s` pooled over every cell with value `value` of axis
    /// `axis` (its main effect: with the same replicates in every cell,
    /// each combination of the other axes weighs the same).
    pub fn pooled(&self, s: usize, axis: usize, value: &str) -> Proportion {
        let (mut k, mut n) = (0, 0);
        for c in self.cells.iter().filter(|c| c.values[axis] == value) {
            k += c.shares[s].k;
            n += c.shares[s].n;
        }
        Proportion::new(k, n)
    }
}

/// Which axes a figure puts where.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout {
    /// The horizontal axis (`None`: nothing varies).
    pub x: Option<usize>,
    /// The vertical axis of the heat maps.
    pub y: Option<usize>,
    /// One panel per combination of these axes' values.
    pub panels: Vec<usize>,
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::study::StudyCell;
    use roost_core::{Experiment, Profile, Scenario};

    /// A run of arena I ending with `black` and `white` robots on its two
    /// sites, reaching > 90 % at `first` ticks.
    fn run(cell: &str, black: u32, white: u32, first: Option<u64>) -> RunRecord {
        let counts = vec![black, white];
        let (site_kinds, kinds, winner) = RunRecord::paper_kinds(
            &counts,
            &[roost_core::Colour::Black, roost_core::Colour::White],
            20,
        );
        RunRecord {
            run_id: 0,
            arena: Some(Experiment::I),
            robots: 20,
            informed: 0.0,
            seed: 1,
            ticks: 100_000,
            sample_every: 100,
            phi_b: f64::from(black) / 20.0,
            phi_w: f64::from(white) / 20.0,
            first_tick_over_90: first,
            final_counts: counts,
            site_kinds,
            kinds,
            winner,
            cell: cell.into(),
            variant: 0,
            flock: None,
        }
    }

    #[test]
    fn wins_among_the_eligible_discount_the_robots_that_reject_the_kind() {
        // ρ_I = 0.2: 4 of 20 robots reject white. 16 on white is 80 % of
        // the swarm (no win) but every eligible robot (a win among them).
        let scenario = Scenario::preset(Experiment::I, 20, 0.2, Profile::Paper).unwrap();
        let cell = StudyCell {
            key: "c".into(),
            index: 0,
            arena: Some(Experiment::I),
            robots: 20,
            informed: 0.2,
            profile: "paper".into(),
            replicates: 3,
            axes: vec![],
            variant: 0,
            scenario_toml: roost_input::scenario_to_toml(&scenario),
        };
        let study = Study {
            runs: vec![
                run("c", 0, 16, None),
                run("c", 19, 0, Some(30_000)),
                run("c", 3, 14, None),
            ],
            cells: vec![cell],
            ..Study::default()
        };
        let s = Survey::new(&study);
        let at = |share: Share| s.shares.iter().position(|x| *x == share).unwrap();
        let c = &s.cells[0];
        assert_eq!(c.shares[at(Share::Wins("white".into()))].k, 0);
        assert_eq!(c.shares[at(Share::EligibleWins("white".into()))].k, 1);
        assert_eq!(c.shares[at(Share::Wins("black".into()))].k, 1);
        // Nobody rejects black: no eligible share for it.
        assert!(!s.shares.contains(&Share::EligibleWins("black".into())));
        // The restricted mean counts the two runs that never reach 90 % as
        // censored at 10,000 s: (3,000 + 10,000 + 10,000) / 3.
        let (mean, se) = c.restricted_mean.unwrap();
        assert!((mean - 23_000.0 / 3.0).abs() < 1e-9, "{mean}");
        assert!(se > 0.0);
        assert_eq!(c.median_time(), Some(3_000.0));
    }
}
