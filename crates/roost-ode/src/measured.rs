//! The semi-empirical FSM model (docs/ODE.md §13): its per-robot rates
//! measured in roost's own aggregates instead of derived from the geometry.
//!
//! Runs of the scenario with no informed robot are stepped with roost-core's
//! World and looked at every `every` ticks. A robot belongs to a site when
//! it is in Stay on it (walk-ins included, as in the FSM model's k). Between
//! two looks, a free robot that now belongs to a site joined it, a member
//! that no longer does left it; each event counts at the k its site held
//! at the first look. The exposure is the free robots' time per site at
//! each k (a free robot can join either site) and the members' time at each
//! k, so that
//!
//! ```text
//! join(k) = joins at k / (free robots × seconds, per site, at k)
//! leave(k) = leaves at k / (members × seconds at k).
//! ```
//!
//! k that the runs visit too little are pooled with their neighbours until
//! the window holds [`MIN_EVENTS`] events; k never visited take ln-linear
//! interpolation between the nearest measured ones (flat beyond).

use roost_core::{Scenario, State, World};
use serde::Serialize;

use crate::fsm::FsmModel;
use crate::master::RateTable;
use crate::OdeError;

/// Events a rate's window must hold before it is used.
pub const MIN_EVENTS: u64 = 10;

/// Event counts and exposures per k, summed over runs.
#[derive(Clone, Debug, Serialize)]
pub struct Measured {
    /// N.
    pub robots: u32,
    /// Runs measured.
    pub runs: u32,
    /// Ticks between looks.
    pub every: u64,
    /// Joins onto a site holding k robots.
    pub joins: Vec<u64>,
    /// Free robots × seconds per site while it held k.
    pub free_time: Vec<f64>,
    /// Leaves from a site holding k robots.
    pub leaves: Vec<u64>,
    /// Members × seconds while their site held k.
    pub rest_time: Vec<f64>,
}

/// One run's counts (a [`Measured`] of one run).
fn measure_run(scenario: &Scenario, seed: u64, every: u64) -> Result<Measured, OdeError> {
    let n = scenario.robots as usize;
    let mut m = Measured {
        robots: scenario.robots,
        runs: 1,
        every,
        joins: vec![0; n + 1],
        free_time: vec![0.0; n + 1],
        leaves: vec![0; n + 1],
        rest_time: vec![0.0; n + 1],
    };
    let mut world = World::new(scenario, seed).map_err(|e| OdeError::NoData {
        why: format!("the measurement's scenario: {e}"),
    })?;
    let sites = &scenario.arena.sites;
    let dt = every as f64 * 0.1;
    // Site of each robot (usize::MAX: free), and each site's count.
    let mut member = vec![usize::MAX; n];
    let mut counts = vec![0usize; sites.len()];
    let mut now = vec![usize::MAX; n];
    let mut t = 0;
    while t + every <= scenario.ticks {
        for _ in 0..every {
            world.step();
        }
        t += every;
        let (xs, ys, st) = (world.xs(), world.ys(), world.states());
        for i in 0..n {
            now[i] = if st[i] == State::Stay {
                sites
                    .iter()
                    .position(|s| s.contains(xs[i], ys[i]))
                    .unwrap_or(usize::MAX)
            } else {
                usize::MAX
            };
        }
        let free = n - counts.iter().sum::<usize>();
        for &k in &counts {
            m.free_time[k] += free as f64 * dt;
            m.rest_time[k] += k as f64 * dt;
        }
        for i in 0..n {
            match (member[i], now[i]) {
                (a, b) if a == b => {}
                (usize::MAX, s) => m.joins[counts[s]] += 1,
                (s, usize::MAX) => m.leaves[counts[s]] += 1,
                // From one site to the other between two looks: a leave
                // and a join.
                (a, b) => {
                    m.leaves[counts[a]] += 1;
                    m.joins[counts[b]] += 1;
                }
            }
        }
        counts.fill(0);
        for i in 0..n {
            member[i] = now[i];
            if now[i] != usize::MAX {
                counts[now[i]] += 1;
            }
        }
    }
    Ok(m)
}

