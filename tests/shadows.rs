//! Raster shadows against the Whitted tracer's shadow rays, on a scene made for it: a floor, a
//! box standing on it (a contact shadow), a floating sphere (self-shadowing), a thin pole, all
//! Lambert, lit by one light of each type in turn. Every
//! raster model receives the shadows per fragment.
//!
//! Metric, per pixel: the largest channel difference in linear radiance against the Whitted
//! image. A pixel is off if it differs by more than 10 % of the reference plus 2 % of the
//! reference's peak; at most 2 % of all pixels may be off. Off pixels are split into those
//! the raster image has too dark (extra shadow: acne or a widened umbra) and too bright
//! (missing shadow: peter-panning, light leaking). Acne is checked apart: no pixel that is lit
//! in the reference, with no shadow edge within two pixels (at 320 wide; as much of the image
//! at other sizes), may be darker by more than 5 %
//! than the raster image without shadows. Where a shadow edge is, is judged on Whitted's
//! image at twice the resolution too, so that a shadow thinner than a pixel counts.
//! `RADIANT_SHADOW_DEBUG=1` prints each acne pixel's neighbourhood (raster, unshadowed,
//! Whitted); `RADIANT_SHADOW_TEST_SIZE=1280x720` runs the per-light checks at that size. On failure the raster image and a difference image are written to
//! `target/test-failures/`.

use radiant::crates::raster::testing::renderer_or_skip;
use radiant::crates::raster::{RenderSettings, ShadowSettings};
use radiant::glam::{Quat, Vec3};
use radiant::{
    AssetStore, Camera, DirectionalLight, FrameSettings, Material, Mesh, NotShadowCaster,
    NotShadowReceiver, PointLight, Shading, SpotLight, Transform, propagate_transforms,
};

#[derive(Clone, Copy, Debug)]
enum Light {
    Directional,
    /// A directional light 10° above the floor.
    Grazing,
    Spot,
    Point,
}

/// The test scene; with `opt_outs`, the box casts no shadow and the sphere receives none.
fn scene(
    light: Light,
    shading: Shading,
    opt_outs: bool,
) -> (hecs::World, AssetStore, hecs::Entity) {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let floor = store.meshes.insert(Mesh::plane(12.0, 12.0, 8));
    let cube = store.meshes.insert(Mesh::cube(1.0));
    let ball = store.meshes.insert(Mesh::icosphere(0.6, 5));
    let pole = store.meshes.insert(Mesh::cylinder(0.06, 2.4, 24));
    let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.7)));
    let red = store
        .materials
        .insert(Material::diffuse(Vec3::new(0.8, 0.25, 0.2)));
    let blue = store
        .materials
        .insert(Material::diffuse(Vec3::new(0.2, 0.35, 0.8)));
    world.spawn((Transform::IDENTITY, floor, grey, shading));
    let box_ = world.spawn((
        Transform::from_translation(Vec3::new(-1.2, 0.5, 0.3))
            .with_rotation(Quat::from_rotation_y(0.6)),
        cube,
        red,
        shading,
    ));
    let sphere = world.spawn((
        Transform::from_translation(Vec3::new(1.1, 1.3, -0.2)),
        ball,
        blue,
        shading,
    ));
    if opt_outs {
        world.insert_one(box_, NotShadowCaster).unwrap();
        world.insert_one(sphere, NotShadowReceiver).unwrap();
    }
    world.spawn((
        Transform::from_translation(Vec3::new(0.2, 1.2, 1.4)),
        pole,
        grey,
        shading,
    ));
    match light {
        Light::Directional => {
            world.spawn((DirectionalLight::new(
                Vec3::splat(2.5),
                Vec3::new(-0.5, -1.0, -0.35),
            ),));
        }
        Light::Grazing => {
            world.spawn((DirectionalLight::new(
                Vec3::splat(6.0),
                Vec3::new(-0.9, -0.18, -0.4),
            ),));
        }
        Light::Spot => {
            let mut spot = SpotLight::new(40.0, 45f32.to_radians(), 1.0);
            spot.soft_edge = 5f32.to_radians();
            world.spawn((
                spot,
                Transform::looking_at(Vec3::new(2.5, 5.0, 2.5), Vec3::new(0.0, 0.0, 0.0), Vec3::Y),
            ));
        }
        Light::Point => {
            world.spawn((
                PointLight::new(25.0),
                Transform::from_translation(Vec3::new(0.5, 3.5, 1.5)),
            ));
        }
    }
    let camera = world.spawn((
        Camera::perspective(50f32.to_radians(), 0.1, 60.0),
        Transform::looking_at(Vec3::new(1.0, 4.5, 7.5), Vec3::new(0.0, 0.6, 0.0), Vec3::Y),
    ));
    propagate_transforms(&mut world);
    (world, store, camera)
}

