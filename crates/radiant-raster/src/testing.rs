//! Helpers for GPU tests, here and in the workspace's `tests/`: a device or a clear reason
//! why not, error statistics, and reference-image comparison with actual and difference
//! images written on failure.
//!
//! - Without an adapter, a test is skipped with a message, unless `RADIANT_REQUIRE_GPU=1`, in
//!   which case it fails: CI sets it so that GPU tests can never pass silently.
//! - A missing reference image fails the test unless `RADIANT_BLESS=1`, which writes it.
//! - [`compare_with_reference`] compares 8-bit sRGB images with PNG references;
//!   [`compare_hdr_with_reference`] compares linear radiance with EXR references, for the
//!   tracers, whose noise and brightness are measured in radiance.

use std::path::{Path, PathBuf};

use image::{Rgba32FImage, RgbaImage};

use crate::renderer::Renderer;

/// A headless renderer for test `test`, or `None` (after saying why on stderr) when there is no
/// adapter.
///
/// # Panics
///
/// If there is no adapter and `RADIANT_REQUIRE_GPU=1`.
pub fn renderer_or_skip(test: &str) -> Option<Renderer> {
    match Renderer::headless() {
        Ok(r) => {
            eprintln!("{test}: adapter {}", r.context().adapter);
            Some(r)
        }
        Err(e) => {
            if std::env::var("RADIANT_REQUIRE_GPU").as_deref() == Ok("1") {
                panic!("{test}: RADIANT_REQUIRE_GPU=1 but no GPU device could be made: {e}");
            }
            // Straight to the stream, past the test harness's capture, so that the skip is
            // seen in a plain `cargo test`.
            use std::io::Write as _;
            let _ = writeln!(
                std::io::stderr(),
                "{test}: SKIPPED, no GPU device ({e}); set RADIANT_REQUIRE_GPU=1 to make this a failure"
            );
            None
        }
    }
}

/// Summary statistics of a set of per-pixel errors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorStats {
    /// Mean.
    pub mean: f32,
    /// 99th percentile.
    pub p99: f32,
    /// Maximum.
    pub max: f32,
    /// Root mean square.
    pub rmse: f32,
    /// Number of values.
    pub count: usize,
}

impl std::fmt::Display for ErrorStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "mean {:.5}, p99 {:.5}, max {:.5}, rmse {:.5} over {} pixels",
            self.mean, self.p99, self.max, self.rmse, self.count
        )
    }
}

/// Statistics of `errors` (which it sorts). All zero for an empty set.
pub fn error_stats(errors: &mut [f32]) -> ErrorStats {
    if errors.is_empty() {
        return ErrorStats {
            mean: 0.0,
            p99: 0.0,
            max: 0.0,
            rmse: 0.0,
            count: 0,
        };
    }
    errors.sort_by(f32::total_cmp);
    let n = errors.len();
    let sum: f64 = errors.iter().map(|&e| e as f64).sum();
    let sq: f64 = errors.iter().map(|&e| (e as f64) * (e as f64)).sum();
    ErrorStats {
        mean: (sum / n as f64) as f32,
        p99: errors[((n as f64 * 0.99).ceil() as usize).clamp(1, n) - 1],
        max: errors[n - 1],
        rmse: (sq / n as f64).sqrt() as f32,
        count: n,
    }
}

/// Limits for an image comparison, on per-pixel error (the largest channel difference, in
/// `[0, 1]` of 8-bit sRGB).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Largest allowed mean error.
    pub mean: f32,
    /// Largest allowed 99th-percentile error.
    pub p99: f32,
}

