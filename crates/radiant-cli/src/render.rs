//! `radiant render`.

use std::path::{Path, PathBuf};

use radiant::{
    AssetStore, Backend, Exposure, FrameSettings, Integrator, Renderer, Scene, SceneSummary,
    Shading, ToneMap, TraceSettings, frame_bounds, propagate_transforms,
};

/// `--shading`: a model for every entity, or the path tracer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShadingArg {
    /// Force every entity to this model (`ray-traced`, alias `raytrace`, means Whitted).
    Model(Shading),
    /// The path tracer.
    Path,
}

impl std::str::FromStr for ShadingArg {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        if s.eq_ignore_ascii_case("path") {
            return Ok(ShadingArg::Path);
        }
        s.parse::<Shading>()
            .map(ShadingArg::Model)
            .map_err(|e| format!("{e}, or path"))
    }
}

/// What `render` was asked to do.
pub struct Options {
    pub scene: Option<PathBuf>,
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
}

/// Loads a scene file, or the embedded showcase.
pub fn load_scene(path: Option<&Path>) -> Result<(Scene, String), String> {
    match path {
        Some(p) => Ok((
            Scene::load(p).map_err(|e| e.to_string())?,
            p.display().to_string(),
        )),
        None => {
            let label = "showcase.toml (embedded)";
            Ok((
                Scene::parse(radiant::SHOWCASE, label).map_err(|e| e.to_string())?,
                label.to_string(),
            ))
        }
    }
}

pub fn run(opts: &Options) -> Result<(), String> {
    let (scene, label) = load_scene(opts.scene.as_deref())?;
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    let spawned = store.spawn_scene(&scene, &mut world);
    propagate_transforms(&mut world);
    let camera = match spawned.camera {
        Some(c) => c,
        None => {
            let summary = SceneSummary::of(&world, &store, &spawned.materials);
            let aspect = opts.width as f32 / opts.height.max(1) as f32;
            let (cam, t) = frame_bounds(&summary.bounds, aspect);
            println!("the scene has no camera: framing its bounds automatically");
            let e = world.spawn((cam, t));
            propagate_transforms(&mut world);
            e
        }
    };

    let path = opts.shading == Some(ShadingArg::Path);
    let mut renderer = if opts.backend == Backend::Cpu || path {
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
    let settings = FrameSettings {
        force: match opts.shading {
            Some(ShadingArg::Model(m)) => Some(m),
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
            ..TraceSettings::default()
        },
        background: scene.background,
    };
    let bar = path.then(|| {
        let bar = indicatif::ProgressBar::new(settings.trace.spp as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "path tracing {bar:40} {pos}/{len} spp, {elapsed} elapsed, ~{eta} left",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });
    let (image, report) = renderer
        .render_image(
            &world,
            &store,
            camera,
            (opts.width, opts.height),
            &settings,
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
    println!("scene: {label}, {}×{}", opts.width, opts.height);
    println!("{report}");
    let exposure = Exposure {
        ev: opts.exposure,
        tone_map: opts.tone_map,
    };
    radiant::output::save(&image, &opts.output, exposure).map_err(|e| e.to_string())?;
    println!("wrote {}", opts.output.display());
    Ok(())
}
