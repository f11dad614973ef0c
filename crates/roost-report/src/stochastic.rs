//! The master equation of the FSM model (`roost_ode::master`) against the
//! simulation's distributions (docs/ODE.md §13): for every condition of a
//! store's runs (arena × variant × N) and every ρ_I cell, the model's
//! probabilities of ending with a > 90 % aggregate on black, on white and on
//! either, its distribution of the final largest aggregate and of the time
//! to a > 90 % aggregate, each set against the runs with an interval or a
//! test; and per condition the targets.
//!
//! The tests are one-sample tests against a model that is fully specified
//! (nothing in it is fitted to these runs): for a share, the exact binomial
//! two-sided p of the observed count; for a distribution, the
//! Kolmogorov–Smirnov distance between the model's and the runs'
//! distribution functions, with its p by parametric bootstrap (samples of
//! the same size drawn from the model), which holds for discrete and tied
//! data where the continuous formula does not.

use std::path::Path;

use roost_core::rng::Pcg32;
use roost_ode::fsm::{derive_site, FsmModel, Options as FsmOptions};
use roost_ode::master::{estimated_states, Chain, Forecast, Pool, RateTable, SiteSpec};
use serde::Serialize;

use roost_core::{Colour, Experiment, Scenario};
use roost_ode::measured::semi_empirical;

use crate::confront::{load_conditions_in, Condition};
use crate::markup::Table;
use crate::stats::Proportion;
use crate::ReportError;

/// The targets (docs/ODE.md §13).
pub const CONSENSUS_MARGIN: f64 = 0.05;
/// |P(on black) error| allowed at each ρ_I.
pub const BLACK_MARGIN: f64 = 0.1;
/// Largest factor allowed between the median times to consensus.
pub const TIME_FACTOR: f64 = 1.5;

/// The model whose rates are derived from the controller and the geometry.
pub const DERIVED: &str = "FSM, derived";
/// The semi-empirical model: rates measured in the simulator's aggregates.
pub const MEASURED: &str = "FSM, measured rates";
/// Ticks between the looks of the rate measurement (1 s).
pub const MEASURE_EVERY: u64 = 10;

/// How the comparison is made.
#[derive(Clone, Debug)]
pub struct Settings {
    /// The pools to solve the chain with.
    pub pools: Vec<Pool>,
    /// Times on which the distribution of the time to consensus is kept.
    pub grid: usize,
    /// Parametric bootstrap samples per KS test.
    pub draws: u32,
    /// Seed of the bootstrap.
    pub seed: u64,
    /// How the FSM model is derived.
    pub fsm: FsmOptions,
    /// Runs per condition in which the semi-empirical model's rates are
    /// measured (0: the derived model only).
    pub measure_runs: u32,
    /// The arenas whose runs are compared (those the store has).
    pub arenas: Vec<Experiment>,
    /// A condition and pool whose chain would have more states at any of
    /// its ρ_I is left unsolved, with the reason.
    pub max_states: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            pools: vec![Pool::Mixed, Pool::Exact],
            grid: 200,
            draws: 2000,
            seed: 1,
            fsm: FsmOptions::default(),
            measure_runs: 0,
            arenas: Experiment::ALL.to_vec(),
            max_states: roost_ode::master::MAX_STATES,
        }
    }
}

/// A distance between distributions and its p-value.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Distance {
    /// Kolmogorov–Smirnov distance.
    pub d: f64,
    /// Parametric bootstrap p.
    pub p: f64,
}

/// A share of runs beside the model's probability.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Share {
    /// Runs with the outcome.
    pub runs: u64,
    /// Runs in the cell.
    pub of: u64,
    /// Wilson 95 % interval of the share.
    pub interval: (f64, f64),
    /// The model's probability.
    pub model: f64,
    /// Exact binomial two-sided p of the count under the model.
    pub p: f64,
}

impl Share {
    fn new(runs: u64, of: u64, model: f64) -> Share {
        let prop = Proportion::new(runs, of);
        Share {
            runs,
            of,
            interval: prop.wilson().unwrap_or((0.0, 1.0)),
            model,
            p: binomial_two_sided(runs, of, model),
        }
    }

