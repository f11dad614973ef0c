//! A study in one call: the sweep (resumable), then the report. `paper`
//! is the study of the paper's preset grid, with the ODE bifurcation
//! diagrams of docs/MODEL.md §7 in its report.

use std::path::{Path, PathBuf};
use std::time::Instant;

use roost_core::Profile;
use roost_input::plan::Plan;
use roost_ode::bifurcation::{panel, paper_params, Panel};
use roost_ode::{plot, Model, ModelKind};
use roost_report::{OdeSection, ReportSummary, Table};
use roost_sweep::{StopToken, SweepSummary};

use crate::report::report_with;
use crate::{
    check_writable, sweep, Doing, Error, Event, Observer, ReportRequest, Result, SweepRequest,
};

/// A plan's study.
#[derive(Clone, Debug)]
pub struct StudyOptions {
    /// The plan.
    pub plan: Plan,
    /// Output folder: roost.sqlite and report/.
    pub out: PathBuf,
    /// Worker threads for the sweep; 0 = all cores.
    pub jobs: usize,
    /// Skip the sweep: only rebuild the report from what the store holds.
    pub report_only: bool,
    /// The command, kept in the store and printed in the report.
    pub command: String,
}

/// The paper's study: its preset grid (docs/MODEL.md §6).
#[derive(Clone, Debug)]
pub struct PaperOptions {
    /// The quick grid: 20 runs per cell (1,980 runs) instead of 200.
    pub quick: bool,
    /// Parameter profile.
    pub profile: Profile,
    /// Output folder: roost.sqlite, ode/, report/.
    pub out: PathBuf,
    /// Worker threads for the sweep; 0 = all cores.
    pub jobs: usize,
    /// Skip the sweep: only rebuild the ODE diagrams and the report.
    pub report_only: bool,
    /// Bootstrap replicates of the ODE page's fits.
    pub ode_bootstrap: usize,
    /// Runs per cell instead of the grid's (a trial of the pipeline; the
    /// runs are the first replicates of the full study).
    pub runs_per_cell: Option<u32>,
    /// Run length instead of 100,000 ticks (a trial of the pipeline).
    pub ticks: Option<u64>,
    /// The command, kept in the store and printed in the report.
    pub command: String,
}

impl Default for PaperOptions {
    fn default() -> Self {
        PaperOptions {
            quick: false,
            profile: Profile::Paper,
            out: PathBuf::from("roost-out"),
            jobs: 0,
            report_only: false,
            ode_bootstrap: 200,
            runs_per_cell: None,
            ticks: None,
            command: String::new(),
        }
    }
}

/// What a study did.
#[derive(Clone, Debug)]
pub struct StudyOutcome {
    /// The store.
    pub store: PathBuf,
    /// The sweep (`None` with `report_only`).
    pub sweep: Option<SweepSummary>,
    /// The report (`None` when the sweep was interrupted: rerunning the
    /// same call resumes it).
    pub report: Option<ReportSummary>,
    /// Wall time of the whole call, s.
    pub seconds: f64,
}

impl StudyOutcome {
    /// Stopped by the stop token before the report.
    pub fn interrupted(&self) -> bool {
        self.sweep.as_ref().is_some_and(|s| s.interrupted)
    }
}

/// Runs a plan's study into `opts.out`: the sweep into `roost.sqlite`
/// (resuming what is there), then the report in `report/`.
pub fn study(opts: &StudyOptions, observe: Observer, stop: &StopToken) -> Result<StudyOutcome> {
    let name = opts.plan.name.clone().unwrap_or_else(|| "plan".into());
    let what = format!("{name}, {} cells", opts.plan.cells().len());
    let request = ReportRequest {
        out: opts.out.join("report"),
        ode_page: false,
        command: opts.command.clone(),
        ..ReportRequest::default()
    };
    run_study(
        &opts.plan,
        &what,
        &opts.out,
        opts.jobs,
        opts.report_only,
        request,
        None,
        observe,
        stop,
    )
}

