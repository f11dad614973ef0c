//! The binary encoding of one instant of a run, as the page and the
//! trajectory file read it.
//!
//! Robots are stored column by column (structure of arrays) so that the page
//! can view each column as a typed array without copying:
//!
//! | column | type | meaning |
//! |---|---|---|
//! | x | `i16` × N, little-endian | x / scale, scale = arena radius / 32000 (metres per unit) |
//! | y | `i16` × N | y / scale |
//! | heading | `u8` × N | heading · 256 / 2π, wrapped to 0..=255 |
//! | flags | `u8` × N | bits 0–1: state (0 RW, 1 S, 2 L); bit 2: informed; bit 3: tele-operated |
//!
//! Six bytes per robot: 60 kB for 10,000 robots. Positions are accurate to
//! scale / 2 (0.15 mm in arena I with 20 robots, 1.4 mm with 10,000),
//! headings to 0.7°.
//!
//! A live frame (WebSocket binary message) prefixes the columns with a
//! header of [`header_len`]`(K)` bytes for an arena of K kinds of site, all
//! little-endian:
//!
//! | offset | type | field |
//! |---|---|---|
//! | 0 | `u8` | kind, 1 = frame |
//! | 1 | `u8` | [`FRAME_VERSION`] |
//! | 2 | `u16` | flags: bit 0 playing, bit 1 replay |
//! | 4 | `u32` | N |
//! | 8 | `u64` | tick |
//! | 16 | `f32` | scale (metres per unit) |
//! | 20 | `f32` | Phi_b |
//! | 24 | `f32` | Phi_w |
//! | 28 | `i32` | selected robot, −1 for none |
//! | 32 | `u32` | replay frame index (0 live) |
//! | 36 | `u32` | replay frame count (0 live) |
//! | 40 | `u32` | K, kinds of site |
//! | 44 | `f32` × K | Phi of each kind, in the scenario's kind order |
//!
//! Phi_b and Phi_w (0 where the arena lacks the colour) stay at offsets 20
//! and 24 for readers that know only the paper's two colours; the per-kind
//! list is what the page charts. The header length is a multiple of 4, so
//! the `i16` columns stay aligned.

use roost_core::scenario::Arena;
use roost_core::{State, Swarm};

/// Bytes of the fixed part of a live frame's header, before the per-kind
/// Phi list.
pub const FIXED_HEADER_BYTES: usize = 44;
/// Version of the live frame layout (2: Phi per kind).
pub const FRAME_VERSION: u8 = 2;

/// Bytes before the robot columns in a live frame of an arena with `kinds`
/// kinds of site (a multiple of 4, so the `i16` columns are aligned for
/// typed-array views).
pub fn header_len(kinds: usize) -> usize {
    FIXED_HEADER_BYTES + 4 * kinds
}
/// Quantisation range: |coordinate| / scale never exceeds this, leaving
/// headroom below `i16::MAX` for robots pressed into the wall.
pub const QUANT: f64 = 32_000.0;

/// Flag bit: robot is informed.
pub const FLAG_INFORMED: u8 = 1 << 2;
/// Flag bit: robot is tele-operated (its controller overridden).
pub const FLAG_DRIVEN: u8 = 1 << 3;

/// Metres per quantisation unit for an arena of `radius` metres.
pub fn scale_for(radius: f64) -> f64 {
    radius / QUANT
}

/// Bytes of the robot columns for `n` robots.
pub fn columns_len(n: usize) -> usize {
    6 * n
}

/// Appends the robot columns of `world` to `out`. `driven[i]` marks
/// tele-operated robots (the core does not expose its overrides).
pub fn encode_columns(world: &Swarm, scale: f64, driven: &[bool], out: &mut Vec<u8>) {
    let inv = 1.0 / scale;
    let q = |v: f64| (v * inv).round().clamp(-32767.0, 32767.0) as i16;
    out.reserve(columns_len(world.len()));
    for &x in world.xs() {
        out.extend_from_slice(&q(x).to_le_bytes());
    }
    for &y in world.ys() {
        out.extend_from_slice(&q(y).to_le_bytes());
    }
    let (cos, sin) = world.heading_vectors();
    for (&c, &s) in cos.iter().zip(sin) {
        out.push(quantise_heading(s.atan2(c)));
    }
    for (i, (&state, &informed)) in world.states().iter().zip(world.informed()).enumerate() {
        let mut f = state as u8;
        if informed {
            f |= FLAG_INFORMED;
        }
        if driven.get(i).copied().unwrap_or(false) {
            f |= FLAG_DRIVEN;
        }
        out.push(f);
    }
}

