//! `radiant bench raster`: frame time against entity count, instanced and distinct, per model.

use std::time::{Duration, Instant};

use crate::median;

use radiant::glam::Vec3;
use radiant::{
    AmbientLight, AssetStore, Camera, DirectionalLight, Fibre, FurSettings, Hair, Lobe, Material,
    Mesh, PointLight, RenderSettings, Shading, ShadingModel, ShadowSettings, SpotLight, Transform,
    grow_fur, propagate_transforms,
};

/// Options of `bench raster`.
pub struct RasterOptions {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Timed frames per configuration (after two warm-up frames); the median is reported.
    pub frames: usize,
    /// Entity counts.
    pub counts: Vec<usize>,
    /// Shading models (`blinn-phong` draws Blinn-Phong materials with the Phong pass).
    pub models: Vec<ShadingModel>,
}

struct Row {
    model: ShadingModel,
    entities: usize,
    instanced: bool,
    draws: u32,
    triangles: u64,
    frame: Duration,
    passes: Duration,
}

/// A grid of `n` small spheres filling the view, each its own mesh and material unless
/// `instanced`.
pub(crate) fn grid_world(
    n: usize,
    model: ShadingModel,
    instanced: bool,
) -> (radiant::hecs::World, AssetStore, radiant::hecs::Entity) {
    // Blinn-Phong is Phong shading of materials with the Blinn-Phong lobe.
    let lobe = model.lobe.unwrap_or(Lobe::Phong);
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    let side = (n as f32).sqrt().ceil() as usize;
    let cell = 4.0 / side as f32;
    let shared_mesh = store.meshes.insert(Mesh::icosphere(cell * 0.4, 2));
    let shared_material = store
        .materials
        .insert(Material::phong(Vec3::new(0.7, 0.3, 0.2), Vec3::splat(0.4), 40.0).with_lobe(lobe));
    for i in 0..n {
        let (x, y) = ((i % side) as f32, (i / side) as f32);
        let p = Vec3::new((x + 0.5) * cell - 2.0, (y + 0.5) * cell - 2.0, 0.0);
        let (mesh, material) = if instanced {
            (shared_mesh, shared_material)
        } else {
            let hue = i as f32 * 0.618;
            (
                store.meshes.insert(Mesh::icosphere(cell * 0.4, 2)),
                store.materials.insert(
                    Material::phong(
                        Vec3::new(hue.sin().abs(), hue.cos().abs(), 0.3),
                        Vec3::splat(0.4),
                        40.0,
                    )
                    .with_lobe(lobe),
                ),
            )
        };
        world.spawn((
            Transform::from_translation(p),
            mesh,
            material,
            model.shading,
        ));
    }
    world.spawn((DirectionalLight::new(
        Vec3::splat(2.0),
        Vec3::new(-0.3, -0.5, -1.0),
    ),));
    world.spawn((
        PointLight::new(20.0),
        Transform::from_translation(Vec3::new(1.0, 1.0, 3.0)),
    ));
    world.spawn((AmbientLight {
        radiance: Vec3::splat(0.05),
    },));
    let camera = world.spawn((
        Camera::perspective(45f32.to_radians(), 0.1, 100.0),
        Transform::looking_at(Vec3::new(0.0, 0.0, 5.2), Vec3::ZERO, Vec3::Y),
    ));
    propagate_transforms(&mut world);
    (world, store, camera)
}

