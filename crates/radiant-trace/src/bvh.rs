//! A bounding volume hierarchy: binned-SAH build (parallel with rayon) into a flat array of
//! 32-byte nodes, and ordered closest-hit and any-hit traversal.
//!
//! The build never fails and always terminates: primitives whose centroids coincide (so no
//! plane can separate them) are split by index once there are more than [`MAX_LEAF`] of them,
//! and once the depth left is only what median splits need, every split is a median split, so
//! the tree's depth stays within [`MAX_DEPTH`] and the traversal stack.

use glam::{BVec3A, Vec3, Vec3A, Vec4};

use crate::ray::gamma;

mod spatial;

/// The most primitives in a leaf the SAH may choose; more only when they cannot be separated
/// and the depth limit is near.
pub const MAX_LEAF: usize = 8;
/// The deepest a tree may be; traversal stacks hold this many entries.
pub const MAX_DEPTH: usize = 64;
const BINS: usize = 16;
/// SAH cost of visiting a node (testing its two children's boxes), relative to...
const TRAVERSE_COST: f32 = 1.0;
/// ...the cost of one triangle test...
const INTERSECT_COST: f32 = 2.0;
/// ...and of one test of a block (four triangles at once). Chosen by measurement on
/// DamagedHelmet: charging blocks at 3 instead of triangles at 2 gave about 8 % more bounce
/// rays per second; 2, 4 and 6 per block were within this machine's noise of 3.
const BLOCK_INTERSECT_COST: f32 = 3.0;
/// Subtrees with more primitives than this are built on two threads.
const PARALLEL_THRESHOLD: usize = 8192;

/// One node: its bounds, and either two children (`a` and `a + 1`) or a run of primitives.
///
/// 32 bytes, as two 16-byte halves that load straight into SIMD registers: the minimum corner
/// with `a` in its fourth lane, the maximum corner with `b`. `b`'s top bit marks an interior
/// node; a leaf's `b` is its primitive count. (The integers are stored by their bit patterns.)
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct BvhNode {
    lo: [f32; 4],
    hi: [f32; 4],
}

const INTERIOR: u32 = 0x8000_0000;

impl BvhNode {
    fn new(min: Vec3, a: u32, max: Vec3, b: u32) -> Self {
        Self {
            lo: [min.x, min.y, min.z, f32::from_bits(a)],
            hi: [max.x, max.y, max.z, f32::from_bits(b)],
        }
    }

    /// Whether the node is a leaf.
    #[inline]
    pub fn is_leaf(&self) -> bool {
        self.b() & INTERIOR == 0
    }

    /// Interior: the index of the first child (the second is next to it). Leaf: the slot of
    /// the first primitive.
    #[inline]
    pub fn a(&self) -> u32 {
        self.lo[3].to_bits()
    }

    /// Leaf: the number of primitives. Interior: a flag.
    #[inline]
    pub fn b(&self) -> u32 {
        self.hi[3].to_bits()
    }

    /// The minimum corner.
    pub fn min(&self) -> Vec3 {
        Vec3::new(self.lo[0], self.lo[1], self.lo[2])
    }

    /// The maximum corner.
    pub fn max(&self) -> Vec3 {
        Vec3::new(self.hi[0], self.hi[1], self.hi[2])
    }
}

/// A primitive's bounds, as the builder sees it.
#[derive(Clone, Copy, Debug)]
pub struct PrimBounds {
    /// Minimum corner.
    pub min: Vec3,
    /// Maximum corner.
    pub max: Vec3,
}

#[derive(Clone, Copy)]
struct PrimRef {
    min: Vec3,
    max: Vec3,
    index: u32,
}

impl PrimRef {
    #[inline]
    fn centroid(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }
}

#[derive(Clone, Copy)]
struct Bounds {
    min: Vec3,
    max: Vec3,
}

impl Bounds {
    const EMPTY: Bounds = Bounds {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };
    #[inline]
    fn grow(&mut self, min: Vec3, max: Vec3) {
        self.min = self.min.min(min);
        self.max = self.max.max(max);
    }
    #[inline]
    fn area(&self) -> f32 {
        let d = (self.max - self.min).max(Vec3::ZERO);
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }
}

