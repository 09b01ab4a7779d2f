//! Watertight ray–triangle intersection (Woop, Benthin and Wald 2013, as in pbrt-v4), and a
//! triangle mesh's bottom-level hierarchy.

use glam::{Vec3, Vec3A, Vec4};
use radiant_scene::Mesh;

use crate::bvh::{Bvh, PrimBounds};
use crate::ray::{ErrPoint, Ray, gamma};
use crate::wide::{Bvh8, Kernel, KernelUnavailable};

/// A ray prepared for watertight triangle tests: the axis permutation and the shear that map
/// its direction onto +Z.
#[derive(Clone, Copy, Debug)]
pub struct RayPrep {
    /// Origin.
    pub o: Vec3,
    /// Direction.
    pub d: Vec3,
    /// `1 / d`, for slab tests.
    pub inv_d: Vec3,
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f32,
    sy: f32,
    sz: f32,
    /// For the four-wide packet test: the origin's permuted coordinates `o[kx], o[ky], o[kz]`
    /// and the shear `sx, sy`, each splatted.
    o4: [Vec4; 3],
    s4: [Vec4; 2],
}

impl RayPrep {
    /// Prepares `ray`. A zero direction gives a ray that hits nothing.
    #[inline]
    pub fn new(ray: &Ray) -> Self {
        // Arrays, not `Vec3`s: glam indexes a `Vec3` with a `match`, a branch per access.
        let d = ray.d.to_array();
        let o = ray.o.to_array();
        let a = ray.d.abs();
        let kz = if a.x > a.y {
            if a.x > a.z { 0 } else { 2 }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let kx = (kz + 1) % 3;
        let ky = (kx + 1) % 3;
        let dz = d[kz];
        let (sx, sy) = (-d[kx] / dz, -d[ky] / dz);
        Self {
            o: ray.o,
            d: ray.d,
            inv_d: (Vec3A::ONE / Vec3A::from(ray.d)).into(),
            kx,
            ky,
            kz,
            sx,
            sy,
            sz: 1.0 / dz,
            o4: [Vec4::splat(o[kx]), Vec4::splat(o[ky]), Vec4::splat(o[kz])],
            s4: [Vec4::splat(sx), Vec4::splat(sy)],
        }
    }
}

/// `nε/(1 − nε)` for f64.
const fn gamma64(n: i32) -> f64 {
    let e = f64::EPSILON * 0.5;
    (n as f64 * e) / (1.0 - n as f64 * e)
}

/// A hit on a triangle: the parameter and the barycentric weights of its three vertices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// Ray parameter.
    pub t: f32,
    /// Weights of vertices 0, 1 and 2.
    pub b: [f32; 3],
}

/// Intersects a prepared ray with triangle `(p0, p1, p2)` on `(0, t_max)`.
///
/// This is Woop, Benthin and Wald's watertight test, in f32 as their paper has it, with
/// pbrt-v4's conservative check that the hit lies in front of the origin. The ray is defined
/// by its f32 origin and shear; each vertex is transformed the same way whichever triangle it
/// belongs to, and each edge function `a·b − c·d` is computed without fused multiply-adds, so
/// it is exactly antisymmetric: two triangles sharing an edge give it opposite signs, and no
/// ray slips between them. Two cases go to f64:
/// - an edge function that is exactly zero in f32 (a ray through an edge or a vertex), whose
///   sign rounding may have hidden: it is recomputed in f64 from the same f32 operands, where
///   the products are exact, so its sign is exact (a non-zero f32 edge function's sign already
///   is; see `inside_by_f64`);
/// - a hit whose f32 distance is positive but within pbrt-v4's f32 error bound of zero (the
///   bound is loose for a triangle seen edge-on): the whole test is redone in f64, whose bound
///   is about 2²⁹ times tighter.
///
/// pbrt-v4's own f32 test uses fused multiply-adds for the edge functions, which are not
/// antisymmetric, and lets rays through: 4 of 3.5 million in our closed-mesh test.
///
/// Meshes run this test four triangles at a time; this is the same test on a packet of one.
#[inline(always)]
pub fn intersect_triangle(
    r: &RayPrep,
    t_max: f32,
    p0: Vec3,
    p1: Vec3,
    p2: Vec3,
) -> Option<TriangleHit> {
    let pk = TrianglePacket::new(&[[p0, p1, p2]]);
    let mut t = t_max;
    packet_nearest(r, &pk, 1, &mut t, false).map(|(_, h)| h)
}

