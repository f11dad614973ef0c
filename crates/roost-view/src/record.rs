//! The trajectory file: `roost run --record FILE` writes it, `roost view
//! --replay FILE` plays it back.
//!
//! Format, version 1, all integers little-endian:
//!
//! | offset | type | field |
//! |---|---|---|
//! | 0 | 8 bytes | magic `ROOSTTRJ` |
//! | 8 | `u16` | format version, 1 |
//! | 10 | `u16` | the paper's arena (1–3), 0 for a custom one (the TOML does not carry it) |
//! | 12 | `u32` | N, robots |
//! | 16 | `u64` | seed |
//! | 24 | `u32` | K, ticks between frames |
//! | 28 | `f64` | scale, metres per position unit |
//! | 36 | `u32` | L, bytes of the scenario TOML |
//! | 40 | L bytes | the scenario as TOML (`Scenario::to_toml`), UTF-8 |
//! | 40 + L | frames | each: `u64` tick, then the robot columns of [`crate::frame`] (6N bytes) |
//!
//! The first frame is tick 0 (the start positions), then every K ticks.
//! The frame count is implied by the file length, so a recorder streams
//! frames without seeking back. A run of 100,000 ticks with 20 robots
//! recorded every 10 ticks takes 1.3 MB.
//!
//! The reader trusts nothing in a file: the header is checked before any
//! allocation it would size (N at most [`crate::MAX_ROBOTS`], the bound of
//! the live viewer; the scenario at most [`MAX_SCENARIO_BYTES`]), the
//! embedded scenario is validated, and the frames must fill the rest of
//! the file exactly. Property tests (`tests/fuzz.rs`) feed it arbitrary and
//! damaged files.

use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};

use roost_core::{Scenario, ScenarioError, Swarm};

use crate::{frame, MAX_ROBOTS};

/// The magic bytes that open a trajectory file.
pub const MAGIC: &[u8; 8] = b"ROOSTTRJ";
/// The trajectory format version this crate writes and reads.
pub const VERSION: u16 = 1;
const FIXED_HEADER: usize = 40;
/// Largest embedded scenario read, bytes (a scenario TOML is about 2 kB).
pub const MAX_SCENARIO_BYTES: usize = 1 << 20;

/// What can go wrong reading or writing a trajectory file.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file could not be read or written.
    #[error("{}: {cause}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause (in the message, so not a source: it prints once).
        cause: io::Error,
    },
    /// Not a trajectory file.
    #[error("not a roost trajectory file (expected magic ROOSTTRJ)")]
    Magic,
    /// A format version this build does not read.
    #[error("trajectory format version {0}: this roost reads version {VERSION}")]
    Version(u16),
    /// The header or a frame is cut short.
    #[error("trajectory file truncated: {0}")]
    Truncated(String),
    /// The embedded scenario is invalid.
    #[error("embedded scenario: {0}")]
    Scenario(ScenarioError),
    /// The header contradicts itself.
    #[error("trajectory header: {0}")]
    Header(String),
    /// More robots than the viewer shows (refused from the header alone).
    #[error("the recording has {0} robots: the viewer shows at most {MAX_ROBOTS} robots")]
    TooManyRobots(u32),
}

/// Streams a run into a trajectory file, one frame every K ticks.
pub struct Recorder<W: Write> {
    out: W,
    every: u64,
    scale: f64,
    buf: Vec<u8>,
    frames: u64,
}

