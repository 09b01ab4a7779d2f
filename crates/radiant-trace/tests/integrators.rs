//! The integrators against known answers.

use glam::{Quat, Vec3};
use radiant_assets::AssetStore;
use radiant_scene::{
    AmbientLight, Camera, DirectionalLight, GlobalTransform, Material, MeasuredBrdf, Mesh,
    PointLight, Shading, SpotLight, Transform, propagate_transforms,
};
use radiant_trace::ray::{Ray, spawn_ray};
use radiant_trace::sampling::Sampling;
use radiant_trace::{
    AnalyticSphere, Region, SceneCache, TraceScene, TraceSettings, View, render_path,
    render_whitted,
};

fn scene_of(world: &mut hecs::World, store: &AssetStore) -> TraceScene {
    propagate_transforms(world);
    SceneCache::new().build(world, store, |_| true).0
}

fn view(eye: Vec3, target: Vec3, size: u32, yfov_deg: f32) -> View {
    View {
        camera: Camera::perspective(yfov_deg.to_radians(), 0.01, 100.0),
        transform: GlobalTransform(Transform::looking_at(eye, target, Vec3::Y).to_affine()),
        width: size,
        height: size,
    }
}

#[test]
fn white_furnace_reflects_exactly_kd() {
    for kd in [0.8f32, 1.0] {
        let mut world = hecs::World::new();
        let mut store = AssetStore::new();
        let m = store.materials.insert(Material::diffuse(Vec3::splat(kd)));
        world.spawn((
            Transform::IDENTITY,
            AnalyticSphere { radius: 1.0 },
            m,
            Shading::RayTraced,
        ));
        world.spawn((AmbientLight {
            radiance: Vec3::ONE,
        },));
        let scene = scene_of(&mut world, &store);
        let v = view(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 24, 40.0);
        let settings = TraceSettings {
            spp: 16,
            max_depth: 32,
            seed: 1,
            ..Default::default()
        };
        let (img, _) = render_path(&scene, &v, &settings, |_, _| {});
        let mut worst = 0.0f32;
        let mut on_sphere = 0;
        for y in 0..24 {
            for x in 0..24 {
                let r = v.ray(x as f32 + 0.5, y as f32 + 0.5);
                let hits = radiant_trace::intersect_sphere(r.o, r.d, 1.0, f32::INFINITY).is_some();
                let want = if hits { kd } else { 1.0 };
                let px = img[(y * 24 + x) as usize];
                // Edge pixels mix sphere and background through jittered samples.
                let edge = [(-0.5, -0.5), (0.5, 0.5), (-0.5, 0.5), (0.5, -0.5)]
                    .iter()
                    .any(|(dx, dy)| {
                        let r = v.ray(x as f32 + 0.5 + dx, y as f32 + 0.5 + dy);
                        radiant_trace::intersect_sphere(r.o, r.d, 1.0, f32::INFINITY).is_some()
                            != hits
                    });
                if edge {
                    continue;
                }
                on_sphere += hits as u32;
                worst = worst.max((px - Vec3::splat(want)).abs().max_element() / want);
            }
        }
        println!(
            "white furnace, kd = {kd}: worst relative error {worst:.5} over the image ({on_sphere} sphere pixels)"
        );
        assert!(on_sphere > 100);
        assert!(
            worst <= 0.01,
            "kd = {kd}: worst relative error {worst} > tolerance 0.01"
        );
    }
}

#[test]
fn sphere_around_a_point_light_has_radiance_one() {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let m = store.materials.insert(Material::diffuse(Vec3::splat(0.5)));
    world.spawn((
        Transform::IDENTITY,
        AnalyticSphere { radius: 1.0 },
        m,
        Shading::RayTraced,
    ));
    world.spawn((PointLight::new(std::f32::consts::PI), Transform::IDENTITY));
    let scene = scene_of(&mut world, &store);
    let v = view(
        Vec3::new(0.0, 0.0, 0.5),
        Vec3::new(0.3, 0.1, -1.0),
        16,
        90.0,
    );
    let settings = TraceSettings {
        spp: 1024,
        max_depth: 64,
        seed: 2,
        ..Default::default()
    };
    let (img, rays) = render_path(&scene, &v, &settings, |_, _| {});
    let mean: Vec3 = img.iter().copied().sum::<Vec3>() / img.len() as f32;
    let worst = img
        .iter()
        .map(|p| (*p - Vec3::ONE).abs().max_element())
        .fold(0.0f32, f32::max);
    println!(
        "unit sphere, kd = 0.5, point light of intensity π at its centre: mean {mean}, worst pixel off by {worst:.4}; {rays:?}"
    );
    assert!(
        (mean - Vec3::ONE).abs().max_element() <= 0.01,
        "mean radiance {mean}, expected 1 within 0.01"
    );
    assert!(worst <= 0.06, "a pixel is off by {worst} > 0.06 (1024 spp)");
}

#[test]
fn whitted_and_path_tracer_agree_on_direct_light() {
    // Diffuse and glossy surfaces under a point, a spot and a directional light; no ambient,
    // so a path of depth 1 is exactly direct light.
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let floor = store.meshes.insert(Mesh::plane(6.0, 6.0, 4));
    let ball = store.meshes.insert(Mesh::icosphere(0.7, 4));
    let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.7)));
    let shiny = store.materials.insert(Material::phong(
        Vec3::new(0.5, 0.3, 0.2),
        Vec3::splat(0.3),
        20.0,
    ));
    world.spawn((Transform::IDENTITY, floor, grey, Shading::RayTraced));
    world.spawn((
        Transform::from_translation(Vec3::new(0.0, 0.7, 0.0)),
        ball,
        shiny,
        Shading::RayTraced,
    ));
    world.spawn((
        PointLight::new(6.0),
        Transform::from_translation(Vec3::new(1.5, 2.5, 1.0)),
    ));
    world.spawn((
        SpotLight {
            soft_edge: 5f32.to_radians(),
            ..SpotLight::new(10.0, 30f32.to_radians(), 2.0)
        },
        Transform::looking_at(
            Vec3::new(-1.5, 3.0, 0.5),
            Vec3::new(-0.8, 0.0, 0.0),
            Vec3::Y,
        ),
    ));
    world.spawn((DirectionalLight::new(
        Vec3::splat(0.5),
        Vec3::new(0.3, -1.0, -0.4),
    ),));
    let scene = scene_of(&mut world, &store);
    let v = view(Vec3::new(0.0, 2.5, 4.5), Vec3::new(0.0, 0.4, 0.0), 48, 50.0);
    let settings = TraceSettings {
        spp: 64,
        max_depth: 1,
        seed: 3,
        ..Default::default()
    };
    let (whitted, _) = render_whitted(&scene, &v, &settings, Region::full(48, 48), false);
    let (path, _) = render_path(&scene, &v, &settings, |_, _| {});
    // Compare the mean over the image (the path tracer jitters within pixels, Whitted does not,
    // so edges differ pixel by pixel but not on average) and pixel by pixel away from edges.
    let w_mean: Vec3 = whitted.iter().map(|p| p.unwrap()).sum::<Vec3>() / whitted.len() as f32;
    let p_mean: Vec3 = path.iter().copied().sum::<Vec3>() / path.len() as f32;
    let rel = ((w_mean - p_mean).abs() / w_mean.max(Vec3::splat(1e-3))).max_element();
    println!(
        "direct light: Whitted mean {w_mean}, path tracer (depth 1) mean {p_mean}: relative difference {rel:.5}"
    );
    assert!(rel <= 0.01, "means differ by {rel} > 0.01");
    let mut diffs: Vec<f32> = whitted
        .iter()
        .zip(&path)
        .map(|(w, p)| (w.unwrap() - *p).abs().max_element() / w.unwrap().max_element().max(0.05))
        .collect();
    diffs.sort_by(f32::total_cmp);
    let median = diffs[diffs.len() / 2];
    println!("per-pixel relative difference: median {median:.5}");
    assert!(
        median <= 0.01,
        "median per-pixel difference {median} > 0.01"
    );
}

