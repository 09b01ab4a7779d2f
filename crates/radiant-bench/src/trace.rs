//! `radiant trace-bench`.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use crate::median;

use crate::embree::{self, HitAgreement};
use crate::rays::{
    bounce_rays, cast, grid_of_copies, primary_rays, read_rays, write_glb, write_rays,
    write_results,
};
use radiant::crates::assets::gltf::load_flattened;
use radiant::crates::trace::triangle::TriangleBlas;
use radiant::crates::trace::wide::{Bvh8, Kernel};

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
    /// Write the triangles the hierarchy is built over (the `--grid` included) as a `.glb`.
    pub save_model: Option<PathBuf>,
    /// The `embree-bench` harness, to time Embree 4 in turns with radiant on the same rays.
    pub embree: Option<PathBuf>,
    /// With `embree`: rounds of (radiant's `runs`, then one Embree run) per ray set.
    pub rounds: usize,
    /// The slab-test kernel (default: [`Kernel::best`]).
    pub kernel: Option<Kernel>,
    /// Build with spatial splits ([`TriangleBlas::with_spatial_splits`]).
    pub spatial_splits: bool,
}

impl Options {
    /// Resolves `--embree`: absent is `None`; given without a path, the harness
    /// [`embree::default_harness`] finds, or an error if it finds none; given a path, that
    /// file, which must exist.
    pub fn embree_harness(arg: Option<Option<PathBuf>>) -> Result<Option<PathBuf>, String> {
        match arg {
            None => Ok(None),
            Some(None) => embree::default_harness().map(Some).ok_or_else(|| {
                "--embree: no harness found; give its path, or set RADIANT_EMBREE_BENCH".to_string()
            }),
            Some(Some(p)) if p.is_file() => Ok(Some(p)),
            Some(Some(p)) => Err(format!("--embree: {}: no such file", p.display())),
        }
    }
}

/// Embree's side of one ray set: its figure per round, radiant's best per round, and how the
/// hits compare.
struct Anchor {
    embree: Vec<f64>,
    ours_best: Vec<f64>,
    hits: HitAgreement,
}

