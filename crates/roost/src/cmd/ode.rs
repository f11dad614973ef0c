//! `roost ode`: the ODE analysis on the command line. Parses and validates
//! flags, calls `roost-ode`, and formats tables, JSON and figure paths; the
//! mathematics lives in the library.

use std::path::{Path, PathBuf};

use crate::bail;
use crate::error::{Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use roost_ode::bifurcation::{panel, paper_params, Panel};
use roost_ode::equilibria::{check_resolution, equilibria, Equilibrium, Stability};
use roost_ode::foldcurve::{fold_curve, Vary};
use roost_ode::integrate::{integrate, Tolerances};
use roost_ode::model::validate_rho;
use roost_ode::{plot, Model, ModelKind, OdeError, Params, System};
use serde_json::json;

/// The `roost ode` subcommands.
#[derive(Subcommand)]
pub enum OdeCommand {
    /// Bifurcation diagram of Phi_b against rho_I: the paper's six panels by
    /// default, or one panel for the given parameters.
    Bifurcation(BifurcationArgs),
    /// Every equilibrium in the simplex at one rho_I, with eigenvalues.
    Equilibria(EquilibriaArgs),
    /// Time course from an initial condition (CSV and figure).
    Integrate(IntegrateArgs),
    /// Critical rho_I of the saddle-node against gamma, mu or sigma.
    FoldCurve(FoldCurveArgs),
    /// Fit the model's rates to a store's arena I runs, by their time courses
    /// and by their final states, per N and variant; with bootstrap
    /// intervals, fitted curves, the bifurcation diagram at the fitted rates
    /// and the nearest of the paper's six panels.
    ///
    /// Exit status: 0 on success; 2 when the store has no arena I runs, or
    /// no time courses for the time-course route (use --route final-states),
    /// or a flag is bad; 1 when a fit does not converge (see
    /// --max-iterations) or a file cannot be written.
    Fit(FitArgs),
    /// Simulated Phi_b against rho_I (medians, quartiles, bistable cells)
    /// over the branches of the fitted Amé model and of the FSM model
    /// derived from the controller; tables of how well each predicts the
    /// critical rho_I, the consensus share at rho_I = 0 and the time to
    /// consensus.
    ///
    /// Exit status as for `roost ode fit`.
    Compare(CompareArgs),
    /// The master equation of the FSM model (the stochastic model whose
    /// mean-field limit is its ODE), solved exactly by uniformisation, in
    /// arena I, II or III (one chain state per set of counts of the
    /// exchangeable sites). With --store: against every cell of the store
    /// (P of a > 90 % aggregate on black, on white and on either, KS tests
    /// of the final largest aggregate and of the time to 90 %, the
    /// targets); a condition whose chain is over --max-states is listed as
    /// not solved. Without: the forecast of one scenario (--arena,
    /// --profile, --robots, --informed).
    ///
    /// Exit status: 0 on success; 2 for a bad flag, a store without runs
    /// in the arenas, or (without --store) a chain too large for the exact
    /// solver (the message gives its size); 1 when a file cannot be
    /// written.
    Master(MasterArgs),
    /// Where the white state exists: a store swept with the resting start
    /// (plans/existence.toml: the non-informed robots start on white), the
    /// share of runs whose white aggregate lasts and its lifetime per cell,
    /// the simulation's existence bracket, and the FSM ODE's white fold and
    /// the master equation's bracket beside it.
    ///
    /// Exit status: 0 on success; 2 for a bad flag or a store whose runs do
    /// not start resting on white; 1 when a file cannot be written.
    Existence(ExistenceArgs),
}

/// Flags of `roost ode existence`.
#[derive(Args)]
pub struct ExistenceArgs {
    /// Store swept with resting_on = "white".
    #[arg(long, value_name = "FILE")]
    store: PathBuf,
    /// White's pool of free robots in the master equation.
    #[arg(long, value_enum, default_value = "exact")]
    pool: PoolArg,
    /// Times on which the lifetime's distribution is kept.
    #[arg(long, value_name = "K", default_value_t = 200)]
    grid: usize,
    /// Seed of the FSM calibration.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Layout of the FSM model's calibration aggregates.
    #[arg(long, value_enum, default_value = "turnover")]
    packing: PackingArg,
    /// Also the model with rates measured in this many runs per condition.
    #[arg(long, value_name = "RUNS", default_value_t = 0)]
    measure: u32,
    /// Folder for the CSV tables and existence.json.
    #[arg(long, value_name = "DIR", default_value = "roost-out/ode-existence")]
    out: PathBuf,
    /// Print JSON instead of the tables.
    #[arg(long)]
    json: bool,
}

/// Which pool white recruits from in the master equation.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PoolArg {
    /// The share 1 - rho_I of every free robot (the FSM ODE's A6).
    Mixed,
    /// The free non-informed robots, counted apart.
    Exact,
    /// Both.
    Both,
}

