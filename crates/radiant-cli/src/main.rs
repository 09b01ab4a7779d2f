//! The `radiant` command-line tool.
//!
//! ```text
//! radiant render [SCENE] [-o out.png|out.exr] [--width W --height H] [--shading MODEL]
//! radiant watch SCENE -o out.png      render again after every change to it or its assets
//! radiant render SCENE --tile K/N -o tile-K.exr     one tile (or --samples A..B, --frames A..B)
//! radiant merge tile-*.exr -o out.exr  put tiles and sample batches back together
//! radiant inspect [SCENE]             entities, lights, materials, triangles, bounds
//! radiant adapters                    the GPU adapters wgpu sees, and the one it picks
//! radiant bench raster|accuracy|skip|reload
//! radiant trace-bench MODEL.glb       ray casting, closest and any hit
//! ```
//!
//! Without a SCENE, commands use the showcase embedded in the binary. `--asset-root`,
//! `--no-default-lights` and `--default-lights` choose how a file is opened. Errors go to
//! stderr with the file, line, column and field, and the exit status is non-zero; no input
//! makes the tool panic. The benchmarks live in the `radiant-bench` crate; this binary parses
//! their options.

mod farm;
mod inspect;
mod render;
mod watch;

use radiant_bench::{accuracy, raster, reload, skip, trace};

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "radiant",
    version,
    about = "radiant: describe and render scenes with the classic techniques of realistic rendering",
    long_about = "radiant: describe and render scenes with the classic techniques of realistic \
                  rendering.\n\nEvery command takes an optional SCENE, a TOML scene file (see \
                  assets/scenes/showcase.toml for the format). Without one it uses the showcase \
                  scene built into the binary."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to an image file.
    ///
    /// Each entity is drawn with its own shading model, unless --shading forces one for all:
    /// flat, Gouraud, Phong, Blinn-Phong and unlit by the GPU raster passes, ray-traced ones
    /// by the CPU Whitted tracer (shadows, mirror reflection, refraction), composited by depth.
    /// `--shading path` path-traces the whole image instead, with a progress bar. Prints the
    /// adapter, the raster passes' statistics and the rays cast by kind. Runs on any wgpu
    /// adapter, including Mesa's software llvmpipe and lavapipe (WGPU_BACKEND=vulkan or gl
    /// chooses), or with no GPU at all with --backend cpu.
    Render(RenderArgs),
    /// Put parts that `render --tile` and `--samples` wrote back together into one image.
    ///
    /// Checks that the parts agree (the frame's size, the scene's content hash, the render
    /// settings), that their tiles cover the frame exactly once and that each tile's sample
    /// batches cover the same samples without a gap or an overlap; refuses otherwise, naming
    /// the files and what differs. Tiles merge to the single render bit for bit; sample
    /// batches too where each is a power of two of samples at a tree boundary (0..128 and
    /// 128..256), else within f32 rounding of the sum. Writes .exr (linear) or .png
    /// (tone-mapped as `render` does).
    Merge {
        /// The parts (OpenEXR files from `render --tile` or `--samples`).
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// The merged image: .exr or .png.
        #[arg(short, long)]
        output: PathBuf,
        /// Exposure in stops for PNG output.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        exposure: f32,
        /// Tone curve for PNG output: clamp, reinhard or aces.
        #[arg(long, default_value = "clamp")]
        tone_map: radiant::ToneMap,
    },
    /// Render, then render again after every change to the scene file or anything it uses
    /// (models, their buffers and textures), until Ctrl-C.
    ///
    /// Prints one line per change: `reloaded <path> in <ms> ms`, or
    /// `error: <path>: <cause> (keeping the last good version)`. The output image is written to
    /// a temporary file and renamed, so it is only ever replaced by a complete, good render.
    Watch {
        #[command(flatten)]
        args: RenderArgs,
        /// Stop after this many renders (for tests).
        #[arg(long, hide = true)]
        max_renders: Option<u64>,
    },
    /// Ray-casting benchmark: build a BVH over a glTF model's default scene (flattened with its
    /// node transforms) and cast rays at it, closest-hit or any-hit.
    ///
    /// Without --rays it casts its own two sets: 1024×1024 tiled primary rays from a camera
    /// framing the model, and 2^20 cosine-distributed bounce rays from random surface points.
    /// Ray files are little-endian f32 records [ox, oy, oz, dx, dy, dz] (t from 0 to ∞, in units
    /// of the direction, which need not be normalised), so the same rays can be given to another
    /// ray tracer. --out writes one little-endian f32 per ray: the hit distance or +∞ (with
    /// --any-hit: 0 for occluded, +∞ otherwise).
    TraceBench {
        /// The model: .gltf or .glb.
        model: PathBuf,
        /// A ray file to cast instead of the built-in sets.
        #[arg(long)]
        rays: Option<PathBuf>,
        /// Where to write the results.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Any-hit queries (shadow rays) instead of closest-hit.
        #[arg(long)]
        any_hit: bool,
        /// End with one JSON line: {"tris", "rays", "threads", "build_s", "mrays_s", …}.
        #[arg(long)]
        json: bool,
        /// Replicate the model on a K×K×K grid (K = 4 turns DamagedHelmet into ~10^6 triangles).
        #[arg(long, default_value_t = 1)]
        grid: u32,
        /// Timed runs per ray set; the median is reported.
        #[arg(long, default_value_t = 5, value_parser = at_least_one())]
        runs: usize,
        /// Side of the square image of built-in primary rays.
        #[arg(long, default_value_t = 1024)]
        primary_size: u32,
        /// Number of built-in bounce rays.
        #[arg(long, default_value_t = 1 << 20)]
        bounces: usize,
        /// Write the built-in ray sets to DIR/primary.rays and DIR/bounce.rays (in the --rays
        /// format), so that another ray tracer can cast exactly the same rays.
        #[arg(long, value_name = "DIR", conflicts_with = "rays")]
        save_rays: Option<PathBuf>,
        /// Write the triangles the BVH is built over (with --grid's copies) as a .glb, for
        /// another ray tracer.
        #[arg(long, value_name = "FILE.glb")]
        save_model: Option<PathBuf>,
        /// Time Embree 4 in turns with radiant on the same triangles and rays, through the
        /// `embree-bench` harness at PATH (default: $RADIANT_EMBREE_BENCH, else
        /// ../shared/tools/embree-bench), and compare the hits.
        #[arg(long, value_name = "PATH")]
        embree: Option<Option<PathBuf>>,
        /// With --embree: rounds of (--runs radiant runs, then one Embree run) per ray set.
        #[arg(long, default_value_t = 3, value_parser = at_least_one())]
        rounds: usize,
        /// The slab-test kernel: portable, sse2, avx2 or avx512 (default: AVX2 where the CPU has
        /// it, which measured faster than AVX-512 here, else SSE2). Every kernel gives the same
        /// hits, bit for bit.
        #[arg(long, value_parser = kernel_name)]
        kernel: Option<radiant::crates::trace::wide::Kernel>,
        /// Build the hierarchy with spatial splits (triangles may be cut between leaves; a
        /// slower build, on one thread).
        #[arg(long)]
        spatial_splits: bool,
    },
    /// List the GPU adapters wgpu can see (honouring WGPU_BACKEND), and the one `render` picks.
    Adapters,
    /// Benchmarks. Each prints a Markdown table and the adapter it ran on.
    #[command(subcommand)]
    Bench(BenchCommand),
    /// Describe a scene: its camera, lights, materials, and each entity's shading model,
    /// triangle count and world-space bounds.
    ///
    /// The file is parsed and validated exactly as a renderer would load it, so `inspect` is
    /// also the quickest way to check a scene file: a bad file prints the error (file, line,
    /// column, field, and a suggestion for a misspelt name) and exits with status 1.
    Inspect {
        /// The scene file (.toml) or glTF model (.gltf, .glb). Default: the embedded showcase.
        scene: Option<PathBuf>,
        #[command(flatten)]
        load: LoadArgs,
    },
}

