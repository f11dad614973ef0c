//! One page's simulation: a live [`World`] (or a loaded replay) driven by
//! [`Command`]s and turned into frames. No networking here, so the
//! behaviour of every command can be tested directly.

use std::sync::Arc;
use std::time::{Duration, Instant};

use roost_core::{Flocking, KindId, Scenario, Swarm, World};

use crate::frame::{self, Header};
use crate::protocol::{Command, Speed};
use crate::record::Replay;
use crate::MAX_ROBOTS;

/// Speed a session starts with: real time, 10 ticks per second.
pub const DEFAULT_SPEED: Speed = Speed::TicksPerSecond(10);

/// A live world of one of the built-in controllers: the paper's
/// aggregation, or ARGoS's flocking (a controller registered by another
/// program plays from its recordings).
enum LiveWorld {
    Aggregation(World),
    Flocking(World<Flocking>),
}

impl LiveWorld {
    fn new(scenario: &Scenario, seed: u64) -> Result<LiveWorld, String> {
        let name = &scenario.controller.name;
        if name == roost_core::flocking::FLOCKING {
            let c = Flocking::from_scenario(scenario).map_err(|e| e.to_string())?;
            let spatial = scenario.robots as usize >= roost_core::world::SPATIAL_LAYOUT_THRESHOLD;
            World::with_controller(scenario, seed, c, spatial)
                .map(LiveWorld::Flocking)
                .map_err(|e| e.to_string())
        } else {
            World::new(scenario, seed)
                .map(LiveWorld::Aggregation)
                .map_err(|e| e.to_string())
        }
    }

    fn step(&mut self) {
        match self {
            LiveWorld::Aggregation(w) => w.step(),
            LiveWorld::Flocking(w) => w.step(),
        }
    }

    fn place(&mut self, i: usize, x: f64, y: f64) {
        match self {
            LiveWorld::Aggregation(w) => w.place(i, x, y),
            LiveWorld::Flocking(w) => w.place(i, x, y),
        }
    }

    fn drive(&mut self, i: usize, motion: Option<roost_core::Motion>) {
        match self {
            LiveWorld::Aggregation(w) => w.drive(i, motion),
            LiveWorld::Flocking(w) => w.drive(i, motion),
        }
    }

    fn set_informed(&mut self, i: usize, informed: bool) {
        match self {
            LiveWorld::Aggregation(w) => w.set_informed(i, informed),
            LiveWorld::Flocking(w) => w.set_informed(i, informed),
        }
    }
}

impl std::ops::Deref for LiveWorld {
    type Target = Swarm;
    fn deref(&self) -> &Swarm {
        match self {
            LiveWorld::Aggregation(w) => w.swarm(),
            LiveWorld::Flocking(w) => w.swarm(),
        }
    }
}

enum Source {
    Live {
        world: Box<LiveWorld>,
        scenario: Box<Scenario>,
        colours: Vec<KindId>,
        counts: Vec<u32>,
    },
    Replay {
        replay: Arc<Replay>,
        frame: usize,
    },
}

/// A simulation (or replay) owned by one WebSocket connection.
pub struct Session {
    source: Source,
    seed: u64,
    playing: bool,
    speed: Speed,
    selected: Option<u32>,
    driven: Vec<bool>,
    /// Ticks (live) or frames (replay) owed by the pacing but not yet run.
    due: f64,
    /// Phi of each kind of site at the current instant.
    phi: Vec<f64>,
    dirty: bool,
}

fn check_robots(scenario: &Scenario) -> Result<(), String> {
    if scenario.robots > MAX_ROBOTS {
        return Err(format!(
            "robots = {}: the viewer simulates at most {MAX_ROBOTS} robots",
            scenario.robots
        ));
    }
    Ok(())
}

impl Session {
    /// A live run of `scenario` with `seed`, paused at tick 0.
    pub fn live(scenario: Scenario, seed: u64) -> Result<Session, String> {
        let (source, n) = live_source(scenario, seed)?;
        let mut s = Session {
            source,
            seed,
            playing: false,
            speed: DEFAULT_SPEED,
            selected: None,
            driven: vec![false; n],
            due: 0.0,
            phi: Vec::new(),
            dirty: true,
        };
        s.update_phi();
        Ok(s)
    }

