//! Small opaque meshes merged, in world space, into one hierarchy beside the TLAS.

use super::*;

/// Opaque meshes of at most this many triangles, which cast shadows, are merged into a
/// scene's merged hierarchy (in world space) instead of being walked as instances of the TLAS.
/// Larger meshes stay instances, so that copies of one mesh share its hierarchy.
pub const MERGE_MAX_TRIANGLES: usize = 256;

/// Whether `instance` goes into the merged hierarchy.
pub(super) fn is_merged(instance: &Instance) -> bool {
    matches!(&instance.geometry, Geometry::Mesh(g) if g.blas.triangle_count() <= MERGE_MAX_TRIANGLES)
        && instance.material.alpha_mode == AlphaMode::Opaque
        && instance.casts_shadows
}

/// The merged instances' triangles, in world space, in one hierarchy.
#[derive(Debug, Default)]
pub(super) struct MergedMeshes {
    /// The hierarchy over every merged instance's triangles.
    pub(super) blas: TriangleBlas,
    /// Each merged triangle's instance (counted from the first merged instance) and its index
    /// in that instance's mesh.
    pub(super) owner: Vec<(u32, u32)>,
}

impl MergedMeshes {
    /// Merges `instances`' meshes, each vertex moved to world space once (so that triangles
    /// sharing a vertex still share it exactly, and the mesh stays watertight).
    pub(super) fn new<'a>(instances: impl Iterator<Item = &'a Instance>) -> Self {
        let (mut positions, mut indices, mut owner) = (Vec::new(), Vec::new(), Vec::new());
        for (k, inst) in instances.enumerate() {
            let Geometry::Mesh(g) = &inst.geometry else {
                continue;
            };
            let base = positions.len() as u32;
            positions.extend(g.mesh.positions.iter().map(|&p| {
                if inst.untransformed {
                    p
                } else {
                    inst.to_world.transform_point3(p)
                }
            }));
            let n = g.mesh.positions.len() as u32;
            for (t, tri) in g.mesh.indices.chunks_exact(3).enumerate() {
                // An index out of range stays out of range, so that the builder drops it.
                indices.extend(tri.iter().map(|&i| if i < n { base + i } else { u32::MAX }));
                owner.push((k as u32, t as u32));
            }
        }
        Self {
            blas: TriangleBlas::from_triangles(&positions, &indices),
            owner,
        }
    }

    /// The merged instance and its mesh's triangle, of the hit in slot `s`.
    #[inline]
    pub(super) fn owner_of(&self, s: usize) -> (u32, u32) {
        self.owner[self.blas.prim[s] as usize]
    }
}

/// What the merged hierarchy was built from: each merged instance's entity, transform and mesh.
#[derive(Clone)]
pub(super) struct MergedKey {
    pub(super) entity: Entity,
    pub(super) to_world: [u32; 12],
    pub(super) mesh: Arc<MeshGeometry>,
}

impl PartialEq for MergedKey {
    fn eq(&self, other: &Self) -> bool {
        (self.entity, self.to_world) == (other.entity, other.to_world)
            && Arc::ptr_eq(&self.mesh, &other.mesh)
    }
}

impl MergedKey {
    pub(super) fn of(instance: &Instance) -> Option<Self> {
        match &instance.geometry {
            Geometry::Mesh(g) => Some(Self {
                entity: instance.entity,
                to_world: affine_bits(&instance.to_world),
                mesh: g.clone(),
            }),
            _ => None,
        }
    }
}
