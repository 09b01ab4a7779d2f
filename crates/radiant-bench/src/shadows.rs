//! `radiant bench raster --shadows`: what the shadow maps cost, by light kind and count.

use std::time::{Duration, Instant};

use crate::median;
use crate::raster::Options;
use radiant::glam::Vec3;
use radiant::{
    AssetStore, Camera, DirectionalLight, Material, Mesh, PointLight, RenderSettings, Shading,
    ShadowSettings, SpotLight, Transform, propagate_transforms,
};

/// The light of a shadow row.
#[derive(Clone, Copy, Debug)]
enum ShadowLight {
    Directional,
    Spot,
    Point,
}

/// `n` small instanced spheres in a grid above a floor, Phong, lit by one `light`.
fn shadow_world(
    n: usize,
    light: ShadowLight,
) -> (
    radiant::hecs::World,
    AssetStore,
    radiant::hecs::Entity,
    Vec<radiant::hecs::Entity>,
) {
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    let side = (n as f32).sqrt().ceil() as usize;
    let cell = 4.0 / side as f32;
    let ball = store.meshes.insert(Mesh::icosphere(cell * 0.35, 2));
    let floor = store.meshes.insert(Mesh::plane(6.0, 6.0, 1));
    let red = store.materials.insert(Material::phong(
        Vec3::new(0.7, 0.3, 0.2),
        Vec3::splat(0.4),
        40.0,
    ));
    let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.6)));
    world.spawn((Transform::IDENTITY, floor, grey, Shading::Phong));
    let balls = (0..n)
        .map(|i| {
            let (x, z) = ((i % side) as f32, (i / side) as f32);
            let p = Vec3::new((x + 0.5) * cell - 2.0, 0.6, (z + 0.5) * cell - 2.0);
            world.spawn((Transform::from_translation(p), ball, red, Shading::Phong))
        })
        .collect();
    match light {
        ShadowLight::Directional => {
            world.spawn((DirectionalLight::new(
                Vec3::splat(2.0),
                Vec3::new(-0.3, -1.0, -0.4),
            ),));
        }
        ShadowLight::Spot => {
            world.spawn((
                SpotLight::new(60.0, 40f32.to_radians(), 1.0),
                Transform::looking_at(Vec3::new(1.0, 5.0, 1.0), Vec3::ZERO, Vec3::Y),
            ));
        }
        ShadowLight::Point => {
            world.spawn((
                PointLight::new(30.0),
                Transform::from_translation(Vec3::new(0.5, 3.0, 0.5)),
            ));
        }
    }
    let camera = world.spawn((
        Camera::perspective(45f32.to_radians(), 0.1, 100.0),
        Transform::looking_at(Vec3::new(0.0, 4.5, 6.0), Vec3::ZERO, Vec3::Y),
    ));
    propagate_transforms(&mut world);
    (world, store, camera, balls)
}

/// The shadow rows: the cost of shadows per light type at each entity count, Phong, instanced
/// spheres over a floor. Each light's frame is timed with shadows off, on with nothing moving
/// (the maps are reused), and on and off with every sphere moving a little each frame (every
/// map that holds one is rendered again). Each configuration has its own renderer (one
/// device) and world, and their frames are interleaved.
pub fn run(opts: &Options) -> Result<(), String> {
    use radiant::crates::raster::Renderer;
    let first = Renderer::headless().map_err(|e| e.to_string())?;
    let ctx = first.context().clone();
    let mut renderers = [
        first,
        Renderer::new(ctx.clone()),
        Renderer::new(ctx.clone()),
        Renderer::new(ctx),
    ];
    let adapter = renderers[0].context().adapter.to_string();
    println!("adapter: {adapter}");
    println!(
        "{}×{}, {} timed frames per configuration after 2 warm-up frames; medians\n",
        opts.width, opts.height, opts.frames
    );
    let target = renderers[0]
        .create_target(opts.width, opts.height)
        .map_err(|e| e.to_string())?;
    let on = RenderSettings::default();
    let off = RenderSettings {
        shadows: ShadowSettings {
            enabled: false,
            ..ShadowSettings::default()
        },
        ..RenderSettings::default()
    };
    // (settings, moving): off still, on still, off moving, on moving.
    let configs = [(&off, false), (&on, false), (&off, true), (&on, true)];
    println!(
        "| light | entities | off (ms) | on, nothing moved (ms) | maps rendered / reused | off, all moving (ms) | on, all moving (ms) | maps rendered | caster draws |"
    );
    println!("|---|---:|---:|---:|---|---:|---:|---:|---:|");
    for light in [
        ShadowLight::Directional,
        ShadowLight::Spot,
        ShadowLight::Point,
    ] {
        for &n in &opts.counts {
            let mut worlds = [0; 4].map(|_| shadow_world(n, light));
            let mut times: [Vec<Duration>; 4] = Default::default();
            let mut stats: [Option<radiant::crates::raster::ShadowStats>; 4] = [None; 4];
            for frame in 0..opts.frames + 2 {
                for (c, &(settings, moving)) in configs.iter().enumerate() {
                    let (world, store, camera, balls) = &mut worlds[c];
                    if moving {
                        let dy = if frame % 2 == 0 { 0.01 } else { -0.01 };
                        for &b in balls.iter() {
                            if let Ok(mut t) = world.get::<&mut Transform>(b) {
                                t.translation.y += dy;
                            }
                        }
                        propagate_transforms(world);
                    }
                    let renderer = &mut renderers[c];
                    let t0 = Instant::now();
                    let s = renderer
                        .render(world, store, *camera, &target, settings)
                        .map_err(|e| e.to_string())?;
                    renderer.finish().map_err(|e| e.to_string())?;
                    if frame >= 2 {
                        times[c].push(t0.elapsed());
                    }
                    stats[c] = Some(s.shadows);
                }
            }
            let [a, b, c, d] = times.map(|t| median(t).as_secs_f64() * 1e3);
            let still = stats[1].unwrap_or_default();
            let moving = stats[3].unwrap_or_default();
            println!(
                "| {light:?} | {n} | {a:.2} | {b:.2} | {} / {} | {c:.2} | {d:.2} | {} | {} |",
                still.maps_rendered, still.maps_reused, moving.maps_rendered, moving.caster_draws
            );
        }
    }
    println!("\nadapter: {adapter}");
    Ok(())
}
