//! The asset server: loading on worker threads, hot reload, and keeping spawned scenes and
//! models in step with their files.
//!
//! - **Loading.** [`AssetServer::load_model`], [`load_scene`](AssetServer::load_scene) and
//!   [`load_texture`](AssetServer::load_texture) return a handle at once; two worker threads
//!   read and parse the file. [`AssetServer::update`] applies what has finished, at a frame
//!   boundary, and returns [`AssetEvent`]s: loads, reloads and errors, as values.
//! - **Hot reload.** [`AssetServer::watch`] watches the asset root recursively with `notify`. A
//!   file is reloaded once it has been quiet for [`QUIET`] (25 ms), so an editor's burst of
//!   writes, a write to a temporary file followed by a rename, and a delete followed by a create
//!   all end in one reload of the final content. A glTF file's buffers and images are watched
//!   with it: changing a `.bin` or a texture reloads the model. Quiet files are flushed on a
//!   clock, and reads, metadata changes and files no asset depends on are ignored, so another
//!   process reading or writing the tree cannot hold a reload back.
//! - **Approved folders.** Nothing outside the root is read, whether the application, a scene
//!   file or a glTF names it, unless the application [approves](AssetServer::approve) its
//!   folder (see [`paths`](crate::paths)).
//! - **Nothing is lost.** A file that fails to load or reload leaves the last good version in
//!   use and reports the file and the cause. When it is fixed, it loads, even if it never loaded
//!   before. Results of superseded reloads are dropped, so the last write wins.
//! - **Instances.** [`AssetServer::spawn_scene`] and [`spawn_model`](AssetServer::spawn_model)
//!   put an asset into a world under a root entity. When a scene file changes, its lights,
//!   materials, cameras and entities are updated in place (matched by name, or by position for
//!   unnamed ones); entities the application spawned itself are never touched. When a model
//!   changes, its parts are respawned and only meshes and materials whose data changed get a
//!   new generation, so renderers re-upload only those.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use hecs::{Entity, World};
use radiant_scene::animation::AnimationClips;
use radiant_scene::{
    Handle, Material, MaterialMaps, MeasuredBrdf, Mesh, Scene, SceneGeometry, SceneMapping,
    TextureSlot, Transform, UvTransform,
};

mod spawn;
mod watch;

use watch::debounce;

use crate::AssetStore;
use crate::error::{AssetError, WatchError};
use crate::gltf::GltfError;
use crate::model::{MaterialTextures, Model, TextureRef};
use crate::paths::{AssetRoots, PathError, normalize};
use crate::texture::{ColorSpace, Sampler, Texture, load_texture};

/// How long a file must be quiet before it is reloaded.
pub const QUIET: Duration = Duration::from_millis(25);

/// A parsed scene file and the models it references.
#[derive(Clone, Debug)]
pub struct SceneAsset {
    /// The scene.
    pub scene: Scene,
    /// The file it came from.
    pub path: PathBuf,
    /// Its environment image, loading or loaded, if it names one.
    pub environment: Option<Handle<Texture>>,
}

/// What happened to an asset file.
#[derive(Clone, Debug, PartialEq)]
pub enum AssetEventKind {
    /// Its first successful load.
    Loaded,
    /// A successful reload after a change.
    Reloaded,
    /// A load or reload failed.
    Failed {
        /// The cause, naming the file (and the JSON path or line, where known).
        error: AssetError,
        /// Whether an earlier good version stays in use.
        kept_last_good: bool,
    },
}

/// One event, as returned by [`AssetServer::update`].
#[derive(Clone, Debug, PartialEq)]
pub struct AssetEvent {
    /// The asset's file.
    pub path: PathBuf,
    /// What happened.
    pub kind: AssetEventKind,
    /// For a reload: from the first file-system event of the change to the new data being
    /// applied. For a load: from the request.
    pub latency: Duration,
    /// What the loader skipped or repaired.
    pub warnings: Vec<String>,
}

/// Marks the root entity of a spawned scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneInstance {
    /// The scene.
    pub scene: Handle<SceneAsset>,
}

/// Marks the root entity of a spawned model (for scene-file `model = …` entities too).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelInstance {
    /// The model.
    pub model: Handle<Model>,
}

