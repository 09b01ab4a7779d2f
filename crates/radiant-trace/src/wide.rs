//! A four-wide BVH, collapsed from the binary one: each node holds its four children's boxes
//! in structure-of-arrays form, so one SIMD slab test decides all four.
//!
//! A binary traversal of an incoherent ray on a real model visits about 28 nodes, and each
//! visit is a short chain of dependent arithmetic ending in a hard-to-predict branch. Four
//! children per node cut the visits to about 12 (on DamagedHelmet) and test the boxes side
//! by side. The
//! slab test is the binary one's, lane for lane: near and far planes chosen by the direction's
//! signs, the far distance enlarged by 2γ₃, and a NaN distance (`0 · ∞`) leaving the interval
//! unconstrained. Leaves are the binary tree's leaves, unchanged, so which primitives a ray is
//! tested against, and therefore every hit, is decided by the same boxes.

use glam::{Vec3, Vec4};

use crate::bvh::{Bvh, MAX_DEPTH};
use crate::ray::gamma;

/// A child reference: an interior node's index, or (with this bit) a leaf's index.
const LEAF: u32 = 0x8000_0000;
/// An unused child slot.
const EMPTY: u32 = u32::MAX;

/// Four children's boxes, as `planes[0..3]` = minimum x, y, z and `planes[3..6]` = maximum
/// x, y, z, one lane per child; and their references. 128 bytes, two cache lines.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Node4 {
    planes: [[f32; 4]; 6],
    child: [u32; 4],
    _pad: [u32; 4],
}

/// A four-wide hierarchy over the same leaves (and leaf order) as a [`Bvh`].
#[derive(Clone, Debug, Default)]
pub struct Bvh4 {
    nodes: Vec<Node4>,
    /// Leaves: the first primitive slot and the count.
    leaves: Vec<(u32, u32)>,
    /// The root: an interior node, a leaf (a hierarchy of one leaf), or [`EMPTY`].
    root: u32,
}

impl Bvh4 {
    /// Collapses `bvh`: every interior node takes the children of its largest interior
    /// children until it has four.
    pub fn from_binary(bvh: &Bvh) -> Self {
        let mut out = Self {
            nodes: Vec::with_capacity(bvh.nodes.len() / 3 + 1),
            leaves: Vec::with_capacity(bvh.nodes.len() / 2 + 1),
            root: EMPTY,
        };
        if bvh.nodes.is_empty() {
            return out;
        }
        out.root = out.collapse(bvh, 0);
        out
    }

    /// Number of four-wide nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Emits binary node `i` and everything below it; returns its reference.
    fn collapse(&mut self, bvh: &Bvh, i: usize) -> u32 {
        let n = &bvh.nodes[i];
        if n.is_leaf() {
            let r = self.leaves.len() as u32 | LEAF;
            self.leaves.push((n.a(), n.b()));
            return r;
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
        let at = self.nodes.len();
        self.nodes.push(Node4 {
            // Unused slots: an inverted box, and EMPTY, which traversal also checks.
            planes: [
                [f32::INFINITY; 4],
                [f32::INFINITY; 4],
                [f32::INFINITY; 4],
                [f32::NEG_INFINITY; 4],
                [f32::NEG_INFINITY; 4],
                [f32::NEG_INFINITY; 4],
            ],
            child: [EMPTY; 4],
            _pad: [0; 4],
        });
        for (lane, &k) in kids.iter().enumerate() {
            let (lo, hi) = (bvh.nodes[k].min(), bvh.nodes[k].max());
            let r = self.collapse(bvh, k);
            let node = &mut self.nodes[at];
            for axis in 0..3 {
                node.planes[axis][lane] = lo[axis];
                node.planes[3 + axis][lane] = hi[axis];
            }
            node.child[lane] = r;
        }
        at as u32
    }

    /// As [`Bvh::traverse`]: visits the leaves a ray may hit, nearest box first, calling
    /// `leaf(first, count, t_max)`; `leaf` may shrink `t_max` and returns `true` to stop.
    #[inline]
    pub fn traverse(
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
            // One leaf and no box of its own: the caller's primitive tests decide.
            let (first, count) = self.leaves[(self.root & !LEAF) as usize];
            leaf(first as usize, count as usize, t_max);
            return;
        }
        let rays = Rays::new(o, inv_d);
        // Each four-wide level replaces at least one binary level, so the binary depth bounds
        // the stack; each visit pushes at most three entries.
        let mut stack = [(0u32, 0f32); 3 * MAX_DEPTH + 4];
        let mut sp = 0usize;
        let mut node = self.root;
        loop {
            let n = &self.nodes[node as usize];
            let (t0, mask) = rays.enter(n, *t_max);
            // The hit children, nearest first (insertion sort of at most four).
            let mut hits = [(0u32, 0f32); 4];
            let mut count = 0usize;
            let mut bits = mask;
            while bits != 0 {
                let lane = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let c = n.child[lane];
                if c == EMPTY {
                    continue;
                }
                let t = t0[lane];
                let mut j = count;
                while j > 0 && hits[j - 1].1 > t {
                    hits[j] = hits[j - 1];
                    j -= 1;
                }
                hits[j] = (c, t);
                count += 1;
            }
            // Onto the stack farthest first, so that the nearest is popped next.
            let mut stop = false;
            for &(c, t) in hits[..count].iter().rev() {
                stack[sp] = (c, t);
                sp += 1;
            }
            // Pop entries until an interior node that can still hold a nearer hit.
            loop {
                if sp == 0 {
                    return;
                }
                sp -= 1;
                let (c, t) = stack[sp];
                if t > *t_max {
                    continue;
                }
                if c & LEAF != 0 {
                    let (first, count) = self.leaves[(c & !LEAF) as usize];
                    if leaf(first as usize, count as usize, t_max) {
                        stop = true;
                        break;
                    }
                    continue;
                }
                node = c;
                break;
            }
            if stop {
                return;
            }
        }
    }
}

