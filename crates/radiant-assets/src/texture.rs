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
    /// A known format other than those accepted (PNG and JPEG for textures, Radiance HDR and
    /// OpenEXR for environments).
    #[error(
        "{0} images are not supported (PNG and JPEG textures are, and Radiance .hdr and OpenEXR environments)"
    )]
    Unsupported(String),
    /// A PNG or JPEG that does not decode.
    #[error("cannot decode the image: {0}")]
    Decode(String),
    /// An environment image whose texels are not all radiance: finite and not negative.
    #[error(
        "{count} texels are not finite, non-negative radiance (the first at column {x}, row {y})"
    )]
    NotRadiance {
        /// How many.
        count: usize,
        /// The first one's column.
        x: u32,
        /// The first one's row.
        y: u32,
    },
}

/// The largest environment image accepted, per side: a declared size past it is refused
/// before anything is allocated.
pub const MAX_ENVIRONMENT_SIDE: u32 = 16384;
/// The most memory decoding an environment image may allocate.
pub const MAX_ENVIRONMENT_BYTES: u64 = 2 << 30;

/// Decodes an environment image (an equirectangular map of linear radiance) from memory: a
/// Radiance `.hdr` or an OpenEXR file, each texel finite and not negative. The decoder's
/// size and memory limits hold ([`MAX_ENVIRONMENT_SIDE`], [`MAX_ENVIRONMENT_BYTES`]), so a
/// file that declares a huge image is refused, not allocated.
pub fn decode_environment(bytes: &[u8]) -> Result<Texture, TextureError> {
    if bytes.is_empty() {
        return Err(TextureError::Decode("the file is empty".to_string()));
    }
    let format =
        image::guess_format(bytes).map_err(|e| TextureError::Unrecognised(e.to_string()))?;
    if !matches!(
        format,
        image::ImageFormat::Hdr | image::ImageFormat::OpenExr
    ) {
        return Err(TextureError::Unsupported(format!("{format:?} environment")));
    }
    let mut reader = image::ImageReader::with_format(std::io::Cursor::new(bytes), format);
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_ENVIRONMENT_SIDE);
    limits.max_image_height = Some(MAX_ENVIRONMENT_SIDE);
    limits.max_alloc = Some(MAX_ENVIRONMENT_BYTES);
    reader.limits(limits);
    let img = reader
        .decode()
        .map_err(|e| TextureError::Decode(e.to_string()))?;
    let rgba = img.to_rgba32f();
    let (width, height) = rgba.dimensions();
    if width == 0 || height == 0 {
        return Err(TextureError::Decode(format!(
            "the image is {width}×{height}"
        )));
    }
    let mut bad = None;
    let mut count = 0;
    let texels: Vec<[f32; 4]> = rgba
        .enumerate_pixels()
        .map(|(x, y, p)| {
            let [r, g, b, _] = p.0;
            if ![r, g, b].iter().all(|c| c.is_finite() && *c >= 0.0) {
                count += 1;
                bad.get_or_insert((x, y));
            }
            [r, g, b, 1.0]
        })
        .collect();
    if let Some((x, y)) = bad {
        return Err(TextureError::NotRadiance { count, x, y });
    }
    Ok(Texture {
        width,
        height,
        texels,
        color_space: ColorSpace::Linear,
        sampler: Sampler::default(),
    })
}

/// Reads and decodes an environment image file (see [`decode_environment`]).
pub fn load_environment(path: &Path) -> Result<Texture, TextureError> {
    let bytes = std::fs::read(path).map_err(|e| TextureError::Read(e.to_string()))?;
    decode_environment(&bytes)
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

    fn exr(width: u32, height: u32, f: impl Fn(u32, u32) -> [f32; 4]) -> Vec<u8> {
        let img = image::Rgba32FImage::from_fn(width, height, |x, y| image::Rgba(f(x, y)));
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::OpenExr).unwrap();
        out.into_inner()
    }

    fn hdr(width: u32, height: u32, value: f32) -> Vec<u8> {
        let pixels =
            vec![image::Rgb([value, value * 0.5, value * 0.25]); (width * height) as usize];
        let mut out = Vec::new();
        image::codecs::hdr::HdrEncoder::new(&mut out)
            .encode(&pixels, width as usize, height as usize)
            .unwrap();
        out
    }

    #[test]
    fn environments_decode_from_hdr_and_exr_as_linear_radiance() {
        let t = decode_environment(&hdr(8, 4, 3.0)).unwrap();
        assert_eq!(
            (t.width, t.height, t.color_space),
            (8, 4, ColorSpace::Linear)
        );
        // RGBE keeps about 1 % (8-bit mantissas).
        assert!((t.texels[5][0] - 3.0).abs() < 0.03 && (t.texels[5][2] - 0.75).abs() < 0.01);
        let t =
            decode_environment(&exr(6, 3, |x, y| [x as f32 * 10.0, y as f32, 0.5, 1.0])).unwrap();
        assert_eq!(t.texels[2 * 6 + 5], [50.0, 2.0, 0.5, 1.0]);
    }

    #[test]
    fn bad_environments_are_clear_errors() {
        let err = |bytes: &[u8]| decode_environment(bytes).unwrap_err().to_string();
        assert!(err(b"").contains("the file is empty"), "{}", err(b""));
        let mut truncated = exr(16, 8, |_, _| [1.0; 4]);
        truncated.truncate(truncated.len() / 2);
        assert!(
            err(&truncated).contains("cannot decode"),
            "{}",
            err(&truncated)
        );
        let mut truncated = hdr(16, 8, 1.0);
        truncated.truncate(truncated.len() - 40);
        assert!(
            err(&truncated).contains("cannot decode"),
            "{}",
            err(&truncated)
        );
        let nan = exr(4, 2, |x, y| {
            if (x, y) == (3, 1) {
                [f32::NAN, 0.0, 0.0, 1.0]
            } else {
                [1.0; 4]
            }
        });
        assert_eq!(
            err(&nan),
            "1 texels are not finite, non-negative radiance (the first at column 3, row 1)"
        );
        let negative = exr(4, 2, |_, _| [-1.0, 0.0, 0.0, 1.0]);
        assert!(
            err(&negative).starts_with("8 texels are not"),
            "{}",
            err(&negative)
        );
        // A header that declares an image of 200 000 × 200 000 texels is refused by the
        // decoder's limits, before anything that size is allocated.
        let huge = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 200000 +X 200000\n\x02\x02\x01\x00";
        assert!(err(huge).contains("cannot decode"), "{}", err(huge));
        assert!(
            err(&png([1, 2, 3, 255])).contains("Png environment images are not supported"),
            "{}",
            err(&png([1, 2, 3, 255]))
        );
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
