use super::*;
use glam::DVec3;
use std::f64::consts::PI;

/// A square light of half side `s` at height `c`, centred over the origin, facing down.
fn light(s: f64, c: f64) -> Luminaire {
    let poly = vec![
        DVec3::new(-s, c, -s),
        DVec3::new(s, c, -s),
        DVec3::new(s, c, s),
        DVec3::new(-s, c, s),
    ];
    Luminaire::new(poly, DVec3::NEG_Y, 1, 1, [1.0; 3]).unwrap()
}

/// Two triangles of the horizontal rectangle [x0, x1] × [z0, z1] at height y, tagged 2.
fn slab(x0: f64, x1: f64, z0: f64, z1: f64, y: f64) -> Bvh {
    let (a, b, c, d) = (
        DVec3::new(x0, y, z0),
        DVec3::new(x1, y, z0),
        DVec3::new(x1, y, z1),
        DVec3::new(x0, y, z1),
    );
    Bvh::build(&[[a, b, c], [a, c, d]], &[2, 2])
}

/// The factor from a point to a parallel a × b rectangle with a corner straight above it at
/// distance c (Howell's catalogue, configuration B-3).
fn corner(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a / c, b / c);
    let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
    (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / (2.0 * PI)
}

#[test]
fn an_unoccluded_square_light_gives_the_closed_form() {
    let lum = light(0.5, 1.0);
    let dl = DirectLight::from_parts(vec![lum.clone()], slab(5.0, 6.0, 5.0, 6.0, 0.5));
    let mut s = Scratch::default();
    let f = dl.visible_factor(&lum, DVec3::ZERO, DVec3::Y, 0, &mut s);
    let exact = 4.0 * corner(0.5, 0.5, 1.0);
    assert!((f - exact).abs() < 1e-9, "{f} against {exact}");
    // off centre: the four corner rectangles, signed
    let x = DVec3::new(0.2, 0.0, -0.1);
    let f = dl.visible_factor(&lum, x, DVec3::Y, 0, &mut s);
    let exact = corner(0.3, 0.6, 1.0) + corner(0.7, 0.6, 1.0) + corner(0.3, 0.4, 1.0) + corner(0.7, 0.4, 1.0);
    assert!((f - exact).abs() < 1e-9, "{f} against {exact}");
}

#[test]
fn an_occluder_edge_over_the_centre_leaves_exactly_half() {
    let lum = light(0.5, 1.0);
    // an occluder at mid height over x ≥ 0: its edge lies over the point, along the light's
    // line of symmetry
    let dl = DirectLight::from_parts(vec![lum.clone()], slab(0.0, 3.0, -3.0, 3.0, 0.5));
    let mut s = Scratch::default();
    let f = dl.visible_factor(&lum, DVec3::ZERO, DVec3::Y, 0, &mut s);
    let whole = 4.0 * corner(0.5, 0.5, 1.0);
    assert!((f - whole / 2.0).abs() < 1e-9 * whole, "{f} against {}", whole / 2.0);
    // the irradiance through the luminaire list is the same
    let h = dl.irradiance(DVec3::ZERO, DVec3::Y, 0, 0, &mut s);
    assert!((h[0] - whole / 2.0).abs() < 1e-9 * whole);
}

#[test]
fn a_wholly_hidden_point_gets_nothing_and_a_point_behind_gets_nothing() {
    let lum = light(0.5, 1.0);
    let dl = DirectLight::from_parts(vec![lum.clone()], slab(-3.0, 3.0, -3.0, 3.0, 0.5));
    let mut s = Scratch::default();
    assert_eq!(dl.visible_factor(&lum, DVec3::ZERO, DVec3::Y, 0, &mut s), 0.0);
    // above the light (behind it) and facing away from it
    let open = DirectLight::from_parts(vec![lum.clone()], slab(5.0, 6.0, 5.0, 6.0, 0.5));
    assert_eq!(
        open.visible_factor(&lum, DVec3::new(0.0, 2.0, 0.0), DVec3::NEG_Y, 0, &mut s),
        0.0
    );
    assert_eq!(open.visible_factor(&lum, DVec3::ZERO, DVec3::NEG_Y, 0, &mut s), 0.0);
}

#[test]
fn the_irradiance_across_a_penumbra_is_continuous_and_monotone() {
    let lum = light(0.5, 1.0);
    let mut s = Scratch::default();
    let whole = 4.0 * corner(0.5, 0.5, 1.0);
    // an occluder at a quarter height over x ≥ e: as its edge e moves from 0.3 to −0.3 its
    // shadow sweeps over the whole light as the point sees it (the shadow's edge on the
    // light's plane is at 4e), so the point goes from full light through the penumbra into
    // the umbra; the kernel is fixed, so the factor may only fall
    let steps = 600;
    let mut prev = whole;
    let mut values = Vec::new();
    for k in 0..=steps {
        let e = 0.3 - 0.6 * k as f64 / steps as f64;
        let dl = DirectLight::from_parts(vec![lum.clone()], slab(e, 4.0, -4.0, 4.0, 0.25));
        let f = dl.visible_factor(&lum, DVec3::ZERO, DVec3::Y, 0, &mut s);
        assert!(f <= prev + 1e-12, "not monotone at e = {e}: {prev} then {f}");
        // the largest slope of the factor against the edge is about 0.2 per unit of e here
        // (4 × the kernel of a strip of the light); a step of 0.001 moves it far less than 0.01
        assert!(prev - f < 0.01 * whole, "a jump at e = {e}: {prev} then {f}");
        prev = f;
        values.push(f);
    }
    assert!((values[0] - whole).abs() < 1e-12, "full light is the closed form");
    assert_eq!(*values.last().unwrap(), 0.0, "the umbra");
    assert!(
        values.iter().filter(|&&f| f > 0.1 * whole && f < 0.9 * whole).count() > 100,
        "a penumbra"
    );
}

