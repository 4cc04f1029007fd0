//! Hierarchical radiosity (Hanrahan, Salzman & Aupperle 1991).
//!
//! Each root patch (a surface cut at a coarse size) is the top of a quadtree: a quad splits at its
//! edge midpoints and centre into four quads, a triangle at its edge midpoints into four
//! triangles. Light moves along *links* between nodes at any level. Refinement starts from every
//! pair of roots that face each other and are not wholly occluded; a pair is linked where its
//! estimated contribution ρ·B·F (the "BF oracle") is below the tolerance, and otherwise the node
//! that subtends the larger solid angle from the other is split, down to the finest element
//! size. Visibility of every candidate pair is estimated with rays between stratified points;
//! wholly occluded pairs are dropped, which is what keeps the link count of a building of closed
//! rooms near linear. The system is solved by Jacobi gathering over the links with push-pull
//! (irradiance gathered at a node is pushed down to its leaves, radiosity pulled up as area
//! means), and refinement is repeated with the solved radiosity so that links from bright
//! reflectors are refined too.
//!
//! What keeps it fast (the measured effect of each, on the office scenes, is in
//! docs/performance.md):
//!
//! * **Candidate roots by a potentially visible set.** Roots are grouped along a Morton curve;
//!   rays from every root find which groups may see each other, and root pairs in groups that do
//!   not are never examined (`GroupVisibility`, visibility.rs), so a building of closed rooms has
//!   candidate root pairs in proportion to its rooms, not to the square of its roots.
//! * **Visibility only as fine as the decision.** The oracle is evaluated unoccluded first. A
//!   pair it splits anyway needs to know only whether it is wholly hidden (then it is dropped with
//!   its subtree): a probe of 4 rays. A pair to be linked gets the full `visibility_rays` only
//!   where a shadow could push its error over the threshold (partly hidden pairs are refined
//!   `PARTIAL_BOOST` (oracle.rs) times more finely); the others get half as many per side. Before
//!   any pair is dropped as hidden it is looked at again with more rays.
//! * **No rays where nothing can block.** Before casting rays for a pair, the shaft of the two
//!   nodes' boxes ([`Shaft`](crate::geometry::shaft::Shaft), Haines & Wallace) is tested against
//!   the scene BVH; if it holds no occluder the pair is wholly visible, and so is every pair of
//!   their parts (their shafts lie inside), which then need neither rays nor shafts. With at most
//!   `FEW_OCCLUDERS` (visibility.rs) triangles in the shaft, the pair's rays are tested against
//!   those alone (the same triangle test, so the same answers) instead of walking the BVH, and the
//!   pair's parts inherit the list (`Few`): their shafts are found by filtering it. Probes stop at
//!   their first unblocked ray.
//! * **A cheaper oracle.** Far nodes (size under `FAR_RATIO` of the distance, tree.rs) are
//!   estimated with the differential factor; near ones with the contour integral at the node's five
//!   points in one call. The couplings that links carry always use the contour integral
//!   (Gauss–Legendre points four at a time).
//! * **The aggregate oracle pushes down only what is uneven.** When all the links of a node
//!   together bring light that varies over it too much, only the links with the largest spread move
//!   to its children; far sources keep their one link instead of becoming four. Only nodes whose
//!   links changed are looked at again.
//! * **Light pushed down as a linear function.** For wholly visible links from far sources to
//!   wholly exposed quad nodes, the solve carries the slope of their light over the receiver (from
//!   the kept factors at its five points) and push-pull hands each child the linear function's
//!   value at its centre (`SlopeRows`, rows.rs, and `CHILD_OFFSET`, push_pull.rs); the aggregate oracle then
//!   counts only what such links leave once linear, so light that falls off steadily across a node
//!   keeps its links instead of splitting it.
//! * **Factors kept with the links.** The oracle's factors of every link (`EndFactors`, links.rs,
//!   in bfloat16) are kept, so the aggregate oracle sums them instead of integrating again, and a
//!   later pass re-examines each link with its own factors and the new radiosity.
//! * **Early passes solve loosely.** A pass before the last solves to 1e-3 only: its solution
//!   steers the next pass's oracle and is then refined.
//! * **A first pass from an estimate.** The first refinement uses emission plus the light a
//!   surface would reflect under the scene's mean radiosity, so that two passes suffice.
//!
//! Departures from the paper, for correctness on real models:
//!
//! * **Clusters above the roots** (Sillion 1995; cluster.rs, cluster_links.rs, cluster_solve.rs).
//!   Above 20,000 roots (or with `clusters = true`) refinement starts from one pair, the scene's
//!   top cluster with itself, instead of the root pairs of the potentially visible set.
//! * **Closure** (closure.rs). The links' factors are estimates, and a leaf whose factors sum
//!   to 1 + δ at albedo ρ gains about δ·ρ/(1 − ρ) of its light. In a closed scene every leaf's
//!   factors are scaled to sum to one; in any scene no leaf's sum may exceed 1.1.
//! * **Photometric luminaires** (first_shot.rs): not nodes but a first shot, each node's
//!   irradiance from them over its own quadrants when it is made, which its leaves add, times ρ,
//!   to their emission as the dense solvers do; a leaf is split while that light falls unevenly
//!   over it, so shadow edges refine as an emitter's light would.
//! * **A memory budget** (memory.rs), checked before each refinement round allocates.
//! * **Finite values** only: a solve that produces a NaN or an infinity reports its node's
//!   object instead of "converging" (`f64::max` ignores NaN, so the residual alone would not).
//!
//! The leaves become [`Elements`] (with the hanging vertices of the quadtree listed, so that the
//! display is continuous across T-junctions) and the solution a [`Solution`] over them: the
//! renderer and the exporters treat a hierarchical solution like any other.

