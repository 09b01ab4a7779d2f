//! `radiant bench accuracy`: every pass swept over its knobs, timed, and measured against a
//! reference, as a CSV file, a Markdown table and log-log plots of error against time.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::median;
use radiant::crates::trace::{AnalyticSphere, intersect_sphere};
use radiant::glam::{Quat, Vec2, Vec3};
use radiant::image::Rgba32FImage;
use radiant::output::downsample;
use radiant::{
    AmbientLight, AssetStore, Backend, Camera, DirectionalLight, FrameSettings, GlobalTransform,
    Integrator, Lobe, Material, MeasuredBrdf, Mesh, PointLight, RadiositySettings, Renderer,
    Sampling, Scene, Shading, ShadingModel, SpotLight, Surface, TraceSettings, Transform,
    collect_lights, propagate_transforms, shade,
};

/// Options of `bench accuracy`.
pub struct Options {
    /// Fewer knobs and smaller images (about a minute; what CI runs).
    pub quick: bool,
    /// Where to write the results and cache the references.
    pub out: PathBuf,
}

/// One measured configuration.
#[derive(Clone, Debug)]
struct Row {
    scene: String,
    pass: String,
    knob: String,
    value: f64,
    msaa: bool,
    time: Duration,
    rmse: f64,
    relmse: f64,
    max: f64,
}

struct World {
    world: radiant::hecs::World,
    store: AssetStore,
    camera: radiant::hecs::Entity,
    /// `None`: the environment, as in every pass.
    background: Option<Vec3>,
}

/// RMSE, relative MSE `mean((x−ref)²/(ref²+0.01))` and maximum absolute error, over the RGB
/// channels of every pixel, in linear radiance.
fn errors(img: &Rgba32FImage, reference: &[Vec3]) -> (f64, f64, f64) {
    let (mut se, mut rel, mut max) = (0.0f64, 0.0f64, 0.0f64);
    let mut n = 0.0;
    for (p, r) in img.pixels().zip(reference) {
        for c in 0..3 {
            let (x, y) = (p.0[c] as f64, r[c] as f64);
            let d = x - y;
            se += d * d;
            rel += d * d / (y * y + 0.01);
            max = max.max(d.abs());
            n += 1.0;
        }
    }
    ((se / n).sqrt(), rel / n, max)
}

/// Times `frames` renders and returns the last image and the median time. With `warm_up`, one
/// untimed frame first (the GPU's pipelines and buffers); the CPU passes need none, their BVH
/// build falls to the first frame, which the median discards.
fn time_render(
    renderer: &mut Renderer,
    w: &World,
    size: (u32, u32),
    settings: &FrameSettings,
    frames: usize,
    warm_up: bool,
) -> Result<(Rgba32FImage, Duration), String> {
    if warm_up {
        renderer
            .render_image(&w.world, &w.store, w.camera, size, settings, |_, _| {})
            .map_err(|e| e.to_string())?;
    }
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..frames {
        let t0 = Instant::now();
        let (img, _) = renderer
            .render_image(&w.world, &w.store, w.camera, size, settings, |_, _| {})
            .map_err(|e| e.to_string())?;
        times.push(t0.elapsed());
        last = Some(img);
    }
    Ok((last.expect("at least one frame"), median(times)))
}

// ---------------------------------------------------------------------------------------------
// Scenes
// ---------------------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug)]
enum LightType {
    Point,
    Spot,
    Directional,
}

/// A unit sphere (mesh at `level`, or the analytic one for references) under one light type,
/// of `material`, or of the measured `table` where given.
fn sphere_scene(
    light: LightType,
    level: u32,
    rotation: Quat,
    (material, table): (Material, Option<&MeasuredBrdf>),
    analytic: bool,
) -> World {
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    let mesh = store.meshes.insert(Mesh::icosphere(1.0, level));
    let material = match table {
        Some(t) => Material::measured(store.measured.insert(t.clone())),
        None => material,
    };
    let m = store.materials.insert(material);
    let e = world.spawn((Transform::from_rotation(rotation), mesh, m, Shading::Phong));
    if analytic {
        let _ = world.insert_one(e, AnalyticSphere { radius: 1.0 });
    }
    match light {
        LightType::Point => drop(world.spawn((
            PointLight::new(8.0),
            Transform::from_translation(Vec3::new(-1.5, 1.5, 2.5)),
        ))),
        LightType::Spot => drop(world.spawn((
            SpotLight {
                soft_edge: 6f32.to_radians(),
                ..SpotLight::new(14.0, 24f32.to_radians(), 4.0)
            },
            Transform::looking_at(Vec3::new(1.5, 2.0, 2.5), Vec3::ZERO, Vec3::Y),
        ))),
        LightType::Directional => drop(world.spawn((DirectionalLight::new(
            Vec3::splat(2.0),
            Vec3::new(-1.0, -1.0, -0.6),
        ),))),
    }
    world.spawn((AmbientLight {
        radiance: Vec3::splat(0.03),
    },));
    let camera = world.spawn((
        Camera::perspective(32f32.to_radians(), 0.1, 100.0),
        Transform::looking_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, Vec3::Y),
    ));
    propagate_transforms(&mut world);
    World {
        world,
        store,
        camera,
        background: Some(Vec3::ZERO),
    }
}

/// The analytic reference of a sphere scene: local shading with `lobe` at the exact sphere,
/// averaged over a 4 × 4 grid in each pixel (the box-filtered image that MSAA approximates).
fn sphere_reference(w: &World, material: &Material, lobe: Lobe, size: (u32, u32)) -> Vec<Vec3> {
    let lights = collect_lights(&w.world);
    let cam = *w.world.get::<&Camera>(w.camera).expect("camera");
    let g = *w
        .world
        .get::<&GlobalTransform>(w.camera)
        .expect("camera transform");
    let eye = g.translation();
    let mut out = Vec::with_capacity((size.0 * size.1) as usize);
    for y in 0..size.1 {
        for x in 0..size.0 {
            let mut sum = Vec3::ZERO;
            for sy in 0..4 {
                for sx in 0..4 {
                    let px = Vec2::new(
                        x as f32 + (sx as f32 + 0.5) / 4.0,
                        y as f32 + (sy as f32 + 0.5) / 4.0,
                    );
                    let (o, d) = cam.primary_ray(&g, px, size.0, size.1);
                    sum += match intersect_sphere(o, d, 1.0, f32::INFINITY) {
                        Some(t) => {
                            let p = o + d * t;
                            shade(
                                &Surface {
                                    position: p,
                                    normal: p.normalize(),
                                },
                                eye,
                                material,
                                lobe,
                                &lights,
                            )
                        }
                        None => w.background.unwrap_or(lights.ambient),
                    };
                }
            }
            out.push(sum / 16.0);
        }
    }
    out
}