/// How `render`, `watch` and `inspect` open a file.
#[derive(clap::Args)]
struct LoadArgs {
    /// Never add the default light rig, even to a scene with no light of any kind.
    #[arg(long, conflicts_with = "default_lights")]
    no_default_lights: bool,
    /// Add the default light rig (a key directional light and ambient light) even to a scene
    /// that has lights. Without either flag, the rig is added only to a scene with no point,
    /// spot, directional or ambient light and no emissive surface.
    #[arg(long)]
    default_lights: bool,
    /// The folder the scene's assets may be read from. By default it is the file's own
    /// folder: a model, buffer or texture outside it is refused. DIR must contain the file;
    /// a scene's `model = …` paths not found beside it are resolved against DIR.
    #[arg(long, value_name = "DIR")]
    asset_root: Option<PathBuf>,
}

/// `--camera`, for the commands that render.
#[derive(clap::Args)]
struct CameraArg {
    /// The camera to render through: its index in `radiant inspect`'s list, or its name (the
    /// glTF node's, or the scene-file entity's). Default: the first (a glTF's first camera in
    /// node order).
    #[arg(long, value_name = "NAME|INDEX")]
    camera: Option<radiant::CameraChoice>,
}

impl LoadArgs {
    fn options(&self, aspect: f32, camera: Option<radiant::CameraChoice>) -> radiant::LoadOptions {
        radiant::LoadOptions {
            camera,
            aspect,
            default_lights: if self.no_default_lights {
                radiant::DefaultLights::Off
            } else if self.default_lights {
                radiant::DefaultLights::On
            } else {
                radiant::DefaultLights::Auto
            },
            asset_root: self.asset_root.clone(),
        }
    }
}

