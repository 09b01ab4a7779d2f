//! Cameras: perspective and orthographic projections, and primary rays.
//!
//! A camera entity has a [`Camera`] and a [`GlobalTransform`]. It looks
//! down its local −Z axis with +Y up, as in glTF. Projection matrices map depth to `[0, 1]`
//! (wgpu's convention), and the same camera produces the primary rays of the CPU tracers, so
//! raster and traced images line up pixel for pixel.

use glam::camera::rh::proj::directx;
use glam::{Mat4, Vec2, Vec3};
use hecs::{Entity, World};

use crate::transform::{GlobalTransform, Transform};

/// How a camera maps the view volume onto the image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// A pinhole camera.
    Perspective {
        /// Vertical field of view, in radians.
        yfov: f32,
        /// Distance to the near plane, in metres (> 0).
        near: f32,
        /// Distance to the far plane, in metres (> near; may be `f32::INFINITY`).
        far: f32,
    },
    /// Parallel projection.
    Orthographic {
        /// Full height of the view volume, in metres.
        height: f32,
        /// Distance to the near plane, in metres.
        near: f32,
        /// Distance to the far plane, in metres.
        far: f32,
    },
}

/// A camera component.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// The projection.
    pub projection: Projection,
    /// Width over height. `None` takes the aspect ratio of the render target.
    pub aspect: Option<f32>,
}

impl Default for Camera {
    fn default() -> Self {
        Self::perspective(45f32.to_radians(), 0.1, 1000.0)
    }
}

impl Camera {
    /// A perspective camera with vertical field of view `yfov` (radians).
    pub fn perspective(yfov: f32, near: f32, far: f32) -> Self {
        Self {
            projection: Projection::Perspective { yfov, near, far },
            aspect: None,
        }
    }

    /// An orthographic camera whose view volume is `height` metres tall.
    pub fn orthographic(height: f32, near: f32, far: f32) -> Self {
        Self {
            projection: Projection::Orthographic { height, near, far },
            aspect: None,
        }
    }

    /// The aspect ratio to use for a target of `width × height` pixels.
    pub fn aspect_for(&self, width: u32, height: u32) -> f32 {
        self.aspect
            .unwrap_or_else(|| width.max(1) as f32 / height.max(1) as f32)
    }

    /// The right-handed projection matrix with depth in `[0, 1]` and NDC +Y up (wgpu's and
    /// Direct3D's convention).
    pub fn projection_matrix(&self, aspect: f32) -> Mat4 {
        match self.projection {
            Projection::Perspective { yfov, near, far } => {
                if far.is_finite() {
                    directx::perspective(yfov, aspect, near, far)
                } else {
                    directx::perspective_infinite(yfov, aspect, near)
                }
            }
            Projection::Orthographic { height, near, far } => {
                let h = height * 0.5;
                let w = h * aspect;
                directx::orthographic(-w, w, -h, h, near, far)
            }
        }
    }

    /// The camera component of `entity` and where it is: its [`GlobalTransform`], or its
    /// [`Transform`] where transforms have not been propagated yet, or the origin. `None` if
    /// `entity` has no camera. This is the one camera lookup the renderers share.
    ///
    /// ```
    /// use radiant_scene::{Camera, Transform};
    /// let mut world = hecs::World::new();
    /// let e = world.spawn((Camera::default(), Transform::from_translation(glam::Vec3::Z)));
    /// let (_, placed) = Camera::placed(&world, e).unwrap();
    /// assert_eq!(placed.translation(), glam::Vec3::Z);
    /// ```
    pub fn placed(world: &World, entity: Entity) -> Option<(Camera, GlobalTransform)> {
        let camera = *world.get::<&Camera>(entity).ok()?;
        let global = world
            .get::<&GlobalTransform>(entity)
            .map(|g| *g)
            .or_else(|_| {
                world
                    .get::<&Transform>(entity)
                    .map(|t| GlobalTransform(t.to_affine()))
            })
            .unwrap_or_default();
        Some((camera, global))
    }