/// The shipped measured BRDF: a 32 × 32 × 16 tabulation of glTF gold of roughness 0.5.
const SHIPPED_TABLE: &[u8] = include_bytes!("../../../assets/brdfs/gltf-gold-roughness-0.5.binary");

/// Repetitions of the checker texture across the receding plane.
const CHECKER_REPEATS: f32 = 50.0;

/// The checker's value at `uv` in `[0, 1)²`: 1 or 0 in squares of 1/16.
fn checker(u: f32, v: f32) -> f32 {
    let (i, j) = ((u * 16.0).floor() as i64, (v * 16.0).floor() as i64);
    if (i + j).rem_euclid(2) == 0 { 1.0 } else { 0.0 }
}

/// A 200 × 200 plane of a mipmapped 256² checker texture repeated 50 times, lit by irradiance π
/// from straight above (so its radiance is the checker's value), seen from 1 above it looking
/// at the horizon: near squares cover many pixels, far ones a small part of one.
fn receding_checker() -> World {
    use radiant::crates::scene::{ColorSpace, Filter, Sampler, TextureSlot, UvTransform, Wrap};
    let side = 256u32;
    let texture = radiant::Texture {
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
    let mut plane = Mesh::plane(200.0, 200.0, 1);
    plane.uvs = plane
        .positions
        .iter()
        .map(|p| Vec2::new(p.x / 200.0 + 0.5, p.z / 200.0 + 0.5) * CHECKER_REPEATS)
        .collect();
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    let mesh = store.meshes.insert(plane);
    let texture = store.textures.insert(texture);
    let mut material = Material::diffuse(Vec3::ONE);
    material.maps.base_color = Some(TextureSlot {
        texture,
        uv_set: 0,
        transform: UvTransform::default(),
    });
    let m = store.materials.insert(material);
    world.spawn((Transform::IDENTITY, mesh, m, Shading::Phong));
    world.spawn((DirectionalLight::new(
        Vec3::splat(std::f32::consts::PI),
        Vec3::NEG_Y,
    ),));
    let camera = world.spawn((
        Camera::perspective(50f32.to_radians(), 0.05, 500.0),
        Transform::looking_at(
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.6, -10.0),
            Vec3::Y,
        ),
    ));
    propagate_transforms(&mut world);
    World {
        world,
        store,
        camera,
        background: Some(Vec3::ZERO),
    }
}

/// The receding checker's exact image: the checker box-filtered over each pixel by `k × k`
/// rays (the background where a ray misses the plane).
fn checker_reference(w: &World, size: (u32, u32), k: u32) -> Vec<Vec3> {
    let cam = *w.world.get::<&Camera>(w.camera).expect("camera");
    let g = *w
        .world
        .get::<&GlobalTransform>(w.camera)
        .expect("camera transform");
    let background = w.background.unwrap_or(Vec3::ZERO);
    let mut out = Vec::with_capacity((size.0 * size.1) as usize);
    for y in 0..size.1 {
        for x in 0..size.0 {
            let mut sum = Vec3::ZERO;
            for s in 0..k * k {
                let px = Vec2::new(
                    x as f32 + ((s % k) as f32 + 0.5) / k as f32,
                    y as f32 + ((s / k) as f32 + 0.5) / k as f32,
                );
                let (o, d) = cam.primary_ray(&g, px, size.0, size.1);
                let p = o + d * (-o.y / d.y);
                sum += if d.y < 0.0 && p.x.abs() <= 100.0 && p.z.abs() <= 100.0 {
                    let u = (p.x / 200.0 + 0.5) * CHECKER_REPEATS;
                    let v = (p.z / 200.0 + 0.5) * CHECKER_REPEATS;
                    Vec3::splat(checker(u - u.floor(), v - v.floor()))
                } else {
                    background
                };
            }
            out.push(sum / (k * k) as f32);
        }
    }
    out
}

/// The Cornell box from `../shared/testdata/cornell`: the measured geometry (mm, here metres),
/// Mitsuba 3's RGB reflectances for the walls (white for both blocks, as in the Cornell data),
/// and its area light, 0.5 mm below the ceiling.
fn cornell_box() -> World {
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    let s = 0.001;
    let white = store
        .materials
        .insert(Material::diffuse(Vec3::new(0.885809, 0.698859, 0.666422)));
    let red = store
        .materials
        .insert(Material::diffuse(Vec3::new(0.570068, 0.0430135, 0.0443706)));
    let green = store
        .materials
        .insert(Material::diffuse(Vec3::new(0.105421, 0.37798, 0.076425)));
    let light = store.materials.insert(Material {
        emission: Vec3::new(18.387, 10.9873, 2.75357),
        ..Material::diffuse(Vec3::new(0.936461, 0.740433, 0.705267))
    });
    let quad = |v: [[f32; 3]; 4]| -> Mesh {
        let p: Vec<Vec3> = v.iter().map(|a| Vec3::from(*a) * s).collect();
        Mesh::from_triangles(p, vec![0, 1, 2, 0, 2, 3])
    };
    let add = |mesh: Mesh, m, world: &mut radiant::hecs::World, store: &mut AssetStore| {
        // Orient every face towards the inside of the box (the camera's side).
        let h = store.meshes.insert(mesh);
        world.spawn((Transform::IDENTITY, h, m, Shading::Phong));
    };
    let floor = quad([
        [552.8, 0.0, 0.0],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 559.2],
        [549.6, 0.0, 559.2],
    ]);
    let ceiling = quad([
        [556.0, 548.8, 0.0],
        [556.0, 548.8, 559.2],
        [0.0, 548.8, 559.2],
        [0.0, 548.8, 0.0],
    ]);
    let back = quad([
        [549.6, 0.0, 559.2],
        [0.0, 0.0, 559.2],
        [0.0, 548.8, 559.2],
        [556.0, 548.8, 559.2],
    ]);
    let green_wall = quad([
        [0.0, 0.0, 559.2],
        [0.0, 0.0, 0.0],
        [0.0, 548.8, 0.0],
        [0.0, 548.8, 559.2],
    ]);
    let red_wall = quad([
        [552.8, 0.0, 0.0],
        [549.6, 0.0, 559.2],
        [556.0, 548.8, 559.2],
        [556.0, 548.8, 0.0],
    ]);
    let lamp = quad([
        [343.0, 548.3, 227.0],
        [343.0, 548.3, 332.0],
        [213.0, 548.3, 332.0],
        [213.0, 548.3, 227.0],
    ]);
    add(floor, white, &mut world, &mut store);
    add(ceiling, white, &mut world, &mut store);
    add(back, white, &mut world, &mut store);
    add(green_wall, green, &mut world, &mut store);
    add(red_wall, red, &mut world, &mut store);
    add(lamp, light, &mut world, &mut store);
    // Each face has vertices of its own, so that its normals are the face's: a block is flat
    // shaded (shared corners would bend every face's normals towards its neighbours').
    let block = |top: [[f32; 2]; 4], hgt: f32| -> Mesh {
        let up = |[x, z]: [f32; 2]| Vec3::new(x, hgt, z) * s;
        let down = |[x, z]: [f32; 2]| Vec3::new(x, 0.0, z) * s;
        let mut faces = vec![top.map(up)];
        for i in 0..4 {
            let j = (i + 1) % 4;
            faces.push([up(top[i]), down(top[i]), down(top[j]), up(top[j])]);
        }
        let mut p = Vec::new();
        let mut idx = Vec::new();
        for f in faces {
            let k = p.len() as u32;
            p.extend(f);
            idx.extend([k, k + 1, k + 2, k, k + 2, k + 3]);
        }
        Mesh::from_triangles(p, idx)
    };
    add(
        block(
            [[130.0, 65.0], [82.0, 225.0], [240.0, 272.0], [290.0, 114.0]],
            165.0,
        ),
        white,
        &mut world,
        &mut store,
    );
    add(
        block(
            [
                [423.0, 247.0],
                [265.0, 296.0],
                [314.0, 456.0],
                [472.0, 406.0],
            ],
            330.0,
        ),
        white,
        &mut world,
        &mut store,
    );
    let camera = world.spawn((
        Camera::perspective(39.3077f32.to_radians(), 0.01, 3.0),
        Transform::looking_at(
            Vec3::new(278.0, 273.0, -800.0) * s,
            Vec3::new(278.0, 273.0, -799.0) * s,
            Vec3::Y,
        ),
    ));
    propagate_transforms(&mut world);
    World {
        world,
        store,
        camera,
        background: Some(Vec3::ZERO),
    }
}

