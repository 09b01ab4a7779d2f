//! The BSDF interface, in the spirit of pbrt-v4's `BxDF`: a material at one point, in a local
//! shading frame that has a tangent, answering `f`, `sample_f` and `pdf` together, so that an
//! integrator never evaluates, samples or weighs a lobe on its own.
//!
//! A [`Bsdf`] is made of the material's four parts, chosen by their luminance:
//!
//! - **diffuse** (`kd`), Lambert, sampled by the cosine;
//! - **glossy** (`ks`, `shininess`), the material's [`Lobe`], sampled by its power cosine
//!   (around the mirror direction for Phong, around the normal for the Blinn half vector);
//!   for a metallic-roughness material, the Lambert base and the GGX lobe of [`GltfBrdf`],
//!   the lobe sampled by its visible normals; for a measured material, its table (times
//!   `kd`), sampled half by the cosine and half by GGX's visible normals of the table's
//!   [fitted width](crate::measured::sampling_alpha), which the path tracer weighs against
//!   light sampling by multiple importance;
//! - **mirror** (`kr`), a perfect reflection;
//! - **glass** (`kt`, `ior`), a dielectric interface that reflects or refracts by Fresnel.
//!
//! `f` and `pdf` cover the first two, which have densities; the last two are delta lobes,
//! reached only through `sample_f` (or, for Whitted's deterministic split, through
//! [`Bsdf::specular_split`]). The textbook's local light loop, with the material's
//! normalised or classic form, is [`Bsdf::reflected`].
//!
//! Every vector is in world space, unit, pointing away from the surface, with the frame's
//! normal on the side `wo` arrived from. The WGSL twin (`rd_bsdf_f` in
//! [`WGSL`](crate::WGSL)) evaluates the same `f` on the GPU.
//!
//! ```
//! use glam::Vec3;
//! use radiant_scene::Material;
//! use radiant_shading::{Bsdf, ShadingFrame};
//!
//! let paper = Material::diffuse(Vec3::splat(0.8));
//! let bsdf = Bsdf::new(&paper, ShadingFrame::from_normal(Vec3::Z), Vec3::Z, true);
//! let (wo, wi) = (Vec3::Z, Vec3::new(0.6, 0.0, 0.8));
//! assert!((bsdf.f(wo, wi).x - 0.8 / std::f32::consts::PI).abs() < 1e-6);
//! assert!((bsdf.pdf(wo, wi) - 0.8 / std::f32::consts::PI).abs() < 1e-6);
//! let s = bsdf.sample_f(wo, 0.3, [0.25, 0.5]).unwrap();
//! assert!(s.wi.z > 0.0 && !s.kind.is_specular());
//! ```

use std::f32::consts::PI;

use glam::{Vec3, Vec4};
use radiant_scene::{Lobe, Material};

use crate::brdf::Family;
use crate::measured::ResolvedMaterial;
use crate::optics::{fresnel_dielectric, reflect, refract};
use crate::sampling::{basis, cosine_hemisphere};

/// An orthonormal frame at a shading point: tangent `t`, bitangent `b`, normal `n`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadingFrame {
    /// Unit tangent.
    pub t: Vec3,
    /// Unit bitangent, `n × t` (times the tangent's handedness).
    pub b: Vec3,
    /// Unit shading normal.
    pub n: Vec3,
}

impl ShadingFrame {
    /// A frame around unit `n` with an arbitrary (but continuous away from `−z`) tangent.
    pub fn from_normal(n: Vec3) -> Self {
        let (t, b) = basis(n);
        Self { t, b, n }
    }

    /// A frame around unit `n` whose tangent follows `tangent` (xyz, handedness in w, as
    /// glTF stores it), made orthogonal to `n`. A tangent (nearly) parallel to `n`, zero or
    /// not finite gives [`from_normal`](Self::from_normal)'s frame.
    pub fn from_normal_tangent(n: Vec3, tangent: Vec4) -> Self {
        let given = tangent.truncate();
        let t = given - n * n.dot(given);
        // Nearly parallel to the normal: what is left is rounding, not a direction.
        if !t.is_finite() || t.length_squared() <= 1e-8 * given.length_squared() {
            return Self::from_normal(n);
        }
        let t = t.normalize();
        let sign = if tangent.w < 0.0 { -1.0 } else { 1.0 };
        Self {
            t,
            b: n.cross(t) * sign,
            n,
        }
    }

    /// `v` in the frame's coordinates (`z` along the normal).
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.t), v.dot(self.b), v.dot(self.n))
    }

    /// A local vector back in world space.
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.t * v.x + self.b * v.y + self.n * v.z
    }
}

