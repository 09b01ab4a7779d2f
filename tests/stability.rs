//! The stress suite: random hostile scenes through every pass (no NaN or Inf pixel, no
//! panic), and self-shadowing measured on a lit plane at every scale and offset.

use std::sync::{Mutex, OnceLock};

use proptest::prelude::*;
use radiant::crates::raster::testing::renderer_or_skip;
use radiant::glam::{Quat, Vec3};
use radiant::{
    AssetStore, Backend, Camera, DirectionalLight, FrameSettings, Integrator, Lobe, Material, Mesh,
    PointLight, Renderer, Shading, ShadingModel, SpotLight, TraceSettings, Transform,
    propagate_transforms,
};

/// One GPU renderer for the whole suite (`None` without an adapter, when the CPU passes still
/// run).
fn gpu() -> &'static Mutex<Option<Renderer>> {
    static R: OnceLock<Mutex<Option<Renderer>>> = OnceLock::new();
    R.get_or_init(|| {
        Mutex::new(renderer_or_skip("stability").map(|r| Renderer::new(r.context().clone())))
    })
}

fn cases_run() -> &'static Mutex<(u64, u64)> {
    static C: OnceLock<Mutex<(u64, u64)>> = OnceLock::new();
    C.get_or_init(|| Mutex::new((0, 0)))
}

#[derive(Clone, Debug)]
enum ShapeKind {
    Sphere(u32),
    Cube,
    Plane,
    /// Degenerate and sliver triangles, duplicated vertices, zero-length and NaN normals.
    Hostile,
}

fn hostile_mesh(seed: u32) -> Mesh {
    let mut positions = vec![
        Vec3::ZERO,
        Vec3::X,
        Vec3::Y,
        Vec3::X * 2.0,             // collinear with 0 and 1: a zero-area triangle
        Vec3::new(1e-7, 0.0, 0.0), // a sliver
        Vec3::Y,                   // a duplicated vertex
        Vec3::new(0.5, 0.5, 1e-9),
    ];
    positions.rotate_left((seed % 7) as usize);
    let indices = vec![0, 1, 2, 0, 1, 3, 0, 4, 2, 2, 5, 1, 6, 0, 1, 1, 1, 1];
    let mut m = Mesh::from_triangles(positions, indices);
    let n = m.normals.len();
    m.normals[seed as usize % n] = Vec3::ZERO;
    if seed.is_multiple_of(3) {
        // A NaN normal makes the mesh invalid: it must be reported and skipped, not drawn.
        m.normals[(seed as usize + 1) % n] = Vec3::NAN;
    }
    m
}

#[derive(Clone, Debug)]
struct Entity {
    shape: ShapeKind,
    scale: f32,
    offset: Vec3,
    rotation: Quat,
    shininess: f32,
    shading: ShadingModel,
    mirror: bool,
}

#[derive(Clone, Debug)]
enum LightSpec {
    /// A point light at the entity's centre (inside or on its surface).
    PointInside(f32),
    Spot {
        angle_deg: f32,
        exponent: f32,
    },
    Directional(Vec3),
}

fn entity() -> impl Strategy<Value = Entity> {
    let shape = prop_oneof![
        (0u32..3).prop_map(ShapeKind::Sphere),
        Just(ShapeKind::Cube),
        Just(ShapeKind::Plane),
        Just(ShapeKind::Hostile),
    ];
    let scale = (-4.0f32..6.0).prop_map(|e| 10f32.powf(e));
    let offset = prop_oneof![
        Just(Vec3::ZERO),
        (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0, 0.0f32..6.0)
            .prop_map(|(x, y, z, e)| Vec3::new(x, y, z) * 10f32.powf(e)),
    ];
    let rotation = (0.0f32..6.3, 0.0f32..6.3)
        .prop_map(|(a, b)| Quat::from_rotation_y(a) * Quat::from_rotation_x(b));
    let shininess = prop_oneof![
        Just(0.0f32),
        0.0f32..10.0,
        10.0f32..10_000.0,
        Just(10_000.0)
    ];
    // The six models, in the order (and so with the random draws) they have always had.
    let shading = prop_oneof![
        Just(ShadingModel::of(Shading::Unlit)),
        Just(ShadingModel::of(Shading::Flat)),
        Just(ShadingModel::of(Shading::Gouraud)),
        Just(ShadingModel::of(Shading::Phong)),
        Just(ShadingModel::BLINN_PHONG),
        Just(ShadingModel::of(Shading::RayTraced)),
    ];
    (
        shape,
        scale,
        offset,
        rotation,
        shininess,
        shading,
        any::<bool>(),
    )
        .prop_map(
            |(shape, scale, offset, rotation, shininess, shading, mirror)| Entity {
                shape,
                scale,
                offset,
                rotation,
                shininess,
                shading,
                mirror,
            },
        )
}