/// Glass and mirror spheres on a checker of two diffuse tiles, under a small area light and a
/// point light: refraction, reflection and caustics.
fn glass_and_mirror() -> World {
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    let floor = store.meshes.insert(Mesh::plane(6.0, 6.0, 2));
    let ball = store.meshes.insert(Mesh::icosphere(0.7, 4));
    let lamp = store.meshes.insert(Mesh::plane(0.8, 0.8, 1));
    let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.6)));
    let glass = store.materials.insert(Material::glass(1.5));
    let mirror = store.materials.insert(Material::mirror(Vec3::splat(0.9)));
    let light = store
        .materials
        .insert(Material::emissive(Vec3::splat(12.0)));
    world.spawn((Transform::IDENTITY, floor, grey, Shading::Phong));
    world.spawn((
        Transform::from_translation(Vec3::new(-0.8, 0.7, 0.0)),
        ball,
        glass,
        Shading::RayTraced,
    ));
    world.spawn((
        Transform::from_translation(Vec3::new(0.9, 0.7, -0.6)),
        ball,
        mirror,
        Shading::RayTraced,
    ));
    world.spawn((
        Transform::from_translation(Vec3::new(0.0, 2.6, 0.5))
            .with_rotation(Quat::from_rotation_x(std::f32::consts::PI)),
        lamp,
        light,
        Shading::Unlit,
    ));
    world.spawn((
        PointLight::new(3.0),
        Transform::from_translation(Vec3::new(2.0, 2.0, 2.0)),
    ));
    world.spawn((AmbientLight {
        radiance: Vec3::splat(0.05),
    },));
    let camera = world.spawn((
        Camera::perspective(45f32.to_radians(), 0.05, 50.0),
        Transform::looking_at(Vec3::new(0.0, 1.6, 4.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y),
    ));
    propagate_transforms(&mut world);
    World {
        world,
        store,
        camera,
        background: Some(Vec3::ZERO),
    }
}

fn showcase() -> Result<World, String> {
    let scene = Scene::parse(radiant::SHOWCASE, "showcase.toml").map_err(|e| e.to_string())?;
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    let spawned = store.spawn_scene(&scene, &mut world);
    propagate_transforms(&mut world);
    Ok(World {
        world,
        store,
        camera: spawned.camera.ok_or("the showcase has no camera")?,
        background: scene.background,
    })
}

// ---------------------------------------------------------------------------------------------
// References
// ---------------------------------------------------------------------------------------------

/// Part of every cached reference's name: raised whenever a scene changes, so that no
/// reference of an older scene is read back (2: the Cornell box's blocks got flat normals).
const REFERENCE_VERSION: u32 = 2;

/// The row label of the path tracer's sweep with `sampler`.
fn path_pass(sampler: Sampling) -> String {
    match sampler {
        Sampling::Sobol => "path".into(),
        other => format!("path, {}", other.name()),
    }
}

/// How the path tracer's RMSE fell over the spp sweep with one sampler.
struct PathFit {
    /// The least-squares slope of ln RMSE against ln spp.
    slope: f64,
    /// The RMSE at the most samples.
    last_rmse: f64,
}

/// The least-squares slope of `ln y` against `x`, over points `(x, y)`.
fn log_log_slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let fit: Vec<(f64, f64)> = points.iter().map(|&(x, y)| (x, y.ln())).collect();
    let (mx, my) = (
        fit.iter().map(|p| p.0).sum::<f64>() / n,
        fit.iter().map(|p| p.1).sum::<f64>() / n,
    );
    fit.iter().map(|(x, y)| (x - mx) * (y - my)).sum::<f64>()
        / fit.iter().map(|(x, _)| (x - mx).powi(2)).sum::<f64>()
}

