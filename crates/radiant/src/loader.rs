//! Opening anything the CLI and tools are pointed at: a scene file, a glTF model, or the
//! embedded showcase, with a camera and lights even when the file has none.
//!
//! ## The default light rig
//!
//! A scene with no light of any kind gets a key directional light (E = π, from θ 40°, φ 60°)
//! and ambient light (La = 0.15), so that a bare glTF model is visible. Every kind counts as a
//! light ([`SceneLights`]): a point, spot or directional light, an ambient light, and a visible
//! entity whose material emits. A Cornell box lit only by its emissive ceiling therefore gets
//! no rig. [`DefaultLights`] turns the rig off, or forces it, whatever the scene holds. The
//! case that applied is one of [`LoadedWorld::notes`].

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use glam::Vec3;
use hecs::{Entity, World};
use radiant_assets::{AssetError, AssetEvent, AssetEventKind, AssetServer, Assets, WatchError};
use radiant_scene::{
    AmbientLight, DirectionalLight, Handle, Material, Mesh, PointLight, Scene, SceneError,
    SpotLight, Transform, Visible, propagate_transforms,
};

use crate::framing::{CameraChoice, camera_or_framed, choose_camera};

/// A world loaded from a file, with the server that keeps it up to date.
pub struct LoadedWorld {
    /// The world.
    pub world: World,
    /// The server whose store holds the world's assets (and which can watch the files).
    pub server: AssetServer,
    /// The camera to render from.
    pub camera: Entity,
    /// The scene's background radiance, if it sets one (else every pass shows the
    /// environment).
    pub background: Option<Vec3>,
    /// What was added or assumed, for the user: an automatic camera, a default light rig.
    pub notes: Vec<String>,
    /// The file, if it was one.
    pub path: Option<PathBuf>,
    /// Material names, for display.
    pub material_names: BTreeMap<String, Handle<Material>>,
}

impl LoadedWorld {
    /// Lights the world with the environment image at `file` (a Radiance `.hdr` or OpenEXR
    /// equirectangular map, see [`Environment`](radiant_scene::Environment)) at `intensity`,
    /// turned by `rotation` radians about +Y, replacing any environment the world had. The
    /// file's folder is approved as an asset root (the caller named it), and the image is
    /// loaded before this returns, so that an error names the file and the cause here; once
    /// loaded it hot-reloads like any asset.
    pub fn set_environment(
        &mut self,
        file: &Path,
        intensity: f32,
        rotation: f32,
    ) -> Result<(), String> {
        let file = std::path::absolute(file).unwrap_or_else(|_| file.to_path_buf());
        if let Some(dir) = file.parent() {
            self.server.approve(dir);
        }
        let map = self.server.load_environment(&file);
        self.server.update_until_idle(&mut self.world, LOAD_TIMEOUT);
        if let Some(e) = self.server.error(&file) {
            return Err(e.to_string());
        }
        let old: Vec<Entity> = self
            .world
            .query::<(Entity, &radiant_scene::Environment)>()
            .iter()
            .map(|(e, _)| e)
            .collect();
        for e in old {
            let _ = self.world.remove_one::<radiant_scene::Environment>(e);
        }
        self.world.spawn((radiant_scene::Environment {
            map,
            intensity,
            rotation,
        },));
        Ok(())
    }

    /// Starts watching the file and everything it references (see [`AssetServer::watch`]);
    /// [`apply_reloads`](Self::apply_reloads) then brings each change into the world.
    pub fn watch(&mut self) -> Result<(), WatchError> {
        self.server.watch()
    }

