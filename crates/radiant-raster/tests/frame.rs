//! What a frame does and skips, asserted through `FrameStats`; robustness to bad input; and the
//! presenting shader against the PNG writer.

mod support;

use glam::{Quat, Vec3};
use radiant_raster::output::{Exposure, ToneMap, to_srgb8};
use radiant_raster::{RenderSettings, SkipReason, Timing};
use radiant_scene::{
    Camera, Lobe, Material, Mesh, PointLight, Shading, Transform, Visible, propagate_transforms,
};
use support::*;

fn setup() -> Setup {
    let mut s = Setup::new(
        Camera::perspective(45f32.to_radians(), 0.1, 100.0),
        Transform::looking_at(Vec3::new(0.0, 1.0, 6.0), Vec3::ZERO, Vec3::Y),
        96,
        64,
    );
    s.world.spawn((
        PointLight::new(20.0),
        Transform::from_translation(Vec3::new(2.0, 3.0, 4.0)),
    ));
    s
}

#[test]
fn skips_what_the_scene_does_not_need() {
    let Some(mut r) = renderer_or_skip("skips_what_the_scene_does_not_need") else {
        return;
    };
    let mut s = setup();
    let ball = s.store.meshes.insert(Mesh::icosphere(0.5, 2));
    let red = s.store.materials.insert(Material::phong(
        Vec3::new(0.8, 0.1, 0.1),
        Vec3::splat(0.3),
        30.0,
    ));
    let seen = s
        .world
        .spawn((Transform::IDENTITY, ball, red, Shading::Phong));
    // Behind the camera: culled.
    s.world.spawn((
        Transform::from_translation(Vec3::new(0.0, 0.0, 20.0)),
        ball,
        red,
        Shading::Phong,
    ));
    // Every Gouraud entity is outside the view; every flat one is hidden.
    s.world.spawn((
        Transform::from_translation(Vec3::new(50.0, 0.0, 0.0)),
        ball,
        red,
        Shading::Gouraud,
    ));
    s.world.spawn((
        Transform::IDENTITY,
        ball,
        red,
        Shading::Flat,
        Visible(false),
    ));

    let (_, first) = s.render(&mut r, &RenderSettings::default());
    println!("first frame:\n{first}");
    assert_eq!(
        first.passes.len(),
        1,
        "only the Phong pass has something to draw"
    );
    assert_eq!(
        first.pass(Shading::Phong).map(|p| (p.draws, p.instances)),
        Some((1, 1))
    );
    assert_eq!(first.culled_entities, 2);
    assert_eq!(first.hidden_entities, 1);
    let reason = |m| first.skipped.iter().find(|(s, _)| *s == m).map(|(_, r)| *r);
    assert_eq!(reason(Shading::Unlit), Some(SkipReason::NoEntities));
    // Five passes, one per frequency (Blinn-Phong is the Phong pass) and radiosity's: four
    // skipped.
    assert_eq!(first.skipped.len(), 4, "{:?}", first.skipped);
    assert_eq!(reason(Shading::Radiosity), Some(SkipReason::NoEntities));
    assert_eq!(reason(Shading::Gouraud), Some(SkipReason::AllCulled));
    assert_eq!(reason(Shading::Flat), Some(SkipReason::AllHidden));
    assert_eq!(first.uploads.meshes, 1, "one shared mesh, uploaded once");
    assert!(first.uploads.mesh_bytes > 0);
    if r.context().adapter.timestamps {
        assert_eq!(first.timing, Timing::GpuTimestamps);
    }

    // Nothing changed: nothing is uploaded at all.
    let (_, second) = s.render(&mut r, &RenderSettings::default());
    println!("second frame:\n{second}");
    assert_eq!(
        second.uploads.mesh_bytes, 0,
        "an unchanged scene uploads no mesh data"
    );
    assert_eq!(
        second.uploads.total(),
        0,
        "an unchanged scene uploads nothing: {:?}",
        second.uploads
    );

    // One entity moves: instance data goes up, and the views of the shadow maps it re-fits
    // (each map is fitted to the receivers and casters); no material, light or mesh.
    s.world.get::<&mut Transform>(seen).unwrap().translation.x = 0.25;
    propagate_transforms(&mut s.world);
    let (_, moved) = s.render(&mut r, &RenderSettings::default());
    assert_eq!(moved.uploads.mesh_bytes, 0);
    assert!(
        moved.uploads.instance_bytes > 0 && moved.uploads.instance_bytes <= 512,
        "{:?}",
        moved.uploads
    );
    assert_eq!(moved.uploads.material_bytes + moved.uploads.light_bytes, 0);

    // A material edit uploads material bytes only; a mesh edit re-uploads that mesh.
    s.store.materials.get_mut(red).unwrap().kd = Vec3::splat(0.5);
    let (_, recoloured) = s.render(&mut r, &RenderSettings::default());
    assert!(recoloured.uploads.material_bytes > 0);
    assert_eq!(
        recoloured.uploads.mesh_bytes + recoloured.uploads.instance_bytes,
        0
    );
    s.store.meshes.replace(ball, Mesh::icosphere(0.5, 3));
    let (_, remeshed) = s.render(&mut r, &RenderSettings::default());
    assert_eq!(remeshed.uploads.meshes, 1);
    assert!(remeshed.uploads.mesh_bytes > first.uploads.mesh_bytes);

    // An empty world still clears the target and runs no pass.
    let mut empty = setup();
    let (img, stats) = empty.render(
        &mut r,
        &RenderSettings {
            background: Some(Vec3::new(0.25, 0.5, 1.0)),
            ..Default::default()
        },
    );
    assert!(stats.passes.is_empty());
    assert_eq!(rgb(&img, 10, 10), Vec3::new(0.25, 0.5, 1.0));
    // Its times say so, measured the renderer's way.
    let times = r
        .finish()
        .expect("finish")
        .expect("the empty frame was timed");
    assert_eq!(times.frame, stats.frame);
    assert_eq!(times.timing, stats.timing);
    assert!(times.passes.is_empty());
}