/// Compares `actual` with the reference `<dir>/<name>.png`.
///
/// On failure it writes `<name>-<backend>-<adapter>-actual.png` and `-difference.png` into
/// `out_dir` and says where. A missing reference is a failure unless `RADIANT_BLESS=1`, which
/// writes (or overwrites) it.
pub fn compare_with_reference(
    name: &str,
    actual: &RgbaImage,
    reference_dir: &Path,
    out_dir: &Path,
    adapter: &str,
    tolerance: Tolerance,
) -> Result<ErrorStats, String> {
    let dynamic = image::DynamicImage::ImageRgba8(actual.clone());
    let (reference_path, reference) = reference_image(name, reference_dir, "png", &dynamic)?;
    let reference = reference.into_rgba8();
    let stem = output_stem(name, adapter);
    let write_outputs =
        |diff: Option<&RgbaImage>| write_failure_images(out_dir, &stem, "png", &dynamic, diff);
    if reference.dimensions() != actual.dimensions() {
        return Err(format!(
            "{name}: size {:?} differs from the reference's {:?}; {}",
            actual.dimensions(),
            reference.dimensions(),
            write_outputs(None)
        ));
    }
    let mut errors = Vec::with_capacity((actual.width() * actual.height()) as usize);
    let mut diff = RgbaImage::new(actual.width(), actual.height());
    for ((a, r), d) in actual
        .pixels()
        .zip(reference.pixels())
        .zip(diff.pixels_mut())
    {
        let e = (0..3)
            .map(|c| (a.0[c] as i32 - r.0[c] as i32).unsigned_abs())
            .max()
            .unwrap_or(0);
        errors.push(e as f32 / 255.0);
        let v = (e * 8).min(255) as u8;
        d.0 = [v, v, v, 255];
    }
    let stats = error_stats(&mut errors);
    if stats.mean > tolerance.mean || stats.p99 > tolerance.p99 {
        return Err(format!(
            "{name}: differs from {}: {stats}; tolerance mean {} and p99 {}; {}",
            reference_path.display(),
            tolerance.mean,
            tolerance.p99,
            write_outputs(Some(&diff))
        ));
    }
    Ok(stats)
}

/// Whether `RADIANT_BLESS=1` asks the image tests to write their references.
pub fn blessing() -> bool {
    std::env::var("RADIANT_BLESS").as_deref() == Ok("1")
}

/// `<name>-<adapter>` with everything but letters, digits and `-` made `_`, for file names.
fn output_stem(name: &str, adapter: &str) -> String {
    format!("{name}-{adapter}")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The reference `<dir>/<name>.<ext>` and its path, written from `actual` first when
/// [`blessing`]. A missing or unreadable reference is an error that says how to make one.
fn reference_image(
    name: &str,
    dir: &Path,
    ext: &str,
    actual: &image::DynamicImage,
) -> Result<(PathBuf, image::DynamicImage), String> {
    let path = dir.join(format!("{name}.{ext}"));
    if blessing() {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        actual
            .save(&path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        eprintln!("{name}: blessed {}", path.display());
    }
    match image::open(&path) {
        Ok(reference) => Ok((path, reference)),
        Err(e) => Err(format!(
            "{name}: no usable reference image at {} ({e}); run with RADIANT_BLESS=1 to create it",
            path.display()
        )),
    }
}

/// Writes `actual` as `<stem>-actual.<ext>` and `diff` as `<stem>-difference.png` into
/// `out_dir`, and says where, for a failure message.
fn write_failure_images(
    out_dir: &Path,
    stem: &str,
    ext: &str,
    actual: &image::DynamicImage,
    diff: Option<&RgbaImage>,
) -> String {
    let _ = std::fs::create_dir_all(out_dir);
    let a = out_dir.join(format!("{stem}-actual.{ext}"));
    let _ = actual.save(&a);
    let mut msg = format!("actual image: {}", a.display());
    if let Some(d) = diff {
        let p = out_dir.join(format!("{stem}-difference.png"));
        let _ = d.save(&p);
        msg.push_str(&format!(", difference image: {}", p.display()));
    }
    msg
}

/// Limits for comparing linear-radiance images.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HdrTolerance {
    /// Largest relative difference of the two images' mean radiance, in any channel: what
    /// catches a wrong exposure or an extra light.
    pub image_mean: f32,
    /// Largest mean of the per-pixel error (see [`HdrStats::pixels`]).
    pub pixel_mean: f32,
    /// Largest 99th percentile of the per-pixel error.
    pub pixel_p99: f32,
}

/// How two linear-radiance images differ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HdrStats {
    /// The largest relative difference of the images' mean radiance, over the channels.
    pub image_mean: f32,
    /// Per pixel, the largest channel's `|actual − reference| / (reference + floor)`, where
    /// the floor is a tenth of the reference's mean radiance, so that dark pixels do not
    /// dominate.
    pub pixels: ErrorStats,
}

impl std::fmt::Display for HdrStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "image mean {:+.3} %, relative pixel error {}",
            self.image_mean * 100.0,
            self.pixels
        )
    }
}

/// The mean of each colour channel.
fn channel_means(img: &Rgba32FImage) -> [f64; 3] {
    let n = (img.width() as f64 * img.height() as f64).max(1.0);
    let mut sum = [0f64; 3];
    for p in img.pixels() {
        for (s, v) in sum.iter_mut().zip(p.0) {
            *s += v as f64;
        }
    }
    sum.map(|s| s / n)
}

