//! Headless video (`roost render`): a tiny rasteriser of discs and lines
//! into an indexed-colour buffer, GIF encoding (the `gif` crate) and PNG
//! frames (the `png` crate). No display, no browser, no fonts.
//!
//! The picture matches the page: grey floor, black and white sites, the
//! wall, robots coloured by state (random walk blue, stay amber, leave
//! purple), a white heading line, a red ring round informed robots; a strip
//! along the bottom shows Phi_b (black bar, left) and Phi_w (white bar,
//! right), and a thin bar along the top the progress of the run.

use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use roost_core::{Scenario, ScenarioError, State, Swarm};

/// Palette indices.
mod ink {
    pub const BACKGROUND: u8 = 0;
    pub const FLOOR: u8 = 1;
    pub const BLACK: u8 = 2;
    pub const WHITE: u8 = 3;
    pub const WALL: u8 = 4;
    pub const RANDOM_WALK: u8 = 5;
    pub const STAY: u8 = 6;
    pub const LEAVE: u8 = 7;
    pub const HEADING: u8 = 8;
    pub const INFORMED: u8 = 9;
    pub const TRACK: u8 = 10;
    pub const PROGRESS: u8 = 11;
    /// The first of 11 site greys, readings 0, 0.1, …, 1.
    pub const GREYS: u8 = 12;

    /// The ink of a site whose kind reads `reading`: black and white for the
    /// paper's colours, else the nearest of the greys (kinds are at least
    /// 0.18 apart, so neighbours differ).
    pub fn of_reading(reading: f64) -> u8 {
        if reading <= 0.0 {
            BLACK
        } else if reading >= 1.0 {
            WHITE
        } else {
            GREYS + (reading * 10.0).round() as u8
        }
    }
}

/// RGB triples of the palette, in index order (shared by GIF and PNG).
pub const PALETTE: [[u8; 3]; 23] = [
    [0x1e, 0x22, 0x28], // background
    [0x80, 0x80, 0x80], // floor, 50 % grey as the ground sensors read it
    [0x00, 0x00, 0x00], // black site
    [0xff, 0xff, 0xff], // white site
    [0x30, 0x34, 0x3a], // wall
    [0x3b, 0x82, 0xf6], // random walk
    [0xf5, 0x9e, 0x0b], // stay
    [0xa8, 0x55, 0xf7], // leave
    [0xff, 0xff, 0xff], // heading
    [0xef, 0x44, 0x44], // informed ring
    [0x50, 0x55, 0x5c], // bar track
    [0x9c, 0xa3, 0xaf], // progress
    [0x00, 0x00, 0x00], // site greys: reading 0
    [0x1a, 0x1a, 0x1a],
    [0x33, 0x33, 0x33],
    [0x4d, 0x4d, 0x4d],
    [0x66, 0x66, 0x66],
    [0x80, 0x80, 0x80],
    [0x99, 0x99, 0x99],
    [0xb3, 0xb3, 0xb3],
    [0xcc, 0xcc, 0xcc],
    [0xe6, 0xe6, 0xe6],
    [0xff, 0xff, 0xff], // reading 1
];

/// Height of the Phi strip at the bottom, pixels.
const STRIP: usize = 8;

/// An indexed-colour image.
#[derive(Clone, Debug)]
pub struct Canvas {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Palette indices, row-major.
    pub pixels: Vec<u8>,
}

impl Canvas {
    /// A canvas filled with `ink`.
    pub fn new(width: usize, height: usize, ink: u8) -> Canvas {
        Canvas {
            width,
            height,
            pixels: vec![ink; width * height],
        }
    }

