//! Running a plan: the missing runs of the chosen shard go to a rayon pool;
//! each finished run travels over a channel to a single writer thread that
//! commits it to the store in its own transaction. Results never depend on
//! the number of threads, the shard split or interruptions, because a run
//! is a pure function of (scenario, seed) and its seed of its identity.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use rayon::prelude::*;
use roost_core::{RunResult, ScenarioError};

use roost_input::plan::{CellSpec, Plan, RunSpec};
use roost_store::{CellRow, KindStat, RunRow, Store, StoreError, SweepInfo};

/// A request to stop a sweep: the runs in flight finish and are stored,
/// no new run starts. Cloning shares the request (hand a clone to a signal
/// handler, another thread, or Python's KeyboardInterrupt).
#[derive(Clone, Debug, Default)]
pub struct StopToken(Arc<AtomicBool>);

impl StopToken {
    /// A token nobody has triggered.
    pub fn new() -> StopToken {
        StopToken::default()
    }

    /// Asks the sweeps watching this token to stop.
    pub fn stop(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Whether a stop was asked for.
    pub fn is_stopped(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}

/// Where a sweep stands, as its progress callback sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Runs of this shard (the whole plan without a shard).
    pub total: u64,
    /// Runs found in the store at the start.
    pub done_before: u64,
    /// Runs stored since the start.
    pub done_now: u64,
    /// Robot-ticks simulated since the start.
    pub robot_ticks: u64,
    /// Wall time since the start.
    pub elapsed: Duration,
    /// The sweep is over (done, stopped or failed).
    pub finished: bool,
}

/// A progress callback (a terminal bar in the CLI, tqdm in Python). It is
/// called from the sweep's writer thread.
pub type ProgressFn<'a> = &'a (dyn Fn(&Progress) + Sync);

/// How to run a sweep.
#[derive(Clone, Default)]
pub struct SweepOptions<'a> {
    /// Worker threads; 0 = all cores.
    pub jobs: usize,
    /// `Some((i, k))`: only the runs with id ≡ i (mod k).
    pub shard: Option<(u32, u32)>,
    /// Called when the sweep starts, after each stored run, and at the end.
    pub progress: Option<ProgressFn<'a>>,
    /// The command line, stored in the sweep table.
    pub command: String,
    /// Stops the sweep after its runs in flight when triggered.
    pub stop: StopToken,
}

/// What the test suite may ask of a sweep, from the environment, in builds
/// with the `test-hooks` feature only (the command line's and the Python
/// package's test builds; never a release): `ROOST_TEST_RUN_DELAY_MS`
/// sleeps before each run, so that a test can interrupt a sweep of tiny
/// runs; `ROOST_TEST_MAX_STORE_PAGES` caps the store as a full disk would.
#[derive(Clone, Copy, Debug, Default)]
struct TestHooks {
    run_delay: Option<Duration>,
    max_store_pages: Option<u64>,
}

impl TestHooks {
    #[cfg(feature = "test-hooks")]
    fn from_env() -> TestHooks {
        let var = |name: &str| std::env::var(name).ok().and_then(|v| v.parse::<u64>().ok());
        TestHooks {
            run_delay: var("ROOST_TEST_RUN_DELAY_MS").map(Duration::from_millis),
            max_store_pages: var("ROOST_TEST_MAX_STORE_PAGES"),
        }
    }

    #[cfg(not(feature = "test-hooks"))]
    fn from_env() -> TestHooks {
        TestHooks::default()
    }
}

/// What a sweep did.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepSummary {
    /// Runs finished and stored by this call.
    pub done_now: u64,
    /// Runs of this shard found in the store already.
    pub already_present: u64,
    /// Runs in this shard (the whole plan without a shard).
    pub total: u64,
    /// Runs in the whole plan.
    pub plan_total: u64,
    /// Wall time of this call, s.
    pub wall_seconds: f64,
    /// Robot-ticks simulated by this call.
    pub robot_ticks: u64,
    /// Stopped early by the stop token (the runs in flight were finished and
    /// stored).
    pub interrupted: bool,
}