enum Build {
    Leaf {
        bounds: Bounds,
        first: usize,
        count: usize,
    },
    Interior {
        bounds: Bounds,
        children: Box<[Build; 2]>,
    },
}

/// A BVH over primitives `0..n`. [`order`](Self::order) maps leaf slots to primitive indices,
/// so callers can store their primitives in leaf order.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    /// The nodes; the root is node 0 (absent for an empty hierarchy).
    pub nodes: Vec<BvhNode>,
    /// Leaf slot → original primitive index.
    pub order: Vec<u32>,
    /// The depth of the deepest leaf.
    pub depth: usize,
}

impl Bvh {
    /// Builds a hierarchy over primitives with the given bounds. Non-finite bounds are treated
    /// as empty boxes at the origin, so NaN input cannot break the build.
    pub fn build(prims: &[PrimBounds]) -> Self {
        Self::build_blocked(prims, 1)
    }

    /// As [`build`](Self::build), for primitives that are tested `block` at a time (triangle
    /// packets): the SAH charges a leaf or a side of a split by its number of blocks,
    /// `⌈count / block⌉`, not by its count.
    pub fn build_blocked(prims: &[PrimBounds], block: usize) -> Self {
        let cost = Cost::of_blocks(block);
        if prims.is_empty() {
            return Self::default();
        }
        let mut refs = references(prims);
        let root = build(&mut refs, 0, 0, cost);
        Self::flattened(&root, refs.iter().map(|r| r.index).collect())
    }

    /// As [`build_blocked`](Self::build_blocked), over triangles `tris`, with spatial splits
    /// (Stich, Friedrich and Dietrich 2009): where the two sides of the best split by
    /// centroids would overlap, a plane may cut triangles instead, each side bounding only its
    /// part of them. A cut triangle is in more than one leaf, so [`order`](Self::order) may
    /// name it more than once (at most 1.5 references per triangle in all). Built on one
    /// thread.
    pub fn build_spatial(tris: &[[Vec3; 3]], block: usize) -> Self {
        if tris.is_empty() {
            return Self::default();
        }
        let refs = references(&crate::triangle::triangle_bounds(tris));
        let mut build = spatial::SpatialBuild::new(tris, &refs, Cost::of_blocks(block));
        let root = build.node(refs, 0);
        Self::flattened(&root, build.order)
    }

    /// The tree of `root` as an array of nodes, with its leaves' primitives in `order`.
    fn flattened(root: &Build, order: Vec<u32>) -> Self {
        let mut nodes = Vec::with_capacity(order.len() * 2 / MAX_LEAF.max(1) + 2);
        nodes.push(BvhNode::new(Vec3::ZERO, 0, Vec3::ZERO, 0));
        let mut depth = 0;
        flatten(root, 0, &mut nodes, 0, &mut depth);
        Self {
            nodes,
            order,
            depth,
        }
    }

    /// Refits the hierarchy to primitives that moved: every node's box is recomputed from
    /// `prims` (the new bounds of the same primitives, by their original index), leaves
    /// first, keeping the tree's shape and [`order`](Self::order). A child always comes after
    /// its parent in [`nodes`](Self::nodes), so one backward pass does it. A refitted tree is
    /// as correct as a built one (every primitive lies in every box above it), only slower to
    /// walk as its boxes come to overlap: [`sah_cost`](Self::sah_cost) says by how much.
    ///
    /// # Panics
    ///
    /// If `prims` does not hold every primitive the tree names.
    pub fn refit(&mut self, prims: &[PrimBounds]) {
        for i in (0..self.nodes.len()).rev() {
            let n = self.nodes[i];
            let mut b = Bounds::EMPTY;
            if n.is_leaf() {
                let (first, count) = (n.a() as usize, n.b() as usize);
                for &p in &self.order[first..first + count] {
                    let p = &prims[p as usize];
                    b.grow(p.min, p.max);
                }
                self.nodes[i] = BvhNode::new(b.min, n.a(), b.max, n.b());
            } else {
                let l = n.a() as usize;
                for c in [l, l + 1] {
                    b.grow(self.nodes[c].min(), self.nodes[c].max());
                }
                self.nodes[i] = BvhNode::new(b.min, n.a(), b.max, n.b());
            }
        }
    }

