//! The core's integration tests, one module per subject, in one test binary: one link of the
//! library instead of one per file, and every test in one parallel pool (cargo runs test
//! binaries one after another). `tests/memory_budget.rs` stays its own binary: it installs a
//! counting global allocator.

mod adaptive;
mod bvh;
mod direct_light;
mod direct_many;
mod exact_formfactor;
mod formats;
mod fuzz_corpus;
mod fuzz_formats;
mod grids;
mod hemicube;
mod hierarchical;
mod known_answers;
mod limits;
mod model_files;
mod modeling_csg;
mod modeling_generators;
mod modeling_implicit;
mod modeling_scene;
mod obstructed;
mod photometry;
mod photometry_area;
mod photometry_hierarchical;
mod robustness;
mod scene_format;
mod thermal;
mod thermal_bands;
mod view3d;
mod viewfactor_enclosures;
mod viewfactor_shards;
