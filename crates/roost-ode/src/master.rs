//! The stochastic version of the site models (docs/ODE.md §13): the master
//! equation of the robot counts on the sites of an arena (arena I's two, or
//! any number: [`Chain::on_sites`], with exchangeable sites lumped), solved
//! exactly by uniformisation, and a Gillespie simulation of the same chain
//! that checks it.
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

/// One site of the chain's arena.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub struct SiteSpec {
    /// Black sites recruit every free robot; white ones only the
    /// non-informed.
    pub black: bool,
    /// Index of the site's rates in the chain's tables. Sites of one kind
    /// with the same rates are exchangeable, and the chain keeps one state
    /// per set of their counts (an exact lumping).
    pub rates: usize,
}

/// Arena I: one black and one white site with the same rates.
pub const ARENA_I: [SiteSpec; 2] = [
    SiteSpec {
        black: true,
        rates: 0,
    },
    SiteSpec {
        black: false,
        rates: 0,
    },
];

/// Largest chain the solver builds (memory: [`bytes_per_state`]).
pub const MAX_STATES: usize = 3_000_000;
const CHUNK: f64 = 500.0;
const TAIL: f64 = 1e-13;
/// Probabilities below this do not spread (their outflow is dropped): at
/// most 1e-30 × states × steps of mass, far below the Poisson tail, and
/// most states of a chain hold less for most of its course.
const NEGLIGIBLE: f64 = 1e-30;

/// Memory of one state: its counts, two transitions per site, its exit
/// rate and the solver's four vectors; about 130 bytes in arena I.
pub fn bytes_per_state(sites: &[SiteSpec]) -> usize {
    let columns: usize = sites.iter().map(|s| if s.black { 2 } else { 1 }).sum();
    80 + 2 * columns + 24 * sites.len()
}

fn choose(n: u64, k: u64) -> f64 {
    (0..k).fold(1.0, |c, j| c * (n - j) as f64 / (j + 1) as f64)
}

/// Number of states of the chain for N robots of which `informed` are
/// informed, in arena I.
pub fn state_count(robots: u32, informed: u32, pool: Pool) -> usize {
    estimated_states(&ARENA_I, robots, informed, pool)
}

/// Number of states of the chain on `sites`: exact when no two sites are
/// exchangeable, else the count before lumping divided by the orders of
/// each set of exchangeable sites (a little under the true count).
pub fn estimated_states(sites: &[SiteSpec], robots: u32, informed: u32, pool: Pool) -> usize {
    let m = sites.len() as u64;
    let blacks = sites.iter().filter(|s| s.black).count() as u64;
    let (ni, nu) = (
        u64::from(informed.min(robots)),
        u64::from(robots - informed.min(robots)),
    );
    let raw = match pool {
        Pool::Mixed => choose(u64::from(robots) + m, m),
        Pool::Exact => choose(ni + blacks, blacks) * choose(nu + m, m),
    };
    let mut sorted = sites.to_vec();
    sorted.sort();
    let mut orders = 1.0;
    let mut run = 0.0;
    for (j, s) in sorted.iter().enumerate() {
        run = if j > 0 && sorted[j - 1] == *s {
            run + 1.0
        } else {
            1.0
        };
        orders *= run;
    }
    (raw / orders).round().min(usize::MAX as f64) as usize
}

/// The chain's number of states, or the error that names N, that number
/// and its memory when it is over [`MAX_STATES`], in arena I.
pub fn check_size(robots: u32, informed: u32, pool: Pool) -> Result<usize, OdeError> {
    check_size_of(&ARENA_I, robots, informed, pool)
}

