//! The frame schedule: ray-traced entities traced on the CPU and composited by depth with the
//! raster passes; nothing traced when nothing asks for it; and the CPU evaluation of every
//! raster model agreeing with the GPU's.

use radiant::crates::raster::testing::{error_stats, renderer_or_skip};
use radiant::glam::{Quat, Vec3};
use radiant::{
    AssetStore, Backend, Camera, DirectionalLight, FrameSettings, Material, Mesh, PointLight,
    Renderer, Scene, Shading, ShadingModel, Transform, propagate_transforms,
};

fn facade(test: &str) -> Option<Renderer> {
    renderer_or_skip(test).map(|r| Renderer::new(r.context().clone()))
}

/// Per-pixel largest channel difference of two linear images.
fn differences(a: &image::Rgba32FImage, b: &image::Rgba32FImage) -> Vec<f32> {
    a.pixels()
        .zip(b.pixels())
        .map(|(p, q)| (0..3).map(|c| (p.0[c] - q.0[c]).abs()).fold(0.0, f32::max))
        .collect()
}

fn world_with(shadings: [Shading; 3]) -> (hecs::World, AssetStore, hecs::Entity) {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let ball = store.meshes.insert(Mesh::icosphere(0.6, 4));
    let cube = store.meshes.insert(Mesh::cube(1.0));
    let floor = store.meshes.insert(Mesh::plane(8.0, 8.0, 4));
    let red = store.materials.insert(Material::phong(
        Vec3::new(0.8, 0.2, 0.1),
        Vec3::splat(0.4),
        40.0,
    ));
    let mirror = store.materials.insert(Material {
        kd: Vec3::splat(0.1),
        kr: Vec3::splat(0.8),
        ..Material::default()
    });
    let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.6)));
    // A mirror sphere in front of a cube, and the cube partly in front of... the floor and a
    // red sphere, so occlusion runs both ways between traced and rasterised entities.
    world.spawn((
        Transform::from_translation(Vec3::new(-0.4, 0.6, 0.8)),
        ball,
        mirror,
        shadings[0],
    ));
    world.spawn((
        Transform::from_translation(Vec3::new(0.3, 0.5, -0.4))
            .with_rotation(Quat::from_rotation_y(0.5)),
        cube,
        red,
        shadings[1],
    ));
    world.spawn((
        Transform::from_translation(Vec3::new(0.9, 0.6, -1.6)),
        ball,
        red,
        shadings[2],
    ));
    world.spawn((Transform::IDENTITY, floor, grey, Shading::Phong));
    world.spawn((
        PointLight::new(15.0),
        Transform::from_translation(Vec3::new(2.0, 3.0, 2.0)),
    ));
    world.spawn((DirectionalLight::new(
        Vec3::splat(0.8),
        Vec3::new(-0.2, -1.0, -0.5),
    ),));
    let camera = world.spawn((
        Camera::perspective(45f32.to_radians(), 0.1, 50.0),
        Transform::looking_at(Vec3::new(0.5, 2.0, 4.5), Vec3::new(0.0, 0.5, 0.0), Vec3::Y),
    ));
    propagate_transforms(&mut world);
    (world, store, camera)
}

#[test]
fn a_scene_without_ray_traced_entities_casts_no_ray_and_builds_no_bvh() {
    let Some(mut r) = facade("a_scene_without_ray_traced_entities_casts_no_ray_and_builds_no_bvh")
    else {
        return;
    };
    let (world, store, camera) = world_with([Shading::Phong, Shading::Gouraud, Shading::Flat]);
    let (_, report) = r
        .render_image(
            &world,
            &store,
            camera,
            (64, 48),
            &FrameSettings::default(),
            |_, _| {},
        )
        .unwrap();
    println!("{report}");
    assert!(
        report.trace.is_none(),
        "no ray-traced entity: no trace report"
    );
    assert_eq!(r.traced_meshes(), 0, "no BVH was built");
    assert!(report.to_string().contains("0 rays, no BVH"));
}

