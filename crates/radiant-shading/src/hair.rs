//! Hair shading: Kajiya and Kay's fibre model for the raster passes and Whitted
//! ([`KajiyaKay`], with its WGSL twin `rd_kajiya_kay`), and Chiang et al.'s physically based
//! hair BSDF for the path tracer ([`HairBsdf`], after pbrt-v4's `HairBxDF`).
//!
//! Both see a fibre as a thin cylinder of unit tangent `t`. Neither has a normal: a fibre
//! scatters into the whole sphere of directions.
//!
//! ## Kajiya-Kay and its normalisation
//!
//! For a light of irradiance `E` (on a surface facing it) from unit direction `l`, seen from
//! unit direction `v`, the radiance is
//!
//! `L = E · sin(t,l) · (kd / π² + ks · N(p) · max(0, cos ψ)^p)`, with
//! `cos ψ = sin(t,l) sin(t,v) − (t·l)(t·v)`.
//!
//! `cos ψ` is 1 on the cone of mirror directions around the fibre (Kajiya and Kay write it as
//! `cos(t,l) cos(t,e) + sin(t,l) sin(t,e)` with their eye vector `e` pointing from the eye, so
//! `t·e = −t·v`). The factor `sin(t,l)` is the width of the fibre the light sees.
//!
//! The constants make the model conserve energy for light at right angles to the fibre: of
//! the power a unit length of fibre intercepts, it re-emits `kd` by the diffuse term and `ks`
//! by the specular term, integrated over the sphere with the fibre's projected width
//! `sin(t,v)`. That fixes the diffuse constant at `1/π²` (∫ sin θ dω = π²) and the specular
//! one at `N(p) = 1 / (2π W(p+2))`, `W(n) = ∫₀^π sinⁿθ dθ` ([`kajiya_kay_normalization`]).
//! For light along other angles the specular cone is narrower than a great circle and
//! re-emits less than `ks`; the tests check both.
//!
//! ## Chiang et al. 2016
//!
//! [`HairBsdf`] is the model of "A Practical and Controllable Hair and Fur Model for
//! Production Path Tracing" (Chiang, Bitterli, Tappan, Burley), as pbrt-v4 implements it: a
//! longitudinal lobe `M_p` (d'Eon et al.'s, with Bessel I₀), an attenuation `A_p` (Fresnel
//! and absorption through the cylinder) and a trimmed-logistic azimuthal lobe `N_p` for the
//! R, TT and TRT paths, plus one term for all longer paths. Its colour parameter is turned
//! into an absorption coefficient by Chiang et al.'s fit. Directions are sampled exactly
//! from the lobes, so with no absorption the sample weight is 1. Its `f` is the scattering
//! function `S` with `L = ∫ S · L_i dω` (no cosine): with no absorption it integrates to 1
//! over the sphere (the white furnace, tested for roughness 0.1 to 0.9).

use std::f32::consts::{FRAC_1_PI, PI, TAU};

use glam::Vec3;
use radiant_scene::Fibre;

use crate::optics::fresnel_dielectric;

/// `W(n) = ∫₀^π sinⁿθ dθ = √π Γ((n+1)/2) / Γ(n/2 + 1)`, for `n ≥ 0`.
fn sine_power_integral(n: f64) -> f64 {
    std::f64::consts::PI.sqrt() * (ln_gamma((n + 1.0) / 2.0) - ln_gamma(n / 2.0 + 1.0)).exp()
}

/// ln Γ(x) for x ≥ 0.5 (Lanczos, g = 7, nine terms; about 15 digits).
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    let x = x - 1.0;
    let mut a = C[0];
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    let t = x + 7.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Kajiya-Kay's specular constant `N(p) = 1 / (2π W(p+2))`, which makes the specular term
/// re-emit `ks` of what a fibre intercepts from light at right angles to it. `N(0) = 1/π²`.
pub fn kajiya_kay_normalization(exponent: f32) -> f32 {
    let p = f64::from(exponent.max(0.0));
    (1.0 / (std::f64::consts::TAU * sine_power_integral(p + 2.0))) as f32
}

/// Kajiya and Kay's fibre model (see the [module](self) for the formula and its constants).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KajiyaKay {
    /// The diffuse colour `kd`.
    pub diffuse: Vec3,
    /// The specular colour `ks`.
    pub specular: Vec3,
    /// The specular exponent `p`.
    pub exponent: f32,
    /// `N(p)`, kept with the exponent so it is computed once.
    pub normalization: f32,
}

