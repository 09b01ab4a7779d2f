//! A four-wide BVH, collapsed from the binary one: each node holds its four children's boxes
//! in structure-of-arrays form, so one SIMD slab test decides all four.
//!
//! A binary traversal of an incoherent ray on a real model visits about 28 nodes, and each
//! visit is a short chain of dependent arithmetic ending in a hard-to-predict branch. Four
//! children per node cut the visits to about 11 (bounce rays on DamagedHelmet) and test the
//! boxes side by side. The walk is compiled once per octant of ray directions, so which plane
//! of each slab is near is a constant, and, as in Embree's single-ray kernels, a node with one
//! hit child goes on without touching the stack and one with two pushes only the farther.
//!
//! The slab test is the binary one's, lane for lane: near and far planes chosen by the
//! direction's signs, the far distance enlarged by 1 + 2γ₄ (folded into the inverse
//! direction), and a NaN distance (`0 · ∞`) leaving the interval unconstrained. Leaves are the
//! binary tree's leaves, unchanged, so which primitives a ray is tested against, and
//! therefore every hit, is decided by the same boxes.

use glam::{Vec3, Vec4};

use crate::bvh::{Bvh, FAR_GROW, MAX_LEAF};

/// Stack entries kept in place: enough for any walk of a tree of up to ten levels (three
/// entries per level at most), and few enough that clearing them for each ray is a handful of
/// stores rather than a call to `memset` (a 48-entry stack measured as slow as 192).
const STACK: usize = 30;

/// A child reference: an interior node's index, or (with this bit) a leaf. A leaf's reference
/// holds its count less one in the three bits below this one, and its first block in the
/// rest, so that reaching a leaf's primitives takes no lookup.
const LEAF: u32 = 0x8000_0000;
/// Where a leaf reference's count starts.
const COUNT_SHIFT: u32 = 28;
/// A leaf reference's first block.
const START: u32 = (1 << COUNT_SHIFT) - 1;
// Counts of 1 to 8 fit in the reference's three bits.
const _: () = assert!(MAX_LEAF <= 8);
/// An unused child slot.
const EMPTY: u32 = u32::MAX;

/// Four children's boxes, as `planes[0..3]` = minimum x, y, z and `planes[3..6]` = maximum
/// x, y, z, one lane per child; and their references. 128 bytes, two cache lines.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Node4 {
    planes: [[f32; 4]; 6],
    child: [u32; 4],
    /// A bit per lane that holds a child.
    valid: u32,
    _pad: [u32; 3],
}

/// One leaf of a [`Bvh4`]: a binary leaf, and where its blocks start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WideLeaf {
    /// The binary leaf's first primitive slot (in [`Bvh::order`]).
    pub first: u32,
    /// Its number of primitives, 1 to [`MAX_LEAF`].
    pub count: u32,
    /// Its first block: the leaves' primitives are laid out in blocks of the size given to
    /// [`Bvh4::from_binary`], each leaf starting a new block, in the order of
    /// [`Bvh4::leaves`]. The walk hands a leaf to its caller by this and the count.
    pub start: u32,
}

/// A four-wide hierarchy over the same leaves as a [`Bvh`].
#[derive(Clone, Debug, Default)]
pub struct Bvh4 {
    nodes: Vec<Node4>,
    /// The leaves, in the order their blocks are laid out.
    leaves: Vec<WideLeaf>,
    /// Primitives per block.
    block: u32,
    /// Blocks used so far.
    blocks: u32,
    /// The root: an interior node, a leaf (a hierarchy of one leaf), or [`EMPTY`].
    root: u32,
    /// Interior levels on the longest path from the root: a walk pushes at most three entries
    /// per level, so it needs at most `3 · depth` stack entries.
    depth: usize,
}

