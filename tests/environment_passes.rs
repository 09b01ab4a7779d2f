//! An environment image in every pass: the white furnace (a uniform image of radiance 1 and a
//! white Lambert sphere give 1 in the raster passes, Whitted and the path tracer), each
//! family's raster split sum against the path tracer at roughness 0.1, 0.4 and 0.8, Whitted's
//! non-mirror surfaces against the raster's (the same prefiltered response), and the
//! background every pass shows.

use radiant::crates::raster::testing::{error_stats, renderer_or_skip};
use radiant::crates::scene::Texture;
use radiant::glam::Vec3;
use radiant::image::Rgba32FImage;
use radiant::{
    AssetStore, Backend, Brdf, Camera, Empirical, Environment, FrameSettings, Integrator, Lobe,
    Material, MeasuredBrdf, Mesh, Normalization, Renderer, Shading, TraceSettings, Transform,
    propagate_transforms,
};

#[path = "support/sphere.rs"]
mod sphere;

const SIDE: u32 = 96;

/// An equirectangular image of `f` over directions, twice as wide as high.
fn image(width: u32, f: impl Fn(Vec3) -> Vec3) -> Texture {
    radiant::environment::image_of(width, width / 2, f)
}

/// A studio: a dim gradient, a broad warm key light up and to the right (10°), a blue panel
/// to the left and a green one behind.
fn studio(d: Vec3) -> Vec3 {
    let mut c = Vec3::new(0.2, 0.22, 0.25) * (0.6 + 0.4 * d.y);
    let key = Vec3::new(0.5, 0.6, 0.6).normalize();
    if d.dot(key) > 10f32.to_radians().cos() {
        c += Vec3::new(12.0, 10.0, 8.0);
    }
    if d.x < -0.7 && d.y.abs() < 0.4 {
        c += Vec3::new(0.2, 0.4, 1.5);
    }
    if d.z < -0.8 {
        c += Vec3::new(0.3, 1.2, 0.3);
    }
    c
}

/// The sphere of `material` (or of the measured `table`) under `env`, drawn with `shading`.
fn world(
    material: Material,
    table: Option<&MeasuredBrdf>,
    shading: Shading,
    env: &Texture,
) -> (hecs::World, AssetStore, hecs::Entity) {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let mesh = store.meshes.insert(Mesh::icosphere(1.0, 5));
    let material = match table {
        Some(t) => Material::measured(store.measured.insert(t.clone())),
        None => material,
    };
    let mat = store.materials.insert(material);
    world.spawn((Transform::IDENTITY, mesh, mat, shading));
    let map = store.textures.insert(env.clone());
    world.spawn((Environment {
        map,
        intensity: 1.0,
        rotation: 0.4,
    },));
    let camera = world.spawn((
        Camera::perspective(32f32.to_radians(), 0.1, 100.0),
        Transform::looking_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, Vec3::Y),
    ));
    propagate_transforms(&mut world);
    (world, store, camera)
}

fn render(
    facade: &mut Renderer,
    (material, table, env): (Material, Option<&MeasuredBrdf>, &Texture),
    shading: Shading,
    integrator: Integrator,
    backend: Backend,
) -> (Rgba32FImage, hecs::World, hecs::Entity) {
    let (w, store, camera) = world(material, table, shading, env);
    let settings = FrameSettings {
        integrator,
        backend,
        trace: TraceSettings {
            spp: 256,
            max_depth: 8,
            seed: 5,
            ..TraceSettings::default()
        },
        ..FrameSettings::default()
    };
    let (img, _) = facade
        .render_image(&w, &store, camera, (SIDE, SIDE), &settings, |_, _| {})
        .unwrap_or_else(|e| panic!("{e}"));
    (img, w, camera)
}

fn pixel(img: &Rgba32FImage, x: u32, y: u32) -> Vec3 {
    Vec3::from_slice(&img.get_pixel(x, y).0[..3])
}

/// Writes `images` to `target/test-output/NAME-LABEL.exr`, for a failure message.
fn keep(name: &str, images: &[(&str, &Rgba32FImage)]) -> String {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/test-output");
    let _ = std::fs::create_dir_all(&dir);
    let mut written = Vec::new();
    for (label, img) in images {
        let path = dir.join(format!("{name}-{label}.exr"));
        if radiant::image::DynamicImage::ImageRgba32F((*img).clone())
            .save(&path)
            .is_ok()
        {
            written.push(path.display().to_string());
        }
    }
    format!("images: {}", written.join(", "))
}