impl KajiyaKay {
    /// The model of `fibre` with diffuse colour `color` (the strand's own or the fibre's).
    pub fn new(fibre: &Fibre, color: Vec3) -> Self {
        let f = fibre.sanitized();
        Self {
            diffuse: color.max(Vec3::ZERO),
            specular: f.specular,
            exponent: f.exponent,
            normalization: kajiya_kay_normalization(f.exponent),
        }
    }

    /// The radiance towards unit `v` from a light of irradiance `e` (on a surface facing it)
    /// arriving from unit `l`, on a fibre of unit tangent `t`.
    pub fn reflected(&self, t: Vec3, l: Vec3, v: Vec3, e: Vec3) -> Vec3 {
        let (tl, tv) = (t.dot(l), t.dot(v));
        let sin_tl = (1.0 - tl * tl).max(0.0).sqrt();
        let sin_tv = (1.0 - tv * tv).max(0.0).sqrt();
        let cos_psi = (sin_tl * sin_tv - tl * tv).max(0.0);
        let spec = crate::safe_pow(cos_psi, self.exponent) * self.normalization;
        e * sin_tl * (self.diffuse * (FRAC_1_PI * FRAC_1_PI) + self.specular * spec)
    }
}

/// The paths [`HairBsdf`] models separately (R, TT, TRT); longer ones share one term.
const P_MAX: usize = 3;

/// `√(π/8)`.
const SQRT_PI_OVER_8: f32 = 0.626_657_07;

/// Chiang et al.'s hair BSDF at one hit (see the [module](self)), in the fibre's frame:
/// `x` along the tangent, `z` towards the viewer across the fibre, `y = z × x`;
/// [`HairFrame`] converts world directions.
#[derive(Clone, Copy, Debug)]
pub struct HairBsdf {
    h: f32,
    eta: f32,
    sigma_a: Vec3,
    v: [f32; P_MAX + 1],
    s: f32,
    sin_2k_alpha: [f32; 3],
    cos_2k_alpha: [f32; 3],
}

/// A direction sampled from a [`HairBsdf`]: `f` there, the direction and its density.
#[derive(Clone, Copy, Debug)]
pub struct HairSample {
    /// The scattering function at `wi`.
    pub f: Vec3,
    /// The sampled direction, in the fibre's frame.
    pub wi: Vec3,
    /// Its density (per solid angle).
    pub pdf: f32,
}

impl HairBsdf {
    /// The BSDF of `fibre` coloured `color`, hit at offset `h ∈ [−1, 1]` across its width.
    /// The colour becomes an absorption coefficient by Chiang et al.'s fit (their eq. 9).
    pub fn new(fibre: &Fibre, color: Vec3, h: f32) -> Self {
        let f = fibre.sanitized();
        Self::with_absorption(&f, absorption_from_color(color, f.azimuthal_roughness), h)
    }

    /// The BSDF with an explicit absorption coefficient `sigma_a` (per fibre diameter).
    pub fn with_absorption(fibre: &Fibre, sigma_a: Vec3, h: f32) -> Self {
        let f = fibre.sanitized();
        let bm = f.longitudinal_roughness;
        let bn = f.azimuthal_roughness;
        let v0 = {
            let x = 0.726 * bm + 0.812 * bm * bm + 3.7 * bm.powi(20);
            x * x
        };
        let s = SQRT_PI_OVER_8 * (0.265 * bn + 1.194 * bn * bn + 5.372 * bn.powi(22));
        let mut sin_2k_alpha = [f.scale_tilt.sin(), 0.0, 0.0];
        let mut cos_2k_alpha = [
            (1.0 - sin_2k_alpha[0] * sin_2k_alpha[0]).max(0.0).sqrt(),
            0.0,
            0.0,
        ];
        for i in 1..3 {
            sin_2k_alpha[i] = 2.0 * cos_2k_alpha[i - 1] * sin_2k_alpha[i - 1];
            cos_2k_alpha[i] = cos_2k_alpha[i - 1] * cos_2k_alpha[i - 1]
                - sin_2k_alpha[i - 1] * sin_2k_alpha[i - 1];
        }
        let sigma_a = if sigma_a.is_finite() {
            sigma_a.max(Vec3::ZERO)
        } else {
            Vec3::ZERO
        };
        Self {
            h: if h.is_finite() {
                h.clamp(-1.0, 1.0)
            } else {
                0.0
            },
            eta: f.ior,
            sigma_a,
            v: [v0, 0.25 * v0, 4.0 * v0, 4.0 * v0],
            s,
            sin_2k_alpha,
            cos_2k_alpha,
        }
    }