/// The largest channel of each pixel, and of the difference of two images.
fn luminance(img: &image::Rgba32FImage) -> Vec<f32> {
    img.pixels()
        .map(|p| p.0[0].max(p.0[1]).max(p.0[2]))
        .collect()
}

fn diff(a: &image::Rgba32FImage, b: &image::Rgba32FImage) -> Vec<f32> {
    a.pixels()
        .zip(b.pixels())
        .map(|(p, q)| (0..3).map(|c| (p.0[c] - q.0[c]).abs()).fold(0.0, f32::max))
        .collect()
}

fn save_failure(name: &str, raster: &image::Rgba32FImage, d: &[f32], (w, h): (u32, u32)) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/test-failures");
    let _ = std::fs::create_dir_all(&dir);
    let _ = radiant::crates::raster::output::save(
        raster,
        &dir.join(format!("{name}.png")),
        Default::default(),
    );
    let peak = d.iter().copied().fold(1e-6, f32::max);
    let img = image::GrayImage::from_fn(w, h, |x, y| {
        image::Luma([(d[(y * w + x) as usize] / peak * 255.0) as u8])
    });
    let _ = img.save(dir.join(format!("{name}-difference.png")));
    eprintln!("wrote {}", dir.join(format!("{name}.png")).display());
}

/// `world` Whitted-traced on the CPU: every entity ray-traced, shadow rays to every light.
fn whitted(
    (world, store, camera): (&hecs::World, &AssetStore, hecs::Entity),
    size: (u32, u32),
) -> image::Rgba32FImage {
    let settings = FrameSettings {
        force: Some(Shading::RayTraced),
        backend: radiant::Backend::Cpu,
        ..FrameSettings::default()
    };
    radiant::Renderer::cpu_only()
        .render_image(world, store, camera, size, &settings, |_, _| {})
        .unwrap()
        .0
}

/// How a raster image with shadows differs from Whitted's (see the module's guide).
#[derive(Debug)]
struct Mismatch {
    /// Pixels in shadow in Whitted's image.
    shadowed: u32,
    too_dark: u32,
    too_bright: u32,
    /// Off pixels within the edge window of a shadow's edge in Whitted's image (penumbra
    /// mismatches); the rest are inside a shadow or a lit region (umbra mismatches).
    at_edges: u32,
    acne: u32,
    /// The share of all pixels off, too dark or too bright.
    off: f32,
}

