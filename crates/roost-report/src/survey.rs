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
//! - for each kind with two or more sites, the share of runs that end
//!   with at least two aggregates of that kind of at least 10 % of N each
//!   ("split");
//! - Φ per kind and the time to the first > 90 % aggregate.
//!
//! [`crate::plots`] draws them by the number of varying axes: one gives
//! lines with intervals and box plots, two a heat map per measure with
//! the run count in each cell, more one heat-map panel per value of the
//! others. The same numbers go to CSV and to the cell table.

use std::collections::BTreeMap;

use crate::stats::{quantile_sorted, sorted, BoxStats, Proportion};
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
            Share::Split(k) => format!("P(two {k} aggregates ≥ 10 %)"),
        }
    }

    /// A file-name tag: `wins-black`, `no-consensus`, `split-black`.
    pub fn tag(&self) -> String {
        match self {
            Share::Wins(k) => format!("wins-{}", crate::file_tag(k)),
            Share::NoConsensus => "no-consensus".into(),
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
        let mut shares: Vec<Share> = kinds.iter().map(|(k, _)| Share::Wins(k.clone())).collect();
        shares.push(Share::NoConsensus);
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
                CellStats {
                    key: key.clone(),
                    values,
                    runs: runs.len() as u64,
                    planned: *planned,
                    shares,
                    phis,
                    times,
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

/// Newcombe's hybrid score interval (his method 10) for the difference of
/// two independent proportions p1 − p2, from their Wilson intervals.
pub fn difference(a: &Proportion, b: &Proportion) -> Option<(f64, f64, f64)> {
    let (p1, (l1, u1)) = (a.estimate()?, a.wilson()?);
    let (p2, (l2, u2)) = (b.estimate()?, b.wilson()?);
    let d = p1 - p2;
    let lo = d - ((p1 - l1).powi(2) + (u2 - p2).powi(2)).sqrt();
    let hi = d + ((u1 - p1).powi(2) + (p2 - l2).powi(2)).sqrt();
    Some((d, lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newcombe_interval_brackets_the_difference() {
        let (d, lo, hi) = difference(&Proportion::new(30, 40), &Proportion::new(10, 40)).unwrap();
        assert!((d - 0.5).abs() < 1e-12);
        // Newcombe (1998), method 10, recomputed by hand: about [0.29, 0.65].
        assert!(lo > 0.28 && lo < 0.32, "{lo}");
        assert!(hi > 0.63 && hi < 0.67, "{hi}");
    }
}
