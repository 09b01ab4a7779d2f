//! The glTF 2.0 metallic-roughness BRDF, exactly as the specification's appendix B writes it,
//! with `KHR_materials_ior` and `KHR_materials_specular`; and the GGX visible-normal sampling
//! the path tracer draws it with.
//!
//! With `α = roughness²`, `D` the GGX (Trowbridge-Reitz) distribution and `V` the
//! height-correlated Smith visibility (`G / (4|n·l||n·v|)`):
//!
//! ```text
//! specular   = V · D
//! metal      = (base + (1 − base)(1 − |v·h|)⁵) · specular
//! fr         = f0 + (1 − f0)(1 − |v·h|)⁵,   f0 = min(((ior − 1)/(ior + 1))² · specular_color, 1)
//! dielectric = (1 − s · max(fr)) · base/π + s · fr · specular       (s = specularFactor)
//! f          = mix(dielectric, metal, metallic)
//! ```
//!
//! Without the extensions (`ior` 1.5, `s` 1, colour 1) `f0 = 0.04` and the dielectric is
//! `mix(base/π, specular, fr)`, the core specification's `fresnel_mix`.
//!
//! `α` is kept at or above [`MIN_ALPHA`]: at `α = 0` the lobe is a delta that no light of
//! finite size meets, and `D` would divide by zero.

use std::f32::consts::PI;

use glam::Vec3;
use radiant_scene::{Material, MetallicRoughness};

use crate::bsdf::ShadingFrame;
use crate::optics::{reflect, schlick_f0};

mod albedo;

pub use albedo::{AMBIENT_TABLE_SIZE, AmbientTable};

/// The smallest GGX `α` evaluated (roughness ≈ 0.03).
pub const MIN_ALPHA: f32 = 1e-3;

/// GGX `α = roughness²`, kept at or above [`MIN_ALPHA`].
pub fn ggx_alpha(roughness: f32) -> f32 {
    (roughness * roughness).max(MIN_ALPHA)
}

/// The GGX normal distribution `D(h) = α² / (π ((n·h)²(α² − 1) + 1)²)` for `n·h > 0`, else 0.
pub fn ggx_d(alpha: f32, n_h: f32) -> f32 {
    if n_h <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let t = n_h * n_h * (a2 - 1.0) + 1.0;
    a2 / (PI * t * t)
}

/// The height-correlated Smith visibility `V = G₂ / (4 |n·l| |n·v|)` of GGX:
/// `0.5 / (n·l·√((n·v)²(1 − α²) + α²) + n·v·√((n·l)²(1 − α²) + α²))`, with both cosines
/// clamped to `[0, 1]`.
pub fn smith_v(alpha: f32, n_l: f32, n_v: f32) -> f32 {
    let (n_l, n_v) = (n_l.clamp(0.0, 1.0), n_v.clamp(0.0, 1.0));
    let a2 = alpha * alpha;
    let gv = n_l * (n_v * n_v * (1.0 - a2) + a2).sqrt();
    let gl = n_v * (n_l * n_l * (1.0 - a2) + a2).sqrt();
    let sum = gv + gl;
    if sum <= 0.0 { 0.0 } else { 0.5 / sum }
}

/// Smith's masking `G₁(v) = 2 n·v / (n·v + √(α² + (1 − α²)(n·v)²))` of GGX.
pub fn smith_g1(alpha: f32, n_v: f32) -> f32 {
    if n_v <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    2.0 * n_v / (n_v + (a2 + (1.0 - a2) * n_v * n_v).sqrt())
}

/// A metallic-roughness material's BRDF, with everything that depends only on the material
/// worked out once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GltfBrdf {
    /// The base colour.
    pub base: Vec3,
    /// Metalness.
    pub metallic: f32,
    /// GGX `α` (see [`ggx_alpha`]).
    pub alpha: f32,
    /// The dielectric's Fresnel reflectance at normal incidence.
    pub f0: Vec3,
    /// `KHR_materials_specular`'s weight of the dielectric's specular layer.
    pub specular: f32,
}

impl GltfBrdf {
    /// The BRDF of base colour `base`, parameters `p` and dielectric index `ior`.
    pub fn new(base: Vec3, p: &MetallicRoughness, ior: f32) -> Self {
        let f0 = (p.specular_color * schlick_f0(ior.max(0.0))).min(Vec3::ONE);
        Self {
            base,
            metallic: p.metallic.clamp(0.0, 1.0),
            alpha: ggx_alpha(p.roughness.clamp(0.0, 1.0)),
            f0,
            specular: p.specular.clamp(0.0, 1.0),
        }
    }

