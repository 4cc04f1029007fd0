//! The collapse of the binary tree into 8-wide nodes: the cost-optimal plan (Ylitie, Karras &
//! Laine 2017), the depth-first flattening with the near-first visiting orders, and the
//! quantization of the slot boxes.

use super::aabb::Aabb;
use super::node::{dequant, quantum, Node, EMPTY};
use super::sah::BuildNode;

/// One slot of a wide node while flattening.
#[derive(Clone, Copy)]
enum Slot<'a> {
    Unused,
    Leaf { first: u32, count: u32, b: Aabb },
    Inner { node: &'a BuildNode, b: Aabb },
}

impl<'a> Slot<'a> {
    fn of(node: &'a BuildNode, b: Aabb) -> Slot<'a> {
        match node {
            BuildNode::Leaf { count: 0, .. } => Slot::Unused,
            BuildNode::Leaf { first, count } => Slot::Leaf {
                first: *first,
                count: *count,
                b,
            },
            inner => Slot::Inner { node: inner, b },
        }
    }
}

/// Near-first visit, for direction octant `o`, of the binary subtree below `n` whose inner
/// nodes are those of `opened`: appends the indices in `slots` of its leaves (the slots).
fn visit_slots(n: &BuildNode, opened: &[*const BuildNode], slots: &[Planned], o: usize, out: &mut Vec<usize>) {
    match n {
        BuildNode::Inner { axis, kids, .. } if opened.contains(&(n as *const BuildNode)) => {
            let near = (o >> axis) & 1;
            visit_slots(&kids[near], opened, slots, o, out);
            visit_slots(&kids[1 - near], opened, slots, o, out);
        }
        _ => out.push(
            slots
                .iter()
                .position(|(m, ..)| std::ptr::eq(*m, n))
                .expect("every unopened node of the subtree is a slot"),
        ),
    }
}

/// The cost-optimal collapse of a binary subtree into slots of wide nodes (Ylitie, Karras &
/// Laine 2017), computed bottom-up by [`plan`].
pub(super) enum Plan {
    /// A binary leaf: always one slot.
    Leaf,
    /// A binary inner node. `cost[i − 1]`: the least SAH cost of the subtree as at most `i`
    /// slots of a wide node; `choice[i − 1]`: how those slots are made, 0 for the subtree as
    /// one slot (a wide node of its own), else the number `j` ≥ 2 of slots it is spread over,
    /// `split[j − 2]` of them for the left child.
    Inner {
        cost: [f64; 8],
        choice: [u8; 8],
        split: [u8; 7],
        kids: Box<[Plan; 2]>,
    },
}

impl Plan {
    /// The least cost as at most `i` slots (1..=8).
    pub(super) fn cost(&self, i: usize) -> f64 {
        match self {
            Plan::Leaf => 0.0,
            Plan::Inner { cost, .. } => cost[i - 1],
        }
    }
}

/// [`Plan`] of the binary subtree `node`, whose box has half area `area`.
///
/// The cost is the SAH cost of the wide nodes: the sum of their box areas, each proportional to
/// the chance that a ray visits it. A wide node costs its area plus the best distribution of its
/// two binary children over at most 8 slots; spreading a subtree over `j` slots costs the best
/// split of `j` between its two children (the dynamic program of Ylitie et al.). Leaves add
/// nothing to choose between: a binary leaf is a slot in any collapse (it cannot be merged with
/// another, since it already holds as many triangles as one leaf test takes), so every
/// collapse tests about the same leaves for a ray (but for quantization, and for where an any-hit
/// walk stops), and the wide nodes it visits make the difference.
pub(super) fn plan(node: &BuildNode, area: f64) -> Plan {
    let BuildNode::Inner { boxes, kids, .. } = node else {
        return Plan::Leaf;
    };
    let (l, r) = (
        plan(&kids[0], boxes[0].half_area()),
        plan(&kids[1], boxes[1].half_area()),
    );
    // Spread over at most j slots, j = 2..=8: the best k for the left child.
    let mut dist = [0.0; 7];
    let mut split = [0u8; 7];
    for j in 2..=8 {
        let (mut best, mut bk) = (f64::INFINITY, 1);
        for k in 1..j {
            let c = l.cost(k) + r.cost(j - k);
            if c < best {
                (best, bk) = (c, k);
            }
        }
        dist[j - 2] = best;
        split[j - 2] = bk as u8;
    }
    let mut cost = [0.0; 8];
    let mut choice = [0u8; 8];
    cost[0] = area + dist[6];
    for i in 2..=8 {
        (cost[i - 1], choice[i - 1]) = if dist[i - 2] < cost[i - 2] {
            (dist[i - 2], i as u8)
        } else {
            (cost[i - 2], choice[i - 2])
        };
    }
    Plan::Inner {
        cost,
        choice,
        split,
        kids: Box::new([l, r]),
    }
}

/// A slot of a wide node while flattening: a binary node, its box and its plan.
pub(super) type Planned<'a> = (&'a BuildNode, Aabb, &'a Plan);

/// The slots of the wide node made from the binary inner node `node` by its plan `p` (`node`
/// opened, its two children spread over at most eight slots), and the binary nodes opened.
pub(super) fn wide_slots<'a>(node: &'a BuildNode, p: &'a Plan) -> (Vec<*const BuildNode>, Vec<Planned<'a>>) {
    let (BuildNode::Inner { boxes, kids, .. }, Plan::Inner { split, kids: pk, .. }) = (node, p) else {
        unreachable!("wide nodes are made of binary inner nodes only")
    };
    let mut opened: Vec<*const BuildNode> = vec![node];
    let mut slots = Vec::with_capacity(8);
    let k = split[6] as usize;
    collect_slots(&kids[0], boxes[0], &pk[0], k, &mut opened, &mut slots);
    collect_slots(&kids[1], boxes[1], &pk[1], 8 - k, &mut opened, &mut slots);
    (opened, slots)
}

