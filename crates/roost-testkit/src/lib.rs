//! Test support shared by the fuzz suites of roost-input, roost-store and
//! roost-view and by roost-report's parity tests (a dev-dependency only;
//! never part of a build of roost): a counting allocator that measures the
//! peak bytes one call holds, the proptest configuration (fixed seeds in
//! CI, a long mode, the seed printed), and runs of many seeds on two
//! threads.
//!
//! A test binary installs the allocator itself:
//!
//! ```ignore
//! #[global_allocator]
//! static ALLOCATOR: roost_testkit::Counting = roost_testkit::Counting;
//! ```

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::time::{Duration, Instant};

use proptest::test_runner::Config;

// ---------- a counting allocator: peak bytes held by one call ----------

/// The counting allocator: forwards to `System`, keeps the live and peak
/// bytes of each thread.
pub struct Counting;

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn note(delta: isize) {
    let _ = LIVE.try_with(|live| {
        let now = live.get() + delta;
        live.set(now);
        let _ = PEAK.try_with(|peak| {
            if now > peak.get() {
                peak.set(now);
            }
        });
    });
}

// SAFETY: every call is forwarded to `System` unchanged; the bookkeeping
// touches only const-initialised thread-locals, which never allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = System.alloc(layout);
        if !p.is_null() {
            note(layout.size() as isize);
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = System.alloc_zeroed(layout);
        if !p.is_null() {
            note(layout.size() as isize);
        }
        p
    }

    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        System.dealloc(p, layout);
        note(-(layout.size() as isize));
    }

    unsafe fn realloc(&self, p: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let q = System.realloc(p, layout, new_size);
        if !q.is_null() {
            note(new_size as isize - layout.size() as isize);
        }
        q
    }
}

/// Runs `f`: its value, the most bytes it held at once on this thread, and
/// the wall time it took.
pub fn measured<T>(f: impl FnOnce() -> T) -> (T, usize, Duration) {
    let start = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(start));
    let t0 = Instant::now();
    let value = f();
    let elapsed = t0.elapsed();
    let peak = PEAK.with(Cell::get);
    (value, (peak - start).max(0) as usize, elapsed)
}

/// The seed every property test starts from unless `ROOST_PROPTEST_SEED`
/// names another: CI draws the same cases on every run, so a failure there
/// reproduces anywhere.
pub const DEFAULT_SEED: u64 = 0x726f_6f73_7400_0001;

/// The proptest configuration of roost's suites: `default` cases (times 25
/// in the long mode, `ROOST_PROPTEST_LONG=1`; `PROPTEST_CASES` overrides
/// both), a fixed seed (`DEFAULT_SEED`, or `ROOST_PROPTEST_SEED`; the long
/// mode without one draws a fresh seed), and no failure files. The seed is
/// printed, so that a failing test's output (cargo shows it only for
/// failures) says how to reproduce it.
pub fn config(default: u32) -> Config {
    let long = std::env::var_os("ROOST_PROPTEST_LONG").is_some_and(|v| v != "0");
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(if long {
            default.saturating_mul(25)
        } else {
            default
        });
    let seed = std::env::var("ROOST_PROPTEST_SEED")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
        .unwrap_or_else(|| {
            if long {
                // A fresh seed per long run: the clock is enough.
                std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(DEFAULT_SEED, |d| d.as_nanos() as u64)
            } else {
                DEFAULT_SEED
            }
        });
    println!("proptest: {cases} cases from seed {seed} (reproduce: ROOST_PROPTEST_SEED={seed} PROPTEST_CASES={cases})");
    Config {
        cases,
        rng_seed: proptest::test_runner::RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}

// ---------- many seeds on the machine's two cores ----------

/// `run(seed)` for every seed, on two threads (each a half of the seeds),
/// the results in the order of `seeds`.
pub fn on_two_threads<T: Send>(seeds: &[u64], run: impl Fn(u64) -> T + Sync) -> Vec<T> {
    let run = &run;
    std::thread::scope(|s| {
        let halves: Vec<_> = seeds
            .chunks(seeds.len().div_ceil(2).max(1))
            .map(|chunk| s.spawn(move || chunk.iter().map(|&seed| run(seed)).collect::<Vec<T>>()))
            .collect();
        halves
            .into_iter()
            .flat_map(|h| h.join().expect("a run panicked"))
            .collect()
    })
}