/// The white furnace: under a uniform image of radiance 1 a white Lambert sphere is 1
/// everywhere, in every raster model, in Whitted and in the path tracer; and the background
/// is the image.
#[test]
fn a_white_lambert_sphere_in_a_uniform_image_is_white_in_every_pass() {
    let name = "a_white_lambert_sphere_in_a_uniform_image_is_white_in_every_pass";
    let Some(gpu) = renderer_or_skip(name) else {
        return;
    };
    let mut facade = Renderer::new(gpu.context().clone());
    let env = image(64, |_| Vec3::ONE);
    let white = Material::diffuse(Vec3::ONE);
    for (label, material, shading, backend, integrator, tolerance) in [
        (
            "phong",
            white,
            Shading::Phong,
            Backend::Gpu,
            Integrator::PerEntity,
            4e-3f32,
        ),
        (
            "gouraud",
            white,
            Shading::Gouraud,
            Backend::Gpu,
            Integrator::PerEntity,
            4e-3,
        ),
        (
            "flat",
            white,
            Shading::Flat,
            Backend::Gpu,
            Integrator::PerEntity,
            4e-3,
        ),
        (
            "phong on the CPU",
            white,
            Shading::Phong,
            Backend::Cpu,
            Integrator::PerEntity,
            1e-4,
        ),
        (
            "whitted",
            white,
            Shading::RayTraced,
            Backend::Cpu,
            Integrator::PerEntity,
            1e-4,
        ),
        (
            "path",
            white,
            Shading::Phong,
            Backend::Cpu,
            Integrator::Path,
            0.03,
        ),
    ] {
        let (img, w, camera) = render(
            &mut facade,
            (material, None, &env),
            shading,
            integrator,
            backend,
        );
        let mut worst = 0.0f32;
        let mut count = 0;
        for y in 0..SIDE {
            for x in 0..SIDE {
                if !sphere::interior(&w, camera, (x, y), SIDE, 0.1) {
                    continue;
                }
                count += 1;
                worst = worst.max((pixel(&img, x, y) - Vec3::ONE).abs().max_element());
            }
        }
        let corner = pixel(&img, 0, 0);
        println!("{label}: worst |L − 1| over {count} interior pixels {worst:.2e}");
        assert!(count > 2000, "{label}: too few interior pixels ({count})");
        assert!(
            worst <= tolerance,
            "{label}: a pixel is {worst} from the furnace's 1; {}",
            keep(name, &[(label, &img)])
        );
        assert!(
            (corner - Vec3::ONE).abs().max_element() < 4e-3,
            "{label}: the background is {corner}, not the image"
        );
    }
}

