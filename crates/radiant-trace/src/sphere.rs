//! Analytic spheres.

use glam::{DVec3, Vec3};

use crate::ray::{ErrPoint, gamma};

pub use radiant_scene::AnalyticSphere;

/// The nearest intersection in `(0, t_max)` of the ray `o + t·d` with the sphere of `radius`
/// around the origin, computed in f64 with the numerically stable form of the quadratic.
pub fn intersect_sphere(o: Vec3, d: Vec3, radius: f32, t_max: f32) -> Option<f32> {
    let (o, d, r) = (o.as_dvec3(), d.as_dvec3(), radius as f64);
    let a = d.length_squared();
    if a == 0.0 || !a.is_finite() {
        return None;
    }
    // Hearn–Baker: project the origin onto the ray first, so a distant origin loses no digits.
    let b = o.dot(d) / a;
    let closest: DVec3 = o - d * b;
    let disc = r * r - closest.length_squared();
    if disc < 0.0 {
        return None;
    }
    let root = (disc / a).sqrt();
    let (t0, t1) = (-b - root, -b + root);
    let t = if t0 > 0.0 { t0 } else { t1 };
    (t > 0.0 && t < t_max as f64).then_some(t as f32)
}

/// The hit point reprojected onto the sphere, with pbrt-v4's error bound `γ₅ |p|`.
pub fn sphere_point(o: Vec3, d: Vec3, t: f32, radius: f32) -> ErrPoint {
    let p = (o.as_dvec3() + d.as_dvec3() * t as f64).as_vec3();
    let len = p.length();
    let p = if len > 0.0 {
        p * (radius / len)
    } else {
        Vec3::new(0.0, radius, 0.0)
    };
    ErrPoint {
        p,
        err: p.abs() * gamma(5),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_from_outside_and_inside() {
        let t =
            intersect_sphere(Vec3::new(0.0, 0.0, 5.0), Vec3::NEG_Z, 1.0, f32::INFINITY).unwrap();
        assert!((t - 4.0).abs() < 1e-6);
        let t = intersect_sphere(Vec3::ZERO, Vec3::X * 2.0, 1.0, f32::INFINITY).unwrap();
        assert!(
            (t - 0.5).abs() < 1e-6,
            "t is in units of the unnormalised direction"
        );
        assert!(
            intersect_sphere(Vec3::new(0.0, 2.0, 5.0), Vec3::NEG_Z, 1.0, f32::INFINITY).is_none()
        );
        assert!(intersect_sphere(Vec3::new(0.0, 0.0, 5.0), Vec3::NEG_Z, 1.0, 3.0).is_none());
    }
}
