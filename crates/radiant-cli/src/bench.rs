//! `radiant bench raster`: frame time against entity count, instanced and distinct, per model.

use std::time::{Duration, Instant};

use radiant::glam::Vec3;
use radiant::{
    AmbientLight, AssetStore, Camera, DirectionalLight, Material, Mesh, PointLight, RenderSettings,
    Shading, Transform, propagate_transforms,
};

/// Options of `bench raster`.
pub struct RasterOptions {
    pub width: u32,
    pub height: u32,
    pub frames: usize,
    pub counts: Vec<usize>,
    pub models: Vec<Shading>,
}

struct Row {
    model: Shading,
    entities: usize,
    instanced: bool,
    draws: u32,
    triangles: u64,
    frame: Duration,
    passes: Duration,
}

/// The median of `v` (the upper one for an even count). `v` must not be empty.
pub fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// A grid of `n` small spheres filling the view, each its own mesh and material unless
/// `instanced`.
fn grid_world(
    n: usize,
    model: Shading,
    instanced: bool,
) -> (radiant::hecs::World, AssetStore, radiant::hecs::Entity) {
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    let side = (n as f32).sqrt().ceil() as usize;
    let cell = 4.0 / side as f32;
    let shared_mesh = store.meshes.insert(Mesh::icosphere(cell * 0.4, 2));
    let shared_material = store.materials.insert(Material::phong(
        Vec3::new(0.7, 0.3, 0.2),
        Vec3::splat(0.4),
        40.0,
    ));
    for i in 0..n {
        let (x, y) = ((i % side) as f32, (i / side) as f32);
        let p = Vec3::new((x + 0.5) * cell - 2.0, (y + 0.5) * cell - 2.0, 0.0);
        let (mesh, material) = if instanced {
            (shared_mesh, shared_material)
        } else {
            let hue = i as f32 * 0.618;
            (
                store.meshes.insert(Mesh::icosphere(cell * 0.4, 2)),
                store.materials.insert(Material::phong(
                    Vec3::new(hue.sin().abs(), hue.cos().abs(), 0.3),
                    Vec3::splat(0.4),
                    40.0,
                )),
            )
        };
        world.spawn((Transform::from_translation(p), mesh, material, model));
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
                    let stats = renderer
                        .render(&world, &store, camera, &target, &settings)
                        .map_err(|e| e.to_string())?;
                    if i >= 2 {
                        frames.push(stats.frame_time);
                        passes.push(stats.passes.iter().map(|p| p.time).sum());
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

/// Options of `bench reload`.
pub struct ReloadOptions {
    pub runs: usize,
}

/// A GLB of about `bytes` bytes: one mesh of non-indexed triangles, positions and normals,
/// its vertices shifted by `shift` (so that two versions differ).
fn glb(bytes: usize, shift: f32) -> Vec<u8> {
    let vertices = (bytes / 24 / 3) * 3;
    let mut bin = Vec::with_capacity(vertices * 24);
    for i in 0..vertices {
        let t = i as f32 * 0.001;
        for v in [t.sin() + shift, t.cos(), (i % 3) as f32 * 0.01] {
            bin.extend_from_slice(&v.to_le_bytes());
        }
    }
    for _ in 0..vertices {
        for v in [0.0f32, 0.0, 1.0] {
            bin.extend_from_slice(&v.to_le_bytes());
        }
    }
    let n = vertices;
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1}}}}]}}],"accessors":[{{"bufferView":0,"componentType":5126,"count":{n},"type":"VEC3","min":[-2,-2,-1],"max":[3,2,1]}},{{"bufferView":1,"componentType":5126,"count":{n},"type":"VEC3"}}],"bufferViews":[{{"buffer":0,"byteLength":{a}}},{{"buffer":0,"byteOffset":{a},"byteLength":{a}}}],"buffers":[{{"byteLength":{b}}}]}}"#,
        a = n * 12,
        b = n * 24
    );
    let mut json = json.into_bytes();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

