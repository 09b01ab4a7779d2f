//! # radiant-raster
//!
//! radiant's GPU raster passes, on wgpu: unlit, flat, Gouraud, Phong and Blinn-Phong, chosen
//! per entity by its [`Shading`](radiant_scene::Shading) component.
//!
//! - [`Renderer`] draws a world into a [`RenderTarget`] (linear HDR, `Rgba16Float`) and reports
//!   [`FrameStats`]: passes run and skipped (and why), draws, instances, triangles and bytes
//!   uploaded; GPU time per pass arrives a frame later ([`PassTimes`]).
//! - [`Renderer::composite`] blends CPU-made pixels (the ray tracer's) over a target on the
//!   GPU, with coverage in alpha, without reading the target back.
//! - [`RenderTarget::read`] returns the image as linear f32; [`output::save`] writes PNG
//!   (tone-mapped, sRGB) or EXR (linear radiance, untouched); [`Renderer::present`] puts it on
//!   a window's surface.
//! - A host with its own device builds a [`GpuContext`] from it and hands it to
//!   [`Renderer::new`]; tools and tests use [`Renderer::headless`].
//!
//! ## What a frame does
//!
//! 1. **Extract** (`extract.rs`): the frame's [`DrawList`](radiant_scene::DrawList) (one walk
//!    of the world, gathered by [`Renderer::render`] or given to
//!    [`Renderer::render_gathered`] by a caller that reads it too) becomes plain frame data:
//!    views (the camera's, found once), packed lights and materials, and one draw item per
//!    visible entity with a `Handle<Mesh>`. Hidden entities are counted.
//! 2. **Prepare** (`prepare.rs`, `maps.rs`): meshes and textures (with their mip chains) are
//!    uploaded once per asset generation; views, lights and materials are written only in the
//!    256-byte blocks that changed. The bytes are `#[repr(C)]` structs (`layout.rs`) checked
//!    against the WGSL with naga.
//! 3. **Shadows** (`shadow/`: plan, cache, gpu): the lights that reach a visible receiver get shadow maps
//!    (up to four, the brightest first: a directional light's cascades, a spot light's map, a
//!    point light's cube), each map one more view of the frame, a tile of one depth atlas.
//!    A tile whose view and casters have not changed since it was drawn is reused, not drawn
//!    again; see `ShadowSettings`, `ShadowStats` and [`Renderer::shadow_maps`].
//! 4. **Queue** (`queue.rs`), per view: draw items are culled on their bounding spheres and
//!    grouped by pipeline key (model, BRDF family and lobe, winding), mesh and texture maps;
//!    each group is one instanced draw. Then the instances every view queued are written, again only where they changed.
//! 5. **Encode** (`encode.rs`): one depth-only pass draws every shadow map's casters into its
//!    tile; then, per view, one render pass per model present, in a fixed
//!    order, sharing depth. A model with no entity in view is not encoded.
//!    Entities' [`Hair`](radiant_scene::Hair) is drawn by a pass of its own (`hair.rs`) after
//!    the opaque passes and before the blended ones: camera-facing ribbons made in the vertex
//!    stage from each strand asset's segments (uploaded once per generation), lit by
//!    Kajiya-Kay, casting into the shadow maps and receiving them ([`HairStats`]). The whole frame is
//!    one submission and the CPU does not wait: timestamps are resolved into one of a few
//!    readback slots and read by a later frame (`timer.rs`), or by [`Renderer::finish`].
//!
//! All passes share radiant-shading's WGSL; each model's own shader is beside its module in
//! `passes/`. Bind group 0 holds the view, lights, materials, the shading tables and the
//! shadow maps (uniform, atlas, comparison sampler); group 1
//! a draw's base-colour and metallic-roughness maps; group 2 the flat pass's mesh storage.
//!
//! ## Example
//!
//! ```no_run
//! use radiant_assets::AssetStore;
//! use radiant_raster::{Renderer, RenderSettings};
//! use radiant_scene::{Camera, Mesh, Material, PointLight, Shading, Transform, propagate_transforms};
//! use glam::Vec3;
//!
//! let mut renderer = Renderer::headless()?;
//! let mut world = hecs::World::new();
//! let mut store = AssetStore::new();
//! let ball = store.meshes.insert(Mesh::icosphere(1.0, 4));
//! let red = store.materials.insert(Material::phong(Vec3::new(0.8, 0.1, 0.1), Vec3::splat(0.4), 50.0));
//! world.spawn((Transform::IDENTITY, ball, red, Shading::Phong));
//! world.spawn((PointLight::new(30.0), Transform::from_translation(Vec3::new(2.0, 3.0, 4.0))));
//! let camera = world.spawn((Camera::default(), Transform::looking_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y)));
//! propagate_transforms(&mut world);
//!
//! let target = renderer.create_target(640, 480)?;
//! let stats = renderer.render(&world, &store, camera, &target, &RenderSettings::default())?;
//! println!("{stats}");
//! let image = target.read(renderer.context())?;
//! radiant_raster::output::save(&image, "ball.png".as_ref(), Default::default())?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod context;
mod cull;
mod encode;
mod environment;
mod error;
mod extract;
mod fullscreen;
mod hair;
mod layout;
mod maps;
pub mod output;
mod overlay;
mod passes;
mod prepare;
mod queue;
mod renderer;
mod shadow;
mod skin;
mod stats;
mod sync;
mod target;
mod timer;
mod tonemap;

pub use context::{AdapterSummary, GpuContext, GpuError, list_adapters};
pub use error::RenderError;
pub use hair::HairStats;
pub use output::{Exposure, ToneMap};
pub use overlay::OverlayStats;
pub use passes::{DEPTH_FORMAT, HDR_FORMAT};
pub use renderer::{FlatStage, RAY_TRACED_STAND_IN_REASON, RenderSettings, Renderer};
pub use shadow::{
    CASCADE_BLEND, MAX_CASCADES, MAX_SHADOWED_LIGHTS, ShadowMapInfo, ShadowSettings, ShadowStats,
    WIDEST_SPOT_MAP,
};
pub use stats::{
    FrameStats, Invalid, PassStats, PassTimes, Problem, SkipReason, Substitution, Timing, Uploads,
};
pub use target::RenderTarget;
/// Helpers for GPU tests: a renderer or a skip, image comparisons against references. Behind
/// the `testing` feature, which only test builds enable.
#[cfg(feature = "testing")]
pub mod testing;

/// The wgpu this crate is built on, for hosts that embed it.
pub use wgpu;
