//! Unit tests of the hierarchy's parts: push-pull's linear push, the oracle's fits, the root
//! visibility set, the link bookkeeping.

use super::links::{both_ends, par_retain, EndFactors, Links, RETAIN_BLOCK};
use super::oracle::{linear_residual_spread, spread_mean};
use super::push_pull::{relative_slopes, PushPull, CHILD_OFFSET, MAX_BANDS};
use super::refiner::Refiner;
use super::rows::{SlopeRows, SolveOrder};
use super::tree::{Node, Root, Tree, AT, NONE};
use super::visibility::{GroupVisibility, PVS_RAYS};
use crate::geometry::sampling::Rng;
use crate::progress::Silent;
use glam::DVec3;

/// The six faces of an axis-aligned cube of side 1 at `at`, facing inward.
fn cube(at: DVec3, first_root: u32) -> Vec<Node> {
    let p = |x: f64, y: f64, z: f64| at + DVec3::new(x, y, z);
    let faces = [
        [p(0., 0., 0.), p(1., 0., 0.), p(1., 0., 1.), p(0., 0., 1.)],
        [p(0., 1., 0.), p(0., 1., 1.), p(1., 1., 1.), p(1., 1., 0.)],
        [p(0., 0., 0.), p(0., 0., 1.), p(0., 1., 1.), p(0., 1., 0.)],
        [p(1., 0., 0.), p(1., 1., 0.), p(1., 1., 1.), p(1., 0., 1.)],
        [p(0., 0., 0.), p(0., 1., 0.), p(1., 1., 0.), p(1., 0., 0.)],
        [p(0., 0., 1.), p(1., 0., 1.), p(1., 1., 1.), p(0., 1., 1.)],
    ];
    let centre = at + DVec3::splat(0.5);
    faces
        .iter()
        .enumerate()
        .map(|(k, q)| {
            let n = Node::new(*q, false, first_root + k as u32, 0, DVec3::Y);
            if (centre - n.centroid).dot(n.normal) > 0.0 {
                n
            } else {
                Node::new([q[3], q[2], q[1], q[0]], false, first_root + k as u32, 0, DVec3::Y)
            }
        })
        .collect()
}

/// The linear push's geometry: child j of a quad node is the part of the parent's (s, t)
/// square centred at (0.5, 0.5) + `CHILD_OFFSET[j]`, with s and t running the parent's way
/// at half the scale, whatever the quad's shape (here not a parallelogram).
#[test]
fn child_offsets_are_the_children_in_the_parents_coordinates() {
    let quad = [
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(2.0, 0.0, 0.0),
        DVec3::new(2.5, 1.5, 0.3),
        DVec3::new(0.0, 1.0, 0.0),
    ];
    let n = Node::new(quad, false, 0, 0, DVec3::Z);
    for (j, &(cq, triangle)) in n.children().iter().enumerate() {
        assert!(!triangle);
        let child = Node::new(cq, false, 0, 1, DVec3::Z);
        let (ds, dt) = CHILD_OFFSET[j];
        for &(s, t) in &[(0.5, 0.5), (0.0, 0.0), (1.0, 0.2), (0.3, 0.9)] {
            let got = child.point(s, t).0;
            let want = n.point(0.5 + ds + 0.5 * (s - 0.5), 0.5 + dt + 0.5 * (t - 0.5)).0;
            assert!(
                (got - want).length() < 1e-12,
                "child {j} at ({s}, {t}): {got} against {want}"
            );
        }
    }
}

/// The fit behind the linear push: a linear function of (s, t) leaves nothing and gives its
/// own slopes; a curved one leaves its curvature; a steep one is limited to stay ≥ 0.
#[test]
fn linear_fit_of_the_five_points() {
    let at = |g: &dyn Fn(f64, f64) -> f64| {
        let mut f = [0.0; 5];
        for (f, &(s, t)) in f.iter_mut().zip(&AT) {
            *f = g(s, t);
        }
        f
    };
    let lin = at(&|s, t| 2.0 + 0.6 * (s - 0.5) - 0.3 * (t - 0.5));
    assert!(linear_residual_spread(&lin) < 1e-12);
    let (rs, rt) = relative_slopes(&lin);
    assert!((rs - 0.3).abs() < 1e-12 && (rt + 0.15).abs() < 1e-12, "{rs} {rt}");
    let curved = at(&|s, t| 1.0 + (s - 0.5).powi(2) + (t - 0.5).powi(2));
    let left = linear_residual_spread(&curved);
    assert!((left - 0.32).abs() < 1e-12, "{left}");
    assert!(spread_mean(&curved).0 > 0.3);
    let steep = at(&|s, _| 10.0 * s);
    let (rs, rt) = relative_slopes(&steep);
    assert!((rs.abs() + rt.abs() - 2.0).abs() < 1e-12 && rs > 0.0);
    assert_eq!(relative_slopes(&[0.0; 5]), (0.0, 0.0));
}