/// A converged path-traced reference of `spp` samples, cached under `cache`, as two independent
/// halves whose difference estimates its own error (the RMSE of the mean ≈ RMSE(h₁ − h₂)/2).
fn path_reference(
    renderer: &mut Renderer,
    w: &World,
    name: &str,
    size: (u32, u32),
    spp: u32,
    cache: &Path,
) -> Result<(Vec<Vec3>, f64), String> {
    let file = cache.join(format!(
        "{name}-{}x{}-{spp}spp-v{REFERENCE_VERSION}.exr",
        size.0, size.1
    ));
    let err_file = file.with_extension("error.txt");
    if let (Ok(img), Ok(err)) = (
        radiant::image::open(&file),
        std::fs::read_to_string(&err_file),
    ) {
        let img = img.into_rgba32f();
        if img.dimensions() == size
            && let Ok(e) = err.trim().parse::<f64>()
        {
            println!(
                "  reference: {} (cached; estimated RMSE {e:.5})",
                file.display()
            );
            return Ok((
                img.pixels()
                    .map(|p| Vec3::new(p.0[0], p.0[1], p.0[2]))
                    .collect(),
                e,
            ));
        }
    }
    let t0 = Instant::now();
    let half = |seed: u64, renderer: &mut Renderer| -> Result<Rgba32FImage, String> {
        let settings = FrameSettings {
            integrator: Integrator::Path,
            backend: Backend::Cpu,
            trace: TraceSettings {
                spp: spp / 2,
                max_depth: 32,
                seed,
                ..TraceSettings::default()
            },
            background: w.background,
            ..FrameSettings::default()
        };
        Ok(renderer
            .render_image(&w.world, &w.store, w.camera, size, &settings, |_, _| {})
            .map_err(|e| e.to_string())?
            .0)
    };
    let a = half(0xa11ce, renderer)?;
    let b = half(0xb0b, renderer)?;
    let mut mean = Rgba32FImage::new(size.0, size.1);
    let (mut se, mut n) = (0.0f64, 0.0f64);
    for ((pa, pb), pm) in a.pixels().zip(b.pixels()).zip(mean.pixels_mut()) {
        for c in 0..3 {
            let d = pa.0[c] as f64 - pb.0[c] as f64;
            se += d * d;
            n += 1.0;
            pm.0[c] = 0.5 * (pa.0[c] + pb.0[c]);
        }
        pm.0[3] = 1.0;
    }
    let est = (se / n).sqrt() / 2.0;
    std::fs::create_dir_all(cache).map_err(|e| e.to_string())?;
    radiant::output::save(&mean, &file, Default::default()).map_err(|e| e.to_string())?;
    std::fs::write(&err_file, format!("{est}\n")).map_err(|e| e.to_string())?;
    println!(
        "  reference: {} ({spp} spp in {:.1} s; estimated RMSE {est:.5})",
        file.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok((
        mean.pixels()
            .map(|p| Vec3::new(p.0[0], p.0[1], p.0[2]))
            .collect(),
        est,
    ))
}

// ---------------------------------------------------------------------------------------------
// The benchmark
// ---------------------------------------------------------------------------------------------

/// Sweeps every pass over its knob, writes `accuracy.csv`, `accuracy.md` and the plots, and
/// fails if the error orderings or the path tracer's convergence rate do not hold.
pub fn run(opts: &Options) -> Result<(), String> {
    let start = Instant::now();
    std::fs::create_dir_all(&opts.out).map_err(|e| format!("{}: {e}", opts.out.display()))?;
    let cache = opts.out.join("cache");
    let mut gpu =
        Renderer::headless().map_err(|e| format!("{e}: the raster sweeps need a GPU adapter"))?;
    let adapter = gpu
        .context()
        .map(|c| c.adapter.to_string())
        .unwrap_or_default();
    let mut cpu = Renderer::cpu_only();
    println!(
        "adapter: {adapter}; CPU: {} threads",
        radiant::crates::trace::rayon_threads()
    );
    let frames = 5;
    let mut rows: Vec<Row> = Vec::new();
    // Each forces its frequency, and Blinn-Phong its lobe too.
    let raster_models = [
        ShadingModel::of(Shading::Flat),
        ShadingModel::of(Shading::Gouraud),
        ShadingModel::of(Shading::Phong),
        ShadingModel::BLINN_PHONG,
    ];

    // 1. Local shading: raster models against tessellation and MSAA, on a sphere under each
    //    light type, against the analytic sphere.
    let size = if opts.quick { (64, 64) } else { (160, 160) };
    let levels: &[u32] = if opts.quick {
        &[0, 1, 2, 4]
    } else {
        &[0, 1, 2, 3, 4, 5, 6]
    };
    let material = Material {
        ka: Vec3::new(0.6, 0.3, 0.2),
        ..Material::phong(Vec3::new(0.6, 0.3, 0.2), Vec3::splat(0.3), 40.0)
    };
    // The Phong-family sphere under each light type, and a gold sphere of the glTF BRDF
    // (metallic 1, roughness 0.3) under the point light, whose lobe no model can force.
    let gold = Material::metallic_roughness(Vec3::new(1.0, 0.766, 0.336), 1.0, 0.3);
    // And the shipped measured table, a tabulation of gold of roughness 0.5, against the
    // analytic BRDF it tabulates: its error is the table's interpolation.
    let table =
        MeasuredBrdf::from_merl(SHIPPED_TABLE).map_err(|e| format!("the shipped table: {e}"))?;
    let gold_05 = Material::metallic_roughness(Vec3::new(1.0, 0.71, 0.29), 1.0, 0.5);
    let cases = [
        (LightType::Point, material, None, "sphere, point light"),
        (LightType::Spot, material, None, "sphere, spot light"),
        (
            LightType::Directional,
            material,
            None,
            "sphere, directional light",
        ),
        (
            LightType::Point,
            gold,
            None,
            "gold sphere, gltf brdf, point light",
        ),
        (
            LightType::Point,
            gold_05,
            Some(&table),
            "measured gold sphere, point light",
        ),
    ];
    for (light, material, table, name) in cases {
        let name = name.to_string();
        let models: &[ShadingModel] = match (material.brdf, table) {
            (radiant::Brdf::Empirical, None) => &raster_models,
            _ => &raster_models[..3],
        };
        println!("{name}");
        // Each model against the exact sphere under its own lobe: Blinn-Phong's highlight is a
        // different function, not an error of Phong's.
        let exact = sphere_scene(light, 0, Quat::IDENTITY, (material, table), true);
        let reference = |lobe| sphere_reference(&exact, &material, lobe, size);
        let references = [reference(Lobe::Phong), reference(Lobe::BlinnPhong)];
        for &level in levels {
            let w = sphere_scene(light, level, Quat::IDENTITY, (material, table), false);
            for &model in models {
                let reference = &references[(model.lobe == Some(Lobe::BlinnPhong)) as usize];
                for msaa in [false, true] {
                    let settings = FrameSettings {
                        force: Some(model.shading),
                        force_lobe: model.lobe,
                        msaa,
                        ..FrameSettings::default()
                    };
                    let (img, time) = time_render(&mut gpu, &w, size, &settings, frames, true)?;
                    let (rmse, relmse, max) = errors(&img, reference);
                    rows.push(Row {
                        scene: name.clone(),
                        pass: model.name().into(),
                        knob: "icosphere level".into(),
                        value: level as f64,
                        msaa,
                        time,
                        rmse,
                        relmse,
                        max,
                    });
                }
            }
        }
        // The tracer's own evaluation (Whitted on the analytic sphere) as the exact end.
        let w = sphere_scene(light, 0, Quat::IDENTITY, (material, table), true);
        let settings = FrameSettings {
            force: Some(Shading::Phong),
            backend: Backend::Cpu,
            ..FrameSettings::default()
        };
        let (img, time) = time_render(&mut cpu, &w, size, &settings, frames, false)?;
        let (rmse, relmse, max) = errors(&img, &references[0]);
        rows.push(Row {
            scene: name.clone(),
            pass: "cpu phong (analytic sphere)".into(),
            knob: "-".into(),
            value: 0.0,
            msaa: false,
            time,
            rmse,
            relmse,
            max,
        });
    }

    // 2. The coarse sphere of the textbook's comparison: icosphere level 1, e = 100, errors
    //    averaged over 8 orientations (where the highlight falls decides Gouraud's error).
    println!("coarse sphere (icosphere level 1, e = 100, 8 orientations)");
    let coarse_material = Material::phong(Vec3::new(0.6, 0.3, 0.2), Vec3::splat(0.1), 100.0);
    let coarse_size = (96, 96);
    let mut coarse: BTreeMap<&str, (f64, f64, f64, Duration)> = BTreeMap::new();
    for k in 0..8 {
        let k = k as f32;
        let rotation = Quat::from_euler(radiant::glam::EulerRot::XYZ, k * 0.7, k * 1.3, k * 0.4);
        let reference = sphere_reference(
            &sphere_scene(
                LightType::Directional,
                0,
                rotation,
                (coarse_material, None),
                true,
            ),
            &coarse_material,
            Lobe::Phong,
            coarse_size,
        );
        let w = sphere_scene(
            LightType::Directional,
            1,
            rotation,
            (coarse_material, None),
            false,
        );
        for model in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
            let settings = FrameSettings {
                force: Some(model),
                ..FrameSettings::default()
            };
            let (img, time) = time_render(&mut gpu, &w, coarse_size, &settings, frames, true)?;
            let (rmse, relmse, max) = errors(&img, &reference);
            let e = coarse.entry(model.name()).or_default();
            e.0 += rmse / 8.0;
            e.1 += relmse / 8.0;
            e.2 += max / 8.0;
            e.3 += time / 8;
        }
    }
    for (model, (rmse, relmse, max, time)) in &coarse {
        rows.push(Row {
            scene: "coarse sphere".into(),
            pass: (*model).into(),
            knob: "icosphere level".into(),
            value: 1.0,
            msaa: false,
            time: *time,
            rmse: *rmse,
            relmse: *relmse,
            max: *max,
        });
    }

    // 3. Global illumination: the path tracer against spp, Whitted against depth, and the
    //    raster models, against a converged path-traced reference.
    let gi_size = if opts.quick { (40, 30) } else { (128, 96) };
    let spps: &[u32] = if opts.quick {
        &[1, 4, 16, 64, 256]
    } else {
        &[1, 4, 16, 64, 256, 1024, 4096]
    };
    let depths: &[u32] = if opts.quick {
        &[1, 2, 4]
    } else {
        &[1, 2, 3, 4, 6, 8]
    };
    // The reference has 16 384 spp in both modes; --quick makes it cheap by its size.
    let reference_spp = 16384;
    let mut slopes = Vec::new();
    let mut radiosity_table = Vec::new();
    for (name, mut w) in [
        ("cornell box", cornell_box()),
        ("glass and mirror", glass_and_mirror()),
        ("showcase", showcase()?),
    ] {
        println!("{name}");
        let (reference, ref_err) = path_reference(
            &mut cpu,
            &w,
            &name.replace(' ', "-"),
            gi_size,
            reference_spp,
            &cache,
        )?;
        // The default sampler (Sobol) as "path", and independent numbers beside it.
        let mut fits = [Vec::new(), Vec::new()];
        for (fit, sampler) in fits
            .iter_mut()
            .zip([Sampling::Sobol, Sampling::Independent])
        {
            for &spp in spps {
                let settings = FrameSettings {
                    integrator: Integrator::Path,
                    backend: Backend::Cpu,
                    trace: TraceSettings {
                        spp,
                        max_depth: 32,
                        seed: 7,
                        sampler,
                        ..TraceSettings::default()
                    },
                    background: w.background,
                    ..FrameSettings::default()
                };
                let (img, time) = time_render(&mut cpu, &w, gi_size, &settings, frames, false)?;
                let (rmse, relmse, max) = errors(&img, &reference);
                fit.push(((spp as f64).ln(), rmse));
                rows.push(Row {
                    scene: name.into(),
                    pass: path_pass(sampler),
                    knob: "spp".into(),
                    value: spp as f64,
                    msaa: false,
                    time,
                    rmse,
                    relmse,
                    max,
                });
            }
        }
        let [sobol, independent] = fits.map(|fit| PathFit {
            slope: log_log_slope(&fit),
            last_rmse: fit.last().map_or(f64::NAN, |p| p.1),
        });
        println!(
            "  path tracer: log-log slope of RMSE against spp {:.3} with Sobol points, {:.3} with independent numbers (expected −0.5 to −1 and −0.5); RMSE at {} spp {:.5} and {:.5}; reference error {ref_err:.5}",
            sobol.slope,
            independent.slope,
            spps.last().copied().unwrap_or(0),
            sobol.last_rmse,
            independent.last_rmse
        );
        slopes.push((name, sobol, independent));
        for &depth in depths {
            let settings = FrameSettings {
                force: Some(Shading::RayTraced),
                backend: Backend::Cpu,
                trace: TraceSettings {
                    max_depth: depth,
                    ..TraceSettings::default()
                },
                background: w.background,
                ..FrameSettings::default()
            };
            let (img, time) = time_render(&mut cpu, &w, gi_size, &settings, frames, false)?;
            let (rmse, relmse, max) = errors(&img, &reference);
            rows.push(Row {
                scene: name.into(),
                pass: "whitted".into(),
                knob: "max depth".into(),
                value: depth as f64,
                msaa: false,
                time,
                rmse,
                relmse,
                max,
            });
        }
        for model in raster_models {
            for msaa in [false, true] {
                let settings = FrameSettings {
                    force: Some(model.shading),
                    force_lobe: model.lobe,
                    msaa,
                    background: w.background,
                    ..FrameSettings::default()
                };
                let (img, time) = time_render(&mut gpu, &w, gi_size, &settings, frames, true)?;
                let (rmse, relmse, max) = errors(&img, &reference);
                rows.push(Row {
                    scene: name.into(),
                    pass: model.name().into(),
                    knob: "-".into(),
                    value: 0.0,
                    msaa,
                    time,
                    rmse,
                    relmse,
                    max,
                });
            }
        }
        if name == "cornell box" {
            let sizes: &[f32] = if opts.quick {
                &[8.0, 16.0]
            } else {
                &[6.0, 8.0, 12.0, 16.0, 24.0, 32.0]
            };
            for &per_side in sizes {
                let (solved, kept, line, img) = radiosity_rows(
                    &mut gpu,
                    &mut w,
                    (name, gi_size, frames),
                    per_side,
                    &reference,
                )?;
                let path_then = error_at_time(&rows, name, "path", solved.time);
                println!(
                    "  radiosity, elements of 1/{per_side} of the scene: RMSE {:.5} after {:.1} ms (solve and frame), {:.2} ms a frame after; the path tracer at that time: {}",
                    solved.rmse,
                    solved.time.as_secs_f64() * 1e3,
                    kept.time.as_secs_f64() * 1e3,
                    path_then.map_or("outside its measured range".into(), |e| format!(
                        "RMSE {e:.5} ({})",
                        if e > solved.rmse {
                            "radiosity is closer"
                        } else {
                            "the path tracer is closer"
                        }
                    ))
                );
                radiosity_table.push(line);
                rows.push(solved);
                rows.push(kept);
                if Some(&per_side) == sizes.last() {
                    save_pair(&img, &reference, gi_size, &opts.out, "cornell-box")?;
                }
            }
        }
    }
    write_radiosity_table(&radiosity_table, &opts.out)?;

    // 4. Texture mapping: a checker plane receding to the horizon, against the checker
    //    box-filtered over each pixel, for every pass.
    let checker_size = if opts.quick { (80, 60) } else { (160, 120) };
    println!("receding checker");
    let w = receding_checker();
    let reference = checker_reference(&w, checker_size, if opts.quick { 8 } else { 16 });
    let mut checker_row = |pass: &str, knob: &str, value: f64, msaa, (img, time)| {
        let (rmse, relmse, max) = errors(&img, &reference);
        rows.push(Row {
            scene: "receding checker, textured".into(),
            pass: pass.into(),
            knob: knob.into(),
            value,
            msaa,
            time,
            rmse,
            relmse,
            max,
        });
    };
    for model in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
        for msaa in [false, true] {
            let settings = FrameSettings {
                force: Some(model),
                msaa,
                background: w.background,
                ..FrameSettings::default()
            };
            let out = time_render(&mut gpu, &w, checker_size, &settings, frames, true)?;
            checker_row(model.name(), "-", 0.0, msaa, out);
        }
    }
    let whitted = FrameSettings {
        force: Some(Shading::RayTraced),
        backend: Backend::Cpu,
        trace: TraceSettings {
            max_depth: 1,
            ..TraceSettings::default()
        },
        background: w.background,
        ..FrameSettings::default()
    };
    let out = time_render(&mut cpu, &w, checker_size, &whitted, frames, false)?;
    checker_row("whitted (ray cones)", "max depth", 1.0, false, out);
    for &spp in &spps[..spps.len().min(5)] {
        let settings = FrameSettings {
            integrator: Integrator::Path,
            backend: Backend::Cpu,
            trace: TraceSettings {
                spp,
                max_depth: 2,
                seed: 7,
                ..TraceSettings::default()
            },
            background: w.background,
            ..FrameSettings::default()
        };
        let out = time_render(&mut cpu, &w, checker_size, &settings, frames, false)?;
        checker_row("path", "spp", spp as f64, false, out);
    }

    write_outputs(&rows, &opts.out)?;

    // The orderings the engine promises.
    let c = |m: &str| coarse[m];
    println!(
        "coarse sphere, e = 100: RMSE flat {:.5} > Gouraud {:.5} > Phong {:.5}; relMSE flat {:.5} > Gouraud {:.5} > Phong {:.5}",
        c("flat").0,
        c("gouraud").0,
        c("phong").0,
        c("flat").1,
        c("gouraud").1,
        c("phong").1
    );
    let mut failures = Vec::new();
    if !(c("flat").0 > c("gouraud").0 && c("gouraud").0 > c("phong").0) {
        failures
            .push("RMSE on the coarse sphere is not ordered flat > Gouraud > Phong".to_string());
    }
    if !(c("flat").1 > c("gouraud").1 && c("gouraud").1 > c("phong").1) {
        failures
            .push("relMSE on the coarse sphere is not ordered flat > Gouraud > Phong".to_string());
    }
    for (scene, sobol, independent) in &slopes {
        // Independent samples: the Monte Carlo rate, N^-1/2.
        if !(-0.7..=-0.3).contains(&independent.slope) {
            failures.push(format!(
                "{scene}: the path tracer's RMSE with independent numbers falls with slope {:.3}, not about −0.5",
                independent.slope
            ));
        }
        // Scrambled nets: at least that rate, and at most N^-1 (smooth integrands; a
        // discontinuous one in two dimensions gets N^-3/4), and less error at the most samples.
        if !(-1.1..=-0.4).contains(&sobol.slope) || sobol.last_rmse >= independent.last_rmse {
            failures.push(format!(
                "{scene}: with Sobol points the path tracer's RMSE falls with slope {:.3} (expected −0.5 to −1) to {:.5} (independent numbers: {:.5})",
                sobol.slope, sobol.last_rmse, independent.last_rmse
            ));
        }
    }
    println!("total time {:.1} s", start.elapsed().as_secs_f64());
    if failures.is_empty() {
        Ok(())
    } else {
        Err(failures.join("; "))
    }
}

