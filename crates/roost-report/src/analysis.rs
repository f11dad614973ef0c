//! Figure data: what each figure shows, computed from a [`Study`] once and
//! used both to draw the figure and to write its CSV, so the two never
//! disagree.

use std::collections::BTreeMap;

use roost_core::{Colour, Experiment};

use crate::stats::{bin_of, quantile_sorted, BoxStats};
use crate::study::{fmt_rho, rho_milli, CellKey, Study};

/// Histogram bins over [0, 1]: 0.05 wide, so that "> 90 %" is the union of
/// the last two bins' upper part and 0.5 falls on an edge.
pub const HIST_BINS: usize = 20;

/// Figure 1, one panel: max(Phi_b, Phi_w) at rho_I = 0 for one N, split by
/// the colour of the largest aggregate.
#[derive(Clone, Debug, PartialEq)]
pub struct HistPanel {
    /// Swarm size N.
    pub robots: u32,
    /// Runs in the cell.
    pub runs: usize,
    /// Per bin: runs whose largest aggregate is on black.
    pub black: Vec<u64>,
    /// Per bin: runs whose largest aggregate is on white.
    pub white: Vec<u64>,
    /// Per bin: runs with Phi_b = Phi_w (no aggregate, or a tie).
    pub tie: Vec<u64>,
}

/// Figure 1 of an arena: one panel per N (sorted).
pub fn histograms(study: &Study, arena: Experiment, sizes: &[u32]) -> Vec<HistPanel> {
    let cells = study.cells();
    sizes
        .iter()
        .map(|&n| {
            let idx = cells
                .get(&CellKey::new(arena, n, 0.0))
                .map_or(&[][..], |v| v.as_slice());
            let mut p = HistPanel {
                robots: n,
                runs: idx.len(),
                black: vec![0; HIST_BINS],
                white: vec![0; HIST_BINS],
                tie: vec![0; HIST_BINS],
            };
            for &i in idx {
                let r = &study.runs[i];
                let b = bin_of(r.largest(), HIST_BINS);
                match r.winner() {
                    Some(Colour::Black) => p.black[b] += 1,
                    Some(Colour::White) => p.white[b] += 1,
                    None => p.tie[b] += 1,
                }
            }
            p
        })
        .collect()
}

/// Figure 2, one box pair: Phi_b and Phi_w of one cell.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxPair {
    /// rho_I in thousandths.
    pub rho_milli: u32,
    /// Phi_b summary (`None`: no runs).
    pub black: Option<BoxStats>,
    /// Phi_w summary.
    pub white: Option<BoxStats>,
}

/// Figure 2, one panel (one N).
#[derive(Clone, Debug, PartialEq)]
pub struct BoxPanel {
    /// Swarm size N.
    pub robots: u32,
    /// One pair per rho_I of the grid, ascending.
    pub pairs: Vec<BoxPair>,
}

/// Figure 2 of an arena over the grid's rho_I values.
pub fn boxplots(study: &Study, arena: Experiment, sizes: &[u32], rhos: &[u32]) -> Vec<BoxPanel> {
    let cells = study.cells();
    sizes
        .iter()
        .map(|&n| BoxPanel {
            robots: n,
            pairs: rhos
                .iter()
                .map(|&rho| {
                    let key = CellKey::at(arena, n, rho);
                    let idx = cells.get(&key).map_or(&[][..], |v| v.as_slice());
                    let b: Vec<f64> = idx.iter().map(|&i| study.runs[i].phi_b).collect();
                    let w: Vec<f64> = idx.iter().map(|&i| study.runs[i].phi_w).collect();
                    BoxPair {
                        rho_milli: rho,
                        black: BoxStats::new(&b),
                        white: BoxStats::new(&w),
                    }
                })
                .collect(),
        })
        .collect()
}

/// Figure 3, one curve: quartiles of Phi_b over runs at each sampled tick.
#[derive(Clone, Debug, PartialEq)]
pub struct Course {
    /// rho_I in thousandths.
    pub rho_milli: u32,
    /// Runs whose time course entered the statistics.
    pub runs: usize,
    /// Runs of the cell without a stored time course (left out).
    pub runs_without_series: usize,
    /// Sampled ticks.
    pub ticks: Vec<u64>,
    /// First quartile of Phi_b per tick.
    pub q1: Vec<f64>,
    /// Median per tick.
    pub median: Vec<f64>,
    /// Third quartile per tick.
    pub q3: Vec<f64>,
}