/// A frame never waits for the GPU, so its own pass times are not in its stats: they come with
/// a later frame's, or from `finish`, which waits. Timestamps time each pass; the CPU clock
/// (adapters without timestamp queries, here the same device told not to use them) times the
/// whole frame.
#[test]
fn pass_times_arrive_later_and_finish_brings_the_last_frames() {
    let Some(r) = renderer_or_skip("pass_times_arrive_later_and_finish_brings_the_last_frames")
    else {
        return;
    };
    let mut s = setup();
    let ball = s.store.meshes.insert(Mesh::icosphere(0.5, 2));
    s.world.spawn((Transform::IDENTITY, ball, Shading::Phong));
    s.world
        .spawn((Transform::from_translation(Vec3::X), ball, Shading::Gouraud));
    propagate_transforms(&mut s.world);
    let mut without_timestamps = r.context().clone();
    without_timestamps.adapter.timestamps = false;
    let timestamps = r.context().adapter.timestamps;
    check_pass_times(r, &s, timestamps);
    check_pass_times(radiant_raster::Renderer::new(without_timestamps), &s, false);
}

fn check_pass_times(mut r: radiant_raster::Renderer, s: &Setup, timestamps: bool) {
    let target = r.create_target(s.width, s.height).expect("target");
    let settings = RenderSettings::default();
    let render = |r: &mut radiant_raster::Renderer| {
        r.render(&s.world, &s.store, s.camera, &target, &settings)
            .expect("render")
    };

    let first = render(&mut r);
    assert_eq!(first.frame, 1);
    assert_eq!(first.pass_times, None, "no earlier frame to report");
    let times = r
        .finish()
        .expect("finish")
        .expect("the first frame was timed");
    println!("{times}");
    assert_eq!(times.frame, 1);
    assert_eq!(times.timing, first.timing);
    if timestamps {
        assert_eq!(times.timing, Timing::GpuTimestamps);
        let models: Vec<Shading> = times.passes.iter().map(|(m, _)| *m).collect();
        assert_eq!(models, vec![Shading::Gouraud, Shading::Phong]);
        assert_eq!(times.total, times.passes.iter().map(|(_, t)| *t).sum());
    } else {
        assert_eq!(times.timing, Timing::CpuClock);
        assert!(times.passes.is_empty());
        assert!(times.total > std::time::Duration::ZERO);
    }

    // Once finished, the next frame carries it; frames that do not wait only ever carry
    // earlier ones, and every frame is timed (a frame waits for a slot rather than go untimed).
    let second = render(&mut r);
    assert_eq!(second.pass_times.as_ref().map(|t| t.frame), Some(1));
    for _ in 0..8 {
        let later = render(&mut r);
        let seen = later.pass_times.as_ref().map(|t| t.frame);
        assert!(
            seen.is_some_and(|f| f < later.frame),
            "{seen:?} in frame {}",
            later.frame
        );
    }
    assert_eq!(r.finish().expect("finish").map(|t| t.frame), Some(10));
}