    /// The view matrix (world to camera) for a camera placed at `global`.
    pub fn view_matrix(global: &GlobalTransform) -> Mat4 {
        global.matrix().inverse()
    }

    /// The primary ray through image position `pixel` (in pixels, `(0, 0)` at the top-left
    /// corner, `(width, height)` at the bottom-right; a pixel's centre is at `+0.5`).
    ///
    /// Returns the world-space origin and the unit direction. For a perspective camera the
    /// origin is the eye; for an orthographic one it lies on the camera plane.
    pub fn primary_ray(
        &self,
        global: &GlobalTransform,
        pixel: Vec2,
        width: u32,
        height: u32,
    ) -> (Vec3, Vec3) {
        let aspect = self.aspect_for(width, height);
        let ndc = Vec2::new(
            2.0 * pixel.x / width.max(1) as f32 - 1.0,
            1.0 - 2.0 * pixel.y / height.max(1) as f32,
        );
        let (origin, dir) = match self.projection {
            Projection::Perspective { yfov, .. } => {
                let t = (yfov * 0.5).tan();
                (Vec3::ZERO, Vec3::new(ndc.x * t * aspect, ndc.y * t, -1.0))
            }
            Projection::Orthographic { height, .. } => {
                let h = height * 0.5;
                (Vec3::new(ndc.x * h * aspect, ndc.y * h, 0.0), Vec3::NEG_Z)
            }
        };
        let o = global.transform_point(origin);
        let d = global.transform_vector(dir).normalize_or(Vec3::NEG_Z);
        (o, d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transform::Transform;

    #[test]
    fn centre_ray_looks_down_minus_z() {
        let cam = Camera::default();
        let g = GlobalTransform(Transform::from_translation(Vec3::new(0.0, 0.0, 5.0)).to_affine());
        let (o, d) = cam.primary_ray(&g, Vec2::new(50.0, 50.0), 100, 100);
        assert_eq!(o, Vec3::new(0.0, 0.0, 5.0));
        assert!((d - Vec3::NEG_Z).length() < 1e-6, "{d}");
    }

    #[test]
    fn primary_ray_projects_back_to_its_pixel() {
        let cam = Camera::perspective(0.9, 0.1, 100.0);
        let g = GlobalTransform(
            Transform::looking_at(Vec3::new(1.0, 2.0, 3.0), Vec3::ZERO, Vec3::Y).to_affine(),
        );
        let (w, h) = (320, 200);
        let vp = cam.projection_matrix(cam.aspect_for(w, h)) * Camera::view_matrix(&g);
        for &(px, py) in &[(0.5, 0.5), (160.0, 100.0), (300.25, 17.5)] {
            let (o, d) = cam.primary_ray(&g, Vec2::new(px, py), w, h);
            let clip = vp * (o + d * 3.0).extend(1.0);
            let ndc = clip.truncate() / clip.w;
            let sx = (ndc.x + 1.0) * 0.5 * w as f32;
            let sy = (1.0 - ndc.y) * 0.5 * h as f32;
            assert!(
                (sx - px).abs() < 1e-3 && (sy - py).abs() < 1e-3,
                "pixel ({px}, {py}) came back as ({sx}, {sy})"
            );
        }
    }

    #[test]
    fn orthographic_rays_are_parallel() {
        let cam = Camera::orthographic(2.0, 0.0, 10.0);
        let g = GlobalTransform::IDENTITY;
        let (o1, d1) = cam.primary_ray(&g, Vec2::new(0.0, 0.0), 10, 10);
        let (o2, d2) = cam.primary_ray(&g, Vec2::new(10.0, 10.0), 10, 10);
        assert_eq!(d1, d2);
        assert_eq!(o1, Vec3::new(-1.0, 1.0, 0.0));
        assert_eq!(o2, Vec3::new(1.0, -1.0, 0.0));
    }
}
