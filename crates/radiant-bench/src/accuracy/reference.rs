//! The converged path-traced references, cached, and what a path tracer's error curve says.

use super::*;

/// Part of every cached reference's name: raised whenever a scene changes, so that no
/// reference of an older scene is read back (2: the Cornell box's blocks got flat normals).
pub(super) const REFERENCE_VERSION: u32 = 2;

/// The row label of the path tracer's sweep with `sampler`.
pub(super) fn path_pass(sampler: Sampling) -> String {
    match sampler {
        Sampling::Sobol => "path".into(),
        other => format!("path, {}", other.name()),
    }
}

/// How the path tracer's RMSE fell over the spp sweep with one sampler.
pub(super) struct PathFit {
    /// The least-squares slope of ln RMSE against ln spp.
    pub(super) slope: f64,
    /// The RMSE at the most samples.
    pub(super) last_rmse: f64,
}

/// The least-squares slope of `ln y` against `x`, over points `(x, y)`.
pub(super) fn log_log_slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let fit: Vec<(f64, f64)> = points.iter().map(|&(x, y)| (x, y.ln())).collect();
    let (mx, my) = (
        fit.iter().map(|p| p.0).sum::<f64>() / n,
        fit.iter().map(|p| p.1).sum::<f64>() / n,
    );
    fit.iter().map(|(x, y)| (x - mx) * (y - my)).sum::<f64>()
        / fit.iter().map(|(x, _)| (x - mx).powi(2)).sum::<f64>()
}

/// A converged path-traced reference of `spp` samples, cached under `cache`, as two independent
/// halves whose difference estimates its own error (the RMSE of the mean ≈ RMSE(h₁ − h₂)/2).
pub(super) fn path_reference(
    renderer: &mut Renderer,
    w: &World,
    name: &str,
    size: (u32, u32),
    spp: u32,
    cache: &Path,
) -> Result<(Vec<Vec3>, f64), String> {
    let file = cache.join(format!(
        "{name}-{}x{}-{spp}spp-v{REFERENCE_VERSION}.exr",
        size.0, size.1
    ));
    let err_file = file.with_extension("error.txt");
    if let (Ok(img), Ok(err)) = (
        radiant::image::open(&file),
        std::fs::read_to_string(&err_file),
    ) {
        let img = img.into_rgba32f();
        if img.dimensions() == size
            && let Ok(e) = err.trim().parse::<f64>()
        {
            println!(
                "  reference: {} (cached; estimated RMSE {e:.5})",
                file.display()
            );
            return Ok((
                img.pixels()
                    .map(|p| Vec3::new(p.0[0], p.0[1], p.0[2]))
                    .collect(),
                e,
            ));
        }
    }
    let t0 = Instant::now();
    let half = |seed: u64, renderer: &mut Renderer| -> Result<Rgba32FImage, String> {
        let settings = FrameSettings {
            integrator: Integrator::Path,
            backend: Backend::Cpu,
            trace: TraceSettings {
                spp: spp / 2,
                max_depth: 32,
                seed,
                ..TraceSettings::default()
            },
            background: w.background,
            ..FrameSettings::default()
        };
        Ok(renderer
            .render_image(&w.world, &w.store, w.camera, size, &settings, |_, _| {})
            .map_err(|e| e.to_string())?
            .0)
    };
    let a = half(0xa11ce, renderer)?;
    let b = half(0xb0b, renderer)?;
    let mut mean = Rgba32FImage::new(size.0, size.1);
    let (mut se, mut n) = (0.0f64, 0.0f64);
    for ((pa, pb), pm) in a.pixels().zip(b.pixels()).zip(mean.pixels_mut()) {
        for c in 0..3 {
            let d = pa.0[c] as f64 - pb.0[c] as f64;
            se += d * d;
            n += 1.0;
            pm.0[c] = 0.5 * (pa.0[c] + pb.0[c]);
        }
        pm.0[3] = 1.0;
    }
    let est = (se / n).sqrt() / 2.0;
    std::fs::create_dir_all(cache).map_err(|e| e.to_string())?;
    radiant::output::save(&mean, &file, Default::default()).map_err(|e| e.to_string())?;
    std::fs::write(&err_file, format!("{est}\n")).map_err(|e| e.to_string())?;
    println!(
        "  reference: {} ({spp} spp in {:.1} s; estimated RMSE {est:.5})",
        file.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok((
        mean.pixels()
            .map(|p| Vec3::new(p.0[0], p.0[1], p.0[2]))
            .collect(),
        est,
    ))
}

// ---------------------------------------------------------------------------------------------
// The benchmark
// ---------------------------------------------------------------------------------------------
