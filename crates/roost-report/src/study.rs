//! The report's input: one record per run (the columns of the results store
//! the report reads), the sweep's provenance, the cells the plan asked for,
//! and the sampled time courses of the runs the time-course figure needs.
//! Decoupled from the store so that statistics and figures can be tested on
//! synthetic studies; [`crate::load()`] fills it from a store.

use std::collections::{BTreeMap, HashMap};

use roost_core::metrics::Series;
use roost_core::{Colour, Experiment};
pub use roost_store::KindStat;

/// One finished run, as the report sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRecord {
    /// Identity of the run in the store.
    pub run_id: u64,
    /// The paper's arena, or `None` for a custom scenario (left out of the
    /// per-arena figures).
    pub arena: Option<Experiment>,
    /// Swarm size N.
    pub robots: u32,
    /// Proportion of informed robots rho_I.
    pub informed: f64,
    /// Seed of the run.
    pub seed: u64,
    /// Length of the run, ticks.
    pub ticks: u64,
    /// Sampling period of the metrics, ticks.
    pub sample_every: u64,
    /// Phi_b at the last tick.
    pub phi_b: f64,
    /// Phi_w at the last tick.
    pub phi_w: f64,
    /// First sampled tick at which the largest aggregate held > 90 % of the
    /// swarm, if ever.
    pub first_tick_over_90: Option<u64>,
    /// Robots aggregated on each site at the last tick.
    pub final_counts: Vec<u32>,
    /// The kind (name) of each site, same order as `final_counts`.
    pub site_kinds: Vec<String>,
    /// Per kind of the arena, in its order: largest aggregate and Φ at the
    /// last tick.
    pub kinds: Vec<KindStat>,
    /// The kind of a > 90 % aggregate at the last tick, if any.
    pub winner: Option<String>,
    /// The run's cell key in the plan (`arena=I;robots=20;informed=0.1`,
    /// `base`); "" when unknown.
    pub cell: String,
    /// Index of the run's variant in [`Study::variants`]: what its cell
    /// varies besides arena, N and rho_I (profile, parameters).
    pub variant: u16,
    /// The flocking metrics of a run with lights.
    pub flock: Option<FlockRecord>,
}

/// The flocking metrics of one stored run (the `flock_*` columns).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FlockRecord {
    /// First sampled tick with the centroid within a light's reach.
    pub reach_tick: Option<u64>,
    /// The light reached first.
    pub light: Option<u32>,
    /// Final distance from the centroid to light 0, m.
    pub light_distance: f64,
    /// Final polarisation.
    pub polarisation: f64,
    /// Final cohesion, m.
    pub cohesion: f64,
    /// Final number of groups at camera range.
    pub groups: u32,
    /// The bearing of the centroid's displacement, degrees.
    pub bearing: Option<f64>,
}

impl RunRecord {
    /// max(Phi_b, Phi_w): the share of the largest aggregate.
    pub fn largest(&self) -> f64 {
        self.phi_b.max(self.phi_w)
    }

    /// Whether the largest aggregate holds more than 90 % of the swarm
    /// (docs/MODEL.md §6), and on which colour. Computed from the integer counts so
    /// that 0.9 · N itself does not count (it is not "more than 90 %").
    pub fn over_90(&self) -> Option<Colour> {
        let n = f64::from(self.robots);
        // Phi · N recovers the integer count up to rounding; comparing
        // counts keeps exactly 0.9 N on the "not over" side, as in
        // roost_core::metrics::over_90.
        let limit = roost_core::metrics::CONSENSUS_FRACTION * n;
        if (self.phi_b * n).round() > limit {
            Some(Colour::Black)
        } else if (self.phi_w * n).round() > limit {
            Some(Colour::White)
        } else {
            None
        }
    }

    /// The colour of the largest aggregate (ties and empty arenas: `None`).
    pub fn winner(&self) -> Option<Colour> {
        if self.phi_b > self.phi_w {
            Some(Colour::Black)
        } else if self.phi_w > self.phi_b {
            Some(Colour::White)
        } else {
            None
        }
    }

    /// The paper's colour of site `k`, if its kind is black or white.
    pub fn site_colour(&self, k: usize) -> Option<Colour> {
        match self.site_kinds.get(k).map(String::as_str) {
            Some("black") => Some(Colour::Black),
            Some("white") => Some(Colour::White),
            _ => None,
        }
    }

    /// Phi_b of a sample of per-site counts (the largest black site / N).
    pub fn phi_b_of(&self, counts: &[u32]) -> f64 {
        let best = counts
            .iter()
            .enumerate()
            .filter(|&(k, _)| self.site_colour(k) == Some(Colour::Black))
            .map(|(_, &c)| c)
            .max()
            .unwrap_or(0);
        f64::from(best) / f64::from(self.robots)
    }

