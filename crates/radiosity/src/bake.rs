//! Baking: the modeled geometry, or a solved scene's light, as triangle meshes grouped per object
//! (for [`crate::io::export::write_mesh`]), and per-element tables (for
//! [`crate::io::export::write_elements`]).

use crate::geometry::polygon::triangulate;
use crate::io::export::{ElementTable, ExportMesh};
use crate::mesh::vertex_values;
use crate::modeling::trimesh::TriMesh;
use crate::modeling::Surfaces;
use crate::pipeline::Solved;
use crate::render::tone_map;
use crate::scene::{Scene, ToneMapping};

/// Surfaces in object order (stable), so that each object's triangles are consecutive.
fn by_object(surfaces: &Surfaces) -> Vec<usize> {
    let mut order: Vec<usize> = (0..surfaces.surfaces.len()).collect();
    order.sort_by_key(|&s| surfaces.surfaces[s].object);
    order
}

/// Pushes a group for `object` if triangles were added since `start`.
fn close_group(out: &mut ExportMesh, scene: &Scene, object: Option<usize>, start: usize) {
    if let Some(o) = object {
        let end = out.mesh.triangles.len();
        if end > start {
            out.groups.push((scene.objects[o].name.clone(), start..end));
        }
    }
}

/// The modeled geometry: every surface's front polygon triangulated (the back of a two-sided
/// polygon is left out: it is the same geometry), one group per object, no colours.
pub fn geometry(scene: &Scene, surfaces: &Surfaces) -> ExportMesh {
    let mut out = ExportMesh::default();
    let mut current: Option<usize> = None;
    let mut start = 0;
    for s in by_object(surfaces) {
        let surf = &surfaces.surfaces[s];
        if surf.back {
            continue;
        }
        if current != Some(surf.object) {
            close_group(&mut out, scene, current, start);
            current = Some(surf.object);
            start = out.mesh.triangles.len();
        }
        let Some(tris) = triangulate(&surf.polygon) else {
            continue;
        };
        let base = out.mesh.positions.len() as u32;
        out.mesh.positions.extend_from_slice(&surf.polygon);
        out.mesh.triangles.extend(
            tris.iter()
                .map(|t| [base + t[0] as u32, base + t[1] as u32, base + t[2] as u32]),
        );
    }
    close_group(&mut out, scene, current, start);
    out
}

/// Display radiance per element vertex (B/π interpolated as the renderer does), per band.
fn vertex_radiance(solved: &Solved) -> Vec<f64> {
    let el = &solved.elements;
    let display = solved.solution.display_radiosity(el);
    vertex_values(el, &display, &solved.form_factors.exposed)
        .into_iter()
        .map(|b| b / std::f64::consts::PI)
        .collect()
}

/// The solved light as vertex colours on the element mesh: every element (both sides of a
/// two-sided polygon, each with its own light) as one or two triangles, vertices shared within a
/// surface, one group per object. Colours are what the image shows: radiance B/π interpolated
/// to the vertices, times 2^exposure, tone-mapped to linear [0, 1] (grey for one band).
pub fn baked(scene: &Scene, solved: &Solved, exposure: f64, tone: ToneMapping) -> ExportMesh {
    let el = &solved.elements;
    let bands = el.bands;
    let radiance = vertex_radiance(solved);
    let scale = 2f64.powf(exposure);
    let color = |v: usize| -> [f32; 3] {
        let at = |b: usize| tone_map((radiance[v * bands + b.min(bands - 1)] * scale) as f32, tone);
        if bands >= 3 {
            [at(0), at(1), at(2)]
        } else {
            [at(0); 3]
        }
    };
    let mut out = ExportMesh {
        colors: Some(Vec::new()),
        ..Default::default()
    };
    let mut colors = Vec::new();
    let mut remap = vec![u32::MAX; el.vertices.len()];
    let mut current: Option<usize> = None;
    let mut start = 0;
    for s in by_object(&solved.surfaces) {
        let object = solved.surfaces.surfaces[s].object;
        if current != Some(object) {
            close_group(&mut out, scene, current, start);
            current = Some(object);
            start = out.mesh.triangles.len();
        }
        let range = el.surface_start[s] as usize..el.surface_start[s + 1] as usize;
        let mut vertex = |v: u32, mesh: &mut TriMesh| -> u32 {
            if remap[v as usize] == u32::MAX {
                remap[v as usize] = mesh.positions.len() as u32;
                mesh.positions.push(el.vertices[v as usize]);
                colors.push(color(v as usize));
            }
            remap[v as usize]
        };
        for i in range {
            let c = el.corners[i];
            let k: Vec<u32> = c.iter().map(|&v| vertex(v, &mut out.mesh)).collect();
            out.mesh.triangles.push([k[0], k[1], k[2]]);
            if !el.is_triangle(i) {
                out.mesh.triangles.push([k[0], k[2], k[3]]);
            }
        }
    }
    close_group(&mut out, scene, current, start);
    out.colors = Some(colors);
    out
}

/// Per-element data of a solved scene: object, area, normal, centroid and B per band (the
/// solution itself, not tone-mapped).
pub fn element_table(scene: &Scene, solved: &Solved) -> ElementTable {
    let el = &solved.elements;
    ElementTable {
        objects: scene.objects.iter().map(|o| o.name.clone()).collect(),
        object: el
            .surface
            .iter()
            .map(|&s| solved.surfaces.surfaces[s as usize].object as u32)
            .collect(),
        area: el.area.clone(),
        normal: el.normal.clone(),
        centroid: el.centroid.clone(),
        values: solved.solution.display_radiosity(el),
        bands: el.bands,
    }
}
