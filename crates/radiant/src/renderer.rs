//! The frame schedule: raster passes on the GPU, the ray-traced pass on the CPU, composited.

use std::fmt;
use std::time::{Duration, Instant};

use glam::{Mat4, Vec3, Vec4};
use hecs::{Entity, World};
use image::Rgba32FImage;
use radiant_assets::{AssetStore, Handle};
use radiant_radiosity::{
    Outcome, Progress as RadiosityProgress, Radiosity, RadiosityReport, RadiositySettings,
};
use radiant_raster::{FrameStats, GpuContext, RenderError, RenderSettings, RenderTarget};
use radiant_scene::{
    Aabb, Camera, GlobalTransform, LightSet, Lobe, Material, Mesh, Shading, Visible,
};
use radiant_trace::{
    AnalyticSphere, BuildStats, LayerStats, RayCounts, Region, SceneCache, TraceSettings,
    TracedLayer, View, path_samples, render_path, render_whitted,
};

/// Where the entities that are not ray-traced are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Backend {
    /// The GPU raster passes (wgpu).
    #[default]
    Gpu,
    /// The CPU: each entity's own model evaluated at the ray's hit, exactly as the raster pass
    /// evaluates it, for machines without a GPU.
    Cpu,
}

/// Which integrator makes the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Integrator {
    /// Each entity with its own model; ray-traced ones by the Whitted tracer.
    #[default]
    PerEntity,
    /// The path tracer for the whole image: the global-illumination reference.
    Path,
}

/// Everything a frame can be asked to do.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FrameSettings {
    /// Shade every entity at this frequency instead of its own (the CLI's `--shading`).
    pub force: Option<Shading>,
    /// Evaluate every material with this lobe instead of its own (`--shading blinn-phong`).
    pub force_lobe: Option<Lobe>,
    /// Per-entity models or the path tracer.
    pub integrator: Integrator,
    /// GPU or CPU for the raster models.
    pub backend: Backend,
    /// Depth, samples, seed and cut-off of the tracers.
    pub trace: TraceSettings,
    /// Background radiance; `None` shows the environment (the ambient light's radiance) in
    /// every pass.
    pub background: Option<Vec3>,
    /// 4× MSAA for the raster passes (ray-traced pixels are traced once, at the centre).
    pub msaa: bool,
    /// The raster passes' shadow maps (on by default). The tracers cast shadow rays whatever
    /// this says, as `--backend cpu` does for the raster models.
    pub shadows: radiant_raster::ShadowSettings,
}

/// Which tracer made the ray-traced part of a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Tracer {
    /// Whitted, for the ray-traced entities, composited over the raster passes.
    #[default]
    Whitted,
    /// Whitted for the whole image, each entity's own model evaluated at its hits
    /// ([`Backend::Cpu`]).
    WhittedCpuBackend,
    /// The path tracer, for the whole image.
    Path,
}

impl Tracer {
    /// Its name in reports: `whitted`, `whitted (cpu backend)` or `path`.
    pub fn name(self) -> &'static str {
        match self {
            Tracer::Whitted => "whitted",
            Tracer::WhittedCpuBackend => "whitted (cpu backend)",
            Tracer::Path => "path",
        }
    }
}

impl std::fmt::Display for Tracer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What the ray-traced part of a frame did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceReport {
    /// The tracer.
    pub integrator: Tracer,
    /// Rays cast, by kind.
    pub rays: RayCounts,
    /// What the hierarchies cost.
    pub build: BuildStats,
    /// Pixels traced (primary rays are cast only there).
    pub traced_pixels: u64,
    /// Pixels of the covered region whose last value was composited again, because none of
    /// their rays reaches anything that changed ([`Renderer::render`] keeps the traced layer
    /// between frames).
    pub kept_pixels: u64,
    /// Pixels whose value came from the tracer.
    pub composited_pixels: u64,
    /// The path tracer in [`Renderer::render`]: samples per pixel accumulated so far (0 for
    /// the Whitted tracer).
    pub samples: u32,
    /// Time spent tracing (excluding the build).
    pub time: Duration,
}