/// Samples per pixel side of the radiosity rows' display (each with 4× MSAA).
const SS: u32 = 8;

/// Radiosity on `w` with elements of `1/per_side` of the scene's size (patches three times
/// larger): solved, then shown by the GPU's radiosity pass with 4× MSAA at [`SS`] times the
/// size, box-filtered down (256 samples a pixel, as the path-traced reference is filtered:
/// with 4 the lamp's edge pixels alone held the RMSE at 0.09), against `reference`.
/// Two rows, the first timed with its solve and the second (the solution kept) without, and
/// a line for the table of what the solve held.
fn radiosity_rows(
    gpu: &mut Renderer,
    w: &mut World,
    (scene, size, frames): (&str, (u32, u32), usize),
    per_side: f32,
    reference: &[Vec3],
) -> Result<(Row, Row, String, Rgba32FImage), String> {
    let settings = FrameSettings {
        force: Some(Shading::Radiosity),
        msaa: true,
        background: w.background,
        ..FrameSettings::default()
    };
    gpu.set_radiosity_settings(RadiositySettings {
        element_size: 1.0 / per_side,
        patch_size: (3.0 / per_side).min(0.25),
        ..RadiositySettings::default()
    });
    let report = gpu.bake(&mut w.world, &mut w.store, &settings, |_| {});
    let (img, frame) = time_render(gpu, w, (size.0 * SS, size.1 * SS), &settings, frames, true)?;
    let img = downsample(&img, SS);
    let (rmse, relmse, max) = errors(&img, reference);
    let row = |pass: &str, time| Row {
        scene: scene.into(),
        pass: pass.into(),
        knob: "elements".into(),
        value: report.elements as f64,
        msaa: true,
        time,
        rmse,
        relmse,
        max,
    };
    let line = format!(
        "| 1/{per_side} | {} | {} | {} | {} | {:.2} | {:.3} | {:.1} | {:.2} | {:.5} |",
        report.patches,
        report.elements,
        report.shots,
        report.rays,
        report.unshot * 100.0,
        report.time.as_secs_f64(),
        report.memory_bytes as f64 / 1e6,
        frame.as_secs_f64() * 1e3,
        rmse
    );
    Ok((
        row("radiosity, solved", report.time + frame),
        row("radiosity, kept", frame),
        line,
        img,
    ))
}

