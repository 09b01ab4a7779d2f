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
use crate::hair::{HairGeometry, axis_at};
use crate::ray::{ErrPoint, Ray, RayCone, gamma};
use crate::sphere::{intersect_sphere, sphere_point};
use crate::triangle::{RayPrep, TriangleBlas, hit_point};

mod cache;
mod footprint;
mod instance;
mod interaction;
mod merged;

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
    /// Point, spot and directional lights, and the ambient radiance.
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
        let mut best: Option<Hit> = None;
        let mut t_max = ray.t_max;
        if let Some((s, h)) = self.merged.blas.intersect(&prep, t_max) {
            let (k, prim) = self.merged.owner_of(s);
            t_max = h.t;
            best = Some(Hit {
                t: h.t,
                instance: self.merged_base + k,
                prim,
                b: h.b,
            });
        }
        self.tlas
            .traverse(ray.o, prep.inv_d, &mut t_max, |first, count, t_max| {
                for slot in first..first + count {
                    let inst = &self.instances[slot];
                    let (o, d) = inst.local(ray);
                    match &inst.geometry {
                        Geometry::Mesh(g) => {
                            let found = if inst.material.alpha_mode == AlphaMode::Opaque {
                                g.blas.intersect(&inst.local_prep(&prep, o, d), *t_max)
                            } else {
                                nearest_uncut(inst, g, o, d, *t_max)
                            };
                            if let Some((s, h)) = found {
                                *t_max = h.t;
                                best = Some(Hit {
                                    t: h.t,
                                    instance: slot as u32,
                                    prim: g.blas.prim[s],
                                    b: h.b,
                                });
                            }
                        }
                        Geometry::Sphere { radius } => {
                            if let Some(t) = intersect_sphere(o, d, *radius, *t_max) {
                                *t_max = t;
                                best = Some(Hit {
                                    t,
                                    instance: slot as u32,
                                    prim: 0,
                                    b: [1.0, 0.0, 0.0],
                                });
                            }
                        }
                        Geometry::Hair { strands, .. } => {
                            if let Some((seg, h)) = strands.intersect(o, d, *t_max) {
                                *t_max = h.t;
                                best = Some(Hit {
                                    t: h.t,
                                    instance: slot as u32,
                                    prim: seg,
                                    b: [1.0 - h.v, h.v, 0.0],
                                });
                            }
                        }
                    }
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
        let mut hit = false;
        let mut t_max = ray.t_max;
        self.tlas
            .traverse(ray.o, prep.inv_d, &mut t_max, |first, count, t_max| {
                for slot in first..first + count {
                    let inst = &self.instances[slot];
                    if !inst.casts_shadows {
                        continue;
                    }
                    let (o, d) = inst.local(ray);
                    let blocked = match &inst.geometry {
                        Geometry::Mesh(g) if inst.material.alpha_mode != AlphaMode::Opaque => {
                            nearest_uncut(inst, g, o, d, *t_max).is_some()
                        }
                        Geometry::Mesh(g) => g.blas.occluded(&inst.local_prep(&prep, o, d), *t_max),
                        Geometry::Sphere { radius } => {
                            intersect_sphere(o, d, *radius, *t_max).is_some()
                        }
                        Geometry::Hair { strands, .. } => strands.occluded(o, d, *t_max),
                    };
                    if blocked {
                        hit = true;
                        return true;
                    }
                }
                false
            });
        hit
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
        self.tlas
            .traverse(ray.o, prep.inv_d, &mut t_max, |first, count, t_max| {
                for slot in first..first + count {
                    let inst = &self.instances[slot];
                    if !inst.casts_shadows {
                        continue;
                    }
                    let (o, d) = inst.local(ray);
                    through *= match &inst.geometry {
                        Geometry::Mesh(g) if inst.material.alpha_mode == AlphaMode::Blend => {
                            blended_transmittance(inst, g, o, d, *t_max)
                        }
                        Geometry::Mesh(g) if inst.material.alpha_mode != AlphaMode::Opaque => {
                            nearest_uncut(inst, g, o, d, *t_max).map_or(1.0, |_| 0.0)
                        }
                        Geometry::Mesh(g) => {
                            if g.blas.occluded(&inst.local_prep(&prep, o, d), *t_max) {
                                0.0
                            } else {
                                1.0
                            }
                        }
                        Geometry::Sphere { radius }
                            if inst.material.alpha_mode == AlphaMode::Blend =>
                        {
                            // Each of the (at most two) crossings.
                            let a = inst.coverage_at(0, [1.0, 0.0, 0.0]);
                            let mut start = 0.0f32;
                            let mut through = 1.0;
                            for _ in 0..2 {
                                let Some(t) =
                                    intersect_sphere(o + d * start, d, *radius, *t_max - start)
                                else {
                                    break;
                                };
                                through *= 1.0 - a;
                                start += t * (1.0 + 1e-5) + 1e-7;
                            }
                            through
                        }
                        Geometry::Sphere { radius } => {
                            if intersect_sphere(o, d, *radius, *t_max).is_some() {
                                0.0
                            } else {
                                1.0
                            }
                        }
                        Geometry::Hair { strands, .. } => {
                            if strands.occluded(o, d, *t_max) {
                                0.0
                            } else {
                                1.0
                            }
                        }
                    };
                    if through <= 0.0 {
                        return true;
                    }
                }
                false
            });
        through.max(0.0)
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
