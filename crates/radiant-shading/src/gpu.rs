//! The GPU layout of lights and materials, shared by every raster pass.
//!
//! [`WGSL`] declares `RdLight` and `RdMaterial`; [`pack_light`] and [`pack_material`] produce
//! their bytes. Both are plain `f32` words (a `u32` is stored by its bit pattern), so any GPU
//! crate can upload them with `bytemuck::cast_slice`.

use glam::Vec3;
use radiant_scene::{AlphaMode, Brdf, Falloff, Lobe, Material, Normalization, WorldLight};

use crate::metallic_roughness::GltfBrdf;

/// The WGSL twin of this crate's light and BRDF math. Prepend it to a pass's shader source.
/// It joins the shared part (`shading.wgsl`) and each family's twin, kept beside its Rust.
pub const WGSL: &str = concat!(
    include_str!("shading.wgsl"),
    include_str!("empirical.wgsl"),
    include_str!("metallic_roughness/metallic_roughness.wgsl"),
    include_str!("measured.wgsl"),
);

/// `f32` words per `RdLight` (80 bytes).
pub const LIGHT_WORDS: usize = 20;

/// `f32` words per `RdMaterial` (112 bytes).
pub const MATERIAL_WORDS: usize = 28;

/// Packs one world-space light into the WGSL `RdLight` layout.
pub fn pack_light(light: &WorldLight) -> [f32; LIGHT_WORDS] {
    let mut w = [0.0f32; LIGHT_WORDS];
    let put3 = |w: &mut [f32; LIGHT_WORDS], at: usize, v: Vec3| {
        w[at..at + 3].copy_from_slice(&v.to_array())
    };
    let put_falloff = |w: &mut [f32; LIGHT_WORDS], f: Falloff, range: Option<f32>| {
        w[7] = range.map_or(-1.0, |r| r.max(0.0));
        w[12..16].copy_from_slice(&match f {
            Falloff::InverseSquare => [0.0, 0.0, 0.0, 0.0],
            Falloff::Inverse => [1.0, 0.0, 0.0, 0.0],
            Falloff::Polynomial { c, l, q } => [2.0, c, l, q],
        });
    };
    match *light {
        WorldLight::Point { position, light } => {
            put3(&mut w, 0, position);
            w[3] = f32::from_bits(0);
            put_falloff(&mut w, light.falloff, light.range);
            put3(&mut w, 8, light.intensity);
        }
        WorldLight::Spot {
            position,
            axis,
            light,
        } => {
            put3(&mut w, 0, position);
            w[3] = f32::from_bits(1);
            put3(&mut w, 4, axis);
            put_falloff(&mut w, light.falloff, light.range);
            put3(&mut w, 8, light.intensity);
            w[11] = light.exponent.max(0.0);
            let alpha = light.angle.clamp(0.0, std::f32::consts::PI);
            let soft = light.soft_edge.clamp(0.0, alpha);
            w[16] = alpha.cos();
            w[17] = (alpha - soft).cos();
            w[18] = soft;
        }
        WorldLight::Directional {
            direction,
            irradiance,
        } => {
            w[3] = f32::from_bits(2);
            put3(&mut w, 4, direction);
            w[7] = -1.0;
            put3(&mut w, 8, irradiance);
        }
    }
    w
}

/// The WGSL's `RD_LOBE_PHONG` and `RD_LOBE_BLINN`.
pub fn lobe_id(lobe: Lobe) -> u32 {
    match lobe {
        Lobe::Phong => 0,
        Lobe::BlinnPhong => 1,
    }
}

/// The WGSL's `RD_BRDF_MEASURED`: what [`brdf_id`] gives every measured material.
pub const MEASURED_BRDF_ID: u32 = 2;

/// The WGSL's `RD_BRDF_EMPIRICAL`, `RD_BRDF_GLTF` and `RD_BRDF_MEASURED`.
pub fn brdf_id(brdf: &Brdf) -> u32 {
    match brdf {
        Brdf::Empirical(_) => 0,
        Brdf::Gltf(_) => 1,
        Brdf::Measured(_) => MEASURED_BRDF_ID,
    }
}

/// Where each member of `RdMaterial` starts, in `f32` words, as [`pack_material`] fills it.
pub const MATERIAL_LAYOUT: [(&str, usize); 18] = [
    ("ka", 0),
    ("shininess", 3),
    ("kd", 4),
    ("classic", 7),
    ("ks", 8),
    ("lobe", 11),
    ("emission", 12),
    ("occlusion", 15),
    ("f0", 16),
    ("brdf", 19),
    ("metallic", 20),
    ("alpha", 21),
    ("specular", 22),
    ("roughness", 23),
    ("base_alpha", 24),
    ("alpha_cutoff", 25),
    ("table", 26),
    ("pad3", 27),
];

/// The word of `RdMaterial` that holds a measured material's table offset (see
/// [`pack_material_with_table`]).
pub const MATERIAL_TABLE_WORD: usize = 26;

/// Packs a material into the WGSL `RdMaterial` layout, with no measured table (offset 0).
pub fn pack_material(m: &Material) -> [f32; MATERIAL_WORDS] {
    pack_material_with_table(m, 0)
}

/// Packs a material whose measured table starts at word `table` of the shading tables
/// buffer (`rd_tables`: the [`AmbientTable`](crate::AmbientTable)'s words, then each
/// table's [`gpu_words`](crate::measured::gpu_words)).
pub fn pack_material_with_table(m: &Material, table: u32) -> [f32; MATERIAL_WORDS] {
    let mut w = [0.0f32; MATERIAL_WORDS];
    w[0..3].copy_from_slice(&m.ka.to_array());
    w[4..7].copy_from_slice(&m.kd.to_array());
    // The empirical lobe's words; zero for the families that have none.
    if let Some(p) = m.empirical_params() {
        w[3] = p.shininess.max(0.0);
        w[7] = match p.normalization {
            Normalization::Normalized => 0.0,
            Normalization::Classic => 1.0,
        };
        w[8..11].copy_from_slice(&p.ks.to_array());
        w[11] = f32::from_bits(lobe_id(p.lobe));
    }
    w[12..15].copy_from_slice(&m.emission.to_array());
    w[15] = m.occlusion;
    w[19] = f32::from_bits(brdf_id(&m.brdf));
    if let Some(g) = GltfBrdf::of(m) {
        w[16..19].copy_from_slice(&g.f0.to_array());
        w[20] = g.metallic;
        w[21] = g.alpha;
        w[22] = g.specular;
    }
    if let Some(p) = m.metallic_roughness_params() {
        w[23] = p.roughness.clamp(0.0, 1.0);
    }
    w[24] = m.alpha;
    w[25] = match m.alpha_mode {
        AlphaMode::Opaque | AlphaMode::Blend => 0.0,
        AlphaMode::Mask { cutoff } => cutoff,
    };
    w[MATERIAL_TABLE_WORD] = f32::from_bits(table);
    w
}
