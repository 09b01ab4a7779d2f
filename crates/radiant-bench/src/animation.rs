//! `radiant bench animation`: skinned characters playing their own clips, at 1, 10 and 100
//! instances, with the frame split into its stages: sampling the clips, propagating the
//! transforms, posing the skinned vertices (on the CPU, in parallel), and the renderer (its
//! raster passes' GPU time, and with one instance ray-traced, the tracer and its BVH builds
//! and refits); then refit against rebuild for one character over many frames.
//!
//! Each character is a tube of 10 200 vertices bound to a chain of 30 joints, each vertex to
//! the two joints nearest it; three clips bend the chain with different amplitudes and
//! periods, and instance `i` plays clip `i mod 3` from its own phase.

use std::f32::consts::TAU;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use radiant::animation::{
    AnimationClip, AnimationClips, AnimationPlayer, AnimationTargets, Channel, Interpolation,
    Property, animate,
};
use radiant::glam::{Mat4, Quat, Vec2, Vec3};
use radiant::hecs::{Entity, World};
use radiant::pose::{Influences, PosedMesh, Skin, pose_meshes, pose_on_cpu, update_pose_inputs};
use radiant_trace::ray::Ray;
use radiant_trace::sampling::Rng;
use radiant_trace::triangle::{REFIT_COST_LIMIT, RayPrep, TriangleBlas};

use radiant::{
    AssetStore, Camera, DirectionalLight, FrameSettings, GpuContext, Material, Mesh, Parent,
    Renderer, Shading, Transform, propagate_transforms,
};

use crate::median;

/// Options of `bench animation`.
pub struct Options {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Timed frames per row (after one untimed frame); medians reported.
    pub frames: usize,
    /// Instance counts, one row (and one with a ray-traced instance) each.
    pub counts: Vec<usize>,
    /// Frames of the refit-against-rebuild study.
    pub refit_frames: usize,
    /// Where to write `animation.md`.
    pub out: PathBuf,
}

/// Joints in each character's chain.
pub const JOINTS: usize = 30;
/// Rings and sides of each character's tube: 204 × 50 = 10 200 vertices.
const RINGS: usize = 204;
const SIDES: usize = 50;
const HEIGHT: f32 = 3.0;

/// The tube, its influences and the joints' inverse bind matrices (joint `j` at height
/// `j·HEIGHT/JOINTS`).
fn character() -> (Mesh, Influences, Vec<Mat4>) {
    let mut mesh = Mesh::default();
    let mut joints = Vec::new();
    let mut weights = Vec::new();
    let step = HEIGHT / JOINTS as f32;
    for r in 0..RINGS {
        let y = HEIGHT * r as f32 / (RINGS - 1) as f32;
        // The two joints around y, weighted by distance.
        let f = (y / step).min((JOINTS - 1) as f32 - 1e-4);
        let j = f.floor() as usize;
        let t = f - j as f32;
        for s in 0..SIDES {
            let a = TAU * s as f32 / SIDES as f32;
            let n = Vec3::new(a.cos(), 0.0, a.sin());
            mesh.positions.push(n * 0.15 + Vec3::Y * y);
            mesh.normals.push(n);
            mesh.uvs
                .push(Vec2::new(s as f32 / SIDES as f32, r as f32 / RINGS as f32));
            joints.extend([j as u16, (j + 1) as u16]);
            weights.extend([1.0 - t, t]);
        }
    }
    for r in 0..RINGS - 1 {
        for s in 0..SIDES {
            let (a, b) = (r * SIDES + s, r * SIDES + (s + 1) % SIDES);
            let (c, d) = (a + SIDES, b + SIDES);
            mesh.indices.extend([a, c, b, b, c, d].map(|i| i as u32));
        }
    }
    let ibm = (0..JOINTS)
        .map(|j| Mat4::from_translation(Vec3::Y * -(j as f32 * step)))
        .collect();
    (
        mesh,
        Influences {
            per_vertex: 2,
            joints,
            weights,
        },
        ibm,
    )
}

/// Three clips bending every joint about z (nine LINEAR rotation keys over a period each).
fn clips() -> Result<Vec<AnimationClip>, String> {
    let mut out = Vec::new();
    for (c, (amplitude, period)) in [(0.08f32, 2.0f32), (0.15, 1.2), (0.04, 3.0)]
        .into_iter()
        .enumerate()
    {
        let mut channels = Vec::new();
        for j in 1..JOINTS {
            let times: Vec<f32> = (0..9).map(|k| period * k as f32 / 8.0).collect();
            let values: Vec<f32> = times
                .iter()
                .flat_map(|t| {
                    let phase = TAU * t / period + j as f32 * 0.3;
                    Quat::from_rotation_z(amplitude * phase.sin()).to_array()
                })
                .collect();
            channels.push(
                Channel::new(
                    j as u32,
                    Property::Rotation,
                    Interpolation::Linear,
                    times,
                    values,
                )
                .map_err(|e| e.to_string())?,
            );
        }
        out.push(AnimationClip {
            name: Some(format!("bend{c}")),
            channels,
        });
    }
    Ok(out)
}