/// A PNG of random noise (incompressible), `side × side` RGBA: 4 MB at 1024.
fn noise_png(side: u32, seed: u32) -> Vec<u8> {
    let mut s = seed.wrapping_mul(2_654_435_761).max(1);
    let img = radiant::image::RgbaImage::from_fn(side, side, |_, _| {
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        radiant::image::Rgba(s.to_le_bytes())
    });
    let mut out = std::io::Cursor::new(Vec::new());
    let _ = img.write_to(&mut out, radiant::image::ImageFormat::Png);
    out.into_inner()
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    sorted[((sorted.len() as f64 * p).ceil() as usize).clamp(1, sorted.len()) - 1]
}

pub fn reload(opts: &ReloadOptions) -> Result<(), String> {
    use radiant::{AssetEventKind, AssetServer};
    let dir = std::env::temp_dir().join(format!("radiant-bench-reload-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let model_path = dir.join("model.glb");
    let texture_path = dir.join("texture.png");
    std::fs::write(&model_path, glb(1 << 20, 0.0)).map_err(|e| e.to_string())?;
    std::fs::write(&texture_path, noise_png(1024, 1)).map_err(|e| e.to_string())?;
    let model_size = std::fs::metadata(&model_path)
        .map_err(|e| e.to_string())?
        .len();
    let texture_size = std::fs::metadata(&texture_path)
        .map_err(|e| e.to_string())?
        .len();
    let mut server = AssetServer::new(&dir);
    server.watch()?;
    let mut world = radiant::hecs::World::new();
    let model = server.load_model("model.glb");
    server.spawn_model(&mut world, model, Transform::IDENTITY);
    let texture = server.load_texture(
        "texture.png",
        radiant::crates::assets::texture::ColorSpace::Srgb,
    );
    server.update_until_idle(&mut world, Duration::from_secs(30));
    println!(
        "reload latency: from the write returning to the new data being visible after update(), polling update() every 0.5 ms; the watcher waits for {} ms of quiet",
        radiant::crates::assets::QUIET.as_millis()
    );
    let mut results = Vec::new();
    for (name, size) in [("glTF (GLB)", model_size), ("texture (PNG)", texture_size)] {
        let mut times = Vec::new();
        for run in 0..opts.runs.max(1) {
            let (generation_before, path, bytes) = if name.starts_with("glTF") {
                (
                    server.store.models.generation(model).unwrap_or(0),
                    &model_path,
                    glb(1 << 20, (run + 1) as f32 * 0.001),
                )
            } else {
                (
                    server.store.textures.generation(texture).unwrap_or(0),
                    &texture_path,
                    noise_png(1024, run as u32 + 2),
                )
            };
            let start = Instant::now();
            std::fs::write(path, &bytes).map_err(|e| e.to_string())?;
            loop {
                let events = server.update(&mut world);
                if let Some(e) = events
                    .iter()
                    .find(|e| matches!(e.kind, AssetEventKind::Failed { .. }))
                {
                    return Err(format!("{e:?}"));
                }
                let now_gen = if name.starts_with("glTF") {
                    server.store.models.generation(model).unwrap_or(0)
                } else {
                    server.store.textures.generation(texture).unwrap_or(0)
                };
                if now_gen != generation_before {
                    break;
                }
                if start.elapsed() > Duration::from_secs(10) {
                    return Err(format!("{name}: no reload within 10 s"));
                }
                std::thread::sleep(Duration::from_micros(500));
            }
            times.push(start.elapsed());
            // Let the file settle before the next run.
            std::thread::sleep(Duration::from_millis(60));
            server.update(&mut world);
        }
        times.sort();
        results.push((
            name,
            size,
            percentile(&times, 0.5),
            percentile(&times, 0.95),
            times.len(),
        ));
    }
    println!("| asset | file size | p50 | p95 | runs |");
    println!("|---|---:|---:|---:|---:|");
    for (name, size, p50, p95, n) in results {
        println!(
            "| {name} | {:.2} MB | {:.1} ms | {:.1} ms | {n} |",
            size as f64 / 1e6,
            p50.as_secs_f64() * 1e3,
            p95.as_secs_f64() * 1e3
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}