impl Bvh4 {
    /// Collapses `bvh`: every interior node takes the children of its largest interior
    /// children until it has four. Each leaf's primitives will be stored from a new block of
    /// `block` primitives (see [`WideLeaf::start`]).
    ///
    /// # Panics
    ///
    /// If the leaves need 2²⁸ blocks or more (a mesh of more than a billion triangles in
    /// blocks of four), which a leaf reference cannot address; or if a leaf of `bvh` holds no
    /// primitive or more than [`MAX_LEAF`], which [`Bvh::build`] never makes.
    pub fn from_binary(bvh: &Bvh, block: usize) -> Self {
        let mut out = Self {
            nodes: Vec::with_capacity(bvh.nodes.len() / 3 + 1),
            leaves: Vec::with_capacity(bvh.nodes.len() / 2 + 1),
            block: block.max(1) as u32,
            blocks: 0,
            root: EMPTY,
            depth: 0,
        };
        if bvh.nodes.is_empty() {
            return out;
        }
        out.root = out.collapse(bvh, 0, 1);
        out
    }

    /// Number of four-wide nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Interior levels on the longest path from the root (0 for an empty tree or a lone leaf).
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// The number of blocks the leaves take, each starting a new one.
    pub fn block_count(&self) -> usize {
        self.blocks as usize
    }

    /// Emits binary node `i` and everything below it; returns its reference.
    fn collapse(&mut self, bvh: &Bvh, i: usize, level: usize) -> u32 {
        let n = &bvh.nodes[i];
        if n.is_leaf() {
            let (first, count) = (n.a(), n.b());
            assert!(
                (1..=MAX_LEAF as u32).contains(&count),
                "a binary leaf holds 1 to MAX_LEAF primitives"
            );
            let start = self.blocks;
            assert!(
                start <= START,
                "a four-wide BVH addresses at most 2^28 blocks of primitives"
            );
            self.blocks += count.div_ceil(self.block);
            self.leaves.push(WideLeaf {
                first,
                count,
                start,
            });
            return LEAF | (count - 1) << COUNT_SHIFT | start;
        }
        // Open the child with the largest surface area until there are four.
        let mut kids: Vec<usize> = vec![n.a() as usize, n.a() as usize + 1];
        while kids.len() < 4 {
            let area = |k: usize| {
                let e = bvh.nodes[k].max() - bvh.nodes[k].min();
                e.x * e.y + e.y * e.z + e.z * e.x
            };
            let Some((pos, _)) = kids
                .iter()
                .enumerate()
                .filter(|(_, k)| !bvh.nodes[**k].is_leaf())
                .max_by(|a, b| area(*a.1).total_cmp(&area(*b.1)))
            else {
                break;
            };
            let k = kids.swap_remove(pos);
            let first = bvh.nodes[k].a() as usize;
            kids.extend([first, first + 1]);
        }
        self.depth = self.depth.max(level);
        let at = self.nodes.len();
        self.nodes.push(Node4 {
            // Unused slots: an inverted box, EMPTY, and no bit in `valid`.
            planes: [
                [f32::INFINITY; 4],
                [f32::INFINITY; 4],
                [f32::INFINITY; 4],
                [f32::NEG_INFINITY; 4],
                [f32::NEG_INFINITY; 4],
                [f32::NEG_INFINITY; 4],
            ],
            child: [EMPTY; 4],
            valid: 0,
            _pad: [0; 3],
        });
        for (lane, &k) in kids.iter().enumerate() {
            let (lo, hi) = (bvh.nodes[k].min(), bvh.nodes[k].max());
            let r = self.collapse(bvh, k, level + 1);
            let node = &mut self.nodes[at];
            for axis in 0..3 {
                node.planes[axis][lane] = lo[axis];
                node.planes[3 + axis][lane] = hi[axis];
            }
            node.child[lane] = r;
            node.valid |= 1 << lane;
        }
        at as u32
    }