/// A world of `count` characters on a grid, each playing its own clip; instance 0
/// ray-traced if `traced`.
fn world(count: usize, traced: bool) -> Result<(World, AssetStore, Entity), String> {
    let (mesh, influences, ibm) = character();
    let rest = Arc::new(mesh);
    let influences = Arc::new(influences);
    let ibm: Arc<[Mat4]> = Arc::from(ibm);
    let clips = AnimationClips(Arc::from(clips()?));
    let mut world = World::new();
    let mut store = AssetStore::new();
    let material = store.materials.insert(Material::phong(
        Vec3::new(0.7, 0.35, 0.2),
        Vec3::splat(0.3),
        30.0,
    ));
    let side = (count as f32).sqrt().ceil() as usize;
    for i in 0..count {
        let at = Vec3::new((i % side) as f32, 0.0, (i / side) as f32) * 1.2;
        let root = world.spawn((Transform::from_translation(at),));
        let mut joint_entities = Vec::with_capacity(JOINTS);
        let mut targets = Vec::with_capacity(JOINTS);
        let step = HEIGHT / JOINTS as f32;
        for j in 0..JOINTS {
            let parent = if j == 0 { root } else { joint_entities[j - 1] };
            let local = Transform::from_translation(Vec3::Y * if j == 0 { 0.0 } else { step });
            let e = world.spawn((local, Parent(parent)));
            joint_entities.push(e);
            targets.push(Some((e, local)));
        }
        let posed = store.meshes.insert((*rest).clone());
        let shading = if traced && i == 0 {
            Shading::RayTraced
        } else {
            Shading::Phong
        };
        world.spawn((
            Transform::IDENTITY,
            Parent(root),
            posed,
            material,
            shading,
            PosedMesh::new(
                rest.clone(),
                None,
                Some(Skin {
                    influences: influences.clone(),
                    joints: joint_entities,
                    inverse_bind: ibm.clone(),
                }),
                posed,
            ),
        ));
        let mut player = AnimationPlayer::new(i % 3);
        player.seek(0.37 * i as f32);
        world
            .insert(root, (clips.clone(), AnimationTargets(targets), player))
            .map_err(|e| e.to_string())?;
    }
    world.spawn((
        DirectionalLight::new(Vec3::splat(3.0), Vec3::new(-0.4, -1.0, -0.3)),
        Transform::IDENTITY,
    ));
    let extent = side as f32 * 1.2;
    let eye = Vec3::new(
        extent * 0.5,
        HEIGHT * 0.8 + extent * 0.4,
        extent * 1.4 + 4.0,
    );
    let target = Vec3::new(extent * 0.5, HEIGHT * 0.5, extent * 0.4);
    let camera = world.spawn((
        Camera::default(),
        Transform::looking_at(eye, target, Vec3::Y),
    ));
    Ok((world, store, camera))
}

/// One row's medians.
struct Row {
    label: String,
    vertices: usize,
    sample: Duration,
    propagate: Duration,
    palettes: Duration,
    pose: Duration,
    frame: Duration,
    same_pose: Duration,
    raster: Duration,
    trace: Duration,
    build: Duration,
    posed_on_gpu: u32,
}

