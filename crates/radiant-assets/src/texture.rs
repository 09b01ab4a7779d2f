//! Textures: decoded images in linear light, with their colour space and sampler recorded.

use std::path::Path;

use thiserror::Error;

/// Why an image could not be made a texture. The causes are kept as text, since the image
/// decoder's and the file system's errors cannot be cloned.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum TextureError {
    /// The file could not be read.
    #[error("cannot read the file: {0}")]
    Read(String),
    /// The bytes are not an image format the decoder knows.
    #[error("not a recognised image: {0}")]
    Unrecognised(String),
    /// A known format other than PNG and JPEG.
    #[error("{0} images are not supported (PNG and JPEG are)")]
    Unsupported(String),
    /// A PNG or JPEG that does not decode.
    #[error("cannot decode the image: {0}")]
    Decode(String),
}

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

/// The sRGB transfer function's inverse.
fn srgb_to_linear(x: f32) -> f32 {
    if x <= 0.040_45 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

impl Texture {
    /// Decodes a PNG or JPEG from memory.
    pub fn decode(
        bytes: &[u8],
        color_space: ColorSpace,
        sampler: Sampler,
    ) -> Result<Self, TextureError> {
        let format =
            image::guess_format(bytes).map_err(|e| TextureError::Unrecognised(e.to_string()))?;
        if !matches!(format, image::ImageFormat::Png | image::ImageFormat::Jpeg) {
            return Err(TextureError::Unsupported(format!("{format:?}")));
        }
        let img = image::load_from_memory_with_format(bytes, format)
            .map_err(|e| TextureError::Decode(e.to_string()))?;
        let rgba = img.to_rgba32f();
        let (width, height) = rgba.dimensions();
        let texels = rgba
            .pixels()
            .map(|p| {
                let [r, g, b, a] = p.0;
                match color_space {
                    ColorSpace::Srgb => {
                        [srgb_to_linear(r), srgb_to_linear(g), srgb_to_linear(b), a]
                    }
                    ColorSpace::Linear => [r, g, b, a],
                }
            })
            .collect();
        Ok(Self {
            width,
            height,
            texels,
            color_space,
            sampler,
        })
    }

    /// Reads and decodes an image file.
    pub fn load(
        path: &Path,
        color_space: ColorSpace,
        sampler: Sampler,
    ) -> Result<Self, TextureError> {
        let bytes = std::fs::read(path).map_err(|e| TextureError::Read(e.to_string()))?;
        Self::decode(&bytes, color_space, sampler)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(rgba: [u8; 4]) -> Vec<u8> {
        let img = image::RgbaImage::from_pixel(2, 2, image::Rgba(rgba));
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png).unwrap();
        out.into_inner()
    }

    #[test]
    fn srgb_is_decoded_and_linear_is_kept() {
        let bytes = png([128, 128, 128, 255]);
        let s = Texture::decode(&bytes, ColorSpace::Srgb, Sampler::default()).unwrap();
        let l = Texture::decode(&bytes, ColorSpace::Linear, Sampler::default()).unwrap();
        assert!((s.texels[0][0] - 0.2158).abs() < 1e-3, "{}", s.texels[0][0]);
        assert!((l.texels[0][0] - 128.0 / 255.0).abs() < 1e-6);
        assert_eq!((s.width, s.height), (2, 2));
    }

    #[test]
    fn garbage_is_an_error() {
        let e = Texture::decode(b"not an image at all", ColorSpace::Srgb, Sampler::default())
            .unwrap_err();
        assert!(e.to_string().contains("not a recognised image"), "{e}");
        let mut truncated = png([1, 2, 3, 4]);
        truncated.truncate(30);
        assert!(Texture::decode(&truncated, ColorSpace::Srgb, Sampler::default()).is_err());
    }
}
