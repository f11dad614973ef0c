//! The ODE models confronted with simulation (docs/ODE.md §10–§12): the
//! arena I runs of a store, per condition (variant × N), as the data of
//! `roost_ode::fit`; the simulated statistics the models are judged by
//! (Φ_b per cell, bistability, critical ρ_I, consensus share, time to
//! consensus); and the comparison tables and figures that `roost ode fit`,
//! `roost ode compare` and the report's ODE page show.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use roost_core::{Colour, Experiment, Scenario};
use roost_ode::fit::{Data, Run};

use crate::stats::{quantile_sorted, sorted};
use crate::study::{fmt_rho, rho_milli, RunRecord};
use crate::ReportError;

/// The arena I runs of one variant and one swarm size.
#[derive(Clone, Debug)]
pub struct Condition {
    /// The arena.
    pub arena: Experiment,
    /// The variant: the cell key without arena, N and ρ_I ("" when the
    /// plan varies nothing else).
    pub variant: String,
    /// The runs' profile name.
    pub profile: String,
    /// Swarm size N.
    pub robots: u32,
    /// The resolved scenario of the condition's cell at ρ_I = 0 (or its
    /// first cell): what the FSM model is derived from.
    pub scenario: Option<Scenario>,
    /// The runs as the fit sees them.
    pub data: Data,
    /// Per run (same order as `data.runs`): the first sampled time with the
    /// largest aggregate over 90 % of N, s.
    pub t90: Vec<Option<f64>>,
    /// Run length, s.
    pub duration: f64,
}

impl Condition {
    /// "N = 20, paper" or "N = 20 [profile=argos-2018]", after "arena II, "
    /// outside arena I.
    pub fn label(&self) -> String {
        let arena = match self.arena {
            Experiment::I => String::new(),
            a => format!("arena {}, ", a.roman()),
        };
        if self.variant.is_empty() {
            format!("{arena}N = {}, {}", self.robots, self.profile)
        } else {
            format!("{arena}N = {} [{}]", self.robots, self.variant)
        }
    }

    /// A file-name tag: `N20` or `N20-profile_argos-2018`, after `II-`
    /// outside arena I.
    pub fn tag(&self) -> String {
        let arena = match self.arena {
            Experiment::I => String::new(),
            a => format!("{}-", a.roman()),
        };
        if self.variant.is_empty() {
            format!("{arena}N{}", self.robots)
        } else {
            format!("{arena}N{}-{}", self.robots, crate::file_tag(&self.variant))
        }
    }
}

fn no_data(path: &Path, why: impl Into<String>) -> ReportError {
    ReportError::NoData {
        path: path.to_path_buf(),
        why: why.into(),
    }
}

/// Reads the arena I runs of the store at `path`, per variant and N. With
/// `courses`, their time courses too (only the regularly spaced samples:
/// a last sample at a run length that is not a multiple of the sampling
/// period is left out of the courses). Errors: the store has no arena I
/// runs, or (with `courses`) none of them has a time course.
pub fn load_conditions(path: &Path, courses: bool) -> Result<Vec<Condition>, ReportError> {
    load_conditions_in(path, courses, &[Experiment::I])
}

/// [`load_conditions`] for the runs of `arenas` (per arena, variant and
/// N): a run's counts are the largest on a black and on a white site,
/// N_b and N_w of docs/MODEL.md §6. Errors: the store has no runs in them.
pub fn load_conditions_in(
    path: &Path,
    courses: bool,
    arenas: &[Experiment],
) -> Result<Vec<Condition>, ReportError> {
    let wanted = |a: Option<Experiment>| a.is_some_and(|a| arenas.contains(&a));
    let study = crate::load::load_study(path, |c| courses && wanted(c.arena))?;
    // Per (arena, variant, N): the scenario of its cell of the lowest rho_I.
    type Key = (u8, String, u32);
    let mut scenario_of: BTreeMap<Key, (u32, Option<Scenario>)> = BTreeMap::new();
    for c in study.cells.iter().filter(|c| wanted(c.arena)) {
        let Some(arena) = c.arena else { continue };
        let key = (
            arena.number(),
            study.variants[usize::from(c.variant)].clone(),
            c.robots,
        );
        let m = rho_milli(c.informed);
        let better = scenario_of.get(&key).is_none_or(|(have, _)| m < *have);
        if better {
            scenario_of.insert(key, (m, c.scenario()));
        }
    }
    let mut groups: BTreeMap<Key, Vec<&RunRecord>> = BTreeMap::new();
    for r in study.runs.iter().filter(|r| wanted(r.arena)) {
        let Some(arena) = r.arena else { continue };
        let v = study
            .variants
            .get(usize::from(r.variant))
            .cloned()
            .unwrap_or_default();
        groups
            .entry((arena.number(), v, r.robots))
            .or_default()
            .push(r);
    }
    if groups.is_empty() {
        let names: Vec<&str> = arenas.iter().map(|a| a.roman()).collect();
        return Err(no_data(
            path,
            if arenas == [Experiment::I] {
                "the store has no runs in arena I (the ODE models describe two sites, one black and one white): sweep arena I, e.g. `roost sweep --preset quick`".to_string()
            } else {
                format!("the store has no runs in arena {}", names.join(", "))
            },
        ));
    }
    let mut out = Vec::new();
    for ((number, variant, robots), runs) in groups {
        let arena = Experiment::from_number(number).unwrap_or(Experiment::I);
        let first = runs[0];
        let sites = |colour: Colour| -> Vec<usize> {
            (0..first.site_kinds.len())
                .filter(|&j| first.site_kinds[j] == colour.name())
                .collect()
        };
        let (bs, ws) = (sites(Colour::Black), sites(Colour::White));
        if bs.is_empty() || ws.is_empty() {
            continue;
        }
        let largest = |c: &[u32], of: &[usize]| of.iter().map(|&j| c[j]).max().unwrap_or(0);
        let dt = first.sample_every as f64 / 10.0;
        let mut data_runs = Vec::with_capacity(runs.len());
        let mut t90 = Vec::with_capacity(runs.len());
        for r in &runs {
            let to16 = |c: u32| c.min(u32::from(u16::MAX)) as u16;
            let last = [
                to16(largest(&r.final_counts, &bs)),
                to16(largest(&r.final_counts, &ws)),
            ];
            let mut counts = Vec::new();
            if let Some(s) = study.series.get(&r.run_id) {
                if r.sample_every == first.sample_every {
                    for k in 0..s.len() {
                        if s.ticks[k] % r.sample_every != 0 {
                            break;
                        }
                        let c = s.sample(k);
                        counts.push([to16(largest(c, &bs)), to16(largest(c, &ws))]);
                    }
                }
            }
            data_runs.push(Run {
                rho: r.informed,
                counts,
                last,
            });
            t90.push(r.first_tick_over_90.map(|t| t as f64 / 10.0));
        }
        let (_, scenario) = scenario_of
            .remove(&(number, variant.clone(), robots))
            .unwrap_or((0, None));
        let profile = study
            .cells
            .iter()
            .find(|c| c.key == first.cell)
            .map_or_else(String::new, |c| c.profile.clone());
        out.push(Condition {
            arena,
            variant,
            profile,
            robots,
            scenario,
            data: Data {
                robots,
                dt,
                runs: data_runs,
            },
            t90,
            duration: first.ticks as f64 / 10.0,
        });
    }
    if courses && !out.iter().any(|c| c.data.has_courses()) {
        return Err(no_data(
            path,
            "no arena I run has a stored time course (the series hold no samples): the time-course fit needs them; fit the final states only with --route final-states",
        ));
    }
    Ok(out)
}

/// What the simulation shows in one ρ_I cell of a condition.
#[derive(Clone, Debug, PartialEq)]
pub struct CellStats {
    /// ρ_I in thousandths.
    pub rho_milli: u32,
    /// Runs.
    pub runs: usize,
    /// Φ_b: first quartile, median, third quartile over the runs.
    pub q1: f64,
    /// Median of Φ_b.
    pub median: f64,
    /// Third quartile of Φ_b.
    pub q3: f64,
    /// Share of runs ending with Φ_b ≥ [`HIGH`].
    pub high: f64,
    /// Share of runs ending with Φ_b ≤ [`LOW`].
    pub low: f64,
    /// Share of runs ending with their largest aggregate (either colour)
    /// over 90 % of N.
    pub consensus: f64,
    /// Median of max(Φ_b, Φ_w).
    pub largest: f64,
    /// Median first time over 90 %, s (`None` when fewer than half the runs
    /// get there).
    pub t90: Option<f64>,
}

