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

/// Where the path tracer's numbers come from, one dimension (or pair) after another: each
/// path asks for them in the same order (pixel position, then at each vertex the emitter, a
/// point on it, the BSDF's part and direction, and Russian roulette), so that a dimension
/// means the same thing in every sample of a pixel.
pub trait Sampler {
    /// The next number, uniform in `[0, 1)`.
    fn next_1d(&mut self) -> f32;
    /// The next pair, uniform in `[0, 1)²`.
    fn next_2d(&mut self) -> [f32; 2];
}

/// Independent random numbers: every dimension of every sample drawn afresh.
impl Sampler for Rng {
    #[inline]
    fn next_1d(&mut self) -> f32 {
        self.f32()
    }

    #[inline]
    fn next_2d(&mut self) -> [f32; 2] {
        let x = self.f32();
        [x, self.f32()]
    }
}

/// Which [`Sampler`] the path tracer draws from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Sampling {
    /// [`Rng`]: independent numbers.
    Independent,
    /// [`Sobol`]: stratified, low-discrepancy points (the default: less noise for the same
    /// number of samples).
    #[default]
    Sobol,
}

impl Sampling {
    /// Every choice, for command-line parsers.
    pub const ALL: [Sampling; 2] = [Sampling::Independent, Sampling::Sobol];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Sampling::Independent => "independent",
            Sampling::Sobol => "sobol",
        }
    }
}

/// Owen-scrambled, shuffled Sobol points (Burley, "Practical hash-based Owen scrambling",
/// JCGT 2020), padded two dimensions at a time.
///
/// Each [`next_2d`](Sampler::next_2d) is a point of the first two Sobol dimensions, a
/// (0, 2)-sequence: the first 2ᵐ samples of a pixel, and every aligned block of 2ᵐ, put
/// exactly one point in each of the 2ᵐ cells of every grid of 2ᵏ × 2ᵐ⁻ᵏ cells. Each pair of
/// dimensions has its own seed, from the pixel, the render's seed and the dimension, which
/// both scrambles the points' digits (Owen: nested uniform scrambling, by Vegdahl's
/// Laine–Karras hash) and shuffles which sample gets which point; so pairs are decorrelated
/// from one another and pixels from their neighbours, and each point is uniform on its own
/// (the estimate stays unbiased). [`next_1d`](Sampler::next_1d) is the first coordinate alone
/// (stratified in 2ᵐ intervals). Any number of dimensions, and of samples, may be drawn.
///
/// ```
/// use radiant_trace::sampling::{Sampler, Sobol};
/// // The first four samples of a pixel: one in each quarter of the unit square's side.
/// let mut xs: Vec<u32> = (0..4).map(|i| (Sobol::new(7, 42, i).next_2d()[0] * 4.0) as u32).collect();
/// xs.sort();
/// assert_eq!(xs, [0, 1, 2, 3]);
/// ```
#[derive(Clone, Debug)]
pub struct Sobol {
    /// The pixel's seed, from the render's seed and the pixel.
    seed: u32,
    /// The sample's index within its pixel, bit-reversed (as the scrambling takes it).
    reversed_index: u32,
    /// The next dimension (pairs count as one).
    dim: u32,
}

impl Sobol {
    /// Sample `index` of pixel `pixel`, for the render seeded with `seed`.
    pub fn new(seed: u64, pixel: u64, index: u32) -> Self {
        let h = mix64(seed ^ mix64(pixel.wrapping_add(0x9e37_79b9_7f4a_7c15)));
        Self {
            seed: (h ^ (h >> 32)) as u32,
            reversed_index: index.reverse_bits(),
            dim: 0,
        }
    }

    /// The next dimension's seed, and which Sobol point this sample takes in it: the index
    /// shuffled by nested uniform scrambling (within every aligned block of 2ᵐ indices, so the
    /// first 2ᵐ samples still take a whole block, a net).
    #[inline]
    fn next_dim(&mut self) -> (u32, u32) {
        let s = mix32(self.seed.wrapping_add(self.dim.wrapping_mul(0x9e37_79b9)));
        self.dim += 1;
        (s, laine_karras(self.reversed_index, s).reverse_bits())
    }
}

impl Sampler for Sobol {
    #[inline]
    fn next_1d(&mut self) -> f32 {
        let (s, i) = self.next_dim();
        unit(first_scrambled(i, s))
    }

    #[inline]
    fn next_2d(&mut self) -> [f32; 2] {
        let (s, i) = self.next_dim();
        [
            unit(first_scrambled(i, s)),
            unit(laine_karras(second_reversed(i), mix32(s ^ 0x68e3_1da4)).reverse_bits()),
        ]
    }
}

