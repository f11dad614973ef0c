//! The pipeline's calls (`roost_pipeline`: sweep, paper, study, report,
//! calibrate, compare) from Python. Each runs on a worker thread with the
//! GIL released, while the calling thread hands the pipeline's events to a
//! Python callable and polls for Ctrl-C, which triggers the call's
//! StopToken: the runs in flight finish and are stored, then
//! KeyboardInterrupt is raised, as the command line exits with 130.

use std::sync::{mpsc, Mutex};
use std::time::Duration;

use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use roost_core::{Classify, ErrorClass};
use roost_pipeline::{Event, Observer, StopToken};
use roost_sweep::Progress;

/// How often the waiting thread wakes to poll for Ctrl-C.
const POLL: Duration = Duration::from_millis(50);

/// An event, owned, on its way to the Python thread.
enum Msg {
    Sweep(Progress),
    Line(String),
    Warning(String),
}

/// A pipeline error as Python sees it: a path that cannot be used or a
/// file that cannot be read is an OSError (FileNotFoundError,
/// PermissionError), as are failures at run time; other bad input is a
/// ValueError. The message is the one the command line prints.
pub fn pipeline_err(e: roost_pipeline::Error) -> PyErr {
    let message = e.to_string();
    // The operating-system error at its root, if any, picks the exception.
    let io = e.io_error().map(std::io::Error::kind);
    if let roost_pipeline::Error::Store(roost_store::StoreError::Missing { .. }) = &e {
        return pyo3::exceptions::PyFileNotFoundError::new_err(message);
    }
    match (io, e.class()) {
        (Some(kind), _) => crate::os_error(kind, message),
        (None, ErrorClass::Input) => PyValueError::new_err(message),
        (None, ErrorClass::Runtime) => PyOSError::new_err(message),
    }
}

fn progress_dict<'py>(py: Python<'py>, p: &Progress) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("total", p.total)?;
    d.set_item("done_before", p.done_before)?;
    d.set_item("done_now", p.done_now)?;
    d.set_item("robot_ticks", p.robot_ticks)?;
    d.set_item("elapsed", p.elapsed.as_secs_f64())?;
    d.set_item("finished", p.finished)?;
    Ok(d)
}

/// Runs `work` on a worker thread; its events go to `observer` (a Python
/// callable taking `(kind, payload)`: `("sweep", progress dict)`,
/// `("line", str)` or `("warning", str)`) on this thread. Only the latest
/// sweep progress is delivered when several are waiting.
pub fn drive<R, F>(py: Python<'_>, observer: Option<Bound<'_, PyAny>>, work: F) -> PyResult<R>
where
    R: Send + 'static,
    F: FnOnce(Observer, &StopToken) -> R + Send + 'static,
{
    let stop = StopToken::new();
    let (tx, rx) = mpsc::channel::<Msg>();
    let worker_stop = stop.clone();
    let worker = std::thread::Builder::new()
        .name("roost-pipeline".into())
        .spawn(move || {
            let tx = Mutex::new(tx);
            let observe = |e: &Event<'_>| {
                let msg = match e {
                    Event::Sweep(p) => Msg::Sweep(**p),
                    Event::Line(l) => Msg::Line(l.to_string()),
                    Event::Warning(w) => Msg::Warning(w.to_string()),
                };
                if let Ok(tx) = tx.lock() {
                    // The receiver is gone only after a second Ctrl-C.
                    let _ = tx.send(msg);
                }
            };
            work(&observe, &worker_stop)
        })
        .map_err(|e| PyOSError::new_err(format!("cannot start the worker thread: {e}")))?;
    let rx = Mutex::new(rx);
    let mut observer = observer.filter(|o| !o.is_none());
    let mut interrupt: Option<PyErr> = None;
    let mut callback_error: Option<PyErr> = None;
    loop {
        let finished = worker.is_finished();
        let first = if finished {
            rx.lock().ok().and_then(|rx| rx.try_recv().ok())
        } else {
            // A Receiver is not Sync; the detached closure takes it by lock.
            py.detach(|| rx.lock().ok()?.recv_timeout(POLL).ok())
        };
        let mut batch: Vec<Msg> = first.into_iter().collect();
        if let Ok(rx) = rx.lock() {
            batch.extend(rx.try_iter());
        }
        // Of the sweep's progress, only the latest matters to a bar.
        let last_sweep = batch
            .iter()
            .rposition(|m| matches!(m, Msg::Sweep(p) if !p.finished));
        for (k, msg) in batch.into_iter().enumerate() {
            let Some(cb) = &observer else { break };
            let called = match &msg {
                Msg::Sweep(p) if p.finished || Some(k) == last_sweep => {
                    cb.call1(("sweep", progress_dict(py, p)?))
                }
                Msg::Sweep(_) => continue,
                Msg::Line(l) => cb.call1(("line", l.as_str())),
                Msg::Warning(w) => cb.call1(("warning", w.as_str())),
            };
            if let Err(e) = called {
                stop.stop();
                observer = None;
                if e.is_instance_of::<PyKeyboardInterrupt>(py) {
                    interrupt.get_or_insert(e);
                } else {
                    callback_error = Some(e);
                }
            }
        }
        if let Err(e) = py.check_signals() {
            if interrupt.is_some() {
                // A second Ctrl-C: return at once. The worker still stores
                // its runs in flight, unless the interpreter exits first.
                return Err(e);
            }
            stop.stop();
            interrupt = Some(e);
        }
        if finished {
            break;
        }
    }
    let outcome = worker
        .join()
        .map_err(|_| PyRuntimeError::new_err("the worker thread panicked"))?;
    if let Some(e) = interrupt {
        return Err(e);
    }
    if let Some(e) = callback_error {
        return Err(e);
    }
    Ok(outcome)
}
