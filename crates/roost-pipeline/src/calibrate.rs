//! `calibrate`: which of the documented settings (docs/MODEL.md §8)
//! produced the published figures? Four stages, each a sweep into its own
//! store under `out` (so that rerunning resumes wherever it stopped, and
//! every stage's plan follows from the stores before it):
//!
//! 1. **screen**: a 2^(15−10) resolution IV design (32 configurations) on
//!    arena I;
//! 2. **refine**: a full factorial over the factors with the largest
//!    effect on the fit, the others held at the best screened
//!    configuration;
//! 3. **confirm**: the three best refined configurations and both profiles,
//!    with more runs;
//! 4. **held out**: the best confirmed configuration and both profiles on
//!    the claims of arenas II and III, which the fit never saw.
//!
//! Every option, and every stage store already under `out`, is checked
//! before the first run: a rerun with other settings is refused before it
//! writes anything. The design, the target and the scores live in
//! `roost_report::calibrate`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use roost_core::Experiment;
use roost_input::plan::Plan;
use roost_report::calibrate::{
    claims_of, deviance_interval, factors, full_factorial, main_effects, plan_table, score,
    screening_design, Effect, Factor, GridCell, Levels, Reading, Score, Target,
};
use roost_report::validate::Verdict;
use roost_report::Study;
use roost_sweep::StopToken;

use crate::{check_writable, sweep, Doing, Error, Event, Observer, Result, SweepRequest};

/// The calibration's settings.
#[derive(Clone, Debug)]
pub struct CalibrateOptions {
    /// Folder for the stage stores and the results.
    pub out: PathBuf,
    /// The results to fit (TOML, as roost-report's data/published.toml);
    /// `None`: the paper's published counts and claims, built in.
    pub target: Option<PathBuf>,
    /// Runs per cell in the screening stage.
    pub screen_runs: u32,
    /// Runs per cell in the refinement stage.
    pub refine_runs: u32,
    /// Runs per cell in the confirmation and held-out stages.
    pub confirm_runs: u32,
    /// Factors freed in the refinement stage.
    pub refine_factors: usize,
    /// The reading of the published claims that ranks the configurations
    /// (both are scored and written).
    pub reading: Reading,
    /// Run length, ticks (shorter only for a trial of the pipeline).
    pub ticks: u64,
    /// Worker threads; 0 = all cores.
    pub jobs: usize,
    /// The command, kept in the stage stores.
    pub command: String,
}

impl Default for CalibrateOptions {
    fn default() -> Self {
        CalibrateOptions {
            out: PathBuf::from("roost-out/calibration"),
            target: None,
            screen_runs: 20,
            refine_runs: 40,
            confirm_runs: 60,
            refine_factors: 4,
            reading: Reading::Drawn,
            ticks: 100_000,
            jobs: 0,
            command: String::new(),
        }
    }
}

/// What a calibration found.
#[derive(Clone, Debug)]
pub struct Calibration {
    /// The summary (calibration.txt).
    pub summary: String,
    /// The best confirmed configuration's name (`paper`, `argos-2018`, or
    /// its levels as `+`/`-`).
    pub best: String,
    /// The files written.
    pub files: Vec<PathBuf>,
    /// Stopped by the stop token (rerun to resume); the summary is then
    /// empty.
    pub interrupted: bool,
}

/// One reading's score of a configuration in a store ([`score_stores`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ScoreSummary {
    /// The deviance (0 for a perfect fit).
    pub deviance: f64,
    /// Its 90 % interval under the configuration's own sampling noise
    /// ([`deviance_interval`], 200 resamples).
    pub interval: (f64, f64),
    /// Fitted claims reproduced, of those decided.
    pub reproduced: usize,
    /// Fitted claims decided.
    pub decided: usize,
}

/// One configuration (one variant of a store's plan), scored.
#[derive(Clone, Debug, PartialEq)]
pub struct StoreScore {
    /// The store.
    pub store: PathBuf,
    /// The variant's name ("" when the plan varies nothing but the grid).
    pub variant: String,
    /// The fewest and the most runs in a scored cell.
    pub runs: (u32, u32),
    /// The strict reading's score.
    pub strict: ScoreSummary,
    /// The drawn reading's score.
    pub drawn: ScoreSummary,
}