#[test]
fn glass_slab_shifts_rays_as_snell_says() {
    // A slab 0.5 thick (a flattened cube), IOR 1.5, rotated a little so nothing is axis-aligned.
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let cube = store.meshes.insert(Mesh::cube(1.0));
    let glass = store.materials.insert(Material::glass(1.5));
    let tilt = Quat::from_rotation_z(0.2);
    let thickness = 0.5;
    world.spawn((
        Transform {
            translation: Vec3::new(0.0, 0.0, 0.0),
            rotation: tilt,
            scale: Vec3::new(20.0, thickness, 20.0),
        },
        cube,
        glass,
        Shading::RayTraced,
    ));
    let scene = scene_of(&mut world, &store);
    let normal = tilt * Vec3::Y;
    for deg in [0.0f32, 15.0, 30.0, 45.0, 60.0, 75.0] {
        let th = deg.to_radians();
        // Incident direction at angle th to the slab's normal, in the plane of normal and X.
        let side = (tilt * Vec3::X).normalize();
        let d = (-normal * th.cos() + side * th.sin()).normalize();
        let o = -d * 5.0;
        let ray = Ray::new(o, d);
        let h1 = scene.intersect(&ray).expect("hits the top face");
        let it1 = scene.interaction(&ray, &h1);
        let t_in = radiant_shading::refract(d, it1.ng, 1.0 / 1.5).unwrap();
        let inner = spawn_ray(&it1.p, it1.ng, t_in);
        let h2 = scene
            .intersect(&inner)
            .expect("hits the bottom face from inside");
        let it2 = scene.interaction(&inner, &h2);
        assert!(!it2.front, "the second hit is from inside");
        let t_out = radiant_shading::refract(t_in, -it2.ng, 1.5).unwrap();
        // The exit ray is parallel to the incident ray, shifted sideways by
        // thickness · sin(θ − θt) / cos θt.
        let th_t = (th.sin() / 1.5).asin();
        let want = thickness * (th - th_t).sin() / th_t.cos();
        let along = (it2.p.p - it1.p.p) - d * (it2.p.p - it1.p.p).dot(d);
        let got = along.length();
        let parallel = t_out.dot(d);
        println!(
            "{deg:>4}°: lateral shift {got:.6}, Snell's law {want:.6}; exit · entry direction {parallel:.7}"
        );
        assert!(
            (got - want).abs() <= 1e-4,
            "at {deg}°: shift {got}, expected {want}"
        );
        assert!(
            (parallel - 1.0).abs() <= 1e-5,
            "at {deg}°: exit ray not parallel to the incident one"
        );
    }
}

#[test]
fn path_tracer_is_deterministic_whatever_the_thread_count() {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let floor = store.meshes.insert(Mesh::plane(4.0, 4.0, 1));
    let ball = store.meshes.insert(Mesh::icosphere(0.5, 2));
    let lamp = store.meshes.insert(Mesh::plane(1.0, 1.0, 1));
    let m = store
        .materials
        .insert(Material::phong(Vec3::splat(0.6), Vec3::splat(0.2), 30.0));
    let e = store.materials.insert(Material::emissive(Vec3::splat(4.0)));
    world.spawn((Transform::IDENTITY, floor, m));
    world.spawn((
        Transform::from_translation(Vec3::new(0.0, 0.5, 0.0)),
        ball,
        m,
    ));
    world.spawn((
        Transform::from_translation(Vec3::new(0.0, 2.0, 0.0))
            .with_rotation(Quat::from_rotation_x(std::f32::consts::PI)),
        lamp,
        e,
    ));
    let scene = scene_of(&mut world, &store);
    let v = view(Vec3::new(0.0, 1.5, 3.0), Vec3::new(0.0, 0.5, 0.0), 32, 50.0);
    let settings = TraceSettings {
        spp: 8,
        max_depth: 6,
        seed: 99,
        ..Default::default()
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render_path(&scene, &v, &settings, |_, _| {}).0)
    };
    let one = run(1);
    let two = run(2);
    assert!(
        one.iter()
            .zip(&two)
            .all(|(a, b)| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits)),
        "images differ between 1 and 2 threads"
    );
    let other_seed = render_path(
        &scene,
        &v,
        &TraceSettings {
            seed: 100,
            ..settings
        },
        |_, _| {},
    )
    .0;
    assert!(
        one != other_seed,
        "a different seed should give a different image"
    );
}

/// Irradiance at the origin (normal +Y) from a uniform Lambertian emitter polygon (Lambert's
/// formula: E = L/2 · Σ θᵢ (n · ĝᵢ), with ĝᵢ the unit normal of the plane through the point and
/// edge i).
fn polygon_irradiance(corners: &[Vec3], radiance: f32) -> f32 {
    let mut sum = 0.0;
    for i in 0..corners.len() {
        let (a, b) = (
            corners[i].normalize(),
            corners[(i + 1) % corners.len()].normalize(),
        );
        let theta = a.dot(b).clamp(-1.0, 1.0).acos();
        let g = a.cross(b).normalize();
        sum += theta * g.dot(Vec3::Y);
    }
    0.5 * radiance * sum.abs()
}

#[test]
fn area_light_matches_lamberts_formula_and_emits_from_its_front_only() {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let floor = store.meshes.insert(Mesh::plane(8.0, 8.0, 1));
    let lamp = store.meshes.insert(Mesh::plane(1.0, 1.0, 1));
    let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.5)));
    let le = 5.0;
    let e = store.materials.insert(Material::emissive(Vec3::splat(le)));
    world.spawn((Transform::IDENTITY, floor, grey));
    // The lamp faces down (its plane's +Y normal rotated to −Y), 1 m above the origin.
    let lamp_t = Transform::from_translation(Vec3::new(0.3, 1.0, -0.2))
        .with_rotation(Quat::from_rotation_x(std::f32::consts::PI));
    world.spawn((lamp_t, lamp, e));
    let scene = scene_of(&mut world, &store);
    assert_eq!(scene.emitters.len(), 2);
    let corners: Vec<Vec3> = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]
        .iter()
        .map(|&(x, z)| Vec3::new(0.3 + x, 1.0, -0.2 + z))
        .collect();
    let want = 0.5 / std::f32::consts::PI * polygon_irradiance(&corners, le);
    // One pixel looking straight down at the origin.
    let v = View {
        camera: Camera::orthographic(0.001, 0.01, 10.0),
        transform: GlobalTransform(
            Transform::looking_at(Vec3::new(0.0, 0.5, 0.0), Vec3::ZERO, Vec3::Z).to_affine(),
        ),
        width: 1,
        height: 1,
    };
    let settings = TraceSettings {
        spp: 20_000,
        max_depth: 1,
        seed: 5,
        ..Default::default()
    };
    let (img, _) = render_path(&scene, &v, &settings, |_, _| {});
    let got = img[0].x;
    println!("under a square emitter: path tracer {got:.5}, Lambert's formula {want:.5}");
    assert!(
        (got - want).abs() <= 0.01 * want,
        "path tracer {got}, expected {want} within 1%"
    );

    // Above the lamp, looking down at its back: it emits nothing there, and the floor is hidden.
    let above = View {
        transform: GlobalTransform(
            Transform::looking_at(
                Vec3::new(0.3, 3.0, -0.2),
                Vec3::new(0.3, 0.0, -0.2),
                Vec3::Z,
            )
            .to_affine(),
        ),
        ..v
    };
    let (back, _) = render_path(
        &scene,
        &above,
        &TraceSettings {
            spp: 64,
            ..settings
        },
        |_, _| {},
    );
    assert!(
        back[0].max_element() < 1e-3,
        "the lamp's back should be dark, got {}",
        back[0]
    );
}