#[test]
fn instancing_groups_by_mesh_and_pipelines_are_cached() {
    let Some(mut r) = renderer_or_skip("instancing_groups_by_mesh_and_pipelines_are_cached") else {
        return;
    };
    let mut s = setup();
    let ball = s.store.meshes.insert(Mesh::icosphere(0.2, 1));
    let cube = s.store.meshes.insert(Mesh::cube(0.3));
    // Blinn-Phong materials, drawn by the Phong pass.
    let a = s
        .store
        .materials
        .insert(Material::default().with_lobe(Lobe::BlinnPhong));
    let b = s
        .store
        .materials
        .insert(Material::diffuse(Vec3::X).with_lobe(Lobe::BlinnPhong));
    for i in 0..50 {
        let x = (i % 10) as f32 * 0.5 - 2.25;
        let y = (i / 10) as f32 * 0.5 - 1.0;
        let mesh = if i % 2 == 0 { ball } else { cube };
        let mat = if i % 3 == 0 { a } else { b };
        s.world.spawn((
            Transform::from_translation(Vec3::new(x, y, 0.0)),
            mesh,
            mat,
            Shading::Phong,
        ));
    }
    let (_, stats) = s.render(&mut r, &RenderSettings::default());
    let p = stats.pass(Shading::Phong).unwrap();
    assert_eq!(
        (p.draws, p.instances),
        (2, 50),
        "two meshes: two instanced draws"
    );
    assert_eq!(r.pipeline_count(), 1);
    let (_, forced) = s.render(
        &mut r,
        &RenderSettings {
            force: Some(Shading::Flat),
            ..Default::default()
        },
    );
    assert_eq!(forced.passes.len(), 1);
    assert_eq!(forced.pass(Shading::Flat).unwrap().instances, 50);
    assert_eq!(r.pipeline_count(), 2);
    s.render(&mut r, &RenderSettings::default());
    assert_eq!(
        r.pipeline_count(),
        2,
        "pipelines are created once and cached"
    );
}

#[test]
fn prepared_pipelines_cover_every_frame() {
    let Some(mut r) = renderer_or_skip("prepared_pipelines_cover_every_frame") else {
        return;
    };
    r.prepare_pipelines(false);
    let prepared = r.pipeline_count();
    assert_eq!(
        prepared, 64,
        "unlit, radiosity, and flat (in either stage), Gouraud and Phong for each lobe, the glTF \
         BRDF and the measured one, each for two windings, with and without shadow maps (flat \
         is per pixel whenever the frame has maps)"
    );
    let mut s = setup();
    let ball = s.store.meshes.insert(Mesh::icosphere(0.3, 1));
    let phong = s.store.materials.insert(Material::default());
    let blinn = s
        .store
        .materials
        .insert(Material::default().with_lobe(Lobe::BlinnPhong));
    let gltf = s
        .store
        .materials
        .insert(Material::metallic_roughness(Vec3::ONE, 0.5, 0.5));
    let raster = Shading::ALL
        .into_iter()
        .filter(|m| *m != Shading::RayTraced);
    for (i, model) in raster.enumerate() {
        let x = i as f32 * 0.7 - 1.4;
        for (sx, z) in [
            (1.0, 0.0),
            (-1.0, 0.0),
            (1.0, -1.0),
            (-1.0, -1.0),
            (1.0, -2.0),
            (-1.0, -2.0),
        ] {
            let m = [phong, blinn, gltf][(-z) as usize];
            s.world.spawn((
                Transform::from_translation(Vec3::new(x, 0.5 * sx, z))
                    .with_scale(Vec3::new(sx, 1.0, 1.0)),
                ball,
                m,
                model,
            ));
        }
    }
    s.render(&mut r, &RenderSettings::default());
    assert_eq!(
        r.pipeline_count(),
        prepared,
        "a frame after prepare_pipelines compiled a pipeline"
    );
}

