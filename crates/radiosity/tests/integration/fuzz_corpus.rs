//! Every file of the fuzz corpus (`fuzz/corpus/<target>/`) and every input that once crashed a
//! target (`fuzz/regressions/<target>/`) run through the libFuzzer targets' own bodies
//! (`radiosity::testing::fuzz`): an error is a fine answer, a panic fails the test.

use radiosity::testing::fuzz::{run, TARGETS};
use std::path::{Path, PathBuf};

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz")
}

fn replay(folder: &str) -> usize {
    let mut n = 0;
    for target in TARGETS {
        let dir = fuzz_dir().join(folder).join(target);
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        let mut files: Vec<PathBuf> = entries.map(|e| e.unwrap().path()).collect();
        files.sort();
        for f in files {
            let data = std::fs::read(&f).unwrap();
            let ok = std::panic::catch_unwind(|| run(target, &data));
            assert!(ok.is_ok(), "target {target} panicked on {}", f.display());
            assert!(ok.unwrap(), "{target} is not a fuzz target");
            n += 1;
        }
    }
    n
}

#[test]
fn every_target_has_a_corpus_and_none_panics_on_it() {
    for target in TARGETS {
        let dir = fuzz_dir().join("corpus").join(target);
        let count = std::fs::read_dir(&dir).map(|d| d.count()).unwrap_or(0);
        assert!(count > 0, "no corpus for fuzz target {target} in {}", dir.display());
        assert!(
            fuzz_dir().join("fuzz_targets").join(format!("{target}.rs")).exists(),
            "fuzz target {target} has no fuzz_targets/{target}.rs"
        );
    }
    assert!(replay("corpus") >= TARGETS.len());
}

#[test]
fn inputs_that_once_crashed_a_target_stay_fixed() {
    replay("regressions");
}