/// Renders `world` in the raster passes (with `shadows`, and without shadow maps) and in
/// Whitted, and measures the first against the last. On failure (`passes` false) the raster
/// image and the difference are written out.
fn compare(
    name: &str,
    gpu: &mut radiant::crates::raster::Renderer,
    (world, store, camera): (&hecs::World, &AssetStore, hecs::Entity),
    size: (u32, u32),
    shadows: ShadowSettings,
) -> (Mismatch, radiant::crates::raster::FrameStats) {
    let raster = |gpu: &mut radiant::crates::raster::Renderer, shadows: ShadowSettings| {
        let target = gpu.create_target(size.0, size.1).unwrap();
        let settings = RenderSettings {
            shadows,
            ..RenderSettings::default()
        };
        let stats = gpu
            .render(world, store, camera, &target, &settings)
            .unwrap();
        (target.read(gpu.context()).unwrap(), stats)
    };
    let (shadowed, stats) = raster(gpu, shadows);
    let (unshadowed, _) = raster(
        gpu,
        ShadowSettings {
            enabled: false,
            ..shadows
        },
    );
    let traced = whitted((world, store, camera), size);
    // At twice the resolution, for the acne check's shadow mask: a shadow thinner than a
    // pixel (a distant pole's) can slip between the rays through the pixels' centres, where
    // the raster's filtered lookup still sees it.
    let fine = luminance(&whitted((world, store, camera), (2 * size.0, 2 * size.1)));

    let reference = luminance(&traced);
    let lit = luminance(&unshadowed);
    let r = luminance(&shadowed);
    let d = diff(&shadowed, &traced);
    let peak = reference.iter().copied().fold(0.0, f32::max);
    let (w, h) = (size.0 as i32, size.1 as i32);
    let (mut too_dark, mut too_bright, mut acne, mut shadowed_px) = (0, 0, 0, 0);
    let mut at_edges = 0;
    // How near a shadow edge a darker pixel is forgiven: two pixels at 320 wide, the same
    // share of the image at other sizes (the maps' texels do not shrink with the pixels).
    let edge = (2 * w / 320).max(2);
    // In shadow in the reference: clearly darker than the unshadowed raster image, at the
    // pixel's centre or at any of its four samples at twice the resolution.
    let in_shadow = |i: usize| reference[i] < 0.9 * lit[i];
    let in_fine_shadow = |x: i32, y: i32| {
        let i = (y * w + x) as usize;
        in_shadow(i)
            || (0..2).any(|dy| {
                (0..2).any(|dx| {
                    let j = ((2 * y + dy) * 2 * w + 2 * x + dx) as usize;
                    fine[j] < 0.9 * lit[i]
                })
            })
    };
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            shadowed_px += in_shadow(i) as u32;
            if d[i] > 0.1 * reference[i] + 0.02 * peak {
                if r[i] < reference[i] {
                    too_dark += 1;
                } else {
                    too_bright += 1;
                }
                // At a shadow's edge (the penumbra the filter makes) if Whitted's image goes
                // from shadow to light within the edge window; inside a shadow or a lit
                // region (an umbra missing, or one too many) otherwise.
                let here = in_shadow(i);
                let edge_near = (-edge..=edge).any(|dy| {
                    (-edge..=edge).any(|dx| {
                        let (u, v) = (x + dx, y + dy);
                        u >= 0
                            && v >= 0
                            && u < w
                            && v < h
                            && in_shadow((v * w + u) as usize) != here
                    })
                });
                at_edges += edge_near as u32;
            }
            // Acne: lit in the reference, with no shadow within two pixels, yet darker.
            let near_edge = (-edge..=edge).any(|dy| {
                (-edge..=edge).any(|dx| {
                    let (u, v) = (x + dx, y + dy);
                    u >= 0 && v >= 0 && u < w && v < h && in_fine_shadow(u, v)
                })
            });
            // Judged against the raster image without shadows, so that a silhouette pixel the
            // rasteriser covers differently from the ray through its centre is not counted.
            if !near_edge && lit[i] > 0.02 * peak && r[i] < 0.95 * lit[i] {
                if acne < 8 && std::env::var("RADIANT_SHADOW_DEBUG").is_ok() {
                    for v in (y - 3).max(0)..(y + 4).min(h) {
                        let row: Vec<String> = ((x - 3).max(0)..(x + 4).min(w))
                            .map(|u| {
                                let j = (v * w + u) as usize;
                                format!("{:.3}/{:.3}/{:.3}", r[j], lit[j], reference[j])
                            })
                            .collect();
                        println!("  {v}: {}", row.join(" "));
                    }
                }
                if acne < 8 {
                    println!(
                        "{name}: acne at ({x}, {y}): {} against {} unshadowed, Whitted {}",
                        r[i], lit[i], reference[i]
                    );
                }
                acne += 1;
            }
        }
    }
    let m = Mismatch {
        shadowed: shadowed_px,
        too_dark,
        too_bright,
        acne,
        at_edges,
        off: (too_dark + too_bright) as f32 / (w * h) as f32,
    };
    println!(
        "{name}: {} pixels in shadow in Whitted's image; off {:.3} % ({} too dark, {} too bright; {} at shadow edges, {} inside shadow or light); acne {}",
        m.shadowed,
        m.off * 100.0,
        m.too_dark,
        m.too_bright,
        m.at_edges,
        m.too_dark + m.too_bright - m.at_edges,
        m.acne
    );
    if !m.passes() {
        save_failure(name, &shadowed, &d, size);
    }
    (m, stats)
}

impl Mismatch {
    /// Within the bar: at most 2 % of pixels off, no acne, and shadows to judge.
    fn passes(&self) -> bool {
        self.off <= 0.02 && self.acne == 0 && self.shadowed >= 200
    }

    fn assert_passes(&self) {
        assert!(
            self.shadowed >= 200,
            "the scene should cast shadows: {} pixels",
            self.shadowed
        );
        assert!(
            self.off <= 0.02,
            "{:.2} % of pixels off (tolerance 2 %)",
            self.off * 100.0
        );
        assert_eq!(self.acne, 0, "acne on lit surfaces");
    }
}

/// The image size of the per-light checks: 320×180, or `RADIANT_SHADOW_TEST_SIZE` (`WxH`, such
/// as `1280x720`, to measure the defaults at the size the issue names; slow).
fn image_size() -> (u32, u32) {
    std::env::var("RADIANT_SHADOW_TEST_SIZE")
        .ok()
        .and_then(|s| {
            let (w, h) = s.split_once('x')?;
            Some((w.parse().ok()?, h.parse().ok()?))
        })
        .unwrap_or((320, 180))
}

