//! Surface materials: a BRDF of one of the textbook's families, plus emission, mirror,
//! transmission and IOR.
//!
//! One [`Material`] drives every pass. Its [`Brdf`] says what is evaluated; the entity's
//! [`Shading`](crate::Shading) says only where and how often (per face, per vertex, per pixel,
//! or by the tracer). The tracers add `kr` (mirror), `kt` (transmission) and `ior`; every pass
//! adds `emission`.
//!
//! ## The BRDF families (the textbook's 5.2.1)
//!
//! Each family's variant of [`Brdf`] carries the parameters only it has; what every family
//! shares (the base colour `kd`, `ka`, emission, the delta parts, alpha, maps) is on the
//! [`Material`].
//!
//! - **Empirical** ([`Brdf::Empirical`], the default): Lambert `kd` plus the Phong or
//!   Blinn-Phong lobe ([`Empirical`]: `ks`, shininess `e`, [`Lobe`]), in its
//!   [`Normalization`].
//! - **Physical** ([`Brdf::Gltf`]): the glTF 2.0 metallic-roughness BRDF of the
//!   specification's appendix B ([`MetallicRoughness`]), with base colour `kd`. `ior` sets the dielectric's Fresnel reflectance
//!   (`KHR_materials_ior`), as it sets the glass part's.
//! - **Measured** ([`Brdf::Measured`]): a tabulated isotropic BRDF
//!   ([`MeasuredBrdf`](crate::MeasuredBrdf), MERL's layout), tinted by `kd`.
//!
//! The empirical formulas, for light `i` with irradiance `Eᵢ` at normal incidence:
//!
//! - [`Normalization::Normalized`] (the default, and the only form the path tracer uses):
//!   `L = Le + ka·La + Σ f·Eᵢ·max(0, n·lᵢ)` with
//!   `f = kd/π + ks·(e+2)/(2π)·max(0, r·v)^e` (Phong) or
//!   `kd/π + ks·(e+2)(e+4)/(8π(2^(−e/2)+e))·max(0, n·h)^e` (Blinn-Phong, with the exact
//!   normalisation rather than the `(e+8)/8π` approximation, which is not energy conserving).
//! - [`Normalization::Classic`]: the textbook's equation (5.3) exactly,
//!   `L = Le + ka·La + Σ Eᵢ·(kd·max(0, n·lᵢ) + ks·max(0, r·v)^e)`.

use glam::Vec3;
use thiserror::Error;

/// Which form of the reflection model a material uses. See the [module docs](self).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Normalization {
    /// Physically normalised BRDFs: energy conserving, and what the path tracer uses.
    #[default]
    Normalized,
    /// The textbook's un-normalised equation (5.3), for comparison with classic renderers.
    Classic,
}

/// The specular lobe of the Phong family: which cosine the exponent `e` is applied to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub enum Lobe {
    /// `max(0, r·v)^e`, with `r` the mirror direction of the light.
    #[default]
    Phong,
    /// `max(0, n·h)^e`, with `h` the half vector of light and view.
    BlinnPhong,
}

/// The glTF 2.0 metallic-roughness BRDF's parameters besides the base colour (which is the
/// material's `kd`) and the IOR (the material's `ior`).
///
/// `f = mix(dielectric, metal, metallic)` with `α = roughness²`: the specular term is GGX `D`
/// times the height-correlated Smith `V`; the metal's Fresnel term is Schlick's with
/// `f0 = baseColor`, the dielectric's `fresnel_mix` of Lambert and the specular term with
/// `f0 = ((ior − 1)/(ior + 1))²·specular_color` (capped at 1) and weight `specular`
/// (`KHR_materials_specular`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetallicRoughness {
    /// Metalness in `[0, 1]`.
    pub metallic: f32,
    /// Perceptual roughness in `[0, 1]`; `α = roughness²`.
    pub roughness: f32,
    /// `KHR_materials_specular`'s `specularFactor` in `[0, 1]` (1 without the extension).
    pub specular: f32,
    /// `KHR_materials_specular`'s `specularColorFactor` (1 without the extension).
    pub specular_color: Vec3,
}

impl Default for MetallicRoughness {
    /// glTF's defaults for a material that names none: metallic 1, roughness 1.
    fn default() -> Self {
        Self {
            metallic: 1.0,
            roughness: 1.0,
            specular: 1.0,
            specular_color: Vec3::ONE,
        }
    }
}