impl TraceReport {
    /// The report of tracer `integrator`, which cast `rays` over hierarchies that cost `build`
    /// and started tracing at `started`; its pixel counts are the caller's to fill in.
    fn traced(integrator: Tracer, rays: RayCounts, build: BuildStats, started: Instant) -> Self {
        Self {
            integrator,
            rays,
            build,
            time: started.elapsed(),
            ..Self::default()
        }
    }
}

/// What a frame did: the raster passes' statistics and the tracer's.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameReport {
    /// The raster passes (absent with the CPU backend or the path tracer).
    pub raster: Option<FrameStats>,
    /// The tracer (absent when no entity is ray-traced: then no ray is cast and no BVH built).
    pub trace: Option<TraceReport>,
    /// The radiosity solution, if [`Renderer::bake`] ran since the last frame: solved,
    /// re-shot or reused, and what it cost.
    pub radiosity: Option<RadiosityReport>,
    /// The whole frame.
    pub total: Duration,
}

impl fmt::Display for FrameReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(r) = &self.radiosity {
            writeln!(f, "{}", RadiosityLine(r))?;
        }
        if let Some(r) = &self.raster {
            writeln!(f, "{r}")?;
        }
        match &self.trace {
            None => writeln!(
                f,
                "ray tracing: skipped, no ray-traced entity (0 rays, no BVH)"
            )?,
            Some(t) => {
                writeln!(
                    f,
                    "ray tracing ({}): {:.2} ms over {} pixels ({} kept), {} composited; scene: {} BLAS built, TLAS {}, {} small meshes merged ({}), {} instances updated, emitters {} ({:.2} ms)",
                    t.integrator,
                    t.time.as_secs_f64() * 1e3,
                    t.traced_pixels,
                    t.kept_pixels,
                    t.composited_pixels,
                    t.build.blas_builds,
                    if t.build.tlas_rebuilt {
                        "rebuilt"
                    } else {
                        "reused"
                    },
                    t.build.merged,
                    if t.build.merged_rebuilt {
                        "rebuilt"
                    } else {
                        "reused"
                    },
                    t.build.instances_updated,
                    if t.build.emitters_rebuilt {
                        "gathered"
                    } else {
                        "kept"
                    },
                    t.build.build_time.as_secs_f64() * 1e3
                )?;
                if t.samples > 0 {
                    writeln!(f, "  {} samples per pixel", t.samples)?;
                }
                let r = &t.rays;
                writeln!(
                    f,
                    "  rays: {} primary, {} shadow, {} reflection, {} refraction, {} bounce ({} total)",
                    r.primary,
                    r.shadow,
                    r.reflection,
                    r.refraction,
                    r.bounce,
                    r.total()
                )?;
            }
        }
        write!(f, "total: {:.2} ms", self.total.as_secs_f64() * 1e3)
    }
}

/// A radiosity report as one line of a frame report.
struct RadiosityLine<'a>(&'a RadiosityReport);

impl fmt::Display for RadiosityLine<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let r = self.0;
        match r.outcome {
            Outcome::Nothing => write!(f, "radiosity: skipped, no radiosity entity"),
            Outcome::Reused => write!(
                f,
                "radiosity: reused ({} elements, nothing shot)",
                r.elements
            ),
            Outcome::Solved | Outcome::Reshot => write!(
                f,
                "radiosity: {} in {:.1} ms: {} surfaces ({} emissive), {} emitters of other passes, {} patches, {} elements, {} shots, {} rays, {:.2} % unshot, {:.1} MB",
                r.outcome.name(),
                r.time.as_secs_f64() * 1e3,
                r.surfaces,
                r.emissive_surfaces,
                r.emitters,
                r.patches,
                r.elements,
                r.shots,
                r.rays,
                r.unshot * 100.0,
                r.memory_bytes as f64 / 1e6
            ),
        }
    }
}

