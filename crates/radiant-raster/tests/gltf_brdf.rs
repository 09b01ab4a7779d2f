//! Spheres of the glTF 2.0 metallic-roughness BRDF under a point light, rendered by the
//! per-pixel raster pass and compared, pixel by pixel, with the specification's appendix-B
//! formula evaluated in f64 at the exact sphere (`radiant_testdata::reference::gltf_brdf`,
//! which shares no code with radiant-shading or its WGSL twin).
//!
//! Each runs on whatever adapter wgpu finds and is skipped without one, unless
//! `RADIANT_REQUIRE_GPU=1` (as in CI), where no adapter is a failure.

mod support;

use glam::{DVec3, Vec3};
use radiant_raster::RenderSettings;
use radiant_scene::{Camera, Material, MeasuredBrdf, Mesh, PointLight, Shading, Transform};
use radiant_testdata::reference::gltf_brdf;
use support::*;

const LIGHT: Vec3 = Vec3::new(-2.0, 2.0, 3.0);
const INTENSITY: f32 = 20.0;

/// The three spheres of the issue: gold (metallic 1, roughness 0.3), blue plastic
/// (metallic 0, roughness 0.5) and a half-metal (0.5, 0.8).
pub fn spheres() -> [(&'static str, Vec3, f32, f32); 3] {
    [
        ("gold", Vec3::new(1.0, 0.766, 0.336), 1.0, 0.3),
        ("blue plastic", Vec3::new(0.05, 0.15, 0.8), 0.0, 0.5),
        ("half metal", Vec3::new(0.6, 0.6, 0.6), 0.5, 0.8),
    ]
}

/// Mean and 99th percentile, over the sphere's interior pixels (exact hit with `n·v ≥ 0.2`),
/// of the largest channel's `|raster − reference| / max(reference, 2 % of the peak)`: a
/// relative error that does not divide by the near-black terminator.
fn relative_errors(
    shading: Shading,
    base: Vec3,
    metallic: f32,
    roughness: f32,
) -> Option<(f32, f32, usize)> {
    relative_errors_of(shading, base, metallic, roughness, None)
}

/// The same, with the sphere drawn in `measured` (a table of that BRDF) where given.
fn relative_errors_of(
    shading: Shading,
    base: Vec3,
    metallic: f32,
    roughness: f32,
    measured: Option<&MeasuredBrdf>,
) -> Option<(f32, f32, usize)> {
    let mut r = renderer_or_skip("gltf_spheres_match_appendix_b")?;
    let size = 160;
    let mut s = Setup::new(
        Camera::perspective(32f32.to_radians(), 0.1, 100.0),
        Transform::looking_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, Vec3::Y),
        size,
        size,
    );
    let mesh = s.store.meshes.insert(Mesh::icosphere(1.0, 6));
    let material = match measured {
        Some(t) => Material::measured(s.store.measured.insert(t.clone())),
        None => Material::metallic_roughness(base, metallic, roughness),
    };
    let mat = s.store.materials.insert(material);
    s.world.spawn((Transform::IDENTITY, mesh, mat, shading));
    s.world.spawn((
        PointLight::new(INTENSITY),
        Transform::from_translation(LIGHT),
    ));
    let (img, _) = s.render(&mut r, &RenderSettings::default());
    let (_, g) = s.camera();
    let eye = g.translation().as_dvec3();
    let mut pairs = Vec::new();
    for y in 0..size {
        for x in 0..size {
            let (o, d) = s.ray(x, y);
            let Some(p) = hit_sphere(o, d, Vec3::ZERO, 1.0) else {
                continue;
            };
            let p = p.as_dvec3();
            let n = p.normalize();
            let v = (eye - p).normalize();
            if n.dot(v) < 0.2 {
                continue;
            }
            let to = LIGHT.as_dvec3() - p;
            let l = to.normalize();
            let e = INTENSITY as f64 / to.length_squared();
            let f = DVec3::from(gltf_brdf(
                base.as_dvec3().to_array(),
                metallic as f64,
                roughness as f64,
                n.to_array(),
                l.to_array(),
                v.to_array(),
            ));
            let want = f * e * n.dot(l).max(0.0);
            pairs.push((want, rgb(&img, x, y).as_dvec3()));
        }
    }
    let peak = pairs
        .iter()
        .map(|(w, _)| w.max_element())
        .fold(0.0, f64::max);
    let mut errors: Vec<f32> = pairs
        .iter()
        .map(|(w, g)| ((*g - *w).abs() / w.max(DVec3::splat(0.02 * peak))).max_element() as f32)
        .collect();
    let st = error_stats(&mut errors);
    Some((st.mean, st.p99, st.count))
}