/// Renders `light`'s scene in the raster model `shading` and in Whitted, and checks the
/// raster image against Whitted's.
fn check(light: Light, shading: Shading, opt_outs: bool) {
    let name = format!(
        "shadows_{light:?}_{shading:?}{}",
        if opt_outs { "_opt_outs" } else { "" }
    )
    .to_lowercase();
    let Some(mut gpu) = renderer_or_skip(&name) else {
        return;
    };
    let (world, store, camera) = scene(light, shading, opt_outs);
    let (m, stats) = compare(
        &name,
        &mut gpu,
        (&world, &store, camera),
        image_size(),
        ShadowSettings::default(),
    );
    println!("{stats}");
    assert_eq!(stats.shadows.lights_mapped, 1, "{:?}", stats.shadows);
    if matches!(light, Light::Point) {
        // A cube of six faces (the floor's bounding sphere reaches into every one).
        assert_eq!(
            stats.shadows.maps_rendered + stats.shadows.maps_skipped,
            6,
            "{:?}",
            stats.shadows
        );
    }
    m.assert_passes();
}

#[test]
fn directional_shadows_match_whitted() {
    check(Light::Directional, Shading::Phong, false);
}

#[test]
fn spot_shadows_match_whitted() {
    check(Light::Spot, Shading::Phong, false);
}

#[test]
fn point_shadows_match_whitted() {
    check(Light::Point, Shading::Phong, false);
}

/// On by default; and a frame with shadows turned off, or without casters, renders no map.
#[test]
fn shadows_are_on_by_default_and_cost_nothing_without_casters() {
    let Some(mut gpu) =
        renderer_or_skip("shadows_are_on_by_default_and_cost_nothing_without_casters")
    else {
        return;
    };
    let (mut world, store, camera) = scene(Light::Directional, Shading::Phong, false);
    let target = gpu.create_target(64, 36).unwrap();
    let mut render = |world: &hecs::World, settings: &RenderSettings| {
        gpu.render(world, &store, camera, &target, settings)
            .unwrap()
            .shadows
    };
    assert_eq!(render(&world, &RenderSettings::default()).lights_mapped, 1);
    let off = RenderSettings {
        shadows: ShadowSettings {
            enabled: false,
            ..ShadowSettings::default()
        },
        ..RenderSettings::default()
    };
    assert_eq!(render(&world, &off), Default::default());
    let drawn: Vec<hecs::Entity> = world
        .query::<(hecs::Entity, &radiant::Handle<Mesh>)>()
        .iter()
        .map(|(e, _)| e)
        .collect();
    for e in drawn {
        world.insert_one(e, NotShadowCaster).unwrap();
    }
    assert_eq!(
        render(&world, &RenderSettings::default()),
        Default::default()
    );
}

/// The opt-outs follow one rule in the raster maps and Whitted's shadow rays: a box that casts
/// no shadow leaves the floor lit behind it in both, and a sphere that receives none is lit
/// all over its lit side in both (it still casts its own shadow on the floor).
#[test]
fn opt_outs_agree_between_raster_and_whitted() {
    check(Light::Directional, Shading::Phong, true);
    check(Light::Spot, Shading::Phong, true);
}

