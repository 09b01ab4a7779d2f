//! Wide BVHs, collapsed from the binary one: each node holds its `W` children's boxes in
//! structure-of-arrays form, so one SIMD slab test decides them all. Meshes are walked through
//! the eight-wide tree ([`Bvh8`]); the four-wide one ([`Bvh4`]) is kept for comparison.
//!
//! A binary traversal of an incoherent ray on a real model visits about 28 nodes, and each
//! visit is a short chain of dependent arithmetic ending in a hard-to-predict branch. Four
//! children per node cut the visits to about 11 (bounce rays on DamagedHelmet), eight to about
//! 7. The walk is compiled once per octant of ray directions, so which plane of each slab is
//! near is a constant, and, as in Embree's single-ray kernels, a node with one hit child goes
//! on without touching the stack, one with two pushes only the farther, and more are sorted.
//!
//! The slab test is the binary one's, lane for lane: near and far planes chosen by the
//! direction's signs, the far distance enlarged by 1 + 2γ₄ (folded into the inverse
//! direction), and a NaN distance (`0 · ∞`) leaving the interval unconstrained. Leaves are the
//! binary tree's leaves, unchanged, so which primitives a ray is tested against, and
//! therefore every hit, is decided by the same boxes.
//!
//! ## Kernels
//!
//! The eight-wide slab test has one implementation per instruction set ([`Kernel`]), picked at
//! run time: AVX-512 (VL), AVX2 and SSE2 on x86-64 (in the `simd` module, the one place in the
//! workspace that may use `unsafe`, for `std::arch`), and a portable one in plain Rust
//! ([`Kernel::best`] says which is the default, and why). Each
//! performs the same IEEE operations in the same order on each lane (a subtraction, a
//! product, then `max`/`min` with SSE's operand order for NaN), so every kernel returns the
//! same distances and masks bit for bit, and walks visit the same leaves in the same order
//! (both tested, lane by lane).

use glam::Vec3;

use crate::bvh::{Bvh, FAR_GROW, MAX_LEAF};

/// Stack entries kept in place: enough for any walk of a four-wide tree of up to ten levels
/// (three entries per level at most), and few enough that clearing them for each ray is a
/// handful of stores rather than a call to `memset` (a 48-entry stack measured as slow as 192).
/// Deeper walks spill to the heap.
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

/// `W` children's boxes, as `planes[0..3]` = minimum x, y, z and `planes[3..6]` = maximum
/// x, y, z, one lane per child; and their references. Four children take 128 bytes (two cache
/// lines), eight take 256.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(crate) struct Node<const W: usize> {
    pub(crate) planes: [[f32; W]; 6],
    child: [u32; W],
    /// A bit per lane that holds a child.
    valid: u32,
}

impl<const W: usize> Node<W> {
    /// A node with no children: inverted boxes, [`EMPTY`] references, no bit in `valid`.
    fn empty() -> Self {
        Self {
            planes: [
                [f32::INFINITY; W],
                [f32::INFINITY; W],
                [f32::INFINITY; W],
                [f32::NEG_INFINITY; W],
                [f32::NEG_INFINITY; W],
                [f32::NEG_INFINITY; W],
            ],
            child: [EMPTY; W],
            valid: 0,
        }
    }
}

/// One leaf of a wide BVH: a binary leaf, and where its blocks start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WideLeaf {
    /// The binary leaf's first primitive slot (in [`Bvh::order`]).
    pub first: u32,
    /// Its number of primitives, 1 to [`MAX_LEAF`].
    pub count: u32,
    /// Its first block: the leaves' primitives are laid out in blocks of the size given to
    /// [`WideBvh::from_binary`], each leaf starting a new block, in the order of
    /// [`WideBvh::leaves`]. The walk hands a leaf to its caller by this and the count.
    pub start: u32,
}

