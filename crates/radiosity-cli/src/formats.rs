//! Standard formats in and out: loading a scene or a model file, baked exports, the geometry
//! (`radiosity mesh`), the Mitsuba 3 export and image comparison.

use radiosity::io::export::{MeshFormat, TableFormat};
use radiosity::io::model::{ModelFormat, ReferencedFiles};
use radiosity::pipeline::Solved;
use radiosity::scene::Scene;
use radiosity::Error;
use std::path::{Path, PathBuf};

/// `--allow-outside-files`, in every command that reads models.
#[derive(clap::Args, Clone, Copy, Debug, Default)]
pub struct FilesArg {
    /// Let a model name files outside its own folder (an OBJ's mtllib, a glTF's buffers and
    /// images: absolute paths, `..`, file: URIs, symbolic links out). Only for models you trust:
    /// otherwise a model could copy any file you can read into the outputs.
    #[arg(long)]
    pub allow_outside_files: bool,
}

impl FilesArg {
    /// Where the files that models name may be.
    pub fn files(self) -> ReferencedFiles {
        ReferencedFiles::allowing_outside(self.allow_outside_files)
    }
}

/// A scene file (.toml), a model file (.obj, .gltf, .glb, .ply, .stl: framed with a camera and
/// lit if it has neither, which is said on standard error), or the built-in Cornell box.
pub fn load_input(path: Option<&Path>, quiet: bool, files: FilesArg) -> Result<Scene, Error> {
    let Some(p) = path else {
        return Ok(radiosity::scene::cornell_box());
    };
    let (scene, notes) = radiosity::scene::load_scene_or_model_with(p, files.files())?;
    if !quiet {
        for n in notes {
            eprintln!("radiosity: {}: {n}", p.display());
        }
    }
    Ok(scene)
}

/// The scene's surfaces, with what building them skipped (a mesh part of zero area) on
/// standard error.
fn surfaces_warned(scene: &Scene) -> Result<radiosity::modeling::Surfaces, Error> {
    let surfaces = radiosity::pipeline::surfaces(scene)?;
    for w in &surfaces.warnings {
        eprintln!("warning: {w}");
    }
    Ok(surfaces)
}

/// Checks an export path's extension before any work is done.
pub fn check_export(path: &Path) -> Result<(), Error> {
    if TableFormat::from_path(path).is_some() || MeshFormat::from_path(path).is_ok() {
        return Ok(());
    }
    Err(Error::Invalid {
        message: format!("cannot tell what to export to '{}'", path.display()),
        hint: "name the file .glb (glTF, unlit vertex colours), .ply, .obj (vertex colours), .stl (geometry), \
               .csv or .npy (per element: area, normal, B per band)"
            .into(),
    })
}

/// Writes the solved scene to each path by its extension.
pub fn write_exports(paths: &[PathBuf], scene: &Scene, solved: &Solved, quiet: bool) -> Result<(), Error> {
    for p in paths {
        if TableFormat::from_path(p).is_some() {
            let table = radiosity::bake::element_table(solved);
            radiosity::io::export::write_elements(p, &table)?;
            if !quiet {
                eprintln!("  wrote {} ({} elements)", p.display(), table.area.len());
            }
        } else {
            let mesh = radiosity::bake::baked(solved, scene.render.exposure, scene.render.tone_mapping);
            radiosity::io::export::write_mesh(p, &mesh)?;
            if !quiet {
                eprintln!(
                    "  wrote {} ({} triangles, {} objects, baked light as vertex colours)",
                    p.display(),
                    mesh.mesh.triangles.len(),
                    mesh.groups.len()
                );
            }
        }
    }
    Ok(())
}

#[derive(clap::Args)]
pub struct MeshArgs {
    /// Scene (.toml) or model file. Without one, the built-in Cornell box.
    pub scene: Option<PathBuf>,
    /// Output: .glb, .ply, .obj or .stl.
    #[arg(short, long)]
    pub output: PathBuf,
    /// No summary.
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub files: FilesArg,
}

/// `radiosity mesh`: the modeled geometry, triangulated, one group per object, no colours.
pub fn run_mesh(a: &MeshArgs) -> Result<(), Error> {
    MeshFormat::from_path(&a.output)?;
    let mesh = match a.scene.as_deref() {
        // a model is converted as it is: its parts and vertex colours, no camera or light added
        Some(p) if ModelFormat::from_path(p).is_some() => {
            radiosity::io::inputs::check_outputs(&[&a.output], &[p])?;
            let model = radiosity::io::model::read_model_with(p, a.files.files())?;
            let named: Vec<&Path> = model.files.iter().map(PathBuf::as_path).collect();
            radiosity::io::inputs::check_outputs(&[&a.output], &named)?;
            radiosity::io::export::ExportMesh::of_model(&model)
        }
        path => {
            let scene = load_input(path, a.quiet, a.files)?;
            radiosity::io::inputs::check_scene_outputs(&[&a.output], path, &scene)?;
            radiosity::bake::geometry(&surfaces_warned(&scene)?)
        }
    };
    radiosity::io::export::write_mesh(&a.output, &mesh)?;
    if !a.quiet {
        eprintln!(
            "  wrote {} ({} triangles, {} vertices, {} objects)",
            a.output.display(),
            mesh.mesh.triangles.len(),
            mesh.mesh.positions.len(),
            mesh.groups.len()
        );
    }
    Ok(())
}

