//! The model derived from the controller (`--model fsm`, docs/ODE.md §11):
//! the rates of the macroscopic model computed from the controller's
//! parameters and the arena's geometry, with nothing fitted to swarm data.
//!
//! A free robot enters a given site at the rate ν of its random walk; a
//! visit ends in a join with probability p_J(k), where k robots already
//! rest on the site and send it Stay messages; a resting robot leaves at
//! the rate ℓ(k). In fractions φ = k/N of the swarm,
//!
//! ```text
//! dφ_b/dt = ν p_J(Nφ_b) ω − φ_b ℓ(Nφ_b)
//! dφ_w/dt = ν p_J(Nφ_w) (1 − ρ) ω − φ_w ℓ(Nφ_w),    ω = 1 − φ_b − φ_w,
//! ```
//!
//! informed robots entering as in the paper's extension: they never rest
//! on white, so white's pool is (1 − ρ) ω.
//!
//! - ν: the kinetic (Crofton) flux of a walker through the site's
//!   perceived outline, plus the entries that turning in place makes at the
//!   outline (`paper`'s short steps: positions uniform, directions
//!   isotropic); or, when a straight step spans the arena (`argos-2018`),
//!   the chords of a billiard whose bounce law is the controller's obstacle
//!   reaction, computed with roost-core's sensors.
//! - p_J(k): over a visit (a chord of the site walked at the walk's mean
//!   speed) the robot draws P_stay(n) at entry and every `stay_period`
//!   ticks, n counted by roost-core (`World::stay_counts`) in a calibrated
//!   aggregate.
//! - ℓ(k): each resting robot draws P_leave(n_i) every `leave_period`
//!   ticks after a walk-in of T_w; its mean residence T_w + T_L / P_leave
//!   is replaced by an exponential of the same mean.
//! - The aggregates: k robots deposited by the walk-in rule (each arrives
//!   along a random chord and stops where it meets the aggregate, or at
//!   its chord's middle on an empty path), or (`Packing::Hex`) a packed
//!   hexagonal disc at the site's centre; n_i is counted by
//!   [`World::stay_counts`] (the plain stepping's count).

use serde::Serialize;

use roost_core::params::{ObstacleReaction, OverSiteWalk, Perception, TurnEnd, TurnExecution};
use roost_core::rng::wrapped_cauchy_quantile;
use roost_core::{Scenario, State as RobotState, World};

use crate::error::OdeError;
use crate::fit::SplitMix;
use crate::model::{Mat, Reduction, State, System, MAX_DIM};
use crate::num::{Jet, Scalar};
use crate::pchip::{isotonic, Pchip};

/// How calibration aggregates are laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Packing {
    /// Deposited by the walk-in rule, with turnover: at each size the
    /// robots leave at their P_leave rates and are replaced by new
    /// deposits, one sweep of the aggregate per size (default).
    #[default]
    Turnover,
    /// Deposited by the walk-in rule, without turnover.
    Deposit,
    /// A packed hexagonal disc at the site's centre.
    Hex,
}

impl Packing {
    /// Parses [`Packing::name`]; errors name the field `packing`.
    pub fn parse(name: &str) -> Result<Packing, OdeError> {
        [Packing::Turnover, Packing::Deposit, Packing::Hex]
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| OdeError::invalid("packing", name, "turnover, deposit or hex"))
    }

    /// Name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Packing::Turnover => "turnover",
            Packing::Deposit => "deposit",
            Packing::Hex => "hex",
        }
    }
}

/// Settings of the derivation.
#[derive(Clone, Debug)]
pub struct Options {
    /// Aggregate layout of the calibration.
    pub packing: Packing,
    /// Aggregates per k (deposit) averaged.
    pub layouts: usize,
    /// Visits (chords) per aggregate for p_J.
    pub chords: usize,
    /// Seed of the calibration's random layouts and chords.
    pub seed: u64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            packing: Packing::Turnover,
            layouts: 3,
            chords: 48,
            seed: 1,
        }
    }
}

/// How the encounter rate was derived.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Regime {
    /// Short steps: uniform positions, isotropic directions (Crofton).
    Diffusive,
    /// Steps longer than the arena: chords between wall bounces.
    Billiard,
}

/// Everything the FSM model is built from, with the intermediate
/// quantities (all times in seconds, lengths in metres).
#[derive(Clone, Debug, Serialize)]
pub struct Derivation {
    /// Profile name of the scenario.
    pub profile: String,
    /// Swarm size N.
    pub robots: u32,
    /// How ν was derived.
    pub regime: Regime,
    /// Wall radius R.
    pub arena_radius: f64,
    /// Radius of the disc the robot centres sweep (where the obstacle
    /// reaction starts, head-on).
    pub walk_radius: f64,
    /// Site radius r.
    pub site_radius: f64,
    /// Distance of the site's centre from the arena's centre.
    pub site_offset: f64,
    /// Width of the perceived site across the direction of travel.
    pub perceived_width: f64,
    /// Ticks of one random-walk turn, on average (drawn angle executed
    /// per `turn_execution`, plus the idle tick of `turn_end = idle`).
    pub turn_ticks: f64,
    /// Ticks of obstacle reaction per wall encounter, on average.
    pub wall_ticks: f64,
    /// Share of time driving forward.
    pub forward_share: f64,
    /// Share of time in random-walk turns (away from the wall).
    pub turning_share: f64,
    /// Mean speed of the walk, m/s.
    pub mean_speed: f64,
    /// Entries per second into one site by driving across its outline.
    pub entries_driving: f64,
    /// Entries per second by turning in place at its outline.
    pub entries_turning: f64,
    /// ν = entries per second per free robot per site.
    pub encounter_rate: f64,
    /// Mean time over the site per driving visit.
    pub visit_time: f64,
    /// Mean P_stay draws per driving visit.
    pub draws_per_visit: f64,
    /// Mean walk-in before standing, T_w.
    pub walk_in: f64,
    /// Period of the P_leave draws, T_L.
    pub leave_period: f64,
    /// Calibration layout.
    pub packing: Packing,
    /// The k of the calibration.
    pub ks: Vec<u32>,
    /// p_J(k): probability that a visit ends in a join.
    pub join: Vec<f64>,
    /// ℓ(k): leaving rate per resting robot, 1/s.
    pub leave: Vec<f64>,
    /// Mean n received by a resting robot.
    pub n_mean: Vec<f64>,
    /// Mean over layouts of the smallest n in the aggregate.
    pub n_min: Vec<f64>,
    /// p_J(k) as the model uses it: smoothed across k (§11.6), then made
    /// non-decreasing.
    pub join_model: Vec<f64>,
    /// ℓ(k) as the model uses it: ln ℓ smoothed across k, then made
    /// non-increasing.
    pub leave_model: Vec<f64>,
}

/// The FSM model: a [`System`] with the derived rates.
#[derive(Clone, Debug)]
pub struct FsmModel {
    /// N.
    pub robots: u32,
    /// ν, 1/s.
    pub nu: f64,
    join: Pchip,
    leave: Pchip,
    /// What it was derived from.
    pub derivation: Derivation,
}

const TICK: f64 = 0.1;

fn geometry_error(why: impl Into<String>) -> OdeError {
    OdeError::NoData { why: why.into() }
}

