//! Strands for the tracers: each segment a round cone (a cone between two spheres, tangent
//! to both), in a BVH of its own per strand asset ([`HairGeometry`]).
//!
//! Consecutive segments of a strand share the sphere at their joint, so a strand is one
//! closed tube and no ray slips between its segments. Only the point where a ray *enters* a
//! tube counts as a hit: a ray leaving a fibre from inside it (the path tracer's transmitted
//! paths, which [`exit_point`] starts on the far side anyway) does not hit the fibre it is
//! in. The intersection is solved in f64 about the segment, after Quilez's closed form for
//! the rounded cone.

use glam::{DVec3, Vec3};
use radiant_scene::{Aabb, StrandSegment, Strands};

use crate::bvh::{Bvh, PrimBounds};

/// A strand asset as the tracers hold it: its segments in leaf order, their BVH and the
/// strands' own colours.
#[derive(Debug)]
pub struct HairGeometry {
    bvh: Bvh,
    segments: Vec<StrandSegment>,
    colors: Option<Vec<Vec3>>,
}

/// Where a ray enters a segment: its parameter and the point's place along the segment
/// (0 at `p0`, 1 at `p1`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurveHit {
    /// The ray parameter.
    pub t: f32,
    /// Where along the segment.
    pub v: f32,
}

impl HairGeometry {
    /// The hierarchy over every segment of `strands`.
    pub fn new(strands: &Strands) -> Self {
        let all: Vec<StrandSegment> = strands.segments().collect();
        let bounds: Vec<PrimBounds> = all.iter().map(segment_bounds).collect();
        let bvh = Bvh::build(&bounds);
        let segments = bvh.order.iter().map(|&i| all[i as usize]).collect();
        let colors = strands.has_colors().then(|| {
            (0..strands.strand_count())
                .map(|i| strands.color(i).unwrap_or(Vec3::ONE))
                .collect()
        });
        Self {
            bvh,
            segments,
            colors,
        }
    }

    /// How many segments there are.
    pub fn segment_count(&self) -> usize {
        self.segments.len()
    }

    /// The segment in leaf slot `slot`.
    pub fn segment(&self, slot: u32) -> &StrandSegment {
        &self.segments[slot as usize]
    }

    /// The strand's own colour, where the asset has colours.
    pub fn color(&self, strand: u32) -> Option<Vec3> {
        self.colors
            .as_ref()
            .and_then(|c| c.get(strand as usize).copied())
    }

    /// The bounds of every segment, or `None` for no strands.
    pub fn bounds(&self) -> Option<Aabb> {
        self.bvh.bounds().map(|(min, max)| Aabb { min, max })
    }

    /// The nearest segment that the ray `o + t·d` enters on `(0, t_max)`: its slot and hit.
    pub fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<(u32, CurveHit)> {
        let inv_d = d.recip();
        let mut best = None;
        let mut t_max = t_max;
        self.bvh
            .traverse(o, inv_d, &mut t_max, |first, count, t_max| {
                for slot in first..first + count {
                    if let Some(h) = intersect_segment(o, d, &self.segments[slot], *t_max) {
                        *t_max = h.t;
                        best = Some((slot as u32, h));
                    }
                }
                false
            });
        best
    }

    /// Whether the ray enters any segment on `(0, t_max)`.
    pub fn occluded(&self, o: Vec3, d: Vec3, t_max: f32) -> bool {
        let inv_d = d.recip();
        let mut hit = false;
        let mut t_max = t_max;
        self.bvh
            .traverse(o, inv_d, &mut t_max, |first, count, t_max| {
                hit = (first..first + count)
                    .any(|slot| intersect_segment(o, d, &self.segments[slot], *t_max).is_some());
                hit
            });
        hit
    }
}

/// A segment's bounds: both end spheres'.
fn segment_bounds(s: &StrandSegment) -> PrimBounds {
    let lo = (s.p0 - Vec3::splat(s.r0)).min(s.p1 - Vec3::splat(s.r1));
    let hi = (s.p0 + Vec3::splat(s.r0)).max(s.p1 + Vec3::splat(s.r1));
    // Widen by a little more than f32 rounding of the corners.
    let pad = (lo.abs().max(hi.abs())) * 1e-6;
    PrimBounds {
        min: lo - pad,
        max: hi + pad,
    }
}

