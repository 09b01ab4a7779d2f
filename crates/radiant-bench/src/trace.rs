//! `radiant trace-bench`.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use crate::median;

use crate::rays::{
    bounce_rays, cast, grid_of_copies, primary_rays, read_rays, write_rays, write_results,
};
use radiant::crates::assets::gltf::load_flattened;
use radiant::crates::trace::triangle::TriangleBlas;

/// Options of `trace-bench`.
pub struct Options {
    /// The model: `.gltf` or `.glb`, its default scene flattened with its node transforms.
    pub model: PathBuf,
    /// A ray file to cast instead of the built-in sets.
    pub rays: Option<PathBuf>,
    /// Where to write the results (one little-endian f32 per ray).
    pub out: Option<PathBuf>,
    /// Threads (default: all cores).
    pub threads: Option<usize>,
    /// Any-hit queries (shadow rays) instead of closest-hit.
    pub any_hit: bool,
    /// End with one JSON line of the figures.
    pub json: bool,
    /// Replicate the model on a K×K×K grid.
    pub grid: u32,
    /// Timed runs per ray set; the median is reported.
    pub runs: usize,
    /// Side of the square image of built-in primary rays.
    pub primary_size: u32,
    /// Number of built-in bounce rays.
    pub bounces: usize,
    /// Write the built-in ray sets to `DIR/primary.rays` and `DIR/bounce.rays`.
    pub save_rays: Option<PathBuf>,
}

/// Builds the BVH, casts the ray sets and prints Mrays/s for each.
pub fn run(opts: &Options) -> Result<(), String> {
    let threads = opts
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| e.to_string())?;
    let (mut mesh, warnings) = load_flattened(&opts.model, None).map_err(|e| e.to_string())?;
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    if opts.grid > 1 {
        mesh = grid_of_copies(&mesh, opts.grid);
    }
    let t0 = Instant::now();
    let blas = pool.install(|| TriangleBlas::new(&mesh));
    let build = t0.elapsed();
    let tris = blas.triangle_count();
    println!(
        "model: {} ({}{tris} triangles), BVH built in {:.3} s on {threads} thread(s): {} nodes of 32 bytes, depth {}, collapsed to {} four-wide nodes of 128 bytes, {} levels",
        opts.model.display(),
        if opts.grid > 1 {
            format!("{0}×{0}×{0} copies, ", opts.grid)
        } else {
            String::new()
        },
        build.as_secs_f64(),
        blas.bvh.nodes.len(),
        blas.bvh.depth,
        blas.wide.node_count(),
        blas.wide.depth()
    );
    let sets = match &opts.rays {
        Some(path) => vec![(path.display().to_string(), read_rays(path)?)],
        None => {
            let (min, max) = blas.bvh.bounds().ok_or("the model has no triangles")?;
            let primary = primary_rays(min, max, opts.primary_size, opts.primary_size);
            let bounce = bounce_rays(&mesh, opts.bounces, 7);
            if let Some(dir) = &opts.save_rays {
                std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
                for (file, rays) in [("primary.rays", &primary), ("bounce.rays", &bounce)] {
                    let path = dir.join(file);
                    write_rays(&path, rays)?;
                    println!("wrote {} rays to {}", rays.len(), path.display());
                }
            }
            vec![
                (
                    format!("primary ({0}×{0}, tiled)", opts.primary_size),
                    primary,
                ),
                (
                    "bounce (cosine, from random surface points)".to_string(),
                    bounce,
                ),
            ]
        }
    };
    let mode = if opts.any_hit {
        "any-hit"
    } else {
        "closest-hit"
    };
    let mut all_results = Vec::new();
    let (mut total_rays, mut total_time) = (0usize, Duration::ZERO);
    let mut per_set = Vec::new();
    for (name, rays) in &sets {
        let mut times = Vec::new();
        let mut results = Vec::new();
        for _ in 0..opts.runs.max(1) {
            let (r, t) = pool.install(|| cast(&blas, rays, opts.any_hit));
            times.push(t);
            results = r;
        }
        let t = median(times);
        let hits = results.iter().filter(|v| v.is_finite()).count();
        let mrays = rays.len() as f64 / t.as_secs_f64() / 1e6;
        println!(
            "{name}: {} rays, {mode}, {threads} thread(s): {:.3} s (median of {}), {mrays:.2} Mrays/s, {:.1} % hit",
            rays.len(),
            t.as_secs_f64(),
            opts.runs.max(1),
            100.0 * hits as f64 / rays.len().max(1) as f64
        );
        per_set.push(mrays);
        total_rays += rays.len();
        total_time += t;
        all_results.extend(results);
    }
    if let Some(out) = &opts.out {
        write_results(out, &all_results)?;
        println!("wrote {} results to {}", all_results.len(), out.display());
    }
    if opts.json {
        let mut line = format!(
            "{{\"tris\":{tris},\"rays\":{total_rays},\"threads\":{threads},\"build_s\":{:.6},\"mrays_s\":{:.4}",
            build.as_secs_f64(),
            total_rays as f64 / total_time.as_secs_f64().max(1e-12) / 1e6
        );
        if opts.rays.is_none() {
            line.push_str(&format!(
                ",\"primary_mrays_s\":{:.4},\"bounce_mrays_s\":{:.4}",
                per_set[0], per_set[1]
            ));
        }
        line.push_str(&format!(",\"mode\":\"{mode}\"}}"));
        println!("{line}");
    }
    Ok(())
}