fn light() -> impl Strategy<Value = LightSpec> {
    prop_oneof![
        (0.0f32..1e4).prop_map(LightSpec::PointInside),
        (
            prop_oneof![Just(0.0f32), Just(180.0), 0.0f32..180.0],
            0.0f32..100.0
        )
            .prop_map(|(angle_deg, exponent)| LightSpec::Spot {
                angle_deg,
                exponent
            }),
        (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0)
            .prop_map(|(x, y, z)| LightSpec::Directional(Vec3::new(x, y, z))),
    ]
}

/// Builds the world; the camera is aimed at the first entity, from close by or grazing.
fn build(
    entities: &[Entity],
    lights: &[LightSpec],
    grazing: bool,
) -> (hecs::World, AssetStore, hecs::Entity) {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    for (i, e) in entities.iter().enumerate() {
        let mesh = match e.shape {
            ShapeKind::Sphere(l) => Mesh::icosphere(1.0, l),
            ShapeKind::Cube => Mesh::cube(1.0),
            ShapeKind::Plane => Mesh::plane(2.0, 2.0, 2),
            ShapeKind::Hostile => hostile_mesh(i as u32 * 7 + 3),
        };
        let m = store.meshes.insert(mesh);
        let mat = store.materials.insert(Material {
            kr: if e.mirror {
                Vec3::splat(0.8)
            } else {
                Vec3::ZERO
            },
            ..Material::phong(Vec3::splat(0.6), Vec3::splat(0.4), e.shininess)
                .with_lobe(e.shading.lobe.unwrap_or(Lobe::Phong))
        });
        let t = Transform {
            translation: e.offset,
            rotation: e.rotation,
            scale: Vec3::splat(e.scale),
        };
        world.spawn((t, m, mat, e.shading.shading));
        if let Some(l) = lights.get(i) {
            match *l {
                LightSpec::PointInside(intensity) => {
                    world.spawn((
                        PointLight::new(intensity),
                        Transform::from_translation(e.offset),
                    ));
                }
                LightSpec::Spot {
                    angle_deg,
                    exponent,
                } => {
                    world.spawn((
                        SpotLight::new(100.0, angle_deg.to_radians(), exponent),
                        Transform::looking_at(
                            e.offset + Vec3::Y * e.scale * 2.0,
                            e.offset,
                            Vec3::Z,
                        ),
                    ));
                }
                LightSpec::Directional(d) => {
                    world.spawn((DirectionalLight::new(Vec3::ONE, d),));
                }
            }
        }
    }
    let first = &entities[0];
    let target = first.offset;
    let eye = if grazing {
        // Along the surface of a plane through the first entity, nearly tangent.
        target + (first.rotation * Vec3::new(3.0, 1e-3, 0.0)) * first.scale
    } else {
        target + Vec3::new(0.3, 0.5, 3.0) * first.scale
    };
    let camera = world.spawn((
        Camera::perspective(
            50f32.to_radians(),
            (first.scale * 1e-3).max(1e-6),
            (first.scale * 1e3).min(1e30),
        ),
        Transform::looking_at(eye, target, Vec3::Y),
    ));
    propagate_transforms(&mut world);
    (world, store, camera)
}

