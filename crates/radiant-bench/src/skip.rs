//! `radiant bench skip`: what the showcase costs, and what each piece of work it does not need
//! costs once it is gone: ray-traced entities, lights, specular lobes, and the uploads and
//! hierarchy builds of a frame in which nothing (or one thing) changed.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use radiant::glam::Vec3;
use radiant::hecs::{Entity, World};
use radiant::{
    AssetStore, FrameReport, FrameSettings, GpuContext, Name, PointLight, RenderTarget, Renderer,
    Scene, Shading, Transform, propagate_transforms,
};

use crate::median;

/// Options of `bench skip`.
pub struct Options {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Timed frames (and fresh renderers for the first-frame variants); medians reported.
    pub frames: usize,
    /// Where to write `skip.md`.
    pub out: PathBuf,
}

/// The showcase, spawned.
struct Showcase {
    world: World,
    store: AssetStore,
    camera: Entity,
    lights: Vec<Entity>,
    entities: Vec<Entity>,
}

fn showcase() -> Result<Showcase, String> {
    let scene = Scene::parse(radiant::SHOWCASE, "showcase.toml").map_err(|e| e.to_string())?;
    let mut world = World::new();
    let mut store = AssetStore::new();
    let spawned = store.spawn_scene(&scene, &mut world);
    propagate_transforms(&mut world);
    Ok(Showcase {
        world,
        store,
        camera: spawned.camera.ok_or("the showcase has no camera")?,
        lights: spawned.lights,
        entities: spawned.entities,
    })
}

/// One measured variant: medians of the frame, its raster passes and its tracer (with the
/// BVH build), and the last frame's report for the counts.
struct Row {
    variant: &'static str,
    time: Duration,
    raster: Duration,
    trace: Duration,
    report: FrameReport,
}

/// The times of one variant's frames, gathered until the medians are taken.
#[derive(Default)]
struct Samples {
    total: Vec<Duration>,
    raster: Vec<Duration>,
    trace: Vec<Duration>,
    report: FrameReport,
}

impl Samples {
    fn push(&mut self, report: FrameReport) {
        self.total.push(report.total);
        self.raster.push(
            report
                .raster
                .as_ref()
                .and_then(|r| r.pass_times.as_ref())
                .map_or(Duration::ZERO, |t| t.total),
        );
        self.trace.push(
            report
                .trace
                .as_ref()
                .map_or(Duration::ZERO, |t| t.time + t.build.build_time),
        );
        self.report = report;
    }

    fn row(self, variant: &'static str) -> Row {
        Row {
            variant,
            time: median(self.total),
            raster: median(self.raster),
            trace: median(self.trace),
            report: self.report,
        }
    }
}

fn render(
    renderer: &mut Renderer,
    s: &Showcase,
    size: (u32, u32),
    settings: &FrameSettings,
) -> Result<FrameReport, String> {
    renderer
        .render_image(&s.world, &s.store, s.camera, size, settings, |_, _| {})
        .map(|(_, report)| report)
        .map_err(|e| e.to_string())
}

/// Where a variant's frames go.
enum Output {
    /// An image in memory (`render_image`: the raster target is read back).
    Image,
    /// A GPU target, as a window's frame (`render`, then a wait for the GPU so that the frame
    /// is timed whole).
    Target(Box<RenderTarget>),
}

impl Output {
    fn render(
        &self,
        renderer: &mut Renderer,
        s: &Showcase,
        size: (u32, u32),
        settings: &FrameSettings,
    ) -> Result<FrameReport, String> {
        let Output::Target(target) = self else {
            return render(renderer, s, size, settings);
        };
        let start = Instant::now();
        let mut report = renderer
            .render(&s.world, &s.store, s.camera, target, settings)
            .map_err(|e| e.to_string())?;
        let times = renderer
            .raster()
            .ok_or("bench skip needs a GPU")?
            .finish()
            .map_err(|e| e.to_string())?;
        if let Some(r) = report.raster.as_mut() {
            r.pass_times = times;
        }
        report.total = start.elapsed();
        Ok(report)
    }
}

