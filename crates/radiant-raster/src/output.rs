//! Writing rendered images: linear f32 in memory, PNG (tone-mapped, sRGB-encoded) and EXR
//! (linear radiance, untouched).

use std::path::{Path, PathBuf};

use image::{Rgba32FImage, RgbaImage};
pub use radiant_scene::{linear_to_srgb, srgb_to_linear};
use thiserror::Error;

/// How HDR radiance is squeezed into `[0, 1]` for 8-bit output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum ToneMap {
    /// Clip at 1: what the radiance values say, as long as they fit.
    #[default]
    Clamp,
    /// `x / (1 + x)` per channel.
    Reinhard,
    /// Narkowicz's fit of the ACES filmic curve.
    AcesFilmic,
}

impl std::str::FromStr for ToneMap {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "clamp" | "none" => Ok(ToneMap::Clamp),
            "reinhard" => Ok(ToneMap::Reinhard),
            "aces" | "aces-filmic" => Ok(ToneMap::AcesFilmic),
            _ => Err(format!(
                "unknown tone map `{s}` (expected clamp, reinhard or aces)"
            )),
        }
    }
}

/// Settings for 8-bit output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exposure {
    /// Exposure in stops: radiance is multiplied by `2^ev` before tone mapping.
    pub ev: f32,
    /// The tone curve.
    pub tone_map: ToneMap,
}

impl Default for Exposure {
    fn default() -> Self {
        Self {
            ev: 0.0,
            tone_map: ToneMap::Clamp,
        }
    }
}

/// Why an image could not be written.
#[derive(Debug, Error)]
#[error("{path}: {cause}")]
pub struct OutputError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong.
    pub cause: String,
}

/// Applies exposure and the tone curve to one linear value; the result is in `[0, 1]`.
/// NaN becomes 0.
pub fn tone_map(x: f32, exposure: Exposure) -> f32 {
    // Beyond 1e6 every curve is at 1; clamping there keeps the rational curves from inf/inf.
    let x = x * exposure.ev.exp2();
    if x.is_nan() {
        return 0.0;
    }
    let x = x.clamp(0.0, 1e6);
    let y = match exposure.tone_map {
        ToneMap::Clamp => x,
        ToneMap::Reinhard => x / (1.0 + x.max(0.0)),
        ToneMap::AcesFilmic => {
            let (a, b, c, d, e) = (2.51, 0.03, 2.43, 0.59, 0.14);
            (x * (a * x + b)) / (x * (c * x + d) + e)
        }
    };
    y.clamp(0.0, 1.0)
}

/// Converts linear radiance to 8-bit sRGB, with `exposure`. Alpha is kept (clamped).
pub fn to_srgb8(image: &Rgba32FImage, exposure: Exposure) -> RgbaImage {
    let mut out = RgbaImage::new(image.width(), image.height());
    for (o, p) in out.pixels_mut().zip(image.pixels()) {
        let c = |x: f32| (linear_to_srgb(tone_map(x, exposure)) * 255.0 + 0.5) as u8;
        o.0 = [
            c(p.0[0]),
            c(p.0[1]),
            c(p.0[2]),
            (p.0[3].clamp(0.0, 1.0) * 255.0 + 0.5) as u8,
        ];
    }
    out
}

/// Writes `image` to `path`: an `.exr` gets the linear radiance untouched, a `.png` gets
/// [`to_srgb8`] with `exposure`. Other extensions are an error.
pub fn save(image: &Rgba32FImage, path: &Path, exposure: Exposure) -> Result<(), OutputError> {
    let err = |cause: String| OutputError {
        path: path.to_path_buf(),
        cause,
    };
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("png") => to_srgb8(image, exposure)
            .save_with_format(path, image::ImageFormat::Png)
            .map_err(|e| err(e.to_string())),
        Some("exr") => image::DynamicImage::ImageRgba32F(image.clone())
            .save_with_format(path, image::ImageFormat::OpenExr)
            .map_err(|e| err(e.to_string())),
        other => Err(err(format!(
            "unsupported output format {} (use .png or .exr)",
            other.map_or("(no extension)".to_string(), |e| format!(".{e}"))
        ))),
    }
}

/// `img` averaged over `factor × factor` blocks: a supersampled render box-filtered to its
/// pixels (to compare a pass that samples each pixel once with an antialiased reference, or
/// to antialias a CPU render). The size is rounded down to whole blocks.
pub fn downsample(img: &Rgba32FImage, factor: u32) -> Rgba32FImage {
    let k = factor.max(1);
    let (w, h) = (img.width() / k, img.height() / k);
    let mut out = Rgba32FImage::new(w, h);
    for (x, y, p) in out.enumerate_pixels_mut() {
        let mut sum = [0f32; 4];
        for dy in 0..k {
            for dx in 0..k {
                let q = img.get_pixel(x * k + dx, y * k + dy).0;
                for (s, v) in sum.iter_mut().zip(q) {
                    *s += v;
                }
            }
        }
        p.0 = sum.map(|s| s / (k * k) as f32);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_and_hits_known_points() {
        for i in 0..=100 {
            let x = i as f32 / 100.0;
            assert!((srgb_to_linear(linear_to_srgb(x)) - x).abs() < 1e-5);
        }
        assert!((linear_to_srgb(0.5) - 0.735_356_7).abs() < 1e-5);
        assert!(
            (linear_to_srgb(2.0) - 1.0).abs() < 1e-6,
            "values above 1 encode as 1"
        );
    }

    #[test]
    fn tone_maps_stay_in_range_and_handle_nan() {
        for tm in [ToneMap::Clamp, ToneMap::Reinhard, ToneMap::AcesFilmic] {
            let e = Exposure {
                ev: 1.0,
                tone_map: tm,
            };
            for x in [0.0, 0.1, 1.0, 10.0, 1e30, f32::INFINITY] {
                let y = tone_map(x, e);
                assert!((0.0..=1.0).contains(&y), "{tm:?}({x}) = {y}");
            }
            assert_eq!(tone_map(f32::NAN, e), 0.0);
        }
        assert_eq!(
            tone_map(
                0.25,
                Exposure {
                    ev: 1.0,
                    tone_map: ToneMap::Clamp
                }
            ),
            0.5
        );
    }

    #[test]
    fn exr_keeps_linear_values_and_bad_extension_errors() {
        let dir = std::env::temp_dir().join(format!("radiant-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut img = Rgba32FImage::new(2, 1);
        img.put_pixel(0, 0, image::Rgba([12.5, 0.25, 0.0, 1.0]));
        let path = dir.join("x.exr");
        save(&img, &path, Exposure::default()).unwrap();
        let back = image::open(&path).unwrap().into_rgba32f();
        assert_eq!(back.get_pixel(0, 0).0, [12.5, 0.25, 0.0, 1.0]);
        let e = save(&img, &dir.join("x.bmp"), Exposure::default()).unwrap_err();
        assert!(
            e.to_string().contains("unsupported output format .bmp"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn downsampling_averages_blocks() {
        let mut img = Rgba32FImage::new(4, 2);
        for (x, _, p) in img.enumerate_pixels_mut() {
            p.0 = [x as f32, 1.0, 0.0, 1.0];
        }
        let small = downsample(&img, 2);
        assert_eq!(small.dimensions(), (2, 1));
        assert_eq!(small.get_pixel(0, 0).0, [0.5, 1.0, 0.0, 1.0]);
        assert_eq!(small.get_pixel(1, 0).0, [2.5, 1.0, 0.0, 1.0]);
    }
}
