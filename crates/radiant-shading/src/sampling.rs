//! Direction sampling for the BSDFs: an orthonormal basis around a normal, cosine-weighted
//! hemisphere directions and power-cosine (Phong) lobes, each with its density.

use std::f32::consts::TAU;

use glam::Vec3;

/// An orthonormal basis `(t, b, n)` around unit `n` (Duff et al. 2017).
#[inline]
pub fn basis(n: Vec3) -> (Vec3, Vec3) {
    let sign = 1f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        Vec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// A direction around unit `axis` with `cos θ = c` and azimuth `phi`.
#[inline]
pub fn around(axis: Vec3, c: f32, phi: f32) -> Vec3 {
    let (t, b) = basis(axis);
    let s = (1.0 - c * c).max(0.0).sqrt();
    (t * (s * phi.cos()) + b * (s * phi.sin()) + axis * c).normalize()
}

/// Cosine-weighted direction on the hemisphere around `n`; pdf `cos θ / π`.
#[inline]
pub fn cosine_hemisphere(n: Vec3, u1: f32, u2: f32) -> Vec3 {
    around(n, u1.sqrt(), TAU * u2)
}

/// A direction around `axis` with density `(e+1)/(2π) cos^e α` (a Phong lobe).
#[inline]
pub fn power_cosine(axis: Vec3, e: f32, u1: f32, u2: f32) -> Vec3 {
    around(axis, u1.powf(1.0 / (e + 1.0)), TAU * u2)
}

/// The density of [`power_cosine`] at a direction with `cos α = c`.
#[inline]
pub fn power_cosine_pdf(e: f32, c: f32) -> f32 {
    if c <= 0.0 {
        0.0
    } else {
        (e + 1.0) / TAU * c.powf(e)
    }
}
