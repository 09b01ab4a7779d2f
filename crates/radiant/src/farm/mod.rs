//! Past one machine: a frame split into tiles and sample batches that run as separate
//! processes (array tasks on Slurm, tasks of an Open Job Description job) and merge back to
//! the single render's every bit.
//!
//! - A [`Part`] is a region of the frame and a range of its samples.
//!   [`Renderer::render_part`](crate::Renderer::render_part) renders it; [`tile`] says which
//!   region tile `K` of `N` is: **bands** of whole rows, as even as the height allows. Bands,
//!   not a grid: an OpenEXR data window is a rectangle and a scanline file stores rows, so a
//!   band is one contiguous run of the file; every band sees the whole width, so a scene whose
//!   cost changes from left to right (a bright window, a glass) is shared evenly, and only a
//!   change from top to bottom (sky above, detail below) is not.
//! - [`part_file`] writes a part as OpenEXR: its pixels as the data window, the whole frame
//!   as the display window, and in the header what a merge must check (the scene's content
//!   hash, the render settings, the tile, the samples).
//! - [`merge()`] reads parts back, checks that they belong together and cover the frame exactly
//!   once, and composes them: tiles by placing their pixels, sample batches by adding their
//!   sums in the path tracer's canonical order ([`radiant_trace::batches`]).
//!
//! Why the merge is exact: every pixel of a tile is computed as in the whole frame (its own
//! sample streams, the same ray, the same order of additions), and the raster passes draw the
//! whole frame and keep the tile. Sample batches that are pieces of the canonical tree (such
//! as `0..128` and `128..256`, or four batches of 256) merge exactly when each holds a power
//! of two of samples (its mean is its sum scaled by a power of two, which is exact); other
//! batches merge within [`radiant_trace::batches::regrouping_bound`].

use std::ops::Range;

use radiant_scene::Region;

pub mod hash;
pub mod merge;
pub mod part_file;

pub use hash::content_hash;
pub use merge::{MergeError, Merged, merge};
pub use part_file::{PartFile, PartHeader, read_part, write_part};

/// A part of a frame of size `frame`: the pixels of `region`, and for the path tracer the
/// samples `samples` of each (of the frame's `spp`; other passes ignore them).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Part {
    /// The whole frame's size.
    pub frame: (u32, u32),
    /// The pixels.
    pub region: Region,
    /// The samples, for the path tracer.
    pub samples: Range<u32>,
}

impl Part {
    /// The whole `(width, height)` frame with samples `0..spp`.
    pub fn whole(width: u32, height: u32, spp: u32) -> Self {
        Self {
            frame: (width, height),
            region: Region::full(width, height),
            samples: 0..spp,
        }
    }
}

/// Tile `k` (from 0) of `n` of a `(width, height)` frame: rows `[k·H/N, (k+1)·H/N)`, so the
/// bands' heights differ by one row at most. `None` if `k ≥ n`, or `n` is 0 or more than the
/// frame's rows.
pub fn tile(k: u32, n: u32, (width, height): (u32, u32)) -> Option<Region> {
    if n == 0 || k >= n || n > height || width == 0 {
        return None;
    }
    let row = |i: u32| (i as u64 * height as u64 / n as u64) as u32;
    Some(Region {
        x0: 0,
        y0: row(k),
        x1: width,
        y1: row(k + 1),
    })
}

/// `K/N` (a tile of a split), as the command line writes it.
pub fn parse_tile(s: &str) -> Result<(u32, u32), String> {
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("`{s}` is not K/N (tile K, from 0, of N)"))?;
    let k: u32 = k
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: the tile `{k}` is not a whole number"))?;
    let n: u32 = n
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: the count `{n}` is not a whole number"))?;
    if n == 0 || k >= n {
        return Err(format!(
            "`{s}`: the tile must be from 0 to N − 1, and N at least 1"
        ));
    }
    Ok((k, n))
}

/// `A..B` (a half-open range of whole numbers, `A < B`), as the command line writes samples
/// and frames.
pub fn parse_range(s: &str) -> Result<Range<u32>, String> {
    let (a, b) = s
        .split_once("..")
        .ok_or_else(|| format!("`{s}` is not A..B (from A up to, not including, B)"))?;
    let parse = |x: &str| {
        x.trim()
            .parse::<u32>()
            .map_err(|_| format!("`{s}`: `{x}` is not a whole number"))
    };
    let (a, b) = (parse(a)?, parse(b)?);
    if a >= b {
        return Err(format!("`{s}`: the range is empty (A must be below B)"));
    }
    Ok(a..b)
}

/// `name` with its run of `#` replaced by `frame`, zero-padded to the run's length
/// (`out_####.exr` → `out_0012.exr`); a name without `#` gets `_NNNN` before its extension.
pub fn frame_path(name: &std::path::Path, frame: u32) -> std::path::PathBuf {
    let s = name.to_string_lossy();
    if let Some(start) = s.find('#') {
        let len = s[start..].chars().take_while(|&c| c == '#').count();
        let digits = format!("{frame:0len$}");
        return std::path::PathBuf::from(format!("{}{}{}", &s[..start], digits, &s[start + len..]));
    }
    let stem = name
        .file_stem()
        .map(|x| x.to_string_lossy())
        .unwrap_or_default();
    let ext = name
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    name.with_file_name(format!("{stem}_{frame:04}{ext}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_cover_the_frame_once() {
        for (w, h) in [(64, 48), (7, 5), (1920, 1080), (3, 1000)] {
            for n in [1u32, 2, 3, 4, 7, 8, 16] {
                if n > h {
                    assert_eq!(tile(0, n, (w, h)), None);
                    continue;
                }
                let mut next = 0;
                for k in 0..n {
                    let r = tile(k, n, (w, h)).expect("a tile");
                    assert_eq!((r.x0, r.x1, r.y0), (0, w, next), "{w}×{h}, {k}/{n}");
                    assert!(r.y1 > r.y0);
                    assert!(r.height() <= h.div_ceil(n) && r.height() >= h / n);
                    next = r.y1;
                }
                assert_eq!(next, h);
                assert_eq!(tile(n, n, (w, h)), None);
            }
        }
    }

    #[test]
    fn the_command_line_forms_parse_or_say_why_not() {
        assert_eq!(parse_tile("2/8"), Ok((2, 8)));
        for bad in ["8/8", "1/0", "a/2", "3", "-1/4"] {
            assert!(parse_tile(bad).is_err(), "{bad}");
        }
        assert_eq!(parse_range("128..256"), Ok(128..256));
        for bad in ["5..5", "9..2", "1-4", "..4", "x..3"] {
            assert!(parse_range(bad).is_err(), "{bad}");
        }
        let p = std::path::Path::new;
        assert_eq!(frame_path(p("out_####.exr"), 12), p("out_0012.exr"));
        assert_eq!(frame_path(p("dir/f##.png"), 7), p("dir/f07.png"));
        assert_eq!(frame_path(p("dir/f.exr"), 3), p("dir/f_0003.exr"));
    }
}
