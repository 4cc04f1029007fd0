//! The bodies of the fuzz targets of the core's parsers (`fuzz/fuzz_targets/*.rs`, run by
//! `cargo fuzz`; the viewer's JSON edits are `radiosity_web::edits::fuzz_edit`) in one place,
//! so that the libFuzzer binaries and the test suite's replay of the corpus
//! (`tests/integration/fuzz_corpus.rs`) call the same code. Each takes arbitrary bytes and must
//! return without a panic, an abort or unbounded work: an error is a fine answer.
//!
//! Invariants: no target reads a file its input names (models are read with an empty folder as
//! their base and confined to it, so a reference to another file fails), and none writes
//! outside a temporary folder of its own.

use crate::io::model::{read_model_bytes, ModelFormat, ReferencedFiles};
use crate::modeling::expr::Expr;
use std::path::Path;

/// The fuzz targets, by the name of their folder under `fuzz/corpus/`.
pub const TARGETS: [&str; 13] = [
    "scene", "expr", "obj", "mtl", "gltf", "glb", "ply", "stl", "csv", "ies", "ldt", "shard", "vs3",
];

/// Runs target `name` on `data`; `false` for a name that is not one of [`TARGETS`].
pub fn run(name: &str, data: &[u8]) -> bool {
    match name {
        "scene" => scene(data),
        "expr" => expr(data),
        "obj" => model(data, ModelFormat::Obj),
        "mtl" => mtl(data),
        "gltf" => model(data, ModelFormat::Gltf),
        "glb" => model(data, ModelFormat::Glb),
        "ply" => model(data, ModelFormat::Ply),
        "stl" => model(data, ModelFormat::Stl),
        "csv" => csv(data),
        "ies" => photometric(data, crate::photometry::Format::Ies),
        "ldt" => photometric(data, crate::photometry::Format::Eulumdat),
        "shard" => shard(data),
        "vs3" => vs3(data),
        _ => return false,
    }
    true
}

/// A scene file: parsed and checked, as `radiosity check` does (no tessellation: its cost is
/// bounded by the scene's own tolerances, which the loader checks).
pub fn scene(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = crate::scene::parse_str(text, "fuzz.toml", Some(empty_folder()));
}

/// An expression of the modeling kit in x, y, z and t, compiled and evaluated at a few points.
pub fn expr(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(e) = Expr::compile(text, &["x", "y", "z", "t"]) {
        for p in [
            [0.0, 0.0, 0.0, 0.0],
            [1.0, -2.0, 0.5, 3.0],
            [f64::MAX, f64::MIN_POSITIVE, -0.0, 1e-300],
        ] {
            let _ = e.eval(&p);
        }
    }
}

/// A model file of one format.
pub fn model(data: &[u8], format: ModelFormat) {
    let _ = read_model_bytes(
        data,
        format,
        Path::new("fuzz-model"),
        empty_folder(),
        ReferencedFiles::InModelFolder,
    );
}

/// A material library, read through an OBJ that names it (the MTL is written into a temporary
/// folder of its own, the OBJ's base).
pub fn mtl(data: &[u8]) {
    let Ok(dir) = tempfile::tempdir() else { return };
    if std::fs::write(dir.path().join("m.mtl"), data).is_err() {
        return;
    }
    let obj = b"mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\nusemtl b\nf 1 3 2\n";
    let _ = read_model_bytes(
        obj,
        ModelFormat::Obj,
        Path::new("fuzz.obj"),
        dir.path(),
        ReferencedFiles::InModelFolder,
    );
}

/// A view-factor shard (NPZ): read and checked, then merged alone and summarized, as
/// `radiosity viewfactors-merge` does.
pub fn shard(data: &[u8]) {
    let Ok(shard) = crate::viewfactor::Shard::from_bytes(data, "fuzz.npz") else {
        return;
    };
    let Ok(merged) = crate::viewfactor::merge(vec![("fuzz.npz".into(), shard)]) else {
        return;
    };
    let grouping = Some((&merged.group[..], &merged.groups[..]));
    let _ = crate::viewfactor::finish(merged.vf, grouping, &[crate::viewfactor::Correction::Reciprocity], true);
}

/// A View3D file: parsed, made into facets, and written back, which must read as the same file
/// (every number unchanged).
pub fn vs3(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(vs3) = crate::io::view3d::parse_vs3(text, "fuzz.vs3") else {
        return;
    };
    let facets = crate::viewfactor::Facets::from_vs3(&vs3);
    assert_eq!(facets.rows(), vs3.radiating());
    let _ = (vs3.groups(), vs3.group_emissivities(), vs3.warnings());
    let back = crate::io::view3d::vs3_text(&vs3);
    let again = crate::io::view3d::parse_vs3(&back, "fuzz.vs3").expect("a written .vs3 reads back");
    assert_eq!(again, vs3, "a .vs3 written back reads the same");
}

/// CSV text as the height-field grid and the fitted curve's points read it.
pub fn csv(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = crate::modeling::surfaces::read_height_csv(text);
    let _ = crate::modeling::fit::read_points_csv(text);
}

/// A photometric file (IES LM-63 or EULUMDAT), read as the scene loader reads it (bytes as
/// lossy UTF-8); a table it gives is integrated and looked up in a few directions, so the
/// model's arithmetic runs on whatever the parser lets through.
pub fn photometric(data: &[u8], format: crate::photometry::Format) {
    let text = String::from_utf8_lossy(data);
    let parsed = match format {
        crate::photometry::Format::Ies => crate::photometry::ies::parse(&text),
        crate::photometry::Format::Eulumdat => crate::photometry::ldt::parse(&text),
    };
    if let Ok(p) = parsed {
        let _ = p.flux();
        for d in [[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.3, -0.5, 0.2], [0.0, 0.0, 1.0]] {
            let _ = p.intensity_towards(glam::DVec3::from_array(d));
        }
    }
}

/// A folder that holds nothing, made once per process.
fn empty_folder() -> &'static Path {
    static DIR: std::sync::OnceLock<tempfile::TempDir> = std::sync::OnceLock::new();
    DIR.get_or_init(|| tempfile::tempdir().expect("a temporary folder for the fuzz targets"))
        .path()
}