#[test]
fn traced_and_rasterised_entities_occlude_each_other_exactly() {
    let Some(mut r) = facade("traced_and_rasterised_entities_occlude_each_other_exactly") else {
        return;
    };
    let (world, store, camera) =
        world_with([Shading::RayTraced, Shading::Phong, Shading::RayTraced]);
    let (w, h) = (160, 120);
    let (gpu, report) = r
        .render_image(
            &world,
            &store,
            camera,
            (w, h),
            &FrameSettings::default(),
            |_, _| {},
        )
        .unwrap();
    println!("{report}");
    let trace = report.trace.expect("ray-traced entities are traced");
    assert!(
        trace.traced_pixels < (w * h) as u64,
        "only the covered region is traced ({} pixels)",
        trace.traced_pixels
    );
    assert!(trace.rays.reflection > 0 && trace.rays.shadow > 0);
    // The CPU backend traces every pixel and shades the raster entities itself: where both agree,
    // the composite put every surface in front of the right one.
    let cpu_settings = FrameSettings {
        backend: Backend::Cpu,
        ..FrameSettings::default()
    };
    let (cpu, _) = r
        .render_image(&world, &store, camera, (w, h), &cpu_settings, |_, _| {})
        .unwrap();
    let mut d = differences(&gpu, &cpu);
    let off = d.iter().filter(|&&e| e > 0.02).count() as f32 / d.len() as f32;
    let st = error_stats(&mut d);
    // Metric: per-pixel largest channel difference in linear radiance. Edge pixels may differ
    // (rasterisation rules against ray hits at pixel centres), so the bound is on the fraction
    // of pixels off by more than 0.02 and on the mean.
    println!(
        "GPU composite vs CPU backend: {st}; {:.3} % of pixels off by more than 0.02",
        off * 100.0
    );
    assert!(
        off <= 0.01,
        "{:.2} % of pixels differ by more than 0.02 (tolerance 1 %)",
        off * 100.0
    );
    assert!(st.mean <= 0.003, "mean difference {} > 0.003", st.mean);
}

/// A window's frame (`render` into a GPU target) blends the traced pixels over the target on
/// the GPU; a one-shot image (`render_image`) composites them in memory. Both give the same
/// image, up to the target's f16 rounding of the traced pixels, and the GPU blend reads
/// nothing back. Across frames the target keeps no stale overlay.
#[test]
fn the_gpu_overlay_matches_the_in_memory_composite() {
    let Some(mut r) = facade("the_gpu_overlay_matches_the_in_memory_composite") else {
        return;
    };
    let (mut world, store, camera) =
        world_with([Shading::RayTraced, Shading::Phong, Shading::RayTraced]);
    let (w, h) = (160, 120);
    let settings = FrameSettings::default();
    let target = r.create_target(w, h).unwrap();
    for frame in 0..2 {
        let report = r
            .render(&world, &store, camera, &target, &settings)
            .unwrap();
        let trace = report.trace.expect("ray-traced entities are traced");
        assert!(trace.composited_pixels > 0);
        let gpu = target.read(r.context().unwrap()).unwrap();
        let (memory, one_shot) = r
            .render_image(&world, &store, camera, (w, h), &settings, |_, _| {})
            .unwrap();
        assert_eq!(
            one_shot.trace.map(|t| t.composited_pixels),
            Some(trace.composited_pixels)
        );
        // f16 keeps 11 significant bits: a relative error of at most 2⁻¹¹ per channel.
        let worst = gpu
            .pixels()
            .zip(memory.pixels())
            .map(|(p, q)| {
                (0..3)
                    .map(|c| (p.0[c] - q.0[c]).abs() / q.0[c].abs().max(1e-3))
                    .fold(0.0, f32::max)
            })
            .fold(0.0, f32::max);
        println!("frame {frame}: worst relative difference {worst:.2e}");
        assert!(worst <= 1.0 / 2048.0, "frame {frame}: {worst} > 2⁻¹¹");
        // The second frame moves the mirror sphere, so the overlay's rectangle moves with it.
        let first = world
            .query_mut::<(&mut Transform, &Shading)>()
            .into_iter()
            .find(|(_, s)| **s == Shading::RayTraced)
            .map(|(t, _)| t);
        if let Some(t) = first {
            t.translation.x += 0.3;
        }
        propagate_transforms(&mut world);
    }
}