/// A `W`-wide hierarchy over the same leaves as a [`Bvh`].
#[derive(Clone, Debug)]
pub struct WideBvh<const W: usize> {
    nodes: Vec<Node<W>>,
    /// The leaves, in the order their blocks are laid out.
    leaves: Vec<WideLeaf>,
    /// Primitives per block.
    block: u32,
    /// Blocks used so far.
    blocks: u32,
    /// The root: an interior node, a leaf (a hierarchy of one leaf), or [`EMPTY`].
    root: u32,
    /// Interior levels on the longest path from the root.
    depth: usize,
    /// The slab-test kernel walks use.
    kernel: Kernel,
}

/// Four children per node.
pub type Bvh4 = WideBvh<4>;
/// Eight children per node: what meshes are walked through.
pub type Bvh8 = WideBvh<8>;

impl<const W: usize> Default for WideBvh<W> {
    fn default() -> Self {
        Self {
            nodes: Vec::new(),
            leaves: Vec::new(),
            block: 1,
            blocks: 0,
            root: EMPTY,
            depth: 0,
            // Only the eight-wide test has SIMD kernels; the four-wide tree walks portably.
            kernel: if W == 8 {
                Kernel::best()
            } else {
                Kernel::Portable
            },
        }
    }
}

impl<const W: usize> WideBvh<W> {
    const _FITS: () = assert!(W >= 2 && W <= 8, "a node's lanes fit its mask and the sort");

    /// Collapses `bvh`: every interior node takes the children of its largest interior
    /// children until it has `W`. Each leaf's primitives will be stored from a new block of
    /// `block` primitives (see [`WideLeaf::start`]). Walks use [`Kernel::best`].
    ///
    /// # Panics
    ///
    /// If the leaves need 2²⁸ blocks or more (a mesh of more than a billion triangles in
    /// blocks of four), which a leaf reference cannot address; or if a leaf of `bvh` holds no
    /// primitive or more than [`MAX_LEAF`], which [`Bvh::build`] never makes.
    pub fn from_binary(bvh: &Bvh, block: usize) -> Self {
        let () = Self::_FITS;
        let mut out = Self {
            nodes: Vec::with_capacity(bvh.nodes.len() / (W - 1) + 1),
            leaves: Vec::with_capacity(bvh.nodes.len() / 2 + 1),
            block: block.max(1) as u32,
            ..Self::default()
        };
        if bvh.nodes.is_empty() {
            return out;
        }
        out.root = out.collapse(bvh, 0, 1);
        out
    }

    /// Number of wide nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Bytes per node.
    pub const fn node_bytes() -> usize {
        std::mem::size_of::<Node<W>>()
    }

    /// Interior levels on the longest path from the root (0 for an empty tree or a lone leaf).
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// The number of blocks the leaves take, each starting a new one.
    pub fn block_count(&self) -> usize {
        self.blocks as usize
    }

    /// The leaves, in the order their blocks are laid out.
    pub fn leaves(&self) -> &[WideLeaf] {
        &self.leaves
    }