impl<W: Write> Recorder<W> {
    /// Writes the header and the tick-0 frame (the start positions, which
    /// `World::new` reproduces exactly from scenario and seed). `every`
    /// must be in 1..=`u32::MAX`.
    pub fn create(
        mut out: W,
        scenario: &Scenario,
        seed: u64,
        every: u64,
    ) -> Result<Self, RecordError> {
        if every == 0 {
            return Err(RecordError::Header(
                "record every 0 ticks: expected at least 1 tick between frames".into(),
            ));
        }
        let every32 = u32::try_from(every).map_err(|_| {
            RecordError::Header(format!("record every {every} ticks: at most {}", u32::MAX))
        })?;
        let scale = frame::scale_for(scenario.arena.radius);
        let toml = roost_input::scenario_to_toml(scenario);
        let mut head = Vec::with_capacity(FIXED_HEADER + toml.len());
        head.extend_from_slice(MAGIC);
        head.extend_from_slice(&VERSION.to_le_bytes());
        head.extend_from_slice(
            &u16::from(scenario.experiment.map_or(0, |e| e.number())).to_le_bytes(),
        );
        head.extend_from_slice(&scenario.robots.to_le_bytes());
        head.extend_from_slice(&seed.to_le_bytes());
        head.extend_from_slice(&every32.to_le_bytes());
        head.extend_from_slice(&scale.to_le_bytes());
        head.extend_from_slice(&(toml.len() as u32).to_le_bytes());
        head.extend_from_slice(toml.as_bytes());
        out.write_all(&head).map_err(io_err)?;
        let mut rec = Recorder {
            out,
            every,
            scale,
            buf: Vec::new(),
            frames: 0,
        };
        let start = roost_core::Swarm::start(scenario, seed)?;
        rec.write_frame(&start).map_err(io_err)?;
        Ok(rec)
    }

    /// Called after every tick: writes a frame when the tick is a multiple
    /// of K.
    pub fn observe(&mut self, world: &Swarm) -> io::Result<()> {
        if world.tick() % self.every == 0 {
            self.write_frame(world)?;
        }
        Ok(())
    }