    /// Applies what changed on disk since the last call: each reloaded file's new data, and
    /// the nested loads that follow it (waited for, up to [`RELOAD_TIMEOUT`]). A file that
    /// fails to load keeps its last good version, and the failure is one of the events. If
    /// the scene gained or lost its own lights, the default rig follows `lights` (see
    /// [`relight`]). Returns at once when nothing changed.
    pub fn apply_reloads(&mut self, lights: DefaultLights) -> Reload {
        let mut events = self.server.update(&mut self.world);
        let mut reload = Reload {
            events: Vec::new(),
            relit: None,
        };
        let loaded =
            |e: &AssetEvent| matches!(e.kind, AssetEventKind::Loaded | AssetEventKind::Reloaded);
        if events.iter().any(loaded) {
            events.extend(
                self.server
                    .update_until_idle(&mut self.world, RELOAD_TIMEOUT),
            );
            reload.relit = relight(&mut self.world, &self.server.store.materials, lights);
            propagate_transforms(&mut self.world);
        }
        reload.events = events;
        reload
    }
}

/// How long [`LoadedWorld::apply_reloads`] waits for the loads a reload starts.
pub const RELOAD_TIMEOUT: Duration = Duration::from_secs(30);

/// What [`LoadedWorld::apply_reloads`] applied.
#[derive(Debug, Default)]
pub struct Reload {
    /// The server's events: loads, reloads and failures (a failed file keeps its last good
    /// version).
    pub events: Vec<AssetEvent>,
    /// What happened to the default light rig, if anything.
    pub relit: Option<String>,
}

impl Reload {
    /// Whether any asset changed (a failure changes nothing).
    pub fn changed(&self) -> bool {
        self.events
            .iter()
            .any(|e| matches!(e.kind, AssetEventKind::Loaded | AssetEventKind::Reloaded))
    }

    /// The first failure, if any: the error names the file.
    pub fn error(&self) -> Option<&AssetError> {
        self.events.iter().find_map(|e| match &e.kind {
            AssetEventKind::Failed { error, .. } => Some(error),
            _ => None,
        })
    }

    /// One line per event for a log or a status bar: `reloaded FILE in N ms`, its warnings,
    /// `error: … (keeping the last good version)`, and the rig's note.
    pub fn lines(&self) -> Vec<String> {
        let mut lines = Vec::new();
        for e in &self.events {
            match &e.kind {
                AssetEventKind::Loaded | AssetEventKind::Reloaded => {
                    lines.push(format!(
                        "reloaded {} in {} ms",
                        e.path.display(),
                        e.latency.as_millis()
                    ));
                    lines.extend(
                        e.warnings
                            .iter()
                            .map(|w| format!("warning: {}: {w}", e.path.display())),
                    );
                }
                // The error already names the file.
                AssetEventKind::Failed { error, .. } => {
                    lines.push(format!("error: {error} (keeping the last good version)"))
                }
            }
        }
        lines.extend(self.relit.clone());
        lines
    }
}

/// Whether [`load_world`] adds the default light rig: a key directional light (E = π, from
/// θ 40°, φ 60°) and ambient light (La = 0.15), so that a bare glTF model is visible.
///
/// By default ([`Auto`](Self::Auto)) the rig is added only to a scene with no light of any
/// kind, as [`SceneLights`] counts them: a point, spot, directional or ambient light, an
/// environment image, or a visible entity whose material emits. A Cornell box lit only by its emissive ceiling gets
/// none. The case that applied is one of [`LoadedWorld::notes`].
///
/// ```
/// use radiant::{DefaultLights, SceneLights};
///
/// let lamp_only = SceneLights { emissive: 1, ..SceneLights::default() };
/// assert!(!DefaultLights::Auto.applies(lamp_only));
/// assert!(DefaultLights::Auto.applies(SceneLights::default()));
/// assert!(!DefaultLights::Off.applies(SceneLights::default()));
/// assert!(DefaultLights::On.applies(lamp_only));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DefaultLights {
    /// Only when the scene has no light of any kind (the default).
    #[default]
    Auto,
    /// Never: the scene's own lights only, even if it has none.
    Off,
    /// Always, on top of the scene's own lights.
    On,
}

impl DefaultLights {
    /// Whether the rig is added to a world lit by `lights`.
    pub fn applies(self, lights: SceneLights) -> bool {
        match self {
            DefaultLights::Auto => lights.is_empty(),
            DefaultLights::Off => false,
            DefaultLights::On => true,
        }
    }
}