/// Renders worlds: the raster passes on the GPU for each entity that asks for them, and the
/// CPU tracer for the ray-traced ones, composited by depth.
pub struct Renderer {
    gpu: Option<radiant_raster::Renderer>,
    cache: SceneCache,
    /// The last frame's traced layer and what it was traced under ([`Renderer::render`]).
    layer: Option<KeptLayer>,
    /// The path tracer's running sum ([`Renderer::render`] with [`Integrator::Path`]).
    accumulated: Option<Accumulated>,
    /// Scene builds so far: a kept layer is re-traced from the cache's changes only when it
    /// was traced at the build just before.
    builds: u64,
    /// The radiosity solution, kept between frames ([`Renderer::bake`]).
    radiosity: Radiosity,
    /// The last bake's report, for the next frame's.
    baked: Option<RadiosityReport>,
}

/// A traced layer and everything it was traced under that is not a box in the scene: when any
/// of it differs, the layer is traced anew.
struct KeptLayer {
    key: LayerKey,
    layer: TracedLayer,
    /// The scene build it was traced at.
    build: u64,
}

/// The path tracer's samples so far, summed per pixel, and what they were traced under.
struct Accumulated {
    key: LayerKey,
    build: u64,
    sum: Vec<Vec3>,
    samples: u32,
}

#[derive(PartialEq)]
struct LayerKey {
    camera: Camera,
    /// The camera's placement, as bits (a NaN is never equal).
    eye: [u32; 12],
    size: (u32, u32),
    trace: TraceSettings,
    force: Option<Shading>,
    force_lobe: Option<Lobe>,
    lights: LightSet,
}

impl LayerKey {
    /// What a frame from `view` with `trace` (the frame's settings applied) and `lights` is
    /// traced under.
    fn of(view: &View, trace: &TraceSettings, settings: &FrameSettings, lights: &LightSet) -> Self {
        Self {
            camera: view.camera,
            eye: view.transform.0.to_cols_array().map(f32::to_bits),
            size: (view.width, view.height),
            trace: *trace,
            force: settings.force,
            force_lobe: settings.force_lobe,
            lights: lights.clone(),
        }
    }
}

impl Renderer {
    /// A renderer on a host's device.
    pub fn new(ctx: GpuContext) -> Self {
        Self::with_gpu(Some(radiant_raster::Renderer::new(ctx)))
    }

    /// A renderer with a device of its own.
    pub fn headless() -> Result<Self, RenderError> {
        Ok(Self::with_gpu(Some(radiant_raster::Renderer::headless()?)))
    }

    /// A renderer without a GPU: only [`Backend::Cpu`] and the path tracer work.
    pub fn cpu_only() -> Self {
        Self::with_gpu(None)
    }

    /// The one constructor: `gpu`'s raster renderer, if any, and empty caches.
    fn with_gpu(gpu: Option<radiant_raster::Renderer>) -> Self {
        Self {
            gpu,
            cache: SceneCache::new(),
            layer: None,
            accumulated: None,
            builds: 0,
            radiosity: Radiosity::new(RadiositySettings::default()),
            baked: None,
        }
    }

    /// The raster renderer, if there is a GPU.
    pub fn raster(&mut self) -> Option<&mut radiant_raster::Renderer> {
        self.gpu.as_mut()
    }

    /// The device, if there is a GPU.
    pub fn context(&self) -> Option<&GpuContext> {
        self.gpu.as_ref().map(|g| g.context())
    }

    /// Compiles every raster pipeline up front (see
    /// [`radiant_raster::Renderer::prepare_pipelines`]), so that the first frames do not
    /// stall on shader compilation. Does nothing without a GPU.
    pub fn prepare_pipelines(&mut self, msaa: bool) {
        if let Some(gpu) = &mut self.gpu {
            gpu.prepare_pipelines(msaa);
        }
    }

