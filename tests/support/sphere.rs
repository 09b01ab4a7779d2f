//! Shared by the tests that compare passes on a unit sphere at the origin: which pixels see
//! it, and 4 × 4 block means of an image compared with a reference's. Each test that
//! includes this module uses part of it.
#![allow(dead_code)]

use radiant::crates::raster::testing::{ErrorStats, error_stats};
use radiant::glam::{Vec2, Vec3};
use radiant::image::Rgba32FImage;
use radiant::{Camera, GlobalTransform};

/// At each corner of pixel (x, y) of a `side`-square image from `camera`: `n·v` where its
/// ray hits the unit sphere at the origin, `None` where it misses.
pub fn corner_cosines(
    world: &hecs::World,
    camera: hecs::Entity,
    (x, y): (u32, u32),
    side: u32,
) -> [Option<f32>; 4] {
    let c = *world.get::<&Camera>(camera).unwrap();
    let g = *world.get::<&GlobalTransform>(camera).unwrap();
    [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)].map(|(dx, dy)| {
        let (o, d) = c.primary_ray(&g, Vec2::new(x as f32 + dx, y as f32 + dy), side, side);
        let d = d.normalize();
        let b = o.dot(d);
        let disc = b * b - (o.length_squared() - 1.0);
        (disc > 0.0).then(|| {
            let p = o + d * (-b - disc.sqrt());
            p.normalize().dot(-d)
        })
    })
}

/// Whether pixel (x, y) lies well inside the sphere: every corner's ray hits it with
/// `n·v ≥ min_cos`.
pub fn interior(
    world: &hecs::World,
    camera: hecs::Entity,
    at: (u32, u32),
    side: u32,
    min_cos: f32,
) -> bool {
    corner_cosines(world, camera, at, side)
        .iter()
        .all(|c| c.is_some_and(|c| c >= min_cos))
}

/// Whether no corner of pixel (x, y) sees the sphere.
pub fn misses(world: &hecs::World, camera: hecs::Entity, at: (u32, u32), side: u32) -> bool {
    corner_cosines(world, camera, at, side)
        .iter()
        .all(Option::is_none)
}

/// The means of the 4 × 4 blocks of `img` (`side` square) whose pixels all `keep`.
pub fn blocks(img: &Rgba32FImage, side: u32, keep: impl Fn(u32, u32) -> bool) -> Vec<Vec3> {
    let mut out = Vec::new();
    for by in 0..side / 4 {
        for bx in 0..side / 4 {
            let px: Vec<(u32, u32)> = (0..16).map(|k| (bx * 4 + k % 4, by * 4 + k / 4)).collect();
            if px.iter().all(|&(x, y)| keep(x, y)) {
                let sum: Vec3 = px
                    .iter()
                    .map(|&(x, y)| Vec3::from_slice(&img.get_pixel(x, y).0[..3]))
                    .sum();
                out.push(sum / 16.0);
            }
        }
    }
    out
}

/// Blocks `a` against `reference`: each block's largest relative channel error (over the
/// reference, at least `floor`), and the whole set's sum's.
pub fn block_errors(a: &[Vec3], reference: &[Vec3], floor: f32) -> (ErrorStats, f32) {
    let mut errors: Vec<f32> = a
        .iter()
        .zip(reference)
        .map(|(a, p)| ((*a - *p).abs() / p.max(Vec3::splat(floor))).max_element())
        .collect();
    let (sa, sp) = (a.iter().sum::<Vec3>(), reference.iter().sum::<Vec3>());
    (
        error_stats(&mut errors),
        ((sa - sp).abs() / sp).max_element(),
    )
}