/// Flags of `roost ode master`.
#[derive(Args)]
pub struct MasterArgs {
    /// Store whose runs the model is set against.
    #[arg(long, value_name = "FILE")]
    store: Option<PathBuf>,
    /// White's pool of free robots.
    #[arg(long, value_enum, default_value = "both")]
    pool: PoolArg,
    /// Without --store: the profile of the scenario (paper, argos-2018).
    #[arg(long, default_value = "paper")]
    profile: String,
    /// Without --store: swarm size N.
    #[arg(long, value_name = "N", default_value_t = 20)]
    robots: u32,
    /// Without --store: rho_I.
    #[arg(
        long,
        value_name = "RHO",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    informed: f64,
    /// Without --store: length of the forecast in seconds (with --store,
    /// the runs' length).
    #[arg(
        long,
        value_name = "S",
        default_value_t = 10_000.0,
        allow_hyphen_values = true
    )]
    duration: f64,
    /// Times on which the distribution of the time to 90 % is kept.
    #[arg(long, value_name = "K", default_value_t = 200)]
    grid: usize,
    /// Parametric bootstrap samples of each KS test.
    #[arg(long, value_name = "B", default_value_t = 2000)]
    bootstrap: u32,
    /// Seed of the bootstrap and of the FSM calibration.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Layout of the FSM model's calibration aggregates.
    #[arg(long, value_enum, default_value = "turnover")]
    packing: PackingArg,
    /// With --store: also the semi-empirical model, its rates measured in
    /// this many runs per condition (the condition's scenario without
    /// informed robots; 0: the derived model only).
    #[arg(long, value_name = "RUNS", default_value_t = 0)]
    measure: u32,
    /// With --store: the arenas whose runs are compared (default: every
    /// arena the store has). Without: the scenario's arena (default I).
    #[arg(long, value_enum, value_delimiter = ',', value_name = "ARENA")]
    arena: Vec<ArenaArg>,
    /// With --store: a condition whose chain would have more states is
    /// reported as not solved (solve times: docs/ODE.md §13.6).
    #[arg(long, value_name = "STATES", default_value_t = roost_ode::master::MAX_STATES)]
    max_states: usize,
    /// Folder for the CSV tables and master.json (with --store).
    #[arg(long, value_name = "DIR", default_value = "roost-out/ode-master")]
    out: PathBuf,
    /// Print JSON instead of the tables.
    #[arg(long)]
    json: bool,
}

/// Arena flag values.
#[derive(Clone, Copy, ValueEnum)]
pub enum ArenaArg {
    /// Two sites: one black, one white.
    #[value(name = "I")]
    I,
    /// Three sites: one black, two white.
    #[value(name = "II")]
    Ii,
    /// Four sites: two black, two white.
    #[value(name = "III")]
    Iii,
}

impl From<ArenaArg> for roost_core::Experiment {
    fn from(a: ArenaArg) -> Self {
        match a {
            ArenaArg::I => roost_core::Experiment::I,
            ArenaArg::Ii => roost_core::Experiment::II,
            ArenaArg::Iii => roost_core::Experiment::III,
        }
    }
}

/// Model variant flag values.
#[derive(Clone, Copy, ValueEnum)]
pub enum ModelArg {
    /// The paper's model (Phi_b, Phi_w).
    Paper,
    /// Informed and non-informed robots tracked separately.
    TwoPopulation,
}

/// Model and parameter flags shared by the subcommands.
#[derive(Args)]
pub struct ModelArgs {
    /// Model variant.
    #[arg(long, value_enum, default_value = "paper")]
    model: ModelArg,
    /// Joining rate mu, 1/s [default 0.001].
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    mu: Option<f64>,
    /// Leaving rate eps, 1/s [default 0.01].
    #[arg(long, value_name = "E", allow_hyphen_values = true)]
    eps: Option<f64>,
    /// Cohesion gamma [default 1667].
    #[arg(long, value_name = "G", allow_hyphen_values = true)]
    gamma: Option<f64>,
    /// Site capacity sigma = S/N [default 2].
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    sigma: Option<f64>,
}

impl ModelArgs {
    fn kind(&self) -> ModelKind {
        match self.model {
            ModelArg::Paper => ModelKind::Paper,
            ModelArg::TwoPopulation => ModelKind::TwoPopulation,
        }
    }
    fn any_param(&self) -> bool {
        self.mu.is_some() || self.eps.is_some() || self.gamma.is_some() || self.sigma.is_some()
    }
    fn params(&self) -> Params {
        let d = Params::default();
        Params {
            mu: self.mu.unwrap_or(d.mu),
            eps: self.eps.unwrap_or(d.eps),
            gamma: self.gamma.unwrap_or(d.gamma),
            sigma: self.sigma.unwrap_or(d.sigma),
        }
    }
    fn model(&self) -> Result<Model> {
        Model::new(self.kind(), self.params()).map_err(flag)
    }
    /// The model, refused when its equilibria are below what the
    /// equilibrium search resolves (mu/eps too small).
    fn resolvable_model(&self) -> Result<Model> {
        let m = self.model()?;
        check_resolution(&m.params).map_err(flag)?;
        Ok(m)
    }
}

/// Flags of `roost ode bifurcation`.
#[derive(Args)]
pub struct BifurcationArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Lower end of the rho_I window.
    #[arg(
        long,
        value_name = "A",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    rho_min: f64,
    /// Upper end of the rho_I window.
    #[arg(
        long,
        value_name = "B",
        default_value_t = 1.0,
        allow_hyphen_values = true
    )]
    rho_max: f64,
    /// Directory for bifurcation.svg and bifurcation.png.
    #[arg(long, value_name = "DIR", default_value = "roost-out/ode")]
    out: PathBuf,
    /// Print one JSON object with a `panels` array instead of the fold table.
    #[arg(long)]
    json: bool,
}