/// RMSE of the path tracer against a converged reference falls as spp^−½.
#[test]
fn path_tracer_error_falls_as_one_over_root_spp() {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let room = store.meshes.insert(Mesh::cube(2.0));
    let ball = store.meshes.insert(Mesh::icosphere(0.4, 2));
    let lamp = store.meshes.insert(Mesh::plane(0.6, 0.6, 1));
    let white = store.materials.insert(Material::diffuse(Vec3::splat(0.7)));
    let red = store.materials.insert(Material::phong(
        Vec3::new(0.7, 0.2, 0.1),
        Vec3::splat(0.2),
        20.0,
    ));
    let e = store
        .materials
        .insert(Material::emissive(Vec3::splat(12.0)));
    // Inside a box (its faces point outwards; the tracer shades both sides).
    world.spawn((Transform::IDENTITY, room, white));
    world.spawn((
        Transform::from_translation(Vec3::new(0.2, -0.6, 0.0)),
        ball,
        red,
    ));
    world.spawn((
        Transform::from_translation(Vec3::new(0.0, 0.99, 0.0))
            .with_rotation(Quat::from_rotation_x(std::f32::consts::PI)),
        lamp,
        e,
    ));
    let scene = scene_of(&mut world, &store);
    let v = view(
        Vec3::new(0.0, 0.0, 0.95),
        Vec3::new(0.0, -0.2, 0.0),
        12,
        80.0,
    );
    let base = TraceSettings {
        max_depth: 8,
        seed: 11,
        ..Default::default()
    };
    let (reference, _) = render_path(
        &scene,
        &v,
        &TraceSettings {
            spp: 16_384,
            seed: 12345,
            ..base
        },
        |_, _| {},
    );
    // (log spp, log RMSE) at 4 to 256 spp with `sampler`, the squared error averaged over 4
    // seeds for a stable estimate; and the fitted slope.
    let fit = |sampler: Sampling| {
        let mut points = Vec::new();
        for spp in [4u32, 16, 64, 256] {
            let mut mse = 0.0f64;
            for s in 0..4 {
                let (img, _) = render_path(
                    &scene,
                    &v,
                    &TraceSettings {
                        spp,
                        seed: 1000 + s,
                        sampler,
                        ..base
                    },
                    |_, _| {},
                );
                mse += img
                    .iter()
                    .zip(&reference)
                    .map(|(a, b)| ((*a - *b).length_squared() / 3.0) as f64)
                    .sum::<f64>()
                    / img.len() as f64;
            }
            let rmse = (mse / 4.0).sqrt();
            println!("{}: spp {spp:>4}: RMSE {rmse:.5}", sampler.name());
            points.push(((spp as f64).ln(), rmse.ln()));
        }
        let n = points.len() as f64;
        let (sx, sy) = points
            .iter()
            .fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
        let (mx, my) = (sx / n, sy / n);
        let slope = points.iter().map(|(x, y)| (x - mx) * (y - my)).sum::<f64>()
            / points.iter().map(|(x, _)| (x - mx).powi(2)).sum::<f64>();
        (points, slope)
    };
    let (random, slope) = fit(Sampling::Independent);
    println!(
        "log-log slope of RMSE against spp, independent numbers: {slope:.3} (expected −0.5 ± 0.1)"
    );
    assert!(
        (slope + 0.5).abs() <= 0.1,
        "slope {slope} outside −0.5 ± 0.1"
    );
    // Sobol points: at least the Monte Carlo rate, and less error at 256 spp.
    let (sobol, sobol_slope) = fit(Sampling::Sobol);
    println!(
        "log-log slope of RMSE against spp, Sobol points: {sobol_slope:.3} (expected −0.5 to −1)"
    );
    assert!(
        (-1.1..=-0.4).contains(&sobol_slope),
        "Sobol slope {sobol_slope} outside −1.1 to −0.4"
    );
    assert!(
        sobol[3].1 < random[3].1,
        "Sobol RMSE at 256 spp {} ≥ random {}",
        sobol[3].1.exp(),
        random[3].1.exp()
    );
}

/// Issue 13's Whitted-lobe bug: a ray-traced entity's material is evaluated with its own lobe.
/// A glTF material's roughness becomes a Blinn-Phong exponent; when transmission made such an
/// entity ray-traced, Whitted applied that exponent to the Phong lobe. Here an exact sphere of a
/// Blinn-Phong material under one directional light, Whitted-traced (direct light only), must
/// equal `shade()` with the Blinn-Phong lobe at every exact hit.
#[test]
fn whitted_evaluates_the_materials_own_lobe() {
    use radiant_scene::Lobe;
    use radiant_shading::{Surface, shade};
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let material = Material::blinn_phong(Vec3::new(0.3, 0.2, 0.1), Vec3::splat(0.6), 60.0);
    let m = store.materials.insert(material);
    world.spawn((
        Transform::IDENTITY,
        AnalyticSphere { radius: 1.0 },
        m,
        Shading::RayTraced,
    ));
    world.spawn((DirectionalLight::new(
        Vec3::splat(2.0),
        Vec3::new(-0.3, -0.6, -1.0),
    ),));
    let scene = scene_of(&mut world, &store);
    let size = 64;
    let eye = Vec3::new(0.0, 0.5, 4.0);
    let v = view(eye, Vec3::ZERO, size, 40.0);
    let settings = TraceSettings {
        max_depth: 1,
        ..Default::default()
    };
    let (whitted, _) = render_whitted(&scene, &v, &settings, Region::full(size, size), false);
    let (mut worst, mut worst_phong, mut hits) = (0.0f32, 0.0f32, 0);
    for y in 0..size {
        for x in 0..size {
            // The exact hit on the unit sphere around the origin, in f64.
            let ray = v.ray(x as f32 + 0.5, y as f32 + 0.5);
            let (o, d) = (ray.o.as_dvec3(), ray.d.as_dvec3().normalize());
            let b = o.dot(d);
            let disc = b * b - (o.length_squared() - 1.0);
            if disc <= 0.0 {
                continue;
            }
            let p = (o + d * (-b - disc.sqrt())).as_vec3();
            let surface = Surface {
                position: p,
                normal: p.normalize(),
            };
            let expected = shade(
                &surface,
                eye,
                &material.with_lobe(Lobe::BlinnPhong),
                &scene.lights,
            );
            let phong = shade(
                &surface,
                eye,
                &material.with_lobe(Lobe::Phong),
                &scene.lights,
            );
            let got = whitted[(y * size + x) as usize].unwrap();
            let scale = expected.max_element().max(1e-3);
            worst = worst.max((got - expected).abs().max_element() / scale);
            worst_phong = worst_phong.max((phong - expected).abs().max_element() / scale);
            hits += 1;
        }
    }
    println!(
        "Whitted of a Blinn-Phong sphere: {hits} hits, worst relative error {worst:.2e} against the \
         Blinn-Phong lobe (the Phong lobe would be {worst_phong:.2} off)"
    );
    assert!(hits > 500, "{hits} hits");
    assert!(
        worst_phong > 0.1,
        "the two lobes must differ here: {worst_phong}"
    );
    assert!(worst <= 1e-4, "worst relative error {worst} > 1e-4");
}