/// Resamples behind each deviance interval of [`score_stores`].
pub const SCORE_RESAMPLES: u32 = 200;

/// Scores every configuration of stores already swept (any plan whose
/// cells include the fit's arena I cells) against `target` (default: the
/// published counts), in both readings, as the calibration scores its
/// stages; with the table as text. Writes nothing.
pub fn score_stores(
    stores: &[PathBuf],
    target: Option<&Path>,
) -> Result<(Vec<StoreScore>, String)> {
    let target = match target {
        Some(path) => Target::read(path)?,
        None => Target::published(),
    };
    let mut scores = Vec::new();
    for store in stores {
        let study = roost_report::load(store, Experiment::I, 100, &[])?;
        let names = study.variants.clone();
        for (v, part) in study.split().into_iter().enumerate() {
            let summary = |reading: Reading, s: Score| {
                let (reproduced, decided) = s.reproduced();
                ScoreSummary {
                    deviance: s.deviance,
                    interval: deviance_interval(&part, &target, reading, SCORE_RESAMPLES, 1)
                        .unwrap_or((s.deviance, s.deviance)),
                    reproduced,
                    decided,
                }
            };
            let strict_score = score(&part, &target, Reading::Strict);
            if strict_score.fits.is_empty() {
                return Err(Error::invalid(
                    "score",
                    store.display(),
                    "a store with the fit's cells: arena I at N = 20, 50 or 100 with ρ_I = 0, 0.1, 0.2, 0.3 or 0.6",
                ));
            }
            let per_cell: Vec<u32> = strict_score.fits.iter().map(|f| f.ours.n as u32).collect();
            let strict = summary(Reading::Strict, strict_score);
            let drawn = summary(Reading::Drawn, score(&part, &target, Reading::Drawn));
            scores.push(StoreScore {
                store: store.clone(),
                variant: names.get(v).cloned().unwrap_or_default(),
                runs: (
                    per_cell.iter().copied().min().unwrap_or(0),
                    per_cell.iter().copied().max().unwrap_or(0),
                ),
                strict,
                drawn,
            });
        }
    }
    let mut text = String::from(
        "store | configuration | runs per cell | drawn deviance [90 %] | drawn claims | strict deviance [90 %] | strict claims\n",
    );
    for s in &scores {
        let runs = if s.runs.0 == s.runs.1 {
            s.runs.0.to_string()
        } else {
            format!("{}–{}", s.runs.0, s.runs.1)
        };
        let _ = write!(
            text,
            "{} | {} | {runs}",
            s.store.display(),
            if s.variant.is_empty() {
                "–"
            } else {
                &s.variant
            }
        );
        for r in [&s.drawn, &s.strict] {
            let _ = write!(
                text,
                " | {:.1} [{:.1}, {:.1}] | {} / {}",
                r.deviance, r.interval.0, r.interval.1, r.reproduced, r.decided
            );
        }
        text.push('\n');
    }
    Ok((scores, text))
}

/// The arena I cells the fit is scored on.
fn fit_cells() -> Vec<GridCell> {
    let mut v = Vec::new();
    for n in [20, 50, 100] {
        for rho in [0.0, 0.1, 0.2, 0.3, 0.6] {
            v.push((Experiment::I, n, rho));
        }
    }
    v
}

/// The cells of the held-out claims: arena II up to rho_I = 0.3 (II-a, II-b)
/// and arena III, N = 100, rho_I > 0.7 (III-a).
fn held_out_cells() -> Vec<GridCell> {
    let mut v = Vec::new();
    for n in [20, 50, 100] {
        for rho in [0.0, 0.1, 0.2, 0.3] {
            v.push((Experiment::II, n, rho));
        }
    }
    for rho in [0.8, 0.9, 1.0] {
        v.push((Experiment::III, 100, rho));
    }
    v
}