/// A renderer keeps its traced layer between frames: an unchanged frame casts no ray, a moved
/// raster entity re-traces only the pixels whose rays reach it, a moved camera or a changed
/// light re-traces every covered pixel, and each frame equals a fresh renderer's bit for bit.
#[test]
fn a_kept_traced_layer_gives_a_fresh_frame_bit_for_bit() {
    let Some(mut kept) = facade("a_kept_traced_layer_gives_a_fresh_frame_bit_for_bit") else {
        return;
    };
    let ctx = kept.context().unwrap().clone();
    let (mut world, store, camera) =
        world_with([Shading::RayTraced, Shading::Phong, Shading::RayTraced]);
    let (w, h) = (160, 120);
    let settings = FrameSettings::default();
    let (a, b) = (
        kept.create_target(w, h).unwrap(),
        kept.create_target(w, h).unwrap(),
    );
    let cube = world
        .query::<(radiant::hecs::Entity, &Shading)>()
        .iter()
        .find(|(_, s)| **s == Shading::Phong)
        .map(|(e, _)| e)
        .unwrap();
    let light = world
        .query::<(radiant::hecs::Entity, &PointLight)>()
        .iter()
        .map(|(e, _)| e)
        .next()
        .unwrap();
    for step in [
        "first",
        "unchanged",
        "cube moved",
        "camera moved",
        "light changed",
    ] {
        match step {
            "cube moved" => {
                world.get::<&mut Transform>(cube).unwrap().translation.x += 0.1;
            }
            "camera moved" => {
                world.get::<&mut Transform>(camera).unwrap().translation.x += 0.05;
            }
            "light changed" => world.get::<&mut PointLight>(light).unwrap().intensity *= 1.5,
            _ => {}
        }
        propagate_transforms(&mut world);
        let report = kept.render(&world, &store, camera, &a, &settings).unwrap();
        let t = report.trace.expect("ray-traced entities are traced");
        let covered = t.traced_pixels + t.kept_pixels;
        println!(
            "{step}: {} traced, {} kept, {} rays, {} segments kept",
            t.traced_pixels,
            t.kept_pixels,
            t.rays.total(),
            kept.kept_segments()
        );
        match step {
            "unchanged" => assert_eq!((t.traced_pixels, t.rays.total()), (0, 0)),
            "cube moved" => assert!(t.kept_pixels > 0 && t.traced_pixels > 0),
            _ => assert_eq!(t.kept_pixels, 0),
        }
        let mut fresh = Renderer::new(ctx.clone());
        let f = fresh.render(&world, &store, camera, &b, &settings).unwrap();
        let ft = f.trace.unwrap();
        assert_eq!(ft.traced_pixels, covered);
        let (got, want) = (a.read(&ctx).unwrap(), b.read(&ctx).unwrap());
        let off = got
            .pixels()
            .zip(want.pixels())
            .filter(|(p, q)| p != q)
            .count();
        assert_eq!(
            off, 0,
            "{step}: {off} pixels differ from a fresh renderer's"
        );
    }
}