    /// The BRDF of a material, if it is a [`Brdf::Gltf`](radiant_scene::Brdf) one.
    pub fn of(material: &Material) -> Option<Self> {
        material
            .metallic_roughness_params()
            .map(|p| Self::new(material.kd, p, material.ior))
    }

    /// `f` per channel, 1/sr, from the four cosines of unit `n`, `l`, `v` and the half vector
    /// `h`: zero for `n·l ≤ 0`; `n·v` is clamped to `[0, 1]`, so a raster pass may evaluate
    /// it at a vertex that faces away from the eye.
    pub fn eval(&self, n_l: f32, n_v: f32, n_h: f32, v_h: f32) -> Vec3 {
        self.eval_split(n_l, n_v, n_h, v_h).at(self.base)
    }

    /// [`eval`](Self::eval) as an affine function of the base colour: `f = base ⊙ scale +
    /// offset`, with neither part depending on the base colour (the metal's Schlick term and
    /// the dielectric's Lambert term are linear in it). This is where the module's formula is
    /// written; `eval` applies it to the material's own base colour. A raster pass that evaluates lighting
    /// per vertex uses it to multiply a texture's base colour in per pixel.
    pub fn eval_split(&self, n_l: f32, n_v: f32, n_h: f32, v_h: f32) -> BaseSplit {
        if n_l <= 0.0 {
            return BaseSplit::ZERO;
        }
        if self.is_lambertian() {
            // What the formula below gives with m = 0 and no specular layer, without the lobe.
            return BaseSplit {
                scale: Vec3::splat(1.0 / PI),
                offset: Vec3::ZERO,
            };
        }
        let spec = smith_v(self.alpha, n_l, n_v) * ggx_d(self.alpha, n_h);
        let schlick = (1.0 - v_h.abs().min(1.0)).powi(5);
        let fr = self.f0 + (Vec3::ONE - self.f0) * schlick;
        let m = self.metallic;
        let scale =
            (1.0 - m) * (1.0 - self.specular * fr.max_element()) / PI + m * (1.0 - schlick) * spec;
        let offset = fr * ((1.0 - m) * self.specular * spec) + Vec3::splat(m * schlick * spec);
        BaseSplit {
            scale: Vec3::splat(scale),
            offset,
        }
    }

    /// `f(l, v)` for unit world vectors around unit normal `n` (see [`eval`](Self::eval)).
    pub fn f(&self, n: Vec3, l: Vec3, v: Vec3) -> Vec3 {
        let h = (l + v).normalize_or_zero();
        self.eval(n.dot(l), n.dot(v), n.dot(h), v.dot(h))
    }

    /// One light's reflected radiance as an affine function of the base colour: zero for
    /// `n·l ≤ 0`, [`eval_split`](Self::eval_split) times `E·(n·l)` otherwise; `v` may be below
    /// the surface (its `n·v` is clamped at 0).
    pub fn reflected_split(&self, n: Vec3, l: Vec3, v: Vec3, e_light: Vec3) -> BaseSplit {
        let cos_l = n.dot(l);
        if cos_l <= 0.0 {
            return BaseSplit::ZERO;
        }
        let h = (l + v).normalize_or_zero();
        self.eval_split(cos_l, n.dot(v), n.dot(h), v.dot(h)) * (e_light * cos_l)
    }

    /// The density with which [`sample`](Self::sample) picks `wi` for `wo` (world space,
    /// about the frame's normal): [`visible_normal_pdf`].
    pub fn pdf(&self, frame: &ShadingFrame, wo: Vec3, wi: Vec3) -> f32 {
        visible_normal_pdf(frame.to_local(wo), frame.to_local(wi), self.alpha)
    }

    /// A direction from the specular lobe for `wo`: the mirror of `wo` about a visible normal
    /// ([`sample_visible_normal`]); below the surface (`−n`) when `wo` is.
    pub fn sample(&self, frame: &ShadingFrame, wo: Vec3, u: [f32; 2]) -> Vec3 {
        let wo_local = frame.to_local(wo);
        if wo_local.z <= 0.0 {
            return -frame.n;
        }
        let h = frame.to_world(sample_visible_normal(wo_local, self.alpha, u));
        reflect(-wo, h)
    }

    /// Whether the BRDF is Lambert's term alone: no metal, and no dielectric specular layer
    /// (a `KHR_materials_specular` factor of zero). Then [`eval`](Self::eval) is `base/π`
    /// wherever `n·l > 0` (what the general formula gives, without evaluating a lobe of
    /// weight zero), and [`specular_weight`](Self::specular_weight) is 0.
    pub fn is_lambertian(&self) -> bool {
        self.metallic == 0.0 && self.specular == 0.0
    }

