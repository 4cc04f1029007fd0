//! A scene made of a model alone (`radiosity render model.glb`): one object per part, the
//! file's materials and camera, or a framing camera and a head light where the file has none.

use super::{Camera, Material, Object, Scene, Shape};
use crate::error::{Error, Result};
use crate::io::model::{read_model_with, Model, ModelFormat, ReferencedFiles};
use glam::DVec3;
use std::path::Path;

/// Reflectance of parts that have no material (PLY, STL, OBJ without MTL): Blender's default
/// diffuse grey.
pub const DEFAULT_REFLECTANCE: f64 = 0.8;

/// A scene file (.toml) or a model file (.obj, .gltf, .glb, .ply, .stl: made a scene by
/// [`scene_from_model`]), with the notes of what was added to a model. The files a model names
/// must be in its folder or below.
pub fn load_scene_or_model(path: &Path) -> Result<(Scene, Vec<String>)> {
    load_scene_or_model_with(path, ReferencedFiles::default())
}

/// [`load_scene_or_model`], with the files that models name taken as `files` says.
pub fn load_scene_or_model_with(path: &Path, files: ReferencedFiles) -> Result<(Scene, Vec<String>)> {
    if ModelFormat::from_path(path).is_none() {
        return Ok((crate::scene::load_with(path, files)?, Vec::new()));
    }
    let model = read_model_with(path, files)?;
    scene_from_model(&model, path)
}

/// A scene made of a model alone, for `radiosity render model.glb`: one object per part, the
/// file's materials, the file's camera or one that frames the model, and a head light if nothing
/// emits. Returns the scene and what was added, to tell the user.
///
/// The framing camera looks at the centre of the bounding box from the front-right and above
/// (glTF's +z is the front, +y up), 40° vertical field of view, far enough that the bounding
/// sphere fits the frame. The head light is a square (side: the sphere's radius) just behind the
/// camera, facing the model, whose radiance is set so that a surface at the model's centre facing
/// it receives an irradiance of π: a white surface there shows its reflectance as its radiance.
pub fn scene_from_model(model: &Model, source: &Path) -> Result<(Scene, Vec<String>)> {
    let mut notes = model.notes.clone();
    let mut materials: Vec<Material> = model
        .materials
        .iter()
        .map(|m| Material {
            name: m.name.clone(),
            reflectance: m.reflectance.to_vec(),
            emission: m.radiance.map(|l| l * std::f64::consts::PI).to_vec(),
            two_sided: m.two_sided,
        })
        .collect();
    let mut default_material = None;
    let mut objects = Vec::with_capacity(model.parts.len() + 1);
    for part in &model.parts {
        let material = match part.material {
            Some(k) if k < materials.len() => k,
            _ => *default_material.get_or_insert_with(|| {
                materials.push(Material {
                    name: "default".into(),
                    reflectance: vec![DEFAULT_REFLECTANCE; 3],
                    emission: vec![0.0; 3],
                    two_sided: false,
                });
                materials.len() - 1
            }),
        };
        objects.push(Object {
            name: part.name.clone(),
            material,
            shape: Shape::Mesh {
                source: source.to_path_buf(),
                named_files: model.files.clone(),
                positions: part.mesh.positions.clone(),
                triangles: part.mesh.triangles.clone(),
            },
            transform: glam::DAffine3::IDENTITY,
            element_size: None,
        });
    }
    // Step: bounds
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for p in model.parts.iter().flat_map(|p| &p.mesh.positions) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let centre = (lo + hi) / 2.0;
    let radius = (hi - lo).length() / 2.0;
    if !(radius > 0.0 && radius.is_finite()) {
        return Err(Error::Invalid {
            message: format!(
                "the model in {} has no extent (all its vertices coincide)",
                source.display()
            ),
            hint: "check the file's vertices".into(),
        });
    }
    // Step: camera
    let camera = model_camera(model, centre, radius, &mut notes);
    // Step: a head light if nothing emits
    let emits = model.parts.iter().any(|p| {
        p.material
            .is_some_and(|k| materials[k].emission.iter().any(|&e| e > 0.0))
    });
    if !emits {
        add_head_light(&camera, centre, radius, &mut materials, &mut objects, &mut notes);
    }
    Ok((
        Scene {
            camera,
            bands: 3,
            materials,
            objects,
            element_size: None,
            form_factors: Default::default(),
            solver: Default::default(),
            hierarchical: Default::default(),
            adaptive: Default::default(),
            render: Default::default(),
            thermal: Default::default(),
            photometric: Default::default(),
        },
        notes,
    ))
}

/// The file's camera (its aspect ratio kept at 640 pixels wide), or one that frames the bounding
/// sphere (`centre`, `radius`) from the front-right and above; what was done goes to `notes`.
fn model_camera(model: &Model, centre: DVec3, radius: f64, notes: &mut Vec<String>) -> Camera {
    let (width, height) = (640u32, 480u32);
    match &model.camera {
        Some(c) => {
            let h = c
                .aspect
                .map_or(height, |a| ((width as f64 / a).round() as u32).clamp(1, 16384));
            notes.push(format!(
                "camera: the file's, {:.1}° vertical field of view",
                c.fov_y_deg
            ));
            Camera {
                eye: c.eye,
                look_at: c.look_at,
                up: c.up,
                fov_y_deg: c.fov_y_deg,
                width,
                height: h,
            }
        }
        None => {
            let fov = 40.0f64;
            let dir = DVec3::new(0.35, 0.45, 1.0).normalize();
            let distance = 1.05 * radius / (fov.to_radians() / 2.0).sin();
            let eye = centre + dir * distance;
            notes.push(format!(
                "the file has no camera: framed the model from ({:.4}, {:.4}, {:.4}) looking at its centre ({:.4}, {:.4}, {:.4}), {fov}° field of view",
                eye.x, eye.y, eye.z, centre.x, centre.y, centre.z
            ));
            Camera {
                eye,
                look_at: centre,
                up: DVec3::Y,
                fov_y_deg: fov,
                width,
                height,
            }
        }
    }
}

/// A head light behind `camera`, facing the model, bright enough that a surface at the model's
/// centre facing it receives an irradiance of π.
fn add_head_light(
    camera: &Camera,
    centre: DVec3,
    radius: f64,
    materials: &mut Vec<Material>,
    objects: &mut Vec<Object>,
    notes: &mut Vec<String>,
) {
    let forward = (camera.look_at - camera.eye).normalize();
    let right = forward.cross(camera.up).normalize();
    let up = right.cross(forward);
    let side = radius;
    let c = camera.eye - forward * (1e-3 * radius);
    let h = side / 2.0;
    // counter-clockwise seen from the model (its front faces along `forward`)
    let quad = vec![
        c - right * h - up * h,
        c - right * h + up * h,
        c + right * h + up * h,
        c + right * h - up * h,
    ];
    let d = (centre - c).length();
    let a2 = side * side / std::f64::consts::PI; // radius² of the disc of equal area
    let form_factor = a2 / (d * d + a2);
    let radiance = 1.0 / form_factor;
    materials.push(Material {
        name: "head light".into(),
        reflectance: vec![0.0; 3],
        emission: vec![std::f64::consts::PI * radiance; 3],
        two_sided: false,
    });
    objects.push(Object {
        name: "head light".into(),
        material: materials.len() - 1,
        shape: Shape::Polygon { vertices: quad },
        transform: glam::DAffine3::IDENTITY,
        element_size: None,
    });
    notes.push(format!(
        "nothing in the file emits light: added a head light behind the camera ({side:.4} square, radiance {radiance:.4})"
    ));
}
