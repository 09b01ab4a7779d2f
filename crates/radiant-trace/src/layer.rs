//! A Whitted-traced layer kept between frames: each pixel's value and the rays behind it, so
//! that a later frame re-traces only the pixels whose rays reach something that changed.
//!
//! A pixel's value is a function of the rays it cast: where each went, what it hit, and the
//! lights and materials there. If no segment of those rays meets a box that holds everything
//! that changed (each changed instance's world bounds before and after,
//! [`SceneCache::changed`](crate::SceneCache::changed)), every ray would go as it went and hit
//! what it hit, so the value is the same. The camera, the lights, the emitters and the settings
//! are not boxes: when one of them changes, the caller traces the layer anew.

use glam::Vec3;
use radiant_scene::{Aabb, Shading};
use rayon::prelude::*;

use crate::integrator::{RayCounts, TraceSettings, Whitted};
use crate::render::{Region, View};
use crate::scene::TraceScene;

/// The part of a ray that was cast: from `o` along `d` up to parameter `t` (infinite for a
/// ray that left the scene, or a shadow ray towards a directional light).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Origin.
    pub o: Vec3,
    /// Direction (not necessarily unit).
    pub d: Vec3,
    /// How far along `d` the ray went.
    pub t: f32,
}

impl Segment {
    /// Whether the segment meets box `b` (widened by a relative 10⁻⁴, so a ray that ended on
    /// the box's surface meets it). Conservative: a NaN segment meets every box.
    pub fn meets(&self, b: &Aabb) -> bool {
        if b.is_empty() {
            return false;
        }
        let pad = (b.max - b.min)
            .max_element()
            .max(b.max.abs().max(b.min.abs()).max_element())
            * 1e-4;
        let (min, max) = (b.min - Vec3::splat(pad), b.max + Vec3::splat(pad));
        let (mut t0, mut t1) = (0.0f32, self.t);
        for a in 0..3 {
            let (o, d) = (self.o[a], self.d[a]);
            if !(o.is_finite() && d.is_finite()) {
                return true;
            }
            if d == 0.0 {
                if o < min[a] || o > max[a] {
                    return false;
                }
                continue;
            }
            let (mut near, mut far) = ((min[a] - o) / d, (max[a] - o) / d);
            if near > far {
                std::mem::swap(&mut near, &mut far);
            }
            t0 = t0.max(near);
            t1 = t1.min(far);
            if t0 > t1 {
                return false;
            }
        }
        true
    }
}

/// Boxes widened once, for testing many segments against them as fast as a frame needs
/// ([`Segment::meets`] is the reference it agrees with).
#[derive(Clone, Debug)]
pub struct Boxes {
    min: Vec<Vec3>,
    max: Vec<Vec3>,
}

impl Boxes {
    /// `boxes`, each widened as [`Segment::meets`] widens it; empty ones dropped.
    pub fn new(boxes: &[Aabb]) -> Self {
        let (mut min, mut max) = (Vec::new(), Vec::new());
        for b in boxes.iter().filter(|b| !b.is_empty()) {
            let pad = (b.max - b.min)
                .max_element()
                .max(b.max.abs().max(b.min.abs()).max_element())
                * 1e-4;
            min.push(b.min - Vec3::splat(pad));
            max.push(b.max + Vec3::splat(pad));
        }
        Self { min, max }
    }

    /// Whether `s` meets any of the boxes: the slab test, with the direction inverted once
    /// per segment. An axis the segment is parallel to gives infinite slab distances, which
    /// keep it out exactly when it lies outside that slab.
    pub fn any_met_by(&self, s: &Segment) -> bool {
        if self.min.is_empty() {
            return false;
        }
        if !(s.o.is_finite() && s.d.is_finite()) || s.t.is_nan() {
            return true;
        }
        let inv = s.d.recip();
        self.min.iter().zip(&self.max).any(|(&lo, &hi)| {
            let a = (lo - s.o) * inv;
            let b = (hi - s.o) * inv;
            // NaN (an origin on a slab's plane, parallel to it) is ignored by min and max:
            // the segment then counts as inside that slab, which can only over-report.
            let near = a.min(b).max_element().max(0.0);
            let far = a.max(b).min_element().min(s.t);
            near <= far
        })
    }
}

