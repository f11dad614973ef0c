//! The stochastic version of the site models (docs/ODE.md §13): the master
//! equation of the robot counts on the two sites of arena I, solved exactly
//! by uniformisation, and a Gillespie simulation of the same chain that
//! checks it.
//!
//! A free robot joins a site that holds k robots at the rate `join(k)`, and
//! each of the k leaves it at the rate `leave(k)`. These are the per-robot
//! rates of the deterministic models ([`FsmModel::rates_at`]; the Amé
//! model's μ(1 − k/S) and ε/(1 + γ(k/S)²), [`Ame`]), so the chain's drift
//! divided by N is the ODE's right-hand side at every state, and the ODE is
//! the chain's mean-field limit (tested). Informed robots never join white.
//! [`Pool::Mixed`] gives white the share 1 − ρ_I of every free robot, the
//! approximation A6 of the FSM and paper models (states (k_b, k_w): 231 at
//! N = 20, 5,151 at N = 100); [`Pool::Exact`] counts the informed apart, the
//! finite-N form of the two-population variant (docs/ODE.md §2).
//!
//! Uniformisation (Jensen's method): with Λ at least every state's exit
//! rate, P = I + Q/Λ is a stochastic matrix and
//! p(t) = Σ_n Poisson(n; Λt) p(0) Pⁿ, summed here in steps of Λ·Δt ≤ 500 so
//! that e^(−Λ·Δt) stays a normal double, each to a Poisson tail below 1e-13.

use roost_core::metrics::{over_90, CONSENSUS_FRACTION};
use roost_core::rng::Pcg32;
use serde::Serialize;

use crate::fsm::FsmModel;
use crate::model::Params;
use crate::OdeError;

/// Per-robot rates of one site as functions of the k robots already on it.
pub trait SiteRates {
    /// The swarm size N.
    fn robots(&self) -> u32;
    /// Rate (1/s) at which one free robot joins a site holding k robots.
    fn join(&self, k: u32) -> f64;
    /// Rate (1/s) at which one of the k robots on a site leaves it.
    fn leave(&self, k: u32) -> f64;
}

impl SiteRates for FsmModel {
    fn robots(&self) -> u32 {
        self.robots
    }
    fn join(&self, k: u32) -> f64 {
        self.rates_at(f64::from(k)).0
    }
    fn leave(&self, k: u32) -> f64 {
        self.rates_at(f64::from(k)).1
    }
}

/// The Amé model (docs/MODEL.md §7) in robot counts: capacity S = σN.
#[derive(Clone, Copy, Debug)]
pub struct Ame {
    /// μ, ε, γ, σ.
    pub params: Params,
    /// N.
    pub robots: u32,
}

impl SiteRates for Ame {
    fn robots(&self) -> u32 {
        self.robots
    }
    fn join(&self, k: u32) -> f64 {
        let s = self.params.sigma * f64::from(self.robots);
        self.params.mu * (1.0 - f64::from(k) / s).max(0.0)
    }
    fn leave(&self, k: u32) -> f64 {
        let z = f64::from(k) / (self.params.sigma * f64::from(self.robots));
        self.params.eps / (1.0 + self.params.gamma * z * z)
    }
}

/// Rates as tables over k = 0..=N: any rates evaluated once (what
/// `roost ode master` reports in master.json), or rates given by hand.
#[derive(Clone, Debug, Serialize)]
pub struct RateTable {
    /// `join[k]`, 1/s.
    pub join: Vec<f64>,
    /// `leave[k]`, 1/s (`leave[0]` unused).
    pub leave: Vec<f64>,
}

impl RateTable {
    /// The table of any rates.
    pub fn of(r: &impl SiteRates) -> RateTable {
        let n = r.robots();
        RateTable {
            join: (0..=n).map(|k| r.join(k)).collect(),
            leave: (0..=n).map(|k| r.leave(k)).collect(),
        }
    }
}

impl SiteRates for RateTable {
    fn robots(&self) -> u32 {
        (self.join.len() - 1) as u32
    }
    fn join(&self, k: u32) -> f64 {
        self.join[k as usize]
    }
    fn leave(&self, k: u32) -> f64 {
        self.leave[k as usize]
    }
}

