//! `radiant render --tile/--samples/--frames` and `radiant merge`: the units of work a farm
//! runs, and their merge (see `radiant::farm`).

use std::ops::Range;
use std::path::{Path, PathBuf};

use radiant::Exposure;
use radiant::farm::{self, Part, PartHeader};

use crate::render::{
    Options, ShadingArg, add_environment, load, make_renderer, pose, render_once, save,
};

/// `--tile`, `--samples`, `--frames`/`--frame` and `--fps`.
#[derive(Clone, Debug, Default)]
pub struct FarmArgs {
    /// Tile K of N.
    pub tile: Option<(u32, u32)>,
    /// The path tracer's samples.
    pub samples: Option<Range<u32>>,
    /// The frames.
    pub frames: Option<Range<u32>>,
    /// Frames a second.
    pub fps: f32,
}

impl FarmArgs {
    /// Whether any of them is given.
    pub fn is_set(&self) -> bool {
        self.tile.is_some() || self.samples.is_some() || self.frames.is_some()
    }

    /// Whether the output is a part (a tile or a sample batch) rather than a whole image.
    fn part(&self) -> bool {
        self.tile.is_some() || self.samples.is_some()
    }
}

/// Renders what `opts.farm` asks: each frame (or the one), whole or as a part.
pub fn run(opts: &Options) -> Result<(), String> {
    let f = &opts.farm;
    if f.samples.is_some() && opts.shading != Some(ShadingArg::Path) {
        return Err("--samples splits the path tracer's samples: it needs --shading path".into());
    }
    if let Some(s) = &f.samples
        && s.end > opts.spp
    {
        return Err(format!(
            "--samples {}..{} goes past --spp {}: a batch is part of the --spp samples",
            s.start, s.end, opts.spp
        ));
    }
    if f.part() && !is_exr(&opts.output) {
        return Err(format!(
            "{}: a tile or sample batch is written as OpenEXR (its data window and header are what `radiant merge` reads): use a .exr output",
            opts.output.display()
        ));
    }
    if !(f.fps.is_finite() && f.fps > 0.0) {
        return Err(format!("--fps must be a positive number, not {}", f.fps));
    }
    let frames: Vec<Option<u32>> = match &f.frames {
        Some(r) => r.clone().map(Some).collect(),
        None => vec![None],
    };
    let mut loaded = load(opts.scene.as_deref(), &opts.load)?;
    if let Some(e) = &opts.environment {
        add_environment(&mut loaded, e)?;
    }
    let mut renderer = make_renderer(opts)?;
    for frame in frames {
        let mut o = opts.clone();
        if let Some(k) = frame {
            o.output = farm::frame_path(&opts.output, k);
            // A frame is the time every animated component sees (--time conflicts with
            // --frames); a scene without animation keeps its fixed camera.
            o.time = Some(k as f32 / f.fps);
        }
        pose(&mut loaded, &o)?;
        render_one(&mut renderer, &mut loaded, &o, frame)?;
        println!("wrote {}", o.output.display());
    }
    Ok(())
}

/// One frame: the whole image, or the part `--tile`/`--samples` names.
fn render_one(
    renderer: &mut radiant::Renderer,
    loaded: &mut radiant::LoadedWorld,
    opts: &Options,
    frame: Option<u32>,
) -> Result<(), String> {
    let size = (opts.width, opts.height);
    let f = &opts.farm;
    let region = match f.tile {
        Some((k, n)) => farm::tile(k, n, size).ok_or_else(|| {
            format!(
                "--tile {k}/{n}: a {}×{} frame has {} rows, so at most {} tiles",
                size.0, size.1, size.1, size.1
            )
        })?,
        None => radiant::crates::scene::Region::full(size.0, size.1),
    };
    let samples = if opts.shading == Some(ShadingArg::Path) {
        f.samples.clone().unwrap_or(0..opts.spp.max(1))
    } else {
        0..1
    };
    let part = Part {
        frame: size,
        region,
        samples,
    };
    let image = render_once(renderer, loaded, opts, Some(&part))?;
    if !f.part() {
        return save(&image, opts);
    }
    let header = PartHeader {
        frame: size,
        region,
        tile: f.tile,
        samples: part.samples,
        scene: format!(
            "{:016x}",
            farm::content_hash(&loaded.world, &loaded.server.store, loaded.camera)
        ),
        settings: settings_line(opts, frame),
    };
    farm::write_part(&opts.output, &header, &image)
}

/// Everything but the part that decides a pixel, in one line that parts must share.
fn settings_line(opts: &Options, frame: Option<u32>) -> String {
    format!(
        "size={}x{} shading={} backend={:?} spp={} max-depth={} seed={} sampler={} msaa={} shadows={}/{}/{} time={} animation={} frame={}",
        opts.width,
        opts.height,
        match opts.shading {
            None => "own".to_string(),
            Some(ShadingArg::Path) => "path".to_string(),
            Some(ShadingArg::Model(m)) => m.name().to_string(),
        },
        opts.backend,
        opts.spp,
        opts.max_depth,
        opts.seed,
        opts.sampler.name(),
        opts.msaa,
        opts.shadows.enabled,
        opts.shadows.resolution,
        opts.shadows.cascades,
        opts.time.map_or("-".into(), |t| format!("{t:?}")),
        opts.animation.as_deref().unwrap_or("-"),
        frame.map_or("-".into(), |f| f.to_string()),
    )
}

fn is_exr(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
}

/// `radiant merge`.
pub fn merge(parts: &[PathBuf], output: &Path, exposure: Exposure) -> Result<(), String> {
    let merged = farm::merge(parts).map_err(|e| e.to_string())?;
    println!(
        "merged {} parts ({} tiles, samples {}..{}{}): {}",
        merged.parts,
        merged.tiles,
        merged.samples.start,
        merged.samples.end,
        if merged.exact {
            ", exact"
        } else {
            ", within f32 rounding of the sum"
        },
        merged.settings
    );
    let ext = output.extension().and_then(|e| e.to_str()).unwrap_or("png");
    let tmp = output.with_extension(format!("partial.{ext}"));
    radiant::output::save(&merged.image, &tmp, exposure).map_err(|e| e.to_string())?;
    std::fs::rename(&tmp, output).map_err(|e| format!("{}: {e}", output.display()))?;
    println!("wrote {}", output.display());
    Ok(())
}
