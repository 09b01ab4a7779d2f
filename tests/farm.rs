//! Past one machine: a frame rendered as tiles and sample batches, written as OpenEXR parts
//! and merged, equals the single render bit for bit, in every pass (the raster passes with
//! their shadow maps, a ray-traced entity composited into them, `--backend cpu`, Whitted
//! and the path tracer), for several splits and scenes; and `merge` refuses sets that do
//! not make one frame, naming the files.

use std::ops::Range;
use std::path::{Path, PathBuf};

use radiant::crates::raster::testing::renderer_or_skip;
use radiant::crates::scene::Region;
use radiant::crates::trace::batches::regrouping_bound;
use radiant::farm::{self, Part, PartHeader};
use radiant::glam::{Quat, Vec3};
use radiant::image::Rgba32FImage;
use radiant::{
    AssetStore, Backend, Camera, FrameSettings, Integrator, Material, Mesh, PointLight, Renderer,
    Scene, Shading, TraceSettings, Transform, propagate_transforms,
};

const SIZE: (u32, u32) = (72, 53);

struct World {
    world: hecs::World,
    store: AssetStore,
    camera: hecs::Entity,
}

/// The embedded showcase: raster entities, a ray-traced one, shadows, textures.
fn showcase() -> World {
    let scene = Scene::parse(radiant::SHOWCASE, "showcase.toml").expect("the showcase parses");
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let spawned = store.spawn_scene(&scene, &mut world);
    propagate_transforms(&mut world);
    World {
        world,
        store,
        camera: spawned.camera.expect("a camera"),
    }
}

/// Turned, scaled and mirrored boxes and spheres on a floor, a mirror among them, lit by a
/// point light: another scene, so the splits are not fitted to one.
fn boxes() -> World {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let floor = store.meshes.insert(Mesh::plane(6.0, 6.0, 3));
    let cube = store.meshes.insert(Mesh::cube(0.6));
    let ball = store.meshes.insert(Mesh::icosphere(0.4, 3));
    let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.6)));
    let red = store.materials.insert(Material::phong(
        Vec3::new(0.7, 0.1, 0.1),
        Vec3::splat(0.3),
        40.0,
    ));
    let mirror = store.materials.insert(Material::mirror(Vec3::splat(0.9)));
    world.spawn((Transform::IDENTITY, floor, grey, Shading::Phong));
    for i in 0..5 {
        let t = Transform {
            translation: Vec3::new(-1.6 + 0.8 * i as f32, 0.4, (i as f32 * 1.7).sin()),
            rotation: Quat::from_euler(radiant::glam::EulerRot::YXZ, i as f32, 0.3 * i as f32, 0.0),
            scale: Vec3::new(1.0 + 0.2 * i as f32, 1.0, if i == 3 { -1.0 } else { 1.0 }),
        };
        let shading = [
            Shading::Phong,
            Shading::Gouraud,
            Shading::Flat,
            Shading::Phong,
            Shading::RayTraced,
        ][i];
        let (mesh, mat) = if i % 2 == 0 {
            (cube, red)
        } else {
            (ball, if i == 3 { mirror } else { grey })
        };
        world.spawn((t, mesh, mat, shading));
    }
    world.spawn((
        PointLight::new(20.0),
        Transform::from_translation(Vec3::new(1.0, 3.0, 2.0)),
    ));
    let camera = world.spawn((
        Camera::perspective(50f32.to_radians(), 0.05, 50.0),
        Transform::looking_at(Vec3::new(0.5, 2.2, 4.0), Vec3::new(0.0, 0.3, 0.0), Vec3::Y),
    ));
    propagate_transforms(&mut world);
    World {
        world,
        store,
        camera,
    }
}