    /// As [`Bvh::traverse`]: visits the leaves a ray may hit, nearest box first, calling
    /// `leaf(start, count, t_max)` with the leaf's first block and its number of primitives
    /// (see [`WideLeaf`]); `leaf` may shrink `t_max` and returns `true` to stop.
    ///
    /// As in Embree's single-ray kernels, a node with one hit child is descended into without
    /// touching the stack, one with two pushes only the farther, and only three or four hits
    /// are sorted.
    #[inline]
    pub fn traverse(
        &self,
        o: Vec3,
        inv_d: Vec3,
        t_max: &mut f32,
        leaf: impl FnMut(usize, usize, &mut f32) -> bool,
    ) {
        self.traverse_with_stack::<STACK>(o, inv_d, t_max, leaf);
    }

    /// [`traverse`](Self::traverse) with `N` stack entries in place (tests use few, so that
    /// walks spill).
    #[inline(always)]
    fn traverse_with_stack<const N: usize>(
        &self,
        o: Vec3,
        inv_d: Vec3,
        t_max: &mut f32,
        mut leaf: impl FnMut(usize, usize, &mut f32) -> bool,
    ) {
        if self.root == EMPTY {
            return;
        }
        if self.root & LEAF != 0 {
            // A lone leaf (a mesh of a few triangles) has no box of its own: the caller's
            // primitive tests decide, and no stack is needed.
            let (start, count) = leaf_of(self.root);
            leaf(start, count, t_max);
            return;
        }
        // One walk per octant of directions, so that which plane of each slab is near is a
        // constant. The sign bits (x in bit 0, y in 1, z in 2) pick it, without a branch per
        // axis; a negative zero counts as negative, since its inverse is −∞.
        match inv_d.is_negative_bitmask() {
            0 => self.walk::<0, 0, 0, N>(o, inv_d, t_max, leaf),
            1 => self.walk::<3, 0, 0, N>(o, inv_d, t_max, leaf),
            2 => self.walk::<0, 3, 0, N>(o, inv_d, t_max, leaf),
            3 => self.walk::<3, 3, 0, N>(o, inv_d, t_max, leaf),
            4 => self.walk::<0, 0, 3, N>(o, inv_d, t_max, leaf),
            5 => self.walk::<3, 0, 3, N>(o, inv_d, t_max, leaf),
            6 => self.walk::<0, 3, 3, N>(o, inv_d, t_max, leaf),
            _ => self.walk::<3, 3, 3, N>(o, inv_d, t_max, leaf),
        }
    }

    /// The walk for one octant, from an interior root: `X`, `Y` and `Z` are 3 where the
    /// direction is negative on that axis (the near plane is the maximum) and 0 elsewhere; `N`
    /// stack entries are kept in place.
    #[inline(always)]
    fn walk<const X: usize, const Y: usize, const Z: usize, const N: usize>(
        &self,
        o: Vec3,
        inv_d: Vec3,
        t_max: &mut f32,
        mut leaf: impl FnMut(usize, usize, &mut f32) -> bool,
    ) {
        let rays = Rays::new(o, inv_d);
        // A ray that misses the root's four boxes (most primary rays around a model) returns
        // before the stack is cleared.
        let n = &self.nodes[self.root as usize];
        if rays.enter::<X, Y, Z>(n, *t_max).1 & n.valid == 0 {
            return;
        }
        let mut stack = Stack::<N>::new();
        let mut cur = self.root;
        'walk: loop {
            // Descend through interior nodes to a leaf, or to a node whose boxes all miss.
            while cur & LEAF == 0 {
                let n = &self.nodes[cur as usize];
                let (t0, hit) = rays.enter::<X, Y, Z>(n, *t_max);
                let mut mask = hit & n.valid;
                if mask == 0 {
                    break;
                }
                let a = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                if mask == 0 {
                    cur = n.child[a];
                    continue;
                }
                let b = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let (ca, cb) = (n.child[a], n.child[b]);
                let (ta, tb) = (t0[a], t0[b]);
                if mask == 0 {
                    if ta <= tb {
                        stack.push((cb, tb));
                        cur = ca;
                    } else {
                        stack.push((ca, ta));
                        cur = cb;
                    }
                    continue;
                }
                // Three or four: sort by entry distance (at most six compare-swaps), push all
                // but the nearest, farthest first.
                let mut hits = [(ca, ta), (cb, tb), (0, f32::INFINITY), (0, f32::INFINITY)];
                let mut count = 2;
                while mask != 0 {
                    let l = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    hits[count] = (n.child[l], t0[l]);
                    count += 1;
                }
                for i in 1..count {
                    let mut j = i;
                    while j > 0 && hits[j - 1].1 > hits[j].1 {
                        hits.swap(j - 1, j);
                        j -= 1;
                    }
                }
                for &e in hits[1..count].iter().rev() {
                    stack.push(e);
                }
                cur = hits[0].0;
            }
            if cur & LEAF != 0 {
                let (start, count) = leaf_of(cur);
                if leaf(start, count, t_max) {
                    return;
                }
            }
            // Pop the next entry that can still hold a nearer hit.
            while let Some((c, t)) = stack.pop() {
                if t <= *t_max {
                    cur = c;
                    continue 'walk;
                }
            }
            return;
        }
    }

    /// The leaves, in the order their blocks are laid out.
    pub fn leaves(&self) -> &[WideLeaf] {
        &self.leaves
    }
}