/// The first Sobol dimension of point `i` (the van der Corput sequence: `i`'s bits
/// reversed, as a binary fraction), Owen-scrambled by a seed drawn from `s`.
#[inline]
fn first_scrambled(i: u32, s: u32) -> u32 {
    // Scrambling takes the fraction's bits reversed, which are `i`'s own.
    laine_karras(i, mix32(s ^ 0x5bd1_e995)).reverse_bits()
}

/// The second Sobol dimension's direction numbers (those of the polynomial x + 1: vₖ =
/// vₖ₋₁ ⊕ vₖ₋₁/2 from v₀ = ½, as 32-bit binary fractions), bit-reversed, summed (xor) over
/// each possible byte of an index at each of its four byte positions.
const SECOND_REVERSED: [[u32; 256]; 4] = {
    let mut v = [0u32; 32];
    let mut k = 0;
    let mut d = 1u32 << 31;
    while k < 32 {
        v[k] = d.reverse_bits();
        d ^= d >> 1;
        k += 1;
    }
    let mut table = [[0u32; 256]; 4];
    let mut byte = 0;
    while byte < 4 {
        let mut b = 0;
        while b < 256 {
            let mut x = 0;
            let mut bit = 0;
            while bit < 8 {
                if b >> bit & 1 == 1 {
                    x ^= v[8 * byte + bit];
                }
                bit += 1;
            }
            table[byte][b] = x;
            b += 1;
        }
        byte += 1;
    }
    table
};

/// The second Sobol dimension of point `i`, with its bits reversed: the sum of the direction
/// numbers of `i`'s set bits, a byte at a time.
#[inline]
fn second_reversed(i: u32) -> u32 {
    let b = i.to_le_bytes();
    SECOND_REVERSED[0][b[0] as usize]
        ^ SECOND_REVERSED[1][b[1] as usize]
        ^ SECOND_REVERSED[2][b[2] as usize]
        ^ SECOND_REVERSED[3][b[3] as usize]
}

/// Vegdahl's improved Laine–Karras permutation: each bit of `x` is flipped or not by a hash
/// of `seed` and the bits below it (multiplication and addition carry only upwards). Applied
/// to a binary fraction's reversed bits, and reversed back, it is nested uniform (Owen)
/// scrambling: points in one elementary interval stay together, so nets stay nets.
#[inline]
fn laine_karras(mut x: u32, seed: u32) -> u32 {
    x ^= x.wrapping_mul(0x3d20_adea);
    x = x.wrapping_add(seed);
    x = x.wrapping_mul((seed >> 16) | 1);
    x ^= x.wrapping_mul(0x0552_6c56);
    x ^ x.wrapping_mul(0x53a2_2864)
}

