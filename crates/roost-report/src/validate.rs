//! Validation against the published claims (docs/MODEL.md §6): each claim becomes
//! one or more checks with an explicit decision rule, the paper's value,
//! ours, and an interval. The rules are stated in [`RULES`] and printed in
//! the report so that a reader can re-decide from the numbers.

use std::collections::BTreeMap;

use roost_core::{Colour, Experiment};

use crate::drawn;
use crate::markup::Table;
use crate::stats::{quantile_sorted, sorted, spearman, Proportion};
use crate::study::{fmt_rho, CellKey, RunRecord, Study};
use crate::tables::above;

/// Outcome of one check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The decision rule holds.
    Reproduced,
    /// The decision rule fails.
    NotReproduced,
    /// The cells the check needs have no runs.
    NoData,
}

impl Verdict {
    /// "reproduced", "not reproduced" or "no data".
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::NotReproduced => "not reproduced",
            Verdict::NoData => "no data",
        }
    }

    pub(crate) fn of(ok: bool) -> Verdict {
        if ok {
            Verdict::Reproduced
        } else {
            Verdict::NotReproduced
        }
    }
}

/// One check of one published claim.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// Short id, e.g. "I-a N=20".
    pub id: String,
    /// The claim in words.
    pub claim: String,
    /// The paper's value.
    pub paper: String,
    /// Our value.
    pub ours: String,
    /// Our interval (Wilson 95 % unless stated).
    pub interval: String,
    /// The verdict under the rule of this claim (see [`RULES`]).
    pub verdict: Verdict,
}

impl Check {
    /// Whether this check reads its claim as the figures draw it
    /// ([`crate::drawn`]) rather than as the text states it.
    pub fn is_drawn(&self) -> bool {
        self.id.contains("-drawn")
    }
}

/// Verdict counts of a set of checks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    /// Reproduced.
    pub reproduced: usize,
    /// Not reproduced.
    pub not_reproduced: usize,
    /// Without data.
    pub no_data: usize,
}

impl Tally {
    /// The counts of `checks`.
    pub fn of<'a>(checks: impl IntoIterator<Item = &'a Check>) -> Tally {
        checks.into_iter().fold(Tally::default(), |mut t, c| {
            match c.verdict {
                Verdict::Reproduced => t.reproduced += 1,
                Verdict::NotReproduced => t.not_reproduced += 1,
                Verdict::NoData => t.no_data += 1,
            }
            t
        })
    }

    /// The checks counted.
    pub fn total(&self) -> usize {
        self.reproduced + self.not_reproduced + self.no_data
    }

    /// The strict and the drawn readings' tallies in words, e.g. "as
    /// stated, 15 of 25 reproduced (10 not); as drawn, 12 of 22 (10 not,
    /// 0 without data)".
    pub fn both_readings(checks: &[Check]) -> String {
        let strict = Tally::of(checks.iter().filter(|c| !c.is_drawn()));
        let drawn = Tally::of(checks.iter().filter(|c| c.is_drawn()));
        let part = |name: &str, t: Tally| {
            format!(
                "{name}: {} of {} reproduced, {} not reproduced, {} without data",
                t.reproduced,
                t.total(),
                t.not_reproduced,
                t.no_data
            )
        };
        format!(
            "{}; {}",
            part("as the text states them", strict),
            part("as the figures draw them", drawn)
        )
    }
}

