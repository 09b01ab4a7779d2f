//! A part of a frame as an OpenEXR file: the part's pixels (linear RGBA, 32-bit float,
//! lossless) as the data window, the whole frame as the display window, and string
//! attributes saying what a merge checks.

use std::path::{Path, PathBuf};

use exr::prelude::*;
use image::Rgba32FImage;
use radiant_scene::Region;

/// What a part's header records.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PartHeader {
    /// The frame's size.
    pub frame: (u32, u32),
    /// The pixels of the part.
    pub region: Region,
    /// `K/N` if it is tile K of N (`None`: the whole frame).
    pub tile: Option<(u32, u32)>,
    /// The samples of each pixel it holds (`0..1` for passes without samples).
    pub samples: std::ops::Range<u32>,
    /// The scene's content hash ([`content_hash`](super::content_hash)), in hexadecimal.
    pub scene: String,
    /// The render settings, in one canonical line (pass, samples a pixel, depth, seed, …):
    /// what must agree between parts.
    pub settings: String,
}

/// A part read back: its header and its pixels (the region's size).
#[derive(Clone, Debug)]
pub struct PartFile {
    /// Where it was read from.
    pub path: PathBuf,
    /// Its header.
    pub header: PartHeader,
    /// Its pixels.
    pub pixels: Rgba32FImage,
}

/// The one header attribute a part adds: one `key=value` line for each of [`SCENE`],
/// [`TILE`], [`SAMPLES`] and [`SETTINGS`]. One attribute, not four: the exr crate keeps
/// custom attributes in a hash map, whose order (and so the file's bytes) would change from
/// run to run.
const ATTRIBUTE: &str = "radiant.part";
/// The most pixels a part or its frame may declare: 2²⁷ (a 16k × 8k frame), 2 GiB as f32 RGBA.
const MAX_PIXELS: u64 = 1 << 27;
const SCENE: &str = "scene";
const SETTINGS: &str = "settings";
const TILE: &str = "tile";
const SAMPLES: &str = "samples";