/// Which free robots white can recruit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Pool {
    /// The share 1 − ρ_I of all free robots (A6): states (k_b, k_w).
    #[default]
    Mixed,
    /// The free non-informed robots, counted: states (informed on black,
    /// non-informed on black, on white).
    Exact,
}

impl Pool {
    /// Every pool.
    pub const ALL: [Pool; 2] = [Pool::Mixed, Pool::Exact];

    /// Parses [`Pool::name`]; "both" gives both pools. Errors name the
    /// field `pool`.
    pub fn parse(name: &str) -> Result<Vec<Pool>, OdeError> {
        match name {
            "both" => Ok(Pool::ALL.to_vec()),
            _ => Pool::ALL
                .into_iter()
                .find(|p| p.name() == name)
                .map(|p| vec![p])
                .ok_or_else(|| OdeError::invalid("pool", name, "mixed, exact or both")),
        }
    }

    /// The name on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Pool::Mixed => "mixed",
            Pool::Exact => "exact",
        }
    }
}

/// Largest chain the solver builds: about 130 bytes a state.
pub const MAX_STATES: usize = 3_000_000;
const BYTES_PER_STATE: usize = 130;
const CHUNK: f64 = 500.0;
const TAIL: f64 = 1e-13;
/// Probabilities below this do not spread (their outflow is dropped): at
/// most 1e-30 × states × steps of mass, far below the Poisson tail, and
/// most states of a chain hold less for most of its course.
const NEGLIGIBLE: f64 = 1e-30;

/// Number of states of the chain for N robots of which `informed` are
/// informed.
pub fn state_count(robots: u32, informed: u32, pool: Pool) -> usize {
    let tri = |m: u32| (m as usize + 1) * (m as usize + 2) / 2;
    match pool {
        Pool::Mixed => tri(robots),
        Pool::Exact => (informed as usize + 1) * tri(robots - informed),
    }
}

/// The chain's number of states, or the error that names N, that number
/// and its memory when it is over [`MAX_STATES`].
pub fn check_size(robots: u32, informed: u32, pool: Pool) -> Result<usize, OdeError> {
    let count = state_count(robots, informed.min(robots), pool);
    if count > MAX_STATES {
        return Err(OdeError::invalid(
            "robots",
            robots,
            format!(
                "a chain the exact solver can hold: N = {robots} with the {} pool has {count} states, about {} MB, over its limit of {MAX_STATES} states",
                pool.name(),
                count * BYTES_PER_STATE / 1_000_000
            ),
        ));
    }
    Ok(count)
}

/// Checks a forecast's length (seconds, > 0) and its grid of times (at
/// least one), naming the field.
pub fn check_horizon(duration: f64, grid: usize) -> Result<(), OdeError> {
    if !(duration.is_finite() && duration > 0.0) {
        return Err(OdeError::invalid(
            "duration",
            duration,
            "a time in seconds, > 0",
        ));
    }
    if grid == 0 {
        return Err(OdeError::invalid("grid", grid, "at least 1 time"));
    }
    Ok(())
}

/// The continuous-time Markov chain of the counts, as a sparse matrix of
/// transition rates.
#[derive(Clone, Debug)]
pub struct Chain {
    robots: u32,
    informed: u32,
    pool: Pool,
    /// (informed on black, non-informed on black, on white); under
    /// [`Pool::Mixed`] the first is 0 and the second is k_b.
    states: Vec<[u16; 3]>,
    /// Transitions out of state s: `first[s]..first[s + 1]`.
    first: Vec<u32>,
    to: Vec<u32>,
    rate: Vec<f64>,
    /// Total exit rate of each state.
    exit: Vec<f64>,
    /// The uniformisation rate Λ: a little over the largest exit rate.
    lambda: f64,
}

/// How a chain's distribution is reported: counts on black and white.
#[derive(Clone, Debug, Serialize)]
pub struct Forecast {
    /// N.
    pub robots: u32,
    /// Informed robots.
    pub informed: u32,
    /// The pool.
    pub pool: Pool,
    /// Length of the forecast, s.
    pub duration: f64,
    /// P(k_b = b, k_w = w) at the end, row-major: index b·(N + 1) + w.
    pub counts: Vec<f64>,
    /// Times of `reached`, s.
    pub times: Vec<f64>,
    /// P(the chain has been in a target state by then): from the empty
    /// arena ([`Chain::forecast`]), a site with more than 90 % of N.
    pub reached: Vec<f64>,
}