    /// The kind columns of a run of an arena with the paper's colours:
    /// (site kinds, per-kind stats, winner), from its final counts.
    pub fn paper_kinds(
        final_counts: &[u32],
        colours: &[Colour],
        robots: u32,
    ) -> (Vec<String>, Vec<KindStat>, Option<String>) {
        let names: Vec<String> = colours.iter().map(|c| c.name().to_string()).collect();
        let (kinds, winner) = roost_store::default_kind_stats(final_counts, &names, robots);
        (names, kinds, winner)
    }

    /// Key of the cell this run belongs to, if it is one of the paper's arenas.
    pub fn cell(&self) -> Option<CellKey> {
        self.arena.map(|a| CellKey {
            variant: self.variant,
            ..CellKey::new(a, self.robots, self.informed)
        })
    }
}

/// A cell of the study grid: its variant (everything the cell varies
/// besides the grid: profile, parameters), arena, N and rho_I. rho_I is
/// kept in thousandths so that cells compare exactly (0.1 + 0.2 ≠ 0.3 in
/// floating point, and plans may write rho_I either way).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct CellKey {
    /// Index of the variant in [`Study::variants`] (0 when the study has
    /// one, as every study [`Study::split`] returns).
    pub variant: u16,
    /// Arena number 1, 2 or 3 (ordered like the paper).
    pub arena: u8,
    /// Swarm size N.
    pub robots: u32,
    /// rho_I in thousandths.
    pub rho_milli: u32,
}

impl CellKey {
    /// The cell of arena `arena`, N = `robots`, rho_I = `informed`.
    pub fn new(arena: Experiment, robots: u32, informed: f64) -> CellKey {
        CellKey::at(arena, robots, rho_milli(informed))
    }

    /// The same, with rho_I in thousandths.
    pub fn at(arena: Experiment, robots: u32, rho_milli: u32) -> CellKey {
        CellKey {
            variant: 0,
            arena: arena.number(),
            robots,
            rho_milli,
        }
    }

    /// The arena.
    pub fn experiment(&self) -> Experiment {
        // Keys are only built from an Experiment, so the number is valid.
        Experiment::from_number(self.arena).unwrap_or(Experiment::I)
    }

    /// rho_I as a number.
    pub fn rho(&self) -> f64 {
        f64::from(self.rho_milli) / 1000.0
    }

    /// "arena I, N = 20, rho_I = 0.1".
    pub fn label(&self) -> String {
        format!(
            "arena {}, N = {}, rho_I = {}",
            self.experiment().roman(),
            self.robots,
            fmt_rho(self.rho_milli)
        )
    }
}

/// rho_I in thousandths, rounded.
pub fn rho_milli(rho: f64) -> u32 {
    (rho * 1000.0).round().max(0.0) as u32
}

/// rho_I in thousandths as the shortest decimal: 100 → "0.1", 0 → "0", 1000 → "1".
pub fn fmt_rho(milli: u32) -> String {
    let s = format!("{:.3}", f64::from(milli) / 1000.0);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// Provenance of the study: what made it and with which settings.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StudyInfo {
    /// The exact command that ran the sweep.
    pub command: String,
    /// roost version of the sweep.
    pub roost_version: String,
    /// Git commit of the sweep's build, if known.
    pub git_commit: Option<String>,
    /// The sweep plan, TOML (profile and parameters).
    pub plan_toml: String,
    /// Hash of the plan.
    pub plan_hash: String,
    /// Master seed.
    pub master_seed: u64,
    /// Number of runs the plan asks for.
    pub total_runs: u64,
    /// When the store was created.
    pub created_at: String,
    /// Profile names found in the runs ("paper", "argos-2018").
    pub profiles: Vec<String>,
}

/// Everything a report is built from.
#[derive(Clone, Debug, Default)]
pub struct Study {
    /// Provenance, when the store has it.
    pub info: Option<StudyInfo>,
    /// Finished runs.
    pub runs: Vec<RunRecord>,
    /// Cells the plan asks for, with the number of runs each should have;
    /// empty when the plan is unknown (then nothing can be called missing).
    pub expected: BTreeMap<CellKey, u32>,
    /// Time courses of (some) runs, by run id.
    pub series: HashMap<u64, Series>,
    /// The variants of the plan's cells, in plan order: each is what its
    /// cells vary besides arena, N and rho_I, as `key=value` parts in the
    /// plan's axis order ("" when the plan varies nothing else). Runs and
    /// cells refer to them by index.
    pub variants: Vec<String>,
    /// Every planned cell, in plan order (empty when the plan is unknown):
    /// what the study page lays out, whatever the plan varies.
    pub cells: Vec<StudyCell>,
}

/// One value of a plan axis, typed as the plan gave it.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisValue(pub serde_json::Value);