fn measure(
    ctx: &GpuContext,
    count: usize,
    (traced, gpu_posing): (bool, bool),
    opts: &Options,
) -> Result<Row, String> {
    let (mut world, mut store, camera) = world(count, traced)?;
    let mut renderer = Renderer::new(ctx.clone());
    let gpu_posing = renderer
        .raster()
        .is_some_and(|r| r.set_gpu_posing(gpu_posing));
    let settings = FrameSettings::default();
    let size = (opts.width, opts.height);
    let dt = 1.0 / 60.0;
    let (mut sample, mut propagate, mut palettes, mut pose) = (vec![], vec![], vec![], vec![]);
    let (mut frame, mut same_pose, mut raster, mut trace, mut build) =
        (vec![], vec![], vec![], vec![], vec![]);
    let mut posed_on_gpu = 0;
    for i in 0..=opts.frames {
        let t0 = Instant::now();
        animate(&mut world, dt);
        let t1 = Instant::now();
        propagate_transforms(&mut world);
        let t2 = Instant::now();
        update_pose_inputs(&mut world);
        let t3 = Instant::now();
        // Only a frame with a CPU pass (here the ray-traced instance) poses on the CPU too:
        // what `Renderer::pose` decides.
        if traced {
            pose_on_cpu(&mut world, &mut store.meshes);
        }
        let t4 = Instant::now();
        let (_, report) = renderer
            .render_image(&world, &store, camera, size, &settings, |_, _| {})
            .map_err(|e| e.to_string())?;
        // The same frame again: nothing to pose, upload or refit.
        let (_, again) = renderer
            .render_image(&world, &store, camera, size, &settings, |_, _| {})
            .map_err(|e| e.to_string())?;
        if i == 0 {
            continue; // the first frame compiles pipelines and uploads everything
        }
        sample.push(t1 - t0);
        propagate.push(t2 - t1);
        palettes.push(t3 - t2);
        pose.push(t4 - t3);
        frame.push(report.total);
        same_pose.push(again.total);
        posed_on_gpu = report.raster.as_ref().map_or(0, |r| r.uploads.posed_on_gpu);
        raster.push(
            report
                .raster
                .as_ref()
                .and_then(|r| r.pass_times.as_ref())
                .map_or(Duration::ZERO, |t| t.total),
        );
        trace.push(report.trace.as_ref().map_or(Duration::ZERO, |t| t.time));
        build.push(
            report
                .trace
                .as_ref()
                .map_or(Duration::ZERO, |t| t.build.build_time),
        );
    }
    Ok(Row {
        label: format!(
            "{count} instance{}, posed on the {}{}",
            if count == 1 { "" } else { "s" },
            if gpu_posing { "GPU" } else { "CPU" },
            if traced { ", one ray-traced" } else { "" }
        ),
        vertices: count * RINGS * SIDES,
        sample: median(sample),
        propagate: median(propagate),
        palettes: median(palettes),
        pose: median(pose),
        frame: median(frame),
        same_pose: median(same_pose),
        raster: median(raster),
        trace: median(trace),
        build: median(build),
        posed_on_gpu,
    })
}

/// Refit against rebuild for one character playing its widest clip (bend1) for `frames`
/// frames at 30 fps, the hierarchy refitted from frame to frame as the scene cache does
/// (rebuilt where [`TriangleBlas::refit`] declines): per frame, the time of a build and of
/// a refit, and every `frames / 4` frames the nearest-hit throughput of the refitted tree
/// against a tree built for that pose, on the same rays, with its SAH cost growth.
fn refit_study(frames: usize) -> Result<String, String> {
    let (mut world, mut store, _) = world(1, false)?;
    // Play instance 0's widest clip.
    for player in world.query_mut::<&mut AnimationPlayer>() {
        player.play(1);
    }
    let posed = world
        .query::<&PosedMesh>()
        .iter()
        .next()
        .map(|p| p.posed)
        .ok_or("the character has no posed mesh")?;
    let pose = |world: &mut World, store: &mut AssetStore, dt: f32| -> Result<Mesh, String> {
        animate(world, dt);
        propagate_transforms(world);
        pose_meshes(world, &mut store.meshes);
        store
            .meshes
            .get(posed)
            .cloned()
            .ok_or_else(|| "no posed mesh".to_string())
    };
    let first = pose(&mut world, &mut store, 0.0)?;
    let mut blas = TriangleBlas::new(&first);
    let (mut build_times, mut refit_times) = (vec![], vec![]);
    let mut declined = 0;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "| frame | refits since the last build | SAH cost growth | refitted (Mrays/s) | rebuilt (Mrays/s) | ratio |"
    );
    let _ = writeln!(out, "|---:|---:|---:|---:|---:|---:|");
    let mut since_build = 0;
    for frame in 1..=frames {
        let mesh = pose(&mut world, &mut store, 1.0 / 30.0)?;
        let t0 = Instant::now();
        let rebuilt = TriangleBlas::new(&mesh);
        build_times.push(t0.elapsed());
        let t1 = Instant::now();
        let refitted = blas.refit(&mesh.positions, &mesh.indices);
        refit_times.push(t1.elapsed());
        match refitted {
            Some(r) => {
                blas = r;
                since_build += 1;
            }
            None => {
                declined += 1;
                since_build = 0;
                blas = rebuilt.clone();
            }
        }
        if frame % (frames / 4).max(1) == 0 {
            let rays = rays_at(&mesh);
            let a = throughput(&blas, &rays);
            let b = throughput(&rebuilt, &rays);
            let _ = writeln!(
                out,
                "| {frame} | {since_build} | {:.3} | {a:.2} | {b:.2} | {:.2} |",
                blas.cost_growth(),
                a / b
            );
        }
    }
    let (build, refit) = (median(build_times), median(refit_times));
    Ok(format!(
        "Refit against rebuild, one character ({} triangles) playing bend1 for {frames} frames at 30 fps (refit limit: SAH cost growth {REFIT_COST_LIMIT}): median build {} ms, median refit {} ms ({:.1}× faster); {declined} of {frames} frames declined the refit and rebuilt. Nearest-hit throughput on one thread, 200 000 rays aimed at the character from around it:\n\n{out}",
        first.indices.len() / 3,
        ms(build),
        ms(refit),
        build.as_secs_f64() / refit.as_secs_f64().max(1e-9),
    ))
}

