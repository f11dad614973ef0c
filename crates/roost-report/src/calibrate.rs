//! Which settings produced the published figures? The documented
//! differences between the paper's text and the authors' code
//! (docs/MODEL.md §8), and the authors' July 2018 template, as two-level
//! factors; a screening design over them; and a score of each
//! configuration against the published counts (`data/published.toml` in this
//! crate, built in).
//!
//! - [`factors`]: 15 factors, each with its `paper` level (all of them
//!   together are the `paper` profile) and its code level (all together,
//!   with the September rates, the `argos-2018` profile).
//! - [`screening_design`]: a 2^(15−10) fractional factorial of resolution
//!   IV in 32 configurations: main effects are not aliased with each other
//!   nor with two-factor interactions.
//! - [`Target`] and [`score`]: in one [`Reading`] of the published claims,
//!   the log-likelihood of the published counts given a configuration's
//!   runs (a beta-binomial predictive, so that a thin estimate is not taken
//!   as exact), its deviance from a perfect fit, and the published claims
//!   it reproduces under the fixed rules of docs/VALIDATION.md.
//! - [`main_effects`]: the main effect of each factor on any statistic,
//!   with its binomial standard error.

use std::path::Path;

use serde::Deserialize;

use roost_core::Experiment;

use crate::drawn::{counted_over, drawn_at_top_probability, drawn_cell, seed_of};
use crate::stats::{ln_beta, ln_gamma, Proportion};
use crate::study::{CellKey, RunRecord, Study};
use crate::tables::above;
use crate::validate::{validate, Check, Verdict};

/// One factor: a setting with two documented levels.
#[derive(Clone, Debug, PartialEq)]
pub struct Factor {
    /// Short name.
    pub name: &'static str,
    /// The two levels in words.
    pub about: &'static str,
    /// The `paper` level: parameter overrides (dotted path, TOML value).
    pub paper: Vec<(&'static str, &'static str)>,
    /// The other level: the authors' code (or their July 2018 template).
    pub code: Vec<(&'static str, &'static str)>,
}

fn factor(
    name: &'static str,
    about: &'static str,
    paper: &[(&'static str, &'static str)],
    code: &[(&'static str, &'static str)],
) -> Factor {
    Factor {
        name,
        about,
        paper: paper.to_vec(),
        code: code.to_vec(),
    }
}

/// The factors: every row of docs/MODEL.md §8, and the rates of the
/// authors' July 2018 template (a = 0.6, b = 2.6; that template also drew
/// P_leave every 21 ticks, which the leave-period factor's paper level
/// covers).
pub fn factors() -> Vec<Factor> {
    vec![
        factor(
            "stay period",
            "P_stay every 20 ticks | every tick",
            &[("controller.stay_period", "20")],
            &[("controller.stay_period", "1")],
        ),
        factor(
            "leave period",
            "P_leave every 20 ticks | every 2",
            &[("controller.leave_period", "20")],
            &[("controller.leave_period", "2")],
        ),
        factor(
            "step",
            "straight step 50 ticks | 1500",
            &[("controller.step_ticks", "50")],
            &[("controller.step_ticks", "1500")],
        ),
        factor(
            "turn execution",
            "drawn angle | 1.82 × it",
            &[("controller.turn_execution", "\"exact\"")],
            &[("controller.turn_execution", "\"argos-2018\"")],
        ),
        factor(
            "obstacle",
            "random turn | timed counter-clockwise turn",
            &[("controller.obstacle", "{ kind = \"random-turn\" }")],
            &[(
                "controller.obstacle",
                "{ kind = \"timed-ccw\", min_ticks = 10, max_ticks = 29 }",
            )],
        ),
        factor(
            "perception",
            "all four sensors | any sensor",
            &[("controller.perception", "\"all-sensors\"")],
            &[("controller.perception", "\"any-sensor\"")],
        ),
        factor(
            "n cap",
            "n capped at 12 | no cap",
            &[("controller.n_cap", "12")],
            &[("controller.n_cap", "\"none\"")],
        ),
        factor(
            "start",
            "uniform in the disc | in the square",
            &[("layout.start", "\"disc\"")],
            &[("layout.start", "\"square\"")],
        ),
        factor(
            "wall",
            "Table 1 radius | arena II wall",
            &[("layout.wall", "\"table\"")],
            &[("layout.wall", "\"argos-2018\"")],
        ),
        factor(
            "walk-in limit",
            "500 ticks | the step length",
            &[("controller.walk_in_limit", "\"fixed\"")],
            &[("controller.walk_in_limit", "\"step-length\"")],
        ),
        factor(
            "over-site walk",
            "walk on | no command",
            &[("controller.over_site_walk", "\"continue\"")],
            &[("controller.over_site_walk", "\"hold-command\"")],
        ),
        factor(
            "step counter",
            "restarts | forward ticks only",
            &[("controller.step_counter", "\"restart\"")],
            &[("controller.step_counter", "\"forward-only\"")],
        ),
        factor(
            "rejected site",
            "ignored | draw and leave",
            &[("controller.rejected_site", "\"ignore\"")],
            &[("controller.rejected_site", "\"draw-and-leave\"")],
        ),
        factor(
            "turn end",
            "immediate | one idle tick",
            &[("controller.turn_end", "\"immediate\"")],
            &[("controller.turn_end", "\"idle\"")],
        ),
        factor(
            "rates a and b",
            "2.6, 2.2 | 0.6, 2.6 (July 2018)",
            &[("controller.a", "2.6"), ("controller.b", "2.2")],
            &[("controller.a", "0.6"), ("controller.b", "2.6")],
        ),
    ]
}

