//! Ctrl-C: the first press asks the running sweep to stop after its runs
//! in flight (they are stored); a second press exits at once with 130
//! (committed runs are safe anyway). Only the binary installs a handler:
//! the libraries take a stop token.

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::OnceLock;

use roost_sweep::StopToken;

static TOKEN: OnceLock<StopToken> = OnceLock::new();
static PRESSES: AtomicU32 = AtomicU32::new(0);

/// The process's stop token, with the Ctrl-C handler installed on first use.
pub fn interrupt_token() -> StopToken {
    TOKEN
        .get_or_init(|| {
            let token = StopToken::new();
            let handler_token = token.clone();
            // If a handler cannot be installed, Ctrl-C keeps its default
            // action: the process ends, and committed runs are still safe.
            let _ = ctrlc::set_handler(move || {
                if PRESSES.fetch_add(1, Ordering::SeqCst) >= 1 {
                    note!("interrupted again; stopping now (runs in flight are lost)");
                    std::process::exit(130);
                }
                note!("interrupted; finishing the runs in flight (Ctrl-C again to stop now)");
                handler_token.stop();
            });
            token
        })
        .clone()
}