    /// runs/of.
    pub fn observed(&self) -> f64 {
        self.runs as f64 / self.of.max(1) as f64
    }

    /// The model's error: model − observed.
    pub fn error(&self) -> f64 {
        self.model - self.observed()
    }
}

/// One ρ_I cell.
#[derive(Clone, Debug, Serialize)]
pub struct Cell {
    /// ρ_I.
    pub rho: f64,
    /// Informed robots, round(ρ_I N).
    pub informed: u32,
    /// A > 90 % aggregate on black at the end.
    pub black: Share,
    /// On white.
    pub white: Share,
    /// On either.
    pub consensus: Share,
    /// More than 90 % of the robots that may rest on white (the
    /// non-informed) on white: with informed robots, the only white
    /// outcome a run can have (more than 90 % of N is out of reach once
    /// ρ_I ≥ 0.1).
    pub white_eligible: Share,
    /// The final largest aggregate's distribution.
    pub largest: Distance,
    /// The time to a > 90 % aggregate (never: after the run).
    pub time: Distance,
    /// Median time to a > 90 % aggregate in the runs, s, if half reach it.
    pub sim_median: Option<f64>,
    /// The model's, s.
    pub model_median: Option<f64>,
    /// Mean final largest aggregate / N: runs, model.
    pub mean_largest: (f64, f64),
    /// States of the chain.
    pub states: usize,
}

/// The targets for one condition and pool.
#[derive(Clone, Debug, Serialize)]
pub struct Targets {
    /// P(consensus) at ρ_I = 0, model − runs (target ±0.05).
    pub consensus0: Option<f64>,
    /// Largest |P(on black) error| over the cells, and its ρ_I (target 0.1).
    pub black: Option<(f64, f64)>,
    /// Largest factor between the median times over the cells where both
    /// have one, and its ρ_I (target 1.5).
    pub time: Option<(f64, f64)>,
    /// Cells where only one of the two has a median time.
    pub time_one_sided: usize,
}

/// One condition solved with one pool.
#[derive(Clone, Debug, Serialize)]
pub struct Solved {
    /// "N = 20, paper".
    pub condition: String,
    /// "FSM, derived" or "FSM, measured rates".
    pub model: String,
    /// Profile.
    pub profile: String,
    /// N.
    pub robots: u32,
    /// The pool.
    pub pool: Pool,
    /// The arena's sites as the chain sees them: kind and rates.
    pub sites: Vec<SiteSpec>,
    /// The per-robot rates the chain was built from, k = 0..=N, one table
    /// per site geometry (`sites[j].rates` indexes them).
    pub rates: Vec<RateTable>,
    /// Per ρ_I cell (none when the chain was not solved).
    pub cells: Vec<Cell>,
    /// The targets.
    pub targets: Targets,
    /// Why the chain was not solved: more states than the settings allow.
    pub unsolved: Option<String>,
}

/// Exact two-sided binomial p (the sum of the probabilities no larger than
/// the observed one's, with a relative tolerance for ties).
pub fn binomial_two_sided(k: u64, n: u64, p: f64) -> f64 {
    let pmf = crate::equivalence::binomial_pmf(n, p);
    let at = pmf[k as usize];
    let s: f64 = pmf.iter().filter(|&&x| x <= at * (1.0 + 1e-7)).sum();
    s.min(1.0)
}

/// KS distance between a model's distribution over 0..m (probabilities
/// `model`, summing to 1) and a sample of indices, with its parametric
/// bootstrap p.
pub fn ks_against(model: &[f64], sample: &[usize], draws: u32, rng: &mut Pcg32) -> Distance {
    let cdf: Vec<f64> = model
        .iter()
        .scan(0.0, |s, &x| {
            *s += x;
            Some(*s)
        })
        .collect();
    let distance = |idx: &[usize]| {
        let mut counts = vec![0usize; model.len()];
        for &i in idx {
            counts[i.min(model.len() - 1)] += 1;
        }
        let n = idx.len().max(1) as f64;
        let mut acc = 0usize;
        let mut d: f64 = 0.0;
        for (c, &f) in counts.iter().zip(&cdf) {
            acc += c;
            d = d.max((acc as f64 / n - f).abs());
        }
        d
    };
    let d = distance(sample);
    let total = cdf.last().copied().unwrap_or(1.0);
    let mut hits = 0u32;
    let mut draw = vec![0usize; sample.len()];
    for _ in 0..draws {
        for x in &mut draw {
            let u = rng.uniform() * total;
            *x = cdf.partition_point(|&f| f <= u).min(model.len() - 1);
        }
        if distance(&draw) >= d - 1e-12 {
            hits += 1;
        }
    }
    Distance {
        d,
        p: f64::from(hits + 1) / f64::from(draws + 1),
    }
}