fn all_finite(img: &radiant::image::Rgba32FImage) -> Result<(), String> {
    match img
        .pixels()
        .position(|p| p.0.iter().any(|v| !v.is_finite()))
    {
        None => Ok(()),
        Some(i) => Err(format!(
            "pixel {i} is {:?}",
            img.pixels().nth(i).map(|p| p.0)
        )),
    }
}

/// The seed of the random cases: fixed, so that every run (CI's included) tests the same
/// cases and a failure reproduces, unless `PROPTEST_RNG_SEED` asks for others.
fn seed() -> proptest::test_runner::RngSeed {
    use proptest::test_runner::RngSeed;
    match ProptestConfig::default().rng_seed {
        RngSeed::Random => RngSeed::Fixed(0x57ab_1e00),
        chosen => chosen,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 192, failure_persistence: None, rng_seed: seed(), ..ProptestConfig::default() })]

    #[test]
    fn every_pass_gives_finite_pixels_on_hostile_scenes(
        entities in proptest::collection::vec(entity(), 1..5),
        lights in proptest::collection::vec(light(), 0..4),
        grazing in any::<bool>(),
    ) {
        let (world, store, camera) = build(&entities, &lights, grazing);
        let size = (24, 16);
        let trace = TraceSettings { spp: 2, max_depth: 4, seed: 1, ..TraceSettings::default() };
        let mut passes = 0;
        // The CPU passes: Whitted with each entity's own model, and the path tracer.
        let mut cpu = Renderer::cpu_only();
        for (integrator, backend) in [(Integrator::PerEntity, Backend::Cpu), (Integrator::Path, Backend::Cpu)] {
            let settings = FrameSettings { integrator, backend, trace, ..FrameSettings::default() };
            let (img, _) = cpu.render_image(&world, &store, camera, size, &settings, |_, _| {}).map_err(|e| TestCaseError::fail(e.to_string()))?;
            all_finite(&img).map_err(|e| TestCaseError::fail(format!("{integrator:?} {backend:?}: {e}")))?;
            passes += 1;
        }
        // The GPU: every raster model forced on everything, then each entity's own model with
        // ray-traced ones composited.
        let mut guard = gpu().lock().unwrap_or_else(|e| e.into_inner());
        if let Some(r) = guard.as_mut() {
            for force in [Shading::Unlit, Shading::Flat, Shading::Gouraud, Shading::Phong].map(|s| Some(ShadingModel::of(s))).into_iter().chain([Some(ShadingModel::BLINN_PHONG), None]) {
                let settings = FrameSettings { force: force.map(|m| m.shading), force_lobe: force.and_then(|m| m.lobe), trace, ..FrameSettings::default() };
                let (img, _) = r.render_image(&world, &store, camera, size, &settings, |_, _| {}).map_err(|e| TestCaseError::fail(e.to_string()))?;
                all_finite(&img).map_err(|e| TestCaseError::fail(format!("{force:?}: {e}")))?;
                passes += 1;
            }
        }
        let mut c = cases_run().lock().unwrap_or_else(|e| e.into_inner());
        c.0 += 1;
        c.1 += passes;
        if c.0.is_multiple_of(16) {
            println!("stress suite: {} scenes, {} renders, no NaN or Inf pixel", c.0, c.1);
        }
    }
}