/// The geometry of site `index`: its centre and radius.
fn site_of(s: &Scenario, index: usize) -> Result<(f64, f64, f64), OdeError> {
    let sites = &s.arena.sites;
    let b = sites.get(index).ok_or_else(|| {
        geometry_error(format!(
            "the FSM model of site {index}: the arena has {} sites",
            sites.len()
        ))
    })?;
    Ok((b.x, b.y, b.radius))
}

/// Perception outline of one site: width across the motion, and whether
/// the site is perceived at (dx, dy) from its centre with heading θ.
struct Outline {
    offsets: [[f64; 2]; 4],
    radius: f64,
    all: bool,
}

impl Outline {
    fn perceived(&self, dx: f64, dy: f64, th: f64) -> bool {
        let (c, s) = (th.cos(), th.sin());
        let inside = |o: &[f64; 2]| {
            let x = dx + c * o[0] - s * o[1];
            let y = dy + s * o[0] + c * o[1];
            x * x + y * y <= self.radius * self.radius
        };
        if self.all {
            self.offsets.iter().all(inside)
        } else {
            self.offsets.iter().any(inside)
        }
    }
    /// Width of the set of centres (heading fixed along x) that perceive
    /// the site, measured across the heading.
    fn width(&self) -> f64 {
        let r = self.radius;
        if !self.all {
            let ys: Vec<f64> = self.offsets.iter().map(|o| o[1]).collect();
            let (lo, hi) = ys.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
                (a.0.min(v), a.1.max(v))
            });
            return 2.0 * r + (hi - lo);
        }
        let mut best = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..=4000 {
            let x = -r + 2.0 * r * i as f64 / 4000.0;
            let (mut top, mut bot) = (f64::INFINITY, f64::NEG_INFINITY);
            for o in &self.offsets {
                let q = r * r - (x + o[0]).powi(2);
                if q < 0.0 {
                    top = f64::NEG_INFINITY;
                    break;
                }
                top = top.min(-o[1] + q.sqrt());
                bot = bot.max(-o[1] - q.sqrt());
            }
            if top > bot {
                best = (best.0.min(bot), best.1.max(top));
            }
        }
        best.1 - best.0
    }
    /// ∫ (entries per full turn in place) dA over the outline's ring.
    fn turning_integral(&self) -> f64 {
        let reach = self
            .offsets
            .iter()
            .map(|o| o[0].hypot(o[1]))
            .fold(0.0, f64::max);
        let (a, b) = (self.radius - reach - 1e-3, self.radius + reach + 1e-3);
        let steps = 400;
        let dr = (b - a) / steps as f64;
        let mut sum = 0.0;
        for i in 0..steps {
            let rho = a + (i as f64 + 0.5) * dr;
            let m = 1440;
            let mut prev = self.perceived(rho, 0.0, 0.0);
            let mut entries = 0;
            for k in 1..=m {
                let cur = self.perceived(rho, 0.0, std::f64::consts::TAU * k as f64 / m as f64);
                if cur && !prev {
                    entries += 1;
                }
                prev = cur;
            }
            sum += f64::from(entries) * std::f64::consts::TAU * rho * dr;
        }
        sum
    }
}

/// The obstacle reaction at the wall, with roost-core's sensors: for an
/// incoming heading (angle from the outward normal), the distribution of
/// the total rotation (ticks, signed counter-clockwise) until the front is
/// clear, and the ticks it takes.
struct Wall {
    /// Radius of the centre at a head-on detection.
    detect_radius: f64,
    /// Incidence bins, radians from the outward normal.
    bins: Vec<f64>,
    /// Per bin: (rotation in ticks, probability, ticks spent).
    outcomes: Vec<Vec<(i32, f64, f64)>>,
    turn: f64,
}

impl Wall {
    fn new(s: &Scenario) -> Result<Wall, OdeError> {
        let mut one = s.clone();
        one.robots = 1;
        one.informed = 0.0;
        one.arena.sites.clear();
        let mut w = World::new(&one, 0).map_err(|e| geometry_error(e.to_string()))?;
        let r_wall = s.arena.radius - s.params.robot.body_radius;
        let turn = s.params.robot.turn_per_tick();
        let step = s.params.robot.step_length();
        // Where a robot driving at heading h (from the outward normal at
        // (R, 0), i.e. the +x axis) first sees the wall.
        fn detect(w: &mut World, r_wall: f64, step: f64, h: f64) -> (f64, f64) {
            // Start inside, on the line that meets the wall at (R_c, 0).
            let back = 0.3;
            let (mut x, mut y) = (r_wall - back * h.cos(), -back * h.sin());
            w.set_heading(0, h);
            for _ in 0..10_000 {
                w.place(0, x, y);
                if w.obstacle_ahead(0) {
                    break;
                }
                x += step * h.cos();
                y += step * h.sin();
                if x * x + y * y > r_wall * r_wall {
                    break;
                }
            }
            (w.xs()[0], w.ys()[0])
        }
        let nb = 180;
        let bins: Vec<f64> = (0..nb)
            .map(|i| {
                -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * (i as f64 + 0.5) / nb as f64
            })
            .collect();
        let (dx, dy) = detect(&mut w, r_wall, step, 0.0);
        let detect_radius = dx.hypot(dy);
        let reaction = s.params.controller.obstacle;
        let mut outcomes = Vec::with_capacity(nb);
        for &h in &bins {
            let (px, py) = detect(&mut w, r_wall, step, h);
            w.place(0, px, py);
            let mut blocked = |c: i32| {
                w.set_heading(0, h + f64::from(c) * turn);
                w.obstacle_ahead(0)
            };
            // Distribution of checks over the cumulative rotation c (ticks)
            // and the ticks spent: a small Markov chain, run to the
            // first clear check.
            let lim = 400i32;
            let mut out: Vec<(i32, f64, f64)> = Vec::new();
            let mut frontier: Vec<(i32, f64, f64)> = vec![(0, 1.0, 0.0)];
            let mut memo: std::collections::BTreeMap<i32, bool> = Default::default();
            for _round in 0..40 {
                let mut next: std::collections::BTreeMap<i32, (f64, f64)> = Default::default();
                for &(c, p, t) in &frontier {
                    let moves: Vec<(i32, f64, f64)> = match reaction {
                        ObstacleReaction::TimedCcw {
                            min_ticks,
                            max_ticks,
                        } => {
                            let k = max_ticks - min_ticks + 1;
                            (min_ticks..=max_ticks)
                                .map(|m| ((m + 1) as i32, 1.0 / f64::from(k), f64::from(m + 1)))
                                .collect()
                        }
                        ObstacleReaction::RandomTurn => {
                            // angle U[0, π) → round(angle / turn) ticks, ± by a coin;
                            // 0 ticks: one still tick.
                            let kmax = (std::f64::consts::PI / turn).round() as i32;
                            let mut v = Vec::new();
                            for k in 0..=kmax {
                                let lo = ((f64::from(k) - 0.5) * turn).max(0.0);
                                let hi = ((f64::from(k) + 0.5) * turn).min(std::f64::consts::PI);
                                if hi <= lo {
                                    continue;
                                }
                                let pk = (hi - lo) / std::f64::consts::PI;
                                let ticks = f64::from(k.max(1));
                                if k == 0 {
                                    v.push((0, pk, ticks));
                                } else {
                                    v.push((k, pk / 2.0, ticks));
                                    v.push((-k, pk / 2.0, ticks));
                                }
                            }
                            v
                        }
                    };
                    for (dc, q, dt) in moves {
                        let c2 = c + dc;
                        if c2.abs() > lim {
                            continue;
                        }
                        let e = next.entry(c2).or_insert((0.0, 0.0));
                        e.0 += p * q;
                        e.1 += p * q * (t + dt);
                    }
                }
                frontier.clear();
                for (c, (p, pt)) in next {
                    if p < 1e-12 {
                        continue;
                    }
                    let b = *memo.entry(c).or_insert_with(|| blocked(c));
                    if b {
                        frontier.push((c, p, pt / p));
                    } else {
                        out.push((c, p, pt / p));
                    }
                }
                if frontier.is_empty() {
                    break;
                }
            }
            let total: f64 = out.iter().map(|o| o.1).sum();
            if total > 0.0 {
                for o in &mut out {
                    o.1 /= total;
                }
            }
            outcomes.push(out);
        }
        Ok(Wall {
            detect_radius,
            bins,
            outcomes,
            turn,
        })
    }

