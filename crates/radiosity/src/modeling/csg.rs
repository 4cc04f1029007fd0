//! Constructive solid geometry: union, difference and intersection of closed triangle meshes.
//!
//! The Booleans are those of Manifold (Lalish et al.; the algorithm of Smith & Dodgson, "A
//! topologically robust algorithm for Boolean operations on polyhedral shapes using approximate
//! arithmetic", 2007), through `manifold-rust`, its pure-Rust port: exact symbolic perturbation
//! keeps the result a closed 2-manifold whatever the coincidences of the inputs. This module
//! only checks the inputs (closed, consistently oriented, enclosing a positive volume — a
//! failure names the object), converts between [`TriMesh`] and Manifold's MeshGL (positions in
//! f64, so nothing is rounded on the way), and applies OpenSCAD's n-ary meaning: a union or
//! intersection of all operands, or the first minus all the others.

use super::trimesh::TriMesh;
use crate::error::{Error, Result};
use glam::DVec3;
use manifold_rust::manifold::Manifold;
use manifold_rust::types::{MeshGLP, OpType};
use rayon::prelude::*;
use std::borrow::Cow;

/// A CSG operation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Operation {
    /// Everything inside any operand.
    Union,
    /// Inside the first operand and outside all the others.
    Difference,
    /// Inside every operand.
    Intersection,
}

impl Operation {
    /// The name used in scene files.
    pub fn as_str(self) -> &'static str {
        match self {
            Operation::Union => "union",
            Operation::Difference => "difference",
            Operation::Intersection => "intersection",
        }
    }
}

/// Checks that `mesh` is a solid CSG can use, naming `object` when it is not. Vertices closer
/// than 1e-9 of the mesh's size are merged first (so a triangle soup of a closed surface, as
/// STL files are, passes).
/// Returns the mesh itself when it is already a solid, the welded copy otherwise.
pub fn check_solid<'m>(object: &str, mesh: &'m TriMesh) -> Result<Cow<'m, TriMesh>> {
    // the common case, a closed mesh with shared vertices, needs no copy nor weld
    if is_closed(mesh) && mesh.positions.iter().all(|p| p.is_finite()) && mesh.volume() > 0.0 {
        return Ok(Cow::Borrowed(mesh));
    }
    let mut m = mesh.clone();
    let Some((lo, hi)) = m.bounds() else {
        return Err(Error::Object {
            object: object.to_string(),
            message: "CSG operand is empty".into(),
            hint: "give a closed mesh with at least four triangles".into(),
        });
    };
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(Error::Object {
            object: object.to_string(),
            message: "CSG operand has a vertex that is not a finite point".into(),
            hint: "check the mesh's coordinates".into(),
        });
    }
    m.weld((hi - lo).length() * 1e-9);
    if let Err(e) = m.check_closed() {
        return Err(Error::Object {
            object: object.to_string(),
            message: format!("CSG needs closed meshes, but this one is not: {e}"),
            hint: "CSG operands must be solids: closed, consistently oriented triangle meshes in which \
                   every edge joins exactly two triangles (a box, an implicit surface, a closed OBJ mesh or \
                   another csg); a polygon or an open mesh has no inside"
                .into(),
        });
    }
    let volume = m.volume();
    if volume <= 0.0 {
        return Err(Error::Object {
            object: object.to_string(),
            message: format!("CSG operand is inside out (its enclosed volume is {volume:.4e}, not positive)"),
            hint: "its triangles must run counter-clockwise seen from outside; a box with `inward = true` or a \
                   mirroring transform turns a solid inside out"
                .into(),
        });
    }
    Ok(Cow::Owned(m))
}