/// A hit on a mesh with tangents carries the world tangent, transformed as a direction, with
/// its handedness flipped by a mirroring transform; the BSDF's frame follows it.
#[test]
fn hits_carry_the_mesh_tangent_into_the_shading_frame() {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let mut plane = Mesh::plane(2.0, 2.0, 1);
    plane.tangents = Some(vec![
        glam::Vec4::new(1.0, 0.0, 0.0, 1.0);
        plane.positions.len()
    ]);
    let turned = store.meshes.insert(plane.clone());
    let m = store.materials.insert(Material::default());
    // A quarter turn about y: the tangent +x goes to −z.
    world.spawn((
        Transform::from_rotation(Quat::from_rotation_y(std::f32::consts::FRAC_PI_2)),
        turned,
        m,
        Shading::RayTraced,
    ));
    // Mirrored in x, far to the side.
    world.spawn((
        Transform::from_translation(Vec3::new(10.0, 0.0, 0.0))
            .with_scale(Vec3::new(-1.0, 1.0, 1.0)),
        turned,
        m,
        Shading::RayTraced,
    ));
    let scene = scene_of(&mut world, &store);
    let down = |x: f32| Ray::new(Vec3::new(x, 1.0, 0.1), Vec3::NEG_Y);
    let it = |x: f32| {
        let r = down(x);
        let hit = scene.intersect(&r).expect("the plane is below");
        scene.interaction(&r, &hit)
    };
    let a = it(0.1).tangent.expect("the mesh has tangents");
    assert!((a.truncate() - Vec3::NEG_Z).length() < 1e-5, "{a}");
    assert_eq!(a.w, 1.0);
    let b = it(10.1).tangent.expect("the mesh has tangents");
    assert!((b.truncate() - Vec3::NEG_X).length() < 1e-5, "{b}");
    assert_eq!(b.w, -1.0, "a mirroring transform flips the handedness");
    let hit = it(0.1);
    let frame = hit.frame(hit.ns);
    assert!((frame.t - Vec3::NEG_Z).length() < 1e-5, "{frame:?}");
    // Without tangents, the frame is the normal's own.
    plane.tangents = None;
    let bare = store.meshes.insert(plane);
    let mut world = hecs::World::new();
    world.spawn((Transform::IDENTITY, bare, m, Shading::RayTraced));
    let scene = scene_of(&mut world, &store);
    let r = down(0.1);
    let hit = scene.intersect(&r).unwrap();
    assert_eq!(scene.interaction(&r, &hit).tangent, None);
}

/// Spheres of the glTF 2.0 metallic-roughness BRDF under a point light, path traced, against
/// the specification's appendix-B formula in f64 at the exact sphere
/// (`radiant_testdata::reference::gltf_brdf`, no code shared with radiant-shading). The
/// sphere is convex and the world black, so every path's radiance is direct light; the
/// reference is averaged over the pixel on an 8×8 grid, as the tracer jitters within it.
/// What is left is that jitter's noise: at 1024 spp the errors are a quarter of those at 64.
#[test]
fn path_traced_gltf_spheres_match_appendix_b() {
    use radiant_testdata::reference::gltf_brdf;
    let light = Vec3::new(-2.0, 2.0, 3.0);
    let intensity = 20.0f32;
    let size = 48;
    // The shipped measured table, a tabulation of gold of roughness 0.5: its error is the
    // table's interpolation (0.4 % in the raster pass) plus the jitter's noise.
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/brdfs/gltf-gold-roughness-0.5.binary"
    );
    let table = MeasuredBrdf::from_merl(&std::fs::read(path).expect(path)).expect(path);
    for (name, base, metallic, roughness, measured) in [
        ("gold", Vec3::new(1.0, 0.766, 0.336), 1.0f32, 0.3f32, None),
        ("blue plastic", Vec3::new(0.05, 0.15, 0.8), 0.0, 0.5, None),
        ("half metal", Vec3::splat(0.6), 0.5, 0.8, None),
        (
            "measured gold",
            Vec3::new(1.0, 0.71, 0.29),
            1.0,
            0.5,
            Some(&table),
        ),
    ] {
        let mut world = hecs::World::new();
        let mut store = AssetStore::new();
        let material = match measured {
            Some(t) => Material::measured(store.measured.insert(t.clone())),
            None => Material::metallic_roughness(base, metallic, roughness),
        };
        let m = store.materials.insert(material);
        world.spawn((
            Transform::IDENTITY,
            AnalyticSphere { radius: 1.0 },
            m,
            Shading::RayTraced,
        ));
        world.spawn((
            PointLight::new(intensity),
            Transform::from_translation(light),
        ));
        let scene = scene_of(&mut world, &store);
        let v = view(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, size, 32.0);
        let settings = TraceSettings {
            spp: 256,
            max_depth: 4,
            seed: 5,
            ..Default::default()
        };
        let (img, _) = render_path(&scene, &v, &settings, |_, _| {});
        let reference_at = |px: f32, py: f32| -> Option<glam::DVec3> {
            let r = v.ray(px, py);
            let t = radiant_trace::intersect_sphere(r.o, r.d, 1.0, f32::INFINITY)?;
            let p = (r.o + r.d * t).as_dvec3();
            let n = p.normalize();
            let wo = -r.d.as_dvec3().normalize();
            if n.dot(wo) < 0.2 {
                return None;
            }
            let to = light.as_dvec3() - p;
            let l = to.normalize();
            let f = glam::DVec3::from(gltf_brdf(
                base.as_dvec3().to_array(),
                metallic as f64,
                roughness as f64,
                n.to_array(),
                l.to_array(),
                wo.to_array(),
            ));
            Some(f * (intensity as f64 / to.length_squared()) * n.dot(l).max(0.0))
        };
        let mut pairs = Vec::new();
        for y in 0..size {
            'pixel: for x in 0..size {
                let mut sum = glam::DVec3::ZERO;
                for k in 0..64 {
                    let (dx, dy) = ((k % 8) as f32 + 0.5, (k / 8) as f32 + 0.5);
                    match reference_at(x as f32 + dx / 8.0, y as f32 + dy / 8.0) {
                        Some(w) => sum += w,
                        None => continue 'pixel,
                    }
                }
                let got = img[(y * size + x) as usize].as_dvec3();
                pairs.push((sum / 64.0, got));
            }
        }
        let peak = pairs
            .iter()
            .map(|(w, _)| w.max_element())
            .fold(0.0, f64::max);
        let errors: Vec<f64> = pairs
            .iter()
            .map(|(w, g)| ((*g - *w).abs() / w.max(glam::DVec3::splat(0.02 * peak))).max_element())
            .collect();
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        println!(
            "path-traced {name} (metallic {metallic}, roughness {roughness}), {} pixels, 256 spp: mean relative error {mean:.5}",
            errors.len()
        );
        assert!(errors.len() > 600, "{name}: too few interior pixels");
        assert!(mean < 0.01, "{name}: mean relative error {mean} ≥ 0.01");
    }
}

/// A unit quad in the z = 0 plane facing +z, uv (0, 0) at its top-left corner (−0.5, 0.5).
fn facing_quad() -> Mesh {
    let mut quad = Mesh::plane(1.0, 1.0, 1);
    for p in &mut quad.positions {
        *p = Vec3::new(p.x, -p.z, 0.0);
    }
    for n in &mut quad.normals {
        *n = Vec3::Z;
    }
    quad.uvs = quad
        .positions
        .iter()
        .map(|p| glam::Vec2::new(p.x + 0.5, 0.5 - p.y))
        .collect();
    quad
}

/// An orthographic view, 1 high, looking down −z at [`facing_quad`] from z = 2.
fn facing_quad_view(size: u32) -> View {
    View {
        camera: Camera::orthographic(1.0, 0.1, 10.0),
        transform: GlobalTransform(
            Transform::looking_at(Vec3::new(0.0, 0.0, 2.0), Vec3::ZERO, Vec3::Y).to_affine(),
        ),
        width: size,
        height: size,
    }
}