    /// The kernel walks use.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// Makes walks use `kernel`, if this machine has it and this width has it (the four-wide
    /// tree has only [`Kernel::Portable`]); otherwise leaves the kernel as it
    /// is and says why.
    pub fn set_kernel(&mut self, kernel: Kernel) -> Result<(), KernelUnavailable> {
        if !kernel.is_available() || (W != 8 && kernel != Kernel::Portable) {
            return Err(KernelUnavailable { kernel, width: W });
        }
        self.kernel = kernel;
        Ok(())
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
                "a wide BVH addresses at most 2^28 blocks of primitives"
            );
            self.blocks += count.div_ceil(self.block);
            self.leaves.push(WideLeaf {
                first,
                count,
                start,
            });
            return LEAF | (count - 1) << COUNT_SHIFT | start;
        }
        // Open the child with the largest surface area until there are W.
        let mut kids: Vec<usize> = vec![n.a() as usize, n.a() as usize + 1];
        while kids.len() < W {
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
        self.nodes.push(Node::empty());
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

    /// The walk through kernel `K` with `N` stack entries in place, from the root: a lone
    /// leaf is handed over without a box test, and an interior root picks the octant's walk.
    #[inline(always)]
    pub(crate) fn walk_from_root<K: Slabs<W>, const N: usize>(
        &self,
        k: K,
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
        let r = k.prepare(o, inv_d);
        match inv_d.is_negative_bitmask() {
            0 => self.walk::<K, 0, 0, 0, N>(k, &r, t_max, leaf),
            1 => self.walk::<K, 3, 0, 0, N>(k, &r, t_max, leaf),
            2 => self.walk::<K, 0, 3, 0, N>(k, &r, t_max, leaf),
            3 => self.walk::<K, 3, 3, 0, N>(k, &r, t_max, leaf),
            4 => self.walk::<K, 0, 0, 3, N>(k, &r, t_max, leaf),
            5 => self.walk::<K, 3, 0, 3, N>(k, &r, t_max, leaf),
            6 => self.walk::<K, 0, 3, 3, N>(k, &r, t_max, leaf),
            _ => self.walk::<K, 3, 3, 3, N>(k, &r, t_max, leaf),
        }
    }

    /// The walk for one octant, from an interior root: `X`, `Y` and `Z` are 3 where the
    /// direction is negative on that axis (the near plane is the maximum) and 0 elsewhere; `N`
    /// stack entries are kept in place.
    #[inline(always)]
    fn walk<K: Slabs<W>, const X: usize, const Y: usize, const Z: usize, const N: usize>(
        &self,
        k: K,
        r: &K::Ray,
        t_max: &mut f32,
        mut leaf: impl FnMut(usize, usize, &mut f32) -> bool,
    ) {
        // A ray that misses the root's boxes (most primary rays around a model) returns
        // before the stack is cleared.
        let n = &self.nodes[self.root as usize];
        if k.enter::<X, Y, Z>(r, n, *t_max).1 & n.valid == 0 {
            return;
        }
        let mut stack = Stack::<N>::new();
        let mut cur = self.root;
        'walk: loop {
            // Descend through interior nodes to a leaf, or to a node whose boxes all miss.
            while cur & LEAF == 0 {
                let n = &self.nodes[cur as usize];
                let (t0, hit) = k.enter::<X, Y, Z>(r, n, *t_max);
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
                    let (far, tf, near) = if ta <= tb { (cb, tb, ca) } else { (ca, ta, cb) };
                    self.prefetch(k, far);
                    stack.push((far, tf));
                    cur = near;
                    continue;
                }
                // Three or more: sort by entry distance (stable, so ties keep lane order),
                // push all but the nearest, farthest first.
                let mut hits = [(0, f32::INFINITY); W];
                hits[0] = (ca, ta);
                hits[1] = (cb, tb);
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
                    self.prefetch(k, e.0);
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
}

impl<const W: usize> WideBvh<W> {
    /// Prefetches the node `r` refers to, if it is an interior one.
    #[inline(always)]
    fn prefetch<K: Slabs<W>>(&self, k: K, r: u32) {
        if r & LEAF == 0 {
            k.prefetch(&self.nodes[r as usize]);
        }
    }
}

impl Bvh4 {
    /// As [`Bvh::traverse`]: visits the leaves a ray may hit, nearest box first, calling
    /// `leaf(start, count, t_max)` with the leaf's first block and its number of primitives
    /// (see [`WideLeaf`]); `leaf` may shrink `t_max` and returns `true` to stop.
    #[inline]
    pub fn traverse(
        &self,
        o: Vec3,
        inv_d: Vec3,
        t_max: &mut f32,
        leaf: impl FnMut(usize, usize, &mut f32) -> bool,
    ) {
        self.walk_from_root::<Portable, STACK>(Portable, o, inv_d, t_max, leaf);
    }
}

impl Bvh8 {
    /// As [`Bvh4::traverse`], through this tree's [`Kernel`].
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
        leaf: impl FnMut(usize, usize, &mut f32) -> bool,
    ) {
        #[cfg(target_arch = "x86_64")]
        {
            use crate::simd;
            match self.kernel {
                Kernel::Avx512 => {
                    if let Some(k) = simd::Avx512::new() {
                        return simd::walk_avx512::<N>(self, k, o, inv_d, t_max, leaf);
                    }
                }
                Kernel::Avx2 => {
                    if let Some(k) = simd::Avx2::new() {
                        return simd::walk_avx2::<N>(self, k, o, inv_d, t_max, leaf);
                    }
                }
                Kernel::Sse2 => {
                    return self.walk_from_root::<_, N>(simd::Sse2, o, inv_d, t_max, leaf);
                }
                Kernel::Portable => {}
            }
        }
        self.walk_from_root::<_, N>(Portable, o, inv_d, t_max, leaf)
    }
}

