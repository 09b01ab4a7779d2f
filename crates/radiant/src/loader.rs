//! Opening anything the CLI and tools are pointed at: a scene file, a glTF model, or the
//! embedded showcase, with a camera and lights even when the file has none.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use glam::Vec3;
use hecs::{Entity, World};
use radiant_assets::{AssetEventKind, AssetServer};
use radiant_scene::{
    AmbientLight, Camera, DirectionalLight, Handle, Material, PointLight, Scene, SpotLight,
    Transform, propagate_transforms,
};

use crate::framing::frame_bounds;
use crate::summary::SceneSummary;

/// A world loaded from a file, with the server that keeps it up to date.
pub struct LoadedWorld {
    /// The world.
    pub world: World,
    /// The server whose store holds the world's assets (and which can watch the files).
    pub server: AssetServer,
    /// The camera to render from.
    pub camera: Entity,
    /// The scene's background radiance.
    pub background: Vec3,
    /// What was added or assumed, for the user: an automatic camera, a default light rig.
    pub notes: Vec<String>,
    /// The file, if it was one.
    pub path: Option<PathBuf>,
    /// Material names, for display.
    pub material_names: BTreeMap<String, Handle<Material>>,
}

/// Loads `path` (`.toml` scene file, `.gltf` or `.glb`), or the embedded showcase if `None`,
/// waiting for every asset it needs. `aspect` frames the automatic camera.
pub fn load_world(path: Option<&Path>, aspect: f32) -> Result<LoadedWorld, String> {
    let mut world = World::new();
    let mut notes = Vec::new();
    let mut background = Vec3::ZERO;
    let material_names;
    let server = match path {
        None => {
            let mut server = AssetServer::new(std::env::current_dir().unwrap_or_default());
            let scene = Scene::parse(crate::SHOWCASE, "showcase.toml (embedded)")
                .map_err(|e| e.to_string())?;
            background = scene.background;
            material_names = scene
                .spawn(
                    &mut world,
                    &mut server.store.meshes,
                    &mut server.store.materials,
                )
                .materials;
            server.update_until_idle(&mut world, Duration::from_secs(60));
            server
        }
        Some(p) => {
            let ext = p
                .extension()
                .and_then(|e| e.to_str())
                .map(str::to_ascii_lowercase);
            let dir = p
                .parent()
                .filter(|d| !d.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            let mut server = AssetServer::new(dir);
            let file = p.file_name().map(PathBuf::from).unwrap_or_default();
            match ext.as_deref() {
                Some("gltf" | "glb") => {
                    let model = server.load_model(&file);
                    server.spawn_model(&mut world, model, Transform::IDENTITY);
                }
                Some("toml") => {
                    let scene = server.load_scene(&file);
                    server.spawn_scene(&mut world, scene);
                }
                _ => {
                    return Err(format!(
                        "{}: not a scene file (.toml) or a glTF model (.gltf, .glb)",
                        p.display()
                    ));
                }
            }
            // Loading a scene starts the loads of its models; wait for all of them.
            let mut errors = Vec::new();
            for _ in 0..4 {
                for e in server.update_until_idle(&mut world, Duration::from_secs(120)) {
                    match e.kind {
                        AssetEventKind::Failed { error, .. } => errors.push(error),
                        _ => notes.extend(
                            e.warnings
                                .iter()
                                .map(|w| format!("warning: {}: {w}", e.path.display())),
                        ),
                    }
                }
            }
            if !errors.is_empty() {
                return Err(errors.join("\n"));
            }
            if let Some(asset) = server.store.scenes.iter().next().map(|(_, a)| a) {
                background = asset.scene.background;
            }
            material_names = server.material_names();
            server
        }
    };
    propagate_transforms(&mut world);

    let has_lights = world.query::<&PointLight>().iter().next().is_some()
        || world.query::<&SpotLight>().iter().next().is_some()
        || world.query::<&DirectionalLight>().iter().next().is_some()
        || world.query::<&AmbientLight>().iter().next().is_some();
    if !has_lights {
        world.spawn((DirectionalLight::from_angles(
            Vec3::splat(std::f32::consts::PI),
            40f32.to_radians(),
            60f32.to_radians(),
        ),));
        world.spawn((AmbientLight {
            radiance: Vec3::splat(0.15),
        },));
        notes.push("the scene has no lights: added a default rig, a key directional light (E = π, from θ 40°, φ 60°) and ambient light (La = 0.15)".into());
    }
    let found = world
        .query::<(Entity, &Camera)>()
        .iter()
        .next()
        .map(|(e, _)| e);
    let camera = match found {
        Some(c) => c,
        None => {
            let bounds = SceneSummary::of(&world, &server.store, &Default::default()).bounds;
            let e = world.spawn(frame_bounds(&bounds, aspect));
            notes.push("the scene has no camera: framing its bounds automatically".into());
            e
        }
    };
    propagate_transforms(&mut world);
    Ok(LoadedWorld {
        world,
        server,
        camera,
        background,
        notes,
        path: path.map(Path::to_path_buf),
        material_names,
    })
}