#[test]
fn mirrored_instances_are_drawn_front_side_out() {
    let Some(mut r) = renderer_or_skip("mirrored_instances_are_drawn_front_side_out") else {
        return;
    };
    let render_with = |scale: Vec3, model: Shading, r: &mut radiant_raster::Renderer| {
        let mut s = setup();
        let ball = s.store.meshes.insert(Mesh::icosphere(1.0, 3));
        let m = s
            .store
            .materials
            .insert(Material::phong(Vec3::splat(0.6), Vec3::splat(0.3), 20.0));
        s.world
            .spawn((Transform::IDENTITY.with_scale(scale), ball, m, model));
        s.render(r, &RenderSettings::default()).0
    };
    for model in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
        let plain = render_with(Vec3::ONE, model, &mut r);
        let mirrored = render_with(Vec3::new(-1.0, 1.0, 1.0), model, &mut r);
        // A sphere mirrored in x is the same sphere: the images must agree.
        let mut diffs: Vec<f32> = plain
            .pixels()
            .zip(mirrored.pixels())
            .map(|(a, b)| (0..3).map(|c| (a.0[c] - b.0[c]).abs()).fold(0.0, f32::max))
            .collect();
        let st = error_stats(&mut diffs);
        println!("{model}: mirrored vs plain: {st}");
        let lit = plain.pixels().filter(|p| p.0[0] > 0.01).count();
        assert!(
            lit > 300,
            "{model}: the sphere should be visible ({lit} lit pixels)"
        );
        assert!(st.p99 < 0.02, "{model}: mirrored sphere differs: {st}");
    }
}

#[test]
fn bad_meshes_are_reported_not_drawn_and_never_panic() {
    let Some(mut r) = renderer_or_skip("bad_meshes_are_reported_not_drawn_and_never_panic") else {
        return;
    };
    let mut s = setup();
    let mut out_of_range = Mesh::icosphere(0.5, 1);
    out_of_range.indices[5] = 9999;
    let mut nan = Mesh::cube(1.0);
    nan.positions[3].x = f32::NAN;
    let good = s.store.meshes.insert(Mesh::icosphere(0.5, 2));
    let bad1 = s.store.meshes.insert(out_of_range);
    let bad2 = s.store.meshes.insert(nan);
    let empty = s.store.meshes.insert(Mesh::default());
    let missing_material = {
        let mut other = radiant_assets::AssetStore::new();
        other.materials.insert(Material::default());
        other.materials.insert(Material::default())
    };
    let m = s.store.materials.insert(Material::default());
    s.world.spawn((Transform::IDENTITY, good, m));
    s.world.spawn((Transform::IDENTITY, bad1, m));
    s.world.spawn((Transform::IDENTITY, bad2, m, Shading::Flat));
    s.world
        .spawn((Transform::IDENTITY, empty, m, Shading::Gouraud));
    s.world
        .spawn((Transform::from_translation(Vec3::X), good, missing_material));
    let (img, stats) = s.render(&mut r, &RenderSettings::default());
    println!("{stats}");
    assert_eq!(stats.visible_entities, 2);
    assert_eq!(stats.invalid.len(), 4, "{:#?}", stats.invalid);
    let all: Vec<String> = stats.invalid.iter().map(|i| i.to_string()).collect();
    let all = all.join("\n");
    assert!(
        stats.invalid.iter().any(|i| i.problem
            == radiant_raster::Problem::MissingMaterial(missing_material)
            && i.entities == 1),
        "the missing material is named by handle: {all}"
    );
    assert!(all.contains("vertex 9999"), "{all}");
    assert!(all.contains("position of vertex 3 is not finite"), "{all}");
    assert!(all.contains("the mesh is empty"), "{all}");
    assert!(all.contains("material is not in the store"), "{all}");
    assert!(img.pixels().all(|p| p.0.iter().all(|v| v.is_finite())));
}