mod aggregation;
mod closure;
mod cluster;
mod cluster_links;
mod cluster_openness;
mod cluster_solve;
mod first_shot;
mod leaves;
mod links;
mod memory;
mod oracle;
mod push_pull;
mod refine;
mod refiner;
mod rows;
mod sweep;
#[cfg(test)]
mod tests;
mod tree;
mod visibility;

use crate::error::{Error, Result};
use crate::geometry::bvh::Bvh;
use crate::mesh::{self, Elements};
use crate::modeling::Surfaces;
use crate::photometry::luminaire::Luminaire;
use crate::progress::Progress;
use crate::scene::{HierarchicalSettings, Material, SolverMethod, SolverSettings};
use crate::solve::{IterationRecord, Observer, Solution};
use first_shot::Lit;
use leaves::{leaf_solution, leaf_values};
use links::Links;
use oracle::{first_estimate, reference_radiosity};
use push_pull::MAX_BANDS;
use refine::{refine_pass, Context, State};
use std::time::Instant;
use sweep::gather_solve;
use tree::{Node, Tree};
use visibility::{root_pairs, GroupVisibility, GROUP};

/// Solver tolerance of the passes before the last (their solutions only steer the next pass's
/// oracle; the last pass solves to the scene's tolerance).
const EARLY_PASS_TOLERANCE: f64 = 1e-3;

/// What a hierarchical solve built.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HierarchyStats {
    pub roots: u64,
    pub nodes: u64,
    pub leaves: u64,
    pub links: u64,
    /// Candidate node pairs examined over all passes.
    pub pairs: u64,
    pub rays: u64,
    /// Shafts tested for occluders (pairs with an empty shaft, and all pairs of their parts,
    /// need no visibility rays).
    pub shafts: u64,
    /// Bytes held by nodes and links at the end.
    pub bytes: u64,
    pub refine_seconds: f64,
    pub solve_seconds: f64,
    /// Leaves whose link factors summed above 1.1 in the last solve (capped there; see
    /// closure.rs), and the largest such sum (0 when none).
    pub overfull_leaves: u64,
    pub largest_factor_sum: f64,
    /// Over the wholly exposed leaves, weighted by area, in the last solve: the mean sum of
    /// their link factors, and the share of their closure rays that met a surface (see
    /// closure.rs), which estimates the same sum by rays alone. Links that miss part of what a
    /// leaf sees show as a sum below the rays' share (Sponza: 0.705 against 0.723).
    pub mean_factor_sum: f64,
    pub mean_closure_hits: f64,
}

/// The result of [`solve`]: leaves as elements, a solution over them and the exposed fraction
/// of each leaf.
#[derive(Debug, Clone)]
pub struct Hierarchical {
    pub elements: Elements,
    pub solution: Solution,
    pub exposed: Vec<f64>,
    pub stats: HierarchyStats,
}

