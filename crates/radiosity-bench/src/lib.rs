//! The core's criterion benchmarks, in `benches/`: `cargo bench -p radiosity-bench --bench
//! cornell` (the Cornell box scene to image, and each stage) and `--bench bvh` (the BVH's build
//! and any-hit / closest-hit throughput). This library is empty: the crate exists so that the
//! test build of the workspace never compiles criterion (see its Cargo.toml).
