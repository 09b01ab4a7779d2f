//! The x86-64 kernels of the eight-wide slab test ([`Kernel`](crate::wide::Kernel)): SSE2 (two
//! 128-bit halves), AVX2 (one 256-bit test per plane) and AVX-512 (AVX2's test with VL's mask
//! compare), and the walks compiled for AVX2 and AVX-512.
//!
//! This is the one module of the workspace that may use `unsafe`, for `std::arch`. Two things
//! need it:
//! - **Loads and stores** of a node's plane rows and of the entry distances, through pointers.
//!   Each reads or writes whole lanes of a `[f32; 8]` it borrows.
//! - **Running AVX2 and AVX-512 code.** The [`Avx2`] and [`Avx512`] tokens can only be made by
//!   `new`, which returns one only when the running CPU has the instruction set; every
//!   intrinsic of theirs, and each call of a walk compiled for it, is reached through a token.
//!
//! Each kernel performs, lane for lane, the IEEE operations of
//! [`Portable`](crate::wide::Portable) in the same order: a subtraction, a product, then
//! `maxps(tn, t0)` and `minps(tf, t1)`, whose second operand is returned on a NaN, as the
//! portable kernel's comparisons do. No fused multiply-add is used. So every kernel gives the
//! same distances and masks bit for bit, which the tests check lane by lane.
#![allow(unsafe_code)]

use std::arch::x86_64::*;

use glam::Vec3;

use crate::wide::{Bvh8, Node, SlabRay, Slabs, planes};

/// x86-64's baseline: always available.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sse2;

/// A ray splatted into 128-bit registers, per axis.
pub(crate) struct Ray128 {
    o: [__m128; 3],
    inv: [__m128; 3],
    inv_far: [__m128; 3],
}

impl Slabs<8> for Sse2 {
    type Ray = Ray128;

    #[inline(always)]
    fn prepare(self, o: Vec3, inv_d: Vec3) -> Ray128 {
        let r = SlabRay::new(o, inv_d);
        // SAFETY: SSE2 is part of x86-64's baseline, on every CPU this module is built for.
        unsafe {
            Ray128 {
                o: r.o.map(|v| _mm_set1_ps(v)),
                inv: r.inv.map(|v| _mm_set1_ps(v)),
                inv_far: r.inv_far.map(|v| _mm_set1_ps(v)),
            }
        }
    }

    #[inline(always)]
    fn enter<const X: usize, const Y: usize, const Z: usize>(
        self,
        r: &Ray128,
        n: &Node<8>,
        t_max: f32,
    ) -> ([f32; 8], u32) {
        let (near, far) = planes::<X, Y, Z>();
        let mut out = [0.0f32; 8];
        let mut mask = 0;
        for half in 0..2 {
            // SAFETY: SSE2 is part of x86-64's baseline. Each plane row and `out` is a
            // `[f32; 8]`, of which lanes 4·half to 4·half + 3 are read or written, and
            // `loadu`/`storeu` have no alignment requirement.
            unsafe {
                let mut t0 = _mm_setzero_ps();
                let mut t1 = _mm_set1_ps(t_max);
                for a in 0..3 {
                    let pn = _mm_loadu_ps(n.planes[near[a]].as_ptr().add(4 * half));
                    let pf = _mm_loadu_ps(n.planes[far[a]].as_ptr().add(4 * half));
                    let tn = _mm_mul_ps(_mm_sub_ps(pn, r.o[a]), r.inv[a]);
                    let tf = _mm_mul_ps(_mm_sub_ps(pf, r.o[a]), r.inv_far[a]);
                    t0 = _mm_max_ps(tn, t0);
                    t1 = _mm_min_ps(tf, t1);
                }
                _mm_storeu_ps(out.as_mut_ptr().add(4 * half), t0);
                mask |= (_mm_movemask_ps(_mm_cmple_ps(t0, t1)) as u32) << (4 * half);
            }
        }
        (out, mask)
    }

    #[inline(always)]
    fn prefetch(self, n: &Node<8>) {
        prefetch_node(n);
    }
}

/// Asks for the four cache lines of node `n` (every kernel's prefetch).
#[inline(always)]
fn prefetch_node(n: &Node<8>) {
    let p = (n as *const Node<8>).cast::<i8>();
    // SAFETY: SSE is part of x86-64's baseline; a prefetch never faults, and the four lines
    // are those of the node itself.
    unsafe {
        for line in 0..4 {
            _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(64 * line));
        }
    }
}

/// Proof that this CPU has a 256-bit instruction set: AVX2, or with `AVX512` AVX-512F and VL
/// as well. Made only by [`Avx2::new`] and [`Avx512::new`], which detect it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx<const AVX512: bool> {
    _detected: (),
}

/// The AVX2 kernel's token.
pub(crate) type Avx2 = Avx<false>;
/// The AVX-512 kernel's token: AVX2's test, with VL's mask compare.
pub(crate) type Avx512 = Avx<true>;

impl Avx2 {
    /// A token, if this CPU has AVX2.
    #[inline(always)]
    pub(crate) fn new() -> Option<Self> {
        is_x86_feature_detected!("avx2").then_some(Self { _detected: () })
    }
}

impl Avx512 {
    /// A token, if this CPU has AVX-512F, AVX-512VL and AVX2.
    #[inline(always)]
    pub(crate) fn new() -> Option<Self> {
        (is_x86_feature_detected!("avx512f")
            && is_x86_feature_detected!("avx512vl")
            && is_x86_feature_detected!("avx2"))
        .then_some(Self { _detected: () })
    }
}

