//! Progress of a sweep on stderr: an indicatif bar on a terminal (runs
//! done/total, runs/s, robot-ticks/s, ETA), plain log lines every
//! `ROOST_PROGRESS_SECONDS` (default 10) seconds otherwise, so that batch
//! logs stay readable.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

pub(crate) struct Progress {
    enabled: bool,
    bar: Option<ProgressBar>,
    start: Instant,
    last_log: Instant,
    every: Duration,
    total: u64,
    done_before: u64,
    done_now: u64,
    robot_ticks: u64,
}

impl Progress {
    pub(crate) fn new(enabled: bool, total: u64, done_before: u64) -> Progress {
        let bar = (enabled && std::io::stderr().is_terminal()).then(|| {
            let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            bar.set_style(
                ProgressStyle::with_template(
                    "{bar:30.cyan/blue} {pos}/{len} runs  {msg}  elapsed {elapsed}  ETA {eta}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            bar.set_position(done_before);
            bar.reset_eta();
            bar
        });
        let every = std::env::var("ROOST_PROGRESS_SECONDS")
            .ok()
            .and_then(|v| v.parse::<f64>().ok())
            .map_or(Duration::from_secs(10), Duration::from_secs_f64);
        let now = Instant::now();
        if enabled && bar.is_none() {
            eprintln!(
                "sweep: {done_before}/{total} runs already in the store; running {}",
                total - done_before
            );
        }
        Progress {
            enabled,
            bar,
            start: now,
            last_log: now,
            every,
            total,
            done_before,
            done_now: 0,
            robot_ticks: 0,
        }
    }

    fn rates(&self) -> (f64, f64, f64) {
        let secs = self.start.elapsed().as_secs_f64().max(1e-9);
        let runs_per_s = self.done_now as f64 / secs;
        let left = self.total - self.done_before - self.done_now;
        let eta = if runs_per_s > 0.0 {
            left as f64 / runs_per_s
        } else {
            f64::NAN
        };
        (runs_per_s, self.robot_ticks as f64 / secs, eta)
    }

    pub(crate) fn run_done(&mut self, robot_ticks: u64) {
        self.done_now += 1;
        self.robot_ticks += robot_ticks;
        if !self.enabled {
            return;
        }
        let (rps, rtps, eta) = self.rates();
        if let Some(bar) = &self.bar {
            bar.set_message(format!("{rps:.2} runs/s  {rtps:.3e} robot-ticks/s"));
            bar.inc(1);
        } else if self.last_log.elapsed() >= self.every {
            self.last_log = Instant::now();
            let done = self.done_before + self.done_now;
            eprintln!(
                "sweep: {done}/{} runs ({:.1} %), {rps:.2} runs/s, {rtps:.3e} robot-ticks/s, ETA {}",
                self.total,
                100.0 * done as f64 / self.total.max(1) as f64,
                fmt_secs(eta)
            );
        }
    }

    pub(crate) fn finish(&mut self) {
        if !self.enabled {
            return;
        }
        if let Some(bar) = &self.bar {
            bar.finish();
        }
        let (rps, rtps, _) = self.rates();
        eprintln!(
            "sweep: {}/{} runs in the store; {} run now in {} ({rps:.2} runs/s, {rtps:.3e} robot-ticks/s)",
            self.done_before + self.done_now,
            self.total,
            self.done_now,
            fmt_secs(self.start.elapsed().as_secs_f64())
        );
    }
}

fn fmt_secs(s: f64) -> String {
    if !s.is_finite() {
        return "?".into();
    }
    let s = s.round() as u64;
    if s >= 3600 {
        format!("{}h{:02}m", s / 3600, s % 3600 / 60)
    } else if s >= 60 {
        format!("{}m{:02}s", s / 60, s % 60)
    } else {
        format!("{s}s")
    }
}