/// The path tracer in a frame loop accumulates a sample per frame up to `spp`, then casts no
/// ray; what it shows is the one-shot path-traced image; a change starts it again.
#[test]
fn the_path_tracer_accumulates_while_nothing_changes() {
    let Some(mut r) = facade("the_path_tracer_accumulates_while_nothing_changes") else {
        return;
    };
    let ctx = r.context().unwrap().clone();
    let (mut world, store, camera) =
        world_with([Shading::RayTraced, Shading::Phong, Shading::Gouraud]);
    let (w, h) = (48, 36);
    let settings = FrameSettings {
        integrator: radiant::Integrator::Path,
        trace: radiant::TraceSettings {
            spp: 4,
            ..Default::default()
        },
        ..FrameSettings::default()
    };
    let target = r.create_target(w, h).unwrap();
    for frame in 1..=5u32 {
        let t = r
            .render(&world, &store, camera, &target, &settings)
            .unwrap()
            .trace
            .unwrap();
        assert_eq!(t.samples, frame.min(4), "frame {frame}");
        assert_eq!(t.rays.primary, if frame <= 4 { (w * h) as u64 } else { 0 });
    }
    let shown = target.read(&ctx).unwrap();
    let (want, _) = r
        .render_image(&world, &store, camera, (w, h), &settings, |_, _| {})
        .unwrap();
    // The same samples, summed in another order, through the target's f16.
    let worst = shown
        .pixels()
        .zip(want.pixels())
        .map(|(p, q)| {
            (0..3)
                .map(|c| (p.0[c] - q.0[c]).abs() / q.0[c].abs().max(1e-2))
                .fold(0.0, f32::max)
        })
        .fold(0.0, f32::max);
    assert!(worst <= 2e-3, "accumulated image differs by {worst}");
    let moved = world
        .query_mut::<(&mut Transform, &Shading)>()
        .into_iter()
        .find(|(_, s)| **s == Shading::Phong)
        .map(|(t, _)| t)
        .unwrap();
    moved.translation.y += 0.2;
    propagate_transforms(&mut world);
    let t = r
        .render(&world, &store, camera, &target, &settings)
        .unwrap()
        .trace
        .unwrap();
    assert_eq!(t.samples, 1, "a moved entity restarts the sum");
}

#[test]
fn cpu_shading_agrees_with_the_raster_passes_on_the_showcase() {
    let Some(mut r) = facade("cpu_shading_agrees_with_the_raster_passes_on_the_showcase") else {
        return;
    };
    let scene = Scene::parse(radiant::SHOWCASE, "showcase.toml").unwrap();
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let spawned = store.spawn_scene(&scene, &mut world);
    propagate_transforms(&mut world);
    let camera = spawned.camera.unwrap();
    let (w, h) = (240, 135);
    for model in [
        ShadingModel::of(Shading::Phong),
        ShadingModel::of(Shading::Flat),
        ShadingModel::of(Shading::Gouraud),
        ShadingModel::BLINN_PHONG,
    ] {
        let gpu_settings = FrameSettings {
            force: Some(model.shading),
            force_lobe: model.lobe,
            ..FrameSettings::default()
        };
        let cpu_settings = FrameSettings {
            backend: Backend::Cpu,
            ..gpu_settings
        };
        let (gpu, _) = r
            .render_image(&world, &store, camera, (w, h), &gpu_settings, |_, _| {})
            .unwrap();
        let (cpu, _) = r
            .render_image(&world, &store, camera, (w, h), &cpu_settings, |_, _| {})
            .unwrap();
        let mut d = differences(&gpu, &cpu);
        let off = d.iter().filter(|&&e| e > 0.02).count() as f32 / d.len() as f32;
        let st = error_stats(&mut d);
        println!(
            "{model}: tracer vs raster on the showcase: {st}; {:.3} % of pixels off by more than 0.02",
            off * 100.0
        );
        assert!(
            off <= 0.01,
            "{model}: {:.2} % of pixels differ by more than 0.02 (tolerance 1 %)",
            off * 100.0
        );
        assert!(
            st.mean <= 0.003,
            "{model}: mean difference {} > 0.003",
            st.mean
        );
    }
}
