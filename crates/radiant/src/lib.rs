//! # radiant
//!
//! An ECS scene engine that renders with the classic techniques of realistic rendering,
//! chosen per entity. This is the facade: it re-exports the pieces by name and adds what ties
//! them together.
//!
//! An application owns a [`hecs::World`] and spawns radiant's components into it: a
//! [`Camera`], lights ([`PointLight`], [`SpotLight`], [`DirectionalLight`], [`AmbientLight`]),
//! and entities with a [`Handle<Mesh>`](Handle), a [`Handle<Material>`](Handle) and a
//! [`Shading`] choice. Meshes and materials live in an [`AssetStore`].
//!
//! ## The frame, in order
//!
//! 1. The application updates its world.
//! 2. [`propagate_transforms`] turns [`Transform`] + [`Parent`] into [`GlobalTransform`].
//! 3. If entities are shaded [`Shading::Radiosity`], [`Renderer::bake`] brings their
//!    radiosity solution up to date (solved when what lights them changed, reused otherwise)
//!    and bakes it into their [`RadiosityMesh`]es.
//! 4. [`Renderer::render`] draws it from a camera entity into a [`RenderTarget`]: each
//!    entity with the GPU pass its [`Shading`] asks for; then, only if a ray-traced entity is
//!    visible, the CPU tracer traces the pixels those entities cover (while the GPU draws)
//!    and blends those whose nearest hit is ray-traced over the target on the GPU. Nothing is
//!    read back and the CPU does not wait. It reports a [`FrameReport`]: the raster passes'
//!    [`FrameStats`] (with the GPU times of an earlier frame) and the rays cast.
//! 5. [`RenderTarget::read`] returns linear radiance; [`output::save`] writes PNG or EXR, or
//!    [`Renderer::present`] shows it on a window's surface.
//!
//! ## Example
//!
//! ```
//! use radiant::{AssetStore, Scene, SceneSummary, propagate_transforms, SHOWCASE};
//!
//! let scene = Scene::parse(SHOWCASE, "showcase.toml").unwrap();
//! let mut world = hecs::World::new();
//! let mut store = AssetStore::new();
//! let spawned = store.spawn_scene(&scene, &mut world);
//! propagate_transforms(&mut world);
//!
//! let summary = SceneSummary::of(&world, &store, &spawned.materials);
//! assert_eq!(summary.entities.len(), 7);
//! assert_eq!(summary.lights.len(), 4);
//! ```

mod summary;

pub use summary::{EntitySummary, HairSummary, LightSummary, SceneSummary};

pub use radiant_assets::{
    AssetError, AssetEvent, AssetEventKind, AssetRoots, AssetServer, AssetStore, Assets, Handle,
    MeasuredFileError, Model, ModelInstance, PathError, SceneAsset, SceneInstance, Texture,
    WatchError, load_measured,
};
pub use radiant_radiosity::{
    Convergence, Outcome as RadiosityOutcome, Progress as RadiosityProgress, Radiosity,
    RadiosityReport, RadiositySettings, WhileMoving,
};
pub use radiant_raster::{
    AdapterSummary, Exposure, FrameStats, GpuContext, GpuError, Invalid, PassStats, PassTimes,
    Problem, RenderError, RenderSettings, RenderTarget, ShadowSettings, ShadowStats, SkipReason,
    Substitution, Timing, ToneMap, Uploads, list_adapters, output,
};
pub use radiant_trace::sampling::Sampling;
pub use radiant_trace::{AnalyticSphere, BuildStats, RayCounts, TraceSettings};

pub mod farm;
mod renderer;
mod report;
mod settings;
pub use radiant_scene::{
    Aabb, AmbientLight, BoundingSphere, Brdf, Camera, Diagnostic, DirectionalLight, Empirical,
    Environment, Falloff, Fibre, FurSettings, GlobalTransform, Hair, HairError, HierarchyReport,
    LightKind, LightSet, Material, MaterialError, MeasuredBrdf, MeasuredError, Mesh, MeshError,
    MeshReport, MetallicRoughness, Name, NoShadows, NormalWeighting, Normalization,
    NotShadowCaster, NotShadowReceiver, Parent, PointLight, Projection, RadiosityMesh, Scene,
    SceneError, Shading, ShadingModel, Shape, SpawnedScene, SpotLight, Strands, Transform, Visible,
    WorldLight, collect_lights, compute_vertex_normals, grow_fur, propagate_transforms,
};
pub use radiant_scene::{animation, environment, pose};
pub use radiant_shading::{Lobe, Surface, shade};
pub use renderer::Renderer;
pub use report::{FrameReport, TraceReport, Tracer};
pub use settings::{Backend, FrameSettings, Integrator};

mod framing;
mod loader;
pub use framing::{
    CameraChoice, camera_labels, camera_or_framed, cameras, choose_camera, frame_bounds,
};
pub use loader::{
    DefaultLights, DefaultRig, LOAD_TIMEOUT, LoadError, LoadOptions, LoadedWorld, RELOAD_TIMEOUT,
    Reload, SceneLights, load_world, relight,
};

/// The crates behind the facade, for everything it does not re-export.
pub mod crates {
    pub use radiant_assets as assets;
    pub use radiant_radiosity as radiosity;
    pub use radiant_raster as raster;
    pub use radiant_scene as scene;
    pub use radiant_shading as shading;
    pub use radiant_trace as trace;
}

pub use glam;
pub use hecs;
pub use image;

/// The showcase scene file, `assets/scenes/showcase.toml`, embedded: the scene the CLI uses
/// when given none.
pub const SHOWCASE: &str = include_str!("../../../assets/scenes/showcase.toml");

#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct ReadmeDoctests;

#[cfg(doctest)]
#[doc = include_str!("../../../docs/guide/materials.md")]
struct MaterialsGuideDoctests;