#[derive(clap::Args)]
pub struct MitsubaArgs {
    /// Scene (.toml) or model file. Without one, the built-in Cornell box.
    pub scene: Option<PathBuf>,
    /// Output folder: scene.xml and meshes/*.ply.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Image size WIDTHxHEIGHT (overrides camera.resolution).
    #[arg(long, value_parser = super::parse_resolution)]
    pub resolution: Option<(u32, u32)>,
    /// No summary.
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub files: FilesArg,
}

/// `radiosity export-mitsuba`.
pub fn run_mitsuba(a: &MitsubaArgs) -> Result<(), Error> {
    let mut scene = load_input(a.scene.as_deref(), a.quiet, a.files)?;
    radiosity::io::inputs::check_scene_outputs(&[&a.output.join("scene.xml")], a.scene.as_deref(), &scene)?;
    let inputs = radiosity::io::inputs::scene_inputs(a.scene.as_deref(), &scene);
    if let Some(input) = radiosity::io::inputs::input_in_folder(&a.output.join("meshes"), &inputs) {
        return Err(Error::Invalid {
            message: format!(
                "the output folder's meshes/ holds the input `{}`, which the export could replace",
                input.display()
            ),
            hint: "export into another folder".into(),
        });
    }
    if let Some((w, h)) = a.resolution {
        scene.camera.width = w;
        scene.camera.height = h;
    }
    let surfaces = surfaces_warned(&scene)?;
    let r = radiosity::io::mitsuba::write_mitsuba(&a.output, &scene.camera, &scene.materials, scene.bands, &surfaces)?;
    for n in &r.notes {
        eprintln!("radiosity: note: {n}");
    }
    if !a.quiet {
        eprintln!(
            "  wrote {} ({} meshes, {} emitters); render it with: mitsuba -D spp=1024 {}",
            a.output.join("scene.xml").display(),
            r.meshes,
            r.emitters,
            a.output.join("scene.xml").display()
        );
    }
    Ok(())
}

#[derive(clap::Args)]
pub struct CompareArgs {
    /// The image to test (.pfm, .exr: linear; .png: decoded from sRGB).
    pub image: PathBuf,
    /// The reference image.
    pub reference: PathBuf,
    /// Compare only where this image (same size) is not black.
    #[arg(long)]
    pub mask: Option<PathBuf>,
    /// ε of the relative error |a − r| / (|r| + ε), in the images' units.
    #[arg(long, default_value_t = 0.01)]
    pub epsilon: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `radiosity compare`.
pub fn run_compare(a: &CompareArgs) -> Result<(), Error> {
    let img = radiosity::compare::read_image(&a.image)?;
    let reference = radiosity::compare::read_image(&a.reference)?;
    let mask = match &a.mask {
        Some(m) => Some(radiosity::compare::read_image(m)?),
        None => None,
    };
    let m = radiosity::compare::compare(&img, &reference, mask.as_ref(), a.epsilon)?;
    if a.json {
        let ch = |c: &radiosity::compare::ChannelError| serde_json::json!({"rmse": c.rmse, "mre": c.mre, "mean_ratio": c.mean_ratio});
        let v = serde_json::json!({
            "pixels": m.pixels, "epsilon": m.epsilon,
            "r": ch(&m.channels[0]), "g": ch(&m.channels[1]), "b": ch(&m.channels[2]), "all": ch(&m.all),
        });
        println!("{v}");
        return Ok(());
    }
    println!(
        "{} against {}: {} pixels, ε = {}",
        a.image.display(),
        a.reference.display(),
        m.pixels,
        m.epsilon
    );
    println!("channel        RMSE        MRE   mean ratio");
    for (name, c) in ["red", "green", "blue", "all"]
        .iter()
        .zip(m.channels.iter().chain(std::iter::once(&m.all)))
    {
        println!(
            "{name:<7} {:>11.6} {:>9.3}% {:>12.5}",
            c.rmse,
            c.mre * 100.0,
            c.mean_ratio
        );
    }
    Ok(())
}
