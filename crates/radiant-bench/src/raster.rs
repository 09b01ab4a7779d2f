//! `radiant bench raster`: frame time against entity count, instanced and distinct, per model.

use std::time::{Duration, Instant};

use crate::median;

use radiant::glam::Vec3;
use radiant::{
    AmbientLight, AssetStore, Camera, DirectionalLight, Lobe, Material, Mesh, PointLight,
    RenderSettings, ShadingModel, Transform, propagate_transforms,
};

/// Options of `bench raster`.
pub struct Options {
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

pub(crate) struct Row {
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
pub fn run(opts: &Options) -> Result<(), String> {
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