/// The levels of one configuration: `true` = the factor's code level.
pub type Levels = Vec<bool>;

/// The 2^(15−10) resolution IV design: factors 1–5 are the bits of the run
/// index (a full 2^5), factors 6–15 the products of every three of them
/// (ABC, ABD, ABE, ACD, ACE, ADE, BCD, BCE, BDE, CDE). Every word of the
/// defining relation then has four letters or more.
pub fn screening_design() -> Vec<Levels> {
    let triples = [
        [0, 1, 2],
        [0, 1, 3],
        [0, 1, 4],
        [0, 2, 3],
        [0, 2, 4],
        [0, 3, 4],
        [1, 2, 3],
        [1, 2, 4],
        [1, 3, 4],
        [2, 3, 4],
    ];
    (0..32u32)
        .map(|run| {
            let base: Vec<bool> = (0..5).map(|b| run >> b & 1 == 1).collect();
            // In ±1 coding a product of columns is the XOR of their bits.
            let generated = triples.iter().map(|t| base[t[0]] ^ base[t[1]] ^ base[t[2]]);
            base.iter().copied().chain(generated).collect()
        })
        .collect()
}

/// The full factorial over `free` factors, every other factor held at
/// `around`'s level.
pub fn full_factorial(around: &Levels, free: &[usize]) -> Vec<Levels> {
    (0..1u32 << free.len())
        .map(|k| {
            let mut l = around.clone();
            for (b, &f) in free.iter().enumerate() {
                l[f] = k >> b & 1 == 1;
            }
            l
        })
        .collect()
}

/// The parameter overrides of a configuration.
pub fn overrides(factors: &[Factor], levels: &Levels) -> Vec<(&'static str, &'static str)> {
    factors
        .iter()
        .zip(levels)
        .flat_map(|(f, &code)| {
            if code {
                f.code.clone()
            } else {
                f.paper.clone()
            }
        })
        .collect()
}

/// A cell of the paper's grid.
pub type GridCell = (Experiment, u32, f64);

/// A factor level's TOML value (`"20"`, `"{ kind = \"random-turn\" }"`).
/// The levels are constants of [`factors`], each checked by a test.
pub fn level_value(text: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {text}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(text.to_string()))
}

/// A plan, as a value in the layout of a plan file, running every
/// configuration on every grid cell for `ticks` ticks: one zipped axis per
/// parameter, configurations outermost, so that the store's variants come
/// in configuration order. Built as a value (never as text to edit), for
/// [`roost_input::plan::Plan::from_table`].
pub fn plan_table(
    name: &str,
    factors: &[Factor],
    configs: &[Levels],
    cells: &[GridCell],
    replicates: u32,
    ticks: u64,
) -> toml::Table {
    use toml::Value;
    let paths: Vec<&str> = factors
        .iter()
        .flat_map(|f| f.paper.iter().map(|(p, _)| *p))
        .collect();
    let mut columns: Vec<(String, Vec<Value>)> = ["arena", "robots", "informed"]
        .iter()
        .chain(&paths)
        .map(|k| (k.to_string(), Vec::new()))
        .collect();
    for levels in configs {
        let set = overrides(factors, levels);
        for &(arena, robots, informed) in cells {
            columns[0].1.push(Value::String(arena.roman().to_string()));
            columns[1].1.push(Value::Integer(i64::from(robots)));
            columns[2].1.push(Value::Float(
                f64::from(crate::study::rho_milli(informed)) / 1000.0,
            ));
            for (k, p) in paths.iter().enumerate() {
                // Every factor sets the same paths at both levels.
                let v = set.iter().find(|(q, _)| q == p).map_or("\"\"", |(_, v)| v);
                columns[3 + k].1.push(level_value(v));
            }
        }
    }
    let mut base = toml::Table::new();
    base.insert("profile".into(), Value::String("paper".into()));
    base.insert(
        "ticks".into(),
        Value::Integer(ticks.min(i64::MAX as u64) as i64),
    );
    base.insert("sample_every".into(), Value::Integer(100));
    let axes: toml::Table = columns
        .into_iter()
        .map(|(k, v)| (k, Value::Array(v)))
        .collect();
    let mut plan = toml::Table::new();
    plan.insert("version".into(), Value::Integer(1));
    plan.insert("name".into(), Value::String(name.to_string()));
    plan.insert("master_seed".into(), Value::Integer(1));
    plan.insert("replicates".into(), Value::Integer(i64::from(replicates)));
    plan.insert("combine".into(), Value::String("zip".into()));
    plan.insert("base".into(), Value::Table(base));
    plan.insert("axes".into(), Value::Table(axes));
    plan
}

