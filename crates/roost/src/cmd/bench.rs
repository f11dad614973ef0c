//! `roost bench`: robot-ticks per second of the simulator, measured on this
//! machine (build with `--release` for meaningful numbers).

use std::time::Instant;

use crate::bail;
use crate::error::{Context, Result};
use clap::Args;
use roost_core::{Experiment, Profile, Scenario, World};
use serde::Serialize;

use super::run::ProfileArg;

/// `roost bench` options.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Parameter profiles of the paper grid and its study projection
    /// (comma-separated); the large-swarm and kinds rows use the first.
    #[arg(long, value_enum, value_delimiter = ',', default_values = ["paper", "argos-2018"])]
    pub profile: Vec<ProfileArg>,
    /// Full runs per (arena, N) of the paper grid (at least 1).
    #[arg(long, default_value_t = 3, allow_negative_numbers = true)]
    pub runs: u64,
    /// Ticks of each paper-grid run (at least 1).
    #[arg(long, default_value_t = 100_000, allow_negative_numbers = true)]
    pub ticks: u64,
    /// Swarm sizes to time in the walking regime of a run's first ticks
    /// (comma-separated, each at least 1); N = 100 is the baseline the
    /// large swarms compare to. `--large` with no value: skip.
    #[arg(long, value_delimiter = ',', num_args = 0.., default_values_t = [100u32, 10_000, 100_000, 1_000_000], allow_negative_numbers = true)]
    pub large: Vec<u32>,
    /// Wall seconds to spend stepping each large swarm per thread count,
    /// in (0, 86400].
    // Hyphen values, so that `-inf` reaches the range check instead of
    // reading as a flag.
    #[arg(long, default_value_t = 3.0, allow_hyphen_values = true)]
    pub seconds: f64,
    /// Kinds of site to time on one ring of eight sites (comma-separated;
    /// each with no informed groups and with one group per kind); 2 is the
    /// baseline, today's two colours. `--kinds` with no value: skip.
    #[arg(long, value_delimiter = ',', num_args = 0.., default_values_t = [2usize, 4, 8])]
    pub kinds: Vec<usize>,
    /// Swarm size of the kinds rows.
    #[arg(long, default_value_t = 50)]
    pub kinds_robots: u32,
}

/// Which kinds the informed groups of a kinds row accept.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
enum GroupsAccept {
    /// No informed groups.
    NoGroups,
    /// One group per kind, each accepting every kind: the group code runs
    /// for 30 % of the robots, but they behave as the others do, so the
    /// row measures the groups' overhead alone.
    EveryKind,
    /// One group per kind, each accepting its own kind only: the robots
    /// also behave differently (they rest on fewer sites, so more walk).
    OwnKind,
}

impl GroupsAccept {
    fn label(self) -> &'static str {
        match self {
            GroupsAccept::NoGroups => "no groups",
            GroupsAccept::EveryKind => "each accepting every kind",
            GroupsAccept::OwnKind => "each accepting its own kind",
        }
    }
}

#[derive(Serialize)]
struct KindsRow {
    kinds: usize,
    groups: usize,
    groups_accept: GroupsAccept,
    /// Mean share of the swarm in aggregates over the runs' samples: what
    /// changes the cost per robot-tick (a walking robot costs more than
    /// a standing one).
    aggregated_share: f64,
    robots: u32,
    runs: u64,
    ticks: u64,
    robot_ticks_per_second: f64,
    /// Robot-ticks/s relative to two kinds without groups on the same ring.
    relative_to_two_kinds: f64,
}

/// Readings of up to eight kinds, 0.1 apart at least and 0.2 off grey:
/// distinct at a ground tolerance of 0.045.
const BENCH_READINGS: [f64; 8] = [0.0, 1.0, 0.1, 0.9, 0.2, 0.8, 0.3, 0.7];

