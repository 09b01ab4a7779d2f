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
use radiant_scene::animation::MorphWeights;
use radiant_scene::animation::{AnimationClips, AnimationTargets};
use radiant_scene::pose::{Morph, PosedMesh, Skin};
use radiant_scene::{
    Assets, GltfNode, Handle, Material, MaterialMaps, MeasuredBrdf, Mesh, ModelSource, Name,
    Parent, Scene, SceneGeometry, SceneMapping, Shading, TextureSlot, Transform, UvTransform,
};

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

    /// Spawns or updates every scene and model instance whose asset changed.
    fn sync_instances(&mut self, world: &mut World) {
        // Scenes first, so that the entities they place models with exist below. Within one
        // `update` a scene's model may load before the scene is applied; if the model's
        // instance were made only at the next update, an idle server would still lack it.
        let scene_roots: Vec<(Entity, Handle<SceneAsset>)> = world
            .query::<(Entity, &SceneInstance)>()
            .iter()
            .map(|(e, s)| (e, s.scene))
            .collect();
        for (root, h) in scene_roots {
            let generation = self.store.scenes.generation(h).unwrap_or(0);
            let Some(asset) = self.store.scenes.get(h) else {
                continue;
            };
            let state = self.scenes.entry(root).or_default();
            if state.generation == generation {
                continue;
            }
            state.generation = generation;
            let scene = asset.scene.clone();
            // The scene's environment lights the world from its root.
            match (&scene.environment, asset.environment) {
                (Some(e), Some(map)) => {
                    let _ = world.insert_one(
                        root,
                        radiant_scene::Environment {
                            map,
                            intensity: e.intensity,
                            rotation: e.rotation,
                        },
                    );
                }
                _ => {
                    let _ = world.remove_one::<radiant_scene::Environment>(root);
                }
            }
            let applied = state.mapping.apply(
                &scene,
                world,
                &mut self.store.meshes,
                &mut self.store.materials,
                Some(root),
            );
            state
                .mapping
                .apply_hair(&scene, world, &mut self.store.strands);
            for e in applied.spawned {
                let _ = world.insert_one(e, InstancePart { root });
            }
            // A model placed by an entity that changed or left is despawned with its parts;
            // the entity's new source, if any, is loaded below.
            for e in applied.models_changed {
                let _ = world.remove_one::<ModelInstance>(e);
                despawn_parts(world, &mut self.store.meshes, e);
            }
            for e in applied.removed {
                despawn_parts(world, &mut self.store.meshes, e);
            }
        }

        // Entities from scene files that reference a model become model instances.
        let sources: Vec<(Entity, ModelSource)> = world
            .query::<(Entity, &ModelSource)>()
            .without::<&ModelInstance>()
            .iter()
            .map(|(e, s)| (e, s.clone()))
            .collect();
        let roots = self.shared_roots();
        for (e, src) in sources {
            let base = src.base.clone().unwrap_or_else(|| self.root.clone());
            let model = match resolve_model(&roots, &base, &self.root, &src.path) {
                Ok(path) => self.load_model(path),
                Err(error) => {
                    let file = base.join(&src.path);
                    self.refuse_model(file.clone(), AssetError::Refused { file, error })
                }
            };
            let _ = world.insert_one(e, ModelInstance { model });
        }

        let model_roots: Vec<(Entity, Handle<Model>)> = world
            .query::<(Entity, &ModelInstance)>()
            .iter()
            .map(|(e, m)| (e, m.model))
            .collect();
        for (root, h) in model_roots {
            let Some(parts) = self.models.get(&h) else {
                continue;
            };
            let key = Key::Model(h);
            if self.instances.get(&root) == Some(&(parts.generation, key)) {
                continue;
            }
            let Some(model) = self.store.models.get(h) else {
                continue;
            };
            let overrides = world
                .get::<&ModelSource>(root)
                .ok()
                .map(|s| (s.shading, s.material));
            spawn_model_parts(
                world,
                &mut self.store.meshes,
                root,
                model,
                parts,
                overrides.unwrap_or((None, None)),
            );
            self.instances.insert(root, (parts.generation, key));
        }
        // Forget instances whose root is gone.
        self.instances.retain(|e, _| world.contains(*e));
        self.scenes.retain(|e, _| world.contains(*e));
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

/// Files that changed, each with the time of its first and its latest event, until it has
/// been quiet for [`QUIET`].
#[derive(Default)]
struct Pending {
    files: HashMap<PathBuf, (Instant, Instant)>,
}

impl Pending {
    /// Records an event on `path` at `now`.
    fn touch(&mut self, path: PathBuf, now: Instant) {
        let first = self.files.get(&path).map_or(now, |(first, _)| *first);
        self.files.insert(path, (first, now));
    }

    /// When the next file becomes quiet, if any is pending.
    fn next_due(&self) -> Option<Instant> {
        self.files.values().map(|(_, last)| *last + QUIET).min()
    }

    /// Removes and returns the files quiet at `now`, each with the time of its first event.
    fn take_quiet(&mut self, now: Instant) -> Vec<(PathBuf, Instant)> {
        let quiet: Vec<PathBuf> = self
            .files
            .iter()
            .filter(|(_, (_, last))| now.saturating_duration_since(*last) >= QUIET)
            .map(|(p, _)| p.clone())
            .collect();
        quiet
            .into_iter()
            .filter_map(|p| self.files.remove(&p).map(|(first, _)| (p, first)))
            .collect()
    }
}

/// Whether an event can change what a file holds. Opening, reading and closing a file that
/// was read, and changes to its metadata alone (an access time, a mode), cannot.
fn is_edit(kind: &notify::EventKind) -> bool {
    use notify::EventKind::{Access, Modify};
    use notify::event::{AccessKind, AccessMode, ModifyKind};
    match kind {
        Access(AccessKind::Close(AccessMode::Write)) => true,
        Access(_) | Modify(ModifyKind::Metadata(_)) => false,
        _ => true,
    }
}

/// Collects file-system events and, once a file has been quiet for [`QUIET`], queues a reload
/// of every asset that depends on it.
///
/// The quiet files are flushed after every event and whenever the next one falls due, so no
/// stream of events (a process reading or writing the tree in a loop) can hold a reload back.
/// Events on files no asset depends on, such as the images a `radiant watch` writes into the
/// tree it watches, are dropped as they arrive.
fn debounce(
    events: Receiver<notify::Result<notify::Event>>,
    index: Arc<Mutex<Index>>,
    jobs: Sender<Job>,
) {
    use std::sync::mpsc::RecvTimeoutError;
    let mut pending = Pending::default();
    loop {
        let received = match pending.next_due() {
            Some(due) => events.recv_timeout(due.saturating_duration_since(Instant::now())),
            None => events.recv().map_err(|_| RecvTimeoutError::Disconnected),
        };
        match received {
            Ok(Ok(ev)) if is_edit(&ev.kind) => {
                let now = Instant::now();
                let idx = index.lock().unwrap_or_else(|e| e.into_inner());
                for p in ev.paths {
                    let p = normalize(&p);
                    if idx.by_path.contains_key(&p) {
                        pending.touch(p, now);
                    }
                }
            }
            Ok(_) | Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => return,
        }
        for (path, first) in pending.take_quiet(Instant::now()) {
            let mut idx = index.lock().unwrap_or_else(|e| e.into_inner());
            let keys = idx.by_path.get(&path).cloned().unwrap_or_default();
            for key in keys {
                let Some(path) = idx.path_of.get(&key).cloned() else {
                    continue;
                };
                let job = Job {
                    key,
                    path,
                    seq: idx.next_seq(),
                    since: first,
                    reload: true,
                    roots: idx.roots.clone(),
                };
                if jobs.send(job).is_err() {
                    return;
                }
            }
        }
    }
}

/// Spawns (or respawns) the entities of a model under `root`.
fn spawn_model_parts(
    world: &mut World,
    meshes: &mut Assets<Mesh>,
    root: Entity,
    model: &Model,
    parts: &ModelParts,
    overrides: (Option<Shading>, Option<Handle<Material>>),
) {
    despawn_parts(world, meshes, root);
    // Skinned parts, bound to their joints once every node has its entity.
    type Pending<'m> = (
        Entity,
        Option<usize>,
        &'m crate::model::ModelPrimitive,
        Handle<Mesh>,
    );
    let mut skinned: Vec<Pending<'_>> = Vec::new();
    let mut node_entities: Vec<Entity> = Vec::with_capacity(model.nodes.len());
    for node in &model.nodes {
        let parent = node
            .parent
            .and_then(|p| node_entities.get(p).copied())
            .unwrap_or(root);
        let e = world.spawn((
            node.transform,
            Parent(parent),
            InstancePart { root },
            GltfNode(node.index as u32),
        ));
        if let Some(n) = &node.name {
            let _ = world.insert_one(e, Name(n.clone()));
        }
        if let Some(c) = node.camera {
            let _ = world.insert_one(e, c);
        }
        if let Some(light) = node.light {
            light.insert(world, e);
        }
        if let Some(mesh) = node.mesh {
            for (j, prim) in model.meshes.get(mesh).into_iter().flatten().enumerate() {
                let Some(&mesh_h) = parts.meshes.get(mesh).and_then(|v| v.get(j)) else {
                    continue;
                };
                let (material, shading) = match prim
                    .material
                    .and_then(|m| model.materials.get(m).map(|mm| (m, mm)))
                {
                    Some((m, mm)) => (parts.materials[m], mm.shading),
                    None => (parts.default_material, Shading::Phong),
                };
                let material = overrides.1.unwrap_or(material);
                let shading = Shading::in_frame(Some(&shading), overrides.0);
                // A skinned or morphed part shows a posed copy of its mesh, its own to
                // rewrite.
                let skin = node.skin.filter(|_| prim.influences.is_some());
                let posed = skin.is_some() || prim.targets.is_some();
                let shown = if posed {
                    meshes.insert(prim.mesh.clone())
                } else {
                    mesh_h
                };
                let part = world.spawn((
                    Transform::IDENTITY,
                    Parent(e),
                    InstancePart { root },
                    shown,
                    material,
                    shading,
                ));
                if posed {
                    skinned.push((part, skin, prim, shown));
                }
            }
            let targets = model
                .meshes
                .get(mesh)
                .into_iter()
                .flatten()
                .filter_map(|p| p.targets.as_ref().map(|t| t.len()))
                .max();
            if let Some(n) = targets {
                let mut w = node.weights.clone().unwrap_or_default();
                w.resize(n, 0.0);
                let _ = world.insert_one(e, MorphWeights(w));
            }
        }
        node_entities.push(e);
    }
    let entity_of = |index: usize| {
        model
            .nodes
            .iter()
            .position(|n| n.index == index)
            .map(|i| node_entities[i])
    };
    for (part, skin, prim, posed) in skinned {
        let skin = skin
            .and_then(|s| model.skins.get(s))
            .zip(prim.influences.as_ref())
            .map(|(skin, influences)| Skin {
                influences: influences.clone(),
                joints: skin
                    .joints
                    .iter()
                    // A joint outside the scene (invalid glTF) poses as the identity.
                    .map(|&j| entity_of(j).unwrap_or(Entity::DANGLING))
                    .collect(),
                inverse_bind: Arc::from(skin.inverse_bind.clone()),
            });
        // The part's parent is its node, whose weights drive the targets.
        let node = world.get::<&Parent>(part).map(|p| p.0).ok();
        let morph = prim
            .targets
            .clone()
            .zip(node)
            .map(|(targets, weights)| Morph { targets, weights });
        let _ = world.insert_one(
            part,
            PosedMesh::new(Arc::new(prim.mesh.clone()), morph, skin, posed),
        );
    }
    animation_targets(world, root, model, parts, &node_entities);
}

