//! Bounding volumes: axis-aligned boxes and spheres, used for frustum culling and framing.

use glam::{Affine3A, Vec3};

/// An axis-aligned bounding box. An *empty* box has `min > max` on every axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// The minimum corner.
    pub min: Vec3,
    /// The maximum corner.
    pub max: Vec3,
}

impl Default for Aabb {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl Aabb {
    /// The empty box: the identity for [`union`](Self::union).
    pub const EMPTY: Self = Self {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    /// The smallest box containing every finite point of `points`. Non-finite points are
    /// ignored.
    pub fn from_points<'a>(points: impl IntoIterator<Item = &'a Vec3>) -> Self {
        points
            .into_iter()
            .filter(|p| p.is_finite())
            .fold(Self::EMPTY, |b, &p| b.grow(p))
    }

    /// This box grown to contain `p`.
    pub fn grow(self, p: Vec3) -> Self {
        Self {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    /// The smallest box containing both.
    pub fn union(self, other: Self) -> Self {
        Self {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// Whether the box contains no point.
    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    /// The centre (meaningless for an empty box).
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// The full size along each axis (zero for an empty box).
    pub fn size(&self) -> Vec3 {
        if self.is_empty() {
            Vec3::ZERO
        } else {
            self.max - self.min
        }
    }

    /// The box around this box after `transform` (exact for the transformed corners, by
    /// Arvo's method).
    pub fn transformed(&self, transform: &Affine3A) -> Self {
        if self.is_empty() {
            return *self;
        }
        let center = transform.transform_point3(self.center());
        let half = (self.max - self.min) * 0.5;
        let m = transform.matrix3;
        let extent = Vec3::new(
            Vec3::from(m.row(0)).abs().dot(half),
            Vec3::from(m.row(1)).abs().dot(half),
            Vec3::from(m.row(2)).abs().dot(half),
        );
        Self {
            min: center - extent,
            max: center + extent,
        }
    }
}

/// A bounding sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundingSphere {
    /// The centre.
    pub center: Vec3,
    /// The radius (negative for an empty sphere).
    pub radius: f32,
}

impl BoundingSphere {
    /// A sphere around every finite point of `points`: centred on their bounding box, with the
    /// radius to the farthest point. Not the minimal sphere, but never more than √3 times its
    /// radius, and computed in two passes.
    pub fn from_points(points: &[Vec3]) -> Self {
        let aabb = Aabb::from_points(points);
        if aabb.is_empty() {
            return Self {
                center: Vec3::ZERO,
                radius: -1.0,
            };
        }
        let center = aabb.center();
        let r2 = points
            .iter()
            .filter(|p| p.is_finite())
            .map(|p| p.distance_squared(center))
            .fold(0.0f32, f32::max);
        Self {
            center,
            radius: r2.sqrt(),
        }
    }

    /// The sphere after `transform`, conservatively scaled by its largest axis stretch.
    pub fn transformed(&self, transform: &Affine3A) -> Self {
        let m = transform.matrix3;
        let s = m
            .x_axis
            .length()
            .max(m.y_axis.length())
            .max(m.z_axis.length());
        Self {
            center: transform.transform_point3(self.center),
            radius: self.radius * s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    #[test]
    fn transformed_box_contains_transformed_corners() {
        let b = Aabb {
            min: Vec3::new(-1.0, -2.0, -3.0),
            max: Vec3::new(1.0, 2.0, 3.0),
        };
        let t = Affine3A::from_scale_rotation_translation(
            Vec3::new(2.0, -1.0, 0.5),
            Quat::from_euler(glam::EulerRot::XYZ, 0.3, 1.1, -0.7),
            Vec3::new(5.0, 0.0, -1.0),
        );
        let tb = b.transformed(&t);
        for i in 0..8 {
            let c = Vec3::new(
                if i & 1 == 0 { b.min.x } else { b.max.x },
                if i & 2 == 0 { b.min.y } else { b.max.y },
                if i & 4 == 0 { b.min.z } else { b.max.z },
            );
            let p = t.transform_point3(c);
            assert!(
                p.cmpge(tb.min - 1e-4).all() && p.cmple(tb.max + 1e-4).all(),
                "corner {p} outside {tb:?}"
            );
        }
    }

    #[test]
    fn sphere_contains_points_and_skips_nan() {
        let pts = [
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(f32::NAN, 0.0, 0.0),
            Vec3::Y * 3.0,
        ];
        let s = BoundingSphere::from_points(&pts);
        for p in pts.iter().filter(|p| p.is_finite()) {
            assert!(p.distance(s.center) <= s.radius + 1e-6);
        }
        assert!(Aabb::from_points(&[]).is_empty());
    }
}
