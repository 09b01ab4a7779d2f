//! The results as CSV, read back for `--replot`, and the outputs written from them.

use super::*;

/// A CSV field, quoted when it holds a comma, a quote or a line break.
pub(super) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Splits one CSV line into fields, honouring quotes (`""` inside quotes is a quote).
pub(super) fn csv_split(line: &str) -> Vec<String> {
    let mut fields = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                fields.last_mut().expect("one field").push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => fields.push(String::new()),
            (c, _) => fields.last_mut().expect("one field").push(c),
        }
    }
    fields
}

/// Reads the rows back from an `accuracy.csv` this command wrote.
pub(super) fn read_csv(file: &Path) -> Result<Vec<Row>, String> {
    let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let bad = |what: &str| format!("{}:{}: {what}", file.display(), i + 1);
        let f = csv_split(line);
        if f.len() != 9 {
            return Err(bad(&format!("expected 9 fields, found {}", f.len())));
        }
        let num = |k: usize| -> Result<f64, String> {
            f[k].parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| bad(&format!("field {} is not a number: {:?}", k + 1, f[k])))
        };
        rows.push(Row {
            scene: f[0].clone(),
            pass: f[1].clone(),
            knob: f[2].clone(),
            value: num(3)?,
            msaa: f[4] == "true",
            time: Duration::from_secs_f64(num(5)? / 1e3),
            rmse: num(6)?,
            relmse: num(7)?,
            max: num(8)?,
        });
    }
    if rows.is_empty() {
        return Err(format!("{}: no rows", file.display()));
    }
    Ok(rows)
}

/// Writes accuracy.csv, accuracy.md and one plot per scene under `out`.
pub(super) fn write_outputs(rows: &[Row], out: &Path) -> Result<(), String> {
    let csv = out.join("accuracy.csv");
    let mut text = String::from("scene,pass,knob,value,msaa,time_ms,rmse,relmse,max_error\n");
    for r in rows {
        text.push_str(&format!(
            "{},{},{},{},{},{:.4},{:.6e},{:.6e},{:.6e}\n",
            csv_field(&r.scene),
            csv_field(&r.pass),
            csv_field(&r.knob),
            r.value,
            r.msaa,
            r.time.as_secs_f64() * 1e3,
            r.rmse,
            r.relmse,
            r.max
        ));
    }
    std::fs::write(&csv, text).map_err(|e| format!("{}: {e}", csv.display()))?;
    let md = out.join("accuracy.md");
    let mut table = String::from(
        "| scene | pass | knob | value | MSAA | time (ms) | RMSE | relMSE | max |\n|---|---|---|---:|---|---:|---:|---:|---:|\n",
    );
    for r in rows {
        table.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.2} | {:.5} | {:.5} | {:.4} |\n",
            r.scene,
            r.pass,
            r.knob,
            r.value,
            if r.msaa { "4×" } else { "-" },
            r.time.as_secs_f64() * 1e3,
            r.rmse,
            r.relmse,
            r.max
        ));
    }
    std::fs::write(&md, &table).map_err(|e| format!("{}: {e}", md.display()))?;
    let mut scenes: Vec<&str> = Vec::new();
    for r in rows {
        if !scenes.contains(&r.scene.as_str()) {
            scenes.push(&r.scene);
        }
    }
    let font = load_font();
    for scene in &scenes {
        let file = out.join(format!(
            "{}.png",
            scene.replace([' ', ','], "-").replace("--", "-")
        ));
        plot(
            &file,
            scene,
            rows.iter().filter(|r| r.scene == *scene),
            font,
        )?;
    }
    println!(
        "\nwrote {}, {} and {} plots in {}",
        csv.display(),
        md.display(),
        scenes.len(),
        out.display()
    );
    Ok(())
}
