//! # radiant-trace
//!
//! radiant's CPU ray tracing, for the entities whose [`Shading`](radiant_scene::Shading) is
//! `RayTraced`, for machines with no GPU, and as the ground truth of every other pass.
//!
//! - **Acceleration** ([`bvh`]): a binned-SAH BVH built in parallel with rayon, stored as a
//!   flat array of 32-byte nodes, with ordered closest-hit and any-hit traversal; meshes are
//!   walked through the same tree collapsed to eight children per node ([`wide`]), whose
//!   slab test runs on AVX2, AVX-512, SSE2 or plain Rust as the CPU allows. Two levels
//!   ([`SceneCache`]): a BLAS per mesh asset, rebuilt only when the mesh changes, and a TLAS
//!   over entity instances, rebuilt only when an instance moves.
//! - **Intersection**: the watertight ray–triangle test of Woop, Benthin and Wald
//!   ([`triangle::intersect_triangle`]), exact spheres ([`AnalyticSphere`]) and hair strands
//!   as round cones in a BVH per strand asset ([`hair`]). Secondary rays
//!   start outside conservative floating-point error bounds ([`ray`]), as in pbrt-v4, so nothing
//!   re-hits the surface it leaves, at any scale.
//! - **Integrators** ([`Whitted`], [`PathTracer`]): Whitted ray tracing with shadow rays,
//!   mirror reflection and Fresnel-split refraction (hair by Kajiya-Kay); a path tracer with
//!   importance-sampled normalised BRDFs (hair by Chiang et al.'s BSDF), next-event estimation with multiple importance sampling for emissive
//!   triangles, delta lights, the ambient light as a uniform environment, and Russian roulette.
//! - **Images** ([`render_whitted`], [`render_path`]): 16×16 tiles in parallel, one random
//!   stream per pixel and sample, so an image depends on its seed alone.
//! - **Kept between frames** ([`TracedLayer`]): each traced pixel remembers the segments of
//!   its rays, so a later frame re-traces only the pixels whose rays meet what changed
//!   ([`SceneCache::changed`]).
//!
//! ## Example
//!
//! ```
//! use glam::Vec3;
//! use radiant_assets::AssetStore;
//! use radiant_scene::{Camera, GlobalTransform, Material, Mesh, PointLight, Shading, Transform, propagate_transforms};
//! use radiant_trace::{SceneCache, TraceSettings, View, Region, render_whitted};
//!
//! let mut world = hecs::World::new();
//! let mut store = AssetStore::new();
//! let ball = store.meshes.insert(Mesh::icosphere(1.0, 3));
//! let mirror = store.materials.insert(Material::mirror(Vec3::splat(0.9)));
//! world.spawn((Transform::IDENTITY, ball, mirror, Shading::RayTraced));
//! world.spawn((PointLight::new(10.0), Transform::from_translation(Vec3::new(2.0, 3.0, 2.0))));
//! propagate_transforms(&mut world);
//!
//! let mut cache = SceneCache::new();
//! let (scene, built) = cache.build(&world, &store, |_| true);
//! assert_eq!(built.blas_builds, 1);
//! let view = View {
//!     camera: Camera::default(),
//!     transform: GlobalTransform(Transform::looking_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y).to_affine()),
//!     width: 32,
//!     height: 32,
//! };
//! let (pixels, rays) = render_whitted(&scene, &view, &TraceSettings::default(), Region::full(32, 32), false);
//! assert_eq!(pixels.len(), 32 * 32);
//! assert!(rays.primary == 1024 && rays.reflection > 0);
//! ```

pub mod batches;
pub mod bvh;
pub mod environment;
pub mod hair;
mod integrator;
mod layer;
pub mod ray;
mod render;
pub mod sampling;
mod scene;
#[cfg(target_arch = "x86_64")]
mod simd;
mod sphere;
pub mod triangle;
pub mod wide;

pub use integrator::{PathTracer, RayCounts, TraceSettings, Whitted, raster_equivalent};
pub use layer::{Boxes, LayerStats, Segment, TracedLayer};
pub use ray::RayCone;
pub use render::{Region, View, path_samples, path_sum, render_path, render_whitted};
pub use scene::{
    BuildStats, Emitter, FibreHit, Geometry, Hit, Instance, Interaction, MAX_CUT_OUTS,
    MERGE_MAX_TRIANGLES, MapSlot, MeshGeometry, SceneCache, TraceScene, TracedTexture, UvAxes,
};
pub use sphere::{AnalyticSphere, intersect_sphere};

/// The number of threads the tracer's parallel loops use (rayon's global pool).
pub fn rayon_threads() -> usize {
    rayon::current_num_threads()
}
