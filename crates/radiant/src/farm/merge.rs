//! `radiant merge`: parts back into a frame, refusing any set that does not make exactly one.

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::PathBuf;

use glam::Vec3;
use image::Rgba32FImage;
use radiant_scene::Region;
use radiant_trace::batches;

use super::part_file::{PartFile, read_part};

/// Why a set of parts was refused: each message names the files and what differs.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct MergeError(pub String);

/// A merged frame.
#[derive(Debug)]
pub struct Merged {
    /// The frame.
    pub image: Rgba32FImage,
    /// The samples of each pixel it holds.
    pub samples: Range<u32>,
    /// How many tiles, and how many parts in all.
    pub tiles: usize,
    /// How many parts were read.
    pub parts: usize,
    /// Whether the sample batches were put together exactly (always so for tiles alone);
    /// otherwise within [`batches::regrouping_bound`].
    pub exact: bool,
    /// The shared header's settings line.
    pub settings: String,
}

/// Reads the parts at `paths` and merges them. It checks that they agree (frame size, scene
/// hash, settings), that their tiles cover the frame exactly once, and that each tile's
/// sample batches cover the same samples without a gap or an overlap; then places the tiles
/// and adds each tile's batches in the path tracer's canonical order, weighted by their
/// sample counts.
pub fn merge(paths: &[PathBuf]) -> Result<Merged, MergeError> {
    if paths.is_empty() {
        return Err(MergeError("no parts to merge".into()));
    }
    let parts: Vec<PartFile> = paths
        .iter()
        .map(|p| read_part(p).map_err(MergeError))
        .collect::<Result<_, _>>()?;
    agree(&parts)?;
    let (w, h) = parts[0].header.frame;
    // Tiles by region, in the order of their rows.
    let mut tiles: BTreeMap<(u32, u32, u32, u32), Vec<usize>> = BTreeMap::new();
    for (i, p) in parts.iter().enumerate() {
        let r = p.header.region;
        tiles.entry((r.y0, r.x0, r.y1, r.x1)).or_default().push(i);
    }
    cover(&parts, &tiles, (w, h))?;
    let mut image = Rgba32FImage::new(w, h);
    let mut union: Option<(Range<u32>, usize)> = None;
    let mut exact = true;
    for members in tiles.values() {
        let samples = batch_union(&parts, members)?;
        match &union {
            None => union = Some((samples.clone(), members[0])),
            Some((u, first)) if *u != samples => {
                return Err(MergeError(format!(
                    "{} holds samples {}..{} of its pixels but {} holds {}..{}: every tile needs the same samples",
                    parts[*first].path.display(),
                    u.start,
                    u.end,
                    parts[members[0]].path.display(),
                    samples.start,
                    samples.end
                )));
            }
            Some(_) => {}
        }
        let (pixels, tile_exact) = compose(&parts, members);
        exact &= tile_exact;
        let r = parts[members[0]].header.region;
        for (x, y, p) in pixels.enumerate_pixels() {
            image.put_pixel(r.x0 + x, r.y0 + y, *p);
        }
    }
    Ok(Merged {
        image,
        samples: union.map_or(0..1, |u| u.0),
        tiles: tiles.len(),
        parts: parts.len(),
        exact,
        settings: parts[0].header.settings.clone(),
    })
}

/// Every part has the first one's frame size, scene and settings.
fn agree(parts: &[PartFile]) -> Result<(), MergeError> {
    let first = &parts[0];
    for p in &parts[1..] {
        let differ = |what: &str, a: &str, b: &str| {
            MergeError(format!(
                "{} and {} differ in their {what}: `{a}` and `{b}`",
                first.path.display(),
                p.path.display()
            ))
        };
        let (a, b) = (first.header.frame, p.header.frame);
        if a != b {
            return Err(differ(
                "frame size",
                &format!("{}×{}", a.0, a.1),
                &format!("{}×{}", b.0, b.1),
            ));
        }
        if first.header.scene != p.header.scene {
            return Err(differ(
                "scene (content hash: another scene, or the files changed between the tasks)",
                &first.header.scene,
                &p.header.scene,
            ));
        }
        if first.header.settings != p.header.settings {
            let (a, b) = (&first.header.settings, &p.header.settings);
            // Name the first setting that differs.
            let field = a
                .split(' ')
                .zip(b.split(' '))
                .find(|(x, y)| x != y)
                .map_or((a.as_str(), b.as_str()), |f| f);
            return Err(differ("render settings", field.0, field.1));
        }
    }
    Ok(())
}