fn bits(img: &Rgba32FImage) -> Vec<u32> {
    img.as_raw().iter().map(|f| f.to_bits()).collect()
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("farm")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Renders `part` of `w` and writes it as a part file in `dir`; returns its path.
fn write(
    renderer: &mut Renderer,
    w: &World,
    settings: &FrameSettings,
    part: Part,
    tile: Option<(u32, u32)>,
    (dir, name): (&Path, &str),
) -> PathBuf {
    let (img, _) = renderer
        .render_part(&w.world, &w.store, w.camera, settings, &part, |_, _| {})
        .unwrap_or_else(|e| panic!("{e}"));
    let header = PartHeader {
        frame: part.frame,
        region: part.region,
        tile,
        samples: part.samples,
        scene: format!("{:016x}", farm::content_hash(&w.world, &w.store, w.camera)),
        settings: format!("{settings:?}"),
    };
    let path = dir.join(format!("{name}.exr"));
    farm::write_part(&path, &header, &img).unwrap_or_else(|e| panic!("{e}"));
    path
}

fn samples_of(settings: &FrameSettings) -> Range<u32> {
    if settings.integrator == Integrator::Path {
        0..settings.trace.spp
    } else {
        0..1
    }
}

/// Every split of every scene merges to the single render's bits.
fn tiles_merge_exactly(renderer: &mut Renderer, label: &str, settings: &FrameSettings) {
    for (scene, w) in [("showcase", showcase()), ("boxes", boxes())] {
        let (full, _) = renderer
            .render_image(&w.world, &w.store, w.camera, SIZE, settings, |_, _| {})
            .unwrap_or_else(|e| panic!("{e}"));
        for n in [1u32, 3, 8] {
            let d = dir(&format!("{label}-{scene}-{n}"));
            let parts: Vec<PathBuf> = (0..n)
                .map(|k| {
                    let part = Part {
                        frame: SIZE,
                        region: farm::tile(k, n, SIZE).expect("a tile"),
                        samples: samples_of(settings),
                    };
                    write(
                        renderer,
                        &w,
                        settings,
                        part,
                        Some((k, n)),
                        (&d, &format!("tile-{k}")),
                    )
                })
                .collect();
            let merged = farm::merge(&parts).unwrap_or_else(|e| panic!("{e}"));
            assert!(merged.exact);
            assert_eq!(merged.tiles, n as usize);
            assert!(
                bits(&merged.image) == bits(&full),
                "{label}, {scene}: {n} tiles merged differ from the single render"
            );
        }
    }
}

fn path_settings(spp: u32) -> FrameSettings {
    FrameSettings {
        integrator: Integrator::Path,
        backend: Backend::Cpu,
        trace: TraceSettings {
            spp,
            max_depth: 6,
            seed: 11,
            ..TraceSettings::default()
        },
        ..FrameSettings::default()
    }
}

#[test]
fn tiles_of_the_tracers_merge_to_the_single_render_bit_for_bit() {
    let mut cpu = Renderer::cpu_only();
    tiles_merge_exactly(&mut cpu, "path", &path_settings(8));
    let backend_cpu = FrameSettings {
        backend: Backend::Cpu,
        ..FrameSettings::default()
    };
    tiles_merge_exactly(&mut cpu, "cpu-backend", &backend_cpu);
    let whitted = FrameSettings {
        force: Some(Shading::RayTraced),
        ..backend_cpu
    };
    tiles_merge_exactly(&mut cpu, "whitted", &whitted);
}

#[test]
fn tiles_of_the_raster_passes_merge_to_the_single_render_bit_for_bit() {
    let Some(gpu) =
        renderer_or_skip("tiles_of_the_raster_passes_merge_to_the_single_render_bit_for_bit")
    else {
        return;
    };
    let mut renderer = Renderer::new(gpu.context().clone());
    // Each entity its own model (the showcase composites a ray-traced one), then forced
    // flat and Gouraud, with MSAA.
    tiles_merge_exactly(&mut renderer, "raster", &FrameSettings::default());
    let flat_msaa = FrameSettings {
        force: Some(Shading::Flat),
        msaa: true,
        ..FrameSettings::default()
    };
    tiles_merge_exactly(&mut renderer, "flat-msaa", &flat_msaa);
}

/// Sample batches: pieces of the canonical tree with a power of two of samples each merge to
/// the single render exactly; others within the stated bound of the sum; and a tile split
/// combined with batches too.
#[test]
fn sample_batches_merge_exactly_or_within_the_bound() {
    let mut cpu = Renderer::cpu_only();
    let w = boxes();
    let settings = path_settings(256);
    let (full, _) = cpu
        .render_image(&w.world, &w.store, w.camera, SIZE, &settings, |_, _| {})
        .unwrap_or_else(|e| panic!("{e}"));
    for (cuts, exact) in [
        (vec![128u32], true),
        (vec![64, 128], true),
        (vec![32, 64, 128, 192], true),
        (vec![100], false),
        (vec![37, 150], false),
    ] {
        let d = dir(&format!("batches-{cuts:?}"));
        let mut edges = vec![0];
        edges.extend(&cuts);
        edges.push(256);
        let mut parts = Vec::new();
        for (i, pair) in edges.windows(2).enumerate() {
            for (k, n) in [(0u32, 2u32), (1, 2)] {
                let part = Part {
                    frame: SIZE,
                    region: farm::tile(k, n, SIZE).unwrap(),
                    samples: pair[0]..pair[1],
                };
                parts.push(write(
                    &mut cpu,
                    &w,
                    &settings,
                    part,
                    Some((k, n)),
                    (&d, &format!("b{i}-t{k}")),
                ));
            }
        }
        let merged = farm::merge(&parts).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(merged.samples, 0..256);
        assert_eq!(merged.exact, exact, "{cuts:?}");
        if exact {
            assert!(
                bits(&merged.image) == bits(&full),
                "{cuts:?}: not the single render's bits"
            );
        } else {
            let bound = regrouping_bound(cuts.len() + 1, 256);
            let worst = merged
                .image
                .as_raw()
                .iter()
                .zip(full.as_raw())
                .map(|(a, b)| (a - b).abs() / b.abs().max(1e-30))
                .fold(0.0f32, f32::max);
            println!(
                "batches cut at {cuts:?}: worst relative difference {worst:e} (bound {bound:e})"
            );
            assert!(
                worst <= bound,
                "{cuts:?}: {worst:e} over the bound {bound:e}"
            );
        }
    }
}

/// What a merge refuses, each with the files named: a missing tile, overlapping tiles, a
/// part of another scene or other settings, a gap or an overlap in the samples, a file that
/// is not a part.
#[test]
fn merge_refuses_what_does_not_make_one_frame() {
    let mut cpu = Renderer::cpu_only();
    let w = boxes();
    let settings = path_settings(8);
    let d = dir("refusals");
    let tile = |k, n| farm::tile(k, n, SIZE).unwrap();
    let part = |region: Region, samples: Range<u32>| Part {
        frame: SIZE,
        region,
        samples,
    };
    let t0 = write(
        &mut cpu,
        &w,
        &settings,
        part(tile(0, 3), 0..8),
        Some((0, 3)),
        (&d, "t0"),
    );
    let t1 = write(
        &mut cpu,
        &w,
        &settings,
        part(tile(1, 3), 0..8),
        Some((1, 3)),
        (&d, "t1"),
    );
    let t2 = write(
        &mut cpu,
        &w,
        &settings,
        part(tile(2, 3), 0..8),
        Some((2, 3)),
        (&d, "t2"),
    );
    let half = write(
        &mut cpu,
        &w,
        &settings,
        part(tile(0, 2), 0..8),
        Some((0, 2)),
        (&d, "half"),
    );
    let early = write(
        &mut cpu,
        &w,
        &settings,
        part(tile(2, 3), 0..4),
        Some((2, 3)),
        (&d, "early"),
    );
    let late = write(
        &mut cpu,
        &w,
        &settings,
        part(tile(2, 3), 6..8),
        Some((2, 3)),
        (&d, "late"),
    );
    let over = write(
        &mut cpu,
        &w,
        &settings,
        part(tile(2, 3), 2..8),
        Some((2, 3)),
        (&d, "over"),
    );
    let other_settings = write(
        &mut cpu,
        &w,
        &path_settings(16),
        part(tile(2, 3), 0..8),
        Some((2, 3)),
        (&d, "spp16"),
    );
    let showcase = showcase();
    let other_scene = write(
        &mut cpu,
        &showcase,
        &settings,
        part(tile(2, 3), 0..8),
        Some((2, 3)),
        (&d, "showcase"),
    );
    let plain = d.join("plain.exr");
    radiant::image::DynamicImage::ImageRgba32F(Rgba32FImage::new(4, 4))
        .save(&plain)
        .unwrap();
    let junk = d.join("junk.exr");
    std::fs::write(&junk, b"not an image").unwrap();
    // A part cut short, and one whose header declares a frame of 10¹⁰ pixels.
    let truncated = d.join("truncated.exr");
    let bytes = std::fs::read(&t0).unwrap();
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let huge = d.join("huge.exr");
    let small = Rgba32FImage::new(4, 4);
    let header = PartHeader {
        frame: (100_000, 100_000),
        region: Region {
            x0: 0,
            y0: 0,
            x1: 4,
            y1: 4,
        },
        tile: None,
        samples: 0..1,
        scene: "0".into(),
        settings: "-".into(),
    };
    farm::write_part(&huge, &header, &small).unwrap();
    assert!(farm::merge(&[t0.clone(), t1.clone(), t2.clone()]).is_ok());
    let name = |p: &Path| p.file_name().unwrap().to_string_lossy().into_owned();
    for (files, says) in [
        (vec![t0.clone(), t2.clone()], vec!["gap".to_string()]),
        (
            vec![t0.clone(), t1.clone(), t2.clone(), half.clone()],
            vec!["overlap".into(), name(&half)],
        ),
        (
            vec![t0.clone(), t1.clone(), other_scene.clone()],
            vec!["scene".into(), name(&other_scene)],
        ),
        (
            vec![t0.clone(), t1.clone(), other_settings.clone()],
            vec!["settings".into(), name(&other_settings)],
        ),
        (
            vec![t0.clone(), t1.clone(), early.clone(), late.clone()],
            vec!["missing".into(), name(&early), name(&late)],
        ),
        (
            vec![t0.clone(), t1.clone(), early.clone(), over.clone()],
            vec!["overlap".into(), name(&over)],
        ),
        (
            vec![t0.clone(), t1.clone(), early.clone()],
            vec!["same samples".into()],
        ),
        (
            vec![t0.clone(), plain.clone()],
            vec![name(&plain), "not a part".into()],
        ),
        (vec![junk.clone()], vec![name(&junk)]),
        (vec![t0.clone(), truncated.clone()], vec![name(&truncated)]),
        (
            vec![huge.clone()],
            vec![name(&huge), "more than a part may hold".into()],
        ),
    ] {
        let err = match farm::merge(&files) {
            Ok(_) => panic!("{files:?} merged"),
            Err(e) => e.to_string(),
        };
        for s in &says {
            assert!(
                err.contains(s.as_str()),
                "{files:?}: `{err}` does not say `{s}`"
            );
        }
    }
}

/// The content hash ignores how a load numbered the assets (two loads of one scene may
/// finish in another order) and sees any change to what is drawn; a part written twice is
/// the same bytes.
#[test]
fn the_scene_hash_sees_content_not_numbering_and_parts_are_the_same_bytes() {
    let a = boxes();
    let mut b = boxes();
    let hash = |w: &World| farm::content_hash(&w.world, &w.store, w.camera);
    assert_eq!(hash(&a), hash(&a));
    // The same scene with every asset under another handle.
    let mut c = World {
        world: hecs::World::new(),
        store: AssetStore::new(),
        camera: a.camera,
    };
    let _unused = c.store.meshes.insert(Mesh::cube(9.0));
    let _unused = c.store.materials.insert(Material::diffuse(Vec3::ONE));
    let fresh = boxes();
    let mut remap = std::collections::HashMap::new();
    for (h, m) in fresh.store.meshes.iter() {
        remap.insert(h, c.store.meshes.insert(m.clone()));
    }
    let mut remat = std::collections::HashMap::new();
    for (h, m) in fresh.store.materials.iter() {
        remat.insert(h, c.store.materials.insert(*m));
    }
    let mut camera = None;
    for (e, t, mesh, mat, shading) in fresh
        .world
        .query::<(
            hecs::Entity,
            &Transform,
            Option<&radiant::Handle<Mesh>>,
            Option<&radiant::Handle<Material>>,
            Option<&Shading>,
        )>()
        .iter()
    {
        let new = c.world.spawn((*t,));
        if let (Some(m), Some(mat), Some(s)) = (mesh, mat, shading) {
            c.world.insert(new, (remap[m], remat[mat], *s)).unwrap();
        }
        if let Ok(l) = fresh.world.get::<&PointLight>(e) {
            c.world.insert_one(new, *l).unwrap();
        }
        if let Ok(cam) = fresh.world.get::<&Camera>(e) {
            c.world.insert_one(new, *cam).unwrap();
            camera = Some(new);
        }
    }
    c.camera = camera.expect("a camera");
    propagate_transforms(&mut c.world);
    assert_eq!(hash(&a), hash(&c), "renumbered assets changed the hash");
    // An edit changes it.
    let (h, _) = b
        .store
        .materials
        .iter()
        .next()
        .map(|(h, m)| (h, *m))
        .unwrap();
    b.store.materials.get_mut(h).unwrap().kd.x += 0.01;
    assert_ne!(hash(&a), hash(&b), "an edited material kept the hash");

    let mut cpu = Renderer::cpu_only();
    let d = dir("same-bytes");
    let part = || Part {
        frame: SIZE,
        region: farm::tile(1, 2, SIZE).unwrap(),
        samples: 0..4,
    };
    let settings = path_settings(4);
    let p1 = write(&mut cpu, &a, &settings, part(), Some((1, 2)), (&d, "one"));
    let p2 = write(
        &mut Renderer::cpu_only(),
        &a,
        &settings,
        part(),
        Some((1, 2)),
        (&d, "two"),
    );
    assert_eq!(std::fs::read(p1).unwrap(), std::fs::read(p2).unwrap());
}
