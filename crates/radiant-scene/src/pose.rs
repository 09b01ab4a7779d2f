//! Posed meshes: skinned (glTF skins) and morphed (glTF morph targets) vertices, computed on
//! the CPU into a mesh every pass draws.
//!
//! A posed entity shows [`PosedMesh::posed`], a mesh in the store that [`pose_meshes`]
//! rewrites from the mesh as the file gives it ([`PosedMesh::rest`]) whenever its morph
//! weights or its joints change:
//!
//! 1. **Morph targets** first: `v = v₀ + Σᵢ wᵢ·Δᵢ` for positions, normals and tangents, with
//!    the weights of the node's [`MorphWeights`] (which the
//!    mesh's or the node's default weights fill and a weights channel drives);
//! 2. **the skin** then: with `Gⱼ` joint `j`'s world transform, `IBMⱼ` its inverse bind matrix
//!    and `G` the posed entity's own world transform, each vertex is moved by
//!
//!    ```text
//!    M = Σₖ wₖ · G⁻¹ · G_{jₖ} · IBM_{jₖ}
//!    ```
//!
//!    over its influences `(jₖ, wₖ)` (any number per vertex: glTF's `JOINTS_n` / `WEIGHTS_n`
//!    sets, four each): positions by `M`, normals by `M`'s inverse transpose, tangents by `M`.
//!    Multiplying by `G⁻¹` keeps the posed mesh in the entity's space, so the entity's own
//!    transform (which glTF says a skinned mesh ignores) cancels: the vertex lands at
//!    `Σ wₖ G_{jₖ} IBM_{jₖ} v` in the world whatever the node's transform.
//!
//! Because the pose is an ordinary mesh, every pass shows it, the tracer rebuilds that mesh's
//! BVH when its generation changes, and the draw list's bounds follow the pose: a skinned mesh
//! whose rest pose is off screen but whose pose is on screen is drawn. Run [`pose_meshes`]
//! after [`propagate_transforms`](crate::propagate_transforms) and before rendering.

use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3, Vec4};
use hecs::{Entity, World};
use rayon::prelude::*;

use crate::animation::MorphWeights;
use crate::{Assets, GlobalTransform, Handle, Mesh};

/// Each vertex's joints and weights: `per_vertex` pairs per vertex, flattened.
#[derive(Clone, Debug, PartialEq)]
pub struct Influences {
    /// Pairs per vertex (four per glTF `JOINTS_n` set).
    pub per_vertex: usize,
    /// Joint indices into the skin's joints.
    pub joints: Vec<u16>,
    /// Weights, summing to 1 per vertex (or all 0: the vertex keeps its bind pose).
    pub weights: Vec<f32>,
}

impl Influences {
    /// The number of vertices.
    pub fn vertices(&self) -> usize {
        self.weights.len().checked_div(self.per_vertex).unwrap_or(0)
    }

    /// The largest joint index with a non-zero weight, if any.
    pub fn max_joint(&self) -> Option<u16> {
        self.joints
            .iter()
            .zip(&self.weights)
            .filter(|(_, w)| **w != 0.0)
            .map(|(j, _)| *j)
            .max()
    }

    /// Makes each vertex's weights sum to 1 (negative weights count as 0); returns how many
    /// vertices needed it. A vertex whose weights are all 0 is left so (it keeps its bind
    /// pose).
    pub fn normalize(&mut self) -> usize {
        let mut changed = 0;
        for w in self.weights.chunks_mut(self.per_vertex.max(1)) {
            for x in w.iter_mut() {
                // `max` also makes a NaN 0.
                *x = x.max(0.0);
            }
            let sum: f32 = w.iter().sum();
            if sum > 0.0 && (sum - 1.0).abs() > 1e-3 {
                for x in w.iter_mut() {
                    *x /= sum;
                }
                changed += 1;
            }
        }
        changed
    }
}

/// A mesh's morph targets: per target, the deltas of the positions, normals and tangents
/// (each empty where the target does not move that attribute).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MorphTargets {
    /// Position deltas, per target, one per vertex (or none).
    pub positions: Vec<Vec<Vec3>>,
    /// Normal deltas, per target.
    pub normals: Vec<Vec<Vec3>>,
    /// Tangent deltas (xyz), per target.
    pub tangents: Vec<Vec<Vec3>>,
}

impl MorphTargets {
    /// The number of targets.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
}

/// The skin of a [`PosedMesh`]: its vertices' influences, the joints and their inverse bind
/// matrices.
#[derive(Clone, Debug, PartialEq)]
pub struct Skin {
    /// Its vertices' influences.
    pub influences: Arc<Influences>,
    /// The skin's joints, in the skin's order.
    pub joints: Vec<Entity>,
    /// Each joint's inverse bind matrix (identity where the file gives none).
    pub inverse_bind: Arc<[Mat4]>,
}