    /// `sin θ_o` and `cos θ_o` turned by the scales' tilt for path `p`.
    fn tilted(&self, p: usize, sin_o: f32, cos_o: f32) -> (f32, f32) {
        let (s, c) = match p {
            0 => (
                sin_o * self.cos_2k_alpha[1] - cos_o * self.sin_2k_alpha[1],
                cos_o * self.cos_2k_alpha[1] + sin_o * self.sin_2k_alpha[1],
            ),
            1 => (
                sin_o * self.cos_2k_alpha[0] + cos_o * self.sin_2k_alpha[0],
                cos_o * self.cos_2k_alpha[0] - sin_o * self.sin_2k_alpha[0],
            ),
            2 => (
                sin_o * self.cos_2k_alpha[2] + cos_o * self.sin_2k_alpha[2],
                cos_o * self.cos_2k_alpha[2] - sin_o * self.sin_2k_alpha[2],
            ),
            _ => (sin_o, cos_o),
        };
        (s, c.abs())
    }

    /// What the refracted ray sees: `(γ_t, the transmittance of one crossing)`.
    fn refracted(&self, sin_o: f32, cos_o: f32) -> (f32, Vec3) {
        let sin_t = sin_o / self.eta;
        let cos_t = safe_sqrt(1.0 - sin_t * sin_t);
        let etap = safe_sqrt(self.eta * self.eta - sin_o * sin_o) / cos_o.max(1e-7);
        let sin_gamma_t = (self.h / etap).clamp(-1.0, 1.0);
        let cos_gamma_t = safe_sqrt(1.0 - sin_gamma_t * sin_gamma_t);
        let transmittance = (-self.sigma_a * (2.0 * cos_gamma_t / cos_t.max(1e-7))).exp();
        (sin_gamma_t.asin(), transmittance)
    }

    /// `A_p` for each path.
    fn attenuation(&self, cos_o: f32, transmittance: Vec3) -> [Vec3; P_MAX + 1] {
        let cos_gamma_o = safe_sqrt(1.0 - self.h * self.h);
        let f = fresnel_dielectric(cos_o * cos_gamma_o, self.eta);
        let mut ap = [Vec3::ZERO; P_MAX + 1];
        ap[0] = Vec3::splat(f);
        ap[1] = (1.0 - f) * (1.0 - f) * transmittance;
        for p in 2..P_MAX {
            ap[p] = ap[p - 1] * transmittance * f;
        }
        let tf = transmittance * f;
        ap[P_MAX] = ap[P_MAX - 1] * tf / (Vec3::ONE - tf).max(Vec3::splat(1e-6));
        ap
    }

    /// The probability of sampling each path: its attenuation's mean over the channels.
    fn path_pdf(&self, cos_o: f32, transmittance: Vec3) -> [f32; P_MAX + 1] {
        let ap = self.attenuation(cos_o, transmittance);
        let sum: f32 = ap.iter().map(|a| a.element_sum() / 3.0).sum();
        if sum <= 0.0 {
            return [1.0, 0.0, 0.0, 0.0];
        }
        ap.map(|a| a.element_sum() / 3.0 / sum)
    }

    /// `Σ_p w_p M_p N_p` over R, TT and TRT, plus `w_3 M_3 / 2π` for the rest: the lobes at
    /// `wi` weighted by `weights(cos θ_o, transmittance)`, which is their attenuations for
    /// `f` and their probabilities for `pdf`.
    fn lobe_sum<T>(&self, wo: Vec3, wi: Vec3, weights: impl Fn(f32, Vec3) -> [T; P_MAX + 1]) -> T
    where
        T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
    {
        let (sin_o, cos_o, phi_o) = angles(wo);
        let (sin_i, cos_i, phi_i) = angles(wi);
        let gamma_o = self.h.asin();
        let (gamma_t, transmittance) = self.refracted(sin_o, cos_o);
        let w = weights(cos_o, transmittance);
        let phi = phi_i - phi_o;
        let mut sum = w[P_MAX] * (longitudinal(cos_i, cos_o, sin_i, sin_o, self.v[P_MAX]) / TAU);
        for (p, wp) in w.iter().enumerate().take(P_MAX) {
            let (sin_op, cos_op) = self.tilted(p, sin_o, cos_o);
            sum = sum
                + *wp
                    * (longitudinal(cos_i, cos_op, sin_i, sin_op, self.v[p])
                        * azimuthal(phi, p, self.s, gamma_o, gamma_t));
        }
        sum
    }