/// A run ends "near 1" when Φ_b ≥ this.
pub const HIGH: f64 = 2.0 / 3.0;
/// A run ends "near 0" when Φ_b ≤ this.
pub const LOW: f64 = 1.0 / 3.0;
/// A cell is bistable when at least this share of its runs ends near 0 and
/// at least this share near 1.
pub const BIMODAL_SHARE: f64 = 0.1;

impl CellStats {
    /// The simulation's bistability criterion (docs/ODE.md §12): final Φ_b
    /// is bimodal, at least [`BIMODAL_SHARE`] of the runs ending with
    /// Φ_b ≤ 1/3 and at least as many with Φ_b ≥ 2/3.
    pub fn bistable(&self) -> bool {
        self.low >= BIMODAL_SHARE && self.high >= BIMODAL_SHARE
    }
    /// ρ_I as a number.
    pub fn rho(&self) -> f64 {
        f64::from(self.rho_milli) / 1000.0
    }
}

/// The simulated statistics of each ρ_I cell of a condition, by ρ_I.
pub fn cell_stats(c: &Condition) -> Vec<CellStats> {
    let n = f64::from(c.robots);
    let mut by: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
    for (i, r) in c.data.runs.iter().enumerate() {
        by.entry(rho_milli(r.rho)).or_default().push(i);
    }
    by.into_iter()
        .map(|(m, idx)| {
            let pb: Vec<f64> = idx
                .iter()
                .map(|&i| f64::from(c.data.runs[i].last[0]) / n)
                .collect();
            let big: Vec<f64> = idx
                .iter()
                .map(|&i| {
                    let l = c.data.runs[i].last;
                    f64::from(l[0].max(l[1])) / n
                })
                .collect();
            let s = sorted(&pb);
            let k = idx.len() as f64;
            let share = |f: &dyn Fn(f64) -> bool| pb.iter().filter(|&&v| f(v)).count() as f64 / k;
            let cons = idx
                .iter()
                .filter(|&&i| {
                    let l = c.data.runs[i].last;
                    f64::from(l[0].max(l[1])) > 0.9 * n
                })
                .count() as f64
                / k;
            let mut times: Vec<f64> = idx
                .iter()
                .map(|&i| c.t90[i].unwrap_or(f64::INFINITY))
                .collect();
            times.sort_by(f64::total_cmp);
            let t90 = quantile_sorted(&times, 0.5).filter(|t| t.is_finite());
            CellStats {
                rho_milli: m,
                runs: idx.len(),
                q1: quantile_sorted(&s, 0.25).unwrap_or(f64::NAN),
                median: quantile_sorted(&s, 0.5).unwrap_or(f64::NAN),
                q3: quantile_sorted(&s, 0.75).unwrap_or(f64::NAN),
                high: share(&|v| v >= HIGH),
                low: share(&|v| v <= LOW),
                consensus: cons,
                largest: quantile_sorted(&sorted(&big), 0.5).unwrap_or(f64::NAN),
                t90,
            }
        })
        .collect()
}

/// The simulation's critical ρ_I, bracketed by the grid: the last bistable
/// cell below the first cell above which no cell is bistable, and that
/// next cell. `None` when no cell is bistable.
pub fn critical_bracket(stats: &[CellStats]) -> Option<(f64, Option<f64>)> {
    let last = stats.iter().rposition(CellStats::bistable)?;
    Some((stats[last].rho(), stats.get(last + 1).map(CellStats::rho)))
}

/// ρ_I of a cell as text.
pub fn rho_text(m: u32) -> String {
    fmt_rho(m)
}

/// A written file, for the summary.
pub fn written(files: &mut Vec<PathBuf>, path: PathBuf, text: &str) -> Result<(), ReportError> {
    if let Some(d) = path.parent() {
        roost_io::check_folder(d)?;
        std::fs::create_dir_all(d).map_err(|cause| ReportError::Io {
            path: d.to_path_buf(),
            cause,
        })?;
    }
    roost_io::write(&path, text)?;
    files.push(path);
    Ok(())
}

// ---------------------------------------------------------------------------
// Fits per condition

use roost_ode::bifurcation::{panel, Panel, PAPER_PANELS};
use roost_ode::fit::{fit_final_states, fit_time_courses, nearest, panel_distances, PanelDistance};
pub use roost_ode::fit::{Fit, Param, Route, Settings, Status};
use roost_ode::{Model, Params};

/// Which routes to take.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Routes {
    /// Time courses and final states.
    Both,
    /// Time courses only.
    TimeCourses,
    /// Final states only.
    FinalStates,
}

/// One route's fit of one condition, with what follows from it.
#[derive(Clone, Debug)]
pub struct RouteFit {
    /// The fit.
    pub fit: Fit,
    /// The bifurcation diagram at the fitted rates (certified).
    pub panel: Panel,
    /// Distances to the paper's six panels.
    pub distances: Vec<PanelDistance>,
    /// Index of the nearest panel by the (log μ, log γ) distance.
    pub nearest_log: usize,
    /// Index of the nearest panel by the diagram distance.
    pub nearest_diagram: usize,
}

impl RouteFit {
    fn new(fit: Fit, kind: roost_ode::ModelKind) -> Result<RouteFit, roost_ode::OdeError> {
        let m = Model::new(kind, fit.params)?;
        let panel = panel(&m, 0.0, 1.0)?;
        let distances = panel_distances(kind, &fit.params);
        Ok(RouteFit {
            nearest_log: nearest(&distances, |d| d.log_distance),
            nearest_diagram: nearest(&distances, |d| d.diagram_distance),
            fit,
            panel,
            distances,
        })
    }
}

/// The fits of one condition.
#[derive(Clone, Debug)]
pub struct ConditionFit {
    /// Time-course route, if taken.
    pub courses: Option<RouteFit>,
    /// Final-state route, if taken.
    pub finals: Option<RouteFit>,
}

impl ConditionFit {
    /// The route fits present, time courses first.
    pub fn routes(&self) -> impl Iterator<Item = &RouteFit> {
        self.courses.iter().chain(self.finals.iter())
    }
}

/// Fits each condition by the chosen routes. The final-state route holds ε
/// and σ at the time-course estimates when that route ran (it sees only
/// μ/ε), else at `set.start`.
pub fn fit_conditions(
    conds: &[Condition],
    routes: Routes,
    set: &Settings,
) -> Result<Vec<ConditionFit>, ReportError> {
    let ode = |c: &Condition| {
        let label = format!("fitting arena I, {}", c.label());
        move |cause| ReportError::Ode {
            context: label.clone(),
            cause,
        }
    };
    let mut out = Vec::new();
    for c in conds {
        let courses = if routes != Routes::FinalStates && c.data.has_courses() {
            let f = fit_time_courses(&c.data, set).map_err(ode(c))?;
            Some(RouteFit::new(f, set.kind).map_err(ode(c))?)
        } else {
            None
        };
        let finals = if routes != Routes::TimeCourses {
            let start = match &courses {
                Some(r) => Params {
                    eps: r.fit.params.eps,
                    sigma: r.fit.params.sigma,
                    mu: r.fit.params.mu,
                    gamma: r.fit.params.gamma,
                },
                None => set.start,
            };
            let s = Settings {
                start,
                ..set.clone()
            };
            let f = fit_final_states(&c.data, &s).map_err(ode(c))?;
            Some(RouteFit::new(f, set.kind).map_err(ode(c))?)
        } else {
            None
        };
        out.push(ConditionFit { courses, finals });
    }
    Ok(out)
}