    /// The hierarchy's surface-area cost, as the build's SAH charges it for primitives tested
    /// `block` at a time: the sum of each node's surface area times its cost (a box test for
    /// an interior node, its blocks' tests for a leaf). It is in units of area: divided by
    /// the root's area it is the expected cost of a ray through the root; divided by the
    /// primitives' own areas ([`TriangleBlas::cost_growth`](crate::triangle::TriangleBlas::cost_growth)
    /// does) it measures how much the boxes overlap, whatever the scale.
    pub fn sah_cost(&self, block: usize) -> f64 {
        let cost = Cost::of_blocks(block);
        self.nodes
            .iter()
            .map(|n| {
                let c = if n.is_leaf() {
                    cost.prims(n.b() as usize)
                } else {
                    TRAVERSE_COST
                };
                let area = Bounds {
                    min: n.min(),
                    max: n.max(),
                }
                .area();
                f64::from(area) * f64::from(c)
            })
            .sum()
    }

    /// Bounds of the whole hierarchy, or `None` if it is empty.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        self.nodes.first().map(|n| (n.min(), n.max()))
    }

    /// Visits the leaves a ray may hit, nearest first, calling `leaf(first, count, t_max)` for
    /// each. `leaf` may shrink `t_max` (closest hit) and returns `true` to stop the walk
    /// (any hit).
    #[inline]
    pub fn traverse(
        &self,
        o: Vec3,
        inv_d: Vec3,
        t_max: &mut f32,
        mut leaf: impl FnMut(usize, usize, &mut f32) -> bool,
    ) {
        if self.nodes.is_empty() {
            return;
        }
        let slabs = Slabs::new(o, inv_d);
        if slabs.enter(&self.nodes[0], *t_max).is_none() {
            return;
        }
        let mut stack = [(0u32, 0f32); MAX_DEPTH];
        let mut sp = 0usize;
        let mut node = 0usize;
        loop {
            let n = &self.nodes[node];
            if n.is_leaf() {
                if leaf(n.a() as usize, n.b() as usize, t_max) {
                    return;
                }
            } else {
                let (l, r) = (n.a() as usize, n.a() as usize + 1);
                let tl = slabs.enter(&self.nodes[l], *t_max);
                let tr = slabs.enter(&self.nodes[r], *t_max);
                match (tl, tr) {
                    (Some(a), Some(b)) => {
                        let (near, far, tf) = if a <= b { (l, r, b) } else { (r, l, a) };
                        stack[sp] = (far as u32, tf);
                        sp += 1;
                        node = near;
                        continue;
                    }
                    (Some(_), None) => {
                        node = l;
                        continue;
                    }
                    (None, Some(_)) => {
                        node = r;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop the next subtree that can still hold a nearer hit.
            loop {
                if sp == 0 {
                    return;
                }
                sp -= 1;
                let (next, t) = stack[sp];
                if t <= *t_max {
                    node = next as usize;
                    break;
                }
            }
        }
    }
}

/// What a slab test's far distances are enlarged by, folded into the inverse direction
/// (`inv_far = fl(inv · FAR_GROW)`), so that rounding never misses a grazed box.
///
/// pbrt-v4 multiplies the computed far distance by 1 + 2γ₃: the near and far distances each
/// carry a relative error of at most γ₃ (the subtraction, the reciprocal and the product).
/// Folding the factor into the reciprocal adds one rounding to the far side, γ₄ in all, so
/// the factor must cover (1 + γ₃)/(1 − γ₄) ≈ 1 + 7ε/2; 1 + 2γ₄ ≈ 1 + 8ε/2 does, and stays
/// above it after rounding to f32 (it is 1 + 4 ulps).
pub(crate) const FAR_GROW: f32 = 1.0 + 2.0 * gamma(4);

/// A ray prepared for slab tests: per axis, which of a box's planes it meets first.
struct Slabs {
    o: Vec3A,
    inv: Vec3A,
    inv_far: Vec3A,
    neg: BVec3A,
}

impl Slabs {
    #[inline(always)]
    fn new(o: Vec3, inv_d: Vec3) -> Self {
        let inv = Vec3A::from(inv_d);
        Self {
            o: Vec3A::from(o),
            inv,
            inv_far: inv * FAR_GROW,
            neg: inv.cmplt(Vec3A::ZERO),
        }
    }

    /// The ray's entry distance into a node's box, if it enters before `t_max`.
    ///
    /// The near and far planes are chosen by the direction's signs (Williams et al. 2005), the
    /// far distance is enlarged (see [`FAR_GROW`]) so that rounding never misses a grazed box,
    /// and a NaN distance (`0 · ∞`: an axis-parallel ray in a slab's plane) leaves the interval
    /// unconstrained, as pbrt's comparisons do.
    #[inline(always)]
    fn enter(&self, n: &BvhNode, t_max: f32) -> Option<f32> {
        let lo = Vec3A::from_vec4(Vec4::from_array(n.lo));
        let hi = Vec3A::from_vec4(Vec4::from_array(n.hi));
        let near_planes = Vec3A::select(self.neg, hi, lo);
        let far_planes = Vec3A::select(self.neg, lo, hi);
        let near = (near_planes - self.o) * self.inv;
        let far = (far_planes - self.o) * self.inv_far;
        let near = Vec3A::select(near.cmpeq(near), near, Vec3A::NEG_INFINITY);
        let far = Vec3A::select(far.cmpeq(far), far, Vec3A::INFINITY);
        let t0 = near.max_element().max(0.0);
        let t1 = far.min_element().min(t_max);
        (t0 <= t1).then_some(t0)
    }
}

/// The references the builders start from: each primitive's bounds (a non-finite one's as a
/// point at the origin, so that it cannot stretch the tree).
fn references(prims: &[PrimBounds]) -> Vec<PrimRef> {
    prims
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let ok = p.min.is_finite() && p.max.is_finite();
            PrimRef {
                min: if ok { p.min } else { Vec3::ZERO },
                max: if ok { p.max } else { Vec3::ZERO },
                index: i as u32,
            }
        })
        .collect()
}