/// `--backend`.
#[derive(Clone, Copy)]
struct BackendArg(radiant::Backend);

impl std::str::FromStr for BackendArg {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "gpu" => Ok(BackendArg(radiant::Backend::Gpu)),
            "cpu" => Ok(BackendArg(radiant::Backend::Cpu)),
            _ => Err(format!("unknown backend `{s}` (expected gpu or cpu)")),
        }
    }
}

/// The options of `render` and `watch`.
#[derive(clap::Args)]
struct RenderArgs {
    /// The scene file (.toml) or glTF model (.gltf, .glb). Default: the embedded showcase.
    scene: Option<PathBuf>,
    /// The output image: .png (tone-mapped, sRGB) or .exr (linear radiance, untouched).
    #[arg(short, long, default_value = "radiant.png")]
    output: PathBuf,
    /// Image width in pixels.
    #[arg(long, default_value_t = 1280)]
    width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 720)]
    height: u32,
    /// Draw every entity with this model: unlit, flat, gouraud, phong, blinn-phong or
    /// raytrace (Whitted: shadows, mirrors, refraction); or `path` for the path tracer over
    /// the whole image (global illumination, the reference).
    #[arg(long)]
    shading: Option<render::ShadingArg>,
    /// Samples per pixel for the path tracer.
    #[arg(long, default_value_t = 64)]
    spp: u32,
    /// Maximum bounces: reflection/refraction depth for Whitted, path length for `path`.
    #[arg(long, default_value_t = 8)]
    max_depth: u32,
    /// Random seed of the path tracer; the image depends on it alone, not on threads.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Where the path tracer's numbers come from: sobol (Owen-scrambled Sobol points,
    /// stratified: less noise for the same samples) or independent (random numbers).
    #[arg(long, default_value = "sobol", value_parser = sampler_parser())]
    sampler: radiant::Sampling,
    /// Where the non-ray-traced entities are drawn: gpu (the wgpu raster passes) or cpu
    /// (each entity's own model evaluated by the ray tracer, for machines without a GPU).
    #[arg(long, default_value = "gpu")]
    backend: BackendArg,
    /// Exposure in stops for PNG output (radiance × 2^EV). Ignored for EXR.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    exposure: f32,
    /// Tone curve for PNG output: clamp, reinhard or aces. Ignored for EXR.
    #[arg(long, default_value = "clamp")]
    tone_map: radiant::ToneMap,
    /// Draw the raster passes with 4x multisampling (smoother silhouettes).
    #[arg(long)]
    msaa: bool,
    /// Draw the raster passes without shadow maps (the tracers still cast shadow rays).
    #[arg(long)]
    no_shadows: bool,
    /// Width and height of each shadow map, texels (tiles shrink where the device's largest
    /// texture cannot hold them all).
    #[arg(long, default_value_t = radiant::ShadowSettings::default().resolution,
          value_parser = clap::value_parser!(u32).range(16..=16384))]
    shadow_resolution: u32,
    /// Cascades per directional light's shadow map, 1 to 4.
    #[arg(long, default_value_t = radiant::ShadowSettings::default().cascades,
          value_parser = clap::value_parser!(u32).range(1..=radiant::crates::raster::MAX_CASCADES as i64))]
    cascades: u32,
    /// Render the pose of the model's animation at this time, in seconds (wrapped into the
    /// clip, as it loops). Without it (or --animation) a model shows the pose its file gives.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    time: Option<f32>,
    /// The animation to pose, by its name or its index in `radiant inspect`'s list (default:
    /// the first); --time defaults to 0.
    #[arg(long, value_name = "NAME|INDEX")]
    animation: Option<String>,
    /// Light the scene with an environment image: an equirectangular map of linear radiance
    /// (Radiance .hdr or OpenEXR), mapped as Mitsuba 3's envmap. It is the background too,
    /// unless the scene names one. Replaces a scene file's own environment.
    #[arg(long, value_name = "FILE")]
    environment: Option<PathBuf>,
    /// The environment image's radiance is multiplied by this.
    #[arg(long, default_value_t = 1.0, requires = "environment")]
    environment_intensity: f32,
    /// A turn of the environment image about +Y, in degrees.
    #[arg(
        long,
        default_value_t = 0.0,
        requires = "environment",
        allow_negative_numbers = true
    )]
    environment_rotation: f32,
    /// Render only tile K (from 0) of N, bands of whole rows, into an OpenEXR part whose
    /// data window is the tile and whose display window is the frame; `radiant merge` puts
    /// the tiles back together. Every pass (raster, Whitted, path, --backend cpu) gives the
    /// single render's pixels bit for bit.
    #[arg(long, value_name = "K/N", value_parser = radiant::farm::parse_tile)]
    tile: Option<(u32, u32)>,
    /// With --shading path: render only samples A to B (not including B) of each pixel's
    /// --spp, from the same per-pixel sample streams, into an OpenEXR part; `radiant merge`
    /// adds batches (exactly, for batches like 0..128 and 128..256).
    #[arg(long, value_name = "A..B", value_parser = radiant::farm::parse_range)]
    samples: Option<std::ops::Range<u32>>,
    /// Render frames A to B (not including B) at --fps, each posed at its time: the output's
    /// run of `#` becomes the frame number (out_####.exr → out_0012.exr).
    #[arg(long, value_name = "A..B", value_parser = radiant::farm::parse_range, conflicts_with_all = ["frame", "time"])]
    frames: Option<std::ops::Range<u32>>,
    /// Render frame K alone (see --frames).
    #[arg(long, value_name = "K", conflicts_with = "time")]
    frame: Option<u32>,
    /// Frames a second, for --frames and --frame: frame K is posed at K / fps seconds.
    #[arg(long, default_value_t = 24.0)]
    fps: f32,
    #[command(flatten)]
    load: LoadArgs,
    #[command(flatten)]
    camera: CameraArg,
}

