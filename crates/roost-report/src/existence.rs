//! Where the white state exists (docs/ODE.md §13.4): runs that start with
//! every non-informed robot resting on white (the resting start,
//! `resting_on = "white"`) and the informed ones in the arena. Per cell, the
//! share of runs whose white aggregate still holds more than half of the
//! non-informed robots at the end, and how long it lasted (the first
//! sample at half or fewer: a Kaplan–Meier median, censored at the run's
//! end); per condition, the simulation's existence bracket beside the
//! models': the FSM ODE's white fold (derived, and with measured rates;
//! with the paper's well-mixed pool and on the two-population variant), the
//! same ODEs integrated from the runs' start for the runs' length, and the
//! master equation started from the same state.

use std::path::Path;

use roost_ode::fsm::{derive, FsmModel, TwoPopulationFsm};
use roost_ode::integrate::{integrate, Tolerances};
use roost_ode::master::Chain;
use roost_ode::measured::semi_empirical;
use roost_ode::model::{State, System};
use serde::Serialize;

use crate::confront::{fsm_panel_of, load_conditions, white_fold, Condition};
use crate::equivalence::Survival;
use crate::markup::Table;
use crate::stats::Proportion;
use crate::stochastic::{Settings, MEASURE_EVERY};
use crate::ReportError;

/// Share of runs (or of the model's probability) at which a cell counts as
/// one where the white state exists.
pub const EXISTS: f64 = 0.5;

/// What one model says of one cell.
#[derive(Clone, Debug, Serialize)]
pub struct ModelCell {
    /// "master, derived, exact" etc.
    pub model: String,
    /// P(more than half of the non-informed still on white at the end).
    pub survives: f64,
    /// Median time to half or fewer, s (`None`: beyond the run).
    pub median_lifetime: Option<f64>,
}

/// One ρ_I cell.
#[derive(Clone, Debug, Serialize)]
pub struct Cell {
    /// ρ_I.
    pub rho: f64,
    /// Informed robots.
    pub informed: u32,
    /// Runs whose white aggregate holds more than half of the non-informed
    /// robots at the end.
    pub survived: u64,
    /// Runs.
    pub runs: u64,
    /// Wilson 95 % interval of the surviving share.
    pub interval: (f64, f64),
    /// Kaplan–Meier median lifetime, s (`None`: more than half last).
    pub median_lifetime: Option<f64>,
    /// The master equations' predictions.
    pub models: Vec<ModelCell>,
}

/// A bracket of ρ_I: the white state exists at `last` and not at `next`.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Bracket {
    /// The largest ρ_I at which it exists (`None`: at none of the cells).
    pub last: Option<f64>,
    /// The next cell's ρ_I (`None`: it exists at the largest cell).
    pub next: Option<f64>,
}

impl Bracket {
    /// Of shares over cells sorted by ρ_I: the last cell at or over
    /// [`EXISTS`], and the one after it.
    pub fn of(rhos: &[f64], shares: &[f64]) -> Bracket {
        let last = shares.iter().rposition(|&s| s >= EXISTS);
        Bracket {
            last: last.map(|i| rhos[i]),
            next: match last {
                None => rhos.first().copied(),
                Some(i) => rhos.get(i + 1).copied(),
            },
        }
    }

    /// "(0.3, 0.4]", "< 0.1", "> 0.9".
    pub fn text(&self) -> String {
        match (self.last, self.next) {
            (Some(a), Some(b)) => format!("({a}, {b}]"),
            (None, Some(b)) => format!("< {b}"),
            (Some(a), None) => format!("> {a}"),
            (None, None) => "no cells".into(),
        }
    }

    /// Its middle, for an error against a point (a fold): the bracket's
    /// midpoint, or its one end.
    pub fn middle(&self) -> Option<f64> {
        match (self.last, self.next) {
            (Some(a), Some(b)) => Some((a + b) / 2.0),
            (a, b) => a.or(b),
        }
    }
}

/// Per ρ_I: 1 if the ODE `s`, integrated from `start(ρ)` for `duration`
/// seconds, still has more than half of the non-informed fraction 1 − ρ on
/// white, else 0.
fn ode_lasts<S: System>(
    s: &S,
    rhos: &[f64],
    duration: f64,
    start: impl Fn(f64) -> State,
) -> Result<Vec<f64>, roost_ode::OdeError> {
    rhos.iter()
        .map(|&rho| {
            let tr = integrate(s, &start(rho), rho, duration, &Tolerances::default())?;
            let end = tr.u.last().copied().unwrap_or_else(|| start(rho));
            Ok(if s.phi(&end).1 > (1.0 - rho) / 2.0 {
                1.0
            } else {
                0.0
            })
        })
        .collect()
}

/// One condition.
#[derive(Clone, Debug, Serialize)]
pub struct ConditionExistence {
    /// "N = 20, paper".
    pub condition: String,
    /// N.
    pub robots: u32,
    /// Per cell.
    pub cells: Vec<Cell>,
    /// The runs' existence bracket.
    pub bracket: Bracket,
    /// Each model's: name, its bracket (master equations) or fold (ODEs),
    /// and its error against the runs' bracket middle.
    pub models: Vec<ModelBracket>,
}

