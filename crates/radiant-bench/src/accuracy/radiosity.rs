//! The radiosity rows: solved, then shown, against the path-traced reference.

use super::*;

/// Samples per pixel side of the radiosity rows' display (each with 4× MSAA).
pub(super) const SS: u32 = 8;

/// Radiosity on `w` with elements of `1/per_side` of the scene's size (patches three times
/// larger): solved, then shown by the GPU's radiosity pass with 4× MSAA at [`SS`] times the
/// size, box-filtered down (256 samples a pixel, as the path-traced reference is filtered:
/// with 4 the lamp's edge pixels alone held the RMSE at 0.09), against `reference`.
/// Two rows, the first timed with its solve and the second (the solution kept) without, and
/// a line for the table of what the solve held.
pub(super) fn radiosity_rows(
    gpu: &mut Renderer,
    w: &mut World,
    (scene, size, frames): (&str, (u32, u32), usize),
    per_side: f32,
    reference: &[Vec3],
) -> Result<(Row, Row, String, Rgba32FImage), String> {
    let settings = FrameSettings {
        force: Some(Shading::Radiosity),
        msaa: true,
        background: w.background,
        ..FrameSettings::default()
    };
    gpu.set_radiosity_settings(RadiositySettings {
        element_size: 1.0 / per_side,
        patch_size: (3.0 / per_side).min(0.25),
        ..RadiositySettings::default()
    });
    let report = gpu.bake(&mut w.world, &mut w.store, &settings, |_| {});
    let (img, frame) = time_render(gpu, w, (size.0 * SS, size.1 * SS), &settings, frames, true)?;
    let img = downsample(&img, SS);
    let (rmse, relmse, max) = errors(&img, reference);
    let row = |pass: &str, time| Row {
        scene: scene.into(),
        pass: pass.into(),
        knob: "elements".into(),
        value: report.elements as f64,
        msaa: true,
        time,
        rmse,
        relmse,
        max,
    };
    let line = format!(
        "| {scene} | 1/{per_side} | {} | {} | {} | {} | {:.2} | {:.3} | {:.1} | {:.2} | {:.5} |",
        report.patches,
        report.elements,
        report.shots,
        report.rays,
        report.unshot * 100.0,
        report.time.as_secs_f64(),
        report.memory_bytes as f64 / 1e6,
        frame.as_secs_f64() * 1e3,
        rmse
    );
    Ok((
        row("radiosity, solved", report.time + frame),
        row("radiosity, kept", frame),
        line,
        img,
    ))
}

/// Writes `<name>-radiosity.png` (`img`) and `<name>-reference.png` (the path-traced
/// reference) under `out`, tone-mapped alike, for the README.
pub(super) fn save_pair(
    img: &Rgba32FImage,
    reference: &[Vec3],
    (w, h): (u32, u32),
    out: &Path,
    name: &str,
) -> Result<(), String> {
    let mut r = Rgba32FImage::new(w, h);
    for (p, v) in r.pixels_mut().zip(reference) {
        p.0 = [v.x, v.y, v.z, 1.0];
    }
    for (image, what) in [(img, "radiosity"), (&r, "reference")] {
        let file = out.join(format!("{name}-{what}.png"));
        radiant::output::save(image, &file, radiant::Exposure::default())
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// The error `pass` reaches on `scene` at `time`, read off its measured rows by log-log
/// interpolation; `None` outside their range.
pub(super) fn error_at_time(rows: &[Row], scene: &str, pass: &str, time: Duration) -> Option<f64> {
    let mut pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.scene == scene && r.pass == pass)
        .map(|r| (r.time.as_secs_f64().ln(), r.rmse.ln()))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let t = time.as_secs_f64().ln();
    pts.windows(2).find_map(|w| {
        let ((t0, e0), (t1, e1)) = (w[0], w[1]);
        (t0 <= t && t <= t1 && t1 > t0).then(|| (e0 + (e1 - e0) * (t - t0) / (t1 - t0)).exp())
    })
}

/// Writes `radiosity.md`: what each radiosity solve held and cost.
pub(super) fn write_radiosity_table(lines: &[String], out: &Path) -> Result<(), String> {
    if lines.is_empty() {
        return Ok(());
    }
    let mut text = String::from(
        "| scene | element size | patches | elements | shots | rays | unshot (%) | solve (s) | memory (MB) | frame (ms) | RMSE |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for l in lines {
        text.push_str(l);
        text.push('\n');
    }
    let file = out.join("radiosity.md");
    std::fs::write(&file, text).map_err(|e| format!("{}: {e}", file.display()))
}