impl RenderArgs {
    fn options(self) -> render::Options {
        let mut load = self.load.options(
            self.width as f32 / self.height.max(1) as f32,
            self.camera.camera,
        );
        // An environment image is a light: the default rig is not added for want of one.
        if self.environment.is_some() && load.default_lights == radiant::DefaultLights::Auto {
            load.default_lights = radiant::DefaultLights::Off;
        }
        let frames = self
            .frames
            .clone()
            .or(self.frame.map(|f| f..f.saturating_add(1)));
        render::Options {
            farm: farm::FarmArgs {
                tile: self.tile,
                samples: self.samples.clone(),
                frames,
                fps: self.fps,
            },
            load,
            scene: self.scene,
            output: self.output,
            width: self.width,
            height: self.height,
            shading: self.shading,
            exposure: self.exposure,
            tone_map: self.tone_map,
            backend: self.backend.0,
            spp: self.spp,
            max_depth: self.max_depth,
            seed: self.seed,
            sampler: self.sampler,
            msaa: self.msaa,
            shadows: radiant::ShadowSettings {
                enabled: !self.no_shadows,
                resolution: self.shadow_resolution,
                cascades: self.cascades,
                ..Default::default()
            },
            time: self.time,
            animation: self.animation,
            environment: self.environment.map(|file| render::EnvironmentArg {
                file,
                intensity: self.environment_intensity,
                rotation: self.environment_rotation.to_radians(),
            }),
        }
    }
}