fn median_of(t: &[Option<f64>]) -> Option<f64> {
    let mut v: Vec<f64> = t.iter().flatten().copied().collect();
    v.sort_by(f64::total_cmp);
    let n = t.len();
    // More than half of the runs must reach it; "never" sorts last.
    if n == 0 || 2 * v.len() <= n {
        return None;
    }
    Some(if n % 2 == 1 {
        v[n / 2]
    } else if n / 2 < v.len() {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    } else {
        v[n / 2 - 1]
    })
}

/// Sets one forecast against one cell's runs.
pub fn compare_cell(
    rho: f64,
    f: &Forecast,
    last: &[[u16; 2]],
    t90: &[Option<f64>],
    draws: u32,
    rng: &mut Pcg32,
) -> Cell {
    use roost_core::metrics::{over_90, CONSENSUS_FRACTION};
    let n = f.robots;
    let runs = last.len() as u64;
    let count = |p: &dyn Fn(u32, u32) -> bool| {
        last.iter()
            .filter(|c| p(u32::from(c[0]), u32::from(c[1])))
            .count() as u64
    };
    let black = count(&|b, _| over_90(&[b], n));
    let white = count(&|_, w| over_90(&[w], n));
    let eligible = n - f.informed;
    let white_eligible = count(&|_, w| over_90(&[w], eligible));
    let largest: Vec<usize> = last.iter().map(|c| usize::from(c[0].max(c[1]))).collect();
    // Times on the model's grid: cell g holds (t_{g-1}, t_g]; one more
    // cell for "never within the run".
    let g = f.times.len();
    let dt = f.duration / g as f64;
    let cells: Vec<usize> = t90
        .iter()
        .map(|t| match t {
            Some(t) => ((t / dt).ceil() as usize).clamp(1, g) - 1,
            None => g,
        })
        .collect();
    let mut time_model: Vec<f64> = f
        .reached
        .iter()
        .scan(0.0, |prev, &x| {
            let d = (x - *prev).max(0.0);
            *prev = x;
            Some(d)
        })
        .collect();
    time_model.push((1.0 - f.reached.last().copied().unwrap_or(0.0)).max(0.0));
    let mean_sim = largest.iter().sum::<usize>() as f64 / (runs.max(1) as f64 * f64::from(n));
    let mean_model = f
        .largest()
        .iter()
        .enumerate()
        .map(|(k, p)| k as f64 * p)
        .sum::<f64>()
        / f64::from(n);
    Cell {
        rho,
        informed: f.informed,
        black: Share::new(black, runs, f.p_black()),
        white: Share::new(white, runs, f.p_white()),
        consensus: Share::new(black + white, runs, f.p_consensus()),
        white_eligible: Share::new(
            white_eligible,
            runs,
            f.p_white_over(CONSENSUS_FRACTION * f64::from(eligible)),
        ),
        largest: ks_against(&f.largest(), &largest, draws, rng),
        time: ks_against(&time_model, &cells, draws, rng),
        sim_median: median_of(t90),
        model_median: f.median_time(),
        mean_largest: (mean_sim, mean_model),
        states: 0,
    }
}

/// The informed robots of a cell: round(ρ_I N), as the scenario counts them.
pub(crate) fn informed_of(rho: f64, robots: u32) -> u32 {
    (rho * f64::from(robots)).round() as u32
}