/// The decision rules, one per claim id prefix, as printed in the report.
pub const RULES: &[(&str, &str)] = &[
    ("I-a", "Share of runs at ρ_I = 0 whose largest aggregate holds > 90 % of N (per N). Reproduced iff the paper's share lies inside our Wilson 95 % interval."),
    ("I-b", "Among those > 90 % runs at ρ_I = 0, the share on black. Reproduced iff our Wilson 95 % interval contains 50 % (no detectable colour bias)."),
    ("I-c", "At ρ_I = 0.1, among runs whose largest aggregate has a colour (Φ_b ≠ Φ_w), the share where it is black. Reproduced iff the Wilson 95 % lower bound exceeds 50 %."),
    ("I-d", "Pooled over the cells ρ_I ≥ 0.2 (N = 20, 50) or ρ_I ≥ 0.3 (N = 100), the share of runs with Φ_b > 0.9. Reproduced iff every run has Φ_b > 0.9 (the paper says every run; no tolerance)."),
    ("I-e", "Accuracy: per cell, the share of runs with Φ_b > 0.9 against ρ_I over the whole grid. Reproduced iff Spearman's rank correlation is ≥ 0.5 and the Wilson intervals at the lowest and highest ρ_I do not overlap."),
    ("I-f", "Speed: per cell, the median first tick with a > 90 % aggregate (runs that never get there count as reaching it after the end of the run) against ρ_I. Reproduced iff Spearman's rank correlation is ≤ −0.5. Interval: interquartile range at the ends."),
    ("II-a", "At ρ_I = 0, among runs whose largest aggregate has a colour, the share where it is white. Reproduced iff the Wilson 95 % lower bound exceeds 50 %."),
    ("II-b", "The smallest ρ_I at which the largest aggregate is black in significantly more than half the runs (Wilson 95 % lower bound > 50 %). Reproduced iff it is 0.2 or 0.3; no data unless every cell with ρ_I ≤ 0.3 has runs."),
    ("*-drawn", "Each claim again as the paper's figures show it, computed as the authors' plotting script computes it (docs/VALIDATION.md §2.1). Box plots as matplotlib `boxplot(sym='', notch=True)` draws them: quartiles by linear interpolation, whiskers to the last run within 1.5 IQR, notch median ± 1.57 IQR/√n, fliers hidden; the box labelled 0.8 shows the runs of ρ_I = 0.9, 0.9 those of 1.0, and 1.0 is empty, as the script slices them. Counts as the script counts them: a share of at least 0.9 is in its top range [0.9, 1.1). III-a has no drawn reading: no figure of the script shows the second black site."),
    ("I-a-drawn", "ρ_I = 0, per N: runs with a colour's share ≥ 0.9. Reproduced iff the paper's count of figure 4 (198, 173, 149 of 200) lies inside our Wilson 95 % interval."),
    ("I-b-drawn", "Among those, the share on black (figure 4: 100 of 198, 79 of 173, 77 of 149). Reproduced iff our Wilson 95 % interval contains 50 %."),
    ("I-c-drawn", "The box pair labelled 0.1: reproduced iff the notch of Φ_b lies wholly above the notch of Φ_w (the figure shows black's median higher)."),
    ("I-d-drawn", "Every box of Φ_b labelled ≥ 0.2 (N = 20, 50) or ≥ 0.3 (N = 100): reproduced iff its box, whiskers and notch lie at or above 0.9, the bottom of the script's top range (the figure then shows every run on black, whatever its hidden fliers)."),
    ("I-e-drawn", "The medians of the Φ_b boxes against their labels: reproduced iff Spearman's rank correlation is ≥ 0.5 and the notch of the last box lies wholly above that of the first."),
    ("I-f-drawn", "Figure 3 (arena I, N = 100, ρ_I = 0.1, 0.3, 0.6): the first sampled time at which the median of Φ_b over the runs reaches 0.9. Reproduced iff it comes sooner at each higher ρ_I (only the curve of 0.1 may never reach 0.9)."),
    ("II-a-drawn", "Arena II, the box pair labelled 0: reproduced iff the notch of Φ_w lies wholly above that of Φ_b."),
    ("II-b-drawn", "Arena II: the first label at which the notch of Φ_b lies wholly above that of Φ_w. Reproduced iff it is 0.2 or 0.3; no data unless every label up to 0.3 is drawn."),
    ("III-a", "N = 100, pooled over ρ_I > 0.7: share of runs ending with two aggregates, one on each black site (each black site holding ≥ 10 % of N). Reproduced iff the Wilson 95 % lower bound is ≥ 10 % (\"often\": clearly more than one run in ten)."),
];

pub(crate) fn runs_in<'a>(
    study: &'a Study,
    cells: &'a BTreeMap<CellKey, Vec<usize>>,
    key: CellKey,
) -> Vec<&'a RunRecord> {
    cells
        .get(&key)
        .into_iter()
        .flatten()
        .map(|&i| &study.runs[i])
        .collect()
}

