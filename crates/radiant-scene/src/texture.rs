//! Textures as assets: decoded images in linear light, their colour space and sampler, and
//! how a [`Material`](crate::Material) refers to them.
//!
//! The texture type lives here, below the material, as Bevy's `Image` sits below its
//! `StandardMaterial`: a material holds [`TextureSlot`]s (a texture handle, the UV set and its
//! transform) and any renderer can follow them through
//! [`RenderAssets::textures`](crate::RenderAssets::textures). Decoding files into textures is
//! radiant-assets' job.

use crate::asset::Handle;

/// How the texture's stored values map to linear values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColorSpace {
    /// sRGB-encoded colour (glTF base colour and emissive textures); decoded to linear on load.
    Srgb,
    /// Linear data (normal, metallic-roughness and occlusion textures); stored as is.
    Linear,
}

/// Texture coordinate wrapping, as glTF samplers define it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Wrap {
    /// Repeat (the glTF default).
    #[default]
    Repeat,
    /// Clamp to the edge.
    ClampToEdge,
    /// Mirrored repeat.
    MirroredRepeat,
}

/// Texture filtering.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Filter {
    /// Nearest texel.
    Nearest,
    /// Linear interpolation (the default when a file does not say).
    #[default]
    Linear,
}

/// A sampler: how a texture is meant to be read. Recorded for the texture-mapping passes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Sampler {
    /// Wrapping along u.
    pub wrap_u: Wrap,
    /// Wrapping along v.
    pub wrap_v: Wrap,
    /// Magnification filter.
    pub mag: Filter,
    /// Minification filter.
    pub min: Filter,
    /// Whether the minification filter uses mipmaps.
    pub mipmaps: bool,
}

/// A decoded texture: linear RGBA in f32, row by row from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// `width × height` linear RGBA texels.
    pub texels: Vec<[f32; 4]>,
    /// The colour space the image was stored in (already decoded).
    pub color_space: ColorSpace,
    /// How it is meant to be sampled.
    pub sampler: Sampler,
}

impl Texture {
    /// The texel at column `x`, row `y` (from the top), clamped to the image; transparent
    /// black for an empty texture.
    pub fn texel(&self, x: u32, y: u32) -> [f32; 4] {
        if self.width == 0 || self.height == 0 {
            return [0.0; 4];
        }
        let (x, y) = (x.min(self.width - 1), y.min(self.height - 1));
        self.texels
            .get((y * self.width + x) as usize)
            .copied()
            .unwrap_or([0.0; 4])
    }

    /// The mean of every texel, per channel (transparent black for an empty texture).
    pub fn mean(&self) -> [f32; 4] {
        if self.texels.is_empty() {
            return [0.0; 4];
        }
        let mut sum = [0f64; 4];
        for t in &self.texels {
            for (s, v) in sum.iter_mut().zip(t) {
                *s += *v as f64;
            }
        }
        sum.map(|s| (s / self.texels.len() as f64) as f32)
    }
}

/// `KHR_texture_transform`: the UVs are scaled, then rotated (radians, counter-clockwise),
/// then offset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    /// Added last.
    pub offset: [f32; 2],
    /// Radians.
    pub rotation: f32,
    /// Applied first.
    pub scale: [f32; 2],
}

impl Default for UvTransform {
    fn default() -> Self {
        Self {
            offset: [0.0; 2],
            rotation: 0.0,
            scale: [1.0; 2],
        }
    }
}

/// One texture a material reads: which texture, through which UV set and transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureSlot {
    /// The texture.
    pub texture: Handle<Texture>,
    /// The mesh's UV set (radiant meshes have one: set 0).
    pub uv_set: u32,
    /// The UV transform.
    pub transform: UvTransform,
}

/// The textures a material may read, by what they mean (glTF's set).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MaterialMaps {
    /// Base colour (sRGB-encoded, stored linear): multiplies `kd`.
    pub base_color: Option<TextureSlot>,
    /// Metallic (blue) and roughness (green), linear.
    pub metallic_roughness: Option<TextureSlot>,
    /// Tangent-space normals, linear.
    pub normal: Option<TextureSlot>,
    /// Ambient occlusion (red), linear.
    pub occlusion: Option<TextureSlot>,
    /// Emission (sRGB-encoded, stored linear): multiplies `emission`.
    pub emissive: Option<TextureSlot>,
}

impl MaterialMaps {
    /// Every slot that holds a texture.
    pub fn slots(&self) -> impl Iterator<Item = &TextureSlot> {
        [
            &self.base_color,
            &self.metallic_roughness,
            &self.normal,
            &self.occlusion,
            &self.emissive,
        ]
        .into_iter()
        .flatten()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texels_clamp_and_the_mean_averages() {
        let t = Texture {
            width: 2,
            height: 1,
            texels: vec![[0.0, 0.5, 1.0, 1.0], [1.0, 0.5, 0.0, 1.0]],
            color_space: ColorSpace::Linear,
            sampler: Sampler::default(),
        };
        assert_eq!(t.texel(5, 9), [1.0, 0.5, 0.0, 1.0]);
        assert_eq!(t.mean(), [0.5, 0.5, 0.5, 1.0]);
        let empty = Texture {
            width: 0,
            height: 0,
            texels: Vec::new(),
            ..t
        };
        assert_eq!((empty.texel(0, 0), empty.mean()), ([0.0; 4], [0.0; 4]));
    }
}
