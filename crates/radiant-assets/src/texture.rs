//! Decoding image files into [`Texture`]s (the type itself is radiant-scene's).

use std::path::Path;

use radiant_scene::srgb_to_linear;
pub use radiant_scene::{ColorSpace, Filter, Sampler, Texture, Wrap};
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

/// Decodes a PNG or JPEG from memory into a texture in linear light.
pub fn decode_texture(
    bytes: &[u8],
    color_space: ColorSpace,
    sampler: Sampler,
) -> Result<Texture, TextureError> {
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
                ColorSpace::Srgb => [srgb_to_linear(r), srgb_to_linear(g), srgb_to_linear(b), a],
                ColorSpace::Linear => [r, g, b, a],
            }
        })
        .collect();
    Ok(Texture {
        width,
        height,
        texels,
        color_space,
        sampler,
    })
}

/// Reads and decodes an image file.
pub fn load_texture(
    path: &Path,
    color_space: ColorSpace,
    sampler: Sampler,
) -> Result<Texture, TextureError> {
    let bytes = std::fs::read(path).map_err(|e| TextureError::Read(e.to_string()))?;
    decode_texture(&bytes, color_space, sampler)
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
        let s = decode_texture(&bytes, ColorSpace::Srgb, Sampler::default()).unwrap();
        let l = decode_texture(&bytes, ColorSpace::Linear, Sampler::default()).unwrap();
        assert!((s.texels[0][0] - 0.2158).abs() < 1e-3, "{}", s.texels[0][0]);
        assert!((l.texels[0][0] - 128.0 / 255.0).abs() < 1e-6);
        assert_eq!((s.width, s.height), (2, 2));
    }

    #[test]
    fn garbage_is_an_error() {
        let e = decode_texture(b"not an image at all", ColorSpace::Srgb, Sampler::default())
            .unwrap_err();
        assert!(e.to_string().contains("not a recognised image"), "{e}");
        let mut truncated = png([1, 2, 3, 4]);
        truncated.truncate(30);
        assert!(decode_texture(&truncated, ColorSpace::Srgb, Sampler::default()).is_err());
    }
}