/// The empirical family's parameters besides the diffuse `kd`: the Phong or Blinn-Phong
/// specular lobe and the form of the reflection model. See the [module docs](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Empirical {
    /// Specular reflectance.
    pub ks: Vec3,
    /// Specular exponent `e` (≥ 0).
    pub shininess: f32,
    /// The specular lobe `e` applies to. A scene file's `shading = "blinn-phong"` gives its
    /// entity [`Lobe::BlinnPhong`].
    pub lobe: Lobe,
    /// Normalised or classic reflection model.
    pub normalization: Normalization,
}

impl Default for Empirical {
    /// No specular lobe (`ks` = 0), exponent 32, Phong, normalised.
    fn default() -> Self {
        Self {
            ks: Vec3::ZERO,
            shininess: 32.0,
            lobe: Lobe::Phong,
            normalization: Normalization::Normalized,
        }
    }
}

/// What a material's reflectance is: one of the textbook's BRDF families, each with the
/// parameters only it has. See the [module docs](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Brdf {
    /// Lambert `kd` plus the Phong or Blinn-Phong lobe, in its normalisation.
    Empirical(Empirical),
    /// The glTF 2.0 metallic-roughness BRDF, with base colour `kd`.
    Gltf(MetallicRoughness),
    /// A measured BRDF, tabulated ([`MeasuredBrdf`](crate::MeasuredBrdf)), tinted by `kd`
    /// (white reproduces the table). Renderers find the table through
    /// [`RenderAssets::measured`](crate::RenderAssets::measured); a material whose table is
    /// missing reflects nothing (and is reported).
    Measured(crate::Handle<crate::MeasuredBrdf>),
}

impl Default for Brdf {
    /// The empirical family with its defaults.
    fn default() -> Self {
        Brdf::Empirical(Empirical::default())
    }
}

/// How a material's alpha (its `alpha` times the base-colour texture's and the vertex colour's
/// alpha) is used: glTF's `alphaMode`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum AlphaMode {
    /// Alpha is ignored: the surface is opaque (the default).
    #[default]
    Opaque,
    /// A cut-out: where alpha is below `cutoff` there is no surface, for every pass and every
    /// ray (glTF's `MASK` with `alphaCutoff`, 0.5 by default).
    Mask {
        /// The alpha below which the surface is cut out.
        cutoff: f32,
    },
    /// A partly transparent surface (glTF's `BLEND`): alpha is its coverage, the fraction of
    /// the light from behind it that it stops. The raster passes blend it over what is
    /// behind, drawn back to front after every opaque surface; the tracers continue each ray
    /// through it by `1 − alpha`.
    Blend,
}

/// A surface material. All colours are linear RGB.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// The BRDF family, and the parameters that only it has.
    pub brdf: Brdf,
    /// Ambient reflectance, multiplied by the ambient radiance `La`.
    pub ka: Vec3,
    /// Diffuse reflectance (albedo), in `[0, 1]` for a physical surface; the base colour of
    /// a [`Brdf::Gltf`] material.
    pub kd: Vec3,
    /// Emitted radiance `Le`, W/(m²·sr). A non-zero emission makes the surface an area light
    /// for the ray tracer, the path tracer and radiosity.
    pub emission: Vec3,
    /// Perfect-mirror reflectance `kr`, used by the ray tracers.
    pub kr: Vec3,
    /// Transmittance `kt` of a dielectric, used by the ray tracers.
    pub kt: Vec3,
    /// Index of refraction (> 0; 1.5 for glass).
    pub ior: f32,
    /// The fraction of the ambient light that reaches the surface, in `[0, 1]`: it scales the
    /// ambient term only. 1 (all of it) unless set; a material's occlusion map sets it per
    /// point ([`with_occlusion_texel`](Self::with_occlusion_texel)).
    pub occlusion: f32,
    /// Whether both sides of the surface are drawn and lit (glTF's `doubleSided`). A
    /// single-sided surface (the default) is culled from behind in the raster passes; a
    /// double-sided one is drawn from behind with its normal reversed. The tracers see both
    /// sides of every surface.
    pub double_sided: bool,
    /// The base colour's alpha (glTF's `baseColorFactor[3]`), in `[0, 1]`; what it means is
    /// `alpha_mode`'s to say.
    pub alpha: f32,
    /// How alpha is used.
    pub alpha_mode: AlphaMode,
    /// The textures the material reads, by handle, recorded from glTF. Every pass samples the
    /// base-colour map (it multiplies `kd`), the metallic-roughness map (metalness and
    /// roughness), the occlusion map (`occlusion`) and the emissive map (`emission`); the
    /// passes that evaluate the BRDF per pixel, and the tracers, apply the normal map.
    pub maps: crate::texture::MaterialMaps,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            brdf: Brdf::default(),
            ka: Vec3::ZERO,
            kd: Vec3::splat(0.8),
            emission: Vec3::ZERO,
            kr: Vec3::ZERO,
            kt: Vec3::ZERO,
            ior: 1.5,
            occlusion: 1.0,
            double_sided: false,
            alpha: 1.0,
            alpha_mode: AlphaMode::Opaque,
            maps: Default::default(),
        }
    }
}

