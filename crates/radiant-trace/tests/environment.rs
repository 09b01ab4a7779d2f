//! The environment image as a light: its mapping (Mitsuba's), its sampling distribution, and
//! the path tracer against known answers (a white furnace, a Lambert sphere against the
//! irradiance integrated here from the image, the same mean with and without sampling the
//! image and less noise with it); Whitted's mirrors show the image exactly.

use std::f32::consts::PI;
use std::sync::Arc;

use glam::{Vec2, Vec3};
use radiant_assets::AssetStore;
use radiant_scene::environment::{direction_to_uv, uv_to_direction};
use radiant_scene::{
    AmbientLight, Camera, Environment, GlobalTransform, Material, Shading, Texture, Transform,
    propagate_transforms,
};
use radiant_trace::environment::TracedEnvironment;
use radiant_trace::sampling::Rng;
use radiant_trace::{
    AnalyticSphere, Region, SceneCache, TraceScene, TraceSettings, View, render_path,
    render_whitted,
};

fn image(width: u32, height: u32, f: impl Fn(Vec2) -> Vec3) -> Texture {
    let texels = (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .map(|(x, y)| {
            let uv = Vec2::new(
                (x as f32 + 0.5) / width as f32,
                (y as f32 + 0.5) / height as f32,
            );
            f(uv).extend(1.0).to_array()
        })
        .collect();
    Texture {
        width,
        height,
        texels,
        color_space: radiant_scene::ColorSpace::Linear,
        sampler: Default::default(),
    }
}

/// A sky: a bright sun disc of angular radius `sun` towards `sun_dir`, a blue upper half
/// growing lighter to the horizon, and a brownish ground.
fn sun_sky(width: u32, height: u32, sun_dir: Vec3, sun: f32, power: f32) -> Texture {
    image(width, height, |uv| {
        let d = uv_to_direction(uv);
        if d.dot(sun_dir.normalize()) > sun.cos() {
            return Vec3::splat(power);
        }
        if d.y > 0.0 {
            Vec3::new(0.3, 0.5, 1.0) * (0.4 + 0.6 * (1.0 - d.y))
        } else {
            Vec3::new(0.25, 0.2, 0.15)
        }
    })
}

fn view(eye: Vec3, target: Vec3, size: u32, yfov_deg: f32) -> View {
    View {
        camera: Camera::perspective(yfov_deg.to_radians(), 0.01, 100.0),
        transform: GlobalTransform(Transform::looking_at(eye, target, Vec3::Y).to_affine()),
        width: size,
        height: size,
    }
}

/// A world of one traced sphere of `material` under environment image `map`.
fn sphere_under(map: Texture, material: Material, env: Environment) -> TraceScene {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let m = store.materials.insert(material);
    let map = store.textures.insert(map);
    world.spawn((
        Transform::IDENTITY,
        AnalyticSphere { radius: 1.0 },
        m,
        Shading::RayTraced,
    ));
    world.spawn((Environment { map, ..env },));
    propagate_transforms(&mut world);
    SceneCache::new().build(&world, &store, |_| true).0
}

fn unit(map: Texture) -> TracedEnvironment {
    TracedEnvironment::new(
        Environment {
            map: radiant_scene::Assets::<Texture>::new().reserve(),
            intensity: 1.0,
            rotation: 0.0,
        },
        Arc::new(map),
    )
}

/// Mitsuba 3's envmap mapping: u = atan2(x, −z)/2π, v = acos(y)/π, from the top-left.
#[test]
fn directions_map_as_mitsuba_maps_them() {
    let cases = [
        (Vec3::NEG_Z, Vec2::new(0.0, 0.5)),
        (Vec3::X, Vec2::new(0.25, 0.5)),
        (Vec3::Z, Vec2::new(0.5, 0.5)),
        (Vec3::NEG_X, Vec2::new(0.75, 0.5)),
        (Vec3::Y, Vec2::new(0.0, 0.0)),
        (Vec3::NEG_Y, Vec2::new(0.0, 1.0)),
    ];
    for (d, want) in cases {
        let got = direction_to_uv(d);
        // At the poles u is anything.
        let u_ok = d.y.abs() == 1.0 || (got.x - want.x).abs() < 1e-6;
        assert!(
            u_ok && (got.y - want.y).abs() < 1e-6,
            "{d}: {got} against {want}"
        );
    }
    let mut rng = Rng::new(3, 0);
    for _ in 0..1000 {
        let uv = Vec2::new(rng.f32(), 0.001 + 0.998 * rng.f32());
        let back = direction_to_uv(uv_to_direction(uv));
        assert!((back - uv).abs().max_element() < 1e-4, "{uv} → {back}");
    }
    // A turn of 90° takes the image's −Z (its left edge) to the world's −X.
    let e = Environment {
        map: radiant_scene::Assets::<Texture>::new().reserve(),
        intensity: 1.0,
        rotation: 90f32.to_radians(),
    };
    assert!((e.to_world(Vec3::NEG_Z) - Vec3::NEG_X).length() < 1e-6);
    assert!((e.to_map(Vec3::NEG_X) - Vec3::NEG_Z).length() < 1e-6);
}

/// The distribution's density integrates to one over the sphere, agrees with what sampling
/// reports, and its estimate of the image's integral is the integral.
#[test]
fn the_sampling_density_is_a_density_and_agrees_with_its_samples() {
    for (name, map) in [
        (
            "sun sky",
            sun_sky(64, 32, Vec3::new(0.3, 0.6, -0.5), 0.06, 500.0),
        ),
        (
            "two panels",
            image(32, 16, |uv| {
                if uv.x > 0.6 && uv.y < 0.5 {
                    Vec3::new(4.0, 1.0, 0.5)
                } else {
                    Vec3::splat(0.01)
                }
            }),
        ),
    ] {
        let env = unit(map);
        // ∫ pdf dω by a fine quadrature over (u, v).
        let (nu, nv) = (512, 256);
        let mut total = 0.0f64;
        let mut integral = 0.0f64;
        for j in 0..nv {
            for i in 0..nu {
                let uv = Vec2::new((i as f32 + 0.5) / nu as f32, (j as f32 + 0.5) / nv as f32);
                let d = uv_to_direction(uv);
                let dw = (2.0 * PI * PI * (uv.y * PI).sin() / (nu * nv) as f32) as f64;
                total += env.pdf(d) as f64 * dw;
                integral += radiant_shading::luminance(env.radiance(d)) as f64 * dw;
            }
        }
        assert!((total - 1.0).abs() < 0.01, "{name}: ∫ pdf = {total}");
        let mut rng = Rng::new(7, 1);
        let n = 200_000;
        let mut estimate = 0.0f64;
        for _ in 0..n {
            let (d, pdf) = env.sample([rng.f32(), rng.f32()]).expect("a lit image");
            let again = env.pdf(d);
            // (Near a pole the direction's v is recomputed through acos, a little off.)
            assert!(
                d.y.abs() > 0.9999 || (again - pdf).abs() <= 1e-3 * pdf.max(1e-3),
                "{name}: sampled with density {pdf}, evaluated {again} at {d}"
            );
            estimate += (radiant_shading::luminance(env.radiance(d)) / pdf) as f64;
        }
        let estimate = estimate / n as f64;
        assert!(
            (estimate - integral).abs() < 0.01 * integral,
            "{name}: the sampled estimate {estimate} against the integral {integral}"
        );
    }
}

/// A white sphere (albedo 1, and 0.8) in a uniform environment image of radiance 1 is the
/// environment's radiance everywhere (times its albedo), in the path tracer; Whitted answers
/// the image by its prefiltered maps and agrees exactly.
#[test]
fn a_white_furnace_of_an_image_is_white() {
    for kd in [1.0f32, 0.8] {
        let scene = sphere_under(
            image(16, 8, |_| Vec3::ONE),
            // No ambient reflectance: the image is answered with kd (the path tracer's
            // Lambert term), ka belongs to the uniform ambient light.
            Material {
                ka: Vec3::ZERO,
                ..Material::diffuse(Vec3::splat(kd))
            },
            Environment {
                map: radiant_scene::Assets::<Texture>::new().reserve(),
                intensity: 1.0,
                rotation: 0.3,
            },
        );
        let v = view(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 24, 40.0);
        let settings = TraceSettings {
            spp: 128,
            max_depth: 16,
            seed: 1,
            ..Default::default()
        };
        let (path, _) = render_path(&scene, &v, &settings, |_, _| {});
        let (whitted, _) = render_whitted(&scene, &v, &settings, Region::full(24, 24), false);
        let whitted: Vec<Vec3> = whitted.into_iter().map(|p| p.unwrap()).collect();
        let mut worst = 0.0f32;
        let mut on_sphere = 0;
        for (i, (p, w)) in path.iter().zip(&whitted).enumerate() {
            let (x, y) = (i as u32 % 24, i as u32 / 24);
            let r = v.ray(x as f32 + 0.5, y as f32 + 0.5);
            let hits = radiant_trace::intersect_sphere(r.o, r.d, 1.0, f32::INFINITY).is_some();
            let edge = [(-0.5, -0.5), (0.5, 0.5), (-0.5, 0.5), (0.5, -0.5)]
                .iter()
                .any(|(dx, dy)| {
                    let r = v.ray(x as f32 + 0.5 + dx, y as f32 + 0.5 + dy);
                    radiant_trace::intersect_sphere(r.o, r.d, 1.0, f32::INFINITY).is_some() != hits
                });
            if edge {
                continue;
            }
            let want = if hits { kd } else { 1.0 };
            on_sphere += hits as u32;
            worst = worst.max((*p - Vec3::splat(want)).abs().max_element() / want);
            assert!(
                (*w - Vec3::splat(want)).abs().max_element() < 1e-3,
                "kd {kd}: Whitted {w} at ({x}, {y}), want {want}"
            );
        }
        println!(
            "image furnace, kd = {kd}: worst relative error {worst:.5} ({on_sphere} sphere pixels)"
        );
        assert!(on_sphere > 100);
        // Sampling the image as a light adds noise a cosine-weighted BSDF sample alone would
        // not have in a uniform furnace (where that is exact): the mean is held tighter.
        assert!(worst <= 0.03, "kd = {kd}: worst relative error {worst}");
    }
}

/// The image's bilinear radiance, written here again.
fn bilinear(map: &Texture, uv: Vec2) -> Vec3 {
    let (w, h) = (map.width as f32, map.height as f32);
    let x = uv.x * w - 0.5;
    let y = (uv.y * h - 0.5).clamp(0.0, h - 1.0);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let at = |x: f32, y: f32| {
        let xi = x.rem_euclid(w) as u32;
        let yi = (y as u32).min(map.height - 1);
        Vec3::from_slice(&map.texels[(yi * map.width + xi) as usize][..3])
    };
    let top = at(x0, y0) * (1.0 - fx) + at(x0 + 1.0, y0) * fx;
    let bottom = at(x0, y0 + 1.0) * (1.0 - fx) + at(x0 + 1.0, y0 + 1.0) * fx;
    top * (1.0 - fy) + bottom * fy
}

/// A Lambert sphere's radiance is `kd/π · E(n)`, with the irradiance `E(n) = ∫ L(ω) (n·ω)⁺ dω`
/// integrated here over the image (a convex sphere does not shadow itself). The path tracer
/// must find it, under a sky with a sun and with the image turned.
#[test]
fn a_lambert_sphere_sees_the_irradiance_of_the_image() {
    let map = sun_sky(48, 24, Vec3::new(0.5, 0.7, 0.2), 0.12, 60.0);
    let rotation = 40f32.to_radians();
    let kd = 0.7;
    let scene = sphere_under(
        map.clone(),
        Material::diffuse(Vec3::splat(kd)),
        Environment {
            map: radiant_scene::Assets::<Texture>::new().reserve(),
            intensity: 1.5,
            rotation,
        },
    );
    let e = Environment {
        map: radiant_scene::Assets::<Texture>::new().reserve(),
        intensity: 1.5,
        rotation,
    };
    let irradiance = |n: Vec3| -> Vec3 {
        let (nu, nv) = (192u32, 96u32);
        let mut sum = Vec3::ZERO;
        for j in 0..nv {
            for i in 0..nu {
                let uv = Vec2::new((i as f32 + 0.5) / nu as f32, (j as f32 + 0.5) / nv as f32);
                let d = e.to_world(uv_to_direction(uv));
                let cos = n.dot(d);
                if cos > 0.0 {
                    let dw = 2.0 * PI * PI * (uv.y * PI).sin() / (nu * nv) as f32;
                    sum += bilinear(&map, uv) * 1.5 * cos * dw;
                }
            }
        }
        sum
    };
    let size = 20;
    let v = view(Vec3::new(0.0, 0.0, 3.5), Vec3::ZERO, size, 40.0);
    let settings = TraceSettings {
        spp: 256,
        max_depth: 4,
        seed: 5,
        ..Default::default()
    };
    let (img, _) = render_path(&scene, &v, &settings, |_, _| {});
    let (mut worst, mut sum_err, mut count) = (0.0f32, 0.0f32, 0);
    let normal_at = |px: f32, py: f32| {
        let r = v.ray(px, py);
        radiant_trace::intersect_sphere(r.o, r.d, 1.0, f32::INFINITY)
            .map(|t| (r.o + r.d * t).normalize())
    };
    for y in 0..size {
        for x in 0..size {
            // Pixels whose every corner sees the sphere; the reference is the mean over the
            // pixel's four quarter points, as the jittered samples spread over it.
            let quarters = [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)];
            let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)];
            if corners
                .iter()
                .any(|(dx, dy)| normal_at(x as f32 + dx, y as f32 + dy).is_none())
            {
                continue;
            }
            let want = quarters
                .iter()
                .map(|(dx, dy)| irradiance(normal_at(x as f32 + dx, y as f32 + dy).unwrap()))
                .sum::<Vec3>()
                * (0.25 * kd / PI);
            let got = img[(y * size + x) as usize];
            let err = ((got - want).abs() / want.max(Vec3::splat(1e-3))).max_element();
            worst = worst.max(err);
            sum_err += err;
            count += 1;
        }
    }
    let mean = sum_err / count as f32;
    println!(
        "Lambert sphere under a sunny sky: {count} pixels, mean relative error {mean:.4}, worst {worst:.4}"
    );
    assert!(count > 100);
    assert!(mean < 0.01 && worst < 0.05, "mean {mean}, worst {worst}");
}

