//! An output must not be one of the inputs: `radiosity mesh m.obj -o m.obj` would replace the
//! model with its own triangulation. Two paths are the same file when they name the same file
//! on the disk (the same device and inode on Unix, so a symbolic or hard link to an input is
//! caught too; the same canonical path elsewhere). This module owns the rule: the CLI and the
//! Python package call [`check_scene_outputs`] (a run on a scene) or [`check_outputs`] (other
//! inputs) before any work is done, so nothing is written when an output is refused.

use crate::error::{Error, Result};
use crate::scene::Scene;
use std::path::Path;

/// The inputs of a run on `scene`: `input` (the scene or model file it was read from, when
/// there is one), then the mesh files of its objects and the files those name (an OBJ's MTL, a
/// glTF's buffers and images: [`Scene::mesh_files`]).
pub fn scene_inputs<'a>(input: Option<&'a Path>, scene: &'a Scene) -> Vec<&'a Path> {
    let mut inputs: Vec<&Path> = input.into_iter().collect();
    inputs.extend(scene.mesh_files());
    inputs
}

/// An error when an output is one of the inputs of a run on `scene` ([`scene_inputs`]).
pub fn check_scene_outputs(outputs: &[&Path], input: Option<&Path>, scene: &Scene) -> Result<()> {
    check_outputs(outputs, &scene_inputs(input, scene))
}

/// An error when an output is one of the inputs (an output that does not exist yet is none).
pub fn check_outputs(outputs: &[&Path], inputs: &[&Path]) -> Result<()> {
    for output in outputs {
        for input in inputs {
            if same_file(output, input) {
                let how = if output == input {
                    String::new()
                } else {
                    format!(" `{}` (the same file, by a link or another path)", input.display())
                };
                return Err(Error::Invalid {
                    message: format!(
                        "the output `{}` is the input{how}: writing it would replace the input",
                        output.display()
                    ),
                    hint: "name another output file".into(),
                });
            }
        }
    }
    Ok(())
}

/// Whether an input lies in `folder` (for outputs written under a folder, whose file names are
/// chosen later): the first such input.
pub fn input_in_folder<'p>(folder: &Path, inputs: &[&'p Path]) -> Option<&'p Path> {
    let folder = folder.canonicalize().ok()?;
    inputs.iter().copied().find(|input| {
        input
            .canonicalize()
            .ok()
            .and_then(|c| c.parent().map(|p| p == folder))
            .unwrap_or(false)
    })
}

/// Whether two paths name one existing file.
pub fn same_file(a: &Path, b: &Path) -> bool {
    let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) else {
        return false;
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        ma.dev() == mb.dev() && ma.ino() == mb.ino()
    }
    #[cfg(not(unix))]
    {
        let _ = (ma, mb);
        matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_output_that_is_an_input_is_refused_by_any_name() {
        let d = tempfile::tempdir().unwrap();
        let model = d.path().join("m.obj");
        std::fs::write(&model, "v 0 0 0\n").unwrap();
        let e = check_outputs(&[&model], &[&model]).unwrap_err().to_string();
        assert!(e.contains("is the input: writing it would replace the input"), "{e}");
        let dotted = d.path().join(".").join("m.obj");
        assert!(check_outputs(&[&dotted], &[&model]).is_err());
        let hard = d.path().join("hard.obj");
        std::fs::hard_link(&model, &hard).unwrap();
        let e = check_outputs(&[&hard], &[&model]).unwrap_err().to_string();
        assert!(e.contains("the same file"), "{e}");
        #[cfg(unix)]
        {
            let soft = d.path().join("soft.obj");
            std::os::unix::fs::symlink(&model, &soft).unwrap();
            assert!(check_outputs(&[&soft], &[&model]).is_err());
        }
        let other = d.path().join("out.obj");
        assert!(check_outputs(&[&other], &[&model]).is_ok());
        std::fs::write(&other, "v 0 0 0\n").unwrap();
        assert!(check_outputs(&[&other], &[&model]).is_ok());
        assert_eq!(input_in_folder(d.path(), &[&other]), Some(other.as_path()));
    }
}