/// Appends to `slots` the slots of the binary subtree `node` (box `b`, plan `p`) spread over at
/// most `i` slots by the plan, in binary left-to-right order, and to `opened` the binary nodes
/// opened on the way.
fn collect_slots<'a>(
    node: &'a BuildNode,
    b: Aabb,
    p: &'a Plan,
    i: usize,
    opened: &mut Vec<*const BuildNode>,
    slots: &mut Vec<Planned<'a>>,
) {
    match (node, p) {
        (
            BuildNode::Inner { boxes, kids, .. },
            Plan::Inner {
                choice,
                split,
                kids: pk,
                ..
            },
        ) if choice[i - 1] != 0 => {
            let j = choice[i - 1] as usize;
            let k = split[j - 2] as usize;
            opened.push(node);
            collect_slots(&kids[0], boxes[0], &pk[0], k, opened, slots);
            collect_slots(&kids[1], boxes[1], &pk[1], j - k, opened, slots);
        }
        _ => slots.push((node, b, p)),
    }
}

/// Appends the wide node made of up to eight descendants of the binary inner node `node`, then
/// its inner descendants, depth first (so its first inner slot is the next node); returns its
/// index. `leaves` collects the `(first, count)` of every leaf.
///
/// The slots are those of the cost-optimal collapse `p` (see [`plan`]): `node` opened, its
/// subtree spread over at most eight slots, in binary left-to-right order. `depth` is the wide
/// depth of this node (root 1); `max_depth` collects the largest (at most the binary depth:
/// every wide level goes down at least one binary level).
pub(super) fn flatten(
    node: &BuildNode,
    p: &Plan,
    nodes: &mut Vec<Node>,
    leaves: &mut Vec<(u32, u32)>,
    depth: usize,
    max_depth: &mut usize,
) -> u32 {
    *max_depth = (*max_depth).max(depth);
    // Step 1: the slots: `node` opened, its children spread over at most 8 slots.
    let (opened, planned) = wide_slots(node, p);
    // Step 2: the near-first orders of the slots for octants 0..4 (unused slots last).
    let perm = std::array::from_fn(|o| {
        let mut seq = Vec::with_capacity(8);
        visit_slots(node, &opened, &planned, o, &mut seq);
        seq.extend(planned.len()..8);
        seq.iter().enumerate().map(|(p, &s)| (s as u32) << (3 * p)).sum::<u32>()
    });
    // Step 3: reserve this node, then flatten the inner slots in order.
    let idx = nodes.len();
    let mut out = Node {
        origin: [0.0; 3],
        exp: [0; 3],
        used: 0,
        q: [[[0; 8]; 3]; 2],
        child: [EMPTY; 8],
        perm,
        count: [0; 8],
        leaves: 0,
    };
    nodes.push(out);
    let mut boxes = [None; 8];
    for (s, &(n, b, sp)) in planned.iter().enumerate() {
        boxes[s] = match Slot::of(n, b) {
            Slot::Unused => continue,
            Slot::Leaf { first, count, b } => {
                out.child[s] = first;
                out.count[s] = count as u8;
                leaves.push((first, count));
                out.leaves |= 1 << s;
                Some(b)
            }
            Slot::Inner { node, b } => {
                out.child[s] = flatten(node, sp, nodes, leaves, depth + 1, max_depth);
                Some(b)
            }
        };
        out.used |= 1 << s;
    }
    // Step 4: quantize the slot boxes.
    quantize(&mut out, &boxes);
    nodes[idx] = out;
    idx as u32
}

/// Sets `origin`, `exp` and `q` of `node` so that every used slot's decoded box encloses its box.
fn quantize(node: &mut Node, boxes: &[Option<Aabb>; 8]) {
    let union = boxes.iter().flatten().fold(Aabb::EMPTY, |acc, b| acc.union(b));
    for a in 0..3 {
        // Step 1: the smallest quantum 2^e with 255·2^e ≥ the extent (all exact in f64).
        let origin = union.lo[a];
        let ext = union.hi[a] as f64 - origin as f64;
        let mut e: i32 = if ext > 0.0 {
            ((ext / 255.0).log2().ceil() as i32).clamp(-126, 127)
        } else {
            -126
        };
        while e > -126 && 255.0 * ((e - 1) as f64).exp2() >= ext {
            e -= 1;
        }
        while 255.0 * (e as f64).exp2() < ext {
            e += 1;
        }
        let scale = quantum((e + 127) as u8);
        node.origin[a] = origin;
        node.exp[a] = (e + 127) as u8;
        // Step 2: round each side outward, then step until the f32 decoding encloses it.
        // dequant(0) = origin ≤ lo and dequant(255) ≥ union.hi ≥ hi, so both loops end.
        for (s, b) in boxes.iter().enumerate() {
            let Some(b) = b else { continue };
            let step = scale as f64;
            let mut lo = ((b.lo[a] as f64 - origin as f64) / step).floor().clamp(0.0, 255.0) as u8;
            while dequant(origin, lo, scale) > b.lo[a] {
                lo -= 1;
            }
            let mut hi = ((b.hi[a] as f64 - origin as f64) / step).ceil().clamp(0.0, 255.0) as u8;
            while dequant(origin, hi, scale) < b.hi[a] {
                hi += 1;
            }
            node.q[0][a][s] = lo;
            node.q[1][a][s] = hi;
        }
    }
}