/// Flags of `roost ode equilibria`.
#[derive(Args)]
pub struct EquilibriaArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Proportion of informed robots, in [0, 1].
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    rho: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// Flags of `roost ode integrate`.
#[derive(Args)]
pub struct IntegrateArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Proportion of informed robots, in [0, 1].
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    rho: f64,
    /// Initial fractions on black and white, e.g. 0.1,0.8.
    #[arg(long, value_name = "PHI_B,PHI_W", allow_hyphen_values = true)]
    from: String,
    /// End time, s.
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    until: f64,
    /// CSV file; the figure goes next to it (.svg, .png).
    #[arg(
        long,
        value_name = "FILE.csv",
        default_value = "roost-out/ode/integrate.csv"
    )]
    out: PathBuf,
}

/// Parameter a fold curve varies.
#[derive(Clone, Copy, ValueEnum)]
pub enum VaryArg {
    /// gamma.
    Gamma,
    /// mu (eps fixed, so mu/eps varies).
    Mu,
    /// sigma.
    Sigma,
}

/// Flags of `roost ode fold-curve`.
#[derive(Args)]
pub struct FoldCurveArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Parameter to vary.
    #[arg(long, value_enum)]
    vary: VaryArg,
    /// First value of the varied parameter.
    #[arg(long, value_name = "X", allow_hyphen_values = true)]
    from: f64,
    /// Last value of the varied parameter.
    #[arg(long, value_name = "Y", allow_hyphen_values = true)]
    to: f64,
    /// Number of parameter values (geometrically spaced).
    #[arg(long, default_value_t = 200)]
    points: usize,
    /// Directory for fold-curve-<vary>.svg and .png.
    #[arg(long, value_name = "DIR", default_value = "roost-out/ode")]
    out: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// Which routes `roost ode fit` takes.
#[derive(Clone, Copy, ValueEnum)]
pub enum RouteArg {
    /// Time courses and final states.
    Both,
    /// Conditional least squares on the sampled time courses.
    TimeCourses,
    /// Final states against the nearest stable equilibrium.
    FinalStates,
}

/// Model fitted by `roost ode fit`.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum FitModelArg {
    /// The paper's extended Amé model (fitted).
    Paper,
    /// Its two-population variant (fitted).
    TwoPopulation,
    /// The model derived from the controller: nothing is fitted; its rates
    /// come from the store's scenario (docs/ODE.md §11).
    Fsm,
}

/// Layout of the FSM model's calibration aggregates.
#[derive(Clone, Copy, ValueEnum)]
pub enum PackingArg {
    /// Deposited by the walk-in rule, with turnover (default).
    Turnover,
    /// Deposited by the walk-in rule, no turnover.
    Deposit,
    /// A packed hexagonal disc.
    Hex,
}

/// Flags shared by `roost ode fit` and `roost ode compare`.
#[derive(Args)]
pub struct FitFlags {
    /// The results store (SQLite) of a sweep that covers arena I.
    #[arg(long, value_name = "FILE.sqlite")]
    store: PathBuf,
    /// Starting values and held values: joining rate mu, 1/s [default 0.001].
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    mu: Option<f64>,
    /// Leaving rate eps, 1/s [default 0.01].
    #[arg(long, value_name = "E", allow_hyphen_values = true)]
    eps: Option<f64>,
    /// Cohesion gamma [default 1667].
    #[arg(long, value_name = "G", allow_hyphen_values = true)]
    gamma: Option<f64>,
    /// Site capacity sigma = S/N [default 2]; held at this value when the
    /// data do not identify it, or with --hold-sigma.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    sigma: Option<f64>,
    /// Prediction horizon of the time-course route, in samples.
    #[arg(long, value_name = "K", default_value_t = 1)]
    horizon: usize,
    /// Hold sigma instead of trying to fit it.
    #[arg(long)]
    hold_sigma: bool,
    /// Bootstrap replicates over runs (0: no intervals).
    #[arg(long, value_name = "B", default_value_t = 400)]
    bootstrap: usize,
    /// Seed of the bootstrap and of the FSM calibration.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Iteration limit of the optimisers; a fit that needs more exits with 1.
    #[arg(long, value_name = "K", default_value_t = 500)]
    max_iterations: usize,
    /// Layout of the FSM model's calibration aggregates.
    #[arg(long, value_enum, default_value = "turnover")]
    packing: PackingArg,
}

impl FitFlags {
    fn settings(&self, kind: ModelKind) -> Result<roost_report::confront::Settings> {
        if !self.store.exists() {
            bail!("--store {}: no such file", self.store.display());
        }
        if self.horizon == 0 {
            bail!("--horizon 0: expected at least 1 sample");
        }
        if self.max_iterations == 0 {
            bail!("--max-iterations 0: expected at least 1");
        }
        let d = Params::default();
        let start = Params {
            mu: self.mu.unwrap_or(d.mu),
            eps: self.eps.unwrap_or(d.eps),
            gamma: self.gamma.unwrap_or(d.gamma),
            sigma: self.sigma.unwrap_or(d.sigma),
        };
        start.validate().map_err(flag)?;
        let set = roost_report::confront::Settings {
            kind,
            start,
            fit_sigma: !self.hold_sigma,
            horizon: self.horizon,
            bootstrap: self.bootstrap,
            seed: self.seed,
            max_iterations: self.max_iterations,
            ..roost_report::confront::Settings::default()
        };
        // Before the store is read: a bound that holds in every fit.
        set.check().map_err(flag)?;
        Ok(set)
    }
    fn fsm_options(&self) -> roost_ode::fsm::Options {
        fsm_options(self.packing, self.seed)
    }
}

