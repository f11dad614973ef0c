//! The published claims read as the paper's figures show them, computed
//! the way the authors' plotting script computes them
//! (`ziyafirat/script-aggregation`, argospyt/plotprob.py, 7fca704 …
//! 2f487d4, December 2018 – April 2019: the versions that plot 200 runs
//! per cell, before the preprint of March 2019; docs/VALIDATION.md §2.1).
//! Each check here sits beside the strict check of [`crate::validate`]
//! with the same id and `-drawn` appended.
//!
//! What the script does, and what each reading follows from it:
//! - **Box plots** (figure 2): `plt.boxplot(sym='', notch=True)` on the
//!   largest black and the largest white site's share. Quartiles by
//!   linear interpolation, whiskers to the last run within 1.5 IQR, the
//!   notch at median ± 1.57 IQR/√n, and fliers hidden. The boxes are
//!   sliced from one list of 11 × 200 runs, and the slice of the box
//!   labelled 0.8 is `[1800:2000]`, which is the runs of ρ_I = 0.9. So
//!   the box labelled 0.8 shows ρ_I = 0.9, the one labelled 0.9 shows
//!   ρ_I = 1.0, and the one labelled 1.0 is empty: the runs of
//!   ρ_I = 0.8 are in no box ([`drawn_cell`]).
//! - **Counts** (figure 4, and the text's 99 / 86 / 75 %): the script
//!   counts a run in a range `[l, r)` of a colour's share, and its top
//!   range is `[0.9, 1.1)`. A run therefore counts when its share is at
//!   least 0.9: 18 of 20 robots is in ([`counted_over`]). The paper
//!   gives the counts per colour.
//! - **Which box lies above which**: a notched box plot shows two medians
//!   as different when the notches do not overlap, and this is the
//!   reading used for "the balance breaks", "favours" and "inverts".
//! - **Time courses** (figure 3) are not in the script. They are read
//!   from the median curve of Φ_b over the runs.

use std::collections::BTreeMap;

use roost_core::{Colour, Experiment};

use roost_core::rng::Pcg32;

use crate::analysis::time_courses;
use crate::stats::{spearman, BoxStats, Proportion};
use crate::study::{fmt_rho, CellKey, RunRecord, Study};
use crate::validate::{ci, runs_in, share, Check, Verdict};

/// The paper's counts of runs at ρ_I = 0 of arena I whose largest
/// aggregate holds at least 90 % of the swarm, out of 200, per colour:
/// (N, on white, on black). Figure 4 of the paper (issue 26 quotes them).
pub const FIGURE_4: [(u32, u32, u32); 3] = [(20, 98, 100), (50, 94, 79), (100, 72, 77)];

/// Runs per cell of the paper's study.
pub const PAPER_RUNS: u32 = 200;

/// The cell (ρ_I in thousandths) whose runs the authors' script draws in
/// the box labelled `label`: the same cell up to 0.7, then the next one,
/// and none at 1.0 (the module's notes). Labels off the 0.1 grid draw
/// nothing.
pub fn drawn_cell(label: u32) -> Option<u32> {
    match label {
        800 => Some(900),
        900 => Some(1000),
        l if l <= 700 && l % 100 == 0 => Some(l),
        _ => None,
    }
}

/// The labels of figure 2, in thousandths.
const LABELS: [u32; 11] = [0, 100, 200, 300, 400, 500, 600, 700, 800, 900, 1000];

/// The script's count: a share in its top range `[0.9, 1.1)`, compared on
/// the integer count (Φ · N is the count up to rounding).
pub fn counted_over(phi: f64, robots: u32) -> bool {
    let n = f64::from(robots);
    (phi * n).round() >= 0.9 * n - 1e-9
}

/// The notch of a box: median ± 1.57 IQR / √n.
pub fn notch(b: &BoxStats) -> (f64, f64) {
    let half = 1.57 * (b.q3 - b.q1) / (b.n as f64).sqrt();
    (b.median - half, b.median + half)
}