/// The configuration of a profile: all paper levels, or all code levels
/// with the September rates.
fn profile_levels(code: bool) -> Levels {
    (0..15).map(|i| code && i != 14).collect()
}

fn levels_text(factors: &[Factor], l: &Levels) -> String {
    let code: Vec<&str> = factors
        .iter()
        .zip(l)
        .filter(|(_, &c)| c)
        .map(|(f, _)| f.name)
        .collect();
    if code.is_empty() {
        "all paper levels".into()
    } else {
        format!("code levels: {}", code.join(", "))
    }
}

fn name_of(l: &Levels) -> String {
    if *l == profile_levels(false) {
        "paper".into()
    } else if *l == profile_levels(true) {
        "argos-2018".into()
    } else {
        l.iter().map(|&c| if c { '+' } else { '-' }).collect()
    }
}

/// A configuration's score in both readings.
struct Scores {
    strict: Score,
    drawn: Score,
}

impl Scores {
    fn by(&self, reading: Reading) -> &Score {
        match reading {
            Reading::Strict => &self.strict,
            Reading::Drawn => &self.drawn,
        }
    }
}

/// One stage: its name, runs per cell and the option that sets them.
struct Stage {
    name: &'static str,
    runs: u32,
    option: &'static str,
    cells: Vec<GridCell>,
}

struct Run<'a> {
    opts: &'a CalibrateOptions,
    factors: Vec<Factor>,
    observe: Observer<'a>,
    stop: &'a StopToken,
    files: Vec<PathBuf>,
}

impl Run<'_> {
    fn plan(&self, stage: &Stage, configs: &[Levels]) -> Result<Plan> {
        let table = plan_table(
            &format!("calibrate-{}", stage.name),
            &self.factors,
            configs,
            &stage.cells,
            stage.runs,
            self.opts.ticks,
        );
        Plan::from_table(table).doing(|| format!("the {} plan", stage.name))
    }

    /// Runs one stage's sweep and returns its study split by configuration,
    /// or `None` when stopped.
    fn stage(&mut self, stage: &Stage, configs: &[Levels]) -> Result<Option<Vec<Study>>> {
        let plan = self.plan(stage, configs)?;
        let store = self.opts.out.join(format!("{}.sqlite", stage.name));
        (self.observe)(&Event::Line(&format!(
            "calibrate: {}: {} configurations × {} cells × {} runs = {} runs into {}",
            stage.name,
            configs.len(),
            stage.cells.len(),
            stage.runs,
            plan.total_runs(),
            store.display()
        )));
        let req = SweepRequest {
            jobs: self.opts.jobs,
            shard: None,
            command: self.opts.command.clone(),
        };
        let s = sweep(&plan, &store, &req, self.observe, self.stop)
            .doing(|| format!("the {} sweep", stage.name))?;
        // Written once its store holds this plan: a refused stage writes
        // nothing.
        let plan_file = self.opts.out.join(format!("{}.plan.toml", stage.name));
        self.write(&plan_file, &plan.to_toml())?;
        if s.interrupted {
            return Ok(None);
        }
        let study = roost_report::load(&store, Experiment::I, 100, &[])?;
        let parts = study.split();
        if parts.len() != configs.len() {
            return Err(Error::invalid(
                "out",
                self.opts.out.display(),
                format!(
                    "a folder whose {} holds this stage's {} configurations, not {}",
                    store.display(),
                    configs.len(),
                    parts.len()
                ),
            ));
        }
        Ok(Some(parts))
    }

    fn write(&mut self, path: &Path, text: &str) -> Result<()> {
        roost_io::write(path, text)?;
        if !self.files.iter().any(|f| f == path) {
            self.files.push(path.to_path_buf());
        }
        Ok(())
    }
}

/// The stages and their settings.
fn stages(o: &CalibrateOptions) -> [Stage; 4] {
    [
        Stage {
            name: "screen",
            runs: o.screen_runs,
            option: "screen_runs",
            cells: fit_cells(),
        },
        Stage {
            name: "refine",
            runs: o.refine_runs,
            option: "refine_runs",
            cells: fit_cells(),
        },
        Stage {
            name: "confirm",
            runs: o.confirm_runs,
            option: "confirm_runs",
            cells: fit_cells(),
        },
        Stage {
            name: "held-out",
            runs: o.confirm_runs,
            option: "confirm_runs",
            cells: held_out_cells(),
        },
    ]
}

