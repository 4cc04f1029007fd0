//! Mutation fuzzing in the test suite: thousands of corrupted scene files and meshes, each of
//! which must give an error or a scene, never a panic. Deterministic (fixed seeds), so a failure
//! reproduces; inputs that ever panicked belong in tests/data as named regression files.

use radiosity::geometry::sampling::Rng;
use std::panic::{catch_unwind, AssertUnwindSafe};

const CORNELL: &str = include_str!("../../../../examples/cornell-box.toml");

/// A corrupted copy of `text`: bytes replaced, deleted, duplicated, or a slice truncated.
fn mutate(text: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut t = text.to_vec();
    let alphabet = b"[]{}=,.\"'#\n 0123456789-+eEinfa_xyz";
    for _ in 0..1 + rng.below(4) {
        if t.is_empty() {
            break;
        }
        let at = rng.below(t.len());
        match rng.below(5) {
            0 => t[at] = alphabet[rng.below(alphabet.len())],
            1 => {
                t.remove(at);
            }
            2 => {
                let end = (at + 1 + rng.below(40)).min(t.len());
                let piece = t[at..end].to_vec();
                t.splice(at..at, piece);
            }
            3 => t.truncate(at),
            _ => t[at] = rng.below(256) as u8,
        }
    }
    t
}

#[test]
fn corrupted_scene_files_never_panic() {
    let mut rng = Rng::keyed(&[2026, 12]);
    let mut errors = 0;
    for _ in 0..3000 {
        let bytes = mutate(CORNELL.as_bytes(), &mut rng);
        let text = String::from_utf8_lossy(&bytes).to_string();
        let r = catch_unwind(AssertUnwindSafe(|| {
            radiosity::scene::parse_str(&text, "fuzz.toml", None).map_err(Box::new)
        }));
        match r {
            Err(_) => panic!("the parser panicked on:\n{text}"),
            Ok(Err(e)) => {
                errors += 1;
                // every error names a place in the file and says something
                assert!(!e.message.is_empty());
                assert!(e.line > 0 || e.span.is_none(), "{e}");
            }
            Ok(Ok(_)) => {}
        }
    }
    assert!(errors > 1000, "the mutations should mostly break the file ({errors})");
}

#[test]
fn corrupted_meshes_never_panic() {
    let obj = "o box\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
f 1 2 3 4\nf 5 8 7 6\nf 1 5 6 2\nf 2 6 7 3\nf 3 7 8 4\nf 5 1 4 8\n";
    let ply = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
    let stl = "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid s\n";
    let dir = tempfile::tempdir().unwrap();
    let mut rng = Rng::keyed(&[7]);
    for (ext, text) in [("obj", obj), ("ply", ply), ("stl", stl)] {
        for k in 0..400 {
            let bytes = mutate(text.as_bytes(), &mut rng);
            let path = dir.path().join(format!("m{k}.{ext}"));
            std::fs::write(&path, &bytes).unwrap();
            let r = catch_unwind(AssertUnwindSafe(|| {
                if let Ok(mesh) = radiosity::io::mesh::read_mesh(&path) {
                    // whatever was read must also survive the view-factor stages
                    let facets = radiosity::viewfactor::Facets::from_mesh(&mesh);
                    let settings = radiosity::scene::FormFactorSettings {
                        visibility_rays: 4,
                        ..Default::default()
                    };
                    let _ = radiosity::viewfactor::compute(&facets, &settings, None, 64, &radiosity::progress::Silent);
                }
            }));
            assert!(r.is_ok(), "panicked on {ext}:\n{}", String::from_utf8_lossy(&bytes));
        }
    }
}