fn with_ci(e: Option<&roost_ode::fit::Estimate>) -> String {
    let Some(e) = e else {
        return String::new();
    };
    match (e.status, e.lo, e.hi) {
        (Status::Fixed, ..) => format!("{} (held)", sig(e.value)),
        (Status::NotIdentifiable, Some(lo), Some(hi)) => {
            format!(
                "{} [{}, {}] not identifiable",
                sig(e.value),
                sig(lo),
                sig(hi)
            )
        }
        (Status::NotIdentifiable, ..) => format!("{} (not identifiable, held)", sig(e.value)),
        (Status::Fitted, Some(lo), Some(hi)) => {
            format!("{} [{}, {}]", sig(e.value), sig(lo), sig(hi))
        }
        (Status::Fitted, ..) => sig(e.value),
    }
}

/// Four significant digits.
pub fn sig(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
    if v.abs() >= 1e5 || v.abs() < 1e-4 {
        format!("{v:.3e}")
    } else {
        format!("{v:.digits$}")
    }
}

/// Folds of a panel as text: "0.7910 (0.048, 0.701); …" or "none".
pub fn folds_text(p: &Panel) -> String {
    if p.folds.is_empty() {
        return "none".into();
    }
    p.folds
        .iter()
        .map(|f| format!("{:.4} ({:.3}, {:.3})", f.rho, f.phi_b, f.phi_w))
        .collect::<Vec<_>>()
        .join("; ")
}

fn panel_name(i: usize) -> String {
    let (mu, gamma) = PAPER_PANELS[i];
    format!("({mu}, {gamma})")
}

/// The fit table: one row per condition and route.
pub fn fit_table(conds: &[Condition], fits: &[ConditionFit]) -> crate::Table {
    let mut t = crate::Table::new(
        "Amé model fitted to arena I (estimates with 95 % bootstrap intervals over runs)",
        &[
            "condition",
            "route",
            "mu (1/s)",
            "eps (1/s)",
            "gamma",
            "sigma",
            "RMSE",
            "folds: rho_I (Phi_b, Phi_w)",
            "nearest panel (log mu, log gamma)",
            "nearest panel (diagram)",
        ],
    );
    for (c, f) in conds.iter().zip(fits) {
        for r in f.routes() {
            let d = &r.distances;
            t.rows.push(vec![
                c.label(),
                r.fit.route.name().into(),
                with_ci(r.fit.estimate(Param::Mu)),
                with_ci(r.fit.estimate(Param::Eps)),
                with_ci(r.fit.estimate(Param::Gamma)),
                with_ci(r.fit.estimate(Param::Sigma)),
                format!("{:.4}", r.fit.rmse),
                folds_text(&r.panel),
                format!(
                    "{} at {:.2} decades",
                    panel_name(r.nearest_log),
                    d[r.nearest_log].log_distance
                ),
                format!(
                    "{} at {:.3}",
                    panel_name(r.nearest_diagram),
                    d[r.nearest_diagram].diagram_distance
                ),
            ]);
        }
    }
    t
}

// ---------------------------------------------------------------------------
// Models' predictions against the simulation

use roost_ode::bifurcation::panel_of;
use roost_ode::fit::stable_states;
use roost_ode::fsm::{derive, FsmModel, Options as FsmOptions, TwoPopulationFsm};
use roost_ode::integrate::{integrate, Tolerances};
use roost_ode::System;

/// What one model predicts for one condition, cell by cell.
#[derive(Clone, Debug)]
pub struct Prediction {
    /// "Amé, time courses", "Amé, final states", "FSM".
    pub name: String,
    /// Its certified bifurcation diagram over ρ_I ∈ [0, 1].
    pub panel: Panel,
    /// Critical ρ_I: the largest fold at which a white-dominated stable
    /// state (Φ_w > Φ_b) ends, if there is one.
    pub critical: Option<f64>,
    /// Largest aggregate of the stable state with the largest aggregate at
    /// ρ_I = 0 (the consensus share).
    pub consensus0: Option<f64>,
    /// Per simulated cell: whether the model has two stable states there.
    pub bistable: Vec<bool>,
    /// Whether the model is bistable at ρ_I = 0, 0.01, …, 1 (for figures).
    pub bistable_grid: Vec<bool>,
    /// Per simulated cell: the first time the largest aggregate exceeds
    /// 90 % of N, from an empty arena (from one robot on black at
    /// ρ_I = 0, where the empty arena is a symmetric state), s.
    pub t90: Vec<Option<f64>>,
}

/// The largest ρ_I at which a fold ends a white-dominated stable state: up
/// to there, the model's white state exists.
pub fn white_fold(panel: &Panel) -> Option<f64> {
    panel
        .folds
        .iter()
        .filter(|f| f.phi_w > f.phi_b)
        .map(|f| f.rho)
        .fold(None, |m: Option<f64>, r| Some(m.map_or(r, |v| v.max(r))))
}

fn predict<S: System>(
    s: &S,
    name: &str,
    panel: Panel,
    stats: &[CellStats],
    robots: u32,
    duration: f64,
) -> Prediction {
    let rhos: Vec<f64> = stats.iter().map(CellStats::rho).collect();
    let st = stable_states(s, &rhos);
    let critical = white_fold(&panel);
    let at0 = stable_states(s, &[0.0]);
    let consensus0 = at0[0]
        .iter()
        .map(|e| e[0].max(e[1]))
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |x| x.max(v))));
    let tol = Tolerances::default();
    let t90 = rhos
        .iter()
        .map(|&rho| {
            let start = if rho == 0.0 {
                roost_ode::fit::state2(1.0 / f64::from(robots), 0.0)
            } else {
                roost_ode::fit::state2(0.0, 0.0)
            };
            let tr = integrate(s, &start, rho, duration, &tol).ok()?;
            let mut prev: Option<(f64, f64)> = None;
            for (t, u) in tr.t.iter().zip(&tr.u) {
                let (b, w) = s.phi(u);
                let m = b.max(w);
                if m > 0.9 {
                    return Some(match prev {
                        Some((t0, m0)) if m > m0 => t0 + (t - t0) * (0.9 - m0) / (m - m0),
                        _ => *t,
                    });
                }
                prev = Some((*t, m));
            }
            None
        })
        .collect();
    Prediction {
        name: name.to_string(),
        panel,
        critical,
        consensus0,
        bistable: st.iter().map(|v| v.len() >= 2).collect(),
        bistable_grid: stable_states(s, &(0..=100).map(|i| i as f64 / 100.0).collect::<Vec<_>>())
            .iter()
            .map(|v| v.len() >= 2)
            .collect(),
        t90,
    }
}

/// The confrontation of one condition.
#[derive(Clone, Debug)]
pub struct Confrontation {
    /// The simulated cells.
    pub stats: Vec<CellStats>,
    /// The FSM model, when the condition's scenario is known.
    pub fsm: Option<FsmModel>,
    /// Predictions: fitted Amé model(s), then the FSM model.
    pub predictions: Vec<Prediction>,
}

/// The FSM model of each condition (from its stored scenario).
pub fn fsm_models(
    conds: &[Condition],
    opts: &FsmOptions,
) -> Result<Vec<Option<FsmModel>>, ReportError> {
    conds
        .iter()
        .map(|c| match &c.scenario {
            Some(s) => derive(s, opts).map(Some).map_err(|cause| ReportError::Ode {
                context: format!("deriving the FSM model of arena I, {}", c.label()),
                cause,
            }),
            None => Ok(None),
        })
        .collect()
}

/// The FSM model's diagram, labelled.
pub fn fsm_panel(c: &Condition, m: &FsmModel) -> Result<Panel, ReportError> {
    fsm_panel_of(c, m, false)
}

/// [`fsm_panel`], or with `two_population` that of the FSM model on the
/// two-population variant (white recruits only the free non-informed
/// robots: [`TwoPopulationFsm`]).
pub fn fsm_panel_of(
    c: &Condition,
    m: &FsmModel,
    two_population: bool,
) -> Result<Panel, ReportError> {
    let d = &m.derivation;
    let label = format!(
        "FSM{}, {}: nu = {:.2e}/s, pJ(0) = {:.2}",
        if two_population {
            ", two-population"
        } else {
            ""
        },
        c.label(),
        d.encounter_rate,
        d.join[0]
    );
    let p = Params {
        mu: m.nu * d.join[0],
        eps: d.leave[0],
        gamma: 0.0,
        sigma: 1.0,
    };
    let panel = if two_population {
        panel_of(
            &TwoPopulationFsm(m),
            "fsm-two-population",
            p,
            Some(label),
            0.0,
            1.0,
        )
    } else {
        panel_of(m, "fsm", p, Some(label), 0.0, 1.0)
    };
    panel.map_err(|cause| ReportError::Ode {
        context: format!("the FSM model's diagram, {}", c.label()),
        cause,
    })
}