/// A material parameter that is out of its valid range.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum MaterialError {
    /// A parameter is NaN or infinite.
    #[error("`{field}` is not finite ({value})")]
    NotFinite {
        /// The parameter's name.
        field: &'static str,
        /// Its value, formatted.
        value: String,
    },
    /// A parameter that must be ≥ 0 is negative.
    #[error("`{field}` must not be negative (got {value})")]
    Negative {
        /// The parameter's name.
        field: &'static str,
        /// Its value, formatted.
        value: String,
    },
    /// A parameter that must lie in `[0, 1]` does not.
    #[error("`{field}` must lie in [0, 1] (got {value})")]
    OutOfUnit {
        /// The parameter's name.
        field: &'static str,
        /// Its value, formatted.
        value: String,
    },
    /// The index of refraction is not positive.
    #[error("`ior` must be greater than 0 (got {0})")]
    Ior(f32),
}

impl Material {
    /// A Lambertian surface with albedo `kd`.
    pub fn diffuse(kd: Vec3) -> Self {
        Self {
            kd,
            ..Self::default()
        }
    }

    /// A Phong surface: albedo `kd`, specular `ks`, exponent `shininess`.
    pub fn phong(kd: Vec3, ks: Vec3, shininess: f32) -> Self {
        Self::empirical(
            kd,
            Empirical {
                ks,
                shininess,
                ..Empirical::default()
            },
        )
    }

    /// An empirical surface of albedo `kd` and lobe `params`.
    pub fn empirical(kd: Vec3, params: Empirical) -> Self {
        Self {
            brdf: Brdf::Empirical(params),
            kd,
            ..Self::default()
        }
    }

    /// A Blinn-Phong surface: albedo `kd`, specular `ks`, exponent `shininess` on `n·h`.
    pub fn blinn_phong(kd: Vec3, ks: Vec3, shininess: f32) -> Self {
        Self::phong(kd, ks, shininess).with_lobe(Lobe::BlinnPhong)
    }

    /// A glTF metallic-roughness surface of base colour `base_color`, without
    /// `KHR_materials_specular`, and with ambient reflectance equal to the base colour.
    pub fn metallic_roughness(base_color: Vec3, metallic: f32, roughness: f32) -> Self {
        Self {
            brdf: Brdf::Gltf(MetallicRoughness {
                metallic,
                roughness,
                ..MetallicRoughness::default()
            }),
            ka: base_color,
            kd: base_color,
            ..Self::default()
        }
    }

    /// A surface of the measured BRDF `table`, untinted (`kd` = 1), with `ka` = 0: its
    /// ambient response is the table's own directional albedo.
    pub fn measured(table: crate::Handle<crate::MeasuredBrdf>) -> Self {
        Self {
            brdf: Brdf::Measured(table),
            kd: Vec3::ONE,
            ..Self::default()
        }
    }

    /// The fraction of the base colour (`kd` times its texture and vertex colour) that
    /// reflects diffusely, as radiosity sees the material: 1 for the empirical family (its
    /// Lambert term; the specular lobe is left out), `1 − metallic` for the glTF BRDF. `None`
    /// where radiosity does not apply: mirrors and glass (`kr`, `kt`), measured tables and
    /// blended surfaces, which keep their own pass.
    pub fn diffuse_fraction(&self) -> Option<f32> {
        if self.kr != Vec3::ZERO || self.kt != Vec3::ZERO || self.alpha_mode == AlphaMode::Blend {
            return None;
        }
        match self.brdf {
            Brdf::Empirical(_) => Some(1.0),
            Brdf::Gltf(p) => Some((1.0 - p.metallic).clamp(0.0, 1.0)),
            Brdf::Measured(_) => None,
        }
    }

    /// The measured table's handle, for a [`Brdf::Measured`] material.
    pub fn measured_table(&self) -> Option<crate::Handle<crate::MeasuredBrdf>> {
        match self.brdf {
            Brdf::Measured(h) => Some(h),
            _ => None,
        }
    }

