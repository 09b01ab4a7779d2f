//! Local transforms, the parent hierarchy, and the system that turns them into world transforms.
//!
//! An entity places itself with a [`Transform`] relative to its [`Parent`] (or to the world if
//! it has none). [`propagate_transforms`] computes every [`GlobalTransform`] once per frame.
//! Renderers read only `GlobalTransform`.

use std::collections::HashMap;

use glam::{Affine3A, Mat3, Mat4, Quat, Vec3};
use hecs::{Entity, World};

/// An entity's placement relative to its parent: scale first, then rotation, then translation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Offset from the parent's origin, in metres.
    pub translation: Vec3,
    /// Orientation relative to the parent. Expected to be normalised.
    pub rotation: Quat,
    /// Scale along the local axes. Negative components mirror the entity (and flip triangle
    /// winding, which renderers account for).
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// No translation, no rotation, unit scale.
    pub const IDENTITY: Self = Self {
        translation: Vec3::ZERO,
        rotation: Quat::IDENTITY,
        scale: Vec3::ONE,
    };

    /// A pure translation.
    pub fn from_translation(translation: Vec3) -> Self {
        Self {
            translation,
            ..Self::IDENTITY
        }
    }

    /// A pure rotation.
    pub fn from_rotation(rotation: Quat) -> Self {
        Self {
            rotation,
            ..Self::IDENTITY
        }
    }

    /// This transform with its scale set to `scale`.
    pub fn with_scale(mut self, scale: Vec3) -> Self {
        self.scale = scale;
        self
    }

    /// This transform with its rotation set to `rotation`.
    pub fn with_rotation(mut self, rotation: Quat) -> Self {
        self.rotation = rotation;
        self
    }

    /// A transform at `eye` whose local −Z axis points at `target`, with +Y as close to `up` as
    /// possible. This is how cameras and spot lights are aimed.
    ///
    /// If `target` equals `eye`, or the view direction is parallel to `up`, a perpendicular up
    /// vector is chosen instead, so the result is always a valid rotation.
    pub fn looking_at(eye: Vec3, target: Vec3, up: Vec3) -> Self {
        let forward = (target - eye).normalize_or(Vec3::NEG_Z);
        let mut right = forward.cross(up);
        // Within 10⁻⁴ rad of `up` (or with no `up`) the roll is a guess that rounding would
        // make: the same fallback as exactly along it, so that a view 10⁻⁷ off straight down
        // is the view straight down.
        if right.length_squared() <= 1e-8 * up.length_squared() || !right.is_finite() {
            right = forward.any_orthonormal_vector();
        }
        let right = right.normalize();
        let up = right.cross(forward);
        let rotation = Quat::from_mat3(&Mat3::from_cols(right, up, -forward)).normalize();
        Self {
            translation: eye,
            rotation,
            scale: Vec3::ONE,
        }
    }

    /// The affine matrix `T · R · S`.
    pub fn to_affine(&self) -> Affine3A {
        Affine3A::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }

    /// The 4×4 matrix `T · R · S`.
    pub fn to_matrix(&self) -> Mat4 {
        Mat4::from(self.to_affine())
    }

    /// Decomposes an affine matrix. Shear is lost; a negative determinant becomes a negative
    /// x scale.
    pub fn from_matrix(m: Mat4) -> Self {
        let (scale, rotation, translation) = m.to_scale_rotation_translation();
        Self {
            translation,
            rotation,
            scale,
        }
    }
}

/// An entity's parent in the transform hierarchy. The entity's [`Transform`] is relative to it.
///
/// A parent that does not exist, or a chain of parents that loops back on itself, does not hang
/// or panic [`propagate_transforms`]: the entity is treated as a root and reported.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Parent(pub Entity);

/// An entity's transform relative to the world, written by [`propagate_transforms`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlobalTransform(pub Affine3A);

impl Default for GlobalTransform {
    fn default() -> Self {
        Self(Affine3A::IDENTITY)
    }
}

impl GlobalTransform {
    /// The identity.
    pub const IDENTITY: Self = Self(Affine3A::IDENTITY);

    /// The 4×4 model matrix.
    pub fn matrix(&self) -> Mat4 {
        Mat4::from(self.0)
    }

    /// Maps a point from local to world space.
    pub fn transform_point(&self, p: Vec3) -> Vec3 {
        self.0.transform_point3(p)
    }

    /// Maps a direction from local to world space (no translation, not normalised).
    pub fn transform_vector(&self, v: Vec3) -> Vec3 {
        self.0.transform_vector3(v)
    }

    /// The world-space position of the local origin.
    pub fn translation(&self) -> Vec3 {
        Vec3::from(self.0.translation)
    }

    /// The matrix that maps local normals to world normals: the inverse transpose of the linear
    /// part. For a singular matrix (a zero scale) this is the zero matrix, so normals vanish
    /// instead of becoming NaN.
    pub fn normal_matrix(&self) -> Mat3 {
        let m = Mat3::from(self.0.matrix3);
        let det = m.determinant();
        if det.abs() < f32::MIN_POSITIVE || !det.is_finite() {
            return Mat3::ZERO;
        }
        m.inverse().transpose()
    }