/// Marks an entity the server spawned for a scene or model instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InstancePart {
    /// The instance's root entity.
    pub root: Entity,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Key {
    Model(Handle<Model>),
    Scene(Handle<SceneAsset>),
    Texture(Handle<Texture>, ColorSpace),
    /// An environment image: a texture decoded as linear radiance from `.hdr` or OpenEXR.
    Environment(Handle<Texture>),
    Measured(Handle<MeasuredBrdf>),
}

enum Loaded {
    Model(Model),
    Scene(Scene),
    Texture(Texture),
    Measured(MeasuredBrdf),
}

struct Job {
    key: Key,
    path: PathBuf,
    seq: u64,
    since: Instant,
    reload: bool,
    /// The folders the load may read from, as approved when the job was made.
    roots: Arc<AssetRoots>,
}

struct Done {
    key: Key,
    path: PathBuf,
    seq: u64,
    since: Instant,
    reload: bool,
    result: Result<Loaded, AssetError>,
}

/// What the watcher thread needs: which asset a changed file belongs to, the sequence
/// counter shared with the server, and the approved folders that loads may read.
struct Index {
    by_path: HashMap<PathBuf, Vec<Key>>,
    path_of: HashMap<Key, PathBuf>,
    seq: u64,
    roots: Arc<AssetRoots>,
}

impl Index {
    /// The next sequence number: a load with a higher one supersedes a lower one.
    fn next_seq(&mut self) -> u64 {
        self.seq += 1;
        self.seq
    }
}

#[derive(Default)]
struct Status {
    loaded: bool,
    applied_seq: u64,
    error: Option<AssetError>,
}

/// The store handles of a loaded model's parts.
struct ModelParts {
    meshes: Vec<Vec<Handle<Mesh>>>,
    materials: Vec<Handle<Material>>,
    /// The model's textures in the store, which its materials' maps name.
    textures: Vec<Handle<Texture>>,
    /// glTF's default material (white, rough), for primitives without one.
    default_material: Handle<Material>,
    /// The model's animations, shared by its instances (`None` without any).
    clips: Option<AnimationClips>,
    generation: u64,
}

/// What a scene instance owns: the generation of the scene it shows, and what the scene
/// became in the world.
#[derive(Default)]
struct SceneState {
    generation: u64,
    mapping: SceneMapping,
}

/// Loads assets from an asset root, keeps them up to date, and applies them to worlds.
pub struct AssetServer {
    root: PathBuf,
    /// The stores renderers read.
    pub store: AssetStore,
    index: Arc<Mutex<Index>>,
    jobs: Sender<Job>,
    done: Receiver<Done>,
    done_tx: Sender<Done>,
    status: HashMap<Key, Status>,
    in_flight: usize,
    models: HashMap<Handle<Model>, ModelParts>,
    instances: HashMap<Entity, (u64, Key)>,
    scenes: HashMap<Entity, SceneState>,
    watcher: Option<notify::RecommendedWatcher>,
}

impl AssetServer {
    /// A server for the files under `root`: relative paths are resolved against it, and no
    /// file outside it is read unless the application [approves](Self::approve) its folder or
    /// [allows any path](Self::allow_any_path) (see [`paths`](crate::paths)).
    pub fn new(root: impl Into<PathBuf>) -> Self {
        let roots = AssetRoots::new(root.into());
        let root = roots.folders()[0].clone();
        let (jobs, job_rx) = channel::<Job>();
        let (done_tx, done) = channel::<Done>();
        let job_rx = Arc::new(Mutex::new(job_rx));
        for i in 0..2 {
            let rx = job_rx.clone();
            let tx = done_tx.clone();
            let _ = thread::Builder::new()
                .name(format!("radiant-assets-{i}"))
                .spawn(move || worker(rx, tx));
        }
        Self {
            root,
            store: AssetStore::new(),
            index: Arc::new(Mutex::new(Index {
                by_path: HashMap::new(),
                path_of: HashMap::new(),
                seq: 0,
                roots: Arc::new(roots),
            })),
            jobs,
            done,
            done_tx,
            status: HashMap::new(),
            in_flight: 0,
            models: HashMap::new(),
            instances: HashMap::new(),
            scenes: HashMap::new(),
            watcher: None,
        }
    }