fn targets(cells: &[Cell]) -> Targets {
    let consensus0 = cells
        .iter()
        .find(|c| c.informed == 0)
        .map(|c| c.consensus.error());
    let black = cells
        .iter()
        .map(|c| (c.black.error().abs(), c.rho))
        .max_by(|a, b| a.0.total_cmp(&b.0));
    let mut time = None::<(f64, f64)>;
    let mut one_sided = 0;
    for c in cells {
        match (c.sim_median, c.model_median) {
            (Some(s), Some(m)) if s > 0.0 && m > 0.0 => {
                let f = (m / s).max(s / m);
                if time.is_none_or(|(best, _)| f > best) {
                    time = Some((f, c.rho));
                }
            }
            (None, None) => {}
            _ => one_sided += 1,
        }
    }
    Targets {
        consensus0,
        black,
        time,
        time_one_sided: one_sided,
    }
}

/// The chain's view of a scenario's arena: each black or white site with
/// the index of its rates, one per distinct geometry (radius and distance
/// from the centre: the derivation's A1 makes these the rates' only
/// dependence), and for each geometry the index of a site that has it.
/// Errors: a site of another kind, or no black or no white site.
pub fn site_specs(scenario: &Scenario) -> Result<(Vec<SiteSpec>, Vec<usize>), String> {
    let arena = &scenario.arena;
    let black = arena.kind_named(Colour::Black.name());
    let white = arena.kind_named(Colour::White.name());
    let mut specs = Vec::new();
    let mut shapes: Vec<(f64, f64, usize)> = Vec::new();
    for (j, site) in arena.sites.iter().enumerate() {
        let is_black = Some(site.kind) == black;
        if !is_black && Some(site.kind) != white {
            return Err(format!(
                "site {j} is neither black nor white: the master equation knows only those two kinds"
            ));
        }
        let d = site.x.hypot(site.y);
        let same =
            |s: &(f64, f64, usize)| (s.0 - site.radius).abs() < 1e-9 && (s.1 - d).abs() < 1e-9;
        let rates = match shapes.iter().position(same) {
            Some(k) => k,
            None => {
                shapes.push((site.radius, d, j));
                shapes.len() - 1
            }
        };
        specs.push(SiteSpec {
            black: is_black,
            rates,
        });
    }
    if !specs.iter().any(|s| s.black) || specs.iter().all(|s| s.black) {
        return Err("the master equation needs a black and a white site".into());
    }
    Ok((specs, shapes.iter().map(|s| s.2).collect()))
}

/// Solves the chain of `tables` on `sites` for every ρ_I cell of a
/// condition and sets it against the runs; a chain larger than
/// `s.max_states` at any cell is left unsolved, with the reason.
pub fn solve_condition(
    c: &Condition,
    model: &str,
    tables: &[RateTable],
    sites: &[SiteSpec],
    pool: Pool,
    s: &Settings,
) -> Result<Solved, ReportError> {
    let (rhos, idx) = c.data.strata();
    let mut rng = Pcg32::new(s.seed, u64::from(c.robots));
    let mut solved = Solved {
        condition: c.label(),
        model: model.into(),
        profile: c.profile.clone(),
        robots: c.robots,
        pool,
        sites: sites.to_vec(),
        rates: tables.to_vec(),
        cells: Vec::new(),
        targets: targets(&[]),
        unsolved: None,
    };
    let largest = rhos
        .iter()
        .map(|&rho| estimated_states(sites, c.robots, informed_of(rho, c.robots), pool))
        .max()
        .unwrap_or(0);
    if largest > s.max_states {
        solved.unsolved = Some(format!(
            "its chain has about {largest} states at some rho_I, over the limit of {}",
            s.max_states
        ));
        return Ok(solved);
    }
    // The cells' chains are solved on every core; the comparisons, which
    // draw from one generator, follow in cell order.
    let forecasts = parallel_map(&rhos, |&rho| {
        let informed = informed_of(rho, c.robots);
        let chain = Chain::on_sites(tables, sites, informed, pool)?;
        Ok((chain.forecast(c.duration, s.grid)?, chain.len()))
    });
    for (j, (&rho, solved_cell)) in rhos.iter().zip(forecasts).enumerate() {
        let (f, states) = solved_cell.map_err(|cause| ReportError::Ode {
            context: format!("the master equation of {}, rho_I = {rho}", c.label()),
            cause,
        })?;
        let pick = |i: &usize| idx[*i] == j;
        let members: Vec<usize> = (0..c.data.runs.len()).filter(pick).collect();
        let last: Vec<[u16; 2]> = members.iter().map(|&i| c.data.runs[i].last).collect();
        let t90: Vec<Option<f64>> = members.iter().map(|&i| c.t90[i]).collect();
        let mut cell = compare_cell(rho, &f, &last, &t90, s.draws, &mut rng);
        cell.states = states;
        solved.cells.push(cell);
    }
    solved.targets = targets(&solved.cells);
    Ok(solved)
}

