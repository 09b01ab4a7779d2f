//! radiant's path tracer against Mitsuba 3 under an environment image: a diffuse sphere, a
//! smooth conductor and a rough one, lit by a generated sky with a sun disc and coloured
//! panels. The environment and Mitsuba's render are made by
//! `tests/references/mitsuba/environment.py` (its docstring says how) and committed:
//! `tests/references/mitsuba-environment-sky.exr` and `mitsuba-environment.exr`. The scene
//! here is the script's; the two change together.

use std::path::Path;

use radiant::crates::raster::testing::{HdrTolerance, compare_hdr_against};
use radiant::glam::Vec3;
use radiant::image::Rgba32FImage;
use radiant::{
    AnalyticSphere, AssetStore, Backend, Camera, Environment, FrameSettings, Integrator, Material,
    Mesh, Renderer, Shading, TraceSettings, Transform, propagate_transforms,
};

const WIDTH: u32 = 120;
const HEIGHT: u32 = 48;

fn references() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/references"))
}

/// The script's scene: three spheres of radius 0.5 in a row under the sky, Mitsuba's camera.
fn scene(store: &mut AssetStore) -> (hecs::World, hecs::Entity) {
    let sky_path = references().join("mitsuba-environment-sky.exr");
    let sky = radiant::crates::assets::texture::load_environment(&sky_path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; tests/references/mitsuba/environment.py writes it",
            sky_path.display()
        )
    });
    let mut world = hecs::World::new();
    let mesh = store.meshes.insert(Mesh::icosphere(0.5, 4));
    let rough = Material::metallic_roughness(Vec3::ONE, 1.0, 0.5);
    for (x, material) in [
        (-1.15, Material::diffuse(Vec3::new(0.7, 0.5, 0.3))),
        (0.0, Material::mirror(Vec3::new(0.9, 0.8, 0.6))),
        // GGX α = roughness² = 0.25; a white metal's Fresnel is 1 at every angle, as
        // Mitsuba's `material = "none"` is.
        (1.15, rough),
    ] {
        let m = store.materials.insert(material);
        world.spawn((
            Transform::from_translation(Vec3::new(x, 0.5, 0.0)),
            mesh,
            m,
            Shading::Phong,
            AnalyticSphere { radius: 0.5 },
        ));
    }
    let map = store.textures.insert(sky);
    world.spawn((Environment::new(map),));
    let camera = world.spawn((
        Camera::perspective(24f32.to_radians(), 0.1, 100.0),
        Transform::looking_at(Vec3::new(0.0, 1.2, 6.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y),
    ));
    propagate_transforms(&mut world);
    (world, camera)
}

fn render(spp: u32) -> Rgba32FImage {
    let mut store = AssetStore::new();
    let (world, camera) = scene(&mut store);
    let settings = FrameSettings {
        integrator: Integrator::Path,
        backend: Backend::Cpu,
        trace: TraceSettings {
            spp,
            max_depth: 64,
            seed: 3,
            ..TraceSettings::default()
        },
        ..FrameSettings::default()
    };
    let (img, _) = Renderer::cpu_only()
        .render_image(
            &world,
            &store,
            camera,
            (WIDTH, HEIGHT),
            &settings,
            |_, _| {},
        )
        .unwrap_or_else(|e| panic!("{e}"));
    img
}

/// The mean radiance of the pixels in columns `[x0, x1)`.
fn mean_of(img: &Rgba32FImage, (x0, x1): (u32, u32)) -> Vec3 {
    let mut sum = Vec3::ZERO;
    for y in 0..img.height() {
        for x in x0..x1 {
            sum += Vec3::from_slice(&img.get_pixel(x, y).0[..3]);
        }
    }
    sum / ((x1 - x0) * img.height()) as f32
}

/// The image's thirds (a sphere each) within 1.5 % of Mitsuba's, and the whole image pixel
/// by pixel.
#[test]
fn the_path_tracer_matches_mitsuba_under_an_environment() {
    let reference_path = references().join("mitsuba-environment.exr");
    assert!(
        reference_path.exists(),
        "{} is missing: run tests/references/mitsuba/environment.py (see its docstring)",
        reference_path.display()
    );
    let image = render(256);
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("image-tests");
    // Per sphere (the image's thirds) and over the whole image.
    let reference = radiant::image::open(&reference_path)
        .unwrap_or_else(|e| panic!("{}: {e}", reference_path.display()))
        .into_rgba32f();
    for (label, columns, tolerance) in [
        ("diffuse", (0, 40), 0.015f32),
        ("mirror", (40, 80), 0.015),
        ("rough conductor", (80, 120), 0.015),
    ] {
        let (a, b) = (mean_of(&image, columns), mean_of(&reference, columns));
        let err = ((a - b).abs() / b).max_element();
        println!("{label}: radiant {a}, Mitsuba {b}: {:+.2} %", err * 100.0);
        assert!(
            err < tolerance,
            "{label}: radiant's mean {a} is {:.2} % off Mitsuba's {b}",
            err * 100.0
        );
    }
    // Measured: the means within 0.53 % (each third, and 0.36 % over the image), the
    // per-pixel error 0.0099 on average and 0.14 at the 99th percentile (the sun's image in
    // the mirror and the spheres' rims, where 256 samples leave their noise).
    let tolerance = HdrTolerance {
        image_mean: 0.01,
        pixel_mean: 0.03,
        pixel_p99: 0.3,
    };
    let stats = compare_hdr_against(
        "mitsuba-environment",
        &image,
        &reference_path,
        &out,
        "path",
        tolerance,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    println!("the path tracer against Mitsuba 3 under the environment: {stats}");
}