#[test]
fn occluders_in_the_lights_plane_or_the_receivers_do_not_block() {
    let lum = light(0.5, 1.0);
    let mut s = Scratch::default();
    let whole = 4.0 * corner(0.5, 0.5, 1.0);
    for y in [1.0, 0.0] {
        let dl = DirectLight::from_parts(vec![lum.clone()], slab(-3.0, 3.0, -3.0, 3.0, y));
        let f = dl.visible_factor(&lum, DVec3::ZERO, DVec3::Y, 0, &mut s);
        assert!((f - whole).abs() < 1e-12, "a plane at height {y}: {f} against {whole}");
    }
}

#[test]
fn many_occluders_fall_back_to_shadow_rays_near_the_exact_answer() {
    let lum = light(0.5, 1.0);
    // the half-covering occluder of the exact test, cut into 2 × 10 × 10 triangles: too many
    // to clip by, so the visible fraction comes from stratified shadow rays
    let (mut tris, mut tags) = (Vec::new(), Vec::new());
    for i in 0..10 {
        for k in 0..10 {
            let (x0, x1) = (0.3 * i as f64, 0.3 * (i + 1) as f64);
            let (z0, z1) = (-3.0 + 0.6 * k as f64, -3.0 + 0.6 * (k + 1) as f64);
            let (a, b, c, d) = (
                DVec3::new(x0, 0.5, z0),
                DVec3::new(x1, 0.5, z0),
                DVec3::new(x1, 0.5, z1),
                DVec3::new(x0, 0.5, z1),
            );
            tris.extend([[a, b, c], [a, c, d]]);
            tags.extend([2, 2]);
        }
    }
    let dl = DirectLight::from_parts(vec![lum.clone()], Bvh::build(&tris, &tags));
    let mut s = Scratch::default();
    let f = dl.visible_factor(&lum, DVec3::ZERO, DVec3::Y, 0, &mut s);
    let whole = 4.0 * corner(0.5, 0.5, 1.0);
    const { assert!(MAX_OCCLUDERS < 200) };
    assert!((f / whole - 0.5).abs() < 0.15, "{} of the light", f / whole);
    // the same point gives the same answer (the rays are keyed by the point)
    assert_eq!(f, dl.visible_factor(&lum, DVec3::ZERO, DVec3::Y, 0, &mut s));
}

/// The node size that [`MAX_LUMINAIRES`]'s memory figure counts on.
#[test]
fn a_tree_node_is_under_480_bytes() {
    assert!(
        std::mem::size_of::<tree::Node>() <= 480,
        "{}",
        std::mem::size_of::<tree::Node>()
    );
}

/// The mode used: direct for any number of emitting polygons up to the bound and up to
/// [`MAX_DIRECT_OBJECTS`] emitting objects, interpolated above either; the other modes as asked.
#[test]
fn the_direct_mode_takes_emitters_up_to_the_bound() {
    use crate::render::{mode_used, MAX_DIRECT_OBJECTS};
    use crate::scene::RenderMode;
    assert_eq!(mode_used(RenderMode::Direct, 33, 1), RenderMode::Direct);
    assert_eq!(
        mode_used(RenderMode::Direct, MAX_LUMINAIRES, MAX_DIRECT_OBJECTS),
        RenderMode::Direct
    );
    assert_eq!(
        mode_used(RenderMode::Direct, MAX_LUMINAIRES + 1, 1),
        RenderMode::Interpolate
    );
    assert_eq!(
        mode_used(RenderMode::Direct, 33, MAX_DIRECT_OBJECTS + 1),
        RenderMode::Interpolate
    );
    assert_eq!(mode_used(RenderMode::Gather, MAX_LUMINAIRES + 1, 1), RenderMode::Gather);
}