    /// The share of light the Lambertian term can carry, for choosing between sampling it
    /// and the specular lobe: the base colour's luminance times `1 − metallic`.
    pub fn diffuse_weight(&self) -> f32 {
        luminance(self.base) * (1.0 - self.metallic)
    }

    /// The specular lobe's share: the luminance of its reflectance at normal incidence, at
    /// least 0.05 because every Schlick term rises to 1 at grazing angles; 0 for a
    /// [Lambertian](Self::is_lambertian) BRDF, which has no lobe.
    pub fn specular_weight(&self) -> f32 {
        if self.is_lambertian() {
            return 0.0;
        }
        let f0 = (self.f0 * self.specular).lerp(self.base, self.metallic);
        luminance(f0).max(0.05)
    }
}

/// A value affine in the base colour: `base ⊙ scale + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseSplit {
    /// What the base colour is multiplied by.
    pub scale: Vec3,
    /// What does not depend on it.
    pub offset: Vec3,
}

impl BaseSplit {
    /// Nothing at all.
    pub const ZERO: BaseSplit = BaseSplit {
        scale: Vec3::ZERO,
        offset: Vec3::ZERO,
    };

    /// The value for base colour `base`.
    pub fn at(&self, base: Vec3) -> Vec3 {
        base * self.scale + self.offset
    }
}

impl std::ops::Add for BaseSplit {
    type Output = BaseSplit;
    fn add(self, o: BaseSplit) -> BaseSplit {
        BaseSplit {
            scale: self.scale + o.scale,
            offset: self.offset + o.offset,
        }
    }
}

impl std::ops::Mul<Vec3> for BaseSplit {
    type Output = BaseSplit;
    fn mul(self, k: Vec3) -> BaseSplit {
        BaseSplit {
            scale: self.scale * k,
            offset: self.offset * k,
        }
    }
}

use crate::color::weight as luminance;