impl Forecast {
    fn sum_where(&self, keep: impl Fn(usize, usize) -> bool) -> f64 {
        let m = self.robots as usize + 1;
        let mut s = 0.0;
        for (i, p) in self.counts.iter().enumerate() {
            if keep(i / m, i % m) {
                s += p;
            }
        }
        s
    }

    /// P(more than 90 % of N on black at the end).
    pub fn p_black(&self) -> f64 {
        let limit = CONSENSUS_FRACTION * f64::from(self.robots);
        self.sum_where(|b, _| b as f64 > limit)
    }

    /// P(more than 90 % of N on white at the end).
    pub fn p_white(&self) -> f64 {
        self.p_white_over(CONSENSUS_FRACTION * f64::from(self.robots))
    }

    /// P(more than `count` robots on white at the end).
    pub fn p_white_over(&self, count: f64) -> f64 {
        self.sum_where(|_, w| w as f64 > count)
    }

    /// P(more than 90 % of N on one site at the end).
    pub fn p_consensus(&self) -> f64 {
        self.p_black() + self.p_white()
    }

    /// P(max(k_b, k_w) = k) at the end, k = 0..=N.
    pub fn largest(&self) -> Vec<f64> {
        let m = self.robots as usize + 1;
        let mut out = vec![0.0; m];
        for (i, p) in self.counts.iter().enumerate() {
            out[(i / m).max(i % m)] += p;
        }
        out
    }

    /// P(k_b = k) at the end, k = 0..=N.
    pub fn black(&self) -> Vec<f64> {
        let m = self.robots as usize + 1;
        let mut out = vec![0.0; m];
        for (i, p) in self.counts.iter().enumerate() {
            out[i / m] += p;
        }
        out
    }

    /// Mean (φ_b, φ_w) at the end.
    pub fn mean_phi(&self) -> (f64, f64) {
        let m = self.robots as usize + 1;
        let n = f64::from(self.robots);
        let (mut b, mut w) = (0.0, 0.0);
        for (i, p) in self.counts.iter().enumerate() {
            b += p * (i / m) as f64;
            w += p * (i % m) as f64;
        }
        (b / n, w / n)
    }

    /// The time by which half the runs have reached a > 90 % aggregate
    /// (linear between grid times), or `None` if fewer than half do.
    pub fn median_time(&self) -> Option<f64> {
        self.time_quantile(0.5)
    }

    /// The q-quantile of the time to a > 90 % aggregate, as
    /// [`Forecast::median_time`].
    pub fn time_quantile(&self, q: f64) -> Option<f64> {
        let mut prev = (0.0, 0.0);
        for (&t, &f) in self.times.iter().zip(&self.reached) {
            if f >= q {
                let (t0, f0) = prev;
                return Some(if f > f0 {
                    t0 + (t - t0) * (q - f0) / (f - f0)
                } else {
                    t
                });
            }
            prev = (t, f);
        }
        None
    }
}

/// One Gillespie path: the counts at the end and when a > 90 % aggregate
/// first formed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Path {
    /// k_b at the end.
    pub black: u32,
    /// k_w at the end.
    pub white: u32,
    /// First time the largest site held more than 90 % of N, s.
    pub reached: Option<f64>,
}