    /// The asset root.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Also lets assets read files in `dir` and below it, for loads started from now on. A
    /// game that keeps shared textures beside its levels approves that folder.
    pub fn approve(&mut self, dir: impl AsRef<Path>) {
        let mut index = self.index.lock().unwrap_or_else(|e| e.into_inner());
        Arc::make_mut(&mut index.roots).approve(dir);
    }

    /// Lets assets read any file on the machine, for loads started from now on: for tools
    /// whose user names the files, never for data that came from elsewhere.
    pub fn allow_any_path(&mut self) {
        let mut index = self.index.lock().unwrap_or_else(|e| e.into_inner());
        Arc::make_mut(&mut index.roots).allow_any();
    }

    /// The folders assets may be read from.
    pub fn roots(&self) -> AssetRoots {
        (*self.shared_roots()).clone()
    }

    /// The approved folders as the loads share them (a reference count, not a copy).
    fn shared_roots(&self) -> Arc<AssetRoots> {
        let index = self.index.lock().unwrap_or_else(|e| e.into_inner());
        index.roots.clone()
    }

    /// `path` made absolute (against the root) and normalised.
    pub fn resolve(&self, path: impl AsRef<Path>) -> PathBuf {
        normalize(&self.root.join(path.as_ref()))
    }

    fn request(&mut self, key: Key, path: PathBuf) {
        let (seq, roots) = {
            let mut index = self.index.lock().unwrap_or_else(|e| e.into_inner());
            index.by_path.entry(path.clone()).or_default().push(key);
            index.path_of.insert(key, path.clone());
            (index.next_seq(), index.roots.clone())
        };
        self.in_flight += 1;
        let _ = self.jobs.send(Job {
            key,
            path,
            seq,
            since: Instant::now(),
            reload: false,
            roots,
        });
    }

    /// Reports, at the next [`update`](Self::update), that the model at `path` cannot be
    /// loaded, and returns the handle that failed (so that nothing asks for it again).
    fn refuse_model(&mut self, path: PathBuf, error: AssetError) -> Handle<Model> {
        let h = self.store.models.reserve();
        let seq = {
            let mut index = self.index.lock().unwrap_or_else(|e| e.into_inner());
            index.next_seq()
        };
        self.in_flight += 1;
        let _ = self.done_tx.send(Done {
            key: Key::Model(h),
            path,
            seq,
            since: Instant::now(),
            reload: false,
            result: Err(error),
        });
        h
    }

    fn find(&self, path: &Path, pred: impl Fn(&Key) -> bool) -> Option<Key> {
        let index = self.index.lock().unwrap_or_else(|e| e.into_inner());
        index
            .path_of
            .iter()
            .find(|(k, p)| p.as_path() == path && pred(k))
            .map(|(k, _)| *k)
    }

    /// Starts loading a glTF model (`.gltf` or `.glb`); the same path gives the same handle.
    pub fn load_model(&mut self, path: impl AsRef<Path>) -> Handle<Model> {
        let path = self.resolve(path);
        if let Some(Key::Model(h)) = self.find(&path, |k| matches!(k, Key::Model(_))) {
            return h;
        }
        let h = self.store.models.reserve();
        self.request(Key::Model(h), path);
        h
    }

    /// Starts loading a scene file (`.toml`) and the models it references.
    pub fn load_scene(&mut self, path: impl AsRef<Path>) -> Handle<SceneAsset> {
        let path = self.resolve(path);
        if let Some(Key::Scene(h)) = self.find(&path, |k| matches!(k, Key::Scene(_))) {
            return h;
        }
        let h = self.store.scenes.reserve();
        self.request(Key::Scene(h), path);
        h
    }

    /// Starts loading an image (PNG or JPEG) as a texture in `color_space`.
    pub fn load_texture(
        &mut self,
        path: impl AsRef<Path>,
        color_space: ColorSpace,
    ) -> Handle<Texture> {
        let path = self.resolve(path);
        if let Some(Key::Texture(h, _)) = self.find(
            &path,
            |k| matches!(k, Key::Texture(_, c) if *c == color_space),
        ) {
            return h;
        }
        let h = self.store.textures.reserve();
        self.request(Key::Texture(h, color_space), path);
        h
    }