    /// Meshes whose BLAS the tracer holds.
    pub fn traced_meshes(&self) -> usize {
        self.cache.meshes()
    }

    /// The ray segments of the traced layer kept from the last [`render`](Self::render) (28
    /// bytes each): the memory that frame-to-frame reuse costs.
    pub fn kept_segments(&self) -> usize {
        self.layer.as_ref().map_or(0, |k| k.layer.segments())
    }

    /// Brings the radiosity solution up to date and bakes it into the entities shaded
    /// [`Shading::Radiosity`] (or every diffuse one, if `settings.force` says radiosity):
    /// solved from the start when a surface, material, occluder or setting changed, only the
    /// difference shot when just lights or emissions did, kept otherwise (a camera move).
    /// Call it before rendering a frame whenever the world may have changed; it costs one
    /// pass over the entities when nothing did. The next frame's [`FrameReport::radiosity`]
    /// says what happened. `progress` hears the shots of each pass. The path tracer needs
    /// no bake: with [`Integrator::Path`] this does nothing.
    pub fn bake(
        &mut self,
        world: &mut World,
        store: &mut AssetStore,
        settings: &FrameSettings,
        progress: impl FnMut(&RadiosityProgress),
    ) -> RadiosityReport {
        if settings.integrator == Integrator::Path {
            return RadiosityReport::default();
        }
        let report = self
            .radiosity
            .update(world, &*store, settings.force, progress);
        self.radiosity.install(world, &mut store.meshes);
        self.baked = Some(report);
        report
    }

    /// The radiosity solver's settings (meshing, refinement, convergence); a change solves
    /// again at the next [`bake`](Self::bake).
    pub fn radiosity_settings(&self) -> RadiositySettings {
        *self.radiosity.settings()
    }

    /// Sets the radiosity solver's settings.
    pub fn set_radiosity_settings(&mut self, settings: RadiositySettings) {
        self.radiosity.set_settings(settings);
    }

    /// Drops the kept traced layer: the next [`render`](Self::render) traces every covered
    /// pixel.
    pub fn forget_traced_layer(&mut self) {
        self.layer = None;
    }

    /// Renders into a GPU target: raster passes, then the ray-traced pixels blended over them
    /// on the GPU ([`radiant_raster::Renderer::composite`]), so the target holds the whole
    /// frame (for [`present`](Self::present) or [`RenderTarget::read`]). Nothing is read back
    /// and the CPU does not wait for the raster passes: it traces while they run.
    ///
    /// The traced layer is kept for the next call. That frame re-traces only the pixels
    /// whose rays (primary, shadow, reflected and refracted) meet an instance that changed,
    /// came or went ([`SceneCache::changed`](radiant_trace::SceneCache::changed)), and the
    /// pixels new to the covered region; every other pixel's last value is composited again.
    /// A change of camera, target size, lights, emitters or settings traces every covered
    /// pixel. [`TraceReport::kept_pixels`] says how many were kept.
    ///
    /// With [`Integrator::Path`], the path tracer covers the whole target and accumulates:
    /// each call adds one sample per pixel to the last ones, until `settings.trace.spp`; any
    /// change starts again from the first sample. [`TraceReport::samples`] says how many are
    /// in.
    pub fn render(
        &mut self,
        world: &World,
        assets: &AssetStore,
        camera: Entity,
        target: &RenderTarget,
        settings: &FrameSettings,
    ) -> Result<FrameReport, RenderError> {
        let start = Instant::now();
        let (w, h) = (target.width(), target.height());
        let stats =
            self.gpu_mut()?
                .render(world, assets, camera, target, &raster_settings(settings))?;
        let mut report = FrameReport {
            raster: Some(stats),
            radiosity: self.baked.take(),
            ..FrameReport::default()
        };
        if settings.integrator == Integrator::Path {
            let (mut trace, pixels) =
                self.accumulate_path(world, assets, camera, (w, h), settings)?;
            let rect = Region::full(w, h);
            trace.composited_pixels = self.gpu_mut()?.composite(target, rect, &pixels)?.covered;
            report.trace = Some(trace);
        } else if has_ray_traced(world, assets, settings.force) {
            // The traced pixels are blended over the target on the GPU: nothing is read back.
            let (mut trace, region, pixels) =
                self.trace_covered(world, assets, camera, (w, h), settings, true)?;
            trace.composited_pixels = self.gpu_mut()?.composite(target, region, &pixels)?.covered;
            report.trace = Some(trace);
        }
        report.total = start.elapsed();
        Ok(report)
    }