/// A leaf reference's first block and count.
#[inline(always)]
fn leaf_of(r: u32) -> (usize, usize) {
    ((r & START) as usize, ((r >> COUNT_SHIFT & 7) + 1) as usize)
}

/// A walk's stack of (node, entry distance): `N` entries in place, and more on the heap only
/// when a walk needs them (a tree deeper than `N / 3` levels, and a ray that hits three or
/// four children at many of its nodes), so that it never overflows and costs no allocation in
/// the usual case.
struct Stack<const N: usize> {
    near: [(u32, f32); N],
    spill: Vec<(u32, f32)>,
    len: usize,
}

impl<const N: usize> Stack<N> {
    #[inline(always)]
    fn new() -> Self {
        Self {
            near: [(0, 0.0); N],
            spill: Vec::new(),
            len: 0,
        }
    }

    #[inline(always)]
    fn push(&mut self, e: (u32, f32)) {
        if self.len < N {
            self.near[self.len] = e;
        } else {
            self.spill.push(e);
        }
        self.len += 1;
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<(u32, f32)> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        if self.len < N {
            Some(self.near[self.len])
        } else {
            self.spill.pop()
        }
    }
}

/// A ray prepared for four-wide slab tests: origin and inverse direction splatted per axis.
struct Rays {
    o: [Vec4; 3],
    inv: [Vec4; 3],
    /// `inv · FAR_GROW`, for the far planes.
    inv_far: [Vec4; 3],
}

impl Rays {
    #[inline(always)]
    fn new(o: Vec3, inv_d: Vec3) -> Self {
        Self {
            o: [Vec4::splat(o.x), Vec4::splat(o.y), Vec4::splat(o.z)],
            inv: [
                Vec4::splat(inv_d.x),
                Vec4::splat(inv_d.y),
                Vec4::splat(inv_d.z),
            ],
            inv_far: [
                Vec4::splat(inv_d.x * FAR_GROW),
                Vec4::splat(inv_d.y * FAR_GROW),
                Vec4::splat(inv_d.z * FAR_GROW),
            ],
        }
    }