impl Chain {
    /// The chain of `rates` with `informed` of its N robots informed.
    /// Errors: more informed robots than N, rates that are negative or not
    /// finite, or a chain over [`MAX_STATES`] (with its memory estimate).
    pub fn new(rates: &impl SiteRates, informed: u32, pool: Pool) -> Result<Chain, OdeError> {
        let n = rates.robots();
        if informed > n {
            return Err(OdeError::invalid(
                "informed",
                informed,
                format!("at most the swarm size N = {n}"),
            ));
        }
        if n > u32::from(u16::MAX) {
            return Err(OdeError::invalid("robots", n, "at most 65535"));
        }
        let count = check_size(n, informed, pool)?;
        let table = RateTable::of(rates);
        for (name, v) in [("join", &table.join), ("leave", &table.leave)] {
            if let Some((k, x)) = v
                .iter()
                .enumerate()
                .find(|(_, x)| !(x.is_finite() && **x >= 0.0))
            {
                return Err(OdeError::invalid(
                    name,
                    x,
                    format!("a finite rate >= 0 at k = {k}"),
                ));
            }
        }
        // Informed robots of the Mixed pool are not tracked apart.
        let (ni, nu) = match pool {
            Pool::Mixed => (0u32, n),
            Pool::Exact => (informed, n - informed),
        };
        let white_share = f64::from(n - informed) / f64::from(n.max(1));
        let side = nu as usize + 1;
        let mut index = vec![u32::MAX; (ni as usize + 1) * side * side];
        let key = |i: u32, u: u32, w: u32| (i as usize * side + u as usize) * side + w as usize;
        let mut states = Vec::with_capacity(count);
        for i in 0..=ni {
            for u in 0..=nu {
                for w in 0..=nu - u {
                    index[key(i, u, w)] = states.len() as u32;
                    states.push([i as u16, u as u16, w as u16]);
                }
            }
        }
        let mut first = Vec::with_capacity(count + 1);
        let mut to = Vec::with_capacity(count * 4);
        let mut rate = Vec::with_capacity(count * 4);
        let mut exit = Vec::with_capacity(count);
        for s in &states {
            first.push(to.len() as u32);
            let (i, u, w) = (u32::from(s[0]), u32::from(s[1]), u32::from(s[2]));
            let b = i + u;
            let mut total = 0.0;
            let mut push = |target: usize, r: f64| {
                if r > 0.0 {
                    to.push(index[target]);
                    rate.push(r);
                    total += r;
                }
            };
            let (jb, jw) = (table.join[b as usize], table.join[w as usize]);
            match pool {
                Pool::Mixed => {
                    let free = f64::from(n - b - w);
                    if b + w < n {
                        push(key(0, u + 1, w), free * jb);
                        push(key(0, u, w + 1), free * white_share * jw);
                    }
                }
                Pool::Exact => {
                    let free_i = f64::from(ni - i);
                    let free_u = f64::from(nu - u - w);
                    if i < ni {
                        push(key(i + 1, u, w), free_i * jb);
                    }
                    if u + w < nu {
                        push(key(i, u + 1, w), free_u * jb);
                        push(key(i, u, w + 1), free_u * jw);
                    }
                }
            }
            if i > 0 {
                push(key(i - 1, u, w), f64::from(i) * table.leave[b as usize]);
            }
            if u > 0 {
                push(key(i, u - 1, w), f64::from(u) * table.leave[b as usize]);
            }
            if w > 0 {
                push(key(i, u, w - 1), f64::from(w) * table.leave[w as usize]);
            }
            exit.push(total);
        }
        first.push(to.len() as u32);
        let lambda = exit.iter().copied().fold(0.0, f64::max) * 1.02;
        Ok(Chain {
            robots: n,
            informed,
            pool,
            states,
            first,
            to,
            rate,
            exit,
            lambda,
        })
    }

    /// Number of states.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Whether the chain has no states (never: N = 0 has one).
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// (k_b, k_w) of state s.
    pub fn counts(&self, s: usize) -> (u32, u32) {
        let [i, u, w] = self.states[s];
        (u32::from(i) + u32::from(u), u32::from(w))
    }

    /// (informed on black, non-informed on black, on white) of state s.
    pub fn state(&self, s: usize) -> [u32; 3] {
        self.states[s].map(u32::from)
    }

    /// The transitions out of state s: (target state, rate).
    pub fn transitions(&self, s: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.first[s] as usize..self.first[s + 1] as usize;
        self.to[r.clone()]
            .iter()
            .zip(&self.rate[r])
            .map(|(&t, &q)| (t as usize, q))
    }

    /// Whether state s has a site with more than 90 % of N.
    pub fn is_consensus(&self, s: usize) -> bool {
        let (b, w) = self.counts(s);
        over_90(&[b, w], self.robots)
    }

    /// p ← p·P with P = I + Q/Λ; absorbing states keep their mass.
    fn step(&self, p: &[f64], out: &mut [f64], lambda: f64, absorbing: Option<&[bool]>) {
        for (s, (o, &x)) in out.iter_mut().zip(p).enumerate() {
            *o = if absorbing.is_some_and(|a| a[s]) {
                x
            } else {
                x * (1.0 - self.exit[s] / lambda)
            };
        }
        for (s, &x) in p.iter().enumerate() {
            if x < NEGLIGIBLE || absorbing.is_some_and(|a| a[s]) {
                continue;
            }
            let f = x / lambda;
            for k in self.first[s] as usize..self.first[s + 1] as usize {
                out[self.to[k] as usize] += f * self.rate[k];
            }
        }
    }