/// Why a sweep failed. Finished runs are in the store regardless.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The store could not be opened or written.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// `--shard I/K` out of range.
    #[error("--shard {index}/{count}: expected 0 <= I < K and K >= 1")]
    Shard {
        /// I.
        index: u32,
        /// K.
        count: u32,
    },
    /// The worker pool could not start.
    #[error("cannot start {jobs} worker threads: {message}")]
    Threads {
        /// Requested threads.
        jobs: usize,
        /// The reason.
        message: String,
    },
    /// A run failed (cannot happen for a validated plan; kept for safety).
    #[error("run {run_id} ({key}): {cause}")]
    Run {
        /// The run id.
        run_id: u64,
        /// Its key.
        key: String,
        /// What the core said.
        cause: ScenarioError,
    },
}

/// The store row of run `spec` of `plan` with result `r`.
pub fn row_for(plan: &Plan, spec: &RunSpec, r: &RunResult) -> RunRow {
    let cell = &plan.cell_specs()[spec.cell];
    let arena = &cell.scenario.arena;
    RunRow {
        run_id: spec.run_id,
        cell: cell.key.clone(),
        arena: cell.arena.clone(),
        robots: cell.robots,
        informed: cell.informed,
        informed_count: cell.informed_count,
        profile: cell.profile.clone(),
        replicate: spec.replicate,
        seed: spec.seed,
        ticks: r.ticks,
        sample_every: cell.scenario.sample_every,
        params: cell.params.clone(),
        phi_b: r.phi_b,
        phi_w: r.phi_w,
        first_tick_over_90: r.first_tick_over_90,
        final_counts: r.final_counts.clone(),
        site_kinds: (0..arena.sites.len())
            .map(|k| arena.kind_name(k).to_string())
            .collect(),
        kinds: arena
            .kinds
            .iter()
            .enumerate()
            .map(|(k, kind)| KindStat {
                name: kind.name.clone(),
                reading: kind.reading,
                largest: r.largest[k],
                phi: r.phi[k],
            })
            .collect(),
        winner: r.winner.map(|k| arena.kinds[usize::from(k)].name.clone()),
        wall_seconds: r.wall_seconds,
        metrics: roost_store::record::metrics_of(r),
    }
}

/// The `sweep` row a new store of `plan` gets.
pub fn sweep_info(plan: &Plan, command: &str) -> SweepInfo {
    SweepInfo {
        plan_toml: plan.to_toml(),
        plan_hash: plan.hash(),
        roost_version: crate::ROOST_VERSION.to_string(),
        git_commit: crate::git_commit().map(str::to_string),
        master_seed: plan.master_seed,
        total_runs: plan.total_runs(),
        created_at: roost_store::now_rfc3339(),
        command: command.to_string(),
    }
}

/// The `cells` row of a plan cell.
pub fn cell_row(c: &CellSpec) -> CellRow<'_> {
    CellRow {
        cell: &c.key,
        index: c.index,
        arena: c.arena.as_deref(),
        robots: c.robots,
        informed: c.informed,
        informed_count: c.informed_count,
        profile: &c.profile,
        replicates: c.replicates,
        params: &c.params,
        scenario_toml: roost_input::scenario_to_toml(&c.scenario),
    }
}

/// The hash a store's plan has today: [`Plan::hash`] of its stored
/// `plan_toml`, which differs from the stored hash only for stores made
/// before the hash became canonical (or the stored hash, should the plan
/// no longer load).
pub fn plan_hash_today(info: &SweepInfo) -> String {
    Plan::from_toml_str(&info.plan_toml).map_or_else(|_| info.plan_hash.clone(), |p| p.hash())
}

/// Merges shard stores of one plan into `out`, comparing today's plan
/// hashes ([`plan_hash_today`]), so that shards written by older and newer
/// roosts merge.
pub fn merge(
    out: &Path,
    inputs: &[std::path::PathBuf],
) -> Result<roost_store::merge::MergeReport, roost_store::merge::MergeError> {
    roost_store::merge::merge_with(out, inputs, &plan_hash_today)
}

/// Opens (or creates) the store of `plan` at `path` for writing.
pub fn open_store(plan: &Plan, path: &Path, command: &str) -> Result<Store, StoreError> {
    let cells: Vec<CellRow> = plan.cell_specs().iter().map(cell_row).collect();
    Store::open_or_create_migrating(
        path,
        &sweep_info(plan, command),
        &cells,
        plan.legacy_hash().as_deref(),
    )
}

/// Runs the runs of `plan` (or of one shard) that `store` lacks. Resumable:
/// rerunning it after an interruption runs only what is missing.
pub fn run_sweep(
    plan: &Plan,
    store: &Path,
    opts: &SweepOptions,
) -> Result<SweepSummary, SweepError> {
    run_sweep_with(plan, store, opts, TestHooks::from_env())
}

