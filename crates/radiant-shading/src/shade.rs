//! `shade`: the reflected radiance of a surface point under a set of lights.

use glam::Vec3;
use radiant_scene::LightSet;

use crate::ambient::ambient_split;
use crate::brdf::Family;
use crate::light::incident;
use crate::measured::ResolvedMaterial;
use crate::metallic_roughness::BaseSplit;

/// A surface point to shade.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// World position.
    pub position: Vec3,
    /// Shading normal, facing the side being shaded. Need not be normalised; a zero normal
    /// reflects no direct light.
    pub normal: Vec3,
}

/// The radiance leaving `surface` towards the eye at `eye`:
/// `Le + E_a·La + Σ reflected(lightᵢ)`, with [`reflected`](crate::reflected) in the
/// material's normalisation and `E_a` the material's
/// [`ambient_response`](crate::ambient_response) (`ka` for an empirical material).
///
/// No shadows: this is local shading, what the raster passes compute. The result is always
/// finite and non-negative for finite, non-negative material and light parameters.
///
/// # Example
///
/// ```
/// use glam::Vec3;
/// use radiant_scene::{LightSet, Material, PointLight, WorldLight};
/// use radiant_shading::{Surface, shade};
///
/// // Inside a unit sphere of kd = 0.5 around a point light of intensity π at its centre, direct
/// // light gives E = π and L = kd/π · E = 0.5. (Inter-reflection doubles that to 1, which is
/// // the path tracer's known answer; local shading has no inter-reflection.)
/// let lights = LightSet {
///     ambient: Vec3::ZERO,
///     lights: vec![WorldLight::Point { position: Vec3::ZERO, light: PointLight::new(std::f32::consts::PI) }],
///     ..Default::default()
/// };
/// let p = Vec3::new(0.0, 0.0, 1.0);
/// let s = Surface { position: p, normal: -p };
/// let l = shade(&s, Vec3::ZERO, &Material::diffuse(Vec3::splat(0.5)), &lights);
/// assert!((l - Vec3::splat(0.5)).abs().max_element() < 1e-6);
/// ```
pub fn shade<'a>(
    surface: &Surface,
    eye: Vec3,
    material: impl Into<ResolvedMaterial<'a>>,
    lights: &LightSet,
) -> Vec3 {
    let resolved = material.into();
    sanitize(shade_split(surface, eye, resolved, lights).at(resolved.material.kd))
}

/// [`shade`] as an affine function of the base colour `kd`, before [`sanitize`]: the radiance
/// for base colour `base` is `shade_split(…).at(base)`. The raster passes that evaluate per
/// vertex or per face interpolate its two parts and multiply a base-colour texture in per
/// pixel; the tracers do the same where they stand in for those passes.
pub fn shade_split<'a>(
    surface: &Surface,
    eye: Vec3,
    material: impl Into<ResolvedMaterial<'a>>,
    lights: &LightSet,
) -> BaseSplit {
    let material = material.into();
    let n = unit_or_zero(surface.normal);
    let v = unit_or_zero(eye - surface.position);
    let mut out = ambient_split(material, n, v) * lights.ambient;
    out.offset += material.material.emission;
    if n != Vec3::ZERO {
        let family = Family::of(material);
        for light in &lights.lights {
            if let Some(inc) = incident(light, surface.position) {
                out = out + family.reflected_split(n, inc.direction, v, inc.irradiance);
            }
        }
    }
    out
}

/// `v / |v|`, or zero for a zero or non-finite vector. Scaling by the largest component first
/// keeps full precision for tiny vectors, whose squared length would be a subnormal f32.
pub fn unit_or_zero(v: Vec3) -> Vec3 {
    let m = v.abs().max_element();
    if m > 0.0 && m.is_finite() {
        (v / m).normalize_or_zero()
    } else {
        Vec3::ZERO
    }
}

/// Replaces NaN by 0 and clamps to `[0, f32::MAX]`, so no pass ever writes a NaN or Inf.
pub fn sanitize(v: Vec3) -> Vec3 {
    let f = |x: f32| {
        if x.is_nan() {
            0.0
        } else {
            x.clamp(0.0, f32::MAX)
        }
    };
    Vec3::new(f(v.x), f(v.y), f(v.z))
}