/// The lowest point a notched Tukey box plot with hidden fliers draws:
/// the lower whisker's end, or the notch's lower end when it reaches
/// below (matplotlib draws a notch past the box).
pub fn lowest_drawn(b: &BoxStats) -> f64 {
    b.whisker_lo.min(notch(b).0)
}

/// A drawn point at or above 0.9, the bottom of the script's top range
/// (a whisker at 18 of 20 robots is drawn "at the top").
fn at_top(y: f64) -> bool {
    y >= 0.9 - 1e-9
}

/// Replicates of the Bayesian bootstrap behind a drawn box's probability.
pub const BOX_REPLICATES: u32 = 1000;

/// The probability that a figure of `runs` runs of this configuration
/// draws the box of Φ_b at or above 0.9: a Bayesian bootstrap of its runs
/// (Dirichlet(1, …, 1) weights on its `phis`, then `runs` draws from them)
/// over [`BOX_REPLICATES`] replicates, kept off 0 and 1 by half a
/// replicate. Seeded by `seed`: the same runs give the same probability.
pub fn drawn_at_top_probability(phis: &[f64], runs: u32, seed: u64) -> f64 {
    let smoothed = |hits: u32| (f64::from(hits) + 0.5) / (f64::from(BOX_REPLICATES) + 1.0);
    if phis.is_empty() {
        // No runs: nothing says the box is drawn at the top.
        return smoothed(0);
    }
    let mut rng = Pcg32::for_purpose(seed, 0x626f78);
    let mut cumulative = vec![0.0; phis.len()];
    let mut sample = vec![0.0; runs as usize];
    let mut hits = 0u32;
    for _ in 0..BOX_REPLICATES {
        let mut total = 0.0;
        for c in cumulative.iter_mut() {
            total += -(1.0 - rng.uniform()).ln();
            *c = total;
        }
        for v in sample.iter_mut() {
            let u = rng.uniform() * total;
            let k = cumulative.partition_point(|&c| c <= u).min(phis.len() - 1);
            *v = phis[k];
        }
        if BoxStats::new(&sample).is_some_and(|b| at_top(lowest_drawn(&b))) {
            hits += 1;
        }
    }
    smoothed(hits)
}