    /// Starts loading an environment image (an equirectangular map of linear radiance, a
    /// Radiance `.hdr` or OpenEXR file) into the texture store; the same path gives the same
    /// handle, and a reload that fails keeps the last good image. Put the handle in an
    /// [`Environment`](radiant_scene::Environment).
    pub fn load_environment(&mut self, path: impl AsRef<Path>) -> Handle<Texture> {
        let path = self.resolve(path);
        if let Some(Key::Environment(h)) = self.find(&path, |k| matches!(k, Key::Environment(_))) {
            return h;
        }
        let h = self.store.textures.reserve();
        self.request(Key::Environment(h), path);
        h
    }

    /// Starts loading a measured BRDF table (MERL's binary layout, see
    /// [`load_measured`](crate::load_measured)); the same path gives the same handle, and a
    /// reload that fails keeps the last good table.
    pub fn load_measured(&mut self, path: impl AsRef<Path>) -> Handle<MeasuredBrdf> {
        let path = self.resolve(path);
        if let Some(Key::Measured(h)) = self.find(&path, |k| matches!(k, Key::Measured(_))) {
            return h;
        }
        let h = self.store.measured.reserve();
        self.request(Key::Measured(h), path);
        h
    }

    /// Spawns a root entity for `scene`; its contents appear (and follow the file) at
    /// [`update`](Self::update).
    pub fn spawn_scene(&mut self, world: &mut World, scene: Handle<SceneAsset>) -> Entity {
        world.spawn((Transform::IDENTITY, SceneInstance { scene }))
    }

    /// Spawns a root entity placing `model` at `transform`; its nodes appear (and follow the
    /// file) at [`update`](Self::update).
    pub fn spawn_model(
        &mut self,
        world: &mut World,
        model: Handle<Model>,
        transform: Transform,
    ) -> Entity {
        world.spawn((transform, ModelInstance { model }))
    }

    /// Starts watching the asset root for changes.
    pub fn watch(&mut self) -> Result<(), WatchError> {
        use notify::Watcher;
        if self.watcher.is_some() {
            return Ok(());
        }
        let (tx, rx) = channel::<notify::Result<notify::Event>>();
        // Only changes to content and names: opening or reading a file, and its access time,
        // are not edits, and a process that reads the tree in a loop would flood the channel.
        let kinds = notify::EventKindMask::CREATE
            | notify::EventKindMask::REMOVE
            | notify::EventKindMask::MODIFY_DATA
            | notify::EventKindMask::MODIFY_NAME;
        let mut watcher =
            notify::RecommendedWatcher::new(tx, notify::Config::default().with_event_kinds(kinds))
                .map_err(|source| WatchError::Watcher {
                    root: self.root.clone(),
                    source,
                })?;
        watcher
            .watch(&self.root, notify::RecursiveMode::Recursive)
            .map_err(|source| WatchError::Watcher {
                root: self.root.clone(),
                source,
            })?;
        let index = self.index.clone();
        let jobs = self.jobs.clone();
        thread::Builder::new()
            .name("radiant-assets-watch".into())
            .spawn(move || debounce(rx, index, jobs))
            .map_err(WatchError::Thread)?;
        self.watcher = Some(watcher);
        Ok(())
    }

    /// Names of the materials the server holds: those of scene files (by their table name) and
    /// of models (by their glTF name, or `model#index`). For display; the first of equal
    /// names wins.
    pub fn material_names(&self) -> BTreeMap<String, Handle<Material>> {
        let mut out = BTreeMap::new();
        for state in self.scenes.values() {
            for (n, h) in state.mapping.materials() {
                out.entry(n).or_insert(h);
            }
        }
        for (mh, parts) in &self.models {
            let Some(model) = self.store.models.get(*mh) else {
                continue;
            };
            let stem = model
                .source
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            for (i, h) in parts.materials.iter().enumerate() {
                let name = model
                    .materials
                    .get(i)
                    .and_then(|m| m.name.clone())
                    .unwrap_or_else(|| format!("{stem}#{i}"));
                out.entry(name).or_insert(*h);
            }
        }
        out
    }