/// 200 000 rays from a sphere around `mesh` towards random points of its bounds.
fn rays_at(mesh: &Mesh) -> Vec<RayPrep> {
    let (lo, hi) = mesh
        .positions
        .iter()
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), p| {
            (a.min(*p), b.max(*p))
        });
    let (center, radius) = ((lo + hi) * 0.5, (hi - lo).length());
    let mut rng = Rng::new(17, 0);
    let mut unit = || {
        let z = 1.0 - 2.0 * rng.f32();
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = TAU * rng.f32();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    };
    (0..200_000)
        .map(|_| {
            let o = center + unit() * radius;
            let u = unit();
            let target = lo + (hi - lo) * (u * 0.5 + 0.5);
            RayPrep::new(&Ray::new(o, (target - o).normalize()))
        })
        .collect()
}

/// Nearest hits of `rays` through `blas`, on this thread: millions of rays a second (the
/// best of three runs).
fn throughput(blas: &TriangleBlas, rays: &[RayPrep]) -> f64 {
    (0..3)
        .map(|_| {
            let t = Instant::now();
            let hits = rays
                .iter()
                .filter(|r| blas.intersect(r, f32::INFINITY).is_some())
                .count();
            std::hint::black_box(hits);
            rays.len() as f64 / t.elapsed().as_secs_f64() / 1e6
        })
        .fold(0.0, f64::max)
}

fn ms(d: Duration) -> String {
    format!("{:.2}", d.as_secs_f64() * 1e3)
}

/// Runs the benchmark, prints its table and writes `animation.md` under `out`.
pub fn run(opts: &Options) -> Result<(), String> {
    let ctx =
        GpuContext::headless().map_err(|e| format!("{e}: bench animation needs a GPU adapter"))?;
    let mut table = String::new();
    let _ = writeln!(
        table,
        "| frame | posed vertices | sample clips | propagate | palettes | pose (CPU) | renderer | renderer, same pose | raster (GPU) | posed on the GPU | trace | BVH |"
    );
    let _ = writeln!(
        table,
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for &count in &opts.counts {
        // Untraced, posed on the GPU and on the CPU; then one instance ray-traced (its
        // vertices posed on the CPU for the tracer, the raster's as the adapter defaults).
        let default_posing = Renderer::new(ctx.clone())
            .raster()
            .is_some_and(|r| r.poses_on_gpu());
        for variant in [(false, true), (false, false), (true, default_posing)] {
            let r = measure(&ctx, count, variant, opts)?;
            let _ = writeln!(
                table,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                r.label,
                r.vertices,
                ms(r.sample),
                ms(r.propagate),
                ms(r.palettes),
                ms(r.pose),
                ms(r.frame),
                ms(r.same_pose),
                ms(r.raster),
                r.posed_on_gpu,
                ms(r.trace),
                ms(r.build)
            );
        }
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let refit = refit_study(opts.refit_frames)?;
    let text = format!(
        "# bench animation\n\nAdapter: {}. Skinned characters ({} vertices, {JOINTS} joints each, two influences per vertex), each playing its own clip, {}×{}, medians of {} frames (ms), on {threads} threads. `palettes` computes every character's joint palette; `pose (CPU)` poses every character's vertices on the CPU for the tracer, which only a frame with a CPU pass does (the ray-traced rows); `renderer` is `Renderer::render_image` whole, the raster's posing included (on the GPU, a compute pass per posed mesh, `posed on the GPU` counting them; on the CPU, posing and uploading each mesh), and `renderer, same pose` the same frame rendered again with nothing to pose or upload; `trace` and `BVH` are the tracer's, for the ray-traced instance: `BVH` is the time its scene cache spent building and refitting hierarchies (each posed mesh's is refitted while its pose stays near the one it was built for).\n\n{table}\n{refit}\nReproduce: `radiant bench animation --width {} --height {} --frames {} --counts {} --refit-frames {}`\n",
        ctx.adapter,
        RINGS * SIDES,
        opts.width,
        opts.height,
        opts.frames,
        opts.width,
        opts.height,
        opts.frames,
        opts.counts
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(","),
        opts.refit_frames,
    );
    print!("{text}");
    std::fs::create_dir_all(&opts.out).map_err(|e| format!("{}: {e}", opts.out.display()))?;
    let path = opts.out.join("animation.md");
    std::fs::write(&path, &text).map_err(|e| format!("{}: {e}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}