fn run_sweep_with(
    plan: &Plan,
    store: &Path,
    opts: &SweepOptions,
    hooks: TestHooks,
) -> Result<SweepSummary, SweepError> {
    let started = Instant::now();
    if let Some((index, count)) = opts.shard {
        if count == 0 || index >= count {
            return Err(SweepError::Shard { index, count });
        }
    }
    let mut db = open_store(plan, store, &opts.command)?;
    if let Some(pages) = hooks.max_store_pages {
        db.limit_pages(pages)?;
    }
    let present = db.run_ids()?;
    let runs = match opts.shard {
        Some((i, k)) => plan.shard_runs(i, k),
        None => plan.runs(),
    };
    let total = runs.len() as u64;
    let pending: Vec<RunSpec> = runs
        .into_iter()
        .filter(|r| !present.contains(&r.run_id))
        .collect();
    let already_present = total - pending.len() as u64;
    let mut summary = SweepSummary {
        done_now: 0,
        already_present,
        total,
        plan_total: plan.total_runs(),
        wall_seconds: 0.0,
        robot_ticks: 0,
        interrupted: false,
    };
    if pending.is_empty() {
        summary.wall_seconds = started.elapsed().as_secs_f64();
        return Ok(summary);
    }
    let jobs = if opts.jobs == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        opts.jobs
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .thread_name(|i| format!("roost-sweep-{i}"))
        .build()
        .map_err(|e| SweepError::Threads {
            jobs,
            message: e.to_string(),
        })?;
    let delay = hooks.run_delay;

    // Set when the writer fails: workers stop taking new runs.
    let abort = Arc::new(AtomicBool::new(false));
    type Msg = (RunSpec, Result<RunResult, ScenarioError>);
    // Bounded, so that a slow disk holds workers back instead of piling
    // results up in memory.
    let (tx, rx) = mpsc::sync_channel::<Msg>(jobs * 4);
    let mut progress = Progress {
        total,
        done_before: already_present,
        done_now: 0,
        robot_ticks: 0,
        elapsed: Duration::ZERO,
        finished: false,
    };
    let report = |p: &Progress| {
        if let Some(f) = &opts.progress {
            f(p);
        }
    };
    report(&progress);
    let cells = plan.cell_specs();
    let stop = || abort.load(Ordering::SeqCst) || opts.stop.is_stopped();
    let (write_result, done, robot_ticks) = std::thread::scope(|scope| {
        let writer = scope.spawn(|| {
            let mut done = 0u64;
            let mut robot_ticks = 0u64;
            let mut first_error = None;
            for (spec, result) in rx {
                if first_error.is_some() {
                    continue; // drain, so that workers never block on a full channel
                }
                let outcome = result
                    .map_err(|cause| SweepError::Run {
                        run_id: spec.run_id,
                        key: spec.key.clone(),
                        cause,
                    })
                    .and_then(|r| {
                        let row = row_for(plan, &spec, &r);
                        db.insert_run(&row, &spec.key, &r.series)?;
                        Ok(u64::from(r.robots) * r.ticks)
                    });
                match outcome {
                    Ok(rt) => {
                        done += 1;
                        robot_ticks += rt;
                        progress.done_now = done;
                        progress.robot_ticks = robot_ticks;
                        progress.elapsed = started.elapsed();
                        report(&progress);
                    }
                    Err(e) => {
                        abort.store(true, Ordering::SeqCst);
                        first_error = Some(e);
                    }
                }
            }
            progress.elapsed = started.elapsed();
            progress.finished = true;
            report(&progress);
            (first_error.map_or(Ok(()), Err), done, robot_ticks)
        });
        pool.install(|| {
            pending.par_iter().for_each_with(tx, |tx, spec| {
                if stop() {
                    return;
                }
                if let Some(d) = delay {
                    std::thread::sleep(d);
                }
                let result = roost_core::run(&cells[spec.cell].scenario, spec.seed);
                // The writer only hangs up after we all have; ignore a send
                // error rather than panic in a worker.
                let _ = tx.send((spec.clone(), result));
            });
        });
        writer.join().expect("the store writer does not panic")
    });
    write_result?;
    summary.done_now = done;
    summary.robot_ticks = robot_ticks;
    summary.interrupted = opts.stop.is_stopped() && already_present + done < total;
    summary.wall_seconds = started.elapsed().as_secs_f64();
    Ok(summary)
}

