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
    /// For the four-wide pre-test: the origin's permuted coordinates `o[kx], o[ky], o[kz]`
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
/// This is Woop, Benthin and Wald's watertight test with pbrt-v4's conservative check that the
/// hit lies in front of the origin, evaluated in f64 after the f32 ray is prepared. The ray is
/// defined by its f32 origin and shear; each vertex is transformed the same way whichever
/// triangle it belongs to, and each edge function `a·b − c·d` is exactly antisymmetric, so two
/// triangles sharing an edge always give it opposite signs and no ray slips between them. In
/// f32, both pbrt-v4's fused-multiply-add edge functions (not antisymmetric) and its error
/// bound on `t` (huge for a triangle seen edge-on) let rays through: 4 of 3.5 million in our
/// closed-mesh test.
#[inline(always)]
pub fn intersect_triangle(
    r: &RayPrep,
    t_max: f32,
    p0: Vec3,
    p1: Vec3,
    p2: Vec3,
) -> Option<TriangleHit> {
    // The f32 pre-test that meshes run four at a time, on this triangle alone.
    if packet_candidates(r, &TrianglePacket::new(&[[p0, p1, p2]]), 1) == 0 {
        return None;
    }
    intersect_exact(r, t_max, &[p0.to_array(), p1.to_array(), p2.to_array()])
}

/// The exact (f64) part of [`intersect_triangle`], for triangles the f32 pre-test kept.
#[inline(always)]
fn intersect_exact(r: &RayPrep, t_max: f32, p: &Tri) -> Option<TriangleHit> {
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
    if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
        return None;
    }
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

/// A quick f32 test of four triangles at once: a bit per lane in `lanes` whose triangle the ray
/// may hit. A lane is dropped only when the exact (f64) edge functions would surely have mixed
/// signs, because two f32 edge functions of opposite signs both exceed the bound on their
/// rounding error (pbrt-v4's δe). The answer never contradicts the exact test, so
/// watertightness is kept; most triangles a ray is tested against are dropped here.
#[inline(always)]
fn packet_candidates(r: &RayPrep, pk: &TrianglePacket, lanes: u32) -> u32 {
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
    let e0 = x1 * y2 - y1 * x2;
    let e1 = x2 * y0 - y2 * x0;
    let e2 = x0 * y1 - y0 * x1;
    let max_z = z0.abs().max(z1.abs()).max(z2.abs());
    let max_x = x0.abs().max(x1.abs()).max(x2.abs());
    let max_y = y0.abs().max(y1.abs()).max(y2.abs());
    // Errors of the f32 shear (γ₅ as in pbrt, one more γ for the subtraction from the origin),
    // then of the edge function's products and difference; doubled for margin.
    let dx = gamma(6) * (max_x + max_z);
    let dy = gamma(6) * (max_y + max_z);
    let de = 4.0 * (gamma(3) * max_x * max_y + dy * max_x + dx * max_y) + f32::MIN_POSITIVE;
    let nde = -de;
    let neg = e0.cmplt(nde) | e1.cmplt(nde) | e2.cmplt(nde);
    let pos = e0.cmpgt(de) | e1.cmpgt(de) | e2.cmpgt(de);
    !(neg & pos).bitmask() & lanes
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
}

impl TriangleBlas {
    /// Builds the hierarchy over `mesh`'s triangles. Triangles with an index out of range or a
    /// non-finite corner are left out (validation reports them); zero-area triangles are kept,
    /// since the watertight test simply never hits them.
    pub fn new(mesh: &Mesh) -> Self {
        Self::from_triangles(mesh.positions.as_slice(), mesh.indices.as_slice())
    }