/// Where `o + t·d` (any length of `d`) enters the round cone of `s` on `(0, t_max)`. A ray
/// that starts inside it does not hit it.
pub fn intersect_segment(o: Vec3, d: Vec3, s: &StrandSegment, t_max: f32) -> Option<CurveHit> {
    let len = f64::from(d.length());
    if len <= 0.0 || !len.is_finite() {
        return None;
    }
    let rd = d.as_dvec3() / len;
    let (pa, pb) = (s.p0.as_dvec3(), s.p1.as_dvec3());
    let (ra, rb) = (f64::from(s.r0), f64::from(s.r1));
    // Solve about the segment: move the origin along the ray to near it (never past where
    // the ray could first touch it), so the quadratic's terms stay small.
    let ro_full = o.as_dvec3();
    let reach = (pb - pa).length() + ra.max(rb);
    let skip = ((pa - ro_full).dot(rd) - 2.0 * reach).max(0.0);
    let ro = ro_full + rd * skip;
    let t = entry(ro, rd, pa, pb, ra, rb)? + skip;
    let t = (t / len) as f32;
    if !(t > 0.0 && t < t_max) {
        return None;
    }
    let p = ro_full + rd * (t as f64 * len);
    let ba = pb - pa;
    let v = ((p - pa).dot(ba) / ba.length_squared().max(1e-300)).clamp(0.0, 1.0) as f32;
    Some(CurveHit { t, v })
}

/// The entry distance of a unit ray into the rounded cone `pa, pb, ra, rb` (Quilez), or
/// `None` where it misses or starts inside.
fn entry(ro: DVec3, rd: DVec3, pa: DVec3, pb: DVec3, ra: f64, rb: f64) -> Option<f64> {
    let ba = pb - pa;
    let oa = ro - pa;
    let ob = ro - pb;
    let rr = ra - rb;
    let m0 = ba.dot(ba);
    let m1 = ba.dot(oa);
    let m2 = ba.dot(rd);
    let m3 = rd.dot(oa);
    let m5 = oa.dot(oa);
    let m6 = ob.dot(rd);
    let m7 = ob.dot(ob);
    let sphere = |b: f64, c: f64| {
        // A unit ray into a sphere: t² + 2bt + c = 0, the entry root.
        let h = b * b - c;
        (h >= 0.0 && c > 0.0).then(|| -b - h.sqrt())
    };
    let caps = |best: Option<f64>| {
        let a = sphere(m3, m5 - ra * ra);
        let b = sphere(m6, m7 - rb * rb);
        [best, a, b]
            .into_iter()
            .flatten()
            .filter(|t| *t >= 0.0)
            .reduce(f64::min)
    };
    let d2 = m0 - rr * rr;
    if d2 <= 0.0 {
        // One sphere holds the other: the segment is the larger sphere.
        let (b, c) = if ra >= rb {
            (m3, m5 - ra * ra)
        } else {
            (m6, m7 - rb * rb)
        };
        return sphere(b, c).filter(|t| *t >= 0.0);
    }
    // Starting inside the solid: no entry.
    if inside(ro, pa, pb, ra, rb) {
        return None;
    }
    let k2 = d2 - m2 * m2;
    let k1 = d2 * m3 - m1 * m2 + m2 * rr * ra;
    let k0 = d2 * m5 - m1 * m1 + m1 * rr * ra * 2.0 - m0 * ra * ra;
    let h = k1 * k1 - k0 * k2;
    if h < 0.0 || k2.abs() <= 1e-300 {
        return caps(None);
    }
    // The solid is the union of the two spheres and the cone's side between its tangent
    // circles: the entry is the first crossing of any of them. Both roots of the cone are
    // tried, as the nearer may lie on its other nappe (past a tapering tip).
    let body = [-h.sqrt(), h.sqrt()]
        .map(|s| (s - k1) / k2)
        .into_iter()
        .filter(|&t| {
            let y = m1 - ra * rr + t * m2;
            t >= 0.0 && y > 0.0 && y < d2
        })
        .reduce(f64::min);
    caps(body)
}