/// Every check before the first run: counts in range, the target, and the
/// stage stores already under `out` made with these settings.
fn check(o: &CalibrateOptions, stages: &[Stage]) -> Result<Target> {
    crate::limits::check_threads("jobs", o.jobs)?;
    let n = factors().len();
    if !(1..=n).contains(&o.refine_factors) {
        return Err(Error::invalid(
            "refine_factors",
            o.refine_factors,
            format!("1 to {n}, the number of factors"),
        ));
    }
    if o.ticks == 0 {
        return Err(Error::invalid("ticks", 0, "at least 1 tick"));
    }
    for s in stages {
        if s.runs == 0 {
            return Err(Error::invalid(s.option, 0, "at least 1 run per cell"));
        }
    }
    let target = match &o.target {
        Some(path) => Target::read(path)?,
        None => Target::published(),
    };
    for s in stages {
        let store = o.out.join(format!("{}.sqlite", s.name));
        let Ok(info) = roost_store::read_sweep_info(&store) else {
            continue;
        };
        let Ok(made) = Plan::from_toml_str(&info.plan_toml) else {
            continue;
        };
        let (runs, ticks) = (made.replicates, made.base.ticks);
        if runs != s.runs {
            return Err(Error::invalid(
                s.option,
                s.runs,
                format!(
                    "{runs}, the runs per cell of the {} stage already in {} (rerun with the same settings to resume, or choose another out folder)",
                    s.name,
                    store.display()
                ),
            ));
        }
        if ticks != o.ticks {
            return Err(Error::invalid(
                "ticks",
                o.ticks,
                format!(
                    "{ticks}, the run length of the {} stage already in {} (rerun with the same settings to resume, or choose another out folder)",
                    s.name,
                    store.display()
                ),
            ));
        }
    }
    Ok(target)
}