/// How linear radiance `actual` differs from `reference` (same size): the statistics, and the
/// per-pixel error as an image (white at 25 %).
pub fn hdr_stats(actual: &Rgba32FImage, reference: &Rgba32FImage) -> (HdrStats, RgbaImage) {
    let (a_mean, r_mean) = (channel_means(actual), channel_means(reference));
    // `f32::max` drops a NaN, so a non-finite value is made an infinite error first.
    let finite_or_inf = |e: f32| if e.is_finite() { e } else { f32::INFINITY };
    let image_mean = (0..3)
        .map(|c| finite_or_inf(((a_mean[c] - r_mean[c]) / r_mean[c].max(1e-12)).abs() as f32))
        .fold(0.0, f32::max);
    let floor = 0.1 * (r_mean.iter().sum::<f64>() / 3.0) as f32;
    let mut errors = Vec::with_capacity((actual.width() * actual.height()) as usize);
    let mut diff = RgbaImage::new(actual.width(), actual.height());
    for ((a, r), d) in actual
        .pixels()
        .zip(reference.pixels())
        .zip(diff.pixels_mut())
    {
        let e = (0..3)
            .map(|c| finite_or_inf((a.0[c] - r.0[c]).abs() / (r.0[c].max(0.0) + floor)))
            .fold(0.0, f32::max);
        errors.push(e);
        let v = (e * 4.0 * 255.0).clamp(0.0, 255.0) as u8;
        d.0 = [v, v, v, 255];
    }
    let stats = HdrStats {
        image_mean,
        pixels: error_stats(&mut errors),
    };
    (stats, diff)
}

/// Compares linear radiance `actual` with the reference `<dir>/<name>.exr`.
///
/// On failure it writes `<name>-<adapter>-actual.exr` and `-difference.png` (the per-pixel
/// error, white at 25 %) into `out_dir` and says where. A missing reference is a failure unless
/// [`blessing`], when `actual` is written as the reference: render it converged when blessing.
pub fn compare_hdr_with_reference(
    name: &str,
    actual: &Rgba32FImage,
    reference_dir: &Path,
    out_dir: &Path,
    adapter: &str,
    tolerance: HdrTolerance,
) -> Result<HdrStats, String> {
    let dynamic = image::DynamicImage::ImageRgba32F(actual.clone());
    let (reference_path, reference) = reference_image(name, reference_dir, "exr", &dynamic)?;
    compare_hdr(
        name,
        actual,
        (&reference_path, &reference.into_rgba32f()),
        out_dir,
        adapter,
        tolerance,
    )
}

/// Compares linear radiance `actual` with a reference another test made (another pass's
/// converged image, say): like [`compare_hdr_with_reference`], but it never blesses, so that a
/// blessing run cannot overwrite that reference with this pass's image.
pub fn compare_hdr_against(
    name: &str,
    actual: &Rgba32FImage,
    reference_path: &Path,
    out_dir: &Path,
    adapter: &str,
    tolerance: HdrTolerance,
) -> Result<HdrStats, String> {
    let reference = image::open(reference_path)
        .map_err(|e| {
            format!(
                "{name}: no usable reference image at {} ({e}); the test that renders it converged makes it with RADIANT_BLESS=1",
                reference_path.display()
            )
        })?
        .into_rgba32f();
    compare_hdr(
        name,
        actual,
        (reference_path, &reference),
        out_dir,
        adapter,
        tolerance,
    )
}