/// A model's existence limit.
#[derive(Clone, Debug, Serialize)]
pub struct ModelBracket {
    /// Name.
    pub model: String,
    /// Its limit: a fold (ODE) or the middle of its bracket (master).
    pub limit: Option<f64>,
    /// Its bracket (master equations).
    pub bracket: Option<Bracket>,
    /// limit − the runs' bracket middle.
    pub error: Option<f64>,
}

fn no_data(path: &Path, why: &str) -> ReportError {
    ReportError::NoData {
        path: path.to_path_buf(),
        why: why.into(),
    }
}

/// The runs' cells of a condition: ρ_I, informed, survived, runs,
/// lifetimes (None: lasted).
fn sim_cells(c: &Condition) -> Vec<(f64, u32, u64, u64, Survival)> {
    let (rhos, idx) = c.data.strata();
    let mut out = Vec::new();
    for (j, &rho) in rhos.iter().enumerate() {
        let informed = crate::stochastic::informed_of(rho, c.robots);
        let half = f64::from(c.robots - informed) / 2.0;
        let mut survived = 0;
        let mut times = Vec::new();
        let mut runs = 0;
        for (r, _) in c.data.runs.iter().zip(&idx).filter(|(_, &i)| i == j) {
            runs += 1;
            if f64::from(r.last[1]) > half {
                survived += 1;
            }
            let first = r
                .counts
                .iter()
                .position(|s| f64::from(s[1]) <= half)
                .map(|k| (k + 1) as f64 * c.data.dt);
            times.push(first);
        }
        out.push((
            rho,
            informed,
            survived,
            runs,
            Survival::new(&times, c.duration),
        ));
    }
    out
}

/// The existence analysis of the store at `path` (its runs must have the
/// resting start on white), with the derived FSM model and, when
/// `s.measure_runs` > 0, the one with measured rates.
pub fn existence(path: &Path, s: &Settings) -> Result<Vec<ConditionExistence>, ReportError> {
    let conds = load_conditions(path, true)?;
    let mut out = Vec::new();
    for c in &conds {
        let Some(scenario) = &c.scenario else {
            continue;
        };
        if scenario.resting_on.as_deref() != Some("white") {
            return Err(no_data(
                path,
                &format!(
                    "the runs of {} do not start resting on white: the existence analysis needs resting_on = \"white\" (plans/existence.toml)",
                    c.label()
                ),
            ));
        }
        let ctx = |what: &str| format!("{what} of arena I, {}", c.label());
        let ode = |cause| ReportError::Ode {
            context: ctx("the existence analysis"),
            cause,
        };
        let derived = derive(scenario, &s.fsm).map_err(ode)?;
        let mut models: Vec<(String, FsmModel)> = vec![("FSM, derived".into(), derived.clone())];
        if s.measure_runs > 0 {
            let measured =
                semi_empirical(scenario, &derived, s.measure_runs, MEASURE_EVERY).map_err(ode)?;
            models.push(("FSM, measured rates".into(), measured));
        }
        let sims = sim_cells(c);
        let rhos: Vec<f64> = sims.iter().map(|x| x.0).collect();
        let mut cells = Vec::new();
        for (rho, informed, survived, runs, surv) in &sims {
            let mut mc = Vec::new();
            for (name, m) in &models {
                for &pool in &s.pools {
                    let chain = Chain::new(m, *informed, pool).map_err(ode)?;
                    let nu = c.robots - informed;
                    let half = f64::from(nu) / 2.0;
                    let start = chain
                        .index_of(&[0, 0, nu])
                        .expect("every count state exists");
                    let target: Vec<bool> = (0..chain.len())
                        .map(|st| f64::from(chain.counts(st).1) <= half)
                        .collect();
                    let f = chain
                        .forecast_from(start, c.duration, s.grid, &target)
                        .map_err(ode)?;
                    mc.push(ModelCell {
                        model: format!("master, {name}, {}", pool.name()),
                        survives: f.p_white_over(half),
                        median_lifetime: f.median_time(),
                    });
                }
            }
            cells.push(Cell {
                rho: *rho,
                informed: *informed,
                survived: *survived,
                runs: *runs,
                interval: Proportion::new(*survived, *runs)
                    .wilson()
                    .unwrap_or((0.0, 1.0)),
                median_lifetime: surv.median(),
                models: mc,
            });
        }
        let shares: Vec<f64> = cells
            .iter()
            .map(|x| x.survived as f64 / x.runs.max(1) as f64)
            .collect();
        let bracket = Bracket::of(&rhos, &shares);
        let mid = bracket.middle();
        let mut brackets = Vec::new();
        for (name, m) in &models {
            for (two_population, form) in [(false, ""), (true, ", two-population")] {
                let panel = fsm_panel_of(c, m, two_population)?;
                let limit = white_fold(&panel);
                brackets.push(ModelBracket {
                    model: format!("ODE{form}, {name}"),
                    limit,
                    bracket: None,
                    error: limit.zip(mid).map(|(a, b)| a - b),
                });
            }
        }
        // The same ODEs read as the runs are: started on white, does white
        // still hold more than half of the non-informed at the run's end?
        for (name, m) in &models {
            for two_population in [false, true] {
                let lasts = if two_population {
                    ode_lasts(&TwoPopulationFsm(m), &rhos, c.duration, |r| {
                        [0.0, 0.0, 1.0 - r]
                    })
                } else {
                    ode_lasts(m, &rhos, c.duration, |r| [0.0, 1.0 - r, 0.0])
                }
                .map_err(ode)?;
                let b = Bracket::of(&rhos, &lasts);
                let limit = b.middle();
                let form = if two_population {
                    ", two-population"
                } else {
                    ""
                };
                brackets.push(ModelBracket {
                    model: format!("ODE{form} at {} s, {name}", c.duration),
                    limit,
                    bracket: Some(b),
                    error: limit.zip(mid).map(|(a, b)| a - b),
                });
            }
        }
        let names: Vec<String> = cells
            .first()
            .map(|x| x.models.iter().map(|m| m.model.clone()).collect())
            .unwrap_or_default();
        for (k, name) in names.iter().enumerate() {
            let p: Vec<f64> = cells.iter().map(|x| x.models[k].survives).collect();
            let b = Bracket::of(&rhos, &p);
            let limit = b.middle();
            brackets.push(ModelBracket {
                model: name.clone(),
                limit,
                bracket: Some(b),
                error: limit.zip(mid).map(|(a, b)| a - b),
            });
        }
        out.push(ConditionExistence {
            condition: c.label(),
            robots: c.robots,
            cells,
            bracket,
            models: brackets,
        });
    }
    if out.is_empty() {
        return Err(no_data(path, "no arena I condition has a stored scenario"));
    }
    Ok(out)
}