    /// A replay of a recorded run, paused at its first frame.
    pub fn replay(replay: Arc<Replay>) -> Session {
        let seed = replay.seed;
        let mut s = Session {
            source: Source::Replay { replay, frame: 0 },
            seed,
            playing: false,
            speed: DEFAULT_SPEED,
            selected: None,
            driven: Vec::new(),
            due: 0.0,
            phi: Vec::new(),
            dirty: true,
        };
        s.update_phi();
        s
    }

    fn restart(&mut self, scenario: Scenario, seed: u64) -> Result<(), String> {
        let (source, n) = live_source(scenario, seed)?;
        self.source = source;
        self.driven = vec![false; n];
        self.seed = seed;
        self.selected = None;
        self.due = 0.0;
        self.dirty = true;
        self.update_phi();
        Ok(())
    }

    /// Is this a replay?
    pub fn is_replay(&self) -> bool {
        matches!(self.source, Source::Replay { .. })
    }

    /// Playing (not paused)?
    pub fn playing(&self) -> bool {
        self.playing
    }

    /// The scenario being shown.
    pub fn scenario(&self) -> &Scenario {
        match &self.source {
            Source::Live { scenario, .. } => scenario,
            Source::Replay { replay, .. } => &replay.scenario,
        }
    }

    /// The current tick.
    pub fn tick(&self) -> u64 {
        match &self.source {
            Source::Live { world, .. } => world.tick(),
            Source::Replay { replay, frame } => replay.frame(*frame).0,
        }
    }

    /// What anyone sees of the live world (`None` in a replay).
    pub fn world(&self) -> Option<&Swarm> {
        match &self.source {
            Source::Live { world, .. } => Some(world),
            Source::Replay { .. } => None,
        }
    }

    fn robots(&self) -> u32 {
        self.scenario().robots
    }

    fn update_phi(&mut self) {
        self.phi = match &mut self.source {
            Source::Live {
                world,
                scenario,
                colours,
                counts,
            } => {
                world.site_counts(counts);
                roost_core::metrics::phi_per_kind(
                    counts,
                    colours,
                    scenario.arena.kinds.len(),
                    scenario.robots,
                )
            }
            Source::Replay { replay, frame } => {
                let (_, cols) = replay.frame(*frame);
                frame::phis_from_columns(
                    cols,
                    replay.robots(),
                    replay.scale,
                    &replay.scenario.arena,
                )
            }
        };
    }

    /// The JSON text message that describes the run (sent on connect and
    /// after every restart; the page clears its chart on it).
    pub fn describe(&self) -> String {
        let sc = self.scenario();
        let sites: Vec<_> = sc
            .arena
            .sites
            .iter()
            .map(|s| {
                let kind = &sc.arena.kinds[usize::from(s.kind)];
                serde_json::json!({"colour": kind.name, "kind": kind.name, "reading": kind.reading, "x": s.x, "y": s.y, "radius": s.radius})
            })
            .collect();
        let (frames, every) = match &self.source {
            Source::Replay { replay, .. } => (replay.len(), replay.every),
            Source::Live { .. } => (0, 0),
        };
        serde_json::json!({
            "type": "scenario",
            "mode": if self.is_replay() { "replay" } else { "live" },
            "arena": sc.experiment.map(|e| e.number()),
            "radius": sc.arena.radius,
            "sites": sites,
            "walls": sc.arena.walls,
            "lights": sc.arena.lights.iter().map(|l| {
                serde_json::json!({"x": l.x, "y": l.y, "reach": l.reach, "seen_by": l.seen_by})
            }).collect::<Vec<_>>(),
            "kinds": sc.arena.kinds,
            "robots": sc.robots,
            "informed": sc.informed,
            "informed_count": sc.informed_count(),
            // Every informed group, the paper's `informed` shorthand first:
            // the robots the frames mark informed are their sum.
            "groups": sc.all_groups().iter().zip(sc.group_counts()).map(|(g, n)| {
                serde_json::json!({"name": g.name, "proportion": g.proportion, "count": n, "accepts": g.accepts})
            }).collect::<Vec<_>>(),
            "informed_total": sc.group_counts().iter().sum::<u32>(),
            "profile": sc.profile.name(),
            "seed": self.seed,
            "body_radius": sc.params.robot.body_radius,
            "ticks": sc.ticks,
            "frames": frames,
            "every": every,
            "max_robots": MAX_ROBOTS,
            "speed": match self.speed { Speed::Max => 0, Speed::TicksPerSecond(s) => s },
        })
        .to_string()
    }