/// A GGX visible normal for local `wo` (`z` the normal, `wo.z > 0`), Heitz 2018, "Sampling
/// the GGX Distribution of Visible Normals". Its density is
/// `G₁(wo) · max(0, wo·h) · D(h) / wo.z`.
pub fn sample_visible_normal(wo: Vec3, alpha: f32, u: [f32; 2]) -> Vec3 {
    // The view direction in the hemisphere configuration (α stretched to 1).
    let vh = Vec3::new(alpha * wo.x, alpha * wo.y, wo.z).normalize();
    let len2 = vh.x * vh.x + vh.y * vh.y;
    let t1 = if len2 > 0.0 {
        Vec3::new(-vh.y, vh.x, 0.0) / len2.sqrt()
    } else {
        Vec3::X
    };
    let t2 = vh.cross(t1);
    let r = u[0].sqrt();
    let phi = 2.0 * PI * u[1];
    let p1 = r * phi.cos();
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * r * phi.sin();
    let nh = t1 * p1 + t2 * p2 + vh * (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
    Vec3::new(alpha * nh.x, alpha * nh.y, nh.z.max(0.0)).normalize()
}

/// The density of `wi = reflect(−wo, h)` with `h` drawn by [`sample_visible_normal`], in local
/// coordinates: `D(h) · G₁(wo) / (4 wo.z)`; zero when either direction is below the surface.
pub fn visible_normal_pdf(wo: Vec3, wi: Vec3, alpha: f32) -> f32 {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return 0.0;
    }
    let h = (wo + wi).normalize_or_zero();
    if h == Vec3::ZERO {
        return 0.0;
    }
    ggx_d(alpha, h.z) * smith_g1(alpha, wo.z) / (4.0 * wo.z)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn dir(theta: f32, phi: f32) -> Vec3 {
        Vec3::new(
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            theta.cos(),
        )
    }

    /// `∫ f cos dω`, the directional albedo, by two deterministic stratified rules combined
    /// with the balance heuristic: light directions drawn by the cosine, and half vectors drawn
    /// by `D(h) n·h` (not by the visible normals, whose sampler another test checks), so both
    /// the broad base and a narrow lobe are resolved.
    pub(crate) fn albedo(b: &GltfBrdf, wo: Vec3) -> Vec3 {
        let k = 300;
        let pdf_cos = |wi: Vec3| wi.z.max(0.0) / PI;
        let pdf_d = |wi: Vec3| {
            let h = (wi + wo).normalize();
            let v_h = wo.dot(h);
            if v_h <= 0.0 {
                return 0.0;
            }
            ggx_d(b.alpha, h.z) * h.z / (4.0 * v_h)
        };
        let mut sum = glam::DVec3::ZERO;
        for i in 0..k {
            for j in 0..k {
                let (u0, u1) = ((i as f32 + 0.5) / k as f32, (j as f32 + 0.5) / k as f32);
                let phi = 2.0 * PI * u1;
                let from_cos = dir(u0.sqrt().acos(), phi);
                // D(h) n·h sampling: tan²θ = α² u / (1 − u).
                let theta_h = (b.alpha * (u0 / (1.0 - u0)).sqrt()).atan();
                let h = dir(theta_h, phi);
                let from_d = (wo.dot(h) > 0.0).then(|| 2.0 * wo.dot(h) * h - wo);
                for wi in std::iter::once(from_cos).chain(from_d) {
                    if wi.z <= 0.0 {
                        continue;
                    }
                    let p = pdf_cos(wi) + pdf_d(wi);
                    if p > 0.0 {
                        sum += (b.f(Vec3::Z, wi, wo) * wi.z / p).as_dvec3();
                    }
                }
            }
        }
        (sum / (k * k) as f64).as_vec3()
    }

    #[test]
    fn the_distribution_is_normalised() {
        // ∫ D(h) (n·h) dω = 1 for every α.
        for alpha in [0.05f32, 0.2, 0.5, 1.0] {
            let n = 400_000;
            let mut sum = 0.0f64;
            for i in 0..n {
                let c = (i as f64 + 0.5) / n as f64;
                sum += ggx_d(alpha, c as f32) as f64 * c;
            }
            let integral = sum * 2.0 * std::f64::consts::PI / n as f64;
            assert!((integral - 1.0).abs() < 2e-3, "α {alpha}: {integral}");
        }
    }

    /// The white furnace. The specular layer alone (a black base colour, so the dielectric's
    /// Lambert term is zero) never reflects more than it receives, for every metalness,
    /// roughness and angle, and nor does a white metal. A white dielectric does, by up to
    /// 64 % at grazing view: appendix B weights its Lambert term by `1 − F(v·h)`, which
    /// for most light directions is larger than `1 − F(n·v)`, the share the specular layer
    /// leaves. That is the specified BRDF, so it is checked, not changed: at most 2 % above 1
    /// up to 60° from the normal, and never above `1 + F(n·v)`.
    #[test]
    fn white_furnace_bounds_the_albedo() {
        for metallic in [0.0, 0.25, 0.5, 0.75, 1.0] {
            for roughness in [0.05, 0.3, 0.5, 0.8, 1.0] {
                let p = MetallicRoughness {
                    metallic,
                    roughness,
                    ..MetallicRoughness::default()
                };
                for theta in [0.0f32, 0.5, 1.0, 1.3, 1.5] {
                    let wo = dir(theta, 0.3);
                    let case = format!("metallic {metallic} roughness {roughness} θ {theta}");
                    let layer = albedo(&GltfBrdf::new(Vec3::ZERO, &p, 1.5), wo);
                    assert!(layer.max_element() <= 1.0 + 2e-3, "{case}: layer {layer}");
                    let white = albedo(&GltfBrdf::new(Vec3::ONE, &p, 1.5), wo).x;
                    let schlick = 0.04 + 0.96 * (1.0 - wo.z).powi(5);
                    let bound = if metallic == 1.0 {
                        1.0 + 2e-3
                    } else if theta <= 1.05 {
                        1.02
                    } else {
                        1.0 + schlick
                    };
                    assert!(white <= bound, "{case}: white {white} > {bound}");
                    // Single-scattering GGX loses energy at high roughness, but not all: a
                    // white metal of roughness 1 seen along the normal keeps 1 − ln 2.
                    assert!(white > 0.3, "{case}: white {white}");
                }
            }
        }
    }

    /// At `α = 1`, `D = 1/π` and `V = 1/(2(n·l + n·v))`: a white metal seen along the normal
    /// reflects `∫₀¹ μ/(1 + μ) dμ = 1 − ln 2`.
    #[test]
    fn roughest_white_metal_keeps_one_minus_ln_2() {
        let b = GltfBrdf::new(Vec3::ONE, &MetallicRoughness::default(), 1.5);
        let a = albedo(&b, Vec3::Z).x;
        let want = 1.0 - 2f32.ln();
        assert!((a - want).abs() < 1e-3, "{a} vs {want}");
    }

    #[test]
    fn a_brdf_without_metal_or_specular_layer_is_lambert_s_term() {
        let params = |specular: f32| MetallicRoughness {
            metallic: 0.0,
            roughness: 0.6,
            specular,
            specular_color: Vec3::ONE,
        };
        let base = Vec3::new(0.7, 0.3, 0.2);
        let lambert = GltfBrdf::new(base, &params(0.0), 1.5);
        let barely = GltfBrdf::new(base, &params(1e-6), 1.5);
        assert!(lambert.is_lambertian() && !barely.is_lambertian());
        assert_eq!(lambert.specular_weight(), 0.0);
        for (n_l, n_v, n_h, v_h) in [
            (0.9, 0.8, 0.99, 0.9),
            (0.1, 0.95, 0.6, 0.3),
            (0.5, 0.0, 0.7, 0.05),
        ] {
            let f = lambert.eval(n_l, n_v, n_h, v_h);
            assert_eq!(f, base * (1.0 / PI));
            // The general formula tends to it as the layer vanishes.
            let g = barely.eval(n_l, n_v, n_h, v_h);
            assert!(((g - f) / f).abs().max_element() < 1e-5, "{g} vs {f}");
        }
        assert_eq!(lambert.eval(-0.1, 0.5, 0.5, 0.5), Vec3::ZERO);
    }

    #[test]
    fn the_split_in_the_base_colour_is_the_brdf() {
        for (metallic, roughness, specular) in [(0.0, 0.5, 1.0), (1.0, 0.3, 1.0), (0.4, 0.8, 0.6)] {
            let p = MetallicRoughness {
                metallic,
                roughness,
                specular,
                specular_color: Vec3::new(1.0, 0.8, 0.6),
            };
            for base in [Vec3::ZERO, Vec3::new(0.9, 0.5, 0.1), Vec3::ONE] {
                let b = GltfBrdf::new(base, &p, 1.4);
                for (nl, nv, nh, vh) in [(0.9, 0.7, 0.95, 0.8), (0.2, 0.9, 0.6, 0.3)] {
                    let whole = b.eval(nl, nv, nh, vh);
                    let split = b.eval_split(nl, nv, nh, vh).at(base);
                    assert!(
                        (whole - split).abs().max_element() < 1e-5 * whole.max_element().max(1.0)
                    );
                }
            }
        }
    }

    #[test]
    fn rough_dielectric_without_specular_is_lambert() {
        let p = MetallicRoughness {
            metallic: 0.0,
            roughness: 1.0,
            specular: 0.0,
            specular_color: Vec3::ONE,
        };
        let b = GltfBrdf::new(Vec3::new(0.2, 0.4, 0.6), &p, 1.5);
        let f = b.f(Vec3::Z, dir(0.4, 0.0), dir(0.9, 2.0));
        assert!((f - b.base / PI).abs().max_element() < 1e-7, "{f}");
    }

    #[test]
    fn visible_normals_are_drawn_with_their_density() {
        // E[g(wi) / pdf(wi)] over VNDF samples equals ∫ g dω over the hemisphere, for g = 1 on
        // the part of the hemisphere the lobe reaches: compare with the lobe's own integral.
        for alpha in [0.1f32, 0.4, 0.9] {
            let wo = dir(0.7, 0.2);
            let k = 400;
            let mut total_pdf_mass = 0.0f64;
            for i in 0..k {
                for j in 0..k {
                    let u = [(i as f32 + 0.5) / k as f32, (j as f32 + 0.5) / k as f32];
                    let h = sample_visible_normal(wo, alpha, u);
                    let wi = 2.0 * wo.dot(h) * h - wo;
                    if wi.z > 0.0 {
                        // Estimate ∫ pdf² / pdf … simply count the samples above the
                        // surface: their share is ∫_{wi.z > 0} pdf dω.
                        total_pdf_mass += 1.0;
                    }
                }
            }
            let share = total_pdf_mass / (k * k) as f64;
            // The same share by integrating visible_normal_pdf over the hemisphere.
            let (nt, np) = (600, 300);
            let mut integral = 0.0f64;
            for i in 0..nt {
                let c = (i as f32 + 0.5) / nt as f32;
                for j in 0..np {
                    let phi = (j as f32 + 0.5) / np as f32 * 2.0 * PI;
                    integral += visible_normal_pdf(wo, dir(c.acos(), phi), alpha) as f64;
                }
            }
            integral *= 2.0 * std::f64::consts::PI / (nt * np) as f64;
            assert!(
                (share - integral).abs() < 5e-3,
                "α {alpha}: {share} of the samples above the surface, the pdf integrates to {integral}"
            );
        }
    }
}
