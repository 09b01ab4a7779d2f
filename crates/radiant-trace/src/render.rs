//! Rendering images with the integrators: tiles in parallel, one random stream per pixel and
//! sample, so the result depends on the seed alone.

use glam::{Vec2, Vec3};
use radiant_scene::{Camera, GlobalTransform, Projection, Shading};
use rayon::prelude::*;

use crate::integrator::{PathTracer, RayCounts, TraceSettings, Whitted};
use crate::ray::{Ray, RayCone};
use crate::sampling::{Rng, Sampler, Sampling, Sobol};
use crate::scene::TraceScene;

pub use radiant_scene::Region;

/// The view: a camera and where it is, and the image size.
#[derive(Clone, Copy, Debug)]
pub struct View {
    /// The camera.
    pub camera: Camera,
    /// Its placement.
    pub transform: GlobalTransform,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
}

impl View {
    /// The cone of a primary ray: one pixel wide at the eye for an orthographic camera,
    /// spreading by one pixel's angle for a perspective one.
    pub fn cone(&self) -> RayCone {
        let pixels = self.height.max(1) as f32;
        match self.camera.projection {
            Projection::Perspective { yfov, .. } => RayCone {
                width: 0.0,
                spread: 2.0 * (0.5 * yfov).tan() / pixels,
            },
            Projection::Orthographic { height, .. } => RayCone {
                width: height / pixels,
                spread: 0.0,
            },
        }
    }

    /// The cone of one of `spp` jittered primary rays through a pixel: a `1/√spp` share of
    /// [`cone`](Self::cone)'s width, because averaging the samples already filters over the
    /// pixel. One sample gets the whole pixel; many converge to unfiltered level-0 reads, so
    /// the estimate converges to the pixel's box-filtered image instead of a blurred one.
    pub fn cone_per_sample(&self, spp: u32) -> RayCone {
        let share = 1.0 / (spp.max(1) as f32).sqrt();
        let c = self.cone();
        RayCone {
            width: c.width * share,
            spread: c.spread * share,
        }
    }

    /// The primary ray through image position `(px, py)`.
    pub fn ray(&self, px: f32, py: f32) -> Ray {
        let (o, d) =
            self.camera
                .primary_ray(&self.transform, Vec2::new(px, py), self.width, self.height);
        Ray::new(o, d)
    }
}

const TILE: u32 = 16;

/// Runs `f` on every pixel of `region`, tiles in parallel; returns the values row by row and
/// the summed ray counts.
fn for_pixels<T: Send + Copy + Default>(
    region: Region,
    f: impl Fn(u32, u32, &mut RayCounts) -> T + Sync,
) -> (Vec<T>, RayCounts) {
    let w = region.x1.saturating_sub(region.x0);
    let h = region.y1.saturating_sub(region.y0);
    let tiles_x = w.div_ceil(TILE);
    let tiles_y = h.div_ceil(TILE);
    let tiles: Vec<(u32, u32)> = (0..tiles_y)
        .flat_map(|ty| (0..tiles_x).map(move |tx| (tx, ty)))
        .collect();
    let done: Vec<(u32, u32, Vec<T>, RayCounts)> = tiles
        .par_iter()
        .map(|&(tx, ty)| {
            let mut counts = RayCounts::default();
            let (x0, y0) = (region.x0 + tx * TILE, region.y0 + ty * TILE);
            let (x1, y1) = ((x0 + TILE).min(region.x1), (y0 + TILE).min(region.y1));
            let mut out = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
            for y in y0..y1 {
                for x in x0..x1 {
                    out.push(f(x, y, &mut counts));
                }
            }
            (x0, y0, out, counts)
        })
        .collect();
    let mut image = vec![T::default(); (w * h) as usize];
    let mut counts = RayCounts::default();
    for (x0, y0, tile, c) in done {
        counts.add(&c);
        let tw = (x0 + TILE).min(region.x1) - x0;
        for (i, v) in tile.into_iter().enumerate() {
            let (x, y) = (x0 + i as u32 % tw, y0 + i as u32 / tw);
            image[((y - region.y0) * w + (x - region.x0)) as usize] = v;
        }
    }
    (image, counts)
}

/// Whitted-traces `region`. With `only_ray_traced`, a pixel whose primary hit is not a
/// [`Shading::RayTraced`] entity is `None` (the raster image keeps it); otherwise every
/// pixel gets a value.
pub fn render_whitted(
    scene: &TraceScene,
    view: &View,
    settings: &TraceSettings,
    region: Region,
    only_ray_traced: bool,
) -> (Vec<Option<Vec3>>, RayCounts) {
    let whitted = Whitted { scene, settings };
    let cone = view.cone();
    for_pixels(region, |x, y, counts| {
        let ray = view.ray(x as f32 + 0.5, y as f32 + 0.5);
        counts.primary += 1;
        if only_ray_traced {
            let hit = scene.intersect(&ray)?;
            if scene.instance(hit.instance).shading != Shading::RayTraced {
                return None;
            }
        }
        Some(whitted.radiance_in_cone(&ray, cone, counts))
    })
}