    /// Every visible entity of `world` gathered for the tracer, with the frame's forced
    /// shading and lobe applied; hierarchies come from the cache.
    fn trace_scene(
        &mut self,
        world: &World,
        assets: &AssetStore,
        settings: &FrameSettings,
    ) -> (radiant_trace::TraceScene, BuildStats) {
        self.builds += 1;
        if settings.integrator == Integrator::Path {
            // The reference radiosity is measured against: every entity by its BRDF.
            self.cache
                .build_unbaked(world, assets, settings.force, settings.force_lobe)
        } else {
            self.cache
                .build_with(world, assets, settings.force, settings.force_lobe, |_| true)
        }
    }

    /// Renders a `(width, height)` image in memory, on the GPU or the CPU as `settings` asks.
    /// `progress` hears `(samples done, samples total)` from the path tracer.
    pub fn render_image(
        &mut self,
        world: &World,
        assets: &AssetStore,
        camera: Entity,
        (width, height): (u32, u32),
        settings: &FrameSettings,
        progress: impl FnMut(u32, u32),
    ) -> Result<(Rgba32FImage, FrameReport), RenderError> {
        let start = Instant::now();
        let view = view_of(world, camera, width, height)?;
        let mut report = FrameReport {
            radiosity: self.baked.take(),
            ..FrameReport::default()
        };
        let image = match (settings.integrator, settings.backend) {
            (Integrator::Path, _) => {
                let (scene, build) = self.trace_scene(world, assets, settings);
                let t0 = Instant::now();
                let (pixels, rays) = render_path(&scene, &view, &settings.trace, progress);
                report.trace = Some(TraceReport {
                    traced_pixels: pixels.len() as u64,
                    samples: settings.trace.spp.max(1),
                    composited_pixels: pixels.len() as u64,
                    ..TraceReport::traced(Tracer::Path, rays, build, t0)
                });
                to_image(
                    width,
                    height,
                    pixels.into_iter().map(Some),
                    settings.background.unwrap_or(scene.lights.ambient),
                )
            }
            (Integrator::PerEntity, Backend::Cpu) => {
                let (scene, build) = self.trace_scene(world, assets, settings);
                let t0 = Instant::now();
                let trace = TraceSettings {
                    background: settings.background,
                    ..settings.trace
                };
                let (pixels, rays) =
                    render_whitted(&scene, &view, &trace, Region::full(width, height), false);
                report.trace = Some(TraceReport {
                    traced_pixels: pixels.len() as u64,
                    composited_pixels: pixels.len() as u64,
                    ..TraceReport::traced(Tracer::WhittedCpuBackend, rays, build, t0)
                });
                to_image(
                    width,
                    height,
                    pixels.into_iter(),
                    settings.background.unwrap_or(scene.lights.ambient),
                )
            }
            (Integrator::PerEntity, Backend::Gpu) => {
                let gpu = self.gpu_mut()?;
                let target = gpu.create_target(width, height)?;
                let mut stats =
                    gpu.render(world, assets, camera, &target, &raster_settings(settings))?;
                let mut image = target.read(gpu.context())?;
                // The read-back waited for the GPU anyway: this frame's own times are in.
                stats.pass_times = gpu.finish()?;
                report.raster = Some(stats);
                if has_ray_traced(world, assets, settings.force) {
                    // The image is in memory already: composite there, in f32.
                    let (mut trace, region, pixels) = self.trace_covered(
                        world,
                        assets,
                        camera,
                        (width, height),
                        settings,
                        false,
                    )?;
                    trace.composited_pixels = put_pixels(&mut image, region, &pixels);
                    report.trace = Some(trace);
                }
                image
            }
        };
        report.total = start.elapsed();
        Ok((image, report))
    }

