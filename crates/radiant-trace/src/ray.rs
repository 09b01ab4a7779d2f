//! Rays, floating-point error bounds, and robust spawning of secondary rays.
//!
//! The offsetting follows pbrt-v4 (Pharr, Jakob and Humphreys, *Physically Based Rendering*,
//! 4th edition, section 6.8): every intersection point carries a conservative bound on its
//! rounding error, and a secondary ray starts just outside that error box, on the side it
//! leaves towards, rounded away from the surface. Rays therefore never re-hit the surface they
//! leave, at any scale or distance from the origin, without a scene-dependent epsilon.

use glam::Vec3;

/// A ray `o + t·d`, `t ∈ (0, t_max)`. `d` need not be normalised; `t` is in units of `d`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Origin.
    pub o: Vec3,
    /// Direction.
    pub d: Vec3,
    /// Upper bound of the parameter.
    pub t_max: f32,
}

impl Ray {
    /// A ray with no upper bound.
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Self {
            o,
            d,
            t_max: f32::INFINITY,
        }
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}

/// A ray's footprint as a cone, for choosing texture mip levels (ray cones, Akenine-Möller
/// et al. 2019, *Texture Level of Detail Strategies for Real-Time Ray Tracing*): its width at
/// the origin and how fast it widens. A primary ray's cone covers one pixel; a reflected,
/// refracted or passed-through ray continues the cone from the hit (the surface's curvature is
/// not added, as for a plane).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RayCone {
    /// Width at the ray's origin, metres.
    pub width: f32,
    /// Growth of the width per metre along the ray (the cone's angle, in radians, for small
    /// angles).
    pub spread: f32,
}

impl RayCone {
    /// The width at `distance` metres along the ray.
    pub fn width_at(&self, distance: f32) -> f32 {
        (self.width + self.spread * distance).max(0.0)
    }

    /// The cone of a ray leaving a hit `distance` metres along this one.
    pub fn continued(&self, distance: f32) -> Self {
        Self {
            width: self.width_at(distance),
            spread: self.spread,
        }
    }
}

/// `n·ε/(1 − n·ε)`, with ε half the f32 machine epsilon: the bound on the relative error of n
/// chained roundings (pbrt's `gamma(n)`).
pub const fn gamma(n: i32) -> f32 {
    let e = f32::EPSILON * 0.5;
    (n as f32 * e) / (1.0 - n as f32 * e)
}

/// The next f32 above `v` (for finite `v`; +∞ stays +∞).
pub fn next_float_up(v: f32) -> f32 {
    if v.is_infinite() && v > 0.0 {
        return v;
    }
    let v = if v == -0.0 { 0.0 } else { v };
    let bits = v.to_bits();
    let bits = if v >= 0.0 { bits + 1 } else { bits - 1 };
    f32::from_bits(bits)
}

/// The next f32 below `v`.
pub fn next_float_down(v: f32) -> f32 {
    if v.is_infinite() && v < 0.0 {
        return v;
    }
    let v = if v == 0.0 { -0.0 } else { v };
    let bits = v.to_bits();
    let bits = if v > 0.0 { bits - 1 } else { bits + 1 };
    f32::from_bits(bits)
}

/// A point with a conservative bound on the absolute error of each coordinate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrPoint {
    /// The computed point.
    pub p: Vec3,
    /// Bound on `|computed − exact|` per coordinate.
    pub err: Vec3,
}

/// The origin for a ray leaving `p` (with error `p_err`) in direction `w`, on the side of the
/// surface with geometric normal `n` that `w` points to: outside the error box and rounded away
/// from the surface.
pub fn offset_ray_origin(p: Vec3, p_err: Vec3, n: Vec3, w: Vec3) -> Vec3 {
    let d = n.abs().dot(p_err);
    let mut offset = n * d;
    if w.dot(n) < 0.0 {
        offset = -offset;
    }
    let mut po = p + offset;
    for i in 0..3 {
        if offset[i] > 0.0 {
            po[i] = next_float_up(po[i]);
        } else if offset[i] < 0.0 {
            po[i] = next_float_down(po[i]);
        }
    }
    po
}

/// A ray leaving a surface point towards direction `w`.
pub fn spawn_ray(p: &ErrPoint, n: Vec3, w: Vec3) -> Ray {
    Ray::new(offset_ray_origin(p.p, p.err, n, w), w)
}

/// A ray from a surface point towards point `target` (a light), stopping just short of it:
/// `t_max = 1 − ShadowEpsilon` with `d = target − origin`, as pbrt's `SpawnRayTo`.
pub fn spawn_ray_to(p: &ErrPoint, n: Vec3, target: Vec3) -> Ray {
    let o = offset_ray_origin(p.p, p.err, n, target - p.p);
    Ray {
        o,
        d: target - o,
        t_max: 1.0 - 1e-4,
    }
}

/// A ray between two surface points, offset at both ends, for visibility between them (an area
/// light's sample point and a shading point).
pub fn spawn_ray_between(from: &ErrPoint, n_from: Vec3, to: &ErrPoint, n_to: Vec3) -> Ray {
    let o = offset_ray_origin(from.p, from.err, n_from, to.p - from.p);
    let t = offset_ray_origin(to.p, to.err, n_to, o - to.p);
    Ray {
        o,
        d: t - o,
        t_max: 1.0 - 1e-4,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_float_steps_by_one_ulp() {
        for v in [0.0f32, -0.0, 1.0, -1.0, 1e-30, -3.5e12, f32::MIN_POSITIVE] {
            let up = next_float_up(v);
            let down = next_float_down(v);
            assert!(up > v && down < v, "{v}: up {up}, down {down}");
            assert_eq!(next_float_down(up), if v == -0.0 { 0.0 } else { v });
        }
        assert_eq!(next_float_up(f32::INFINITY), f32::INFINITY);
    }

    #[test]
    fn offset_origin_leaves_the_error_box_on_the_right_side() {
        let p = Vec3::new(1e5, 2.0, -3.0);
        let err = Vec3::splat(1e-2);
        let n = Vec3::new(0.0, 1.0, 0.0);
        let up = offset_ray_origin(p, err, n, Vec3::new(0.3, 1.0, 0.0));
        let down = offset_ray_origin(p, err, n, Vec3::new(0.3, -1.0, 0.0));
        assert!(up.y > p.y + err.y, "{up}");
        assert!(down.y < p.y - err.y, "{down}");
    }
}