    /// Advances the distribution p by t seconds (absorbing states, if
    /// given, keep what reaches them).
    pub fn advance(&self, p: &mut [f64], t: f64, absorbing: Option<&[bool]>) {
        let lambda = self.lambda;
        if lambda <= 0.0 || t <= 0.0 {
            return;
        }
        let chunks = (lambda * t / CHUNK).ceil().max(1.0);
        let l = lambda * t / chunks;
        let mut term = vec![0.0; p.len()];
        let mut next = vec![0.0; p.len()];
        let mut acc = vec![0.0; p.len()];
        for _ in 0..chunks as u64 {
            let mut w = (-l).exp();
            let mut cum = w;
            term.copy_from_slice(p);
            for (a, &x) in acc.iter_mut().zip(p.iter()) {
                *a = w * x;
            }
            let mut n = 0.0;
            let cap = l + 60.0 * l.sqrt() + 60.0;
            while (1.0 - cum > TAIL || n < l) && n < cap {
                n += 1.0;
                self.step(&term, &mut next, lambda, absorbing);
                std::mem::swap(&mut term, &mut next);
                w *= l / n;
                cum += w;
                for (a, &x) in acc.iter_mut().zip(&term) {
                    *a += w * x;
                }
            }
            p.copy_from_slice(&acc);
        }
    }

    /// From the empty arena: the counts at `duration` and the distribution
    /// of the time to a > 90 % aggregate on `grid` equally spaced times.
    pub fn forecast(&self, duration: f64, grid: usize) -> Result<Forecast, OdeError> {
        let consensus: Vec<bool> = (0..self.len()).map(|s| self.is_consensus(s)).collect();
        self.forecast_from(0, duration, grid, &consensus)
    }

    /// The state (informed on black, non-informed on black, on white), if
    /// the chain has it.
    pub fn index_of(&self, state: [u32; 3]) -> Option<usize> {
        let key = state.map(|v| u16::try_from(v).unwrap_or(u16::MAX));
        // States are enumerated in lexicographic order.
        self.states.binary_search(&key).ok()
    }

    /// From state `start`: the counts at `duration`, and on `grid` equally
    /// spaced times the probability of having been in a state of `target`
    /// (the first passage's distribution function).
    pub fn forecast_from(
        &self,
        start: usize,
        duration: f64,
        grid: usize,
        target: &[bool],
    ) -> Result<Forecast, OdeError> {
        check_horizon(duration, grid)?;
        let at_start = || {
            let mut p = vec![0.0; self.len()];
            p[start] = 1.0;
            p
        };
        let mut p = at_start();
        self.advance(&mut p, duration, None);
        let m = self.robots as usize + 1;
        let mut counts = vec![0.0; m * m];
        for (s, &x) in p.iter().enumerate() {
            let (b, w) = self.counts(s);
            counts[b as usize * m + w as usize] += x;
        }
        let mut q = at_start();
        let dt = duration / grid as f64;
        let mut times = Vec::with_capacity(grid);
        let mut reached = Vec::with_capacity(grid);
        for g in 1..=grid {
            self.advance(&mut q, dt, Some(target));
            times.push(dt * g as f64);
            reached.push(
                q.iter()
                    .zip(target)
                    .filter(|(_, &a)| a)
                    .map(|(x, _)| x)
                    .sum::<f64>()
                    .min(1.0),
            );
        }
        Ok(Forecast {
            robots: self.robots,
            informed: self.informed,
            pool: self.pool,
            duration,
            counts,
            times,
            reached,
        })
    }

    /// One path of the chain from the empty arena over `duration` seconds
    /// (Gillespie's direct method).
    pub fn gillespie(&self, duration: f64, rng: &mut Pcg32) -> Path {
        let mut s = 0usize;
        let mut t = 0.0;
        let mut reached = self.is_consensus(s).then_some(0.0);
        loop {
            let total = self.exit[s];
            if total <= 0.0 {
                break;
            }
            // 1 − U is in (0, 1]: the logarithm is finite.
            t += -(1.0 - rng.uniform()).ln() / total;
            if t > duration {
                break;
            }
            let mut pick = rng.uniform() * total;
            let mut next = None;
            for (target, r) in self.transitions(s) {
                next = Some(target);
                if pick < r {
                    break;
                }
                pick -= r;
            }
            s = next.unwrap_or(s);
            if reached.is_none() && self.is_consensus(s) {
                reached = Some(t);
            }
        }
        let (black, white) = self.counts(s);
        Path {
            black,
            white,
            reached,
        }
    }