#[test]
fn extreme_values_never_produce_nan_or_inf() {
    let Some(mut r) = renderer_or_skip("extreme_values_never_produce_nan_or_inf") else {
        return;
    };
    let mut s = setup();
    let mut zero_normals = Mesh::icosphere(0.5, 2);
    for n in &mut zero_normals.normals[..20] {
        *n = Vec3::ZERO;
    }
    let ball = s.store.meshes.insert(zero_normals);
    let shiny = s
        .store
        .materials
        .insert(Material::phong(Vec3::ONE, Vec3::ONE, 10_000.0));
    let shiny_blinn =
        s.store
            .materials
            .insert(Material::blinn_phong(Vec3::ONE, Vec3::ONE, 10_000.0));
    for (i, (model, material)) in [
        (Shading::Unlit, shiny),
        (Shading::Flat, shiny),
        (Shading::Gouraud, shiny),
        (Shading::Phong, shiny),
        (Shading::Phong, shiny_blinn),
    ]
    .into_iter()
    .enumerate()
    {
        s.world.spawn((
            Transform::from_translation(Vec3::new(i as f32 - 2.0, 0.0, 0.0))
                .with_rotation(Quat::from_rotation_y(0.3)),
            ball,
            material,
            model,
        ));
        // A blinding light right on the surface.
        s.world.spawn((
            PointLight::new(1e30),
            Transform::from_translation(Vec3::new(i as f32 - 2.0, 0.0, 0.5)),
        ));
    }
    let (img, stats) = s.render(&mut r, &RenderSettings::default());
    assert_eq!(stats.passes.len(), 4, "one pass per frequency");
    let bad = img
        .pixels()
        .filter(|p| p.0.iter().any(|v| !v.is_finite()))
        .count();
    assert_eq!(bad, 0, "{bad} non-finite pixels");
    let saturated = img.pixels().filter(|p| p.0[0] >= 65504.0).count();
    println!("{saturated} pixels saturated at the f16 maximum, 0 non-finite");
}

#[test]
fn presenting_matches_the_png_writer() {
    let Some(mut r) = renderer_or_skip("presenting_matches_the_png_writer") else {
        return;
    };
    let mut s = setup();
    let ball = s.store.meshes.insert(Mesh::icosphere(1.2, 3));
    let m = s.store.materials.insert(Material::phong(
        Vec3::new(0.9, 0.5, 0.2),
        Vec3::splat(0.5),
        30.0,
    ));
    s.world
        .spawn((Transform::IDENTITY, ball, m, Shading::Phong));
    propagate_transforms(&mut s.world);
    let target = r.create_target(s.width, s.height).unwrap();
    r.render(
        &s.world,
        &s.store,
        s.camera,
        &target,
        &RenderSettings::default(),
    )
    .unwrap();
    let hdr = target.read(r.context()).unwrap();
    for (format, tone_map, ev) in [
        (wgpu::TextureFormat::Rgba8UnormSrgb, ToneMap::Clamp, 0.0),
        (wgpu::TextureFormat::Rgba8Unorm, ToneMap::Reinhard, 1.0),
        (
            wgpu::TextureFormat::Rgba8UnormSrgb,
            ToneMap::AcesFilmic,
            -0.5,
        ),
    ] {
        let exposure = Exposure { ev, tone_map };
        let surface = read_rgba8(&mut r, &target, format, exposure);
        let png = to_srgb8(&hdr, exposure);
        let worst = surface
            .pixels()
            .zip(png.pixels())
            .map(|(a, b)| {
                (0..3)
                    .map(|c| (a.0[c] as i32 - b.0[c] as i32).abs())
                    .max()
                    .unwrap()
            })
            .max()
            .unwrap();
        println!("{format:?} {tone_map:?} ev {ev}: largest difference {worst}/255");
        assert!(
            worst <= 1,
            "{format:?} {tone_map:?}: presented image differs from the PNG by {worst}/255 > 1"
        );
    }
}

