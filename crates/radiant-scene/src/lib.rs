//! # radiant-scene
//!
//! The data side of radiant: the components an application spawns into its own
//! [`hecs::World`], the meshes they reference, and scene files. Nothing here touches a GPU.
//!
//! radiant is a library, not a framework: the application owns the world, and radiant's
//! systems are plain functions over it. This crate's one system is [`propagate_transforms`].
//!
//! ## Main types
//!
//! | concept | types |
//! |---|---|
//! | placement | [`Transform`], [`Parent`], [`GlobalTransform`], [`propagate_transforms`] |
//! | viewing | [`Camera`], [`Projection`] |
//! | light sources | [`PointLight`], [`SpotLight`], [`DirectionalLight`], [`AmbientLight`], [`Falloff`]; [`collect_lights`] resolves them to [`WorldLight`]s |
//! | surfaces | [`Material`], [`Normalization`], [`Shading`]; textures a material names: [`Texture`], [`MaterialMaps`], [`TextureSlot`]; measured BRDF tables: [`MeasuredBrdf`] |
//! | geometry | [`Mesh`], [`Shape`], [`Aabb`], [`BoundingSphere`], [`compute_vertex_normals`] |
//! | hair | [`Hair`] (strands and their [`Fibre`]), [`Strands`], [`grow_fur`] |
//! | assets | [`Handle`], [`Assets`], [`RenderAssets`] (what renderers read: meshes, materials, textures, measured tables, strands) |
//! | files | [`Scene`] (TOML scene files), [`SceneError`] |
//! | labels | [`Name`], [`Visible`] |
//! | a frame | [`DrawList`]: one walk of the world, read by every pass; [`AnalyticSphere`] |
//!
//! ## Example
//!
//! ```
//! use glam::Vec3;
//! use radiant_scene::*;
//!
//! let mut world = hecs::World::new();
//! let mut meshes = Assets::new();
//! let mut materials = Assets::new();
//!
//! let sphere = meshes.insert(Mesh::icosphere(1.0, 3));
//! let red = materials.insert(Material::phong(Vec3::new(0.8, 0.1, 0.1), Vec3::splat(0.5), 64.0));
//! world.spawn((Transform::from_translation(Vec3::Y), sphere, red, Shading::Phong));
//! world.spawn((PointLight::new(50.0), Transform::from_translation(Vec3::new(2.0, 4.0, 2.0))));
//! world.spawn((Camera::default(), Transform::looking_at(Vec3::new(0.0, 2.0, 6.0), Vec3::ZERO, Vec3::Y)));
//!
//! propagate_transforms(&mut world);
//! let lights = collect_lights(&world);
//! assert_eq!(lights.lights.len(), 1);
//! ```
//!
//! ## Conventions
//!
//! Right-handed, +Y up, cameras look down −Z (as in glTF); metres; linear RGB radiance in f32.
//! Angles are radians in components and degrees in scene files.

pub mod animation;
pub mod asset;
pub mod camera;
pub mod draw_list;
pub mod environment;
pub mod hair;
pub mod light;
pub mod material;
pub mod measured;
pub mod mesh;
pub mod pose;
mod region;
pub mod scene_file;
pub mod shading;
pub mod tags;
pub mod texture;
pub mod transform;

pub use animation::{
    AnimationClip, AnimationClips, AnimationPlayer, AnimationTargets, MorphWeights, animate,
};
pub use asset::{Assets, Handle, RenderAssets};
pub use camera::{Camera, Projection};
pub use draw_list::{AnalyticSphere, DrawList, Drawn, DrawnHair, DrawnPose, GatherOptions, Shown};
pub use environment::Environment;
pub use hair::{
    Fibre, FurSettings, Hair, HairError, MAX_STRAND_SEGMENTS, MAX_STRANDS, StrandSegment, Strands,
    grow_fur,
};
pub use light::{
    AmbientLight, DirectionalLight, Falloff, LightSet, PointLight, SpotLight, WorldLight,
    collect_lights, direction_from_angles,
};
pub use material::{
    AlphaMode, Brdf, Empirical, Lobe, Material, MaterialError, MetallicRoughness, Normalization,
};
pub use measured::{MeasuredBrdf, MeasuredError};
pub use mesh::{
    Aabb, BoundingSphere, Mesh, MeshError, MeshReport, NormalWeighting, Shape, Topology,
    compute_vertex_normals,
};
pub use region::Region;
pub use scene_file::{
    Applied, Diagnostic, LightKind, ModelSource, Scene, SceneCamera, SceneEntity, SceneEnvironment,
    SceneError, SceneGeometry, SceneHair, SceneLight, SceneMapping, SpawnedScene,
};
pub use shading::{RadiosityMesh, Shading, ShadingModel, UnknownShading};
pub use tags::{GltfNode, Name, NoShadows, NotShadowCaster, NotShadowReceiver, Visible};
pub use texture::{
    ColorSpace, Filter, Footprint, MAX_ANISOTROPY, MaterialMaps, MipLevel, Sampler, Texture,
    TextureSlot, UvTransform, Wrap, linear_to_srgb, srgb_to_linear,
};
pub use transform::{GlobalTransform, HierarchyReport, Parent, Transform, propagate_transforms};

pub use glam;
pub use hecs;