    /// Fills the pixels whose centres lie within [r_in, r_out] of (cx, cy)
    /// (a disc when r_in ≤ 0).
    pub fn ring(&mut self, cx: f64, cy: f64, r_in: f64, r_out: f64, ink: u8) {
        let (w, h) = (self.width as i64, self.height as i64);
        let x0 = ((cx - r_out).floor() as i64).max(0);
        let x1 = ((cx + r_out).ceil() as i64).min(w - 1);
        let y0 = ((cy - r_out).floor() as i64).max(0);
        let y1 = ((cy + r_out).ceil() as i64).min(h - 1);
        let (o2, i2) = (r_out * r_out, if r_in > 0.0 { r_in * r_in } else { -1.0 });
        for y in y0..=y1 {
            let dy = y as f64 + 0.5 - cy;
            let row = (y * w) as usize;
            for x in x0..=x1 {
                let dx = x as f64 + 0.5 - cx;
                let d2 = dx * dx + dy * dy;
                if d2 <= o2 && d2 >= i2 {
                    self.pixels[row + x as usize] = ink;
                }
            }
        }
        // A disc smaller than a pixel still shows as one pixel.
        if r_in <= 0.0 && r_out < 0.75 {
            self.set(cx as i64, cy as i64, ink);
        }
    }

    /// Fills a disc.
    pub fn disc(&mut self, cx: f64, cy: f64, r: f64, ink: u8) {
        self.ring(cx, cy, 0.0, r, ink);
    }

    fn set(&mut self, x: i64, y: i64, ink: u8) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            self.pixels[y as usize * self.width + x as usize] = ink;
        }
    }

    /// A one-pixel line (DDA).
    pub fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, ink: u8) {
        let n = (x1 - x0).abs().max((y1 - y0).abs()).ceil().max(1.0) as usize;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            self.set(
                (x0 + t * (x1 - x0)) as i64,
                (y0 + t * (y1 - y0)) as i64,
                ink,
            );
        }
    }

    /// A filled axis-aligned rectangle [x0, x1) × [y0, y1), clipped.
    pub fn rect(&mut self, x0: usize, y0: usize, x1: usize, y1: usize, ink: u8) {
        for y in y0..y1.min(self.height) {
            let row = y * self.width;
            for p in &mut self.pixels[row + x0.min(self.width)..row + x1.min(self.width)] {
                *p = ink;
            }
        }
    }
}

/// Options of a render.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// Image side, pixels (16..=4096).
    pub size: usize,
    /// Ticks between frames (≥ 1).
    pub every: u64,
    /// GIF delay per frame, hundredths of a second.
    pub delay_cs: u16,
    /// Also write every frame as `frame-NNNNNN.png` here.
    pub frames_dir: Option<PathBuf>,
}

impl From<gif::EncodingError> for RenderError {
    fn from(e: gif::EncodingError) -> RenderError {
        RenderError::Gif(e)
    }
}

impl RenderOptions {
    /// Refuses options no render can use (callers check before creating
    /// any file; [`render_gif`] checks again).
    pub fn check(&self) -> Result<(), RenderError> {
        if !(16..=4096).contains(&self.size) {
            return Err(RenderError::Options(format!(
                "--size {}: must be in 16..=4096 pixels",
                self.size
            )));
        }
        if self.every == 0 {
            return Err(RenderError::Options(
                "--every 0: must be at least 1 tick between frames".into(),
            ));
        }
        Ok(())
    }
}