/// A heading in radians as one byte (256 steps per turn).
pub fn quantise_heading(theta: f64) -> u8 {
    let turns = theta / std::f64::consts::TAU;
    ((turns - turns.floor()) * 256.0).round() as u32 as u8
}

/// The header of a live frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Header {
    /// Playing (not paused).
    pub playing: bool,
    /// A replay rather than a live simulation.
    pub replay: bool,
    /// Number of robots.
    pub robots: u32,
    /// Simulation tick.
    pub tick: u64,
    /// Metres per quantisation unit.
    pub scale: f64,
    /// Phi_b at this tick.
    pub phi_b: f64,
    /// Phi_w at this tick.
    pub phi_w: f64,
    /// Phi of each kind of site at this tick, in kind order.
    pub phi: Vec<f64>,
    /// The selected robot, if any.
    pub selected: Option<u32>,
    /// Replay: index of this frame.
    pub frame: u32,
    /// Replay: number of frames.
    pub frames: u32,
}

impl Header {
    /// Appends the header bytes to `out`.
    pub fn write(&self, out: &mut Vec<u8>) {
        out.push(1);
        out.push(FRAME_VERSION);
        let flags = u16::from(self.playing) | (u16::from(self.replay) << 1);
        out.extend_from_slice(&flags.to_le_bytes());
        out.extend_from_slice(&self.robots.to_le_bytes());
        out.extend_from_slice(&self.tick.to_le_bytes());
        out.extend_from_slice(&(self.scale as f32).to_le_bytes());
        out.extend_from_slice(&(self.phi_b as f32).to_le_bytes());
        out.extend_from_slice(&(self.phi_w as f32).to_le_bytes());
        let sel = self.selected.map_or(-1, |s| s as i32);
        out.extend_from_slice(&sel.to_le_bytes());
        out.extend_from_slice(&self.frame.to_le_bytes());
        out.extend_from_slice(&self.frames.to_le_bytes());
        out.extend_from_slice(&(self.phi.len() as u32).to_le_bytes());
        for &p in &self.phi {
            out.extend_from_slice(&(p as f32).to_le_bytes());
        }
    }

    /// Bytes of this header.
    pub fn byte_len(&self) -> usize {
        header_len(self.phi.len())
    }

    /// Reads a header back (tests, tools); `None` if `bytes` is too short or
    /// not a frame of this version.
    pub fn read(bytes: &[u8]) -> Option<Header> {
        if bytes.len() < FIXED_HEADER_BYTES || bytes[0] != 1 || bytes[1] != FRAME_VERSION {
            return None;
        }
        let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        let f32_at = |o: usize| f64::from(f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap()));
        let flags = u16::from_le_bytes([bytes[2], bytes[3]]);
        let sel = i32::from_le_bytes(bytes[28..32].try_into().unwrap());
        let kinds = u32_at(40) as usize;
        if bytes.len() < header_len(kinds) {
            return None;
        }
        Some(Header {
            playing: flags & 1 != 0,
            replay: flags & 2 != 0,
            robots: u32_at(4),
            tick: u64::from_le_bytes(bytes[8..16].try_into().unwrap()),
            scale: f32_at(16),
            phi_b: f32_at(20),
            phi_w: f32_at(24),
            selected: u32::try_from(sel).ok(),
            frame: u32_at(32),
            frames: u32_at(36),
            phi: (0..kinds)
                .map(|k| f32_at(FIXED_HEADER_BYTES + 4 * k))
                .collect(),
        })
    }
}

/// Robot columns decoded back to floating point (replay metrics, tests).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Decoded {
    /// x, metres.
    pub x: Vec<f64>,
    /// y, metres.
    pub y: Vec<f64>,
    /// Heading, radians in [0, 2π).
    pub heading: Vec<f64>,
    /// Controller state, 0 RW, 1 S, 2 L.
    pub state: Vec<u8>,
    /// Informed flags.
    pub informed: Vec<bool>,
}