    /// Traces the pixels that ray-traced entities can cover: the region, and in it (row by
    /// row) the radiance of each pixel whose nearest hit is ray-traced, `None` elsewhere.
    /// With `keep`, the pixels come from the kept layer where nothing their rays reach has
    /// changed, and this frame's layer is kept in turn.
    fn trace_covered(
        &mut self,
        world: &World,
        assets: &AssetStore,
        camera: Entity,
        (width, height): (u32, u32),
        settings: &FrameSettings,
        keep: bool,
    ) -> Result<(TraceReport, Region, Vec<Option<Vec3>>), RenderError> {
        let view = view_of(world, camera, width, height)?;
        // Every entity goes into the BVH: reflections and refractions see the whole scene, and
        // primary rays find the nearest surface, so occlusion is exact both ways.
        let (scene, build) = self.trace_scene(world, assets, settings);
        let region = covered_region(world, assets, &view, settings.force);
        let t0 = Instant::now();
        let trace = TraceSettings {
            background: settings.background,
            ..settings.trace
        };
        let (pixels, stats) = if keep {
            let key = LayerKey::of(&view, &trace, settings, &scene.lights);
            let (layer, stats) = match self.layer.take() {
                Some(k)
                    if k.key == key && k.build + 1 == self.builds && !build.emitters_rebuilt =>
                {
                    k.layer
                        .retrace(&scene, &view, &trace, region, self.cache.changed())
                }
                _ => TracedLayer::trace(&scene, &view, &trace, region),
            };
            let pixels = layer.pixels();
            self.layer = Some(KeptLayer {
                key,
                layer,
                build: self.builds,
            });
            (pixels, stats)
        } else {
            let (pixels, rays) = render_whitted(&scene, &view, &trace, region, true);
            let stats = LayerStats {
                rays,
                traced: region.area(),
                kept: 0,
            };
            (pixels, stats)
        };
        let report = TraceReport {
            traced_pixels: stats.traced,
            kept_pixels: stats.kept,
            composited_pixels: pixels.iter().filter(|p| p.is_some()).count() as u64,
            ..TraceReport::traced(Tracer::Whitted, stats.rays, build, t0)
        };
        Ok((report, region, pixels))
    }

    /// One more path-traced sample per pixel over the whole image, added to the ones before
    /// when nothing changed since (else the sum starts again); the average so far, row by row.
    fn accumulate_path(
        &mut self,
        world: &World,
        assets: &AssetStore,
        camera: Entity,
        (width, height): (u32, u32),
        settings: &FrameSettings,
    ) -> Result<(TraceReport, Vec<Option<Vec3>>), RenderError> {
        let view = view_of(world, camera, width, height)?;
        let (scene, build) = self.trace_scene(world, assets, settings);
        let trace = TraceSettings {
            background: settings.background,
            ..settings.trace
        };
        let key = LayerKey::of(&view, &trace, settings, &scene.lights);
        let unchanged = |a: &Accumulated| {
            a.key == key && a.build + 1 == self.builds && self.cache.changed().is_empty()
        };
        let mut acc = match self.accumulated.take() {
            Some(a) if unchanged(&a) => a,
            _ => Accumulated {
                key,
                build: 0,
                sum: vec![Vec3::ZERO; (width * height) as usize],
                samples: 0,
            },
        };
        acc.build = self.builds;
        let t0 = Instant::now();
        let mut rays = RayCounts::default();
        let area = (width * height) as u64;
        let traced = acc.samples < trace.spp.max(1);
        if traced {
            let (part, counts) = path_samples(&scene, &view, &trace, acc.samples..acc.samples + 1);
            for (s, p) in acc.sum.iter_mut().zip(part) {
                *s += p;
            }
            acc.samples += 1;
            rays = counts;
        }
        let background = settings.background.unwrap_or(scene.lights.ambient);
        let inv = 1.0 / acc.samples.max(1) as f32;
        let pixels = acc
            .sum
            .iter()
            .map(|s| {
                Some(if acc.samples == 0 {
                    background
                } else {
                    *s * inv
                })
            })
            .collect();
        let report = TraceReport {
            traced_pixels: if traced { area } else { 0 },
            kept_pixels: if traced { 0 } else { area },
            samples: acc.samples,
            ..TraceReport::traced(Tracer::Path, rays, build, t0)
        };
        self.accumulated = Some(acc);
        Ok((report, pixels))
    }