/// Maps are kept between frames: a second frame with nothing moved renders none, a camera
/// move renders none for a point light (its cube does not depend on the camera), and a moved
/// caster re-renders only the faces it was or is in. Every frame's image is the same as a
/// fresh renderer's, so a reused map is never stale.
#[test]
fn unchanged_maps_are_reused_and_match_a_fresh_render() {
    let name = "unchanged_maps_are_reused_and_match_a_fresh_render";
    let Some(mut gpu) = renderer_or_skip(name) else {
        return;
    };
    let Some(mut fresh) = renderer_or_skip(name) else {
        return;
    };
    let (mut world, store, camera) = scene(Light::Point, Shading::Phong, false);
    let size = (96u32, 54u32);
    let target = gpu.create_target(size.0, size.1).unwrap();
    let fresh_target = fresh.create_target(size.0, size.1).unwrap();
    let settings = RenderSettings::default();
    let mut frame = |world: &hecs::World, fresh_too: bool| {
        let stats = gpu
            .render(world, &store, camera, &target, &settings)
            .unwrap();
        let image = target.read(gpu.context()).unwrap();
        if fresh_too {
            // Another scene's single map in between retiles the atlas, so the second renderer
            // draws every map of this frame afresh (a new renderer would also have to build
            // its pipelines again).
            let (other, other_store, other_camera) = scene(Light::Spot, Shading::Phong, false);
            fresh
                .render(&other, &other_store, other_camera, &fresh_target, &settings)
                .unwrap();
            let fresh_stats = fresh
                .render(world, &store, camera, &fresh_target, &settings)
                .unwrap();
            assert_eq!(fresh_stats.shadows.maps_reused, 0);
            let expected = fresh_target.read(fresh.context()).unwrap();
            assert!(
                image.as_raw() == expected.as_raw(),
                "a frame with reused maps differs from a fresh render"
            );
        }
        stats.shadows
    };
    let first = frame(&world, false);
    assert!(first.maps_rendered > 0, "{first:?}");
    assert_eq!(first.maps_reused, 0, "{first:?}");
    let again = frame(&world, true);
    assert_eq!(again.maps_rendered, 0, "nothing moved: {again:?}");
    assert_eq!(again.maps_reused, first.maps_rendered, "{again:?}");

    let nudge = |world: &mut hecs::World, e: hecs::Entity, by: Vec3| {
        world.get::<&mut Transform>(e).unwrap().translation += by;
        propagate_transforms(world);
    };
    nudge(&mut world, camera, Vec3::new(0.15, 0.0, 0.0));
    let moved_camera = frame(&world, true);
    assert_eq!(moved_camera.maps_rendered, 0, "{moved_camera:?}");

    let sphere = world
        .query::<(hecs::Entity, &radiant::Handle<Mesh>, &Transform)>()
        .iter()
        .find(|(_, _, t)| (t.translation - Vec3::new(1.1, 1.3, -0.2)).length() < 1e-4)
        .map(|(e, _, _)| e)
        .unwrap();
    nudge(&mut world, sphere, Vec3::new(0.0, 0.1, 0.0));
    let moved_caster = frame(&world, true);
    println!("first {first:?}\nmoved caster {moved_caster:?}");
    assert!(moved_caster.maps_rendered >= 1, "{moved_caster:?}");
    assert!(
        moved_caster.maps_reused >= 1,
        "only the faces the sphere is in re-render: {moved_caster:?}"
    );
}

/// A long floor under a sun 44° high, with poles and boxes receding 55 units into the
/// distance (farther, a floor pixel spans more than a pole's shadow, and one ray through its
/// centre no longer says where the shadow is): the
/// cascades give the near shadows their own map, so the image is closer to Whitted's than with
/// one map over the whole depth.
#[test]
fn cascades_hold_a_long_floor() {
    let name = "cascades_hold_a_long_floor";
    let Some(mut gpu) = renderer_or_skip(name) else {
        return;
    };
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let floor = store.meshes.insert(Mesh::plane(160.0, 160.0, 16));
    let pole = store.meshes.insert(Mesh::cylinder(0.08, 2.0, 16));
    let cube = store.meshes.insert(Mesh::cube(0.8));
    let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.7)));
    let red = store
        .materials
        .insert(Material::diffuse(Vec3::new(0.8, 0.25, 0.2)));
    world.spawn((Transform::IDENTITY, floor, grey, Shading::Phong));
    for k in 0..12 {
        let z = 2.0 - 5.0 * k as f32;
        for x in [-2.5f32, 2.5] {
            world.spawn((
                Transform::from_translation(Vec3::new(x, 1.0, z)),
                pole,
                grey,
                Shading::Phong,
            ));
        }
        world.spawn((
            Transform::from_translation(Vec3::new(0.8 * (k % 3) as f32 - 0.8, 0.4, z - 2.0))
                .with_rotation(Quat::from_rotation_y(0.3 * k as f32)),
            cube,
            red,
            Shading::Phong,
        ));
    }
    world.spawn((DirectionalLight::new(
        Vec3::splat(2.5),
        Vec3::new(-0.6, -0.7, -0.4),
    ),));
    let camera = world.spawn((
        Camera::perspective(55f32.to_radians(), 0.1, 120.0),
        Transform::looking_at(
            Vec3::new(0.3, 2.2, 6.0),
            Vec3::new(0.0, 0.3, -30.0),
            Vec3::Y,
        ),
    ));
    propagate_transforms(&mut world);
    let scene = (&world, &store, camera);
    let size = (480, 270);
    let one = ShadowSettings {
        cascades: 1,
        ..ShadowSettings::default()
    };
    let (single, _) = compare(&format!("{name}_1"), &mut gpu, scene, size, one);
    let (cascaded, stats) = compare(name, &mut gpu, scene, size, ShadowSettings::default());
    println!("{stats}");
    assert_eq!(stats.shadows.maps_rendered, 3, "{:?}", stats.shadows);
    cascaded.assert_passes();
    assert!(
        cascaded.off < single.off,
        "three cascades ({:.3} % off) should beat one map ({:.3} %)",
        cascaded.off * 100.0,
        single.off * 100.0
    );
}