/// The base-colour texture in both tracers: a quad facing the camera, lit straight on, shows
/// `kd · texture(uv) · E/π`, with the texture read bilinearly at the hit's interpolated uv.
#[test]
fn the_tracers_map_the_base_colour_texture() {
    use radiant_scene::{ColorSpace, Sampler, Texture, TextureSlot, UvTransform, Wrap};
    let texture = Texture {
        width: 2,
        height: 2,
        texels: vec![
            [0.9, 0.1, 0.1, 1.0],
            [0.1, 0.9, 0.1, 1.0],
            [0.1, 0.1, 0.9, 1.0],
            [0.9, 0.9, 0.1, 1.0],
        ],
        color_space: ColorSpace::Linear,
        sampler: Sampler {
            wrap_u: Wrap::ClampToEdge,
            wrap_v: Wrap::ClampToEdge,
            ..Sampler::default()
        },
    };
    // The second UV set mirrors the first in u: a map on set 1 reads the texture mirrored.
    let mut quad = facing_quad();
    quad.uvs1 = quad
        .uvs
        .iter()
        .map(|uv| glam::Vec2::new(1.0 - uv.x, uv.y))
        .collect();
    for (shading, uv_set) in [
        (Shading::RayTraced, 0),
        (Shading::Phong, 0),
        (Shading::RayTraced, 1),
    ] {
        let mut world = hecs::World::new();
        let mut store = AssetStore::new();
        let mesh = store.meshes.insert(quad.clone());
        let tex = store.textures.insert(texture.clone());
        let kd = Vec3::new(0.8, 0.9, 1.0);
        let mut material = Material::diffuse(kd);
        material.maps.base_color = Some(TextureSlot {
            texture: tex,
            uv_set,
            transform: UvTransform::default(),
        });
        let m = store.materials.insert(material);
        world.spawn((Transform::IDENTITY, mesh, m, shading));
        world.spawn((DirectionalLight::new(Vec3::splat(3.0), Vec3::NEG_Z),));
        let scene = scene_of(&mut world, &store);
        let size = 32;
        let v = facing_quad_view(size);
        let settings = TraceSettings {
            spp: 64,
            max_depth: 2,
            seed: 9,
            ..Default::default()
        };
        let (whitted, _) = render_whitted(&scene, &v, &settings, Region::full(size, size), false);
        let (path, _) = render_path(&scene, &v, &settings, |_, _| {});
        let (mut worst_w, mut mean_p, mut n) = (0.0f32, 0.0f32, 0);
        for y in 2..size - 2 {
            for x in 2..size - 2 {
                let r = v.ray(x as f32 + 0.5, y as f32 + 0.5);
                let p = r.o + r.d * (-r.o.z / r.d.z);
                let u = if uv_set == 0 { p.x + 0.5 } else { 0.5 - p.x };
                let t = texture.sample([u, 0.5 - p.y]);
                let want = kd * Vec3::new(t[0], t[1], t[2]) * (3.0 / std::f32::consts::PI);
                let i = (y * size + x) as usize;
                let w = whitted[i].expect("the quad covers the pixel");
                worst_w = worst_w.max(((w - want).abs() / want).max_element());
                mean_p += ((path[i] - want).abs() / want).max_element();
                n += 1;
            }
        }
        mean_p /= n as f32;
        println!(
            "{shading:?} textured quad, UV set {uv_set}: Whitted worst relative error {worst_w:.5}, path tracer mean {mean_p:.5}"
        );
        assert!(worst_w < 1e-3, "{shading:?}: Whitted is off by {worst_w}");
        // The path tracer jitters within the pixel, across the bilinear gradient.
        assert!(
            mean_p < 0.02,
            "{shading:?}: the path tracer is off by {mean_p} on average"
        );
    }
}

/// The metallic-roughness map in Whitted: each hit's BRDF is the glTF BRDF with the texel at
/// its uv applied (blue metalness, green roughness), as `radiant_shading::shade` gives it.
#[test]
fn whitted_applies_the_metallic_roughness_map() {
    use radiant_scene::{ColorSpace, Filter, Sampler, Texture, TextureSlot, UvTransform, Wrap};
    use radiant_shading::{Surface, shade};
    let map = Texture {
        width: 2,
        height: 1,
        texels: vec![[0.0, 0.3, 1.0, 1.0], [0.0, 0.8, 0.0, 1.0]],
        color_space: ColorSpace::Linear,
        sampler: Sampler {
            wrap_u: Wrap::ClampToEdge,
            wrap_v: Wrap::ClampToEdge,
            mag: Filter::Nearest,
            min: Filter::Nearest,
            mipmaps: false,
        },
    };
    let quad = facing_quad();
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let mesh = store.meshes.insert(quad);
    let tex = store.textures.insert(map.clone());
    let mut material = Material::metallic_roughness(Vec3::new(0.95, 0.7, 0.3), 1.0, 1.0);
    material.maps.metallic_roughness = Some(TextureSlot {
        texture: tex,
        uv_set: 0,
        transform: UvTransform::default(),
    });
    let m = store.materials.insert(material);
    world.spawn((Transform::IDENTITY, mesh, m, Shading::RayTraced));
    let light = Vec3::new(0.1, 0.2, 1.0);
    world.spawn((PointLight::new(2.0), Transform::from_translation(light)));
    let scene = scene_of(&mut world, &store);
    let size = 32;
    let eye = Vec3::new(0.0, 0.0, 2.0);
    let v = view(eye, Vec3::ZERO, size, 40.0);
    let settings = TraceSettings::default();
    let (img, _) = render_whitted(&scene, &v, &settings, Region::full(size, size), false);
    let lights = radiant_scene::collect_lights(&world);
    let mut worst = 0.0f32;
    for y in 0..size {
        for x in 0..size {
            let r = v.ray(x as f32 + 0.5, y as f32 + 0.5);
            let p = r.o + r.d * (-r.o.z / r.d.z);
            if p.x.abs() > 0.45 || p.y.abs() > 0.45 || p.x.abs() < 0.02 {
                continue;
            }
            let m = material.with_metallic_roughness_texel(map.sample([p.x + 0.5, 0.5 - p.y]));
            let want = shade(
                &Surface {
                    position: p,
                    normal: Vec3::Z,
                },
                eye,
                &m,
                &lights,
            );
            let got = img[(y * size + x) as usize].expect("the quad");
            worst = worst.max(((got - want).abs() / want.max(Vec3::splat(1e-3))).max_element());
        }
    }
    println!("Whitted with a metallic-roughness map vs shade(): worst relative error {worst:.2e}");
    assert!(worst < 1e-3, "{worst}");
}

/// A textured emitter sends, to light sampling, the radiance a ray that hits the same point
/// sees: the emission times the emissive map there. MIS between the two relies on it.
#[test]
fn light_sampling_sees_the_emissive_map_a_ray_sees() {
    use radiant_scene::{ColorSpace, Sampler, Texture, TextureSlot, UvTransform};
    let mut quad = Mesh::plane(1.0, 1.0, 1);
    quad.uvs = quad
        .positions
        .iter()
        .map(|p| glam::Vec2::new(p.x + 0.5, p.z + 0.5))
        .collect();
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let mesh = store.meshes.insert(quad);
    let tex = store.textures.insert(Texture {
        width: 2,
        height: 2,
        texels: vec![
            [1.0, 0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0, 1.0],
            [0.0, 0.0, 1.0, 1.0],
            [1.0, 1.0, 1.0, 1.0],
        ],
        color_space: ColorSpace::Linear,
        sampler: Sampler::default(),
    });
    let mut material = Material::emissive(Vec3::splat(3.0));
    material.maps.emissive = Some(TextureSlot {
        texture: tex,
        uv_set: 0,
        transform: UvTransform::default(),
    });
    let m = store.materials.insert(material);
    world.spawn((Transform::IDENTITY, mesh, m, Shading::RayTraced));
    let scene = scene_of(&mut world, &store);
    assert_eq!(scene.emitters.len(), 2);
    for (k, b) in [[0.2f32, 0.3, 0.5], [0.7, 0.2, 0.1], [0.1, 0.1, 0.8]]
        .iter()
        .enumerate()
    {
        let em = &scene.emitters[k % 2];
        let q = em.p[0] * b[0] + em.p[1] * b[1] + em.p[2] * b[2];
        let ray = Ray::new(q + Vec3::Y, Vec3::NEG_Y);
        let hit = scene.intersect(&ray).expect("the quad");
        let it = scene.interaction(&ray, &hit);
        let seen = scene.instance(hit.instance).material_at(&it).emission;
        let sampled = scene.emitter_radiance(em, *b);
        println!("point {q}: a ray sees {seen}, light sampling {sampled}");
        assert!(
            (seen - sampled).abs().max_element() < 1e-4,
            "{seen} vs {sampled}"
        );
        assert!(seen != Vec3::splat(3.0), "the texture changes the emission");
    }
}