/// Confronts the fits and the FSM model of every condition with its runs.
pub fn confront(
    conds: &[Condition],
    fits: &[ConditionFit],
    fsm: &[Option<FsmModel>],
    kind: roost_ode::ModelKind,
) -> Result<Vec<Confrontation>, ReportError> {
    let mut out = Vec::new();
    for ((c, f), m) in conds.iter().zip(fits).zip(fsm) {
        let stats = cell_stats(c);
        let mut predictions = Vec::new();
        for r in f.routes() {
            let model = Model::new(kind, r.fit.params).map_err(|cause| ReportError::Ode {
                context: c.label(),
                cause,
            })?;
            let mut panel = r.panel.clone();
            panel.label = Some(format!(
                "Amé ({}), {}: mu = {}, eps = {}, gamma = {}",
                r.fit.route.name(),
                c.label(),
                sig(r.fit.params.mu),
                sig(r.fit.params.eps),
                sig(r.fit.params.gamma)
            ));
            let name = format!("Amé, {}", r.fit.route.name().replace('-', " "));
            predictions.push(predict(&model, &name, panel, &stats, c.robots, c.duration));
        }
        if let Some(m) = m {
            let panel = fsm_panel(c, m)?;
            predictions.push(predict(m, "FSM", panel, &stats, c.robots, c.duration));
        }
        out.push(Confrontation {
            stats,
            fsm: m.clone(),
            predictions,
        });
    }
    Ok(out)
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("none".into(), |x| format!("{x:.digits$}"))
}

/// The simulation's critical ρ_I bracket as text.
pub fn bracket_text(stats: &[CellStats]) -> String {
    match critical_bracket(stats) {
        None => "no bistable cell".into(),
        Some((lo, Some(hi))) => format!("({lo}, {hi}]"),
        Some((lo, None)) => format!("> {lo}"),
    }
}

/// Summary errors of one prediction.
#[derive(Clone, Debug, PartialEq)]
pub struct Errors {
    /// |critical ρ_I − the middle of the simulation's bracket|; `None`
    /// when either has none.
    pub critical: Option<f64>,
    /// Whether the model's critical ρ_I lies in the simulation's bracket
    /// (or both have none).
    pub critical_in_bracket: bool,
    /// |model − simulated median| of the consensus share at ρ_I = 0.
    pub consensus0: Option<f64>,
    /// Median over cells where both reach 90 % of |log10(t_model / t_sim)|.
    pub t90_log10: Option<f64>,
    /// Cells where exactly one of model and simulation reaches 90 %.
    pub t90_mismatch: usize,
    /// Cells where the model's and the simulation's bistability differ.
    pub bistability_mismatch: usize,
}

/// The errors of `p` against the simulated `stats`.
pub fn errors(stats: &[CellStats], p: &Prediction) -> Errors {
    let br = critical_bracket(stats);
    let mid = br.map(|(lo, hi)| hi.map_or(lo, |h| 0.5 * (lo + h)));
    let critical = match (p.critical, mid) {
        (Some(a), Some(b)) => Some((a - b).abs()),
        _ => None,
    };
    let critical_in_bracket = match (p.critical, br) {
        (None, None) => true,
        (Some(a), Some((lo, hi))) => a >= lo && hi.is_none_or(|h| a <= h),
        _ => false,
    };
    let consensus0 = stats
        .first()
        .filter(|s| s.rho_milli == 0)
        .and_then(|s| p.consensus0.map(|m| (m - s.largest).abs()));
    let mut logs: Vec<f64> = Vec::new();
    let mut mismatch = 0;
    for (s, t) in stats.iter().zip(&p.t90) {
        match (s.t90, t) {
            (Some(a), Some(b)) => logs.push((b / a).log10().abs()),
            (None, None) => {}
            _ => mismatch += 1,
        }
    }
    logs.sort_by(f64::total_cmp);
    Errors {
        critical,
        critical_in_bracket,
        consensus0,
        t90_log10: quantile_sorted(&logs, 0.5),
        t90_mismatch: mismatch,
        bistability_mismatch: stats
            .iter()
            .zip(&p.bistable)
            .filter(|(s, b)| s.bistable() != **b)
            .count(),
    }
}