    fn bin(&self, h: f64) -> usize {
        let nb = self.bins.len();
        let f = (h + std::f64::consts::FRAC_PI_2) / std::f64::consts::PI * nb as f64;
        (f.floor().max(0.0) as usize).min(nb - 1)
    }

    /// Mean reaction ticks over incidences with density ∝ cos h (an
    /// isotropic walker meeting the wall).
    fn mean_ticks_isotropic(&self) -> f64 {
        let (mut s, mut w) = (0.0, 0.0);
        for (i, &h) in self.bins.iter().enumerate() {
            let c = h.cos();
            let t: f64 = self.outcomes[i].iter().map(|o| o.1 * o.2).sum();
            s += c * t;
            w += c;
        }
        s / w
    }

    /// Stationary chords of the billiard: departure angle β from the
    /// inward normal; incidence at the next bounce is −β. Returns, per
    /// incidence bin, its stationary weight.
    fn stationary(&self) -> Vec<f64> {
        let nb = self.bins.len();
        let mut kernel = vec![vec![0.0; nb]; nb];
        for i in 0..nb {
            let h = self.bins[i];
            for &(c, p, _) in &self.outcomes[i] {
                let out = h + f64::from(c) * self.turn;
                // Departure relative to the inward normal, then the next
                // incidence −β.
                let beta = wrap(out - std::f64::consts::PI);
                if beta.abs() >= std::f64::consts::FRAC_PI_2 {
                    continue; // cannot happen for a clear front; guard
                }
                kernel[i][self.bin(-beta)] += p;
            }
        }
        let mut pi = vec![1.0 / nb as f64; nb];
        for _ in 0..2000 {
            let mut next = vec![0.0; nb];
            for i in 0..nb {
                for j in 0..nb {
                    next[j] += pi[i] * kernel[i][j];
                }
            }
            let s: f64 = next.iter().sum();
            if s <= 0.0 {
                break;
            }
            for v in &mut next {
                *v /= s;
            }
            let d: f64 = next.iter().zip(&pi).map(|(a, b)| (a - b).abs()).sum();
            pi = next;
            if d < 1e-13 {
                break;
            }
        }
        pi
    }
}

fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let mut v = (a + std::f64::consts::PI).rem_euclid(t) - std::f64::consts::PI;
    if v <= -std::f64::consts::PI {
        v += t;
    }
    v
}

/// Probability that a line at distance `s` from the arena centre, at a
/// uniformly random orientation, meets a disc of radius `r` whose centre
/// is `d` from the arena centre.
fn line_hits(s: f64, d: f64, r: f64) -> f64 {
    let a = ((s - r) / d).clamp(-1.0, 1.0);
    let b = ((s + r) / d).clamp(-1.0, 1.0);
    (a.acos() - b.acos()) / std::f64::consts::PI
}

/// Mean ticks of a random-walk turn.
fn turn_ticks(s: &Scenario) -> f64 {
    let c = &s.params.controller;
    let turn = s.params.robot.turn_per_tick();
    let m = 20_000;
    let mut sum = 0.0;
    for i in 0..m {
        let u = (i as f64 + 0.5) / m as f64;
        let th = wrapped_cauchy_quantile(u, c.cauchy_rho).abs();
        let k = match c.turn_execution {
            TurnExecution::Exact => (th / turn).round(),
            TurnExecution::Argos2018 => {
                ((40.0 * th).round_ties_even() / std::f64::consts::PI).trunc()
            }
        };
        sum += match c.turn_end {
            TurnEnd::Immediate => k,
            // The idle tick keeps turning after a turn; after a turn of
            // 0 ticks it repeats the last command, forward.
            TurnEnd::Idle if k > 0.0 => k + 1.0,
            TurnEnd::Idle => 0.0,
        };
    }
    sum / m as f64
}

/// Derives the FSM model for `scenario` (arena I geometry, the scenario's
/// controller, its N): the rates of its black site, which the white one
/// mirrors.
pub fn derive(scenario: &Scenario, opts: &Options) -> Result<FsmModel, OdeError> {
    let sites = scenario.arena.sites.len();
    if sites != 2 {
        return Err(geometry_error(format!(
            "the FSM model needs an arena with two sites (arena I); this one has {sites}"
        )));
    }
    derive_site(scenario, opts, 0)
}

