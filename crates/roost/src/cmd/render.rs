//! `roost render`: a run as an animated GIF (and PNG frames), headless.

use std::path::PathBuf;

use crate::error::{Context, Result};
use clap::Args;
use roost_view::render::{self, RenderOptions};

use super::run::ScenarioArgs;

/// `roost render` options.
#[derive(Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Seed of the run.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The animated GIF to write.
    #[arg(long, value_name = "FILE.gif")]
    pub out: PathBuf,
    /// Also write every frame as a PNG into this folder (created if needed).
    #[arg(long, value_name = "DIR")]
    pub frames: Option<PathBuf>,
    /// Ticks between frames (at least 1).
    #[arg(long, value_name = "K", default_value_t = 100)]
    pub every: u64,
    /// Image side in pixels (16..=4096).
    #[arg(long, value_name = "PX", default_value_t = 480)]
    pub size: usize,
    /// Delay between GIF frames in hundredths of a second.
    #[arg(long, value_name = "CS", default_value_t = 4)]
    pub delay: u16,
}

pub fn main(args: RenderArgs) -> Result<()> {
    let scenario = args.scenario.scenario()?;
    roost_pipeline::limits::check_memory(&scenario)?;
    let opts = RenderOptions {
        size: args.size,
        every: args.every,
        delay_cs: args.delay,
        frames_dir: args.frames.clone(),
    };
    // Bad options are refused before any file or folder is created.
    opts.check()?;
    if let Some(dir) = &args.frames {
        roost_io::check_folder(dir).context("--frames")?;
        std::fs::create_dir_all(dir)
            .with_context(|| format!("--frames {}: cannot create folder", dir.display()))?;
    }
    let mut file = roost_io::OutputFile::create(&args.out).context("--out")?;
    let frames = render::render_gif(&scenario, args.seed, &opts, &mut file)
        .with_context(|| format!("--out {}", args.out.display()))?;
    file.commit().context("--out")?;
    out!(
        "roost render: {frames} frames ({} ticks every {}) to {}",
        scenario.ticks,
        args.every,
        args.out.display()
    );
    Ok(())
}
