//! Progress reporting and cancellation, without any terminal code: front ends implement
//! [`Progress`] (a progress bar in the CLI, a callback in Python).

use std::sync::atomic::{AtomicBool, Ordering};

/// Receives progress of long stages. Implementations must be cheap and thread-safe: `advance` is
/// called from worker threads.
pub trait Progress: Sync {
    /// A stage starts with `total` units of work.
    fn start(&self, _stage: &str, _total: u64) {}
    /// `n` more units are done.
    fn advance(&self, _n: u64) {}
    /// The stage is over.
    fn finish(&self) {}
    /// A note for the user (a choice the program made, a warning).
    fn message(&self, _text: &str) {}
    /// Whether the caller wants the work to stop as soon as possible.
    fn cancelled(&self) -> bool {
        false
    }
}

/// Reports nothing and never cancels.
pub struct Silent;
impl Progress for Silent {}

/// Never reports, but can be cancelled from another thread (Ctrl-C handlers, tests).
#[derive(Default)]
pub struct CancelFlag(pub AtomicBool);
impl CancelFlag {
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
}
impl Progress for CancelFlag {
    fn cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}