    /// Tone-maps a target onto a window's surface; see
    /// [`radiant_raster::Renderer::present`]. Does nothing without a GPU.
    pub fn present(
        &mut self,
        target: &RenderTarget,
        view: &radiant_raster::wgpu::TextureView,
        format: radiant_raster::wgpu::TextureFormat,
        exposure: radiant_raster::Exposure,
    ) {
        if let Some(gpu) = self.gpu.as_mut() {
            gpu.present(target, view, format, exposure);
        }
    }

    /// A new render target on this renderer's device.
    pub fn create_target(&self, width: u32, height: u32) -> Result<RenderTarget, RenderError> {
        match &self.gpu {
            Some(g) => g.create_target(width, height),
            None => Err(RenderError::Gpu("this renderer has no GPU".into())),
        }
    }

    fn gpu_mut(&mut self) -> Result<&mut radiant_raster::Renderer, RenderError> {
        self.gpu
            .as_mut()
            .ok_or_else(|| RenderError::Gpu("this renderer has no GPU; use the CPU backend".into()))
    }
}

fn raster_settings(settings: &FrameSettings) -> RenderSettings {
    RenderSettings {
        force: settings.force,
        force_lobe: settings.force_lobe,
        // Ray-traced entities are left to the tracer, which composites them in.
        ray_traced_stand_in: None,
        background: settings.background,
        msaa: settings.msaa,
        shadows: settings.shadows,
        ..RenderSettings::default()
    }
}

/// Writes each `Some` pixel of `region` (row by row) into `image`; returns how many.
fn put_pixels(image: &mut Rgba32FImage, region: Region, pixels: &[Option<Vec3>]) -> u64 {
    let rw = (region.x1 - region.x0).max(1);
    let mut written = 0;
    for (i, p) in pixels.iter().enumerate() {
        if let Some(c) = p {
            let (x, y) = (region.x0 + i as u32 % rw, region.y0 + i as u32 / rw);
            image.put_pixel(x, y, image::Rgba([c.x, c.y, c.z, 1.0]));
            written += 1;
        }
    }
    written
}

fn to_image(
    width: u32,
    height: u32,
    pixels: impl Iterator<Item = Option<Vec3>>,
    background: Vec3,
) -> Rgba32FImage {
    let mut image = Rgba32FImage::new(width, height);
    for (p, v) in image.pixels_mut().zip(pixels) {
        let c = v.unwrap_or(background);
        p.0 = [c.x, c.y, c.z, 1.0];
    }
    image
}

fn view_of(world: &World, camera: Entity, width: u32, height: u32) -> Result<View, RenderError> {
    let (camera_component, transform) =
        Camera::placed(world, camera).ok_or(RenderError::NoCamera(camera))?;
    Ok(View {
        camera: camera_component,
        transform,
        width,
        height,
    })
}