/// A ring of eight sites of the paper's radius for N, site i of kind
/// i mod `kinds`; with groups, one informed group per kind (together 30 %
/// of the swarm), accepting as `groups` says. The geometry does not depend
/// on `kinds`, so the rows differ only in kinds and groups.
fn kinds_scenario(
    kinds: usize,
    groups: GroupsAccept,
    robots: u32,
    ticks: u64,
    profile: Profile,
) -> Result<Scenario> {
    use roost_core::scenario::{Arena, Group, Kind, KindId, Site};
    let mut s = Scenario::preset(Experiment::I, robots, 0.0, profile)?;
    let (r, d0) = (s.arena.sites[0].radius, s.arena.sites[1].x);
    let n = 8;
    let d = d0 / (std::f64::consts::PI / n as f64).sin();
    let kinds_list: Vec<Kind> = (0..kinds)
        .map(|k| Kind {
            name: format!("k{k}"),
            reading: BENCH_READINGS[k],
        })
        .collect();
    s.arena = Arena {
        radius: d + r + 1.0,
        kinds: kinds_list,
        sites: (0..n)
            .map(|i| {
                let a = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                Site {
                    kind: (i % kinds) as KindId,
                    x: d * a.cos(),
                    y: d * a.sin(),
                    radius: r,
                }
            })
            .collect(),
        walls: true,
        lights: Vec::new(),
    };
    s.experiment = None;
    s.params.controller.ground_tolerance = 0.045;
    if groups != GroupsAccept::NoGroups {
        let every: Vec<String> = (0..kinds).map(|k| format!("k{k}")).collect();
        s.groups = (0..kinds)
            .map(|k| Group {
                name: format!("g{k}"),
                proportion: 0.3 / kinds as f64,
                accepts: if groups == GroupsAccept::EveryKind {
                    every.clone()
                } else {
                    vec![format!("k{k}")]
                },
            })
            .collect();
    }
    s.ticks = ticks;
    s.validate()?;
    Ok(s)
}

#[derive(Serialize)]
struct GridRow {
    profile: &'static str,
    arena: &'static str,
    robots: u32,
    runs: u64,
    ticks: u64,
    robot_ticks_per_second: f64,
}

#[derive(Serialize)]
struct LargeRow {
    robots: u32,
    threads: usize,
    setup_seconds: f64,
    ticks: u64,
    ticks_per_second: f64,
    robot_ticks_per_second: f64,
    heap_bytes_per_robot: f64,
    rss_bytes_per_robot: Option<f64>,
}

#[derive(Serialize)]
struct BenchReport {
    roost_version: &'static str,
    /// The profile of the large-swarm and kinds rows.
    profile: &'static str,
    cores: usize,
    paper_grid: Vec<GridRow>,
    large: Vec<LargeRow>,
    kinds: Vec<KindsRow>,
    /// Projected wall time of the paper's study (`roost paper`, 19,800
    /// runs) on all cores, s, per profile of the paper grid.
    projected_study_seconds: std::collections::BTreeMap<&'static str, f64>,
}

/// The most --runs: a bench of more would take days.
const MAX_RUNS: u64 = 1000;

/// The longest --seconds: a day per swarm size and thread count.
const MAX_SECONDS: f64 = 86_400.0;

/// Refuses, before any timing, flags that would divide by zero, never end
/// or allocate more than the machine has; each message names the flag.
fn check(args: &BenchArgs, profile: Profile) -> Result<()> {
    if !(args.seconds > 0.0 && args.seconds <= MAX_SECONDS) {
        bail!(
            "--seconds {}: expected a number of seconds in (0, {MAX_SECONDS}]",
            args.seconds
        );
    }
    if !(1..=MAX_RUNS).contains(&args.runs) {
        bail!(
            "--runs {}: expected 1 to {MAX_RUNS} runs per arena and swarm size",
            args.runs
        );
    }
    if !(1..=roost_core::scenario::MAX_TICKS).contains(&args.ticks) {
        bail!(
            "--ticks {}: expected 1 to {} ticks per run",
            args.ticks,
            roost_core::scenario::MAX_TICKS
        );
    }
    if args.kinds_robots == 0 && !args.kinds.is_empty() {
        bail!("--kinds-robots 0: expected at least 1 robot in the kinds rows");
    }
    for &robots in &args.large {
        if robots == 0 {
            bail!("--large 0: expected swarm sizes of at least 1 robot");
        }
        let scenario = Scenario::preset(Experiment::I, robots, 0.1, profile)
            .with_context(|| format!("--large {robots}"))?;
        roost_pipeline::limits::check_memory(&scenario)
            .with_context(|| format!("--large {robots}"))?;
    }
    Ok(())
}

