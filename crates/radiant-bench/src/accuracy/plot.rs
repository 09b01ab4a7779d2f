//! Log-log plots of error against time.

use super::*;

/// `--replot`: the table and plots again from `accuracy.csv`, without measuring.
pub fn replot(out: &Path) -> Result<(), String> {
    let rows = read_csv(&out.join("accuracy.csv"))?;
    write_outputs(&rows, out)
}

/// DejaVu Sans from the system, for the plots' text; without it the plots have no labels.
pub(super) fn load_font() -> bool {
    for p in [
        "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/TTF/DejaVuSans.ttf",
        "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    ] {
        if let Ok(bytes) = std::fs::read(p) {
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font(
                "sans-serif",
                plotters::style::FontStyle::Normal,
                bytes,
            )
            .is_ok()
            {
                return true;
            }
        }
    }
    eprintln!(
        "warning: DejaVu Sans was not found (package fonts-dejavu-core); the plots have no text"
    );
    false
}

/// A tick label with at most three significant digits (a log axis's ticks are not round in
/// binary).
pub(super) fn tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if !(1e-3..1e5).contains(&v.abs()) {
        return format!("{v:.0e}");
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The 1-2-5 values of each decade that fall in `(lo, hi)`: a log axis's ticks.
pub(super) fn ticks_125((lo, hi): (f64, f64)) -> Vec<f64> {
    let mut out = Vec::new();
    let mut decade = 10f64.powi(lo.max(1e-12).log10().floor() as i32);
    while decade <= hi {
        for m in [1.0, 2.0, 5.0] {
            let v = m * decade;
            if v >= lo && v <= hi {
                out.push(v);
            }
        }
        decade *= 10.0;
    }
    out
}

/// Error (RMSE) against time, log-log, one colour per pass, each pass's Pareto front drawn as a
/// line through its non-dominated points.
pub(super) fn plot<'a>(
    file: &Path,
    title: &str,
    rows: impl Iterator<Item = &'a Row>,
    font: bool,
) -> Result<(), String> {
    use plotters::prelude::*;
    let rows: Vec<&Row> = rows.collect();
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", file.display());
    let (mut t0, mut t1, mut e0, mut e1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for r in &rows {
        let t = r.time.as_secs_f64() * 1e3;
        t0 = t0.min(t);
        t1 = t1.max(t);
        e0 = e0.min(r.rmse.max(1e-6));
        e1 = e1.max(r.rmse.max(1e-6));
    }
    let root = BitMapBackend::new(file, (1000, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    // The legend gets its own column, so it never covers a point.
    let (chart_area, legend_area) = root.split_horizontally(790);
    let mut builder = ChartBuilder::on(&chart_area);
    builder.margin(20);
    if font {
        builder
            .caption(
                format!("{title}: RMSE against frame time"),
                ("sans-serif", 22),
            )
            .x_label_area_size(45)
            .y_label_area_size(70);
    }
    let (x, y) = ((t0 * 0.7, t1 * 1.4), (e0 * 0.7, e1 * 1.4));
    let mut chart = builder
        .build_cartesian_2d(
            (x.0..x.1).log_scale().with_key_points(ticks_125(x)),
            (y.0..y.1).log_scale().with_key_points(ticks_125(y)),
        )
        .map_err(|e| err(&e))?;
    let mut mesh = chart.configure_mesh();
    if font {
        mesh.x_desc("time (ms, median)")
            .y_desc("RMSE (linear radiance)")
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v));
    } else {
        mesh.disable_x_axis().disable_y_axis();
    }
    mesh.draw().map_err(|e| err(&e))?;
    let mut passes: Vec<String> = Vec::new();
    for r in &rows {
        let p = if r.msaa {
            format!("{} + MSAA", r.pass)
        } else {
            r.pass.clone()
        };
        if !passes.contains(&p) {
            passes.push(p);
        }
    }
    for (i, pass) in passes.iter().enumerate() {
        // Ten distinguishable colours (Tableau 10), then plotters' palette.
        const COLOURS: [(u8, u8, u8); 10] = [
            (31, 119, 180),
            (255, 127, 14),
            (44, 160, 44),
            (214, 39, 40),
            (148, 103, 189),
            (140, 86, 75),
            (227, 119, 194),
            (127, 127, 127),
            (188, 189, 34),
            (23, 190, 207),
        ];
        let colour = COLOURS
            .get(i)
            .map_or(Palette99::pick(i).to_rgba(), |&(r, g, b)| {
                RGBColor(r, g, b).to_rgba()
            });
        let mut pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| {
                &(if r.msaa {
                    format!("{} + MSAA", r.pass)
                } else {
                    r.pass.clone()
                }) == pass
            })
            .map(|r| (r.time.as_secs_f64() * 1e3, r.rmse.max(1e-6)))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        // Pareto front: points no faster point beats in error.
        let mut front = Vec::new();
        let mut best = f64::MAX;
        for p in &pts {
            if p.1 < best {
                best = p.1;
                front.push(*p);
            }
        }
        chart
            .draw_series(pts.iter().map(|p| Circle::new(*p, 3, colour.filled())))
            .map_err(|e| err(&e))?;
        chart
            .draw_series(LineSeries::new(front, colour.stroke_width(2)))
            .map_err(|e| err(&e))?;
        let y = 70 + 24 * i as i32;
        legend_area
            .draw(&PathElement::new(
                vec![(0, y), (22, y)],
                colour.stroke_width(3),
            ))
            .map_err(|e| err(&e))?;
        if font {
            legend_area
                .draw(&Text::new(
                    pass.clone(),
                    (30, y - 8),
                    ("sans-serif", 15).into_font(),
                ))
                .map_err(|e| err(&e))?;
        }
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