/// Presents `target` into an offscreen texture of `format` and reads it back.
fn read_rgba8(
    r: &mut radiant_raster::Renderer,
    target: &radiant_raster::RenderTarget,
    format: wgpu::TextureFormat,
    exposure: Exposure,
) -> image::RgbaImage {
    let ctx = r.context().clone();
    let (w, h) = (target.width(), target.height());
    let tex = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    r.present(
        target,
        &tex.create_view(&Default::default()),
        format,
        exposure,
    );
    let padded = (w * 4).div_ceil(256) * 256;
    let buf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: (padded * h) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: &tex,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buf,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    ctx.queue.submit([enc.finish()]);
    buf.slice(..).map_async(wgpu::MapMode::Read, |_| {});
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .unwrap();
    let data = buf.slice(..).get_mapped_range().unwrap().to_vec();
    let mut img = image::RgbaImage::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let i = (y * padded + x * 4) as usize;
            img.put_pixel(
                x,
                y,
                image::Rgba([data[i], data[i + 1], data[i + 2], data[i + 3]]),
            );
        }
    }
    img
}

#[test]
fn msaa_smooths_edges_and_keeps_interiors() {
    let Some(mut r) = renderer_or_skip("msaa_smooths_edges_and_keeps_interiors") else {
        return;
    };
    if !r.context().msaa4 {
        eprintln!("the adapter cannot multisample Rgba16Float: nothing to test");
        return;
    }
    let mut s = setup();
    let ball = s.store.meshes.insert(Mesh::icosphere(1.2, 4));
    let m = s.store.materials.insert(Material::diffuse(Vec3::ONE));
    s.world
        .spawn((Transform::IDENTITY, ball, m, Shading::Phong));
    let (plain, a) = s.render(&mut r, &RenderSettings::default());
    let (smooth, b) = s.render(
        &mut r,
        &RenderSettings {
            msaa: true,
            ..Default::default()
        },
    );
    assert!(!a.msaa && b.msaa);
    // Edge pixels change; interior pixels stay (almost) the same.
    let mut diffs: Vec<f32> = plain
        .pixels()
        .zip(smooth.pixels())
        .map(|(a, b)| (a.0[0] - b.0[0]).abs())
        .collect();
    let st = error_stats(&mut diffs);
    println!("MSAA vs none: {st}");
    assert!(st.max > 0.01, "MSAA changed nothing");
    assert!(st.mean < 0.01, "MSAA changed interiors: {st}");
}

/// `composite` replaces exactly the covered pixels of its rectangle, keeps the rest, and
/// refuses a rectangle outside the target or pixels that do not fill it.
#[test]
fn composite_replaces_covered_pixels_only_and_checks_its_input() {
    let Some(mut r) =
        renderer_or_skip("composite_replaces_covered_pixels_only_and_checks_its_input")
    else {
        return;
    };
    let mut s = setup();
    let settings = RenderSettings {
        background: Some(Vec3::new(0.25, 0.5, 1.0)),
        ..RenderSettings::default()
    };
    propagate_transforms(&mut s.world);
    let target = r.create_target(8, 6).expect("target");
    r.render(&s.world, &s.store, s.camera, &target, &settings)
        .expect("render");
    let rect = radiant_scene::Region {
        x0: 5,
        y0: 2,
        x1: 8,
        y1: 4,
    };
    let red = Some(Vec3::new(3.0, 0.0, 0.0));
    let pixels = [red, None, red, None, red, Some(Vec3::splat(1e9))];
    let stats = r.composite(&target, rect, &pixels).expect("composite");
    assert_eq!(stats.covered, 4);
    assert_eq!(stats.bytes, 6 * 8);
    let image = target.read(r.context()).expect("read back");
    for y in 0..6 {
        for x in 0..8 {
            let inside = (5..8).contains(&x) && (2..4).contains(&y);
            let expected = if inside {
                match pixels[((y - 2) * 3 + (x - 5)) as usize] {
                    Some(c) => c.min(Vec3::splat(65504.0)),
                    None => settings.background.unwrap(),
                }
            } else {
                settings.background.unwrap()
            };
            assert_eq!(rgb(&image, x, y), expected, "pixel ({x}, {y})");
            assert_eq!(image.get_pixel(x, y).0[3], 1.0, "alpha at ({x}, {y})");
        }
    }

    let outside = radiant_scene::Region {
        x0: 6,
        x1: 9,
        ..rect
    };
    assert!(matches!(
        r.composite(&target, outside, &pixels),
        Err(radiant_raster::RenderError::OverlayRect { .. })
    ));
    assert!(matches!(
        r.composite(&target, rect, &pixels[..5]),
        Err(radiant_raster::RenderError::OverlayPixels {
            expected: 6,
            got: 5
        })
    ));
}