/// Which part of a BSDF a sample came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SampleKind {
    /// The Lambertian part.
    Diffuse,
    /// The glossy lobe.
    Glossy,
    /// A perfect reflection: the mirror part, or the glass part reflecting.
    SpecularReflection,
    /// The glass part refracting.
    SpecularTransmission,
}

impl SampleKind {
    /// Whether the direction was the only one possible (a delta lobe): no density, so no
    /// light sampling can meet it.
    pub fn is_specular(self) -> bool {
        matches!(
            self,
            SampleKind::SpecularReflection | SampleKind::SpecularTransmission
        )
    }
}

/// A sampled direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfSample {
    /// The incident direction, unit, world space.
    pub wi: Vec3,
    /// `f · |cos θᵢ| / pdf`: what the path's throughput is multiplied by.
    pub weight: Vec3,
    /// The density of `wi` (solid angle, including choosing the part); for a specular sample,
    /// the probability of choosing it.
    pub pdf: f32,
    /// Which part it came from.
    pub kind: SampleKind,
}

/// Whitted's deterministic split at a specular surface: the mirror direction with the weight
/// of everything reflected there, and the refracted direction with its weight, unless the
/// interface reflects totally.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpecularSplit {
    /// The mirror direction, kept above the geometric surface.
    pub reflection: Vec3,
    /// `kr + kt·F` (or `kr + kt` under total internal reflection).
    pub reflection_weight: Vec3,
    /// The refracted direction and `kt·(1 − F)`.
    pub transmission: Option<(Vec3, Vec3)>,
}

use crate::color::weight as luminance;

/// A material's BSDF at one shading point.
#[derive(Clone, Copy, Debug)]
pub struct Bsdf<'m> {
    material: &'m Material,
    frame: ShadingFrame,
    /// The geometric normal, on the frame normal's side.
    ng: Vec3,
    /// Whether the ray arrived at the front side (for the glass part's relative IOR).
    front: bool,
    /// The material's BRDF family, made once.
    family: Family<'m>,
    diffuse: f32,
    glossy: f32,
    mirror: f32,
    glass: f32,
    total: f32,
}

impl<'m> Bsdf<'m> {
    /// The BSDF of `material` at a point with shading `frame` and geometric normal `ng`, both
    /// on the side the ray came from; `front` says whether that is the front side. A measured
    /// material needs its table ([`ResolvedMaterial::new`]); without it, it has only its delta
    /// parts.
    pub fn new(
        material: impl Into<ResolvedMaterial<'m>>,
        frame: ShadingFrame,
        ng: Vec3,
        front: bool,
    ) -> Self {
        let resolved = material.into();
        let material = resolved.material;
        let family = Family::of(resolved);
        let (diffuse, glossy) = family.weights();
        let (mirror, glass) = (luminance(material.kr), luminance(material.kt));
        Self {
            material,
            frame,
            ng,
            front,
            family,
            diffuse,
            glossy,
            mirror,
            glass,
            total: diffuse + glossy + mirror + glass,
        }
    }

    /// The shading frame.
    pub fn frame(&self) -> &ShadingFrame {
        &self.frame
    }

    /// The glossy lobe's shape, for an empirical material.
    pub fn lobe(&self) -> Option<Lobe> {
        self.material.lobe()
    }

    /// Whether the BSDF reflects nothing at all.
    pub fn is_black(&self) -> bool {
        self.total <= 0.0
    }

    /// Whether it has a part with a density (diffuse or glossy), which light sampling can
    /// reach.
    pub fn has_density(&self) -> bool {
        self.diffuse + self.glossy > 0.0
    }

    /// Whether it has a delta part (mirror or glass).
    pub fn has_specular(&self) -> bool {
        self.mirror + self.glass > 0.0
    }

    /// The normalised BRDF of the parts with a density, per channel, 1/sr; zero when either
    /// direction is below the shading surface.
    pub fn f(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        // `brdf`'s answer, from the family made once in `new`.
        let n = self.frame.n;
        if n.dot(wi) <= 0.0 || n.dot(wo) <= 0.0 {
            return Vec3::ZERO;
        }
        self.family.f(n, wi, wo)
    }

