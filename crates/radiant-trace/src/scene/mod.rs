//! The traced scene: a bottom-level hierarchy per mesh, a top-level one over entity instances,
//! and what shading needs at a hit.
//!
//! [`SceneCache`] keeps the scene between frames. It rebuilds a mesh's BLAS only when the
//! mesh's generation changes, an instance (its inverse transforms, bounds and material) only
//! when its inputs change, the TLAS only when an instance moved, appeared or disappeared, the
//! emitters only when an emissive instance changed, and nothing when nothing changed;
//! [`BuildStats`] says what it did.
//!
//! Small opaque meshes (at most [`MERGE_MAX_TRIANGLES`] triangles: walls, boxes, a lamp's
//! quad) are not walked as instances: their triangles are merged, in world space, into one
//! hierarchy beside the TLAS, so that a ray tests them in one walk instead of one instance at
//! a time. A hit still names its instance and its triangle in that instance's mesh.

use std::borrow::Cow;
use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::{Affine3A, Mat3, Vec2, Vec3, Vec4};
use hecs::{Entity, World};
use radiant_scene::{
    Aabb, AlphaMode, DrawList, Fibre, Footprint, GatherOptions, Handle, LightSet, Lobe, Material,
    MeasuredBrdf, Mesh, RenderAssets, Shading, Strands, Texture, UvTransform,
};

use radiant_shading::{ResolvedMaterial, ShadingFrame};

use crate::bvh::{Bvh, PrimBounds};
use crate::environment::TracedEnvironment;
use crate::hair::{HairGeometry, axis_at};
use crate::ray::{ErrPoint, Ray, RayCone, gamma};
use crate::sphere::{intersect_sphere, sphere_point};
use crate::triangle::{RayPrep, TriangleBlas, hit_point};

mod cache;
mod footprint;
mod instance;
mod interaction;
mod merged;
mod query;

pub use cache::*;
pub use footprint::*;
pub use instance::*;
pub use interaction::*;
pub use merged::*;

/// An emissive triangle, in world space: an area light.
#[derive(Clone, Copy, Debug)]
pub struct Emitter {
    /// Corners.
    pub p: [Vec3; 3],
    /// Unit normal of the emitting (front) side.
    pub n: Vec3,
    /// Area, m².
    pub area: f32,
    /// Emitted radiance (the material's factor; see [`TraceScene::emitter_radiance`]).
    pub radiance: Vec3,
    /// The instance it belongs to, in [`TraceScene::instances`].
    pub instance: u32,
    /// The corners' texture coordinates, where the mesh has them.
    pub uv: Option<[Vec2; 3]>,
    /// The corners' coordinates in the second UV set, where the mesh has it.
    pub uv1: Option<[Vec2; 3]>,
}

/// A scene ready for ray casting.
#[derive(Debug, Default)]
pub struct TraceScene {
    /// Instances: first those of the TLAS, in its leaf order, then the merged ones (see
    /// [`MERGE_MAX_TRIANGLES`]).
    pub instances: Vec<Instance>,
    tlas: Arc<Bvh>,
    /// The small opaque meshes' triangles in one hierarchy.
    merged: Arc<MergedMeshes>,
    /// The index in `instances` of the first merged instance.
    merged_base: u32,
    /// The scene's lights, the ambient lights' radiance among them (the environment image
    /// is [`environment`](Self::environment), not part of it).
    pub lights: LightSet,
    /// Emissive triangles (shared with the cache, which keeps them while nothing emissive
    /// changes).
    pub emitters: Arc<Vec<Emitter>>,
    /// Cumulative emitted power of `emitters`, for sampling them in proportion to power.
    pub emitter_cdf: Arc<Vec<f32>>,
    /// The emitter of each emissive `(instance, triangle)` (for MIS when a ray hits one).
    pub emitter_of: Arc<HashMap<(u32, u32), u32>>,
    /// Whether any instance is blended (shadow rays then add up their transmittance).
    pub has_blended: bool,
    /// The environment image around the scene, if the lights have one.
    pub environment: Option<Arc<TracedEnvironment>>,
}

/// A ray's nearest hit.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// Ray parameter.
    pub t: f32,
    /// Index into [`TraceScene::instances`].
    pub instance: u32,
    /// The triangle's index in its mesh (0 for a sphere).
    pub prim: u32,
    /// Barycentric weights of the triangle's vertices.
    pub b: [f32; 3],
}

impl TraceScene {
    /// The number of instances.
    pub fn len(&self) -> usize {
        self.instances.len()
    }

    /// Whether the scene has no instance.
    pub fn is_empty(&self) -> bool {
        self.instances.is_empty()
    }

    /// The ambient radiance with the environment image's mean added: the constant
    /// environment of the shading that has no BRDF to filter the image with (unlit shading,
    /// Kajiya-Kay hair), as the raster passes answer it.
    pub fn constant_ambient(&self) -> Vec3 {
        self.lights.ambient + self.environment.as_ref().map_or(Vec3::ZERO, |e| e.mean)
    }

    /// The probability of choosing emitter `i` when sampling by power.
    pub fn emitter_probability(&self, i: usize) -> f32 {
        let total = *self.emitter_cdf.last().unwrap_or(&1.0);
        let prev = if i == 0 { 0.0 } else { self.emitter_cdf[i - 1] };
        (self.emitter_cdf[i] - prev) / total
    }