    /// Replay only: the Phi series of the whole recording, for the chart:
    /// `phi[k]` is the series of kind k; `phi_b` and `phi_w` repeat those of
    /// the paper's colours (zeros where the arena lacks one).
    pub fn series(&self) -> Option<String> {
        let Source::Replay { replay, .. } = &self.source else {
            return None;
        };
        let p = replay.phis();
        let kinds = &replay.scenario.arena.kinds;
        let round = |v: f64| (v * 1e4).round() / 1e4;
        let of_kind = |k: usize| -> Vec<f64> { p.iter().map(|s| round(s.1[k])).collect() };
        let paper = roost_core::metrics::PaperKinds::of(kinds);
        let (phi_b, phi_w): (Vec<f64>, Vec<f64>) = p
            .iter()
            .map(|s| {
                let (b, w) = paper.phis_of(&s.1);
                (round(b), round(w))
            })
            .unzip();
        Some(
            serde_json::json!({
                "type": "series",
                "ticks": p.iter().map(|s| s.0).collect::<Vec<_>>(),
                "phi": (0..kinds.len()).map(of_kind).collect::<Vec<_>>(),
                "phi_b": phi_b,
                "phi_w": phi_w,
            })
            .to_string(),
        )
    }

    fn robot(&self, robot: u32) -> Result<usize, String> {
        if robot >= self.robots() {
            return Err(format!(
                "robot {robot} does not exist: N = {}",
                self.robots()
            ));
        }
        Ok(robot as usize)
    }

    fn live_world(&mut self, what: &str) -> Result<&mut LiveWorld, String> {
        match &mut self.source {
            Source::Live { world, .. } => Ok(world),
            Source::Replay { .. } => Err(format!("{what}: a replay is read-only")),
        }
    }

    /// Applies a command. `Ok(true)`: the run restarted (send
    /// [`Session::describe`] again). `Err`: the reply for the page; the
    /// session is unchanged.
    pub fn apply(&mut self, cmd: Command) -> Result<bool, String> {
        self.dirty = true;
        match cmd {
            Command::Play => self.playing = true,
            Command::Pause => self.playing = false,
            Command::Speed(s) => {
                self.speed = s;
                self.due = 0.0;
            }
            Command::Step(n) => {
                self.playing = false;
                match &mut self.source {
                    Source::Live { world, .. } => {
                        for _ in 0..n {
                            world.step();
                        }
                    }
                    Source::Replay { replay, frame } => {
                        *frame = (*frame + n as usize).min(replay.len() - 1)
                    }
                }
                self.update_phi();
            }
            Command::Reset(seed) => {
                let scenario = self.live_scenario("reset")?;
                let seed = seed.unwrap_or(self.seed.wrapping_add(1));
                self.restart(scenario, seed)?;
                return Ok(true);
            }
            Command::Configure(c) => {
                let old = self.live_scenario("configure")?;
                let mut scenario =
                    roost_core::Scenario::preset(c.arena, c.robots, c.informed, c.profile)
                        .map_err(|e| e.to_string())?;
                scenario.ticks = old.ticks;
                scenario.sample_every = old.sample_every;
                self.restart(scenario, c.seed.unwrap_or(self.seed))?;
                return Ok(true);
            }
            Command::Select(r) => {
                if let Some(r) = r {
                    self.robot(r)?;
                }
                self.selected = r;
            }
            Command::Place { robot, x, y } => {
                let i = self.robot(robot)?;
                let (x, y) = roost_core::world::onto_floor(x, y, self.scenario().arena.radius)?;
                self.live_world("place")?.place(i, x, y);
                self.update_phi();
            }
            Command::Drive { robot, motion } => {
                let i = self.robot(robot)?;
                self.live_world("drive")?.drive(i, Some(motion));
                self.driven[i] = true;
            }
            Command::SetInformed { robot, informed } => {
                let i = self.robot(robot)?;
                self.live_world("informed")?.set_informed(i, informed);
            }
            Command::Release(robot) => {
                let i = self.robot(robot)?;
                self.live_world("release")?.drive(i, None);
                self.driven[i] = false;
            }
            Command::Seek(k) => match &mut self.source {
                Source::Replay { replay, frame } => {
                    if k as usize >= replay.len() {
                        return Err(format!(
                            "seek frame {k}: the replay has {} frames",
                            replay.len()
                        ));
                    }
                    *frame = k as usize;
                    self.update_phi();
                }
                Source::Live { .. } => return Err("seek: only a replay can seek".into()),
            },
        }
        Ok(false)
    }