/// Derives the FSM model of one site of any arena: the rates of a site of
/// its radius at its distance from the centre, the walk's region being the
/// arena's (A1: the other sites do not change them).
pub fn derive_site(scenario: &Scenario, opts: &Options, site: usize) -> Result<FsmModel, OdeError> {
    // The model is the arena's and the controller's: how the robots start
    // is not part of it (and a resting start names a site that the
    // derivation's own empty arenas do not have).
    let own = Scenario {
        resting_on: None,
        ..scenario.clone()
    };
    let scenario = &own;
    let (sx, sy, r_site) = site_of(scenario, site)?;
    let p = &scenario.params;
    let c = &p.controller;
    if c.law.remembers().is_some() {
        return Err(OdeError::Invalid {
            name: "params.controller.law",
            value: format!("{:?}", c.law),
            expected: "a law of the count alone: the FSM model has no robot's memory of the \
                       count it joined with (docs/MODEL.md §8.1)"
                .into(),
        });
    }
    let n = scenario.robots;
    let v = p.robot.step_length() / TICK; // m/s when driving
    let outline = Outline {
        offsets: p.robot.ground_sensors,
        radius: r_site,
        all: c.perception == Perception::AllSensors,
    };
    let width = outline.width();
    let r_eff = width / 2.0;
    let wall = Wall::new(scenario)?;
    let rc = wall.detect_radius;
    let area = std::f64::consts::PI * rc * rc;
    let step = f64::from(c.step_ticks);
    let k_turn = turn_ticks(scenario);
    let omega = p.robot.turn_per_tick() / TICK;
    let d_site = sx.hypot(sy);
    let billiard = step * p.robot.step_length() >= 2.0 * rc;
    let (regime, wall_ticks, forward, turning, driving, turning_entries);
    if billiard {
        // Chords between bounces; a straight step outlasts a chord.
        let pi = wall.stationary();
        let (mut hits, mut time, mut wt, mut len) = (0.0, 0.0, 0.0, 0.0);
        for (i, &h) in wall.bins.iter().enumerate() {
            let beta = -h; // departure angle of the chord that arrives at −β
            let s = rc * beta.sin().abs();
            let l = 2.0 * rc * beta.cos();
            let t_react: f64 = wall.outcomes[i].iter().map(|o| o.1 * o.2).sum::<f64>() * TICK;
            hits += pi[i] * line_hits(s, d_site, r_eff);
            time += pi[i] * (l / v + t_react);
            wt += pi[i] * t_react;
            len += pi[i] * l;
        }
        // Random-walk turns every `step` forward ticks.
        let turns_time = len / (step * p.robot.step_length()) * k_turn * TICK;
        regime = Regime::Billiard;
        wall_ticks = wt / TICK;
        let total = time + turns_time;
        forward = (len / v) / total;
        turning = turns_time / total;
        driving = hits / total;
        turning_entries =
            turning * omega / (std::f64::consts::TAU * area) * outline.turning_integral();
    } else {
        regime = Regime::Diffusive;
        wall_ticks = wall.mean_ticks_isotropic();
        // Per straight step: `step` forward ticks, a turn, and the wall
        // encounters met on the way (Crofton: 2 / (π R_c) per metre).
        let metres = step * p.robot.step_length();
        let per_step_wall = metres * 2.0 / (std::f64::consts::PI * rc) * wall_ticks;
        let total = step + k_turn + per_step_wall;
        forward = step / total;
        turning = k_turn / total;
        driving = forward * v * width / area;
        turning_entries =
            turning * omega / (std::f64::consts::TAU * area) * outline.turning_integral();
    }
    let nu = driving + turning_entries;
    // A visit: a chord of the perceived disc, offset uniform, walked at
    // the speed over the site.
    let site_speed = match c.over_site_walk {
        OverSiteWalk::HoldCommand => v,
        OverSiteWalk::Continue => v * step / (step + k_turn),
    };
    let mean_chord = std::f64::consts::PI * r_eff / 2.0;
    // An empty site: the walk-in crosses a chord, turns at the border
    // (`border_turn_max` ticks) and, its budget set to 1.5 × the ticks
    // walked, ends about half the way back.
    let walk_in = c.border_budget_factor
        * (mean_chord / p.robot.step_length() + f64::from(c.border_turn_max))
        * TICK;
    let t_leave = f64::from(c.leave_period) * TICK;
    let cap = |m: u32| c.n_cap.map_or(m, |k| m.min(k));
    let ks = calibration_ks(n);
    let mut rng = SplitMix(opts.seed ^ 0x6673_6d00 ^ u64::from(n));
    // The view of a configuration: a one-robot world lends the sensor
    // constants, the slices are ours.
    let mut one = scenario.clone();
    one.robots = 1;
    one.informed = 0.0;
    let world = World::new(&one, 0).map_err(|e| geometry_error(e.to_string()))?;
    let body = p.robot.body_radius;
    let stay_draw_gap = f64::from(c.stay_period) * TICK * site_speed;
    let (mut join, mut leave, mut n_mean, mut n_min) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut draws_sum, mut visit_sum, mut visits) = (0.0, 0.0, 0.0);
    let dep = Deposit {
        cx: sx,
        cy: sy,
        r_site,
        body,
        c,
        step: p.robot.step_length(),
        turn: p.robot.turn_per_tick(),
    };
    let rate = |m: u32| 1.0 / (walk_in + t_leave / c.p_leave(m));
    let chains = match opts.packing {
        Packing::Hex => 1,
        _ => opts.layouts.max(1),
    };
    // layouts[i][chain]: the layouts of ks[i].
    let mut layouts: Vec<Vec<Vec<[f64; 2]>>> = vec![Vec::new(); ks.len()];
    for _ in 0..chains {
        let per_k: Vec<Vec<[f64; 2]>> = match opts.packing {
            Packing::Hex => ks
                .iter()
                .map(|&k| hex_layout(k as usize, sx, sy, body))
                .collect(),
            Packing::Deposit => ks
                .iter()
                .map(|&k| dep.layout(k as usize, &mut rng))
                .collect(),
            Packing::Turnover => {
                let reach = p.rab.range + body;
                turnover_layouts(&dep, &ks, &world, rate, cap, reach, &mut rng)
            }
        };
        for (i, l) in per_k.into_iter().enumerate() {
            layouts[i].push(l);
        }
    }
    for (ki, &k) in ks.iter().enumerate() {
        let these = if k == 0 {
            &layouts[ki][..1]
        } else {
            &layouts[ki][..]
        };
        let (mut pj, mut lv, mut nm, mut nmin) = (0.0, 0.0, 0.0, 0.0);
        for pos in these {
            // Resting robots: all in Stay.
            let m = pos.len();
            let mut xs: Vec<f64> = pos.iter().map(|q| q[0]).collect();
            let mut ys: Vec<f64> = pos.iter().map(|q| q[1]).collect();
            xs.push(0.0);
            ys.push(0.0);
            let mut states = vec![RobotState::Stay; m + 1];
            states[m] = RobotState::RandomWalk;
            // The walker is parked far away while the resting robots count.
            xs[m] = sx + 1e3;
            ys[m] = sy + 1e3;
            let (mut sum_rate, mut sum_n, mut min_n) = (0.0, 0.0, u32::MAX);
            {
                let all: Vec<usize> = (0..m).collect();
                for ni in world.stay_counts(&xs, &ys, &states, &all) {
                    let ni = cap(ni);
                    sum_n += f64::from(ni);
                    min_n = min_n.min(ni);
                    sum_rate += rate(ni);
                }
            }
            if m > 0 {
                lv += sum_rate / m as f64;
                nm += sum_n / m as f64;
                nmin += f64::from(min_n);
            }
            // Visits: chords through the perceived disc.
            let mut stay = 0.0;
            for q in 0..opts.chords {
                let u = (q as f64 + rng.unit()) / opts.chords as f64;
                let off = r_eff * (2.0 * u - 1.0);
                let dir = std::f64::consts::TAU * rng.unit();
                let (dx, dy) = (dir.cos(), dir.sin());
                let half = (r_eff * r_eff - off * off).max(0.0).sqrt();
                let (ex, ey) = (sx - dx * half - dy * off, sy - dy * half + dx * off);
                let len = 2.0 * half;
                let draws = 1 + ((len / stay_draw_gap).max(0.0).floor() as usize);
                if k == ks[0] {
                    draws_sum += draws as f64;
                    visit_sum += len / site_speed;
                    visits += 1.0;
                }
                let mut survive = 1.0;
                let mut stop: Option<(f64, f64)> = None;
                let mut last_n: Option<(u32, (f64, f64))> = None;
                for j in 0..draws {
                    let t = j as f64 * stay_draw_gap;
                    let here = match stop {
                        Some(h) => h,
                        None => {
                            let (px, py) = (ex + dx * t, ey + dy * t);
                            let touching = pos
                                .iter()
                                .any(|a| (a[0] - px).hypot(a[1] - py) < 2.0 * body + 0.02);
                            if touching {
                                stop = Some((px, py));
                            }
                            (px, py)
                        }
                    };
                    // n changes little over a few centimetres: recount only
                    // after 5 cm (the draws of `stay_period = 1` are 1 cm apart).
                    let near = |at: (f64, f64)| (at.0 - here.0).hypot(at.1 - here.1) < 0.05;
                    let nj = match last_n {
                        Some((v, at)) if near(at) => v,
                        _ if m == 0 => 0,
                        _ => {
                            xs[m] = here.0;
                            ys[m] = here.1;
                            cap(world.stay_counts(&xs, &ys, &states, &[m])[0])
                        }
                    };
                    if !last_n.is_some_and(|(_, at)| near(at)) {
                        last_n = Some((nj, here));
                    }
                    survive *= 1.0 - c.p_stay(nj);
                    if survive < 1e-12 {
                        break;
                    }
                }
                stay += 1.0 - survive;
            }
            let driving_join = stay / opts.chords as f64;
            // A visit made by turning in place at the outline gets one draw,
            // at the n of the site's edge (taken as the first draw of a chord).
            let edge_n = if m == 0 {
                0
            } else {
                xs[m] = sx + r_eff;
                ys[m] = sy;
                cap(world.stay_counts(&xs, &ys, &states, &[m])[0])
            };
            let w_turn = turning_entries / nu;
            pj += (1.0 - w_turn) * driving_join + w_turn * c.p_stay(edge_n);
        }
        let l = these.len() as f64;
        join.push(pj / l);
        if k == 0 {
            leave.push(f64::NAN);
            n_mean.push(0.0);
            n_min.push(0.0);
        } else {
            leave.push(lv / l);
            n_mean.push(nm / l);
            n_min.push(nmin / l);
        }
    }
    // k = 0 has no resting robot; its per-robot rate is that of a lone one.
    if leave.len() > 1 {
        leave[0] = leave[1];
    }
    let derivation = Derivation {
        profile: scenario.profile.name().to_string(),
        robots: n,
        regime,
        arena_radius: scenario.arena.radius,
        walk_radius: rc,
        site_radius: r_site,
        site_offset: d_site,
        perceived_width: width,
        turn_ticks: k_turn,
        wall_ticks,
        forward_share: forward,
        turning_share: turning,
        mean_speed: forward * v,
        entries_driving: driving,
        entries_turning: turning_entries,
        encounter_rate: nu,
        visit_time: if visits > 0.0 {
            visit_sum / visits
        } else {
            0.0
        },
        draws_per_visit: if visits > 0.0 {
            draws_sum / visits
        } else {
            0.0
        },
        walk_in,
        leave_period: t_leave,
        packing: opts.packing,
        ks,
        join,
        leave,
        n_mean,
        n_min,
        join_model: Vec::new(),
        leave_model: Vec::new(),
    };
    FsmModel::from_derivation(derivation)
}