pub fn main(args: BenchArgs) -> Result<()> {
    let profiles: Vec<Profile> = args.profile.iter().map(|&p| Profile::from(p)).collect();
    let Some(&profile) = profiles.first() else {
        bail!("--profile: expected at least one profile");
    };
    check(&args, profile)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut grid_rows = Vec::new();
    let mut projected = std::collections::BTreeMap::new();
    for &grid_profile in &profiles {
        let core_seconds = bench_grid(&args, grid_profile, &mut grid_rows)?;
        projected.insert(grid_profile.name(), core_seconds / cores as f64);
    }
    let mut large_rows = Vec::new();
    for &robots in &args.large {
        for threads in [1usize, 2] {
            let row = bench_large(robots, threads, args.seconds, profile)?;
            if !args.json {
                note!(
                    "first ticks, N = {:8}, {} thread(s): {:8.1} ticks/s, {:.3e} robot-ticks/s, set-up {:.2} s, {:.0} B/robot (heap), {}",
                    row.robots,
                    row.threads,
                    row.ticks_per_second,
                    row.robot_ticks_per_second,
                    row.setup_seconds,
                    row.heap_bytes_per_robot,
                    row.rss_bytes_per_robot
                        .map_or("RSS n/a".to_string(), |b| format!("{b:.0} B/robot (RSS)")),
                );
            }
            large_rows.push(row);
        }
    }
    let mut kinds_rows: Vec<KindsRow> = Vec::new();
    let mut cases: Vec<(usize, GroupsAccept)> = vec![(2, GroupsAccept::NoGroups)];
    for &k in &args.kinds {
        crate::ensure!(
            (1..=BENCH_READINGS.len()).contains(&k),
            "--kinds = {k}: expected 1 to {} kinds",
            BENCH_READINGS.len()
        );
        if k != 2 {
            cases.push((k, GroupsAccept::NoGroups));
        }
        cases.push((k, GroupsAccept::EveryKind));
        cases.push((k, GroupsAccept::OwnKind));
    }
    if args.kinds.is_empty() {
        cases.clear();
    }
    for (k, groups) in cases {
        let scenario = kinds_scenario(k, groups, args.kinds_robots, args.ticks, profile)?;
        let mut seconds = 0.0;
        let (mut aggregated, mut samples) = (0u64, 0u64);
        for seed in 1..=args.runs {
            let result = roost_core::run(&scenario, seed)?;
            seconds += result.wall_seconds;
            for k in 0..result.series.len() {
                aggregated += result
                    .series
                    .sample(k)
                    .iter()
                    .map(|&c| u64::from(c))
                    .sum::<u64>();
                samples += 1;
            }
        }
        let rate = f64::from(args.kinds_robots) * (args.ticks * args.runs) as f64 / seconds;
        let base = kinds_rows
            .first()
            .map_or(rate, |b| b.robot_ticks_per_second);
        let row = KindsRow {
            kinds: k,
            groups: if groups == GroupsAccept::NoGroups {
                0
            } else {
                k
            },
            groups_accept: groups,
            aggregated_share: aggregated as f64
                / (samples.max(1) as f64 * f64::from(args.kinds_robots)),
            robots: args.kinds_robots,
            runs: args.runs,
            ticks: args.ticks,
            robot_ticks_per_second: rate,
            relative_to_two_kinds: rate / base,
        };
        if !args.json {
            note!(
                "ring of 8 sites, {} kinds, {} groups ({}), N = {}: {:.3e} robot-ticks/s on one core ({:.2} × two kinds), {:.0} % aggregated",
                row.kinds,
                row.groups,
                row.groups_accept.label(),
                row.robots,
                row.robot_ticks_per_second,
                row.relative_to_two_kinds,
                100.0 * row.aggregated_share
            );
        }
        kinds_rows.push(row);
    }
    let report = BenchReport {
        roost_version: env!("CARGO_PKG_VERSION"),
        profile: profile.name(),
        cores,
        paper_grid: grid_rows,
        large: large_rows,
        kinds: kinds_rows,
        projected_study_seconds: projected,
    };
    if args.json {
        out!(
            "{}",
            serde_json::to_string(&report).map_err(crate::error::Error::json)?
        );
    } else {
        for (name, seconds) in &report.projected_study_seconds {
            note!(
                "projected wall time of `roost paper --profile {name}` (19,800 runs) on {cores} cores: {:.1} min",
                seconds / 60.0
            );
        }
    }
    Ok(())
}