/// Per cell: the simulation and every model side by side.
pub fn cells_table(conds: &[Condition], conf: &[Confrontation]) -> crate::Table {
    let mut cols: Vec<String> = [
        "condition",
        "rho_I",
        "runs",
        "Phi_b median [Q1, Q3]",
        "runs Phi_b <= 1/3 / >= 2/3",
        "bistable (sim)",
        "t90 median (s)",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let names: Vec<String> = conf
        .iter()
        .flat_map(|c| c.predictions.iter().map(|p| p.name.clone()))
        .fold(Vec::new(), |mut v, n| {
            if !v.contains(&n) {
                v.push(n);
            }
            v
        });
    for n in &names {
        cols.push(format!("{n}: bistable"));
        cols.push(format!("{n}: t90 (s)"));
    }
    let mut t = crate::Table {
        title: "Simulation against the models, per cell of arena I".into(),
        columns: cols,
        rows: Vec::new(),
    };
    for (c, k) in conds.iter().zip(conf) {
        for (i, s) in k.stats.iter().enumerate() {
            let mut row = vec![
                c.label(),
                rho_text(s.rho_milli),
                s.runs.to_string(),
                format!("{:.2} [{:.2}, {:.2}]", s.median, s.q1, s.q3),
                format!("{:.0} % / {:.0} %", 100.0 * s.low, 100.0 * s.high),
                if s.bistable() { "yes" } else { "no" }.into(),
                opt(s.t90, 0),
            ];
            for n in &names {
                match k.predictions.iter().find(|p| &p.name == n) {
                    Some(p) => {
                        row.push(if p.bistable[i] { "yes" } else { "no" }.into());
                        row.push(opt(p.t90[i], 0));
                    }
                    None => {
                        row.push(String::new());
                        row.push(String::new());
                    }
                }
            }
            t.rows.push(row);
        }
    }
    t
}

/// Per condition and model: the three predictions and their errors.
pub fn summary_table(conds: &[Condition], conf: &[Confrontation]) -> crate::Table {
    let mut t = crate::Table::new(
        "How well each model predicts the simulation (arena I)",
        &[
            "condition",
            "model",
            "critical rho_I: model / simulation",
            "critical error",
            "consensus share at rho_I = 0: model / simulation",
            "t90: median |log10(model / sim)|",
            "t90 cells reached by one only",
            "cells with other bistability",
        ],
    );
    for (c, k) in conds.iter().zip(conf) {
        let sim0 = k.stats.first().filter(|s| s.rho_milli == 0);
        for p in &k.predictions {
            let e = errors(&k.stats, p);
            t.rows.push(vec![
                c.label(),
                p.name.clone(),
                format!("{} / {}", opt(p.critical, 3), bracket_text(&k.stats)),
                match e.critical {
                    Some(v) => format!(
                        "{v:.3}{}",
                        if e.critical_in_bracket {
                            " (in bracket)"
                        } else {
                            ""
                        }
                    ),
                    None if e.critical_in_bracket => "both none".into(),
                    None => "one has none".into(),
                },
                format!(
                    "{} / {}",
                    opt(p.consensus0, 3),
                    opt(sim0.map(|s| s.largest), 3)
                ),
                e.t90_log10.map_or("n/a".into(), |v| {
                    format!("{v:.2} (factor {:.1})", 10f64.powf(v))
                }),
                e.t90_mismatch.to_string(),
                e.bistability_mismatch.to_string(),
            ]);
        }
    }
    t
}

/// CSV of the comparison figure: per condition and cell, the simulation;
/// per condition and model, every branch point.
pub fn compare_csv(conds: &[Condition], conf: &[Confrontation]) -> String {
    let mut s = String::from("condition,source,rho,phi_b,phi_w,q1,q3,stability,bistable\n");
    for (c, k) in conds.iter().zip(conf) {
        for st in &k.stats {
            s.push_str(&format!(
                "{},simulation,{},{},,{},{},,{}\n",
                c.label(),
                st.rho(),
                st.median,
                st.q1,
                st.q3,
                st.bistable()
            ));
        }
        for p in &k.predictions {
            for b in &p.panel.branches {
                for q in b {
                    s.push_str(&format!(
                        "{},{},{},{},{},,,{},\n",
                        c.label(),
                        p.name,
                        q.rho,
                        q.phi_b,
                        q.phi_w,
                        match q.stability {
                            roost_ode::equilibria::Stability::Stable => "stable",
                            roost_ode::equilibria::Stability::Unstable => "unstable",
                        }
                    ));
                }
            }
        }
    }
    s
}

// ---------------------------------------------------------------------------
// Figures

use roost_plot::plotters::coord::Shift;
use roost_plot::plotters::prelude::*;

use crate::figures::{both, err, font, DrawResult, GREY};

/// Colours of the models (Okabe–Ito): Amé time courses, Amé final states, FSM.
fn model_colour(name: &str) -> RGBColor {
    if name.contains("time") {
        RGBColor(0, 114, 178)
    } else if name.contains("final") {
        RGBColor(0, 158, 115)
    } else {
        RGBColor(213, 94, 0)
    }
}

/// Branch runs of equal stability (shared end points).
fn runs_of(points: &[roost_ode::bifurcation::BranchPoint]) -> Vec<(bool, Vec<(f64, f64)>)> {
    let mut out: Vec<(bool, Vec<(f64, f64)>)> = Vec::new();
    for p in points {
        let st = p.stability == roost_ode::equilibria::Stability::Stable;
        let xy = (p.rho, p.phi_b);
        match out.last_mut() {
            Some((s, v)) if *s == st => v.push(xy),
            Some((_, v)) => {
                let last = *v.last().unwrap_or(&xy);
                out.push((st, vec![last, xy]));
            }
            None => out.push((st, vec![xy])),
        }
    }
    out
}

/// Height of the key under [`compare_figure`]'s panels, px: a row for the
/// simulation's marks and one per model.
fn legend_strip_height(models: usize) -> u32 {
    36 + 26 * models as u32
}

/// The key of [`compare_figure`]: the simulation's marks on the first row,
/// each model's branches and bistable bar on the second.
fn legend_strip<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, models: &[&str]) -> DrawResult {
    let text = |a: &DrawingArea<DB, Shift>, s: &str, x: i32, y: i32| {
        a.draw(&Text::new(s.to_string(), (x, y - 7), font(14)))
            .map_err(err)
    };
    // First row: the simulation.
    let y = 22;
    let mut x = 20;
    area.draw(&Rectangle::new(
        [(x, y - 5), (x + 10, y + 5)],
        BLACK.filled(),
    ))
    .map_err(err)?;
    area.draw(&PathElement::new(
        vec![(x + 5, y - 11), (x + 5, y + 11)],
        BLACK.stroke_width(2),
    ))
    .map_err(err)?;
    text(
        area,
        "simulation: median and Q1–Q3 of Φ_b per ρ_I",
        x + 18,
        y,
    )?;
    x += 390;
    area.draw(&Circle::new((x + 5, y), 3, GREY.filled()))
        .map_err(err)?;
    text(area, "one run (jittered in ρ_I)", x + 16, y)?;
    x += 230;
    area.draw(&Rectangle::new(
        [(x, y - 8), (x + 16, y + 8)],
        RGBColor(255, 236, 160).filled(),
    ))
    .map_err(err)?;
    text(area, "band: a bistable cell of the simulation", x + 24, y)?;
    // A row per model.
    for (k, m) in models.iter().enumerate() {
        let (x, y) = (20, 50 + 26 * k as i32);
        let colour = model_colour(m);
        area.draw(&PathElement::new(
            vec![(x, y - 6), (x + 22, y - 6)],
            colour.stroke_width(2),
        ))
        .map_err(err)?;
        area.draw(&PathElement::new(
            vec![(x, y + 2), (x + 6, y + 2)],
            colour.stroke_width(2),
        ))
        .map_err(err)?;
        area.draw(&PathElement::new(
            vec![(x + 10, y + 2), (x + 16, y + 2)],
            colour.stroke_width(2),
        ))
        .map_err(err)?;
        area.draw(&Rectangle::new(
            [(x + 26, y - 6), (x + 40, y + 4)],
            colour.filled(),
        ))
        .map_err(err)?;
        let label = format!(
            "{m}: stable branch (solid), unstable (dashed); its bar below the axis marks where it is bistable"
        );
        text(area, &label, x + 48, y)?;
    }
    Ok(())
}

/// Φ_b against ρ_I: the runs, their median and quartiles, the bistable
/// cells, and every model's stable (solid) and unstable (dashed) branches,
/// with the ranges where each model is bistable as bars below the axis.
/// One panel per condition; the key to every mark, band and bar is a strip
/// under the panels, so that it covers no data.
pub fn compare_figure(
    title: &str,
    conds: &[&Condition],
    conf: &[&Confrontation],
    stem: &Path,
) -> Result<[PathBuf; 2], ReportError> {
    fn draw<DB: DrawingBackend>(
        root: &DrawingArea<DB, Shift>,
        title: &str,
        conds: &[&Condition],
        conf: &[&Confrontation],
    ) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, font(22)).map_err(err)?;
        let models: Vec<&str> = conf
            .first()
            .map(|k| k.predictions.iter().map(|p| p.name.as_str()).collect())
            .unwrap_or_default();
        let (_, h) = root.dim_in_pixel();
        let (panels, strip) =
            root.split_vertically(h.saturating_sub(legend_strip_height(models.len())));
        legend_strip(&strip, &models)?;
        let n = conds.len().max(1);
        for ((area, c), k) in panels.split_evenly((1, n)).iter().zip(conds).zip(conf) {
            let bars = k.predictions.len() as f64;
            let y0 = -0.05 - 0.05 * bars;
            let mut chart = ChartBuilder::on(area)
                .caption(c.label(), font(18))
                .margin(10)
                .x_label_area_size(45)
                .y_label_area_size(55)
                .build_cartesian_2d(-0.05f64..1.05f64, y0..1.03f64)
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(11)
                .x_label_formatter(&|x| format!("{x:.1}"))
                .y_label_formatter(&|y| {
                    if *y < -1e-9 {
                        String::new()
                    } else {
                        format!("{y:.1}")
                    }
                })
                .x_desc("ρ_I")
                .y_desc("Φ_b at the end of the runs")
                .light_line_style(WHITE)
                .label_style(font(14))
                .axis_desc_style(font(15))
                .draw()
                .map_err(err)?;
            // Bistable cells of the simulation.
            for s in k.stats.iter().filter(|s| s.bistable()) {
                let x = s.rho();
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x - 0.04, 0.0), (x + 0.04, 1.03)],
                        RGBColor(255, 236, 160).filled(),
                    )))
                    .map_err(err)?;
            }
            // Every run, jittered.
            let nf = f64::from(c.robots);
            let mut g = roost_ode::fit::SplitMix(7);
            let dots: Vec<(f64, f64)> = c
                .data
                .runs
                .iter()
                .map(|r| (r.rho + 0.03 * (g.unit() - 0.5), f64::from(r.last[0]) / nf))
                .collect();
            chart
                .draw_series(dots.iter().map(|&p| Circle::new(p, 2, GREY.filled())))
                .map_err(err)?;
            for p in &k.predictions {
                let colour = model_colour(&p.name);
                for b in &p.panel.branches {
                    for (stable, pts) in runs_of(b) {
                        if stable {
                            chart
                                .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                                .map_err(err)?;
                        } else {
                            chart
                                .draw_series(DashedLineSeries::new(
                                    pts,
                                    5,
                                    4,
                                    colour.stroke_width(2),
                                ))
                                .map_err(err)?;
                        }
                    }
                }
            }
            // Medians with quartiles.
            for s in &k.stats {
                let x = s.rho();
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(x, s.q1), (x, s.q3)],
                        BLACK.stroke_width(2),
                    )))
                    .map_err(err)?;
            }
            chart
                .draw_series(k.stats.iter().map(|s| {
                    Rectangle::new(
                        [
                            (s.rho() - 0.012, s.median - 0.012),
                            (s.rho() + 0.012, s.median + 0.012),
                        ],
                        BLACK.filled(),
                    )
                }))
                .map_err(err)?;
            // Where each model is bistable.
            for (j, p) in k.predictions.iter().enumerate() {
                let colour = model_colour(&p.name);
                let y = -0.05 - 0.05 * j as f64 - 0.02;
                for (i, &b) in p.bistable_grid.iter().enumerate() {
                    if b {
                        let x = i as f64 / 100.0;
                        chart
                            .draw_series(std::iter::once(Rectangle::new(
                                [(x - 0.005, y - 0.012), (x + 0.005, y + 0.012)],
                                colour.filled(),
                            )))
                            .map_err(err)?;
                    }
                }
            }
        }
        Ok(())
    }
    let models = conf.first().map_or(0, |k| k.predictions.len());
    let size = (
        560 * conds.len().max(1) as u32,
        560 + legend_strip_height(models),
    );
    both(
        stem,
        size,
        |r| draw(r, title, conds, conf),
        |r| draw(r, title, conds, conf),
    )
}