/// A plane lit by a point and a directional light, traced (Whitted, then the path tracer's
/// direct light): every pixel must be as bright as unshadowed local shading says.
fn wrongly_shadowed(scale: f32, offset: Vec3, integrator: Integrator) -> (u64, u64) {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let plane = store.meshes.insert(Mesh::plane(1.0, 1.0, 8));
    let white = store.materials.insert(Material::diffuse(Vec3::ONE));
    let tilt = Quat::from_rotation_x(0.25) * Quat::from_rotation_z(-0.15);
    let t = Transform {
        translation: offset,
        rotation: tilt,
        scale: Vec3::splat(scale),
    };
    world.spawn((t, plane, white, Shading::RayTraced));
    let up = tilt * Vec3::Y;
    world.spawn((
        PointLight::new(scale * scale * 4.0),
        Transform::from_translation(offset + up * scale * 2.0),
    ));
    world.spawn((DirectionalLight::new(
        Vec3::ONE,
        -(up + tilt * Vec3::X * 0.3),
    ),));
    let eye = offset + (up * 1.2 + tilt * Vec3::Z * 0.9) * scale;
    let camera = world.spawn((
        Camera::perspective(40f32.to_radians(), scale * 1e-3, scale * 1e2),
        Transform::looking_at(eye, offset, Vec3::Y),
    ));
    propagate_transforms(&mut world);
    let (w, h) = (48, 36);
    let settings = FrameSettings {
        integrator,
        backend: Backend::Cpu,
        trace: TraceSettings {
            spp: 1,
            max_depth: 1,
            ..TraceSettings::default()
        },
        ..FrameSettings::default()
    };
    let mut r = Renderer::cpu_only();
    let (img, _) = r
        .render_image(&world, &store, camera, (w, h), &settings, |_, _| {})
        .unwrap();
    // The unshadowed expectation at each pixel, from the exact ray–plane hit.
    let lights = radiant::collect_lights(&world);
    let cam = *world.get::<&Camera>(camera).unwrap();
    let g = *world.get::<&radiant::GlobalTransform>(camera).unwrap();
    let (mut wrong, mut total) = (0, 0);
    for y in 0..h {
        for x in 0..w {
            let (o, d) = cam.primary_ray(
                &g,
                radiant::glam::Vec2::new(x as f32 + 0.5, y as f32 + 0.5),
                w,
                h,
            );
            let (o64, d64, n64, c64) =
                (o.as_dvec3(), d.as_dvec3(), up.as_dvec3(), offset.as_dvec3());
            let tt = (c64 - o64).dot(n64) / d64.dot(n64);
            if tt.is_nan() || tt <= 0.0 {
                continue;
            }
            let p = (o64 + d64 * tt).as_vec3();
            let local = tilt.inverse() * (p - offset) / scale;
            if local.x.abs() > 0.45 || local.z.abs() > 0.45 {
                continue;
            }
            let want = radiant::shade(
                &radiant::Surface {
                    position: p,
                    normal: up,
                },
                o,
                &Material::diffuse(Vec3::ONE),
                &lights,
            );
            let got = img.get_pixel(x, y).0;
            total += 1;
            if (got[0] as f64) < 0.9 * want.x as f64 {
                wrong += 1;
            }
        }
    }
    (wrong, total)
}

#[test]
fn no_self_shadowing_at_any_scale_or_offset() {
    let (mut cases, mut unrepresentable) = (0, 0);
    for integrator in [Integrator::PerEntity, Integrator::Path] {
        for exp in -4..=6 {
            let scale = 10f32.powi(exp);
            for offset in [0.0f32, 1e3, 1e6] {
                // f32 cannot place a surface smaller than ~10⁴ ulps of its distance from the
                // origin; such combinations are skipped (and counted).
                if offset > 0.0 && scale < offset * 1e-4 {
                    unrepresentable += 1;
                    continue;
                }
                let off = Vec3::new(offset, -offset * 0.4, offset * 0.7);
                let (wrong, total) = wrongly_shadowed(scale, off, integrator);
                println!(
                    "{integrator:?}, scale {scale:e}, offset {:e}: {wrong} of {total} pixels wrongly shadowed",
                    off.length()
                );
                assert!(
                    total > 300,
                    "too few pixels ({total}) at scale {scale}, offset {offset}"
                );
                assert_eq!(
                    wrong, 0,
                    "self-shadowing at scale {scale}, offset {offset} ({integrator:?})"
                );
                cases += 1;
            }
        }
    }
    println!(
        "self-shadowing: 0 wrongly shadowed pixels in {cases} (scale, offset, integrator) cases; \
         {unrepresentable} skipped where f32 cannot place the surface (scale < 1e-4 × offset)"
    );
}