/// An instruction set the eight-wide slab test has a kernel for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// Plain Rust, on any machine.
    Portable,
    /// x86-64's baseline: two 128-bit halves.
    Sse2,
    /// One 256-bit slab test per plane.
    Avx2,
    /// AVX2's test, with AVX-512VL's mask compares.
    Avx512,
}

impl Kernel {
    /// Every kernel, narrowest first.
    pub const ALL: [Kernel; 4] = [Kernel::Portable, Kernel::Sse2, Kernel::Avx2, Kernel::Avx512];

    /// Its name, as `radiant trace-bench --kernel` takes it.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Portable => "portable",
            Kernel::Sse2 => "sse2",
            Kernel::Avx2 => "avx2",
            Kernel::Avx512 => "avx512",
        }
    }

    /// The kernel named `name` (see [`name`](Self::name)).
    pub fn from_name(name: &str) -> Option<Kernel> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Whether this machine can run it.
    pub fn is_available(self) -> bool {
        match self {
            Kernel::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Kernel::Sse2 => true,
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512vl")
                    && std::arch::is_x86_feature_detected!("avx2")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The kernels this machine can run, narrowest first.
    pub fn available() -> Vec<Kernel> {
        Self::ALL.into_iter().filter(|k| k.is_available()).collect()
    }

    /// The kernel walks use by default: the fastest this machine can run, by measurement, not
    /// by width: AVX2 where there is AVX2, even beside AVX-512 (on the AMD EPYC development
    /// machine, AVX2 measured faster than AVX-512 in five of six comparisons on DamagedHelmet
    /// and the 10⁶-triangle grid; see `docs/perf/ray-casting.md`), then SSE2, then the
    /// portable one. Detected once.
    pub fn best() -> Kernel {
        static BEST: std::sync::OnceLock<Kernel> = std::sync::OnceLock::new();
        *BEST.get_or_init(|| {
            [Kernel::Avx2, Kernel::Avx512, Kernel::Sse2]
                .into_iter()
                .find(|k| k.is_available())
                .unwrap_or(Kernel::Portable)
        })
    }
}

/// [`WideBvh::set_kernel`]'s refusal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the {} kernel is not available for a {width}-wide tree on this machine", kernel.name())]
pub struct KernelUnavailable {
    /// The kernel asked for.
    pub kernel: Kernel,
    /// The tree's width.
    pub width: usize,
}

/// A slab-test kernel for nodes of `W` children: a ray prepared once per walk, and the entry
/// distances into a node's boxes with a bit per lane whose box the ray enters before `t_max`.
/// `X`, `Y`, `Z` are as in [`WideBvh::walk`]. Every kernel computes, lane for lane,
/// `tn = (near − o) · inv`, `tf = (far − o) · inv_far`, `t0 = max(tn, t0)` and
/// `t1 = min(tf, t1)` over the three axes, from `t0 = 0` and `t1 = t_max`, where `max(a, b)`
/// is `a > b ? a : b` and `min(a, b)` is `a < b ? a : b` (SSE's `maxps` and `minps`), and the
/// bit is `t0 ≤ t1`.
///
/// A kernel is a value (a token): the x86 ones that need more than SSE2 can only be made once
/// their instruction set is detected, so holding one is what makes its intrinsics safe to run.
pub(crate) trait Slabs<const W: usize>: Copy {
    /// A ray prepared for this kernel.
    type Ray;
    /// Prepares a ray of origin `o` and inverse direction `inv_d`.
    fn prepare(self, o: Vec3, inv_d: Vec3) -> Self::Ray;
    /// The slab test of node `n`.
    fn enter<const X: usize, const Y: usize, const Z: usize>(
        self,
        r: &Self::Ray,
        n: &Node<W>,
        t_max: f32,
    ) -> ([f32; W], u32);
    /// Asks for node `n` to be brought into the cache (nothing, where the kernel cannot).
    #[inline(always)]
    fn prefetch(self, _n: &Node<W>) {}
}

/// A ray for the slab test, per axis: origin, inverse direction, and `inv · FAR_GROW` for the
/// far planes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SlabRay {
    pub(crate) o: [f32; 3],
    pub(crate) inv: [f32; 3],
    pub(crate) inv_far: [f32; 3],
}

