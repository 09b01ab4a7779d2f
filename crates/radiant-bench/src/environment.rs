//! `radiant bench environment`: how long an environment image takes to prefilter for the
//! raster passes and Whitted ([`radiant::crates::shading::environment`]), at 1k, 2k and 4k, with the
//! bytes of the maps it makes. Writes `environment.md`.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use glam::Vec3;
use radiant::crates::scene::environment::image_of;
use radiant::crates::shading::PrefilteredEnvironment;

use crate::median;

/// Options of `bench environment`.
pub struct Options {
    /// Image widths (each twice its height).
    pub widths: Vec<u32>,
    /// Timed runs per width; the median is reported.
    pub runs: usize,
    /// Where to write `environment.md`.
    pub out: PathBuf,
}

/// A sky with a 1° sun: a blue gradient above a warm ground.
fn sky(d: Vec3) -> Vec3 {
    let sun = Vec3::new(0.3, 0.7, -0.2).normalize();
    let mut c = if d.y > 0.0 {
        Vec3::new(0.3, 0.5, 1.0) * (0.4 + 0.6 * d.y)
    } else {
        Vec3::new(0.35, 0.25, 0.15)
    };
    if d.dot(sun) > 1f32.to_radians().cos() {
        c += Vec3::splat(400.0);
    }
    c
}

/// Runs the benchmark, prints its table and writes `environment.md` under `out`.
pub fn run(opts: &Options) -> Result<(), String> {
    let mut table = String::new();
    let _ = writeln!(
        table,
        "| image | level 0 | prefiltering (median of {}, {} threads) | maps |",
        opts.runs,
        rayon::current_num_threads()
    );
    let _ = writeln!(table, "|---|---|---:|---:|");
    for &width in &opts.widths {
        if width < 2 {
            return Err(format!("an image width of {width} is too small"));
        }
        let map = image_of(width, width / 2, sky);
        let mut times: Vec<Duration> = Vec::with_capacity(opts.runs);
        let mut made = None;
        for _ in 0..opts.runs.max(1) {
            let t = Instant::now();
            made = Some(PrefilteredEnvironment::new(&map));
            times.push(t.elapsed());
        }
        let pre = made.expect("at least one run");
        let _ = writeln!(
            table,
            "| {width} × {} | {} × {} | {:.2} s | {:.1} MB |",
            width / 2,
            pre.specular[0].width,
            pre.specular[0].height,
            median(times).as_secs_f64(),
            pre.bytes() as f64 / 1e6
        );
        eprintln!("prefiltered {width} × {}", width / 2);
    }
    print!("{table}");
    let text = format!(
        "# Prefiltering an environment image\n\n`radiant bench environment` on this machine: \
         a sky with a 1° sun, prefiltered on the CPU into the specular chain and the irradiance \
         map (radiant-shading's environment module).\n\n{table}"
    );
    std::fs::create_dir_all(&opts.out).map_err(|e| format!("{}: {e}", opts.out.display()))?;
    let path = opts.out.join("environment.md");
    std::fs::write(&path, &text).map_err(|e| format!("{}: {e}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}