impl AxisValue {
    /// Its canonical text, as in the cell key (`0.1`, `argos-2018`,
    /// `{ kind = "timed-ccw" }`).
    pub fn text(&self) -> String {
        match toml::Value::try_from(&self.0) {
            Ok(v) => roost_input::canonical::key_value(&v),
            Err(_) => self.0.to_string(),
        }
    }

    /// The value as a number, when it is one.
    pub fn number(&self) -> Option<f64> {
        self.0.as_f64()
    }
}

/// A cell of the plan, as the store's `cells` table records it: its typed
/// axis values (never parsed back out of its key), its variant, and its
/// resolved scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyCell {
    /// The cell key (`arena=I;robots=20;informed=0.1`, `base`).
    pub key: String,
    /// Its place in the plan.
    pub index: u64,
    /// The paper's arena, if the cell is one.
    pub arena: Option<Experiment>,
    /// Swarm size N.
    pub robots: u32,
    /// rho_I.
    pub informed: f64,
    /// The profile its parameters start from.
    pub profile: String,
    /// Runs the plan asks for.
    pub replicates: u32,
    /// The value of each of the plan's axes in this cell, in axis order.
    pub axes: Vec<(String, AxisValue)>,
    /// Index of the cell's variant in [`Study::variants`].
    pub variant: u16,
    /// The fully resolved scenario, as a scenario file.
    pub scenario_toml: String,
}

/// The axes that place a cell in the paper's grid; the others make its
/// variant.
pub const GRID_AXES: [&str; 3] = ["arena", "robots", "informed"];

impl StudyCell {
    /// The cell's variant name: its axis values other than arena, N and
    /// rho_I, as `key=value` joined by `;` ("" for none).
    pub fn variant_name(&self) -> String {
        self.axes
            .iter()
            .filter(|(k, _)| !GRID_AXES.contains(&k.as_str()))
            .map(|(k, v)| format!("{k}={}", v.text()))
            .collect::<Vec<_>>()
            .join(";")
    }

    /// The resolved scenario, if it still parses.
    pub fn scenario(&self) -> Option<roost_core::Scenario> {
        roost_input::parse_scenario(&self.scenario_toml).ok()
    }
}

impl Study {
    /// The study of each variant on its own (its variant renumbered 0),
    /// in variant order: what every per-cell figure, table and check is
    /// computed from, so that cells differing in a profile or parameter
    /// are never pooled.
    pub fn split(&self) -> Vec<Study> {
        let names = if self.variants.is_empty() {
            vec![String::new()]
        } else {
            self.variants.clone()
        };
        names
            .iter()
            .enumerate()
            .map(|(v, name)| {
                let v = v as u16;
                let runs: Vec<RunRecord> = self
                    .runs
                    .iter()
                    .filter(|r| r.variant == v)
                    .map(|r| RunRecord {
                        variant: 0,
                        ..r.clone()
                    })
                    .collect();
                let series = runs
                    .iter()
                    .filter_map(|r| self.series.get(&r.run_id).map(|s| (r.run_id, s.clone())))
                    .collect();
                let expected = self
                    .expected
                    .iter()
                    .filter(|(k, _)| k.variant == v)
                    .map(|(k, &n)| (CellKey { variant: 0, ..*k }, n))
                    .collect();
                Study {
                    info: self.info.clone(),
                    runs,
                    expected,
                    series,
                    variants: vec![name.clone()],
                    cells: self
                        .cells
                        .iter()
                        .filter(|c| c.variant == v)
                        .map(|c| StudyCell {
                            variant: 0,
                            ..c.clone()
                        })
                        .collect(),
                }
            })
            .collect()
    }

    /// The name of this study's variant when it has exactly one ("" for the
    /// plain grid), else `None`.
    pub fn single_variant(&self) -> Option<&str> {
        match self.variants.as_slice() {
            [] => Some(""),
            [one] => Some(one),
            _ => None,
        }
    }

    /// Indices of the runs of each cell, cells in paper order.
    pub fn cells(&self) -> BTreeMap<CellKey, Vec<usize>> {
        let mut m: BTreeMap<CellKey, Vec<usize>> = BTreeMap::new();
        for (i, r) in self.runs.iter().enumerate() {
            if let Some(k) = r.cell() {
                m.entry(k).or_default().push(i);
            }
        }
        m
    }

    /// Planned cells with fewer runs than planned: (cell, runs found, runs
    /// planned). A cell with no runs at all is listed with 0.
    pub fn missing(&self) -> Vec<(CellKey, u32, u32)> {
        let cells = self.cells();
        self.expected
            .iter()
            .filter_map(|(k, &want)| {
                let have = cells.get(k).map_or(0, |v| v.len() as u32);
                (have < want).then_some((*k, have, want))
            })
            .collect()
    }
}