/// What went wrong rendering.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// Invalid options.
    #[error("{0}")]
    Options(String),
    /// The scenario could not start.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// GIF encoding failed (usually the output file).
    #[error("GIF: {0}")]
    Gif(gif::EncodingError),
    /// A file refused by the output guard, or not written.
    #[error(transparent)]
    Output(#[from] roost_io::IoError),
    /// A PNG frame could not be encoded.
    #[error("PNG frame {}: {message}", path.display())]
    Png {
        /// The frame file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
}

/// Number of frames a render of `ticks` ticks every `every` writes: the
/// start and every `every`-th tick.
pub fn frame_count(ticks: u64, every: u64) -> u64 {
    1 + ticks / every.max(1)
}

/// Draws the arena once: background, floor, sites, wall.
fn background(scenario: &Scenario, size: usize) -> (Canvas, impl Fn(f64, f64) -> (f64, f64), f64) {
    let mut c = Canvas::new(size, size, ink::BACKGROUND);
    let arena = size.saturating_sub(STRIP + 4) as f64;
    let ppm = arena / (2.0 * scenario.arena.radius * 1.02);
    let (ox, oy) = (size as f64 / 2.0, 2.0 + arena / 2.0);
    let to_px = move |x: f64, y: f64| (ox + x * ppm, oy - y * ppm);
    let wall = scenario.arena.radius * ppm;
    c.disc(ox, oy, wall + (ppm * 0.08).max(1.5), ink::WALL);
    c.disc(ox, oy, wall, ink::FLOOR);
    for s in &scenario.arena.sites {
        let (x, y) = to_px(s.x, s.y);
        let colour = ink::of_reading(scenario.arena.kinds[usize::from(s.kind)].reading);
        c.disc(x, y, s.radius * ppm, colour);
    }
    (c, to_px, ppm)
}

/// Draws robots, the progress bar and the Phi strip over `canvas`.
fn draw_world(
    canvas: &mut Canvas,
    world: &Swarm,
    to_px: &impl Fn(f64, f64) -> (f64, f64),
    ppm: f64,
) {
    let scenario = world.scenario();
    let r = scenario.params.robot.body_radius * ppm;
    let (cos, sin) = world.heading_vectors();
    for i in 0..world.len() {
        let (x, y) = to_px(world.xs()[i], world.ys()[i]);
        let body = match world.states()[i] {
            State::RandomWalk => ink::RANDOM_WALK,
            State::Stay => ink::STAY,
            State::Leave => ink::LEAVE,
        };
        if world.informed()[i] {
            canvas.disc(x, y, r + (r * 0.35).max(1.0), ink::INFORMED);
        }
        canvas.disc(x, y, r, body);
        if r >= 2.0 {
            canvas.line(x, y, x + cos[i] * r, y - sin[i] * r, ink::HEADING);
        }
    }
    let size = canvas.width;
    let mut counts = vec![0; scenario.arena.sites.len()];
    world.site_counts(&mut counts);
    let (b, w) = roost_core::metrics::phis(
        &counts,
        &world.site_kinds(),
        &scenario.arena.kinds,
        scenario.robots,
    );
    let half = size / 2;
    let y0 = canvas.height - STRIP + 2;
    canvas.rect(0, y0, size, canvas.height, ink::TRACK);
    canvas.rect(
        0,
        y0,
        (b * (half - 1) as f64).round() as usize,
        canvas.height,
        ink::BLACK,
    );
    canvas.rect(
        size - (w * (half - 1) as f64).round() as usize,
        y0,
        size,
        canvas.height,
        ink::WHITE,
    );
    let progress = (world.tick() as f64 / scenario.ticks.max(1) as f64).min(1.0);
    canvas.rect(
        0,
        0,
        (progress * size as f64).round() as usize,
        2,
        ink::PROGRESS,
    );
}

/// Renders a run of `scenario` with `seed` to a GIF on `out` (and PNG
/// frames when asked); returns the number of frames.
pub fn render_gif<W: Write>(
    scenario: &Scenario,
    seed: u64,
    opts: &RenderOptions,
    out: W,
) -> Result<u64, RenderError> {
    opts.check()?;
    let (bg, to_px, ppm) = background(scenario, opts.size);
    let palette: Vec<u8> = PALETTE.iter().flatten().copied().collect();
    let side = opts.size as u16;
    let mut enc = gif::Encoder::new(out, side, side, &palette)?;
    enc.set_repeat(gif::Repeat::Infinite)?;
    let mut canvas = bg.clone();
    let mut frames = 0u64;
    let mut draw = |swarm: &Swarm| -> Result<(), RenderError> {
        canvas.pixels.copy_from_slice(&bg.pixels);
        draw_world(&mut canvas, swarm, &to_px, ppm);
        let mut frame = gif::Frame::from_indexed_pixels(side, side, canvas.pixels.as_slice(), None);
        frame.delay = opts.delay_cs;
        enc.write_frame(&frame)?;
        if let Some(dir) = &opts.frames_dir {
            let path = dir.join(format!("frame-{frames:06}.png"));
            write_png(&path, &canvas)?;
        }
        frames += 1;
        Ok(())
    };
    // Tick 0, then every `every` ticks up to the run's end, whatever the
    // scenario's controller: the run stops stepping after the last frame.
    draw(&Swarm::start(scenario, seed)?)?;
    let last = scenario.ticks / opts.every * opts.every;
    let mut failure = None;
    if last > 0 {
        roost_core::run_until(scenario, seed, roost_core::Stepping::Serial, |swarm| {
            let tick = swarm.tick();
            if tick % opts.every == 0 {
                if let Err(e) = draw(swarm) {
                    failure = Some(e);
                    return ControlFlow::Break(());
                }
            }
            if tick >= last {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })?;
    }
    match failure {
        Some(e) => Err(e),
        None => Ok(frames),
    }
}

/// Writes `canvas` as an indexed PNG, through the output guard.
pub fn write_png(path: &Path, canvas: &Canvas) -> Result<(), RenderError> {
    let png_err = |e: png::EncodingError| match e {
        png::EncodingError::IoError(cause) => RenderError::Output(roost_io::IoError::Os {
            path: path.to_path_buf(),
            cause,
        }),
        other => RenderError::Png {
            path: path.to_path_buf(),
            message: other.to_string(),
        },
    };
    let mut out = roost_io::OutputFile::create(path)?;
    {
        let mut enc = png::Encoder::new(&mut out, canvas.width as u32, canvas.height as u32);
        enc.set_color(png::ColorType::Indexed);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_palette(PALETTE.iter().flatten().copied().collect::<Vec<u8>>());
        let mut w = enc.write_header().map_err(png_err)?;
        w.write_image_data(&canvas.pixels).map_err(png_err)?;
        w.finish().map_err(png_err)?;
    }
    out.commit()?;
    Ok(())
}

/// Decodes a GIF and returns (width, height, frames): a check for tests
/// and scripts that a render is a valid GIF.
pub fn inspect_gif(bytes: &[u8]) -> Result<(u16, u16, usize), gif::DecodingError> {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut dec = opts.read_info(bytes)?;
    let (w, h) = (dec.width(), dec.height());
    let mut n = 0;
    while dec.read_next_frame()?.is_some() {
        n += 1;
    }
    Ok((w, h, n))
}

impl roost_core::Classify for RenderError {
    fn class(&self) -> roost_core::ErrorClass {
        use roost_core::ErrorClass;
        match self {
            RenderError::Options(_) => ErrorClass::Input,
            RenderError::Scenario(e) => roost_core::Classify::class(e),
            RenderError::Gif(gif::EncodingError::Io(e)) => roost_core::Classify::class(e),
            RenderError::Gif(_) | RenderError::Png { .. } => ErrorClass::Runtime,
            RenderError::Output(e) => roost_core::Classify::class(e),
        }
    }

    fn io_error(&self) -> Option<&std::io::Error> {
        match self {
            RenderError::Scenario(e) => roost_core::Classify::io_error(e),
            RenderError::Gif(gif::EncodingError::Io(e)) => roost_core::Classify::io_error(e),
            RenderError::Output(e) => roost_core::Classify::io_error(e),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use roost_core::{Experiment, Profile};

    #[test]
    fn gif_has_the_expected_frames() {
        let mut scenario = Scenario::preset(Experiment::III, 20, 0.5, Profile::Paper).unwrap();
        scenario.ticks = 45;
        let opts = RenderOptions {
            size: 96,
            every: 10,
            delay_cs: 4,
            frames_dir: None,
        };
        let mut out = Vec::new();
        let n = render_gif(&scenario, 2, &opts, &mut out).unwrap();
        assert_eq!(n, frame_count(45, 10));
        assert_eq!(inspect_gif(&out).unwrap(), (96, 96, 5));
    }

    #[test]
    fn rasteriser_draws_discs_and_lines() {
        let mut c = Canvas::new(20, 20, 0);
        c.disc(10.0, 10.0, 3.0, 1);
        assert_eq!(c.pixels[10 * 20 + 10], 1);
        assert_eq!(c.pixels[10 * 20 + 14], 0);
        assert_eq!(c.pixels.iter().filter(|&&p| p == 1).count(), 32);
        c.line(0.0, 0.0, 19.0, 0.0, 2);
        assert_eq!(c.pixels[..20].iter().filter(|&&p| p == 2).count(), 20);
    }
}
