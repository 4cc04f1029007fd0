//! Every file of the fuzz corpus (`fuzz/corpus/<target>/`) and every input that once crashed a
//! target (`fuzz/regressions/<target>/`) run through the libFuzzer targets' own bodies
//! (`radiosity::testing::fuzz`): an error is a fine answer, a panic fails the test. A smoke run
//! of every target follows: [`SMOKE_INPUTS`] mutations of its corpus per target, made by a fixed,
//! seeded sequence of libFuzzer's kinds of mutation (`radiosity::testing::mutate`), so the same
//! inputs run on every machine and a failure names the input that reproduces it. It stands in
//! for a libFuzzer run in CI, which needs an instrumented build of its own (docs/validation.md).

use radiosity::testing::fuzz::{run, TARGETS};
use radiosity::testing::mutate::{smoke_run, SMOKE_INPUTS};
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

#[test]
fn a_seeded_mutation_smoke_run_of_every_target_never_panics() {
    let started = std::time::Instant::now();
    let mut total = 0;
    for (t, target) in TARGETS.iter().enumerate() {
        let corpus = fuzz_dir().join("corpus").join(target);
        total += smoke_run(target, t as u64, &corpus, SMOKE_INPUTS, &|d| {
            run(target, d);
        })
        .unwrap_or_else(|e| panic!("{e}"));
    }
    assert_eq!(total, TARGETS.len() * SMOKE_INPUTS);
    eprintln!("smoke run: {total} inputs in {:.2} s", started.elapsed().as_secs_f64());
}