/// The k at which the model is calibrated: every k up to 30, then steps
/// growing to N (always N itself).
pub fn calibration_ks(n: u32) -> Vec<u32> {
    let mut v: Vec<u32> = (0..=n.min(30)).collect();
    let mut k = 30u32;
    while k < n {
        k = (k + (k / 6).max(2)).min(n);
        v.push(k);
    }
    v.dedup();
    v
}

/// k centres of a hexagonal packing (spacing two body radii plus 1 mm)
/// nearest to the site's centre.
fn hex_layout(k: usize, cx: f64, cy: f64, body: f64) -> Vec<[f64; 2]> {
    let a = 2.0 * body + 1e-3;
    let mut pts = Vec::new();
    let m = ((k as f64).sqrt() as i32) + 3;
    for i in -m..=m {
        for j in -m..=m {
            let x = a * (f64::from(i) + 0.5 * f64::from(j));
            let y = a * f64::from(j) * 3f64.sqrt() / 2.0;
            pts.push([x, y]);
        }
    }
    pts.sort_by(|p, q| (p[0].hypot(p[1])).total_cmp(&q[0].hypot(q[1])));
    pts.truncate(k);
    pts.iter().map(|p| [cx + p[0], cy + p[1]]).collect()
}

/// The walk-in rule of a robot joining the aggregate `pts` (docs/ODE.md
/// §11): it enters along a random chord of the site (offset and direction
/// uniform) and walks in, across the site to its far border, where it
/// turns right by `border_turn_max` ticks, then back for half the ticks
/// walked (the budget becomes 1.5 × the ticks walked on the border). It
/// stops at the first point of that path where it meets a resting robot
/// (2 cm short of contact, where the obstacle test fires) once past
/// `walk_in_min` ticks, else at the path's end. `None`: it met the
/// aggregate in its first ticks (the avoidance turn takes it elsewhere)
/// or would overlap; draw again.
struct Deposit<'a> {
    cx: f64,
    cy: f64,
    r_site: f64,
    body: f64,
    c: &'a roost_core::params::ControllerParams,
    step: f64,
    turn: f64,
}

impl Deposit<'_> {
    fn one(&self, pts: &[[f64; 2]], rng: &mut SplitMix) -> Option<[f64; 2]> {
        let reach = 2.0 * self.body + 0.02;
        let min_walk = f64::from(self.c.walk_in_min) * self.step;
        let r = self.r_site - self.body;
        let contact = |ex: f64, ey: f64, dx: f64, dy: f64, len: f64| {
            let mut hit: Option<f64> = None;
            for q in pts {
                let (wx, wy) = (q[0] - ex, q[1] - ey);
                let along = wx * dx + wy * dy;
                let perp2 = (wx * wx + wy * wy) - along * along;
                if perp2 < reach * reach {
                    let t = along - (reach * reach - perp2).sqrt();
                    if t > -reach && t < len && hit.is_none_or(|h| t < h) {
                        hit = Some(t.max(0.0));
                    }
                }
            }
            hit
        };
        let back = -f64::from(self.c.border_turn_max) * self.turn;
        let off = r * (2.0 * rng.unit() - 1.0);
        let dir = std::f64::consts::TAU * rng.unit();
        let (dx, dy) = (dir.cos(), dir.sin());
        let half = (r * r - off * off).max(0.0).sqrt();
        let (ex, ey) = (
            self.cx - dx * half - dy * off,
            self.cy - dy * half + dx * off,
        );
        let len = 2.0 * half;
        let p = match contact(ex, ey, dx, dy, len) {
            Some(t) if t >= min_walk.min(len) => [ex + dx * t, ey + dy * t],
            Some(_) => return None,
            None => {
                let (fx, fy) = (ex + dx * len, ey + dy * len);
                let (bx, by) = (
                    dx * back.cos() - dy * back.sin(),
                    dx * back.sin() + dy * back.cos(),
                );
                let l2 = (self.c.border_budget_factor - 1.0).max(0.0) * len;
                match contact(fx, fy, bx, by, l2) {
                    Some(t) => [fx + bx * t, fy + by * t],
                    None => [fx + bx * l2, fy + by * l2],
                }
            }
        };
        let inside = (p[0] - self.cx).hypot(p[1] - self.cy) <= self.r_site;
        let free = pts
            .iter()
            .all(|q| (q[0] - p[0]).hypot(q[1] - p[1]) >= 2.0 * self.body);
        (inside && free).then_some(p)
    }

    /// `k` robots deposited one after the other.
    fn layout(&self, k: usize, rng: &mut SplitMix) -> Vec<[f64; 2]> {
        let mut pts = Vec::with_capacity(k);
        let mut guard = 0;
        while pts.len() < k && guard < 200 * k + 200 {
            guard += 1;
            if let Some(p) = self.one(&pts, rng) {
                pts.push(p);
            }
        }
        pts
    }

    /// Adds one robot (retrying until the rule places it).
    fn add(&self, pts: &mut Vec<[f64; 2]>, rng: &mut SplitMix) {
        for _ in 0..1000 {
            if let Some(p) = self.one(pts, rng) {
                pts.push(p);
                return;
            }
        }
    }
}