    /// Whether the transform mirrors space (negative determinant), which flips triangle winding.
    pub fn flips_winding(&self) -> bool {
        Mat3::from(self.0.matrix3).determinant() < 0.0
    }

    /// The largest factor by which this transform stretches any length. Used to transform
    /// bounding spheres conservatively.
    pub fn max_scale(&self) -> f32 {
        let m = Mat3::from(self.0.matrix3);
        m.x_axis
            .length()
            .max(m.y_axis.length())
            .max(m.z_axis.length())
    }
}

/// What [`propagate_transforms`] found wrong in the hierarchy. Nothing here is fatal: every
/// affected entity was placed as if it had no parent.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct HierarchyReport {
    /// Entities whose `Parent` does not exist in the world.
    pub dangling_parents: Vec<Entity>,
    /// Entities on a parent cycle. Each cycle is broken at the first of its entities reached.
    pub cycles: Vec<Entity>,
    /// How many `GlobalTransform` components were written (changed or new).
    pub written: usize,
}

/// Computes the [`GlobalTransform`] of every entity that has a [`Transform`].
///
/// A child's global transform is its parent's global transform times its own. A parent without
/// a `Transform` contributes its `GlobalTransform` if it has one, and the identity otherwise.
/// A `GlobalTransform` is only written when its value changes, so an unchanged hierarchy
/// costs no writes.
///
/// The walk is iterative, so deep hierarchies cannot overflow the stack, and it is robust
/// against bad input: see [`HierarchyReport`].
///
/// # Example
///
/// ```
/// use glam::Vec3;
/// use radiant_scene::{propagate_transforms, GlobalTransform, Parent, Transform};
///
/// let mut world = hecs::World::new();
/// let parent = world.spawn((Transform::from_translation(Vec3::X),));
/// let child = world.spawn((Transform::from_translation(Vec3::Y), Parent(parent)));
/// propagate_transforms(&mut world);
/// let g = world.get::<&GlobalTransform>(child).unwrap();
/// assert_eq!(g.translation(), Vec3::new(1.0, 1.0, 0.0));
/// ```
pub fn propagate_transforms(world: &mut World) -> HierarchyReport {
    let mut report = HierarchyReport::default();

    // Snapshot the hierarchy: local matrix and parent of every entity with a Transform. The
    // walk goes in the world's own order (`entities`), never a hash map's, which changes from
    // process to process: which edge breaks a cycle, and the order in which entities gain a
    // `GlobalTransform` (and so their order in every later query), must not.
    let mut nodes: HashMap<Entity, (Affine3A, Option<Entity>)> = HashMap::new();
    let mut entities: Vec<Entity> = Vec::new();
    for (entity, transform, parent) in world
        .query::<(Entity, &Transform, Option<&Parent>)>()
        .iter()
    {
        nodes.insert(entity, (transform.to_affine(), parent.map(|p| p.0)));
        entities.push(entity);
    }

    #[derive(Clone, Copy, PartialEq)]
    enum State {
        Visiting,
        Done(Affine3A),
    }
    let mut state: HashMap<Entity, State> = HashMap::with_capacity(nodes.len());
    let mut stack: Vec<Entity> = Vec::new();

    for &start in &entities {
        if state.contains_key(&start) {
            continue;
        }
        stack.push(start);
        while let Some(&entity) = stack.last() {
            if matches!(state.get(&entity), Some(State::Done(_))) {
                stack.pop();
                continue;
            }
            let (local, parent) = nodes[&entity];
            state.insert(entity, State::Visiting);
            let parent_global = match parent {
                None => Some(Affine3A::IDENTITY),
                Some(p) if nodes.contains_key(&p) => match state.get(&p) {
                    Some(State::Done(g)) => Some(*g),
                    Some(State::Visiting) => {
                        // `p` is on the current path: this edge closes a cycle. Break it here.
                        report.cycles.push(entity);
                        Some(Affine3A::IDENTITY)
                    }
                    None => {
                        stack.push(p);
                        None
                    }
                },
                Some(p) => match world.get::<&GlobalTransform>(p) {
                    Ok(g) => Some(g.0),
                    Err(_) => {
                        if !world.contains(p) {
                            report.dangling_parents.push(entity);
                        }
                        Some(Affine3A::IDENTITY)
                    }
                },
            };
            if let Some(parent_global) = parent_global {
                state.insert(entity, State::Done(parent_global * local));
                stack.pop();
            }
        }
    }

    let mut missing = Vec::new();
    for entity in &entities {
        let Some(State::Done(global)) = state.get(entity).copied() else {
            continue;
        };
        match world.get::<&mut GlobalTransform>(*entity) {
            Ok(mut g) => {
                if g.0 != global {
                    g.0 = global;
                    report.written += 1;
                }
            }
            Err(_) => missing.push((*entity, global)),
        }
    }
    for (entity, global) in missing {
        // The entity came from a query above, so it exists.
        if world.insert_one(entity, GlobalTransform(global)).is_ok() {
            report.written += 1;
        }
    }
    report.cycles.sort();
    report.dangling_parents.sort();
    report
}

