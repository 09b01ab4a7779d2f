//! GPU posing, end to end: the Khronos skinned samples, posed by their clips at several
//! times, drawn by every lit raster model with a shadow-casting light, posed on the GPU (from
//! the rest mesh and the joint palette) and again from the same pose computed on the CPU and
//! uploaded. The two images must agree within an explicit tolerance; on failure both and
//! their difference are written under `target/test-output/posing/`.

use std::time::Duration;

use glam::Vec3;
use hecs::World;
use radiant_assets::AssetServer;
use radiant_raster::testing::{hdr_stats, renderer_or_skip};
use radiant_raster::{RenderSettings, Renderer};
use radiant_scene::animation::{AnimationPlayer, sample_animations};
use radiant_scene::pose::{PoseInputs, PosedMesh, pose_meshes, update_pose_inputs};
use radiant_scene::{
    Aabb, Camera, DirectionalLight, Mesh, Shading, Transform, propagate_transforms,
};

/// The largest relative pixel error ([`hdr_stats`]) and the mean one that the two posings
/// may show: none on llvmpipe and lavapipe (the shader performs the CPU's operations in its
/// order), a few edge pixels where a GPU fuses a multiply and an add and a triangle edge
/// moves by a rounding.
const MAX_DIFF: f32 = 1.0;
const MEAN_DIFF: f32 = 1e-3;

fn render(
    r: &mut Renderer,
    world: &World,
    store: &radiant_assets::AssetStore,
    camera: hecs::Entity,
    shading: Shading,
) -> (image::Rgba32FImage, radiant_raster::FrameStats) {
    let target = r.create_target(96, 96).expect("target");
    let settings = RenderSettings {
        force: Some(shading),
        ..RenderSettings::default()
    };
    let stats = r
        .render(world, store, camera, &target, &settings)
        .expect("render");
    (target.read(r.context()).expect("read back"), stats)
}

fn check_model(r: &mut Renderer, dir: &str, file: &str, test: &str) {
    let Some(dir) = radiant_testdata::dir(dir, test) else {
        return;
    };
    let mut server = AssetServer::new(&dir);
    let mut world = World::new();
    let model = server.load_model(dir.join(file));
    let root = server.spawn_model(&mut world, model, Transform::IDENTITY);
    server.update_until_idle(&mut world, Duration::from_secs(30));
    let mut player = AnimationPlayer::new(0);
    player.paused = true;
    world.insert_one(root, player).unwrap();
    propagate_transforms(&mut world);
    // Frame the rest pose's bounds from the front, with a floor under it and a light
    // from above that casts its shadow there.
    let bounds = world
        .query::<&PosedMesh>()
        .iter()
        .map(|p| p.rest.aabb())
        .fold(Aabb::EMPTY, Aabb::union);
    assert!(!bounds.is_empty(), "{file}: no posed mesh");
    let (center, size) = (bounds.center(), bounds.size().length().max(1e-3));
    let camera = world.spawn((
        Camera::default(),
        Transform::looking_at(
            center + Vec3::new(0.3, 0.4, 1.0) * 1.6 * size,
            center,
            Vec3::Y,
        ),
    ));
    let floor = server
        .store
        .meshes
        .insert(Mesh::plane(4.0 * size, 4.0 * size, 1));
    world.spawn((
        floor,
        Transform::from_translation(center - Vec3::Y * size * 0.6),
    ));
    world.spawn((
        DirectionalLight {
            irradiance: Vec3::splat(3.0),
            direction: Vec3::new(0.2, -1.0, -0.3).normalize(),
        },
        Transform::IDENTITY,
    ));
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("posing");
    let mut phong = Vec::new();
    for t in [0.0f32, 0.45, 1.3] {
        world.get::<&mut AnimationPlayer>(root).unwrap().seek(t);
        sample_animations(&mut world);
        propagate_transforms(&mut world);
        update_pose_inputs(&mut world);
        for shading in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
            let (gpu, stats) = render(r, &world, &server.store, camera, shading);
            // Each new pose is posed once, for the first model that draws it (and again for
            // flat, whose posed copy has its face records; and after the CPU's draw below
            // replaced the copy).
            assert!(
                stats.uploads.posed_on_gpu > 0,
                "{file} at {t} s, {shading:?}: nothing was posed on the GPU"
            );
            assert_eq!(
                stats.visible_entities, 2,
                "{file}: the model and the floor are drawn"
            );

            // The same pose on the CPU: the store's posed meshes, drawn as plain meshes.
            pose_meshes(&mut world, &mut server.store.meshes);
            let stripped: Vec<hecs::Entity> = world
                .query::<(hecs::Entity, &PosedMesh)>()
                .iter()
                .map(|(e, _)| e)
                .collect();
            let saved: Vec<(hecs::Entity, PosedMesh, PoseInputs)> = stripped
                .iter()
                .map(|&e| {
                    let (p, i) = world.remove::<(PosedMesh, PoseInputs)>(e).unwrap();
                    (e, p, i)
                })
                .collect();
            let (cpu, cpu_stats) = render(r, &world, &server.store, camera, shading);
            for (e, p, i) in saved {
                world.insert(e, (p, i)).unwrap();
            }
            assert_eq!(cpu_stats.uploads.posed_on_gpu, 0);

            let (s, diff) = hdr_stats(&gpu, &cpu);
            let name = format!("{}-{t}-{shading:?}", file.trim_end_matches(".gltf"));
            let (max, mean) = (s.pixels.max, s.pixels.mean);
            if max > MAX_DIFF || mean > MEAN_DIFF {
                std::fs::create_dir_all(&out).unwrap();
                let _ = image::DynamicImage::ImageRgba32F(gpu.clone())
                    .to_rgba8()
                    .save(out.join(format!("{name}-gpu.png")));
                let _ = image::DynamicImage::ImageRgba32F(cpu.clone())
                    .to_rgba8()
                    .save(out.join(format!("{name}-cpu.png")));
                let _ = diff.save(out.join(format!("{name}-diff.png")));
                panic!(
                    "{name}: GPU and CPU posing differ: {s} (tolerances {MAX_DIFF} per pixel, {MEAN_DIFF} on average); images in {}",
                    out.display()
                );
            }
            eprintln!("{name}: {s}");
            if shading == Shading::Phong {
                phong.push(gpu);
            }
        }
    }
    // The pose moves: the test is not comparing two images of nothing.
    let moved = hdr_stats(&phong[0], &phong[2]).0;
    assert!(
        moved.pixels.max > 0.5,
        "{file}: the pose at 1.3 s looks like the one at 0 s ({moved})"
    );
}

#[test]
fn gpu_posing_draws_what_cpu_posing_draws() {
    let Some(mut r) = renderer_or_skip("gpu_posing_draws_what_cpu_posing_draws") else {
        return;
    };
    // A software adapter poses on the CPU by default: this test is about the GPU's posing.
    assert!(
        r.set_gpu_posing(true),
        "this adapter runs no compute shaders: {}",
        r.context().adapter
    );
    check_model(
        &mut r,
        "gltf/RiggedSimple/glTF",
        "RiggedSimple.gltf",
        "gpu_posing_draws_what_cpu_posing_draws",
    );
    check_model(
        &mut r,
        "gltf/SimpleSkin/glTF",
        "SimpleSkin.gltf",
        "gpu_posing_draws_what_cpu_posing_draws",
    );
}