/// Flags of `roost ode compare`.
#[derive(Args)]
pub struct CompareArgs {
    #[command(flatten)]
    fit: FitFlags,
    /// Folder for the figures, CSV and tables.
    #[arg(long, value_name = "DIR", default_value = "roost-out/ode-compare")]
    out: PathBuf,
    /// Print the summary as JSON instead of the tables.
    #[arg(long)]
    json: bool,
}

/// Flags of `roost ode fit`.
#[derive(Args)]
pub struct FitArgs {
    #[command(flatten)]
    fit: FitFlags,
    /// Model: the Amé model (paper, two-population) is fitted; fsm derives
    /// its rates from the controller and reports them against the data.
    #[arg(long, value_enum, default_value = "paper")]
    model: FitModelArg,
    /// Routes to take.
    #[arg(long, value_enum, default_value = "both")]
    route: RouteArg,
    /// Folder for the figures, CSV and fits.json.
    #[arg(long, value_name = "DIR", default_value = "roost-out/ode-fit")]
    out: PathBuf,
    /// Print the fits as one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

/// Turns a library error into one that names the command-line flag.
fn flag(e: OdeError) -> crate::error::Error {
    match &e {
        OdeError::Invalid { name, .. } => crate::error::Error::input(format!("--{name}: {e}")),
        _ => e.into(),
    }
}

/// Runs a `roost ode` subcommand.
pub fn main(cmd: OdeCommand) -> Result<()> {
    match cmd {
        OdeCommand::Bifurcation(a) => bifurcation(a),
        OdeCommand::Equilibria(a) => equilibria_cmd(a),
        OdeCommand::Integrate(a) => integrate_cmd(a),
        OdeCommand::FoldCurve(a) => fold_curve_cmd(a),
        OdeCommand::Fit(a) => fit_cmd(a),
        OdeCommand::Compare(a) => compare_cmd(a),
        OdeCommand::Master(a) => master_cmd(a),
        OdeCommand::Existence(a) => existence_cmd(a),
    }
}

fn bifurcation(a: BifurcationArgs) -> Result<()> {
    let kind = a.model.kind();
    let models: Vec<Model> = if a.model.any_param() {
        vec![a.model.resolvable_model()?]
    } else {
        paper_params()
            .into_iter()
            .map(|p| Model::new(kind, p).map_err(flag))
            .collect::<Result<_>>()?
    };
    let panels: Vec<Panel> = models
        .iter()
        .map(|m| panel(m, a.rho_min, a.rho_max).map_err(flag))
        .collect::<Result<_>>()?;
    let (svg, png) = (a.out.join("bifurcation.svg"), a.out.join("bifurcation.png"));
    plot::bifurcation_figure(&panels, &svg, &png).context("drawing the bifurcation figure")?;
    if a.json {
        let v = json!({ "model": kind.name(), "panels": panels });
        out!(
            "{}",
            serde_json::to_string(&v).map_err(crate::error::Error::json)?
        );
        return Ok(());
    }
    out!(
        "saddle-node points, model {} (rho_I in [{}, {}])",
        kind.name(),
        a.rho_min,
        a.rho_max
    );
    out!(
        "{:>8} {:>8} {:>8} {:>6}  folds: rho_I (Phi_b, Phi_w)",
        "mu",
        "eps",
        "gamma",
        "sigma"
    );
    for p in &panels {
        let folds = if p.folds.is_empty() {
            "none".to_string()
        } else {
            p.folds
                .iter()
                .map(|f| format!("{:.9} ({:.4}, {:.4})", f.rho, f.phi_b, f.phi_w))
                .collect::<Vec<_>>()
                .join(", ")
        };
        out!(
            "{:>8} {:>8} {:>8} {:>6}  {folds}",
            p.mu,
            p.eps,
            p.gamma,
            p.sigma
        );
    }
    out!("figure: {} {}", svg.display(), png.display());
    Ok(())
}

fn equilibrium_json(e: &Equilibrium) -> serde_json::Value {
    json!({
        "rho": e.rho, "phi_b": e.phi_b, "phi_w": e.phi_w, "state": e.state,
        "eigenvalues": e.eigenvalues.iter().map(|c| [c.0, c.1]).collect::<Vec<_>>(),
        "stability": e.stability, "residual": e.residual,
    })
}

fn equilibria_cmd(a: EquilibriaArgs) -> Result<()> {
    let m = a.model.resolvable_model()?;
    validate_rho("rho", a.rho).map_err(flag)?;
    let eq = equilibria(&m, a.rho);
    if a.json {
        let v = json!({
            "model": m.kind.name(), "mu": m.params.mu, "eps": m.params.eps,
            "gamma": m.params.gamma, "sigma": m.params.sigma, "rho": a.rho,
            "equilibria": eq.iter().map(equilibrium_json).collect::<Vec<_>>(),
        });
        out!(
            "{}",
            serde_json::to_string(&v).map_err(crate::error::Error::json)?
        );
        return Ok(());
    }
    out!(
        "{} equilibria at rho_I = {} ({} model)",
        eq.len(),
        a.rho,
        m.kind.name()
    );
    out!(
        "{:>12} {:>12}  {:<9} {:>9}  eigenvalues (1/s)",
        "Phi_b",
        "Phi_w",
        "stability",
        "residual"
    );
    for e in &eq {
        let ev: Vec<String> = e
            .eigenvalues
            .iter()
            .map(|c| {
                if c.1 == 0.0 {
                    format!("{:.4e}", c.0)
                } else {
                    format!("{:.4e}{:+.4e}i", c.0, c.1)
                }
            })
            .collect();
        let st = match e.stability {
            Stability::Stable => "stable",
            Stability::Unstable => "unstable",
        };
        out!(
            "{:>12.9} {:>12.9}  {st:<9} {:>9.1e}  {}",
            e.phi_b,
            e.phi_w,
            e.residual,
            ev.join(", ")
        );
    }
    Ok(())
}

/// Parses `PHI_B,PHI_W`.
fn parse_from(s: &str) -> Result<(f64, f64)> {
    let bad = || {
        crate::error::Error::input(format!(
            "--from {s:?}: expected PHI_B,PHI_W, two numbers separated by a comma (e.g. 0.1,0.8)"
        ))
    };
    let (b, w) = s.split_once(',').ok_or_else(bad)?;
    let b: f64 = b.trim().parse().map_err(|_| bad())?;
    let w: f64 = w.trim().parse().map_err(|_| bad())?;
    Ok((b, w))
}

fn integrate_cmd(a: IntegrateArgs) -> Result<()> {
    let m = a.model.model()?;
    validate_rho("rho", a.rho).map_err(flag)?;
    let (b, w) = parse_from(&a.from)?;
    let u0 = m.state_from_phi(b, w, a.rho).map_err(flag)?;
    let tr = integrate(&m, &u0, a.rho, a.until, &Tolerances::default()).map_err(flag)?;
    let n = m.dim();
    let mut csv = String::from(match m.kind {
        ModelKind::Paper => "t,phi_b,phi_w\n",
        ModelKind::TwoPopulation => "t,phi_b,phi_w,b_i,b_u,w_u\n",
    });
    for (t, u) in tr.t.iter().zip(&tr.u) {
        let (pb, pw) = m.phi(u);
        csv.push_str(&format!("{t},{pb},{pw}"));
        if n == 3 {
            csv.push_str(&format!(",{},{},{}", u[0], u[1], u[2]));
        }
        csv.push('\n');
    }
    // Every output checked before any is written.
    let (svg, png) = (with_ext(&a.out, "svg"), with_ext(&a.out, "png"));
    for p in [&a.out, &svg, &png] {
        roost_io::check_file(p).context("--out")?;
    }
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    roost_io::write(&a.out, csv).context("--out")?;
    plot::trajectory_figure(&m, a.rho, &tr, &svg, &png).context("drawing the time course")?;
    let last = tr.u.last().copied().unwrap_or(u0);
    let (pb, pw) = m.phi(&last);
    out!(
        "t = {} s after {} steps: Phi_b = {pb:.9}, Phi_w = {pw:.9}",
        a.until,
        tr.t.len() - 1
    );
    let eq = equilibria(&m, a.rho);
    if let Some(e) = eq.iter().min_by(|x, y| {
        let d = |e: &Equilibrium| (e.phi_b - pb).abs() + (e.phi_w - pw).abs();
        d(x).total_cmp(&d(y))
    }) {
        let st = match e.stability {
            Stability::Stable => "stable",
            Stability::Unstable => "unstable",
        };
        out!(
            "nearest equilibrium: Phi_b = {:.9}, Phi_w = {:.9} ({st}), distance {:.1e}",
            e.phi_b,
            e.phi_w,
            (e.phi_b - pb).abs() + (e.phi_w - pw).abs()
        );
    }
    out!(
        "wrote {} {} {}",
        a.out.display(),
        svg.display(),
        png.display()
    );
    Ok(())
}

fn with_ext(p: &Path, ext: &str) -> PathBuf {
    p.with_extension(ext)
}

fn fold_curve_cmd(a: FoldCurveArgs) -> Result<()> {
    let vary = match a.vary {
        VaryArg::Gamma => Vary::Gamma,
        VaryArg::Mu => Vary::Mu,
        VaryArg::Sigma => Vary::Sigma,
    };
    // The varied parameter's base value is replaced along the curve; the
    // others come from the flags or their defaults.
    a.model.params().validate().map_err(flag)?;
    if let Vary::Mu = vary {
        // The varied mu runs from --from to --to.
        for (name, v) in [("from", a.from), ("to", a.to)] {
            let p = Params {
                mu: v,
                ..a.model.params()
            };
            if v.is_finite() && v > 0.0 {
                check_resolution(&p)
                    .map_err(|e| crate::error::Error::input(format!("--{name}: {e}")))?;
            }
        }
    } else {
        check_resolution(&a.model.params()).map_err(flag)?;
    }
    let fc = fold_curve(
        a.model.kind(),
        a.model.params(),
        vary,
        a.from,
        a.to,
        a.points,
    )
    .map_err(flag)?;
    let stem = format!("fold-curve-{}", vary.name());
    let (svg, png) = (
        a.out.join(format!("{stem}.svg")),
        a.out.join(format!("{stem}.png")),
    );
    plot::fold_curve_figure(&fc, &svg, &png).context("drawing the fold curve")?;
    if a.json {
        out!(
            "{}",
            serde_json::to_string(&fc).map_err(crate::error::Error::json)?
        );
        return Ok(());
    }
    out!(
        "critical rho_I against {} ({} model), {} piece(s)",
        vary.name(),
        fc.model,
        fc.curves.len()
    );
    out!(
        "{:>14} {:>14} {:>12} {:>9} {:>9}",
        vary.name(),
        "mu/eps",
        "rho_I",
        "Phi_b",
        "Phi_w"
    );
    for c in &fc.curves {
        // Every tenth point keeps the table readable; --json has them all.
        for (i, p) in c.iter().enumerate() {
            if i % 10 == 0 || i + 1 == c.len() {
                out!(
                    "{:>14.6} {:>14.6} {:>12.9} {:>9.4} {:>9.4}",
                    p.value,
                    p.mu_over_eps,
                    p.rho,
                    p.phi_b,
                    p.phi_w
                );
            }
        }
        out!();
    }
    out!("figure: {} {}", svg.display(), png.display());
    Ok(())
}

fn fit_cmd(a: FitArgs) -> Result<()> {
    use roost_report::confront::{self, Routes};
    let kind = match a.model {
        FitModelArg::TwoPopulation => ModelKind::TwoPopulation,
        _ => ModelKind::Paper,
    };
    let set = a.fit.settings(kind)?;
    roost_pipeline::check_writable(&a.out)?;
    let routes = match a.route {
        RouteArg::Both => Routes::Both,
        RouteArg::TimeCourses => Routes::TimeCourses,
        RouteArg::FinalStates => Routes::FinalStates,
    };
    let t0 = std::time::Instant::now();
    let courses = a.model == FitModelArg::Fsm || routes != Routes::FinalStates;
    let conds = confront::load_conditions(&a.fit.store, courses)
        .with_context(|| format!("--store {}", a.fit.store.display()))?;
    let mut files = Vec::new();
    if a.model == FitModelArg::Fsm {
        let models = confront::fsm_models(&conds, &a.fit.fsm_options())?;
        let mut panels = Vec::new();
        let mut derivations = Vec::new();
        let mut with: Vec<(usize, roost_ode::fsm::FsmModel, String)> = Vec::new();
        for (i, (c, m)) in conds.iter().zip(&models).enumerate() {
            let Some(m) = m else {
                note!(
                    "warning: {}: the store has no scenario for this condition; no FSM model",
                    c.label()
                );
                continue;
            };
            panels.push(confront::fsm_panel(c, m)?);
            derivations.push(json!({"condition": c.label(), "derivation": m.derivation}));
            with.push((i, m.clone(), "the FSM model".into()));
        }
        for f in confront::course_figures(&a.out, "fsm-courses", &conds, &with)? {
            files.extend([f.svg, f.png]);
            files.extend(f.csv);
        }
        let f = confront::diagrams_figure(&a.out, "fsm-bifurcation", &panels)?;
        files.extend([f.svg, f.png]);
        let json_text = serde_json::to_string_pretty(
            &json!({ "model": "fsm", "conditions": derivations, "panels": panels }),
        )
        .map_err(crate::error::Error::json)?;
        let path = a.out.join("fsm.json");
        roost_io::write(&path, &json_text)?;
        files.push(path);
        if a.json {
            out!("{json_text}");
        } else {
            let conf = confront::confront(
                &conds,
                &vec![
                    confront::ConditionFit {
                        courses: None,
                        finals: None
                    };
                    conds.len()
                ],
                &models,
                kind,
            )?;
            out!("{}", confront::fsm_table(&conds, &conf).to_text());
            out!("{}", confront::summary_table(&conds, &conf).to_text());
        }
    } else {
        let fits = confront::fit_conditions(&conds, routes, &set)?;
        let table = confront::fit_table(&conds, &fits);
        let path = a.out.join("fits.csv");
        roost_io::write(&path, table.to_csv())?;
        files.push(path);
        let mut panels = Vec::new();
        let mut models = Vec::new();
        let mut records = Vec::new();
        for (i, (c, f)) in conds.iter().zip(&fits).enumerate() {
            for r in f.routes() {
                let mut p = r.panel.clone();
                p.label = Some(format!(
                    "{}, {}: mu = {}, gamma = {}",
                    c.label(),
                    r.fit.route.name(),
                    confront::sig(r.fit.params.mu),
                    confront::sig(r.fit.params.gamma)
                ));
                panels.push(p);
                records.push(json!({
                    "condition": c.label(), "variant": c.variant, "profile": c.profile, "robots": c.robots,
                    "fit": r.fit, "folds": r.panel.folds,
                    "distances": r.distances,
                    "nearest_log": roost_ode::bifurcation::PAPER_PANELS[r.nearest_log],
                    "nearest_diagram": roost_ode::bifurcation::PAPER_PANELS[r.nearest_diagram],
                }));
            }
            if let Some(r) = f.courses.as_ref().or(f.finals.as_ref()) {
                if let Ok(m) = Model::new(kind, r.fit.params) {
                    models.push((
                        i,
                        m,
                        format!(
                            "the Amé model fitted by its {}",
                            r.fit.route.name().replace('-', " ")
                        ),
                    ));
                }
            }
        }
        for f in confront::course_figures(&a.out, "fit-courses", &conds, &models)? {
            files.extend([f.svg, f.png]);
            files.extend(f.csv);
        }
        let f = confront::diagrams_figure(&a.out, "fit-bifurcation", &panels)?;
        files.extend([f.svg, f.png]);
        let json_text =
            serde_json::to_string_pretty(&json!({ "model": kind.name(), "fits": records }))
                .map_err(crate::error::Error::json)?;
        let path = a.out.join("fits.json");
        roost_io::write(&path, &json_text)?;
        files.push(path);
        if a.json {
            out!("{json_text}");
        } else {
            out!("{}", table.to_text());
        }
    }
    note!(
        "roost ode fit: {} conditions in {:.1} s; wrote {} files in {}",
        conds.len(),
        t0.elapsed().as_secs_f64(),
        files.len(),
        a.out.display()
    );
    Ok(())
}

fn compare_cmd(a: CompareArgs) -> Result<()> {
    use roost_report::confront::{self, Routes};
    let set = a.fit.settings(ModelKind::Paper)?;
    roost_pipeline::check_writable(&a.out)?;
    let t0 = std::time::Instant::now();
    let conds = confront::load_conditions(&a.fit.store, true)
        .with_context(|| format!("--store {}", a.fit.store.display()))?;
    let fits = confront::fit_conditions(&conds, Routes::Both, &set)?;
    let models = confront::fsm_models(&conds, &a.fit.fsm_options())?;
    let conf = confront::confront(&conds, &fits, &models, ModelKind::Paper)?;
    let sec = confront::compare_outputs(&a.out, &conds, &fits, &conf)?;
    let mut n = 0;
    for t in &sec.tables {
        let path = a.out.join(format!(
            "{}.csv",
            roost_report::file_tag(&t.title.to_lowercase())
        ));
        roost_io::write(&path, t.to_csv())?;
        n += 1;
    }
    if a.json {
        let rows: Vec<serde_json::Value> = conds
            .iter()
            .zip(&conf)
            .flat_map(|(c, k)| {
                k.predictions.iter().map(move |p| {
                    let e = confront::errors(&k.stats, p);
                    json!({
                        "condition": c.label(), "model": p.name,
                        "critical": p.critical, "critical_bracket": confront::critical_bracket(&k.stats),
                        "critical_error": e.critical, "critical_in_bracket": e.critical_in_bracket,
                        "consensus0": p.consensus0, "consensus0_sim": k.stats.first().map(|s| s.largest),
                        "consensus0_error": e.consensus0,
                        "t90_log10_error": e.t90_log10, "t90_mismatch": e.t90_mismatch,
                        "bistability_mismatch": e.bistability_mismatch,
                        "bistable_sim": k.stats.iter().map(|s| s.bistable()).collect::<Vec<_>>(),
                        "bistable_model": p.bistable,
                    })
                })
            })
            .collect();
        out!(
            "{}",
            serde_json::to_string(&json!({ "comparisons": rows }))
                .map_err(crate::error::Error::json)?
        );
    } else {
        for t in &sec.tables[..3] {
            out!("{}", t.to_text());
        }
    }
    note!(
        "roost ode compare: {} conditions in {:.1} s; {} figures and {} tables in {}",
        conds.len(),
        t0.elapsed().as_secs_f64(),
        sec.figures.len(),
        n,
        a.out.display()
    );
    Ok(())
}

/// The FSM derivation's options from the flags.
fn fsm_options(packing: PackingArg, seed: u64) -> roost_ode::fsm::Options {
    roost_ode::fsm::Options {
        packing: match packing {
            PackingArg::Turnover => roost_ode::fsm::Packing::Turnover,
            PackingArg::Deposit => roost_ode::fsm::Packing::Deposit,
            PackingArg::Hex => roost_ode::fsm::Packing::Hex,
        },
        seed,
        ..roost_ode::fsm::Options::default()
    }
}

/// Writes an analysis's tables as CSV and its JSON into `dir`, then prints
/// the JSON, or the tables after `preface`.
fn emit(
    dir: &Path,
    tables: &[(&str, &roost_report::Table)],
    (json_name, body): (&str, &str),
    as_json: bool,
    preface: Option<String>,
) -> Result<()> {
    for (name, t) in tables {
        roost_io::write(&dir.join(name), t.to_csv())?;
    }
    roost_io::write(&dir.join(json_name), body)?;
    if as_json {
        out!("{body}");
    } else {
        if let Some(p) = preface {
            out!("{p}\n");
        }
        for (_, t) in tables {
            out!("{}", t.to_text());
        }
    }
    Ok(())
}

fn pools_of(p: PoolArg) -> Vec<roost_ode::master::Pool> {
    use roost_ode::master::Pool;
    match p {
        PoolArg::Mixed => vec![Pool::Mixed],
        PoolArg::Exact => vec![Pool::Exact],
        PoolArg::Both => Pool::ALL.to_vec(),
    }
}

fn existence_cmd(a: ExistenceArgs) -> Result<()> {
    use roost_report::existence;
    roost_ode::master::check_horizon(1.0, a.grid).map_err(flag)?;
    if !a.store.exists() {
        bail!("--store {}: no such file", a.store.display());
    }
    roost_pipeline::check_writable(&a.out)?;
    let t0 = std::time::Instant::now();
    let set = roost_report::stochastic::Settings {
        pools: pools_of(a.pool),
        grid: a.grid,
        fsm: fsm_options(a.packing, a.seed),
        measure_runs: a.measure,
        ..roost_report::stochastic::Settings::default()
    };
    let conds = existence::existence(&a.store, &set)
        .with_context(|| format!("--store {}", a.store.display()))?;
    let body = serde_json::to_string(&json!({ "conditions": conds }))
        .map_err(crate::error::Error::json)?;
    emit(
        &a.out,
        &[
            ("existence-brackets.csv", &existence::brackets_table(&conds)),
            ("existence-cells.csv", &existence::cells_table(&conds)),
        ],
        ("existence.json", &body),
        a.json,
        None,
    )?;
    note!(
        "roost ode existence: {} conditions in {:.1} s; existence-brackets.csv, existence-cells.csv and existence.json in {}",
        conds.len(),
        t0.elapsed().as_secs_f64(),
        a.out.display()
    );
    Ok(())
}

fn master_cmd(a: MasterArgs) -> Result<()> {
    use roost_report::stochastic;
    roost_ode::master::check_horizon(1.0, a.grid).map_err(flag)?;
    let pools = pools_of(a.pool);
    let fsm = fsm_options(a.packing, a.seed);
    let t0 = std::time::Instant::now();
    let arenas: Vec<roost_core::Experiment> = a.arena.iter().map(|&x| x.into()).collect();
    let Some(store) = &a.store else {
        let arena = match arenas[..] {
            [] => roost_core::Experiment::I,
            [one] => one,
            _ => bail!("--arena: one arena without --store, got {}", arenas.len()),
        };
        let Some(profile) = roost_core::Profile::from_name(&a.profile) else {
            bail!(
                "--profile {}: expected one of {}",
                a.profile,
                roost_core::Profile::ALL.map(|p| p.name()).join(", ")
            );
        };
        let v = stochastic::forecast_scenario(
            arena, profile, a.robots, a.informed, a.duration, a.grid, &pools, &fsm,
        )
        .map_err(flag)?;
        if a.json {
            out!(
                "{}",
                serde_json::to_string(&v).map_err(crate::error::Error::json)?
            );
        } else {
            let num = |x: &serde_json::Value| x.as_f64().unwrap_or(f64::NAN);
            let sc = &v["scenario"];
            out!(
                "Master equation of the FSM model: arena {}, {}, N = {}, rho_I = {} ({} informed), {} s from an empty arena",
                arena.roman(), profile.name(), a.robots, a.informed, sc["informed_count"], a.duration
            );
            out!(
                "{:>6} {:>7} {:>9} {:>9} {:>9} {:>9} {:>22}",
                "pool",
                "states",
                "P(black)",
                "P(white)",
                "mean phi_b",
                "phi_w",
                "t90 quartiles (s)"
            );
            for r in v["forecasts"].as_array().into_iter().flatten() {
                let q = |i: usize| {
                    r["t90_quartiles"][i]
                        .as_f64()
                        .map_or("never".into(), |t| format!("{t:.0}"))
                };
                out!(
                    "{:>6} {:>7} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>22}",
                    r["pool"].as_str().unwrap_or(""),
                    r["states"],
                    num(&r["p_black"]),
                    num(&r["p_white"]),
                    num(&r["mean_phi"][0]),
                    num(&r["mean_phi"][1]),
                    format!("{}, {}, {}", q(0), q(1), q(2))
                );
            }
        }
        note!(
            "roost ode master: solved in {:.2} s",
            t0.elapsed().as_secs_f64()
        );
        return Ok(());
    };
    if !store.exists() {
        bail!("--store {}: no such file", store.display());
    }
    roost_pipeline::check_writable(&a.out)?;
    let set = stochastic::Settings {
        pools,
        grid: a.grid,
        draws: a.bootstrap,
        seed: a.seed,
        fsm,
        measure_runs: a.measure,
        arenas: if arenas.is_empty() {
            roost_core::Experiment::ALL.to_vec()
        } else {
            arenas
        },
        max_states: a.max_states,
    };
    let solved = stochastic::master_against_store(store, &set)
        .with_context(|| format!("--store {}", store.display()))?;
    let body = serde_json::to_string(&json!({ "conditions": solved }))
        .map_err(crate::error::Error::json)?;
    emit(
        &a.out,
        &[
            ("master-targets.csv", &stochastic::targets_table(&solved)),
            ("master-cells.csv", &stochastic::cells_table(&solved)),
        ],
        ("master.json", &body),
        a.json,
        Some(stochastic::legend()),
    )?;
    note!(
        "roost ode master: {} conditions in {:.1} s; master-cells.csv, master-targets.csv and master.json in {}",
        solved.len(),
        t0.elapsed().as_secs_f64(),
        a.out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_parses_two_numbers_and_names_the_flag_otherwise() {
        assert_eq!(parse_from("0.1,0.8").unwrap(), (0.1, 0.8));
        for bad in ["0.5", "a,b", "0.1,", ""] {
            let e = parse_from(bad).unwrap_err().to_string();
            assert!(e.contains("--from"), "{e}");
        }
    }
}