/// Runs the paper's study into `opts.out`: the sweep of the preset grid,
/// the ODE bifurcation diagrams in `ode/`, and the report (with the page of
/// the ODE models against the runs) in `report/`.
pub fn paper(opts: &PaperOptions, observe: Observer, stop: &StopToken) -> Result<StudyOutcome> {
    let name = if opts.quick { "quick" } else { "paper" };
    let mut plan = Plan::preset(name, opts.profile)?;
    if opts.runs_per_cell.is_some() || opts.ticks.is_some() {
        plan = plan.trial(opts.runs_per_cell, opts.ticks)?;
    }
    let what = format!("{name} study, profile {}", opts.profile.name());
    let request = ReportRequest {
        out: opts.out.join("report"),
        ode_bootstrap: opts.ode_bootstrap,
        command: opts.command.clone(),
        ..ReportRequest::default()
    };
    let diagrams = || diagrams(&opts.out.join("ode"), observe);
    run_study(
        &plan,
        &what,
        &opts.out,
        opts.jobs,
        opts.report_only,
        request,
        Some(&diagrams),
        observe,
        stop,
    )
}

#[allow(clippy::too_many_arguments)]
fn run_study(
    plan: &Plan,
    what: &str,
    out: &Path,
    jobs: usize,
    report_only: bool,
    mut request: ReportRequest,
    diagrams: Option<&dyn Fn() -> Result<OdeSection>>,
    observe: Observer,
    stop: &StopToken,
) -> Result<StudyOutcome> {
    let started = Instant::now();
    // Every limit before any file is written.
    crate::limits::check_threads("jobs", jobs)?;
    if request.ode_bootstrap > roost_ode::fit::MAX_BOOTSTRAP {
        return Err(Error::invalid(
            "ode_bootstrap",
            request.ode_bootstrap,
            format!("at most {} replicates", roost_ode::fit::MAX_BOOTSTRAP),
        ));
    }
    check_writable(out)?;
    let store = out.join("roost.sqlite");
    request.store = store.clone();
    let mut outcome = StudyOutcome {
        store: store.clone(),
        sweep: None,
        report: None,
        seconds: 0.0,
    };
    if !report_only {
        observe(&Event::Line(&format!(
            "sweep: {} runs ({what}) into {}",
            plan.total_runs(),
            store.display()
        )));
        let req = SweepRequest {
            jobs,
            shard: None,
            command: request.command.clone(),
        };
        let s = sweep(plan, &store, &req, observe, stop)?;
        observe(&Event::Line(&format!(
            "sweep: {} runs done now, {} already present, {:.1} s",
            s.done_now, s.already_present, s.wall_seconds,
        )));
        let interrupted = s.interrupted;
        outcome.sweep = Some(s);
        if interrupted {
            outcome.seconds = started.elapsed().as_secs_f64();
            return Ok(outcome);
        }
    }
    let section = diagrams.map(|d| d()).transpose()?;
    outcome.report = Some(report_with(&request, section, observe)?);
    outcome.seconds = started.elapsed().as_secs_f64();
    Ok(outcome)
}

/// The ODE panels of the paper, their figure in `dir`, and the fold table.
fn diagrams(dir: &Path, observe: Observer) -> Result<OdeSection> {
    let t = Instant::now();
    let panels: Vec<Panel> = paper_params()
        .into_iter()
        .map(|p| {
            let m = Model::new(ModelKind::Paper, p)?;
            panel(&m, 0.0, 1.0)
        })
        .collect::<Result<_, _>>()
        .doing(|| "computing the bifurcation diagrams".into())?;
    roost_io::check_folder(dir)?;
    std::fs::create_dir_all(dir)
        .map_err(Error::Os)
        .doing(|| format!("creating {}", dir.display()))?;
    let (svg, png) = (dir.join("bifurcation.svg"), dir.join("bifurcation.png"));
    plot::bifurcation_figure(&panels, &svg, &png)
        .doing(|| "drawing the bifurcation figure".into())?;
    let folds = Table {
        title: "ODE model: saddle-node (fold) points of Φ_b against ρ_I".into(),
        columns: [
            "mu (1/s)",
            "eps (1/s)",
            "gamma",
            "sigma",
            "folds: rho_I (Phi_b, Phi_w)",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows: panels
            .iter()
            .map(|p| {
                let f = if p.folds.is_empty() {
                    "none".to_string()
                } else {
                    p.folds
                        .iter()
                        .map(|f| format!("{:.4} ({:.4}, {:.4})", f.rho, f.phi_b, f.phi_w))
                        .collect::<Vec<_>>()
                        .join("; ")
                };
                vec![
                    p.mu.to_string(),
                    p.eps.to_string(),
                    p.gamma.to_string(),
                    p.sigma.to_string(),
                    f,
                ]
            })
            .collect(),
    };
    observe(&Event::Line(&format!(
        "ode: six bifurcation panels in {:.1} s",
        t.elapsed().as_secs_f64()
    )));
    Ok(OdeSection { svg, png, folds })
}