/// The built-in target: the counts and claims of the paper.
pub const PUBLISHED: &str = include_str!("../data/published.toml");

/// What the published results say, as in `data/published.toml`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Target {
    /// Format version (1).
    pub version: u32,
    /// Counts of runs with a measure, per cell.
    #[serde(default)]
    pub count: Vec<CountTarget>,
    /// "Every run" statements over a range of rho_I.
    #[serde(default)]
    pub every: Vec<EveryTarget>,
    /// Which checks of docs/VALIDATION.md are fitted and which held out.
    pub claims: ClaimSets,
}

/// A published count: `count` of `runs` runs of a cell had `measure`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CountTarget {
    /// Its name.
    pub id: String,
    /// "I", "II" or "III".
    pub arena: String,
    /// N.
    pub robots: u32,
    /// rho_I.
    pub informed: f64,
    /// `consensus` (largest aggregate > 90 % of N) or `black` (> 90 % on black).
    pub measure: Measure,
    /// Runs with it.
    pub count: u32,
    /// Runs in the cell.
    pub runs: u32,
    /// The paper's words.
    #[serde(default)]
    pub stated: String,
}

/// A published "every run" statement: in every cell with rho_I ≥ `from`,
/// all `runs` runs had `measure`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EveryTarget {
    /// Its name.
    pub id: String,
    /// "I", "II" or "III".
    pub arena: String,
    /// N.
    pub robots: u32,
    /// The smallest rho_I it covers.
    pub from: f64,
    /// What every run had.
    pub measure: Measure,
    /// Runs per cell.
    pub runs: u32,
    /// The paper's words.
    #[serde(default)]
    pub stated: String,
}

/// What a run is counted for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Measure {
    /// The largest aggregate holds more than 90 % of the swarm.
    Consensus,
    /// More than 90 % of the swarm on black.
    Black,
    /// A colour's share is at least 0.9, as the authors' script counts it
    /// (figure 4; [`crate::drawn::counted_over`]).
    ConsensusCounted,
    /// The share on black is at least 0.9, counted so.
    BlackCounted,
    /// The share on white is at least 0.9, counted so.
    WhiteCounted,
    /// For "every" statements: the box of Φ_b that figure 2 draws for the
    /// cell lies at or above 0.9 ([`crate::drawn`]).
    BlackDrawn,
}

impl Measure {
    /// The reading of the published claims this measure belongs to.
    pub fn reading(self) -> Reading {
        match self {
            Measure::Consensus | Measure::Black => Reading::Strict,
            _ => Reading::Drawn,
        }
    }

    fn counts(self, r: &RunRecord) -> bool {
        match self {
            Measure::Consensus => r.over_90().is_some(),
            Measure::Black => above(r.phi_b, r.robots, 0.9),
            Measure::ConsensusCounted => {
                counted_over(r.phi_b, r.robots) || counted_over(r.phi_w, r.robots)
            }
            Measure::BlackCounted | Measure::BlackDrawn => counted_over(r.phi_b, r.robots),
            Measure::WhiteCounted => counted_over(r.phi_w, r.robots),
        }
    }
}

/// How the published claims are read (docs/VALIDATION.md §2): as the text
/// states them, or as the figures show them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reading {
    /// "More than 90 %" and "every run", literally.
    Strict,
    /// As the authors' plotting script counts and draws them.
    Drawn,
}