/// Per condition: the runs' bracket and each model's limit and error.
pub fn brackets_table(conds: &[ConditionExistence]) -> Table {
    let mut t = Table::new(
        "Existence of the white state: brackets",
        &[
            "condition",
            "runs: bracket",
            "model",
            "model: limit",
            "error (rho_I)",
        ],
    );
    for c in conds {
        for m in &c.models {
            t.rows.push(vec![
                c.condition.clone(),
                c.bracket.text(),
                m.model.clone(),
                match (&m.bracket, m.limit) {
                    (Some(b), _) => b.text(),
                    (None, Some(l)) => format!("fold at {l:.3}"),
                    (None, None) => "no white fold".into(),
                },
                m.error.map_or("-".into(), |e| format!("{e:+.3}")),
            ]);
        }
    }
    t
}

/// Per cell: the runs' surviving share and lifetime beside each master
/// equation's.
pub fn cells_table(conds: &[ConditionExistence]) -> Table {
    let names: Vec<String> = conds
        .iter()
        .flat_map(|c| {
            c.cells
                .iter()
                .flat_map(|x| x.models.iter().map(|m| m.model.clone()))
        })
        .fold(Vec::new(), |mut v, n| {
            if !v.contains(&n) {
                v.push(n);
            }
            v
        });
    let mut cols = vec![
        "condition".to_string(),
        "rho_I".into(),
        "runs: white lasts (%) [95 %]".into(),
        "runs: median lifetime (s)".into(),
    ];
    cols.extend(names.iter().map(|n| format!("{n}: lasts (%)")));
    let mut t = Table::new(
        "Existence of the white state, per cell",
        &cols.iter().map(String::as_str).collect::<Vec<_>>(),
    );
    let life = |v: Option<f64>| v.map_or("lasts".into(), |x| format!("{x:.0}"));
    for c in conds {
        for x in &c.cells {
            let mut row = vec![
                c.condition.clone(),
                format!("{}", x.rho),
                format!(
                    "{:.0} [{:.0}, {:.0}]",
                    100.0 * x.survived as f64 / x.runs.max(1) as f64,
                    100.0 * x.interval.0,
                    100.0 * x.interval.1
                ),
                life(x.median_lifetime),
            ];
            for n in &names {
                row.push(
                    x.models
                        .iter()
                        .find(|m| &m.model == n)
                        .map_or("-".into(), |m| format!("{:.0}", 100.0 * m.survives)),
                );
            }
            t.rows.push(row);
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brackets_take_the_last_cell_over_half_and_the_next() {
        let r = [0.1, 0.2, 0.3, 0.4];
        assert_eq!(
            Bracket::of(&r, &[1.0, 0.9, 0.4, 0.6]),
            Bracket {
                last: Some(0.4),
                next: None
            }
        );
        let b = Bracket::of(&r, &[1.0, 0.5, 0.4, 0.0]);
        assert_eq!(
            b,
            Bracket {
                last: Some(0.2),
                next: Some(0.3)
            }
        );
        assert_eq!(b.text(), "(0.2, 0.3]");
        assert!((b.middle().unwrap() - 0.25).abs() < 1e-12);
        let none = Bracket::of(&r, &[0.1, 0.0, 0.0, 0.0]);
        assert_eq!(none.text(), "< 0.1");
        assert_eq!(none.middle(), Some(0.1));
    }
}