    /// The scattering function `S(wo, wi)`, both unit, in the fibre's frame.
    pub fn f(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        let sum = self.lobe_sum(wo, wi, |c, t| self.attenuation(c, t));
        if sum.is_finite() { sum } else { Vec3::ZERO }
    }

    /// The density [`sample_f`](Self::sample_f) gives `wi`.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let pdf = self.lobe_sum(wo, wi, |c, t| self.path_pdf(c, t));
        if pdf.is_finite() { pdf } else { 0.0 }
    }

    /// Samples `wi` for unit `wo`: `uc` picks the path (and is reused, rescaled, for the
    /// azimuth), `u` the longitudinal angle. `None` only for a degenerate sample.
    pub fn sample_f(&self, wo: Vec3, uc: f32, u: [f32; 2]) -> Option<HairSample> {
        let (sin_o, cos_o, phi_o) = angles(wo);
        let gamma_o = self.h.asin();
        let (gamma_t, transmittance) = self.refracted(sin_o, cos_o);
        let weights = self.path_pdf(cos_o, transmittance);
        let mut uc = uc.clamp(0.0, 1.0 - f32::EPSILON);
        let mut p = 0;
        while p < P_MAX && uc >= weights[p] {
            uc -= weights[p];
            p += 1;
        }
        uc = (uc / weights[p].max(1e-12)).min(1.0 - f32::EPSILON);
        let (sin_op, cos_op) = self.tilted(p, sin_o, cos_o);
        let v = self.v[p];
        let u0 = u[0].max(1e-5);
        let cos_theta = 1.0 + v * (u0 + (1.0 - u0) * (-2.0 / v).exp()).ln();
        let sin_theta = safe_sqrt(1.0 - cos_theta * cos_theta);
        let cos_phi = (TAU * u[1]).cos();
        let sin_i = (-cos_theta * sin_op + sin_theta * cos_phi * cos_op).clamp(-1.0, 1.0);
        let cos_i = safe_sqrt(1.0 - sin_i * sin_i);
        let dphi = if p < P_MAX {
            path_azimuth(p, gamma_o, gamma_t) + sample_trimmed_logistic(uc, self.s)
        } else {
            TAU * uc
        };
        let phi_i = phi_o + dphi;
        let wi = Vec3::new(sin_i, cos_i * phi_i.cos(), cos_i * phi_i.sin());
        let pdf = self.pdf(wo, wi);
        (pdf > 0.0 && wi.is_finite()).then(|| HairSample {
            f: self.f(wo, wi),
            wi,
            pdf,
        })
    }
}

/// Chiang et al.'s absorption coefficient for a fibre that looks `color` after multiple
/// scattering, at azimuthal roughness `beta_n`.
pub fn absorption_from_color(color: Vec3, beta_n: f32) -> Vec3 {
    let bn = beta_n;
    let d = 5.969 - 0.215 * bn + 2.532 * bn * bn - 10.73 * bn.powi(3)
        + 5.574 * bn.powi(4)
        + 0.245 * bn.powi(5);
    let c = if color.is_finite() { color } else { Vec3::ONE };
    c.clamp(Vec3::splat(1e-4), Vec3::ONE)
        .to_array()
        .map(|c| {
            let x = c.ln() / d;
            x * x
        })
        .into()
}

/// A fibre's frame at a hit: `x` the unit tangent, `z` the direction to the viewer with its
/// part along the tangent removed, `y = z × x`.
#[derive(Clone, Copy, Debug)]
pub struct HairFrame {
    /// Along the fibre.
    pub x: Vec3,
    /// Across the fibre, in the plane facing the viewer.
    pub y: Vec3,
    /// Towards the viewer, perpendicular to the fibre.
    pub z: Vec3,
}

impl HairFrame {
    /// The frame of a fibre with tangent `t` seen from unit direction `wo`.
    pub fn new(t: Vec3, wo: Vec3) -> Self {
        let x = t.normalize_or(Vec3::X);
        let z = (wo - x * x.dot(wo)).normalize_or(x.any_orthonormal_vector());
        Self {
            x,
            y: z.cross(x),
            z,
        }
    }

