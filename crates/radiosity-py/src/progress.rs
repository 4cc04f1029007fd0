//! Long calls: the core runs on a worker thread without the GIL; the calling thread wakes every
//! 50 ms to hand progress to the Python callback and to check for signals. On Ctrl-C (or an
//! exception from the callback) it asks the core to stop through [`Progress::cancelled`], waits
//! for the worker to return, and raises the Python exception.

use crate::errors;
use pyo3::prelude::*;
use radiosity::progress::Progress;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::Duration;

const POLL: Duration = Duration::from_millis(50);

enum Event {
    Start(String, u64),
    Finish(String, u64),
    Message(String),
}

/// The core's view of a Python caller: counters and events, no Python.
#[derive(Default)]
pub struct Hook {
    cancel: AtomicBool,
    done: AtomicU64,
    events: Mutex<Vec<Event>>,
    current: Mutex<Option<(String, u64)>>,
}

impl Progress for Hook {
    fn start(&self, stage: &str, total: u64) {
        self.done.store(0, Ordering::Relaxed);
        *self.current.lock().unwrap() = Some((stage.to_string(), total));
        self.events.lock().unwrap().push(Event::Start(stage.to_string(), total));
    }
    fn advance(&self, n: u64) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }
    fn finish(&self) {
        if let Some((stage, total)) = self.current.lock().unwrap().take() {
            self.events.lock().unwrap().push(Event::Finish(stage, total));
        }
    }
    fn message(&self, text: &str) {
        self.events.lock().unwrap().push(Event::Message(text.to_string()));
    }
    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// Forwards what happened since the last call to `callback(stage, done, total)` and messages
/// to `warnings.warn(..., RadiosityWarning)`.
fn forward(py: Python<'_>, hook: &Hook, callback: Option<&Bound<'_, PyAny>>, last: &mut (u64, u64)) -> PyResult<()> {
    let events: Vec<Event> = std::mem::take(&mut *hook.events.lock().unwrap());
    for e in events {
        match e {
            Event::Start(stage, total) => {
                *last = (0, total);
                if let Some(cb) = callback {
                    cb.call1((stage, 0u64, total))?;
                }
            }
            Event::Finish(stage, total) => {
                *last = (u64::MAX, 0);
                if let Some(cb) = callback {
                    cb.call1((stage, total, total))?;
                }
            }
            Event::Message(text) => {
                let category = py.import("radiosity.errors")?.getattr("RadiosityWarning")?;
                py.import("warnings")?.call_method1("warn", (text, category))?;
            }
        }
    }
    let current = hook.current.lock().unwrap().clone();
    if let (Some(cb), Some((stage, total))) = (callback, current) {
        let done = hook.done.load(Ordering::Relaxed).min(total);
        if done != last.0 {
            last.0 = done;
            cb.call1((stage, done, total))?;
        }
    }
    Ok(())
}

/// Runs `work` on a worker thread with the GIL released, forwarding progress to `callback`;
/// Ctrl-C raises `KeyboardInterrupt` after the core has stopped.
pub fn run<T: Send>(
    py: Python<'_>,
    callback: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce(&dyn Progress) -> radiosity::Result<T> + Send,
) -> PyResult<T> {
    if let Some(cb) = callback {
        if !cb.is_callable() {
            return Err(pyo3::exceptions::PyTypeError::new_err(
                "progress must be a callable taking (stage: str, done: int, total: int)",
            ));
        }
    }
    let hook = Hook::default();
    let slot: (Mutex<Option<radiosity::Result<T>>>, Condvar) = (Mutex::new(None), Condvar::new());
    let mut pending: Option<PyErr> = None;
    let result = std::thread::scope(|s| {
        s.spawn(|| {
            let r = work(&hook);
            *slot.0.lock().unwrap() = Some(r);
            slot.1.notify_all();
        });
        let mut last = (u64::MAX, 0);
        loop {
            let finished = py.detach(|| {
                let guard = slot.0.lock().unwrap();
                let (mut guard, _) = slot.1.wait_timeout_while(guard, POLL, |r| r.is_none()).unwrap();
                guard.take()
            });
            if pending.is_none() {
                let checked = py.check_signals().and_then(|_| forward(py, &hook, callback, &mut last));
                if let Err(e) = checked {
                    hook.cancel.store(true, Ordering::Relaxed);
                    pending = Some(e);
                }
            }
            if let Some(r) = finished {
                break r;
            }
        }
    });
    if let Some(e) = pending {
        return Err(e);
    }
    result.map_err(|e| errors::to_py(py, e))
}