    /// The metallic-roughness parameters, for a [`Brdf::Gltf`] material.
    pub fn metallic_roughness_params(&self) -> Option<&MetallicRoughness> {
        match &self.brdf {
            Brdf::Gltf(p) => Some(p),
            Brdf::Empirical(_) | Brdf::Measured(_) => None,
        }
    }

    /// The empirical lobe's parameters, for a [`Brdf::Empirical`] material.
    pub fn empirical_params(&self) -> Option<&Empirical> {
        match &self.brdf {
            Brdf::Empirical(p) => Some(p),
            Brdf::Gltf(_) | Brdf::Measured(_) => None,
        }
    }

    /// The specular lobe of an empirical material; `None` for the other families, which
    /// have their own.
    pub fn lobe(&self) -> Option<Lobe> {
        self.empirical_params().map(|p| p.lobe)
    }

    /// The material with a metallic-roughness texel applied: glTF's blue channel multiplies
    /// the metalness, its green channel the roughness. An empirical material is unchanged.
    pub fn with_metallic_roughness_texel(self, texel: [f32; 4]) -> Self {
        let mut m = self;
        if let Brdf::Gltf(p) = &mut m.brdf {
            p.metallic *= texel[2].clamp(0.0, 1.0);
            p.roughness *= texel[1].clamp(0.0, 1.0);
        }
        m
    }

    /// The material with an occlusion texel applied: glTF's red channel, weighted by the
    /// maps' `occlusion_strength`, `occlusion = 1 + strength · (r − 1)`.
    pub fn with_occlusion_texel(self, texel: [f32; 4]) -> Self {
        let r = texel[0].clamp(0.0, 1.0);
        let strength = self.maps.occlusion_strength.clamp(0.0, 1.0);
        Self {
            occlusion: self.occlusion * (1.0 + strength * (r - 1.0)),
            ..self
        }
    }

    /// Whether the surface is cut out where the base-colour texture's and the vertex colour's
    /// alphas multiply to `texture_alpha` (1 without either): only for [`AlphaMode::Mask`].
    pub fn is_cut_out(&self, texture_alpha: f32) -> bool {
        match self.alpha_mode {
            AlphaMode::Opaque | AlphaMode::Blend => false,
            AlphaMode::Mask { cutoff } => self.alpha * texture_alpha < cutoff,
        }
    }

    /// The fraction of what lies behind the surface that it hides where the base-colour
    /// texture's and the vertex colour's alphas multiply to `texture_alpha`: its alpha times
    /// that, in `[0, 1]`, for [`AlphaMode::Blend`]; 1 for an opaque surface and wherever a
    /// cut-out is not cut out.
    pub fn coverage(&self, texture_alpha: f32) -> f32 {
        match self.alpha_mode {
            AlphaMode::Blend => {
                let a = self.alpha * texture_alpha;
                if a.is_nan() { 1.0 } else { a.clamp(0.0, 1.0) }
            }
            AlphaMode::Opaque | AlphaMode::Mask { .. } => 1.0,
        }
    }

    /// The same material with the specular lobe `lobe`: an empirical material's lobe is
    /// replaced; the other families, which have no such lobe, are unchanged.
    pub fn with_lobe(self, lobe: Lobe) -> Self {
        let mut m = self;
        if let Brdf::Empirical(p) = &mut m.brdf {
            p.lobe = lobe;
        }
        m
    }

    /// A perfect mirror of reflectance `kr`.
    pub fn mirror(kr: Vec3) -> Self {
        Self {
            kd: Vec3::ZERO,
            kr,
            ..Self::default()
        }
    }

    /// Clear glass (or any dielectric) of index `ior`: transmittance 1, with the Fresnel split
    /// between reflection and refraction done by the tracer.
    pub fn glass(ior: f32) -> Self {
        Self {
            kd: Vec3::ZERO,
            kt: Vec3::ONE,
            ior,
            ..Self::default()
        }
    }

    /// A diffuse emitter of radiance `emission`, with black albedo.
    pub fn emissive(emission: Vec3) -> Self {
        Self {
            kd: Vec3::ZERO,
            emission,
            ..Self::default()
        }
    }