/// The morph targets of a [`PosedMesh`], and the entity whose
/// [`MorphWeights`] weigh them (the glTF node).
#[derive(Clone, Debug, PartialEq)]
pub struct Morph {
    /// The targets.
    pub targets: Arc<MorphTargets>,
    /// Whose weights apply.
    pub weights: Entity,
}

/// On a skinned or morphed entity: what it is posed from and the mesh it shows.
#[derive(Clone, Debug, PartialEq)]
pub struct PosedMesh {
    /// The mesh as the file gives it, in the entity's space.
    pub rest: Arc<Mesh>,
    /// Its morph targets, if it has any.
    pub morph: Option<Morph>,
    /// Its skin, if it is skinned.
    pub skin: Option<Skin>,
    /// The posed mesh in the store: the entity's `Handle<Mesh>`.
    pub posed: Handle<Mesh>,
}

/// `rest` with the morph targets weighed by `weights` (a missing weight counts as 0) added:
/// positions, normals (renormalised) and tangents (renormalised, handedness kept).
pub fn morph_mesh(rest: &Mesh, targets: &MorphTargets, weights: &[f32]) -> Mesh {
    let mut out = rest.clone();
    let n = rest.positions.len();
    let mut moved_normals = false;
    let mut moved_tangents = false;
    for (i, &w) in weights.iter().enumerate().take(targets.len()) {
        if w == 0.0 {
            continue;
        }
        if let Some(d) = targets.positions.get(i).filter(|d| d.len() == n) {
            for (p, d) in out.positions.iter_mut().zip(d) {
                *p += *d * w;
            }
        }
        if let Some(d) = targets.normals.get(i).filter(|d| d.len() == n) {
            for (v, d) in out.normals.iter_mut().zip(d) {
                *v += *d * w;
            }
            moved_normals = true;
        }
        if let (Some(d), Some(t)) = (
            targets.tangents.get(i).filter(|d| d.len() == n),
            out.tangents.as_mut(),
        ) {
            for (v, d) in t.iter_mut().zip(d) {
                *v += (*d * w).extend(0.0);
            }
            moved_tangents = true;
        }
    }
    if moved_normals {
        for v in &mut out.normals {
            *v = v.normalize_or_zero();
        }
    }
    if let (true, Some(t)) = (moved_tangents, out.tangents.as_mut()) {
        for v in t.iter_mut() {
            *v = v.truncate().normalize_or_zero().extend(v.w);
        }
    }
    out
}

/// The joint palette of `skin` for an entity at world transform `at`: `G⁻¹ · Gⱼ · IBMⱼ` per
/// joint (identity for a joint without a world transform).
pub fn palette(world_of: impl Fn(Entity) -> Option<Mat4>, skin: &Skin, at: Mat4) -> Vec<Mat4> {
    let inverse = at.inverse();
    skin.joints
        .iter()
        .enumerate()
        .map(|(j, &e)| {
            let ibm = skin.inverse_bind.get(j).copied().unwrap_or(Mat4::IDENTITY);
            world_of(e).map_or(Mat4::IDENTITY, |g| inverse * g * ibm)
        })
        .collect()
}

/// One vertex as its joints place it, and whether they mirror it.
struct PosedVertex {
    position: Vec3,
    normal: Vec3,
    tangent: Option<Vec4>,
    mirrored: bool,
}

/// `rest` posed by `palette`: see the [module docs](self). Vertices are posed in parallel;
/// each depends only on its own inputs, so the result is the same at any thread count.
pub fn skin_mesh(rest: &Mesh, influences: &Influences, palette: &[Mat4]) -> Mesh {
    let mut posed = rest.clone();
    let k = influences.per_vertex;
    if k == 0 || influences.vertices() != rest.positions.len() {
        return posed;
    }
    let moved: Vec<Option<PosedVertex>> = (0..rest.positions.len())
        .into_par_iter()
        .map(|v| {
            let mut m = Mat4::ZERO;
            let mut total = 0.0;
            for i in v * k..(v + 1) * k {
                let w = influences.weights[i];
                if w == 0.0 {
                    continue;
                }
                let joint = palette
                    .get(influences.joints[i] as usize)
                    .copied()
                    .unwrap_or(Mat4::IDENTITY);
                m += joint * w;
                total += w;
            }
            if total == 0.0 {
                return None;
            }
            let linear = Mat3::from_mat4(m);
            let normal_matrix = if linear.determinant().abs() > 1e-12 {
                linear.inverse().transpose()
            } else {
                linear
            };
            let normal = rest
                .normals
                .get(v)
                .map_or(Vec3::ZERO, |n| (normal_matrix * *n).normalize_or_zero());
            let tangent = rest.tangents.as_ref().map(|t| {
                let r = t[v];
                (linear * r.truncate()).normalize_or_zero().extend(r.w)
            });
            Some(PosedVertex {
                position: m.transform_point3(rest.positions[v]),
                normal,
                tangent,
                mirrored: linear.determinant() < 0.0,
            })
        })
        .collect();
    // A triangle whose corners are mirrored (a joint scaled by −1) turns inside out: its
    // winding is reversed, so that it stays counter-clockwise from the side its normals face.
    if rest.topology == crate::Topology::Triangles {
        let mirrored = |i: u32| {
            moved
                .get(i as usize)
                .is_some_and(|m| m.as_ref().is_some_and(|m| m.mirrored))
        };
        for t in posed.indices.chunks_exact_mut(3) {
            if t.iter().filter(|&&i| mirrored(i)).count() >= 2 {
                t.swap(1, 2);
            }
        }
    }
    for (v, m) in moved.into_iter().enumerate() {
        let Some(PosedVertex {
            position: p,
            normal: n,
            tangent: t,
            ..
        }) = m
        else {
            continue;
        };
        posed.positions[v] = p;
        if let Some(slot) = posed.normals.get_mut(v) {
            *slot = n;
        }
        if let (Some(slot), Some(t)) = (posed.tangents.as_mut().map(|ts| &mut ts[v]), t) {
            *slot = t;
        }
    }
    posed
}