    /// Whether no load or reload is in progress.
    pub fn is_idle(&self) -> bool {
        self.in_flight == 0
    }

    /// The last error of the asset at `path`, if its latest load failed.
    pub fn error(&self, path: impl AsRef<Path>) -> Option<&AssetError> {
        let path = self.resolve(path);
        let index = self.index.lock().unwrap_or_else(|e| e.into_inner());
        let key = index
            .path_of
            .iter()
            .find(|(_, p)| **p == path)
            .map(|(k, _)| *k)?;
        drop(index);
        self.status.get(&key)?.error.as_ref()
    }

    /// Applies loads until nothing is loading or `timeout` passes, as [`update`](Self::update)
    /// does, but brings the instances up to date only when nothing is in flight: the parts
    /// of several models are then spawned in the order of their roots, however their loads
    /// finished, so that the same file gives the same entities in the same order every run
    /// (their order reaches the tracers' hierarchies and the raster's draw order).
    pub fn update_until_idle(&mut self, world: &mut World, timeout: Duration) -> Vec<AssetEvent> {
        let start = Instant::now();
        let mut events = Vec::new();
        loop {
            events.extend(self.apply_finished());
            if self.is_idle() {
                // Instances may ask for more (a scene's models): then wait for those too.
                self.sync_instances(world);
                if self.is_idle() {
                    break;
                }
            }
            if start.elapsed() >= timeout {
                self.sync_instances(world);
                break;
            }
            thread::sleep(Duration::from_millis(1));
        }
        events
    }

    /// Applies every finished load and reload, then brings spawned instances up to date.
    /// Call it once per frame, before rendering.
    pub fn update(&mut self, world: &mut World) -> Vec<AssetEvent> {
        let events = self.apply_finished();
        self.sync_instances(world);
        events
    }

    /// Applies every finished load and reload to the store.
    fn apply_finished(&mut self) -> Vec<AssetEvent> {
        let mut events = Vec::new();
        while let Ok(done) = self.done.try_recv() {
            if !done.reload {
                self.in_flight = self.in_flight.saturating_sub(1);
            }
            let status = self.status.entry(done.key).or_default();
            if done.seq < status.applied_seq {
                continue; // a newer load of this asset has already been applied
            }
            status.applied_seq = done.seq;
            let was_loaded = status.loaded;
            let result = done
                .result
                .and_then(|loaded| self.check_references(&done.path, loaded));
            let status = self.status.entry(done.key).or_default();
            match result {
                Ok(loaded) => {
                    status.loaded = true;
                    status.error = None;
                    let warnings = self.apply(done.key, &done.path, loaded);
                    events.push(AssetEvent {
                        path: done.path,
                        kind: if was_loaded {
                            AssetEventKind::Reloaded
                        } else {
                            AssetEventKind::Loaded
                        },
                        latency: done.since.elapsed(),
                        warnings,
                    });
                }
                Err(error) => {
                    status.error = Some(error.clone());
                    // A file the model needs but could not read (not there yet, say): its
                    // arrival retries the load.
                    if let AssetError::Model(GltfError {
                        unreadable: Some(missing),
                        ..
                    }) = &error
                    {
                        self.watch_dependency(done.key, missing);
                    }
                    events.push(AssetEvent {
                        path: done.path,
                        kind: AssetEventKind::Failed {
                            error,
                            kept_last_good: was_loaded,
                        },
                        latency: done.since.elapsed(),
                        warnings: Vec::new(),
                    });
                }
            }
        }
        events
    }

    /// Makes an event on `path` reload the asset `key`.
    fn watch_dependency(&self, key: Key, path: &Path) {
        let mut index = self.index.lock().unwrap_or_else(|e| e.into_inner());
        let keys = index.by_path.entry(normalize(path)).or_default();
        if !keys.contains(&key) {
            keys.push(key);
        }
    }

    /// Refuses a scene file whose `model = …` paths leave the approved folders, naming the
    /// entity and the path, so that the last good version stays in use.
    fn check_references(&self, path: &Path, loaded: Loaded) -> Result<Loaded, AssetError> {
        if let Loaded::Scene(scene) = &loaded {
            let roots = self.shared_roots();
            let base = path.parent().unwrap_or(Path::new(""));
            for (i, ent) in scene.entities.iter().enumerate() {
                if let SceneGeometry::Model(m) = &ent.geometry {
                    resolve_model(&roots, base, &self.root, m).map_err(|error| {
                        AssetError::ModelReference {
                            file: path.to_path_buf(),
                            entity: i,
                            error,
                        }
                    })?;
                }
            }
        }
        Ok(loaded)
    }