/// A Whitted-traced region kept between frames: per pixel, `None` where the nearest hit is not
/// ray-traced (the raster image keeps it) or the radiance, and the segments of every ray the
/// pixel cast.
#[derive(Clone, Debug)]
pub struct TracedLayer {
    region: Region,
    pixels: Vec<Option<Vec3>>,
    /// Pixel `i`'s segments are `segments[starts[i]..starts[i + 1]]`.
    starts: Vec<u32>,
    segments: Vec<Segment>,
}

/// What [`TracedLayer::trace`] and [`TracedLayer::retrace`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LayerStats {
    /// Rays cast.
    pub rays: RayCounts,
    /// Pixels traced.
    pub traced: u64,
    /// Pixels whose value (and rays) came from the layer before.
    pub kept: u64,
}

/// One tile's pixels, in row order: values, segment counts and the segments.
struct Tile {
    x0: u32,
    y0: u32,
    width: u32,
    pixels: Vec<Option<Vec3>>,
    lens: Vec<u32>,
    segments: Vec<Segment>,
    stats: LayerStats,
}

const TILE: u32 = 16;

impl TracedLayer {
    /// Traces every pixel of `region`, as [`render_whitted`](crate::render_whitted) with
    /// `only_ray_traced`, recording each pixel's rays.
    pub fn trace(
        scene: &TraceScene,
        view: &View,
        settings: &TraceSettings,
        region: Region,
    ) -> (Self, LayerStats) {
        Self::build(scene, view, settings, region, |_, _| None)
    }

    /// The layer for `region` in a frame whose scene differs from this layer's only inside the
    /// boxes `changed` (same camera, lights, emitters and settings): a pixel this layer holds
    /// whose segments all miss every box keeps its value; every other pixel is traced.
    pub fn retrace(
        &self,
        scene: &TraceScene,
        view: &View,
        settings: &TraceSettings,
        region: Region,
        changed: &[Aabb],
    ) -> (Self, LayerStats) {
        let boxes = Boxes::new(changed);
        Self::build(scene, view, settings, region, |x, y| {
            let i = self.index(x, y)?;
            let segments = self.segments_of(i);
            (!segments.iter().any(|s| boxes.any_met_by(s))).then(|| (self.pixels[i], segments))
        })
    }

    /// The region the layer covers.
    pub fn region(&self) -> Region {
        self.region
    }

    /// The pixels of [`region`](Self::region), row by row: the radiance where the nearest hit
    /// is ray-traced, `None` elsewhere.
    pub fn pixels(&self) -> &[Option<Vec3>] {
        &self.pixels
    }

    /// How many ray segments the layer holds (28 bytes each).
    pub fn segments(&self) -> usize {
        self.segments.len()
    }

    fn index(&self, x: u32, y: u32) -> Option<usize> {
        let r = self.region;
        (x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1)
            .then(|| ((y - r.y0) * (r.x1 - r.x0) + (x - r.x0)) as usize)
    }

    fn segments_of(&self, i: usize) -> &[Segment] {
        &self.segments[self.starts[i] as usize..self.starts[i + 1] as usize]
    }

