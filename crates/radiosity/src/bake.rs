//! Baking: the modeled geometry, or a solved scene's light, as triangle meshes grouped per object
//! (for [`crate::io::export::write_mesh`]), and per-element tables (for
//! [`crate::io::export::write_elements`]).

use crate::geometry::polygon::triangulate;
use crate::io::export::{ElementTable, ExportMesh};
use crate::mesh::{vertex_values, Elements};
use crate::modeling::trimesh::TriMesh;
use crate::modeling::Surfaces;
use crate::pipeline::Solved;
use crate::render::tone_map;
use crate::scene::ToneMapping;

/// Surfaces in object order (stable), so that each object's triangles are consecutive.
fn by_object(surfaces: &Surfaces) -> Vec<usize> {
    let mut order: Vec<usize> = (0..surfaces.surfaces.len()).collect();
    order.sort_by_key(|&s| surfaces.surfaces[s].object);
    order
}

/// Pushes a group for `object` if triangles were added since `start`.
fn close_group(out: &mut ExportMesh, surfaces: &Surfaces, object: Option<usize>, start: usize) {
    if let Some(o) = object {
        let end = out.mesh.triangles.len();
        if end > start {
            out.groups.push((surfaces.objects[o].clone(), start..end));
        }
    }
}

/// The modeled geometry: every surface's front polygon triangulated (the back of a two-sided
/// polygon is left out: it is the same geometry), one group per object, no colours.
pub fn geometry(surfaces: &Surfaces) -> ExportMesh {
    let mut out = ExportMesh::default();
    let mut current: Option<usize> = None;
    let mut start = 0;
    for s in by_object(surfaces) {
        let surf = &surfaces.surfaces[s];
        if surf.back {
            continue;
        }
        if current != Some(surf.object) {
            close_group(&mut out, surfaces, current, start);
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
    close_group(&mut out, surfaces, current, start);
    out
}

/// The element mesh as triangles for display: every element (both sides of a two-sided polygon,
/// each with its own light) as one or two triangles, vertices shared within a surface, surfaces in
/// object order (one group per object), and each element's edges once.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ElementMesh {
    pub mesh: TriMesh,
    /// The element-mesh vertex ([`Elements::vertices`]) each output vertex copies.
    pub source: Vec<u32>,
    /// Element edges as output vertex pairs (each edge once per surface).
    pub edges: Vec<[u32; 2]>,
    pub groups: Vec<(String, std::ops::Range<usize>)>,
}

/// Lays out the elements of `surfaces` as an [`ElementMesh`].
pub fn element_mesh(surfaces: &Surfaces, el: &Elements) -> ElementMesh {
    let mut out = ExportMesh::default();
    let mut source = Vec::new();
    let mut edges = Vec::new();
    let mut seen = std::collections::HashSet::new();
    let mut remap = vec![u32::MAX; el.vertices.len()];
    let mut current: Option<usize> = None;
    let mut start = 0;
    for s in by_object(surfaces) {
        let object = surfaces.surfaces[s].object;
        if current != Some(object) {
            close_group(&mut out, surfaces, current, start);
            current = Some(object);
            start = out.mesh.triangles.len();
        }
        let range = el.surface_start[s] as usize..el.surface_start[s + 1] as usize;
        for i in range {
            let c = el.corners[i];
            let corners = if el.is_triangle(i) { 3 } else { 4 };
            let mut k = [0u32; 4];
            for (slot, &v) in k.iter_mut().zip(&c[..corners]) {
                if remap[v as usize] == u32::MAX {
                    remap[v as usize] = out.mesh.positions.len() as u32;
                    out.mesh.positions.push(el.vertices[v as usize]);
                    source.push(v);
                }
                *slot = remap[v as usize];
            }
            out.mesh.triangles.push([k[0], k[1], k[2]]);
            if corners == 4 {
                out.mesh.triangles.push([k[0], k[2], k[3]]);
            }
            for e in 0..corners {
                let (a, b) = (k[e], k[(e + 1) % corners]);
                if seen.insert((a.min(b), a.max(b))) {
                    edges.push([a, b]);
                }
            }
        }
    }
    close_group(&mut out, surfaces, current, start);
    ElementMesh {
        mesh: out.mesh,
        source,
        edges,
        groups: out.groups,
    }
}

/// Display radiance per element vertex: `display` (B per element and band) interpolated to the
/// vertices as the renderer does, over π.
pub fn vertex_radiance(el: &Elements, exposed: &[f64], display: &[f64]) -> Vec<f64> {
    vertex_values(el, display, exposed)
        .into_iter()
        .map(|b| b / std::f64::consts::PI)
        .collect()
}

/// The solved light as vertex colours on the element mesh ([`element_mesh`]). Colours are what
/// the image shows: radiance B/π interpolated to the vertices, times 2^exposure, tone-mapped to
/// linear [0, 1] (grey for one band).
pub fn baked(solved: &Solved, exposure: f64, tone: ToneMapping) -> ExportMesh {
    let display = solved.solution.display_radiosity(&solved.elements);
    baked_values(
        &solved.surfaces,
        &solved.elements,
        &solved.form_factors.exposed,
        &display,
        exposure,
        tone,
    )
}

/// [`baked`] of any display values (B per element and band), say an intermediate solution.
pub fn baked_values(
    surfaces: &Surfaces,
    el: &Elements,
    exposed: &[f64],
    display: &[f64],
    exposure: f64,
    tone: ToneMapping,
) -> ExportMesh {
    let bands = el.bands;
    let radiance = vertex_radiance(el, exposed, display);
    let scale = 2f64.powf(exposure);
    let layout = element_mesh(surfaces, el);
    let colors = layout
        .source
        .iter()
        .map(|&v| {
            let v = v as usize;
            let at = |b: usize| tone_map((radiance[v * bands + b.min(bands - 1)] * scale) as f32, tone);
            if bands >= 3 {
                [at(0), at(1), at(2)]
            } else {
                [at(0); 3]
            }
        })
        .collect();
    ExportMesh {
        mesh: layout.mesh,
        colors: Some(colors),
        groups: layout.groups,
    }
}

/// Per-element data of a solved scene: object, area, normal, centroid and B per band (the
/// solution itself, not tone-mapped).
pub fn element_table(solved: &Solved) -> ElementTable {
    let el = &solved.elements;
    ElementTable {
        objects: solved.surfaces.objects.clone(),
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