/// The lights of a world, counted as the default-rig rule counts them: components whose entity
/// is visible (no [`Visible`], or `Visible(true)`), whatever their power.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SceneLights {
    /// Point, spot and directional lights.
    pub punctual: usize,
    /// Ambient lights.
    pub ambient: usize,
    /// Drawn entities (with a mesh) whose material has a non-zero emission.
    pub emissive: usize,
    /// Environment images.
    pub environment: usize,
}

impl SceneLights {
    /// Counts the lights of `world`, whose materials are in `materials`.
    pub fn of(world: &World, materials: &Assets<Material>) -> Self {
        fn shining<T: hecs::Component>(world: &World) -> usize {
            world
                .query::<(&T, Option<&Visible>)>()
                .without::<&DefaultRig>()
                .iter()
                .filter(|(_, v)| v.is_none_or(|v| v.0))
                .count()
        }
        let emissive = world
            .query::<(&Handle<Mesh>, &Handle<Material>, Option<&Visible>)>()
            .iter()
            .filter(|(_, m, v)| {
                v.is_none_or(|v| v.0)
                    && materials
                        .get(**m)
                        .is_some_and(|m| m.emission.cmpgt(Vec3::ZERO).any())
            })
            .count();
        Self {
            punctual: shining::<PointLight>(world)
                + shining::<SpotLight>(world)
                + shining::<DirectionalLight>(world),
            ambient: shining::<AmbientLight>(world),
            emissive,
            environment: shining::<radiant_scene::Environment>(world),
        }
    }

    /// Whether there is no light of any kind.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }
}

impl std::fmt::Display for SceneLights {
    /// `2 punctual lights, 1 ambient light and 1 emissive entity`, or `no lights`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let plural =
            |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
        let parts: Vec<String> = [
            (self.punctual, "punctual light", "punctual lights"),
            (self.ambient, "ambient light", "ambient lights"),
            (self.emissive, "emissive entity", "emissive entities"),
            (self.environment, "environment image", "environment images"),
        ]
        .into_iter()
        .filter(|(n, _, _)| *n > 0)
        .map(|(n, one, many)| plural(n, one, many))
        .collect();
        match parts.as_slice() {
            [] => f.write_str("no lights"),
            [one] => f.write_str(one),
            [init @ .., last] => write!(f, "{} and {last}", init.join(", ")),
        }
    }
}

/// The rig itself, and what it is, for the notes.
const RIG: &str =
    "a key directional light (E = π, from θ 40°, φ 60°) and ambient light (La = 0.15)";

/// Marks the entities of the default light rig, so that the rule never counts them as the
/// scene's own lights and [`relight`] can take them away again.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DefaultRig;

fn spawn_rig(world: &mut World) {
    world.spawn((
        DefaultRig,
        DirectionalLight::from_angles(
            Vec3::splat(std::f32::consts::PI),
            40f32.to_radians(),
            60f32.to_radians(),
        ),
    ));
    world.spawn((
        DefaultRig,
        AmbientLight {
            radiance: Vec3::splat(0.15),
        },
    ));
}

/// Applies the default-rig rule again to a world whose lights may have changed (a scene
/// reloaded with lights added or removed): adds the rig if `mode` now wants it and it is not
/// there, and takes it away if `mode` no longer wants it. Returns what it did, for the user,
/// or `None` if nothing changed.
///
/// ```
/// use radiant::{DefaultLights, DefaultRig, PointLight, relight};
/// let mut world = hecs::World::new();
/// let materials = radiant::Assets::new();
/// assert!(relight(&mut world, &materials, DefaultLights::Auto).is_some(), "no light: rig added");
/// world.spawn((PointLight::new(10.0),));
/// assert!(relight(&mut world, &materials, DefaultLights::Auto).is_some(), "lit: rig removed");
/// assert_eq!(world.query::<&DefaultRig>().iter().count(), 0);
/// ```
pub fn relight(
    world: &mut World,
    materials: &Assets<Material>,
    mode: DefaultLights,
) -> Option<String> {
    let lights = SceneLights::of(world, materials);
    let rig: Vec<Entity> = world
        .query::<(Entity, &DefaultRig)>()
        .iter()
        .map(|(e, _)| e)
        .collect();
    let wanted = mode.applies(lights);
    let present = !rig.is_empty();
    if wanted == present {
        return None;
    }
    if wanted {
        spawn_rig(world);
        Some(format!(
            "the scene has no lights now: added the default rig, {RIG}"
        ))
    } else {
        for e in rig {
            let _ = world.despawn(e);
        }
        Some(format!(
            "the scene is lit by its own {lights} now: removed the default rig"
        ))
    }
}