/// Times every model at every count, instanced and distinct, and prints the table.
pub fn raster(opts: &RasterOptions) -> Result<(), String> {
    // The raster renderer itself: this benchmark measures the GPU passes alone.
    let mut renderer = radiant::crates::raster::Renderer::headless().map_err(|e| e.to_string())?;
    let adapter = renderer.context().adapter.to_string();
    println!("adapter: {adapter}");
    println!(
        "{}×{}, {} timed frames per configuration after 2 warm-up frames; medians\n",
        opts.width, opts.height, opts.frames
    );
    let target = renderer
        .create_target(opts.width, opts.height)
        .map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    for &model in &opts.models {
        for &n in &opts.counts {
            for instanced in [true, false] {
                let (world, store, camera) = grid_world(n, model, instanced);
                let settings = RenderSettings::default();
                let mut frames = Vec::new();
                let mut passes = Vec::new();
                let mut last = None;
                for i in 0..opts.frames + 2 {
                    // A frame does not wait for the GPU; `finish` does, and brings its times.
                    let t0 = Instant::now();
                    let stats = renderer
                        .render(&world, &store, camera, &target, &settings)
                        .map_err(|e| e.to_string())?;
                    let times = renderer.finish().map_err(|e| e.to_string())?;
                    if i >= 2 {
                        frames.push(t0.elapsed());
                        passes.push(times.map_or(Duration::ZERO, |t| t.total));
                    }
                    last = Some(stats);
                }
                let last = last.expect("at least one frame");
                let row = Row {
                    model,
                    entities: n,
                    instanced,
                    draws: last.draws(),
                    triangles: last.triangles(),
                    frame: median(frames),
                    passes: median(passes),
                };
                eprintln!(
                    "{:<12} {:>6} {:<9} {:>8.2} ms",
                    model.name(),
                    n,
                    if instanced { "instanced" } else { "distinct" },
                    row.frame.as_secs_f64() * 1e3
                );
                rows.push(row);
            }
        }
    }
    println!("| model | entities | meshes | draws | triangles | frame (ms) | GPU passes (ms) |");
    println!("|---|---:|---|---:|---:|---:|---:|");
    for r in &rows {
        println!(
            "| {} | {} | {} | {} | {} | {:.2} | {:.2} |",
            r.model.name(),
            r.entities,
            if r.instanced {
                "1 shared"
            } else {
                "1 per entity"
            },
            r.draws,
            r.triangles,
            r.frame.as_secs_f64() * 1e3,
            r.passes.as_secs_f64() * 1e3
        );
    }
    println!("\nadapter: {adapter}");
    Ok(())
}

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
pub fn shadows(opts: &RasterOptions) -> Result<(), String> {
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

/// A ball of radius 0.6 with about `strands` strands of 4 segments grown on it (or none),
/// under a directional and a point light, filling most of the view.
fn hair_world(
    strands: usize,
    with_hair: bool,
) -> Result<
    (
        radiant::hecs::World,
        AssetStore,
        radiant::hecs::Entity,
        usize,
        usize,
    ),
    String,
> {
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    let mesh = Mesh::icosphere(0.6, 3);
    let area = 4.0 * std::f32::consts::PI * 0.36;
    let fur = grow_fur(
        &mesh,
        &FurSettings {
            density: strands as f32 / area,
            length: 0.25,
            segments: 4,
            root_radius: 0.003,
            tip_radius: 0.001,
            ..FurSettings::default()
        },
    )
    .map_err(|e| e.to_string())?;
    let (count, segments) = (fur.strand_count(), fur.segment_count());
    let ball = store.meshes.insert(mesh);
    let skin = store
        .materials
        .insert(Material::diffuse(Vec3::new(0.3, 0.2, 0.1)));
    let e = world.spawn((Transform::IDENTITY, ball, skin, Shading::Phong));
    if with_hair {
        let h = store.strands.insert(fur);
        world
            .insert_one(
                e,
                Hair {
                    strands: h,
                    fibre: Fibre::default(),
                },
            )
            .map_err(|e| e.to_string())?;
    }
    world.spawn((DirectionalLight::new(
        Vec3::splat(2.0),
        Vec3::new(-0.3, -0.8, -0.5),
    ),));
    world.spawn((
        PointLight::new(10.0),
        Transform::from_translation(Vec3::new(1.5, 1.5, 2.5)),
    ));
    world.spawn((AmbientLight {
        radiance: Vec3::splat(0.05),
    },));
    let camera = world.spawn((
        Camera::perspective(40f32.to_radians(), 0.1, 100.0),
        Transform::looking_at(Vec3::new(0.0, 0.3, 3.0), Vec3::ZERO, Vec3::Y),
    ));
    propagate_transforms(&mut world);
    Ok((world, store, camera, count, segments))
}

/// The hair rows: for each strand count, the frame of a furry ball with its hair (MSAA, as
/// thin strands need it), with its hair and no MSAA, with its hair and no shadows, and
/// without its hair (the same ball), interleaved, on one renderer each, each frame timed from the render call to the
/// GPU's end. Also the strand bytes the first and the later frames uploaded.
pub fn hair(opts: &RasterOptions, counts: &[usize]) -> Result<(), String> {
    use radiant::crates::raster::Renderer;
    let first = Renderer::headless().map_err(|e| e.to_string())?;
    let ctx = first.context().clone();
    let adapter = first.context().adapter.to_string();
    println!("adapter: {adapter}");
    println!(
        "{}×{}, 4× MSAA unless said, {} timed frames per configuration after 2 warm-up frames; medians\n",
        opts.width, opts.height, opts.frames
    );
    let target = first
        .create_target(opts.width, opts.height)
        .map_err(|e| e.to_string())?;
    let mut renderers = [
        first,
        Renderer::new(ctx.clone()),
        Renderer::new(ctx.clone()),
        Renderer::new(ctx),
    ];
    let settings = |shadows: bool, msaa: bool| RenderSettings {
        msaa,
        shadows: ShadowSettings {
            enabled: shadows,
            ..ShadowSettings::default()
        },
        ..RenderSettings::default()
    };
    // (hair, shadows, MSAA): with its hair; without MSAA; without shadows; bald.
    let configs = [
        (true, true, true),
        (true, true, false),
        (true, false, true),
        (false, true, true),
    ];
    println!(
        "| strands | segments | hair (ms) | hair, no MSAA (ms) | hair, no shadows (ms) | no hair (ms) | strand bytes, first frame | strand bytes, later frames |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    for &n in counts {
        let mut worlds = Vec::new();
        for &(with_hair, _, _) in &configs {
            worlds.push(hair_world(n, with_hair)?);
        }
        let mut times: [Vec<Duration>; 4] = Default::default();
        let (mut first_bytes, mut later_bytes) = (0, 0);
        for frame in 0..opts.frames + 2 {
            for (c, &(_, shadows, msaa)) in configs.iter().enumerate() {
                let (world, store, camera, _, _) = &worlds[c];
                let t0 = Instant::now();
                let stats = renderers[c]
                    .render(world, store, *camera, &target, &settings(shadows, msaa))
                    .map_err(|e| e.to_string())?;
                // The hair pass has no timestamps of its own: the frame is timed whole, to
                // the GPU's end.
                renderers[c].finish().map_err(|e| e.to_string())?;
                if frame >= 2 {
                    times[c].push(t0.elapsed());
                }
                if c == 0 {
                    if frame == 0 {
                        first_bytes = stats.uploads.strand_bytes;
                    } else {
                        later_bytes = later_bytes.max(stats.uploads.strand_bytes);
                    }
                }
            }
        }
        let [a, b, c, d] = times.map(|t| median(t).as_secs_f64() * 1e3);
        let (_, _, _, strands, segments) = &worlds[0];
        println!(
            "| {strands} | {segments} | {a:.2} | {b:.2} | {c:.2} | {d:.2} | {first_bytes} | {later_bytes} |"
        );
    }
    println!("\nadapter: {adapter}");
    Ok(())
}