/// Decodes the columns of `n` robots; `None` if `cols` is not 6n bytes.
pub fn decode_columns(cols: &[u8], n: usize, scale: f64) -> Option<Decoded> {
    if cols.len() != columns_len(n) {
        return None;
    }
    let i16s = |k: usize| -> Vec<f64> {
        cols[k..k + 2 * n]
            .chunks_exact(2)
            .map(|c| f64::from(i16::from_le_bytes([c[0], c[1]])) * scale)
            .collect()
    };
    let heading = cols[4 * n..5 * n]
        .iter()
        .map(|&h| f64::from(h) * std::f64::consts::TAU / 256.0)
        .collect();
    let flags = &cols[5 * n..6 * n];
    Some(Decoded {
        x: i16s(0),
        y: i16s(2 * n),
        heading,
        state: flags.iter().map(|f| f & 3).collect(),
        informed: flags.iter().map(|f| f & FLAG_INFORMED != 0).collect(),
    })
}

/// Phi of every kind from robot columns: robots in S with their centre
/// inside a site (docs/MODEL.md §6), the largest count over the sites of
/// each kind, divided by N.
pub fn phis_from_columns(cols: &[u8], n: usize, scale: f64, arena: &Arena) -> Vec<f64> {
    let sites = &arena.sites;
    let mut counts = vec![0u32; sites.len()];
    let flags = &cols[5 * n..6 * n];
    for (i, &f) in flags.iter().enumerate() {
        if f & 3 != State::Stay as u8 {
            continue;
        }
        let x = f64::from(i16::from_le_bytes([cols[2 * i], cols[2 * i + 1]])) * scale;
        let o = 2 * n + 2 * i;
        let y = f64::from(i16::from_le_bytes([cols[o], cols[o + 1]])) * scale;
        if let Some(k) = sites.iter().position(|s| s.contains(x, y)) {
            counts[k] += 1;
        }
    }
    roost_core::metrics::phi_per_kind(&counts, &arena.site_kinds(), arena.kinds.len(), n as u32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use roost_core::{Experiment, Profile, Scenario};

    #[test]
    fn columns_round_trip_within_quantisation() {
        let scenario = Scenario::preset(Experiment::I, 50, 0.2, Profile::Paper).unwrap();
        let mut world = roost_core::World::new(&scenario, 3).unwrap();
        for _ in 0..30 {
            world.step();
        }
        let scale = scale_for(scenario.arena.radius);
        let mut buf = Vec::new();
        encode_columns(&world, scale, &[], &mut buf);
        assert_eq!(buf.len(), 6 * 50);
        let d = decode_columns(&buf, 50, scale).unwrap();
        for i in 0..50 {
            assert!((d.x[i] - world.xs()[i]).abs() <= scale);
            assert!((d.y[i] - world.ys()[i]).abs() <= scale);
            let dh = (d.heading[i] - world.heading(i)).rem_euclid(std::f64::consts::TAU);
            assert!(dh.min(std::f64::consts::TAU - dh) < 0.02, "robot {i}");
            assert_eq!(d.state[i], world.states()[i] as u8);
            assert_eq!(d.informed[i], world.informed()[i]);
        }
    }

    #[test]
    fn header_round_trip() {
        let h = Header {
            playing: true,
            replay: false,
            robots: 7,
            tick: 1 << 40,
            scale: 0.25,
            phi_b: 0.5,
            phi_w: 0.125,
            phi: vec![0.5, 0.125, 0.25],
            selected: Some(3),
            frame: 2,
            frames: 9,
        };
        let mut b = Vec::new();
        h.write(&mut b);
        assert_eq!(b.len(), header_len(3));
        assert_eq!(b.len(), h.byte_len());
        assert_eq!(b.len() % 4, 0);
        assert_eq!(Header::read(&b), Some(h.clone()));
        // A header cut inside its Phi list is not read as a shorter one.
        assert_eq!(Header::read(&b[..b.len() - 2]), None);
    }

    #[test]
    fn heading_wraps() {
        assert_eq!(quantise_heading(0.0), 0);
        assert_eq!(quantise_heading(-std::f64::consts::FRAC_PI_2), 192);
        assert_eq!(quantise_heading(std::f64::consts::TAU - 1e-9), 0);
    }
}
