//! What each kind of geometry answers for a ray in its instance's space: its nearest hit, whether
//! it blocks the ray, and how much light gets through it. [`TraceScene`]'s one walk of the TLAS
//! asks these of every instance it meets; the merged small meshes answer beside it.

use super::*;

impl Instance {
    /// The nearest hit of the local ray `o + t·d` (from [`local`](Self::local); `world` is the
    /// world ray's preparation) on `(0, t_max)` that the instance does not cut out. Its
    /// `instance` is the caller's to fill in.
    #[inline]
    pub(super) fn nearest(&self, world: &RayPrep, o: Vec3, d: Vec3, t_max: f32) -> Option<Hit> {
        match &self.geometry {
            Geometry::Mesh(g) => {
                let (s, h) = if self.material.alpha_mode == AlphaMode::Opaque {
                    g.blas.intersect(&self.local_prep(world, o, d), t_max)
                } else {
                    nearest_uncut(self, g, o, d, t_max)
                }?;
                Some(Hit {
                    t: h.t,
                    instance: 0,
                    prim: g.blas.prim[s],
                    b: h.b,
                })
            }
            Geometry::Sphere { radius } => intersect_sphere(o, d, *radius, t_max).map(|t| Hit {
                t,
                instance: 0,
                prim: 0,
                b: [1.0, 0.0, 0.0],
            }),
            Geometry::Hair { strands, .. } => strands.intersect(o, d, t_max).map(|(seg, h)| Hit {
                t: h.t,
                instance: 0,
                prim: seg,
                b: [1.0 - h.v, h.v, 0.0],
            }),
        }
    }

    /// Whether the instance blocks the local ray `o + t·d` on `(0, t_max)`: any hit it does
    /// not cut out (a blended surface blocks too; [`transmittance`](Self::transmittance) says
    /// by how much).
    #[inline]
    pub(super) fn blocks(&self, world: &RayPrep, o: Vec3, d: Vec3, t_max: f32) -> bool {
        match &self.geometry {
            Geometry::Mesh(g) if self.material.alpha_mode != AlphaMode::Opaque => {
                nearest_uncut(self, g, o, d, t_max).is_some()
            }
            Geometry::Mesh(g) => g.blas.occluded(&self.local_prep(world, o, d), t_max),
            Geometry::Sphere { radius } => intersect_sphere(o, d, *radius, t_max).is_some(),
            Geometry::Hair { strands, .. } => strands.occluded(o, d, t_max),
        }
    }

    /// How much of the light along the local ray `o + t·d` on `(0, t_max)` gets through the
    /// instance: `Π (1 − coverage)` over a blended surface's crossings (a sphere's two at most),
    /// else 0 if it [`blocks`](Self::blocks) the ray and 1 if not.
    #[inline]
    pub(super) fn transmittance(&self, world: &RayPrep, o: Vec3, d: Vec3, t_max: f32) -> f32 {
        if self.material.alpha_mode != AlphaMode::Blend {
            return if self.blocks(world, o, d, t_max) {
                0.0
            } else {
                1.0
            };
        }
        match &self.geometry {
            Geometry::Mesh(g) => blended_transmittance(self, g, o, d, t_max),
            Geometry::Sphere { radius } => {
                let a = self.coverage_at(0, [1.0, 0.0, 0.0]);
                let mut start = 0.0f32;
                let mut through = 1.0;
                for _ in 0..2 {
                    let Some(t) = intersect_sphere(o + d * start, d, *radius, t_max - start) else {
                        break;
                    };
                    through *= 1.0 - a;
                    start += t * (1.0 + 1e-5) + 1e-7;
                }
                through
            }
            Geometry::Hair { strands, .. } => {
                if strands.occluded(o, d, t_max) {
                    0.0
                } else {
                    1.0
                }
            }
        }
    }
}

impl MergedMeshes {
    /// The nearest hit of the world ray `prep` on `(0, t_max)`: the merged instance it belongs
    /// to (counted from the first merged one) and the hit, in that instance's mesh.
    #[inline]
    pub(super) fn nearest(&self, prep: &RayPrep, t_max: f32) -> Option<(u32, Hit)> {
        let (s, h) = self.blas.intersect(prep, t_max)?;
        let (k, prim) = self.owner_of(s);
        Some((
            k,
            Hit {
                t: h.t,
                instance: 0,
                prim,
                b: h.b,
            },
        ))
    }
}