fn entity_named(s: &Showcase, name: &str) -> Result<Entity, String> {
    s.entities
        .iter()
        .copied()
        .find(|&e| s.world.get::<&Name>(e).is_ok_and(|n| n.0 == name))
        .ok_or_else(|| format!("the showcase has no entity named {name:?}"))
}

/// Renders the showcase's variants, checks that skipped work was not done, and writes
/// `skip.md`. Fails if a check does not hold.
pub fn run(opts: &Options) -> Result<(), String> {
    let ctx = GpuContext::headless().map_err(|e| format!("{e}: bench skip needs a GPU adapter"))?;
    println!(
        "adapter: {}; {}×{}, median of {} frames",
        ctx.adapter, opts.width, opts.height, opts.frames
    );
    let size = (opts.width, opts.height);
    let settings = FrameSettings::default();

    // The first frames of a fresh renderer into a window's target, repeated: everything
    // built, uploaded and traced; then nothing changed (the traced layer is composited
    // again); then one raster entity moved (its instance is uploaded, the TLAS is rebuilt
    // around it, no mesh and no BLAS is touched, and only the pixels whose rays reach it are
    // traced); then the mirror moved; then the camera moved (every covered pixel traced).
    let mut cold: [Samples; 5] = Default::default();
    let frame = Output::Target(Box::new(
        RenderTarget::new(&ctx, opts.width, opts.height).map_err(|e| e.to_string())?,
    ));
    for run in 0..opts.frames {
        let mut s = showcase()?;
        let offset = if run % 2 == 0 { 0.05 } else { -0.05 };
        let nudge = |s: &mut Showcase, e: Entity| {
            if let Ok(mut t) = s.world.get::<&mut Transform>(e) {
                t.translation += Vec3::new(offset, 0.0, 0.0);
            }
            propagate_transforms(&mut s.world);
        };
        let (mover, mirror, camera) = (
            entity_named(&s, "phong")?,
            entity_named(&s, "mirror")?,
            s.camera,
        );
        // Pipelines compiled, caches empty: the first frame measures the scene's own work
        // (uploads and BVH builds), not shader compilation.
        let mut renderer = Renderer::new(ctx.clone());
        renderer.prepare_pipelines(false);
        cold[0].push(frame.render(&mut renderer, &s, size, &settings)?);
        cold[1].push(frame.render(&mut renderer, &s, size, &settings)?);
        nudge(&mut s, mover);
        cold[2].push(frame.render(&mut renderer, &s, size, &settings)?);
        nudge(&mut s, mirror);
        cold[3].push(frame.render(&mut renderer, &s, size, &settings)?);
        nudge(&mut s, camera);
        cold[4].push(frame.render(&mut renderer, &s, size, &settings)?);
    }

    // The variants in the steady state, each on its own warmed-up renderer, their frames
    // interleaved so that the machine's drift falls on all of them alike.
    let mut no_rt = showcase()?;
    let traced: Vec<Entity> = no_rt
        .entities
        .iter()
        .copied()
        .filter(|&e| {
            no_rt
                .world
                .get::<&Shading>(e)
                .is_ok_and(|s| *s == Shading::RayTraced)
        })
        .collect();
    for e in &traced {
        let _ = no_rt.world.despawn(*e);
    }

    let mut one_light = showcase()?;
    let keep = one_light
        .lights
        .iter()
        .copied()
        .find(|&e| one_light.world.get::<&PointLight>(e).is_ok())
        .ok_or("the showcase has no point light")?;
    for e in one_light.lights.clone() {
        if e != keep {
            let _ = one_light.world.despawn(e);
        }
    }

    let mut matte = showcase()?;
    let handles: Vec<_> = matte.store.materials.iter().map(|(h, _)| h).collect();
    for h in handles {
        if let Some(radiant::Brdf::Empirical(p)) =
            matte.store.materials.get_mut(h).map(|m| &mut m.brdf)
        {
            p.ks = Vec3::ZERO;
        }
    }

    let no_shadows = FrameSettings {
        shadows: radiant::ShadowSettings {
            enabled: false,
            ..Default::default()
        },
        ..FrameSettings::default()
    };
    let mut steady: Vec<(
        &'static str,
        Showcase,
        Renderer,
        Output,
        &FrameSettings,
        Samples,
    )> = Vec::new();
    let window = Output::Target(Box::new(
        RenderTarget::new(&ctx, opts.width, opts.height).map_err(|e| e.to_string())?,
    ));
    for (name, world, output, settings) in [
        ("showcase", showcase()?, Output::Image, &settings),
        (
            "showcase, into a window's target (GPU composite)",
            showcase()?,
            window,
            &settings,
        ),
        ("no ray-traced entity", no_rt, Output::Image, &settings),
        (
            "one light (a point light; no ambient)",
            one_light,
            Output::Image,
            &settings,
        ),
        ("every ks = 0", matte, Output::Image, &settings),
        ("shadows off", showcase()?, Output::Image, &no_shadows),
    ] {
        let mut renderer = Renderer::new(ctx.clone());
        // One untimed frame: pipelines, uploads and BVH builds.
        output.render(&mut renderer, &world, size, settings)?;
        steady.push((name, world, renderer, output, settings, Samples::default()));
    }
    for _ in 0..opts.frames {
        for (_, world, renderer, output, settings, samples) in &mut steady {
            samples.push(output.render(renderer, world, size, settings)?);
        }
    }

    let [first, second, moved, traced_moved, camera_moved] = cold;
    let mut rows = vec![first.row("showcase, first frame")];
    rows.extend(
        steady
            .into_iter()
            .map(|(name, _, _, _, _, samples)| samples.row(name)),
    );
    rows.push(second.row("second frame, nothing changed"));
    rows.push(moved.row("one entity moved"));
    rows.push(traced_moved.row("one ray-traced entity moved"));
    rows.push(camera_moved.row("camera moved"));

    for r in &rows {
        println!(
            "\n== {} ({:.2} ms median)\n{}",
            r.variant,
            ms(r.time),
            r.report
        );
    }
    let table = table(&rows);
    println!("\n{table}");
    std::fs::create_dir_all(&opts.out).map_err(|e| format!("{}: {e}", opts.out.display()))?;
    let file = opts.out.join("skip.md");
    std::fs::write(&file, &table).map_err(|e| format!("{}: {e}", file.display()))?;
    println!("wrote {}", file.display());
    check(&rows)
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn table(rows: &[Row]) -> String {
    let mut t = String::from(
        "| variant | frame (ms) | raster passes (ms) | tracer + BVH (ms) | passes run | passes skipped | draws | lights | shadow maps rendered / reused | uploaded (bytes) | rays | pixels traced / kept | BLAS built | TLAS | instances updated | emitters |\n\
         |---|---:|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---|---:|---|\n",
    );
    for r in rows {
        let raster = r.report.raster.as_ref();
        let names = |v: Vec<&str>| {
            if v.is_empty() {
                "-".to_string()
            } else {
                v.join(", ")
            }
        };
        let run = names(raster.map_or(Vec::new(), |s| {
            s.passes.iter().map(|p| p.model.name()).collect()
        }));
        let skipped = names(raster.map_or(Vec::new(), |s| {
            s.skipped.iter().map(|(m, _)| m.name()).collect()
        }));
        let trace = r.report.trace.as_ref();
        t.push_str(&format!(
            "| {} | {:.2} | {:.2} | {:.2} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.variant,
            ms(r.time),
            ms(r.raster),
            ms(r.trace),
            run,
            skipped,
            raster.map_or(0, |s| s.draws()),
            raster.map_or(0, |s| s.lights),
            raster.map_or("-".to_string(), |s| format!(
                "{} / {}",
                s.shadows.maps_rendered, s.shadows.maps_reused
            )),
            raster.map_or(0, |s| s.uploads.total()),
            trace.map_or(0, |t| t.rays.total()),
            trace.map_or("-".to_string(), |t| format!(
                "{} / {}",
                t.traced_pixels, t.kept_pixels
            )),
            trace.map_or(0, |t| t.build.blas_builds),
            match trace {
                None => "none",
                Some(t) if t.build.tlas_rebuilt => "rebuilt",
                Some(_) => "reused",
            },
            trace.map_or(0, |t| t.build.instances_updated),
            match trace {
                None => "none",
                Some(t) if t.build.emitters_rebuilt => "gathered",
                Some(_) => "kept",
            }
        ));
    }
    t
}

/// What "costs nothing" means, checked: the bench fails if a skipped piece of work was done.
fn check(rows: &[Row]) -> Result<(), String> {
    let row = |v: &str| {
        rows.iter()
            .find(|r| r.variant == v)
            .expect("variant measured")
    };
    let mut failures = Vec::new();
    let no_rt = row("no ray-traced entity");
    if no_rt.report.trace.is_some() {
        failures.push("without ray-traced entities the tracer still ran".to_string());
    }
    if row("one light (a point light; no ambient)")
        .report
        .raster
        .as_ref()
        .map(|r| r.lights)
        != Some(1)
    {
        failures.push("the one-light frame did not shade with one light".to_string());
    }
    let second = &row("second frame, nothing changed").report;
    if second.raster.as_ref().map(|r| r.uploads.total()) != Some(0) {
        failures.push("an unchanged frame uploaded data".to_string());
    }
    match second.raster.as_ref().map(|r| r.shadows) {
        Some(s) if s.maps_rendered == 0 && s.maps_reused > 0 => {}
        other => failures.push(format!(
            "an unchanged frame rendered shadow maps, or had none to reuse: {other:?}"
        )),
    }
    if second
        .trace
        .as_ref()
        .is_some_and(|t| t.build.blas_builds + t.build.blas_refits > 0 || t.build.tlas_rebuilt)
    {
        failures.push("an unchanged frame rebuilt a hierarchy".to_string());
    }
    if second
        .trace
        .as_ref()
        .is_some_and(|t| t.build.instances_updated > 0 || t.build.emitters_rebuilt)
    {
        failures.push("an unchanged frame remade traced instances or emitters".to_string());
    }
    match &second.trace {
        Some(t) if t.rays.total() == 0 && t.traced_pixels == 0 && t.kept_pixels > 0 => {}
        other => failures.push(format!(
            "an unchanged frame traced rays, or kept no traced pixel: {:?}",
            other.map(|t| (t.rays.total(), t.traced_pixels, t.kept_pixels))
        )),
    }
    for (variant, all) in [
        ("one entity moved", false),
        ("one ray-traced entity moved", false),
        ("camera moved", true),
    ] {
        match &row(variant).report.trace {
            // A moved camera changes every primary ray: nothing may be kept.
            Some(t) if all && t.kept_pixels == 0 && t.traced_pixels > 0 => {}
            Some(t) if !all && t.kept_pixels > 0 && t.traced_pixels > 0 => {}
            other => failures.push(format!(
                "{variant}: traced / kept pixels {:?}",
                other.map(|t| (t.traced_pixels, t.kept_pixels))
            )),
        }
    }
    let moved = &row("one entity moved").report;
    match &moved.trace {
        Some(t)
            if t.build.blas_builds + t.build.blas_refits == 0
                && (t.build.tlas_rebuilt || t.build.merged_rebuilt)
                && t.build.instances_updated == 1 => {}
        _ => failures.push(
            "moving one entity did not remake exactly its instance and the TLAS (or the merged small meshes)"
                .to_string(),
        ),
    }
    match &moved.raster {
        Some(r) if r.uploads.meshes == 0 && r.uploads.instance_bytes > 0 => {}
        _ => failures.push(
            "moving one entity did not upload exactly its instance (and no mesh)".to_string(),
        ),
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(failures.join("; "))
    }
}
