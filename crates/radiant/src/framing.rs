//! Framing a scene that has no camera.

use glam::Vec3;
use hecs::{Entity, World};
use radiant_assets::AssetStore;
use radiant_scene::{Aabb, Camera, GlobalTransform, Transform};

use crate::summary::SceneSummary;

/// The world's camera (the first entity with a [`Camera`]), or, if it has none, a new one
/// spawned by [`frame_bounds`] to show every visible entity at `aspect`. Returns the camera
/// and whether it was made here. Transforms must have been propagated.
pub fn camera_or_framed(world: &mut World, store: &AssetStore, aspect: f32) -> (Entity, bool) {
    let found = world
        .query::<(Entity, &Camera)>()
        .iter()
        .next()
        .map(|(e, _)| e);
    match found {
        Some(c) => (c, false),
        None => {
            let bounds = SceneSummary::of(world, store, &Default::default()).bounds;
            let (camera, transform) = frame_bounds(&bounds, aspect);
            let global = GlobalTransform(transform.to_affine());
            (world.spawn((camera, transform, global)), true)
        }
    }
}

/// A camera that shows all of `bounds`: a 40° perspective camera looking at the box's centre
/// from the front (+Z), a little above, far enough for the bounding sphere to fit the view at
/// the given aspect ratio. An empty box is framed as the unit cube around the origin.
pub fn frame_bounds(bounds: &Aabb, aspect: f32) -> (Camera, Transform) {
    let b = if bounds.is_empty() {
        Aabb {
            min: Vec3::splat(-0.5),
            max: Vec3::splat(0.5),
        }
    } else {
        *bounds
    };
    let center = b.center();
    let radius = (b.size().length() * 0.5).max(1e-3);
    let yfov = 40f32.to_radians();
    let aspect = if aspect.is_finite() && aspect > 0.0 {
        aspect
    } else {
        1.0
    };
    let half = (yfov * 0.5).tan().min((yfov * 0.5).tan() * aspect).atan();
    let distance = radius / half.sin() * 1.05;
    let dir = Vec3::new(0.0, 0.35, 1.0).normalize();
    let eye = center + dir * distance;
    let camera = Camera::perspective(
        yfov,
        (distance - radius).max(distance * 1e-3),
        distance + radius * 2.0,
    );
    (camera, Transform::looking_at(eye, center, Vec3::Y))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn framed_box_corners_are_in_view() {
        let b = Aabb {
            min: Vec3::new(-3.0, 0.0, -1.0),
            max: Vec3::new(5.0, 2.0, 1.0),
        };
        for aspect in [0.5, 1.0, 2.0] {
            let (cam, t) = frame_bounds(&b, aspect);
            let vp = cam.projection_matrix(aspect) * t.to_matrix().inverse();
            for i in 0..8 {
                let c = Vec3::new(
                    if i & 1 == 0 { b.min.x } else { b.max.x },
                    if i & 2 == 0 { b.min.y } else { b.max.y },
                    if i & 4 == 0 { b.min.z } else { b.max.z },
                );
                let clip = vp * c.extend(1.0);
                let ndc = clip.truncate() / clip.w;
                assert!(
                    ndc.x.abs() <= 1.0 && ndc.y.abs() <= 1.0 && (0.0..=1.0).contains(&ndc.z),
                    "corner {c} at aspect {aspect} projects to {ndc}"
                );
            }
        }
    }
}