    /// World direction → the frame's coordinates.
    pub fn to_local(&self, w: Vec3) -> Vec3 {
        Vec3::new(w.dot(self.x), w.dot(self.y), w.dot(self.z))
    }

    /// The frame's coordinates → world direction.
    pub fn to_world(&self, w: Vec3) -> Vec3 {
        self.x * w.x + self.y * w.y + self.z * w.z
    }
}

fn safe_sqrt(x: f32) -> f32 {
    x.max(0.0).sqrt()
}

/// `(sin θ, cos θ, φ)` of a unit direction in the fibre's frame.
fn angles(w: Vec3) -> (f32, f32, f32) {
    let sin = w.x.clamp(-1.0, 1.0);
    (sin, safe_sqrt(1.0 - sin * sin), w.z.atan2(w.y))
}

/// The modified Bessel function I₀ (ten terms of its series).
fn bessel_i0(x: f32) -> f32 {
    let x2 = x * x;
    let (mut val, mut term) = (0.0f32, 1.0f32);
    for i in 0..10 {
        if i > 0 {
            term *= x2 / (4.0 * (i * i) as f32);
        }
        val += term;
    }
    val
}

/// ln I₀(x), by its asymptote for large x.
fn log_bessel_i0(x: f32) -> f32 {
    if x > 12.0 {
        x + 0.5 * (-(TAU).ln() + (1.0 / x).ln() + 1.0 / (8.0 * x))
    } else {
        bessel_i0(x).ln()
    }
}

/// d'Eon et al.'s longitudinal lobe `M_p` of variance `v`.
fn longitudinal(cos_i: f32, cos_o: f32, sin_i: f32, sin_o: f32, v: f32) -> f32 {
    let a = cos_i * cos_o / v;
    let b = sin_i * sin_o / v;
    if v <= 0.1 {
        (log_bessel_i0(a) - b - 1.0 / v + std::f32::consts::LN_2 + (1.0 / (2.0 * v)).ln()).exp()
    } else {
        ((-b).exp() * bessel_i0(a)) / ((1.0 / v).sinh() * 2.0 * v)
    }
}

/// The azimuth `Φ(p)` of path `p`'s exit, relative to `φ_o`.
fn path_azimuth(p: usize, gamma_o: f32, gamma_t: f32) -> f32 {
    2.0 * p as f32 * gamma_t - 2.0 * gamma_o + p as f32 * PI
}

fn logistic(x: f32, s: f32) -> f32 {
    let x = x.abs();
    let e = (-x / s).exp();
    e / (s * (1.0 + e) * (1.0 + e))
}

fn logistic_cdf(x: f32, s: f32) -> f32 {
    1.0 / (1.0 + (-x / s).exp())
}

/// The logistic of scale `s` trimmed to [−π, π].
fn trimmed_logistic(x: f32, s: f32) -> f32 {
    logistic(x, s) / (logistic_cdf(PI, s) - logistic_cdf(-PI, s))
}

fn sample_trimmed_logistic(u: f32, s: f32) -> f32 {
    let k = logistic_cdf(PI, s) - logistic_cdf(-PI, s);
    let x = -s * (1.0 / (u * k + logistic_cdf(-PI, s)) - 1.0).ln();
    x.clamp(-PI, PI)
}