impl roost_core::Classify for SweepError {
    fn class(&self) -> roost_core::ErrorClass {
        use roost_core::ErrorClass;
        match self {
            SweepError::Store(e) => roost_core::Classify::class(e),
            SweepError::Shard { .. } => ErrorClass::Input,
            SweepError::Threads { .. } => ErrorClass::Runtime,
            SweepError::Run { cause, .. } => roost_core::Classify::class(cause),
        }
    }

    fn io_error(&self) -> Option<&std::io::Error> {
        match self {
            SweepError::Store(e) => roost_core::Classify::io_error(e),
            SweepError::Run { cause, .. } => roost_core::Classify::io_error(cause),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Mutex;

    use super::*;

    const PLAN: &str = "version = 1\nreplicates = 3\n[base]\nrobots = 6\nticks = 200\nsample_every = 50\n[axes]\ninformed = [0.0, 0.5]\n";

    fn scratch(name: &str) -> std::path::PathBuf {
        let d =
            std::env::temp_dir().join(format!("roost-sweep-unit-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d.join("s.sqlite")
    }

    fn stored(path: &Path) -> Vec<(u64, u64, f64, f64, Vec<u32>)> {
        roost_store::read_runs(path)
            .unwrap()
            .into_iter()
            .map(|r| (r.run_id, r.seed, r.phi_b, r.phi_w, r.final_counts))
            .collect()
    }

    #[test]
    fn a_sweep_stores_every_run_once_and_resumes_to_nothing() {
        let plan = Plan::from_toml_str(PLAN).unwrap();
        let path = scratch("resume");
        let s = run_sweep(&plan, &path, &SweepOptions::default()).unwrap();
        assert_eq!((s.done_now, s.already_present, s.total), (6, 0, 6));
        assert!(!s.interrupted);
        let again = run_sweep(&plan, &path, &SweepOptions::default()).unwrap();
        assert_eq!((again.done_now, again.already_present), (0, 6));
        let rows = stored(&path);
        assert_eq!(
            rows.iter().map(|r| r.0).collect::<Vec<_>>(),
            [0, 1, 2, 3, 4, 5]
        );
        for (spec, row) in plan.runs().iter().zip(&rows) {
            assert_eq!(spec.seed, row.1, "the seed of run {}", spec.run_id);
        }
    }

    #[test]
    fn shards_and_thread_counts_give_the_same_runs() {
        let plan = Plan::from_toml_str(PLAN).unwrap();
        let whole = scratch("whole");
        run_sweep(
            &plan,
            &whole,
            &SweepOptions {
                jobs: 1,
                ..SweepOptions::default()
            },
        )
        .unwrap();
        let sharded = scratch("sharded");
        for i in 0..3 {
            let opts = SweepOptions {
                jobs: 2,
                shard: Some((i, 3)),
                ..SweepOptions::default()
            };
            let s = run_sweep(&plan, &sharded, &opts).unwrap();
            assert_eq!(s.total, 2);
        }
        assert_eq!(stored(&whole), stored(&sharded));
        let bad = SweepOptions {
            shard: Some((3, 3)),
            ..SweepOptions::default()
        };
        assert!(matches!(
            run_sweep(&plan, &whole, &bad),
            Err(SweepError::Shard { .. })
        ));
    }

    #[test]
    fn a_stop_token_stops_it_and_progress_sees_every_stored_run() {
        let plan = Plan::from_toml_str(PLAN).unwrap();
        let path = scratch("stop");
        let stop = StopToken::new();
        let seen = Mutex::new(Vec::new());
        let token = stop.clone();
        let record = |p: &Progress| {
            seen.lock().unwrap().push(*p);
            if p.done_now == 2 {
                token.stop();
            }
        };
        let opts = SweepOptions {
            jobs: 1,
            stop: stop.clone(),
            progress: Some(&record),
            ..SweepOptions::default()
        };
        let slow = TestHooks {
            run_delay: Some(Duration::from_millis(20)),
            ..TestHooks::default()
        };
        let s = run_sweep_with(&plan, &path, &opts, slow).unwrap();
        assert!(s.interrupted);
        assert!((2..6).contains(&s.done_now), "{}", s.done_now);
        assert_eq!(stored(&path).len() as u64, s.done_now);
        let seen = seen.lock().unwrap();
        assert_eq!(
            seen.first().map(|p| (p.done_now, p.finished)),
            Some((0, false))
        );
        assert!(seen.last().unwrap().finished);
        assert!(seen.windows(2).all(|w| w[0].done_now <= w[1].done_now));
        // Resuming finishes the rest, and the store is as if never stopped.
        let rest = run_sweep(&plan, &path, &SweepOptions::default()).unwrap();
        assert_eq!(rest.done_now + s.done_now, 6);
        let whole = scratch("stop-whole");
        run_sweep(&plan, &whole, &SweepOptions::default()).unwrap();
        assert_eq!(stored(&path), stored(&whole));
    }

    /// A plan whose base is an inline scenario: its hash changed when the
    /// hash became canonical.
    const SCENARIO_PLAN: &str = "version = 1\nreplicates = 2\n[base]\nticks = 200\nsample_every = 50\nscenario_toml = \"\"\"\nversion = 1 # a comment\nrobots = 6\n[arena]\npreset = 1\n\"\"\"\n[axes]\ninformed = [0.0, 0.5]\n";

    /// Rewrites a store's sweep row to the hash an older roost gave.
    fn age(path: &Path, hash: &str) {
        let db = rusqlite::Connection::open(path).unwrap();
        db.execute("UPDATE sweep SET plan_hash = ?1", [hash])
            .unwrap();
    }

    #[test]
    fn stores_with_the_hash_of_an_older_roost_resume_and_merge() {
        let plan = Plan::from_toml_str(SCENARIO_PLAN).unwrap();
        let old = plan.legacy_hash().expect("a plan with scenario text");
        assert_ne!(old, plan.hash());
        // A store made by roost 0.1: half the runs, the old hash.
        let path = scratch("legacy");
        let half = SweepOptions {
            shard: Some((0, 2)),
            ..SweepOptions::default()
        };
        run_sweep(&plan, &path, &half).unwrap();
        age(&path, &old);
        // Resuming accepts it, runs the rest, and migrates its hash.
        let s = run_sweep(&plan, &path, &SweepOptions::default()).unwrap();
        assert_eq!((s.already_present, s.done_now), (2, 2));
        assert_eq!(
            roost_store::read_sweep_info(&path).unwrap().plan_hash,
            plan.hash()
        );
        // Shards of old and new roosts merge, into a store with today's hash.
        let (a, b) = (scratch("legacy-a"), scratch("legacy-b"));
        run_sweep(&plan, &a, &half).unwrap();
        age(&a, &old);
        let other = SweepOptions {
            shard: Some((1, 2)),
            ..SweepOptions::default()
        };
        run_sweep(&plan, &b, &other).unwrap();
        let out = scratch("legacy-merged");
        let r = crate::merge(&out, &[a.clone(), b]).unwrap();
        assert_eq!((r.added, r.missing.len()), (4, 0));
        assert_eq!(
            roost_store::read_sweep_info(&out).unwrap().plan_hash,
            plan.hash()
        );
        assert_eq!(stored(&out), stored(&path));
        // Another plan's store is still refused, old hash or new.
        let changed = SCENARIO_PLAN.replace("robots = 6", "robots = 7");
        let other_plan = Plan::from_toml_str(&changed).unwrap();
        assert!(matches!(
            run_sweep(&other_plan, &a, &SweepOptions::default()),
            Err(SweepError::Store(StoreError::OtherPlan { .. }))
        ));
    }

    #[test]
    fn a_full_disk_stops_with_an_error_and_keeps_the_runs_stored() {
        let plan = Plan::from_toml_str(
            "version = 1\nreplicates = 40\n[base]\nrobots = 6\nticks = 5000\nsample_every = 1\n",
        )
        .unwrap();
        let path = scratch("full");
        let opts = SweepOptions {
            jobs: 1,
            ..SweepOptions::default()
        };
        let full = TestHooks {
            max_store_pages: Some(30),
            ..TestHooks::default()
        };
        let e = run_sweep_with(&plan, &path, &opts, full).unwrap_err();
        assert!(
            matches!(e, SweepError::Store(StoreError::Sqlite { .. })),
            "{e}"
        );
        let kept = stored(&path).len();
        assert!(kept > 0 && kept < 40, "{kept}");
    }
}