    /// Picks an emitter in proportion to its power, given `u ∈ [0, 1)`: its index, and `u`
    /// rescaled to `[0, 1)` across the chosen emitter's share of `[0, 1)`. The rescaled number
    /// is uniform, whichever emitter was chosen, and is meant to be used again (for a point on
    /// the emitter), so that stratified numbers stay stratified over all the emitters taken
    /// together, as over one quad's two triangles. It keeps fewer bits than `u`: about
    /// log₂ of the number of emitters fewer, for emitters of equal power.
    pub fn sample_emitter(&self, u: f32) -> Option<(usize, f32)> {
        let total = *self.emitter_cdf.last()?;
        let x = u * total;
        let i = self
            .emitter_cdf
            .partition_point(|&c| c <= x)
            .min(self.emitters.len() - 1);
        let low = if i == 0 { 0.0 } else { self.emitter_cdf[i - 1] };
        let share = self.emitter_cdf[i] - low;
        let rest = if share > 0.0 {
            ((x - low) / share).clamp(0.0, 1.0 - f32::EPSILON / 2.0)
        } else {
            0.0
        };
        Some((i, rest))
    }

    /// The nearest hit of `ray`.
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let prep = RayPrep::new(ray);
        let mut t_max = ray.t_max;
        let mut best = self.merged.nearest(&prep, t_max).map(|(k, hit)| Hit {
            instance: self.merged_base + k,
            ..hit
        });
        if let Some(h) = &best {
            t_max = h.t;
        }
        self.walk(ray, &prep, &mut t_max, false, |slot, inst, o, d, t_max| {
            if let Some(hit) = inst.nearest(&prep, o, d, *t_max) {
                *t_max = hit.t;
                best = Some(Hit {
                    instance: slot,
                    ..hit
                });
            }
            false
        });
        best
    }

    /// Whether anything that casts shadows blocks `ray` on `(0, t_max)` (instances with
    /// [`Instance::casts_shadows`] false let every ray through).
    pub fn occluded(&self, ray: &Ray) -> bool {
        let prep = RayPrep::new(ray);
        if self.merged.blas.occluded(&prep, ray.t_max) {
            return true;
        }
        let mut blocked = false;
        let mut t_max = ray.t_max;
        self.walk(ray, &prep, &mut t_max, true, |_, inst, o, d, t_max| {
            blocked = inst.blocks(&prep, o, d, *t_max);
            blocked
        });
        blocked
    }

    /// How much of the light along `ray` on `(0, t_max)` gets through: 0 if an opaque (or
    /// uncut) surface blocks it, else the product of `1 − coverage` over every blended surface
    /// it crosses (up to [`MAX_CUT_OUTS`] on each instance). Instances that cast no shadows let
    /// it through. [`occluded`](Self::occluded)
    /// answers alone where the scene has no blended surface.
    pub fn transmittance(&self, ray: &Ray) -> f32 {
        if !self.has_blended {
            return if self.occluded(ray) { 0.0 } else { 1.0 };
        }
        let prep = RayPrep::new(ray);
        if self.merged.blas.occluded(&prep, ray.t_max) {
            return 0.0;
        }
        let mut through = 1.0f32;
        let mut t_max = ray.t_max;
        self.walk(ray, &prep, &mut t_max, true, |_, inst, o, d, t_max| {
            through *= inst.transmittance(&prep, o, d, *t_max);
            through <= 0.0
        });
        through.max(0.0)
    }

    /// The one walk of the TLAS that every query makes: `visit(slot, instance, o, d, t_max)`
    /// for each instance whose box `ray` meets, nearest box first, with the ray's origin and
    /// direction in the instance's space; `casters` leaves out the instances that cast no
    /// shadows. `visit` may shrink `t_max` (nearest hit) and returns `true` to stop (any hit).
    #[inline]
    fn walk(
        &self,
        ray: &Ray,
        prep: &RayPrep,
        t_max: &mut f32,
        casters: bool,
        mut visit: impl FnMut(u32, &Instance, Vec3, Vec3, &mut f32) -> bool,
    ) {
        self.tlas
            .traverse(ray.o, prep.inv_d, t_max, |first, count, t_max| {
                for slot in first..first + count {
                    let inst = &self.instances[slot];
                    if casters && !inst.casts_shadows {
                        continue;
                    }
                    let (o, d) = inst.local(ray);
                    if visit(slot as u32, inst, o, d, t_max) {
                        return true;
                    }
                }
                false
            });
    }

    /// The instance at `index`.
    pub fn instance(&self, index: u32) -> &Instance {
        &self.instances[index as usize]
    }

    /// The radiance an emitter sends from barycentric point `b`: its material's emission times
    /// the emissive texture there, as a ray that hits the point sees it.
    pub fn emitter_radiance(&self, emitter: &Emitter, b: [f32; 3]) -> Vec3 {
        let at = |uv: Option<[Vec2; 3]>| uv.map(|uv| uv[0] * b[0] + uv[1] * b[1] + uv[2] * b[2]);
        match self.instances.get(emitter.instance as usize) {
            Some(inst) if inst.emissive.is_some() => {
                inst.emission_at([at(emitter.uv), at(emitter.uv1)], NO_FOOTPRINT)
            }
            _ => emitter.radiance,
        }
    }
}