/// `f` of every item, on as many threads as the machine has cores, in the
/// items' order.
fn parallel_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(items.len());
    if threads <= 1 {
        return items.iter().map(f).collect();
    }
    let next = AtomicUsize::new(0);
    let mut out: Vec<(usize, R)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(item) = items.get(i) else { break };
                        done.push((i, f(item)));
                    }
                    done
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().expect("a solver thread panicked"))
            .collect()
    });
    out.sort_by_key(|(i, _)| *i);
    out.into_iter().map(|(_, r)| r).collect()
}

/// The derived FSM model of every site geometry of `scenario`, with the
/// chain's sites: what the master equation of a condition is built from.
pub fn derive_sites(
    scenario: &Scenario,
    fsm: &FsmOptions,
) -> Result<(Vec<SiteSpec>, Vec<FsmModel>), roost_ode::OdeError> {
    let (specs, shapes) =
        site_specs(scenario).map_err(|why| roost_ode::OdeError::NoData { why })?;
    let models = shapes
        .iter()
        .map(|&j| derive_site(scenario, fsm, j))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((specs, models))
}

/// The FSM model's master equation against every condition of the store
/// at `path` in the settings' arenas, with each pool of the settings.
pub fn master_against_store(path: &Path, s: &Settings) -> Result<Vec<Solved>, ReportError> {
    // The grid before the store is read (a run length is always > 0).
    roost_ode::master::check_horizon(1.0, s.grid).map_err(|cause| ReportError::Ode {
        context: "the master equation's settings".into(),
        cause,
    })?;
    let conds = load_conditions_in(path, false, &s.arenas)?;
    let mut out = Vec::new();
    for c in &conds {
        let Some(scenario) = &c.scenario else {
            continue;
        };
        let (sites, models) = derive_sites(scenario, &s.fsm).map_err(|cause| ReportError::Ode {
            context: format!("deriving the FSM model of {}", c.label()),
            cause,
        })?;
        let tables: Vec<RateTable> = models.iter().map(RateTable::of).collect();
        for &pool in &s.pools {
            out.push(solve_condition(c, DERIVED, &tables, &sites, pool, s)?);
        }
        if s.measure_runs > 0 {
            // Measured over every site at once: one table for all.
            let measured = semi_empirical(scenario, &models[0], s.measure_runs, MEASURE_EVERY)
                .map_err(|cause| ReportError::Ode {
                    context: format!("measuring the rates of {}", c.label()),
                    cause,
                })?;
            let one: Vec<SiteSpec> = sites.iter().map(|x| SiteSpec { rates: 0, ..*x }).collect();
            for &pool in &s.pools {
                out.push(solve_condition(
                    c,
                    MEASURED,
                    &[RateTable::of(&measured)],
                    &one,
                    pool,
                    s,
                )?);
            }
        }
    }
    if out.is_empty() {
        return Err(ReportError::NoData {
            path: path.to_path_buf(),
            why: "no condition has a stored scenario to derive the FSM model from".into(),
        });
    }
    Ok(out)
}

