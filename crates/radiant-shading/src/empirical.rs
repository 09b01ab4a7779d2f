//! The empirical family ([`Brdf::Empirical`](radiant_scene::Brdf)): Lambert `kd` plus the
//! Phong or Blinn-Phong lobe of an [`Empirical`], normalised or in the textbook's classic
//! form (equation 5.3). Everything the family needs is here: `f`, the light loop's
//! [`reflected_split`], the lobe's [`pdf`] and [`sample`], the parts' weights and the
//! [ambient split](ambient_split). The WGSL twin is `empirical.wgsl`, beside this file.
//!
//! With `e` the shininess:
//!
//! - `f = kd/π + ks·(e+2)/(2π)·max(0, r·v)^e` (Phong) or
//!   `kd/π + ks·`[`blinn_normalization`]`(e)·max(0, n·h)^e` (Blinn-Phong);
//! - classic: `E·(kd·max(0, n·l) + ks·max(0, lobe)^e)` for `n·l > 0`.

use std::f32::consts::PI;

use glam::Vec3;
use radiant_scene::{Empirical, Lobe, Normalization};

use crate::color::weight;
use crate::environment::EnvironmentWeights;
use crate::light::safe_pow;
use crate::metallic_roughness::BaseSplit;
use crate::optics::reflect;
use crate::sampling::{power_cosine, power_cosine_pdf};

/// The normalisation of the Phong lobe, `(e + 2) / 2π`: with it, `∫ cos^e α · cos θ dω = 1` for
/// light arriving along the normal.
pub fn phong_normalization(e: f32) -> f32 {
    (e + 2.0) / (2.0 * PI)
}

/// The normalisation of the Blinn-Phong lobe, `(e + 2)(e + 4) / (8π (2^(−e/2) + e))`: the
/// exact factor for which the lobe's albedo at normal incidence, its maximum, is 1.
///
/// The design names the common approximation `(e + 8)/8π`. That factor reflects up to 7.5 %
/// more energy than arrives (at `e ≈ 10`), which breaks the energy-conservation requirement,
/// so radiant uses the exact one. The two agree at `e = 0` and differ by `≈ 2/e` for large `e`;
/// see ARCHITECTURE.md.
pub fn blinn_normalization(e: f32) -> f32 {
    (e + 2.0) * (e + 4.0) / (8.0 * PI * ((-0.5 * e).exp2() + e))
}

/// The specular normalisation of `lobe` for exponent `e`: [`phong_normalization`] or
/// [`blinn_normalization`].
pub fn lobe_normalization(lobe: Lobe, e: f32) -> f32 {
    match lobe {
        Lobe::Phong => phong_normalization(e),
        Lobe::BlinnPhong => blinn_normalization(e),
    }
}

/// The lobe's cosine: `r·v` for Phong, `n·h` for Blinn-Phong. All vectors are unit, `l` and
/// `v` point away from the surface.
pub fn lobe_cosine(lobe: Lobe, n: Vec3, l: Vec3, v: Vec3) -> f32 {
    match lobe {
        Lobe::Phong => reflect(-l, n).dot(v),
        Lobe::BlinnPhong => {
            let h = (l + v).normalize_or_zero();
            n.dot(h)
        }
    }
}

/// The normalised BRDF per channel, 1/sr, for `l` and `v` above the surface (the caller
/// checks): `kd/π + ks·N(e)·max(0, lobe)^e`.
pub fn f(p: &Empirical, kd: Vec3, n: Vec3, l: Vec3, v: Vec3) -> Vec3 {
    let e = p.shininess.max(0.0);
    let spec = lobe_normalization(p.lobe, e) * safe_pow(lobe_cosine(p.lobe, n, l, v), e);
    kd / PI + p.ks * spec
}

/// The radiance reflected towards `v` from one light of irradiance `e_light` (at normal
/// incidence) from `l`, in `p`'s normalisation, as an affine function of `kd`: the diffuse
/// part scales the base colour, the lobe is the offset. Zero for `n·l ≤ 0`; `v` may be below
/// the surface.
pub fn reflected_split(p: &Empirical, n: Vec3, l: Vec3, v: Vec3, e_light: Vec3) -> BaseSplit {
    let cos_l = n.dot(l);
    if cos_l <= 0.0 {
        return BaseSplit::ZERO;
    }
    let diffuse = match p.normalization {
        Normalization::Normalized => e_light * (cos_l / PI),
        Normalization::Classic => e_light * cos_l,
    };
    // Without a specular coefficient the lobe is not evaluated at all (the WGSL twin skips it
    // the same way).
    if p.ks == Vec3::ZERO {
        return BaseSplit {
            scale: diffuse,
            offset: Vec3::ZERO,
        };
    }
    let e = p.shininess.max(0.0);
    let lobe_pow = safe_pow(lobe_cosine(p.lobe, n, l, v), e);
    let specular = match p.normalization {
        Normalization::Normalized => {
            p.ks * (lobe_normalization(p.lobe, e) * lobe_pow) * e_light * cos_l
        }
        Normalization::Classic => e_light * p.ks * lobe_pow,
    };
    BaseSplit {
        scale: diffuse,
        offset: specular,
    }
}