fn leaf(refs: &[PrimRef], first: usize) -> Build {
    let mut bounds = Bounds::EMPTY;
    for r in refs {
        bounds.grow(r.min, r.max);
    }
    Build::Leaf {
        bounds,
        first,
        count: refs.len(),
    }
}

/// What the SAH charges.
#[derive(Clone, Copy)]
struct Cost {
    block: usize,
    intersect: f32,
}

impl Cost {
    /// The costs for primitives tested `block` at a time.
    fn of_blocks(block: usize) -> Self {
        Cost {
            block: block.max(1),
            // A block's test costs more than one primitive's, less than `block` of them.
            intersect: if block > 1 {
                BLOCK_INTERSECT_COST
            } else {
                INTERSECT_COST
            },
        }
    }

    #[inline]
    fn prims(&self, count: usize) -> f32 {
        count.div_ceil(self.block) as f32 * self.intersect
    }
}

fn build(refs: &mut [PrimRef], first: usize, depth: usize, cost_of: Cost) -> Build {
    let n = refs.len();
    if n <= 2 {
        return leaf(refs, first);
    }
    let mut bounds = Bounds::EMPTY;
    let mut centroids = Bounds::EMPTY;
    for r in refs.iter() {
        bounds.grow(r.min, r.max);
        let c = r.centroid();
        centroids.grow(c, c);
    }
    let extent = centroids.max - centroids.min;
    // Leave room for median splits (which halve) to finish within MAX_DEPTH.
    let median_levels = (usize::BITS - (n / MAX_LEAF).max(1).leading_zeros()) as usize;
    let force_median = depth + median_levels + 1 >= MAX_DEPTH;
    let mut split: Option<usize> = None;

    if !force_median
        && extent.max_element() > 0.0
        && let Some(best) = best_object_split(refs, &centroids, &bounds, cost_of)
    {
        if best.cost >= cost_of.prims(n) && n <= MAX_LEAF {
            return leaf(refs, first);
        }
        let mid = partition(refs, |r| best.goes_left(r));
        if mid > 0 && mid < n {
            split = Some(mid);
        }
    }
    let mid = match split {
        Some(m) => m,
        None => {
            if n <= MAX_LEAF {
                return leaf(refs, first);
            }
            // Nothing separates these primitives (or the depth limit is near): split them in
            // half along the widest centroid axis, by index order if the centroids coincide.
            let axis = extent.max_position();
            let half = n / 2;
            if extent[axis] > 0.0 {
                refs.select_nth_unstable_by(half, |a, b| {
                    a.centroid()[axis].total_cmp(&b.centroid()[axis])
                });
            }
            half
        }
    };
    let (left, right) = refs.split_at_mut(mid);
    let (l, r) = if n > PARALLEL_THRESHOLD {
        rayon::join(
            || build(left, first, depth + 1, cost_of),
            || build(right, first + mid, depth + 1, cost_of),
        )
    } else {
        (
            build(left, first, depth + 1, cost_of),
            build(right, first + mid, depth + 1, cost_of),
        )
    };
    Build::Interior {
        bounds,
        children: Box::new([l, r]),
    }
}