    fn write_frame(&mut self, world: &Swarm) -> io::Result<()> {
        self.buf.clear();
        self.buf.extend_from_slice(&world.tick().to_le_bytes());
        frame::encode_columns(world, self.scale, &[], &mut self.buf);
        self.frames += 1;
        self.out.write_all(&self.buf)
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Flushes and returns the writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Magic, version and N: everything in the fixed header that decides
/// whether the rest is worth reading.
fn check_fixed_header(bytes: &[u8]) -> Result<(), RecordError> {
    if bytes.len() < 8 || &bytes[..8] != MAGIC {
        return Err(RecordError::Magic);
    }
    if bytes.len() < FIXED_HEADER {
        return Err(RecordError::Truncated(format!(
            "{} header bytes of {FIXED_HEADER}",
            bytes.len()
        )));
    }
    let version = u16::from_le_bytes([bytes[8], bytes[9]]);
    if version != VERSION {
        return Err(RecordError::Version(version));
    }
    let robots = u32::from_le_bytes(bytes[12..16].try_into().unwrap());
    if robots > MAX_ROBOTS {
        return Err(RecordError::TooManyRobots(robots));
    }
    Ok(())
}

fn io_err(cause: io::Error) -> RecordError {
    RecordError::Io {
        path: PathBuf::from("<trajectory>"),
        cause,
    }
}

impl From<ScenarioError> for RecordError {
    fn from(e: ScenarioError) -> RecordError {
        RecordError::Scenario(e)
    }
}

/// A trajectory file read into memory.
#[derive(Clone, Debug)]
pub struct Replay {
    /// The recorded scenario.
    pub scenario: Scenario,
    /// The run's seed.
    pub seed: u64,
    /// Ticks between frames.
    pub every: u64,
    /// Metres per position unit.
    pub scale: f64,
    data: Vec<u8>,
    frame_bytes: usize,
}

impl Replay {
    /// Reads and checks a trajectory file. The fixed header is read and
    /// checked first, so that neither a foreign file (`/dev/zero`) nor a
    /// recording the viewer would refuse is read whole.
    pub fn open(path: &Path) -> Result<Replay, RecordError> {
        let io = |cause| RecordError::Io {
            path: path.to_path_buf(),
            cause,
        };
        let mut file = std::fs::File::open(path).map_err(io)?;
        let mut bytes = Vec::with_capacity(FIXED_HEADER);
        (&mut file)
            .take(FIXED_HEADER as u64)
            .read_to_end(&mut bytes)
            .map_err(io)?;
        check_fixed_header(&bytes)?;
        file.read_to_end(&mut bytes).map_err(io)?;
        Replay::from_bytes(&bytes)
    }

    /// Parses a trajectory held in memory.
    pub fn from_bytes(bytes: &[u8]) -> Result<Replay, RecordError> {
        check_fixed_header(bytes)?;
        let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        let robots = u32_at(12);
        let seed = u64::from_le_bytes(bytes[16..24].try_into().unwrap());
        let every = u64::from(u32_at(24));
        let scale = f64::from_le_bytes(bytes[28..36].try_into().unwrap());
        let toml_len = u32_at(36) as usize;
        if toml_len > MAX_SCENARIO_BYTES {
            return Err(RecordError::Header(format!(
                "scenario of {toml_len} bytes: at most {MAX_SCENARIO_BYTES}"
            )));
        }
        let body = FIXED_HEADER
            .checked_add(toml_len)
            .filter(|&b| b <= bytes.len())
            .ok_or_else(|| RecordError::Truncated(format!("scenario of {toml_len} bytes")))?;
        let toml = std::str::from_utf8(&bytes[FIXED_HEADER..body])
            .map_err(|e| RecordError::Header(format!("scenario is not UTF-8: {e}")))?;
        let mut scenario = roost_input::parse_scenario(toml)?;
        let arena = u16::from_le_bytes([bytes[10], bytes[11]]);
        scenario.experiment = u8::try_from(arena)
            .ok()
            .and_then(roost_core::Experiment::from_number);
        if scenario.robots != robots {
            return Err(RecordError::Header(format!(
                "N = {robots} but the scenario has {} robots",
                scenario.robots
            )));
        }
        scenario.validate()?;
        if every == 0 || !(scale.is_finite() && scale > 0.0) {
            return Err(RecordError::Header(format!(
                "every = {every}, scale = {scale}"
            )));
        }
        // N ≤ MAX_ROBOTS (checked above): no overflow.
        let frame_bytes = 8 + frame::columns_len(robots as usize);
        let data = bytes[body..].to_vec();
        if data.len() % frame_bytes != 0 {
            return Err(RecordError::Truncated(format!(
                "{} frame bytes is not a whole number of {frame_bytes}-byte frames",
                data.len()
            )));
        }
        if data.is_empty() {
            return Err(RecordError::Truncated("no frames".into()));
        }
        Ok(Replay {
            scenario,
            seed,
            every,
            scale,
            data,
            frame_bytes,
        })
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.data.len() / self.frame_bytes
    }

    /// Always false: a replay holds at least one frame.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Robots per frame.
    pub fn robots(&self) -> usize {
        self.scenario.robots as usize
    }

    /// Frame `k`: its tick and its robot columns.
    pub fn frame(&self, k: usize) -> (u64, &[u8]) {
        let f = &self.data[k * self.frame_bytes..(k + 1) * self.frame_bytes];
        (u64::from_le_bytes(f[..8].try_into().unwrap()), &f[8..])
    }

    /// The tick and the Phi of every kind of every frame, for the replay
    /// chart.
    pub fn phis(&self) -> Vec<(u64, Vec<f64>)> {
        (0..self.len())
            .map(|k| {
                let (tick, cols) = self.frame(k);
                let phi =
                    frame::phis_from_columns(cols, self.robots(), self.scale, &self.scenario.arena);
                (tick, phi)
            })
            .collect()
    }
}

impl roost_core::Classify for RecordError {
    fn class(&self) -> roost_core::ErrorClass {
        match self {
            RecordError::Io { cause, .. } => roost_core::Classify::class(cause),
            RecordError::Scenario(e) => roost_core::Classify::class(e),
            _ => roost_core::ErrorClass::Input,
        }
    }

    fn io_error(&self) -> Option<&std::io::Error> {
        match self {
            RecordError::Io { cause, .. } => roost_core::Classify::io_error(cause),
            RecordError::Scenario(e) => roost_core::Classify::io_error(e),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use roost_core::{Experiment, Profile};

    #[test]
    fn round_trip_matches_the_run() {
        let mut scenario = Scenario::preset(Experiment::II, 20, 0.3, Profile::Paper).unwrap();
        scenario.ticks = 95;
        let mut rec = Recorder::create(Vec::new(), &scenario, 11, 10).unwrap();
        let mut snapshots = Vec::new();
        roost_core::run_observed(
            &scenario,
            11,
            roost_core::Stepping::Serial,
            |w: &roost_core::Swarm| {
                rec.observe(w).unwrap();
                if w.tick() % 10 == 0 {
                    snapshots.push((w.tick(), w.xs().to_vec(), w.states().to_vec()));
                }
            },
        )
        .unwrap();
        assert_eq!(rec.frames(), 10);
        let bytes = rec.finish().unwrap();
        let replay = Replay::from_bytes(&bytes).unwrap();
        assert_eq!(replay.scenario, scenario);
        assert_eq!((replay.seed, replay.every, replay.len()), (11, 10, 10));
        assert_eq!(replay.frame(0).0, 0);
        let start = roost_core::World::new(&scenario, 11).unwrap();
        let d0 = frame::decode_columns(replay.frame(0).1, 20, replay.scale).unwrap();
        assert!((d0.x[5] - start.xs()[5]).abs() <= replay.scale);
        for (k, (tick, xs, states)) in snapshots.iter().enumerate() {
            let (t, cols) = replay.frame(k + 1);
            assert_eq!(t, *tick);
            let d = frame::decode_columns(cols, 20, replay.scale).unwrap();
            for i in 0..20 {
                assert!((d.x[i] - xs[i]).abs() <= replay.scale);
                assert_eq!(d.state[i], states[i] as u8);
            }
            assert_eq!(d.informed.iter().filter(|&&b| b).count(), 6);
        }
        assert_eq!(replay.phis().len(), 10);
    }

    #[test]
    fn damaged_files_are_refused_with_a_reason() {
        let scenario = Scenario::preset(Experiment::I, 20, 0.0, Profile::Paper).unwrap();
        let bytes = Recorder::create(Vec::new(), &scenario, 1, 10)
            .unwrap()
            .finish()
            .unwrap();
        assert!(matches!(
            Replay::from_bytes(b"PNG"),
            Err(RecordError::Magic)
        ));
        assert!(matches!(
            Replay::from_bytes(&bytes[..bytes.len() - 1]),
            Err(RecordError::Truncated(_))
        ));
        let mut v2 = bytes.clone();
        v2[8] = 2;
        assert!(matches!(
            Replay::from_bytes(&v2),
            Err(RecordError::Version(2))
        ));
        assert!(Replay::from_bytes(&bytes).is_ok());
    }

    #[test]
    fn recordings_above_the_viewer_bound_are_refused_from_the_header() {
        let scenario = Scenario::preset(Experiment::I, 20, 0.0, Profile::Paper).unwrap();
        let bytes = Recorder::create(Vec::new(), &scenario, 1, 10)
            .unwrap()
            .finish()
            .unwrap();
        // Only the header claims more robots: refused on N alone, before
        // the scenario or any frame is looked at.
        for n in [crate::MAX_ROBOTS + 1, u32::MAX] {
            let mut big = bytes.clone();
            big[12..16].copy_from_slice(&n.to_le_bytes());
            let e = Replay::from_bytes(&big).unwrap_err();
            assert!(matches!(e, RecordError::TooManyRobots(m) if m == n), "{e}");
            let msg = e.to_string();
            assert!(
                msg.contains(&format!("{n} robots")) && msg.contains("at most 20000"),
                "{msg}"
            );
        }
    }

    #[test]
    fn a_zero_frame_period_is_refused() {
        let scenario = Scenario::preset(Experiment::I, 20, 0.0, Profile::Paper).unwrap();
        assert!(matches!(
            Recorder::create(Vec::new(), &scenario, 1, 0),
            Err(RecordError::Header(_))
        ));
    }
}