/// Adds the default rig to `world` if `mode` says so for its `lights`, and says which case
/// applied.
fn light_world(world: &mut World, lights: SceneLights, mode: DefaultLights) -> String {
    if mode.applies(lights) {
        spawn_rig(world);
    }
    match (mode, lights.is_empty()) {
        (DefaultLights::Auto, true) => {
            format!("the scene has no lights: added a default rig, {RIG}")
        }
        (DefaultLights::Auto, false) => {
            format!("the scene is lit by its own {lights}: no default rig")
        }
        (DefaultLights::Off, true) => {
            "the scene has no lights and the default rig is off: only the background will show"
                .to_string()
        }
        (DefaultLights::Off, false) => {
            format!("the default rig is off: the scene is lit by its own {lights}")
        }
        (DefaultLights::On, _) => {
            format!("added the default rig as asked, {RIG}, to the scene's own {lights}")
        }
    }
}

/// How long [`load_world`] waits for a file and everything it references.
pub const LOAD_TIMEOUT: Duration = Duration::from_secs(120);

/// Why [`load_world`] could not open a file.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// Neither a scene file nor a glTF model, by its extension.
    #[error("{}: not a scene file (.toml) or a glTF model (.gltf, .glb)", .0.display())]
    UnknownKind(PathBuf),
    /// The path cannot be made absolute (the working directory is gone).
    #[error("{}: {source}", path.display())]
    Path {
        /// The path as given.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The embedded showcase does not parse (a bug in the binary).
    #[error(transparent)]
    Showcase(#[from] SceneError),
    /// The file, or an asset it references, failed to load: every failure, one per line.
    #[error("{}", .0.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n"))]
    Assets(Vec<AssetError>),
    /// The camera asked for is not in the scene.
    #[error("{}: {message}", path.display())]
    NoSuchCamera {
        /// The file.
        path: PathBuf,
        /// What was asked for and which cameras there are.
        message: String,
    },
    /// Something was still loading when the time ran out.
    #[error("{}: still loading after {} s", path.display(), waited.as_secs())]
    Timeout {
        /// The file.
        path: PathBuf,
        /// How long it waited.
        waited: Duration,
    },
}

/// How [`load_world`] opens a file.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadOptions {
    /// The aspect ratio (width / height) of the automatic camera, for a scene without one.
    pub aspect: f32,
    /// Whether to add the default light rig.
    pub default_lights: DefaultLights,
    /// The folder the file's assets may be read from, if wider than the file's own folder
    /// (which must lie inside it). Relative `model = …` paths of a scene file that are not
    /// found beside it are resolved against it too.
    pub asset_root: Option<PathBuf>,
    /// The camera to render through, among [`cameras`](crate::cameras); `None`: the first.
    pub camera: Option<CameraChoice>,
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self {
            aspect: 16.0 / 9.0,
            default_lights: DefaultLights::Auto,
            asset_root: None,
            camera: None,
        }
    }
}