/// Writes `<name>-radiosity.png` (`img`) and `<name>-reference.png` (the path-traced
/// reference) under `out`, tone-mapped alike, for the README.
fn save_pair(
    img: &Rgba32FImage,
    reference: &[Vec3],
    (w, h): (u32, u32),
    out: &Path,
    name: &str,
) -> Result<(), String> {
    let mut r = Rgba32FImage::new(w, h);
    for (p, v) in r.pixels_mut().zip(reference) {
        p.0 = [v.x, v.y, v.z, 1.0];
    }
    for (image, what) in [(img, "radiosity"), (&r, "reference")] {
        let file = out.join(format!("{name}-{what}.png"));
        radiant::output::save(image, &file, radiant::Exposure::default())
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// The error `pass` reaches on `scene` at `time`, read off its measured rows by log-log
/// interpolation; `None` outside their range.
fn error_at_time(rows: &[Row], scene: &str, pass: &str, time: Duration) -> Option<f64> {
    let mut pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.scene == scene && r.pass == pass)
        .map(|r| (r.time.as_secs_f64().ln(), r.rmse.ln()))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let t = time.as_secs_f64().ln();
    pts.windows(2).find_map(|w| {
        let ((t0, e0), (t1, e1)) = (w[0], w[1]);
        (t0 <= t && t <= t1 && t1 > t0).then(|| (e0 + (e1 - e0) * (t - t0) / (t1 - t0)).exp())
    })
}

/// Writes `radiosity.md`: what each radiosity solve held and cost.
fn write_radiosity_table(lines: &[String], out: &Path) -> Result<(), String> {
    if lines.is_empty() {
        return Ok(());
    }
    let mut text = String::from(
        "| element size | patches | elements | shots | rays | unshot (%) | solve (s) | memory (MB) | frame (ms) | RMSE |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for l in lines {
        text.push_str(l);
        text.push('\n');
    }
    let file = out.join("radiosity.md");
    std::fs::write(&file, text).map_err(|e| format!("{}: {e}", file.display()))
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Splits one CSV line into fields, honouring quotes (`""` inside quotes is a quote).
fn csv_split(line: &str) -> Vec<String> {
    let mut fields = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                fields.last_mut().expect("one field").push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => fields.push(String::new()),
            (c, _) => fields.last_mut().expect("one field").push(c),
        }
    }
    fields
}