/// Median time courses of one condition by ρ_I cell, split by the colour
/// that ends with the larger aggregate, with a model's courses from one
/// robot on black and from one on white.
pub struct CourseCell {
    /// ρ_I.
    pub rho: f64,
    /// Times, s.
    pub t: Vec<f64>,
    /// Runs ending black-dominated: their count, and Φ_b's Q1, median, Q3.
    pub black: (usize, Vec<[f64; 3]>),
    /// Runs ending white-dominated: their count, and Φ_w's Q1, median, Q3.
    pub white: (usize, Vec<[f64; 3]>),
    /// The model from (1/N, 0): (t, Φ_b).
    pub model_black: Vec<(f64, f64)>,
    /// The model from (0, 1/N): (t, Φ_w).
    pub model_white: Vec<(f64, f64)>,
}

/// The cells of the time-course figure of `c` under the model `s`.
pub fn course_cells<S: System>(c: &Condition, s: &S) -> Vec<CourseCell> {
    let n = f64::from(c.robots);
    let (rhos, strata) = c.data.strata();
    let tol = Tolerances::default();
    rhos.iter()
        .enumerate()
        .map(|(k, &rho)| {
            let idx: Vec<usize> = (0..c.data.runs.len()).filter(|&i| strata[i] == k).collect();
            let len = idx
                .iter()
                .map(|&i| c.data.runs[i].counts.len())
                .filter(|&l| l > 0)
                .min()
                .unwrap_or(0);
            let t: Vec<f64> = (1..=len).map(|j| j as f64 * c.data.dt).collect();
            let group = |white: bool| {
                let members: Vec<usize> = idx
                    .iter()
                    .copied()
                    .filter(|&i| {
                        let r = &c.data.runs[i];
                        r.counts.len() >= len && len > 0 && ((r.last[1] > r.last[0]) == white)
                    })
                    .collect();
                let col = usize::from(white);
                let q: Vec<[f64; 3]> = (0..len)
                    .map(|j| {
                        let mut v: Vec<f64> = members
                            .iter()
                            .map(|&i| f64::from(c.data.runs[i].counts[j][col]) / n)
                            .collect();
                        v.sort_by(f64::total_cmp);
                        [
                            quantile_sorted(&v, 0.25).unwrap_or(f64::NAN),
                            quantile_sorted(&v, 0.5).unwrap_or(f64::NAN),
                            quantile_sorted(&v, 0.75).unwrap_or(f64::NAN),
                        ]
                    })
                    .collect();
                (members.len(), q)
            };
            let t_end = c.duration.max(c.data.dt);
            let model = |b: f64, w: f64, col: usize| -> Vec<(f64, f64)> {
                let Ok(tr) = integrate(s, &roost_ode::fit::state2(b, w), rho, t_end, &tol) else {
                    return Vec::new();
                };
                tr.t.iter()
                    .zip(&tr.u)
                    .map(|(&t, u)| {
                        let (pb, pw) = s.phi(u);
                        (t, if col == 0 { pb } else { pw })
                    })
                    .collect()
            };
            CourseCell {
                rho,
                t,
                black: group(false),
                white: group(true),
                model_black: model(1.0 / n, 0.0, 0),
                model_white: model(0.0, 1.0 / n, 1),
            }
        })
        .collect()
}

/// CSV of [`course_cells`].
pub fn courses_csv(c: &Condition, cells: &[CourseCell]) -> String {
    let mut s = String::from(
        "condition,rho,t_s,black_runs,phi_b_q1,phi_b_median,phi_b_q3,white_runs,phi_w_q1,phi_w_median,phi_w_q3\n",
    );
    for cell in cells {
        for (j, t) in cell.t.iter().enumerate() {
            let b = cell.black.1.get(j).copied().unwrap_or([f64::NAN; 3]);
            let w = cell.white.1.get(j).copied().unwrap_or([f64::NAN; 3]);
            s.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{}\n",
                c.label(),
                cell.rho,
                t,
                cell.black.0,
                b[0],
                b[1],
                b[2],
                cell.white.0,
                w[0],
                w[1],
                w[2]
            ));
        }
    }
    s.push_str("\ncondition,rho,model_start,t_s,phi\n");
    for cell in cells {
        for (name, pts) in [
            ("one robot on black: phi_b", &cell.model_black),
            ("one robot on white: phi_w", &cell.model_white),
        ] {
            for (t, v) in pts.iter() {
                s.push_str(&format!("{},{},{name},{t},{v}\n", c.label(), cell.rho));
            }
        }
    }
    s
}

/// The fitted curves over the data: one panel per ρ_I cell.
pub fn courses_figure(
    title: &str,
    cells: &[CourseCell],
    stem: &Path,
) -> Result<[PathBuf; 2], ReportError> {
    fn draw<DB: DrawingBackend>(
        root: &DrawingArea<DB, Shift>,
        title: &str,
        cells: &[CourseCell],
    ) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, font(22)).map_err(err)?;
        let cols = 4;
        let rows = cells.len().div_ceil(cols).max(1);
        for (area, cell) in root.split_evenly((rows, cols)).iter().zip(cells) {
            let t_end = cell
                .t
                .last()
                .copied()
                .or_else(|| cell.model_black.last().map(|p| p.0))
                .unwrap_or(1.0)
                .max(1.0);
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!(
                        "ρ_I = {} (runs: {} black, {} white)",
                        fmt_rho(rho_milli(cell.rho)),
                        cell.black.0,
                        cell.white.0
                    ),
                    font(14),
                )
                .margin(6)
                .x_label_area_size(30)
                .y_label_area_size(36)
                .build_cartesian_2d(0f64..t_end, 0f64..1.02f64)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_labels(4)
                .y_labels(6)
                .x_label_formatter(&|x| format!("{x:.0}"))
                .light_line_style(WHITE)
                .label_style(font(11))
                .draw()
                .map_err(err)?;
            for (grp, colour) in [(&cell.black, BLACK), (&cell.white, GREY)] {
                if grp.0 == 0 {
                    continue;
                }
                let band: Vec<(f64, f64)> = cell
                    .t
                    .iter()
                    .zip(&grp.1)
                    .map(|(&t, q)| (t, q[2]))
                    .chain(cell.t.iter().zip(&grp.1).rev().map(|(&t, q)| (t, q[0])))
                    .collect();
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        band,
                        colour.mix(0.2).filled(),
                    )))
                    .map_err(err)?;
                chart
                    .draw_series(LineSeries::new(
                        cell.t.iter().zip(&grp.1).map(|(&t, q)| (t, q[1])),
                        colour.stroke_width(2),
                    ))
                    .map_err(err)?;
            }
            let blue = RGBColor(0, 114, 178);
            chart
                .draw_series(DashedLineSeries::new(
                    cell.model_black.iter().copied(),
                    6,
                    4,
                    blue.stroke_width(2),
                ))
                .map_err(err)?;
            chart
                .draw_series(DashedLineSeries::new(
                    cell.model_white.iter().copied(),
                    2,
                    3,
                    blue.stroke_width(2),
                ))
                .map_err(err)?;
        }
        Ok(())
    }
    let rows = cells.len().div_ceil(4).max(1) as u32;
    both(
        stem,
        (1400, 300 * rows + 60),
        |r| draw(r, title, cells),
        |r| draw(r, title, cells),
    )
}