/// Loads `path` (`.toml` scene file, `.gltf` or `.glb`), or the embedded showcase if `None`,
/// waiting for every asset it needs. Nothing outside the file's folder (or
/// [`LoadOptions::asset_root`]) is read.
pub fn load_world(path: Option<&Path>, options: &LoadOptions) -> Result<LoadedWorld, LoadError> {
    let aspect = options.aspect;
    let mut world = World::new();
    let mut notes = Vec::new();
    let mut background = None;
    let material_names;
    let server = match path {
        None => {
            let mut server = AssetServer::new(std::env::current_dir().unwrap_or_default());
            let scene = Scene::parse(crate::SHOWCASE, "showcase.toml (embedded)")?;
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
            let mut server = AssetServer::new(options.asset_root.as_deref().unwrap_or(dir));
            let file = std::path::absolute(p).map_err(|source| LoadError::Path {
                path: p.to_path_buf(),
                source,
            })?;
            match ext.as_deref() {
                Some("gltf" | "glb") => {
                    let model = server.load_model(&file);
                    server.spawn_model(&mut world, model, Transform::IDENTITY);
                }
                Some("toml") => {
                    let scene = server.load_scene(&file);
                    server.spawn_scene(&mut world, scene);
                }
                _ => return Err(LoadError::UnknownKind(p.to_path_buf())),
            }
            // A scene's models start loading when the scene is applied, and each load counts
            // until its event arrives: idle means every file has loaded or failed.
            let mut errors = Vec::new();
            for e in server.update_until_idle(&mut world, LOAD_TIMEOUT) {
                match e.kind {
                    AssetEventKind::Failed { error, .. } => errors.push(error),
                    _ => notes.extend(
                        e.warnings
                            .iter()
                            .map(|w| format!("warning: {}: {w}", e.path.display())),
                    ),
                }
            }
            if !errors.is_empty() {
                return Err(LoadError::Assets(errors));
            }
            if !server.is_idle() {
                return Err(LoadError::Timeout {
                    path: p.to_path_buf(),
                    waited: LOAD_TIMEOUT,
                });
            }
            if let Some(asset) = server.store.scenes.iter().next().map(|(_, a)| a) {
                background = asset.scene.background;
            }
            material_names = server.material_names();
            server
        }
    };
    propagate_transforms(&mut world);

    let lights = SceneLights::of(&world, &server.store.materials);
    notes.push(light_world(&mut world, lights, options.default_lights));
    let (camera, framed) = match &options.camera {
        Some(choice) => {
            let camera =
                choose_camera(&world, choice).map_err(|message| LoadError::NoSuchCamera {
                    path: path.map_or_else(|| "showcase.toml (embedded)".into(), Path::to_path_buf),
                    message,
                })?;
            (camera, false)
        }
        None => camera_or_framed(&mut world, &server.store, aspect),
    };
    if framed {
        notes.push("the scene has no camera: framing its bounds automatically".into());
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A world with one cube of `material`, and the store holding the material.
    fn world_with(material: Material, visible: bool) -> (World, Assets<Mesh>, Assets<Material>) {
        let mut world = World::new();
        let mut meshes = Assets::default();
        let mut materials = Assets::default();
        let mesh = meshes.insert(Mesh::cube(1.0));
        let m = materials.insert(material);
        world.spawn((Transform::IDENTITY, mesh, m, Visible(visible)));
        (world, meshes, materials)
    }

    fn emissive() -> Material {
        Material {
            emission: Vec3::new(0.0, 0.0, 2.0),
            ..Material::diffuse(Vec3::splat(0.5))
        }
    }

    /// How many lights the rig rule leaves in the world (the scene's own, which
    /// `SceneLights` counts, and the rig's, which it does not), and the note.
    fn apply(
        mut world: World,
        materials: &Assets<Material>,
        mode: DefaultLights,
    ) -> (usize, String) {
        let lights = SceneLights::of(&world, materials);
        let note = light_world(&mut world, lights, mode);
        let after = SceneLights::of(&world, materials);
        let rig = world.query::<&DefaultRig>().iter().count();
        (after.punctual + after.ambient + rig, note)
    }

    #[test]
    fn each_kind_of_light_counts_and_only_an_unlit_scene_gets_the_rig() {
        // Nothing at all: the rig.
        let (world, _, materials) = world_with(Material::diffuse(Vec3::ONE), true);
        assert!(SceneLights::of(&world, &materials).is_empty());
        let (n, note) = apply(world, &materials, DefaultLights::Auto);
        assert_eq!(n, 2, "a directional and an ambient light");
        assert!(
            note.starts_with("the scene has no lights: added a default rig"),
            "{note}"
        );

        // Each kind of light on its own: no rig.
        type Spawn = fn(&mut World) -> Entity;
        let cases: [(&str, Spawn); 4] = [
            ("point", |w| w.spawn((PointLight::new(1.0),))),
            ("spot", |w| w.spawn((SpotLight::new(1.0, 0.5, 1.0),))),
            ("directional", |w| {
                w.spawn((DirectionalLight::from_angles(Vec3::ONE, 0.0, 0.0),))
            }),
            ("ambient", |w| {
                w.spawn((AmbientLight {
                    radiance: Vec3::splat(0.1),
                },))
            }),
        ];
        for (name, add) in cases {
            let (mut world, _, materials) = world_with(Material::diffuse(Vec3::ONE), true);
            add(&mut world);
            let (n, note) = apply(world, &materials, DefaultLights::Auto);
            assert_eq!(n, 1, "{name}: only its own light");
            assert!(note.ends_with(": no default rig"), "{name}: {note}");
        }

        // An emissive surface is a light.
        let (world, _, materials) = world_with(emissive(), true);
        let lights = SceneLights::of(&world, &materials);
        assert_eq!(lights.emissive, 1);
        let (n, note) = apply(world, &materials, DefaultLights::Auto);
        assert_eq!(n, 0);
        assert_eq!(
            note,
            "the scene is lit by its own 1 emissive entity: no default rig"
        );
    }

    #[test]
    fn hidden_lights_and_emitters_do_not_count() {
        let (world, _, materials) = world_with(emissive(), false);
        assert!(
            SceneLights::of(&world, &materials).is_empty(),
            "a hidden emitter"
        );
        let (mut world, _, materials) = world_with(Material::diffuse(Vec3::ONE), true);
        world.spawn((PointLight::new(1.0), Visible(false)));
        assert!(
            SceneLights::of(&world, &materials).is_empty(),
            "a hidden light"
        );
        assert_eq!(apply(world, &materials, DefaultLights::Auto).0, 2);
        // An emissive material that no drawn entity uses is not a light either.
        let mut world = World::new();
        let mut materials = Assets::default();
        let m = materials.insert(emissive());
        world.spawn((Transform::IDENTITY, m));
        assert!(SceneLights::of(&world, &materials).is_empty());
    }

    #[test]
    fn the_rig_can_be_turned_off_or_forced() {
        let (world, _, materials) = world_with(Material::diffuse(Vec3::ONE), true);
        let (n, note) = apply(world, &materials, DefaultLights::Off);
        assert_eq!(n, 0);
        assert!(
            note.contains("no lights and the default rig is off"),
            "{note}"
        );

        let (world, _, materials) = world_with(emissive(), true);
        let (n, note) = apply(world, &materials, DefaultLights::Off);
        assert_eq!(n, 0);
        assert!(
            note.contains("is off: the scene is lit by its own 1 emissive entity"),
            "{note}"
        );

        let (mut world, _, materials) = world_with(emissive(), true);
        world.spawn((PointLight::new(1.0),));
        let (n, note) = apply(world, &materials, DefaultLights::On);
        assert_eq!(n, 3, "its point light and the rig's two");
        assert!(
            note.ends_with("to the scene's own 1 punctual light and 1 emissive entity"),
            "{note}"
        );
    }

    #[test]
    fn light_counts_read_as_a_list() {
        let text = |punctual, ambient, emissive| {
            SceneLights {
                punctual,
                ambient,
                emissive,
                environment: 0,
            }
            .to_string()
        };
        assert_eq!(text(0, 0, 0), "no lights");
        assert_eq!(text(2, 0, 0), "2 punctual lights");
        assert_eq!(text(1, 1, 0), "1 punctual light and 1 ambient light");
        assert_eq!(
            text(3, 1, 2),
            "3 punctual lights, 1 ambient light and 2 emissive entities"
        );
    }
}
