//! Posed meshes: skinned (glTF skins) and morphed (glTF morph targets) vertices.
//!
//! A posed entity carries a [`PosedMesh`] (the mesh as the file gives it,
//! [`PosedMesh::rest`], its influences, morph targets and joints) and, once
//! [`update_pose_inputs`] has run, its [`PoseInputs`]: the joint palette and the morph weights
//! of this frame. The raster passes pose from these on the GPU (radiant-raster's compute
//! twin of [`morph_mesh`] and [`skin_mesh`]); [`pose_meshes`] poses on the CPU into
//! [`PosedMesh::posed`], the entity's mesh in the store, for the passes that read vertices in
//! memory (the tracers, radiosity). Either way the pose is:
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
//! The draw list bounds a posed entity by [`PoseBounds::posed`] (its joints' rest boxes moved
//! by the palette), so a skinned mesh whose rest pose is off screen but whose pose is on screen
//! is drawn, and no vertex is posed on the CPU for it. Run [`update_pose_inputs`] (or
//! [`pose_meshes`], which runs it, where a CPU pass shows the frame) after
//! [`propagate_transforms`](crate::propagate_transforms) and before rendering; radiant's
//! `Renderer::pose` picks between them.

use std::sync::Arc;

use glam::{Affine3A, Mat3, Mat4, Vec3, Vec4};
use hecs::{Entity, World};
use rayon::prelude::*;

use crate::animation::MorphWeights;
use crate::{Aabb, Assets, GlobalTransform, Handle, Mesh};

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
    /// What bounds every pose of it, without posing it.
    pub bounds: Arc<PoseBounds>,
}

impl PosedMesh {
    /// `rest` with its morph targets and skin, shown through `posed`; its [`PoseBounds`] are
    /// taken here, once.
    pub fn new(
        rest: Arc<Mesh>,
        morph: Option<Morph>,
        skin: Option<Skin>,
        posed: Handle<Mesh>,
    ) -> Self {
        let bounds = Arc::new(PoseBounds::of(
            &rest,
            morph.as_ref().map(|m| &*m.targets),
            skin.as_ref().map(|s| &*s.influences),
        ));
        Self {
            rest,
            morph,
            skin,
            posed,
            bounds,
        }
    }
}

/// What bounds a [`PosedMesh`] in any pose, taken once from its rest mesh: per joint, the box
/// of the rest vertices that joint moves; the box of the vertices no joint moves; and per
/// morph target, how far it moves a vertex along each axis at most.
///
/// A skinned vertex lands at `Σ wₖ Mₖ v` with weights that sum to 1, a point of the convex
/// hull of the `Mₖ v`, and each `Mₖ v` lies in joint `k`'s box moved by `Mₖ`; a morph moves
/// `v` by at most `Σ |wᵢ|·extentᵢ` per axis first. So [`posed`](Self::posed), the union of
/// the joints' boxes (grown by the morph) moved by their palette matrices, holds the posed
/// mesh in every pose: a pass culls by it without posing any vertex.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PoseBounds {
    /// Per joint, the rest box of the vertices it moves (empty for a joint that moves none).
    pub joints: Vec<Aabb>,
    /// The rest box of the vertices no joint moves (all of them, unskinned).
    pub unskinned: Aabb,
    /// Per morph target, the largest position delta along each axis, in magnitude.
    pub morph: Vec<Vec3>,
}

impl PoseBounds {
    /// The bounds of `rest` as `targets` and `influences` may move it.
    pub fn of(
        rest: &Mesh,
        targets: Option<&MorphTargets>,
        influences: Option<&Influences>,
    ) -> Self {
        let morph = targets.map_or_else(Vec::new, |t| {
            t.positions
                .iter()
                .map(|d| d.iter().fold(Vec3::ZERO, |m, d| m.max(d.abs())))
                .collect()
        });
        let mut out = Self {
            joints: Vec::new(),
            unskinned: Aabb::EMPTY,
            morph,
        };
        let skinned =
            influences.filter(|i| i.per_vertex > 0 && i.vertices() == rest.positions.len());
        for (v, p) in rest.positions.iter().enumerate() {
            let Some(i) = skinned else {
                out.unskinned = out.unskinned.grow(*p);
                continue;
            };
            let k = i.per_vertex;
            let mut any = false;
            for s in v * k..(v + 1) * k {
                if i.weights[s] != 0.0 {
                    let j = i.joints[s] as usize;
                    if out.joints.len() <= j {
                        out.joints.resize(j + 1, Aabb::EMPTY);
                    }
                    out.joints[j] = out.joints[j].grow(*p);
                    any = true;
                }
            }
            if !any {
                out.unskinned = out.unskinned.grow(*p);
            }
        }
        out
    }

