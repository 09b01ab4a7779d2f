//! Shared by the GPU tests: scene setup, rendering, and exact CPU ray casts for references.
#![allow(dead_code)]

use glam::{DVec3, Vec2, Vec3};
use hecs::{Entity, World};
use image::Rgba32FImage;
use radiant_assets::AssetStore;
use radiant_raster::{FrameStats, RenderSettings, Renderer};
use radiant_scene::{Camera, GlobalTransform, Transform, propagate_transforms};

// Not every test file uses both.
#[allow(unused_imports)]
pub use radiant_raster::testing::{error_stats, renderer_or_skip};

/// A world with a camera, ready to render.
pub struct Setup {
    pub world: World,
    pub store: AssetStore,
    pub camera: Entity,
    pub width: u32,
    pub height: u32,
}

impl Setup {
    pub fn new(camera: Camera, at: Transform, width: u32, height: u32) -> Self {
        let mut world = World::new();
        let camera = world.spawn((camera, at));
        Self {
            world,
            store: AssetStore::new(),
            camera,
            width,
            height,
        }
    }

    pub fn render(
        &mut self,
        r: &mut Renderer,
        settings: &RenderSettings,
    ) -> (Rgba32FImage, FrameStats) {
        propagate_transforms(&mut self.world);
        let target = r.create_target(self.width, self.height).expect("target");
        let stats = r
            .render(&self.world, &self.store, self.camera, &target, settings)
            .expect("render");
        (target.read(r.context()).expect("read back"), stats)
    }

    pub fn camera(&self) -> (Camera, GlobalTransform) {
        let c = *self.world.get::<&Camera>(self.camera).unwrap();
        let t = *self.world.get::<&Transform>(self.camera).unwrap();
        (c, GlobalTransform(t.to_affine()))
    }

    /// The primary ray through the centre of pixel (x, y), as the rasteriser samples it.
    pub fn ray(&self, x: u32, y: u32) -> (Vec3, Vec3) {
        let (c, g) = self.camera();
        c.primary_ray(
            &g,
            Vec2::new(x as f32 + 0.5, y as f32 + 0.5),
            self.width,
            self.height,
        )
    }

    /// The ray through an arbitrary image position.
    pub fn ray_at(&self, px: f32, py: f32) -> (Vec3, Vec3) {
        let (c, g) = self.camera();
        c.primary_ray(&g, Vec2::new(px, py), self.width, self.height)
    }
}

pub fn rgb(img: &Rgba32FImage, x: u32, y: u32) -> Vec3 {
    let p = img.get_pixel(x, y).0;
    Vec3::new(p[0], p[1], p[2])
}

/// Nearest hit of a ray with a sphere, in f64.
pub fn hit_sphere(o: Vec3, d: Vec3, center: Vec3, radius: f32) -> Option<Vec3> {
    let (o, d, c) = (o.as_dvec3(), d.as_dvec3().normalize(), center.as_dvec3());
    let oc = o - c;
    let b = oc.dot(d);
    let disc = b * b - (oc.length_squared() - (radius as f64).powi(2));
    if disc < 0.0 {
        return None;
    }
    let t = -b - disc.sqrt();
    (t > 0.0).then(|| (o + d * t).as_vec3())
}

/// Ray–triangle intersection (Möller–Trumbore, f64): `(t, u, v)` with barycentrics
/// `(1 − u − v, u, v)`.
pub fn hit_triangle(o: Vec3, d: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Option<(f64, f64, f64)> {
    let (o, d) = (o.as_dvec3(), d.as_dvec3());
    let (a, b, c): (DVec3, DVec3, DVec3) = (a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
    let e1 = b - a;
    let e2 = c - a;
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-14 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > 0.0).then_some((t, u, v))
}

/// The nearest triangle of `positions`/`indices` (already in world space) hit by the ray.
pub fn nearest_triangle(
    o: Vec3,
    d: Vec3,
    positions: &[Vec3],
    indices: &[u32],
) -> Option<(usize, f64, f64, f64)> {
    let mut best: Option<(usize, f64, f64, f64)> = None;
    for (i, t) in indices.chunks_exact(3).enumerate() {
        let p = |k: usize| positions[t[k] as usize];
        if let Some((dist, u, v)) = hit_triangle(o, d, p(0), p(1), p(2))
            && best.is_none_or(|b| dist < b.1)
        {
            best = Some((i, dist, u, v));
        }
    }
    best
}