/// Each family's split sum in the raster's Phong pass, and Whitted's on the same maps,
/// against the path tracer (256 spp) under a studio image, at roughness 0.1, 0.4 and 0.8:
/// the figures of docs/results/environment.md. The tolerances are the approximations' own
/// measured errors with some room; a missing term (the irradiance, the Fresnel split, a
/// rotation) moves a whole sphere by far more.
#[test]
fn each_familys_split_sum_follows_the_path_tracer() {
    let name = "each_familys_split_sum_follows_the_path_tracer";
    let Some(gpu) = renderer_or_skip(name) else {
        return;
    };
    let mut facade = Renderer::new(gpu.context().clone());
    let env = image(512, studio);
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/brdfs/gltf-gold-roughness-0.5.binary"
    );
    let gold = MeasuredBrdf::from_merl(&std::fs::read(path).expect(path)).expect(path);
    let empirical = |lobe, roughness: f32| {
        // The exponent whose equivalent GGX roughness is `roughness`.
        let a2 = roughness.powi(4);
        let e_half = 2.0 / a2 - 2.0;
        let shininess = match lobe {
            Lobe::Phong => e_half / 4.0,
            Lobe::BlinnPhong => e_half,
        };
        Material {
            kd: Vec3::new(0.3, 0.2, 0.1),
            brdf: Brdf::Empirical(Empirical {
                ks: Vec3::splat(0.5),
                shininess,
                lobe,
                normalization: Normalization::Normalized,
            }),
            ..Material::default()
        }
    };
    let mut cases: Vec<(String, Material, Option<&MeasuredBrdf>, f32)> = Vec::new();
    for r in [0.1f32, 0.4, 0.8] {
        cases.push((
            format!("glTF gold r {r}"),
            Material::metallic_roughness(Vec3::new(1.0, 0.766, 0.336), 1.0, r),
            None,
            0.15,
        ));
        cases.push((
            format!("glTF blue plastic r {r}"),
            Material::metallic_roughness(Vec3::new(0.05, 0.15, 0.8), 0.0, r),
            None,
            0.15,
        ));
        cases.push((
            format!("Phong r {r}"),
            empirical(Lobe::Phong, r),
            None,
            0.25,
        ));
        cases.push((
            format!("Blinn-Phong r {r}"),
            empirical(Lobe::BlinnPhong, r),
            None,
            0.25,
        ));
    }
    cases.push((
        "measured gold r 0.5".into(),
        Material::default(),
        Some(&gold),
        0.25,
    ));
    let mut report = Vec::new();
    for (label, material, table, tolerance) in &cases {
        let scene = (*material, *table, &env);
        let (raster, w, camera) = render(
            &mut facade,
            scene,
            Shading::Phong,
            Integrator::PerEntity,
            Backend::Gpu,
        );
        let (whitted, _, _) = render(
            &mut facade,
            scene,
            Shading::RayTraced,
            Integrator::PerEntity,
            Backend::Cpu,
        );
        let (traced, _, _) = render(
            &mut facade,
            scene,
            Shading::Phong,
            Integrator::Path,
            Backend::Cpu,
        );
        // 4×4 blocks of interior pixels, as the ambient test compares them: the path tracer's
        // noise is a quarter of its per-pixel noise there.
        let blocks = |img| {
            sphere::blocks(img, SIDE, |x, y| {
                sphere::interior(&w, camera, (x, y), SIDE, 0.3)
            })
        };
        let reference = blocks(&traced);
        let compare = |img| sphere::block_errors(&blocks(img), &reference, 0.02);
        let ((r, r_all), (wt, w_all)) = (compare(&raster), compare(&whitted));
        let line = format!(
            "{label}: raster vs path, 4×4 blocks: mean {:.3}, p99 {:.3}; whole sphere {r_all:.3}. \
             Whitted vs path: mean {:.3}; whole sphere {w_all:.3}",
            r.mean, r.p99, wt.mean
        );
        println!("{line}");
        report.push(line);
        let kept = || {
            keep(
                name,
                &[
                    ("raster", &raster),
                    ("whitted", &whitted),
                    ("path", &traced),
                ],
            )
        };
        assert!(
            r.count > 200,
            "{label}: too few interior blocks ({})",
            r.count
        );
        assert!(
            r_all < tolerance / 2.0 && r.mean < *tolerance,
            "{label}: the raster's split sum is {r_all:.3} off the path tracer over the sphere, \
             {:.3} per block; {}",
            r.mean,
            kept()
        );
        // Whitted reads the same maps: it follows the raster closely (its image differs by
        // the GPU's f16 maps and its own interpolation of the shading normal).
        let (twin, _) = sphere::block_errors(&blocks(&whitted), &blocks(&raster), 0.02);
        assert!(
            twin.mean < 0.01,
            "{label}: Whitted and the raster differ by {:.4} per block; {}",
            twin.mean,
            kept()
        );
    }
    // The backgrounds: the image in the raster's sky pass, Whitted's and the path tracer's
    // escaping rays alike.
    let (raster, w, camera) = render(
        &mut facade,
        (cases[0].1, None, &env),
        Shading::Phong,
        Integrator::PerEntity,
        Backend::Gpu,
    );
    let (traced, _, _) = render(
        &mut facade,
        (cases[0].1, None, &env),
        Shading::Phong,
        Integrator::Path,
        Backend::Cpu,
    );
    let mut errors = Vec::new();
    for y in 0..SIDE {
        for x in 0..SIDE {
            if !sphere::misses(&w, camera, (x, y), SIDE) {
                continue;
            }
            let (a, b) = (pixel(&raster, x, y), pixel(&traced, x, y));
            errors.push(((a - b).abs() / b.max(Vec3::splat(0.05))).max_element());
        }
    }
    let st = error_stats(&mut errors);
    // Measured 0.0096: the raster reads each pixel's centre, the path tracer its whole
    // footprint, which differ only across the key light's hard edge.
    println!("background: raster's sky against the path tracer's: {st}");
    assert!(
        st.mean < 0.02 && st.count > 2000,
        "the sky pass differs from the traced background by {st}"
    );
}

/// A floor and a box, both shaded by radiosity (or by the path tracer), under `env`, seen
/// from above and in front; the floor is `floor` wide.
fn radiosity_world(env: &Texture, shading: Shading) -> (hecs::World, AssetStore, hecs::Entity) {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let floor = store.meshes.insert(Mesh::plane(4.0, 4.0, 4));
    let cube = store.meshes.insert(Mesh::cube(0.8));
    let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.6)));
    let orange = store
        .materials
        .insert(Material::diffuse(Vec3::new(0.7, 0.4, 0.2)));
    world.spawn((Transform::IDENTITY, floor, grey, shading));
    world.spawn((
        Transform {
            translation: Vec3::new(0.2, 0.4, -0.1),
            rotation: radiant::glam::Quat::from_rotation_y(0.5),
            ..Transform::IDENTITY
        },
        cube,
        orange,
        shading,
    ));
    let map = store.textures.insert(env.clone());
    world.spawn((Environment {
        map,
        intensity: 1.0,
        rotation: 0.4,
    },));
    let camera = world.spawn((
        Camera::perspective(45f32.to_radians(), 0.1, 100.0),
        Transform::looking_at(Vec3::new(0.0, 2.6, 4.2), Vec3::new(0.0, 0.2, 0.0), Vec3::Y),
    ));
    propagate_transforms(&mut world);
    (world, store, camera)
}