/// Reads the rows back from an `accuracy.csv` this command wrote.
fn read_csv(file: &Path) -> Result<Vec<Row>, String> {
    let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let bad = |what: &str| format!("{}:{}: {what}", file.display(), i + 1);
        let f = csv_split(line);
        if f.len() != 9 {
            return Err(bad(&format!("expected 9 fields, found {}", f.len())));
        }
        let num = |k: usize| -> Result<f64, String> {
            f[k].parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| bad(&format!("field {} is not a number: {:?}", k + 1, f[k])))
        };
        rows.push(Row {
            scene: f[0].clone(),
            pass: f[1].clone(),
            knob: f[2].clone(),
            value: num(3)?,
            msaa: f[4] == "true",
            time: Duration::from_secs_f64(num(5)? / 1e3),
            rmse: num(6)?,
            relmse: num(7)?,
            max: num(8)?,
        });
    }
    if rows.is_empty() {
        return Err(format!("{}: no rows", file.display()));
    }
    Ok(rows)
}

/// Writes accuracy.csv, accuracy.md and one plot per scene under `out`.
fn write_outputs(rows: &[Row], out: &Path) -> Result<(), String> {
    let csv = out.join("accuracy.csv");
    let mut text = String::from("scene,pass,knob,value,msaa,time_ms,rmse,relmse,max_error\n");
    for r in rows {
        text.push_str(&format!(
            "{},{},{},{},{},{:.4},{:.6e},{:.6e},{:.6e}\n",
            csv_field(&r.scene),
            csv_field(&r.pass),
            csv_field(&r.knob),
            r.value,
            r.msaa,
            r.time.as_secs_f64() * 1e3,
            r.rmse,
            r.relmse,
            r.max
        ));
    }
    std::fs::write(&csv, text).map_err(|e| format!("{}: {e}", csv.display()))?;
    let md = out.join("accuracy.md");
    let mut table = String::from(
        "| scene | pass | knob | value | MSAA | time (ms) | RMSE | relMSE | max |\n|---|---|---|---:|---|---:|---:|---:|---:|\n",
    );
    for r in rows {
        table.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.2} | {:.5} | {:.5} | {:.4} |\n",
            r.scene,
            r.pass,
            r.knob,
            r.value,
            if r.msaa { "4×" } else { "-" },
            r.time.as_secs_f64() * 1e3,
            r.rmse,
            r.relmse,
            r.max
        ));
    }
    std::fs::write(&md, &table).map_err(|e| format!("{}: {e}", md.display()))?;
    let mut scenes: Vec<&str> = Vec::new();
    for r in rows {
        if !scenes.contains(&r.scene.as_str()) {
            scenes.push(&r.scene);
        }
    }
    let font = load_font();
    for scene in &scenes {
        let file = out.join(format!(
            "{}.png",
            scene.replace([' ', ','], "-").replace("--", "-")
        ));
        plot(
            &file,
            scene,
            rows.iter().filter(|r| r.scene == *scene),
            font,
        )?;
    }
    println!(
        "\nwrote {}, {} and {} plots in {}",
        csv.display(),
        md.display(),
        scenes.len(),
        out.display()
    );
    Ok(())
}

/// `--replot`: the table and plots again from `accuracy.csv`, without measuring.
pub fn replot(out: &Path) -> Result<(), String> {
    let rows = read_csv(&out.join("accuracy.csv"))?;
    write_outputs(&rows, out)
}

