//! The temporary files of atomic writes ([`super::write_atomic`]): their names, the registry of
//! those being written, and the removal of those a killed run left behind.
//!
//! A temporary file is named `.radiosity-<pid>-<random>.tmp`, next to its output. Every file
//! being written is in a registry, so that a front end's signal handler can remove them all and
//! stop further writes ([`abandon_writes`]); the core itself handles no signal. A run that was
//! killed (SIGKILL, a power cut) cannot clean up: the first write of a later run into the same
//! folder removes the temporary files whose process is gone and which are older than
//! [`STALE_AFTER`]. Earlier versions named them `.radiosity-<random>.tmp` (six letters or
//! digits, no process id): those are removed once older than [`STALE_AFTER`] too.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Duration;

/// The start of every temporary file's name.
pub const PREFIX: &str = ".radiosity-";
/// The end of every temporary file's name.
pub const SUFFIX: &str = ".tmp";
/// A temporary file of a process that is gone is removed once it is this old (a younger one
/// may belong to another machine writing to a shared folder).
pub const STALE_AFTER: Duration = Duration::from_secs(5 * 60);

struct Registry {
    /// Temporary files being written now.
    pending: Vec<PathBuf>,
    /// Folders already swept for stale files by this process.
    swept: Option<HashSet<PathBuf>>,
    /// Set by [`abandon_writes`]: no new temporary file may be made.
    abandoned: bool,
}

static REGISTRY: Mutex<Registry> = Mutex::new(Registry {
    pending: Vec::new(),
    swept: None,
    abandoned: false,
});

/// Milliseconds each write waits before it moves its file into place (tests of interruption).
static PAUSE_MS: AtomicU64 = AtomicU64::new(0);

fn registry() -> std::sync::MutexGuard<'static, Registry> {
    REGISTRY.lock().unwrap_or_else(|p| p.into_inner())
}

/// A temporary file being written; it leaves the registry when it is moved into place or
/// dropped (dropping it removes the file).
pub(crate) struct Pending {
    file: Option<tempfile::NamedTempFile>,
    path: PathBuf,
}

impl Pending {
    pub fn file(&mut self) -> &mut std::fs::File {
        self.file
            .as_mut()
            .expect("a pending file is there until persisted")
            .as_file_mut()
    }

    /// Moves the finished file to `to`.
    pub fn persist(mut self, to: &Path) -> Result<(), tempfile::PersistError> {
        let file = self.file.take().expect("a pending file is persisted once");
        file.persist(to).map(drop)
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        drop(self.file.take());
        registry().pending.retain(|p| *p != self.path);
    }
}

/// Makes a registered temporary file in `dir`, after removing the stale ones there (once per
/// folder and process). `None` when [`abandon_writes`] was called.
pub(crate) fn create(dir: &Path) -> Option<std::io::Result<Pending>> {
    let mut reg = registry();
    if reg.abandoned {
        return None;
    }
    let key = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    if reg.swept.get_or_insert_with(HashSet::new).insert(key) {
        remove_stale(dir, STALE_AFTER);
    }
    // made while the registry is held: a signal handler sees every file that exists
    let made = tempfile::Builder::new()
        .prefix(&format!("{PREFIX}{}-", std::process::id()))
        .suffix(SUFFIX)
        .tempfile_in(dir);
    Some(made.map(|file| {
        let path = file.path().to_path_buf();
        reg.pending.push(path.clone());
        Pending { file: Some(file), path }
    }))
}

/// Removes every temporary file being written and refuses any new one; returns how many were
/// removed. For a front end's handler of SIGINT, SIGTERM and the like, just before it exits:
/// no output is left half-written, and no hidden file is left behind.
pub fn abandon_writes() -> usize {
    let mut reg = registry();
    reg.abandoned = true;
    let mut removed = 0;
    for p in reg.pending.drain(..) {
        if std::fs::remove_file(&p).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// Removes the temporary files in `dir` of processes that are gone, once they are older than
/// `age`, and those of earlier versions' names (no process id) older than `age`; returns how
/// many. Files of a running process, and files whose process cannot be told (not Linux), are
/// kept unless they are a day old.
pub fn remove_stale(dir: &Path, age: Duration) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(maker) = name.to_str().and_then(maker) else {
            continue;
        };
        let old = |limit: Duration| {
            e.metadata()
                .and_then(|m| m.modified())
                .ok()
                .and_then(|t| t.elapsed().ok())
                .is_some_and(|a| a >= limit)
        };
        let stale = match maker {
            Maker::Process(pid) => match alive(pid) {
                Some(true) => false,
                Some(false) => old(age),
                None => old(Duration::from_secs(24 * 3600)),
            },
            Maker::Unnamed => old(age),
        };
        if stale && e.file_type().is_ok_and(|t| t.is_file()) && std::fs::remove_file(e.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// Who made a temporary file, as its name tells.
#[derive(Debug, PartialEq, Eq)]
enum Maker {
    /// `.radiosity-<pid>-<random>.tmp`.
    Process(u32),
    /// `.radiosity-<random>.tmp`, the name of earlier versions: six letters or digits (the
    /// tempfile crate's default), no process id.
    Unnamed,
}

/// Who made a temporary file, by its name; `None` for any other name.
fn maker(name: &str) -> Option<Maker> {
    let rest = name.strip_prefix(PREFIX)?.strip_suffix(SUFFIX)?;
    let Some((pid, random)) = rest.split_once('-') else {
        let old_style = rest.len() == 6 && rest.bytes().all(|b| b.is_ascii_alphanumeric());
        return old_style.then_some(Maker::Unnamed);
    };
    if random.is_empty() || pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    pid.parse().ok().map(Maker::Process)
}

/// Whether process `pid` is running, where that can be told.
fn alive(pid: u32) -> Option<bool> {
    if pid == std::process::id() {
        return Some(true);
    }
    if cfg!(target_os = "linux") {
        Some(Path::new("/proc").join(pid.to_string()).exists())
    } else {
        None
    }
}

/// Makes every later write wait `pause` with its temporary file written, before moving it into
/// place: for tests that interrupt a write.
#[doc(hidden)]
pub fn pause_writes_for_tests(pause: Duration) {
    PAUSE_MS.store(u64::try_from(pause.as_millis()).unwrap_or(u64::MAX), Ordering::Relaxed);
}

pub(crate) fn test_pause() {
    let ms = PAUSE_MS.load(Ordering::Relaxed);
    if ms > 0 {
        std::thread::sleep(Duration::from_millis(ms));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_tell_their_process() {
        assert_eq!(maker(".radiosity-123-aB9xQz.tmp"), Some(Maker::Process(123)));
        assert_eq!(maker(".radiosity-aB9xQz.tmp"), Some(Maker::Unnamed));
        for other in [
            ".radiosity-aB9xQ.tmp",
            ".radiosity-aB9x_z.tmp",
            ".radiosity-12-.tmp",
            "radiosity-1-a.tmp",
            ".radiosity-1-a.png",
        ] {
            assert_eq!(maker(other), None, "{other}");
        }
        assert_eq!(alive(std::process::id()), Some(true));
    }
}
