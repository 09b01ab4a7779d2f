//! The Lambert, Phong and Blinn-Phong reflection models, normalised and classic, and the
//! dispatch to the material's BRDF family.

use std::f32::consts::PI;

use glam::Vec3;
use radiant_scene::Normalization;

use crate::light::safe_pow;
use crate::measured::{self, ResolvedMaterial};
use crate::metallic_roughness::{BaseSplit, GltfBrdf};
use crate::optics::reflect;

pub use radiant_scene::Lobe;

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

/// The normalised BRDF `f(l, v)`, per channel, 1/sr, of the material's family. For the
/// empirical family, with `lobe`:
/// `kd/π + ks·(e+2)/(2π)·max(0, r·v)^e` (Phong) or
/// `kd/π + ks·`[`blinn_normalization`]`(e)·max(0, n·h)^e` (Blinn-Phong); for the
/// metallic-roughness family, [`GltfBrdf::f`]; for a measured one, `kd` times its table
/// ([`measured::evaluate`]; zero without the table). `lobe` is read only for the empirical
/// family. Zero when `l` or `v` is below the surface.
pub fn brdf<'a>(
    material: impl Into<ResolvedMaterial<'a>>,
    lobe: Lobe,
    n: Vec3,
    l: Vec3,
    v: Vec3,
) -> Vec3 {
    let resolved = material.into();
    let material = resolved.material;
    if n.dot(l) <= 0.0 || n.dot(v) <= 0.0 {
        return Vec3::ZERO;
    }
    if resolved.is_measured() {
        return resolved
            .table()
            .map_or(Vec3::ZERO, |t| material.kd * measured::evaluate(t, n, l, v));
    }
    if let Some(gltf) = GltfBrdf::of(material) {
        return gltf.f(n, l, v);
    }
    let e = material.shininess.max(0.0);
    let spec = lobe_normalization(lobe, e) * safe_pow(lobe_cosine(lobe, n, l, v), e);
    material.kd / PI + material.ks * spec
}

/// The radiance reflected towards `v` from one light of irradiance `e_light` (at normal
/// incidence) arriving from `l`, in the material's [`Normalization`]:
///
/// - normalised: `f(l, v) · E · max(0, n·l)`;
/// - classic (5.3): `E · (kd·max(0, n·l) + ks·max(0, lobe)^e)`, for `n·l > 0`.
///
/// A metallic-roughness material is always normalised: `f · E · max(0, n·l)`, with its
/// `n·v` clamped at 0.
///
/// Unlike [`brdf`], this does not require `v` above the surface: raster passes evaluate it at
/// vertices that may face away from the eye, and the classic model has always lit those.
pub fn reflected<'a>(
    material: impl Into<ResolvedMaterial<'a>>,
    lobe: Lobe,
    n: Vec3,
    l: Vec3,
    v: Vec3,
    e_light: Vec3,
) -> Vec3 {
    let resolved = material.into();
    reflected_split(resolved, lobe, n, l, v, e_light).at(resolved.material.kd)
}