    fn live_scenario(&self, what: &str) -> Result<Scenario, String> {
        match &self.source {
            Source::Live { scenario, .. } => Ok((**scenario).clone()),
            Source::Replay { .. } => Err(format!("{what}: a replay is read-only")),
        }
    }

    /// Runs what the pacing owes for `dt` of wall time, spending at most
    /// `budget` stepping (the backlog is dropped rather than carried, so a
    /// slow machine shows fewer ticks per second instead of freezing).
    /// Returns whether anything changed since the last frame.
    pub fn advance(&mut self, dt: Duration, budget: Duration) -> bool {
        if self.playing {
            let start = Instant::now();
            match &mut self.source {
                Source::Live {
                    world, scenario, ..
                } => {
                    let end = scenario.ticks;
                    let mut n = match self.speed {
                        Speed::Max => u64::MAX,
                        Speed::TicksPerSecond(s) => {
                            self.due += f64::from(s) * dt.as_secs_f64();
                            self.due.floor() as u64
                        }
                    };
                    let mut ran = 0u64;
                    while n > 0 {
                        world.step();
                        ran += 1;
                        n -= 1;
                        if world.tick() == end {
                            // The run's nominal end: pause there once;
                            // play continues past it.
                            self.playing = false;
                            break;
                        }
                        if ran % 4 == 0 && start.elapsed() >= budget {
                            break;
                        }
                    }
                    self.due = if n == 0 || n == u64::MAX {
                        (self.due - ran as f64).max(0.0)
                    } else {
                        0.0
                    };
                    if ran > 0 {
                        self.dirty = true;
                    }
                }
                Source::Replay { replay, frame } => {
                    let fps = match self.speed {
                        Speed::Max => f64::INFINITY,
                        Speed::TicksPerSecond(s) => f64::from(s) / replay.every as f64,
                    };
                    self.due += fps * dt.as_secs_f64();
                    let step = if self.due.is_finite() {
                        self.due.floor()
                    } else {
                        1.0
                    };
                    self.due -= step.min(self.due);
                    if step >= 1.0 {
                        *frame = (*frame + step as usize).min(replay.len() - 1);
                        if *frame + 1 == replay.len() {
                            self.playing = false;
                        }
                        self.dirty = true;
                    }
                }
            }
            if self.dirty {
                self.update_phi();
            }
        }
        self.dirty
    }

    /// The binary frame of the current instant (clears the change flag).
    pub fn frame(&mut self) -> Vec<u8> {
        self.dirty = false;
        let sc = self.scenario();
        let n = sc.robots as usize;
        let kinds = &sc.arena.kinds;
        let mut out = Vec::with_capacity(frame::header_len(kinds.len()) + frame::columns_len(n));
        let (scale, frame_index, frames) = match &self.source {
            Source::Live { scenario, .. } => (frame::scale_for(scenario.arena.radius), 0, 0),
            Source::Replay { replay, frame } => (replay.scale, *frame as u32, replay.len() as u32),
        };
        let (phi_b, phi_w) = roost_core::metrics::PaperKinds::of(kinds).phis_of(&self.phi);
        Header {
            playing: self.playing,
            replay: self.is_replay(),
            robots: n as u32,
            tick: self.tick(),
            scale,
            phi_b,
            phi_w,
            phi: self.phi.clone(),
            selected: self.selected,
            frame: frame_index,
            frames,
        }
        .write(&mut out);
        match &self.source {
            Source::Live { world, .. } => {
                frame::encode_columns(world, scale, &self.driven, &mut out)
            }
            Source::Replay { replay, frame } => out.extend_from_slice(replay.frame(*frame).1),
        }
        out
    }
}

pub use roost_core::world::PLACE_REACH;