pub(crate) fn ci(p: &Proportion) -> String {
    p.wilson().map_or_else(
        || "–".to_string(),
        |(lo, hi)| format!("[{:.1}, {:.1}] %", 100.0 * lo, 100.0 * hi),
    )
}

pub(crate) fn share(p: &Proportion) -> String {
    p.estimate().map_or_else(
        || "no runs".to_string(),
        |e| format!("{:.1} % ({}/{})", 100.0 * e, p.k, p.n),
    )
}

fn check(
    id: String,
    claim: &str,
    paper: &str,
    p: &Proportion,
    ok: impl FnOnce(&Proportion) -> bool,
) -> Check {
    let verdict = if p.n == 0 {
        Verdict::NoData
    } else {
        Verdict::of(ok(p))
    };
    Check {
        id,
        claim: claim.to_string(),
        paper: paper.to_string(),
        ours: share(p),
        interval: ci(p),
        verdict,
    }
}

/// The share of runs (with a coloured winner) whose largest aggregate has colour `c`.
fn winner_share(runs: &[&RunRecord], c: Colour) -> Proportion {
    Proportion::count(runs.iter().filter(|r| r.winner().is_some()), |r| {
        r.winner() == Some(c)
    })
}

/// Both black sites hold ≥ 10 % of the swarm.
fn two_black_aggregates(r: &RunRecord) -> bool {
    let min = (f64::from(r.robots) * 0.1).ceil() as u32;
    let black: Vec<u32> = r
        .final_counts
        .iter()
        .enumerate()
        .filter(|&(k, _)| r.site_colour(k) == Some(Colour::Black))
        .map(|(_, &n)| n)
        .collect();
    black.len() >= 2 && black.iter().filter(|&&n| n >= min).count() >= 2
}

