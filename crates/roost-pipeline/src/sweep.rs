//! A plan's missing runs into a store, after the limits of this machine.

use std::path::Path;

use roost_input::plan::Plan;
use roost_store::StoreError;
use roost_sweep::{run_sweep, StopToken, SweepError, SweepOptions, SweepSummary};

use crate::{limits, Doing, Event, Observer, Result};

/// How to run a sweep.
#[derive(Clone, Debug, Default)]
pub struct SweepRequest {
    /// Worker threads; 0 = all cores; at most
    /// [`limits::THREADS_PER_CORE`] per core.
    pub jobs: usize,
    /// `Some((i, k))`: only the runs with id ≡ i (mod k).
    pub shard: Option<(u32, u32)>,
    /// The command that made the store, kept in it.
    pub command: String,
}

/// Runs the runs of `plan` (or of one shard) that the store at `store`
/// lacks, sending its progress to `observe`; `stop` ends it after the runs
/// in flight (the summary then says `interrupted`). The thread count and
/// the memory of the largest world, once per worker, are checked first.
pub fn sweep(
    plan: &Plan,
    store: &Path,
    req: &SweepRequest,
    observe: Observer,
    stop: &StopToken,
) -> Result<SweepSummary> {
    limits::check_threads("jobs", req.jobs)?;
    limits::check_sweep_memory(plan, req.jobs)?;
    let progress = |p: &roost_sweep::Progress| observe(&Event::Sweep(p));
    let opts = SweepOptions {
        jobs: req.jobs,
        shard: req.shard,
        progress: Some(&progress),
        command: req.command.clone(),
        stop: stop.clone(),
    };
    match run_sweep(plan, store, &opts) {
        Ok(s) => Ok(s),
        // Failing while writing (disk full, I/O) after the store was made:
        // say that nothing is lost, but only where a store is there to keep
        // them (not when the store could not be created or opened at all).
        Err(e @ (SweepError::Store(StoreError::Sqlite { .. }) | SweepError::Run { .. }))
            if roost_store::Reader::open(store).is_ok() =>
        {
            Err(e).doing(|| {
                format!(
                    "sweep into {} stopped (finished runs are kept: fix the cause and rerun to resume)",
                    store.display()
                )
            })
        }
        Err(e) => Err(e).doing(|| format!("sweep into {}", store.display())),
    }
}