/// Parses `--sampler` by [`radiant::Sampling::name`].
fn sampler_parser() -> impl clap::builder::TypedValueParser<Value = radiant::Sampling> {
    use clap::builder::TypedValueParser as _;
    clap::builder::PossibleValuesParser::new(radiant::Sampling::ALL.map(|s| s.name())).map(|name| {
        radiant::Sampling::ALL
            .into_iter()
            .find(|s| s.name() == name)
            .expect("a possible value")
    })
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Time against error for every pass: raster models against tessellation and MSAA on
    /// spheres under each light type (against the analytic sphere), the coarse sphere of the
    /// textbook's comparison, and the path tracer against spp, Whitted against depth and the
    /// raster models on a Cornell box, a glass-and-mirror scene and the showcase (against a
    /// cached 16 384-spp path-traced reference). Writes accuracy.csv, accuracy.md and a log-log
    /// plot per scene; fails if flat > Gouraud > Phong does not hold on the coarse sphere or
    /// the path tracer's error does not fall as spp^-1/2.
    Accuracy {
        /// Fewer knobs and smaller images: about 15 s on 2 cores (plus 45 s for the references,
        /// once).
        #[arg(long)]
        quick: bool,
        /// Where to write the results (and cache the references).
        #[arg(long, default_value = "target/radiant-bench")]
        out: PathBuf,
        /// Measure nothing: rewrite accuracy.md and the plots from OUT/accuracy.csv.
        #[arg(long)]
        replot: bool,
    },
    /// Prefiltering an environment image for the raster passes and Whitted (the specular
    /// chain and the irradiance map) at each width, median of RUNS. Writes environment.md.
    Environment {
        /// Image widths (each twice its height), comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "1024,2048,4096")]
        widths: Vec<u32>,
        /// Timed runs per width.
        #[arg(long, default_value_t = 3, value_parser = at_least_one())]
        runs: usize,
        /// Where to write environment.md.
        #[arg(long, default_value = "target/radiant-bench")]
        out: PathBuf,
    },
    /// Hot-reload latency: from a file being written to the new data being visible after
    /// `AssetServer::update()`, for a 1 MB glTF (GLB) and a 4 MB PNG texture, with the real
    /// watcher on the real file system, each without and then with another thread reading the
    /// file every millisecond. Reports p50 and p95.
    Reload {
        /// Writes per asset.
        #[arg(long, default_value_t = 40, value_parser = at_least_one())]
        runs: usize,
    },
    /// Frame time of the raster passes against entity count (1, 100, 10 000 by default), with
    /// one shared mesh and material (instanced) and with one of each per entity (distinct),
    /// for each shading model. Entities are 320-triangle spheres in a grid that fills the view.
    /// Reports the median frame time (gather, sync, encode, GPU, wait) and the median GPU time
    /// of the passes.
    Raster {
        /// Image width.
        #[arg(long, default_value_t = 1280)]
        width: u32,
        /// Image height.
        #[arg(long, default_value_t = 720)]
        height: u32,
        /// Timed frames per configuration (after two warm-up frames); the median is reported.
        #[arg(long, default_value_t = 7, value_parser = at_least_one())]
        frames: usize,
        /// Entity counts, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "1,100,10000")]
        counts: Vec<usize>,
        /// Shading models, comma-separated.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "unlit,flat,gouraud,phong,blinn-phong"
        )]
        models: Vec<radiant::ShadingModel>,
        /// Instead, the shadow rows: per light type and entity count, the Phong frame with
        /// shadows off, on (maps reused), and on with every entity moving (maps re-rendered).
        #[arg(long)]
        shadows: bool,
        /// Instead, the hair rows: a furry ball of 10 000 and 100 000 strands (4 segments
        /// each), the frame with its hair (4x MSAA), without MSAA, without shadows, and
        /// without its hair.
        #[arg(long, conflicts_with_all = ["shadows", "window"])]
        hair: bool,
        /// Instead, in a window (a display is needed: `xvfb-run -s "-screen 0 1920x1080x24"`
        /// without one): the models' frames with every entity rotating and one ray-traced
        /// mirror, timed from present to present, with the raster CPU work, GPU passes and
        /// tracer of each.
        #[arg(long, conflicts_with = "shadows")]
        window: bool,
    },
    /// Skinned characters (10 200 vertices, 30 joints each) playing their own clips at each
    /// instance count: the frame split into sampling, propagation, CPU posing and the
    /// renderer, and again with one instance ray-traced; then BVH refit against rebuild over
    /// many frames. Writes animation.md.
    Animation {
        /// Image width.
        #[arg(long, default_value_t = 1280)]
        width: u32,
        /// Image height.
        #[arg(long, default_value_t = 720)]
        height: u32,
        /// Timed frames per row; medians reported.
        #[arg(long, default_value_t = 7, value_parser = at_least_one())]
        frames: usize,
        /// Instance counts, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "1,10,100")]
        counts: Vec<usize>,
        /// Frames of the refit-against-rebuild study (one character, its BVH refitted frame
        /// after frame).
        #[arg(long, default_value_t = 120, value_parser = at_least_one())]
        refit_frames: usize,
        /// Where to write animation.md.
        #[arg(long, default_value = "target/radiant-bench")]
        out: PathBuf,
    },
    /// What unneeded work costs: the showcase's frame time and frame report, then with every
    /// ray-traced entity removed, with one light, with every ks = 0, and a second frame with
    /// nothing changed and one after one entity moved (only the TLAS is rebuilt). Fails if a
    /// skipped piece of work was done. Writes skip.md.
    Skip {
        /// Image width.
        #[arg(long, default_value_t = 1280)]
        width: u32,
        /// Image height.
        #[arg(long, default_value_t = 720)]
        height: u32,
        /// Timed frames (and fresh renderers for the first-frame variants); medians reported.
        #[arg(long, default_value_t = 7, value_parser = at_least_one())]
        frames: usize,
        /// Where to write skip.md.
        #[arg(long, default_value = "target/radiant-bench")]
        out: PathBuf,
    },
}