impl SlabRay {
    #[inline(always)]
    pub(crate) fn new(o: Vec3, inv_d: Vec3) -> Self {
        let inv = inv_d.to_array();
        Self {
            o: o.to_array(),
            inv,
            inv_far: inv.map(|v| v * FAR_GROW),
        }
    }
}

/// The near and far plane rows of each axis for octant `X`, `Y`, `Z`.
#[inline(always)]
pub(crate) const fn planes<const X: usize, const Y: usize, const Z: usize>()
-> ([usize; 3], [usize; 3]) {
    ([X, 1 + Y, 2 + Z], [3 - X, 4 - Y, 5 - Z])
}

/// The reference kernel, in plain Rust, for any width.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Portable;

impl<const W: usize> Slabs<W> for Portable {
    type Ray = SlabRay;

    #[inline(always)]
    fn prepare(self, o: Vec3, inv_d: Vec3) -> SlabRay {
        SlabRay::new(o, inv_d)
    }

    #[inline(always)]
    fn enter<const X: usize, const Y: usize, const Z: usize>(
        self,
        r: &SlabRay,
        n: &Node<W>,
        t_max: f32,
    ) -> ([f32; W], u32) {
        let (near, far) = planes::<X, Y, Z>();
        let mut t0 = [0.0f32; W];
        let mut t1 = [t_max; W];
        for a in 0..3 {
            for l in 0..W {
                let tn = (n.planes[near[a]][l] - r.o[a]) * r.inv[a];
                let tf = (n.planes[far[a]][l] - r.o[a]) * r.inv_far[a];
                t0[l] = if tn > t0[l] { tn } else { t0[l] };
                t1[l] = if tf < t1[l] { tf } else { t1[l] };
            }
        }
        let mut mask = 0;
        for l in 0..W {
            mask |= ((t0[l] <= t1[l]) as u32) << l;
        }
        (t0, mask)
    }
}

/// A leaf reference's first block and count.
#[inline(always)]
fn leaf_of(r: u32) -> (usize, usize) {
    ((r & START) as usize, ((r >> COUNT_SHIFT & 7) + 1) as usize)
}

