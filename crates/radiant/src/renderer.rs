//! The frame schedule: raster passes on the GPU, the ray-traced pass on the CPU, composited.

use std::time::Instant;

use glam::{Mat4, Vec3, Vec4};
use hecs::{Entity, World};
use image::Rgba32FImage;
use radiant_assets::AssetStore;
use radiant_radiosity::{
    Progress as RadiosityProgress, Radiosity, RadiosityReport, RadiositySettings,
};
use radiant_raster::{GpuContext, RenderError, RenderTarget};
use radiant_scene::{Camera, DrawList, LightSet, Lobe, Shading};
use radiant_trace::{
    BuildStats, LayerStats, RayCounts, Region, SceneCache, TraceSettings, TracedLayer, View,
    path_samples, path_sum, render_whitted,
};

use crate::report::{FrameReport, TraceReport, Tracer};
use crate::settings::{Backend, FrameSettings, Integrator};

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
    /// The frame's one walk of the world, read by every pass (kept for its mesh bounds).
    list: DrawList,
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
            list: DrawList::default(),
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
        self.list.gather(world, &*store, settings.gather());
        let report = self.radiosity.update_from(&self.list, &*store, progress);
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

    /// Poses the skinned and morphed meshes for a frame under `settings`, after
    /// [`propagate_transforms`](radiant_scene::propagate_transforms): every posed entity's
    /// joint palette and morph weights ([`pose::update_pose_inputs`](radiant_scene::pose::update_pose_inputs)),
    /// from which the raster passes pose its vertices on the GPU; and where a CPU pass will
    /// show the frame (the path tracer, `Backend::Cpu`, a ray-traced or radiosity entity, or
    /// such a forced shading), its vertices on the CPU too, into the store's posed meshes
    /// ([`pose::pose_meshes`](radiant_scene::pose::pose_meshes)). Returns how many posed
    /// entities changed pose (GPU frames) or were posed on the CPU.
    pub fn pose(
        &self,
        world: &mut World,
        store: &mut AssetStore,
        settings: &FrameSettings,
    ) -> usize {
        let cpu_shading = |s: &Shading| matches!(s, Shading::RayTraced | Shading::Radiosity);
        let cpu = settings.integrator == Integrator::Path
            || settings.backend == Backend::Cpu
            || self.gpu.is_none()
            || settings.force.as_ref().is_some_and(cpu_shading)
            || world.query::<&Shading>().iter().any(cpu_shading);
        if cpu {
            radiant_scene::pose::pose_meshes(world, &mut store.meshes)
        } else {
            radiant_scene::pose::update_pose_inputs(world)
        }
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
        self.list.gather(world, assets, settings.gather());
        let gpu = self.gpu.as_mut().ok_or_else(no_gpu)?;
        let raster = settings.raster();
        let stats = gpu.render_gathered(world, &self.list, assets, camera, target, &raster)?;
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
        } else if self.list.has_ray_traced() {
            // The traced pixels are blended over the target on the GPU: nothing is read back.
            let (mut trace, region, pixels) =
                self.trace_covered(world, assets, camera, (w, h), settings, true)?;
            trace.composited_pixels = self.gpu_mut()?.composite(target, region, &pixels)?.covered;
            report.trace = Some(trace);
        }
        report.total = start.elapsed();
        Ok(report)
    }

    /// The frame's list gathered for the tracer; hierarchies come from the cache.
    fn trace_scene(
        &mut self,
        assets: &AssetStore,
        settings: &FrameSettings,
    ) -> (radiant_trace::TraceScene, BuildStats) {
        self.builds += 1;
        // The path tracer is the reference radiosity is measured against: every entity by its
        // BRDF, not from its baked mesh.
        let baked = settings.integrator != Integrator::Path;
        self.cache.build_from(&self.list, assets, baked, |_| true)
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
        let whole = crate::farm::Part::whole(width, height, settings.trace.spp.max(1));
        self.render_part(world, assets, camera, settings, &whole, progress)
    }

    /// The raster frame of `settings` (every entity with its own model on the GPU, the
    /// ray-traced ones composited in), whole.
    fn render_raster(
        &mut self,
        world: &World,
        assets: &AssetStore,
        camera: Entity,
        (width, height): (u32, u32),
        settings: &FrameSettings,
    ) -> Result<(Rgba32FImage, FrameReport), RenderError> {
        let start = Instant::now();
        view_of(world, camera, width, height)?;
        self.list.gather(world, assets, settings.gather());
        let mut report = FrameReport {
            radiosity: self.baked.take(),
            ..FrameReport::default()
        };
        let gpu = self.gpu.as_mut().ok_or_else(no_gpu)?;
        let target = gpu.create_target(width, height)?;
        let raster = settings.raster();
        let mut stats = gpu.render_gathered(world, &self.list, assets, camera, &target, &raster)?;
        let mut image = target.read(gpu.context())?;
        // The read-back waited for the GPU anyway: this frame's own times are in.
        stats.pass_times = gpu.finish()?;
        report.raster = Some(stats);
        if self.list.has_ray_traced() {
            // The image is in memory already: composite there, in f32.
            let (mut trace, region, pixels) =
                self.trace_covered(world, assets, camera, (width, height), settings, false)?;
            trace.composited_pixels = put_pixels(&mut image, region, &pixels);
            report.trace = Some(trace);
        }
        report.total = start.elapsed();
        Ok((image, report))
    }

    /// Renders one part of a frame: the pixels of `part.region` (an image
    /// of the region's size) and, for the path tracer, only the samples `part.samples` of
    /// `settings.trace.spp` (their mean). Each pixel is the whole frame's, bit for bit: the
    /// tracers trace only the region (every pixel has its own sample streams) and the raster
    /// passes draw the whole frame and keep the region (a rasteriser's coverage and
    /// interpolation depend on the viewport). See [`farm`](crate::farm).
    pub fn render_part(
        &mut self,
        world: &World,
        assets: &AssetStore,
        camera: Entity,
        settings: &FrameSettings,
        part: &crate::farm::Part,
        progress: impl FnMut(u32, u32),
    ) -> Result<(Rgba32FImage, FrameReport), RenderError> {
        let (region, (width, height)) = (part.region, part.frame);
        let whole = region == Region::full(width, height);
        // (an empty whole frame is the target's error to give, not the part's)
        if !region.fits(width, height) || (region.area() == 0 && !whole) {
            return Err(RenderError::Part(format!(
                "the region {region:?} is not inside the {width} × {height} frame"
            )));
        }
        let start = Instant::now();
        let traced = settings.integrator == Integrator::Path || settings.backend == Backend::Cpu;
        if !traced {
            let (full, report) =
                self.render_raster(world, assets, camera, (width, height), settings)?;
            if whole {
                return Ok((full, report));
            }
            let crop = image::imageops::crop_imm(
                &full,
                region.x0,
                region.y0,
                region.width(),
                region.height(),
            )
            .to_image();
            return Ok((crop, report));
        }
        let view = view_of(world, camera, width, height)?;
        self.list.gather(world, assets, settings.gather());
        let mut report = FrameReport {
            radiosity: self.baked.take(),
            ..FrameReport::default()
        };
        let (scene, build) = self.trace_scene(assets, settings);
        let t0 = Instant::now();
        let background = settings.background.unwrap_or(scene.lights.ambient);
        let pixels: Vec<Option<Vec3>> = if settings.integrator == Integrator::Path {
            let samples = part.samples.start..part.samples.end.min(settings.trace.spp.max(1));
            if samples.is_empty() {
                return Err(RenderError::Part(format!(
                    "the samples {:?} are not within the {} a pixel takes",
                    part.samples, settings.trace.spp
                )));
            }
            let n = samples.len() as u32;
            let (sum, rays) = path_sum(&scene, &view, &settings.trace, region, samples, progress);
            report.trace = Some(TraceReport {
                traced_pixels: sum.len() as u64,
                samples: n,
                composited_pixels: sum.len() as u64,
                ..TraceReport::traced(Tracer::Path, rays, build, t0)
            });
            let inv = 1.0 / n as f32;
            sum.into_iter().map(|s| Some(s * inv)).collect()
        } else {
            let trace = settings.tracer();
            let (pixels, rays) = render_whitted(&scene, &view, &trace, region, false);
            report.trace = Some(TraceReport {
                traced_pixels: pixels.len() as u64,
                composited_pixels: pixels.len() as u64,
                ..TraceReport::traced(Tracer::WhittedCpuBackend, rays, build, t0)
            });
            pixels
        };
        let image = to_image(
            region.width(),
            region.height(),
            pixels.into_iter(),
            background,
        );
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
        let (scene, build) = self.trace_scene(assets, settings);
        let region = covered_region(&self.list, &view);
        let t0 = Instant::now();
        let trace = settings.tracer();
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
        let (scene, build) = self.trace_scene(assets, settings);
        let trace = settings.tracer();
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
        self.gpu.as_mut().ok_or_else(no_gpu)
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

fn no_gpu() -> RenderError {
    RenderError::Gpu("this renderer has no GPU; use the CPU backend".into())
}

/// The screen rectangle that the visible ray-traced entities can cover: their world bounds
/// projected, or the whole image if any is behind the eye.
fn covered_region(list: &DrawList, view: &View) -> Region {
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
    let traced = list.visible().filter(|d| d.shading == Shading::RayTraced);
    for b in traced.map(|d| d.bounds).filter(|b| !b.is_empty()) {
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