/// A ray splatted into 256-bit registers, per axis.
pub(crate) struct Ray256 {
    o: [__m256; 3],
    inv: [__m256; 3],
    inv_far: [__m256; 3],
}

/// Splats the ray for the 256-bit kernels.
///
/// # Safety
///
/// The CPU must have AVX.
#[inline(always)]
unsafe fn prepare256(o: Vec3, inv_d: Vec3) -> Ray256 {
    let r = SlabRay::new(o, inv_d);
    // SAFETY: the caller guarantees AVX.
    unsafe {
        Ray256 {
            o: r.o.map(|v| _mm256_set1_ps(v)),
            inv: r.inv.map(|v| _mm256_set1_ps(v)),
            inv_far: r.inv_far.map(|v| _mm256_set1_ps(v)),
        }
    }
}

/// The 256-bit slab test's entry and exit distances, and the entry distances stored.
///
/// # Safety
///
/// The CPU must have AVX.
#[inline(always)]
unsafe fn slabs256<const X: usize, const Y: usize, const Z: usize>(
    r: &Ray256,
    n: &Node<8>,
    t_max: f32,
) -> (__m256, __m256, [f32; 8]) {
    let (near, far) = planes::<X, Y, Z>();
    let mut out = [0.0f32; 8];
    // SAFETY: the caller guarantees AVX. Each plane row and `out` is a `[f32; 8]`, read or
    // written whole, and `loadu`/`storeu` have no alignment requirement.
    unsafe {
        let mut t0 = _mm256_setzero_ps();
        let mut t1 = _mm256_set1_ps(t_max);
        for a in 0..3 {
            let pn = _mm256_loadu_ps(n.planes[near[a]].as_ptr());
            let pf = _mm256_loadu_ps(n.planes[far[a]].as_ptr());
            let tn = _mm256_mul_ps(_mm256_sub_ps(pn, r.o[a]), r.inv[a]);
            let tf = _mm256_mul_ps(_mm256_sub_ps(pf, r.o[a]), r.inv_far[a]);
            t0 = _mm256_max_ps(tn, t0);
            t1 = _mm256_min_ps(tf, t1);
        }
        _mm256_storeu_ps(out.as_mut_ptr(), t0);
        (t0, t1, out)
    }
}

impl<const AVX512: bool> Slabs<8> for Avx<AVX512> {
    type Ray = Ray256;

    #[inline(always)]
    fn prepare(self, o: Vec3, inv_d: Vec3) -> Ray256 {
        // SAFETY: an `Avx` token exists only on a CPU with AVX2.
        unsafe { prepare256(o, inv_d) }
    }

    #[inline(always)]
    fn enter<const X: usize, const Y: usize, const Z: usize>(
        self,
        r: &Ray256,
        n: &Node<8>,
        t_max: f32,
    ) -> ([f32; 8], u32) {
        // SAFETY: an `Avx` token exists only on a CPU with AVX2, and an `Avx<true>` only on one
        // with AVX-512F and VL as well, which the mask compare needs.
        unsafe {
            let (t0, t1, out) = slabs256::<X, Y, Z>(r, n, t_max);
            let hit = if AVX512 {
                _mm256_cmp_ps_mask::<_CMP_LE_OQ>(t0, t1) as u32
            } else {
                _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(t0, t1)) as u32
            };
            (out, hit)
        }
    }

    #[inline(always)]
    fn prefetch(self, n: &Node<8>) {
        prefetch_node(n);
    }
}

/// [`Bvh8::traverse`] through the AVX2 kernel, compiled for AVX2 as a whole (the leaf
/// callback's triangle tests included).
#[inline]
pub(crate) fn walk_avx2<const N: usize>(
    bvh: &Bvh8,
    k: Avx2,
    o: Vec3,
    inv_d: Vec3,
    t_max: &mut f32,
    leaf: impl FnMut(usize, usize, &mut f32) -> bool,
) {
    #[target_feature(enable = "avx2")]
    fn walk<const N: usize>(
        bvh: &Bvh8,
        k: Avx2,
        o: Vec3,
        inv_d: Vec3,
        t_max: &mut f32,
        leaf: impl FnMut(usize, usize, &mut f32) -> bool,
    ) {
        bvh.walk_from_root::<_, N>(k, o, inv_d, t_max, leaf);
    }
    // SAFETY: `k` exists only on a CPU with AVX2.
    unsafe { walk::<N>(bvh, k, o, inv_d, t_max, leaf) }
}

/// [`Bvh8::traverse`] through the AVX-512 kernel, compiled for AVX-512F, VL and AVX2.
#[inline]
pub(crate) fn walk_avx512<const N: usize>(
    bvh: &Bvh8,
    k: Avx512,
    o: Vec3,
    inv_d: Vec3,
    t_max: &mut f32,
    leaf: impl FnMut(usize, usize, &mut f32) -> bool,
) {
    #[target_feature(enable = "avx2,avx512f,avx512vl")]
    fn walk<const N: usize>(
        bvh: &Bvh8,
        k: Avx512,
        o: Vec3,
        inv_d: Vec3,
        t_max: &mut f32,
        leaf: impl FnMut(usize, usize, &mut f32) -> bool,
    ) {
        bvh.walk_from_root::<_, N>(k, o, inv_d, t_max, leaf);
    }
    // SAFETY: `k` exists only on a CPU with AVX-512F, VL and AVX2.
    unsafe { walk::<N>(bvh, k, o, inv_d, t_max, leaf) }
}