/// relMSE of the path tracer at equal samples with and without sampling the image, on a
/// sun-disc sky (the sun 0.5° wide and 10⁵ times the sky), against a converged image: the
/// same mean both ways, far less noise with sampling.
#[test]
fn sampling_the_image_cuts_the_noise_of_a_sun() {
    let map = sun_sky(
        256,
        128,
        Vec3::new(-0.4, 0.8, 0.3),
        0.5f32.to_radians() * 2.0,
        5e4,
    );
    let scene = sphere_under(
        map,
        Material::diffuse(Vec3::splat(0.6)),
        Environment {
            map: radiant_scene::Assets::<Texture>::new().reserve(),
            intensity: 1.0,
            rotation: 0.0,
        },
    );
    let v = view(Vec3::new(0.0, 0.0, 3.5), Vec3::ZERO, 16, 40.0);
    let at = |spp: u32, seed: u64, sample_environment: bool| {
        let s = TraceSettings {
            spp,
            max_depth: 4,
            seed,
            sample_environment,
            ..Default::default()
        };
        render_path(&scene, &v, &s, |_, _| {}).0
    };
    let reference = at(2048, 99, true);
    let rel_mse = |img: &[Vec3]| {
        let mut sum = 0.0f64;
        for (a, r) in img.iter().zip(&reference) {
            let (a, r) = (
                radiant_shading::luminance(*a),
                radiant_shading::luminance(*r),
            );
            sum += ((a - r) as f64).powi(2) / ((r as f64).powi(2) + 1e-2);
        }
        sum / img.len() as f64
    };
    let mean = |img: &[Vec3]| {
        img.iter()
            .map(|p| radiant_shading::luminance(*p))
            .sum::<f32>()
            / img.len() as f32
    };
    let (with, without) = (at(64, 1, true), at(64, 1, false));
    let (a, b) = (rel_mse(&with), rel_mse(&without));
    println!(
        "sun sky, 64 spp: relMSE {a:.3e} sampling the image, {b:.3e} without ({:.0}× less); means {} {} (reference {})",
        b / a,
        mean(&with),
        mean(&without),
        mean(&reference)
    );
    assert!(
        b > 10.0 * a,
        "sampling the image should cut the noise: {a} against {b}"
    );
    // Without sampling, the sun is found only by the rare path that escapes into it: too rare
    // to average here. The same mean is checked on a wider sun, which escaping paths find.
    let wide = sphere_under(
        sun_sky(128, 64, Vec3::new(-0.4, 0.8, 0.3), 6f32.to_radians(), 200.0),
        Material::diffuse(Vec3::splat(0.6)),
        Environment {
            map: radiant_scene::Assets::<Texture>::new().reserve(),
            intensity: 1.0,
            rotation: 0.0,
        },
    );
    let wide_mean = |sample_environment: bool| {
        let s = TraceSettings {
            spp: 1024,
            max_depth: 4,
            seed: 11,
            sample_environment,
            ..Default::default()
        };
        mean(&render_path(&wide, &v, &s, |_, _| {}).0)
    };
    let m = (wide_mean(true), wide_mean(false));
    println!(
        "wide sun, 1024 spp: mean {} sampling the image, {} without",
        m.0, m.1
    );
    assert!(
        (m.0 - m.1).abs() < 0.02 * m.0,
        "the same mean either way: {m:?}"
    );
}