fn live_source(scenario: Scenario, seed: u64) -> Result<(Source, usize), String> {
    check_robots(&scenario)?;
    scenario.validate().map_err(|e| e.to_string())?;
    let world = LiveWorld::new(&scenario, seed)?;
    let colours = world.site_kinds();
    let counts = vec![0; colours.len()];
    let n = world.len();
    let source = Source::Live {
        world: Box::new(world),
        scenario: Box::new(scenario),
        colours,
        counts,
    };
    Ok((source, n))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::parse;
    use crate::record::Recorder;
    use roost_core::{Experiment, Profile};

    fn session(n: u32) -> Session {
        Session::live(
            Scenario::preset(Experiment::I, n, 0.0, Profile::Paper).unwrap(),
            1,
        )
        .unwrap()
    }

    fn cmd(s: &mut Session, text: &str) -> Result<bool, String> {
        s.apply(parse(text).map_err(|e| e.0)?)
    }

    #[test]
    fn frames_have_the_documented_size() {
        let mut s = session(50);
        assert_eq!(s.frame().len(), frame::header_len(2) + 6 * 50);
    }

    #[test]
    fn a_flocking_run_plays_live_with_its_light_and_its_informed_robots() {
        let scenario = Scenario::flocking(10, 0.3).unwrap();
        let mut s = Session::live(scenario.clone(), 2).unwrap();
        let d: serde_json::Value = serde_json::from_str(&s.describe()).unwrap();
        assert_eq!(d["walls"], false);
        assert_eq!(d["lights"][0]["x"], 8.9);
        assert_eq!(d["informed_total"], 3);
        let before = s.world().unwrap().xs().to_vec();
        cmd(&mut s, r#"{"type":"step","ticks":200}"#).unwrap();
        assert_eq!(s.tick(), 200);
        // The same bits as a run of the flocking controller outside the viewer.
        let mut w = World::with_controller(
            &scenario,
            2,
            Flocking::from_scenario(&scenario).unwrap(),
            false,
        )
        .unwrap();
        for _ in 0..200 {
            w.step();
        }
        assert_eq!(s.world().unwrap().xs(), w.xs());
        assert_ne!(s.world().unwrap().xs(), &before[..]);
        assert_eq!(
            s.world().unwrap().informed().iter().filter(|&&b| b).count(),
            3
        );
        assert_eq!(s.frame().len(), frame::header_len(2) + 6 * 10);
    }

    #[test]
    fn frames_and_replay_series_carry_phi_for_every_kind() {
        let scenario = Scenario::best_of(4, 20, 0.0, Profile::Paper).unwrap();
        let mut live = Session::live(scenario.clone(), 5).unwrap();
        cmd(&mut live, r#"{"type":"step","ticks":1000}"#).unwrap();
        cmd(&mut live, r#"{"type":"step","ticks":1000}"#).unwrap();
        let f = live.frame();
        let h = Header::read(&f).unwrap();
        assert_eq!(f.len(), frame::header_len(4) + 6 * 20);
        // The header's Phi list is the world's, kind by kind.
        let world = live.world().unwrap();
        let mut counts = vec![0; world.site_kinds().len()];
        world.site_counts(&mut counts);
        let expected = roost_core::metrics::phi_per_kind(&counts, &world.site_kinds(), 4, 20);
        assert_eq!(h.phi.len(), 4);
        for (got, want) in h.phi.iter().zip(&expected) {
            assert!((got - want).abs() < 1e-6, "{:?} vs {expected:?}", h.phi);
        }
        assert!(
            expected.iter().any(|&p| p > 0.0),
            "someone rests after 2,000 ticks"
        );

        let mut rec = Recorder::create(Vec::new(), &scenario, 5, 500).unwrap();
        roost_core::run_observed(
            &scenario,
            5,
            roost_core::Stepping::Serial,
            |w: &roost_core::Swarm| {
                if w.tick() <= 2000 {
                    rec.observe(w).unwrap();
                }
            },
        )
        .unwrap();
        let replay = Session::replay(Arc::new(
            Replay::from_bytes(&rec.finish().unwrap()).unwrap(),
        ));
        let series: serde_json::Value = serde_json::from_str(&replay.series().unwrap()).unwrap();
        let phi = series["phi"].as_array().unwrap();
        assert_eq!(phi.len(), 4);
        assert_eq!(
            phi[0].as_array().unwrap().len(),
            series["ticks"].as_array().unwrap().len()
        );
        // The frame at tick 2,000 matches the live run within quantisation.
        let last: Vec<f64> = phi
            .iter()
            .map(|k| k.as_array().unwrap()[4].as_f64().unwrap())
            .collect();
        assert_eq!(series["ticks"][4], 2000);
        for (got, want) in last.iter().zip(&expected) {
            assert!(
                (got - want).abs() <= 0.05 + 1e-9,
                "{last:?} vs {expected:?}"
            );
        }
    }

    #[test]
    fn step_place_drive_and_informed() {
        let mut s = session(20);
        cmd(&mut s, r#"{"type":"step","ticks":5}"#).unwrap();
        assert_eq!(s.tick(), 5);
        cmd(&mut s, r#"{"type":"place","robot":2,"x":0.5,"y":-0.25}"#).unwrap();
        let w = s.world().unwrap();
        assert!((w.xs()[2] - 0.5).abs() < 0.2 && (w.ys()[2] + 0.25).abs() < 0.2);
        cmd(&mut s, r#"{"type":"informed","robot":4,"value":true}"#).unwrap();
        assert!(s.world().unwrap().informed()[4]);
        cmd(&mut s, r#"{"type":"drive","robot":4,"motion":"forward"}"#).unwrap();
        let f = s.frame();
        assert_eq!(
            f[frame::header_len(2) + 5 * 20 + 4] & (frame::FLAG_DRIVEN | frame::FLAG_INFORMED),
            12
        );
        cmd(&mut s, r#"{"type":"release","robot":4}"#).unwrap();
        assert!(cmd(&mut s, r#"{"type":"place","robot":20,"x":0,"y":0}"#)
            .unwrap_err()
            .contains("N = 20"));
        assert!(cmd(&mut s, r#"{"type":"seek","frame":1}"#).is_err());
    }

    #[test]
    fn place_clamps_just_outside_the_wall_and_refuses_absurd_points() {
        let mut s = session(20);
        let r = s.scenario().arena.radius;
        // Just outside the wall: onto the wall, same direction.
        cmd(
            &mut s,
            &format!(r#"{{"type":"place","robot":3,"x":{},"y":0}}"#, r + 0.5),
        )
        .unwrap();
        let w = s.world().unwrap();
        let body = s.scenario().params.robot.body_radius;
        assert!(
            w.xs()[3] > r - 2.0 * body && w.xs()[3] <= r,
            "{}",
            w.xs()[3]
        );
        assert!(w.ys()[3].abs() < body);
        // Far outside (the clamp overflowed to the centre before): refused,
        // and the robot stays where it was.
        let before = (w.xs()[3], w.ys()[3]);
        for (x, y) in [
            ("1e300", "0"),
            ("-1e160", "0"),
            ("1e200", "1e200"),
            ("0", "1e5"),
        ] {
            let e = cmd(
                &mut s,
                &format!(r#"{{"type":"place","robot":3,"x":{x},"y":{y}}}"#),
            )
            .unwrap_err();
            assert!(e.starts_with("place") && e.contains("arena radii"), "{e}");
            let w = s.world().unwrap();
            assert_eq!((w.xs()[3], w.ys()[3]), before, "({x}, {y})");
        }
        let e = cmd(&mut s, r#"{"type":"place","robot":3,"x":1e300,"y":0}"#).unwrap_err();
        assert!(e.contains("1e300"), "{e}");
    }

    #[test]
    fn configure_restarts_and_bounds_n() {
        let mut s = session(20);
        cmd(&mut s, r#"{"type":"step","ticks":3}"#).unwrap();
        let restarted = cmd(
            &mut s,
            r#"{"type":"configure","arena":2,"robots":30,"informed":0.5,"profile":"paper"}"#,
        )
        .unwrap();
        assert!(restarted);
        assert_eq!((s.tick(), s.world().unwrap().len()), (0, 30));
        assert_eq!(
            s.world().unwrap().informed().iter().filter(|&&b| b).count(),
            15
        );
        let e = cmd(
            &mut s,
            r#"{"type":"configure","arena":1,"robots":50000,"informed":0,"profile":"paper"}"#,
        )
        .unwrap_err();
        assert!(e.contains("20000"), "{e}");
        assert_eq!(s.world().unwrap().len(), 30);
    }

    #[test]
    fn pacing_runs_the_owed_ticks() {
        let mut s = session(20);
        s.apply(Command::Play).unwrap();
        s.apply(Command::Speed(Speed::TicksPerSecond(100))).unwrap();
        s.advance(Duration::from_millis(100), Duration::from_secs(1));
        assert_eq!(s.tick(), 10);
        s.apply(Command::Speed(Speed::Max)).unwrap();
        s.advance(Duration::from_millis(10), Duration::from_millis(5));
        assert!(s.tick() > 10);
    }
}