/// Radiosity gathers the image to each element with visibility: a white sphere in a uniform
/// image is white, and a floor with a box on it under a studio image follows the path
/// tracer (the box's shadow, the light it bounces onto the floor), shown by `--backend cpu`.
#[test]
fn radiosity_gathers_the_image_with_visibility() {
    let settings = |integrator| FrameSettings {
        integrator,
        backend: Backend::Cpu,
        trace: TraceSettings {
            spp: 256,
            max_depth: 8,
            seed: 5,
            ..TraceSettings::default()
        },
        ..FrameSettings::default()
    };
    let mut facade = Renderer::cpu_only();
    // The furnace. A convex sphere's reflected light all leaves: a few hundred shots say so
    // (shooting every one of its 20 480 patches to the 5 % tolerance takes 14 s and moves
    // nothing).
    let defaults = facade.radiosity_settings();
    facade.set_radiosity_settings(radiant::RadiositySettings {
        convergence: radiant::Convergence {
            max_shots: 256,
            ..defaults.convergence
        },
        ..defaults
    });
    let (mut w, mut store, camera) = world(
        Material::diffuse(Vec3::ONE),
        None,
        Shading::Radiosity,
        &image(64, |_| Vec3::ONE),
    );
    let s = settings(Integrator::PerEntity);
    let report = facade.bake(&mut w, &mut store, &s, |_| {});
    assert_eq!(
        report.outcome,
        radiant::RadiosityOutcome::Solved,
        "{report:?}"
    );
    let (img, _) = facade
        .render_image(&w, &store, camera, (SIDE, SIDE), &s, |_, _| {})
        .unwrap_or_else(|e| panic!("{e}"));
    let mut worst = 0.0f32;
    for y in 0..SIDE {
        for x in 0..SIDE {
            if sphere::interior(&w, camera, (x, y), SIDE, 0.1) {
                worst = worst.max((pixel(&img, x, y) - Vec3::ONE).abs().max_element());
            }
        }
    }
    println!("radiosity furnace: worst |L − 1| {worst:.2e} ({report:?})");
    assert!(
        worst < 0.02,
        "radiosity's furnace is {worst} off 1; {}",
        keep("radiosity-furnace", &[("radiosity", &img)])
    );

    // A floor and a box under the studio.
    facade.set_radiosity_settings(defaults);
    let env = image(512, studio);
    let mut render = |shading, integrator| {
        let (mut w, mut store, camera) = radiosity_world(&env, shading);
        let s = settings(integrator);
        facade.bake(&mut w, &mut store, &s, |_| {});
        let (img, _) = facade
            .render_image(&w, &store, camera, (SIDE, SIDE), &s, |_, _| {})
            .unwrap_or_else(|e| panic!("{e}"));
        (img, w, camera)
    };
    let (solved, w, camera) = render(Shading::Radiosity, Integrator::PerEntity);
    let (traced, _, _) = render(Shading::Phong, Integrator::Path);
    // Blocks whose every corner ray meets the floor (the box stands on it).
    let c = *w.get::<&Camera>(camera).unwrap();
    let g = *w.get::<&radiant::GlobalTransform>(camera).unwrap();
    let on_floor = |x: u32, y: u32| {
        [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
            .iter()
            .all(|(dx, dy)| {
                let p = radiant::glam::Vec2::new(x as f32 + dx, y as f32 + dy);
                let (o, d) = c.primary_ray(&g, p, SIDE, SIDE);
                let t = -o.y / d.y;
                let hit = o + d * t;
                t > 0.0 && hit.x.abs() < 1.9 && hit.z.abs() < 1.9
            })
    };
    let reference = sphere::blocks(&traced, SIDE, on_floor);
    let (st, whole) =
        sphere::block_errors(&sphere::blocks(&solved, SIDE, on_floor), &reference, 0.02);
    println!(
        "radiosity vs path under the studio, 4×4 blocks: {st}; whole floor and box {whole:.4}"
    );
    let kept = || {
        keep(
            "radiosity-studio",
            &[("radiosity", &solved), ("path", &traced)],
        )
    };
    assert!(st.count > 200, "too few blocks on the floor ({})", st.count);
    assert!(
        whole < 0.03 && st.mean < 0.08,
        "radiosity is {whole:.3} off the path tracer over the floor and box, {:.3} per block; {}",
        st.mean,
        kept()
    );
}