/// Whitted's mirror sphere reflects the image exactly: the ray back towards the camera at the
/// sphere's centre reads the image behind the camera; the background is the image.
#[test]
fn a_mirror_and_the_background_show_the_image() {
    let map = image(8, 4, |uv| Vec3::new(uv.x, uv.y, 1.0 - uv.x));
    let mirror = Material {
        kr: Vec3::ONE,
        ..Material::diffuse(Vec3::ZERO)
    };
    let scene = sphere_under(
        map.clone(),
        mirror,
        Environment {
            map: radiant_scene::Assets::<Texture>::new().reserve(),
            intensity: 1.0,
            rotation: 0.0,
        },
    );
    let e = Environment {
        map: radiant_scene::Assets::<Texture>::new().reserve(),
        intensity: 1.0,
        rotation: 0.0,
    };
    // Looking along −Z from +Z: the centre pixel's mirror reflects +Z.
    let v = view(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 9, 60.0);
    let (img, _) = render_whitted(
        &scene,
        &v,
        &TraceSettings::default(),
        Region::full(9, 9),
        false,
    );
    let img: Vec<Vec3> = img.into_iter().map(|p| p.unwrap()).collect();
    let centre = img[4 * 9 + 4];
    let want = e.radiance(&map, Vec3::Z);
    assert!(
        (centre - want).abs().max_element() < 0.02,
        "mirror {centre} against {want}"
    );
    let corner_ray = v.ray(0.5, 0.5);
    let want = e.radiance(&map, corner_ray.d);
    assert!(
        (img[0] - want).abs().max_element() < 1e-4,
        "background {} against {want}",
        img[0]
    );
    // The ambient light adds to the image.
    let _ = AmbientLight {
        radiance: Vec3::ZERO,
    };
}