/// Light from a small far source off one side of a square, then off one corner: the slopes
/// from the factors at the five points point toward it, and the linear function gives the
/// children means much nearer their exact mean factors than the parent's mean does (off a
/// side, each child; off a corner, in sum: the linear fit leaves the twist out).
#[test]
fn linear_push_brings_the_children_nearer_their_own_light() {
    let square = [
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
    ];
    let n = Node::new(square, false, 0, 0, DVec3::Z);
    let d = 0.05;
    for (c, each) in [(DVec3::new(2.0, 0.475, 2.0), true), (DVec3::new(1.5, -0.5, 2.5), false)] {
        let lamp = Node::new(
            [
                c,
                c + DVec3::new(0.0, d, 0.0),
                c + DVec3::new(d, d, 0.0),
                c + DVec3::new(d, 0.0, 0.0),
            ],
            false,
            1,
            0,
            -DVec3::Z,
        );
        assert!(lamp.normal.z < 0.0 && n.is_far_from_node(&lamp));
        let (rs, rt) = relative_slopes(&n.factors_toward(&lamp));
        assert!(rs > 0.0 && if each { rt.abs() < 1e-9 } else { rt < 0.0 }, "{rs} {rt}");
        let mean = Refiner::coupling(&n, &lamp) / n.area;
        let (mut off_linear, mut off_even) = (0.0, 0.0);
        for (j, &(cq, _)) in n.children().iter().enumerate() {
            let child = Node::new(cq, false, 0, 1, DVec3::Z);
            let exact = Refiner::coupling(&child, &lamp) / child.area;
            let (ds, dt) = CHILD_OFFSET[j];
            let linear = mean * (1.0 + rs * ds + rt * dt);
            eprintln!("lamp at {c}, child {j}: linear {linear}, even {mean}, exact {exact}");
            assert!(
                !each || (linear - exact).abs() < 0.2 * (mean - exact).abs(),
                "child {j}"
            );
            off_linear += (linear - exact).abs();
            off_even += (mean - exact).abs();
        }
        assert!(off_linear < 0.3 * off_even, "{off_linear} against {off_even}");
    }
}

/// Push-pull with a slope keeps the light of a node: over a trapezoid, whose four children
/// have unequal areas, the children's area-weighted mean irradiance is the node's, and the
/// children follow the slope.
#[test]
fn linear_push_keeps_a_trapezoids_light() {
    let quad = [
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(3.0, 0.0, 0.0),
        DVec3::new(2.0, 1.0, 0.0),
        DVec3::new(1.0, 1.0, 0.0),
    ];
    let mut tree = Tree {
        nodes: vec![Node::new(quad, false, 0, 0, DVec3::Z)],
        exposed: vec![1.0],
        exposed_points: vec![1.0],
        roots: vec![Root {
            geometry: 0,
            reflectance: vec![1.0],
            emission: vec![0.0],
            may_be_buried: false,
            min_size: 0.1,
        }],
        bands: 1,
        clusters: Default::default(),
        lit: Default::default(),
    };
    tree.ensure_children(0);
    tree.exposed = vec![1.0; 5];
    tree.exposed_points = vec![1.0; 5];
    let areas: Vec<f64> = tree.nodes[1..].iter().map(|n| n.area).collect();
    assert!(areas[0] > 1.5 * areas[3], "{areas:?}");
    let order = SolveOrder::new(&tree);
    let slopes = SlopeRows {
        rows: vec![0],
        row_of: vec![0, NONE, NONE, NONE, NONE],
        count: vec![0, 1],
        src: vec![0],
        slope: vec![[0.8, -0.4]],
    };
    let gathered = [1.0, 0.0, 0.0, 0.0, 0.0];
    let mut gathered_slopes = vec![[0.0; 2]; 1];
    slopes.gather(&[1.0; 5], 1, &mut gathered_slopes);
    let (mut out, mut out_src, b) = (vec![0.0; 5], vec![0.0; 5], vec![0.0; 5]);
    // the solve's leaf rule, unscaled: B = E + ρ H
    let leaf = |_k: u32, old: usize, acc: &[f64; MAX_BANDS]| {
        let root = &tree.roots[tree.nodes[old].root as usize];
        let mut up = [0.0; MAX_BANDS];
        up[0] = root.emission[0] + root.reflectance[0] * acc[0];
        (up, up)
    };
    let mut walk = PushPull {
        tree: &tree,
        order: &order,
        gathered: &gathered,
        slopes: &gathered_slopes,
        slope_row: &slopes.row_of,
        b: &b,
        start: 0,
        out: &mut out,
        out_src: &mut out_src,
        leaf: &leaf,
        change: 0.0,
        bmax: 0.0,
        bad: None,
    };
    let (top, _) = walk.node(0, &[0.0; MAX_BANDS], None);
    assert!((top[0] - 1.0).abs() < 1e-12, "{}", top[0]);
    let leaf = |j: usize| out[order.new_of[1 + j] as usize];
    let kept: f64 = (0..4).map(|j| areas[j] * leaf(j)).sum::<f64>() / areas.iter().sum::<f64>();
    assert!((kept - 1.0).abs() < 1e-12, "{kept}");
    // child 1 lies at larger s and smaller t than child 3: brighter by the slopes
    assert!(
        leaf(1) - leaf(3) > 0.5 * (0.8 * 0.5 + 0.4 * 0.5),
        "{} {}",
        leaf(1),
        leaf(3)
    );
}

