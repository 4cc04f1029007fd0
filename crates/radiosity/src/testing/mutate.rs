//! The seeded mutation smoke run of the fuzz targets, which the test suite runs in place of a
//! libFuzzer run (docs/validation.md): [`SMOKE_INPUTS`] inputs per target made from its corpus by
//! a fixed, seeded sequence of libFuzzer's kinds of mutation ([`mutate`]), so the same inputs run
//! on every machine and a failure names the key that reproduces it. The core's targets
//! (`tests/integration/fuzz_corpus.rs`) and the viewer's `web_edit` (`radiosity_web::edits`)
//! both run through [`smoke_run`].

use crate::geometry::sampling::Rng;
use std::path::{Path, PathBuf};

/// Mutated inputs per target in the smoke run.
pub const SMOKE_INPUTS: usize = 2000;

/// The longest mutated input (as `scripts/fuzz.sh`'s `-max_len`).
pub const MAX_LEN: usize = 65536;

/// Byte values that reach the edges of parsers: zero, all bits, signs, quotes, brackets,
/// separators and digits.
const BYTES: &[u8] = b"\x00\xff\x7f\x80\x01(\")[]{}\"',.:;=#\n\r\t -+eE0123456789";

/// Text that parsers read as awkward numbers and words.
const TOKENS: &[&str] = &[
    "0",
    "-0",
    "-1",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "9223372036854775807",
    "2147483648",
    "65536",
    "1e400",
    "0x7fffffff",
    "\"\"",
    "[]",
    "{}",
    "((((((((",
    "true",
    "null",
    "\\u0000",
];

/// Binary words that overflow counts, offsets and lengths of binary formats (GLB, STL, NPZ).
const WORDS: &[u32] = &[
    0,
    1,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_ffff,
    0xffff,
    0x1_0000,
    0x4000_0000,
];

/// One to four stacked mutations of `data` (libFuzzer's kinds: bit flips, byte inserts, deletes
/// and overwrites with interesting values, tokens, binary words, chunk copies, truncation, and a
/// splice with `other`, another input of the same target).
pub fn mutate(rng: &mut Rng, data: &[u8], other: &[u8]) -> Vec<u8> {
    let mut d = data.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = |rng: &mut Rng, n: usize| rng.below(n + 1);
        match rng.below(10) {
            0 if !d.is_empty() => {
                let i = rng.below(d.len());
                d[i] ^= 1 << rng.below(8);
            }
            1 => {
                let i = at(rng, d.len());
                d.insert(i, BYTES[rng.below(BYTES.len())]);
            }
            2 if !d.is_empty() => {
                let i = rng.below(d.len());
                let n = (1 + rng.below(16)).min(d.len() - i);
                d.drain(i..i + n);
            }
            3 if !d.is_empty() => {
                let i = rng.below(d.len());
                d[i] = BYTES[rng.below(BYTES.len())];
            }
            4 => {
                // a token in place of the digits (or other bytes) at a place
                let i = at(rng, d.len());
                let n = d[i..]
                    .iter()
                    .take_while(|b| b.is_ascii_alphanumeric() || b"+-.".contains(b))
                    .count();
                let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
                d.splice(i..i + n, t.iter().copied());
            }
            5 if d.len() >= 4 => {
                let i = rng.below(d.len() - 3);
                d[i..i + 4].copy_from_slice(&WORDS[rng.below(WORDS.len())].to_le_bytes());
            }
            6 if !d.is_empty() => {
                // a chunk copied to another place (inserted)
                let i = rng.below(d.len());
                let n = (1 + rng.below(64)).min(d.len() - i);
                let chunk = d[i..i + n].to_vec();
                let j = at(rng, d.len());
                d.splice(j..j, chunk);
            }
            7 => d.truncate(at(rng, d.len())),
            8 => {
                // splice: the head of this input and the tail of the other
                let i = at(rng, d.len());
                let j = at(rng, other.len());
                d.truncate(i);
                d.extend_from_slice(&other[j..]);
            }
            _ => {
                // a number anywhere set to a large one
                let i = at(rng, d.len());
                let big = ["999999999999", "1e30", "-1e30", "65535"][rng.below(4)];
                d.splice(i..i, big.bytes());
            }
        }
        d.truncate(MAX_LEN);
    }
    d
}

/// Runs `body` on `inputs` mutations of the files in `corpus` (a folder, read in name order),
/// the `i`-th made with `Rng::keyed(&[0x5eed, key, i])` from file `i % n` and a random other
/// one. The number of inputs run, or the first panic: the target, the key, the file and the
/// input's start.
pub fn smoke_run(target: &str, key: u64, corpus: &Path, inputs: usize, body: &dyn Fn(&[u8])) -> Result<usize, String> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(corpus)
        .map_err(|e| format!("cannot read the corpus {}: {e}", corpus.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    files.sort();
    let data: Vec<Vec<u8>> = files.iter().filter_map(|f| std::fs::read(f).ok()).collect();
    if data.is_empty() || data.len() != files.len() {
        return Err(format!("no readable corpus for {target} in {}", corpus.display()));
    }
    for i in 0..inputs {
        let mut rng = Rng::keyed(&[0x5eed, key, i as u64]);
        let (a, b) = (i % data.len(), rng.below(data.len()));
        let input = mutate(&mut rng, &data[a], &data[b]);
        if std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| body(&input))).is_err() {
            return Err(format!(
                "target {target} panicked on mutation {i} of {} (key [0x5eed, {key}, {i}]; {} bytes, starting {:?})",
                files[a].display(),
                input.len(),
                String::from_utf8_lossy(&input[..input.len().min(200)])
            ));
        }
    }
    Ok(inputs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mutations_are_the_same_for_the_same_key_and_differ_between_keys() {
        let seed = b"[camera]\neye = [0, 1, 2]\nfov = 40\n";
        let made = |i: u64| mutate(&mut Rng::keyed(&[0x5eed, 0, i]), seed, b"other");
        let first: Vec<Vec<u8>> = (0..200).map(made).collect();
        assert_eq!(first, (0..200).map(made).collect::<Vec<_>>());
        assert!(first.iter().filter(|m| m.as_slice() != seed).count() > 150);
        let distinct: std::collections::HashSet<&Vec<u8>> = first.iter().collect();
        assert!(distinct.len() > 150, "{}", distinct.len());
        assert!(first.iter().all(|m| m.len() <= MAX_LEN));
    }

    #[test]
    fn a_panicking_body_is_caught_and_named_with_its_key() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("a"), b"0123456789").unwrap();
        assert_eq!(smoke_run("t", 7, d.path(), 300, &|_| {}), Ok(300));
        // a body that panics on a byte no corpus file has: some mutation inserts it
        let e = smoke_run("t", 7, d.path(), 300, &|x| assert!(!x.contains(&b'('))).unwrap_err();
        assert!(
            e.starts_with("target t panicked on mutation ") && e.contains("key [0x5eed, 7, "),
            "{e}"
        );
        let empty = tempfile::tempdir().unwrap();
        assert!(smoke_run("t", 7, empty.path(), 1, &|_| {})
            .unwrap_err()
            .contains("no readable corpus"));
    }
}
