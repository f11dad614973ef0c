//! Integration tests of the `roost` binary, one module per subcommand,
//! sharing the helpers below.

use std::path::PathBuf;
use std::process::{Command, Output};

mod compare;
mod flocking;
mod guard;
mod limits;
mod ode;
mod ode_fit;
mod report;
mod run;
mod store;
mod sweep;
mod view;

/// The built `roost` binary as a command with `args`.
pub fn roost_cmd(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_roost"));
    c.args(args);
    c
}

/// Runs the built `roost` binary with `args` and collects its output.
pub fn roost(args: &[&str]) -> Output {
    roost_cmd(args).output().expect("run roost")
}

/// The standard output of a `roost` command that must succeed.
pub fn run_ok(args: &[&str]) -> String {
    let out = roost(args);
    assert!(
        out.status.success(),
        "roost {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// A fresh, empty scratch folder for test `name` of module `module`.
pub fn scratch(module: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("roost-cli-{module}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// How a slow sweep's progress is read while it writes.
#[derive(Clone, Copy)]
pub enum Reads {
    /// A read may fail while the store is being created (counted as 0).
    Tolerant,
    /// Every concurrent read must succeed.
    Strict,
}

/// Starts a slow sweep (a test delay per run, `jobs` workers) and waits,
/// reading the store concurrently, until `at_least` runs are committed. The
/// child is handed to the caller, which kills and waits for it.
#[allow(clippy::zombie_processes)]
pub fn start_slow_sweep(
    plan: &std::path::Path,
    store: &std::path::Path,
    at_least: usize,
    (jobs, delay_ms): (&str, &str),
    reads: Reads,
) -> std::process::Child {
    use std::time::{Duration, Instant};
    let text = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let (plan_s, store_s) = (text(plan), text(store));
    let mut child = roost_cmd(&[
        "sweep", "--plan", &plan_s, "--store", &store_s, "--jobs", jobs,
    ])
    .env("ROOST_TEST_RUN_DELAY_MS", delay_ms)
    .stdout(std::process::Stdio::null())
    .stderr(std::process::Stdio::piped())
    .spawn()
    .unwrap();
    let t = Instant::now();
    loop {
        let n = if !store.exists() {
            0
        } else {
            match (roost_store::read_runs(store), reads) {
                (Ok(r), _) => r.len(),
                (Err(_), Reads::Tolerant) => 0,
                (Err(e), Reads::Strict) => {
                    let _ = child.kill();
                    let _ = child.wait();
                    panic!("concurrent read failed: {e}")
                }
            }
        };
        if n >= at_least {
            return child;
        }
        if t.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("sweep made no progress");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}
