//! `radiant inspect`.

use std::path::Path;

use radiant::{LoadOptions, SceneSummary};

/// Loads the scene (or the embedded showcase) and prints its summary.
pub fn run(path: Option<&Path>, options: &LoadOptions) -> Result<(), String> {
    let loaded = crate::render::load(path, options)?;
    let summary = SceneSummary::of(&loaded.world, &loaded.server.store, &loaded.material_names);
    print!("{}", render(&crate::render::label(path), &summary));
    Ok(())
}

fn v3(v: radiant::glam::Vec3) -> String {
    format!("({:.2}, {:.2}, {:.2})", v.x, v.y, v.z)
}

/// The text `inspect` prints.
fn render(label: &str, s: &SceneSummary) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let _ = writeln!(out, "scene: {label}");
    match s.cameras.as_slice() {
        [] => {
            let _ = writeln!(
                out,
                "camera: none (renderers frame the scene automatically)"
            );
        }
        cams => {
            for c in cams {
                let _ = writeln!(out, "camera: {c}");
            }
        }
    }
    if !s.animations.is_empty() {
        let _ = writeln!(out, "\nanimations ({}):", s.animations.len());
        for a in &s.animations {
            let _ = writeln!(out, "  {a}");
        }
    }
    if !s.posed.is_empty() {
        let _ = writeln!(out, "\nskinned and morphed meshes ({}):", s.posed.len());
        for p in &s.posed {
            let _ = writeln!(out, "  {p}");
        }
    }
    let _ = writeln!(out, "\nlights ({}):", s.lights.len());
    for l in &s.lights {
        let _ = writeln!(
            out,
            "  {:<12} {:<12} {}",
            l.name.as_deref().unwrap_or("-"),
            l.kind,
            l.description
        );
    }
    let _ = writeln!(out, "\nmaterials ({}):", s.materials.len());
    for (name, m) in &s.materials {
        let mut extras = Vec::new();
        if m.emission.max_element() > 0.0 {
            extras.push(format!("emission {}", v3(m.emission)));
        }
        if m.kr.max_element() > 0.0 {
            extras.push(format!("mirror kr {}", v3(m.kr)));
        }
        if m.kt.max_element() > 0.0 {
            extras.push(format!("transmission kt {} ior {}", v3(m.kt), m.ior));
        }
        let brdf = match &m.brdf {
            radiant::Brdf::Empirical(p) => {
                if p.normalization == radiant::Normalization::Classic {
                    extras.push("classic (5.3)".to_string());
                }
                format!(
                    "ka {} kd {} ks {} e {}",
                    v3(m.ka),
                    v3(m.kd),
                    v3(p.ks),
                    p.shininess
                )
            }
            radiant::Brdf::Gltf(p) => format!(
                "gltf base {} metallic {} roughness {}",
                v3(m.kd),
                p.metallic,
                p.roughness
            ),
            radiant::Brdf::Measured(_) => format!("measured tint {}", v3(m.kd)),
        };
        let _ = writeln!(
            out,
            "  {:<12} {brdf}{}{}",
            name,
            if extras.is_empty() { "" } else { ", " },
            extras.join(", ")
        );
    }
    let _ = writeln!(out, "\nentities ({}):", s.entities.len());
    let _ = writeln!(
        out,
        "  {:<14} {:<12} {:<10} {:>9} {:>9}  world bounds",
        "name", "shading", "material", "triangles", "vertices"
    );
    for e in &s.entities {
        let mut line = format!(
            "  {:<14} {:<12} {:<10} {:>9} {:>9}  {} .. {}",
            e.name.as_deref().unwrap_or("-"),
            e.shading.name(),
            e.material.as_deref().unwrap_or("-"),
            e.triangles,
            e.vertices,
            v3(e.world_bounds.min),
            v3(e.world_bounds.max)
        );
        if !e.visible {
            line.push_str("  (hidden)");
        }
        if e.degenerate_triangles > 0 {
            line.push_str(&format!(
                "  ({} degenerate triangles)",
                e.degenerate_triangles
            ));
        }
        if let Some(err) = &e.mesh_error {
            line.push_str(&format!("  (mesh error: {err})"));
        }
        let _ = writeln!(out, "{line}");
    }
    if !s.hair.is_empty() {
        let _ = writeln!(out, "\nhair ({}):", s.hair.len());
        let _ = writeln!(out, "  {:<14} {:>9} {:>9}", "name", "strands", "segments");
        for h in &s.hair {
            let _ = writeln!(
                out,
                "  {:<14} {:>9} {:>9}{}",
                h.name.as_deref().unwrap_or("-"),
                h.strands,
                h.segments,
                if h.missing {
                    "  (strands not loaded)"
                } else {
                    ""
                }
            );
        }
    }
    let mut by_model: Vec<(radiant::ShadingModel, usize)> = Vec::new();
    for e in &s.entities {
        match by_model.iter_mut().find(|(m, _)| *m == e.shading) {
            Some((_, n)) => *n += 1,
            None => by_model.push((e.shading, 1)),
        }
    }
    by_model.sort_by_key(|(m, _)| radiant::ShadingModel::ALL.iter().position(|a| a == m));
    let models: Vec<String> = by_model.iter().map(|(m, n)| format!("{m} {n}")).collect();
    let hair = if s.hair.is_empty() {
        String::new()
    } else {
        format!(
            ", {} strands in {} segments",
            s.hair.iter().map(|h| h.strands).sum::<usize>(),
            s.hair.iter().map(|h| h.segments).sum::<usize>()
        )
    };
    let _ = writeln!(
        out,
        "\ntotal: {} entities ({}), {} triangles{hair}, bounds {} .. {}",
        s.entities.len(),
        models.join(", "),
        s.triangles,
        v3(s.bounds.min),
        v3(s.bounds.max)
    );
    out
}