    /// Builds the hierarchy over `indices` (three per triangle) into `positions`.
    pub fn from_triangles(positions: &[Vec3], indices: &[u32]) -> Self {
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
        let bounds: Vec<PrimBounds> = tris
            .iter()
            .map(|c| PrimBounds {
                min: c[0].min(c[1]).min(c[2]),
                max: c[0].max(c[1]).max(c[2]),
            })
            .collect();
        let bvh = Bvh::build_blocked(&bounds, 4);
        let wide = Bvh8::from_binary(&bvh, 4);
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

    /// Calls `hit(slot, triangle)` for each triangle of the leaf whose `count` triangles
    /// start at packet `start` that the f32 pre-test cannot rule out, in slot order; stops
    /// when it returns `true`.
    #[inline(always)]
    fn candidates(
        &self,
        r: &RayPrep,
        start: usize,
        count: usize,
        mut hit: impl FnMut(usize, &Tri) -> bool,
    ) -> bool {
        let packets = &self.packets[start..start + count.div_ceil(4)];
        for (k, pk) in packets.iter().enumerate() {
            let lanes = (1u32 << (count - 4 * k).min(4)) - 1;
            let mut m = packet_candidates(r, pk, lanes);
            while m != 0 {
                let lane = m.trailing_zeros() as usize;
                m &= m - 1;
                if hit(4 * (start + k) + lane, &pk.triangle(lane)) {
                    return true;
                }
            }
        }
        false
    }

    /// The nearest hit on `(0, t_max)`: the slot (see [`prim`](Self::prim)) and the hit.
    #[inline]
    pub fn intersect(&self, r: &RayPrep, t_max: f32) -> Option<(usize, TriangleHit)> {
        let mut best = None;
        let mut t = t_max;
        self.wide
            .traverse(r.o, r.inv_d, &mut t, |start, count, t_max| {
                self.candidates(r, start, count, |slot, tri| {
                    if let Some(h) = intersect_exact(r, *t_max, tri) {
                        *t_max = h.t;
                        best = Some((slot, h));
                    }
                    false
                })
            });
        best
    }

    /// Whether anything is hit on `(0, t_max)`; stops at the first hit found.
    #[inline]
    pub fn occluded(&self, r: &RayPrep, t_max: f32) -> bool {
        let mut t = t_max;
        let mut hit = false;
        self.wide
            .traverse(r.o, r.inv_d, &mut t, |start, count, t_max| {
                hit = self.candidates(r, start, count, |_, tri| {
                    intersect_exact(r, *t_max, tri).is_some()
                });
                hit
            });
        hit
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Rng;

    /// The four-wide pre-test decides each lane as it decides that triangle alone, and never
    /// drops a triangle the exact test hits.
    #[test]
    fn packet_pre_test_is_lane_for_lane_and_conservative() {
        let mut rng = Rng::new(11, 3);
        let mut v = || Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 2.0 - Vec3::ONE;
        let mut kept = 0;
        for i in 0..20_000 {
            let tris: Vec<[Vec3; 3]> = (0..1 + i % 4).map(|_| [v(), v(), v()]).collect();
            // Aimed near the first triangle, so that many rays pass close to an edge.
            let o = v() * 3.0;
            let aim = (tris[0][0] + tris[0][1] + tris[0][2]) / 3.0 + v() * 0.3;
            let ray = Ray::new(o, aim - o);
            let r = RayPrep::new(&ray);
            let pk = TrianglePacket::new(&tris);
            let lanes = (1u32 << tris.len()) - 1;
            let m = packet_candidates(&r, &pk, lanes);
            for (lane, t) in tris.iter().enumerate() {
                let alone = packet_candidates(&r, &TrianglePacket::new(&[*t]), 1) == 1;
                assert_eq!(m >> lane & 1 == 1, alone, "triangle {t:?}, ray {ray:?}");
                let tri = t.map(|c| c.to_array());
                assert_eq!(pk.triangle(lane), tri);
                // Never a triangle that the exact test hits.
                let exact = intersect_exact(&r, f32::INFINITY, &tri).is_some();
                assert!(alone || !exact, "triangle {t:?}, ray {ray:?}");
                kept += alone as usize;
            }
            assert_eq!(m & !lanes, 0);
        }
        // Neither all nor none: the test decides something.
        assert!(kept > 5000 && kept < 40_000, "{kept} kept");
    }
}
