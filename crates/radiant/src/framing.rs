//! The scene's cameras, in a fixed order, the one chosen, and framing a scene that has none.

use std::fmt;
use std::str::FromStr;

use glam::Vec3;
use hecs::{Entity, World};
use radiant_assets::{AssetStore, InstancePart};
use radiant_scene::{Aabb, Camera, GlobalTransform, GltfNode, Name, Transform};

use crate::summary::SceneSummary;

/// The world's cameras, in the order they are listed (`radiant inspect`) and chosen
/// (`--camera INDEX`): first those of the world itself (a scene file's, or spawned in code),
/// in the order they were spawned; then those of each glTF instance, instance by instance in
/// the order they were placed, each instance's in the order of its file's `nodes` array (the
/// order the Khronos Sample Viewer lists them in). The order never depends on which file
/// finished loading first or on a hash map's order, so every process of a farm sees the same
/// camera.
pub fn cameras(world: &World) -> Vec<Entity> {
    let mut found: Vec<((bool, u32, u32, u32), Entity)> = world
        .query::<(Entity, &Camera, Option<&GltfNode>, Option<&InstancePart>)>()
        .iter()
        .map(|(e, _, node, part)| {
            let key = (
                node.is_some(),
                part.map_or(0, |p| p.root.id()),
                node.map_or(0, |n| n.0),
                e.id(),
            );
            (key, e)
        })
        .collect();
    found.sort_by_key(|(k, _)| *k);
    found.into_iter().map(|(_, e)| e).collect()
}

/// Which camera to render through: `--camera NAME|INDEX`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CameraChoice {
    /// The camera at this index in [`cameras`]' order.
    Index(usize),
    /// The camera whose entity (its glTF node, or its scene-file entity) has this [`Name`].
    Name(String),
}

impl FromStr for CameraChoice {
    type Err = std::convert::Infallible;

    /// A whole number is an index; anything else a name.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s.trim().parse::<usize>() {
            Ok(i) => CameraChoice::Index(i),
            Err(_) => CameraChoice::Name(s.to_string()),
        })
    }
}

impl fmt::Display for CameraChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CameraChoice::Index(i) => write!(f, "{i}"),
            CameraChoice::Name(n) => write!(f, "\"{n}\""),
        }
    }
}

/// One line per camera of [`cameras`]: its index and its name, for listings and errors.
pub fn camera_labels(world: &World) -> Vec<String> {
    cameras(world)
        .into_iter()
        .enumerate()
        .map(|(i, e)| match world.get::<&Name>(e) {
            Ok(n) => format!("{i}: \"{}\"", n.0),
            Err(_) => format!("{i}: (unnamed)"),
        })
        .collect()
}

/// The camera `choice` names among [`cameras`]; `Err` says what the scene has instead.
pub fn choose_camera(world: &World, choice: &CameraChoice) -> Result<Entity, String> {
    let all = cameras(world);
    let found = match choice {
        CameraChoice::Index(i) => all.get(*i).copied(),
        CameraChoice::Name(n) => all
            .iter()
            .copied()
            .find(|&e| world.get::<&Name>(e).is_ok_and(|name| name.0 == *n)),
    };
    found.ok_or_else(|| {
        let labels = camera_labels(world);
        if labels.is_empty() {
            format!("no camera {choice}: the scene has no camera")
        } else {
            format!(
                "no camera {choice}: the scene's cameras are {}",
                labels.join(", ")
            )
        }
    })
}

/// The world's first camera in [`cameras`]' order, or, if it has none, a new one spawned by
/// [`frame_bounds`] to show every visible entity at `aspect`. Returns the camera and whether
/// it was made here. Transforms must have been propagated.
pub fn camera_or_framed(world: &mut World, store: &AssetStore, aspect: f32) -> (Entity, bool) {
    match cameras(world).first().copied() {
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