impl Reading {
    /// "strict" or "drawn".
    pub fn name(self) -> &'static str {
        match self {
            Reading::Strict => "strict",
            Reading::Drawn => "drawn",
        }
    }

    /// The reading named `name` ("strict" or "drawn").
    pub fn from_name(name: &str) -> Option<Reading> {
        [Reading::Strict, Reading::Drawn]
            .into_iter()
            .find(|r| r.name() == name)
    }

    /// The claim ids of this reading for the fitted prefixes of a target
    /// (`I-a` reads as `I-a-drawn` in the drawn reading).
    pub fn claim_ids(self, prefixes: &[String]) -> Vec<String> {
        match self {
            Reading::Strict => prefixes.to_vec(),
            Reading::Drawn => prefixes.iter().map(|p| format!("{p}-drawn")).collect(),
        }
    }
}

/// The claim ids (prefixes of docs/VALIDATION.md check ids) fitted and
/// held out.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClaimSets {
    /// Fitted.
    pub fit: Vec<String>,
    /// Held out (checked afterwards).
    pub held_out: Vec<String>,
}

/// A malformed target file; the message names the field and the line.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct TargetError {
    /// The file.
    pub path: String,
    /// What is wrong.
    pub message: String,
}

impl Target {
    /// The published counts and claims of the paper, built in.
    pub fn published() -> Target {
        Target::parse(PUBLISHED, "the built-in published target")
            .expect("the built-in target is checked by a test")
    }

    /// Reads and checks a target file.
    pub fn read(path: &Path) -> Result<Target, TargetError> {
        let text = roost_io::read_text(path).map_err(|e| TargetError {
            path: path.display().to_string(),
            message: format!("cannot read: {e}"),
        })?;
        Target::parse(&text, &path.display().to_string())
    }

    /// Parses and checks a target; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Target, TargetError> {
        let fail = |message: String| TargetError {
            path: origin.to_string(),
            message,
        };
        let t: Target =
            toml::from_str(text).map_err(|e| fail(e.to_string().trim_end().to_string()))?;
        if t.version != 1 {
            return Err(fail(format!("version = {}: expected 1", t.version)));
        }
        let arena_ok = |a: &str| matches!(a, "I" | "II" | "III");
        for c in &t.count {
            if !arena_ok(&c.arena) {
                return Err(fail(format!(
                    "count {}: arena = {:?}: expected \"I\", \"II\" or \"III\"",
                    c.id, c.arena
                )));
            }
            if c.runs == 0 || c.count > c.runs {
                return Err(fail(format!(
                    "count {}: count = {} of runs = {}: expected 0 ≤ count ≤ runs, runs ≥ 1",
                    c.id, c.count, c.runs
                )));
            }
            if !(0.0..=1.0).contains(&c.informed) {
                return Err(fail(format!(
                    "count {}: informed = {}: expected a proportion in [0, 1]",
                    c.id, c.informed
                )));
            }
        }
        for e in &t.every {
            if !arena_ok(&e.arena) || e.runs == 0 || !(0.0..=1.0).contains(&e.from) {
                return Err(fail(format!(
                    "every {}: expected arena \"I\"/\"II\"/\"III\", runs ≥ 1, from in [0, 1]",
                    e.id
                )));
            }
        }
        Ok(t)
    }
}

fn arena_of(name: &str) -> Experiment {
    match name {
        "II" => Experiment::II,
        "III" => Experiment::III,
        _ => Experiment::I,
    }
}

/// One published count set against a configuration's runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    /// The target's id (with rho_I, or the figure's label, for "every"
    /// targets).
    pub id: String,
    /// Published count.
    pub count: u32,
    /// Of runs.
    pub runs: u32,
    /// The configuration's runs with the measure (Wilson interval from it).
    pub ours: Proportion,
    /// This target's log-likelihood: the beta-binomial predictive of the
    /// published count ([`predictive_loglik`]), or for a drawn box the log
    /// of its probability ([`drawn_at_top_probability`]).
    pub loglik: f64,
    /// Its deviance: twice the log-likelihood gap to a perfect fit (the
    /// binomial at the published share; certainty for a drawn box).
    pub deviance: f64,
}

/// A configuration's score.
#[derive(Clone, Debug, PartialEq)]
pub struct Score {
    /// Each published count, where the study has the cell.
    pub fits: Vec<Fit>,
    /// Sum of the log-likelihoods.
    pub loglik: f64,
    /// Sum of the deviances (0 for a perfect fit).
    pub deviance: f64,
    /// The checks of the fitted claims.
    pub claims: Vec<Check>,
}