/// The tiles cover the `(w, h)` frame exactly once.
fn cover(
    parts: &[PartFile],
    tiles: &BTreeMap<(u32, u32, u32, u32), Vec<usize>>,
    (w, h): (u32, u32),
) -> Result<(), MergeError> {
    let regions: Vec<(Region, usize)> = tiles
        .values()
        .map(|m| (parts[m[0]].header.region, m[0]))
        .collect();
    for (i, (a, pa)) in regions.iter().enumerate() {
        for (b, pb) in &regions[i + 1..] {
            let (x0, y0) = (a.x0.max(b.x0), a.y0.max(b.y0));
            let (x1, y1) = (a.x1.min(b.x1), a.y1.min(b.y1));
            if x0 < x1 && y0 < y1 {
                return Err(MergeError(format!(
                    "{} and {} overlap: both hold pixels {x0}..{x1} × rows {y0}..{y1}",
                    parts[*pa].path.display(),
                    parts[*pb].path.display()
                )));
            }
        }
    }
    let covered: u64 = regions.iter().map(|(r, _)| r.area()).sum();
    if covered != w as u64 * h as u64 {
        // Name the first row with a pixel in no part.
        let row = (0..h)
            .find(|&y| {
                let mut xs: Vec<(u32, u32)> = regions
                    .iter()
                    .filter(|(r, _)| r.y0 <= y && y < r.y1)
                    .map(|(r, _)| (r.x0, r.x1))
                    .collect();
                xs.sort();
                let mut at = 0;
                for (a, b) in xs {
                    if a > at {
                        return true;
                    }
                    at = at.max(b);
                }
                at < w
            })
            .unwrap_or(0);
        return Err(MergeError(format!(
            "the parts leave a gap: {covered} of the {w}×{h} frame's {} pixels are covered, and row {row} is not whole (is a tile missing?)",
            w as u64 * h as u64
        )));
    }
    Ok(())
}

/// The samples a tile's batches hold together, refusing gaps and overlaps.
fn batch_union(parts: &[PartFile], members: &[usize]) -> Result<Range<u32>, MergeError> {
    let mut sorted: Vec<usize> = members.to_vec();
    sorted.sort_by_key(|&i| parts[i].header.samples.start);
    for pair in sorted.windows(2) {
        let (a, b) = (&parts[pair[0]], &parts[pair[1]]);
        let (ra, rb) = (&a.header.samples, &b.header.samples);
        if rb.start < ra.end {
            return Err(MergeError(format!(
                "{} (samples {}..{}) and {} (samples {}..{}) overlap: a sample would count twice",
                a.path.display(),
                ra.start,
                ra.end,
                b.path.display(),
                rb.start,
                rb.end
            )));
        }
        if rb.start > ra.end {
            return Err(MergeError(format!(
                "samples {}..{} are missing between {} and {}",
                ra.end,
                rb.start,
                a.path.display(),
                b.path.display()
            )));
        }
    }
    let first = &parts[sorted[0]].header.samples;
    let last = &parts[sorted[sorted.len() - 1]].header.samples;
    Ok(first.start..last.end)
}

/// A tile's batches as one image: a lone part as it is; several as the mean of their sums
/// added in the canonical order (exact where each batch is a tree piece of a power of two
/// of samples, so that its mean times its count is its sum exactly).
fn compose(parts: &[PartFile], members: &[usize]) -> (Rgba32FImage, bool) {
    if let [only] = members {
        return (parts[*only].pixels.clone(), true);
    }
    let batches: Vec<(Range<u32>, Vec<Vec3>)> = members
        .iter()
        .map(|&i| {
            let p = &parts[i];
            let n = p.header.samples.len() as f32;
            let sums = p
                .pixels
                .pixels()
                .map(|px| Vec3::new(px.0[0], px.0[1], px.0[2]) * n)
                .collect();
            (p.header.samples.clone(), sums)
        })
        .collect();
    let powers = members
        .iter()
        .all(|&i| (parts[i].header.samples.len() as u32).is_power_of_two());
    let first = &parts[members[0]].pixels;
    let (range, sum, exact) = batches::combine(batches).expect("at least one batch");
    let inv = 1.0 / range.len() as f32;
    let mut out = Rgba32FImage::new(first.width(), first.height());
    for ((p, s), a) in out.pixels_mut().zip(sum).zip(first.pixels()) {
        let m = s * inv;
        p.0 = [m.x, m.y, m.z, a.0[3]];
    }
    (out, exact && powers)
}
