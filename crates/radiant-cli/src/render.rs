//! `radiant render`.

use std::path::{Path, PathBuf};

use radiant::farm::Part;
use radiant::{
    Backend, Exposure, FrameSettings, Integrator, LoadOptions, LoadedWorld, RadiosityProgress,
    Renderer, ShadingModel, ToneMap, TraceSettings, load_world, propagate_transforms,
};

/// `--shading`: a model for every entity, or the path tracer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShadingArg {
    /// Force every entity to this model (`ray-traced`, alias `raytrace`, means Whitted).
    Model(ShadingModel),
    /// The path tracer.
    Path,
}

impl std::str::FromStr for ShadingArg {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        if s.eq_ignore_ascii_case("path") {
            return Ok(ShadingArg::Path);
        }
        s.parse::<ShadingModel>()
            .map(ShadingArg::Model)
            .map_err(|e| format!("{e}, or path"))
    }
}

/// What `render` was asked to do.
#[derive(Clone)]
pub struct Options {
    pub scene: Option<PathBuf>,
    pub load: LoadOptions,
    pub output: PathBuf,
    pub width: u32,
    pub height: u32,
    pub shading: Option<ShadingArg>,
    pub exposure: f32,
    pub tone_map: ToneMap,
    pub backend: Backend,
    pub spp: u32,
    pub max_depth: u32,
    pub seed: u64,
    /// The path tracer's sampler.
    pub sampler: radiant::Sampling,
    pub msaa: bool,
    /// Shadow maps in the raster passes.
    pub shadows: radiant::ShadowSettings,
    /// `--time`: the animation pose to render, in seconds.
    pub time: Option<f32>,
    /// `--animation`: which clip, by name or index.
    pub animation: Option<String>,
    /// `--environment`: an environment image to light the scene with.
    pub environment: Option<EnvironmentArg>,
    /// `--tile`, `--samples`, `--frames`: a part of the work, for a farm.
    pub farm: crate::farm::FarmArgs,
}

/// `--environment FILE [--environment-intensity X] [--environment-rotation DEG]`.
#[derive(Clone, Debug)]
pub struct EnvironmentArg {
    pub file: PathBuf,
    pub intensity: f32,
    /// Radians.
    pub rotation: f32,
}

/// Loads `arg`'s image into `loaded`'s store (its folder approved: the user named it) and
/// puts it in the world as the one environment, replacing any the scene set; an error names
/// the file and the cause.
pub fn add_environment(loaded: &mut LoadedWorld, arg: &EnvironmentArg) -> Result<(), String> {
    if !(arg.intensity.is_finite() && arg.intensity >= 0.0) {
        return Err(format!(
            "--environment-intensity must be a finite number ≥ 0, not {}",
            arg.intensity
        ));
    }
    if !arg.rotation.is_finite() {
        return Err("--environment-rotation must be a finite number".to_string());
    }
    loaded
        .set_environment(&arg.file, arg.intensity, arg.rotation)
        .map_err(|e| format!("--environment: {e}"))?;
    Ok(())
}

/// A label for the scene in messages.
pub fn label(path: Option<&Path>) -> String {
    path.map_or("showcase.toml (embedded)".to_string(), |p| {
        p.display().to_string()
    })
}

/// Loads what `render`, `inspect` and `watch` are pointed at, printing what was assumed.
pub fn load(path: Option<&Path>, options: &LoadOptions) -> Result<LoadedWorld, String> {
    let loaded = load_world(path, options).map_err(|e| e.to_string())?;
    for n in &loaded.notes {
        println!("{n}");
    }
    Ok(loaded)
}

pub fn run(opts: &Options) -> Result<(), String> {
    if opts.farm.is_set() {
        return crate::farm::run(opts);
    }
    let mut loaded = load(opts.scene.as_deref(), &opts.load)?;
    if let Some(e) = &opts.environment {
        add_environment(&mut loaded, e)?;
    }
    pose(&mut loaded, opts)?;
    let mut renderer = make_renderer(opts)?;
    let image = render_once(&mut renderer, &mut loaded, opts, None)?;
    save(&image, opts)?;
    println!("wrote {}", opts.output.display());
    Ok(())
}