/// A scratch folder for the files Embree is given, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new() -> Result<Self, String> {
        let dir = std::env::temp_dir().join(format!("radiant-trace-bench-{}", std::process::id()));
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        Ok(Self(dir))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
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
    let mut blas = if opts.spatial_splits {
        TriangleBlas::with_spatial_splits(&mesh.positions, &mesh.indices)
    } else {
        pool.install(|| TriangleBlas::new(&mesh))
    };
    let build = t0.elapsed();
    if let Some(k) = opts.kernel {
        blas.set_kernel(k).map_err(|e| e.to_string())?;
    }
    let tris = blas.triangle_count();
    println!(
        "model: {} ({}{tris} triangles), BVH built in {:.3} s on {} thread(s){}: {} nodes of 32 bytes, depth {}, {} triangle references, collapsed to {} eight-wide nodes of {} bytes, {} levels; {} kernel",
        opts.model.display(),
        if opts.grid > 1 {
            format!("{0}×{0}×{0} copies, ", opts.grid)
        } else {
            String::new()
        },
        build.as_secs_f64(),
        if opts.spatial_splits { 1 } else { threads },
        if opts.spatial_splits {
            " with spatial splits"
        } else {
            ""
        },
        blas.bvh.nodes.len(),
        blas.bvh.depth,
        blas.bvh.order.len(),
        blas.wide.node_count(),
        Bvh8::node_bytes(),
        blas.wide.depth(),
        blas.wide.kernel().name()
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
    if let Some(path) = &opts.save_model {
        write_glb(path, &mesh)?;
        println!("wrote the {tris} triangles to {}", path.display());
    }
    let scratch = opts.embree.as_ref().map(|_| Scratch::new()).transpose()?;
    let embree_model = match &scratch {
        Some(dir) => {
            let path = dir.0.join("model.glb");
            write_glb(&path, &mesh)?;
            Some(path)
        }
        None => None,
    };
    let diagonal = blas
        .bvh
        .bounds()
        .map_or(1.0, |(min, max)| (max - min).length());
    let mode = if opts.any_hit {
        "any-hit"
    } else {
        "closest-hit"
    };
    let mut all_results = Vec::new();
    let (mut total_rays, mut total_time) = (0usize, Duration::ZERO);
    let mut per_set = Vec::new();
    let mut anchors = Vec::new();
    for (set, (name, rays)) in sets.iter().enumerate() {
        let rays_file = match (&scratch, &opts.rays) {
            (Some(_), Some(path)) => Some(path.clone()),
            (Some(dir), None) => {
                let path = dir.0.join(format!("set{set}.rays"));
                write_rays(&path, rays)?;
                Some(path)
            }
            (None, _) => None,
        };
        let mut times = Vec::new();
        let mut results = Vec::new();
        let mut anchor = Anchor {
            embree: Vec::new(),
            ours_best: Vec::new(),
            hits: HitAgreement::default(),
        };
        let rounds = if scratch.is_some() {
            opts.rounds.max(1)
        } else {
            1
        };
        for _ in 0..rounds {
            let mut best = Duration::MAX;
            for _ in 0..opts.runs.max(1) {
                let (r, t) = pool.install(|| cast(&blas, rays, opts.any_hit));
                times.push(t);
                best = best.min(t);
                results = r;
            }
            anchor
                .ours_best
                .push(rays.len() as f64 / best.as_secs_f64() / 1e6);
            if let (Some(harness), Some(model), Some(file), Some(dir)) =
                (&opts.embree, &embree_model, &rays_file, &scratch)
            {
                let hits = dir.0.join("embree.hits");
                let e = embree::run(harness, model, file, threads, &hits)?;
                anchor.embree.push(if opts.any_hit {
                    e.any_mrays_s
                } else {
                    e.closest_mrays_s
                });
                let theirs = embree::read_hits(&hits)?;
                anchor.hits = if opts.any_hit {
                    embree::compare_occlusion(&results, &theirs, diagonal)
                } else {
                    embree::compare_hits(&results, &theirs, diagonal)
                };
            }
        }
        let runs = times.len();
        let t = median(times);
        let hits = results.iter().filter(|v| v.is_finite()).count();
        let mrays = rays.len() as f64 / t.as_secs_f64() / 1e6;
        println!(
            "{name}: {} rays, {mode}, {threads} thread(s): {:.3} s (median of {}), {mrays:.2} Mrays/s, {:.1} % hit",
            rays.len(),
            t.as_secs_f64(),
            runs,
            100.0 * hits as f64 / rays.len().max(1) as f64
        );
        if !anchor.embree.is_empty() {
            print_anchor(&anchor, rounds, opts.runs.max(1));
            anchors.push((set, anchor));
        }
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
        for (set, a) in &anchors {
            line.push_str(&format!(
                ",\"set{set}_embree_mrays_s\":{:.4},\"set{set}_vs_embree\":{:.4}",
                median_f64(a.embree.clone()),
                median_f64(ratios(a))
            ));
        }
        line.push_str(&format!(",\"mode\":\"{mode}\"}}"));
        println!("{line}");
    }
    Ok(())
}

/// radiant's figure over Embree's, round by round.
fn ratios(a: &Anchor) -> Vec<f64> {
    a.ours_best
        .iter()
        .zip(&a.embree)
        .map(|(o, e)| o / e)
        .collect()
}

/// The median of a non-empty list.
fn median_f64(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Prints one ray set's comparison with Embree.
fn print_anchor(a: &Anchor, rounds: usize, runs: usize) {
    let pct = |n: usize| 100.0 * n as f64 / a.hits.rays.max(1) as f64;
    let ratio = median_f64(ratios(a));
    println!(
        "  Embree 4: {:.2} Mrays/s (its best of 3 after a warm-up; median of {rounds} rounds), radiant {:.2} (best of {runs} per round, in turns with Embree): radiant / Embree = {ratio:.2}{}",
        median_f64(a.embree.clone()),
        median_f64(a.ours_best.clone()),
        if ratio < 1.0 {
            ", slower than Embree"
        } else {
            ""
        }
    );
    println!(
        "  hits: {:.3} % the same, {:.3} % Embree hitting the ray's own start surface (t < 1e-4 of the diagonal), {:.3} % other",
        pct(a.hits.same),
        pct(a.hits.embree_self),
        pct(a.hits.other)
    );
}