/// The comparison of [`compare_hdr_with_reference`] and [`compare_hdr_against`].
fn compare_hdr(
    name: &str,
    actual: &Rgba32FImage,
    (reference_path, reference): (&Path, &Rgba32FImage),
    out_dir: &Path,
    adapter: &str,
    tolerance: HdrTolerance,
) -> Result<HdrStats, String> {
    let dynamic = image::DynamicImage::ImageRgba32F(actual.clone());
    let stem = output_stem(name, adapter);
    let write_outputs =
        |diff: Option<&RgbaImage>| write_failure_images(out_dir, &stem, "exr", &dynamic, diff);
    if reference.dimensions() != actual.dimensions() {
        return Err(format!(
            "{name}: size {:?} differs from the reference's {:?}; {}",
            actual.dimensions(),
            reference.dimensions(),
            write_outputs(None)
        ));
    }
    let (stats, diff) = hdr_stats(actual, reference);
    let within = stats.image_mean <= tolerance.image_mean
        && stats.pixels.mean <= tolerance.pixel_mean
        && stats.pixels.p99 <= tolerance.pixel_p99;
    if !within {
        return Err(format!(
            "{name}: differs from {}: {stats}; tolerance image mean {} %, pixel mean {} and p99 {}; {}",
            reference_path.display(),
            tolerance.image_mean * 100.0,
            tolerance.pixel_mean,
            tolerance.pixel_p99,
            write_outputs(Some(&diff))
        ));
    }
    Ok(stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comparison_catches_a_change_and_writes_actual_and_difference() {
        let dir = std::env::temp_dir().join(format!("radiant-testing-{}", std::process::id()));
        let refs = dir.join("refs");
        let out = dir.join("out");
        let mut img = RgbaImage::from_pixel(16, 16, image::Rgba([100, 100, 100, 255]));
        std::fs::create_dir_all(&refs).unwrap();
        img.save(refs.join("x.png")).unwrap();
        let tol = Tolerance {
            mean: 0.01,
            p99: 0.05,
        };
        assert!(compare_with_reference("x", &img, &refs, &out, "test", tol).is_ok());
        // A 4×4 block changes by a lot: the p99 catches it even though the mean is small.
        for y in 0..4 {
            for x in 0..4 {
                img.put_pixel(x, y, image::Rgba([255, 0, 0, 255]));
            }
        }
        let err = compare_with_reference("x", &img, &refs, &out, "test", tol).unwrap_err();
        assert!(err.contains("differs"), "{err}");
        assert!(
            out.join("x-test-actual.png").exists() && out.join("x-test-difference.png").exists(),
            "{err}"
        );
        let missing = compare_with_reference("nope", &img, &refs, &out, "test", tol).unwrap_err();
        assert!(missing.contains("RADIANT_BLESS=1"), "{missing}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn the_hdr_comparison_catches_a_brighter_image_and_noise() {
        let dir = std::env::temp_dir().join(format!("radiant-testing-hdr-{}", std::process::id()));
        let (refs, out) = (dir.join("refs"), dir.join("out"));
        std::fs::create_dir_all(&refs).unwrap();
        let reference = Rgba32FImage::from_fn(16, 16, |x, y| {
            image::Rgba([0.1 + x as f32 * 0.05, 0.2, 0.05 + y as f32 * 0.1, 1.0])
        });
        reference.save(refs.join("r.exr")).unwrap();
        let tol = HdrTolerance {
            image_mean: 0.01,
            pixel_mean: 0.02,
            pixel_p99: 0.1,
        };
        let same = compare_hdr_with_reference("r", &reference, &refs, &out, "t", tol).unwrap();
        assert_eq!((same.image_mean, same.pixels.max), (0.0, 0.0));
        // 2 % brighter everywhere: within the pixel limits, but not the mean's.
        let mut brighter = reference.clone();
        brighter.pixels_mut().for_each(|p| p.0[0] *= 1.02);
        let err = compare_hdr_with_reference("r", &brighter, &refs, &out, "t", tol).unwrap_err();
        assert!(err.contains("image mean +2.000 %"), "{err}");
        assert!(out.join("r-t-actual.exr").exists() && out.join("r-t-difference.png").exists());
        // Noise that averages out: the mean holds, the percentile catches it.
        let mut noisy = reference.clone();
        for (i, p) in noisy.pixels_mut().enumerate() {
            p.0[1] *= if i % 2 == 0 { 1.5 } else { 0.5 };
        }
        let err = compare_hdr_with_reference("r", &noisy, &refs, &out, "t", tol).unwrap_err();
        assert!(err.contains("image mean +0.000 %"), "{err}");
        // A NaN pixel fails.
        let mut nan = reference.clone();
        nan.get_pixel_mut(3, 3).0[2] = f32::NAN;
        assert!(compare_hdr_with_reference("r", &nan, &refs, &out, "t", tol).is_err());
        let missing = compare_hdr_with_reference("nope", &reference, &refs, &out, "t", tol);
        assert!(missing.unwrap_err().contains("RADIANT_BLESS=1"));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn error_stats_percentiles() {
        let mut v: Vec<f32> = (1..=100).map(|i| i as f32).collect();
        let s = error_stats(&mut v);
        assert_eq!((s.p99, s.max, s.count), (99.0, 100.0, 100));
        assert!((s.mean - 50.5).abs() < 1e-4);
    }
}