/// Stay messages received by each robot of a layout, all standing, as
/// the world counts them ([`World::stay_counts`]).
fn messages(world: &World, pts: &[[f64; 2]], cap: impl Fn(u32) -> u32) -> Vec<u32> {
    let all: Vec<usize> = (0..pts.len()).collect();
    messages_of(world, pts, &all, cap)
}

/// [`messages`] for the robots `which` only.
fn messages_of(
    world: &World,
    pts: &[[f64; 2]],
    which: &[usize],
    cap: impl Fn(u32) -> u32,
) -> Vec<u32> {
    let xs: Vec<f64> = pts.iter().map(|q| q[0]).collect();
    let ys: Vec<f64> = pts.iter().map(|q| q[1]).collect();
    let states = vec![RobotState::Stay; pts.len()];
    world
        .stay_counts(&xs, &ys, &states, which)
        .into_iter()
        .map(cap)
        .collect()
}

/// Layouts at each k of `ks` grown with turnover: from an empty site, one
/// robot is added at a time by the walk-in rule; at each k of `ks` the
/// aggregate then turns over once (k events: a robot chosen with
/// probability proportional to its leaving rate leaves, a new one is
/// deposited), so that robots in exposed places, which leave fast, are
/// rarely found there, as in a long-lived aggregate.
#[allow(clippy::too_many_arguments)]
fn turnover_layouts(
    dep: &Deposit,
    ks: &[u32],
    world: &World,
    rate: impl Fn(u32) -> f64,
    cap: impl Fn(u32) -> u32 + Copy,
    reach: f64,
    rng: &mut SplitMix,
) -> Vec<Vec<[f64; 2]>> {
    let kmax = ks.iter().copied().max().unwrap_or(0) as usize;
    let mut out = vec![Vec::new(); ks.len()];
    let mut pts: Vec<[f64; 2]> = Vec::with_capacity(kmax);
    // Messages change only within `reach` (RAB range plus a body, for the
    // line of sight) of a robot that left or came.
    for k in 1..=kmax {
        dep.add(&mut pts, rng);
        let Some(slot) = ks.iter().position(|&q| q as usize == k) else {
            continue;
        };
        let mut n = messages(world, &pts, cap);
        for _ in 0..k {
            let r: Vec<f64> = n.iter().map(|&v| rate(v)).collect();
            let total: f64 = r.iter().sum();
            let mut u = rng.unit() * total;
            let mut pick = r.len() - 1;
            for (i, v) in r.iter().enumerate() {
                if u < *v {
                    pick = i;
                    break;
                }
                u -= v;
            }
            let gone = pts.swap_remove(pick);
            n.swap_remove(pick);
            dep.add(&mut pts, rng);
            let came = pts[pts.len() - 1];
            n.push(0);
            let near = |q: &[f64; 2], a: &[f64; 2]| (q[0] - a[0]).hypot(q[1] - a[1]) < reach;
            let touched: Vec<usize> = (0..pts.len())
                .filter(|&i| near(&pts[i], &gone) || near(&pts[i], &came))
                .collect();
            let fresh = messages_of(world, &pts, &touched, cap);
            for (i, v) in touched.into_iter().zip(fresh) {
                n[i] = v;
            }
        }
        out[slot] = pts.clone();
    }
    out
}

/// Local-linear smoothing of `y(x)` in the scale `to` (back by `from`):
/// at each knot from k = 2 on, a tricube-weighted straight line through the
/// knots within h = max(2, k/4) of it. Straight lines are reproduced
/// exactly; the first two knots are kept as they are.
fn smooth(x: &[f64], y: &[f64], to: impl Fn(f64) -> f64, from: impl Fn(f64) -> f64) -> Vec<f64> {
    let t: Vec<f64> = y.iter().map(|&v| to(v)).collect();
    (0..x.len())
        .map(|i| {
            if x[i] < 2.0 || !t[i].is_finite() {
                return y[i];
            }
            let h = (x[i] / 4.0).max(2.0);
            let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for j in 0..x.len() {
                let u = (x[j] - x[i]).abs() / (h + 1e-9);
                if u >= 1.0 || x[j] < 1.0 || !t[j].is_finite() {
                    continue;
                }
                let w = (1.0 - u * u * u).powi(3);
                let dx = x[j] - x[i];
                sw += w;
                sx += w * dx;
                sy += w * t[j];
                sxx += w * dx * dx;
                sxy += w * dx * t[j];
            }
            let det = sw * sxx - sx * sx;
            let at = if det.abs() > 1e-12 * sw * sw {
                (sxx * sy - sx * sxy) / det
            } else {
                sy / sw
            };
            from(at)
        })
        .collect()
}

impl FsmModel {
    /// The model of a derivation.
    pub fn from_derivation(d: Derivation) -> Result<FsmModel, OdeError> {
        let x: Vec<f64> = d.ks.iter().map(|&k| f64::from(k)).collect();
        if x.len() < 2 {
            return Err(geometry_error("the FSM model needs N >= 1"));
        }
        // The calibrated values carry Monte Carlo noise (a few layouts,
        // 48 chords each); ℓ(k) in particular is a mean of rates that
        // differ by e^(b Δn) between a robot at the rim and one inside, so
        // it jumps by factors of several from one k to the next. A monotone
        // interpolant through those jumps would be a staircase, and every
        // step a pair of spurious folds; so both curves are smoothed across
        // k first (k = 0 and 1, a lone robot, are exact and kept).
        let join = isotonic(&smooth(&x, &d.join, |v| v, |v| v), false);
        let leave = isotonic(&smooth(&x, &d.leave, f64::ln, f64::exp), true);
        if join.iter().any(|v| !(v.is_finite() && *v > 0.0))
            || leave.iter().any(|v| !(v.is_finite() && *v > 0.0))
        {
            return Err(geometry_error(
                "the FSM model's derived rates are not all positive",
            ));
        }
        let mut d = d;
        d.join_model = join.clone();
        d.leave_model = leave.clone();
        Ok(FsmModel {
            robots: d.robots,
            nu: d.encounter_rate,
            join: Pchip::new(&x, &join),
            leave: Pchip::new(&x, &leave),
            derivation: d,
        })
    }

    fn rates<T: Scalar>(&self, phi: T) -> (T, T) {
        let k = phi * T::cst(f64::from(self.robots));
        (self.join.eval(k), self.leave.eval(k))
    }

    /// (p_J, dp_J/dφ, ℓ, dℓ/dφ) at φ.
    fn rates_d(&self, phi: f64) -> (f64, f64, f64, f64) {
        let (j, l) = self.rates(Jet::var(phi));
        (j.v, j.d, l.v, l.d)
    }

    /// Join rate per free robot ν p_J(k), leaving rate per resting robot
    /// ℓ(k), at k robots on a site.
    pub fn rates_at(&self, k: f64) -> (f64, f64) {
        let (j, l) = self.rates(k / f64::from(self.robots));
        (self.nu * j, l)
    }
}

impl System for FsmModel {
    fn dim(&self) -> usize {
        2
    }