/// `world` (from [`scene`]) scaled by `s` about the origin and moved by `offset`: every
/// transform, the camera's near and far planes, and the point and spot lights' intensities
/// (by s², so that the image stays the same).
fn rescaled(world: &mut hecs::World, camera: hecs::Entity, s: f32, offset: Vec3) {
    for t in world.query_mut::<&mut Transform>() {
        t.translation = t.translation * s + offset;
        t.scale *= s;
    }
    // The camera and the lights are placed, not sized.
    for (e, t) in world.query_mut::<(hecs::Entity, &mut Transform)>() {
        if e == camera {
            t.scale = Vec3::ONE;
        }
    }
    for (t, _) in world.query_mut::<(&mut Transform, &PointLight)>() {
        t.scale = Vec3::ONE;
    }
    for (t, _) in world.query_mut::<(&mut Transform, &SpotLight)>() {
        t.scale = Vec3::ONE;
    }
    for p in world.query_mut::<&mut PointLight>() {
        p.intensity *= s * s;
    }
    for p in world.query_mut::<&mut SpotLight>() {
        p.intensity *= s * s;
    }
    world
        .insert_one(
            camera,
            Camera::perspective(50f32.to_radians(), 0.1 * s, 60.0 * s),
        )
        .unwrap();
    propagate_transforms(world);
}

/// The stability suite's shadow-map cases: the test scene (a box standing on the floor, a
/// floating sphere, a thin pole) at scales 10⁻³ to 10⁴, near the origin and 10³ to 10⁴ away
/// from it, under each light type and a sun 10° above the floor. Each case must meet the
/// image bar against Whitted with no acne; too-bright pixels (missing shadow: peter-panning,
/// light leaking) are reported apart.
#[test]
fn no_acne_or_peter_panning_at_any_scale_offset_or_grazing_light() {
    let name = "no_acne_or_peter_panning_at_any_scale_offset_or_grazing_light";
    let Some(mut gpu) = renderer_or_skip(name) else {
        return;
    };
    let mut cases = 0;
    for (s, offset) in [
        (1e-3f32, 0.0f32),
        (1.0, 0.0),
        (1.0, 1e3),
        (1e2, 1e4),
        (1e4, 0.0),
    ] {
        for light in [
            Light::Directional,
            Light::Grazing,
            Light::Spot,
            Light::Point,
        ] {
            let (mut world, store, camera) = scene(light, Shading::Phong, false);
            let at = Vec3::new(offset, -0.4 * offset, 0.7 * offset);
            rescaled(&mut world, camera, s, at);
            let case = format!("shadow_stability_{light:?}_{s:e}_{offset:e}").to_lowercase();
            let (m, _) = compare(
                &case,
                &mut gpu,
                (&world, &store, camera),
                (320, 180),
                ShadowSettings::default(),
            );
            m.assert_passes();
            cases += 1;
        }
    }
    println!("shadow stability: {cases} cases, no acne, each within the image bar");
}