    /// The chain's drift at state s divided by N: the expected rate of
    /// change of the fractions, in the order of [`Chain::state`].
    pub fn drift(&self, s: usize) -> [f64; 3] {
        let here = self.state(s);
        let n = f64::from(self.robots);
        let mut d = [0.0; 3];
        for (t, r) in self.transitions(s) {
            let there = self.state(t);
            for k in 0..3 {
                d[k] += r * (f64::from(there[k]) - f64::from(here[k])) / n;
            }
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::{integrate, Tolerances};
    use crate::model::{Model, ModelKind};
    use crate::System;

    /// Constant per-robot rates: robots are independent.
    struct Constant {
        n: u32,
        join: f64,
        leave: f64,
    }

    impl SiteRates for Constant {
        fn robots(&self) -> u32 {
            self.n
        }
        fn join(&self, _: u32) -> f64 {
            self.join
        }
        fn leave(&self, _: u32) -> f64 {
            self.leave
        }
    }

    fn binomial(n: u32, k: u32, p: f64) -> f64 {
        let mut c = 1.0;
        for j in 0..k {
            c *= f64::from(n - j) / f64::from(j + 1);
        }
        c * p.powi(k as i32) * (1.0 - p).powi((n - k) as i32)
    }

    #[test]
    fn state_counts_are_those_of_the_issue() {
        assert_eq!(state_count(20, 0, Pool::Mixed), 231);
        assert_eq!(state_count(100, 0, Pool::Mixed), 5151);
        assert_eq!(state_count(100, 0, Pool::Exact), 5151);
        let a = Ame {
            params: Params::default(),
            robots: 20,
        };
        assert_eq!(Chain::new(&a, 4, Pool::Mixed).unwrap().len(), 231);
        assert_eq!(Chain::new(&a, 4, Pool::Exact).unwrap().len(), 5 * 153);
    }

    #[test]
    fn independent_robots_give_the_binomial_law() {
        // All informed: white recruits nobody, and each robot is on black
        // with p(t) = a/(a + e) (1 − e^−(a+e)t), independently.
        let (a, e, t) = (0.003, 0.01, 150.0);
        let r = Constant {
            n: 30,
            join: a,
            leave: e,
        };
        for pool in [Pool::Mixed, Pool::Exact] {
            let f = Chain::new(&r, 30, pool).unwrap().forecast(t, 1).unwrap();
            let p = a / (a + e) * (1.0 - (-(a + e) * t).exp());
            for (k, got) in f.black().iter().enumerate() {
                let want = binomial(30, k as u32, p);
                assert!(
                    (got - want).abs() < 1e-11,
                    "{pool:?} k = {k}: {got} vs {want}"
                );
            }
            assert!(f.p_white() == 0.0);
        }
    }

    #[test]
    fn the_uninformed_swarm_is_symmetric_at_every_time() {
        let a = Ame {
            params: Params {
                mu: 0.01,
                ..Params::default()
            },
            robots: 20,
        };
        for pool in [Pool::Mixed, Pool::Exact] {
            let f = Chain::new(&a, 0, pool)
                .unwrap()
                .forecast(3000.0, 3)
                .unwrap();
            let m = 21;
            for b in 0..m {
                for w in 0..m {
                    let (x, y) = (f.counts[b * m + w], f.counts[w * m + b]);
                    assert!((x - y).abs() <= 1e-12 * x.max(1e-300), "{b},{w}: {x} {y}");
                }
            }
            assert!((f.p_black() - f.p_white()).abs() < 1e-12);
            assert!((f.counts.iter().sum::<f64>() - 1.0).abs() < 1e-10);
        }
    }

    #[test]
    fn the_drift_is_the_odes_right_hand_side() {
        let params = Params {
            mu: 0.002,
            eps: 0.02,
            gamma: 300.0,
            sigma: 1.5,
        };
        let n = 24;
        let a = Ame { params, robots: n };
        for informed in [0, 6, 24] {
            let rho = f64::from(informed) / f64::from(n);
            for (pool, kind) in [
                (Pool::Mixed, ModelKind::Paper),
                (Pool::Exact, ModelKind::TwoPopulation),
            ] {
                let chain = Chain::new(&a, informed, pool).unwrap();
                let model = Model::new(kind, params).unwrap();
                for s in 0..chain.len() {
                    let [i, u, w] = chain.state(s).map(|x| f64::from(x) / f64::from(n));
                    let u_ode = match pool {
                        Pool::Mixed => [u, w, 0.0],
                        Pool::Exact => [i, u, w],
                    };
                    let want = model.rhs(&u_ode, rho);
                    let got = chain.drift(s);
                    let got = match pool {
                        Pool::Mixed => [got[1], got[2], 0.0],
                        Pool::Exact => got,
                    };
                    for k in 0..3 {
                        assert!(
                            (got[k] - want[k]).abs() < 1e-14,
                            "{pool:?} rho {rho} state {s}: {got:?} vs {want:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_mean_approaches_the_ode_as_n_grows() {
        // Kurtz: |E φ(t) − φ_ODE(t)| = O(1/N) on a finite horizon.
        let params = Params {
            mu: 0.004,
            eps: 0.02,
            gamma: 200.0,
            sigma: 2.0,
        };
        let (rho, t) = (0.5, 600.0);
        let model = Model::new(ModelKind::Paper, params).unwrap();
        let traj = integrate(&model, &[0.0; 3], rho, t, &Tolerances::default()).unwrap();
        let end = traj.u.last().unwrap();
        let mut errors = Vec::new();
        for n in [10u32, 40, 160] {
            let chain = Chain::new(&Ame { params, robots: n }, n / 2, Pool::Mixed).unwrap();
            let (b, w) = chain.forecast(t, 1).unwrap().mean_phi();
            errors.push((b - end[0]).abs() + (w - end[1]).abs());
        }
        assert!(
            errors[1] < errors[0] / 2.5 && errors[2] < errors[1] / 2.5,
            "{errors:?}"
        );
        assert!(errors[2] < 0.01, "{errors:?}");
    }

    #[test]
    fn gillespie_paths_follow_the_exact_distribution() {
        let a = Ame {
            params: Params {
                mu: 0.01,
                eps: 0.05,
                gamma: 400.0,
                sigma: 2.0,
            },
            robots: 12,
        };
        let chain = Chain::new(&a, 3, Pool::Exact).unwrap();
        let t = 2000.0;
        let f = chain.forecast(t, 8).unwrap();
        let runs = 20_000;
        let mut rng = Pcg32::new(7, 1);
        let mut largest = [0u32; 13];
        let mut reached = [0u32; 8];
        for _ in 0..runs {
            let p = chain.gillespie(t, &mut rng);
            largest[p.black.max(p.white) as usize] += 1;
            if let Some(at) = p.reached {
                for (g, &tg) in f.times.iter().enumerate() {
                    if at <= tg {
                        reached[g] += 1;
                    }
                }
            }
        }
        let check = |what: &str, got: u32, p: f64| {
            let sd = (p * (1.0 - p) / f64::from(runs)).sqrt();
            let share = f64::from(got) / f64::from(runs);
            assert!(
                (share - p).abs() <= 4.5 * sd + 1e-9,
                "{what}: {share} vs {p} (sd {sd})"
            );
        };
        for (k, (&got, p)) in largest.iter().zip(f.largest()).enumerate() {
            check(&format!("largest = {k}"), got, p);
        }
        for (g, &got) in reached.iter().enumerate() {
            check(&format!("reached by {}", f.times[g]), got, f.reached[g]);
        }
        assert!(f.reached[7] > 0.2 && f.reached[7] < 0.95, "{:?}", f.reached);
    }

    #[test]
    fn a_chain_too_large_is_refused_with_its_size() {
        let a = Ame {
            params: Params::default(),
            robots: 3000,
        };
        let e = Chain::new(&a, 0, Pool::Mixed).unwrap_err().to_string();
        assert!(
            e.starts_with("robots = 3000:") && e.contains("4504501 states") && e.contains("MB"),
            "{e}"
        );
        let e = Chain::new(&a, 3001, Pool::Mixed).unwrap_err().to_string();
        assert!(e.starts_with("informed = 3001"), "{e}");
    }
}
