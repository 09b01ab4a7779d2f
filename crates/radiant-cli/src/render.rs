//! `radiant render`.

use std::path::{Path, PathBuf};

use radiant::{
    AssetStore, Exposure, RenderSettings, Renderer, Scene, SceneSummary, Shading, ToneMap,
    frame_bounds, propagate_transforms,
};

/// What `render` was asked to do.
pub struct Options {
    pub scene: Option<PathBuf>,
    pub output: PathBuf,
    pub width: u32,
    pub height: u32,
    pub shading: Option<Shading>,
    pub exposure: f32,
    pub tone_map: ToneMap,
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

    let mut renderer = Renderer::headless().map_err(|e| e.to_string())?;
    println!("adapter: {}", renderer.context().adapter);
    let target = renderer
        .create_target(opts.width, opts.height)
        .map_err(|e| e.to_string())?;
    let settings = RenderSettings {
        force: opts.shading,
        ..RenderSettings::default()
    };
    let stats = renderer
        .render(&world, &store, camera, &target, &settings)
        .map_err(|e| e.to_string())?;
    println!("scene: {label}, {}×{}", opts.width, opts.height);
    println!("{stats}");
    let image = target.read(renderer.context()).map_err(|e| e.to_string())?;
    let exposure = Exposure {
        ev: opts.exposure,
        tone_map: opts.tone_map,
    };
    radiant::output::save(&image, &opts.output, exposure).map_err(|e| e.to_string())?;
    println!("wrote {}", opts.output.display());
    Ok(())
}