impl Measured {
    /// Measures `runs` runs of `scenario` (seeds 1..=runs), looking every
    /// `every` ticks; the runs go to all cores and are summed in seed
    /// order, so the result does not depend on the thread count.
    /// Errors: a scenario with informed robots or the resting start (the
    /// rates are those of uninformed swarms from the start area: see
    /// [`measuring_scenario`]), no runs, `every` = 0.
    pub fn measure(scenario: &Scenario, runs: u32, every: u64) -> Result<Measured, OdeError> {
        if scenario.informed > 0.0 || !scenario.groups.is_empty() {
            return Err(OdeError::invalid(
                "informed",
                scenario.informed,
                "0: the rates are measured in swarms without informed robots",
            ));
        }
        if let Some(kind) = &scenario.resting_on {
            return Err(OdeError::invalid(
                "resting_on",
                format!("{kind:?}"),
                "none: the rates are measured in swarms that start in the start area",
            ));
        }
        if runs == 0 {
            return Err(OdeError::invalid("runs", runs, "at least 1"));
        }
        if every == 0 {
            return Err(OdeError::invalid("every", every, "at least 1 tick"));
        }
        let threads = std::thread::available_parallelism().map_or(1, |p| p.get());
        let seeds: Vec<u64> = (1..=u64::from(runs)).collect();
        let parts: Vec<Result<Measured, OdeError>> = std::thread::scope(|sc| {
            let handles: Vec<_> = seeds
                .chunks(seeds.len().div_ceil(threads))
                .map(|chunk| {
                    sc.spawn(move || {
                        chunk
                            .iter()
                            .map(|&s| measure_run(scenario, s, every))
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().expect("a measuring thread panicked"))
                .collect()
        });
        let mut total: Option<Measured> = None;
        for part in parts {
            let p = part?;
            match &mut total {
                None => total = Some(p),
                Some(t) => {
                    t.runs += 1;
                    for k in 0..t.joins.len() {
                        t.joins[k] += p.joins[k];
                        t.leaves[k] += p.leaves[k];
                        t.free_time[k] += p.free_time[k];
                        t.rest_time[k] += p.rest_time[k];
                    }
                }
            }
        }
        Ok(total.expect("at least one run"))
    }

    /// The measured rates over k = 0..=N, pooled and interpolated where
    /// the runs saw too little (module docs).
    pub fn table(&self) -> RateTable {
        RateTable {
            join: pooled(&self.joins, &self.free_time),
            leave: pooled(&self.leaves, &self.rest_time),
        }
    }

    /// The FSM model with these rates: the derived model's ν and k grid,
    /// its join probability p_J(k) = join(k)/ν and its leaving rate
    /// replaced by the measured ones (then smoothed and made monotone as
    /// every FSM model is).
    pub fn model(&self, derived: &FsmModel) -> Result<FsmModel, OdeError> {
        let t = self.table();
        let mut d = derived.derivation.clone();
        let at = |v: &[f64], k: u32| v[(k as usize).min(v.len() - 1)];
        d.join =
            d.ks.iter()
                .map(|&k| at(&t.join, k) / d.encounter_rate)
                .collect();
        d.leave = d.ks.iter().map(|&k| at(&t.leave, k)).collect();
        FsmModel::from_derivation(d)
    }
}

/// The scenario the rates of `scenario` are measured in: its arena,
/// controller and swarm size, without informed robots, every robot
/// starting in the start area.
pub fn measuring_scenario(scenario: &Scenario) -> Scenario {
    Scenario {
        informed: 0.0,
        groups: Vec::new(),
        resting_on: None,
        ..scenario.clone()
    }
}

/// The semi-empirical model of `scenario`: `derived` (its derived model)
/// with the rates measured in `runs` runs of [`measuring_scenario`],
/// looked at every `every` ticks.
pub fn semi_empirical(
    scenario: &Scenario,
    derived: &FsmModel,
    runs: u32,
    every: u64,
) -> Result<FsmModel, OdeError> {
    Measured::measure(&measuring_scenario(scenario), runs, every)?.model(derived)
}

/// events/exposure per k, each k's window widened symmetrically until it
/// holds [`MIN_EVENTS`] events (or covers every k with exposure); k with
/// no exposure interpolated in ln between measured neighbours.
fn pooled(events: &[u64], exposure: &[f64]) -> Vec<f64> {
    let n = events.len();
    let mut out: Vec<Option<f64>> = vec![None; n];
    let seen: Vec<usize> = (0..n).filter(|&k| exposure[k] > 0.0).collect();
    let total: u64 = events.iter().sum();
    for (pos, &k) in seen.iter().enumerate() {
        let (mut lo, mut hi) = (pos, pos);
        let sum = |lo: usize, hi: usize| {
            seen[lo..=hi]
                .iter()
                .fold((0u64, 0.0), |(e, x), &j| (e + events[j], x + exposure[j]))
        };
        let mut acc = sum(lo, hi);
        while acc.0 < MIN_EVENTS.min(total) && (lo > 0 || hi + 1 < seen.len()) {
            lo = lo.saturating_sub(1);
            hi = (hi + 1).min(seen.len() - 1);
            acc = sum(lo, hi);
        }
        if acc.0 > 0 {
            out[k] = Some(acc.0 as f64 / acc.1);
        }
    }
    let known: Vec<(usize, f64)> = out
        .iter()
        .enumerate()
        .filter_map(|(k, v)| v.map(|r| (k, r)))
        .collect();
    (0..n)
        .map(|k| {
            if let Some(v) = out[k] {
                return v;
            }
            let right = known.iter().position(|&(j, _)| j > k);
            match right {
                None => known.last().map_or(0.0, |&(_, v)| v),
                Some(0) => known[0].1,
                Some(r) => {
                    let ((k0, v0), (k1, v1)) = (known[r - 1], known[r]);
                    let f = (k - k0) as f64 / (k1 - k0) as f64;
                    (v0.ln() + f * (v1.ln() - v0.ln())).exp()
                }
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pooling_widens_thin_windows_and_interpolates_gaps() {
        // k = 0: 100 events in 10 s; k = 1: 1 event in 1 s (pooled with
        // its neighbours); k = 2: unseen; k = 3: 40 in 10; k = 4: 30 in 10.
        let ev = [100, 1, 0, 40, 30];
        let ex = [10.0, 1.0, 0.0, 10.0, 10.0];
        let r = pooled(&ev, &ex);
        assert_eq!(r[0], 10.0);
        assert!((r[1] - 141.0 / 21.0).abs() < 1e-12, "{r:?}");
        assert!((r[3] - 4.0).abs() < 1e-12);
        assert!((r[4] - 3.0).abs() < 1e-12);
        // k = 2 between k = 1 and 3, in ln.
        assert!((r[2] - (r[1] * r[3]).sqrt()).abs() < 1e-12, "{r:?}");
    }

    #[test]
    fn events_and_exposures_add_up_and_informed_swarms_are_refused() {
        use roost_core::{Experiment, Profile};
        let sc = Scenario {
            ticks: 30_000,
            ..Scenario::preset(Experiment::I, 4, 0.0, Profile::Argos2018).unwrap()
        };
        let m = Measured::measure(&sc, 2, 10).unwrap();
        // Every leave follows a join of the same robot.
        let (j, l): (u64, u64) = (m.joins.iter().sum(), m.leaves.iter().sum());
        assert!(j >= l && j - l <= 8, "joins {j}, leaves {l}");
        assert!(j > 0);
        // Exposure adds up to robots × seconds × runs (free robots count
        // once per site, and there are two sites).
        let free: f64 = m.free_time.iter().sum::<f64>() / 2.0;
        let rest: f64 = m.rest_time.iter().sum::<f64>();
        let whole = 4.0 * 3000.0 * 2.0;
        assert!(
            ((free + rest) - whole).abs() < 1e-6 * whole,
            "{free} + {rest}"
        );
        let t = m.table();
        assert!(
            t.join.iter().all(|v| v.is_finite() && *v > 0.0),
            "{:?}",
            t.join
        );
        let e = Measured::measure(
            &Scenario::preset(Experiment::I, 4, 0.5, Profile::Argos2018).unwrap(),
            1,
            10,
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("informed = 0.5"), "{e}");
    }
}