/// The flat pass computes the same face colours in either stage, and by default picks the
/// fragment stage only where instances are small on screen (fewer covered pixels than
/// corners).
#[test]
fn flat_face_colours_are_the_same_in_either_stage() {
    let Some(mut r) = renderer_or_skip("flat_face_colours_are_the_same_in_either_stage") else {
        return;
    };
    let mut s = setup();
    let red = s.store.materials.insert(Material::phong(
        Vec3::new(0.8, 0.2, 0.1),
        Vec3::splat(0.5),
        40.0,
    ));
    let big = s.store.meshes.insert(Mesh::icosphere(1.0, 1));
    let small = s.store.meshes.insert(Mesh::icosphere(0.05, 2));
    s.world
        .spawn((Transform::IDENTITY, big, red, Shading::Flat));
    // A mirrored copy, whose normals the shader flips.
    s.world.spawn((
        Transform::from_translation(Vec3::new(-2.2, 0.0, 0.0))
            .with_scale(Vec3::new(-1.0, 1.0, 1.0)),
        big,
        red,
        Shading::Flat,
    ));
    for i in 0..20 {
        for j in 0..10 {
            s.world.spawn((
                Transform::from_translation(Vec3::new(
                    1.4 + i as f32 * 0.12,
                    -1.0 + j as f32 * 0.2,
                    0.0,
                )),
                small,
                red,
                Shading::Flat,
            ));
        }
    }
    let render = |s: &mut Setup, r: &mut radiant_raster::Renderer, flat_stage| {
        s.render(
            r,
            // Without shadow maps: with them every flat draw is per pixel.
            &RenderSettings {
                flat_stage,
                shadows: radiant_raster::ShadowSettings {
                    enabled: false,
                    ..Default::default()
                },
                ..RenderSettings::default()
            },
        )
    };
    let (per_corner, a) = render(&mut s, &mut r, radiant_raster::FlatStage::Vertex);
    let (per_pixel, b) = render(&mut s, &mut r, radiant_raster::FlatStage::Fragment);
    let (_, auto) = render(&mut s, &mut r, radiant_raster::FlatStage::Auto);
    let flat = |st: &radiant_raster::FrameStats| {
        let p = st.pass(Shading::Flat).expect("a flat pass");
        (p.draws, p.per_pixel_draws)
    };
    assert_eq!(flat(&a), (3, 0), "big, big mirrored, small");
    assert_eq!(flat(&b), (3, 3));
    assert_eq!(
        flat(&auto),
        (3, 1),
        "only the 200 small spheres go per pixel"
    );
    let mut lit = 0;
    let mut worst = 0.0f32;
    for (p, q) in per_corner.pixels().zip(per_pixel.pixels()) {
        let (p, q) = (Vec3::from_slice(&p.0[..3]), Vec3::from_slice(&q.0[..3]));
        if p.max_element() > 0.0 {
            lit += 1;
        }
        worst = worst.max(((p - q).abs() / (p.abs() + Vec3::splat(1e-3))).max_element());
    }
    println!("{lit} lit pixels; worst relative difference between the stages {worst:.2e}");
    assert!(lit > 800, "{lit} lit pixels");
    // Both stages round to the same f16 nearly everywhere; allow one f16 step.
    assert!(worst <= 1e-3, "the stages differ by {worst}");
}