/// The best binned-SAH split of `refs` by their centroids (`centroids` their bounds, `bounds`
/// those of the refs themselves), if any separates them.
#[derive(Clone, Copy)]
struct ObjectSplit {
    /// Its SAH cost.
    cost: f32,
    axis: usize,
    /// The first bin of the right side.
    bin: usize,
    /// Where the bins start on `axis`, and how many there are per unit.
    origin: f32,
    scale: f32,
    /// The two sides' bounds.
    left: Bounds,
    right: Bounds,
}

impl ObjectSplit {
    /// Whether `r` goes to the left side.
    #[inline]
    fn goes_left(&self, r: &PrimRef) -> bool {
        bin_of(r.centroid()[self.axis], self.origin, self.scale) < self.bin
    }
}

/// The bin of coordinate `x`, for bins from `origin` with `scale` of them per unit.
#[inline]
fn bin_of(x: f32, origin: f32, scale: f32) -> usize {
    (((x - origin) * scale) as usize).min(BINS - 1)
}

fn best_object_split(
    refs: &[PrimRef],
    centroids: &Bounds,
    bounds: &Bounds,
    cost_of: Cost,
) -> Option<ObjectSplit> {
    let extent = centroids.max - centroids.min;
    let mut best: Option<ObjectSplit> = None;
    for axis in 0..3 {
        if extent[axis] <= 0.0 {
            continue;
        }
        let (origin, scale) = (centroids.min[axis], BINS as f32 / extent[axis]);
        let mut bins = [Bin::EMPTY; BINS];
        for r in refs {
            let b = &mut bins[bin_of(r.centroid()[axis], origin, scale)];
            b.bounds.grow(r.min, r.max);
            b.left += 1;
            b.right += 1;
        }
        if let Some(c) = cheapest_boundary(&bins, bounds, cost_of)
            && best.is_none_or(|b| c.cost < b.cost)
        {
            best = Some(ObjectSplit {
                cost: c.cost,
                axis,
                bin: c.bin,
                origin,
                scale,
                left: c.left,
                right: c.right,
            });
        }
    }
    best.filter(|b| b.cost.is_finite())
}

/// A bin of a binned SAH sweep: the bounds of what lies in it, and how many references it adds
/// to a left side and to a right side (the same for an object split's bins; the references
/// that start and that end in it for a spatial split's).
#[derive(Clone, Copy)]
struct Bin {
    bounds: Bounds,
    left: usize,
    right: usize,
}

impl Bin {
    const EMPTY: Bin = Bin {
        bounds: Bounds::EMPTY,
        left: 0,
        right: 0,
    };
}

/// The cheapest boundary between bins, for the SAH.
#[derive(Clone, Copy)]
struct Boundary {
    cost: f32,
    /// The first bin on the right.
    bin: usize,
    left: Bounds,
    right: Bounds,
}

/// The boundary between `bins` of least SAH cost within `bounds`, leaving neither side empty
/// (the first of equal ones).
fn cheapest_boundary(bins: &[Bin; BINS], bounds: &Bounds, cost_of: Cost) -> Option<Boundary> {
    // Sweep from the right, then from the left.
    let mut right = [(Bounds::EMPTY, 0usize); BINS];
    let mut acc = (Bounds::EMPTY, 0);
    for i in (1..BINS).rev() {
        acc.0.grow(bins[i].bounds.min, bins[i].bounds.max);
        acc.1 += bins[i].right;
        right[i] = acc;
    }
    let mut best: Option<Boundary> = None;
    let mut acc = (Bounds::EMPTY, 0);
    for i in 0..BINS - 1 {
        acc.0.grow(bins[i].bounds.min, bins[i].bounds.max);
        acc.1 += bins[i].left;
        let (rb, rc) = right[i + 1];
        if acc.1 == 0 || rc == 0 {
            continue;
        }
        let cost = TRAVERSE_COST
            + (acc.0.area() * cost_of.prims(acc.1) + rb.area() * cost_of.prims(rc))
                / bounds.area().max(f32::MIN_POSITIVE);
        if best.is_none_or(|b| cost < b.cost) {
            best = Some(Boundary {
                cost,
                bin: i + 1,
                left: acc.0,
                right: rb,
            });
        }
    }
    best
}

