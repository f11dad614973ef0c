//! A store's report: the study's figures, tables and validation, and the
//! page of the ODE models against the simulation when the store covers
//! arena I.

use std::path::{Path, PathBuf};
use std::time::Instant;

use roost_core::Experiment;
use roost_ode::fit::MAX_BOOTSTRAP;
use roost_report::confront::ConfrontSection;
use roost_report::{build_report, OdeSection, ReportError, ReportOptions, ReportSummary};
use roost_store::StoreError;

use crate::{check_writable, Doing, Error, Event, Observer, Result};

/// What report to build.
#[derive(Clone, Debug)]
pub struct ReportRequest {
    /// The results store.
    pub store: PathBuf,
    /// Folder for index.html, figures/ and data/.
    pub out: PathBuf,
    /// Arena of the time-course figure.
    pub time_course_arena: Experiment,
    /// Swarm size of the time-course figure.
    pub time_course_robots: u32,
    /// Add the page of the ODE models against the simulation (fits, FSM
    /// model, confrontation) when the store covers arena I.
    pub ode_page: bool,
    /// Bootstrap replicates of the ODE page's fits (at most
    /// [`MAX_BOOTSTRAP`]).
    pub ode_bootstrap: usize,
    /// The command that builds this report (printed in it).
    pub command: String,
}

impl Default for ReportRequest {
    fn default() -> Self {
        ReportRequest {
            store: PathBuf::from("roost-out/roost.sqlite"),
            out: PathBuf::from("roost-out/report"),
            time_course_arena: Experiment::I,
            time_course_robots: 100,
            ode_page: true,
            ode_bootstrap: 200,
            command: String::new(),
        }
    }
}

/// Builds the report that `req` asks for. A store a sweep is still writing
/// works: its missing cells are listed (and sent as a warning), never
/// invented.
pub fn report(req: &ReportRequest, observe: Observer) -> Result<ReportSummary> {
    report_with(req, None, observe)
}

/// [`report`], with the ODE bifurcation diagrams of `roost paper`.
pub(crate) fn report_with(
    req: &ReportRequest,
    diagrams: Option<OdeSection>,
    observe: Observer,
) -> Result<ReportSummary> {
    if req.ode_bootstrap > MAX_BOOTSTRAP {
        return Err(Error::invalid(
            "ode_bootstrap",
            req.ode_bootstrap,
            format!("at most {MAX_BOOTSTRAP} replicates"),
        ));
    }
    if !req.store.exists() {
        return Err(StoreError::Missing {
            path: req.store.display().to_string(),
        }
        .into());
    }
    check_writable(&req.out)?;
    let confront = if req.ode_page {
        ode_page(&req.store, &req.out, req.ode_bootstrap, observe)?
    } else {
        None
    };
    let opts = ReportOptions {
        time_course_arena: req.time_course_arena,
        time_course_robots: req.time_course_robots,
        command: req.command.clone(),
        ode: diagrams,
        confront,
        ..ReportOptions::default()
    };
    let study = roost_report::load(
        &req.store,
        opts.time_course_arena,
        opts.time_course_robots,
        &opts.time_course_rhos,
    )?;
    let summary = build_report(&study, &req.out, &opts)
        .doing(|| format!("building the report in {}", req.out.display()))?;
    if study.runs.is_empty() {
        observe(&Event::Warning(
            "the store holds no finished runs; the report is empty",
        ));
    }
    if !summary.missing_cells.is_empty() {
        let runs: u32 = summary.missing_cells.iter().map(|m| m.2 - m.1).sum();
        observe(&Event::Warning(&format!(
            "{} planned cells are incomplete ({runs} runs missing); the report lists them",
            summary.missing_cells.len()
        )));
    }
    Ok(summary)
}

/// The ODE page (docs/ODE.md §10-§12) of the store at `store`, drawn into
/// `out/ode-compare`; `None` when the store has no arena I runs. A fit
/// that does not converge leaves the page out with a warning instead of
/// failing the report.
fn ode_page(
    store: &Path,
    out: &Path,
    bootstrap: usize,
    observe: Observer,
) -> Result<Option<ConfrontSection>> {
    let t = Instant::now();
    let set = roost_report::confront::Settings {
        bootstrap,
        ..roost_report::confront::Settings::default()
    };
    match roost_report::confront::report_section(
        store,
        &out.join("ode-compare"),
        &set,
        &roost_ode::fsm::Options::default(),
    ) {
        Ok(Some(sec)) => {
            observe(&Event::Line(&format!(
                "ode: fits, FSM model and confrontation in {:.1} s",
                t.elapsed().as_secs_f64()
            )));
            Ok(Some(sec))
        }
        Ok(None) => Ok(None),
        Err(ReportError::Ode { context, cause }) => {
            observe(&Event::Warning(&format!(
                "{context}: {cause}; the report has no ODE page"
            )));
            Ok(None)
        }
        Err(e) => Err(e.into()),
    }
}