/// Figure 3: Phi_b over time for N = `robots` at the given rho_I values.
/// Runs are aligned on their sample index; a tick enters only while every
/// run still has a sample there, so that the quartiles at each tick are
/// over the same runs.
pub fn time_courses(study: &Study, arena: Experiment, robots: u32, rhos: &[f64]) -> Vec<Course> {
    let cells = study.cells();
    rhos.iter()
        .map(|&rho| {
            let key = CellKey::new(arena, robots, rho);
            let idx = cells.get(&key).map_or(&[][..], |v| v.as_slice());
            let mut phis: Vec<Vec<f64>> = Vec::new();
            let mut ticks: Vec<u64> = Vec::new();
            let mut without = 0;
            for &i in idx {
                let r = &study.runs[i];
                let Some(s) = study.series.get(&r.run_id) else {
                    without += 1;
                    continue;
                };
                let p: Vec<f64> = (0..s.len()).map(|k| r.phi_b_of(s.sample(k))).collect();
                if ticks.len() < s.ticks.len() {
                    ticks = s.ticks.clone();
                }
                phis.push(p);
            }
            let len = phis.iter().map(Vec::len).min().unwrap_or(0);
            ticks.truncate(len);
            let (mut q1, mut med, mut q3) = (vec![0.0; len], vec![0.0; len], vec![0.0; len]);
            let mut col = vec![0.0; phis.len()];
            for t in 0..len {
                for (c, p) in col.iter_mut().zip(&phis) {
                    *c = p[t];
                }
                col.sort_by(f64::total_cmp);
                q1[t] = quantile_sorted(&col, 0.25).unwrap_or(0.0);
                med[t] = quantile_sorted(&col, 0.5).unwrap_or(0.0);
                q3[t] = quantile_sorted(&col, 0.75).unwrap_or(0.0);
            }
            Course {
                rho_milli: rho_milli(rho),
                runs: phis.len(),
                runs_without_series: without,
                ticks,
                q1,
                median: med,
                q3,
            }
        })
        .collect()
}

/// The grid's N values and rho_I values (thousandths) for one arena: from
/// the plan when it is known, else from the runs.
pub fn grid(study: &Study, arena: Experiment) -> (Vec<u32>, Vec<u32>) {
    let mut sizes = BTreeMap::new();
    let mut rhos = BTreeMap::new();
    let a = arena.number();
    let keys = study
        .expected
        .keys()
        .copied()
        .chain(study.runs.iter().filter_map(|r| r.cell()));
    for k in keys.filter(|k| k.arena == a) {
        sizes.insert(k.robots, ());
        rhos.insert(k.rho_milli, ());
    }
    (sizes.into_keys().collect(), rhos.into_keys().collect())
}

/// Figure 1's data as CSV.
pub fn histograms_csv(arena: Experiment, panels: &[HistPanel]) -> String {
    let mut s = String::from("arena,N,bin_lo,bin_hi,runs_black,runs_white,runs_tie,runs_cell\n");
    for p in panels {
        for b in 0..HIST_BINS {
            let lo = b as f64 / HIST_BINS as f64;
            let hi = (b + 1) as f64 / HIST_BINS as f64;
            s.push_str(&format!(
                "{},{},{lo:.2},{hi:.2},{},{},{},{}\n",
                arena.roman(),
                p.robots,
                p.black[b],
                p.white[b],
                p.tie[b],
                p.runs
            ));
        }
    }
    s
}

/// Figure 2's data as CSV (outliers separated by ';').
pub fn boxplots_csv(arena: Experiment, panels: &[BoxPanel]) -> String {
    let mut s =
        String::from("arena,N,rho_I,colour,runs,q1,median,q3,whisker_lo,whisker_hi,outliers\n");
    for p in panels {
        for pair in &p.pairs {
            for (colour, b) in [("black", &pair.black), ("white", &pair.white)] {
                let rho = fmt_rho(pair.rho_milli);
                match b {
                    Some(b) => s.push_str(&format!(
                        "{},{},{rho},{colour},{},{:.4},{:.4},{:.4},{:.4},{:.4},{}\n",
                        arena.roman(),
                        p.robots,
                        b.n,
                        b.q1,
                        b.median,
                        b.q3,
                        b.whisker_lo,
                        b.whisker_hi,
                        b.outliers
                            .iter()
                            .map(|x| format!("{x:.4}"))
                            .collect::<Vec<_>>()
                            .join(";")
                    )),
                    None => s.push_str(&format!(
                        "{},{},{rho},{colour},0,,,,,,\n",
                        arena.roman(),
                        p.robots
                    )),
                }
            }
        }
    }
    s
}

/// Figure 3's data as CSV.
pub fn time_courses_csv(arena: Experiment, robots: u32, courses: &[Course]) -> String {
    let mut s = String::from("arena,N,rho_I,tick,time_s,runs,q1,median,q3\n");
    for c in courses {
        for (t, &tick) in c.ticks.iter().enumerate() {
            s.push_str(&format!(
                "{},{robots},{},{tick},{},{},{:.4},{:.4},{:.4}\n",
                arena.roman(),
                fmt_rho(c.rho_milli),
                tick as f64 / 10.0,
                c.runs,
                c.q1[t],
                c.median[t],
                c.q3[t]
            ));
        }
    }
    s
}
