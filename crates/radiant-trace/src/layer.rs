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

use crate::bvh::{Bvh, PrimBounds};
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
    /// Over more than [`Boxes::LINEAR`] boxes, a hierarchy (its leaves' slots index `min`
    /// and `max` through `order`).
    bvh: Option<Bvh>,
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
        let bvh = (min.len() > Self::LINEAR).then(|| {
            let prims: Vec<PrimBounds> = min
                .iter()
                .zip(&max)
                .map(|(&min, &max)| PrimBounds { min, max })
                .collect();
            Bvh::build(&prims)
        });
        Self { min, max, bvh }
    }

    /// Up to this many boxes are tested one by one; more go through a hierarchy (a frame in
    /// which 10 000 entities move has 20 000).
    pub const LINEAR: usize = 8;

    /// How many boxes there are.
    pub fn len(&self) -> usize {
        self.min.len()
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.min.is_empty()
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
        // NaN (an origin on a slab's plane, parallel to it) is ignored by min and max: the
        // segment then counts as inside that slab, which can only over-report.
        let meets = |i: usize| {
            let a = (self.min[i] - s.o) * inv;
            let b = (self.max[i] - s.o) * inv;
            let near = a.min(b).max_element().max(0.0);
            let far = a.max(b).min_element().min(s.t);
            near <= far
        };
        let Some(bvh) = &self.bvh else {
            return (0..self.min.len()).any(meets);
        };
        let mut found = false;
        // The hierarchy's slab tests only ever widen a box (pbrt's rounding margin), so no
        // box the test above would meet is skipped.
        let mut t_max = if s.t.is_finite() { s.t } else { f32::MAX };
        bvh.traverse(s.o, inv, &mut t_max, |first, count, _| {
            found = bvh.order[first..first + count]
                .iter()
                .any(|&i| meets(i as usize));
            found
        });
        found
    }
}

/// A Whitted-traced region kept between frames: per pixel, `None` where the nearest hit is not
/// ray-traced (the raster image keeps it) or the radiance, and the segments of every ray the
/// pixel cast. Kept as the 16 × 16 tiles it was traced in, so that a tile nothing reaches
/// is carried over whole.
#[derive(Clone, Debug)]
pub struct TracedLayer {
    region: Region,
    /// Tiles in row order, `tiles_x` a row.
    tiles: Vec<Tile>,
    tiles_x: u32,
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

/// One tile's pixels, in row order, and their segments: pixel `i`'s are
/// `segments[starts[i]..starts[i + 1]]`.
#[derive(Clone, Debug)]
struct Tile {
    x0: u32,
    y0: u32,
    width: u32,
    height: u32,
    pixels: Vec<Option<Vec3>>,
    starts: Vec<u32>,
    segments: Vec<Segment>,
}

impl Tile {
    fn segments_of(&self, i: usize) -> &[Segment] {
        &self.segments[self.starts[i] as usize..self.starts[i + 1] as usize]
    }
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
        Self::build(scene, view, settings, region, None)
    }

    /// The layer for `region` in a frame whose scene differs from this layer's only inside the
    /// boxes `changed` (same camera, lights, emitters and settings): a pixel this layer holds
    /// whose segments all miss every box keeps its value; every other pixel is traced. With
    /// nothing changed and the same region, the layer is returned as it is.
    pub fn retrace(
        self,
        scene: &TraceScene,
        view: &View,
        settings: &TraceSettings,
        region: Region,
        changed: &[Aabb],
    ) -> (Self, LayerStats) {
        let boxes = Boxes::new(changed);
        if boxes.is_empty() && region == self.region {
            let stats = LayerStats {
                kept: region.area(),
                ..LayerStats::default()
            };
            return (self, stats);
        }
        Self::build(scene, view, settings, region, Some((&self, &boxes)))
    }

    /// The region the layer covers.
    pub fn region(&self) -> Region {
        self.region
    }

    /// The pixels of [`region`](Self::region), row by row: the radiance where the nearest hit
    /// is ray-traced, `None` elsewhere.
    pub fn pixels(&self) -> Vec<Option<Vec3>> {
        let r = self.region;
        let w = r.x1.saturating_sub(r.x0);
        let mut out = vec![None; r.area() as usize];
        for t in &self.tiles {
            for (row, chunk) in t.pixels.chunks(t.width as usize).enumerate() {
                let at = ((t.y0 - r.y0 + row as u32) * w + (t.x0 - r.x0)) as usize;
                out[at..at + chunk.len()].copy_from_slice(chunk);
            }
        }
        out
    }