#[test]
fn closed_rooms_do_not_see_each_other_and_their_faces_see_each_other() {
    let mut roots = cube(DVec3::ZERO, 0);
    roots.extend(cube(DVec3::new(3.0, 0.0, 0.0), 6));
    for n in &roots {
        // inward: every face's normal points to its cube's centre
        let centre = if n.centroid.x < 2.0 { 0.5 } else { 3.5 };
        assert!((DVec3::new(centre, 0.5, 0.5) - n.centroid).dot(n.normal) > 0.0);
    }
    // one root per group: the set is exact at the level of roots
    let pvs = GroupVisibility::discover(&roots, 1, 7, &Silent);
    assert_eq!(pvs.rays, 12 * PVS_RAYS as u64);
    for p in 0..12u32 {
        for q in 0..12u32 {
            let same_room = (p < 6) == (q < 6);
            // within a room every face sees the five others (form factor ≈ 0.2 each)
            assert_eq!(pvs.may_see(p, q), same_room, "faces {p} and {q}");
        }
    }
    // groups are symmetric and always see themselves
    let pvs = GroupVisibility::discover(&roots, 4, 7, &Silent);
    for p in 0..12u32 {
        assert!(pvs.may_see(p, p));
        for q in 0..12u32 {
            assert_eq!(pvs.may_see(p, q), pvs.may_see(q, p));
        }
    }
}

/// Links between random nodes, enough of them for [`both_ends`] to split the work.
fn random_links(n: u32, count: usize) -> Vec<(u32, u32, f32)> {
    let mut rng = Rng::keyed(&[11]);
    (0..count)
        .map(|k| (rng.below(n as usize) as u32, rng.below(n as usize) as u32, k as f32))
        .collect()
}

#[test]
fn both_ends_rows_are_in_link_order_whatever_the_thread_count() {
    let n = 5_000;
    let links = random_links(n as u32, 200_000);
    // reference: one pass in link order
    let mut rows: Vec<Vec<(usize, u32)>> = vec![Vec::new(); n];
    for (k, &(p, q, _)) in links.iter().enumerate() {
        rows[p as usize].push((k, q));
        rows[q as usize].push((k, p));
    }
    // a renumbering, so that ranges of new indices are not ranges of old ones
    let m = |i: u32| (i * 7919) % n as u32;
    for threads in [1, 2, 3, 8] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let (count, out) = pool.install(|| both_ends(n, links.len(), |k| links[k], m, |k, _, source, _| (k, source)));
        assert_eq!(count.len(), n + 1);
        for i in 0..n as u32 {
            let mi = m(i) as usize;
            let row = &out[count[mi] as usize..count[mi + 1] as usize];
            assert_eq!(row, &rows[i as usize][..], "node {i}, {threads} threads");
        }
    }
}

#[test]
fn par_retain_keeps_what_retain_keeps_in_order() {
    for len in [0, 1, RETAIN_BLOCK - 1, RETAIN_BLOCK, 3 * RETAIN_BLOCK + 17] {
        let v: Vec<u64> = (0..len as u64).map(|i| i * 3 + 1).collect();
        let keep = |k: usize| (k * 2_654_435_761) % 7 < 3 || k == len / 2;
        let mut want = v.clone();
        let mut k = 0;
        want.retain(|_| {
            k += 1;
            keep(k - 1)
        });
        let mut got = v.clone();
        par_retain(&mut got, &keep);
        assert_eq!(got, want, "length {len}");
    }
}

/// Buried links are skipped by `is_live` and removed by `retain_live`, the others kept in
/// order with all four of their vectors.
#[test]
fn buried_links_are_removed_in_order() {
    let n = 3 * RETAIN_BLOCK + 5;
    let mut links = Links::default();
    for k in 0..n as u32 {
        links.ends.push((k, k + 1, k as f32));
        links.vis.push((k % 5) as f32 / 4.0);
        links.clear.push(k % 3 == 0);
        links.factors.push(EndFactors::default());
    }
    let dead = |k: usize| k % 7 == 2 || k == n - 1;
    for k in (0..n).filter(|&k| dead(k)) {
        links.bury(k);
    }
    assert!((0..n).all(|k| links.is_live(k) != dead(k)));
    links.retain_live();
    let want: Vec<u32> = (0..n as u32).filter(|&k| !dead(k as usize)).collect();
    assert_eq!(links.ends.iter().map(|e| e.0).collect::<Vec<_>>(), want);
    assert!(links
        .ends
        .iter()
        .zip(&links.vis)
        .zip(&links.clear)
        .all(|((e, &v), &c)| { v == (e.0 % 5) as f32 / 4.0 && c == (e.0 % 3 == 0) && e.2 == e.0 as f32 }));
    assert_eq!(links.factors.len(), want.len());
}
