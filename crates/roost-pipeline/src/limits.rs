//! Checks of sizes against this machine, made before anything is
//! allocated: the memory a world needs against the memory the machine has,
//! and thread counts against its cores. The command line and the Python
//! package make the same checks through these functions. (The fixed bounds
//! that do not depend on the machine, such as at most 50 million robots,
//! are in roost-core's `Scenario::validate`.)

use roost_core::scenario::BYTES_PER_ROBOT;
use roost_core::Scenario;
use roost_input::plan::Plan;

use crate::{Error, Result};

/// The most worker threads a command starts: 4 per available core, and
/// never more than [`MAX_THREADS`].
pub const THREADS_PER_CORE: usize = 4;

/// The most worker threads a command starts on any machine.
pub const MAX_THREADS: usize = 1024;

const GIB: f64 = (1u64 << 30) as f64;

/// The memory this machine can give a new world, bytes, from
/// `/proc/meminfo`: `MemAvailable`, or `MemTotal` on old kernels; `None`
/// when it is unreadable (then only the fixed bound applies).
fn available_memory(meminfo: &str) -> Option<(u64, &'static str)> {
    let field = |name: &str| {
        meminfo.lines().find_map(|l| {
            let rest = l.strip_prefix(name)?.strip_prefix(':')?;
            let kb: u64 = rest.trim().strip_suffix("kB")?.trim().parse().ok()?;
            Some(kb.saturating_mul(1024))
        })
    };
    field("MemAvailable")
        .map(|b| (b, "MemAvailable"))
        .or_else(|| field("MemTotal").map(|b| (b, "MemTotal")))
}

/// Refuses `copies` worlds of a scenario (as many as run at once) that
/// need more memory than `meminfo` (the text of `/proc/meminfo`) says is
/// available.
fn check_memory_against(scenario: &Scenario, copies: u64, meminfo: Option<&str>) -> Result<()> {
    let Some((available, field)) = meminfo.and_then(available_memory) else {
        return Ok(());
    };
    let needed = scenario.memory_bytes().saturating_mul(copies.max(1));
    if needed > available {
        let at_once = if copies > 1 {
            format!(", {copies} at once (lower jobs to run fewer at once)")
        } else {
            String::new()
        };
        return Err(Error::invalid(
            "robots",
            scenario.robots,
            format!(
                "a swarm that fits this machine's memory: a world of {} robots needs about {:.1} GiB ({BYTES_PER_ROBOT} bytes per robot){at_once}, \
                 more than the {:.1} GiB available ({field} in /proc/meminfo)",
                scenario.robots,
                needed as f64 / GIB,
                available as f64 / GIB
            ),
        ));
    }
    Ok(())
}

/// Refuses, before a world is built, a scenario that needs more memory
/// than this machine has available (so that it ends with exit code 2 and
/// the numbers, not with an abort in the allocator).
pub fn check_memory(scenario: &Scenario) -> Result<()> {
    check_memory_of(scenario, 1)
}

/// As [`check_memory`], for `copies` worlds of `scenario` stepped at once
/// (a sweep's workers, each on its own run).
pub fn check_memory_of(scenario: &Scenario, copies: u64) -> Result<()> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok();
    check_memory_against(scenario, copies, meminfo.as_deref())
}

/// The cores available to this process.
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Refuses a thread count far above the cores: at most
/// [`THREADS_PER_CORE`] × the available cores and at most [`MAX_THREADS`]
/// (0, all cores, is always accepted). `field` is the option's name.
pub fn check_threads(field: &str, threads: usize) -> Result<()> {
    check_threads_on(field, threads, cores())
}

fn check_threads_on(field: &str, threads: usize, cores: usize) -> Result<()> {
    let most = (THREADS_PER_CORE * cores).min(MAX_THREADS);
    if threads > most {
        return Err(Error::invalid(
            field,
            threads,
            format!(
                "at most {most} threads ({THREADS_PER_CORE} per core on the {cores} cores available, \
                 and never more than {MAX_THREADS}), or 0 for one per core"
            ),
        ));
    }
    Ok(())
}

/// Refuses, before the store is touched, a plan whose largest world, once
/// per worker that can hold one at the same time, needs more memory than
/// the machine has (each worker steps its own run).
pub fn check_sweep_memory(plan: &Plan, jobs: usize) -> Result<()> {
    let Some(largest) = plan
        .cell_specs()
        .iter()
        .map(|c| &c.scenario)
        .max_by_key(|s| s.memory_bytes())
    else {
        return Ok(());
    };
    let workers = if jobs == 0 { cores() } else { jobs };
    let at_once = (workers as u64).min(plan.total_runs());
    check_memory_of(largest, at_once)
}

#[cfg(test)]
mod tests {
    use super::*;
    use roost_core::{Experiment, Profile};

    const MEMINFO: &str =
        "MemTotal:       16318480 kB\nMemFree:         1000000 kB\nMemAvailable:    8159240 kB\n";

    #[test]
    fn meminfo_gives_the_available_memory_or_the_total() {
        assert_eq!(
            available_memory(MEMINFO),
            Some((8_159_240 * 1024, "MemAvailable"))
        );
        assert_eq!(
            available_memory("MemTotal: 1024 kB\n"),
            Some((1 << 20, "MemTotal"))
        );
        assert_eq!(available_memory("garbage"), None);
        assert_eq!(available_memory(""), None);
    }

    #[test]
    fn a_world_larger_than_the_available_memory_is_refused_with_the_numbers() {
        // 40 million robots need about 11.9 GiB: more than 7.8 GiB available.
        let s = Scenario::preset(Experiment::I, 40_000_000, 0.0, Profile::Paper).unwrap();
        let e = check_memory_against(&s, 1, Some(MEMINFO))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("robots = 40000000: expected a swarm that fits")
                && e.contains("11.9 GiB")
                && e.contains("7.8 GiB")
                && e.contains("MemAvailable"),
            "{e}"
        );
        // Unreadable or unknown: only the fixed bound applies.
        check_memory_against(&s, 1, None).unwrap();
        check_memory_against(&s, 1, Some("nothing useful")).unwrap();
        let small = Scenario::preset(Experiment::I, 1_000_000, 0.0, Profile::Paper).unwrap();
        check_memory_against(&small, 1, Some(MEMINFO)).unwrap();
        // A sweep's workers each hold a world: 1,000,000 robots fit once
        // (about 0.30 GiB) but not 40 times at once.
        let e = check_memory_against(&small, 40, Some(MEMINFO))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("40 at once") && e.contains("lower jobs") && e.contains("7.8 GiB"),
            "{e}"
        );
    }

    #[test]
    fn thread_counts_far_above_the_cores_are_refused() {
        check_threads_on("jobs", 0, 2).unwrap();
        check_threads_on("jobs", 8, 2).unwrap();
        let e = check_threads_on("jobs", 9, 2).unwrap_err().to_string();
        assert!(e.starts_with("jobs = 9: expected at most 8 threads"), "{e}");
        let e = check_threads_on("threads", 2000, 1000)
            .unwrap_err()
            .to_string();
        assert!(e.contains("at most 1024"), "{e}");
    }
}