/// The distance to a triangle the f32 test found the ray inside, in f64, where the f32 test
/// could not tell it from zero; `None` if it is not conservatively in `(0, t_max)`.
///
/// Whether the ray passes inside the triangle is the f32 test's decision, which is exact for
/// the transformed vertices (see `inside_by_f64`); this does not revisit it, since a decision
/// taken in other arithmetic than its neighbours' could let a ray through between them. Its
/// edge functions, and so the weights, are recomputed in f64 and may differ from zero by
/// rounding where the ray passes through an edge.
#[cold]
#[inline(never)]
fn distance_by_f64(r: &RayPrep, t_max: f32, p: &Tri) -> Option<TriangleHit> {
    let (kx, ky, kz) = (r.kx, r.ky, r.kz);
    let o = r.o.to_array();
    let (ox, oy, oz) = (o[kx] as f64, o[ky] as f64, o[kz] as f64);
    let (sx, sy, sz) = (r.sx as f64, r.sy as f64, r.sz as f64);
    let tf = |p: &[f32; 3]| {
        let z = p[kz] as f64 - oz;
        (p[kx] as f64 - ox + sx * z, p[ky] as f64 - oy + sy * z, z)
    };
    let (x0, y0, z0) = tf(&p[0]);
    let (x1, y1, z1) = tf(&p[1]);
    let (x2, y2, z2) = tf(&p[2]);
    let e0 = x1 * y2 - y1 * x2;
    let e1 = x2 * y0 - y2 * x0;
    let e2 = x0 * y1 - y0 * x1;
    let det = e0 + e1 + e2;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let (z0, z1, z2) = (z0 * sz, z1 * sz, z2 * sz);
    let t_scaled = e0 * z0 + e1 * z1 + e2 * z2;
    let t_max = t_max as f64;
    if det < 0.0 && (t_scaled >= 0.0 || t_scaled < t_max * det) {
        return None;
    }
    if det > 0.0 && (t_scaled <= 0.0 || t_scaled > t_max * det) {
        return None;
    }
    let inv_det = 1.0 / det;
    let t = t_scaled * inv_det;
    // Reject hits whose t is not conservatively greater than zero (pbrt-v4's bound, in f64).
    let max_zt = z0.abs().max(z1.abs()).max(z2.abs());
    let delta_z = gamma64(5) * max_zt;
    let max_xt = x0.abs().max(x1.abs()).max(x2.abs());
    let max_yt = y0.abs().max(y1.abs()).max(y2.abs());
    let delta_x = gamma64(5) * (max_xt + max_zt);
    let delta_y = gamma64(5) * (max_yt + max_zt);
    let delta_e = 2.0 * (gamma64(2) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
    let max_e = e0.abs().max(e1.abs()).max(e2.abs());
    let delta_t =
        3.0 * (gamma64(3) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) * inv_det.abs();
    if t <= delta_t {
        return None;
    }
    let t32 = t as f32;
    if !t32.is_finite() || t32 <= 0.0 {
        return None;
    }
    Some(TriangleHit {
        t: t32,
        b: [
            (e0 * inv_det) as f32,
            (e1 * inv_det) as f32,
            (e2 * inv_det) as f32,
        ],
    })
}

/// A triangle's corners, as arrays (indexed by a runtime axis without a branch).
type Tri = [[f32; 3]; 3];

/// Four triangles in structure-of-arrays form: `p[vertex][axis]` holds that coordinate of
/// that vertex for each of the four, one per lane. Unused lanes hold zeros.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
struct TrianglePacket {
    p: [[[f32; 4]; 3]; 3],
}

impl TrianglePacket {
    /// Packs up to four triangles.
    fn new(tris: &[[Vec3; 3]]) -> Self {
        let mut p = [[[0.0f32; 4]; 3]; 3];
        for (lane, t) in tris.iter().take(4).enumerate() {
            for (v, corner) in t.iter().enumerate() {
                for axis in 0..3 {
                    p[v][axis][lane] = corner[axis];
                }
            }
        }
        Self { p }
    }

    /// Corner `v` of the triangle in `lane`.
    #[inline(always)]
    fn corner(&self, v: usize, lane: usize) -> [f32; 3] {
        let c = &self.p[v];
        [c[0][lane], c[1][lane], c[2][lane]]
    }

    /// The triangle in `lane`.
    #[inline(always)]
    fn triangle(&self, lane: usize) -> Tri {
        [
            self.corner(0, lane),
            self.corner(1, lane),
            self.corner(2, lane),
        ]
    }
}

/// What the f32 test decides for each lane of a packet (a bit per lane).
#[derive(Clone, Copy, Debug)]
struct PacketTest {
    /// Lanes hit on `(0, t_max)`, decided in f32.
    hit: u32,
    /// Lanes whose f32 distance is positive but within its error bound of zero, left to the
    /// f64 test.
    doubtful: u32,
    /// The distance of each hit lane.
    t: [f32; 4],
    /// The barycentric weights of each hit lane's vertices 0, 1 and 2.
    b: [[f32; 4]; 3],
    /// Lanes with an edge function of exactly zero in f32, whose sign came from f64 (read by
    /// the tests, which check that their cases reach that path).
    #[cfg_attr(not(test), allow(dead_code))]
    on_edge: u32,
}

/// Woop, Benthin and Wald's test of four triangles at once in f32 (see
/// [`intersect_triangle`]), for the lanes in `lanes`, on `(0, t_max)`.
#[inline(always)]
fn packet_test(r: &RayPrep, pk: &TrianglePacket, lanes: u32, t_max: f32) -> PacketTest {
    let (kx, ky, kz) = (r.kx, r.ky, r.kz);
    assert!(kx < 3 && ky < 3 && kz < 3);
    let tf = |v: &[[f32; 4]; 3]| {
        let z = Vec4::from_array(v[kz]) - r.o4[2];
        (
            (Vec4::from_array(v[kx]) - r.o4[0]) + r.s4[0] * z,
            (Vec4::from_array(v[ky]) - r.o4[1]) + r.s4[1] * z,
            z,
        )
    };
    let (x0, y0, z0) = tf(&pk.p[0]);
    let (x1, y1, z1) = tf(&pk.p[1]);
    let (x2, y2, z2) = tf(&pk.p[2]);
    // Products and differences as separate roundings, never fused: exactly antisymmetric.
    let e0 = x1 * y2 - y1 * x2;
    let e1 = x2 * y0 - y2 * x0;
    let e2 = x0 * y1 - y0 * x1;
    let zero = Vec4::ZERO;
    let neg = e0.cmplt(zero) | e1.cmplt(zero) | e2.cmplt(zero);
    let pos = e0.cmpgt(zero) | e1.cmpgt(zero) | e2.cmpgt(zero);
    let mut inside = !(neg & pos).bitmask() & lanes;
    // An edge function of exactly zero takes its sign from f64.
    let on_edge = (e0.cmpeq(zero) | e1.cmpeq(zero) | e2.cmpeq(zero)).bitmask() & lanes;
    let mut m = on_edge;
    while m != 0 {
        let lane = m.trailing_zeros() as usize;
        m &= m - 1;
        let e = [e0, e1, e2].map(|e| e[lane]);
        let v = [
            (x0[lane], y0[lane]),
            (x1[lane], y1[lane]),
            (x2[lane], y2[lane]),
        ];
        if inside_by_f64(v, e) {
            inside |= 1 << lane;
        } else {
            inside &= !(1 << lane);
        }
    }
    if inside == 0 {
        return PacketTest {
            hit: 0,
            doubtful: 0,
            t: [0.0; 4],
            b: [[0.0; 4]; 3],
            on_edge,
        };
    }
    let det = e0 + e1 + e2;
    let sz = Vec4::splat(r.sz);
    let (z0, z1, z2) = (z0 * sz, z1 * sz, z2 * sz);
    let t_scaled = e0 * z0 + e1 * z1 + e2 * z2;
    // With the determinant's sign folded in (a product by ±1, exact): t·|det| > 0. Whether
    // t ≤ t_max is asked of t itself, after the division, so that the nearest of two hits a
    // rounding apart is the nearer whichever packet each is in.
    let sign = Vec4::ONE.copysign(det);
    let (t_scaled, abs_det) = (t_scaled * sign, det.abs());
    let in_range = abs_det.cmpgt(zero) & det.is_finite_mask() & t_scaled.cmpgt(zero);
    // (For a lane not in range, t may be negative, infinite or NaN: the masks below say which
    // lanes it means anything for.)
    let inv_det = Vec4::ONE / abs_det;
    let t = t_scaled * inv_det;
    // pbrt-v4's bound on the error of t, in f32.
    let max_z = z0.abs().max(z1.abs()).max(z2.abs());
    let max_x = x0.abs().max(x1.abs()).max(x2.abs());
    let max_y = y0.abs().max(y1.abs()).max(y2.abs());
    let delta_z = gamma(3) * max_z;
    let delta_x = gamma(5) * (max_x + max_z);
    let delta_y = gamma(5) * (max_y + max_z);
    let delta_e = 2.0 * (gamma(2) * max_x * max_y + delta_y * max_x + delta_x * max_y);
    let max_e = e0.abs().max(e1.abs()).max(e2.abs());
    let delta_t = 3.0 * (gamma(3) * max_e * max_z + delta_e * max_z + delta_z * max_e) * inv_det;
    let sure = (in_range & t.cmpgt(delta_t) & t.cmple(Vec4::splat(t_max))).bitmask() & inside;
    // Inside, but in front of the origin or behind it only within the bound (or with no
    // determinant at all in f32, a sliver seen edge-on): the distance is left to f64.
    let unsure = (t.abs().cmple(delta_t) | abs_det.cmpeq(zero) | !det.is_finite_mask()).bitmask();
    let inv_signed = inv_det * sign;
    PacketTest {
        hit: sure,
        doubtful: inside & !sure & unsure,
        t: t.to_array(),
        b: [
            (e0 * inv_signed).to_array(),
            (e1 * inv_signed).to_array(),
            (e2 * inv_signed).to_array(),
        ],
        on_edge,
    }
}

/// Whether the ray passes inside the triangle whose transformed vertices are `v` (as the f32
/// test computed them) and whose f32 edge functions are `e`, one or more of them exactly zero.
///
/// A non-zero f32 edge function `fl(fl(a·b) − fl(c·d))` has the sign of the exact `a·b − c·d`
/// of its (f32) operands, since rounding is monotonic; only a zero can hide a sign. In f64 the
/// products of f32 values are exact, so the same edge function from the same f32 operands
/// gives the exact sign. Every edge's sign is therefore exact for the transformed vertices,
/// which each triangle sharing a vertex computes alike, and rays cannot slip between the
/// triangles around a vertex or along an edge.
#[cold]
fn inside_by_f64(v: [(f32, f32); 3], e: [f32; 3]) -> bool {
    // Edge i is opposite vertex i: from vertex i + 1 to vertex i + 2.
    let s = [0, 1, 2].map(|i| {
        if e[i] != 0.0 {
            return e[i] as f64;
        }
        let (a, b) = (v[(i + 1) % 3], v[(i + 2) % 3]);
        a.0 as f64 * b.1 as f64 - a.1 as f64 * b.0 as f64
    });
    let neg = s.iter().any(|&x| x < 0.0);
    let pos = s.iter().any(|&x| x > 0.0);
    !(neg && pos)
}

/// The nearest hit in a packet's `lanes` on `(0, t_max)`, shrinking `t_max` to it: the lane
/// and the hit. A lane hit at the same distance as an earlier one wins, as if the lanes were
/// tested one after another. With `any`, the first hit found.
#[inline(always)]
fn packet_nearest(
    r: &RayPrep,
    pk: &TrianglePacket,
    lanes: u32,
    t_max: &mut f32,
    any: bool,
) -> Option<(usize, TriangleHit)> {
    let test = packet_test(r, pk, lanes, *t_max);
    let mut m = test.hit | test.doubtful;
    let mut best = None;
    while m != 0 {
        let lane = m.trailing_zeros() as usize;
        m &= m - 1;
        let hit = if test.hit >> lane & 1 == 1 {
            (test.t[lane] <= *t_max).then(|| TriangleHit {
                t: test.t[lane],
                b: [test.b[0][lane], test.b[1][lane], test.b[2][lane]],
            })
        } else {
            distance_by_f64(r, *t_max, &pk.triangle(lane))
        };
        if let Some(h) = hit {
            *t_max = h.t;
            best = Some((lane, h));
            if any {
                break;
            }
        }
    }
    best
}

/// A hierarchy's SAH cost ([`Bvh::sah_cost`], blocks of four) over the sum of its triangles'
/// box areas: how much its boxes overlap, whatever the mesh's scale and however its parts
/// move apart. A bent limb's tree, refitted, grows in this where the cost over the root's
/// area (which grows with the bend too) would not; 0 for a mesh of no area.
fn overlap(bvh: &Bvh, tris: &[[Vec3; 3]]) -> f64 {
    let area: f64 = triangle_bounds(tris)
        .iter()
        .map(|b| {
            let d = (b.max - b.min).max(Vec3::ZERO);
            2.0 * f64::from(d.x * d.y + d.y * d.z + d.z * d.x)
        })
        .sum();
    if area > 0.0 {
        bvh.sah_cost(4) / area
    } else {
        0.0
    }
}

/// Each triangle's bounding box.
pub(crate) fn triangle_bounds(tris: &[[Vec3; 3]]) -> Vec<PrimBounds> {
    tris.iter()
        .map(|c| PrimBounds {
            min: c[0].min(c[1]).min(c[2]),
            max: c[0].max(c[1]).max(c[2]),
        })
        .collect()
}

/// The hit point `Σ bᵢ pᵢ` with its error bound `γ₇ Σ |bᵢ pᵢ|` (pbrt-v4).
pub fn hit_point(b: [f32; 3], p0: Vec3, p1: Vec3, p2: Vec3) -> ErrPoint {
    let p = p0 * b[0] + p1 * b[1] + p2 * b[2];
    let abs_sum = (p0 * b[0]).abs() + (p1 * b[1]).abs() + (p2 * b[2]).abs();
    ErrPoint {
        p,
        err: abs_sum * gamma(7),
    }
}

/// A mesh ready for ray casting: its triangles in BVH leaf order, four to a packet, and their
/// original indices.
#[derive(Clone, Debug, Default)]
pub struct TriangleBlas {
    /// The hierarchy.
    pub bvh: Bvh,
    /// The same hierarchy collapsed to eight children per node, which rays traverse.
    pub wide: Bvh8,
    /// The triangles, in packets of four: each leaf of `wide` starts a new packet (its
    /// [`start`](crate::wide::WideLeaf::start)), and slot `4k + lane` is lane `lane` of
    /// packet `k`.
    packets: Vec<TrianglePacket>,
    /// Slot → the triangle's index in the mesh; `u32::MAX` for the unused lanes of a leaf's
    /// last packet.
    pub prim: Vec<u32>,
    /// The number of triangles.
    triangles: usize,
    /// The hierarchy's cost as it was built, before any refit (see [`overlap`]).
    built_cost: f64,
}

/// How far a refit may let a hierarchy's cost ([`TriangleBlas::cost_growth`]: its SAH cost
/// over its triangles' own areas, against the same at its build) grow before
/// [`TriangleBlas::refit`] declines, so that the caller builds anew. Measured by
/// `radiant bench animation` (docs/results/animation.md): a 30-joint character bending
/// through its clip for 120 frames stays at 1.05 to 1.08 and its refitted tree casts rays at
/// about 0.9 of a rebuilt one's rate, at a tenth of the build's time; a limb bent by 80°
/// reaches 1.12; a mesh blown apart (its triangles moved to random places) is far past it.
/// 1.25 lets every pose a skeleton reaches by bending refit and rebuilds where the triangles
/// moved apart.
pub const REFIT_COST_LIMIT: f32 = 1.25;

impl TriangleBlas {
    /// Builds the hierarchy over `mesh`'s triangles. Triangles with an index out of range or a
    /// non-finite corner are left out (validation reports them); zero-area triangles are kept,
    /// since the watertight test simply never hits them.
    pub fn new(mesh: &Mesh) -> Self {
        Self::from_triangles(mesh.positions.as_slice(), mesh.indices.as_slice())
    }

    /// Builds the hierarchy over `indices` (three per triangle) into `positions`.
    pub fn from_triangles(positions: &[Vec3], indices: &[u32]) -> Self {
        Self::build(positions, indices, false)
    }

    /// [`from_triangles`](Self::from_triangles) with spatial splits ([`Bvh::build_spatial`]):
    /// a slower build, on one thread, of a tree in which triangles may be cut between leaves.
    /// Every ray finds the same nearest hit either way.
    pub fn with_spatial_splits(positions: &[Vec3], indices: &[u32]) -> Self {
        Self::build(positions, indices, true)
    }

    fn build(positions: &[Vec3], indices: &[u32], spatial_splits: bool) -> Self {
        let n = positions.len();
        let mut tris = Vec::with_capacity(indices.len() / 3);
        let mut ids = Vec::with_capacity(indices.len() / 3);
        for (i, t) in indices.chunks_exact(3).enumerate() {
            if t.iter().any(|&k| k as usize >= n) {
                continue;
            }
            let c = [
                positions[t[0] as usize],
                positions[t[1] as usize],
                positions[t[2] as usize],
            ];
            if c.iter().all(|p| p.is_finite()) {
                tris.push(c);
                ids.push(i as u32);
            }
        }
        let bvh = if spatial_splits {
            Bvh::build_spatial(&tris, 4)
        } else {
            Bvh::build_blocked(&triangle_bounds(&tris), 4)
        };
        let built_cost = overlap(&bvh, &tris);
        Self::assemble(bvh, &tris, &ids, built_cost, Kernel::best())
    }

    /// The BLAS over `tris` (mesh triangles `ids`) with the binary hierarchy `bvh`: its wide
    /// collapse, walked by `kernel`, and the triangles laid out in its leaves' packets.
    fn assemble(
        bvh: Bvh,
        tris: &[[Vec3; 3]],
        ids: &[u32],
        built_cost: f64,
        kernel: Kernel,
    ) -> Self {
        let mut wide = Bvh8::from_binary(&bvh, 4);
        // `kernel` was available when this BLAS (or the one refitted into it) was made.
        let _ = wide.set_kernel(kernel);
        let mut packets = Vec::with_capacity(wide.block_count());
        let mut prim = Vec::with_capacity(4 * wide.block_count());
        for l in wide.leaves() {
            debug_assert_eq!(packets.len(), l.start as usize);
            let slots = &bvh.order[l.first as usize..(l.first + l.count) as usize];
            for chunk in slots.chunks(4) {
                let mut corners = [[Vec3::ZERO; 3]; 4];
                for (c, &i) in corners.iter_mut().zip(chunk) {
                    *c = tris[i as usize];
                }
                packets.push(TrianglePacket::new(&corners[..chunk.len()]));
                prim.extend(chunk.iter().map(|&i| ids[i as usize]));
                prim.extend(std::iter::repeat_n(u32::MAX, 4 - chunk.len()));
            }
        }
        Self {
            wide,
            bvh,
            packets,
            prim,
            triangles: tris.len(),
            built_cost,
        }
    }

    /// This hierarchy refitted to the same triangles moved to `positions` (a skinned or
    /// morphed mesh's new pose): the tree keeps its shape, its boxes are recomputed from the
    /// moved triangles ([`Bvh::refit`]), and it is collapsed and packed again. A ray finds the
    /// same nearest hit in it as in a hierarchy built anew over `positions`; it only walks
    /// more boxes as the pose drifts from the one the tree was built for.
    ///
    /// `indices` must be the ones this BLAS was built from. Declines (`None`: build anew) if
    /// not every triangle was and is traceable (an index out of range, a non-finite corner:
    /// the set of triangles changed), or if the refitted tree's SAH cost is more than
    /// [`REFIT_COST_LIMIT`] times the cost it was built with.
    pub fn refit(&self, positions: &[Vec3], indices: &[u32]) -> Option<Self> {
        let n = positions.len();
        if self.triangles * 3 != indices.len() {
            return None;
        }
        let mut tris = Vec::with_capacity(self.triangles);
        for t in indices.chunks_exact(3) {
            if t.iter().any(|&k| k as usize >= n) {
                return None;
            }
            let c = [t[0], t[1], t[2]].map(|k| positions[k as usize]);
            if !c.iter().all(|p| p.is_finite()) {
                return None;
            }
            tris.push(c);
        }
        let mut bvh = self.bvh.clone();
        bvh.refit(&triangle_bounds(&tris));
        if overlap(&bvh, &tris) > self.built_cost * f64::from(REFIT_COST_LIMIT) {
            return None;
        }
        let ids: Vec<u32> = (0..tris.len() as u32).collect();
        Some(Self::assemble(
            bvh,
            &tris,
            &ids,
            self.built_cost,
            self.wide.kernel(),
        ))
    }

    /// The hierarchy's cost now over the cost it was built with, each its SAH cost
    /// ([`Bvh::sah_cost`]) over its triangles' own box areas: 1 for a tree as built, more as
    /// refits let its boxes overlap.
    pub fn cost_growth(&self) -> f32 {
        let tris: Vec<[Vec3; 3]> = self
            .packets
            .iter()
            .zip(self.prim.chunks_exact(4))
            .flat_map(|(pk, ids)| {
                (0..4)
                    .filter(|&lane| ids[lane] != u32::MAX)
                    .map(|lane| pk.triangle(lane).map(Vec3::from_array))
            })
            .collect();
        let now = overlap(&self.bvh, &tris);
        if self.built_cost > 0.0 {
            (now / self.built_cost) as f32
        } else if now > 0.0 {
            f32::INFINITY
        } else {
            1.0
        }
    }

    /// The number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles
    }

    /// Makes rays walk the hierarchy through `kernel` (by default [`Kernel::best`]); every
    /// kernel gives the same hits, bit for bit.
    pub fn set_kernel(&mut self, kernel: Kernel) -> Result<(), KernelUnavailable> {
        self.wide.set_kernel(kernel)
    }

    /// The nearest hit among the `count` triangles of the leaf that starts at packet `start`,
    /// on `(0, t_max)`, shrinking `t_max` to it: the slot and the hit. With `any`, the first
    /// hit found.
    #[inline(always)]
    fn leaf_nearest(
        &self,
        r: &RayPrep,
        start: usize,
        count: usize,
        t_max: &mut f32,
        any: bool,
    ) -> Option<(usize, TriangleHit)> {
        let packets = &self.packets[start..start + count.div_ceil(4)];
        let mut best = None;
        for (k, pk) in packets.iter().enumerate() {
            let lanes = (1u32 << (count - 4 * k).min(4)) - 1;
            if let Some((lane, h)) = packet_nearest(r, pk, lanes, t_max, any) {
                best = Some((4 * (start + k) + lane, h));
                if any {
                    break;
                }
            }
        }
        best
    }

    /// The nearest hit on `(0, t_max)`: the slot (see [`prim`](Self::prim)) and the hit.
    #[inline]
    pub fn intersect(&self, r: &RayPrep, t_max: f32) -> Option<(usize, TriangleHit)> {
        self.walk(r, t_max, false)
    }

    /// Whether anything is hit on `(0, t_max)`; stops at the first hit found.
    #[inline]
    pub fn occluded(&self, r: &RayPrep, t_max: f32) -> bool {
        self.walk(r, t_max, true).is_some()
    }

    /// The nearest hit on `(0, t_max)`, or with `any` the first one found (the walk stops
    /// there).
    #[inline(always)]
    fn walk(&self, r: &RayPrep, t_max: f32, any: bool) -> Option<(usize, TriangleHit)> {
        let mut best = None;
        let mut t = t_max;
        self.wide.traverse(
            r.o,
            r.inv_d,
            &mut t,
            #[inline(always)]
            |start, count, t_max| {
                let hit = self.leaf_nearest(r, start, count, t_max, any);
                if hit.is_some() {
                    best = hit;
                }
                any && hit.is_some()
            },
        );
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Rng;

    /// The whole test in f64 (the sign test too): what the f32 test is compared with.
    fn f64_reference(r: &RayPrep, p: &Tri) -> Option<TriangleHit> {
        let o = r.o.to_array();
        let tf = |p: &[f32; 3]| {
            let z = p[r.kz] as f64 - o[r.kz] as f64;
            (
                p[r.kx] as f64 - o[r.kx] as f64 + r.sx as f64 * z,
                p[r.ky] as f64 - o[r.ky] as f64 + r.sy as f64 * z,
            )
        };
        let v = p.map(|c| tf(&c));
        let e = [0, 1, 2].map(|i| {
            let (a, b) = (v[(i + 1) % 3], v[(i + 2) % 3]);
            a.0 * b.1 - a.1 * b.0
        });
        let inside = !(e.iter().any(|&x| x < 0.0) && e.iter().any(|&x| x > 0.0));
        inside
            .then(|| distance_by_f64(r, f32::INFINITY, p))
            .flatten()
    }

    /// The packet test decides each lane as it decides that triangle alone, bit for bit, and
    /// agrees with the f64 test except within rounding of an edge.
    #[test]
    fn packet_test_is_lane_for_lane_and_agrees_with_f64() {
        let mut rng = Rng::new(11, 3);
        let mut v = || Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 2.0 - Vec3::ONE;
        let (mut hits, mut doubtful, mut disagree) = (0, 0, 0);
        for i in 0..20_000 {
            let tris: Vec<[Vec3; 3]> = (0..1 + i % 4).map(|_| [v(), v(), v()]).collect();
            // Aimed near the first triangle, so that many rays pass close to an edge.
            let o = v() * 3.0;
            let aim = (tris[0][0] + tris[0][1] + tris[0][2]) / 3.0 + v() * 0.3;
            let ray = Ray::new(o, aim - o);
            let r = RayPrep::new(&ray);
            let pk = TrianglePacket::new(&tris);
            let lanes = (1u32 << tris.len()) - 1;
            let test = packet_test(&r, &pk, lanes, f32::INFINITY);
            assert_eq!((test.hit | test.doubtful) & !lanes, 0);
            for (lane, t) in tris.iter().enumerate() {
                let alone = packet_test(&r, &TrianglePacket::new(&[*t]), 1, f32::INFINITY);
                let bit = |m: u32| m >> lane & 1;
                assert_eq!(bit(test.hit), alone.hit, "triangle {t:?}, ray {ray:?}");
                assert_eq!(
                    bit(test.doubtful),
                    alone.doubtful,
                    "triangle {t:?}, ray {ray:?}"
                );
                let tri = t.map(|c| c.to_array());
                assert_eq!(pk.triangle(lane), tri);
                let exact = f64_reference(&r, &tri);
                if bit(test.hit) == 1 {
                    assert_eq!(test.t[lane].to_bits(), alone.t[0].to_bits());
                    hits += 1;
                    match exact {
                        Some(h) => {
                            assert!(
                                (h.t - test.t[lane]).abs() <= 1e-4 * h.t,
                                "f32 t {} against f64 t {}",
                                test.t[lane],
                                h.t
                            );
                            let b: f32 = (0..3).map(|k| test.b[k][lane]).sum();
                            assert!((b - 1.0).abs() < 1e-5, "weights sum to {b}");
                        }
                        None => disagree += 1,
                    }
                } else if bit(test.doubtful) == 1 {
                    doubtful += 1;
                } else if exact.is_some() {
                    disagree += 1;
                }
            }
        }
        // Neither all nor none: the test decides something. Disagreements are rays within
        // rounding of an edge, where either answer is watertight.
        assert!(hits > 2000 && hits < 40_000, "{hits} hits");
        assert!(
            disagree * 1000 < hits,
            "{disagree} disagreements in {hits} hits"
        );
        assert!(doubtful * 1000 < hits, "{doubtful} doubtful lanes");
    }

    /// Rays through the shared edges and the shared vertex of a fan of triangles, whose f32
    /// edge functions are exactly zero there, hit at least one triangle of the fan, never none.
    #[test]
    fn rays_through_shared_edges_and_vertices_hit_the_fan() {
        // Eight triangles around the origin in the plane z = 0, alternately wound.
        let ring: Vec<Vec3> = (0..8)
            .map(|k| {
                let a = k as f32 * std::f32::consts::FRAC_PI_4;
                Vec3::new(a.cos(), a.sin(), 0.0)
            })
            .collect();
        let fan: Vec<[Vec3; 3]> = (0..8)
            .map(|k| {
                let (a, b) = (ring[k], ring[(k + 1) % 8]);
                if k % 2 == 0 {
                    [Vec3::ZERO, a, b]
                } else {
                    [b, Vec3::ZERO, a]
                }
            })
            .collect();
        let (mut rays, mut zero_edges) = (0, 0);
        for spoke in &ring {
            for s in [0.0, 0.125, 0.25, 0.5, 0.75] {
                for d in [
                    Vec3::NEG_Z,
                    Vec3::new(0.3, -0.2, -1.0),
                    Vec3::new(-1e-3, 0.0, -1.0),
                ] {
                    let target = *spoke * s;
                    let o = target - d * 2.0;
                    let r = RayPrep::new(&Ray::new(o, d));
                    let hit = fan
                        .iter()
                        .filter_map(|t| intersect_triangle(&r, f32::INFINITY, t[0], t[1], t[2]))
                        .count();
                    assert!(hit >= 1, "ray through {target} along {d} slipped through");
                    zero_edges += fan
                        .iter()
                        .map(|t| packet_test(&r, &TrianglePacket::new(&[*t]), 1, 1e9).on_edge)
                        .sum::<u32>();
                    rays += 1;
                }
            }
        }
        assert_eq!(rays, 8 * 5 * 3);
        // Straight down through the shared vertex, or along the x axis's spoke, an edge
        // function is exactly zero in f32: the f64 sign is what decides those.
        assert!(
            zero_edges >= 8,
            "{zero_edges} triangles with a zero edge function"
        );
    }
}