/// [`reflected`] as an affine function of the material's base colour `kd`: the result is
/// `kd ⊙ scale + offset`, neither part depending on `kd`. The per-vertex and per-face raster
/// passes interpolate the two parts and multiply a base-colour texture in per pixel.
pub fn reflected_split<'a>(
    material: impl Into<ResolvedMaterial<'a>>,
    lobe: Lobe,
    n: Vec3,
    l: Vec3,
    v: Vec3,
    e_light: Vec3,
) -> BaseSplit {
    let resolved = material.into();
    let material = resolved.material;
    let cos_l = n.dot(l);
    if cos_l <= 0.0 {
        return BaseSplit::ZERO;
    }
    if resolved.is_measured() {
        // The table's n·v is clamped at 0, as the metallic-roughness BRDF's is: a vertex
        // facing away from the eye reads the table at grazing view.
        let v = v - n * n.dot(v).min(0.0);
        let f = match resolved.table() {
            Some(t) if v.length_squared() > 0.0 => {
                measured::lookup(t, measured::half_diff(n, l, v.normalize()))
            }
            _ => Vec3::ZERO,
        };
        return BaseSplit {
            scale: f * e_light * cos_l,
            offset: Vec3::ZERO,
        };
    }
    if let Some(gltf) = GltfBrdf::of(material) {
        let h = (l + v).normalize_or_zero();
        return gltf.eval_split(cos_l, n.dot(v), n.dot(h), v.dot(h)) * (e_light * cos_l);
    }
    let diffuse = match material.normalization {
        Normalization::Normalized => e_light * (cos_l / PI),
        Normalization::Classic => e_light * cos_l,
    };
    // Without a specular coefficient the lobe is not evaluated at all (the WGSL twin skips it
    // the same way).
    if material.ks == Vec3::ZERO {
        return BaseSplit {
            scale: diffuse,
            offset: Vec3::ZERO,
        };
    }
    let e = material.shininess.max(0.0);
    let lobe_pow = safe_pow(lobe_cosine(lobe, n, l, v), e);
    let specular = match material.normalization {
        Normalization::Normalized => {
            material.ks * (lobe_normalization(lobe, e) * lobe_pow) * e_light * cos_l
        }
        Normalization::Classic => e_light * material.ks * lobe_pow,
    };
    BaseSplit {
        scale: diffuse,
        offset: specular,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use radiant_scene::Material;

    #[test]
    fn lambert_at_normal_incidence() {
        // A white Lambertian surface under E = π at normal incidence reflects L = kd.
        let m = Material::diffuse(Vec3::splat(0.5));
        let l = reflected(&m, Lobe::Phong, Vec3::Z, Vec3::Z, Vec3::Z, Vec3::splat(PI));
        assert!(
            (l - Vec3::splat(0.5)).abs().max_element() < 1e-6,
            "expected 0.5, got {l}"
        );
        let f = brdf(&m, Lobe::Phong, Vec3::Z, Vec3::Z, Vec3::Z);
        assert!(
            (f.x - 0.5 / PI).abs() < 1e-7,
            "expected {}, got {}",
            0.5 / PI,
            f.x
        );
    }

    #[test]
    fn classic_is_textbook_5_3() {
        let m = Material {
            kd: Vec3::splat(0.6),
            ks: Vec3::splat(0.3),
            shininess: 10.0,
            normalization: Normalization::Classic,
            ..Material::default()
        };
        let n = Vec3::Y;
        let l = Vec3::new(1.0, 1.0, 0.0).normalize();
        let v = Vec3::new(-1.0, 2.0, 0.0).normalize();
        let r = reflect(-l, n);
        let want = 2.0 * (0.6 * n.dot(l) + 0.3 * r.dot(v).powf(10.0));
        let got = reflected(&m, Lobe::Phong, n, l, v, Vec3::splat(2.0)).x;
        assert!((got - want).abs() < 1e-6, "expected {want}, got {got}");
    }

    #[test]
    fn no_specular_coefficient_is_the_diffuse_term_alone() {
        // The ks = 0 fast path must agree with the full formula's diffuse part, for both
        // normalisations, both lobes, and an exponent whose lobe would overflow.
        let n = Vec3::Y;
        let l = Vec3::new(0.3, 0.9, 0.1).normalize();
        let v = reflect(-l, n);
        for normalization in [Normalization::Normalized, Normalization::Classic] {
            for lobe in [Lobe::Phong, Lobe::BlinnPhong] {
                let m = Material {
                    kd: Vec3::new(0.2, 0.5, 0.7),
                    ks: Vec3::ZERO,
                    shininess: 1e30,
                    normalization,
                    ..Material::default()
                };
                let got = reflected(&m, lobe, n, l, v, Vec3::splat(2.0));
                let scale = match normalization {
                    Normalization::Normalized => 1.0 / PI,
                    Normalization::Classic => 1.0,
                };
                let want = m.kd * scale * 2.0 * n.dot(l);
                assert!(got.is_finite(), "{normalization:?} {lobe:?}: {got}");
                assert!((got - want).abs().max_element() < 1e-6, "{got} vs {want}");
            }
        }
    }

    #[test]
    fn phong_lobe_peaks_at_the_mirror_direction() {
        let m = Material::phong(Vec3::ZERO, Vec3::ONE, 50.0);
        let n = Vec3::Y;
        let l = Vec3::new(0.6, 0.8, 0.0);
        let mirror = reflect(-l, n);
        let mut best = (f32::MIN, Vec3::ZERO);
        for i in 0..=200 {
            for j in 0..400 {
                let theta = (i as f32 / 200.0) * PI / 2.0;
                let phi = (j as f32 / 400.0) * 2.0 * PI;
                let v = Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    theta.sin() * phi.sin(),
                );
                let f = brdf(&m, Lobe::Phong, n, l, v).x;
                if f > best.0 {
                    best = (f, v);
                }
            }
        }
        let angle = best.1.angle_between(mirror).to_degrees();
        assert!(
            angle < 0.5,
            "peak at {} is {angle}° from the mirror direction {mirror} (tolerance 0.5°)",
            best.1
        );
        let at_mirror = brdf(&m, Lobe::Phong, n, l, mirror).x;
        assert!(
            at_mirror >= best.0,
            "f(mirror) = {at_mirror} < grid max {}",
            best.0
        );
    }
}
