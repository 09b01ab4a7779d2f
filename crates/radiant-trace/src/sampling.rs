//! Random numbers and the sampling routines of the path tracer.

use std::f32::consts::PI;

use glam::Vec3;

/// PCG32 (O'Neill): small, fast, and deterministic for a given seed and stream.
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
    inc: u64,
}

impl Rng {
    /// A generator for `stream` of `seed`. Distinct streams are independent sequences, so each
    /// pixel and sample can have its own, whatever thread renders it.
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut r = Self {
            state: 0,
            inc: (stream << 1) | 1,
        };
        r.next_u32();
        r.state = r.state.wrapping_add(seed ^ 0x853c_49e6_748f_ea9b);
        r.next_u32();
        r
    }

    /// The next 32 random bits.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in `[0, 1)`.
    #[inline]
    pub fn f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }
}

// The direction samplers live with the BSDFs that use them, in radiant-shading.
pub use radiant_shading::sampling::{
    around, basis, cosine_hemisphere, power_cosine, power_cosine_pdf,
};

/// A uniform point on triangle `p` (barycentrics by the square-root mapping).
#[inline]
pub fn triangle_point(p: &[Vec3; 3], u1: f32, u2: f32) -> (Vec3, [f32; 3]) {
    let s = u1.sqrt();
    let b0 = 1.0 - s;
    let b1 = u2 * s;
    let b2 = 1.0 - b0 - b1;
    (p[0] * b0 + p[1] * b1 + p[2] * b2, [b0, b1, b2])
}

/// The power heuristic with β = 2 (Veach).
#[inline]
pub fn power_heuristic(f: f32, g: f32) -> f32 {
    let (f2, g2) = (f * f, g * g);
    if f2 + g2 == 0.0 { 0.0 } else { f2 / (f2 + g2) }
}

/// `1/π`.
pub const INV_PI: f32 = 1.0 / PI;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_deterministic_and_distinct() {
        let a: Vec<u32> = (0..4)
            .map({
                let mut r = Rng::new(7, 1);
                move |_| r.next_u32()
            })
            .collect();
        let b: Vec<u32> = (0..4)
            .map({
                let mut r = Rng::new(7, 1);
                move |_| r.next_u32()
            })
            .collect();
        let c: Vec<u32> = (0..4)
            .map({
                let mut r = Rng::new(7, 2);
                move |_| r.next_u32()
            })
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
        let mut r = Rng::new(1, 1);
        let mean: f32 = (0..100_000).map(|_| r.f32()).sum::<f32>() / 100_000.0;
        assert!((mean - 0.5).abs() < 0.01, "{mean}");
    }

    #[test]
    fn basis_is_orthonormal() {
        for n in [
            Vec3::Z,
            Vec3::NEG_Z,
            Vec3::X,
            Vec3::new(0.3, -0.5, 0.8).normalize(),
        ] {
            let (t, b) = basis(n);
            assert!(t.dot(b).abs() < 1e-6 && t.dot(n).abs() < 1e-6 && b.dot(n).abs() < 1e-6);
            assert!((t.length() - 1.0).abs() < 1e-6 && (b.length() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn power_cosine_has_the_right_mean_cosine() {
        // Under the density (e+1)/(2π) cos^e, E[cos α] = (e+1)/(e+2).
        let mut r = Rng::new(3, 9);
        for e in [0.0f32, 1.0, 20.0, 500.0] {
            let n = 200_000;
            let mean: f64 = (0..n)
                .map(|_| power_cosine(Vec3::Z, e, r.f32(), r.f32()).z as f64)
                .sum::<f64>()
                / n as f64;
            let want = (e as f64 + 1.0) / (e as f64 + 2.0);
            assert!(
                (mean - want).abs() < 2e-3,
                "e = {e}: mean cos {mean}, expected {want}"
            );
        }
    }
}