/// A seed from a target's id (FNV-1a), so that each drawn fit draws its
/// own replicates and the same ones on every call.
pub(crate) fn seed_of(id: &str) -> u64 {
    id.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The notch of `over` lies wholly above the notch of `under`: the figure
/// shows the first median as the higher one.
pub fn notch_above(over: &BoxStats, under: &BoxStats) -> bool {
    notch(over).0 > notch(under).1
}

/// One drawn box pair of figure 2.
struct Drawn {
    /// Its label, ρ_I in thousandths.
    label: u32,
    /// The largest black site's share.
    black: BoxStats,
    /// The largest white site's share.
    white: BoxStats,
    /// The runs it draws.
    runs: usize,
    /// Their Φ_b.
    phi_b: Vec<f64>,
}

/// The boxes figure 2 draws for one arena and N, by label (a label whose
/// cell has no runs draws nothing).
fn boxes(
    study: &Study,
    cells: &BTreeMap<CellKey, Vec<usize>>,
    arena: Experiment,
    n: u32,
) -> Vec<Drawn> {
    LABELS
        .iter()
        .filter_map(|&label| {
            let runs = runs_in(study, cells, CellKey::at(arena, n, drawn_cell(label)?));
            let b: Vec<f64> = runs.iter().map(|r| r.phi_b).collect();
            let w: Vec<f64> = runs.iter().map(|r| r.phi_w).collect();
            Some(Drawn {
                label,
                black: BoxStats::new(&b)?,
                white: BoxStats::new(&w)?,
                runs: runs.len(),
                phi_b: b,
            })
        })
        .collect()
}

fn fmt_notch(b: &BoxStats) -> String {
    let (lo, hi) = notch(b);
    format!("[{lo:.2}, {hi:.2}]")
}

/// Every check as drawn ([`crate::validate::validate`] puts each after its
/// strict twin).
pub fn checks(study: &Study, cells: &BTreeMap<CellKey, Vec<usize>>) -> Vec<Check> {
    let mut out = Vec::new();
    let a1 = Experiment::I;
    for (n, white, black) in FIGURE_4 {
        let runs = runs_in(study, cells, CellKey::at(a1, n, 0));
        let over = |r: &RunRecord| counted_over(r.phi_b, n) || counted_over(r.phi_w, n);
        let p = Proportion::count(&runs, |r| over(r));
        let paper = f64::from(white + black) / f64::from(PAPER_RUNS);
        out.push(counted(
            format!("I-a-drawn N={n}"),
            "ρ_I = 0: most runs form an aggregate of ≥ 90 %, counted as figure 4 counts",
            format!("{} of {PAPER_RUNS} runs", white + black),
            &p,
            |(lo, hi)| lo <= paper && paper <= hi,
        ));
        let p = Proportion::count(runs.iter().filter(|r| over(r)), |r| {
            counted_over(r.phi_b, n)
        });
        out.push(counted(
            format!("I-b-drawn N={n}"),
            "ρ_I = 0: those aggregates as often on black as on white, counted as figure 4 counts",
            format!("{black} of {} on black", white + black),
            &p,
            |(lo, hi)| lo <= 0.5 && 0.5 <= hi,
        ));
    }
    for n in [20u32, 50, 100] {
        out.push(preference(
            study,
            cells,
            (a1, n, 100),
            Colour::Black,
            format!("I-c-drawn N={n}"),
            "ρ_I = 0.1: the balance breaks towards black, as figure 2 draws it",
        ));
    }
    for (n, from) in [(20u32, 200u32), (50, 200), (100, 300)] {
        out.push(on_black(study, cells, n, from));
    }
    for n in [20u32, 50, 100] {
        out.push(accuracy(study, cells, n));
    }
    out.push(speed(study));
    let a2 = Experiment::II;
    for n in [20u32, 50, 100] {
        out.push(preference(
            study,
            cells,
            (a2, n, 0),
            Colour::White,
            format!("II-a-drawn N={n}"),
            "ρ_I = 0: the swarm favours white, as the arena's figure 2 draws it",
        ));
    }
    for n in [20u32, 50, 100] {
        out.push(inversion(study, cells, n));
    }
    out
}

/// A count check: the paper's share inside our Wilson interval, or 50 %
/// (`ok` decides on the interval).
fn counted(
    id: String,
    claim: &str,
    paper: String,
    p: &Proportion,
    ok: impl FnOnce((f64, f64)) -> bool,
) -> Check {
    Check {
        id,
        claim: claim.into(),
        paper,
        ours: share(p),
        interval: ci(p),
        verdict: match p.wilson() {
            None => Verdict::NoData,
            Some(bounds) => Verdict::of(ok(bounds)),
        },
    }
}

/// One box pair of a cell: does the box of `favoured` lie above the other
/// colour's (notches apart)?
fn preference(
    study: &Study,
    cells: &BTreeMap<CellKey, Vec<usize>>,
    (arena, n, label): (Experiment, u32, u32),
    favoured: Colour,
    id: String,
    claim: &str,
) -> Check {
    let drawn = boxes(study, cells, arena, n)
        .into_iter()
        .find(|d| d.label == label);
    let (name, other) = match favoured {
        Colour::Black => ("Φ_b", "Φ_w"),
        Colour::White => ("Φ_w", "Φ_b"),
    };
    let pick = |d: &Drawn| match favoured {
        Colour::Black => (d.black.clone(), d.white.clone()),
        Colour::White => (d.white.clone(), d.black.clone()),
    };
    Check {
        id,
        claim: claim.into(),
        paper: format!("the notch of {name} above that of {other}"),
        ours: drawn.as_ref().map_or("no runs".into(), |d| {
            let (f, o) = pick(d);
            format!(
                "medians {name} {:.2}, {other} {:.2} ({} runs)",
                f.median, o.median, d.runs
            )
        }),
        interval: drawn.as_ref().map_or("–".into(), |d| {
            let (f, o) = pick(d);
            format!(
                "notches {name} {}, {other} {}",
                fmt_notch(&f),
                fmt_notch(&o)
            )
        }),
        verdict: drawn.map_or(Verdict::NoData, |d| {
            let (f, o) = pick(&d);
            Verdict::of(notch_above(&f, &o))
        }),
    }
}

/// I-d as drawn: every box of Φ_b from the threshold on lies at or above
/// 0.9.
fn on_black(study: &Study, cells: &BTreeMap<CellKey, Vec<usize>>, n: u32, from: u32) -> Check {
    let drawn: Vec<Drawn> = boxes(study, cells, Experiment::I, n)
        .into_iter()
        .filter(|d| d.label >= from)
        .collect();
    let worst = drawn
        .iter()
        .min_by(|x, y| lowest_drawn(&x.black).total_cmp(&lowest_drawn(&y.black)));
    let above_all = drawn
        .iter()
        .filter(|d| at_top(lowest_drawn(&d.black)))
        .count();
    // The threshold as drawn: the smallest label from which every box lies
    // at the top.
    let drawn_from = drawn
        .iter()
        .rposition(|d| !at_top(lowest_drawn(&d.black)))
        .map_or(drawn.first().map(|d| d.label), |k| {
            drawn.get(k + 1).map(|d| d.label)
        });
    Check {
        id: format!("I-d-drawn N={n}"),
        claim: format!(
            "ρ_I ≥ {}: every run ends with > 90 % on black, as figure 2 draws it",
            fmt_rho(from)
        ),
        paper: "every box at or above 0.9".into(),
        ours: match worst {
            Some(d) => format!(
                "{above_all} of {} boxes at or above 0.9 ({}); lowest drawn {:.2} (label {})",
                drawn.len(),
                drawn_from.map_or("not the last".into(), |f| format!(
                    "every one from label {}",
                    fmt_rho(f)
                )),
                lowest_drawn(&d.black),
                fmt_rho(d.label)
            ),
            None => "no runs".into(),
        },
        interval: worst.map_or_else(
            || "–".into(),
            |d| {
                // How often a figure of the paper's 200 runs per cell
                // would draw every box at the top, by the Bayesian
                // bootstrap of each cell's runs (cells independent).
                let all: f64 = drawn
                    .iter()
                    .map(|c| {
                        let id = format!("I-d-drawn N={n} label={}", c.label);
                        drawn_at_top_probability(&c.phi_b, PAPER_RUNS, seed_of(&id))
                    })
                    .product();
                format!(
                    "whisker {:.2}, notch {}; a {PAPER_RUNS}-run figure draws every box at the top with P ≈ {all:.2}",
                    d.black.whisker_lo,
                    fmt_notch(&d.black)
                )
            },
        ),
        verdict: if drawn.is_empty() {
            Verdict::NoData
        } else {
            Verdict::of(above_all == drawn.len())
        },
    }
}

/// I-e as drawn: the medians of the Φ_b boxes rise with the label, and the
/// notches of the first and last box are apart.
fn accuracy(study: &Study, cells: &BTreeMap<CellKey, Vec<usize>>, n: u32) -> Check {
    let drawn = boxes(study, cells, Experiment::I, n);
    let xs: Vec<f64> = drawn.iter().map(|d| f64::from(d.label)).collect();
    let ys: Vec<f64> = drawn.iter().map(|d| d.black.median).collect();
    let s = spearman(&xs, &ys);
    let ends = drawn
        .first()
        .zip(drawn.last())
        .filter(|(a, b)| b.label > a.label);
    Check {
        id: format!("I-e-drawn N={n}"),
        claim: "accuracy rises with ρ_I, as figure 2 draws it".into(),
        paper: "the medians of Φ_b rise".into(),
        ours: ends.map_or("no runs".into(), |(a, b)| {
            format!(
                "median Φ_b {:.2} (label {}) → {:.2} (label {}); Spearman {}",
                a.black.median,
                fmt_rho(a.label),
                b.black.median,
                fmt_rho(b.label),
                s.map_or("undefined".to_string(), |s| format!("{s:.2}"))
            )
        }),
        interval: ends.map_or("–".into(), |(a, b)| {
            format!("notches {} → {}", fmt_notch(&a.black), fmt_notch(&b.black))
        }),
        verdict: ends.map_or(Verdict::NoData, |(a, b)| {
            Verdict::of(s.unwrap_or(0.0) >= 0.5 && notch_above(&b.black, &a.black))
        }),
    }
}

/// The cells of figure 3 (arena I, N = 100), ρ_I.
const FIGURE_3: [f64; 3] = [0.1, 0.3, 0.6];

/// I-f as drawn: in figure 3 the median curve of Φ_b reaches 0.9 sooner
/// at each higher ρ_I (only the lowest may never reach it).
fn speed(study: &Study) -> Check {
    let courses = time_courses(study, Experiment::I, 100, &FIGURE_3);
    let reach: Vec<Option<u64>> = courses
        .iter()
        .map(|c| {
            c.median
                .iter()
                .position(|&m| m >= 0.9 - 1e-9)
                .map(|k| c.ticks[k])
        })
        .collect();
    let empty = courses.iter().any(|c| c.ticks.is_empty());
    // Sooner means sooner: two curves that never reach 0.9 do not show
    // the higher ρ_I as the faster.
    let ordered = reach
        .windows(2)
        .all(|w| w[1].is_some_and(|t1| w[0].is_none_or(|t0| t1 < t0)));
    let fmt =
        |t: &Option<u64>| t.map_or("never".to_string(), |t| format!("{:.0} s", t as f64 / 10.0));
    Check {
        id: "I-f-drawn N=100".into(),
        claim: "speed rises with ρ_I, as figure 3 draws it".into(),
        paper: "the median Φ_b reaches 0.9 sooner at higher ρ_I".into(),
        ours: if empty {
            "no time courses".into()
        } else {
            let at: Vec<String> = FIGURE_3
                .iter()
                .zip(&reach)
                .map(|(rho, t)| format!("{rho}: {}", fmt(t)))
                .collect();
            format!("median Φ_b first ≥ 0.9 at ρ_I {}", at.join(", "))
        },
        interval: if empty {
            "–".into()
        } else {
            let runs: Vec<String> = courses.iter().map(|c| c.runs.to_string()).collect();
            format!("{} runs", runs.join(" / "))
        },
        verdict: if empty {
            Verdict::NoData
        } else {
            Verdict::of(ordered)
        },
    }
}

/// II-b as drawn: the first label of arena II at which the notch of Φ_b
/// lies above that of Φ_w.
fn inversion(study: &Study, cells: &BTreeMap<CellKey, Vec<usize>>, n: u32) -> Check {
    let drawn = boxes(study, cells, Experiment::II, n);
    let first = drawn.iter().find(|d| notch_above(&d.black, &d.white));
    // Undecided without every label up to 0.3: a later first label might
    // only reflect a gap.
    let complete = [0u32, 100, 200, 300]
        .iter()
        .all(|l| drawn.iter().any(|d| d.label == *l));
    Check {
        id: format!("II-b-drawn N={n}"),
        claim: "20–30 % informed robots invert the preference to black, as figure 2 draws it"
            .into(),
        paper: "the notch of Φ_b above that of Φ_w from label 0.2–0.3".into(),
        ours: if drawn.is_empty() {
            "no runs".into()
        } else {
            first.map_or("never".into(), |d| {
                format!("from label {}", fmt_rho(d.label))
            })
        },
        interval: first.map_or("–".into(), |d| {
            format!(
                "notches Φ_b {}, Φ_w {}",
                fmt_notch(&d.black),
                fmt_notch(&d.white)
            )
        }),
        verdict: match (complete, first) {
            (false, _) => Verdict::NoData,
            (true, Some(d)) => Verdict::of((200..=300).contains(&d.label)),
            (true, None) => Verdict::NotReproduced,
        },
    }
}

#[cfg(test)]
mod tests {
    //! Each reading against cases decided by hand: quartiles by linear
    //! interpolation over n − 1, notches at median ± 1.57 IQR / √n.

    use roost_core::metrics::Series;

    use super::*;
    use crate::validate::tests::{repeat, study, verdict, Run};

    const I: Experiment = Experiment::I;
    const II: Experiment = Experiment::II;

    #[test]
    fn a_drawn_box_is_at_the_top_as_often_as_its_resampled_figures_are() {
        // Every run at 1: every replicate draws the box at 1.
        let p = drawn_at_top_probability(&[1.0; 30], 200, 1);
        assert!((p - 1000.5 / 1001.0).abs() < 1e-12);
        // Half the runs at 0: the first quartile of 200 is 0 in practice
        // always.
        let half: Vec<f64> = (0..40).map(|i| f64::from(i % 2)).collect();
        assert!(drawn_at_top_probability(&half, 200, 1) < 0.01);
        // One run in five at 0: the box stays at 1 while at most 49 of the
        // 200 are 0 (the first quartile sits between the 50th and 51st):
        // P(Bin(200, 0.2) ≤ 49) = 0.94, less for the share's uncertainty
        // after 100 runs.
        let fifth: Vec<f64> = (0..100)
            .map(|i| if i % 5 == 0 { 0.0 } else { 1.0 })
            .collect();
        let p = drawn_at_top_probability(&fifth, 200, 1);
        assert!((0.7..0.95).contains(&p), "{p}");
        // Deterministic per seed.
        assert_eq!(p, drawn_at_top_probability(&fifth, 200, 1));
        // No runs: the smoothed zero, not a panic.
        assert_eq!(drawn_at_top_probability(&[], 200, 1), 0.5 / 1001.0);
    }

    #[test]
    fn the_script_draws_the_next_cell_from_label_0_8_and_nothing_at_1() {
        for l in (0..=700).step_by(100) {
            assert_eq!(drawn_cell(l), Some(l));
        }
        assert_eq!(drawn_cell(800), Some(900));
        assert_eq!(drawn_cell(900), Some(1000));
        assert_eq!(drawn_cell(1000), None);
        assert_eq!(drawn_cell(250), None);
    }

    #[test]
    fn figure_4_counts_exactly_90_percent_where_the_strict_claim_does_not() {
        // 198 runs with 18 of 20 robots on one site, 100 of them black, and
        // 2 without: the paper's 198 of 200 exactly, and 100 of 198 on
        // black, but no run over 90 %.
        let mut runs = repeat(100, (I, 20, 0.0, vec![18, 0], None));
        runs.extend(repeat(98, (I, 20, 0.0, vec![0, 18], None)));
        runs.extend(repeat(2, (I, 20, 0.0, vec![9, 9], None)));
        let s = study(&runs);
        assert_eq!(verdict(&s, "I-a-drawn N=20"), Verdict::Reproduced);
        assert_eq!(verdict(&s, "I-a N=20"), Verdict::NotReproduced);
        assert_eq!(verdict(&s, "I-b-drawn N=20"), Verdict::Reproduced);
        // 17 of 20 is below the script's top range.
        let runs = repeat(200, (I, 20, 0.0, vec![17, 0], None));
        assert_eq!(
            verdict(&study(&runs), "I-a-drawn N=20"),
            Verdict::NotReproduced
        );
        assert!(counted_over(0.9, 50) && !counted_over(0.88, 50));
    }

    #[test]
    fn a_preference_is_drawn_when_the_notches_are_apart() {
        // 12 black and 8 white runs at ρ_I = 0.1: Φ_b has Q1 0 (at 4.75 of
        // 19), median 1 and Q3 1, notch 1 ± 1.57/√20 = [0.649, 1.351]; Φ_w
        // has median 0, notch [−0.351, 0.351]. Apart, where the strict
        // claim's Wilson bound of 12/20 is 0.387.
        let mut runs: Vec<Run> = repeat(12, (I, 20, 0.1, vec![20, 0], None));
        runs.extend(repeat(8, (I, 20, 0.1, vec![0, 20], None)));
        let s = study(&runs);
        assert_eq!(verdict(&s, "I-c-drawn N=20"), Verdict::Reproduced);
        assert_eq!(verdict(&s, "I-c N=20"), Verdict::NotReproduced);
        // 10 and 10: both medians 0.5, the notches overlap.
        let mut runs: Vec<Run> = repeat(10, (I, 20, 0.1, vec![20, 0], None));
        runs.extend(repeat(10, (I, 20, 0.1, vec![0, 20], None)));
        assert_eq!(
            verdict(&study(&runs), "I-c-drawn N=20"),
            Verdict::NotReproduced
        );
        // Arena II favours white the same way (site 0 black, 1 and 2 white).
        let mut runs: Vec<Run> = repeat(12, (II, 50, 0.0, vec![0, 50, 0], None));
        runs.extend(repeat(8, (II, 50, 0.0, vec![50, 0, 0], None)));
        assert_eq!(
            verdict(&study(&runs), "II-a-drawn N=50"),
            Verdict::Reproduced
        );
        assert_eq!(verdict(&study(&[]), "II-a-drawn N=50"), Verdict::NoData);
    }

    #[test]
    fn the_inversion_is_the_first_label_with_black_drawn_above() {
        let cell = |rho: f64, black: usize| {
            let mut v: Vec<Run> = repeat(black, (II, 20, rho, vec![20, 0, 0], None));
            v.extend(repeat(20 - black, (II, 20, rho, vec![0, 20, 0], None)));
            v
        };
        let mut runs = cell(0.0, 4);
        runs.extend(cell(0.1, 8));
        runs.extend(cell(0.2, 10));
        runs.extend(cell(0.3, 14));
        let c = validate_of(&runs, "II-b-drawn N=20");
        assert_eq!(c.verdict, Verdict::Reproduced, "{}", c.ours);
        assert_eq!(c.ours, "from label 0.3");
        // Without the cell of 0.2 it cannot be decided.
        let runs: Vec<Run> = [cell(0.0, 4), cell(0.1, 8), cell(0.3, 14)].concat();
        assert_eq!(verdict(&study(&runs), "II-b-drawn N=20"), Verdict::NoData);
        // Black above from 0.1: too soon.
        let runs: Vec<Run> = [cell(0.0, 4), cell(0.1, 14), cell(0.2, 14), cell(0.3, 14)].concat();
        assert_eq!(
            verdict(&study(&runs), "II-b-drawn N=20"),
            Verdict::NotReproduced
        );
    }

    fn validate_of(runs: &[Run], id: &str) -> Check {
        crate::validate::validate(&study(runs))
            .into_iter()
            .find(|c| c.id == id)
            .unwrap()
    }

    #[test]
    fn every_run_on_black_as_drawn_skips_the_runs_of_0_8_and_shows_1_0_at_0_9() {
        let mut runs = Vec::new();
        for rho in [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.9, 1.0] {
            runs.extend(repeat(20, (I, 20, rho, vec![20, 0], None)));
        }
        // ρ_I = 0.8 entirely on white: in no box of the figure.
        let mut shifted = runs.clone();
        shifted.extend(repeat(20, (I, 20, 0.8, vec![0, 20], None)));
        let s = study(&shifted);
        assert_eq!(verdict(&s, "I-d-drawn N=20"), Verdict::Reproduced);
        assert_eq!(verdict(&s, "I-d N=20"), Verdict::NotReproduced);
        // ρ_I = 1.0 on white is drawn at label 0.9.
        let mut runs: Vec<Run> = runs.into_iter().filter(|r| r.2 < 1.0).collect();
        runs.extend(repeat(20, (I, 20, 1.0, vec![0, 20], None)));
        let c = validate_of(&runs, "I-d-drawn N=20");
        assert_eq!(c.verdict, Verdict::NotReproduced);
        assert!(c.ours.contains("(label 0.9)"), "{}", c.ours);
        // Half the runs at 18 of 20 robots: Q1 and the whisker at 0.90, the
        // notch from 0.95 − 1.57 · 0.1/√20 = 0.915; drawn at the top.
        let mut top: Vec<Run> = repeat(10, (I, 20, 0.2, vec![18, 0], None));
        top.extend(repeat(10, (I, 20, 0.2, vec![20, 0], None)));
        assert_eq!(verdict(&study(&top), "I-d-drawn N=20"), Verdict::Reproduced);
        top.push((I, 20, 0.2, vec![17, 0], None));
        assert_eq!(
            verdict(&study(&top), "I-d-drawn N=20"),
            Verdict::NotReproduced
        );
        let b = BoxStats::new(&[0.95, 0.95, 1.0, 1.0]).unwrap();
        assert!((lowest_drawn(&b) - (0.975 - 1.57 * 0.05 / 2.0)).abs() < 1e-12);
    }

    #[test]
    fn accuracy_as_drawn_asks_the_medians_to_rise_and_the_end_notches_apart() {
        let cell = |rho: f64, black: usize| {
            let mut v: Vec<Run> = repeat(black, (I, 50, rho, vec![50, 0], None));
            v.extend(repeat(20 - black, (I, 50, rho, vec![0, 50], None)));
            v
        };
        let runs: Vec<Run> = [cell(0.0, 6), cell(0.5, 12), cell(0.9, 20)].concat();
        // Label 0.8 draws ρ_I = 0.9: medians 0 → 1 → 1, notches [0, 0] ...
        // Φ_b at 0: 14 zeros, Q3 at 14.25 of 19 is 0.25, notch
        // 0 ± 1.57 · 0.25/√20 = ±0.088; at label 0.8 all ones, notch [1, 1].
        assert_eq!(
            verdict(&study(&runs), "I-e-drawn N=50"),
            Verdict::Reproduced
        );
        let flat: Vec<Run> = [cell(0.0, 10), cell(0.5, 10), cell(0.9, 10)].concat();
        assert_eq!(
            verdict(&study(&flat), "I-e-drawn N=50"),
            Verdict::NotReproduced
        );
    }

    /// A study of figure 3's cells whose runs reach `to` robots on black
    /// at `at` s (a step from 0), each with its time course.
    fn courses(cells: &[(f64, u64)]) -> Study {
        let runs: Vec<Run> = cells
            .iter()
            .flat_map(|&(rho, _)| repeat(5, (I, 100, rho, vec![95, 0], None)))
            .collect();
        let mut s = study(&runs);
        for r in &s.runs {
            let at = cells
                .iter()
                .find(|c| (c.0 - r.informed).abs() < 1e-9)
                .unwrap()
                .1;
            let mut series = Series::new(2);
            for tick in (0..=100_000u64).step_by(100) {
                series.push(tick, &[if tick >= 10 * at { 95 } else { 0 }, 0]);
            }
            s.series.insert(r.run_id, series);
        }
        s
    }

    #[test]
    fn speed_as_drawn_reads_when_the_median_curve_reaches_0_9() {
        let rising = courses(&[(0.1, 9000), (0.3, 4000), (0.6, 1000)]);
        let c = crate::validate::validate(&rising)
            .into_iter()
            .find(|c| c.id == "I-f-drawn N=100")
            .unwrap();
        assert_eq!(c.verdict, Verdict::Reproduced, "{}", c.ours);
        assert!(c.ours.contains("0.6: 1000 s"), "{}", c.ours);
        let falling = courses(&[(0.1, 1000), (0.3, 4000), (0.6, 9000)]);
        assert_eq!(verdict(&falling, "I-f-drawn N=100"), Verdict::NotReproduced);
        // The lowest may never get there; two that never do are not ordered.
        let first_never = courses(&[(0.1, 20_000), (0.3, 4000), (0.6, 1000)]);
        assert_eq!(
            verdict(&first_never, "I-f-drawn N=100"),
            Verdict::Reproduced
        );
        let two_never = courses(&[(0.1, 20_000), (0.3, 20_000), (0.6, 1000)]);
        assert_eq!(
            verdict(&two_never, "I-f-drawn N=100"),
            Verdict::NotReproduced
        );
        assert_eq!(verdict(&study(&[]), "I-f-drawn N=100"), Verdict::NoData);
    }
}