impl Score {
    /// Claims reproduced, of those decided (not "no data").
    pub fn reproduced(&self) -> (usize, usize) {
        let decided: Vec<&Check> = self
            .claims
            .iter()
            .filter(|c| c.verdict != Verdict::NoData)
            .collect();
        (
            decided
                .iter()
                .filter(|c| c.verdict == Verdict::Reproduced)
                .count(),
            decided.len(),
        )
    }
}

/// k log p + (n − k) log(1 − p), with 0 · log 0 = 0.
pub fn binomial_loglik(k: u32, n: u32, p: f64) -> f64 {
    let (k, n) = (f64::from(k), f64::from(n));
    let term = |x: f64, q: f64| if x == 0.0 { 0.0 } else { x * q.ln() };
    term(k, p) + term(n - k, 1.0 - p)
}

/// ln C(n, k).
fn ln_choose(n: u32, k: u32) -> f64 {
    let f = |x: u32| ln_gamma(f64::from(x) + 1.0);
    f(n) - f(k) - f(n - k)
}

/// ln P(k of n published runs | x of m runs of the configuration): the
/// beta-binomial predictive of the configuration's share under Jeffreys'
/// prior Beta(½, ½). A configuration measured on 20 runs is not taken as
/// exact: the fewer its runs, the wider the counts it predicts.
pub fn predictive_loglik(k: u32, n: u32, x: u64, m: u64) -> f64 {
    let (a, b) = (x as f64 + 0.5, (m - x) as f64 + 0.5);
    ln_choose(n, k) + ln_beta(f64::from(k) + a, f64::from(n - k) + b) - ln_beta(a, b)
}

fn fit(id: String, count: u32, runs: u32, ours: Proportion) -> Fit {
    let loglik = predictive_loglik(count, runs, ours.k, ours.n);
    let best =
        ln_choose(runs, count) + binomial_loglik(count, runs, f64::from(count) / f64::from(runs));
    Fit {
        id,
        count,
        runs,
        ours,
        loglik,
        deviance: 2.0 * (best - loglik),
    }
}

/// Scores one configuration (a study of one variant) against the targets
/// of `target` in one reading: the published counts whose cells the study
/// has, and the fitted claims in that reading.
pub fn score(study: &Study, target: &Target, reading: Reading) -> Score {
    let fits = fits(study, target, reading);
    let claims = claims_of(study, &reading.claim_ids(&target.claims.fit));
    Score {
        loglik: fits.iter().map(|f| f.loglik).sum(),
        deviance: fits.iter().map(|f| f.deviance).sum(),
        fits,
        claims,
    }
}

/// The 90 % interval of a configuration's deviance ([`score`]) under its
/// own sampling noise: the runs of each cell drawn again with replacement,
/// `replicates` times from a stream seeded with `seed`, and each
/// resampled study scored as the study is (5th and 95th percentiles).
/// `None` without replicates or runs.
pub fn deviance_interval(
    study: &Study,
    target: &Target,
    reading: Reading,
    replicates: u32,
    seed: u64,
) -> Option<(f64, f64)> {
    let cells = study.cells();
    if replicates == 0 || cells.is_empty() {
        return None;
    }
    let mut rng = roost_core::rng::Pcg32::new(seed, 0xca1b);
    let mut deviances: Vec<f64> = (0..replicates)
        .map(|_| {
            let mut runs = Vec::with_capacity(study.runs.len());
            for members in cells.values() {
                let last = members.len() as u32 - 1;
                for _ in members {
                    runs.push(study.runs[members[rng.range_inclusive(0, last) as usize]].clone());
                }
            }
            let resampled = Study {
                runs,
                ..Study::default()
            };
            fits(&resampled, target, reading)
                .iter()
                .map(|f| f.deviance)
                .sum()
        })
        .collect();
    deviances.sort_by(f64::total_cmp);
    let at = |q: f64| deviances[((q * f64::from(replicates - 1)).round()) as usize];
    Some((at(0.05), at(0.95)))
}

