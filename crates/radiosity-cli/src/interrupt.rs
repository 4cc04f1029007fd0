//! Ctrl-C, SIGTERM and SIGHUP, handled the same way in every command (the one place that sets
//! the handler). The first signal stops the work that can stop early and still give a result
//! (a solve, view factors, the server: [`stop_with`]); with no such work under way, or at a
//! second signal, the files being written are removed (the core's
//! `io::temporary::abandon_writes`) and the program exits with status 130.

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Mutex;

type Stop = Box<dyn Fn() + Send>;

/// What the first signal does instead of ending the program.
static STOP: Mutex<Option<Stop>> = Mutex::new(None);
static SIGNALS: AtomicU32 = AtomicU32::new(0);

/// Sets the handler of SIGINT, SIGTERM and SIGHUP, once, at the start of `main`.
pub fn install() {
    if let Err(e) = ctrlc::set_handler(on_signal) {
        eprintln!("radiosity: warning: cannot handle Ctrl-C ({e}): an interrupted run may leave a hidden .radiosity-*.tmp file");
    }
    if let Some(ms) = std::env::var("RADIOSITY_TEST_PAUSE_WRITES_MS")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        // for tests that interrupt a write: every write waits with its temporary file made
        radiosity::io::temporary::pause_writes_for_tests(std::time::Duration::from_millis(ms));
    }
}

fn on_signal() {
    if SIGNALS.fetch_add(1, Ordering::SeqCst) == 0 {
        let stop = STOP.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(stop) = stop.as_ref() {
            stop();
            return;
        }
    }
    let removed = radiosity::io::temporary::abandon_writes();
    if removed > 0 {
        eprintln!("radiosity: interrupted; the unfinished output was removed");
    } else {
        eprintln!("radiosity: interrupted");
    }
    std::process::exit(130);
}

/// While the returned guard lives, the first signal calls `stop` (which asks the work to end
/// early) instead of ending the program.
#[must_use = "the stop action is cleared when the guard is dropped"]
pub fn stop_with(stop: impl Fn() + Send + 'static) -> StopGuard {
    *STOP.lock().unwrap_or_else(|p| p.into_inner()) = Some(Box::new(stop));
    StopGuard
}

/// Clears the stop action of [`stop_with`] when dropped: from then on a signal ends the program.
pub struct StopGuard;

impl Drop for StopGuard {
    fn drop(&mut self) {
        *STOP.lock().unwrap_or_else(|p| p.into_inner()) = None;
    }
}