    /// The box, in the entity's space, that holds the mesh posed by `inputs`.
    pub fn posed(&self, inputs: &PoseInputs) -> Aabb {
        let reach = self
            .morph
            .iter()
            .zip(&inputs.weights)
            .fold(Vec3::ZERO, |r, (e, w)| r + *e * w.abs());
        let grow = |b: Aabb| {
            if b.is_empty() {
                b
            } else {
                Aabb {
                    min: b.min - reach,
                    max: b.max + reach,
                }
            }
        };
        let mut out = grow(self.unskinned);
        for (j, b) in self.joints.iter().enumerate() {
            let m = inputs.palette.get(j).copied().unwrap_or(Mat4::IDENTITY);
            out = out.union(grow(*b).transformed(&Affine3A::from_mat4(m)));
        }
        out
    }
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

/// The joint palette and morph weights a [`PosedMesh`] is posed by this frame, kept on its
/// entity by [`update_pose_inputs`]: what a pass that poses on the GPU uploads, and what
/// [`PoseBounds::posed`] bounds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PoseInputs {
    /// The morph weights (empty without morph targets).
    pub weights: Vec<f32>,
    /// The joint palette, `G⁻¹ · Gⱼ · IBMⱼ` per joint (empty without a skin, or an entity
    /// without a world transform).
    pub palette: Vec<Mat4>,
}

/// The [`PoseInputs`] a [`PosedMesh`]'s mesh in the store was last posed by on the CPU, kept
/// by [`pose_meshes`] so that an unchanged pose costs a comparison, not a pass over the
/// vertices.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PosedOnCpu(PoseInputs);

/// Computes every [`PosedMesh`]'s [`PoseInputs`] (its joint palette from its joints'
/// [`GlobalTransform`]s, its morph weights from its node's [`MorphWeights`]) and puts them on
/// its entity where they changed; returns how many changed. The last system of a frame's
/// animation, after [`propagate_transforms`](crate::propagate_transforms): what the raster
/// passes need to pose on the GPU. [`pose_meshes`] runs it, then poses on the CPU too.
pub fn update_pose_inputs(world: &mut World) -> usize {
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
        if last != Some(&inputs) {
            changed.push((e, inputs));
        }
    }
    let count = changed.len();
    for (e, inputs) in changed {
        let _ = world.insert_one(e, inputs);
    }
    count
}

/// `p`'s rest mesh posed by `inputs` on the CPU: its morph targets weighed, then its skin.
pub fn pose_mesh(p: &PosedMesh, inputs: &PoseInputs) -> Mesh {
    let morphed = p
        .morph
        .as_ref()
        .map(|m| morph_mesh(&p.rest, &m.targets, &inputs.weights));
    let base = morphed.as_ref().unwrap_or(&p.rest);
    match &p.skin {
        Some(skin) if !inputs.palette.is_empty() => {
            skin_mesh(base, &skin.influences, &inputs.palette)
        }
        _ => base.clone(),
    }
}

/// Poses every [`PosedMesh`] on the CPU whose inputs changed since it was last posed so:
/// [`update_pose_inputs`], then its morph targets by its node's weights and its skin by its
/// joints, replacing its posed mesh in `meshes`; returns how many meshes were rewritten. Run
/// it after [`propagate_transforms`](crate::propagate_transforms) when a CPU pass (a tracer,
/// radiosity, `--backend cpu`) shows the frame; the raster passes pose on the GPU from the
/// [`PoseInputs`] alone, so a frame they show alone needs only [`update_pose_inputs`].
pub fn pose_meshes(world: &mut World, meshes: &mut Assets<Mesh>) -> usize {
    update_pose_inputs(world);
    pose_on_cpu(world, meshes)
}