    /// Every pixel of `region`: `keep(x, y)`'s value and segments where it has them, traced
    /// otherwise; tiles in parallel.
    fn build<'k>(
        scene: &TraceScene,
        view: &View,
        settings: &TraceSettings,
        region: Region,
        keep: impl Fn(u32, u32) -> Option<(Option<Vec3>, &'k [Segment])> + Sync,
    ) -> (Self, LayerStats) {
        let whitted = Whitted { scene, settings };
        let cone = view.cone();
        let w = region.x1.saturating_sub(region.x0);
        let h = region.y1.saturating_sub(region.y0);
        let tiles: Vec<(u32, u32)> = (0..h.div_ceil(TILE))
            .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx, ty)))
            .collect();
        let done: Vec<Tile> = tiles
            .par_iter()
            .map(|&(tx, ty)| {
                let (x0, y0) = (region.x0 + tx * TILE, region.y0 + ty * TILE);
                let (x1, y1) = ((x0 + TILE).min(region.x1), (y0 + TILE).min(region.y1));
                let mut tile = Tile {
                    x0,
                    y0,
                    width: x1 - x0,
                    pixels: Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize),
                    lens: Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize),
                    segments: Vec::new(),
                    stats: LayerStats::default(),
                };
                for y in y0..y1 {
                    for x in x0..x1 {
                        let before = tile.segments.len();
                        let value = match keep(x, y) {
                            Some((value, segments)) => {
                                tile.stats.kept += 1;
                                tile.segments.extend_from_slice(segments);
                                value
                            }
                            None => {
                                tile.stats.traced += 1;
                                trace_pixel(
                                    &whitted,
                                    view,
                                    cone,
                                    (x, y),
                                    &mut tile.stats.rays,
                                    &mut tile.segments,
                                )
                            }
                        };
                        tile.pixels.push(value);
                        tile.lens.push((tile.segments.len() - before) as u32);
                    }
                }
                tile
            })
            .collect();
        let mut layer = TracedLayer {
            region,
            pixels: vec![None; (w * h) as usize],
            starts: vec![0; (w * h) as usize + 1],
            segments: Vec::with_capacity(done.iter().map(|t| t.segments.len()).sum()),
        };
        let mut stats = LayerStats::default();
        // Lengths first, in row order, then the segments in that order.
        let mut at = vec![(0u32, 0u32); (w * h) as usize];
        for (ti, t) in done.iter().enumerate() {
            let mut offset = 0u32;
            for (i, (&value, &len)) in t.pixels.iter().zip(&t.lens).enumerate() {
                let (x, y) = (t.x0 + i as u32 % t.width, t.y0 + i as u32 / t.width);
                let j = ((y - region.y0) * w + (x - region.x0)) as usize;
                layer.pixels[j] = value;
                layer.starts[j + 1] = len;
                at[j] = (ti as u32, offset);
                offset += len;
            }
            stats.rays.add(&t.stats.rays);
            stats.traced += t.stats.traced;
            stats.kept += t.stats.kept;
        }
        for (j, &(ti, offset)) in at.iter().enumerate() {
            let len = layer.starts[j + 1];
            let segs = &done[ti as usize].segments[offset as usize..(offset + len) as usize];
            layer.segments.extend_from_slice(segs);
            layer.starts[j + 1] = layer.starts[j] + len;
        }
        (layer, stats)
    }
}

/// One pixel of the layer: `None` where the primary hit is not ray-traced, its segment noted
/// all the same (something may come between later).
fn trace_pixel(
    whitted: &Whitted<'_>,
    view: &View,
    cone: crate::RayCone,
    (x, y): (u32, u32),
    counts: &mut RayCounts,
    segments: &mut Vec<Segment>,
) -> Option<Vec3> {
    let ray = view.ray(x as f32 + 0.5, y as f32 + 0.5);
    counts.primary += 1;
    let hit = whitted.scene.intersect(&ray);
    let traced =
        hit.is_some_and(|h| whitted.scene.instance(h.instance).shading == Shading::RayTraced);
    if !traced {
        segments.push(Segment {
            o: ray.o,
            d: ray.d,
            t: hit.map_or(ray.t_max, |h| h.t),
        });
        return None;
    }
    Some(whitted.radiance_recorded(&ray, cone, counts, segments))
}