/// On a model's root: its clips and the entity of each glTF node they drive, with the node's
/// transform in the file; nothing for a model without animations (a reload that removed them
/// removes them). An [`AnimationPlayer`](radiant_scene::AnimationPlayer) the application put
/// there stays, with its clip time.
fn animation_targets(
    world: &mut World,
    root: Entity,
    model: &Model,
    parts: &ModelParts,
    node_entities: &[Entity],
) {
    let Some(clips) = &parts.clips else {
        let _ = world.remove::<(AnimationClips, AnimationTargets)>(root);
        return;
    };
    let slots = model.nodes.iter().map(|n| n.index + 1).max().unwrap_or(0);
    let mut targets = vec![None; slots];
    for (node, &e) in model.nodes.iter().zip(node_entities) {
        targets[node.index] = Some((e, node.transform));
    }
    let _ = world.insert(root, (clips.clone(), AnimationTargets(targets)));
}

/// Despawns the entities spawned for the instance rooted at `root`, and their posed meshes.
fn despawn_parts(world: &mut World, meshes: &mut Assets<Mesh>, root: Entity) {
    let parts: Vec<(Entity, Option<Handle<Mesh>>)> = world
        .query::<(Entity, &InstancePart, Option<&PosedMesh>)>()
        .iter()
        .filter(|(_, p, _)| p.root == root)
        .map(|(e, _, s)| (e, s.map(|s| s.posed)))
        .collect();
    for (e, posed) in parts {
        if let Some(h) = posed {
            meshes.remove(h);
        }
        let _ = world.despawn(e);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: Duration = Duration::from_millis(1);

    #[test]
    fn a_busy_file_does_not_hold_back_a_quiet_one() {
        let t0 = Instant::now();
        let mut pending = Pending::default();
        pending.touch("a.gltf".into(), t0);
        // Another file changes every millisecond, for longer than the quiet window.
        let mut ready = Vec::new();
        for i in 1..=100u32 {
            let now = t0 + i * MS;
            pending.touch("busy.log".into(), now);
            ready.extend(pending.take_quiet(now));
        }
        assert_eq!(ready, vec![(PathBuf::from("a.gltf"), t0)]);
        assert_eq!(pending.next_due(), Some(t0 + 100 * MS + QUIET));
    }

    #[test]
    fn a_file_is_ready_once_quiet_and_reports_its_first_event() {
        let t0 = Instant::now();
        let mut pending = Pending::default();
        assert_eq!(pending.next_due(), None);
        pending.touch("a.gltf".into(), t0);
        pending.touch("a.gltf".into(), t0 + 10 * MS);
        assert_eq!(pending.next_due(), Some(t0 + 10 * MS + QUIET));
        assert!(pending.take_quiet(t0 + 10 * MS + QUIET - MS).is_empty());
        assert_eq!(
            pending.take_quiet(t0 + 10 * MS + QUIET),
            vec![(PathBuf::from("a.gltf"), t0)]
        );
        assert_eq!(pending.next_due(), None);
    }

    #[test]
    fn reads_and_metadata_are_not_edits() {
        use notify::EventKind;
        use notify::event::{
            AccessKind, AccessMode, CreateKind, DataChange, MetadataKind, ModifyKind, RemoveKind,
            RenameMode,
        };
        for kind in [
            EventKind::Access(AccessKind::Open(AccessMode::Read)),
            EventKind::Access(AccessKind::Read),
            EventKind::Access(AccessKind::Close(AccessMode::Read)),
            EventKind::Modify(ModifyKind::Metadata(MetadataKind::AccessTime)),
            EventKind::Modify(ModifyKind::Metadata(MetadataKind::Any)),
        ] {
            assert!(!is_edit(&kind), "{kind:?}");
        }
        for kind in [
            EventKind::Access(AccessKind::Close(AccessMode::Write)),
            EventKind::Create(CreateKind::File),
            EventKind::Remove(RemoveKind::File),
            EventKind::Modify(ModifyKind::Data(DataChange::Any)),
            EventKind::Modify(ModifyKind::Name(RenameMode::To)),
            EventKind::Modify(ModifyKind::Any),
            EventKind::Any,
        ] {
            assert!(is_edit(&kind), "{kind:?}");
        }
    }
}