/// The fits of [`score`], without its claims.
fn fits(study: &Study, target: &Target, reading: Reading) -> Vec<Fit> {
    let cells = study.cells();
    let runs_in = |k: &CellKey| {
        cells
            .get(k)
            .map(|v| v.iter().map(|&i| &study.runs[i]).collect::<Vec<_>>())
            .unwrap_or_default()
    };
    let mut fits = Vec::new();
    for c in target
        .count
        .iter()
        .filter(|c| c.measure.reading() == reading)
    {
        let runs = runs_in(&CellKey::new(arena_of(&c.arena), c.robots, c.informed));
        if runs.is_empty() {
            continue;
        }
        let ours = Proportion::count(runs.iter(), |r| c.measure.counts(r));
        fits.push(fit(c.id.clone(), c.count, c.runs, ours));
    }
    for e in target
        .every
        .iter()
        .filter(|e| e.measure.reading() == reading)
    {
        let from = crate::study::rho_milli(e.from);
        let arena = arena_of(&e.arena);
        let labels: Vec<(u32, u32)> = match e.measure {
            // A figure's box shows another cell's runs from label 0.8 on.
            Measure::BlackDrawn => cells
                .keys()
                .filter(|k| k.arena == arena.number() && k.robots == e.robots)
                .filter_map(|k| {
                    let label = (0..=1000)
                        .step_by(100)
                        .find(|&l| drawn_cell(l) == Some(k.rho_milli))?;
                    Some((label, k.rho_milli))
                })
                .collect(),
            _ => cells
                .keys()
                .filter(|k| k.arena == arena.number() && k.robots == e.robots)
                .map(|k| (k.rho_milli, k.rho_milli))
                .collect(),
        };
        for (label, rho) in labels.into_iter().filter(|&(l, _)| l >= from) {
            let runs = runs_in(&CellKey::at(arena, e.robots, rho));
            let ours = Proportion::count(runs.iter(), |r| e.measure.counts(r));
            let id = format!("{} rho_I={}", e.id, crate::study::fmt_rho(label));
            fits.push(if e.measure == Measure::BlackDrawn {
                let phis: Vec<f64> = runs.iter().map(|r| r.phi_b).collect();
                let p = drawn_at_top_probability(&phis, e.runs, seed_of(&id));
                Fit {
                    id,
                    count: e.runs,
                    runs: e.runs,
                    ours,
                    loglik: p.ln(),
                    deviance: -2.0 * p.ln(),
                }
            } else {
                fit(id, e.runs, e.runs, ours)
            });
        }
    }
    fits
}

/// The checks of docs/VALIDATION.md whose ids start with one of `prefixes`.
pub fn claims_of(study: &Study, prefixes: &[String]) -> Vec<Check> {
    validate(study)
        .into_iter()
        .filter(|c| {
            prefixes
                .iter()
                .any(|p| c.id.split_whitespace().next() == Some(p.as_str()))
        })
        .collect()
}

/// A main effect: mean of a statistic over the configurations at the code
/// level minus its mean at the paper level, with a standard error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Effect {
    /// The effect.
    pub value: f64,
    /// Its standard error (from the statistic's own variance per
    /// configuration, when given).
    pub se: f64,
}