    /// How many ray segments the layer holds (28 bytes each).
    pub fn segments(&self) -> usize {
        self.tiles.iter().map(|t| t.segments.len()).sum()
    }

    /// The tile holding pixel `(x, y)`, and the pixel's index in it.
    fn at(&self, x: u32, y: u32) -> Option<(&Tile, usize)> {
        let r = self.region;
        if x < r.x0 || x >= r.x1 || y < r.y0 || y >= r.y1 {
            return None;
        }
        let (tx, ty) = ((x - r.x0) / TILE, (y - r.y0) / TILE);
        let t = &self.tiles[(ty * self.tiles_x + tx) as usize];
        Some((t, ((y - t.y0) * t.width + (x - t.x0)) as usize))
    }

    /// Every pixel of `region`, tiles in parallel: with `before`, a tile of the old layer at
    /// the same place whose segments all miss the boxes is carried over whole, and a pixel
    /// whose segments miss them keeps its value; everything else is traced.
    fn build(
        scene: &TraceScene,
        view: &View,
        settings: &TraceSettings,
        region: Region,
        before: Option<(&TracedLayer, &Boxes)>,
    ) -> (Self, LayerStats) {
        let whitted = Whitted { scene, settings };
        let cone = view.cone();
        let w = region.x1.saturating_sub(region.x0);
        let h = region.y1.saturating_sub(region.y0);
        let tiles_x = w.div_ceil(TILE);
        let places: Vec<(u32, u32)> = (0..h.div_ceil(TILE))
            .flat_map(|ty| (0..tiles_x).map(move |tx| (tx, ty)))
            .collect();
        let done: Vec<(Tile, LayerStats)> = places
            .par_iter()
            .map(|&(tx, ty)| {
                let (x0, y0) = (region.x0 + tx * TILE, region.y0 + ty * TILE);
                let (x1, y1) = ((x0 + TILE).min(region.x1), (y0 + TILE).min(region.y1));
                let (width, height) = (x1 - x0, y1 - y0);
                let area = (width * height) as usize;
                let mut stats = LayerStats::default();
                // The old tile at the same place, if nothing in it is reached: as it is.
                if let Some((old, boxes)) = before
                    && let Some((t, 0)) = old.at(x0, y0)
                    && (t.x0, t.y0, t.width, t.height) == (x0, y0, width, height)
                    && !t.segments.iter().any(|s| boxes.any_met_by(s))
                {
                    stats.kept = area as u64;
                    return (t.clone(), stats);
                }
                let mut tile = Tile {
                    x0,
                    y0,
                    width,
                    height,
                    pixels: Vec::with_capacity(area),
                    starts: Vec::with_capacity(area + 1),
                    segments: Vec::new(),
                };
                tile.starts.push(0);
                for y in y0..y1 {
                    for x in x0..x1 {
                        let kept = before.and_then(|(old, boxes)| {
                            let (t, i) = old.at(x, y)?;
                            let segments = t.segments_of(i);
                            (!segments.iter().any(|s| boxes.any_met_by(s)))
                                .then(|| (t.pixels[i], segments))
                        });
                        let value = match kept {
                            Some((value, segments)) => {
                                stats.kept += 1;
                                tile.segments.extend_from_slice(segments);
                                value
                            }
                            None => {
                                stats.traced += 1;
                                trace_pixel(
                                    &whitted,
                                    view,
                                    cone,
                                    (x, y),
                                    &mut stats.rays,
                                    &mut tile.segments,
                                )
                            }
                        };
                        tile.pixels.push(value);
                        tile.starts.push(tile.segments.len() as u32);
                    }
                }
                (tile, stats)
            })
            .collect();
        let mut stats = LayerStats::default();
        let mut tiles = Vec::with_capacity(done.len());
        for (t, s) in done {
            stats.rays.add(&s.rays);
            stats.traced += s.traced;
            stats.kept += s.kept;
            tiles.push(t);
        }
        let layer = TracedLayer {
            region,
            tiles,
            tiles_x,
        };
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