/// The renderer `opts` asks for.
pub fn make_renderer(opts: &Options) -> Result<Renderer, String> {
    let path = opts.shading == Some(ShadingArg::Path);
    let renderer = if opts.backend == Backend::Cpu || path {
        Renderer::cpu_only()
    } else {
        Renderer::headless()
            .map_err(|e| format!("{e} (use --backend cpu to render without a GPU)"))?
    };
    match renderer.context() {
        Some(ctx) => println!("adapter: {}", ctx.adapter),
        None => println!(
            "backend: CPU ({} threads), each entity with its own model",
            radiant::crates::trace::rayon_threads()
        ),
    }
    Ok(renderer)
}

/// Writes `image` as `opts` asks: to a temporary file beside the output, then renamed over it,
/// so the output is only ever replaced by a complete image.
pub fn save(image: &radiant::image::Rgba32FImage, opts: &Options) -> Result<(), String> {
    let exposure = Exposure {
        ev: opts.exposure,
        tone_map: opts.tone_map,
    };
    let ext = opts
        .output
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("png");
    let tmp = opts.output.with_extension(format!("partial.{ext}"));
    radiant::output::save(image, &tmp, exposure).map_err(|e| e.to_string())?;
    std::fs::rename(&tmp, &opts.output).map_err(|e| format!("{}: {e}", opts.output.display()))
}

/// Brings the radiosity solution up to date before a frame, with a progress bar while it
/// shoots (nothing is shown when no entity is shaded by radiosity or nothing changed).
pub fn bake(renderer: &mut Renderer, loaded: &mut LoadedWorld, settings: &FrameSettings) {
    let mut bar: Option<indicatif::ProgressBar> = None;
    renderer.bake(
        &mut loaded.world,
        &mut loaded.server.store,
        settings,
        |p: &RadiosityProgress| {
            let b = bar.get_or_insert_with(|| {
                let b = indicatif::ProgressBar::new(1000);
                b.set_style(
                    indicatif::ProgressStyle::with_template(
                        "radiosity {msg} {bar:40} unshot {prefix}, {elapsed} elapsed",
                    )
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                );
                b
            });
            // Progress is how far the unshot power has fallen towards the tolerance, on a
            // log scale: from 100 % to the tolerance.
            let goal = p.tolerance.max(1e-6).ln();
            let done = (p.shots.unshot.max(1e-9).ln() / goal).clamp(0.0, 1.0);
            b.set_message(format!("pass {}/{}", p.pass + 1, p.passes));
            b.set_prefix(format!(
                "{:.2} %, {} shots",
                p.shots.unshot * 100.0,
                p.shots.shots
            ));
            b.set_position((done * 1000.0) as u64);
        },
    );
    if let Some(b) = bar {
        b.finish_and_clear();
    }
}

