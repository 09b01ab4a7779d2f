//! The dispatch to a material's BRDF family: [`brdf`] and [`reflected`] for any material,
//! each family's part written once in its own module ([`empirical`](crate::empirical),
//! [`metallic_roughness`](crate::metallic_roughness), [`measured`](crate::measured)).

use glam::Vec3;
use radiant_scene::{Brdf, Empirical, MeasuredBrdf};

use crate::bsdf::ShadingFrame;
use crate::empirical;
use crate::environment::EnvironmentWeights;
use crate::measured::{self, ResolvedMaterial};
use crate::metallic_roughness::{BaseSplit, GltfBrdf};

pub use radiant_scene::Lobe;

/// A material's BRDF family with what its evaluation needs: the empirical lobe and `kd`, the
/// metallic-roughness BRDF made once, or a measured table (if found) and its tint. This is
/// the one place that matches on the family: the shading functions, the ambient split and
/// [`Bsdf`](crate::Bsdf) call its methods, each of which calls the family's module.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Family<'a> {
    /// The empirical family.
    Empirical {
        /// Its lobe.
        lobe: Empirical,
        /// The diffuse colour.
        kd: Vec3,
    },
    /// The glTF 2.0 metallic-roughness BRDF.
    Gltf(GltfBrdf),
    /// A measured table.
    Measured {
        /// The table, if it has been found.
        table: Option<&'a MeasuredBrdf>,
        /// The tint.
        kd: Vec3,
    },
}

impl<'a> Family<'a> {
    /// The family of a material (with its table, for a measured one).
    pub(crate) fn of(resolved: ResolvedMaterial<'a>) -> Self {
        let m = resolved.material;
        match &m.brdf {
            Brdf::Empirical(lobe) => Family::Empirical {
                lobe: *lobe,
                kd: m.kd,
            },
            Brdf::Gltf(p) => Family::Gltf(GltfBrdf::new(m.kd, p, m.ior)),
            Brdf::Measured(_) => Family::Measured {
                table: resolved.table(),
                kd: m.kd,
            },
        }
    }

    /// `f(l, v)`, for `l` and `v` above the surface (the caller checks).
    pub(crate) fn f(&self, n: Vec3, l: Vec3, v: Vec3) -> Vec3 {
        match self {
            Family::Empirical { lobe, kd } => empirical::f(lobe, *kd, n, l, v),
            Family::Gltf(g) => g.f(n, l, v),
            Family::Measured { table, kd } => measured::f(*table, *kd, n, l, v),
        }
    }

    /// One light's reflected radiance as an affine function of the base colour.
    pub(crate) fn reflected_split(&self, n: Vec3, l: Vec3, v: Vec3, e_light: Vec3) -> BaseSplit {
        match self {
            Family::Empirical { lobe, .. } => empirical::reflected_split(lobe, n, l, v, e_light),
            Family::Gltf(g) => g.reflected_split(n, l, v, e_light),
            Family::Measured { table, .. } => measured::reflected_split(*table, n, l, v, e_light),
        }
    }

    /// The density with which [`sample_lobe`](Self::sample_lobe) picks `wi` for `wo`.
    pub(crate) fn lobe_pdf(&self, frame: &ShadingFrame, wo: Vec3, wi: Vec3) -> f32 {
        match self {
            Family::Empirical { lobe, .. } => empirical::pdf(lobe, frame.n, wo, wi),
            Family::Gltf(g) => g.pdf(frame, wo, wi),
            Family::Measured { table: Some(t), .. } => measured::pdf(t, frame, wo, wi),
            Family::Measured { table: None, .. } => 0.0,
        }
    }

    /// A direction from the lobe (the part besides Lambert's) for `wo`.
    pub(crate) fn sample_lobe(&self, frame: &ShadingFrame, wo: Vec3, u: [f32; 2]) -> Vec3 {
        match self {
            Family::Empirical { lobe, .. } => empirical::sample(lobe, frame.n, wo, u),
            Family::Gltf(g) => g.sample(frame, wo, u),
            Family::Measured { table: Some(t), .. } => measured::sample(t, frame, wo, u),
            // No table, no lobe weight: never chosen.
            Family::Measured { table: None, .. } => -frame.n,
        }
    }

    /// The response to a uniform environment as an affine function of the base colour, before
    /// occlusion; `ka` is the material's ambient reflectance, which only the empirical family
    /// reads.
    pub(crate) fn ambient_split(&self, ka: Vec3, n: Vec3, v: Vec3) -> BaseSplit {
        match self {
            Family::Empirical { kd, .. } => empirical::ambient_split(ka, *kd),
            Family::Gltf(g) => g.ambient_split(n, v),
            Family::Measured { table, .. } => measured::ambient_split(*table, n, v),
        }
    }

    /// The weights on an environment image, before occlusion.
    pub(crate) fn environment_weights(&self, n: Vec3, v: Vec3) -> EnvironmentWeights {
        match self {
            Family::Empirical { lobe, .. } => empirical::environment_weights(lobe, n, v),
            Family::Gltf(g) => g.environment_weights(n, v),
            Family::Measured { table, .. } => measured::environment_weights(*table, n, v),
        }
    }