    fn rhs(&self, u: &State, rho: f64) -> State {
        let (b, w) = (u[0], u[1]);
        let om = 1.0 - b - w;
        let (jb, lb) = self.rates(b);
        let (jw, lw) = self.rates(w);
        [
            self.nu * jb * om - b * lb,
            self.nu * jw * (1.0 - rho) * om - w * lw,
            0.0,
        ]
    }

    fn jacobian(&self, u: &State, rho: f64) -> Mat {
        let (b, w) = (u[0], u[1]);
        let om = 1.0 - b - w;
        let (jb, djb, lb, dlb) = self.rates_d(b);
        let (jw, djw, lw, dlw) = self.rates_d(w);
        let nu = self.nu;
        let q = 1.0 - rho;
        [
            [nu * (djb * om - jb) - lb - b * dlb, -nu * jb, 0.0],
            [-nu * q * jw, nu * q * (djw * om - jw) - lw - w * dlw, 0.0],
            [0.0; 3],
        ]
    }

    fn d_rho(&self, u: &State, _rho: f64) -> State {
        let om = 1.0 - u[0] - u[1];
        let (jw, _) = self.rates(u[1]);
        [0.0, -self.nu * jw * om, 0.0]
    }

    fn x_range(&self) -> (f64, f64) {
        (1e-12, 1.0)
    }

    fn reduce<T: Scalar>(&self, x: T) -> Reduction<T> {
        let one = T::cst(1.0);
        let nu = T::cst(self.nu);
        let (jx, lx) = self.rates(x);
        // Black balances: ν p_J(x) ω = x ℓ(x).
        let om = x * lx / (nu * jx);
        let w = one - x - om;
        let (jw, lw) = self.rates(w);
        // White: (1 − ρ) ν p_J(W) ω = W ℓ(W).
        let h = w * lw / (nu * jw);
        Reduction {
            rho: one - h / om,
            slack: [w, one - x],
        }
    }

    fn state_at(&self, x: f64, _rho: f64) -> State {
        let (jx, lx) = self.rates(x);
        let om = x * lx / (self.nu * jx);
        let mut u = [0.0; MAX_DIM];
        u[0] = x;
        u[1] = 1.0 - x - om;
        u
    }

    fn phi(&self, u: &State) -> (f64, f64) {
        (u[0], u[1])
    }
}

/// The FSM model on the two-population variant of docs/ODE.md §2: the
/// informed robots counted apart (state b_I, b_U, w_U), white recruiting
/// only the free non-informed robots instead of the share 1 − ρ of every
/// free robot (A6). Its drift is that of the exact-pool master equation
/// (`master::Pool::Exact`), of which it is the mean-field limit.
#[derive(Clone, Copy, Debug)]
pub struct TwoPopulationFsm<'a>(pub &'a FsmModel);

