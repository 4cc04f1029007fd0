//! Scenes: the file format (TOML, version 1), its validation, and the validated [`Scene`] that the
//! rest of the pipeline consumes. Every error names the file, line and column, with a hint.

pub mod format;
mod from_model;
mod grid;
mod load;
mod settings;

pub use format::{FormFactorMethod, RenderMode, SolverMethod, ToneMapping, Visibility};
pub use from_model::{load_scene_or_model, load_scene_or_model_with, scene_from_model, DEFAULT_REFLECTANCE};
pub use grid::{Grid, GridKind};
pub use load::{
    check_material, json_schema, load, load_with, parse_str, parse_str_with, MaterialError, MaterialProperty,
};
pub use settings::{
    band_edges_problem, count_problem, emissivity_problem, AdaptiveSettings, Boundary, FormFactorSettings,
    HierarchicalSettings, RenderSettings, SolverSettings, ThermalSettings, CELSIUS_OFFSET, CLUSTER_ROOTS,
    MAX_BAND_EDGES, MAX_THREADS,
};

use glam::{DAffine3, DVec3};
use std::path::PathBuf;

/// A validated pinhole camera.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    pub eye: DVec3,
    pub look_at: DVec3,
    pub up: DVec3,
    /// Vertical field of view in degrees.
    pub fov_y_deg: f64,
    pub width: u32,
    pub height: u32,
}

/// A validated Lambertian material with one value per band.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    pub name: String,
    /// ρ per band, each in [0, 1).
    pub reflectance: Vec<f64>,
    /// Radiant exitance E per band, each ≥ 0.
    pub emission: Vec<f64>,
    pub two_sided: bool,
}

/// A validated shape, in object space (before the object's transform).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Planar polygon, counter-clockwise seen from its front; at least 3 vertices, non-zero area.
    Polygon { vertices: Vec<DVec3> },
    /// Axis-aligned box with min < max on every axis.
    Box { min: DVec3, max: DVec3, inward: bool },
    /// Triangle mesh (already read from its file); triangles counter-clockwise seen from the front.
    Mesh {
        source: PathBuf,
        /// The files the mesh file names that its reader opened (an OBJ's MTL, a glTF's buffers
        /// and images): inputs too.
        named_files: Vec<PathBuf>,
        positions: Vec<DVec3>,
        triangles: Vec<[u32; 3]>,
    },
    /// A shape of the modeling kit (docs/modeling.md), tessellated by `modeling::build`. Boxed:
    /// a generator holds compiled expressions (about 116 KiB inline), and every object of a
    /// scene would otherwise be that large (a 5,120-face view-factor mesh is 5,120 objects).
    Generated {
        generator: Box<crate::modeling::generator::Generator>,
        tolerance: crate::modeling::tessellate::Tolerance,
    },
    /// Implicit surface: the zero set of a built-in field, meshed over the box `lo`–`hi`.
    Implicit {
        field: crate::modeling::implicit::Field,
        lo: DVec3,
        hi: DVec3,
        detail: crate::modeling::implicit::Detail,
    },
    /// Constructive solid geometry of closed solids, each placed by its own transform in this
    /// object's space (their materials are this object's).
    Csg {
        operation: crate::modeling::csg::Operation,
        operands: Vec<Object>,
    },
}

/// A validated object.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    pub name: String,
    /// Index into [`Scene::materials`].
    pub material: usize,
    pub shape: Shape,
    /// Object-to-world transform (scale, then rotate, then translate).
    pub transform: DAffine3,
    /// Largest element edge for this object, if it overrides the scene's.
    pub element_size: Option<f64>,
}

/// A validated scene, ready for [`crate::modeling::build`].
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub camera: Camera,
    /// Number of colour bands (every material has this many values).
    pub bands: usize,
    pub materials: Vec<Material>,
    pub objects: Vec<Object>,
    /// Scene-wide largest element edge; `None`: 1/20 of the bounding diagonal.
    pub element_size: Option<f64>,
    pub form_factors: FormFactorSettings,
    pub solver: SolverSettings,
    pub hierarchical: HierarchicalSettings,
    /// Adaptive subdivision for the dense solvers.
    pub adaptive: AdaptiveSettings,
    pub render: RenderSettings,
    /// The thermal model (`radiosity thermal`).
    pub thermal: ThermalSettings,
    /// The unit of length and the photometric luminaires.
    pub photometric: Photometric,
}

/// A scene's photometric part: the unit of its lengths and its luminaires.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Photometric {
    /// The unit the scene states (`unit = "mm"`), if any.
    pub unit: Option<format::LengthUnit>,
    /// Luminaires from photometric files, placed.
    pub luminaires: Vec<crate::photometry::luminaire::Luminaire>,
    /// Calculation grids (`[[grids]]`), reported by `radiosity illuminance`.
    pub grids: Vec<Grid>,
}

impl Photometric {
    /// Metres in one scene unit: the stated unit's, else 1 (scene units taken as metres).
    pub fn metres_per_unit(&self) -> f64 {
        self.unit.map_or(1.0, |u| u.metres())
    }
}

/// One-sided grey polygons as objects (one each, material 0) and their one material: what the
/// form-factor and view-factor tools mesh.
pub fn polygon_objects(polygons: Vec<(String, Vec<DVec3>)>) -> (Vec<Object>, Vec<Material>) {
    let materials = vec![Material {
        name: "grey".into(),
        reflectance: vec![0.5],
        emission: vec![0.0],
        two_sided: false,
    }];
    let objects = polygons
        .into_iter()
        .map(|(name, vertices)| Object {
            name,
            material: 0,
            shape: Shape::Polygon { vertices },
            transform: DAffine3::IDENTITY,
            element_size: None,
        })
        .collect();
    (objects, materials)
}

impl Scene {
    /// A scene of one-sided grey polygons (one object each, [`polygon_objects`]) with a
    /// placeholder camera.
    pub fn of_polygons(
        polygons: Vec<(String, Vec<DVec3>)>,
        element_size: f64,
        form_factors: FormFactorSettings,
    ) -> Scene {
        let (objects, materials) = polygon_objects(polygons);
        Scene {
            camera: Camera {
                eye: DVec3::Z,
                look_at: DVec3::ZERO,
                up: DVec3::Y,
                fov_y_deg: 45.0,
                width: 1,
                height: 1,
            },
            bands: 1,
            materials,
            objects,
            element_size: Some(element_size),
            form_factors,
            solver: SolverSettings::default(),
            hierarchical: Default::default(),
            adaptive: Default::default(),
            render: RenderSettings::default(),
            thermal: ThermalSettings::default(),
            photometric: Default::default(),
        }
    }

    /// The mesh files its objects were read from and the files those name that were opened
    /// (an OBJ's MTL, a glTF's buffers and images), once each: the inputs that an output must
    /// not replace ([`crate::io::inputs`]).
    pub fn mesh_files(&self) -> Vec<&std::path::Path> {
        let mut files: Vec<&std::path::Path> = Vec::new();
        for o in &self.objects {
            if let Shape::Mesh {
                source, named_files, ..
            } = &o.shape
            {
                for f in std::iter::once(source).chain(named_files) {
                    if !files.contains(&f.as_path()) {
                        files.push(f);
                    }
                }
            }
        }
        files
    }
}

/// The Cornell box as measured (examples/cornell-box.toml), built into the library.
pub const CORNELL_BOX_TOML: &str = include_str!("../../../../examples/cornell-box.toml");

/// The built-in Cornell box scene.
pub fn cornell_box() -> Scene {
    parse_str(CORNELL_BOX_TOML, "cornell-box.toml", None).expect("built-in Cornell box is valid")
}
