//! # radiant-shading
//!
//! The one source of truth for radiant's light and BRDF math: plain functions over glam types
//! and `radiant-scene`'s components, with a WGSL twin ([`WGSL`]) that every raster pass
//! includes. The CPU tracers call the Rust; the GPU passes run the WGSL; the raster crate's
//! tests check that the two agree.
//!
//! ## What is here
//!
//! - **Lights** ([`incident`]): irradiance at a point from each light type, with every
//!   [`Falloff`](radiant_scene::Falloff), the [range window](range_window) and the
//!   [spot cone](spot_factor).
//! - **BRDFs** ([`brdf`], [`reflected`]), the textbook's families, one module each with its
//!   WGSL twin beside it (`NAME.wgsl`): [`empirical`] (Lambert, Phong and Blinn-Phong,
//!   normalised and classic), [`metallic_roughness`] (the glTF 2.0 BRDF, [`GltfBrdf`], with GGX
//!   visible-normal sampling and the split-sum table of its albedo) and [`measured`] (a
//!   tabulated [`MeasuredBrdf`](radiant_scene::MeasuredBrdf)). Each holds the family's `f`,
//!   the light loop's split, the lobe's `pdf` and `sample`, the parts' weights and its ambient
//!   split; one internal match on the family dispatches to them. A measured material is
//!   evaluated with its table: every function that takes a material takes a
//!   [`ResolvedMaterial`], which a `&Material` converts into.
//! - **BSDFs** ([`Bsdf`]): a material at a point in a [`ShadingFrame`] with a tangent, with
//!   `f`, `sample_f` and `pdf` together (pbrt-v4's `BxDF` interface), Whitted's
//!   [specular split](Bsdf::specular_split) and the textbook light loop. Every integrator
//!   goes through it; [`sampling`] has the direction samplers it uses.
//! - **Hair** ([`hair`]): Kajiya-Kay for the raster passes and Whitted ([`KajiyaKay`], with
//!   its normalisation and its WGSL twin), and Chiang et al.'s hair BSDF for the path tracer
//!   ([`HairBsdf`]), sampled exactly and checked by the white furnace.
//! - **Maps**: [`normal_mapped`] applies a tangent-space normal map to a shading normal;
//!   [`Material::with_occlusion_texel`](radiant_scene::Material::with_occlusion_texel)
//!   scales the ambient term, which [`ambient_split`] honours.
//! - **Ambient light** ([`ambient_response`]): a uniform environment of radiance `La`, to
//!   which an empirical material responds with its `ka` and a metallic-roughness one with its
//!   exact directional albedo ([`AmbientTable`], the split-sum table).
//! - **Environment image** ([`environment`]): the image prefiltered once per content for
//!   the split sum ([`PrefilteredEnvironment`], [`prefiltered`]), each family's weights on it
//!   ([`environment_weights`]) and the response ([`environment_split`]).
//! - **[`shade`]**: `Le + E_a·La + Σ f·Eᵢ·max(0, n·lᵢ)`, local shading without shadows, with
//!   `E_a` the ambient response.
//! - **Optics**: [`reflect`], [`refract`] (Snell's law, total internal reflection),
//!   [`fresnel_schlick`] and [`fresnel_dielectric`].
//! - **GPU layout**: [`pack_light`] and [`pack_material`] match the WGSL structs.
//!
//! Everything is f32 and returns finite, non-negative radiance for finite, non-negative
//! inputs; the tests check it against an independent f64 evaluation.
//!
//! ## Energy
//!
//! Both normalised lobes conserve energy. The Phong lobe's `(e+2)/2π` and the Blinn-Phong
//! lobe's exact `(e+2)(e+4)/(8π(2^(−e/2)+e))` make the specular albedo exactly 1 at normal
//! incidence and less elsewhere, for every exponent (tested by numerical integration for
//! `e` from 0 to 10 000). The popular `(e+8)/8π` approximation for Blinn-Phong reflects up
//! to 7.5 % more than it receives, so radiant does not use it.
//!
//! ## Example
//!
//! ```
//! use glam::Vec3;
//! use radiant_scene::{DirectionalLight, LightSet, Material, WorldLight};
//! use radiant_shading::{shade, Surface};
//!
//! // Sunlight of 3 W/m² straight down on white paper (kd = 0.8): L = 0.8·3/π.
//! let lights = LightSet {
//!     ambient: Vec3::ZERO,
//!     lights: vec![WorldLight::Directional { direction: Vec3::NEG_Y, irradiance: Vec3::splat(3.0) }],
//!     ..Default::default()
//! };
//! let paper = Surface { position: Vec3::ZERO, normal: Vec3::Y };
//! let l = shade(&paper, Vec3::new(0.0, 1.0, 1.0), &Material::diffuse(Vec3::splat(0.8)), &lights);
//! assert!((l.x - 0.8 * 3.0 / std::f32::consts::PI).abs() < 1e-6);
//! ```

pub mod ambient;
mod brdf;
mod bsdf;
mod color;
pub mod empirical;
pub mod environment;
mod gpu;
pub mod hair;
mod light;
pub mod measured;
pub mod metallic_roughness;
mod normal_map;
mod optics;
pub mod sampling;
mod shade;

pub use ambient::{ambient_response, ambient_split};
pub use brdf::{Lobe, brdf, reflected, reflected_split};
pub use bsdf::{Bsdf, BsdfSample, SampleKind, ShadingFrame, SpecularSplit};
pub use color::luminance;
pub use empirical::{blinn_normalization, lobe_cosine, lobe_normalization, phong_normalization};
pub use environment::{
    EnvironmentWeights, PrefilteredEnvironment, environment_response, environment_split,
    environment_weights, prefiltered,
};
pub use gpu::{
    LIGHT_WORDS, MATERIAL_LAYOUT, MATERIAL_TABLE_WORD, MATERIAL_WORDS, MEASURED_BRDF_ID, WGSL,
    brdf_id, lobe_id, pack_light, pack_material, pack_material_with_table,
};
pub use hair::{
    HairBsdf, HairFrame, HairSample, KajiyaKay, absorption_from_color, kajiya_kay_normalization,
};
pub use light::{Incident, MIN_DISTANCE, falloff, incident, range_window, safe_pow, spot_factor};
pub use measured::ResolvedMaterial;
pub use metallic_roughness::{AMBIENT_TABLE_SIZE, AmbientTable, BaseSplit, GltfBrdf};
pub use normal_map::normal_mapped;
pub use optics::{fresnel_dielectric, fresnel_schlick, reflect, refract, schlick_f0};
pub use shade::{Surface, sanitize, shade, shade_split, unit_or_zero};