/// The 6 outward faces of the cube [−h, h]³ about `c` as luminaires of group 5 (the first `faces`
/// of them).
fn cube_lamp(c: DVec3, h: f64, faces: usize) -> Vec<Luminaire> {
    let v = |x: f64, y: f64, z: f64| c + h * DVec3::new(x, y, z);
    let quads = [
        (
            [v(-1., -1., 1.), v(1., -1., 1.), v(1., 1., 1.), v(-1., 1., 1.)],
            DVec3::Z,
        ),
        (
            [v(1., -1., -1.), v(-1., -1., -1.), v(-1., 1., -1.), v(1., 1., -1.)],
            DVec3::NEG_Z,
        ),
        (
            [v(1., -1., 1.), v(1., -1., -1.), v(1., 1., -1.), v(1., 1., 1.)],
            DVec3::X,
        ),
        (
            [v(-1., -1., -1.), v(-1., -1., 1.), v(-1., 1., 1.), v(-1., 1., -1.)],
            DVec3::NEG_X,
        ),
        (
            [v(-1., 1., 1.), v(1., 1., 1.), v(1., 1., -1.), v(-1., 1., -1.)],
            DVec3::Y,
        ),
        (
            [v(-1., -1., -1.), v(1., -1., -1.), v(1., -1., 1.), v(-1., -1., 1.)],
            DVec3::NEG_Y,
        ),
    ];
    quads[..faces]
        .iter()
        .enumerate()
        .map(|(k, (q, n))| {
            Luminaire::new(q.to_vec(), *n, 10 + k as u32, 10 + k as u32, [1.0; 3])
                .unwrap()
                .in_group(5)
        })
        .collect()
}

/// A closed convex lamp gets its inscribed ball (the cube's: its centre, half its side); an open
/// one (a cube without its bottom) gets none.
#[test]
fn a_closed_convex_luminaire_has_an_inscribed_ball_and_an_open_one_none() {
    let c = DVec3::new(0.5, 2.0, -0.25);
    let closed = DirectLight::from_parts(cube_lamp(c, 0.1, 6), slab(5.0, 6.0, 5.0, 6.0, 0.5));
    let (o, r) = closed.inner_balls[&5];
    assert!((o - c).length() < 1e-12 && (r - 0.1).abs() < 1e-12, "{o} {r}");
    let open = DirectLight::from_parts(cube_lamp(c, 0.1, 5), slab(5.0, 6.0, 5.0, 6.0, 0.5));
    assert!(open.inner_balls.is_empty());
}

/// A ball behind another from x: hidden when its cone lies within the other's and it is no
/// nearer than the other's centre (half angles 30° and asin 0.1 here).
#[test]
fn a_ball_in_the_shadow_of_a_ball() {
    let (x, o, q) = (DVec3::ZERO, DVec3::new(0.0, 1.0, 0.0), 0.5);
    assert!(ball_in_shadow_of_ball(x, DVec3::new(0.0, 3.0, 0.0), 0.3, o, q));
    // 20° off the axis: 20° + 5.7° < 30°; 26° off: beyond it
    let at = |deg: f64| 3.0 * DVec3::new(deg.to_radians().sin(), deg.to_radians().cos(), 0.0);
    assert!(ball_in_shadow_of_ball(x, at(20.0), 0.3, o, q));
    assert!(!ball_in_shadow_of_ball(x, at(26.0), 0.3, o, q));
    // nearer than the occluder's centre, or x inside the occluder: not shown
    assert!(!ball_in_shadow_of_ball(x, DVec3::new(0.0, 0.9, 0.0), 0.01, o, q));
    assert!(!ball_in_shadow_of_ball(o, DVec3::new(0.0, 3.0, 0.0), 0.3, o, q));
}

/// Shadow rays go to the part of the light above the point's horizon. Points on a roof tilted
/// 10° (facing +x) 0.75 under a wide light see only its sixth of largest x; ten tiny triangles
/// (a millimetre across, just under the light) in that sixth force the rays and hide almost
/// nothing. Every point must get its unoccluded light: when the rays sampled the whole light,
/// all 16 fell below the horizon about one point in eighteen, and it went black.
#[test]
fn shadow_rays_sample_the_part_of_the_light_above_the_horizon() {
    let poly = vec![
        DVec3::new(-15.0, 0.75, -9.0),
        DVec3::new(15.0, 0.75, -9.0),
        DVec3::new(15.0, 0.75, 9.0),
        DVec3::new(-15.0, 0.75, 9.0),
    ];
    let lum = Luminaire::new(poly, DVec3::NEG_Y, 1, 1, [1.0; 3]).unwrap();
    let tris: Vec<[DVec3; 3]> = (0..10)
        .map(|k| {
            let z = -8.0 + 1.6 * k as f64;
            [
                DVec3::new(14.9, 0.7, z),
                DVec3::new(14.901, 0.7, z),
                DVec3::new(14.9, 0.7, z + 0.001),
            ]
        })
        .collect();
    let tags = vec![2u32; tris.len()];
    let dl = DirectLight::from_parts(vec![lum.clone()], Bvh::build(&tris, &tags));
    let mut s = Scratch::default();
    let n = DVec3::new(10f64.to_radians().sin(), 10f64.to_radians().cos(), 0.0);
    let mut worst: f64 = 1.0;
    for k in 0..200 {
        let x = DVec3::new(14.0 + 0.004 * k as f64, 0.0, -2.0 + 0.02 * k as f64);
        let (_, whole) = lum.source.seen_from(x, n).unwrap();
        let f = dl.visible_factor(&lum, x, n, 0, &mut s);
        worst = worst.min(f / whole);
    }
    assert!(worst > 0.99, "a point got {worst} of its unoccluded light");
}