    /// The weights of the diffuse part and the lobe, for choosing between them.
    pub(crate) fn weights(&self) -> (f32, f32) {
        match self {
            Family::Empirical { lobe, kd } => empirical::weights(lobe, *kd),
            Family::Gltf(g) => (g.diffuse_weight(), g.specular_weight()),
            Family::Measured { table, kd } => measured::weights(*table, *kd),
        }
    }
}

/// The normalised BRDF `f(l, v)`, per channel, 1/sr, of the material's family: for the
/// empirical family [`empirical::f`], `kd/π + ks·N(e)·max(0, lobe)^e` with the lobe's
/// normalisation `N`; for the metallic-roughness family, [`GltfBrdf::f`]; for a measured one,
/// `kd` times its table ([`measured::evaluate`]; zero without the table). Zero when `l` or
/// `v` is below the surface.
pub fn brdf<'a>(material: impl Into<ResolvedMaterial<'a>>, n: Vec3, l: Vec3, v: Vec3) -> Vec3 {
    if n.dot(l) <= 0.0 || n.dot(v) <= 0.0 {
        return Vec3::ZERO;
    }
    Family::of(material.into()).f(n, l, v)
}

/// The radiance reflected towards `v` from one light of irradiance `e_light` (at normal
/// incidence) arriving from `l`, in the material's form:
///
/// - normalised: `f(l, v) · E · max(0, n·l)`;
/// - classic (5.3, an empirical material's [`Normalization`](radiant_scene::Normalization)):
///   `E · (kd·max(0, n·l) + ks·max(0, lobe)^e)`, for `n·l > 0`.
///
/// A metallic-roughness or measured material is always normalised, with its `n·v` clamped
/// at 0.
///
/// Unlike [`brdf`], this does not require `v` above the surface: raster passes evaluate it at
/// vertices that may face away from the eye, and the classic model has always lit those.
pub fn reflected<'a>(
    material: impl Into<ResolvedMaterial<'a>>,
    n: Vec3,
    l: Vec3,
    v: Vec3,
    e_light: Vec3,
) -> Vec3 {
    let resolved = material.into();
    reflected_split(resolved, n, l, v, e_light).at(resolved.material.kd)
}

/// [`reflected`] as an affine function of the material's base colour `kd`: the result is
/// `kd ⊙ scale + offset`, neither part depending on `kd`. The per-vertex and per-face raster
/// passes interpolate the two parts and multiply a base-colour texture in per pixel.
pub fn reflected_split<'a>(
    material: impl Into<ResolvedMaterial<'a>>,
    n: Vec3,
    l: Vec3,
    v: Vec3,
    e_light: Vec3,
) -> BaseSplit {
    Family::of(material.into()).reflected_split(n, l, v, e_light)
}

#[cfg(test)]
mod tests {
    use std::f32::consts::PI;

    use super::*;
    use crate::optics::reflect;
    use radiant_scene::{Material, Normalization};

    #[test]
    fn lambert_at_normal_incidence() {
        // A white Lambertian surface under E = π at normal incidence reflects L = kd.
        let m = Material::diffuse(Vec3::splat(0.5));
        let l = reflected(&m, Vec3::Z, Vec3::Z, Vec3::Z, Vec3::splat(PI));
        assert!(
            (l - Vec3::splat(0.5)).abs().max_element() < 1e-6,
            "expected 0.5, got {l}"
        );
        let f = brdf(&m, Vec3::Z, Vec3::Z, Vec3::Z);
        assert!(
            (f.x - 0.5 / PI).abs() < 1e-7,
            "expected {}, got {}",
            0.5 / PI,
            f.x
        );
    }

    #[test]
    fn classic_is_textbook_5_3() {
        let m = Material::empirical(
            Vec3::splat(0.6),
            Empirical {
                ks: Vec3::splat(0.3),
                shininess: 10.0,
                normalization: Normalization::Classic,
                ..Empirical::default()
            },
        );
        let n = Vec3::Y;
        let l = Vec3::new(1.0, 1.0, 0.0).normalize();
        let v = Vec3::new(-1.0, 2.0, 0.0).normalize();
        let r = reflect(-l, n);
        let want = 2.0 * (0.6 * n.dot(l) + 0.3 * r.dot(v).powf(10.0));
        let got = reflected(&m, n, l, v, Vec3::splat(2.0)).x;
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
                let m = Material::empirical(
                    Vec3::new(0.2, 0.5, 0.7),
                    Empirical {
                        ks: Vec3::ZERO,
                        shininess: 1e30,
                        lobe,
                        normalization,
                    },
                );
                let got = reflected(&m, n, l, v, Vec3::splat(2.0));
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
                let f = brdf(&m, n, l, v).x;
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
        let at_mirror = brdf(&m, n, l, mirror).x;
        assert!(
            at_mirror >= best.0,
            "f(mirror) = {at_mirror} < grid max {}",
            best.0
        );
    }
}