/// The CPU half of [`pose_meshes`]: poses every [`PosedMesh`] whose [`PoseInputs`] changed
/// since it was last posed on the CPU (or whose posed mesh left the store), replacing its
/// posed mesh in `meshes`; returns how many were rewritten. Run after
/// [`update_pose_inputs`].
pub fn pose_on_cpu(world: &mut World, meshes: &mut Assets<Mesh>) -> usize {
    let mut changed = Vec::new();
    for (e, p, inputs, last) in world
        .query::<(Entity, &PosedMesh, &PoseInputs, Option<&PosedOnCpu>)>()
        .iter()
    {
        if last.is_none_or(|l| l.0 != *inputs) || !meshes.contains(p.posed) {
            changed.push((e, p.clone(), inputs.clone()));
        }
    }
    let rewritten = changed.len();
    for (e, p, inputs) in changed {
        meshes.replace(p.posed, pose_mesh(&p, &inputs));
        let _ = world.insert_one(e, PosedOnCpu(inputs));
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
        let skin = PosedMesh::new(
            Arc::new(rest.clone()),
            None,
            Some(Skin {
                influences: Arc::new(Influences {
                    per_vertex: 1,
                    joints: vec![0; n],
                    weights: vec![1.0; n],
                }),
                joints: vec![joint],
                inverse_bind: Arc::from(vec![Mat4::IDENTITY]),
            }),
            posed,
        );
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
            PosedMesh::new(
                Arc::new(rest.clone()),
                Some(Morph {
                    targets: Arc::new(targets),
                    weights: node,
                }),
                Some(Skin {
                    influences: Arc::new(Influences {
                        per_vertex: 1,
                        joints: vec![0; n],
                        weights: vec![1.0; n],
                    }),
                    joints: vec![joint],
                    inverse_bind: Arc::from(vec![Mat4::IDENTITY]),
                }),
                posed,
            ),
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

    /// Every vertex of a posed mesh lies in the pose's bounds, taken without posing it:
    /// random palettes (rotations, scales, mirrors, translations) over random influences and
    /// morph weights.
    #[test]
    fn pose_bounds_hold_every_posed_vertex() {
        let rest = Mesh::uv_sphere(1.0, 16, 8);
        let n = rest.positions.len();
        let mut seed = 7u32;
        let mut rnd = move || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 8) as f32 / (1u32 << 24) as f32
        };
        let joints = 5u16;
        let mut weights = Vec::new();
        let mut js = Vec::new();
        for v in 0..n {
            let a = rnd();
            js.extend([
                (v % joints as usize) as u16,
                ((v / 3) % joints as usize) as u16,
            ]);
            // A few vertices no joint moves.
            if v % 11 == 0 {
                weights.extend([0.0, 0.0]);
            } else {
                weights.extend([a, 1.0 - a]);
            }
        }
        let influences = Influences {
            per_vertex: 2,
            joints: js,
            weights,
        };
        let targets = MorphTargets {
            positions: vec![
                (0..n)
                    .map(|_| Vec3::new(rnd(), -rnd(), rnd()) * 0.3)
                    .collect(),
            ],
            normals: vec![Vec::new()],
            tangents: vec![Vec::new()],
        };
        let bounds = PoseBounds::of(&rest, Some(&targets), Some(&influences));
        for trial in 0..20 {
            let palette: Vec<Mat4> = (0..joints)
                .map(|_| {
                    let s = Vec3::new(0.2 + 2.0 * rnd(), 0.2 + 2.0 * rnd(), 0.2 + 2.0 * rnd());
                    let s = if trial % 3 == 0 {
                        s * Vec3::new(-1.0, 1.0, 1.0)
                    } else {
                        s
                    };
                    Mat4::from_scale_rotation_translation(
                        s,
                        glam::Quat::from_euler(
                            glam::EulerRot::XYZ,
                            rnd() * 6.0,
                            rnd() * 6.0,
                            rnd(),
                        ),
                        Vec3::new(rnd(), rnd(), rnd()) * 5.0,
                    )
                })
                .collect();
            let inputs = PoseInputs {
                weights: vec![rnd() * 2.0 - 0.5],
                palette,
            };
            let morphed = morph_mesh(&rest, &targets, &inputs.weights);
            let posed = skin_mesh(&morphed, &influences, &inputs.palette);
            let b = bounds.posed(&inputs);
            let slack = 1e-4 * (b.max - b.min).length();
            for p in &posed.positions {
                assert!(
                    p.cmpge(b.min - slack).all() && p.cmple(b.max + slack).all(),
                    "trial {trial}: {p} outside {b:?}"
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
