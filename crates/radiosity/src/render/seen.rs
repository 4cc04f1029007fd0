//! Which surface each pixel sees: a ray from the camera through the pixel's centre to the
//! closest front side it hits, for images of values that belong to whole surfaces (the
//! temperature or heat flux of `radiosity thermal --image`). Pixels that see nothing, or the
//! back of a one-sided surface, see `None`.

use crate::error::Result;
use crate::geometry::Bvh;
use crate::modeling::Surfaces;
use crate::render::CameraRays;
use crate::scene::Camera;
use rayon::prelude::*;

/// The index (into `surfaces.surfaces`) of the surface each pixel's centre sees, row by row
/// from the top-left; `None` for the background and the backs of one-sided surfaces.
pub fn surfaces_seen(camera: &Camera, surfaces: &Surfaces) -> Result<Vec<Option<usize>>> {
    let cam = CameraRays::new(camera)?;
    // the front sides; a two-sided polygon's back surface follows its front one in the list
    let (tris, tags) = surfaces.front_triangles(|i, _| i as u32);
    let bvh = Bvh::build(&tris, &tags);
    let eps = 1e-9 * surfaces.diagonal.max(1e-300);
    let (w, h) = (camera.width as usize, camera.height as usize);
    Ok((0..w * h)
        .into_par_iter()
        .map(|p| {
            let (o, d) = cam.ray((p % w) as f64 + 0.5, (p / w) as f64 + 0.5);
            let hit = bvh.closest_hit(o, d, eps, f64::INFINITY, &[])?;
            let front = bvh.tag(hit.prim) as usize;
            if hit.front {
                return Some(front);
            }
            let s = &surfaces.surfaces[front];
            surfaces.two_sided[s.geometry as usize].then_some(front + 1)
        })
        .collect())
}

/// Per pixel (row by row from the top-left), the value of the surface it sees (`values`: one
/// per surface of `surfaces`); NaN where it sees none.
pub fn surface_pixels(camera: &Camera, surfaces: &Surfaces, values: &[f64]) -> Result<Vec<f64>> {
    if values.len() != surfaces.surfaces.len() {
        return Err(crate::error::Error::Invalid {
            message: format!("{} values for {} surfaces", values.len(), surfaces.surfaces.len()),
            hint: "give one value per surface".into(),
        });
    }
    Ok(surfaces_seen(camera, surfaces)?
        .into_iter()
        .map(|s| s.map_or(f64::NAN, |s| values[s]))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn a_pixel_sees_the_front_of_the_surface_before_it() {
        let square = |z: f64| {
            vec![
                DVec3::new(-1.0, -1.0, z),
                DVec3::new(1.0, -1.0, z),
                DVec3::new(1.0, 1.0, z),
                DVec3::new(-1.0, 1.0, z),
            ]
        };
        let (objects, materials) =
            crate::scene::polygon_objects(vec![("near".into(), square(0.0)), ("far".into(), square(-1.0))]);
        let surfaces = crate::modeling::build(&objects, &materials, Some(10.0)).unwrap();
        let camera = |z: f64| Camera {
            eye: DVec3::new(0.0, 0.0, z),
            look_at: DVec3::ZERO,
            up: DVec3::Y,
            fov_y_deg: 10.0,
            width: 4,
            height: 3,
        };
        let seen = surfaces_seen(&camera(2.0), &surfaces).unwrap();
        assert_eq!(seen.len(), 12);
        assert!(seen.iter().all(|s| *s == Some(0)), "{seen:?}");
        // from behind: the back of one-sided squares is not seen
        assert!(surfaces_seen(&camera(-3.0), &surfaces)
            .unwrap()
            .iter()
            .all(Option::is_none));
    }
    #[test]
    fn each_pixel_gets_the_value_of_the_surface_it_sees_and_nan_for_none() {
        let square = |x0: f64, x1: f64| {
            vec![
                DVec3::new(x0, -1.0, 0.0),
                DVec3::new(x1, -1.0, 0.0),
                DVec3::new(x1, 1.0, 0.0),
                DVec3::new(x0, 1.0, 0.0),
            ]
        };
        let (objects, materials) = crate::scene::polygon_objects(vec![
            ("left".into(), square(-1.0, 0.0)),
            ("right".into(), square(0.0, 1.0)),
        ]);
        let surfaces = crate::modeling::build(&objects, &materials, Some(10.0)).unwrap();
        // 90°, 4 × 3 from 2 above: the pixel centres are at x = ±0.67, ±2.0 and y = 0, ±1.33 on
        // the plane, so only the middle row's two inner pixels see a square
        let camera = Camera {
            eye: DVec3::new(0.0, 0.0, 2.0),
            look_at: DVec3::ZERO,
            up: DVec3::Y,
            fov_y_deg: 90.0,
            width: 4,
            height: 3,
        };
        let px = surface_pixels(&camera, &surfaces, &[300.0, 500.0]).unwrap();
        let shown: Vec<String> = px.iter().map(|v| format!("{v}")).collect();
        assert_eq!(
            shown,
            ["NaN", "NaN", "NaN", "NaN", "NaN", "300", "500", "NaN", "NaN", "NaN", "NaN", "NaN"],
            "{px:?}"
        );
        let e = surface_pixels(&camera, &surfaces, &[300.0]).unwrap_err().to_string();
        assert!(e.contains("1 values for 2 surfaces"), "{e}");
    }
}