/// Times the paper grid (arenas I–III × N = 20, 50, 100) with `profile`,
/// appending its rows; returns the projected core-seconds of the study.
fn bench_grid(args: &BenchArgs, profile: Profile, rows: &mut Vec<GridRow>) -> Result<f64> {
    let mut projected_core_seconds = 0.0;
    for exp in Experiment::ALL {
        for robots in [20u32, 50, 100] {
            let mut scenario = Scenario::preset(exp, robots, 0.0, profile)?;
            scenario.ticks = args.ticks;
            let mut seconds = 0.0;
            for seed in 1..=args.runs {
                // Half the runs with informed robots so that both regimes count.
                scenario.informed = if seed % 2 == 0 { 0.3 } else { 0.0 };
                seconds += roost_core::run(&scenario, seed)?.wall_seconds;
            }
            let rate = f64::from(robots) * (args.ticks * args.runs) as f64 / seconds;
            // The paper preset: 11 proportions × 200 runs × 100,000 ticks per cell.
            projected_core_seconds += f64::from(robots) * 1e5 * 11.0 * 200.0 / rate;
            let row = GridRow {
                profile: profile.name(),
                arena: exp.roman(),
                robots,
                runs: args.runs,
                ticks: args.ticks,
                robot_ticks_per_second: rate,
            };
            if !args.json {
                note!(
                    "{:10} arena {:3} N = {:3}: {:.3e} robot-ticks/s on one core",
                    row.profile,
                    row.arena,
                    row.robots,
                    row.robot_ticks_per_second
                );
            }
            rows.push(row);
        }
    }
    Ok(projected_core_seconds)
}

fn bench_large(robots: u32, threads: usize, seconds: f64, profile: Profile) -> Result<LargeRow> {
    let scenario = Scenario::preset(Experiment::I, robots, 0.1, profile)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| crate::error::Error::runtime(format!("cannot start worker threads: {e}")))?;
    let rss_before = resident_bytes();
    let start = Instant::now();
    let mut world = World::new(&scenario, 1)?;
    let setup_seconds = start.elapsed().as_secs_f64();
    let rss_after = resident_bytes();
    let heap_bytes = world.heap_bytes();
    // Every swarm is timed over the first WINDOW ticks of runs (fresh
    // worlds, seeds 1, 2, ...), where robots mostly walk: the same regime
    // whatever N, so that robot-ticks/s compare across sizes.
    const WINDOW: u64 = 2_000;
    let mut ticks = 0u64;
    let mut wall = 0.0;
    let mut seed = 1;
    'runs: loop {
        let start = Instant::now();
        for _ in 0..WINDOW {
            world.step_in(&pool);
            ticks += 1;
            if start.elapsed().as_secs_f64() + wall >= seconds && ticks >= 5 {
                wall += start.elapsed().as_secs_f64();
                break 'runs;
            }
        }
        wall += start.elapsed().as_secs_f64();
        seed += 1;
        world = World::new(&scenario, seed)?;
    }
    Ok(LargeRow {
        robots,
        threads,
        setup_seconds,
        ticks,
        ticks_per_second: ticks as f64 / wall,
        robot_ticks_per_second: f64::from(robots) * ticks as f64 / wall,
        heap_bytes_per_robot: heap_bytes as f64 / f64::from(robots),
        rss_bytes_per_robot: match (rss_before, rss_after) {
            (Some(a), Some(b)) => Some(b.saturating_sub(a) as f64 / f64::from(robots)),
            _ => None,
        },
    })
}

/// Resident set size of this process (Linux), bytes.
fn resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_that_accept_every_kind_behave_as_no_groups_do() {
        // The premise of the overhead rows: the same runs, bit for bit.
        for profile in Profile::ALL {
            for kinds in [2, 8] {
                let plain =
                    kinds_scenario(kinds, GroupsAccept::NoGroups, 30, 3000, profile).unwrap();
                let every =
                    kinds_scenario(kinds, GroupsAccept::EveryKind, 30, 3000, profile).unwrap();
                let own = kinds_scenario(kinds, GroupsAccept::OwnKind, 30, 3000, profile).unwrap();
                let (a, b) = (
                    roost_core::run(&plain, 4).unwrap(),
                    roost_core::run(&every, 4).unwrap(),
                );
                assert_eq!(a.series, b.series, "{profile:?}, {kinds} kinds");
                assert_eq!(a.final_counts, b.final_counts);
                let in_groups = |s: &Scenario| {
                    s.acceptance()
                        .iter()
                        .filter(|&&m| m != roost_core::scenario::ALL_KINDS)
                        .count()
                };
                assert_eq!(in_groups(&every), in_groups(&own));
                assert!(in_groups(&every) >= 8, "30 % of 30 robots in groups");
            }
        }
    }
}
