//! Synthetic studies with the shape of the paper's grid, for tests and for
//! timing the report at full size without running 19,800 simulations. The
//! numbers follow the published trends loosely; they validate nothing.

use std::collections::BTreeMap;

use roost_core::metrics::Series;
use roost_core::{Colour, Experiment};

use crate::study::{CellKey, RunRecord, Study, StudyInfo};

/// SplitMix64: a tiny, fully specified generator, so that synthetic data is
/// the same on every platform and build.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Site colours of an arena, in the core's order (black sites first).
pub fn colours(arena: Experiment) -> Vec<Colour> {
    use Colour::*;
    match arena {
        Experiment::I => vec![Black, White],
        Experiment::II => vec![Black, White, White],
        Experiment::III => vec![Black, Black, White, White],
    }
}

/// Shape of a synthetic study.
#[derive(Clone, Debug)]
pub struct Spec {
    /// Runs per cell.
    pub replicates: u32,
    /// Ticks per run.
    pub ticks: u64,
    /// Sampling period.
    pub sample_every: u64,
    /// Generate time courses for every run of N = 100 in arena I (figure 3).
    pub series: bool,
    /// Seed.
    pub seed: u64,
}

/// One synthetic run and its time course.
pub fn run(
    arena: Experiment,
    robots: u32,
    rho: f64,
    run_id: u64,
    spec: &Spec,
) -> (RunRecord, Series) {
    let mut g = SplitMix(spec.seed ^ run_id.wrapping_mul(0xA24B_AED4_963E_E407));
    let colours = colours(arena);
    let base = match robots {
        20 => 0.99,
        50 => 0.86,
        _ => 0.75,
    };
    let consensus = g.unit() < base + (1.0 - base) * (rho / 0.3).min(1.0);
    let white_sites = colours.iter().filter(|&&c| c == Colour::White).count() as f64;
    let p_white0 = white_sites / colours.len() as f64;
    let p_black = 1.0 - p_white0 * (1.0 - (rho / 0.25).min(1.0));
    let black_wins = g.unit() < p_black;
    let n = f64::from(robots);
    let largest = if consensus {
        ((0.91 + 0.09 * g.unit()) * n).ceil() as u32
    } else {
        ((0.2 + 0.7 * g.unit()) * n) as u32
    }
    .min(robots);
    let rest = ((f64::from(robots - largest)) * g.unit()) as u32;
    let mut counts = vec![0u32; colours.len()];
    let (win, lose) = if black_wins {
        (0, colours.len() - 1)
    } else {
        (colours.len() - 1, 0)
    };
    counts[win] = largest;
    counts[lose] = rest;
    // Arena III at high rho: sometimes split over the two black sites.
    if arena == Experiment::III && rho > 0.7 && g.unit() < 0.4 {
        let half = robots / 2;
        counts = vec![half, robots - half - rest.min(robots - half), 0, 0];
    }
    let (site_kinds, kinds, winner) = RunRecord::paper_kinds(&counts, &colours, robots);
    let phi_b = kinds[0].phi;
    let phi_w = kinds[1].phi;
    let samples = (spec.ticks / spec.sample_every) as usize;
    let t90 = (0.1 + 0.8 * g.unit() * (1.0 - 0.8 * rho)) * spec.ticks as f64;
    let mut series = Series::new(colours.len());
    let mut first = None;
    if spec.series {
        for s in 1..=samples {
            let tick = s as u64 * spec.sample_every;
            let f = 1.0 / (1.0 + (-(tick as f64 - 0.6 * t90) / (0.1 * t90)).exp());
            let c: Vec<u32> = counts
                .iter()
                .map(|&c| (f64::from(c) * f).round() as u32)
                .collect();
            if first.is_none() && roost_core::metrics::over_90(&c, robots) {
                first = Some(tick);
            }
            series.push(tick, &c);
        }
    }
    if !spec.series && roost_core::metrics::over_90(&counts, robots) {
        first = Some((t90 as u64 / spec.sample_every).max(1) * spec.sample_every);
    }
    let rec = RunRecord {
        run_id,
        arena: Some(arena),
        robots,
        informed: rho,
        seed: run_id,
        ticks: spec.ticks,
        sample_every: spec.sample_every,
        phi_b,
        phi_w,
        first_tick_over_90: first,
        final_counts: counts,
        site_kinds,
        kinds,
        winner,
        cell: format!("arena={};robots={robots};informed={rho}", arena.roman()),
        variant: 0,
        flock: None,
    };
    (rec, series)
}

/// The paper's grid (3 arenas × N ∈ {20, 50, 100} × rho_I ∈ {0, 0.1, …, 1}).
pub fn grid() -> Vec<(Experiment, u32, f64)> {
    let mut v = Vec::new();
    for a in Experiment::ALL {
        for n in [20, 50, 100] {
            for k in 0..=10 {
                v.push((a, n, f64::from(k) / 10.0));
            }
        }
    }
    v
}

/// A synthetic study over the paper's grid.
pub fn study(spec: &Spec) -> Study {
    let mut runs = Vec::new();
    let mut series = std::collections::HashMap::new();
    let mut expected = BTreeMap::new();
    let mut id = 0;
    for (a, n, rho) in grid() {
        expected.insert(CellKey::new(a, n, rho), spec.replicates);
        for _ in 0..spec.replicates {
            let with_series = spec.series && a == Experiment::I && n == 100;
            let s = Spec {
                series: with_series,
                ..spec.clone()
            };
            let (r, ser) = run(a, n, rho, id, &s);
            if with_series {
                series.insert(id, ser);
            }
            runs.push(r);
            id += 1;
        }
    }
    Study {
        info: Some(StudyInfo {
            command: "synthetic".into(),
            roost_version: env!("CARGO_PKG_VERSION").into(),
            git_commit: None,
            plan_toml: format!("# synthetic study, {} runs per cell\n", spec.replicates),
            plan_hash: "synthetic".into(),
            master_seed: spec.seed,
            total_runs: id,
            created_at: "synthetic".into(),
            profiles: vec!["synthetic".into()],
        }),
        runs,
        expected,
        series,
        variants: vec![String::new()],
        cells: Vec::new(),
    }
}
