//! Image tests: scenes rendered on whatever adapter is found, compared with reference PNGs kept
//! in `tests/references/`.
//!
//! Metric: per pixel, the largest channel difference of the 8-bit sRGB images, in [0, 1];
//! each test states its tolerance on the mean and the 99th percentile. On failure, the actual
//! and difference images are written to the target directory and named in the message. A
//! missing reference fails; `RADIANT_BLESS=1` writes the references instead.

use std::path::Path;

use radiant::crates::raster::testing::{Tolerance, compare_with_reference, renderer_or_skip};
use radiant::{
    AssetStore, Exposure, FrameSettings, Renderer, Scene, camera_or_framed, output,
    propagate_transforms,
};

fn render_scene(name: &str, toml: &str, width: u32, height: u32, tolerance: Tolerance) {
    let Some(raster) = renderer_or_skip(name) else {
        return;
    };
    let ctx = raster.context().clone();
    let mut renderer = Renderer::new(ctx.clone());
    let scene = Scene::parse(toml, name).unwrap_or_else(|e| panic!("{e}"));
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    store.spawn_scene(&scene, &mut world);
    propagate_transforms(&mut world);
    let (camera, _) = camera_or_framed(&mut world, &store, width as f32 / height as f32);
    let settings = FrameSettings {
        background: scene.background,
        ..FrameSettings::default()
    };
    let (hdr, report) = renderer
        .render_image(
            &world,
            &store,
            camera,
            (width, height),
            &settings,
            |_, _| {},
        )
        .unwrap();
    println!("{report}");
    let actual = output::to_srgb8(&hdr, Exposure::default());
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

#[test]
fn showcase_matches_reference() {
    render_scene(
        "showcase",
        radiant::SHOWCASE,
        320,
        180,
        Tolerance {
            mean: 0.004,
            p99: 0.03,
        },
    );
}

#[test]
fn shapes_and_models_match_reference() {
    let scene = r#"
        [[lights]]
        type = "directional"
        theta = 40
        phi = 30
        irradiance = 2.0

        [[lights]]
        type = "ambient"
        radiance = 0.1

        [materials.blue]
        ka = [0.1, 0.2, 0.6]
        kd = [0.1, 0.2, 0.6]
        ks = 0.3
        shininess = 30

        [materials.glow]
        emission = [2.0, 1.2, 0.4]
        kd = 0

        [[entities]]
        mesh = { shape = "torus", major = 0.8, minor = 0.3, segments = 32, sides = 16 }
        material = "blue"
        shading = "gouraud"
        rotation = { euler = [60, 0, 0] }
        translation = [-2.2, 0, 0]

        [[entities]]
        mesh = { shape = "cylinder", radius = 0.6, height = 1.4, segments = 24 }
        material = "blue"
        shading = "flat"
        translation = [0, 0, 0]

        [[entities]]
        mesh = { shape = "cube", size = 1.1 }
        material = "blue"
        shading = "blinn-phong"
        rotation = { euler = [30, 40, 0] }
        translation = [2.2, 0, 0]

        [[entities]]
        mesh = { shape = "icosphere", radius = 0.3, level = 2 }
        material = "glow"
        shading = "unlit"
        translation = [0, 1.3, 0]
    "#;
    render_scene(
        "shapes",
        scene,
        320,
        160,
        Tolerance {
            mean: 0.004,
            p99: 0.03,
        },
    );
}