/// Prefilters the world's environment image for the raster passes and Whitted before the
/// frame (radiant-shading keeps the result, so the frame finds it ready), with a progress
/// bar: a 2k image takes seconds. Nothing is shown without an image, for the path tracer
/// (which samples the image itself) or when the maps are kept already (no progress is
/// reported then).
pub fn prefilter_environment(loaded: &LoadedWorld, settings: &FrameSettings) {
    if settings.integrator == Integrator::Path {
        return;
    }
    let lights = radiant::collect_lights(&loaded.world);
    let Some(map) = lights
        .environment
        .and_then(|e| loaded.server.store.textures.get(e.map))
    else {
        return;
    };
    let mut bar: Option<indicatif::ProgressBar> = None;
    radiant::crates::shading::prefiltered(map, |done, total| {
        let b = bar.get_or_insert_with(|| {
            let b = indicatif::ProgressBar::new(1000);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "prefiltering the environment {bar:40} {percent} %, {elapsed} elapsed",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        b.set_position(done * 1000 / total.max(1));
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
}

/// `--time` and `--animation`: every animated model posed at the clip's time. Without either,
/// models show the pose their files give.
pub fn pose(loaded: &mut LoadedWorld, opts: &Options) -> Result<(), String> {
    if opts.time.is_none() && opts.animation.is_none() {
        return Ok(());
    }
    let time = opts.time.unwrap_or(0.0);
    if !time.is_finite() {
        return Err(format!(
            "--time must be a finite number of seconds, got {time}"
        ));
    }
    let posed = radiant::animation::pose_at(&mut loaded.world, opts.animation.as_deref(), time)
        .map_err(|e| format!("{}: {e}", label(opts.scene.as_deref())))?;
    if posed == 0 {
        println!(
            "{} has no animations: --time and --animation change nothing",
            label(opts.scene.as_deref())
        );
    }
    Ok(())
}

/// The frame settings `opts` asks for, over `loaded`'s background.
pub fn frame_settings(opts: &Options, loaded: &LoadedWorld) -> FrameSettings {
    let path = opts.shading == Some(ShadingArg::Path);
    FrameSettings {
        force: match opts.shading {
            Some(ShadingArg::Model(m)) => Some(m.shading),
            _ => None,
        },
        force_lobe: match opts.shading {
            Some(ShadingArg::Model(m)) => m.lobe,
            _ => None,
        },
        integrator: if path {
            Integrator::Path
        } else {
            Integrator::PerEntity
        },
        backend: opts.backend,
        trace: TraceSettings {
            spp: opts.spp.max(1),
            max_depth: opts.max_depth,
            seed: opts.seed,
            sampler: opts.sampler,
            ..TraceSettings::default()
        },
        background: loaded.background,
        msaa: opts.msaa,
        shadows: opts.shadows,
    }
}

/// A progress bar over the path tracer's samples (`None` for the other passes).
pub fn sample_bar(settings: &FrameSettings, samples: u32) -> Option<indicatif::ProgressBar> {
    (settings.integrator == Integrator::Path).then(|| {
        let bar = indicatif::ProgressBar::new(samples as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "path tracing {bar:40} {pos}/{len} spp, {elapsed} elapsed, ~{eta} left",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    })
}

/// Renders the loaded world once, the whole frame or only `part` of it (a tile, a sample
/// batch), and prints the frame report.
pub fn render_once(
    renderer: &mut Renderer,
    loaded: &mut LoadedWorld,
    opts: &Options,
    part: Option<&Part>,
) -> Result<radiant::image::Rgba32FImage, String> {
    propagate_transforms(&mut loaded.world);
    let settings = frame_settings(opts, loaded);
    renderer.pose(&mut loaded.world, &mut loaded.server.store, &settings);
    bake(renderer, loaded, &settings);
    prefilter_environment(loaded, &settings);
    let whole = Part::whole(opts.width, opts.height, settings.trace.spp);
    let part = part.unwrap_or(&whole);
    let path = settings.integrator == Integrator::Path;
    let bar = sample_bar(&settings, part.samples.len() as u32);
    let (image, report) = renderer
        .render_part(
            &loaded.world,
            &loaded.server.store,
            loaded.camera,
            &settings,
            part,
            |done, _| {
                if let Some(b) = &bar {
                    b.set_position(done as u64);
                }
            },
        )
        .map_err(|e| e.to_string())?;
    if let Some(b) = bar {
        b.finish();
    }
    let mut scope = String::new();
    if part.region != whole.region {
        scope += &format!(", rows {}..{}", part.region.y0, part.region.y1);
    }
    if path && part.samples != whole.samples {
        scope += &format!(", samples {}..{}", part.samples.start, part.samples.end);
    }
    println!(
        "scene: {}, {}×{}{scope}",
        label(loaded.path.as_deref()),
        opts.width,
        opts.height
    );
    println!("{report}");
    Ok(image)
}