impl System for TwoPopulationFsm<'_> {
    fn dim(&self) -> usize {
        3
    }

    fn rhs(&self, u: &State, rho: f64) -> State {
        let m = self.0;
        let (bi, bu, w) = (u[0], u[1], u[2]);
        let f = 1.0 - rho - bu - w;
        let (jx, lx) = m.rates(bi + bu);
        let (jw, lw) = m.rates(w);
        [
            m.nu * jx * (rho - bi) - bi * lx,
            m.nu * jx * f - bu * lx,
            m.nu * jw * f - w * lw,
        ]
    }

    fn jacobian(&self, u: &State, rho: f64) -> Mat {
        let m = self.0;
        let (bi, bu, w) = (u[0], u[1], u[2]);
        let f = 1.0 - rho - bu - w;
        let (jx, djx, lx, dlx) = m.rates_d(bi + bu);
        let (jw, djw, lw, dlw) = m.rates_d(w);
        let nu = m.nu;
        // Rows: d/d(b_I, b_U, w_U); p_J and ℓ of black depend on b_I + b_U.
        let r0 = nu * djx * (rho - bi) - bi * dlx;
        let r1 = nu * djx * f - bu * dlx;
        [
            [r0 - nu * jx - lx, r0, 0.0],
            [r1, r1 - nu * jx - lx, -nu * jx],
            [0.0, -nu * jw, nu * (djw * f - jw) - lw - w * dlw],
        ]
    }

    fn d_rho(&self, u: &State, _rho: f64) -> State {
        let m = self.0;
        let (jx, _) = m.rates(u[0] + u[1]);
        let (jw, _) = m.rates(u[2]);
        [m.nu * jx, -m.nu * jx, -m.nu * jw]
    }

    fn x_range(&self) -> (f64, f64) {
        self.0.x_range()
    }

    fn reduce<T: Scalar>(&self, x: T) -> Reduction<T> {
        let m = self.0;
        let one = T::cst(1.0);
        let nu = T::cst(m.nu);
        let (jx, lx) = m.rates(x);
        // K: joins per free robot over leaves per member, on black.
        let k = nu * jx / lx;
        // Black balances with ω = x / K free robots in all.
        let om = x / k;
        let w = one - x - om;
        let (jw, lw) = m.rates(w);
        // White balances with H free non-informed robots; the informed
        // balance b_I = ρ K / (1 + K) then fixes ρ.
        let h = w * lw / (nu * jw);
        Reduction {
            rho: (one + k) * (om - h),
            slack: [w, one - x],
        }
    }

    fn state_at(&self, x: f64, rho: f64) -> State {
        let m = self.0;
        let (jx, lx) = m.rates(x);
        let k = m.nu * jx / lx;
        let bi = rho * k / (1.0 + k);
        [bi, x - bi, 1.0 - x - x / k]
    }

    fn phi(&self, u: &State) -> (f64, f64) {
        (u[0] + u[1], u[2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::equilibria::{equilibria, Stability};
    use roost_core::{Experiment, Profile};

    #[test]
    fn the_start_is_not_part_of_the_model() {
        let sc = Scenario::preset(Experiment::I, 20, 0.3, Profile::Paper).unwrap();
        let resting = Scenario {
            resting_on: Some("white".into()),
            ..sc.clone()
        };
        let json = |s: &Scenario| {
            serde_json::to_string(&derive(s, &Options::default()).unwrap().derivation).unwrap()
        };
        assert_eq!(json(&resting), json(&sc));
    }

    #[test]
    fn a_law_that_remembers_a_count_is_refused_by_name() {
        let mut sc = Scenario::preset(Experiment::I, 20, 0.3, Profile::Argos2018).unwrap();
        sc.params.controller.law = roost_core::params::Law::RememberedBand {
            k: 6,
            scope: roost_core::params::MemoryScope::All,
            at: roost_core::params::RememberAt::Join,
            lone_leaves: false,
        };
        let e = derive(&sc, &Options::default()).unwrap_err().to_string();
        assert!(
            e.starts_with("params.controller.law = RememberedBand"),
            "{e}"
        );
    }

    #[test]
    fn a_derivation_gives_the_same_bits_every_time() {
        // The wall's reaction chain once summed in a hash map's order,
        // which differs between maps: the last bits of ν moved from one
        // call to the next.
        let sc = Scenario::preset(Experiment::I, 20, 0.0, Profile::Argos2018).unwrap();
        let first =
            serde_json::to_string(&derive(&sc, &Options::default()).unwrap().derivation).unwrap();
        for _ in 0..4 {
            let again = derive(&sc, &Options::default()).unwrap();
            assert_eq!(serde_json::to_string(&again.derivation).unwrap(), first);
        }
    }

    /// A derivation by hand: constant p_J = 0.2, ℓ = 0.01 /s, ν = 0.005 /s.
    fn flat(robots: u32, join: f64, leave: f64, nu: f64) -> Derivation {
        let ks: Vec<u32> = (0..=robots).collect();
        let k = ks.len();
        Derivation {
            profile: "paper".into(),
            robots,
            regime: Regime::Diffusive,
            arena_radius: 1.0,
            walk_radius: 0.9,
            site_radius: 0.3,
            site_offset: 0.5,
            perceived_width: 0.5,
            turn_ticks: 5.0,
            wall_ticks: 10.0,
            forward_share: 0.8,
            turning_share: 0.2,
            mean_speed: 0.08,
            entries_driving: nu,
            entries_turning: 0.0,
            encounter_rate: nu,
            visit_time: 5.0,
            draws_per_visit: 5.0,
            walk_in: 10.0,
            leave_period: 10.0,
            packing: Packing::Hex,
            ks,
            join: vec![join; k],
            leave: vec![leave; k],
            n_mean: vec![0.0; k],
            n_min: vec![0.0; k],
            join_model: Vec::new(),
            leave_model: Vec::new(),
        }
    }

    #[test]
    fn the_two_population_fsm_ode_is_the_exact_chains_drift_and_balances_on_its_graph() {
        use crate::master::{Chain, Pool};
        use crate::model::fd_jacobian;
        let sc = Scenario::preset(Experiment::I, 20, 0.0, Profile::Paper).unwrap();
        let m = derive(&sc, &Options::default()).unwrap();
        let tp = TwoPopulationFsm(&m);
        let n = 20.0;
        for informed in [0u32, 6] {
            let rho = f64::from(informed) / n;
            let chain = Chain::new(&m, informed, Pool::Exact).unwrap();
            for s in 0..chain.len() {
                let v = chain.state(s);
                let u = [0, 1, 2].map(|k| f64::from(v[k]) / n);
                let (want, got) = (chain.drift(s), tp.rhs(&u, rho));
                for k in 0..3 {
                    assert!(
                        (got[k] - want[k]).abs() < 1e-14,
                        "state {v:?}: {got:?} {want:?}"
                    );
                }
                if informed == 0 {
                    // Without informed robots it is the FSM ODE in (b_U, w_U).
                    let paper = m.rhs(&[u[1], u[2], 0.0], 0.0);
                    assert!((got[1] - paper[0]).abs() < 1e-15 && (got[2] - paper[1]).abs() < 1e-15);
                }
                if s % 37 == 0 && u[1] + u[2] < 0.95 {
                    let (a, b) = (tp.jacobian(&u, rho), fd_jacobian(&tp, &u, rho));
                    for r in 0..3 {
                        for c in 0..3 {
                            assert!(
                                (a[r][c] - b[r][c]).abs() < 1e-6 * (1.0 + a[r][c].abs()),
                                "{v:?} [{r}][{c}]: {} {}",
                                a[r][c],
                                b[r][c]
                            );
                        }
                    }
                }
            }
        }
        // Every point of the graph rho = R(x) inside the simplex is an
        // equilibrium.
        let mut checked = 0;
        for i in 1..200 {
            let x = f64::from(i) / 200.0;
            let r = tp.reduce(x);
            if !(0.0..=1.0).contains(&r.rho) || r.slack.iter().any(|&s| s < 0.0) {
                continue;
            }
            let u = tp.state_at(x, r.rho);
            let f = tp.rhs(&u, r.rho);
            assert!(f.iter().all(|v| v.abs() < 1e-12), "x {x}: {f:?}");
            assert!(
                u.iter().all(|&v| v >= -1e-12) && u[0] <= r.rho + 1e-12,
                "{u:?}"
            );
            checked += 1;
        }
        assert!(checked > 20, "{checked}");
    }

    #[test]
    fn constant_rates_give_the_hand_computed_linear_equilibrium() {
        // dφ_b/dt = ν p ω − ℓ φ_b, dφ_w/dt = ν p (1 − ρ) ω − ℓ φ_w.
        // At ρ = 0 by symmetry φ_b = φ_w = φ with ν p (1 − 2φ) = ℓ φ:
        // φ = ν p / (ℓ + 2 ν p) = 0.001 / 0.012 = 1/12.
        let m = FsmModel::from_derivation(flat(20, 0.2, 0.01, 0.005)).unwrap();
        let (j, l) = m.rates_at(7.0);
        assert!((j - 0.001).abs() < 1e-15 && (l - 0.01).abs() < 1e-15);
        let eq = equilibria(&m, 0.0);
        assert_eq!(eq.len(), 1, "{eq:?}");
        assert!((eq[0].phi_b - 1.0 / 12.0).abs() < 1e-9 && (eq[0].phi_w - 1.0 / 12.0).abs() < 1e-9);
        assert_eq!(eq[0].stability, Stability::Stable);
        // At ρ = 1 white gets nothing: φ_b = ν p / (ℓ + ν p) = 1/11.
        let eq = equilibria(&m, 1.0);
        assert_eq!(eq.len(), 1);
        assert!((eq[0].phi_b - 1.0 / 11.0).abs() < 1e-9 && eq[0].phi_w.abs() < 1e-9);
    }

    #[test]
    fn derived_rates_follow_their_formulas_for_the_paper_profile() {
        let sc = Scenario::preset(Experiment::I, 20, 0.0, Profile::Paper).unwrap();
        let m = derive(&sc, &Options::default()).unwrap();
        let d = &m.derivation;
        let c = &sc.params.controller;
        assert_eq!(d.regime, Regime::Diffusive);
        // Crofton: entries per second = forward share × v × width / area.
        let v = sc.params.robot.step_length() / TICK;
        let by_hand = d.forward_share * v * d.perceived_width
            / (std::f64::consts::PI * d.walk_radius * d.walk_radius);
        assert!((d.entries_driving / by_hand - 1.0).abs() < 1e-12);
        assert!((d.encounter_rate - d.entries_driving - d.entries_turning).abs() < 1e-15);
        // A lone resting robot hears nobody: n = 0, P_leave = 1, so it
        // leaves after the walk-in and one leave period.
        let l1 = d.leave[1];
        assert!(
            (l1 - 1.0 / (d.walk_in + d.leave_period / c.p_leave(0))).abs() < 1e-12,
            "{l1}"
        );
        assert_eq!(d.leave_period, f64::from(c.leave_period) * TICK);
        // p_J rises with k (more Stay messages) and ℓ falls.
        assert!(d.join[0] < d.join[10] && d.join[10] <= 1.0);
        assert!(d.leave[10] < d.leave[1]);
        // Without messages p_J(0) is at least one draw of P_stay(0) and at
        // most the draws of a visit.
        let p0 = c.p_stay(0);
        assert!(d.join[0] >= p0 * 0.99, "{}", d.join[0]);
        assert!(
            d.join[0] <= 1.0 - (1.0 - p0).powf(d.draws_per_visit + 1.0),
            "{}",
            d.join[0]
        );
    }

    #[test]
    fn an_arena_without_two_sites_is_refused() {
        let sc = Scenario::preset(Experiment::III, 20, 0.0, Profile::Paper).unwrap();
        if sc.arena.sites.len() != 2 {
            let e = derive(&sc, &Options::default()).unwrap_err().to_string();
            assert!(e.contains("two sites"), "{e}");
        }
    }
}
