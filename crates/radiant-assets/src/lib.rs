//! # radiant-assets
//!
//! Where radiant's assets live: typed, generational [`Handle`]s into per-type [`Assets`]
//! stores, gathered in one [`AssetStore`].
//!
//! Components hold handles (an entity's mesh is a `Handle<Mesh>`, its material a
//! `Handle<Material>`), so [`Handle`] and [`Assets`] are defined in `radiant-scene`, below the
//! components, and re-exported here; this crate is their public home. Renderers remember the
//! [generation](Assets::generation) of every asset they uploaded and upload again only what
//! changed.
//!
//! Loading from files and hot reload build on this store: a handle can be
//! [reserved](Assets::reserve) before its data exists and filled when a load finishes, without
//! the handle changing.
//!
//! - [`Model`] imports a glTF 2.0 file (meshes, materials, textures, cameras, lights, the node
//!   hierarchy); [`gltf`](mod@gltf) reads its geometry alone.
//! - [`load_measured`] reads a measured BRDF table (MERL's binary layout).
//! - [`AssetServer`] loads models, scene files, textures and measured tables on worker threads, watches them,
//!   reloads what changed and applies it to worlds at [`AssetServer::update`].
//! - [`AssetRoots`] decides which files an asset may read: every URI and path is resolved
//!   inside approved folders, and one that leaves them is refused (see [`paths`]).
//!
//! # Example
//!
//! ```
//! use radiant_assets::AssetStore;
//! use radiant_scene::{Mesh, Scene};
//!
//! let scene = Scene::parse(
//!     "[[entities]]\nmesh = { shape = \"cube\", size = 2 }\n",
//!     "inline.toml",
//! ).unwrap();
//! let mut world = hecs::World::new();
//! let mut store = AssetStore::new();
//! let spawned = store.spawn_scene(&scene, &mut world);
//! let mesh = *world.get::<&radiant_assets::Handle<Mesh>>(spawned.entities[0]).unwrap();
//! assert_eq!(store.meshes.get(mesh).unwrap().triangle_count(), 12);
//! ```

mod animation;
mod error;
pub mod gltf;
pub mod measured;
pub mod model;
pub mod paths;
mod pose;
mod server;
pub mod texture;

pub use error::{AssetError, WatchError};
pub use measured::{MeasuredFileError, load_measured};
pub use model::Model;
pub use paths::{AssetRoots, PathError};
pub use pose::ModelSkin;
pub use server::{
    AssetEvent, AssetEventKind, AssetServer, InstancePart, ModelInstance, QUIET, SceneAsset,
    SceneInstance,
};
pub use texture::{
    ColorSpace, Filter, Sampler, Texture, TextureError, Wrap, decode_texture, load_texture,
};

pub use radiant_scene::asset::{Assets, Handle};

use hecs::World;
use radiant_scene::{Material, MeasuredBrdf, Mesh, Scene, SpawnedScene, Strands};

/// Every asset store an application needs, in one value to pass to renderers.
#[derive(Debug, Default)]
pub struct AssetStore {
    /// Triangle meshes.
    pub meshes: Assets<Mesh>,
    /// Materials.
    pub materials: Assets<Material>,
    /// Decoded textures.
    pub textures: Assets<Texture>,
    /// Measured BRDF tables.
    pub measured: Assets<MeasuredBrdf>,
    /// Hair strands.
    pub strands: Assets<Strands>,
    /// Imported glTF models.
    pub models: Assets<Model>,
    /// Parsed scene files.
    pub scenes: Assets<SceneAsset>,
}

impl radiant_scene::RenderAssets for AssetStore {
    fn meshes(&self) -> &Assets<Mesh> {
        &self.meshes
    }

    fn materials(&self) -> &Assets<Material> {
        &self.materials
    }

    fn textures(&self) -> &Assets<Texture> {
        &self.textures
    }

    fn measured(&self) -> &Assets<MeasuredBrdf> {
        &self.measured
    }

    fn strands(&self) -> &Assets<Strands> {
        &self.strands
    }
}

impl AssetStore {
    /// Empty stores.
    pub fn new() -> Self {
        Self::default()
    }

    /// Spawns a parsed scene file into `world`, adding its meshes, materials and strands here
    /// (each entity's `hair` grown on its shape). See [`Scene::spawn`].
    pub fn spawn_scene(&mut self, scene: &Scene, world: &mut World) -> SpawnedScene {
        let mut mapping = radiant_scene::SceneMapping::default();
        mapping.apply(scene, world, &mut self.meshes, &mut self.materials, None);
        mapping.apply_hair(scene, world, &mut self.strands);
        mapping.spawned()
    }
}