/// The master equation's forecast for one preset scenario (arena, profile,
/// N, ρ_I), from an empty arena: per pool, its states, P(> 90 % on black,
/// on white, on either), the mean fractions, the distribution of the final
/// largest aggregate, the quartiles of the time to 90 % and that time's
/// distribution function on the grid. Bad input (ρ_I outside [0, 1], a
/// duration that is not > 0, no grid, a chain over the solver's limit, a
/// swarm the arena cannot hold) errs before anything is derived, naming the
/// field.
#[allow(clippy::too_many_arguments)]
pub fn forecast_scenario(
    arena: Experiment,
    profile: roost_core::Profile,
    robots: u32,
    informed: f64,
    duration: f64,
    grid: usize,
    pools: &[Pool],
    fsm: &FsmOptions,
) -> Result<serde_json::Value, roost_ode::OdeError> {
    use roost_ode::OdeError;
    roost_ode::model::validate_rho("informed", informed)?;
    roost_ode::master::check_horizon(duration, grid)?;
    let scenario = Scenario::preset(arena, robots, informed, profile)
        .map_err(|e| OdeError::invalid("robots", robots, e))?;
    let (sites, models) = {
        let (specs, _) = site_specs(&scenario).map_err(|why| OdeError::NoData { why })?;
        let count = informed_of(informed, robots);
        for &pool in pools {
            roost_ode::master::check_size_of(&specs, robots, count, pool)?;
        }
        derive_sites(&scenario, fsm)?
    };
    let tables: Vec<RateTable> = models.iter().map(RateTable::of).collect();
    let mut rows = Vec::new();
    for &pool in pools {
        let chain = Chain::on_sites(&tables, &sites, scenario.informed_count(), pool)?;
        let f = chain.forecast(duration, grid)?;
        rows.push(serde_json::json!({
            "pool": pool.name(), "states": chain.len(),
            "p_black": f.p_black(), "p_white": f.p_white(), "p_consensus": f.p_consensus(),
            "mean_phi": f.mean_phi(), "largest": f.largest(),
            "t90_quartiles": [f.time_quantile(0.25), f.median_time(), f.time_quantile(0.75)],
            "times": f.times, "reached": f.reached,
        }));
    }
    Ok(serde_json::json!({
        "scenario": {
            "arena": arena.roman(), "profile": profile.name(), "robots": robots,
            "informed": informed, "informed_count": scenario.informed_count(),
            "duration": duration,
        },
        "forecasts": rows,
    }))
}

fn pct(x: f64) -> String {
    format!("{:.0}", 100.0 * x)
}

fn opt_s(v: Option<f64>) -> String {
    v.map_or("never".into(), |t| format!("{t:.0}"))
}

/// How to read [`cells_table`] and [`targets_table`].
pub fn legend() -> String {
    format!(
        "Per cell: the share (%) of runs ending with a > 90 % aggregate (on black, on white, on either, and on white among the non-informed robots), runs [95 % Wilson interval] / model (exact binomial p); the KS distance (parametric bootstrap p) of the final largest aggregate and of the time to 90 %; the median time to 90 % (s), runs / model. Targets: P(consensus) at rho_I = 0 within +-{CONSENSUS_MARGIN}, P(on black) within +-{BLACK_MARGIN} at every rho_I, the median time to consensus within a factor {TIME_FACTOR}."
    )
}

/// The cell-by-cell table.
pub fn cells_table(solved: &[Solved]) -> Table {
    let mut t = Table::new(
        "Master equation of the FSM models against the runs, per cell",
        &[
            "condition",
            "model",
            "pool",
            "rho_I",
            "black",
            "white",
            "consensus",
            "white, > 90 % of the non-informed",
            "largest KS",
            "time KS",
            "median t90",
            "states",
        ],
    );
    for s in solved {
        for c in &s.cells {
            let share = |x: &Share| {
                format!(
                    "{} [{}, {}] / {} (p {:.2})",
                    pct(x.observed()),
                    pct(x.interval.0),
                    pct(x.interval.1),
                    pct(x.model),
                    x.p
                )
            };
            t.rows.push(vec![
                s.condition.clone(),
                s.model.clone(),
                s.pool.name().into(),
                format!("{}", c.rho),
                share(&c.black),
                share(&c.white),
                share(&c.consensus),
                share(&c.white_eligible),
                format!("{:.2} ({:.3})", c.largest.d, c.largest.p),
                format!("{:.2} ({:.3})", c.time.d, c.time.p),
                format!("{} / {}", opt_s(c.sim_median), opt_s(c.model_median)),
                c.states.to_string(),
            ]);
        }
    }
    t
}