/// `COLOR_0` in both tracers: the colours are an affine function of the position, so the
/// quad lit straight on shows `kd · colour(p) · E/π` at every hit.
#[test]
fn the_tracers_multiply_the_base_colour_by_the_vertex_colour() {
    let colour = |p: Vec3| Vec3::new(0.2 + 0.6 * (p.x + 0.5), 0.3 + 0.5 * (0.5 - p.y), 0.9);
    let mut quad = facing_quad();
    quad.colors = quad
        .positions
        .iter()
        .map(|&p| colour(p).extend(1.0))
        .collect();
    let kd = Vec3::new(0.9, 0.8, 0.7);
    for shading in [Shading::RayTraced, Shading::Phong, Shading::Gouraud] {
        let mut world = hecs::World::new();
        let mut store = AssetStore::new();
        let mesh = store.meshes.insert(quad.clone());
        let m = store.materials.insert(Material::diffuse(kd));
        world.spawn((Transform::IDENTITY, mesh, m, shading));
        world.spawn((DirectionalLight::new(Vec3::splat(3.0), Vec3::NEG_Z),));
        let scene = scene_of(&mut world, &store);
        let size = 24;
        let v = facing_quad_view(size);
        let settings = TraceSettings {
            spp: 4,
            max_depth: 2,
            seed: 5,
            ..Default::default()
        };
        let (whitted, _) = render_whitted(&scene, &v, &settings, Region::full(size, size), false);
        let mut worst = 0.0f32;
        for y in 1..size - 1 {
            for x in 1..size - 1 {
                let r = v.ray(x as f32 + 0.5, y as f32 + 0.5);
                let p = r.o + r.d * (-r.o.z / r.d.z);
                let want = kd * colour(p) * (3.0 / std::f32::consts::PI);
                let got = whitted[(y * size + x) as usize].expect("the quad covers the pixel");
                worst = worst.max(((got - want).abs() / want).max_element());
            }
        }
        println!("{shading:?}: vertex colours in Whitted, worst relative error {worst:.2e}");
        assert!(worst < 1e-3, "{shading:?}: {worst}");
    }
}

/// `AlphaMode::Mask` in the tracers: a quad cut out on its left half (texture alpha 0.2,
/// cutoff 0.5) in front of a larger opaque quad, lit straight on. Through the cut-out half,
/// primary rays see the back quad and shadow rays let the light reach it (`E·kd/π`); the
/// right half shows the front quad. Both Whitted and the path tracer.
#[test]
fn the_tracers_pass_through_cut_outs() {
    use radiant_scene::{
        AlphaMode, ColorSpace, Filter, Sampler, Texture, TextureSlot, UvTransform, Wrap,
    };
    let texture = Texture {
        width: 2,
        height: 1,
        texels: vec![[1.0, 1.0, 1.0, 0.2], [1.0, 1.0, 1.0, 1.0]],
        color_space: ColorSpace::Linear,
        sampler: Sampler {
            wrap_u: Wrap::ClampToEdge,
            wrap_v: Wrap::ClampToEdge,
            mag: Filter::Nearest,
            min: Filter::Nearest,
            mipmaps: false,
        },
    };
    let (front_kd, back_kd) = (Vec3::new(0.8, 0.2, 0.2), Vec3::new(0.2, 0.3, 0.9));
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let front = store.meshes.insert(facing_quad());
    let back = store.meshes.insert(facing_quad());
    let tex = store.textures.insert(texture);
    let mut cut = Material::diffuse(front_kd);
    cut.alpha_mode = AlphaMode::Mask { cutoff: 0.5 };
    cut.maps.base_color = Some(TextureSlot {
        texture: tex,
        uv_set: 0,
        transform: UvTransform::default(),
    });
    let cut = store.materials.insert(cut);
    let opaque = store.materials.insert(Material::diffuse(back_kd));
    world.spawn((Transform::IDENTITY, front, cut, Shading::RayTraced));
    world.spawn((
        Transform::from_translation(Vec3::new(0.0, 0.0, -0.5)).with_scale(Vec3::splat(3.0)),
        back,
        opaque,
        Shading::RayTraced,
    ));
    world.spawn((DirectionalLight::new(Vec3::splat(3.0), Vec3::NEG_Z),));
    let scene = scene_of(&mut world, &store);
    let size = 24;
    let v = facing_quad_view(size);
    let settings = TraceSettings {
        spp: 4,
        max_depth: 1,
        seed: 11,
        ..Default::default()
    };
    let (whitted, _) = render_whitted(&scene, &v, &settings, Region::full(size, size), false);
    let (path, _) = render_path(&scene, &v, &settings, |_, _| {});
    let e = 3.0 / std::f32::consts::PI;
    let (mut worst_w, mut worst_p) = (0.0f32, 0.0f32);
    for y in 2..size - 2 {
        for x in 2..size - 2 {
            let r = v.ray(x as f32 + 0.5, y as f32 + 0.5);
            let p = r.o + r.d * (-r.o.z / r.d.z);
            if p.x.abs() < 0.05 {
                continue;
            }
            let want = if p.x < 0.0 { back_kd * e } else { front_kd * e };
            let i = (y * size + x) as usize;
            let w = whitted[i].expect("a quad covers the pixel");
            worst_w = worst_w.max(((w - want).abs() / want).max_element());
            worst_p = worst_p.max(((path[i] - want).abs() / want).max_element());
        }
    }
    println!("cut-out quad: Whitted worst relative error {worst_w:.2e}, path {worst_p:.2e}");
    assert!(worst_w < 1e-3, "Whitted: {worst_w}");
    assert!(worst_p < 1e-3, "path tracer: {worst_p}");
}

/// `AlphaMode::Blend` in the tracers: a quad of coverage 0.4 over the left half of a larger
/// opaque quad, lit straight on. On the left, Whitted shows `0.4·front + 0.6·back`, the back
/// quad lit through the blended one (its shadow ray's transmittance 0.6); on the right, the
/// back quad alone. The path tracer passes the blended quad with probability 0.6, so its
/// left half matches on average.
#[test]
fn the_tracers_blend_partly_covering_surfaces() {
    use radiant_scene::AlphaMode;
    let (front_kd, back_kd) = (Vec3::new(0.8, 0.2, 0.2), Vec3::new(0.2, 0.3, 0.9));
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let quad = store.meshes.insert(facing_quad());
    let mut glass = Material::diffuse(front_kd);
    glass.alpha = 0.4;
    glass.alpha_mode = AlphaMode::Blend;
    let glass = store.materials.insert(glass);
    let opaque = store.materials.insert(Material::diffuse(back_kd));
    world.spawn((
        Transform::from_translation(Vec3::new(-0.25, 0.0, 0.0))
            .with_scale(Vec3::new(0.5, 1.5, 1.0)),
        quad,
        glass,
        Shading::RayTraced,
    ));
    world.spawn((
        Transform::from_translation(Vec3::new(0.0, 0.0, -0.5)).with_scale(Vec3::splat(3.0)),
        quad,
        opaque,
        Shading::RayTraced,
    ));
    world.spawn((DirectionalLight::new(Vec3::splat(3.0), Vec3::NEG_Z),));
    let scene = scene_of(&mut world, &store);
    assert!(scene.has_blended);
    let size = 24;
    let v = facing_quad_view(size);
    let settings = TraceSettings {
        spp: 256,
        max_depth: 1,
        seed: 11,
        ..Default::default()
    };
    let whitted_settings = TraceSettings { spp: 1, ..settings };
    let (whitted, _) = render_whitted(
        &scene,
        &v,
        &whitted_settings,
        Region::full(size, size),
        false,
    );
    let (path, _) = render_path(&scene, &v, &settings, |_, _| {});
    let e = 3.0 / std::f32::consts::PI;
    let want_left = front_kd * e * 0.4 + back_kd * e * 0.6 * 0.6;
    let want_right = back_kd * e;
    let (mut worst_w, mut worst_right) = (0.0f32, 0.0f32);
    let (mut path_left, mut n_left) = (Vec3::ZERO, 0);
    for y in 2..size - 2 {
        for x in 2..size - 2 {
            let r = v.ray(x as f32 + 0.5, y as f32 + 0.5);
            let p = r.o + r.d * (-r.o.z / r.d.z);
            if p.x.abs() < 0.05 || p.x < -0.45 {
                continue;
            }
            let want = if p.x < 0.0 { want_left } else { want_right };
            let i = (y * size + x) as usize;
            let w = whitted[i].expect("a quad covers the pixel");
            worst_w = worst_w.max(((w - want).abs() / want).max_element());
            if p.x < 0.0 {
                path_left += path[i];
                n_left += 1;
            } else {
                worst_right = worst_right.max(((path[i] - want).abs() / want).max_element());
            }
        }
    }
    let path_left = path_left / n_left as f32;
    let mean_err = ((path_left - want_left).abs() / want_left).max_element();
    println!(
        "blended quad: Whitted worst relative error {worst_w:.2e}; path tracer, left half mean {mean_err:.2e} over {n_left} pixels, right half worst {worst_right:.2e}"
    );
    assert!(n_left > 50);
    assert!(worst_w < 1e-3, "Whitted: {worst_w}");
    assert!(worst_right < 1e-3, "path tracer, right half: {worst_right}");
    assert!(
        mean_err < 0.01,
        "path tracer, left half: {path_left} vs {want_left}"
    );
}