/// Whether `p` is inside the rounded cone (its distance to the solid is negative).
fn inside(p: DVec3, pa: DVec3, pb: DVec3, ra: f64, rb: f64) -> bool {
    // Quilez's signed distance of the rounded cone.
    let ba = pb - pa;
    let l2 = ba.dot(ba);
    let rr = ra - rb;
    let a2 = l2 - rr * rr;
    let il2 = 1.0 / l2;
    let pa_ = p - pa;
    let y = pa_.dot(ba);
    let z = y - l2;
    let x2 = (pa_ * l2 - ba * y).length_squared();
    let y2 = y * y * l2;
    let z2 = z * z * l2;
    let k = rr.signum() * rr * rr * x2;
    let dist = if z.signum() * a2 * z2 > k {
        (x2 + z2).sqrt() * il2 - rb
    } else if y.signum() * a2 * y2 < k {
        (x2 + y2).sqrt() * il2 - ra
    } else {
        ((x2 * a2 * il2).sqrt() + y * rr) * il2 - ra
    };
    dist < 0.0
}

/// The point on segment `s`'s axis at `v`, and the radius there.
pub fn axis_at(s: &StrandSegment, v: f32) -> (Vec3, f32) {
    (s.p0.lerp(s.p1, v), s.r0 + (s.r1 - s.r0) * v)
}