/// Writes `pixels` (the size of `header.region`) to `path` as the part `header` describes,
/// through a temporary file renamed over it (a task killed mid-write leaves no part).
pub fn write_part(
    path: &Path,
    header: &PartHeader,
    pixels: &Rgba32FImage,
) -> std::result::Result<(), String> {
    let r = header.region;
    if (pixels.width(), pixels.height()) != (r.width(), r.height()) {
        return Err(format!(
            "{}: {}×{} pixels for a {}×{} region",
            path.display(),
            pixels.width(),
            pixels.height(),
            r.width(),
            r.height()
        ));
    }
    let text = |s: &str| {
        Text::new_or_none(s).ok_or_else(|| format!("{}: `{s}` is not ASCII", path.display()))
    };
    let mut attributes = LayerAttributes::named("");
    attributes.layer_name = None;
    attributes.layer_position = Vec2(r.x0 as i32, r.y0 as i32);
    if header.settings.contains('\n') || header.scene.contains('\n') {
        return Err(format!(
            "{}: a header line holds a line break",
            path.display()
        ));
    }
    let lines = [
        format!("{SCENE}={}", header.scene),
        format!(
            "{TILE}={}",
            header
                .tile
                .map_or("whole".to_string(), |(k, n)| format!("{k}/{n}"))
        ),
        format!("{SAMPLES}={}..{}", header.samples.start, header.samples.end),
        format!("{SETTINGS}={}", header.settings),
    ];
    attributes.other.insert(
        text(ATTRIBUTE)?,
        AttributeValue::Text(text(&lines.join("\n"))?),
    );
    let layer = Layer::new(
        (r.width() as usize, r.height() as usize),
        attributes,
        Encoding::SMALL_LOSSLESS,
        SpecificChannels::rgba(|p: Vec2<usize>| {
            let px = pixels.get_pixel(p.x() as u32, p.y() as u32).0;
            (px[0], px[1], px[2], px[3])
        }),
    );
    let display =
        IntegerBounds::from_dimensions((header.frame.0 as usize, header.frame.1 as usize));
    let image = Image::new(ImageAttributes::new(display), layer);
    let tmp = path.with_extension("partial.exr");
    // One thread: a parallel writer stores the compressed blocks in the order they finish,
    // and the same part must be the same bytes every run.
    image
        .write()
        .non_parallel()
        .to_file(&tmp)
        .map_err(|e| format!("{}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Reads a part that [`write_part`] wrote; an error names the file and what is wrong (not an
/// OpenEXR file, not a radiant part, a data window outside the display window).
pub fn read_part(path: &Path) -> std::result::Result<PartFile, String> {
    let bad = |cause: String| format!("{}: {cause}", path.display());
    // The header first: a file that declares a huge image is refused before its pixels are
    // allocated.
    let meta = exr::meta::MetaData::read_from_file(path, false)
        .map_err(|e| bad(format!("not a readable OpenEXR file ({e})")))?;
    for h in meta.headers.iter() {
        let (w, hgt) = (h.layer_size.width() as u64, h.layer_size.height() as u64);
        let d = h.shared_attributes.display_window.size;
        if w * hgt > MAX_PIXELS || (d.width() as u64) * (d.height() as u64) > MAX_PIXELS {
            return Err(bad(format!(
                "it declares a {w}×{hgt} image in a {}×{} frame, more than a part may hold ({MAX_PIXELS} pixels)",
                d.width(),
                d.height()
            )));
        }
    }
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size, _: &RgbaChannels| {
                let (w, h) = (size.width() as u32, size.height() as u32);
                Rgba32FImage::new(w, h)
            },
            |img: &mut Rgba32FImage, p: Vec2<usize>, (r, g, b, a): (f32, f32, f32, f32)| {
                img.put_pixel(p.x() as u32, p.y() as u32, image::Rgba([r, g, b, a]));
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| {
            bad(format!(
                "not a readable OpenEXR image with RGBA channels ({e})"
            ))
        })?;
    let display = image.attributes.display_window;
    let layer = &image.layer_data;
    let key = Text::new_or_none(ATTRIBUTE).expect("ASCII");
    let text = match layer
        .attributes
        .other
        .get(&key)
        .or(image.attributes.other.get(&key))
    {
        Some(AttributeValue::Text(t)) => t.to_string(),
        _ => {
            return Err(bad(format!(
                "no `{ATTRIBUTE}` attribute: not a part that `radiant render --tile` or `--samples` wrote"
            )));
        }
    };
    let get = |k: &str| -> std::result::Result<String, String> {
        text.lines()
            .find_map(|l| l.strip_prefix(k).and_then(|l| l.strip_prefix('=')))
            .map(str::to_string)
            .ok_or_else(|| bad(format!("its `{ATTRIBUTE}` attribute has no `{k}=` line")))
    };
    let pos = layer.attributes.layer_position;
    let size = layer.size;
    if display.position != Vec2(0, 0) || pos.x() < 0 || pos.y() < 0 {
        return Err(bad(format!(
            "the display window starts at {:?} and the data window at {pos:?}: a radiant part starts both at or after (0, 0)",
            display.position
        )));
    }
    let region = Region {
        x0: pos.x() as u32,
        y0: pos.y() as u32,
        x1: pos.x() as u32 + size.width() as u32,
        y1: pos.y() as u32 + size.height() as u32,
    };
    let frame = (display.size.width() as u32, display.size.height() as u32);
    if !region.fits(frame.0, frame.1) {
        return Err(bad(format!(
            "the data window {region:?} is not inside the {}×{} display window",
            frame.0, frame.1
        )));
    }
    let tile = match get(TILE)?.as_str() {
        "whole" => None,
        t => Some(super::parse_tile(t).map_err(&bad)?),
    };
    let samples = super::parse_range(&get(SAMPLES)?).map_err(&bad)?;
    Ok(PartFile {
        path: path.to_path_buf(),
        header: PartHeader {
            frame,
            region,
            tile,
            samples,
            scene: get(SCENE)?,
            settings: get(SETTINGS)?,
        },
        pixels: layer.channel_data.pixels.clone(),
    })
}