/// A walk's stack of (node, entry distance): `N` entries in place, and more on the heap only
/// when a walk needs them (a deep tree, and a ray that hits three or more children at many of
/// its nodes), so that it never overflows and costs no allocation in the usual case.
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::PrimBounds;
    use crate::sampling::Rng;
    use std::collections::HashMap;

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
            let wide8 = Bvh8::from_binary(&bvh, 4);
            // Blocks of four, each leaf starting its own, in the order of `leaves`.
            let mut next = 0;
            for l in wide.leaves() {
                assert_eq!(l.start, next);
                next += l.count.div_ceil(4);
            }
            assert_eq!(wide.block_count(), next as usize);
            let starts = |w: &[WideLeaf]| -> std::collections::HashMap<usize, WideLeaf> {
                w.iter().map(|l| (l.start as usize, *l)).collect()
            };
            let (by_start, by_start8) = (starts(wide.leaves()), starts(wide8.leaves()));
            // The eight-wide tree's leaves are the same leaves (laid out in its own order).
            let sorted = |w: &[WideLeaf]| {
                let mut v: Vec<(u32, u32)> = w.iter().map(|l| (l.first, l.count)).collect();
                v.sort();
                v
            };
            assert_eq!(sorted(wide8.leaves()), sorted(wide.leaves()));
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
                let collect = |visit: Walk<'_>, wide_walk: Option<&HashMap<usize, WideLeaf>>| {
                    let mut v = Vec::new();
                    visit(&mut |x, c, _| {
                        let first = if let Some(by_start) = wide_walk {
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
                let (four, eight) = (Some(&by_start), Some(&by_start8));
                let a = collect(&|f| bvh.traverse(o, inv, &mut { f32::INFINITY }, f), None);
                let b = collect(&|f| wide.traverse(o, inv, &mut { f32::INFINITY }, f), four);
                // With two entries in place, most walks spill to the heap.
                let spilled = collect(
                    &|f| wide.walk_from_root::<_, 2>(Portable, o, inv, &mut { f32::INFINITY }, f),
                    four,
                );
                assert_eq!(b, spilled, "n = {n}, o = {o}, d = {d}");
                let b8 = collect(
                    &|f| wide8.traverse(o, inv, &mut { f32::INFINITY }, f),
                    eight,
                );
                let spilled8 = collect(
                    &|f| wide8.traverse_with_stack::<2>(o, inv, &mut { f32::INFINITY }, f),
                    eight,
                );
                assert_eq!(b8, b, "n = {n}, o = {o}, d = {d}");
                assert_eq!(spilled8, b, "n = {n}, o = {o}, d = {d}");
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
        // SSE's max and min (glam's on x86-64) return their second operand on a NaN, which the
        // portable kernel's comparisons copy and the SIMD kernels inherit.
        let nan = glam::Vec4::splat(f32::NAN);
        assert_eq!(nan.max(glam::Vec4::splat(2.0)), glam::Vec4::splat(2.0));
        assert_eq!(nan.min(glam::Vec4::splat(3.0)), glam::Vec4::splat(3.0));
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
        let wide8 = Bvh8::from_binary(&bvh, 1);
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
            for k in Kernel::available() {
                let mut w = wide8.clone();
                w.set_kernel(k).unwrap();
                let c = count(&|f| w.traverse(o, inv, &mut { f32::INFINITY }, f));
                assert_eq!(c, 6, "{k:?}, d = {d}, o = {o}");
            }
        }
    }

    #[test]
    fn nodes_are_whole_cache_lines_and_fewer_than_binary_ones() {
        assert_eq!(Bvh4::node_bytes(), 128);
        assert_eq!(Bvh8::node_bytes(), 256);
        assert_eq!(std::mem::align_of::<Node<8>>(), 64);
        let bvh = Bvh::build(&boxes(20_000, 3));
        let wide = Bvh4::from_binary(&bvh, 1);
        let interior = bvh.nodes.iter().filter(|n| !n.is_leaf()).count();
        assert!(
            wide.node_count() * 2 < interior,
            "{} four-wide nodes for {interior} binary interior nodes",
            wide.node_count()
        );
        assert!(Bvh4::from_binary(&Bvh::default(), 4).node_count() == 0);
        let wide8 = Bvh8::from_binary(&bvh, 1);
        assert!(
            wide8.node_count() < wide.node_count(),
            "{} eight-wide nodes for {} four-wide ones",
            wide8.node_count(),
            wide.node_count()
        );
        assert!(wide8.depth() < wide.depth());
    }

    /// The slab test of kernel `k` for any octant, as bit patterns: the octant's walk chosen at
    /// run time, as `walk_from_root` does.
    fn enter_bits<K: Slabs<W>, const W: usize>(
        k: K,
        o: Vec3,
        inv: Vec3,
        n: &Node<W>,
        t_max: f32,
    ) -> ([u32; W], u32) {
        let r = k.prepare(o, inv);
        let (t0, mask) = match inv.is_negative_bitmask() {
            0 => k.enter::<0, 0, 0>(&r, n, t_max),
            1 => k.enter::<3, 0, 0>(&r, n, t_max),
            2 => k.enter::<0, 3, 0>(&r, n, t_max),
            3 => k.enter::<3, 3, 0>(&r, n, t_max),
            4 => k.enter::<0, 0, 3>(&r, n, t_max),
            5 => k.enter::<3, 0, 3>(&r, n, t_max),
            6 => k.enter::<0, 3, 3>(&r, n, t_max),
            _ => k.enter::<3, 3, 3>(&r, n, t_max),
        };
        (t0.map(f32::to_bits), mask)
    }

    /// A random node of `W` boxes, with the cases that stress a slab test: empty slots,
    /// flat boxes, boxes whose planes pass through the ray's origin (so that 0 · ∞ is NaN),
    /// infinite planes, and ordinary ones.
    fn random_node<const W: usize>(rng: &mut Rng, o: Vec3) -> Node<W> {
        let mut n = Node::<W>::empty();
        for lane in 0..W {
            let kind = (rng.f32() * 6.0) as u32;
            if kind == 0 {
                continue; // an empty slot: an inverted box
            }
            for a in 0..3 {
                let c = rng.f32() * 8.0 - 4.0;
                let e = rng.f32() * 2.0;
                let (mut lo, mut hi) = (c - e, c + e);
                match kind {
                    1 => hi = lo,                      // flat
                    2 => (lo, hi) = (o[a], o[a] + e),  // a plane through the origin
                    3 if a == 1 => hi = f32::INFINITY, // unbounded
                    _ => {}
                }
                n.planes[a][lane] = lo;
                n.planes[3 + a][lane] = hi;
            }
            n.valid |= 1 << lane;
        }
        n
    }

    /// Every kernel gives the portable kernel's entry distances and mask, bit for bit, lane
    /// for lane, in every octant, with NaN distances (a ray in a box's plane, parallel to it),
    /// infinite ones and signed zeros among them.
    #[test]
    fn every_kernel_matches_the_portable_one_lane_for_lane() {
        let kernels = Kernel::available();
        println!("kernels on this machine: {kernels:?}");
        #[cfg(target_arch = "x86_64")]
        assert!(kernels.contains(&Kernel::Sse2));
        let mut rng = Rng::new(99, 5);
        let mut hits = 0u32;
        let mut nan_lanes = 0;
        for case in 0..40_000 {
            let o = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 8.0 - 4.0;
            let mut d = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 2.0 - 1.0;
            // Axis-parallel directions, with both signed zeros.
            match case % 5 {
                0 => d.x = 0.0,
                1 => {
                    d.y = -0.0;
                    d.z = 0.0;
                }
                _ => {}
            }
            let inv = Vec3::ONE / d;
            let t_max = if case % 3 == 0 {
                f32::INFINITY
            } else {
                rng.f32() * 6.0
            };
            let n8 = random_node::<8>(&mut rng, o);
            let reference = enter_bits(Portable, o, inv, &n8, t_max);
            for &k in &kernels {
                let got = match k {
                    Kernel::Portable => reference,
                    #[cfg(target_arch = "x86_64")]
                    Kernel::Sse2 => enter_bits(crate::simd::Sse2, o, inv, &n8, t_max),
                    #[cfg(target_arch = "x86_64")]
                    Kernel::Avx2 => {
                        enter_bits(crate::simd::Avx2::new().unwrap(), o, inv, &n8, t_max)
                    }
                    #[cfg(target_arch = "x86_64")]
                    Kernel::Avx512 => {
                        enter_bits(crate::simd::Avx512::new().unwrap(), o, inv, &n8, t_max)
                    }
                    #[cfg(not(target_arch = "x86_64"))]
                    _ => unreachable!(),
                };
                for lane in 0..8 {
                    assert_eq!(
                        (got.0[lane], got.1 >> lane & 1),
                        (reference.0[lane], reference.1 >> lane & 1),
                        "{k:?}, lane {lane}, o = {o}, d = {d}, t_max = {t_max}, node {n8:?}"
                    );
                }
            }
            hits += (reference.1 & n8.valid).count_ones();
            nan_lanes += reference
                .0
                .iter()
                .filter(|b| f32::from_bits(**b).is_nan())
                .count();
            // A four-wide node's lanes are decided as the same boxes in an eight-wide one.
            let n4 = random_node::<4>(&mut rng, o);
            let mut wide = Node::<8>::empty();
            for row in 0..6 {
                wide.planes[row][..4].copy_from_slice(&n4.planes[row]);
            }
            let (four, eight) = (
                enter_bits(Portable, o, inv, &n4, t_max),
                enter_bits(Portable, o, inv, &wide, t_max),
            );
            assert_eq!(
                (&four.0[..], four.1),
                (&eight.0[..4], eight.1 & 0xf),
                "o = {o}, d = {d}, t_max = {t_max}, node {n4:?}"
            );
        }
        // The cases decide both ways. (A NaN never survives into t0: `max` drops it.)
        assert!(hits > 20_000 && hits < 250_000, "{hits} boxes entered");
        assert_eq!(nan_lanes, 0);
    }

    /// Walks through every kernel visit the same leaves in the same order, with the same
    /// shrinking `t_max`, and stop at the same leaf.
    #[test]
    fn walks_are_the_same_in_every_kernel() {
        let bvh = Bvh::build(&boxes(3000, 17));
        let mut trees: Vec<(Kernel, Bvh8)> = Kernel::available()
            .into_iter()
            .map(|k| {
                let mut w = Bvh8::from_binary(&bvh, 4);
                w.set_kernel(k).unwrap();
                (k, w)
            })
            .collect();
        assert_eq!(trees[0].0, Kernel::Portable);
        let reference = trees.remove(0).1;
        let mut rng = Rng::new(3, 8);
        let mut visited = 0;
        for i in 0..2000 {
            let o = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 14.0 - 2.0;
            let d = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 2.0 - 1.0;
            let inv = Vec3::ONE / d;
            // Each leaf shrinks t_max a little, and one walk in seven stops at its fifth leaf.
            let walk = |w: &Bvh8| {
                let mut seen = Vec::new();
                w.traverse(o, inv, &mut { f32::INFINITY }, |start, count, t| {
                    seen.push((start, count, t.to_bits()));
                    *t = t.min(20.0 - seen.len() as f32 * 0.7);
                    i % 7 == 0 && seen.len() == 5
                });
                seen
            };
            let want = walk(&reference);
            for (k, w) in &trees {
                assert_eq!(walk(w), want, "{k:?}, o = {o}, d = {d}");
            }
            visited += want.len();
        }
        assert!(visited > 2000, "{visited} leaves visited");
    }

    #[test]
    fn kernels_are_named_and_refused_where_missing() {
        for k in Kernel::ALL {
            assert_eq!(Kernel::from_name(k.name()), Some(k));
        }
        assert_eq!(Kernel::from_name("avx"), None);
        assert!(Kernel::best().is_available());
        let mut four = Bvh4::default();
        assert_eq!(four.kernel(), Kernel::Portable);
        let e = four.set_kernel(Kernel::Sse2).unwrap_err();
        assert_eq!(e.width, 4);
        assert!(e.to_string().contains("sse2"), "{e}");
        assert!(four.set_kernel(Kernel::Portable).is_ok());
        let mut eight = Bvh8::default();
        for k in Kernel::ALL {
            assert_eq!(eight.set_kernel(k).is_ok(), k.is_available(), "{k:?}");
        }
    }
}