/// A 32-bit fraction's top 24 bits as an `f32` in `[0, 1)`.
#[inline]
fn unit(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Wellons' `lowbias32` integer hash.
#[inline]
fn mix32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

/// SplitMix64's finaliser.
#[inline]
fn mix64(mut x: u64) -> u64 {
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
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

    /// Whether `points` (2ᵐ of them) put exactly one point in each cell of every grid of
    /// 2ᵏ × 2ᵐ⁻ᵏ cells: a (0, m, 2)-net.
    fn is_net(points: &[[f32; 2]]) -> bool {
        let m = points.len().trailing_zeros();
        assert_eq!(points.len(), 1 << m);
        (0..=m).all(|k| {
            let mut seen = vec![false; points.len()];
            points.iter().all(|p| {
                let (cx, cy) = (
                    (p[0] * (1u32 << k) as f32) as usize,
                    (p[1] * (1u32 << (m - k)) as f32) as usize,
                );
                !std::mem::replace(&mut seen[(cy << k) + cx], true)
            })
        })
    }

    /// The points of dimension `dim` (pairs counting as one) of samples `samples` of a pixel.
    fn points(seed: u64, pixel: u64, dim: u32, samples: std::ops::Range<u32>) -> Vec<[f32; 2]> {
        samples
            .map(|i| {
                let mut s = Sobol::new(seed, pixel, i);
                for _ in 0..dim {
                    s.next_1d();
                }
                s.next_2d()
            })
            .collect()
    }

    #[test]
    fn sobol_pairs_are_nets_in_every_prefix_and_block() {
        for (seed, pixel, dim) in [(0, 0, 0), (1, 5, 1), (9, 4095, 7), (3, 1 << 40, 30)] {
            for m in 0..=10 {
                let n = 1u32 << m;
                assert!(
                    is_net(&points(seed, pixel, dim, 0..n)),
                    "{seed} {pixel} {dim}: first 2^{m}"
                );
                // The second aligned block of 2^m samples is a net too.
                assert!(
                    is_net(&points(seed, pixel, dim, n..2 * n)),
                    "{seed} {pixel} {dim}: block"
                );
            }
            // One-dimensional draws: one point in each of the 256 strata.
            let mut strata: Vec<u32> = (0..256)
                .map(|i| {
                    let mut s = Sobol::new(seed, pixel, i);
                    for _ in 0..dim {
                        s.next_2d();
                    }
                    (s.next_1d() * 256.0) as u32
                })
                .collect();
            strata.sort();
            assert_eq!(strata, (0..256).collect::<Vec<_>>());
        }
        // Independent numbers are not a net: the test can fail.
        let mut r = Rng::new(1, 2);
        let random: Vec<[f32; 2]> = (0..256).map(|_| r.next_2d()).collect();
        assert!(!is_net(&random));
    }

    #[test]
    fn the_second_sobol_dimension_is_the_pascal_matrix_mod_2() {
        // Point i's second coordinate is the xor of vₖ over i's set bits k, the vₖ the
        // columns of Pascal's triangle mod 2 (½, ¾, ⅝, …): its first points, in index order
        // (not Gray-code order), are 0, ½, ¾, ¼, ⅝, ⅛, ⅜, ⅞.
        let want = [0.0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875];
        for (i, w) in want.iter().enumerate() {
            let x = second_reversed(i as u32).reverse_bits();
            assert_eq!(x as f64 / 4_294_967_296.0, *w, "point {i}");
        }
        for i in [255u32, 256, 65_535, 1 << 20, u32::MAX, 0x8000_0001] {
            let mut direct = 0u32;
            let mut v = 1u32 << 31;
            for k in 0..32 {
                if i >> k & 1 == 1 {
                    direct ^= v;
                }
                v ^= v >> 1;
            }
            assert_eq!(second_reversed(i).reverse_bits(), direct, "point {i}");
        }
    }

    #[test]
    fn sobol_dimensions_and_pixels_are_decorrelated_and_unbiased() {
        // Pairs of dimensions, and neighbouring pixels, must not repeat each other's points:
        // the correlation of their coordinates over 4096 samples is near zero.
        let n = 4096;
        let corr = |a: &[[f32; 2]], b: &[[f32; 2]], i: usize, j: usize| {
            let mean =
                |v: &[[f32; 2]], k: usize| v.iter().map(|p| p[k] as f64).sum::<f64>() / n as f64;
            let (ma, mb) = (mean(a, i), mean(b, j));
            let cov: f64 = a
                .iter()
                .zip(b)
                .map(|(p, q)| (p[i] as f64 - ma) * (q[j] as f64 - mb))
                .sum();
            let var = |v: &[[f32; 2]], k: usize, m: f64| {
                v.iter().map(|p| (p[k] as f64 - m).powi(2)).sum::<f64>()
            };
            cov / (var(a, i, ma) * var(b, j, mb)).sqrt()
        };
        let d0 = points(5, 100, 0, 0..n);
        let d1 = points(5, 100, 1, 0..n);
        let p1 = points(5, 101, 0, 0..n);
        for i in 0..2 {
            for j in 0..2 {
                assert!(
                    corr(&d0, &d1, i, j).abs() < 0.06,
                    "dims: {}",
                    corr(&d0, &d1, i, j)
                );
                assert!(
                    corr(&d0, &p1, i, j).abs() < 0.06,
                    "pixels: {}",
                    corr(&d0, &p1, i, j)
                );
            }
        }
        // Unbiased and better than random: the mean over pixels of 16-sample estimates of
        // ∫∫ x·y = 1/4 and of a disc's area π/4, and their spread.
        let estimate = |pixel: u64, f: &dyn Fn([f32; 2]) -> f64| {
            (0..16)
                .map(|i| f(Sobol::new(11, pixel, i).next_2d()))
                .sum::<f64>()
                / 16.0
        };
        let xy = |p: [f32; 2]| p[0] as f64 * p[1] as f64;
        let disc = |p: [f32; 2]| ((p[0] * p[0] + p[1] * p[1]) < 1.0) as u8 as f64;
        for (f, want, var_random) in [
            (&xy as &dyn Fn([f32; 2]) -> f64, 0.25, 7.0 / 144.0 / 16.0),
            (&disc, std::f64::consts::FRAC_PI_4, 0.1686 / 16.0),
        ] {
            let e: Vec<f64> = (0..20_000).map(|p| estimate(p, f)).collect();
            let mean = e.iter().sum::<f64>() / e.len() as f64;
            let var = e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / e.len() as f64;
            assert!(
                (mean - want).abs() < 4.0 * (var / e.len() as f64).sqrt() + 1e-6,
                "{mean} vs {want}"
            );
            assert!(
                var < 0.5 * var_random,
                "variance {var} against random's {var_random}"
            );
        }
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