/// What hierarchical radiosity reads: the surfaces, their materials, and its settings.
#[derive(Debug, Clone, Copy)]
pub struct HierarchicalInput<'a> {
    pub surfaces: &'a Surfaces,
    /// Indexed by [`crate::modeling::Surface::material`].
    pub materials: &'a [Material],
    /// Colour bands of every material.
    pub bands: usize,
    pub settings: &'a HierarchicalSettings,
    /// The solves' tolerance and iteration cap.
    pub solver: &'a SolverSettings,
    /// Seed of every random stream (visibility rays, the root visibility set).
    pub seed: u64,
    /// The scene's photometric luminaires: their first shot lights every node (first_shot.rs).
    pub luminaires: &'a [Luminaire],
}

/// Solves by hierarchical radiosity over the given surfaces.
pub fn solve(input: &HierarchicalInput<'_>, progress: &dyn Progress) -> Result<Hierarchical> {
    solve_observed(input, progress, &mut crate::solve::NoObserver)
}

/// The convergence of the solves so far.
#[derive(Default)]
struct Run {
    history: Vec<IterationRecord>,
    iterations: u64,
    converged: bool,
    cancelled: bool,
    overfull: closure::Overfull,
    /// The irradiance from reflected light per node and band, F (B − E), of the last pass.
    indirect: Vec<f64>,
}

/// What the solve says of its clusters: how many, over how many roots, and why.
fn clusters_message(hs: &HierarchicalSettings, clusters: usize, roots: usize) -> String {
    let why = match hs.clusters {
        Some(_) => "hierarchical.clusters = true".to_string(),
        None => format!("more than {} roots", crate::scene::CLUSTER_ROOTS),
    };
    format!("clusters: {clusters} above {roots} roots ({why})")
}