    /// The entry distances into the four boxes, and a bit per lane whose box the ray enters
    /// before `t_max`; `X`, `Y`, `Z` as in [`Bvh4::walk`].
    #[inline(always)]
    fn enter<const X: usize, const Y: usize, const Z: usize>(
        &self,
        n: &Node4,
        t_max: f32,
    ) -> ([f32; 4], u32) {
        let near = [X, 1 + Y, 2 + Z];
        let far = [3 - X, 4 - Y, 5 - Z];
        let mut t0 = Vec4::ZERO;
        let mut t1 = Vec4::splat(t_max);
        for a in 0..3 {
            let tn = (Vec4::from_array(n.planes[near[a]]) - self.o[a]) * self.inv[a];
            let tf = (Vec4::from_array(n.planes[far[a]]) - self.o[a]) * self.inv_far[a];
            // A NaN distance (0 · ∞) leaves the interval unconstrained on this axis: glam's
            // `max` and `min` return the other operand when `self` is NaN (SSE's maxps and
            // minps return their second operand; the scalar fallback ignores a NaN), which
            // `nan_distances_leave_the_interval_unconstrained` pins down.
            t0 = tn.max(t0);
            t1 = tf.min(t1);
        }
        (t0.to_array(), t0.cmple(t1).bitmask())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::PrimBounds;
    use crate::sampling::Rng;

    /// A leaf callback, and a walk that calls it.
    type Visit<'a> = &'a mut dyn FnMut(usize, usize, &mut f32) -> bool;
    type Walk<'a> = &'a dyn Fn(Visit<'_>);

    fn boxes(n: usize, seed: u64) -> Vec<PrimBounds> {
        let mut rng = Rng::new(seed, 1);
        (0..n)
            .map(|_| {
                let c = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 10.0;
                let e = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 0.3;
                PrimBounds {
                    min: c - e,
                    max: c + e,
                }
            })
            .collect()
    }

    /// Tiny boxes at exponentially growing distances: the SAH peels them off one at a time,
    /// so the tree is as deep as the builder allows.
    fn deep_boxes() -> Vec<PrimBounds> {
        (0..400)
            .map(|i| {
                let c = Vec3::new(1.05f32.powi(i) - 1.0, 0.5, 0.5);
                PrimBounds {
                    min: c - 0.01,
                    max: c + 0.01,
                }
            })
            .collect()
    }

    /// Every leaf a ray reaches through one hierarchy it reaches through the other: the
    /// four-wide tree tests the same boxes, whether its stack spills to the heap or not.
    #[test]
    fn visits_the_same_leaves_as_the_binary_tree() {
        for n in [1usize, 2, 3, 7, 100, 5000, 0] {
            // n = 0 stands for the deep tree.
            let prims = if n == 0 {
                deep_boxes()
            } else {
                boxes(n, n as u64)
            };
            let bvh = Bvh::build(&prims);
            let wide = Bvh4::from_binary(&bvh, 4);
            // Blocks of four, each leaf starting its own, in the order of `leaves`.
            let mut next = 0;
            for l in wide.leaves() {
                assert_eq!(l.start, next);
                next += l.count.div_ceil(4);
            }
            assert_eq!(wide.block_count(), next as usize);
            let by_start: std::collections::HashMap<usize, WideLeaf> = wide
                .leaves()
                .iter()
                .map(|l| (l.start as usize, *l))
                .collect();
            // The shallow tree's walks fit in place; the deep tree's can spill.
            match n {
                5000 => assert!(3 * wide.depth() <= STACK, "{}", wide.depth()),
                0 => assert!(3 * wide.depth() > STACK, "{}", wide.depth()),
                _ => {}
            }
            let mut rng = Rng::new(7, n as u64);
            let mut reached = 0;
            for _ in 0..500 {
                let mut o = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 14.0 - 2.0;
                let mut d = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 2.0 - 1.0;
                if n == 0 {
                    // Along the row of boxes, both ways, grazing many of them.
                    o = Vec3::new(if d.x > 0.0 { -1.0 } else { 3e8 }, 0.5, 0.5);
                    d = Vec3::new(d.x, d.y * 1e-3, d.z * 1e-3);
                }
                // Axis-parallel rays, with signed zeros, as well.
                if rng.f32() < 0.3 {
                    d = Vec3::new(d.x, 0.0, -0.0);
                }
                let inv = Vec3::ONE / d;
                // Leaves as the binary tree knows them, (first slot, count); the wide walk's
                // (first block, count) is mapped to its binary leaf.
                let collect = |visit: Walk<'_>, wide_walk: bool| {
                    let mut v = Vec::new();
                    visit(&mut |x, c, _| {
                        let first = if wide_walk {
                            let l = by_start[&x];
                            assert_eq!(l.count as usize, c);
                            l.first as usize
                        } else {
                            x
                        };
                        v.push((first, c));
                        false
                    });
                    v.sort();
                    v
                };
                let a = collect(&|f| bvh.traverse(o, inv, &mut { f32::INFINITY }, f), false);
                let b = collect(&|f| wide.traverse(o, inv, &mut { f32::INFINITY }, f), true);
                // With two entries in place, most walks spill to the heap.
                let spilled = collect(
                    &|f| wide.traverse_with_stack::<2>(o, inv, &mut { f32::INFINITY }, f),
                    true,
                );
                assert_eq!(b, spilled, "n = {n}, o = {o}, d = {d}");
                if bvh.nodes[0].is_leaf() {
                    // A lone leaf has no box in the wide tree; it is always visited.
                    assert!(b.len() == 1 && a.len() <= 1, "n = {n}");
                } else {
                    assert_eq!(a, b, "n = {n}, o = {o}, d = {d}");
                }
                reached += b.len();
            }
            assert!(reached > 0, "n = {n}: no ray reached a leaf");
        }
    }

    #[test]
    fn nan_distances_leave_the_interval_unconstrained() {
        // What the slab test relies on.
        let nan = Vec4::splat(f32::NAN);
        assert_eq!(nan.max(Vec4::splat(2.0)), Vec4::splat(2.0));
        assert_eq!(nan.min(Vec4::splat(3.0)), Vec4::splat(3.0));
        // A ray in a box's face plane, parallel to it (0 · ∞ on that axis), enters the box in
        // both trees, as pbrt's comparisons have it.
        let prims: Vec<PrimBounds> = (0..6)
            .map(|i| PrimBounds {
                min: Vec3::new(i as f32 * 2.0, 0.0, 0.0),
                max: Vec3::new(i as f32 * 2.0 + 1.0, 1.0, 1.0),
            })
            .collect();
        let bvh = Bvh::build(&prims);
        let wide = Bvh4::from_binary(&bvh, 1);
        // On the bottom face the near distance is NaN, on the top face the far one.
        for (d, y) in [
            (Vec3::X, 0.0),
            (Vec3::X, 1.0),
            (Vec3::NEG_X, 0.0),
            (Vec3::NEG_X, 1.0),
        ] {
            let o = Vec3::new(if d.x > 0.0 { -1.0 } else { 20.0 }, y, 0.5);
            let inv = Vec3::ONE / d;
            let count = |t: Walk<'_>| {
                let mut n = 0;
                t(&mut |_, c, _| {
                    n += c;
                    false
                });
                n
            };
            let a = count(&|f| bvh.traverse(o, inv, &mut { f32::INFINITY }, f));
            let b = count(&|f| wide.traverse(o, inv, &mut { f32::INFINITY }, f));
            assert_eq!((a, b), (6, 6), "d = {d}, o = {o}");
        }
    }

    #[test]
    fn nodes_are_two_cache_lines_and_at_most_half_as_many() {
        assert_eq!(std::mem::size_of::<Node4>(), 128);
        let bvh = Bvh::build(&boxes(20_000, 3));
        let wide = Bvh4::from_binary(&bvh, 1);
        let interior = bvh.nodes.iter().filter(|n| !n.is_leaf()).count();
        assert!(
            wide.node_count() * 2 < interior,
            "{} four-wide nodes for {interior} binary interior nodes",
            wide.node_count()
        );
        assert!(Bvh4::from_binary(&Bvh::default(), 4).node_count() == 0);
    }
}