/// DejaVu Sans from the system, for the plots' text; without it the plots have no labels.
fn load_font() -> bool {
    for p in [
        "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/TTF/DejaVuSans.ttf",
        "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    ] {
        if let Ok(bytes) = std::fs::read(p) {
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font(
                "sans-serif",
                plotters::style::FontStyle::Normal,
                bytes,
            )
            .is_ok()
            {
                return true;
            }
        }
    }
    eprintln!(
        "warning: DejaVu Sans was not found (package fonts-dejavu-core); the plots have no text"
    );
    false
}

/// A tick label with at most three significant digits (a log axis's ticks are not round in
/// binary).
fn tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if !(1e-3..1e5).contains(&v.abs()) {
        return format!("{v:.0e}");
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The 1-2-5 values of each decade that fall in `(lo, hi)`: a log axis's ticks.
fn ticks_125((lo, hi): (f64, f64)) -> Vec<f64> {
    let mut out = Vec::new();
    let mut decade = 10f64.powi(lo.max(1e-12).log10().floor() as i32);
    while decade <= hi {
        for m in [1.0, 2.0, 5.0] {
            let v = m * decade;
            if v >= lo && v <= hi {
                out.push(v);
            }
        }
        decade *= 10.0;
    }
    out
}

/// Error (RMSE) against time, log-log, one colour per pass, each pass's Pareto front drawn as a
/// line through its non-dominated points.
fn plot<'a>(
    file: &Path,
    title: &str,
    rows: impl Iterator<Item = &'a Row>,
    font: bool,
) -> Result<(), String> {
    use plotters::prelude::*;
    let rows: Vec<&Row> = rows.collect();
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", file.display());
    let (mut t0, mut t1, mut e0, mut e1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for r in &rows {
        let t = r.time.as_secs_f64() * 1e3;
        t0 = t0.min(t);
        t1 = t1.max(t);
        e0 = e0.min(r.rmse.max(1e-6));
        e1 = e1.max(r.rmse.max(1e-6));
    }
    let root = BitMapBackend::new(file, (1000, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    // The legend gets its own column, so it never covers a point.
    let (chart_area, legend_area) = root.split_horizontally(790);
    let mut builder = ChartBuilder::on(&chart_area);
    builder.margin(20);
    if font {
        builder
            .caption(
                format!("{title}: RMSE against frame time"),
                ("sans-serif", 22),
            )
            .x_label_area_size(45)
            .y_label_area_size(70);
    }
    let (x, y) = ((t0 * 0.7, t1 * 1.4), (e0 * 0.7, e1 * 1.4));
    let mut chart = builder
        .build_cartesian_2d(
            (x.0..x.1).log_scale().with_key_points(ticks_125(x)),
            (y.0..y.1).log_scale().with_key_points(ticks_125(y)),
        )
        .map_err(|e| err(&e))?;
    let mut mesh = chart.configure_mesh();
    if font {
        mesh.x_desc("time (ms, median)")
            .y_desc("RMSE (linear radiance)")
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v));
    } else {
        mesh.disable_x_axis().disable_y_axis();
    }
    mesh.draw().map_err(|e| err(&e))?;
    let mut passes: Vec<String> = Vec::new();
    for r in &rows {
        let p = if r.msaa {
            format!("{} + MSAA", r.pass)
        } else {
            r.pass.clone()
        };
        if !passes.contains(&p) {
            passes.push(p);
        }
    }
    for (i, pass) in passes.iter().enumerate() {
        // Ten distinguishable colours (Tableau 10), then plotters' palette.
        const COLOURS: [(u8, u8, u8); 10] = [
            (31, 119, 180),
            (255, 127, 14),
            (44, 160, 44),
            (214, 39, 40),
            (148, 103, 189),
            (140, 86, 75),
            (227, 119, 194),
            (127, 127, 127),
            (188, 189, 34),
            (23, 190, 207),
        ];
        let colour = COLOURS
            .get(i)
            .map_or(Palette99::pick(i).to_rgba(), |&(r, g, b)| {
                RGBColor(r, g, b).to_rgba()
            });
        let mut pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| {
                &(if r.msaa {
                    format!("{} + MSAA", r.pass)
                } else {
                    r.pass.clone()
                }) == pass
            })
            .map(|r| (r.time.as_secs_f64() * 1e3, r.rmse.max(1e-6)))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        // Pareto front: points no faster point beats in error.
        let mut front = Vec::new();
        let mut best = f64::MAX;
        for p in &pts {
            if p.1 < best {
                best = p.1;
                front.push(*p);
            }
        }
        chart
            .draw_series(pts.iter().map(|p| Circle::new(*p, 3, colour.filled())))
            .map_err(|e| err(&e))?;
        chart
            .draw_series(LineSeries::new(front, colour.stroke_width(2)))
            .map_err(|e| err(&e))?;
        let y = 70 + 24 * i as i32;
        legend_area
            .draw(&PathElement::new(
                vec![(0, y), (22, y)],
                colour.stroke_width(3),
            ))
            .map_err(|e| err(&e))?;
        if font {
            legend_area
                .draw(&Text::new(
                    pass.clone(),
                    (30, y - 8),
                    ("sans-serif", 15).into_font(),
                ))
                .map_err(|e| err(&e))?;
        }
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip_keeps_commas_and_quotes() {
        let row = Row {
            scene: "sphere, point light".into(),
            pass: "say \"cheese\"".into(),
            knob: "spp".into(),
            value: 16.0,
            msaa: true,
            time: Duration::from_micros(1500),
            rmse: 0.25,
            relmse: 0.125,
            max: 2.0,
        };
        let dir = std::env::temp_dir().join(format!("radiant-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        write_outputs(std::slice::from_ref(&row), &dir).unwrap();
        let back = read_csv(&dir.join("accuracy.csv")).unwrap();
        assert_eq!(back.len(), 1);
        let b = &back[0];
        assert_eq!(
            (b.scene.as_str(), b.pass.as_str()),
            ("sphere, point light", "say \"cheese\"")
        );
        assert_eq!(
            (b.value, b.msaa, b.rmse, b.relmse, b.max),
            (16.0, true, 0.25, 0.125, 2.0)
        );
        assert!((b.time.as_secs_f64() - 0.0015).abs() < 1e-9);
        assert!(dir.join("sphere-point-light.png").is_file());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_damaged_csv_is_an_error_naming_the_line() {
        let dir = std::env::temp_dir().join(format!("radiant-csv-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("accuracy.csv");
        std::fs::write(&file, "header\na,b,c,1,false,NaN,1,1,1\n").unwrap();
        let err = read_csv(&file).err().unwrap();
        assert!(
            err.contains("accuracy.csv:2: field 6 is not a number"),
            "{err}"
        );
        std::fs::write(&file, "header\na,b\n").unwrap();
        let err = read_csv(&file).err().unwrap();
        assert!(
            err.contains("accuracy.csv:2: expected 9 fields, found 2"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