fn has_ray_traced(world: &World, assets: &AssetStore, force: Option<Shading>) -> bool {
    world
        .query::<(
            Option<&Shading>,
            Option<&Handle<Material>>,
            Option<&Visible>,
            Option<&Handle<Mesh>>,
            Option<&AnalyticSphere>,
        )>()
        .iter()
        .any(|(s, m, v, mesh, sphere)| {
            (mesh.is_some() || sphere.is_some())
                && v.is_none_or(|v| v.0)
                && shading_of(s, force, m, assets) == Shading::RayTraced
        })
}

/// What an entity is shaded with in a frame ([`Shading::resolve`]: a forced radiosity leaves
/// non-diffuse materials their own frequency).
fn shading_of(
    own: Option<&Shading>,
    force: Option<Shading>,
    material: Option<&Handle<Material>>,
    assets: &AssetStore,
) -> Shading {
    let m = material
        .and_then(|h| assets.materials.get(*h))
        .copied()
        .unwrap_or_default();
    Shading::resolve(own, force, &m)
}

/// The screen rectangle that the visible ray-traced entities can cover: their world bounds
/// projected, or the whole image if any is behind the eye.
fn covered_region(
    world: &World,
    assets: &AssetStore,
    view: &View,
    force: Option<Shading>,
) -> Region {
    let full = Region::full(view.width, view.height);
    let aspect = view.camera.aspect_for(view.width, view.height);
    let vp: Mat4 = view.camera.projection_matrix(aspect) * Camera::view_matrix(&view.transform);
    let (mut x0, mut y0, mut x1, mut y1) = (
        f32::INFINITY,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NEG_INFINITY,
    );
    let mut any = false;
    for (mesh, sphere, shading, global, visible, material) in world
        .query::<(
            Option<&Handle<Mesh>>,
            Option<&AnalyticSphere>,
            Option<&Shading>,
            Option<&GlobalTransform>,
            Option<&Visible>,
            Option<&Handle<Material>>,
        )>()
        .iter()
    {
        let s = shading_of(shading, force, material, assets);
        if s != Shading::RayTraced || visible.is_some_and(|v| !v.0) {
            continue;
        }
        let local = match (sphere, mesh) {
            (Some(sp), _) => Aabb {
                min: Vec3::splat(-sp.radius.abs()),
                max: Vec3::splat(sp.radius.abs()),
            },
            (None, Some(h)) => match assets.meshes.get(*h) {
                Some(m) => m.aabb(),
                None => continue,
            },
            (None, None) => continue,
        };
        if local.is_empty() {
            continue;
        }
        let b = local.transformed(&global.copied().unwrap_or_default().0);
        for i in 0..8 {
            let c = Vec3::new(
                if i & 1 == 0 { b.min.x } else { b.max.x },
                if i & 2 == 0 { b.min.y } else { b.max.y },
                if i & 4 == 0 { b.min.z } else { b.max.z },
            );
            let clip: Vec4 = vp * c.extend(1.0);
            if clip.w <= 1e-6 {
                return full;
            }
            let ndc = clip.truncate() / clip.w;
            let px = (ndc.x + 1.0) * 0.5 * view.width as f32;
            let py = (1.0 - ndc.y) * 0.5 * view.height as f32;
            x0 = x0.min(px);
            x1 = x1.max(px);
            y0 = y0.min(py);
            y1 = y1.max(py);
            any = true;
        }
    }
    if !any {
        return Region {
            x0: 0,
            y0: 0,
            x1: 0,
            y1: 0,
        };
    }
    let clamp_x = |v: f32| v.clamp(0.0, view.width as f32) as u32;
    let clamp_y = |v: f32| v.clamp(0.0, view.height as f32) as u32;
    Region {
        x0: clamp_x(x0.floor() - 1.0),
        y0: clamp_y(y0.floor() - 1.0),
        x1: clamp_x(x1.ceil() + 1.0),
        y1: clamp_y(y1.ceil() + 1.0),
    }
}