/// Runs every check on the study.
pub fn validate(study: &Study) -> Vec<Check> {
    let cells = study.cells();
    let mut out = Vec::new();
    let a1 = Experiment::I;
    let rhos_of = |arena: Experiment, n: u32| -> Vec<u32> {
        let mut v: Vec<u32> = cells
            .keys()
            .chain(study.expected.keys())
            .filter(|k| k.arena == arena.number() && k.robots == n)
            .map(|k| k.rho_milli)
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let key = CellKey::at;

    for (n, paper) in [(20u32, 0.99), (50, 0.86), (100, 0.75)] {
        let runs = runs_in(study, &cells, CellKey::new(a1, n, 0.0));
        let p = Proportion::count(&runs, |r| r.over_90().is_some());
        out.push(check(
            format!("I-a N={n}"),
            "ρ_I = 0: most runs form a > 90 % aggregate",
            &format!("{:.0} % of runs", 100.0 * paper),
            &p,
            |p| {
                p.wilson()
                    .is_some_and(|(lo, hi)| lo <= paper && paper <= hi)
            },
        ));
    }
    for n in [20u32, 50, 100] {
        let runs = runs_in(study, &cells, CellKey::new(a1, n, 0.0));
        let p = Proportion::count(runs.iter().filter(|r| r.over_90().is_some()), |r| {
            r.over_90() == Some(Colour::Black)
        });
        out.push(check(
            format!("I-b N={n}"),
            "ρ_I = 0: > 90 % aggregates about equally often on black and white",
            "≈ 50 % on black",
            &p,
            |p| p.wilson().is_some_and(|(lo, hi)| lo <= 0.5 && 0.5 <= hi),
        ));
    }
    for n in [20u32, 50, 100] {
        let runs = runs_in(study, &cells, CellKey::new(a1, n, 0.1));
        let p = winner_share(&runs, Colour::Black);
        out.push(check(
            format!("I-c N={n}"),
            "ρ_I = 0.1: the balance breaks towards black",
            "> 50 % of largest aggregates on black",
            &p,
            |p| p.wilson().is_some_and(|(lo, _)| lo > 0.5),
        ));
    }
    for (n, from) in [(20u32, 200u32), (50, 200), (100, 300)] {
        let runs: Vec<&RunRecord> = rhos_of(a1, n)
            .into_iter()
            .filter(|&r| r >= from)
            .flat_map(|r| runs_in(study, &cells, key(a1, n, r)))
            .collect();
        let p = Proportion::count(&runs, |r| above(r.phi_b, r.robots, 0.9));
        out.push(check(
            format!("I-d N={n}"),
            &format!(
                "ρ_I ≥ {}: every run ends with > 90 % on black",
                fmt_rho(from)
            ),
            "100 % of runs",
            &p,
            |p| p.k == p.n,
        ));
    }
    for n in [20u32, 50, 100] {
        out.push(accuracy_check(study, &cells, &rhos_of(a1, n), n));
        out.push(speed_check(study, &cells, &rhos_of(a1, n), n));
    }

    let a2 = Experiment::II;
    for n in [20u32, 50, 100] {
        let runs = runs_in(study, &cells, CellKey::new(a2, n, 0.0));
        let p = winner_share(&runs, Colour::White);
        out.push(check(
            format!("II-a N={n}"),
            "ρ_I = 0: the swarm favours white (twice the area)",
            "> 50 % of largest aggregates on white",
            &p,
            |p| p.wilson().is_some_and(|(lo, _)| lo > 0.5),
        ));
    }
    for n in [20u32, 50, 100] {
        let mut first = None;
        let mut trail = Vec::new();
        let mut any = false;
        for rho in rhos_of(a2, n) {
            let runs = runs_in(study, &cells, key(a2, n, rho));
            any |= !runs.is_empty();
            let p = winner_share(&runs, Colour::Black);
            if rho <= 400 && p.n > 0 {
                trail.push(format!(
                    "{}: {:.0} %",
                    fmt_rho(rho),
                    100.0 * p.estimate().unwrap_or(0.0)
                ));
            }
            if first.is_none() && p.wilson().is_some_and(|(lo, _)| lo > 0.5) {
                first = Some((rho, p));
            }
        }
        // The claim is about ρ_I ≤ 0.3: without all of those cells it
        // cannot be decided (a later first ρ_I might only reflect a gap).
        let gap = rhos_of(a2, n)
            .into_iter()
            .filter(|&r| r <= 300)
            .any(|r| runs_in(study, &cells, key(a2, n, r)).is_empty());
        let verdict = match (any && !gap, first) {
            (false, _) => Verdict::NoData,
            (true, Some((rho, _))) => Verdict::of((200..=300).contains(&rho)),
            (true, None) => Verdict::NotReproduced,
        };
        out.push(Check {
            id: format!("II-b N={n}"),
            claim: "20–30 % informed robots invert the preference to black".into(),
            paper: "ρ_I = 0.2–0.3".into(),
            ours: match first {
                _ if !any => "no runs".to_string(),
                Some((rho, _)) => format!(
                    "ρ_I = {} (black share by ρ_I: {})",
                    fmt_rho(rho),
                    trail.join(", ")
                ),
                None => format!("never (black share by ρ_I: {})", trail.join(", ")),
            },
            interval: first.map_or_else(|| "–".to_string(), |(_, p)| ci(&p)),
            verdict,
        });
    }

    let a3 = Experiment::III;
    let runs: Vec<&RunRecord> = rhos_of(a3, 100)
        .into_iter()
        .filter(|&r| r > 700)
        .flat_map(|r| runs_in(study, &cells, key(a3, 100, r)))
        .collect();
    let p = Proportion::count(&runs, |r| two_black_aggregates(r));
    out.push(check(
        "III-a N=100".into(),
        "ρ_I > 0.7: often two aggregates, one on each black site",
        "often",
        &p,
        |p| p.wilson().is_some_and(|(lo, _)| lo >= 0.1),
    ));
    beside_strict(out, drawn::checks(study, &cells))
}

/// Each check as drawn after the strict check it reads again
/// (`I-a-drawn N=20` after `I-a N=20`).
fn beside_strict(strict: Vec<Check>, drawn: Vec<Check>) -> Vec<Check> {
    let mut drawn: Vec<Option<Check>> = drawn.into_iter().map(Some).collect();
    let mut out = Vec::with_capacity(strict.len() + drawn.len());
    for c in strict {
        let partner = c.id.replacen(' ', "-drawn ", 1);
        let found = drawn
            .iter_mut()
            .find(|d| d.as_ref().is_some_and(|d| d.id == partner))
            .and_then(Option::take);
        out.push(c);
        out.extend(found);
    }
    out.extend(drawn.into_iter().flatten());
    out
}

fn accuracy_check(
    study: &Study,
    cells: &BTreeMap<CellKey, Vec<usize>>,
    rhos: &[u32],
    n: u32,
) -> Check {
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    let mut ends: Vec<(u32, Proportion)> = Vec::new();
    for &rho in rhos {
        let runs = runs_in(study, cells, CellKey::at(Experiment::I, n, rho));
        let p = Proportion::count(&runs, |r| above(r.phi_b, r.robots, 0.9));
        if let Some(e) = p.estimate() {
            xs.push(f64::from(rho));
            ys.push(e);
            ends.push((rho, p));
        }
    }
    let s = spearman(&xs, &ys);
    let (lo, hi) = (ends.first().copied(), ends.last().copied());
    let verdict = match (lo, hi) {
        (Some((r0, p0)), Some((r1, p1))) if r1 > r0 => {
            let apart = match (p0.wilson(), p1.wilson()) {
                (Some((_, h0)), Some((l1, _))) => h0 < l1,
                _ => false,
            };
            Verdict::of(s.unwrap_or(0.0) >= 0.5 && apart)
        }
        _ => Verdict::NoData,
    };
    let (ours, interval) = match (lo, hi) {
        (Some((r0, p0)), Some((r1, p1))) => (
            format!(
                "Φ_b > 0.9 in {:.0} % (ρ_I = {}) → {:.0} % (ρ_I = {}); Spearman {}",
                100.0 * p0.estimate().unwrap_or(0.0),
                fmt_rho(r0),
                100.0 * p1.estimate().unwrap_or(0.0),
                fmt_rho(r1),
                s.map_or("undefined".to_string(), |s| format!("{s:.2}"))
            ),
            format!("{} → {}", ci(&p0), ci(&p1)),
        ),
        _ => ("no runs".to_string(), "–".to_string()),
    };
    Check {
        id: format!("I-e N={n}"),
        claim: "accuracy (Φ_b > 0.9) rises with ρ_I".into(),
        paper: "rises".into(),
        ours,
        interval,
        verdict,
    }
}

fn speed_check(
    study: &Study,
    cells: &BTreeMap<CellKey, Vec<usize>>,
    rhos: &[u32],
    n: u32,
) -> Check {
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    let mut ends: Vec<(u32, f64, f64, f64)> = Vec::new();
    for &rho in rhos {
        let runs = runs_in(study, cells, CellKey::at(Experiment::I, n, rho));
        if runs.is_empty() {
            continue;
        }
        // Censored at the run's end: "never" ranks after every finite time.
        let t: Vec<f64> = runs
            .iter()
            .map(|r| {
                r.first_tick_over_90
                    .unwrap_or(r.ticks + r.sample_every.max(1)) as f64
                    / 10.0
            })
            .collect();
        let t = sorted(&t);
        let q = |p| quantile_sorted(&t, p).unwrap_or(f64::NAN);
        xs.push(f64::from(rho));
        ys.push(q(0.5));
        ends.push((rho, q(0.25), q(0.5), q(0.75)));
    }
    let s = spearman(&xs, &ys);
    let verdict = if ends.len() < 2 {
        Verdict::NoData
    } else {
        Verdict::of(s.is_some_and(|s| s <= -0.5))
    };
    let (ours, interval) = match (ends.first(), ends.last()) {
        (Some(a), Some(b)) => (
            format!(
                "median time to > 90 %: {:.0} s (ρ_I = {}) → {:.0} s (ρ_I = {}); Spearman {}",
                a.2,
                fmt_rho(a.0),
                b.2,
                fmt_rho(b.0),
                s.map_or("undefined".to_string(), |s| format!("{s:.2}"))
            ),
            format!(
                "IQR [{:.0}, {:.0}] s → [{:.0}, {:.0}] s",
                a.1, a.3, b.1, b.3
            ),
        ),
        _ => ("no runs".to_string(), "–".to_string()),
    };
    Check {
        id: format!("I-f N={n}"),
        claim: "speed (time to a > 90 % aggregate) rises with ρ_I".into(),
        paper: "rises".into(),
        ours,
        interval,
        verdict,
    }
}

/// The checks as a table (for the text golden file, CSV and HTML).
pub fn checks_table(checks: &[Check]) -> Table {
    Table {
        title: "Validation against the published claims (docs/MODEL.md §6)".into(),
        columns: ["check", "claim", "paper", "ours", "interval", "verdict"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        rows: checks
            .iter()
            .map(|c| {
                vec![
                    c.id.clone(),
                    c.claim.clone(),
                    c.paper.clone(),
                    c.ours.clone(),
                    c.interval.clone(),
                    c.verdict.name().to_string(),
                ]
            })
            .collect(),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    //! Each rule against cases decided by hand (the Wilson bounds quoted in
    //! comments were computed by hand with z = 1.96).

    use super::*;

    /// A run: arena, N, rho_I, counts per site, first tick over 90 %.
    pub(crate) type Run = (Experiment, u32, f64, Vec<u32>, Option<u64>);

    pub(crate) fn study(runs: &[Run]) -> Study {
        let records = runs
            .iter()
            .enumerate()
            .map(|(i, (arena, n, rho, counts, first))| {
                let colours: Vec<Colour> = arena
                    .arena(*n)
                    .sites
                    .iter()
                    .map(|s| {
                        if s.kind == 0 {
                            Colour::Black
                        } else {
                            Colour::White
                        }
                    })
                    .collect();
                let (site_kinds, kinds, winner) = RunRecord::paper_kinds(counts, &colours, *n);
                let (phi_b, phi_w) = (kinds[0].phi, kinds[1].phi);
                RunRecord {
                    run_id: i as u64,
                    arena: Some(*arena),
                    robots: *n,
                    informed: *rho,
                    seed: i as u64,
                    ticks: 100_000,
                    sample_every: 100,
                    phi_b,
                    phi_w,
                    first_tick_over_90: *first,
                    final_counts: counts.clone(),
                    site_kinds,
                    kinds,
                    winner,
                    cell: String::new(),
                    variant: 0,
                    flock: None,
                }
            })
            .collect();
        Study {
            runs: records,
            ..Study::default()
        }
    }

    pub(crate) fn verdict(s: &Study, id: &str) -> Verdict {
        validate(s)
            .into_iter()
            .find(|c| c.id == id)
            .unwrap_or_else(|| panic!("no check {id}"))
            .verdict
    }

    pub(crate) fn repeat(k: usize, run: Run) -> Vec<Run> {
        vec![run; k]
    }

    const I: Experiment = Experiment::I;

    #[test]
    fn i_a_asks_the_papers_share_to_lie_in_our_interval() {
        // 99 of 100 runs over 90 %: Wilson [0.946, 0.998] holds 0.99.
        let mut runs = repeat(99, (I, 20, 0.0, vec![20, 0], Some(5000)));
        runs.extend(repeat(1, (I, 20, 0.0, vec![10, 5], None)));
        assert_eq!(verdict(&study(&runs), "I-a N=20"), Verdict::Reproduced);
        // 50 of 100: Wilson [0.40, 0.60] does not.
        let mut runs = repeat(50, (I, 20, 0.0, vec![20, 0], Some(5000)));
        runs.extend(repeat(50, (I, 20, 0.0, vec![10, 5], None)));
        assert_eq!(verdict(&study(&runs), "I-a N=20"), Verdict::NotReproduced);
        // 18 of 20 robots is exactly 90 %: not "more than 90 %".
        let runs = repeat(100, (I, 20, 0.0, vec![18, 0], None));
        assert_eq!(verdict(&study(&runs), "I-a N=20"), Verdict::NotReproduced);
        assert_eq!(verdict(&study(&[]), "I-a N=20"), Verdict::NoData);
    }

    #[test]
    fn i_b_asks_for_no_colour_bias_among_large_aggregates() {
        // 20 black, 20 white: Wilson [0.35, 0.65] holds 0.5.
        let mut runs = repeat(20, (I, 50, 0.0, vec![50, 0], Some(100)));
        runs.extend(repeat(20, (I, 50, 0.0, vec![0, 50], Some(100))));
        assert_eq!(verdict(&study(&runs), "I-b N=50"), Verdict::Reproduced);
        // 40 black of 40: Wilson [0.91, 1.0].
        let runs = repeat(40, (I, 50, 0.0, vec![50, 0], Some(100)));
        assert_eq!(verdict(&study(&runs), "I-b N=50"), Verdict::NotReproduced);
    }

    #[test]
    fn i_c_asks_black_winners_significantly_above_half() {
        // 30 of 40: Wilson lower bound 0.598 > 0.5.
        let mut runs = repeat(30, (I, 100, 0.1, vec![60, 10], None));
        runs.extend(repeat(10, (I, 100, 0.1, vec![10, 60], None)));
        assert_eq!(verdict(&study(&runs), "I-c N=100"), Verdict::Reproduced);
        // 22 of 40: lower bound 0.40.
        let mut runs = repeat(22, (I, 100, 0.1, vec![60, 10], None));
        runs.extend(repeat(18, (I, 100, 0.1, vec![10, 60], None)));
        assert_eq!(verdict(&study(&runs), "I-c N=100"), Verdict::NotReproduced);
    }

    #[test]
    fn i_d_asks_every_run_from_the_threshold_on_black() {
        let mut runs = repeat(10, (I, 20, 0.2, vec![20, 0], Some(100)));
        runs.extend(repeat(10, (I, 20, 1.0, vec![19, 0], Some(100))));
        // Below the threshold anything goes.
        runs.extend(repeat(10, (I, 20, 0.1, vec![0, 20], Some(100))));
        assert_eq!(verdict(&study(&runs), "I-d N=20"), Verdict::Reproduced);
        // One run of 20 at rho_I = 0.5 with 17 of 20 on black: no tolerance.
        runs.push((I, 20, 0.5, vec![17, 0], None));
        assert_eq!(verdict(&study(&runs), "I-d N=20"), Verdict::NotReproduced);
    }

    #[test]
    fn i_d_as_drawn_hides_the_fliers_of_a_box_that_sits_at_one() {
        // 16 of 20 runs at 1.0 and 4 at 0: the quartiles are 1 (the first
        // by interpolation at 4.75 of 19), the IQR is 0, so the whiskers and
        // the notch sit at 1 and the four runs are hidden fliers.
        let mut runs = repeat(16, (I, 20, 0.2, vec![20, 0], Some(100)));
        runs.extend(repeat(4, (I, 20, 0.2, vec![0, 20], Some(100))));
        let s = study(&runs);
        assert_eq!(verdict(&s, "I-d N=20"), Verdict::NotReproduced);
        assert_eq!(verdict(&s, "I-d-drawn N=20"), Verdict::Reproduced);
        // Six at 0: the first quartile falls to 0, the box reaches below
        // 0.9.
        let mut runs = repeat(14, (I, 20, 0.2, vec![20, 0], Some(100)));
        runs.extend(repeat(6, (I, 20, 0.2, vec![0, 20], Some(100))));
        assert_eq!(
            verdict(&study(&runs), "I-d-drawn N=20"),
            Verdict::NotReproduced
        );
        // A box from 0.95 to 1 with a median of 0.975: its notch reaches
        // 0.975 − 1.57 · 0.05 / √20 = 0.957 and its whisker 0.95, above.
        let mut runs = repeat(10, (I, 20, 0.2, vec![19, 0], Some(100)));
        runs.extend(repeat(10, (I, 20, 0.2, vec![20, 0], Some(100))));
        assert_eq!(
            verdict(&study(&runs), "I-d-drawn N=20"),
            Verdict::Reproduced
        );
        // Which boxes are drawn above: from ρ_I = 0.3 on, where 0.2 is not.
        let mut runs = repeat(14, (I, 20, 0.2, vec![20, 0], Some(100)));
        runs.extend(repeat(6, (I, 20, 0.2, vec![0, 20], Some(100))));
        runs.extend(repeat(20, (I, 20, 0.3, vec![20, 0], Some(100))));
        let c = validate(&study(&runs));
        let drawn = c.iter().find(|c| c.id == "I-d-drawn N=20").unwrap();
        assert_eq!(drawn.verdict, Verdict::NotReproduced);
        assert!(
            drawn.ours.contains("every one from label 0.3"),
            "{}",
            drawn.ours
        );
    }

    #[test]
    fn i_e_and_i_f_ask_accuracy_and_speed_to_rise_with_rho() {
        let mut rising = Vec::new();
        for (k, rho) in [0.0, 0.5, 1.0].into_iter().enumerate() {
            // k of the 10 runs per cell end on black... times fall with rho.
            let t = 90_000 - 40_000 * k as u64;
            rising.extend(repeat(5 * k, (I, 20, rho, vec![20, 0], Some(t))));
            rising.extend(repeat(10 - 5 * k, (I, 20, rho, vec![0, 20], Some(t))));
        }
        let s = study(&rising);
        // 0 % → 50 % → 100 %: Spearman 1, end intervals [0, 0.28] and
        // [0.72, 1] apart.
        assert_eq!(verdict(&s, "I-e N=20"), Verdict::Reproduced);
        // Medians 9000 s → 5000 s → 1000 s: Spearman −1.
        assert_eq!(verdict(&s, "I-f N=20"), Verdict::Reproduced);
        let flat: Vec<_> = [0.0, 0.5, 1.0]
            .into_iter()
            .flat_map(|rho| {
                let mut v = repeat(5, (I, 20, rho, vec![20, 0], None));
                v.extend(repeat(5, (I, 20, rho, vec![0, 20], None)));
                v
            })
            .collect();
        let s = study(&flat);
        assert_eq!(verdict(&s, "I-e N=20"), Verdict::NotReproduced);
        assert_eq!(verdict(&s, "I-f N=20"), Verdict::NotReproduced);
    }

    #[test]
    fn arena_two_rules_white_preference_and_its_inversion() {
        let two = Experiment::II;
        // Sites of arena II: black, white, white.
        let mut runs = repeat(30, (two, 20, 0.0, vec![0, 19, 0], None));
        runs.extend(repeat(10, (two, 20, 0.0, vec![19, 0, 0], None)));
        // Black first wins clearly at rho_I = 0.2 (20 of 20: lower bound 0.84).
        runs.extend(repeat(20, (two, 20, 0.1, vec![5, 10, 0], None)));
        runs.extend(repeat(20, (two, 20, 0.2, vec![19, 0, 0], None)));
        runs.extend(repeat(20, (two, 20, 0.3, vec![19, 0, 0], None)));
        let s = study(&runs);
        assert_eq!(verdict(&s, "II-a N=20"), Verdict::Reproduced);
        assert_eq!(verdict(&s, "II-b N=20"), Verdict::Reproduced);
        // Without the rho_I = 0.1 cell of a plan that asks for it, no verdict.
        let mut gap = s.clone();
        gap.runs.retain(|r| (r.informed - 0.1).abs() > 1e-9);
        gap.expected.insert(CellKey::new(two, 20, 0.1), 20);
        assert_eq!(verdict(&gap, "II-b N=20"), Verdict::NoData);
    }

    #[test]
    fn iii_a_counts_runs_with_two_black_aggregates() {
        let three = Experiment::III;
        // Sites of arena III: black, black, white, white; N = 100: each black
        // site needs 10 robots. 10 of 20 runs: Wilson lower bound 0.30.
        let mut runs = repeat(10, (three, 100, 0.8, vec![45, 40, 0, 0], None));
        runs.extend(repeat(10, (three, 100, 0.9, vec![95, 5, 0, 0], None)));
        assert_eq!(verdict(&study(&runs), "III-a N=100"), Verdict::Reproduced);
        let runs = repeat(20, (three, 100, 0.8, vec![95, 5, 0, 0], None));
        assert_eq!(
            verdict(&study(&runs), "III-a N=100"),
            Verdict::NotReproduced
        );
    }
}
