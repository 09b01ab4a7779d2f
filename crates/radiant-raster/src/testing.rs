//! Helpers for GPU tests, here and in the workspace's `tests/`: a device or a clear reason
//! why not, error statistics, and reference-image comparison with actual and difference
//! images written on failure.
//!
//! - Without an adapter, a test is skipped with a message, unless `RADIANT_REQUIRE_GPU=1`, in
//!   which case it fails: CI sets it so that GPU tests can never pass silently.
//! - A missing reference image fails the test unless `RADIANT_BLESS=1`, which writes it.

use std::path::{Path, PathBuf};

use image::RgbaImage;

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
            eprintln!(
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
    let reference_path = reference_dir.join(format!("{name}.png"));
    let bless = std::env::var("RADIANT_BLESS").as_deref() == Ok("1");
    if bless {
        std::fs::create_dir_all(reference_dir).map_err(|e| e.to_string())?;
        actual
            .save(&reference_path)
            .map_err(|e| format!("{}: {e}", reference_path.display()))?;
        eprintln!("{name}: blessed {}", reference_path.display());
    }
    let reference = match image::open(&reference_path) {
        Ok(i) => i.into_rgba8(),
        Err(e) => {
            return Err(format!(
                "{name}: no usable reference image at {} ({e}); run with RADIANT_BLESS=1 to create it",
                reference_path.display()
            ));
        }
    };
    let write_outputs = |diff: Option<&RgbaImage>| -> String {
        let stem: String = format!("{name}-{adapter}")
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        let _ = std::fs::create_dir_all(out_dir);
        let a: PathBuf = out_dir.join(format!("{stem}-actual.png"));
        let _ = actual.save(&a);
        let mut msg = format!("actual image: {}", a.display());
        if let Some(d) = diff {
            let p = out_dir.join(format!("{stem}-difference.png"));
            let _ = d.save(&p);
            msg.push_str(&format!(", difference image: {}", p.display()));
        }
        msg
    };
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
    fn error_stats_percentiles() {
        let mut v: Vec<f32> = (1..=100).map(|i| i as f32).collect();
        let s = error_stats(&mut v);
        assert_eq!((s.p99, s.max, s.count), (99.0, 100.0, 100));
        assert!((s.mean - 50.5).abs() < 1e-4);
    }
}