/// Path-traces the whole image with `settings.spp` samples per pixel, calling
/// `progress(samples_done, samples_total)` as rounds finish. Samples are jittered over the
/// pixel. The result does not depend on the number of threads: it is [`path_sum`] over every
/// sample, divided by their count.
pub fn render_path(
    scene: &TraceScene,
    view: &View,
    settings: &TraceSettings,
    progress: impl FnMut(u32, u32),
) -> (Vec<Vec3>, RayCounts) {
    let spp = settings.spp.max(1);
    let region = Region::full(view.width, view.height);
    let (sum, counts) = path_sum(scene, view, settings, region, 0..spp, progress);
    let inv = 1.0 / spp as f32;
    (sum.into_iter().map(|s| s * inv).collect(), counts)
}

/// The sum, per pixel of `region` (row by row), of path-traced samples `samples` (of
/// `settings.spp` in all: the ray cones are those of `spp` samples), added in the canonical
/// order of [`batches`](crate::batches): so a region's pixels are the whole image's, bit for
/// bit, and batches of samples that are pieces of the canonical tree add up to the whole
/// range's sum exactly. `progress(done, total)` hears each round.
pub fn path_sum(
    scene: &TraceScene,
    view: &View,
    settings: &TraceSettings,
    region: Region,
    samples: std::ops::Range<u32>,
    mut progress: impl FnMut(u32, u32),
) -> (Vec<Vec3>, RayCounts) {
    let mut counts = RayCounts::default();
    let total = samples.len() as u32;
    let mut done = 0u32;
    let sum = crate::batches::canonical_sum(samples, &mut |round| {
        let (part, c) = region_samples(scene, view, settings, region, round.clone());
        counts.add(&c);
        done += round.len() as u32;
        progress(done, total);
        part
    });
    let sum = sum.unwrap_or_else(|| vec![Vec3::ZERO; region.area() as usize]);
    (sum, counts)
}

/// The sum, per pixel of the whole image (row by row), of path-traced samples `samples` (of
/// `settings.spp` in all: the ray cones are those of `spp` samples), each pixel's added one
/// by one. Summing consecutive ranges and dividing by their count gives [`render_path`]'s
/// image with that many samples, within rounding ([`path_sum`] adds in the canonical order,
/// for bit-exact batches): this is how a window accumulates progressively.
pub fn path_samples(
    scene: &TraceScene,
    view: &View,
    settings: &TraceSettings,
    samples: std::ops::Range<u32>,
) -> (Vec<Vec3>, RayCounts) {
    region_samples(
        scene,
        view,
        settings,
        Region::full(view.width, view.height),
        samples,
    )
}

/// [`path_samples`] over the pixels of `region`, each pixel's samples added one by one.
fn region_samples(
    scene: &TraceScene,
    view: &View,
    settings: &TraceSettings,
    region: Region,
    samples: std::ops::Range<u32>,
) -> (Vec<Vec3>, RayCounts) {
    let tracer = PathTracer { scene, settings };
    let cone = view.cone_per_sample(settings.spp.max(1));
    for_pixels(region, |x, y, counts| {
        let pixel = (y as u64) * view.width as u64 + x as u64;
        let mut acc = Vec3::ZERO;
        for s in samples.clone() {
            acc += match settings.sampler {
                Sampling::Independent => {
                    let mut rng = Rng::new(
                        settings.seed ^ ((s as u64) << 32).wrapping_mul(0x9e37_79b9_7f4a_7c15),
                        pixel,
                    );
                    path_sample(&tracer, view, cone, (x, y), &mut rng, counts)
                }
                Sampling::Sobol => {
                    let mut sobol = Sobol::new(settings.seed, pixel, s);
                    path_sample(&tracer, view, cone, (x, y), &mut sobol, counts)
                }
            };
        }
        acc
    })
}

/// One path-traced sample of pixel `(x, y)`, jittered over it by the sampler's first pair.
#[inline]
fn path_sample(
    tracer: &PathTracer<'_>,
    view: &View,
    cone: RayCone,
    (x, y): (u32, u32),
    sampler: &mut impl Sampler,
    counts: &mut RayCounts,
) -> Vec3 {
    let [jx, jy] = sampler.next_2d();
    let ray = view.ray(x as f32 + jx, y as f32 + jy);
    counts.primary += 1;
    tracer.radiance_in_cone(&ray, cone, sampler, counts)
}
