//! View-frustum culling on bounding spheres.

use glam::{Mat4, Vec3, Vec4};

/// The six planes of a view-projection matrix with depth in `[0, 1]`, each `(n, d)` with
/// `n·p + d ≥ 0` inside. Planes that degenerate (the far plane of an infinite projection) are
/// left out.
#[derive(Clone)]
pub(crate) struct Frustum {
    planes: Vec<Vec4>,
}

impl Frustum {
    pub fn new(view_proj: &Mat4) -> Self {
        let r = |i| view_proj.row(i);
        let candidates = [
            r(3) + r(0),
            r(3) - r(0),
            r(3) + r(1),
            r(3) - r(1),
            r(2),
            r(3) - r(2),
        ];
        let planes = candidates
            .into_iter()
            .filter_map(|p| {
                let len = p.truncate().length();
                (len > 1e-12 && len.is_finite()).then(|| p / len)
            })
            .collect();
        Self { planes }
    }

    /// Whether a sphere may be visible. A non-finite sphere is kept (never wrongly culled).
    pub fn intersects_sphere(&self, center: Vec3, radius: f32) -> bool {
        if !center.is_finite() || !radius.is_finite() {
            return true;
        }
        self.planes
            .iter()
            .all(|p| p.truncate().dot(center) + p.w >= -radius)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::camera::rh::proj::directx;

    #[test]
    fn spheres_in_front_are_kept_and_behind_culled() {
        let vp = directx::perspective(1.0, 1.0, 0.1, 100.0);
        let f = Frustum::new(&vp);
        assert!(f.intersects_sphere(Vec3::new(0.0, 0.0, -5.0), 1.0));
        assert!(!f.intersects_sphere(Vec3::new(0.0, 0.0, 5.0), 1.0));
        assert!(!f.intersects_sphere(Vec3::new(50.0, 0.0, -5.0), 1.0));
        assert!(
            f.intersects_sphere(Vec3::new(0.0, 0.0, 0.5), 1.0),
            "straddles the near plane"
        );
        assert!(
            !f.intersects_sphere(Vec3::new(0.0, 0.0, -200.0), 1.0),
            "beyond far"
        );
        let inf = Frustum::new(&directx::perspective_infinite(1.0, 1.0, 0.1));
        assert!(inf.intersects_sphere(Vec3::new(0.0, 0.0, -1e9), 1.0));
    }
}