/// [`solve`], handing the solution over the current leaves to `observer` after the Jacobi sweeps
/// it asks for ([`crate::solve::Observer::observe_mesh`]: the leaves change between passes).
pub fn solve_observed(
    input: &HierarchicalInput<'_>,
    progress: &dyn Progress,
    observer: &mut dyn Observer,
) -> Result<Hierarchical> {
    let started = Instant::now();
    let (surfaces, hs, bands) = (input.surfaces, input.settings, input.bands);
    check_settings(hs)?;

    // Step: roots — the surfaces cut at the root size
    let roots_el = roots(input)?;
    let nroots = roots_el.len();
    let (tris, tags) = surfaces.triangles();
    let bvh = Bvh::build(&tris, &tags);
    let eps = 1e-7 * surfaces.diagonal.max(1e-300);
    if bands > MAX_BANDS {
        return Err(Error::Invalid {
            message: format!("hierarchical radiosity handles up to {MAX_BANDS} colour bands, the scene has {bands}"),
            hint: "use solver.method = \"gauss-seidel\" for many bands".into(),
        });
    }
    let mut tree = Tree::of_roots(&roots_el, surfaces, input.materials, bands);
    // Step: which roots are partly buried inside objects
    let mut rays = tree.bury_roots(&bvh, &surfaces.two_sided, eps, progress);
    // Step: the luminaires' first shot on the roots
    tree.lit = Lit::new(input.luminaires);
    tree.light_new_nodes(&bvh);

    // Step: the oracle's reference radiosity: mean E + ρH / (1 − mean reflectance)
    let b_ref = reference_radiosity(&tree)?;
    let rho_max: Vec<f64> = tree
        .roots
        .iter()
        .map(|r| r.reflectance.iter().cloned().fold(0.0, f64::max))
        .collect();

    // Step: the first pairs: the top cluster with itself, or without clusters the root pairs
    // that face each other in groups that may see each other
    let frontier = if hs.clusters_for(nroots) && nroots >= 2 {
        tree.build_clusters(&rho_max);
        tree.light_new_nodes(&bvh);
        rays += tree.cluster_openness(&bvh, &surfaces.two_sided, eps, input.seed);
        progress.message(&clusters_message(hs, tree.clusters.list.len(), nroots));
        let top = tree.clusters.first_node;
        vec![(top, top, false, tree::NONE)]
    } else {
        progress.start("root visibility", nroots as u64);
        let pvs = GroupVisibility::discover(&tree.nodes[..nroots], GROUP, input.seed, progress);
        progress.finish();
        rays += pvs.rays;
        root_pairs(&tree, &pvs)
    };
    let b = first_estimate(&tree, b_ref);
    let cx = Context {
        bvh: &bvh,
        two_sided: &surfaces.two_sided,
        rho_max: &rho_max,
        threshold: hs.tolerance * b_ref,
        b_ref,
        tolerance: hs.tolerance,
        rays: crate::geometry::sampling::grid_side(hs.visibility_rays) as usize,
        seed: input.seed,
        eps,
        budget: memory::Budget::new(input.solver.memory_budget_mib, bands).lit(!input.luminaires.is_empty()),
    };
    let mut st = State {
        tree,
        b,
        links: Links::default(),
        frontier,
        closure: Vec::new(),
        pairs: 0,
        shafts: 0,
        rays,
    };
    let mut stats = HierarchyStats {
        roots: nroots as u64,
        ..Default::default()
    };
    let mut run = Run::default();
    let passes = hs.refinements.max(1);
    for pass in 0..passes {
        // Step: refine links with the current radiosity
        let t_refine = Instant::now();
        progress.start(&format!("refine links (pass {} of {passes})", pass + 1), 0);
        let rounds = refine_pass(&cx, &mut st, pass, progress)?;
        progress.finish();
        stats.refine_seconds += t_refine.elapsed().as_secs_f64();
        progress.message(&pass_message(pass, &st, rounds, t_refine.elapsed().as_secs_f64()));

        st.tree.pull_exposure();
        // Step: solve by Jacobi gathering with push-pull
        let t_solve = Instant::now();
        let last = pass + 1 == passes;
        solve_pass(
            input, &cx, &roots_el, &mut st, last, started, &mut run, progress, observer,
        )?;
        if last {
            // the factors steer refinement and give the slopes of the solve's gather only
            st.links.factors = Vec::new();
        }
        stats.solve_seconds += t_solve.elapsed().as_secs_f64();
        if run.cancelled {
            break;
        }
    }

    // Step: leaves → elements, exposure of possibly buried leaves
    let (elements, exposed, radiosity) = leaf_solution(&st.tree, &roots_el, surfaces, input.materials, &st.b)?;
    let indirect = leaf_values(&st.tree, &run.indirect);
    stats.pairs = st.pairs;
    stats.shafts = st.shafts;
    stats.nodes = st.tree.nodes.len() as u64;
    stats.leaves = elements.len() as u64;
    stats.links = st.links.len() as u64;
    stats.rays = st.rays;
    stats.overfull_leaves = run.overfull.leaves;
    stats.largest_factor_sum = run.overfull.largest;
    stats.mean_factor_sum = run.overfull.mean_sum;
    stats.mean_closure_hits = run.overfull.mean_hits;
    let lit_bytes = if st.tree.lit.is_lit() { 12 } else { 0 };
    stats.bytes = (st.tree.nodes.len() * (std::mem::size_of::<Node>() + 8 + 16 * bands + lit_bytes)) as u64
        + (st.links.len() * (std::mem::size_of::<(u32, u32, f32)>() + 16)) as u64;
    let solution = Solution {
        bands,
        radiosity,
        ambient: vec![0.0; bands],
        active: exposed.iter().map(|&e| e > 0.0).collect(),
        method: SolverMethod::Hierarchical,
        iterations: run.iterations,
        converged: run.converged,
        cancelled: run.cancelled,
        history: run.history,
        seconds: started.elapsed().as_secs_f64(),
        indirect,
    };
    Ok(Hierarchical {
        elements,
        solution,
        exposed,
        stats,
    })
}

/// The root patches: the surfaces cut at the root size (8 element sizes unless
/// `hierarchical.root_size` says), counted against the solver's memory budget first, since the
/// roots are held whole from the start.
fn roots(input: &HierarchicalInput<'_>) -> Result<Elements> {
    let (hs, bands) = (input.settings, input.bands);
    let mut root_surfaces = input.surfaces.clone();
    for s in &mut root_surfaces.surfaces {
        let own = s.element_size;
        s.element_size = hs.root_size.unwrap_or(8.0 * own).max(own);
    }
    let budget = crate::budget::Budget::new(input.solver.memory_budget_mib);
    mesh::check_count(&root_surfaces, bands, &budget)?;
    mesh::discretize(&root_surfaces, input.materials, bands)
}