/// Where a ray leaving a fibre towards unit `w` starts: on the tube's surface on the side `w`
/// points to (at the axis point `axis`, radius `r`), just outside it, so it leaves the fibre
/// whichever way it goes. `t` is the fibre's unit tangent.
pub fn exit_point(axis: Vec3, r: f32, t: Vec3, w: Vec3, fallback: Vec3) -> Vec3 {
    let across = (w - t * t.dot(w)).normalize_or(fallback);
    let p = axis + across * (r * 1.0001);
    // Beyond the rounding of the point's own coordinates.
    p + across * (p.abs().max_element() * 4.0 * f32::EPSILON)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seg(p0: Vec3, p1: Vec3, r0: f32, r1: f32) -> StrandSegment {
        StrandSegment {
            p0,
            p1,
            r0,
            r1,
            strand: 0,
        }
    }

    #[test]
    fn a_ray_at_a_cylinder_enters_at_its_surface() {
        let s = seg(Vec3::ZERO, Vec3::X, 0.1, 0.1);
        let h = intersect_segment(Vec3::new(0.5, 0.0, 5.0), Vec3::NEG_Z, &s, f32::INFINITY)
            .expect("a hit");
        assert!((h.t - 4.9).abs() < 1e-5, "{}", h.t);
        assert!((h.v - 0.5).abs() < 1e-6);
        // Scaled directions give the same point.
        let h2 = intersect_segment(
            Vec3::new(0.5, 0.0, 5.0),
            Vec3::NEG_Z * 2.0,
            &s,
            f32::INFINITY,
        )
        .unwrap();
        assert!((h2.t * 2.0 - h.t).abs() < 1e-5);
        // The caps: along the axis, the sphere at p0.
        let h = intersect_segment(Vec3::new(-3.0, 0.0, 0.0), Vec3::X, &s, f32::INFINITY).unwrap();
        assert!((h.t - 2.9).abs() < 1e-5 && h.v == 0.0);
        // Missing it, and starting inside it.
        assert!(
            intersect_segment(Vec3::new(0.5, 0.2, 5.0), Vec3::NEG_Z, &s, f32::INFINITY).is_none()
        );
        assert!(
            intersect_segment(Vec3::new(0.5, 0.0, 0.0), Vec3::NEG_Z, &s, f32::INFINITY).is_none()
        );
        assert!(intersect_segment(Vec3::new(0.5, 0.0, 5.0), Vec3::NEG_Z, &s, 4.0).is_none());
    }

    #[test]
    fn a_cone_is_as_wide_as_its_radii_say() {
        let s = seg(Vec3::ZERO, Vec3::new(0.0, 1.0, 0.0), 0.2, 0.05);
        for (y, r) in [(0.25f32, 0.1625f32), (0.5, 0.125), (0.75, 0.0875)] {
            // Just inside and just outside the tube's silhouette (the tangent cone is
            // a touch wider than the linear radius; within 1 %).
            let hit = |x: f32| {
                intersect_segment(Vec3::new(x, y, 3.0), Vec3::NEG_Z, &s, f32::INFINITY).is_some()
            };
            assert!(hit(r * 0.99), "y {y}");
            assert!(!hit(r * 1.02), "y {y}");
        }
    }

    #[test]
    fn a_tip_of_radius_zero_is_hit_from_beyond_it() {
        // The cone's other nappe starts at the tip: a ray from past the tip, nearly along the
        // axis, must still find the side of the cone.
        let s = seg(Vec3::ZERO, Vec3::X, 0.1, 0.0);
        let o = Vec3::new(3.0, 0.05, 0.0);
        let d = (Vec3::new(0.2, 0.0, 0.0) - o).normalize();
        let h = intersect_segment(o, d, &s, f32::INFINITY).expect("a hit on the side");
        let p = o + d * h.t;
        let (axis, r) = axis_at(&s, h.v);
        assert!((p.distance(axis) - r).abs() < 0.01 * 0.1, "{p} {axis} {r}");
    }

    /// The distance from `p` to the polyline's axis, and the radius there.
    fn nearest_on(line: &[Vec3], radii: &[f32], p: Vec3) -> (f32, f32) {
        let mut best = (f32::INFINITY, 0.0);
        for k in 0..line.len() - 1 {
            let (a, b) = (line[k], line[k + 1]);
            let v = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
            let d = p.distance(a.lerp(b, v));
            if d < best.0 {
                best = (d, radii[k] + (radii[k + 1] - radii[k]) * v);
            }
        }
        best
    }

    #[test]
    fn no_ray_slips_between_the_segments_of_a_strand() {
        // A sharply bent strand; rays aimed at points near its joints from every direction.
        let line = vec![
            Vec3::ZERO,
            Vec3::new(0.3, 0.1, 0.0),
            Vec3::new(0.35, 0.4, 0.1),
            Vec3::new(0.1, 0.5, 0.3),
            Vec3::new(0.1, 0.9, 0.3),
        ];
        let strands = Strands::new(vec![line.clone()], 0.02, 0.01).unwrap();
        let radii: Vec<f32> = {
            let s: Vec<_> = strands.segments().collect();
            let mut r: Vec<f32> = s.iter().map(|s| s.r0).collect();
            r.push(s.last().unwrap().r1);
            r
        };
        let g = HairGeometry::new(&strands);
        let mut state = 1u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        let (mut aimed, mut missed) = (0, 0);
        for k in 1..line.len() - 1 {
            for _ in 0..4000 {
                let dir = Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5).normalize();
                // A target within the tube near joint k.
                let off = Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * 0.04;
                let target = line[k] + off;
                let (d, r) = nearest_on(&line, &radii, target);
                if d > 0.98 * r {
                    continue;
                }
                aimed += 1;
                let o = target - dir * 5.0;
                match g.intersect(o, dir, f32::INFINITY) {
                    Some((_, h)) => assert!(h.t <= 5.0 + 1e-4, "the hit is past the target"),
                    None => missed += 1,
                }
            }
        }
        assert!(aimed > 3000, "{aimed}");
        assert_eq!(missed, 0, "{missed} of {aimed} rays slipped through");
    }

    #[test]
    fn rays_leaving_a_fibre_do_not_hit_it_again() {
        let strands = Strands::new(
            vec![vec![Vec3::ZERO, Vec3::X, Vec3::new(2.0, 0.5, 0.0)]],
            0.05,
            0.05,
        )
        .unwrap();
        let g = HairGeometry::new(&strands);
        let t = Vec3::X;
        for w in [
            Vec3::Y,
            Vec3::NEG_Y,
            Vec3::new(0.3, -0.5, 0.8).normalize(),
            Vec3::Z,
        ] {
            let o = exit_point(Vec3::new(0.5, 0.0, 0.0), 0.05, t, w, Vec3::Z);
            assert!(g.intersect(o, w, f32::INFINITY).is_none(), "{w}");
        }
    }
}
