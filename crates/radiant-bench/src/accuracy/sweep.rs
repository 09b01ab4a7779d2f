//! One measured configuration: a render, timed, and its error against a reference.

use super::*;

/// One measured configuration.
#[derive(Clone, Debug)]
pub(super) struct Row {
    pub(super) scene: String,
    pub(super) pass: String,
    pub(super) knob: String,
    pub(super) value: f64,
    pub(super) msaa: bool,
    pub(super) time: Duration,
    pub(super) rmse: f64,
    pub(super) relmse: f64,
    pub(super) max: f64,
}

/// RMSE, relative MSE and maximum absolute error.
pub(super) type Errors = (f64, f64, f64);

/// RMSE, relative MSE `mean((x−ref)²/(ref²+0.01))` and maximum absolute error, over the RGB
/// channels of every pixel, in linear radiance.
pub(super) fn errors(img: &Rgba32FImage, reference: &[Vec3]) -> Errors {
    let (mut se, mut rel, mut max) = (0.0f64, 0.0f64, 0.0f64);
    let mut n = 0.0;
    for (p, r) in img.pixels().zip(reference) {
        for c in 0..3 {
            let (x, y) = (p.0[c] as f64, r[c] as f64);
            let d = x - y;
            se += d * d;
            rel += d * d / (y * y + 0.01);
            max = max.max(d.abs());
            n += 1.0;
        }
    }
    ((se / n).sqrt(), rel / n, max)
}

/// Times `frames` renders and returns the last image and the median time. With `warm_up`, one
/// untimed frame first (the GPU's pipelines and buffers); the CPU passes need none, their BVH
/// build falls to the first frame, which the median discards.
pub(super) fn time_render(
    renderer: &mut Renderer,
    w: &World,
    size: (u32, u32),
    settings: &FrameSettings,
    frames: usize,
    warm_up: bool,
) -> Result<(Rgba32FImage, Duration), String> {
    if warm_up {
        renderer
            .render_image(&w.world, &w.store, w.camera, size, settings, |_, _| {})
            .map_err(|e| e.to_string())?;
    }
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..frames {
        let t0 = Instant::now();
        let (img, _) = renderer
            .render_image(&w.world, &w.store, w.camera, size, settings, |_, _| {})
            .map_err(|e| e.to_string())?;
        times.push(t0.elapsed());
        last = Some(img);
    }
    Ok((last.expect("at least one frame"), median(times)))
}

/// What a row measures: its scene, its pass, and the knob turned to `value` (`"-"` for none).
#[derive(Clone, Copy)]
pub(super) struct Case<'a> {
    pub(super) scene: &'a str,
    pub(super) pass: &'a str,
    pub(super) knob: &'a str,
    pub(super) value: f64,
}

impl Row {
    /// The row of `case` rendered with(out) MSAA in `time`, with `errors` (RMSE, relMSE, max).
    pub(super) fn of(case: Case<'_>, msaa: bool, time: Duration, errors: Errors) -> Self {
        let (rmse, relmse, max) = errors;
        Self {
            scene: case.scene.into(),
            pass: case.pass.into(),
            knob: case.knob.into(),
            value: case.value,
            msaa,
            time,
            rmse,
            relmse,
            max,
        }
    }
}

/// The two renderers every sweep measures with, the frames each measurement takes the median
/// of, and the rows so far.
pub(super) struct Sweep {
    pub(super) gpu: Renderer,
    pub(super) cpu: Renderer,
    pub(super) frames: usize,
    pub(super) rows: Vec<Row>,
}

impl Sweep {
    /// Renders `w` at `size` with `settings`, timed (the median of the sweep's frames), and
    /// measures it against `reference`: the image, its time, and its errors. The GPU renders
    /// what its raster passes draw (after one untimed frame for pipelines and buffers), the
    /// CPU the rest.
    pub(super) fn render(
        &mut self,
        w: &World,
        size: (u32, u32),
        settings: &FrameSettings,
        reference: &[Vec3],
    ) -> Result<(Rgba32FImage, Duration, Errors), String> {
        let on_gpu = settings.backend == Backend::Gpu && settings.integrator != Integrator::Path;
        let renderer = if on_gpu { &mut self.gpu } else { &mut self.cpu };
        let (img, time) = time_render(renderer, w, size, settings, self.frames, on_gpu)?;
        let errors = errors(&img, reference);
        Ok((img, time, errors))
    }

    /// [`render`](Self::render), kept as a row of `case`; the row.
    pub(super) fn measure(
        &mut self,
        w: &World,
        size: (u32, u32),
        settings: &FrameSettings,
        reference: &[Vec3],
        case: Case<'_>,
    ) -> Result<&Row, String> {
        let (_, time, errors) = self.render(w, size, settings, reference)?;
        self.rows.push(Row::of(case, settings.msaa, time, errors));
        Ok(self.rows.last().expect("a row was pushed"))
    }

    /// [`measure`](Self::measure) of raster `model` over `background`, without MSAA and
    /// with it: two rows of `case`.
    pub(super) fn measure_raster(
        &mut self,
        w: &World,
        size: (u32, u32),
        model: ShadingModel,
        background: Option<Vec3>,
        reference: &[Vec3],
        case: Case<'_>,
    ) -> Result<(), String> {
        for msaa in [false, true] {
            let settings = super::raster(model, msaa, background);
            self.measure(w, size, &settings, reference, case)?;
        }
        Ok(())
    }
}