    fn apply(&mut self, key: Key, path: &Path, loaded: Loaded) -> Vec<String> {
        match (key, loaded) {
            (Key::Texture(h, _) | Key::Environment(h), Loaded::Texture(t)) => {
                self.store.textures.replace(h, t);
                Vec::new()
            }
            (Key::Measured(h), Loaded::Measured(t)) => {
                self.store.measured.replace(h, t);
                Vec::new()
            }
            (Key::Scene(h), Loaded::Scene(scene)) => {
                // Models the scene references start loading now.
                // The folder the scene's `ModelSource`s carry, so both resolve alike.
                let base = scene
                    .base
                    .clone()
                    .or_else(|| path.parent().map(Path::to_path_buf))
                    .unwrap_or_default();
                let roots = self.shared_roots();
                for m in scene.model_paths() {
                    // Checked by `check_references`; a refusal here is reported there.
                    if let Ok(p) = resolve_model(&roots, &base, &self.root, m) {
                        self.load_model(p);
                    }
                }
                // Its environment image, beside the scene file (a file outside the asset
                // roots is refused when it loads, and reported as its error).
                let environment = scene
                    .environment
                    .as_ref()
                    .map(|e| self.load_environment(base.join(&e.file)));
                self.store.scenes.replace(
                    h,
                    SceneAsset {
                        scene,
                        path: path.to_path_buf(),
                        environment,
                    },
                );
                Vec::new()
            }
            (Key::Model(h), Loaded::Model(model)) => {
                // Watch the model's buffers and images too.
                for dep in &model.dependencies {
                    self.watch_dependency(key, dep);
                }
                let store = &mut self.store;
                let parts = self.models.entry(h).or_insert_with(|| ModelParts {
                    meshes: Vec::new(),
                    materials: Vec::new(),
                    textures: Vec::new(),
                    // glTF's default material (section 3.9.6): metallic-roughness, base colour
                    // white, metallic 1, roughness 1.
                    default_material: store.materials.insert(Material::metallic_roughness(
                        glam::Vec3::ONE,
                        1.0,
                        1.0,
                    )),
                    clips: None,
                    generation: 0,
                });
                parts.clips = (!model.animations.is_empty())
                    .then(|| AnimationClips(Arc::from(model.animations.clone())));
                // Reuse handles slot by slot; replace only what changed.
                let mut textures = Vec::new();
                for (i, t) in model.textures.iter().enumerate() {
                    textures.push(match parts.textures.get(i) {
                        Some(&old) => {
                            if store.textures.get(old) != Some(t) {
                                store.textures.replace(old, t.clone());
                            }
                            old
                        }
                        None => store.textures.insert(t.clone()),
                    });
                }
                for &extra in parts.textures.iter().skip(model.textures.len()) {
                    store.textures.remove(extra);
                }
                let mut materials = Vec::new();
                for (i, m) in model.materials.iter().enumerate() {
                    let material = Material {
                        maps: maps_of(&m.textures, &textures, m.material.maps),
                        ..m.material
                    };
                    materials.push(match parts.materials.get(i) {
                        Some(&old) => {
                            if store.materials.get(old) != Some(&material) {
                                store.materials.replace(old, material);
                            }
                            old
                        }
                        None => store.materials.insert(material),
                    });
                }
                parts.textures = textures;
                for &extra in parts.materials.iter().skip(model.materials.len()) {
                    store.materials.remove(extra);
                }
                let mut meshes = Vec::new();
                for (i, prims) in model.meshes.iter().enumerate() {
                    let mut hs = Vec::new();
                    for (j, p) in prims.iter().enumerate() {
                        hs.push(match parts.meshes.get(i).and_then(|v| v.get(j)) {
                            Some(&old) => {
                                if store.meshes.get(old) != Some(&p.mesh) {
                                    store.meshes.replace(old, p.mesh.clone());
                                }
                                old
                            }
                            None => store.meshes.insert(p.mesh.clone()),
                        });
                    }
                    meshes.push(hs);
                }
                for (i, old) in parts.meshes.iter().enumerate() {
                    for (j, &h) in old.iter().enumerate() {
                        if meshes.get(i).and_then(|v| v.get(j)) != Some(&h) {
                            store.meshes.remove(h);
                        }
                    }
                }
                parts.meshes = meshes;
                parts.materials = materials;
                let warnings = model.warnings.clone();
                store.models.replace(h, model);
                parts.generation = store.models.generation(h).unwrap_or(0);
                warnings
            }
            _ => Vec::new(),
        }
    }
}