/// A ray prepared for four-wide slab tests: origin and inverse direction splatted per axis,
/// and per axis which plane row it meets first.
struct Rays {
    o: [Vec4; 3],
    inv: [Vec4; 3],
    near: [usize; 3],
    far: [usize; 3],
}

impl Rays {
    #[inline(always)]
    fn new(o: Vec3, inv_d: Vec3) -> Self {
        let neg = |a: usize| inv_d[a] < 0.0 || (inv_d[a] == 0.0 && inv_d[a].is_sign_negative());
        Self {
            o: [Vec4::splat(o.x), Vec4::splat(o.y), Vec4::splat(o.z)],
            inv: [
                Vec4::splat(inv_d.x),
                Vec4::splat(inv_d.y),
                Vec4::splat(inv_d.z),
            ],
            near: [0, 1, 2].map(|a| if neg(a) { 3 + a } else { a }),
            far: [0, 1, 2].map(|a| if neg(a) { a } else { 3 + a }),
        }
    }

    /// The entry distances into the four boxes, and a bit per lane whose box the ray enters
    /// before `t_max`.
    #[inline(always)]
    fn enter(&self, n: &Node4, t_max: f32) -> ([f32; 4], u32) {
        let grow = Vec4::splat(1.0 + 2.0 * gamma(3));
        let mut t0 = Vec4::ZERO;
        let mut t1 = Vec4::splat(t_max);
        for a in 0..3 {
            let near = (Vec4::from_array(n.planes[self.near[a]]) - self.o[a]) * self.inv[a];
            let far = (Vec4::from_array(n.planes[self.far[a]]) - self.o[a]) * self.inv[a] * grow;
            // A NaN distance (0 · ∞) leaves the interval unconstrained on this axis: glam's
            // `max` and `min` return the other operand when `self` is NaN (SSE's maxps and
            // minps return their second operand; the scalar fallback ignores a NaN), which
            // `nan_distances_leave_the_interval_unconstrained` pins down.
            t0 = near.max(t0);
            t1 = far.min(t1);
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

    /// Every leaf a ray reaches through one hierarchy it reaches through the other: the
    /// four-wide tree tests the same boxes.
    #[test]
    fn visits_the_same_leaves_as_the_binary_tree() {
        for n in [1usize, 2, 3, 7, 100, 5000] {
            let bvh = Bvh::build(&boxes(n, n as u64));
            let wide = Bvh4::from_binary(&bvh);
            let mut rng = Rng::new(7, n as u64);
            for _ in 0..500 {
                let o = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 14.0 - 2.0;
                let mut d = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 2.0 - 1.0;
                // Axis-parallel rays, with signed zeros, as well.
                if rng.f32() < 0.3 {
                    d = Vec3::new(d.x, 0.0, -0.0);
                }
                let inv = Vec3::ONE / d;
                let collect = |visit: Walk<'_>| {
                    let mut v = Vec::new();
                    visit(&mut |f, c, _| {
                        v.push((f, c));
                        false
                    });
                    v.sort();
                    v
                };
                let a = collect(&|f| bvh.traverse(o, inv, &mut { f32::INFINITY }, f));
                let b = collect(&|f| wide.traverse(o, inv, &mut { f32::INFINITY }, f));
                if bvh.nodes[0].is_leaf() {
                    // A lone leaf has no box in the wide tree; it is always visited.
                    assert!(b.len() == 1 && a.len() <= 1, "n = {n}");
                } else {
                    assert_eq!(a, b, "n = {n}, o = {o}, d = {d}");
                }
            }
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
        let wide = Bvh4::from_binary(&bvh);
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
        let wide = Bvh4::from_binary(&bvh);
        let interior = bvh.nodes.iter().filter(|n| !n.is_leaf()).count();
        assert!(
            wide.node_count() * 2 < interior,
            "{} four-wide nodes for {interior} binary interior nodes",
            wide.node_count()
        );
        assert!(Bvh4::from_binary(&Bvh::default()).node_count() == 0);
    }
}