#[cfg(test)]
mod tests {
    use super::*;

    fn global(world: &World, e: Entity) -> Vec3 {
        world.get::<&GlobalTransform>(e).unwrap().translation()
    }

    #[test]
    fn chain_composes_scale_rotation_translation() {
        let mut world = World::new();
        let a = world.spawn((Transform {
            translation: Vec3::new(1.0, 0.0, 0.0),
            rotation: Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
            scale: Vec3::splat(2.0),
        },));
        let b = world.spawn((Transform::from_translation(Vec3::X), Parent(a)));
        let c = world.spawn((Transform::from_translation(Vec3::X), Parent(b)));
        let report = propagate_transforms(&mut world);
        assert_eq!(report.written, 3);
        // a's +X (scaled by 2) maps to world -Z.
        let pb = global(&world, b);
        let pc = global(&world, c);
        assert!((pb - Vec3::new(1.0, 0.0, -2.0)).length() < 1e-5, "{pb}");
        assert!((pc - Vec3::new(1.0, 0.0, -4.0)).length() < 1e-5, "{pc}");
    }

    #[test]
    fn unchanged_hierarchy_writes_nothing() {
        let mut world = World::new();
        let a = world.spawn((Transform::from_translation(Vec3::Y),));
        world.spawn((Transform::IDENTITY, Parent(a)));
        assert_eq!(propagate_transforms(&mut world).written, 2);
        assert_eq!(propagate_transforms(&mut world).written, 0);
    }

    #[test]
    fn cycle_does_not_hang() {
        let mut world = World::new();
        let a = world.spawn((Transform::from_translation(Vec3::X),));
        let b = world.spawn((Transform::from_translation(Vec3::Y), Parent(a)));
        world.insert_one(a, Parent(b)).unwrap();
        let selfie = world.spawn((Transform::IDENTITY,));
        world.insert_one(selfie, Parent(selfie)).unwrap();
        let report = propagate_transforms(&mut world);
        assert_eq!(report.cycles.len(), 2, "{report:?}");
        assert!(world.get::<&GlobalTransform>(a).is_ok());
        assert!(world.get::<&GlobalTransform>(b).is_ok());
        assert!(world.get::<&GlobalTransform>(selfie).is_ok());
    }

    #[test]
    fn dangling_parent_is_a_root() {
        let mut world = World::new();
        let gone = world.spawn(());
        world.despawn(gone).unwrap();
        let e = world.spawn((Transform::from_translation(Vec3::Z), Parent(gone)));
        let report = propagate_transforms(&mut world);
        assert_eq!(report.dangling_parents, vec![e]);
        assert_eq!(global(&world, e), Vec3::Z);
    }

    #[test]
    fn deep_chain_does_not_overflow() {
        let mut world = World::new();
        let mut parent = world.spawn((Transform::from_translation(Vec3::X),));
        for _ in 0..100_000 {
            parent = world.spawn((Transform::from_translation(Vec3::X), Parent(parent)));
        }
        propagate_transforms(&mut world);
        assert!((global(&world, parent).x - 100_001.0).abs() < 1.0);
    }

    #[test]
    fn looking_at_points_minus_z_at_target() {
        let t = Transform::looking_at(Vec3::new(0.0, 2.0, 5.0), Vec3::ZERO, Vec3::Y);
        let fwd = t.rotation * Vec3::NEG_Z;
        let want = (Vec3::ZERO - t.translation).normalize();
        assert!((fwd - want).length() < 1e-6, "forward {fwd}, want {want}");
        // Degenerate: looking straight up still gives a rotation.
        let up = Transform::looking_at(Vec3::ZERO, Vec3::Y, Vec3::Y);
        assert!(up.rotation.is_normalized());
        assert!(((up.rotation * Vec3::NEG_Z) - Vec3::Y).length() < 1e-6);
        // Nearly degenerate is degenerate: 10⁻⁷ and 10⁻⁵ off straight down, at any distance
        // and with an up of any length, the camera's roll is the one straight down gives, not
        // one that rounding picks.
        for (scale, up_len) in [(1.0f32, 1.0f32), (1e4, 1.0), (1.0, 1e3), (1e-3, 1e-3)] {
            let straight = Transform::looking_at(Vec3::Y * scale, Vec3::ZERO, Vec3::Y * up_len);
            for off in [1e-7f32, -1e-7, 1e-5] {
                let t = Transform::looking_at(
                    Vec3::Y * scale,
                    Vec3::new(off, 0.0, off) * scale,
                    Vec3::Y * up_len,
                );
                let (a, b) = (t.rotation * Vec3::X, straight.rotation * Vec3::X);
                assert!(
                    (a - b).length() < 1e-3,
                    "{off} off, scale {scale}: right {a} against {b}"
                );
            }
        }
    }

    #[test]
    fn singular_normal_matrix_is_zero_not_nan() {
        let g = GlobalTransform(Affine3A::from_scale(Vec3::new(0.0, 1.0, 1.0)));
        let n = g.normal_matrix() * Vec3::Y;
        assert!(n.is_finite());
    }
}