/// One row per condition and pool: the targets, met or not.
pub fn targets_table(solved: &[Solved]) -> Table {
    let mut t = Table::new(
        "Master equation of the FSM models: the targets",
        &[
            "condition",
            "model",
            "pool",
            "consensus at 0: error",
            "black: largest |error| (rho_I)",
            "time: largest factor (rho_I)",
            "cells timed by one only",
            "KS p < 0.01 (largest, time)",
        ],
    );
    let mark = |ok: bool| if ok { " ok" } else { " MISSED" };
    for s in solved {
        if let Some(why) = &s.unsolved {
            let mut row = vec![s.condition.clone(), s.model.clone(), s.pool.name().into()];
            row.push(format!("not solved: {why}"));
            row.resize(8, "-".into());
            t.rows.push(row);
            continue;
        }
        let g = &s.targets;
        let bad = |f: fn(&Cell) -> f64| s.cells.iter().filter(|c| f(c) < 0.01).count();
        t.rows.push(vec![
            s.condition.clone(),
            s.model.clone(),
            s.pool.name().into(),
            g.consensus0.map_or("no rho_I = 0 cell".into(), |e| {
                format!("{e:+.3}{}", mark(e.abs() <= CONSENSUS_MARGIN))
            }),
            g.black.map_or("-".into(), |(e, r)| {
                format!("{e:.3} ({r}){}", mark(e <= BLACK_MARGIN))
            }),
            g.time.map_or("no cell timed by both".into(), |(f, r)| {
                format!("{f:.2} ({r}){}", mark(f <= TIME_FACTOR))
            }),
            g.time_one_sided.to_string(),
            format!(
                "{}, {} of {}",
                bad(|c| c.largest.p),
                bad(|c| c.time.p),
                s.cells.len()
            ),
        ]);
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binomial_p_matches_r() {
        // The probabilities no larger than P(3) = 0.012 (k <= 3 and
        // k >= 14), summed with exact integer binomials: 0.0224270.
        assert!((binomial_two_sided(3, 20, 0.4) - 0.022_427_04).abs() < 1e-8);
        assert!((binomial_two_sided(10, 20, 0.5) - 1.0).abs() < 1e-12);
        assert_eq!(binomial_two_sided(0, 10, 0.0), 1.0);
        assert!(binomial_two_sided(1, 10, 0.0) == 0.0);
    }

    #[test]
    fn ks_against_the_model_itself_is_uniform_and_detects_a_shift() {
        let model = [0.1, 0.2, 0.3, 0.4];
        let mut rng = Pcg32::new(3, 3);
        // A sample drawn as the model says: p is not small.
        let sample: Vec<usize> = [0, 1, 1, 2, 2, 2, 3, 3, 3, 3].repeat(4);
        let fit = ks_against(&model, &sample, 2000, &mut rng);
        assert!(fit.d < 1e-12 && fit.p > 0.99, "{fit:?}");
        // All mass at the bottom: D = 0.9, p at its floor.
        let shifted = vec![0usize; 40];
        let off = ks_against(&model, &shifted, 2000, &mut rng);
        assert!((off.d - 0.9).abs() < 1e-12 && off.p < 0.001, "{off:?}");
        // Under the null, p < 0.05 about 5 % of the time (or less, the
        // data being discrete).
        let mut small = 0;
        for _ in 0..200 {
            let draw: Vec<usize> = (0..40)
                .map(|_| {
                    let u = rng.uniform();
                    [0.1, 0.3, 0.6, 1.0].iter().position(|&f| u < f).unwrap()
                })
                .collect();
            if ks_against(&model, &draw, 400, &mut rng).p < 0.05 {
                small += 1;
            }
        }
        assert!(small <= 20, "{small} of 200 below 0.05");
    }

    #[test]
    fn medians_need_more_than_half_of_the_runs() {
        assert_eq!(median_of(&[Some(1.0), None, None]), None);
        assert_eq!(median_of(&[Some(1.0), Some(3.0), None]), Some(3.0));
        assert_eq!(
            median_of(&[Some(1.0), Some(3.0), Some(5.0), None]),
            Some(4.0)
        );
        assert_eq!(median_of(&[Some(1.0), Some(3.0), None, None]), None);
    }
}
