//! What a pipeline tells the user, on stderr: its lines and warnings, and
//! the progress of a sweep as an indicatif bar on a terminal (runs
//! done/total, runs/s, robot-ticks/s, ETA), or plain log lines every
//! `ROOST_PROGRESS_SECONDS` (default 10) seconds otherwise, so that batch
//! logs stay readable. The libraries only send events; this is the command
//! line's rendering of them. A failed stderr loses the message, never the
//! command's work.

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use roost_pipeline::Event;
use roost_sweep::Progress;

struct Terminal {
    bar: Option<ProgressBar>,
    last_log: Instant,
    every: Duration,
}

/// The command line's observer of a pipeline: lines and the sweep's
/// progress on stderr unless `quiet`; warnings always.
pub fn on_stderr(quiet: bool) -> impl Fn(&Event<'_>) + Sync {
    let every = std::env::var("ROOST_PROGRESS_SECONDS")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 0.0)
        .map_or(Duration::from_secs(10), Duration::from_secs_f64);
    // One bar per sweep: a stage of `roost calibrate` starts a new one.
    let state = Mutex::new(None::<Terminal>);
    move |e: &Event<'_>| match e {
        Event::Line(line) if !quiet => note!("{line}"),
        Event::Warning(w) => note!("warning: {w}"),
        Event::Sweep(p) if !quiet => {
            let mut state = state.lock().unwrap_or_else(|e| e.into_inner());
            let t = state.get_or_insert_with(|| start(p, every));
            update(t, p);
            if p.finished {
                *state = None;
            }
        }
        _ => {}
    }
}

fn start(p: &Progress, every: Duration) -> Terminal {
    let bar = std::io::stderr().is_terminal().then(|| {
        let bar = ProgressBar::with_draw_target(Some(p.total), ProgressDrawTarget::stderr());
        bar.set_style(
            ProgressStyle::with_template(
                "{bar:30.cyan/blue} {pos}/{len} runs  {msg}  elapsed {elapsed}  ETA {eta}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar.set_position(p.done_before);
        bar.reset_eta();
        bar
    });
    if bar.is_none() {
        note!(
            "sweep: {}/{} runs already in the store; running {}",
            p.done_before,
            p.total,
            p.total - p.done_before
        );
    }
    Terminal {
        bar,
        last_log: Instant::now(),
        every,
    }
}

fn rates(p: &Progress) -> (f64, f64, f64) {
    let secs = p.elapsed.as_secs_f64().max(1e-9);
    let runs_per_s = p.done_now as f64 / secs;
    let left = p.total - p.done_before - p.done_now;
    let eta = if runs_per_s > 0.0 {
        left as f64 / runs_per_s
    } else {
        f64::NAN
    };
    (runs_per_s, p.robot_ticks as f64 / secs, eta)
}

fn update(t: &mut Terminal, p: &Progress) {
    let (rps, rtps, eta) = rates(p);
    if p.finished {
        if let Some(bar) = &t.bar {
            bar.finish();
        }
        if p.done_now > 0 || p.done_before < p.total {
            note!(
                "sweep: {}/{} runs in the store; {} run now in {} ({rps:.2} runs/s, {rtps:.3e} robot-ticks/s)",
                p.done_before + p.done_now,
                p.total,
                p.done_now,
                fmt_secs(p.elapsed.as_secs_f64())
            );
        }
        return;
    }
    if let Some(bar) = &t.bar {
        bar.set_message(format!("{rps:.2} runs/s  {rtps:.3e} robot-ticks/s"));
        bar.set_position(p.done_before + p.done_now);
    } else if p.done_now > 0 && t.last_log.elapsed() >= t.every {
        t.last_log = Instant::now();
        let done = p.done_before + p.done_now;
        note!(
            "sweep: {done}/{} runs ({:.1} %), {rps:.2} runs/s, {rtps:.3e} robot-ticks/s, ETA {}",
            p.total,
            100.0 * done as f64 / p.total.max(1) as f64,
            fmt_secs(eta)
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