/// A count of at least one (a median of nothing is undefined).
/// Parses `--kernel`.
fn kernel_name(s: &str) -> Result<radiant::crates::trace::wide::Kernel, String> {
    use radiant::crates::trace::wide::Kernel;
    Kernel::from_name(s).ok_or_else(|| {
        let names: Vec<&str> = Kernel::ALL.iter().map(|k| k.name()).collect();
        format!("no kernel {s:?}; the kernels are {}", names.join(", "))
    })
}

fn at_least_one() -> clap::builder::RangedU64ValueParser<usize> {
    clap::builder::RangedU64ValueParser::<usize>::new().range(1..)
}

/// Makes a closed standard output (`radiant trace-bench … | head -1`) end the program quietly,
/// as it ends a C program, instead of with `println!`'s panic and a backtrace.
fn exit_quietly_on_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info.payload_as_str().unwrap_or("");
        if message.starts_with("failed printing to stdout") && message.contains("Broken pipe") {
            // 128 + SIGPIPE, what a shell reports for a program its pipe closed.
            std::process::exit(141);
        }
        default(info);
    }));
}

fn main() -> ExitCode {
    exit_quietly_on_broken_pipe();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect { scene, load } => {
            inspect::run(scene.as_deref(), &load.options(16.0 / 9.0, None))
        }
        Command::TraceBench {
            model,
            rays,
            out,
            threads,
            any_hit,
            json,
            grid,
            runs,
            primary_size,
            bounces,
            save_rays,
            save_model,
            embree,
            rounds,
            kernel,
            spatial_splits,
        } => trace::Options::embree_harness(embree).and_then(|embree| {
            trace::run(&trace::Options {
                primary_size: primary_size.clamp(1, 16384),
                bounces,
                save_rays,
                model,
                rays,
                out,
                threads,
                any_hit,
                json,
                grid: grid.clamp(1, 64),
                runs,
                save_model,
                embree,
                rounds,
                kernel,
                spatial_splits,
            })
        }),
        Command::Adapters => {
            let all = radiant::list_adapters();
            if all.is_empty() {
                println!("no adapters");
            }
            for a in &all {
                println!("adapter: {a}");
            }
            match radiant::GpuContext::headless() {
                Ok(ctx) => {
                    println!("picked: {}", ctx.adapter);
                    Ok(())
                }
                Err(e) => Err(e.to_string()),
            }
        }
        Command::Bench(BenchCommand::Accuracy {
            replot: true, out, ..
        }) => accuracy::replot(&out),
        Command::Bench(BenchCommand::Accuracy { quick, out, .. }) => {
            accuracy::run(&accuracy::Options { quick, out })
        }
        Command::Bench(BenchCommand::Skip {
            width,
            height,
            frames,
            out,
        }) => skip::run(&skip::Options {
            width,
            height,
            frames,
            out,
        }),
        Command::Bench(BenchCommand::Reload { runs }) => reload::run(&reload::Options { runs }),
        Command::Bench(BenchCommand::Environment { widths, runs, out }) => {
            radiant_bench::environment::run(&radiant_bench::environment::Options {
                widths,
                runs,
                out,
            })
        }
        Command::Bench(BenchCommand::Animation {
            width,
            height,
            frames,
            counts,
            refit_frames,
            out,
        }) => radiant_bench::animation::run(&radiant_bench::animation::Options {
            width,
            height,
            frames,
            counts,
            refit_frames,
            out,
        }),
        Command::Bench(BenchCommand::Raster {
            width,
            height,
            frames,
            counts,
            models,
            shadows,
            window,
            hair,
        }) => {
            let opts = raster::Options {
                width,
                height,
                frames: frames.max(1),
                counts,
                models,
            };
            if shadows {
                radiant_bench::shadows::run(&opts)
            } else if hair {
                radiant_bench::hair::run(&opts)
            } else if window {
                radiant_bench::window::run(&opts)
            } else {
                raster::run(&opts)
            }
        }
        Command::Render(args) => render::run(&args.options()),
        Command::Merge {
            parts,
            output,
            exposure,
            tone_map,
        } => farm::merge(
            &parts,
            &output,
            radiant::Exposure {
                ev: exposure,
                tone_map,
            },
        ),
        Command::Watch { args, max_renders } => watch::run(&args.options(), max_renders),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