    /// Whether the material emits light.
    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }

    /// Checks that every parameter is finite and in range.
    pub fn validate(&self) -> Result<(), MaterialError> {
        let colours = [
            ("ka", self.ka),
            ("kd", self.kd),
            ("emission", self.emission),
            ("kr", self.kr),
            ("kt", self.kt),
        ];
        for (field, v) in colours {
            if !v.is_finite() {
                return Err(MaterialError::NotFinite {
                    field,
                    value: format!("{v}"),
                });
            }
            if v.min_element() < 0.0 {
                return Err(MaterialError::Negative {
                    field,
                    value: format!("{v}"),
                });
            }
        }
        if !(self.ior > 0.0 && self.ior.is_finite()) {
            return Err(MaterialError::Ior(self.ior));
        }
        if let AlphaMode::Mask { cutoff } = self.alpha_mode
            && !cutoff.is_finite()
        {
            return Err(MaterialError::NotFinite {
                field: "alpha_cutoff",
                value: cutoff.to_string(),
            });
        }
        for (field, v) in [
            ("alpha", self.alpha),
            ("occlusion", self.occlusion),
            ("occlusion_strength", self.maps.occlusion_strength),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(MaterialError::OutOfUnit {
                    field,
                    value: v.to_string(),
                });
            }
        }
        if !self.maps.normal_scale.is_finite() {
            return Err(MaterialError::NotFinite {
                field: "normal_scale",
                value: self.maps.normal_scale.to_string(),
            });
        }
        match &self.brdf {
            Brdf::Empirical(p) => p.validate(),
            Brdf::Gltf(p) => p.validate(),
            Brdf::Measured(_) => Ok(()),
        }
    }
}

impl Empirical {
    /// Checks that `ks` is finite and non-negative and the exponent finite and ≥ 0.
    pub fn validate(&self) -> Result<(), MaterialError> {
        let ks = self.ks;
        if !ks.is_finite() {
            return Err(MaterialError::NotFinite {
                field: "ks",
                value: format!("{ks}"),
            });
        }
        if ks.min_element() < 0.0 {
            return Err(MaterialError::Negative {
                field: "ks",
                value: format!("{ks}"),
            });
        }
        if !self.shininess.is_finite() {
            return Err(MaterialError::NotFinite {
                field: "shininess",
                value: self.shininess.to_string(),
            });
        }
        if self.shininess < 0.0 {
            return Err(MaterialError::Negative {
                field: "shininess",
                value: self.shininess.to_string(),
            });
        }
        Ok(())
    }
}

impl MetallicRoughness {
    /// Checks that every parameter is finite and in `[0, 1]` (the colour non-negative).
    pub fn validate(&self) -> Result<(), MaterialError> {
        for (field, v) in [
            ("metallic", self.metallic),
            ("roughness", self.roughness),
            ("specular", self.specular),
        ] {
            if !v.is_finite() {
                return Err(MaterialError::NotFinite {
                    field,
                    value: v.to_string(),
                });
            }
            if !(0.0..=1.0).contains(&v) {
                return Err(MaterialError::OutOfUnit {
                    field,
                    value: v.to_string(),
                });
            }
        }
        let c = self.specular_color;
        if !c.is_finite() {
            return Err(MaterialError::NotFinite {
                field: "specular_color",
                value: format!("{c}"),
            });
        }
        if c.min_element() < 0.0 {
            return Err(MaterialError::Negative {
                field: "specular_color",
                value: format!("{c}"),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validate_catches_bad_values() {
        assert_eq!(Material::default().validate(), Ok(()));
        let m = Material {
            kd: Vec3::new(f32::NAN, 0.0, 0.0),
            ..Material::default()
        };
        assert!(matches!(
            m.validate(),
            Err(MaterialError::NotFinite { field: "kd", .. })
        ));
        let m = Material::phong(Vec3::ONE, Vec3::ONE, -1.0);
        assert!(matches!(
            m.validate(),
            Err(MaterialError::Negative {
                field: "shininess",
                ..
            })
        ));
        assert_eq!(
            Material::glass(0.0).validate(),
            Err(MaterialError::Ior(0.0))
        );
        assert_eq!(
            Material::metallic_roughness(Vec3::ONE, 1.0, 0.3).validate(),
            Ok(())
        );
        assert!(matches!(
            Material::metallic_roughness(Vec3::ONE, 1.5, 0.3).validate(),
            Err(MaterialError::OutOfUnit {
                field: "metallic",
                ..
            })
        ));
        assert!(matches!(
            Material::metallic_roughness(Vec3::ONE, 0.0, f32::NAN).validate(),
            Err(MaterialError::NotFinite {
                field: "roughness",
                ..
            })
        ));
    }
}
