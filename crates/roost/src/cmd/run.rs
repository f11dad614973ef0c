//! `roost run`: one simulation run, printed as a summary or one JSON object.

use std::io::Write;
use std::path::PathBuf;

use crate::bail;
use crate::error::{Context, Result};
use clap::{Args, ValueEnum};
use roost_core::metrics;
use roost_core::run::{run_observed, RunResult, Stepping};
use roost_core::{Profile, Scenario};
use roost_input::run::{parse_override, result_json, RunOptions, ScenarioSource};
use roost_input::scenario::ArenaPreset;
use roost_view::record::Recorder;

/// The profiles, as the command line spells them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ProfileArg {
    /// The paper's text (default).
    Paper,
    /// The authors' public ARGoS code of 2018.
    #[value(name = "argos-2018")]
    Argos2018,
}

impl From<ProfileArg> for Profile {
    fn from(p: ProfileArg) -> Profile {
        match p {
            ProfileArg::Paper => Profile::Paper,
            ProfileArg::Argos2018 => Profile::Argos2018,
        }
    }
}

/// What defines the simulated system: a paper preset or a scenario file.
#[derive(Args, Clone, Debug)]
pub struct ScenarioArgs {
    /// A preset arena: the paper's 1, 2 or 3 (I, II, III with 2, 3, 4
    /// sites), best-of-n (n sites of n kinds), flocking (ARGoS's flocking
    /// example) or conflict-θ (two lights θ degrees apart).
    #[arg(long, value_parser = parse_arena, conflicts_with = "scenario")]
    pub arena: Option<ArenaPreset>,
    /// Swarm size N, at most 50,000,000 and what the machine's memory
    /// holds [default: 20].
    #[arg(long, allow_negative_numbers = true)]
    pub robots: Option<u32>,
    /// Proportion of informed robots rho_I in [0, 1] [default: 0].
    #[arg(long, allow_negative_numbers = true)]
    pub informed: Option<f64>,
    /// Parameter profile [default: paper].
    #[arg(long, value_enum, conflicts_with = "scenario")]
    pub profile: Option<ProfileArg>,
    /// A scenario file (TOML, versioned); the options above then override it.
    #[arg(long, value_name = "FILE.toml")]
    pub scenario: Option<PathBuf>,
    /// Run length in ticks of 0.1 s [default: 100000].
    #[arg(long, allow_negative_numbers = true)]
    pub ticks: Option<u64>,
    /// Metric sampling period in ticks [default: 100].
    #[arg(long, value_name = "K", allow_negative_numbers = true)]
    pub sample_every: Option<u64>,
    /// Override a model parameter by dotted path, e.g. `--set
    /// controller.a=2.6` (repeatable; the value is TOML, or a plain string).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// `--arena`'s value, as a plan's `arena` reads it.
fn parse_arena(text: &str) -> std::result::Result<ArenaPreset, String> {
    ArenaPreset::from_name(text).ok_or_else(|| format!("expected {}", ArenaPreset::EXPECTED))
}

impl ScenarioArgs {
    /// The library's options for these flags (`roost_input::run`, shared
    /// with the Python package).
    pub fn options(&self) -> Result<RunOptions> {
        Ok(RunOptions {
            arena: self.arena,
            scenario: self.scenario.clone().map(ScenarioSource::File),
            robots: self.robots,
            informed: self.informed,
            profile: self.profile.map(Profile::from),
            ticks: self.ticks,
            sample_every: self.sample_every,
            overrides: self
                .set
                .iter()
                .map(|s| parse_override(s))
                .collect::<Result<_, _>>()?,
        })
    }

    /// The validated scenario these options describe.
    pub fn scenario(&self) -> Result<Scenario> {
        Ok(self.options()?.scenario()?)
    }
}

/// `roost run` options.
#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Seed of the run (the run is a pure function of scenario and seed).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub seed: u64,
    /// Write the sampled time course as CSV (tick,phi_b,phi_w,site_0,...).
    #[arg(long, value_name = "FILE.csv")]
    pub series: Option<PathBuf>,
    /// Print exactly one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Threads stepping one run (only swarms of 8,192 robots or more use
    /// more than one); 0 = all cores; at most 4 per core (and 1024).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub threads: usize,
    /// Record the trajectory for `roost view --replay` (format: roost-view's
    /// `record` module).
    #[arg(long, value_name = "FILE")]
    pub record: Option<PathBuf>,
    /// Ticks between recorded frames (1..=4294967295).
    #[arg(
        long,
        value_name = "K",
        default_value_t = 10,
        requires = "record",
        allow_negative_numbers = true
    )]
    pub record_every: u64,
}