/// What a [`PosedMesh`] was last posed from (its morph weights and joint palette), kept on
/// its entity by [`pose_meshes`] so that an unchanged pose costs a comparison, not a pass over
/// the vertices.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PoseInputs {
    weights: Vec<f32>,
    palette: Vec<Mat4>,
}

/// Poses every [`PosedMesh`] whose inputs changed since it was last posed: its morph targets by
/// its node's weights, then its skin by its joints' [`GlobalTransform`]s, replacing its posed
/// mesh in `meshes`; returns how many meshes were rewritten. Run it after
/// [`propagate_transforms`](crate::propagate_transforms).
pub fn pose_meshes(world: &mut World, meshes: &mut Assets<Mesh>) -> usize {
    let world_of = |e: Entity| {
        world
            .get::<&GlobalTransform>(e)
            .ok()
            .map(|g| Mat4::from(g.0))
    };
    let mut changed = Vec::new();
    for (e, p, g, last) in world
        .query::<(
            Entity,
            &PosedMesh,
            Option<&GlobalTransform>,
            Option<&PoseInputs>,
        )>()
        .iter()
    {
        let weights = p.morph.as_ref().map_or_else(Vec::new, |m| {
            world
                .get::<&MorphWeights>(m.weights)
                .map_or_else(|_| Vec::new(), |w| w.0.clone())
        });
        let palette = match (&p.skin, g) {
            (Some(skin), Some(g)) => palette(world_of, skin, Mat4::from(g.0)),
            _ => Vec::new(),
        };
        let inputs = PoseInputs { weights, palette };
        if last != Some(&inputs) || !meshes.contains(p.posed) {
            changed.push((e, p.clone(), inputs));
        }
    }
    let rewritten = changed.len();
    for (e, p, inputs) in changed {
        let morphed = p
            .morph
            .as_ref()
            .map(|m| morph_mesh(&p.rest, &m.targets, &inputs.weights));
        let base = morphed.as_ref().unwrap_or(&p.rest);
        let posed = match &p.skin {
            Some(skin) if !inputs.palette.is_empty() => {
                skin_mesh(base, &skin.influences, &inputs.palette)
            }
            _ => base.clone(),
        };
        meshes.replace(p.posed, posed);
        let _ = world.insert_one(e, inputs);
    }
    rewritten
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Transform;

    #[test]
    fn a_vertex_follows_its_weighted_joints_and_normals_stay_unit() {
        let rest = Mesh::cube(1.0);
        let n = rest.positions.len();
        // Every vertex: half on joint 0 (a translation by +x), half on joint 1 (identity).
        let influences = Influences {
            per_vertex: 2,
            joints: (0..n).flat_map(|_| [0u16, 1]).collect(),
            weights: (0..n).flat_map(|_| [0.5f32, 0.5]).collect(),
        };
        let palette = [Mat4::from_translation(Vec3::X * 2.0), Mat4::IDENTITY];
        let posed = skin_mesh(&rest, &influences, &palette);
        for (p, r) in posed.positions.iter().zip(&rest.positions) {
            assert!((*p - (*r + Vec3::X)).length() < 1e-6);
        }
        for n in &posed.normals {
            assert!((n.length() - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn the_entity_s_own_transform_cancels() {
        let mut world = World::new();
        let joint = world.spawn((GlobalTransform(
            Transform::from_translation(Vec3::Y).to_affine(),
        ),));
        let mut meshes = Assets::new();
        let rest = Mesh::cube(1.0);
        let posed = meshes.insert(rest.clone());
        let n = rest.positions.len();
        let skin = PosedMesh {
            rest: Arc::new(rest.clone()),
            morph: None,
            skin: Some(Skin {
                influences: Arc::new(Influences {
                    per_vertex: 1,
                    joints: vec![0; n],
                    weights: vec![1.0; n],
                }),
                joints: vec![joint],
                inverse_bind: Arc::from(vec![Mat4::IDENTITY]),
            }),
            posed,
        };
        // The entity itself sits at x = 5: the posed vertices, taken to the world by it, land
        // where the joint alone puts them.
        let at = Transform::from_translation(Vec3::X * 5.0).to_affine();
        world.spawn((skin, GlobalTransform(at)));
        assert_eq!(pose_meshes(&mut world, &mut meshes), 1);
        let m = meshes.get(posed).unwrap();
        for (p, r) in m.positions.iter().zip(&rest.positions) {
            let world_p = at.transform_point3(*p);
            assert!((world_p - (*r + Vec3::Y)).length() < 1e-5, "{world_p}");
        }
        assert_eq!(
            pose_meshes(&mut world, &mut meshes),
            0,
            "an unchanged pose rewrites nothing"
        );
    }

    #[test]
    fn morph_targets_add_their_weighted_deltas_before_the_skin() {
        let mut world = World::new();
        let rest = Mesh::cube(1.0);
        let n = rest.positions.len();
        let targets = MorphTargets {
            positions: vec![vec![Vec3::Y; n], vec![Vec3::X; n]],
            normals: vec![Vec::new(), Vec::new()],
            tangents: vec![Vec::new(), Vec::new()],
        };
        let node = world.spawn((MorphWeights(vec![0.5, 2.0]),));
        let joint = world.spawn((GlobalTransform(
            Transform::from_translation(Vec3::Z).to_affine(),
        ),));
        let mut meshes = Assets::new();
        let posed = meshes.insert(rest.clone());
        world.spawn((
            PosedMesh {
                rest: Arc::new(rest.clone()),
                morph: Some(Morph {
                    targets: Arc::new(targets),
                    weights: node,
                }),
                skin: Some(Skin {
                    influences: Arc::new(Influences {
                        per_vertex: 1,
                        joints: vec![0; n],
                        weights: vec![1.0; n],
                    }),
                    joints: vec![joint],
                    inverse_bind: Arc::from(vec![Mat4::IDENTITY]),
                }),
                posed,
            },
            GlobalTransform::default(),
        ));
        pose_meshes(&mut world, &mut meshes);
        let m = meshes.get(posed).unwrap();
        for (p, r) in m.positions.iter().zip(&rest.positions) {
            let want = *r + Vec3::new(2.0, 0.5, 1.0);
            assert!((*p - want).length() < 1e-6, "{p} against {want}");
        }
    }

    /// A non-uniformly scaled joint moves normals by the inverse transpose, and a mirrored one
    /// (scale −1) reverses the winding, so that every triangle still faces its normals.
    #[test]
    fn scaled_and_mirrored_joints_keep_normals_and_winding_true() {
        let rest = Mesh::cube(1.0);
        let n = rest.positions.len();
        let influences = Influences {
            per_vertex: 1,
            joints: vec![0; n],
            weights: vec![1.0; n],
        };
        for scale in [
            Vec3::new(3.0, 1.0, 0.5),
            Vec3::new(-1.0, 1.0, 1.0),
            Vec3::new(-2.0, -1.0, -0.5),
        ] {
            let m = Mat4::from_scale(scale);
            let posed = skin_mesh(&rest, &influences, &[m]);
            for (p, r) in posed.normals.iter().zip(&rest.normals) {
                let want = (*r / scale).normalize();
                assert!(
                    (*p - want).length() < 1e-5,
                    "scale {scale}: {p} against {want}"
                );
            }
            for t in posed.indices.chunks_exact(3) {
                let [a, b, c] = [0, 1, 2].map(|k| posed.positions[t[k] as usize]);
                let face = (b - a).cross(c - a);
                let normal = posed.normals[t[0] as usize];
                assert!(
                    face.dot(normal) > 0.0,
                    "scale {scale}: a triangle faces away from its normal"
                );
            }
        }
    }

    #[test]
    fn weights_are_normalised_and_counted() {
        let mut i = Influences {
            per_vertex: 4,
            joints: vec![0; 8],
            weights: vec![0.5, 0.5, 0.5, 0.5, 0.25, -0.1, 0.5, 0.25],
        };
        assert_eq!(i.normalize(), 1);
        assert_eq!(&i.weights[..4], &[0.25; 4]);
        assert_eq!(&i.weights[4..], &[0.25, 0.0, 0.5, 0.25]);
        assert_eq!(i.max_joint(), Some(0));
    }
}