/// Contact shadows do not detach: a unit box on a floor under a sun 45° high, seen straight
/// down by an orthographic camera, with a coarse map (64 texels, so that a texel spans several
/// pixels). Along every row across the box, where the shadow starts (at the box's foot) and
/// where it ends (the shadow of its top edge) in the raster image must lie within one texel's
/// footprint on the floor of where Whitted's shadow starts and ends.
#[test]
fn contact_gaps_stay_within_one_texel() {
    let name = "contact_gaps_stay_within_one_texel";
    let Some(mut gpu) = renderer_or_skip(name) else {
        return;
    };
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let floor = store.meshes.insert(Mesh::plane(4.0, 4.0, 4));
    let cube = store.meshes.insert(Mesh::cube(1.0));
    let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.7)));
    world.spawn((Transform::IDENTITY, floor, grey, Shading::Phong));
    world.spawn((
        Transform::from_translation(Vec3::new(0.0, 0.5, 0.0)),
        cube,
        grey,
        Shading::Phong,
    ));
    world.spawn((DirectionalLight::new(
        Vec3::splat(2.0),
        Vec3::new(1.0, -1.0, 0.0),
    ),));
    let camera = world.spawn((
        Camera::orthographic(2.0, 0.1, 20.0),
        Transform::looking_at(
            Vec3::new(1.0, 5.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::NEG_Z,
        ),
    ));
    propagate_transforms(&mut world);
    let size = 256u32;
    let pixel = 2.0 / size as f32;
    let coarse = ShadowSettings {
        resolution: 64,
        cascades: 1,
        ..ShadowSettings::default()
    };
    let target = gpu.create_target(size, size).unwrap();
    let mut raster = |shadows: ShadowSettings| {
        let settings = RenderSettings {
            shadows,
            ..RenderSettings::default()
        };
        gpu.render(&world, &store, camera, &target, &settings)
            .unwrap();
        luminance(&target.read(gpu.context()).unwrap())
    };
    let lit = raster(ShadowSettings {
        enabled: false,
        ..coarse
    });
    let shadowed = raster(coarse);
    let maps = gpu.shadow_maps().to_vec();
    assert_eq!(maps.len(), 1, "{maps:?}");
    // A texel's footprint on the floor, along the light's way: its size over the sine of the
    // light's elevation (45°).
    let footprint = maps[0].texel / std::f32::consts::FRAC_1_SQRT_2;
    let whitted = luminance(&whitted((&world, &store, camera), (size, size)));
    // The first and last pixel of a row in shadow (below half the unshadowed value).
    let ends = |img: &[f32], y: u32| {
        let row = (0..size).filter(|&x| {
            let i = (y * size + x) as usize;
            img[i] < 0.5 * lit[i]
        });
        let xs: Vec<u32> = row.collect();
        Some((*xs.first()?, *xs.last()?))
    };
    let (mut worst, mut rows) = (0.0f32, 0);
    let mut per_end = [0u32; 2];
    // The rows across the middle of the box (z from −0.4 to 0.4).
    for y in size * 3 / 10..size * 7 / 10 {
        let (Some(r), Some(w)) = (ends(&shadowed, y), ends(&whitted, y)) else {
            panic!("row {y}: no shadow in one of the images");
        };
        per_end[0] = per_end[0].max(r.0.abs_diff(w.0));
        per_end[1] = per_end[1].max(r.1.abs_diff(w.1));
        if y == size / 2 {
            println!("{name}: middle row: raster {r:?}, Whitted {w:?}");
        }
        let off = (r.0.abs_diff(w.0)).max(r.1.abs_diff(w.1)) as f32 * pixel;
        worst = worst.max(off);
        rows += 1;
    }
    println!(
        "{name}: {rows} rows; the shadow's ends lie at most {worst:.4} units ({:.2} texel footprints of {footprint:.4}) from Whitted's (first and last end: {per_end:?} pixels)",
        worst / footprint
    );
    assert!(
        worst <= footprint,
        "a shadow end lies {worst} units from Whitted's, more than a texel's footprint {footprint}"
    );
}

