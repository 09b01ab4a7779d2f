//! The glTF sample models rendered: every one of them to a non-blank image, and the samples
//! that test one feature each (normal maps and their tangent frames, alpha) against
//! references in `tests/references/`, blessed after looking at them beside the samples' own
//! screenshots.
//!
//! Each runs on whatever adapter wgpu finds (skipped without one, unless
//! `RADIANT_REQUIRE_GPU=1`) and needs the third-party test data (skipped without it, unless
//! `RADIANT_REQUIRE_TESTDATA=1`).

use std::path::{Path, PathBuf};

use radiant::crates::raster::testing::{Tolerance, compare_with_reference, renderer_or_skip};
use radiant::{DefaultLights, Exposure, FrameSettings, LoadOptions, Renderer, load_world, output};

/// `file` rendered by the raster passes at `size`², framed by the automatic camera where it
/// has none, lit by the default rig where it has no lights.
fn render(renderer: &mut Renderer, file: &Path, size: u32) -> image::RgbaImage {
    render_as(renderer, file, size, false, DefaultLights::Auto)
}

/// [`render`], with the file's camera made to take the target's aspect ratio where
/// `square` (a camera's glTF `aspectRatio` otherwise stretches it to the square target), and
/// the default light rig as `lights` says.
fn render_as(
    renderer: &mut Renderer,
    file: &Path,
    size: u32,
    square: bool,
    lights: DefaultLights,
) -> image::RgbaImage {
    let options = LoadOptions {
        aspect: 1.0,
        default_lights: lights,
        ..LoadOptions::default()
    };
    let loaded = load_world(Some(file), &options).unwrap_or_else(|e| panic!("{e}"));
    if square && let Ok(mut camera) = loaded.world.get::<&mut radiant::Camera>(loaded.camera) {
        camera.aspect = None;
    }
    let settings = FrameSettings {
        background: loaded.background,
        ..FrameSettings::default()
    };
    let (hdr, _) = renderer
        .render_image(
            &loaded.world,
            &loaded.server.store,
            loaded.camera,
            (size, size),
            &settings,
            |_, _| {},
        )
        .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    output::to_srgb8(&hdr, Exposure::default())
}

/// The share of pixels that differ from the image's most common colour by more than 4/255 in
/// some channel: 0 for a blank image.
fn covered(img: &image::RgbaImage) -> f32 {
    let mut counts = std::collections::HashMap::new();
    for p in img.pixels() {
        *counts.entry(p.0).or_insert(0usize) += 1;
    }
    let mode = counts
        .into_iter()
        .max_by_key(|&(_, n)| n)
        .map(|(c, _)| c)
        .unwrap_or_default();
    let differs = img
        .pixels()
        .filter(|p| (0..3).any(|c| p.0[c].abs_diff(mode[c]) > 4))
        .count();
    differs as f32 / (img.width() * img.height()) as f32
}

fn sample_files(root: &Path) -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        let mut entries: Vec<_> = entries.flatten().map(|e| e.path()).collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if p
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
            {
                out.push(p);
            }
        }
    }
    let mut all = Vec::new();
    let Ok(entries) = std::fs::read_dir(root) else {
        return all;
    };
    let mut entries: Vec<_> = entries.flatten().map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        // `_tricky` holds malformed files, and the validator suite's files are not models.
        let name = p
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .to_string();
        if !name.starts_with('_') {
            walk(&p, &mut all);
        }
    }
    all
}

#[test]
fn every_sample_model_renders_to_a_non_blank_image() {
    let name = "every_sample_model_renders_to_a_non_blank_image";
    let Some(root) = radiant_testdata::dir("gltf", name) else {
        return;
    };
    let Some(raster) = renderer_or_skip(name) else {
        return;
    };
    let mut renderer = Renderer::new(raster.context().clone());
    let files = sample_files(&root);
    // Every image is kept for a look: target/tmp/gltf-samples/<path with / as _>.png.
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gltf-samples");
    std::fs::create_dir_all(&out).unwrap();
    let mut blank = Vec::new();
    for f in &files {
        let img = render(&mut renderer, f, 96);
        let share = covered(&img);
        let shown = f.strip_prefix(&root).unwrap_or(f).display().to_string();
        img.save(out.join(format!("{}.png", shown.replace(['/', '\\'], "_"))))
            .unwrap();
        println!(
            "  {shown}: {:.1} % of the image differs from its background",
            share * 100.0
        );
        if share < 0.005 {
            blank.push(shown);
        }
    }
    println!(
        "{} sample files rendered, {} blank",
        files.len(),
        blank.len()
    );
    assert!(files.len() >= 74, "only {} sample files found", files.len());
    assert!(blank.is_empty(), "blank images: {blank:?}");
}

/// Renders the sample `rel` (under the test data's `gltf/`) and compares it with the
/// reference `name`.
fn sample_matches_reference(name: &str, rel: &str, size: u32, tolerance: Tolerance) {
    sample_matches_reference_as(name, rel, size, tolerance, false, DefaultLights::Auto)
}

/// [`sample_matches_reference`], rendered by [`render_as`].
fn sample_matches_reference_as(
    name: &str,
    rel: &str,
    size: u32,
    tolerance: Tolerance,
    square: bool,
    lights: DefaultLights,
) {
    let Some(root) = radiant_testdata::dir("gltf", name) else {
        return;
    };
    let Some(raster) = renderer_or_skip(name) else {
        return;
    };
    let ctx = raster.context().clone();
    let mut renderer = Renderer::new(ctx.clone());
    let actual = render_as(&mut renderer, &root.join(rel), size, square, lights);
    let refs = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/references");
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("image-tests");
    let adapter = format!("{}-{}", ctx.adapter.backend, ctx.adapter.name);
    match compare_with_reference(name, &actual, &refs, &out, &adapter, tolerance) {
        Ok(st) => println!(
            "{name}: {st} (tolerance mean {}, p99 {})",
            tolerance.mean, tolerance.p99
        ),
        Err(e) => panic!("{e}"),
    }
}

const TOLERANCE: Tolerance = Tolerance {
    mean: 0.004,
    p99: 0.04,
};

#[test]
fn normal_tangent_test_matches_reference() {
    sample_matches_reference(
        "normal-tangent-test",
        "NormalTangentTest/glTF-Binary/NormalTangentTest.glb",
        256,
        TOLERANCE,
    );
}

#[test]
fn normal_tangent_mirror_test_matches_reference() {
    sample_matches_reference(
        "normal-tangent-mirror-test",
        "NormalTangentMirrorTest/glTF/NormalTangentMirrorTest.gltf",
        256,
        TOLERANCE,
    );
}

/// AlphaBlendModeTest: the opaque, masked (three cut-offs) and blended columns, with the
/// blended ones composited back to front over the backdrop.
#[test]
fn alpha_blend_mode_test_matches_reference() {
    sample_matches_reference(
        "alpha-blend-mode-test",
        "AlphaBlendModeTest/glTF-Binary/AlphaBlendModeTest.glb",
        256,
        TOLERANCE,
    );
}

/// MultiUVTest: the base colour on UV set 0, the emissive glTF logos on set 1, from the file's
/// own camera, with the default rig (its emissive logos alone would count as its light).
#[test]
fn multi_uv_test_matches_reference() {
    sample_matches_reference_as(
        "multi-uv-test",
        "MultiUVTest/glTF/MultiUVTest.gltf",
        256,
        TOLERANCE,
        true,
        DefaultLights::On,
    );
}