// ---------------------------------------------------------------------------
// Outputs of `roost ode fit`, `roost ode compare` and the report's page

/// A figure written by the analysis, with its data.
#[derive(Clone, Debug)]
pub struct SectionFigure {
    /// Heading.
    pub title: String,
    /// What it shows.
    pub caption: String,
    /// SVG file.
    pub svg: PathBuf,
    /// PNG file.
    pub png: PathBuf,
    /// CSV of the data, if any.
    pub csv: Option<PathBuf>,
}

/// The report's page on the ODE models against simulation (arena I):
/// figures and tables already written, to be copied into the report.
#[derive(Clone, Debug, Default)]
pub struct ConfrontSection {
    /// Paragraphs before the figures.
    pub notes: Vec<String>,
    /// Figures in order.
    pub figures: Vec<SectionFigure>,
    /// Tables in order (each also written as CSV by the report).
    pub tables: Vec<crate::Table>,
}

/// The model variant a fit names.
pub fn kind_of(name: &str) -> roost_ode::ModelKind {
    if name == roost_ode::ModelKind::TwoPopulation.name() {
        roost_ode::ModelKind::TwoPopulation
    } else {
        roost_ode::ModelKind::Paper
    }
}

/// The variants of `conds`, in order, with the indices of their conditions.
pub fn variants(conds: &[Condition]) -> Vec<(String, Vec<usize>)> {
    let mut v: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, c) in conds.iter().enumerate() {
        let key = if c.variant.is_empty() {
            c.profile.clone()
        } else {
            c.variant.clone()
        };
        match v.iter_mut().find(|(k, _)| *k == key) {
            Some(e) => e.1.push(i),
            None => v.push((key, vec![i])),
        }
    }
    v
}

fn stem_of(dir: &Path, name: &str) -> PathBuf {
    dir.join(crate::file_tag(name))
}

/// The time-course figure of every condition under `model_of(i)`, and its CSV.
pub fn course_figures<S: System>(
    dir: &Path,
    prefix: &str,
    conds: &[Condition],
    models: &[(usize, S, String)],
) -> Result<Vec<SectionFigure>, ReportError> {
    let mut out = Vec::new();
    for (i, m, what) in models {
        let c = &conds[*i];
        if !c.data.has_courses() {
            continue;
        }
        let cells = course_cells(c, m);
        let stem = stem_of(dir, &format!("{prefix}-{}", c.tag()));
        let mut csv = stem.as_os_str().to_owned();
        csv.push(".csv");
        let csv = PathBuf::from(csv);
        let mut files = Vec::new();
        written(&mut files, csv.clone(), &courses_csv(c, &cells))?;
        let title = format!("Arena I, {}: time courses and {what}", c.label());
        let [svg, png] = courses_figure(&title, &cells, &stem)?;
        out.push(SectionFigure {
            title,
            caption: format!(
                "Per ρ_I cell: the runs that end with the larger aggregate on black (Φ_b, black) and on white (Φ_w, grey), median with Q1–Q3 band, every {} s; blue: {what} from one robot on black (Φ_b, long dashes) and from one robot on white (Φ_w, short dashes).",
                c.data.dt
            ),
            svg,
            png,
            csv: Some(csv),
        });
    }
    Ok(out)
}

/// The bifurcation diagrams of `panels` in one figure (three per row).
pub fn diagrams_figure(
    dir: &Path,
    name: &str,
    panels: &[Panel],
) -> Result<SectionFigure, ReportError> {
    let stem = stem_of(dir, name);
    let with = |ext: &str| {
        let mut p = stem.as_os_str().to_owned();
        p.push(ext);
        PathBuf::from(p)
    };
    let (svg, png) = (with(".svg"), with(".png"));
    roost_ode::plot::bifurcation_figure(panels, &svg, &png).map_err(|cause| ReportError::Ode {
        context: format!("drawing {}", svg.display()),
        cause,
    })?;
    Ok(SectionFigure {
        title: String::new(),
        caption: "Φ_b against ρ_I: stable branches solid (blue), unstable dashed (red), saddle-node points (folds) marked.".into(),
        svg,
        png,
        csv: None,
    })
}

/// Everything `roost ode compare` and the report's page show, written to
/// `dir`: per variant the comparison figure and its CSV, the fitted time
/// courses and the diagrams; the summary and per-cell tables.
pub fn compare_outputs(
    dir: &Path,
    conds: &[Condition],
    fits: &[ConditionFit],
    conf: &[Confrontation],
) -> Result<ConfrontSection, ReportError> {
    roost_io::check_folder(dir)?;
    std::fs::create_dir_all(dir).map_err(|cause| ReportError::Io {
        path: dir.to_path_buf(),
        cause,
    })?;
    let mut sec = ConfrontSection::default();
    let mut files = Vec::new();
    sec.notes.push(format!(
        "The Amé model is fitted to each condition by its time courses (conditional least squares: the ODE, integrated from every sampled state, predicts the next sample) and by its final states (against the nearest stable equilibrium); 95 % intervals are percentiles of a bootstrap over runs within each ρ_I cell. The FSM model's rates are derived from the controller and the geometry, nothing fitted (docs/ODE.md §10–§12). A cell counts as bistable in simulation when at least {:.0} % of its runs end with Φ_b ≤ 1/3 and at least as many with Φ_b ≥ 2/3; a model is bistable where it has two stable equilibria.",
        100.0 * BIMODAL_SHARE
    ));
    for (name, idx) in variants(conds) {
        let cs: Vec<&Condition> = idx.iter().map(|&i| &conds[i]).collect();
        let ks: Vec<&Confrontation> = idx.iter().map(|&i| &conf[i]).collect();
        let stem = stem_of(dir, &format!("compare-{name}"));
        let mut csv = stem.as_os_str().to_owned();
        csv.push(".csv");
        let csv = PathBuf::from(csv);
        let sub: Vec<Condition> = cs.iter().map(|c| (*c).clone()).collect();
        let subk: Vec<Confrontation> = ks.iter().map(|k| (*k).clone()).collect();
        written(&mut files, csv.clone(), &compare_csv(&sub, &subk))?;
        let title = format!("Arena I, {name}: simulated Φ_b against the models' branches");
        let [svg, png] = compare_figure(&title, &cs, &ks, &stem)?;
        sec.figures.push(SectionFigure {
            title,
            caption: "Dots: every run's final Φ_b (jittered); black squares and bars: median and Q1–Q3 per cell; yellow bands: cells bistable in simulation. Lines: each model's stable (solid) and unstable (dashed) branches; bars below the axis: where each model is bistable (Amé time courses blue, Amé final states green, FSM vermilion).".into(),
            svg,
            png,
            csv: Some(csv),
        });
        // Fitted time courses (time-course route) per condition.
        let models: Vec<(usize, Model, String)> = idx
            .iter()
            .filter_map(|&i| {
                fits[i].courses.as_ref().and_then(|r| {
                    Model::new(kind_of(r.fit.model), r.fit.params)
                        .ok()
                        .map(|m| (i, m, "the Amé model fitted to them".to_string()))
                })
            })
            .collect();
        sec.figures
            .extend(course_figures(dir, "fit-courses", conds, &models)?);
        let fsm: Vec<(usize, FsmModel, String)> = idx
            .iter()
            .filter_map(|&i| {
                conf[i]
                    .fsm
                    .clone()
                    .map(|m| (i, m, "the FSM model".to_string()))
            })
            .collect();
        sec.figures
            .extend(course_figures(dir, "fsm-courses", conds, &fsm)?);
        let panels: Vec<Panel> = idx
            .iter()
            .flat_map(|&i| conf[i].predictions.iter().map(|p| p.panel.clone()))
            .collect();
        let mut f = diagrams_figure(dir, &format!("diagrams-{name}"), &panels)?;
        f.title = format!("Arena I, {name}: bifurcation diagrams of the fitted and the FSM models");
        sec.figures.push(f);
    }
    sec.tables.push(fit_table(conds, fits));
    sec.tables.push(summary_table(conds, conf));
    sec.tables.push(fsm_table(conds, conf));
    sec.tables.push(cells_table(conds, conf));
    Ok(sec)
}