/// The weights with which a BSDF chooses between the diffuse part and the lobe: the
/// luminances of `kd` and `ks`, at least 0.
pub fn weights(p: &Empirical, kd: Vec3) -> (f32, f32) {
    (weight(kd), weight(p.ks))
}

/// The density with which [`sample`] picks `wi` for `wo` (unit, away from the surface, about
/// unit normal `n`): the power cosine around the mirror direction (Phong), or around the
/// normal for the half vector (Blinn-Phong, with the half vector's Jacobian).
pub fn pdf(p: &Empirical, n: Vec3, wo: Vec3, wi: Vec3) -> f32 {
    let e = p.shininess.max(0.0);
    match p.lobe {
        Lobe::Phong => power_cosine_pdf(e, reflect(-wo, n).dot(wi)),
        Lobe::BlinnPhong => {
            let h = (wo + wi).normalize_or_zero();
            let woh = wo.dot(h);
            if woh <= 0.0 {
                0.0
            } else {
                power_cosine_pdf(e, n.dot(h)) / (4.0 * woh)
            }
        }
    }
}

/// A direction from the lobe for `wo`, from the uniform numbers `u` (see [`pdf`]).
pub fn sample(p: &Empirical, n: Vec3, wo: Vec3, u: [f32; 2]) -> Vec3 {
    let e = p.shininess.max(0.0);
    match p.lobe {
        Lobe::Phong => power_cosine(reflect(-wo, n), e, u[0], u[1]),
        Lobe::BlinnPhong => reflect(-wo, power_cosine(n, e, u[0], u[1])),
    }
}

/// The ambient term `ka·La` as an affine function of the base colour: `ka` is tinted per
/// point by what tints `kd` (the vertex colour and the base-colour map), as OpenGL's colour
/// material tints the ambient and diffuse colours alike, so that a vertex colour reaches the
/// ambient light too. The base is `kd` times that tint, so the term is `ka / kd · base`;
/// where a channel of `kd` is 0 (an ambient-only material) nothing can be tinted, and `ka`
/// is kept as it is.
pub fn ambient_split(ka: Vec3, kd: Vec3) -> BaseSplit {
    let tinted = kd.cmpgt(Vec3::ZERO);
    BaseSplit {
        scale: Vec3::select(
            tinted,
            ka / kd.max(Vec3::splat(f32::MIN_POSITIVE)),
            Vec3::ZERO,
        ),
        offset: Vec3::select(tinted, Vec3::ZERO, ka),
    }
}

/// The lobe's equivalent GGX width, as perceptual roughness `√α`: Blinn-Phong's `cos^e θh`
/// is Beckmann's distribution of `α² = 2/(e + 2)` (Walter et al. 2007), close to GGX's at
/// the same `α`; Phong's lobe about the mirror direction is about four times as wide in
/// the half vector's angle, so its `e` counts as `4e`.
pub fn equivalent_roughness(p: &Empirical) -> f32 {
    let e = p.shininess.max(0.0);
    let e_half = match p.lobe {
        Lobe::Phong => 4.0 * e,
        Lobe::BlinnPhong => e,
    };
    (2.0 / (e_half + 2.0)).sqrt().sqrt().min(1.0)
}

/// The normalised lobe's directional albedo at `μ = n·v`, approximately: a narrow Phong lobe
/// about the mirror direction reflects `μ` (its `(e + 2)/2π` takes the cosine at the mirror
/// direction, which is `μ`), a narrow Blinn-Phong lobe `μ²` (the half vector's Jacobian adds
/// one more `μ`), and a lobe of exponent 0 is Lambert's, albedo 1. Between them, the weight
/// of 1 is `2/(e + 2)` of the half-vector exponent (Beckmann's `α²`). Exact at normal
/// incidence and in both limits; its error elsewhere is measured against the path tracer in
/// docs/results/environment.md.
pub fn lobe_albedo(p: &Empirical, mu: f32) -> f32 {
    let mu = mu.clamp(0.0, 1.0);
    let e = p.shininess.max(0.0);
    let (e_half, narrow) = match p.lobe {
        Lobe::Phong => (4.0 * e, mu),
        Lobe::BlinnPhong => (e, mu * mu),
    };
    let broad = 2.0 / (e_half + 2.0);
    broad + (1.0 - broad) * narrow
}

/// The weights on an environment image (see [`environment`](crate::environment)): `kd`
/// (the base colour) on the irradiance, as the path tracer's Lambert term sees it, and
/// `ks` times the lobe's [albedo](lobe_albedo) at `n·v` on the prefiltered map at its
/// [equivalent roughness](equivalent_roughness). The classic form is answered as the
/// normalised one (its factors belong to the light loop's point lights), and `ka` stays
/// with the uniform ambient light.
pub fn environment_weights(p: &Empirical, n: Vec3, v: Vec3) -> EnvironmentWeights {
    EnvironmentWeights {
        diffuse: BaseSplit {
            scale: Vec3::ONE,
            offset: Vec3::ZERO,
        },
        specular: BaseSplit {
            scale: Vec3::ZERO,
            offset: p.ks.max(Vec3::ZERO) * lobe_albedo(p, n.dot(v)),
        },
        roughness: equivalent_roughness(p),
    }
}