#[test]
fn gltf_spheres_match_appendix_b() {
    for (name, base, metallic, roughness) in spheres() {
        let Some((mean, p99, count)) = relative_errors(Shading::Phong, base, metallic, roughness)
        else {
            return;
        };
        let (g_mean, g_p99, _) =
            relative_errors(Shading::Gouraud, base, metallic, roughness).expect("adapter");
        println!(
            "{name} (metallic {metallic}, roughness {roughness}), {count} pixels: Phong pass mean relative error {mean:.5}, p99 {p99:.5}; Gouraud mean {g_mean:.5}, p99 {g_p99:.5}"
        );
        assert!(count > 5000, "{name}: too few interior pixels ({count})");
        assert!(mean < 0.01, "{name}: mean relative error {mean} ≥ 0.01");
        assert!(p99 < 0.05, "{name}: p99 relative error {p99} ≥ 0.05");
        // Per-vertex evaluation is what Gouraud is: it must be worse, not broken.
        assert!(
            g_mean >= mean,
            "{name}: Gouraud {g_mean} better than Phong {mean}?"
        );
    }
}

/// The shipped measured table (a 32 × 32 × 16 tabulation of gold of roughness 0.5, see
/// radiant-shading's `tests/measured.rs`) drawn per pixel and per vertex, against the
/// appendix-B formula of the BRDF it tabulates: what is left is the table's interpolation.
#[test]
fn a_measured_table_renders_as_the_brdf_it_tabulates() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/brdfs/gltf-gold-roughness-0.5.binary"
    );
    let table = MeasuredBrdf::from_merl(&std::fs::read(path).expect(path)).expect(path);
    let gold = (Vec3::new(1.0, 0.71, 0.29), 1.0, 0.5);
    let Some((mean, p99, count)) =
        relative_errors_of(Shading::Phong, gold.0, gold.1, gold.2, Some(&table))
    else {
        return;
    };
    let (g_mean, g_p99, _) =
        relative_errors_of(Shading::Gouraud, gold.0, gold.1, gold.2, Some(&table))
            .expect("adapter");
    let (a_mean, a_p99, _) =
        relative_errors_of(Shading::Phong, gold.0, gold.1, gold.2, None).expect("adapter");
    println!(
        "measured gold, {count} pixels: Phong pass mean relative error {mean:.5}, p99 {p99:.5}; Gouraud mean {g_mean:.5}, p99 {g_p99:.5}; the analytic BRDF in the Phong pass: mean {a_mean:.5}, p99 {a_p99:.5}"
    );
    assert!(count > 5000, "too few interior pixels ({count})");
    assert!(mean < 0.01, "mean relative error {mean} ≥ 0.01");
    assert!(p99 < 0.03, "p99 relative error {p99} ≥ 0.03");
    assert!(g_mean >= mean, "Gouraud {g_mean} better than Phong {mean}?");
}

/// The shading tables upload once, again when a measured table changes (a hot reload), and a
/// material whose table is missing is reported and reflects nothing, as in the tracers.
#[test]
fn measured_tables_upload_when_they_change_and_a_missing_one_is_reported() {
    let Some(mut r) =
        renderer_or_skip("measured_tables_upload_when_they_change_and_a_missing_one_is_reported")
    else {
        return;
    };
    let size = 32;
    let mut s = Setup::new(
        Camera::perspective(32f32.to_radians(), 0.1, 100.0),
        Transform::looking_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, Vec3::Y),
        size,
        size,
    );
    let lambert = |albedo: f32| {
        MeasuredBrdf::from_fn([4, 4, 4], move |_, _, _| [albedo / std::f32::consts::PI; 3]).unwrap()
    };
    let table = s.store.measured.insert(lambert(0.5));
    let mesh = s.store.meshes.insert(Mesh::icosphere(1.0, 3));
    let mat = s.store.materials.insert(Material::measured(table));
    let sphere = s
        .world
        .spawn((Transform::IDENTITY, mesh, mat, Shading::Phong));
    s.world.spawn((
        PointLight::new(INTENSITY),
        Transform::from_translation(Vec3::new(0.0, 0.0, 4.0)),
    ));
    let centre = |img: &image::Rgba32FImage| rgb(img, size / 2, size / 2).x;
    let (img, first) = s.render(&mut r, &RenderSettings::default());
    assert!(first.uploads.table_bytes > 0);
    // Lambert seen head on from the light: 0.5/π · I/d², d = 3.
    let want = 0.5 / std::f32::consts::PI * INTENSITY / 9.0;
    assert!(
        (centre(&img) - want).abs() < 0.02 * want,
        "{} vs {want}",
        centre(&img)
    );
    let (_, second) = s.render(&mut r, &RenderSettings::default());
    assert_eq!(second.uploads.table_bytes, 0, "nothing changed");
    s.store.measured.replace(table, lambert(0.25));
    let (img, third) = s.render(&mut r, &RenderSettings::default());
    assert!(third.uploads.table_bytes > 0, "the new table is uploaded");
    assert!((centre(&img) - 0.5 * want).abs() < 0.02 * want);

    // The table removed: reported, and black.
    s.store.measured.remove(table);
    let (img, fourth) = s.render(&mut r, &RenderSettings::default());
    assert!(
        fourth
            .invalid
            .iter()
            .any(|i| i.problem == radiant_raster::Problem::MissingTable(table)),
        "{:?}",
        fourth.invalid
    );
    assert_eq!(centre(&img), 0.0);
    let _ = sphere;
}