/// The azimuthal lobe `N_p` at relative azimuth `phi`.
fn azimuthal(phi: f32, p: usize, s: f32, gamma_o: f32, gamma_t: f32) -> f32 {
    let mut d = phi - path_azimuth(p, gamma_o, gamma_t);
    d = (d + PI).rem_euclid(TAU) - PI;
    trimmed_logistic(d, s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A low-discrepancy point (the golden-ratio and plastic-number sequences), for
    /// integrals over one direction.
    fn r2(i: u32) -> (f32, f32) {
        let a = (0.5 + i as f64 * 0.754_877_666_246_692_8).fract() as f32;
        let b = (0.5 + i as f64 * 0.569_840_290_998_053_2).fract() as f32;
        (a, b)
    }

    /// Independent uniform numbers (SplitMix64), for integrals over several variables.
    struct Rng(u64);

    impl Rng {
        fn f32(&mut self) -> f32 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
        }

        fn sphere(&mut self) -> Vec3 {
            let (u, v) = (self.f32(), self.f32());
            sphere(u, v)
        }
    }

    fn sphere(u: f32, v: f32) -> Vec3 {
        let z = 1.0 - 2.0 * u;
        let r = safe_sqrt(1.0 - z * z);
        Vec3::new(r * (TAU * v).cos(), r * (TAU * v).sin(), z)
    }

    fn fibre(bm: f32, bn: f32) -> Fibre {
        Fibre {
            longitudinal_roughness: bm,
            azimuthal_roughness: bn,
            ..Fibre::default()
        }
    }

    #[test]
    fn the_normalisation_matches_its_closed_forms() {
        // W(2) = π/2, W(3) = 4/3, W(4) = 3π/8.
        assert!((sine_power_integral(2.0) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((sine_power_integral(3.0) - 4.0 / 3.0).abs() < 1e-12);
        assert!((sine_power_integral(4.0) - 3.0 * std::f64::consts::PI / 8.0).abs() < 1e-12);
        assert!((kajiya_kay_normalization(0.0) - FRAC_1_PI * FRAC_1_PI).abs() < 1e-7);
    }

    /// ∫ L(v) sin(t,v) dω / (E sin(t,l)): what a unit length re-emits over what it intercepts.
    fn kk_albedo(kk: &KajiyaKay, l: Vec3) -> Vec3 {
        let t = Vec3::X;
        let n = 1 << 18;
        let mut sum = Vec3::ZERO;
        for i in 0..n {
            let (u, v) = r2(i);
            let w = sphere(u, v);
            let sin_tv = safe_sqrt(1.0 - w.x * w.x);
            sum += kk.reflected(t, l, w, Vec3::ONE) * sin_tv;
        }
        let sin_tl = safe_sqrt(1.0 - l.x * l.x);
        sum * (4.0 * PI / n as f32) / sin_tl
    }

    #[test]
    fn kajiya_kay_reemits_what_it_intercepts_at_right_angles_and_less_elsewhere() {
        for p in [0.0, 4.0, 40.0, 400.0] {
            let kk = KajiyaKay {
                diffuse: Vec3::new(0.5, 0.0, 0.0),
                specular: Vec3::new(0.0, 0.5, 0.0),
                exponent: p,
                normalization: kajiya_kay_normalization(p),
            };
            let a = kk_albedo(&kk, Vec3::Y);
            assert!((a.x - 0.5).abs() < 2e-3, "p {p}: diffuse {}", a.x);
            assert!((a.y - 0.5).abs() < 5e-3, "p {p}: specular {}", a.y);
            for theta in [0.3f32, 0.8, 1.2] {
                let l = Vec3::new(theta.cos(), theta.sin(), 0.0);
                let a = kk_albedo(&kk, l);
                assert!(
                    (a.x - 0.5).abs() < 2e-3,
                    "p {p}, θ {theta}: diffuse {}",
                    a.x
                );
                assert!(a.y <= 0.5 + 5e-3, "p {p}, θ {theta}: specular {}", a.y);
            }
        }
    }

    #[test]
    fn kajiya_kay_peaks_on_the_mirror_cone() {
        let kk = KajiyaKay::new(&Fibre::default(), Vec3::ZERO);
        let t = Vec3::X;
        let l = Vec3::new(0.5, 0.75f32.sqrt(), 0.0);
        // The cone: t·v = −t·l, any azimuth.
        let on = Vec3::new(-0.5, 0.0, 0.75f32.sqrt());
        let off = Vec3::new(0.2, 0.0, 0.96f32.sqrt());
        let a = kk.reflected(t, l, on, Vec3::ONE).y;
        let b = kk.reflected(t, l, off, Vec3::ONE).y;
        assert!(a > 10.0 * b, "on the cone {a}, off it {b}");
    }

    #[test]
    fn the_hair_bsdf_passes_the_white_furnace() {
        // pbrt-v4's test: no absorption, every roughness from 0.1 to 0.9; the mean of
        // S·4π over uniform directions, random offsets and view directions.
        for bm in [0.1f32, 0.3, 0.5, 0.7, 0.9] {
            for bn in [0.1f32, 0.3, 0.5, 0.7, 0.9] {
                let f = fibre(bm, bn);
                let n = 300_000;
                let mut rng = Rng(u64::from((bm * 10.0) as u32 * 16 + (bn * 10.0) as u32));
                let mut sum = 0.0f64;
                for _ in 0..n {
                    let h = -1.0 + 2.0 * rng.f32();
                    let wo = rng.sphere();
                    let wi = rng.sphere();
                    let bsdf = HairBsdf::with_absorption(&f, Vec3::ZERO, h);
                    sum += f64::from(bsdf.f(wo, wi).y) * 4.0 * std::f64::consts::PI;
                }
                let mean = sum / f64::from(n);
                assert!((0.95..=1.05).contains(&mean), "βm {bm}, βn {bn}: {mean}");
            }
        }
    }

    #[test]
    fn an_absorbing_fibre_returns_less_than_it_receives() {
        let f = fibre(0.3, 0.3);
        let bsdf = HairBsdf::new(&f, Vec3::new(0.3, 0.17, 0.08), 0.3);
        let wo = Vec3::new(0.2, 0.3, 0.9).normalize();
        let n = 1 << 16;
        let mut sum = Vec3::ZERO;
        for i in 0..n {
            let (a, b) = r2(i);
            sum += bsdf.f(wo, sphere(a, b));
        }
        let albedo = sum * (4.0 * PI / n as f32);
        assert!(
            albedo.max_element() < 1.0 && albedo.min_element() > 0.0,
            "{albedo}"
        );
        assert!(
            albedo.x > albedo.y && albedo.y > albedo.z,
            "brown: {albedo}"
        );
    }

    #[test]
    fn samples_follow_the_density_and_weigh_one_without_absorption() {
        for (bm, bn) in [(0.1, 0.1), (0.3, 0.5), (0.8, 0.8)] {
            let f = fibre(bm, bn);
            let n = 100_000u32;
            let mut rng = Rng(5);
            let mut pdf_integral = 0.0f64;
            for _ in 0..n {
                let h = 2.0 * rng.f32() - 1.0;
                let bsdf = HairBsdf::with_absorption(&f, Vec3::ZERO, h);
                let wo = rng.sphere();
                let s = bsdf
                    .sample_f(wo, rng.f32(), [rng.f32(), rng.f32()])
                    .expect("a sample");
                let w = s.f.y / s.pdf;
                assert!((w - 1.0).abs() < 1e-3, "βm {bm} βn {bn}: weight {w}");
                assert!((s.wi.length() - 1.0).abs() < 1e-4);
                assert!((s.pdf - bsdf.pdf(wo, s.wi)).abs() <= 1e-4 * s.pdf);
                pdf_integral += f64::from(bsdf.pdf(wo, rng.sphere())) * 4.0 * std::f64::consts::PI;
            }
            // Uniform directions integrate the density well only where its lobes are wide
            // (the furnace test covers the narrow ones with more samples).
            let mean = pdf_integral / f64::from(n);
            if bm > 0.2 {
                assert!((mean - 1.0).abs() < 0.05, "βm {bm} βn {bn}: ∫pdf {mean}");
            }
        }
    }

    #[test]
    fn the_sampled_and_uniform_estimates_agree_with_absorption() {
        let f = fibre(0.3, 0.3);
        let bsdf = HairBsdf::new(&f, Vec3::new(0.5, 0.3, 0.2), -0.4);
        let wo = Vec3::new(-0.3, 0.5, 0.8).normalize();
        let n = 1 << 17;
        let (mut sampled, mut uniform) = (Vec3::ZERO, Vec3::ZERO);
        let mut rng = Rng(9);
        for i in 0..n {
            if let Some(s) = bsdf.sample_f(wo, rng.f32(), [rng.f32(), rng.f32()]) {
                sampled += s.f / s.pdf;
            }
            let (a, b) = r2(i);
            uniform += bsdf.f(wo, sphere(a, b)) * 4.0 * PI;
        }
        let (s, u) = (sampled / n as f32, uniform / n as f32);
        assert!(
            (s - u).abs().max_element() < 0.02 * u.max_element(),
            "{s} vs {u}"
        );
    }

    #[test]
    fn the_frame_puts_the_viewer_on_z() {
        let t = Vec3::new(1.0, 1.0, 0.0).normalize();
        let wo = Vec3::new(0.3, 0.1, 0.9).normalize();
        let fr = HairFrame::new(t, wo);
        let local = fr.to_local(wo);
        assert!(local.y.abs() < 1e-6 && local.z > 0.0);
        assert!((fr.to_world(local) - wo).length() < 1e-6);
        assert!((fr.x.dot(fr.y)).abs() < 1e-6 && (fr.y.dot(fr.z)).abs() < 1e-6);
    }
}