/// A model material's texture references as slots naming the stored textures (`handles`, in
/// the model's texture order), with the factors of `imported`. A reference to a texture that
/// is not there is left out.
fn maps_of(
    refs: &MaterialTextures,
    handles: &[Handle<Texture>],
    imported: MaterialMaps,
) -> MaterialMaps {
    let slot = |r: &Option<TextureRef>| {
        let r = r.as_ref()?;
        Some(TextureSlot {
            texture: *handles.get(r.texture)?,
            uv_set: r.tex_coord,
            transform: r.transform.map_or_else(
                UvTransform::default,
                |(offset, rotation, scale)| UvTransform {
                    offset,
                    rotation,
                    scale,
                },
            ),
        })
    };
    MaterialMaps {
        base_color: slot(&refs.base_color),
        metallic_roughness: slot(&refs.metallic_roughness),
        normal: slot(&refs.normal),
        occlusion: slot(&refs.occlusion),
        emissive: slot(&refs.emissive),
        ..imported
    }
}

/// Resolves a model path from a scene file: against the file's folder if the model is there,
/// else against the asset root. A path that leaves the approved folders is refused.
fn resolve_model(
    roots: &AssetRoots,
    base: &Path,
    root: &Path,
    path: &str,
) -> Result<PathBuf, PathError> {
    let p = Path::new(path);
    match roots.resolve_path(base, p) {
        Ok(near) if near.exists() => Ok(near),
        _ => roots.resolve_path(root, p),
    }
}

/// Reads and parses one asset file, refusing it first if it lies outside `roots`.
fn load(key: Key, path: &Path, roots: &AssetRoots) -> Result<Loaded, AssetError> {
    let confined = || {
        roots
            .confine(path, &path.display().to_string())
            .map_err(|error| AssetError::Refused {
                file: path.to_path_buf(),
                error,
            })
    };
    match key {
        Key::Model(_) => {
            confined()?;
            Ok(Loaded::Model(Model::load_in(path, None, roots)?))
        }
        Key::Scene(_) => Ok(Loaded::Scene(Scene::load(confined()?)?)),
        Key::Texture(_, cs) => load_texture(&confined()?, cs, Sampler::default())
            .map(Loaded::Texture)
            .map_err(|error| AssetError::Texture {
                file: path.to_path_buf(),
                error,
            }),
        Key::Environment(_) => crate::texture::load_environment(&confined()?)
            .map(Loaded::Texture)
            .map_err(|error| AssetError::Texture {
                file: path.to_path_buf(),
                error,
            }),
        Key::Measured(_) => crate::measured::load_measured(&confined()?)
            .map(Loaded::Measured)
            .map_err(|error| AssetError::Measured {
                file: path.to_path_buf(),
                error,
            }),
    }
}

fn worker(jobs: Arc<Mutex<Receiver<Job>>>, done: Sender<Done>) {
    loop {
        let job = {
            let rx = jobs.lock().unwrap_or_else(|e| e.into_inner());
            match rx.recv() {
                Ok(j) => j,
                Err(_) => return,
            }
        };
        // A loader bug must not take the server down: report it as a failed load.
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            load(job.key, &job.path, &job.roots)
        }))
        .unwrap_or_else(|_| {
            Err(AssetError::LoaderFailed {
                file: job.path.clone(),
            })
        });
        if done
            .send(Done {
                key: job.key,
                path: job.path,
                seq: job.seq,
                since: job.since,
                reload: job.reload,
                result,
            })
            .is_err()
        {
            return;
        }
    }
}