/// The defect: a plane lit by a directional light 10⁻⁷ off straight down (as a glTF light
/// node turned by the quaternion (0, 0.7071, 0.7071, 0) points) shadowed itself over a wedge
/// near the horizon. A surface that faces its light squarely has no depth slope (no
/// slope-scaled bias) and no normal offset, and straight down was right only because its
/// arithmetic was exact.
///
/// Here the only surface is a receiver, a plane 80 D across facing the light, seen from D
/// above it looking nearly along it (the case's grazing view), for D from 1 to 10⁴. For
/// every light type (directional, spot, point), its direction exactly along each of the six
/// axes and 10⁻¹⁶ (nothing in f32), 10⁻⁷ and 10⁻³ off it, no pixel of the shadowed image may
/// be darker than the unshadowed image by more than 2 %.
#[test]
fn a_lone_receiver_is_never_shadowed_for_lights_on_and_near_the_axes() {
    let name = "a_lone_receiver_is_never_shadowed_for_lights_on_and_near_the_axes";
    let Some(mut gpu) = renderer_or_skip(name) else {
        return;
    };
    let size = (96u32, 96u32);
    let target = gpu.create_target(size.0, size.1).unwrap();
    let axes = [
        Vec3::X,
        Vec3::NEG_X,
        Vec3::Y,
        Vec3::NEG_Y,
        Vec3::Z,
        Vec3::NEG_Z,
    ];
    let (mut cases, mut worst) = (0, (0.0f32, String::new()));
    let mut failures = Vec::new();
    for light in ["directional", "spot", "point"] {
        for axis in axes {
            // Two directions across the axis, to tilt it by.
            let across = if axis.x != 0.0 { Vec3::Y } else { Vec3::X };
            let other = axis.cross(across);
            for tilt in [0.0f64, 1e-16, 1e-7, 1e-3] {
                // In f64, then rounded: 10⁻¹⁶ is lost in f32, as a quaternion's is.
                let d = [0, 1, 2]
                    .map(|k| axis[k] as f64 + tilt * (across[k] as f64 + 0.5 * other[k] as f64));
                let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                let dir = Vec3::new(
                    (d[0] / len) as f32,
                    (d[1] / len) as f32,
                    (d[2] / len) as f32,
                );
                for distance in [1.0f32, 10.0, 100.0, 1e3, 1e4] {
                    let (world, store, camera) = lone_receiver(light, dir, distance);
                    let render = |gpu: &mut radiant::crates::raster::Renderer, enabled: bool| {
                        let settings = RenderSettings {
                            shadows: ShadowSettings {
                                enabled,
                                ..ShadowSettings::default()
                            },
                            ..RenderSettings::default()
                        };
                        let stats = gpu
                            .render(&world, &store, camera, &target, &settings)
                            .unwrap();
                        (luminance(&target.read(gpu.context()).unwrap()), stats)
                    };
                    let (lit, _) = render(&mut gpu, false);
                    let (shadowed, stats) = render(&mut gpu, true);
                    let case = format!(
                        "{light} along {dir:?} (axis {axis}, tilt {tilt:e}), D = {distance:e}"
                    );
                    assert_eq!(
                        stats.shadows.lights_mapped, 1,
                        "{case}: {:?}",
                        stats.shadows
                    );
                    let seen = lit.iter().filter(|&&v| v > 0.0).count();
                    assert!(seen > 96 * 96 / 4, "{case}: the plane covers {seen} pixels");
                    let dark = lit
                        .iter()
                        .zip(&shadowed)
                        .filter(|(l, s)| **s < 0.98 * **l)
                        .count();
                    let share = dark as f32 / seen as f32;
                    if share > worst.0 {
                        worst = (share, case.clone());
                    }
                    if dark > 0 {
                        failures.push(format!("{case}: {dark} of {seen} pixels shadowed"));
                    }
                    cases += 1;
                }
            }
        }
    }
    println!(
        "a lone receiver: {cases} cases, the most shadowed {:.3} % ({})",
        worst.0 * 100.0,
        worst.1
    );
    assert!(
        failures.is_empty(),
        "false shadows:\n{}",
        failures.join("\n")
    );
}

/// [`a_lone_receiver_is_never_shadowed_for_lights_on_and_near_the_axes`]'s scene: a plane
/// 80 D across whose front faces the light travelling along `dir`, a camera D in front of it
/// and D along it, looking along it and 3° towards it; the light `light` (a spot or point
/// light 2 D in front of the plane's centre, a directional light from anywhere).
fn lone_receiver(light: &str, dir: Vec3, d: f32) -> (hecs::World, AssetStore, hecs::Entity) {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let plane = store.meshes.insert(Mesh::plane(80.0, 80.0, 1));
    let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.6)));
    // The plane's +Y turned to face the light (−dir), by the shortest arc.
    let facing = Quat::from_rotation_arc(Vec3::Y, -dir);
    world.spawn((
        Transform {
            translation: Vec3::ZERO,
            rotation: facing,
            scale: Vec3::splat(d),
        },
        plane,
        grey,
        Shading::Phong,
    ));
    let normal = -dir;
    let along = normal.any_orthonormal_vector();
    let eye = normal * d + along * d;
    let look = (-along - normal * 3f32.to_radians().tan()).normalize();
    match light {
        "directional" => {
            world.spawn((DirectionalLight::new(Vec3::splat(2.0), dir),));
        }
        "spot" => {
            let spot = SpotLight::new(8.0 * d * d, 80f32.to_radians(), 0.0);
            world.spawn((
                spot,
                Transform::looking_at(normal * 2.0 * d, Vec3::ZERO, along),
            ));
        }
        _ => {
            world.spawn((
                PointLight::new(8.0 * d * d),
                Transform::from_translation(normal * 2.0 * d),
            ));
        }
    }
    let up = if normal.dot(look).abs() < 0.9 {
        normal
    } else {
        along
    };
    let camera = world.spawn((
        Camera::perspective(45f32.to_radians(), 0.05 * d, 200.0 * d),
        Transform::looking_at(eye, eye + look, up),
    ));
    propagate_transforms(&mut world);
    (world, store, camera)
}