/// A two-texel normal map for [`facing_quad`]: the left half leans its normal towards +x
/// (by about 35° at scale 1), the right half is flat. Texels are multiples of 1/255, which an
/// 8-bit texture holds exactly.
fn leaning_normal_map() -> radiant_scene::Texture {
    use radiant_scene::{ColorSpace, Filter, Sampler, Texture, Wrap};
    Texture {
        width: 2,
        height: 1,
        texels: vec![
            [204.0 / 255.0, 128.0 / 255.0, 230.0 / 255.0, 1.0],
            [128.0 / 255.0, 128.0 / 255.0, 1.0, 1.0],
        ],
        color_space: ColorSpace::Linear,
        sampler: Sampler {
            wrap_u: Wrap::ClampToEdge,
            wrap_v: Wrap::ClampToEdge,
            mag: Filter::Nearest,
            min: Filter::Nearest,
            mipmaps: false,
        },
    }
}

/// Normal and occlusion maps in the tracers. Whitted (ray-traced and Phong entities) shows
/// `shade()` at the mapped normal, with the ambient term scaled by
/// `1 + strength·(occlusion − 1)`; the path tracer, without ambient light, shows the direct
/// light at the mapped normal (it finds ambient occlusion itself, so the map is not applied
/// there).
#[test]
fn the_tracers_apply_normal_and_occlusion_maps() {
    use radiant_scene::{ColorSpace, Sampler, Texture, TextureSlot, UvTransform, collect_lights};
    use radiant_shading::{Surface, normal_mapped, shade};
    let normals = leaning_normal_map();
    let occlusion = Texture {
        width: 1,
        height: 1,
        texels: vec![[0.25, 0.0, 0.0, 1.0]],
        color_space: ColorSpace::Linear,
        sampler: Sampler::default(),
    };
    let mut quad = facing_quad();
    quad.tangents = Some(vec![
        glam::Vec4::new(1.0, 0.0, 0.0, 1.0);
        quad.positions.len()
    ]);
    let tangent = glam::Vec4::new(1.0, 0.0, 0.0, 1.0);
    let light_dir = Vec3::new(-0.6, 0.0, -1.0).normalize();
    for (shading, ambient) in [
        (Shading::RayTraced, 0.0),
        (Shading::RayTraced, 0.5),
        (Shading::Phong, 0.5),
    ] {
        let mut world = hecs::World::new();
        let mut store = AssetStore::new();
        let mesh = store.meshes.insert(quad.clone());
        let slot = |texture| {
            Some(TextureSlot {
                texture,
                uv_set: 0,
                transform: UvTransform::default(),
            })
        };
        let mut material = Material::diffuse(Vec3::new(0.8, 0.7, 0.6));
        material.ka = Vec3::splat(0.4);
        material.maps.normal = slot(store.textures.insert(normals.clone()));
        material.maps.occlusion = slot(store.textures.insert(occlusion.clone()));
        material.maps.normal_scale = 0.8;
        material.maps.occlusion_strength = 0.6;
        let m = store.materials.insert(material);
        world.spawn((Transform::IDENTITY, mesh, m, shading));
        world.spawn((DirectionalLight::new(Vec3::splat(3.0), light_dir),));
        world.spawn((AmbientLight {
            radiance: Vec3::splat(ambient),
        },));
        let scene = scene_of(&mut world, &store);
        let lights = collect_lights(&world);
        let size = 32;
        let v = facing_quad_view(size);
        let settings = TraceSettings {
            spp: 16,
            max_depth: 2,
            seed: 3,
            ..Default::default()
        };
        let (whitted, _) = render_whitted(&scene, &v, &settings, Region::full(size, size), false);
        let path = (ambient == 0.0).then(|| render_path(&scene, &v, &settings, |_, _| {}).0);
        let (mut worst_w, mut worst_p, mut halves) = (0.0f32, 0.0f32, [0.0f32; 2]);
        for y in 2..size - 2 {
            for x in 2..size - 2 {
                let r = v.ray(x as f32 + 0.5, y as f32 + 0.5);
                let p = r.o + r.d * (-r.o.z / r.d.z);
                if p.x.abs() < 0.05 {
                    continue;
                }
                let uv = [p.x + 0.5, 0.5 - p.y];
                let n = normal_mapped(Vec3::Z, tangent, normals.sample(uv), 0.8);
                let m = material.with_occlusion_texel(occlusion.sample(uv));
                let s = Surface {
                    position: p,
                    normal: n,
                };
                let want = shade(&s, p + Vec3::Z * 1e6, &m, &lights);
                let i = (y * size + x) as usize;
                let w = whitted[i].expect("the quad covers the pixel");
                worst_w = worst_w.max(((w - want).abs() / want).max_element());
                if let Some(path) = &path {
                    worst_p = worst_p.max(((path[i] - want).abs() / want).max_element());
                }
                halves[(p.x > 0.0) as usize] += w.x;
            }
        }
        println!(
            "{shading:?}, ambient {ambient}: normal and occlusion maps, Whitted worst relative error {worst_w:.2e}, path {worst_p:.2e}"
        );
        assert!(worst_w < 1e-3, "{shading:?}: Whitted is off by {worst_w}");
        assert!(
            worst_p < 1e-3,
            "{shading:?}: the path tracer is off by {worst_p}"
        );
        // The light comes from +x: the left half, whose normal leans that way, is brighter.
        assert!(halves[0] > 1.1 * halves[1], "{halves:?}");
    }
}