    /// The density with which [`sample_f`](Self::sample_f) picks `wi`, choosing the part
    /// included; zero below the shading surface.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if self.total <= 0.0 {
            return 0.0;
        }
        let n = self.frame.n;
        let cos = n.dot(wi);
        if cos <= 0.0 {
            return 0.0;
        }
        let pd = cos / PI;
        // A lobe of weight zero is not evaluated.
        if self.glossy <= 0.0 {
            return self.diffuse * pd / self.total;
        }
        let pg = self.family.lobe_pdf(&self.frame, wo, wi);
        (self.diffuse * pd + self.glossy * pg) / self.total
    }

    /// Samples an incident direction for `wo`: `uc` chooses the part, `u` the direction within
    /// it. `None` where the sample is lost (below the surface, or a BSDF that reflects
    /// nothing), which ends a path.
    pub fn sample_f(&self, wo: Vec3, uc: f32, u: [f32; 2]) -> Option<BsdfSample> {
        if self.total <= 0.0 {
            return None;
        }
        let n = self.frame.n;
        let pick = uc * self.total;
        if pick < self.diffuse + self.glossy {
            let (wi, kind) = if pick < self.diffuse {
                (cosine_hemisphere(n, u[0], u[1]), SampleKind::Diffuse)
            } else {
                (self.sample_glossy(wo, u), SampleKind::Glossy)
            };
            let pdf = self.pdf(wo, wi);
            let cos = n.dot(wi);
            if pdf <= 0.0 || cos <= 0.0 || self.ng.dot(wi) <= 0.0 {
                return None;
            }
            return Some(BsdfSample {
                wi,
                weight: self.f(wo, wi) * (cos / pdf),
                pdf,
                kind,
            });
        }
        if pick < self.diffuse + self.glossy + self.mirror {
            return Some(BsdfSample {
                wi: self.mirror_direction(wo),
                weight: self.material.kr * (self.total / self.mirror),
                pdf: self.mirror / self.total,
                kind: SampleKind::SpecularReflection,
            });
        }
        // Glass: refract with probability 1 − F, else reflect; the Fresnel factor cancels.
        let (f, t) = self.fresnel(wo);
        let (wi, kind) = match t {
            Some(t) if u[0] >= f => (t, SampleKind::SpecularTransmission),
            _ => (reflect(-wo, n), SampleKind::SpecularReflection),
        };
        Some(BsdfSample {
            wi,
            weight: self.material.kt * (self.total / self.glass),
            pdf: self.glass / self.total,
            kind,
        })
    }

    /// A direction from the glossy lobe alone: its power cosine, GGX's visible normals, or
    /// (for a measured table) the mixture of the cosine and fitted visible normals.
    fn sample_glossy(&self, wo: Vec3, u: [f32; 2]) -> Vec3 {
        self.family.sample_lobe(&self.frame, wo, u)
    }

    /// The textbook's local model for one light of irradiance `e_light` (at normal incidence)
    /// from `wi`: the material's normalised or classic form (see [`reflected`](crate::reflected)). Unlike
    /// [`f`](Self::f) it does not require `wo` above the surface.
    pub fn reflected(&self, wo: Vec3, wi: Vec3, e_light: Vec3) -> Vec3 {
        self.family
            .reflected_split(self.frame.n, wi, wo, e_light)
            .at(self.material.kd)
    }

    /// Whitted's split of the delta parts for `wo`: everything reflected goes to the mirror
    /// direction, the refracted rest through the interface.
    pub fn specular_split(&self, wo: Vec3) -> SpecularSplit {
        let m = self.material;
        let mut reflection_weight = m.kr;
        let mut transmission = None;
        if m.kt.max_element() > 0.0 {
            let (f, t) = self.fresnel(wo);
            match t {
                Some(t) => {
                    reflection_weight += m.kt * f;
                    transmission = Some((t, m.kt * (1.0 - f)));
                }
                None => reflection_weight += m.kt,
            }
        }
        SpecularSplit {
            reflection: self.mirror_direction(wo),
            reflection_weight,
            transmission,
        }
    }

    /// The mirror direction about the shading normal, or about the geometric normal where
    /// the shading normal would send it below the surface.
    fn mirror_direction(&self, wo: Vec3) -> Vec3 {
        let r = reflect(-wo, self.frame.n);
        if r.dot(self.ng) > 0.0 {
            r
        } else {
            reflect(-wo, self.ng)
        }
    }

    /// The glass part's Fresnel reflectance for `wo`, and the refracted direction unless the
    /// interface reflects totally (or refraction would leave on the wrong side).
    fn fresnel(&self, wo: Vec3) -> (f32, Option<Vec3>) {
        let n = self.frame.n;
        let ior = self.material.ior;
        let eta_rel = if self.front { 1.0 / ior } else { ior };
        let cos_i = wo.dot(n).clamp(0.0, 1.0);
        let f = fresnel_dielectric(cos_i, 1.0 / eta_rel);
        let t = refract(-wo, n, eta_rel).filter(|t| t.dot(self.ng) < 0.0);
        (f, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::GltfBrdf;
    use crate::brdf::brdf;

    fn unit(x: f32, y: f32, z: f32) -> Vec3 {
        Vec3::new(x, y, z).normalize()
    }

    #[test]
    fn frames_are_orthonormal_and_follow_the_tangent() {
        let n = unit(0.2, -0.3, 0.9);
        let f = ShadingFrame::from_normal_tangent(n, Vec4::new(1.0, 0.0, 0.0, -1.0));
        for (a, b) in [(f.t, f.b), (f.t, f.n), (f.b, f.n)] {
            assert!(a.dot(b).abs() < 1e-6);
        }
        assert!(f.t.x > 0.9, "the tangent keeps its direction: {}", f.t);
        assert!((f.b - -n.cross(f.t)).length() < 1e-6, "handedness −1");
        let v = unit(0.3, 0.4, 0.5);
        assert!((f.to_world(f.to_local(v)) - v).length() < 1e-6);
        // A tangent along the normal, or none, falls back to the normal's own frame.
        let g = ShadingFrame::from_normal_tangent(n, n.extend(1.0));
        assert_eq!(g, ShadingFrame::from_normal(n));
        let h = ShadingFrame::from_normal_tangent(n, Vec4::new(f32::NAN, 0.0, 0.0, 1.0));
        assert_eq!(h, ShadingFrame::from_normal(n));
    }

    /// `sample_f` draws directions with the density `pdf` reports: the estimate of
    /// `∫ f cos dω` by importance sampling equals the one by uniform hemisphere sampling.
    #[test]
    fn sample_f_is_distributed_as_pdf_says() {
        // A measured table: the glTF BRDF of a rough plastic, tabulated.
        let plastic = Material::metallic_roughness(Vec3::new(0.1, 0.2, 0.8), 0.0, 0.4);
        let g = GltfBrdf::of(&plastic).unwrap();
        let table = crate::measured::tabulate([16, 16, 8], |n, wi, wo| g.f(n, wi, wo)).unwrap();
        let mut tables = radiant_scene::Assets::new();
        let measured = Material::measured(tables.insert(table.clone()));
        let materials = [
            Material::phong(Vec3::splat(0.3), Vec3::splat(0.5), 40.0),
            Material::blinn_phong(Vec3::splat(0.3), Vec3::splat(0.5), 40.0),
            Material::metallic_roughness(Vec3::new(1.0, 0.78, 0.34), 1.0, 0.3),
            Material::metallic_roughness(Vec3::new(0.1, 0.2, 0.8), 0.0, 0.5),
            Material::metallic_roughness(Vec3::splat(0.6), 0.5, 0.8),
            lambertian_gltf(),
            measured,
        ];
        for m in materials {
            let lobe = m.lobe();
            let n = Vec3::Z;
            let resolved = ResolvedMaterial::new(&m, Some(&table));
            let bsdf = Bsdf::new(resolved, ShadingFrame::from_normal(n), n, true);
            let wo = unit(0.5, 0.1, 0.8);
            let k = 512;
            let (mut importance, mut uniform) = (0.0f64, 0.0f64);
            for i in 0..k {
                for j in 0..k {
                    let u = [(i as f32 + 0.5) / k as f32, (j as f32 + 0.5) / k as f32];
                    let uc = ((i * 7 + j * 13) % k) as f32 / k as f32;
                    if let Some(s) = bsdf.sample_f(wo, uc, u) {
                        importance += s.weight.x as f64;
                    }
                    // Uniform hemisphere: z = u0, pdf 1/2π.
                    let z = u[0];
                    let r = (1.0 - z * z).max(0.0).sqrt();
                    let phi = std::f32::consts::TAU * u[1];
                    let wi = Vec3::new(r * phi.cos(), r * phi.sin(), z);
                    uniform += (bsdf.f(wo, wi).x * z * std::f32::consts::TAU) as f64;
                }
            }
            let (a, b) = (importance / (k * k) as f64, uniform / (k * k) as f64);
            assert!(
                (a - b).abs() < 3e-3 * b.max(0.1),
                "{lobe:?} {:?}: {a} vs {b}",
                m.brdf
            );
        }
    }

    /// A metallic-roughness material with `KHR_materials_specular`'s factor at zero, as the
    /// shared Cornell box's walls are: Lambert's term alone.
    fn lambertian_gltf() -> Material {
        let mut m = Material::metallic_roughness(Vec3::new(0.7, 0.3, 0.2), 0.0, 1.0);
        if let radiant_scene::Brdf::Gltf(p) = &mut m.brdf {
            p.specular = 0.0;
        }
        m
    }

    #[test]
    fn f_is_the_brdf_and_a_lambertian_one_samples_only_the_cosine() {
        let materials = [
            lambertian_gltf(),
            Material::metallic_roughness(Vec3::new(0.1, 0.2, 0.8), 0.0, 0.5),
            Material::metallic_roughness(Vec3::new(1.0, 0.78, 0.34), 1.0, 0.3),
            Material::phong(Vec3::splat(0.3), Vec3::splat(0.5), 40.0),
        ];
        let mut rng = 0x2545_f491u32;
        let mut next = || {
            rng ^= rng << 13;
            rng ^= rng >> 17;
            rng ^= rng << 5;
            rng as f32 / 4_294_967_296.0
        };
        for m in &materials {
            let n = unit(0.2, -0.3, 0.9);
            let bsdf = Bsdf::new(m, ShadingFrame::from_normal(n), n, true);
            for _ in 0..2000 {
                let wo = unit(next() - 0.5, next() - 0.5, next() - 0.3);
                let wi = unit(next() - 0.5, next() - 0.5, next() - 0.3);
                // Bit for bit what the shared BRDF function computes.
                assert_eq!(bsdf.f(wo, wi), brdf(m, n, wi, wo), "{m:?}");
            }
        }
        // The Lambertian one: every sample is a cosine sample, weighted by its albedo.
        let m = lambertian_gltf();
        let bsdf = Bsdf::new(&m, ShadingFrame::from_normal(Vec3::Z), Vec3::Z, true);
        for _ in 0..1000 {
            let wo = unit(next() - 0.5, next() - 0.5, next() + 0.05);
            if let Some(s) = bsdf.sample_f(wo, next(), [next(), next()]) {
                assert_eq!(s.kind, SampleKind::Diffuse);
                assert!((s.pdf - s.wi.z / PI).abs() < 1e-6);
                assert!(
                    (s.weight - m.kd).abs().max_element() < 1e-5,
                    "{:?}",
                    s.weight
                );
            }
        }
    }

    #[test]
    fn delta_parts_are_chosen_by_weight_and_carry_their_colour() {
        let m = Material {
            kd: Vec3::ZERO,
            kr: Vec3::new(0.8, 0.4, 0.2),
            ..Material::default()
        };
        let n = Vec3::Z;
        let bsdf = Bsdf::new(&m, ShadingFrame::from_normal(n), n, true);
        let wo = unit(0.6, 0.0, 0.8);
        let s = bsdf.sample_f(wo, 0.5, [0.5, 0.5]).unwrap();
        assert_eq!(s.kind, SampleKind::SpecularReflection);
        assert!((s.wi - unit(-0.6, 0.0, 0.8)).length() < 1e-6);
        assert_eq!(s.weight, m.kr);
        assert_eq!(s.pdf, 1.0);
        assert_eq!(bsdf.f(wo, s.wi), Vec3::ZERO, "a delta part has no f");
        assert_eq!(bsdf.pdf(wo, s.wi), 0.0, "nor a density");

        let glass = Material {
            kd: Vec3::ZERO,
            kt: Vec3::ONE,
            ior: 1.5,
            ..Material::default()
        };
        let bsdf = Bsdf::new(&glass, ShadingFrame::from_normal(n), n, true);
        let split = bsdf.specular_split(wo);
        let (t, tw) = split.transmission.expect("glass refracts from outside");
        assert!(t.z < 0.0);
        assert!(
            (split.reflection_weight + tw - Vec3::ONE)
                .abs()
                .max_element()
                < 1e-6
        );
        let refracted = bsdf.sample_f(wo, 0.5, [0.99, 0.5]).unwrap();
        assert_eq!(refracted.kind, SampleKind::SpecularTransmission);
        assert_eq!(refracted.wi, t);
        let reflected = bsdf.sample_f(wo, 0.5, [0.0, 0.5]).unwrap();
        assert_eq!(reflected.kind, SampleKind::SpecularReflection);
    }

    #[test]
    fn a_black_bsdf_samples_nothing() {
        let m = Material {
            kd: Vec3::ZERO,
            ..Material::default()
        };
        let bsdf = Bsdf::new(&m, ShadingFrame::from_normal(Vec3::Z), Vec3::Z, true);
        assert!(bsdf.is_black());
        assert_eq!(bsdf.sample_f(Vec3::Z, 0.5, [0.5, 0.5]), None);
        assert_eq!(bsdf.pdf(Vec3::Z, Vec3::Z), 0.0);
    }
}