/// Runs the calibration (see the module documentation) into `opts.out`.
pub fn calibrate(
    opts: &CalibrateOptions,
    observe: Observer,
    stop: &StopToken,
) -> Result<Calibration> {
    let stages = stages(opts);
    let target = check(opts, &stages)?;
    let mut run = Run {
        opts,
        factors: factors(),
        observe,
        stop,
        files: Vec::new(),
    };
    // Every stage's plan is checked before anything is written, with
    // stand-in configurations: their size and shape do not depend on the
    // results (the largest stage, the screen, with its 32 configurations).
    for (k, s) in stages.iter().enumerate() {
        let configs = if k == 0 {
            screening_design()
        } else {
            vec![profile_levels(false)]
        };
        run.plan(s, &configs)?;
    }
    check_writable(&opts.out)?;
    let stopped = |files| Calibration {
        summary: String::new(),
        best: String::new(),
        files,
        interrupted: true,
    };
    let factors = run.factors.clone();
    let reading = opts.reading;
    let mut report = String::new();
    let _ = writeln!(
        report,
        "Ranked by the {} reading of the published claims (docs/VALIDATION.md §2); both readings scored.\n",
        reading.name()
    );
    let mut csv = String::from(
        "stage,configuration,levels,strict_deviance,strict_loglik,strict_claims_reproduced,strict_claims_decided,drawn_deviance,drawn_loglik,drawn_claims_reproduced,drawn_claims_decided\n",
    );
    let record = |stage: &str, l: &Levels, s: &Scores, csv: &mut String| {
        let _ = write!(
            csv,
            "{stage},{},{}",
            name_of(l),
            l.iter()
                .map(|&c| if c { "1" } else { "0" })
                .collect::<String>(),
        );
        for s in [&s.strict, &s.drawn] {
            let (ok, of) = s.reproduced();
            let _ = write!(csv, ",{:.3},{:.3},{ok},{of}", s.deviance, s.loglik);
        }
        csv.push('\n');
    };
    let scored = |studies: &[Study]| -> Vec<Scores> {
        studies
            .iter()
            .map(|s| Scores {
                strict: score(s, &target, Reading::Strict),
                drawn: score(s, &target, Reading::Drawn),
            })
            .collect()
    };

    // 1. Screening.
    let design = screening_design();
    let Some(screened) = run.stage(&stages[0], &design)? else {
        return Ok(stopped(run.files));
    };
    let all = scored(&screened);
    for (l, s) in design.iter().zip(&all) {
        record("screen", l, s, &mut csv);
    }
    let scores: Vec<&Score> = all.iter().map(|s| s.by(reading)).collect();
    // Effects on the deviance and on each published proportion.
    let mut effects_csv = String::from("statistic,factor,effect,se\n");
    let deviances: Vec<f64> = scores.iter().map(|s| s.deviance).collect();
    let dev_effects = main_effects(&design, &deviances, &vec![0.0; design.len()]);
    let mut statistics: Vec<(String, Vec<Effect>)> = vec![("deviance".into(), dev_effects.clone())];
    for (k, f) in scores[0].fits.iter().enumerate() {
        let p: Vec<f64> = scores
            .iter()
            .map(|s| s.fits[k].ours.estimate().unwrap_or(0.0))
            .collect();
        let var: Vec<f64> = scores
            .iter()
            .map(|s| {
                let (x, n) = (s.fits[k].ours.k as f64, s.fits[k].ours.n.max(1) as f64);
                let q = x / n;
                q * (1.0 - q) / n
            })
            .collect();
        statistics.push((f.id.clone(), main_effects(&design, &p, &var)));
    }
    for (stat, effects) in &statistics {
        for (f, e) in factors.iter().zip(effects) {
            // The deviance is one number per configuration: no standard
            // error (an empty field, not a zero).
            let se = if stat == "deviance" {
                String::new()
            } else {
                format!("{:.5}", e.se)
            };
            let _ = writeln!(effects_csv, "{stat},{},{:.5},{se}", f.name, e.value);
        }
    }
    run.write(&opts.out.join("screen-effects.csv"), &effects_csv)?;
    let names: Vec<&str> = factors.iter().map(|f| f.name).collect();
    let figures = roost_report::figures::effects_figure(
        &statistics,
        &names,
        &opts.out.join("screen-effects"),
    )?;
    run.files.extend(figures);

    let best_screen = (0..design.len())
        .min_by(|&i, &j| scores[i].deviance.total_cmp(&scores[j].deviance))
        .unwrap_or(0);
    let mut ranked: Vec<usize> = (0..factors.len()).collect();
    ranked.sort_by(|&i, &j| {
        dev_effects[j]
            .value
            .abs()
            .total_cmp(&dev_effects[i].value.abs())
    });
    let free: Vec<usize> = ranked.into_iter().take(opts.refine_factors).collect();
    let _ = writeln!(
        report,
        "Screening ({} configurations, {} runs per cell): best deviance {:.1} ({}).\nLargest effects on the deviance: {}.\n",
        design.len(),
        opts.screen_runs,
        scores[best_screen].deviance,
        levels_text(&factors, &design[best_screen]),
        free.iter()
            .map(|&f| format!("{} {:+.1}", factors[f].name, dev_effects[f].value))
            .collect::<Vec<_>>()
            .join(", ")
    );

    // 2. Refinement around the best screened configuration.
    let refine = full_factorial(&design[best_screen], &free);
    let Some(refined) = run.stage(&stages[1], &refine)? else {
        return Ok(stopped(run.files));
    };
    let rall = scored(&refined);
    for (l, s) in refine.iter().zip(&rall) {
        record("refine", l, s, &mut csv);
    }
    let rscores: Vec<&Score> = rall.iter().map(|s| s.by(reading)).collect();
    let mut order: Vec<usize> = (0..refine.len()).collect();
    order.sort_by(|&i, &j| rscores[i].deviance.total_cmp(&rscores[j].deviance));

    // 3. Confirmation: the three best and both profiles.
    let mut confirm: Vec<Levels> = order.iter().take(3).map(|&i| refine[i].clone()).collect();
    for p in [profile_levels(false), profile_levels(true)] {
        if !confirm.contains(&p) {
            confirm.push(p);
        }
    }
    let Some(confirmed) = run.stage(&stages[2], &confirm)? else {
        return Ok(stopped(run.files));
    };
    let call = scored(&confirmed);
    let cscores: Vec<&Score> = call.iter().map(|s| s.by(reading)).collect();
    let _ = writeln!(
        report,
        "Confirmation ({} runs per cell), arena I:",
        opts.confirm_runs
    );
    let _ = writeln!(
        report,
        "{:<18} {:>9} {:>8} {:>9} {:>8}  published counts ({}): ours [Wilson 95 %]",
        "configuration",
        "strict",
        "claims",
        "drawn",
        "claims",
        reading.name()
    );
    for ((l, s), both) in confirm.iter().zip(&cscores).zip(&call) {
        record("confirm", l, both, &mut csv);
        let (ok, of) = both.strict.reproduced();
        let (dok, dof) = both.drawn.reproduced();
        let fits: Vec<String> = s
            .fits
            .iter()
            .filter(|f| {
                !f.id.contains("rho_I=")
                    || f.id.ends_with("rho_I=0.2")
                    || f.id.ends_with("rho_I=0.3")
            })
            .map(|f| {
                let (lo, hi) = f.ours.wilson().unwrap_or((0.0, 0.0));
                format!(
                    "{} {}/{} vs {:.0} % [{:.0}–{:.0}]",
                    f.id,
                    f.count,
                    f.runs,
                    100.0 * f.ours.estimate().unwrap_or(0.0),
                    100.0 * lo,
                    100.0 * hi
                )
            })
            .collect();
        let _ = writeln!(
            report,
            "{:<18} {:>9.1} {:>5}/{:<2} {:>9.1} {:>5}/{:<2}  {}",
            name_of(l),
            both.strict.deviance,
            ok,
            of,
            both.drawn.deviance,
            dok,
            dof,
            fits.join("; ")
        );
        let _ = writeln!(report, "{:<18} {}", "", levels_text(&factors, l));
    }
    let best = (0..confirm.len())
        .min_by(|&i, &j| cscores[i].deviance.total_cmp(&cscores[j].deviance))
        .unwrap_or(0);

    // 4. Held out: arenas II and III.
    let mut held: Vec<Levels> = vec![confirm[best].clone()];
    for p in [profile_levels(false), profile_levels(true)] {
        if !held.contains(&p) {
            held.push(p);
        }
    }
    let Some(checked) = run.stage(&stages[3], &held)? else {
        return Ok(stopped(run.files));
    };
    let _ = writeln!(
        report,
        "\nHeld-out claims (arenas II and III, {} runs per cell):",
        opts.confirm_runs
    );
    for (l, s) in held.iter().zip(&checked) {
        let mut ids = Reading::Strict.claim_ids(&target.claims.held_out);
        ids.extend(Reading::Drawn.claim_ids(&target.claims.held_out));
        let line: Vec<String> = claims_of(s, &ids)
            .iter()
            .map(|c| {
                format!(
                    "{} {}",
                    c.id,
                    match c.verdict {
                        Verdict::Reproduced => "reproduced",
                        Verdict::NotReproduced => "not reproduced",
                        Verdict::NoData => "no data",
                    }
                )
            })
            .collect();
        let _ = writeln!(report, "{:<18} {}", name_of(l), line.join("; "));
    }
    let _ = writeln!(
        report,
        "\nBest configuration: {} ({}).",
        name_of(&confirm[best]),
        levels_text(&factors, &confirm[best])
    );
    run.write(&opts.out.join("configurations.csv"), &csv)?;
    run.write(&opts.out.join("calibration.txt"), &report)?;
    Ok(Calibration {
        summary: report,
        best: name_of(&confirm[best]),
        files: run.files,
        interrupted: false,
    })
}