pub fn main(args: RunArgs) -> Result<()> {
    roost_pipeline::limits::check_threads("threads", args.threads)?;
    let scenario = args.scenario.scenario()?;
    roost_pipeline::limits::check_memory(&scenario)?;
    if args.record.is_some() {
        // Refused before any file is created (the recorder would refuse
        // these too, but only after creating the file).
        if args.record_every == 0 {
            bail!("--record-every 0: expected at least 1 tick between recorded frames");
        }
        if args.record_every > u64::from(u32::MAX) {
            bail!(
                "--record-every {}: expected at most {} ticks between recorded frames",
                args.record_every,
                u32::MAX
            );
        }
        if scenario.robots > roost_view::MAX_ROBOTS {
            note!(
                "warning: --record with {} robots: `roost view --replay` shows at most {} robots",
                scenario.robots,
                roost_view::MAX_ROBOTS
            );
        }
    }
    // Open output files before the run, so that a bad path fails at once
    // instead of after hours of simulation.
    let series_file = match &args.series {
        Some(path) => Some(roost_io::OutputFile::create(path).context("--series")?),
        None => None,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()
        .map_err(|e| crate::error::Error::runtime(format!("cannot start worker threads: {e}")))?;
    let mut recorder = match &args.record {
        Some(path) => {
            let file = roost_io::OutputFile::create(path).context("--record")?;
            let rec = Recorder::create(file, &scenario, args.seed, args.record_every)
                .with_context(|| format!("--record {}", path.display()))?;
            Some(rec)
        }
        None => None,
    };
    // The first write error is kept and reported after the run (the
    // observer cannot stop it).
    let mut record_error = None;
    let result = run_observed(
        &scenario,
        args.seed,
        Stepping::Pool(&pool),
        |world: &roost_core::Swarm| {
            if let (Some(rec), None) = (recorder.as_mut(), &record_error) {
                record_error = rec.observe(world).err();
            }
        },
    )?;
    if let Some(path) = &args.record {
        let written = match (recorder.take(), record_error) {
            (_, Some(e)) => Err(e),
            (Some(rec), None) => rec.finish().map(Some),
            (None, None) => Ok(None),
        };
        let file = written.with_context(|| format!("--record {}: write failed", path.display()))?;
        if let Some(file) = file {
            file.commit().context("--record")?;
        }
    }
    if let (Some(mut file), Some(path)) = (series_file, &args.series) {
        write_series(&mut file, &scenario, &result)
            .with_context(|| format!("--series {}: write failed", path.display()))?;
        file.commit().context("--series")?;
    }
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if args.json {
        serde_json::to_writer(&mut out, &result_json(&scenario, &result))
            .map_err(crate::error::Error::json)?;
        writeln!(out)?;
    } else {
        write_summary(&mut out, &scenario, &result)?;
    }
    Ok(())
}

fn write_series(
    out: &mut impl Write,
    scenario: &Scenario,
    result: &RunResult,
) -> std::io::Result<()> {
    let site_kinds = scenario.arena.site_kinds();
    write!(out, "tick,phi_b,phi_w")?;
    for k in 0..site_kinds.len() {
        write!(out, ",site_{k}")?;
    }
    writeln!(out)?;
    let series = &result.series;
    for s in 0..series.len() {
        let counts = series.sample(s);
        let (b, w) = metrics::phis(counts, &site_kinds, &scenario.arena.kinds, scenario.robots);
        write!(out, "{},{b},{w}", series.ticks[s])?;
        for c in counts {
            write!(out, ",{c}")?;
        }
        writeln!(out)?;
    }
    out.flush()
}

fn write_summary(
    out: &mut impl Write,
    scenario: &Scenario,
    result: &RunResult,
) -> std::io::Result<()> {
    let arena = scenario
        .experiment
        .map_or_else(|| "custom".to_string(), |e| format!("{} ", e.roman()));
    writeln!(
        out,
        "arena {arena}(R = {} m), N = {}, informed = {} ({}), profile {}, seed {}",
        scenario.arena.radius,
        scenario.robots,
        result.informed,
        scenario.informed,
        scenario.profile,
        result.seed
    )?;
    if !scenario.controller.is_default() {
        let params: Vec<String> = scenario
            .controller
            .params
            .iter()
            .map(|p| format!("{} = {}", p.name, p.value))
            .collect();
        writeln!(
            out,
            "controller {} ({})",
            scenario.controller.name,
            params.join(", ")
        )?;
    }
    if scenario.arena.sites.is_empty() {
        writeln!(
            out,
            "after {} ticks ({} s)",
            result.ticks,
            result.ticks as f64 / 10.0
        )?;
    } else {
        writeln!(
            out,
            "after {} ticks ({} s): Phi_b = {:.3}, Phi_w = {:.3}",
            result.ticks,
            result.ticks as f64 / 10.0,
            result.phi_b,
            result.phi_w
        )?;
    }
    for (k, (site, count)) in scenario
        .arena
        .sites
        .iter()
        .zip(&result.final_counts)
        .enumerate()
    {
        writeln!(
            out,
            "  site {k}: {:5} at ({:+.2}, {:+.2}) r = {:.2} m: {count} robots",
            scenario.arena.kind_name(k),
            site.x,
            site.y,
            site.radius
        )?;
    }
    if let Some(flock) = &result.flock {
        let last = flock.last().expect("a run samples its last tick");
        for (l, light) in scenario.arena.lights.iter().enumerate() {
            writeln!(
                out,
                "  light {l} at ({:+.2}, {:+.2}): centroid {:.2} m from it",
                light.x, light.y, last.light_distance[l]
            )?;
        }
        match (flock.reached, flock.reach_tick) {
            (Some(l), Some(t)) => {
                writeln!(out, "centroid first within reach of light {l} at tick {t}")?
            }
            _ => writeln!(out, "centroid never within reach of a light")?,
        }
        writeln!(
            out,
            "polarisation {:.3}, cohesion {:.2} m, {} group(s), the largest {:.0} % of the swarm",
            last.polarisation,
            last.cohesion,
            last.groups,
            100.0 * last.largest_group
        )?;
    }
    if !scenario.arena.sites.is_empty() {
        match result.first_tick_over_90 {
            Some(t) => writeln!(out, "largest aggregate first above 90 % at tick {t}")?,
            None => writeln!(out, "largest aggregate never above 90 %")?,
        }
    }
    writeln!(
        out,
        "stepping took {:.3} s: {:.3e} robot-ticks/s",
        result.wall_seconds,
        result.robot_ticks_per_second()
    )
}
