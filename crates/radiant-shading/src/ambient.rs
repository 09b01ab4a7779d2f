//! The ambient light as what it is, a uniform environment of radiance `La` everywhere, and
//! each BRDF's exact response to it.
//!
//! Under a uniform environment a surface reflects `La · E(v)`, with `E(v) = ∫ f(l, v) cos θₗ dω`
//! its directional albedo (nothing occluding it). [`ambient_response`] gives `E`:
//!
//! - **empirical** materials keep the textbook's ambient term: `E = ka`, the ambient
//!   reflectance (5.3), tinted per point by the vertex colour and base-colour map that tint
//!   `kd` ([`empirical::ambient_split`](crate::empirical::ambient_split)). Setting `ka = kd` makes a Lambertian surface respond
//!   exactly;
//! - **metallic-roughness** materials get the glTF BRDF's exact albedo from a small table,
//!   the split-sum table of image-based lighting, which for a uniform environment is exact
//!   (not an approximation of a filtered one). With `S = (1 − v·h)⁵` and the dielectric's and
//!   the metal's Schlick terms written as `f0·(1 − S) + S`:
//!
//!   ```text
//!   A(μ, r) = ∫ (1 − S) V D cos θₗ dω      B(μ, r) = ∫ S V D cos θₗ dω      C(μ) = ∫ S cos θₗ/π dω
//!   metal      = base·A + B
//!   dielectric = base·((1 − s·max f0) − s·(1 − max f0)·C) + s·(f0·A + B)
//!   E          = mix(dielectric, metal, metallic)
//!   ```
//!
//!   for `μ = n·v` and roughness `r`. [`AmbientTable`](crate::AmbientTable) holds `A` and `B` on a 32 × 32 grid of
//!   `(μ, √α)` and `C` on 32 values of `μ`, integrated once with 64 × 64 stratified samples
//!   (visible normals for `A` and `B`, the cosine for `C`), and read with bilinear
//!   interpolation. The raster passes read the same numbers from a storage buffer
//!   ([`AmbientTable::words`](crate::AmbientTable::words)). The table lives with the
//!   family, in [`metallic_roughness`](crate::metallic_roughness).

use glam::Vec3;

use crate::brdf::Family;
use crate::measured::ResolvedMaterial;
use crate::metallic_roughness::BaseSplit;

/// What the ambient radiance `La` is multiplied by at a point with unit normal `n` seen from
/// unit direction `v`: `ka` for an empirical material, the directional albedo for a
/// metallic-roughness one (see the [module docs](self)), and a measured one's `kd` times its
/// table's [albedo](crate::measured::albedo).
pub fn ambient_response<'a>(material: impl Into<ResolvedMaterial<'a>>, n: Vec3, v: Vec3) -> Vec3 {
    let resolved = material.into();
    ambient_split(resolved, n, v).at(resolved.material.kd)
}

/// [`ambient_response`] as an affine function of the base colour `kd` (see [`BaseSplit`]):
/// each family's own split ([`empirical::ambient_split`](crate::empirical::ambient_split), whose `ka` is tinted as `kd` is;
/// [`GltfBrdf::ambient_split`](crate::GltfBrdf::ambient_split);
/// [`measured::ambient_split`](crate::measured::ambient_split)), scaled by the material's `occlusion`, the fraction of the
/// environment that reaches the point.
pub fn ambient_split<'a>(material: impl Into<ResolvedMaterial<'a>>, n: Vec3, v: Vec3) -> BaseSplit {
    let resolved = material.into();
    let material = resolved.material;
    let open = Family::of(resolved).ambient_split(material.ka, n, v);
    BaseSplit {
        scale: open.scale * material.occlusion,
        offset: open.offset * material.occlusion,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use radiant_scene::Material;

    #[test]
    fn empirical_materials_keep_ka() {
        let m = Material {
            ka: Vec3::new(0.1, 0.2, 0.3),
            ..Material::default()
        };
        let e = ambient_response(&m, Vec3::Z, Vec3::Z);
        assert!(
            (e - m.ka).abs().max_element() <= 1e-7,
            "{e} against {}",
            m.ka
        );
    }

    /// A vertex colour (or a base-colour texel) tints `ka` as it tints `kd`: the defect was a
    /// vertex-coloured box whose ambient light stayed white in the raster passes and Whitted,
    /// pastel beside the path tracer. A channel with no `kd` keeps its `ka`.
    #[test]
    fn empirical_ambient_is_tinted_as_the_base_colour_is() {
        let (ka, kd) = (Vec3::new(0.4, 0.2, 0.3), Vec3::new(0.8, 0.5, 0.0));
        let tint = Vec3::new(0.1, 0.9, 0.5);
        let got = crate::empirical::ambient_split(ka, kd).at(kd * tint);
        let want = Vec3::new(ka.x * tint.x, ka.y * tint.y, ka.z);
        assert!(
            (got - want).abs().max_element() < 1e-6,
            "{got} against {want}"
        );
    }
}