/// The line that reports a refinement pass (0-based `pass`) after `rounds` rounds.
fn pass_message(pass: u32, st: &State, rounds: u32, seconds: f64) -> String {
    format!(
        "hierarchical pass {}: {} nodes, {} links ({} rounds; so far {} pairs examined, {} shafts, {} rays; {:.1} s)",
        pass + 1,
        st.tree.nodes.len(),
        st.links.len(),
        rounds,
        st.pairs,
        st.shafts,
        st.rays,
        seconds
    )
}

/// Rejects settings the solve cannot use.
fn check_settings(hs: &HierarchicalSettings) -> Result<()> {
    if !(hs.tolerance > 0.0 && hs.tolerance.is_finite()) {
        return Err(Error::Invalid {
            message: format!("hierarchical tolerance {} is not a positive number", hs.tolerance),
            hint: "e.g. hierarchical.tolerance = 0.05".into(),
        });
    }
    for (name, value, max) in [
        (
            "visibility_rays",
            hs.visibility_rays,
            HierarchicalSettings::MAX_VISIBILITY_RAYS,
        ),
        (
            "refinements",
            hs.refinements.max(1),
            HierarchicalSettings::MAX_REFINEMENTS,
        ),
    ] {
        if let Some(message) = crate::scene::count_problem(&format!("hierarchical.{name}"), value as u64, max as u64) {
            return Err(Error::Invalid {
                message,
                hint: format!("give hierarchical.{name} from 1 to {max}; leave it out for the default"),
            });
        }
    }
    Ok(())
}

/// One solve by Jacobi gathering with push-pull over the links, warm-started from the oracle's
/// radiosity, the observer handed the leaves' solution on the sweeps it asks for. A pass before
/// the `last` solves only for the next pass's oracle, which needs its radiosity to within about
/// a per cent, not to the solver's tolerance, and pushes light down as even (its solution
/// steers the next pass only; measured on 49 rooms: the image moves by 0.03%).
#[allow(clippy::too_many_arguments)]
fn solve_pass(
    input: &HierarchicalInput<'_>,
    cx: &Context<'_>,
    roots_el: &Elements,
    st: &mut State,
    last: bool,
    started: Instant,
    run: &mut Run,
    progress: &dyn Progress,
    observer: &mut dyn Observer,
) -> Result<()> {
    let mut on_sweep = |iteration: u64, elapsed: f64, residual: f64, tree: &Tree, b: &[f64]| {
        observer.measure(iteration, residual);
        if observer.wants(iteration, elapsed) {
            // a snapshot that cannot be meshed is skipped; the final result reports the error
            if let Ok((elements, exposed, radiosity)) =
                leaf_solution(tree, roots_el, input.surfaces, input.materials, b)
            {
                observer.observe_mesh(iteration, elapsed, &elements, &exposed, &radiosity);
            }
        }
    };
    // Step: whether the scene is closed (then every leaf's factors are scaled to sum to one)
    let verdict = closure::test_leaves(&st.tree, cx.bvh, cx.two_sided, cx.seed, cx.eps, &mut st.closure);
    st.rays += verdict.cast;
    progress.message(&format!(
        "closure: {} of {} rays leaked ({}: {})",
        verdict.leaked,
        verdict.tested,
        if verdict.closed { "closed" } else { "open" },
        if verdict.closed {
            "each leaf's factors scaled to sum to one"
        } else {
            "factors kept as they are"
        }
    ));
    let closed = verdict.closed;
    let mut settings = input.solver.clone();
    if !last {
        settings.tolerance = settings.tolerance.max(EARLY_PASS_TOLERANCE);
    }
    let solved = gather_solve(
        &st.tree,
        &st.links.ends,
        &st.links.vis,
        if last { &st.links.factors } else { &[] },
        &st.closure,
        closed,
        &mut st.b,
        &settings,
        progress,
        started,
        run.iterations,
        &mut run.history,
        &mut on_sweep,
        last.then_some(&mut run.indirect),
    );
    let gathered = solved.map_err(|(node, value)| {
        let n = &st.tree.nodes[node as usize];
        let surface = &input.surfaces.surfaces[roots_el.surface[n.root as usize] as usize];
        let place = format!(
            "the radiosity of object '{}' (a node {} levels below its root)",
            input.surfaces.objects[surface.object], n.depth
        );
        crate::finite::error("solve (hierarchical)", place, value, None)
    })?;
    run.iterations = gathered.iterations;
    run.converged = gathered.converged;
    run.cancelled = gathered.cancelled;
    run.overfull = gathered.overfull;
    Ok(())
}