fn partition(refs: &mut [PrimRef], pred: impl Fn(&PrimRef) -> bool) -> usize {
    let mut i = 0;
    for j in 0..refs.len() {
        if pred(&refs[j]) {
            refs.swap(i, j);
            i += 1;
        }
    }
    i
}

fn flatten(b: &Build, at: usize, nodes: &mut Vec<BvhNode>, depth: usize, max_depth: &mut usize) {
    *max_depth = (*max_depth).max(depth);
    match b {
        Build::Leaf {
            bounds,
            first,
            count,
        } => {
            nodes[at] = BvhNode::new(bounds.min, *first as u32, bounds.max, *count as u32);
        }
        Build::Interior { bounds, children } => {
            let left = nodes.len();
            let blank = nodes[at];
            nodes.push(blank);
            nodes.push(blank);
            nodes[at] = BvhNode::new(bounds.min, left as u32, bounds.max, INTERIOR);
            flatten(&children[0], left, nodes, depth + 1, max_depth);
            flatten(&children[1], left + 1, nodes, depth + 1, max_depth);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point_prims(points: &[Vec3]) -> Vec<PrimBounds> {
        points
            .iter()
            .map(|&p| PrimBounds { min: p, max: p })
            .collect()
    }

    #[test]
    fn node_is_32_bytes() {
        assert_eq!(std::mem::size_of::<BvhNode>(), 32);
    }

    #[test]
    fn every_primitive_is_in_exactly_one_leaf_and_inside_its_bounds() {
        let mut pts = Vec::new();
        let mut s = 1u32;
        for _ in 0..20_000 {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let f = |k: u32| ((s >> k) & 1023) as f32 / 100.0;
            pts.push(Vec3::new(f(0), f(10), f(20)));
        }
        let prims = point_prims(&pts);
        let bvh = Bvh::build(&prims);
        let mut seen = vec![0u32; pts.len()];
        for n in &bvh.nodes {
            if n.is_leaf() {
                for slot in n.a()..n.a() + n.b() {
                    let p = pts[bvh.order[slot as usize] as usize];
                    assert!(p.cmpge(n.min()).all() && p.cmple(n.max()).all());
                    seen[bvh.order[slot as usize] as usize] += 1;
                }
            }
        }
        assert!(seen.iter().all(|&c| c == 1));
        assert!(bvh.depth < MAX_DEPTH);
    }

    #[test]
    fn identical_centroids_terminate_with_bounded_leaves() {
        let prims = point_prims(&vec![Vec3::new(1.0, 2.0, 3.0); 1_000_000]);
        let bvh = Bvh::build(&prims);
        let biggest = bvh
            .nodes
            .iter()
            .filter(|n| n.is_leaf())
            .map(|n| n.b())
            .max()
            .unwrap();
        println!(
            "10^6 identical centroids: {} nodes, depth {}, largest leaf {biggest}",
            bvh.nodes.len(),
            bvh.depth
        );
        assert!(biggest as usize <= MAX_LEAF);
        assert!(bvh.depth < MAX_DEPTH);
    }

    #[test]
    fn one_primitive_and_nan_input() {
        let one = Bvh::build(&point_prims(&[Vec3::ONE]));
        assert_eq!(one.nodes.len(), 1);
        assert!(one.nodes[0].is_leaf());
        let nan = Bvh::build(&point_prims(&[
            Vec3::NAN,
            Vec3::ONE,
            Vec3::splat(f32::INFINITY),
        ]));
        assert_eq!(nan.order.len(), 3);
        assert!(Bvh::build(&[]).nodes.is_empty());
    }
}