/// Whether every directed edge occurs once and its reverse once (what
/// [`TriMesh::check_closed`] checks, by sorting instead of hashing: a fast yes, and `false` sends
/// the caller to the slower check that says what is wrong).
fn is_closed(mesh: &TriMesh) -> bool {
    let n = mesh.positions.len() as u64;
    let mut edges: Vec<u64> = mesh
        .triangles
        .par_iter()
        .flat_map_iter(|t| (0..3).map(move |k| (u64::from(t[k]) << 32) | u64::from(t[(k + 1) % 3])))
        .collect();
    if edges.par_iter().any(|&e| e >> 32 >= n || e & 0xffff_ffff >= n) {
        return false;
    }
    edges.par_sort_unstable();
    edges.windows(2).all(|w| w[0] != w[1])
        && edges
            .par_iter()
            .all(|&e| edges.binary_search(&e.rotate_right(32)).is_ok())
}

fn to_manifold(object: &str, mesh: &TriMesh) -> Result<Manifold> {
    let gl = MeshGLP::<f64, u32> {
        num_prop: 3,
        vert_properties: mesh.positions.iter().flat_map(|p| p.to_array()).collect(),
        tri_verts: mesh.triangles.iter().flatten().copied().collect(),
        ..Default::default()
    };
    let m = Manifold::from_mesh_glp(&gl);
    let status = m.status();
    if status != manifold_rust::types::Error::NoError {
        return Err(Error::Object {
            object: object.to_string(),
            message: format!("the CSG library rejects this mesh: {status:?}"),
            hint: "CSG operands must be closed 2-manifolds: every edge joins exactly two triangles and every \
                   vertex has one fan of triangles around it"
                .into(),
        });
    }
    Ok(m)
}

fn from_manifold(m: &Manifold) -> TriMesh {
    let gl = m.get_mesh_glp::<f64, u32>(-1);
    let stride = gl.num_prop as usize;
    let positions = gl
        .vert_properties
        .chunks_exact(stride)
        .map(|p| DVec3::new(p[0], p[1], p[2]))
        .collect();
    let triangles = gl.tri_verts.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
    TriMesh::new(positions, triangles)
}

/// Applies `operation` to the named operands (`(name, mesh)`, at least one): the union or the
/// intersection of all, or the first minus all the others. The result is closed and faces
/// outward; it may be empty (two disjoint solids intersected).
///
/// ```
/// use radiosity::modeling::{csg, trimesh::TriMesh};
/// use glam::DVec3;
/// let cube = |lo: DVec3| {
///     let faces = radiosity::modeling::box_faces(lo, lo + DVec3::ONE, false);
///     let mut m = TriMesh::default();
///     for f in faces {
///         let base = m.positions.len() as u32;
///         m.positions.extend(f);
///         m.triangles.extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
///     }
///     m
/// };
/// let r = csg::boolean(csg::Operation::Union, &[("a", cube(DVec3::ZERO)), ("b", cube(DVec3::splat(0.5)))]).unwrap();
/// assert!((r.volume() - (2.0 - 0.125)).abs() < 1e-12);
/// ```
pub fn boolean(operation: Operation, operands: &[(&str, TriMesh)]) -> Result<TriMesh> {
    // Step: check and convert every operand, naming the first that is not a solid
    let solids = operands
        .iter()
        .map(|(name, mesh)| check_solid(name, mesh).and_then(|m| to_manifold(name, &m)))
        .collect::<Result<Vec<_>>>()?;
    let Some(first) = solids.first() else {
        return Ok(TriMesh::default());
    };
    if solids.len() == 1 {
        return Ok(from_manifold(first));
    }

    // Step: the Boolean (Manifold's batch operations balance the tree of pairwise operations)
    let op = match operation {
        Operation::Union => OpType::Add,
        Operation::Difference => OpType::Subtract,
        Operation::Intersection => OpType::Intersect,
    };
    let result = Manifold::batch_boolean(&solids, op);
    let status = result.status();
    if status != manifold_rust::types::Error::NoError {
        let names: Vec<&str> = operands.iter().map(|(n, _)| *n).collect();
        return Err(Error::Object {
            object: names.join(", "),
            message: format!("the CSG {} failed: {status:?}", operation.as_str()),
            hint: "check that the operands are closed and do not intersect themselves".into(),
        });
    }
    Ok(from_manifold(&result))
}