/// The main effect of each factor on `values` (one per configuration, in
/// design order), with `variances` the sampling variance of each value.
/// Balanced designs only: every factor at each level in half the rows.
pub fn main_effects(design: &[Levels], values: &[f64], variances: &[f64]) -> Vec<Effect> {
    let factors = design.first().map_or(0, Vec::len);
    (0..factors)
        .map(|f| {
            let (mut hi, mut lo, mut nh, mut nl, mut var) =
                (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
            for ((row, v), s2) in design.iter().zip(values).zip(variances) {
                if row[f] {
                    hi += v;
                    nh += 1.0;
                } else {
                    lo += v;
                    nl += 1.0;
                }
                var += s2;
            }
            let half = (design.len() as f64 / 2.0).max(1.0);
            Effect {
                value: hi / nh.max(1.0) - lo / nl.max(1.0),
                se: var.sqrt() / half,
            }
        })
        .collect()
}

/// A target file is the user's input.
impl roost_core::Classify for TargetError {
    fn class(&self) -> roost_core::ErrorClass {
        roost_core::ErrorClass::Input
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_deviance_interval_holds_the_deviance_repeats_its_bits_and_stays_in_its_cells() {
        let target = Target::published();
        let study = |replicates| {
            crate::synthetic::study(&crate::synthetic::Spec {
                replicates,
                ticks: 100_000,
                sample_every: 100,
                series: false,
                seed: 3,
            })
        };
        let (few, many) = (study(10), study(40));
        for reading in [Reading::Strict, Reading::Drawn] {
            // With few runs the predictive forgives more, so the interval
            // need not narrow with runs; it holds the study's own score.
            for s in [&few, &many] {
                let d = score(s, &target, reading).deviance;
                let (lo, hi) = deviance_interval(s, &target, reading, 50, 1).unwrap();
                assert!(
                    lo < hi && lo <= d && d <= hi,
                    "{}: {lo} {d} {hi}",
                    reading.name()
                );
            }
            assert_eq!(
                deviance_interval(&few, &target, reading, 50, 1),
                deviance_interval(&few, &target, reading, 50, 1)
            );
            // Every run of a cell the same: nothing to resample, and runs
            // never move between cells.
            let mut same = few.clone();
            for members in few.cells().values() {
                for &i in members {
                    same.runs[i] = few.runs[members[0]].clone();
                }
            }
            let d = score(&same, &target, reading).deviance;
            assert_eq!(
                deviance_interval(&same, &target, reading, 20, 1),
                Some((d, d))
            );
        }
    }

    #[test]
    fn the_design_is_balanced_orthogonal_and_of_resolution_four() {
        let d = screening_design();
        assert_eq!(d.len(), 32);
        let x = |r: &Levels, f: usize| if r[f] { 1i32 } else { -1 };
        for f in 0..15 {
            assert_eq!(
                d.iter().map(|r| x(r, f)).sum::<i32>(),
                0,
                "factor {f} unbalanced"
            );
            for g in f + 1..15 {
                // Main effects orthogonal to each other…
                assert_eq!(d.iter().map(|r| x(r, f) * x(r, g)).sum::<i32>(), 0);
                // …and to every two-factor interaction (resolution IV).
                for h in g + 1..15 {
                    assert_eq!(
                        d.iter().map(|r| x(r, f) * x(r, g) * x(r, h)).sum::<i32>(),
                        0,
                        "{f} {g} {h}"
                    );
                }
            }
        }
        // No two configurations are the same.
        let mut rows = d.clone();
        rows.sort();
        rows.dedup();
        assert_eq!(rows.len(), 32);
    }

    #[test]
    fn all_paper_levels_are_the_paper_profile_and_all_code_levels_the_authors() {
        let f = factors();
        assert_eq!(f.len(), 15);
        // Names are CSV fields and figure labels, written unquoted.
        assert!(f.iter().all(|f| !f.name.contains([',', '"', '\n'])));
        let code: Levels = (0..15).map(|i| i != 14).collect();
        let set = overrides(&f, &code);
        assert!(set.contains(&("controller.stay_period", "1")));
        assert!(set.contains(&("layout.wall", "\"argos-2018\"")));
        assert!(set.contains(&("controller.a", "2.6")));
    }

    #[test]
    fn likelihoods_by_hand() {
        // 198 of 200 with p = 0.99: 198 ln 0.99 + 2 ln 0.01.
        let ll = binomial_loglik(198, 200, 0.99);
        assert!((ll - (198.0 * 0.99f64.ln() + 2.0 * 0.01f64.ln())).abs() < 1e-12);
        // Every run (200 of 200): only the first term.
        assert!((binomial_loglik(200, 200, 0.9) - 200.0 * 0.9f64.ln()).abs() < 1e-12);
        // The predictive of one published run after 15 of 20 is the
        // posterior mean 15.5/21; of two, a(a + 1)/((a + b)(a + b + 1)).
        assert!((predictive_loglik(1, 1, 15, 20) - (15.5f64 / 21.0).ln()).abs() < 1e-12);
        let (a, b) = (15.5f64, 5.5f64);
        let two = (a * (a + 1.0) / ((a + b) * (a + b + 1.0))).ln();
        assert!((predictive_loglik(2, 2, 15, 20) - two).abs() < 1e-12);
        // It sums to one over the published counts.
        let total: f64 = (0..=200)
            .map(|k| predictive_loglik(k, 200, 7, 30).exp())
            .sum();
        assert!((total - 1.0).abs() < 1e-10, "{total}");
        // The deviance is 0 only in the limit of a configuration measured
        // exactly at the published share, and grows as its runs thin out.
        let f = |x, m| fit("x".into(), 150, 200, Proportion::new(x, m)).deviance;
        assert!(f(750_000, 1_000_000) < 2.0, "{}", f(750_000, 1_000_000));
        assert!(f(15, 20) > f(150, 200) && f(150, 200) > f(1500, 2000));
        assert!(f(150, 200) > 0.0);
        // A thin estimate far from the count is penalised less than a
        // plug-in binomial would: 10 of 20 against 150 of 200.
        let plug = 2.0 * (binomial_loglik(150, 200, 0.75) - binomial_loglik(150, 200, 10.5 / 21.0));
        assert!(f(10, 20) < plug, "{} {plug}", f(10, 20));
    }

    #[test]
    fn main_effects_by_hand() {
        // Two factors in a 2^2 design, a statistic = 1 + 2 x1 (x in {0, 1}).
        let d: Vec<Levels> = vec![
            vec![false, false],
            vec![true, false],
            vec![false, true],
            vec![true, true],
        ];
        let v = [1.0, 3.0, 1.0, 3.0];
        let e = main_effects(&d, &v, &[0.04; 4]);
        assert!((e[0].value - 2.0).abs() < 1e-12 && e[1].value.abs() < 1e-12);
        // var(effect) = 4 × 0.04 / 2² = 0.04.
        assert!((e[0].se - 0.2).abs() < 1e-12);
    }

    #[test]
    fn the_extreme_configurations_resolve_to_the_two_profiles() {
        use roost_core::{Profile, Scenario};
        let f = factors();
        let paper: Levels = vec![false; 15];
        let code: Levels = (0..15).map(|i| i != 14).collect();
        let table = plan_table(
            "t",
            &f,
            &[paper, code],
            &[(Experiment::I, 20, 0.0), (Experiment::II, 50, 0.2)],
            3,
            100_000,
        );
        let plan = roost_input::plan::Plan::from_table(table).unwrap();
        let cells = plan.cell_specs();
        assert_eq!(cells.len(), 4);
        let p = Scenario::preset(Experiment::I, 20, 0.0, Profile::Paper).unwrap();
        assert_eq!(cells[0].scenario, p);
        let a = Scenario::preset(Experiment::II, 50, 0.2, Profile::Argos2018).unwrap();
        let s = &cells[3].scenario;
        assert_eq!(
            (&s.params, &s.arena, s.start, s.robots),
            (&a.params, &a.arena, a.start, 50)
        );
        // Variants come in configuration order.
        let variant = |c: &roost_input::plan::CellSpec| {
            let mut p = c.params.clone();
            for k in crate::study::GRID_AXES {
                p.as_object_mut().unwrap().remove(k);
            }
            p
        };
        assert_eq!(variant(&cells[0]), variant(&cells[1]));
        assert_ne!(variant(&cells[1]), variant(&cells[2]));
    }

    #[test]
    fn every_factor_level_is_a_toml_value() {
        for f in factors() {
            for (path, text) in f.paper.iter().chain(&f.code) {
                let v = level_value(text);
                let back = toml::from_str::<toml::Table>(&format!("v = {v}")).unwrap();
                assert_eq!(back["v"], v, "{} {path} = {text}", f.name);
                assert!(
                    !matches!(v, toml::Value::String(ref s) if s == text),
                    "{path} = {text}"
                );
            }
        }
    }

    #[test]
    fn the_published_target_reads() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/published.toml");
        let t = Target::read(&path).unwrap();
        assert_eq!(Target::published().count.len(), t.count.len());
        assert_eq!(t.count.len(), 9);
        assert_eq!(t.count[1].count, 173);
        // The per-colour counts of figure 4 add up to the text's counts.
        for (n, k) in [(20, 198), (50, 173), (100, 149)] {
            let colours: u32 = t
                .count
                .iter()
                .filter(|c| c.robots == n && c.measure.reading() == Reading::Drawn)
                .map(|c| c.count)
                .sum();
            assert_eq!(colours, k, "N = {n}");
        }
        assert_eq!(t.every.len(), 6);
        assert!(t.claims.held_out.contains(&"II-b".to_string()));
        let bad = std::env::temp_dir().join(format!("roost-target-{}.toml", std::process::id()));
        std::fs::write(&bad, "version = 1\n[claims]\nfit = []\nheld_out = []\n[[count]]\nid = \"x\"\narena = \"IV\"\nrobots = 20\ninformed = 0.0\nmeasure = \"consensus\"\ncount = 1\nruns = 2\n").unwrap();
        let e = Target::read(&bad).unwrap_err().to_string();
        assert!(e.contains("arena = \"IV\""), "{e}");
        std::fs::write(&bad, "version = 1\n[claims]\nfit = []\nheld_out = []\n[[count]]\nid = \"x\"\narena = \"I\"\nrobots = 20\ninformed = 0.0\nmeasure = \"most\"\ncount = 1\nruns = 2\n").unwrap();
        let e = Target::read(&bad).unwrap_err().to_string();
        assert!(e.contains("line") && e.contains("most"), "{e}");
    }

    #[test]
    fn the_full_factorial_frees_only_the_chosen_factors() {
        let around: Levels = vec![true; 15];
        let ff = full_factorial(&around, &[0, 3]);
        assert_eq!(ff.len(), 4);
        assert!(ff.iter().all(|l| l[1] && l[2] && l[14]));
        assert_eq!(ff.iter().filter(|l| !l[0] && !l[3]).count(), 1);
    }
}