/// [`check_size`] for the chain on `sites`.
pub fn check_size_of(
    sites: &[SiteSpec],
    robots: u32,
    informed: u32,
    pool: Pool,
) -> Result<usize, OdeError> {
    let count = estimated_states(sites, robots, informed.min(robots), pool);
    if count > MAX_STATES {
        let (about, on) = if sites == ARENA_I {
            ("", String::new())
        } else {
            ("about ", format!(" on {} sites", sites.len()))
        };
        return Err(OdeError::invalid(
            "robots",
            robots,
            format!(
                "a chain the exact solver can hold: N = {robots} with the {} pool{on} has {about}{count} states, about {} MB, over its limit of {MAX_STATES} states",
                pool.name(),
                count.saturating_mul(bytes_per_state(sites)) / 1_000_000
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
    /// The sites, black ones first, exchangeable ones adjacent.
    sites: Vec<SiteSpec>,
    /// First column of each site in a state.
    columns: Vec<usize>,
    /// Columns of a state: (informed, non-informed) per black site, the
    /// count per white site; under [`Pool::Mixed`] a black site's informed
    /// column is 0. In arena I: (informed on black, non-informed on black,
    /// on white).
    width: usize,
    /// The states, `width` counts each, in lexicographic order; of
    /// exchangeable sites only the arrangement with their counts in
    /// decreasing order.
    states: Vec<u16>,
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
    /// The chain of `rates` in arena I with `informed` of its N robots
    /// informed. Errors: more informed robots than N, rates that are
    /// negative or not finite, or a chain over [`MAX_STATES`] (with its
    /// memory estimate).
    pub fn new(rates: &impl SiteRates, informed: u32, pool: Pool) -> Result<Chain, OdeError> {
        Chain::on_sites(&[RateTable::of(rates)], &ARENA_I, informed, pool)
    }

    /// The chain of an arena with any number of sites: `sites` names each
    /// site's kind and its rates in `tables` (every table for the same N).
    /// Errors as [`Chain::new`], and a site whose rates are missing.
    pub fn on_sites(
        tables: &[RateTable],
        sites: &[SiteSpec],
        informed: u32,
        pool: Pool,
    ) -> Result<Chain, OdeError> {
        let Some(n) = tables.first().map(SiteRates::robots) else {
            return Err(OdeError::invalid("rates", 0, "at least one table of rates"));
        };
        if sites.is_empty() {
            return Err(OdeError::invalid("sites", 0, "at least one site"));
        }
        if let Some(s) = sites.iter().find(|s| s.rates >= tables.len()) {
            return Err(OdeError::invalid(
                "rates",
                s.rates,
                format!("the index of one of the {} tables", tables.len()),
            ));
        }
        if let Some(t) = tables.iter().find(|t| t.robots() != n) {
            return Err(OdeError::invalid(
                "robots",
                t.robots(),
                format!("the same N in every table ({n})"),
            ));
        }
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
        let count = check_size_of(sites, n, informed, pool)?;
        for table in tables {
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
        }
        let mut sites = sites.to_vec();
        // Black first (true sorts last), exchangeable sites adjacent.
        sites.sort_by_key(|s| (!s.black, s.rates));
        let mut columns = Vec::with_capacity(sites.len());
        let mut width = 0;
        for s in &sites {
            columns.push(width);
            width += if s.black { 2 } else { 1 };
        }
        // Informed robots of the Mixed pool are not tracked apart.
        let (ni, nu) = match pool {
            Pool::Mixed => (0u32, n),
            Pool::Exact => (informed, n - informed),
        };
        let mut chain = Chain {
            robots: n,
            informed,
            pool,
            sites,
            columns,
            width,
            states: Vec::with_capacity(count * width),
            first: Vec::with_capacity(count + 1),
            to: Vec::new(),
            rate: Vec::new(),
            exit: Vec::with_capacity(count),
            lambda: 0.0,
        };
        let mut cur = vec![0u16; width];
        let mut states = std::mem::take(&mut chain.states);
        chain.enumerate(0, &mut cur, ni as u16, nu as u16, &mut states);
        chain.states = states;
        chain.link(tables, ni, nu);
        Ok(chain)
    }

    /// Appends every canonical state whose sites from `j` on hold at most
    /// `rest_i` informed and `rest_u` other robots, in lexicographic order.
    fn enumerate(&self, j: usize, cur: &mut [u16], rest_i: u16, rest_u: u16, out: &mut Vec<u16>) {
        let Some(site) = self.sites.get(j) else {
            out.extend_from_slice(cur);
            return;
        };
        let c = self.columns[j];
        // An exchangeable site holds no more than the one before it.
        let same = j > 0 && self.sites[j - 1] == *site;
        if site.black {
            let (pi, pu) = if same {
                (cur[c - 2], cur[c - 1])
            } else {
                (u16::MAX, u16::MAX)
            };
            for i in 0..=rest_i.min(pi) {
                let top = if i == pi { pu.min(rest_u) } else { rest_u };
                for u in 0..=top {
                    cur[c] = i;
                    cur[c + 1] = u;
                    self.enumerate(j + 1, cur, rest_i - i, rest_u - u, out);
                }
            }
            cur[c] = 0;
            cur[c + 1] = 0;
        } else {
            let top = if same { cur[c - 1].min(rest_u) } else { rest_u };
            for w in 0..=top {
                cur[c] = w;
                self.enumerate(j + 1, cur, rest_i, rest_u - w, out);
            }
            cur[c] = 0;
        }
    }

    /// Puts the counts of exchangeable sites in decreasing order.
    fn canonical(&self, v: &mut [u16]) {
        let mut j = 0;
        while j < self.sites.len() {
            let mut end = j + 1;
            while end < self.sites.len() && self.sites[end] == self.sites[j] {
                end += 1;
            }
            if end - j > 1 {
                let per = if self.sites[j].black { 2 } else { 1 };
                let (a, b) = (self.columns[j], self.columns[end - 1] + per);
                let mut tuples: Vec<&[u16]> = v[a..b].chunks(per).collect();
                tuples.sort_by(|x, y| y.cmp(x));
                let sorted: Vec<u16> = tuples.concat();
                v[a..b].copy_from_slice(&sorted);
            }
            j = end;
        }
    }

    /// The state's counts.
    fn row(&self, s: usize) -> &[u16] {
        &self.states[s * self.width..(s + 1) * self.width]
    }

    /// Index of the state with these counts (already canonical).
    fn find(&self, key: &[u16]) -> Option<usize> {
        let (mut lo, mut hi) = (0, self.len());
        while lo < hi {
            let mid = (lo + hi) / 2;
            match self.row(mid).cmp(key) {
                std::cmp::Ordering::Less => lo = mid + 1,
                std::cmp::Ordering::Greater => hi = mid,
                std::cmp::Ordering::Equal => return Some(mid),
            }
        }
        None
    }

    /// Builds the transitions: per state, every site's gains (black: an
    /// informed, then a non-informed robot), then every site's losses.
    fn link(&mut self, tables: &[RateTable], ni: u32, nu: u32) {
        let n = self.robots;
        let white_share = f64::from(n - self.informed) / f64::from(n.max(1));
        let (mut first, mut to, mut rate, mut exit) = (
            std::mem::take(&mut self.first),
            Vec::with_capacity(self.len() * 2 * self.sites.len()),
            Vec::with_capacity(self.len() * 2 * self.sites.len()),
            std::mem::take(&mut self.exit),
        );
        let mut next = vec![0u16; self.width];
        for s in 0..self.len() {
            first.push(to.len() as u32);
            let here = self.row(s).to_vec();
            let (mut on_i, mut on_u) = (0u32, 0u32);
            for (site, &c) in self.sites.iter().zip(&self.columns) {
                if site.black {
                    on_i += u32::from(here[c]);
                    on_u += u32::from(here[c + 1]);
                } else {
                    on_u += u32::from(here[c]);
                }
            }
            let (free_i, free_u) = (f64::from(ni - on_i), f64::from(nu - on_u));
            let mut total = 0.0;
            let mut push = |column: usize, up: bool, r: f64| {
                if r > 0.0 {
                    next.copy_from_slice(&here);
                    if up {
                        next[column] += 1;
                    } else {
                        next[column] -= 1;
                    }
                    self.canonical(&mut next);
                    let target = self.find(&next).expect("a neighbouring state exists");
                    to.push(target as u32);
                    rate.push(r);
                    total += r;
                }
            };
            for (site, &c) in self.sites.iter().zip(&self.columns) {
                let t = &tables[site.rates];
                if site.black {
                    let k = usize::from(here[c]) + usize::from(here[c + 1]);
                    push(c, true, free_i * t.join[k]);
                    push(c + 1, true, free_u * t.join[k]);
                } else {
                    let k = usize::from(here[c]);
                    let share = if self.pool == Pool::Mixed {
                        white_share
                    } else {
                        1.0
                    };
                    push(c, true, free_u * share * t.join[k]);
                }
            }
            for (site, &c) in self.sites.iter().zip(&self.columns) {
                let t = &tables[site.rates];
                if site.black {
                    let (i, u) = (here[c], here[c + 1]);
                    let k = usize::from(i + u);
                    push(c, false, f64::from(i) * t.leave[k]);
                    push(c + 1, false, f64::from(u) * t.leave[k]);
                } else {
                    let w = here[c];
                    push(c, false, f64::from(w) * t.leave[usize::from(w)]);
                }
            }
            exit.push(total);
        }
        first.push(to.len() as u32);
        self.lambda = exit.iter().copied().fold(0.0, f64::max) * 1.02;
        (self.first, self.to, self.rate, self.exit) = (first, to, rate, exit);
    }

    /// Number of states.
    pub fn len(&self) -> usize {
        self.states.len() / self.width
    }

    /// Whether the chain has no states (never: N = 0 has one).
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// (N_b, N_w) of state s: the largest count on a black and on a white
    /// site (0 for a kind the arena lacks).
    pub fn counts(&self, s: usize) -> (u32, u32) {
        let v = self.row(s);
        let (mut b, mut w) = (0u32, 0u32);
        for (site, &c) in self.sites.iter().zip(&self.columns) {
            if site.black {
                b = b.max(u32::from(v[c]) + u32::from(v[c + 1]));
            } else {
                w = w.max(u32::from(v[c]));
            }
        }
        (b, w)
    }

    /// The columns of state s (see [`Chain::index_of`]).
    pub fn state(&self, s: usize) -> Vec<u32> {
        self.row(s).iter().map(|&x| u32::from(x)).collect()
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

    /// The state with these columns (per black site its informed and
    /// non-informed robots, per white site its count; exchangeable sites
    /// in any order), if the chain has it. In arena I: (informed on black,
    /// non-informed on black, on white).
    pub fn index_of(&self, state: &[u32]) -> Option<usize> {
        if state.len() != self.width {
            return None;
        }
        let mut key: Vec<u16> = state
            .iter()
            .map(|&v| u16::try_from(v).unwrap_or(u16::MAX))
            .collect();
        self.canonical(&mut key);
        self.find(&key)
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
    pub fn drift(&self, s: usize) -> Vec<f64> {
        let here = self.state(s);
        let n = f64::from(self.robots);
        let mut d = vec![0.0; self.width];
        for (t, r) in self.transitions(s) {
            for (k, (a, b)) in self.state(t).iter().zip(&here).enumerate() {
                d[k] += r * (f64::from(*a) - f64::from(*b)) / n;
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
                    let v = chain.state(s);
                    let [i, u, w] = [0, 1, 2].map(|k| f64::from(v[k]) / f64::from(n));
                    let u_ode = match pool {
                        Pool::Mixed => [u, w, 0.0],
                        Pool::Exact => [i, u, w],
                    };
                    let want = model.rhs(&u_ode, rho);
                    let got = chain.drift(s);
                    let got = match pool {
                        Pool::Mixed => [got[1], got[2], 0.0],
                        Pool::Exact => [got[0], got[1], got[2]],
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

    /// 20,000 Gillespie paths of `chain` against its exact distribution of
    /// the final largest aggregate and of the time to 90 % on `grid`
    /// times, each share within 4.5 standard errors.
    fn gillespie_matches(chain: &Chain, t: f64, grid: usize, seed: u64) -> Forecast {
        let f = chain.forecast(t, grid).unwrap();
        let runs = 20_000;
        let mut rng = Pcg32::new(seed, 1);
        let mut largest = vec![0u32; chain.robots as usize + 1];
        let mut reached = vec![0u32; grid];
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
        let end = f.reached[grid - 1];
        assert!(end > 0.2 && end < 0.95, "{:?}", f.reached);
        f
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
        gillespie_matches(&chain, 2000.0, 8, 7);
    }

    fn sites(kinds: &[(bool, usize)]) -> Vec<SiteSpec> {
        kinds
            .iter()
            .map(|&(black, rates)| SiteSpec { black, rates })
            .collect()
    }

    fn sticky(n: u32) -> RateTable {
        RateTable::of(&Ame {
            params: Params {
                mu: 0.01,
                eps: 0.05,
                gamma: 400.0,
                sigma: 2.0,
            },
            robots: n,
        })
    }

    #[test]
    fn exchangeable_sites_are_lumped_exactly() {
        // The same rates under two indices keep the sites apart: the full
        // chain. Lumping must change the state count, not the law.
        let n = 12;
        let t = sticky(n);
        let tables = [t.clone(), t.clone(), t];
        for (lumped, full, informed) in [
            (
                sites(&[(true, 0), (false, 0), (false, 0)]),
                sites(&[(true, 0), (false, 1), (false, 2)]),
                3,
            ),
            (
                sites(&[(true, 0), (true, 0), (false, 0), (false, 0)]),
                sites(&[(true, 0), (true, 1), (false, 0), (false, 2)]),
                4,
            ),
        ] {
            for pool in Pool::ALL {
                let a = Chain::on_sites(&tables, &lumped, informed, pool).unwrap();
                let b = Chain::on_sites(&tables, &full, informed, pool).unwrap();
                assert!(a.len() < b.len(), "{} {}", a.len(), b.len());
                assert_eq!(
                    a.len(),
                    estimated_states(&lumped, n, informed, pool).max(a.len())
                );
                assert_eq!(b.len(), estimated_states(&full, n, informed, pool));
                let (fa, fb) = (
                    a.forecast(1500.0, 4).unwrap(),
                    b.forecast(1500.0, 4).unwrap(),
                );
                for (x, y) in fa
                    .counts
                    .iter()
                    .zip(&fb.counts)
                    .chain(fa.reached.iter().zip(&fb.reached))
                {
                    assert!((x - y).abs() < 1e-12, "{pool:?}: {x} vs {y}");
                }
            }
        }
    }

    #[test]
    fn the_lumped_count_is_close_to_its_estimate() {
        let arena_iii = sites(&[(true, 0), (true, 0), (false, 0), (false, 0)]);
        for pool in Pool::ALL {
            let c = Chain::on_sites(&[sticky(20)], &arena_iii, 6, pool).unwrap();
            let e = estimated_states(&arena_iii, 20, 6, pool);
            assert!(
                e <= c.len() && c.len() < e + e / 5,
                "{pool:?}: {} vs {e}",
                c.len()
            );
        }
    }

    #[test]
    fn two_white_sites_win_twice_as_often_as_one_black() {
        // Arena II at rho_I = 0: three sites with the same rates.
        let arena_ii = sites(&[(true, 0), (false, 0), (false, 0)]);
        for pool in Pool::ALL {
            let f = Chain::on_sites(&[sticky(15)], &arena_ii, 0, pool)
                .unwrap()
                .forecast(4000.0, 2)
                .unwrap();
            let (b, w) = (f.p_black(), f.p_white());
            assert!(b > 0.05 && (w - 2.0 * b).abs() < 1e-12, "{pool:?}: {b} {w}");
            assert!((f.counts.iter().sum::<f64>() - 1.0).abs() < 1e-10);
        }
    }

    #[test]
    fn gillespie_paths_follow_the_exact_distribution_on_four_sites() {
        let arena_iii = sites(&[(true, 0), (true, 0), (false, 0), (false, 0)]);
        let chain = Chain::on_sites(&[sticky(10)], &arena_iii, 3, Pool::Exact).unwrap();
        gillespie_matches(&chain, 3000.0, 4, 11);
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