/// Ray cones in the tracers: a checker plane receding to the horizon, one ray a pixel through
/// its centre (and the path tracer's 16 jittered ones, each with a share of the cone). With the cone (what `render_whitted` casts) each hit reads the mip level its
/// footprint calls for; without it, level 0 bilinearly, which aliases where the checker's
/// squares are far smaller than a pixel. Both against the checker box-filtered over each pixel
/// with 16 × 16 rays.
#[test]
fn ray_cones_choose_mip_levels_that_filter_a_receding_checker() {
    use radiant_scene::{ColorSpace, Filter, Sampler, Texture, TextureSlot, UvTransform, Wrap};
    let checker = |u: f32, v: f32| {
        let (i, j) = ((u * 16.0).floor() as i64, (v * 16.0).floor() as i64);
        if (i + j).rem_euclid(2) == 0 { 1.0 } else { 0.0 }
    };
    let side = 256u32;
    let texture = Texture {
        width: side,
        height: side,
        texels: (0..side * side)
            .map(|i| {
                let u = ((i % side) as f32 + 0.5) / side as f32;
                let v = ((i / side) as f32 + 0.5) / side as f32;
                let c = checker(u, v);
                [c, c, c, 1.0]
            })
            .collect(),
        color_space: ColorSpace::Linear,
        sampler: Sampler {
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
            mag: Filter::Linear,
            min: Filter::Linear,
            mipmaps: true,
        },
    };
    let repeats = 50.0;
    let mut plane = Mesh::plane(200.0, 200.0, 1);
    plane.uvs = plane
        .positions
        .iter()
        .map(|p| glam::Vec2::new(p.x / 200.0 + 0.5, p.z / 200.0 + 0.5) * repeats)
        .collect();
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let mesh = store.meshes.insert(plane);
    let tex = store.textures.insert(texture);
    let mut material = Material::diffuse(Vec3::ONE);
    material.maps.base_color = Some(TextureSlot {
        texture: tex,
        uv_set: 0,
        transform: UvTransform::default(),
    });
    let m = store.materials.insert(material);
    world.spawn((Transform::IDENTITY, mesh, m, Shading::RayTraced));
    // Irradiance π from straight above: radiance = the checker's value.
    world.spawn((DirectionalLight::new(
        Vec3::splat(std::f32::consts::PI),
        Vec3::NEG_Y,
    ),));
    let scene = scene_of(&mut world, &store);
    let (w, h) = (160u32, 120u32);
    let v = View {
        camera: Camera::perspective(50f32.to_radians(), 0.05, 500.0),
        transform: GlobalTransform(
            Transform::looking_at(
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(0.0, 0.6, -10.0),
                Vec3::Y,
            )
            .to_affine(),
        ),
        width: w,
        height: h,
    };
    let settings = TraceSettings {
        spp: 1,
        max_depth: 1,
        ..Default::default()
    };
    let (coned, _) = render_whitted(&scene, &v, &settings, Region::full(w, h), false);
    // The path tracer at 16 jittered samples a pixel, each with a quarter of the pixel's cone.
    let path_settings = TraceSettings {
        spp: 16,
        ..settings
    };
    let (path, _) = render_path(&scene, &v, &path_settings, |_, _| {});
    let whitted = radiant_trace::Whitted {
        scene: &scene,
        settings: &settings,
    };
    let (mut e_cone, mut e_flat, mut e_path, mut n) = (0.0f64, 0.0f64, 0.0f64, 0usize);
    for y in 0..h {
        for x in 0..w {
            let mut sum = 0.0f64;
            let mut hits = 0;
            for k in 0..256 {
                let (dx, dy) = ((k % 16) as f32 + 0.5, (k / 16) as f32 + 0.5);
                let r = v.ray(x as f32 + dx / 16.0, y as f32 + dy / 16.0);
                if r.d.y >= -1e-6 {
                    continue;
                }
                let p = r.o + r.d * (-r.o.y / r.d.y);
                if p.x.abs() > 100.0 || p.z.abs() > 100.0 {
                    continue;
                }
                let (u, t) = ((p.x / 200.0 + 0.5) * repeats, (p.z / 200.0 + 0.5) * repeats);
                sum += checker(u - u.floor(), t - t.floor()) as f64;
                hits += 1;
            }
            if hits < 256 {
                continue;
            }
            let want = sum / 256.0;
            let i = (y * w + x) as usize;
            let cone = coned[i].expect("the plane covers the pixel").x as f64;
            let mut counts = radiant_trace::RayCounts::default();
            let flat = whitted
                .radiance(&v.ray(x as f32 + 0.5, y as f32 + 0.5), &mut counts)
                .x as f64;
            e_cone += (cone - want).powi(2);
            e_flat += (flat - want).powi(2);
            e_path += (path[i].x as f64 - want).powi(2);
            n += 1;
        }
    }
    let rmse = |e: f64| (e / n as f64).sqrt();
    let (rmse_cone, rmse_flat, rmse_path) = (rmse(e_cone), rmse(e_flat), rmse(e_path));
    println!(
        "receding checker, {n} pixels, against 256 rays a pixel: RMSE Whitted with ray cones (trilinear) {rmse_cone:.4}, level 0 bilinear {rmse_flat:.4}; path tracer at 16 spp {rmse_path:.4}"
    );
    // Measured: cones 0.0423 (0.119 with the isotropic lookup, one trilinear probe as wide as
    // the footprint's long axis), level 0 0.288, the path tracer 0.0335 (0.066 isotropic).
    assert!(
        rmse_path < 0.9 * rmse_cone,
        "16 path samples a pixel should beat one coned ray: {rmse_path} against {rmse_cone}"
    );
    assert!(n > 5000, "{n} pixels on the plane");
    assert!(
        rmse_cone < 0.25 * rmse_flat,
        "ray cones with anisotropic lookups help too little: {rmse_cone} against {rmse_flat}"
    );
}

/// Each of `spp` jittered path samples gets a `1/√spp` share of the pixel's cone: one sample
/// the whole pixel, sixteen a quarter of it, for perspective and orthographic cameras.
#[test]
fn path_samples_share_the_pixel_cone() {
    let mut v = view(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 64, 60.0);
    for _ in 0..2 {
        let whole = v.cone();
        assert_eq!(v.cone_per_sample(1), whole);
        assert_eq!(v.cone_per_sample(0), whole, "0 spp counts as 1");
        let quarter = v.cone_per_sample(16);
        assert!((quarter.width - whole.width / 4.0).abs() <= 1e-9);
        assert!((quarter.spread - whole.spread / 4.0).abs() <= 1e-9);
        assert!(whole.width + whole.spread > 0.0);
        v.camera = Camera::orthographic(4.0, 0.01, 100.0);
    }
}

/// A mirroring transform keeps a closed mesh's sides: hit from outside, a sphere mirrored
/// about each axis (and about all three, with a turn) is hit on its front, with the geometric
/// and the shading normal both outwards, as without the mirror. The tracers once negated the
/// geometric normal of mirrored instances, then bent the (outward) shading normal behind it,
/// shading a mirrored sphere inside out in `--backend cpu` and the path tracer alike; the GPU
/// passes were right, and the differential test over generated scenes found it.
#[test]
fn mirrored_spheres_are_hit_on_their_outside_with_outward_normals() {
    let scales = [
        Vec3::new(-1.0, 1.0, 1.0),
        Vec3::new(1.0, -1.0, 1.0),
        Vec3::new(1.0, 1.0, -0.5),
        Vec3::new(-2.0, -1.0, -1.0),
        Vec3::ONE,
    ];
    for (i, scale) in scales.into_iter().enumerate() {
        let mut world = hecs::World::new();
        let mut store = AssetStore::new();
        let sphere = store.meshes.insert(Mesh::uv_sphere(1.0, 48, 24));
        let m = store.materials.insert(Material::default());
        let center = Vec3::new(3.0, -1.0, 2.0);
        let rotation = Quat::from_rotation_z(0.3 * i as f32);
        world.spawn((
            Transform::from_translation(center)
                .with_rotation(rotation)
                .with_scale(scale),
            sphere,
            m,
            Shading::RayTraced,
        ));
        let scene = scene_of(&mut world, &store);
        for k in 0..50 {
            let a = k as f32 * 0.7;
            let d = Vec3::new(
                a.cos() * (0.5 * a).sin(),
                (0.5 * a).cos(),
                a.sin() * (0.5 * a).sin(),
            );
            let origin = center + 10.0 * d.normalize();
            let ray = Ray::new(
                origin,
                center - origin + 0.2 * Vec3::new(a.sin(), 0.0, a.cos()),
            );
            let Some(hit) = scene.intersect(&ray) else {
                continue;
            };
            let it = scene.interaction(&ray, &hit);
            let p = it.p.p;
            // Outward on the (possibly stretched) ellipsoid: the gradient of |R⁻¹(p − c) / s|².
            let local = rotation.inverse() * (p - center) / scale;
            let outward = (rotation * (local / scale)).normalize();
            assert!(it.front, "scale {scale}: hit from outside on the back");
            assert!(
                it.ng.dot(outward) > 0.9 && it.ns.dot(outward) > 0.99,
                "scale {scale}: ng {} and ns {} at {p}, outward {outward}",
                it.ng,
                it.ns
            );
        }
    }
}