/// The derived rates of the FSM model per condition.
pub fn fsm_table(conds: &[Condition], conf: &[Confrontation]) -> crate::Table {
    let mut t = crate::Table::new(
        "FSM model: rates derived from the controller and the geometry",
        &[
            "condition",
            "regime",
            "nu: entries/s per site",
            "forward share",
            "visit (s)",
            "draws per visit",
            "p_J(0)",
            "p_J(N/2)",
            "walk-in T_w (s)",
            "leave rate l(1) (1/s)",
            "l(N/2) (1/s)",
            "n mean / min at N/2",
            "folds: rho_I (Phi_b, Phi_w)",
        ],
    );
    for (c, k) in conds.iter().zip(conf) {
        let Some(m) = &k.fsm else {
            continue;
        };
        let d = &m.derivation;
        let half =
            d.ks.iter()
                .position(|&q| q >= c.robots / 2)
                .unwrap_or(d.ks.len() - 1);
        let folds = k
            .predictions
            .iter()
            .find(|p| p.name == "FSM")
            .map_or(String::new(), |p| folds_text(&p.panel));
        t.rows.push(vec![
            c.label(),
            format!("{:?}", d.regime).to_lowercase(),
            format!("{:.3e}", d.encounter_rate),
            format!("{:.3}", d.forward_share),
            format!("{:.1}", d.visit_time),
            format!("{:.1}", d.draws_per_visit),
            format!("{:.3}", d.join[0]),
            format!("{:.3}", d.join[half]),
            format!("{:.1}", d.walk_in),
            format!("{:.3e}", d.leave.get(1).copied().unwrap_or(f64::NAN)),
            format!("{:.2e}", d.leave[half]),
            format!("{:.1} / {:.1}", d.n_mean[half], d.n_min[half]),
            folds,
        ]);
    }
    t
}

/// The report's ODE page for the store at `path`, written into `dir`:
/// `Ok(None)` when the store has no arena I runs (the page is left out),
/// else both routes of the Amé fit, the FSM model and their confrontation
/// with the runs. Conditions without time courses are fitted by their
/// final states only.
pub fn report_section(
    path: &Path,
    dir: &Path,
    set: &Settings,
    fsm_opts: &FsmOptions,
) -> Result<Option<ConfrontSection>, ReportError> {
    let conds = match load_conditions(path, false) {
        Ok(c) => c,
        Err(ReportError::NoData { .. }) => return Ok(None),
        Err(e) => return Err(e),
    };
    let conds = match load_conditions(path, true) {
        Ok(c) => c,
        Err(ReportError::NoData { .. }) => conds,
        Err(e) => return Err(e),
    };
    let fits = fit_conditions(&conds, Routes::Both, set)?;
    let models = fsm_models(&conds, fsm_opts)?;
    let conf = confront(&conds, &fits, &models, set.kind)?;
    let mut sec = compare_outputs(dir, &conds, &fits, &conf)?;
    master_tables(&mut sec, &conds, &models)?;
    Ok(Some(sec))
}

/// The derived FSM model's master equation (exact pool) against every
/// cell's distributions (docs/ODE.md §13): a note and two tables.
fn master_tables(
    sec: &mut ConfrontSection,
    conds: &[Condition],
    models: &[Option<FsmModel>],
) -> Result<(), ReportError> {
    use crate::stochastic::{self, Settings, DERIVED};
    use roost_ode::master::{Pool, RateTable, ARENA_I};
    let set = Settings::default();
    let mut solved = Vec::new();
    for (c, m) in conds.iter().zip(models) {
        if let Some(m) = m {
            solved.push(stochastic::solve_condition(
                c,
                DERIVED,
                &[RateTable::of(m)],
                &ARENA_I,
                Pool::Exact,
                &set,
            )?);
        }
    }
    if solved.is_empty() {
        return Ok(());
    }
    sec.notes.push(format!(
        "The master equation of the FSM model (the stochastic model whose mean-field limit is its ODE, docs/ODE.md §13) is solved exactly from an empty arena, with the informed robots counted apart, and set against every cell: the shares of runs ending with a > 90 % aggregate on black, on white and on either against the model's probabilities (exact binomial p), and the distributions of the final largest aggregate and of the time to 90 % (KS distance, p by a parametric bootstrap of {} samples). `roost ode master --store … --measure 20` adds the model with rates measured in the simulator. {}",
        set.draws,
        stochastic::legend()
    ));
    sec.tables.push(stochastic::targets_table(&solved));
    sec.tables.push(stochastic::cells_table(&solved));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A condition of N = 10 whose final counts per ρ_I cell are given.
    fn condition(cells: &[(f64, &[[u16; 2]])]) -> Condition {
        let mut runs = Vec::new();
        let mut t90 = Vec::new();
        for (rho, lasts) in cells {
            for &last in *lasts {
                runs.push(Run {
                    rho: *rho,
                    counts: vec![],
                    last,
                });
                t90.push((last[0].max(last[1]) > 9).then_some(100.0));
            }
        }
        Condition {
            arena: Experiment::I,
            variant: String::new(),
            profile: "paper".into(),
            robots: 10,
            scenario: None,
            data: Data {
                robots: 10,
                dt: 10.0,
                runs,
            },
            t90,
            duration: 1000.0,
        }
    }

    #[test]
    fn cell_statistics_bistability_and_the_critical_bracket_by_hand() {
        let c = condition(&[
            // ρ = 0: two black, two white: bimodal.
            (0.0, &[[10, 0], [0, 10], [0, 10], [9, 1]]),
            // ρ = 0.2: one of four near 0 (25 % >= 10 %): still bimodal.
            (0.2, &[[10, 0], [10, 0], [10, 0], [2, 7]]),
            // ρ = 0.5: all black.
            (0.5, &[[10, 0], [10, 0], [10, 0], [9, 0]]),
        ]);
        let st = cell_stats(&c);
        assert_eq!(st.len(), 3);
        assert!(st[0].bistable() && st[1].bistable() && !st[2].bistable());
        // Φ_b at ρ = 0: 0, 0, 0.9, 1 -> median 0.45 (type 7); the largest
        // aggregate: 1, 1, 1, 0.9 -> median 1.
        assert!((st[0].median - 0.45).abs() < 1e-12, "{}", st[0].median);
        assert!((st[0].largest - 1.0).abs() < 1e-12, "{}", st[0].largest);
        // Over 90 %: only 10/10 counts (> 9): three of four at ρ = 0, so
        // the median time over 90 % is that of those three.
        assert!((st[0].consensus - 0.75).abs() < 1e-12);
        assert_eq!(st[0].t90, Some(100.0));
        assert_eq!(critical_bracket(&st), Some((0.2, Some(0.5))));
        // A model bistable up to 0.3 with consensus 0.9 at ρ = 0.
        let p = Prediction {
            name: "test".into(),
            panel: Panel {
                mu: 0.0,
                eps: 0.0,
                gamma: 0.0,
                sigma: 0.0,
                model: "paper",
                rho_min: 0.0,
                rho_max: 1.0,
                label: None,
                branches: vec![],
                folds: vec![],
            },
            critical: Some(0.3),
            consensus0: Some(0.9),
            bistable: vec![true, true, false],
            bistable_grid: vec![],
            t90: vec![Some(1000.0), Some(100.0), None],
        };
        let e = errors(&st, &p);
        assert!(
            (e.critical.unwrap() - 0.05).abs() < 1e-12,
            "{:?}",
            e.critical
        );
        assert!(e.critical_in_bracket);
        assert!((e.consensus0.unwrap() - 0.1).abs() < 1e-12);
        assert_eq!(e.bistability_mismatch, 0);
        // t90: cell 0 factor 10 (log 1), cell 1 factor 1 (log 0) -> median
        // 0.5; cell 2: the simulation reaches 90 % (t = 100) and the model
        // does not.
        assert!(
            (e.t90_log10.unwrap() - 0.5).abs() < 1e-12,
            "{:?}",
            e.t90_log10
        );
        assert_eq!(e.t90_mismatch, 1);
    }
}
