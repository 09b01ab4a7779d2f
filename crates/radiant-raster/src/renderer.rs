//! The raster renderer: the stages of a frame in order, and what it reports.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use glam::Vec3;
use hecs::{Entity, World};
use radiant_scene::{DrawList, GatherOptions, Lobe, RenderAssets, Shading, Topology};

use crate::context::GpuContext;
use crate::encode::{Encoder, ShadowPass, TargetSetup};
use crate::environment::GpuEnvironment;
use crate::error::RenderError;
use crate::extract::{FrameData, extract};
use crate::hair::{HairPass, HairStats};
use crate::layout::InstanceData;
use crate::maps::MapsCache;
use crate::output::Exposure;
use crate::overlay::{Overlay, OverlayStats};
use crate::passes::caster::CasterPipelines;
use crate::passes::{Coverage, Layouts, PipelineBrdf, PipelineKey, Pipelines, RasterModel};
use crate::prepare::{FrameBuffers, MeshCache};
use crate::queue::{ViewQueue, queue};
use crate::shadow::{self, CasterInputs, MapCache, ShadowMaps, ShadowSettings};
use crate::stats::{FrameStats, PassStats, PassTimes, Substitution, Uploads};
use crate::target::RenderTarget;
use crate::timer::GpuTimer;
use crate::tonemap::Presenter;

/// Per-frame choices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Draw every entity at this frequency instead of its own (the CLI's `--shading`). Read
    /// by [`Renderer::render`], which gathers the frame's [`DrawList`]; a list given to
    /// [`Renderer::render_gathered`] carries its own.
    pub force: Option<Shading>,
    /// Evaluate every material with this lobe instead of its own (the CLI's
    /// `--shading blinn-phong`, with `force: Some(Shading::Phong)`); as `force`.
    pub force_lobe: Option<Lobe>,
    /// What to do with [`Shading::RayTraced`] entities: draw them with this raster model, or
    /// (with `None`) leave them out, for a caller that traces them itself.
    pub ray_traced_stand_in: Option<Shading>,
    /// Radiance of the background, where no entity is drawn; `None` shows the environment,
    /// the ambient light's radiance `La` (black without an ambient light) plus the
    /// environment image in each pixel's direction (the sky pass), as the tracers do.
    pub background: Option<Vec3>,
    /// 4× multisample anti-aliasing. Ignored (and reported in [`FrameStats::msaa`]) where
    /// the adapter cannot multisample the HDR format.
    pub msaa: bool,
    /// Where the flat pass computes its face colours (per pixel whenever the frame has shadow
    /// maps).
    pub flat_stage: FlatStage,
    /// Shadow maps: on by default.
    pub shadows: ShadowSettings,
}

/// Where the flat pass computes a face's colour. The colour is the same either way (the same
/// function of the same per-face inputs); only the cost differs: per corner it is evaluated
/// three times a face, per pixel once a covered pixel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FlatStage {
    /// Per draw, whichever is estimated to evaluate less: per pixel when the instances'
    /// projected bounding discs cover fewer pixels than the draw has corners (many small
    /// instances), per corner otherwise.
    #[default]
    Auto,
    /// Always in the vertex stage, per corner.
    Vertex,
    /// Always in the fragment stage, per covered pixel.
    Fragment,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            force: None,
            force_lobe: None,
            ray_traced_stand_in: Some(Shading::Phong),
            background: None,
            msaa: false,
            flat_stage: FlatStage::Auto,
            shadows: ShadowSettings::default(),
        }
    }
}

/// The reason given when ray-traced entities are drawn by the rasteriser.
pub const RAY_TRACED_STAND_IN_REASON: &str =
    "the ray-traced pass is not available here; drawn by the rasteriser instead";

/// Renders a world's entities with the GPU raster passes, each with its own shading model.
///
/// A frame runs five stages (see the crate guide): *extract* the world into plain frame data,
/// *prepare* it on the GPU, plan its *shadow* maps, *queue* each view's draws, and *encode*
/// them into one submission.
/// It keeps GPU copies of meshes (uploaded once per asset generation), materials, lights and
/// instance transforms (written only where they changed), and pipelines (created the first time
/// a key is drawn). The CPU never waits for the GPU: pass times are read back by a later frame
/// ([`FrameStats::pass_times`]) or by [`finish`](Self::finish).
pub struct Renderer {
    ctx: GpuContext,
    layouts: Layouts,
    pipelines: Pipelines,
    meshes: MeshCache,
    buffers: FrameBuffers,
    maps: MapsCache,
    timer: GpuTimer,
    casters: CasterPipelines,
    shadows: ShadowMaps,
    /// What each tile of the shadow atlas holds, so unchanged maps are not rendered again.
    shadow_cache: MapCache,
    /// The last frame's shadow maps.
    shadow_maps: Vec<shadow::ShadowMapInfo>,
    /// Frames rendered so far.
    frames: u64,
    presenter: Presenter,
    overlay: Overlay,
    hair: HairPass,
    /// The list [`Renderer::render`] gathers each frame (kept for its mesh bounds).
    list: DrawList,
    /// The environment image's prefiltered maps and the sky pass.
    environment: GpuEnvironment,
}

impl Renderer {
    /// A renderer on a host's device, for embedding in an application that already has one.
    pub fn new(ctx: GpuContext) -> Self {
        let device = &ctx.device;
        // GL's flat interpolation takes a triangle's last vertex (wgpu leaves its default);
        // the other backends take the first.
        let provoking_last = ctx.adapter.backend == format!("{:?}", wgpu::Backend::Gl);
        let layouts = Layouts::new(device);
        let maps = MapsCache::new(
            device,
            &ctx.queue,
            &layouts.maps,
            ctx.downlevel
                .flags
                .contains(wgpu::DownlevelFlags::ANISOTROPIC_FILTERING),
        );
        Self {
            layouts,
            pipelines: Pipelines::default(),
            // A software adapter (llvmpipe, lavapipe) runs the posing shader on the CPU's
            // own cores, slower than posing there natively and uploading (measured in
            // docs/results/animation.md): it poses on the CPU unless asked.
            meshes: MeshCache::new(
                &ctx.device,
                &ctx.downlevel,
                provoking_last,
                ctx.adapter.device_type != format!("{:?}", wgpu::DeviceType::Cpu),
            ),
            buffers: FrameBuffers::new(device),
            maps,
            timer: GpuTimer::new(&ctx),
            casters: CasterPipelines::default(),
            shadows: ShadowMaps::new(device),
            shadow_cache: MapCache::default(),
            shadow_maps: Vec::new(),
            frames: 0,
            presenter: Presenter::new(device),
            overlay: Overlay::new(device),
            hair: HairPass::new(device),
            list: DrawList::default(),
            environment: GpuEnvironment::new(device, &ctx.queue),
            ctx,
        }
    }

    /// A renderer with a device of its own; see [`GpuContext::headless`].
    pub fn headless() -> Result<Self, RenderError> {
        Ok(Self::new(GpuContext::headless()?))
    }

    /// The device, queue and adapter this renderer uses.
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// A new render target of `width × height` pixels on this renderer's device.
    pub fn create_target(&self, width: u32, height: u32) -> Result<RenderTarget, RenderError> {
        RenderTarget::new(&self.ctx, width, height)
    }

    /// The shadow maps of the last frame rendered, light by light (a cube's six faces, a
    /// directional light's cascades nearest first): what a texel of each measures.
    pub fn shadow_maps(&self) -> &[shadow::ShadowMapInfo] {
        &self.shadow_maps
    }

    /// Whether skinned and morphed meshes are posed on the GPU (a compute pass); otherwise
    /// they are posed on the CPU and uploaded each changed frame. By default a hardware
    /// adapter poses on the GPU and a software one (llvmpipe, lavapipe) on the CPU.
    pub fn poses_on_gpu(&self) -> bool {
        self.meshes.poses_on_gpu()
    }

    /// Poses on the GPU (`true`, where the device runs compute shaders) or on the CPU;
    /// returns whether posing is on the GPU now.
    pub fn set_gpu_posing(&mut self, on: bool) -> bool {
        self.meshes.set_gpu_posing(on)
    }

    /// How many pipelines have been created so far (one per model and winding drawn).
    pub fn pipeline_count(&self) -> usize {
        self.pipelines.len()
    }

    /// Compiles every pipeline an opaque, single-sided triangle frame could need (each model,
    /// BRDF and winding; with `msaa`, the multisampled ones too, where the device can), so that
    /// such frames never stall on shader compilation, and the opaque shadow caster's (at the
    /// default slope bias) with the atlas's tile clear. The rarer variants (double-sided,
    /// cut-out, lines and points) and every other pipeline are created the first time they
    /// are drawn.
    pub fn prepare_pipelines(&mut self, msaa: bool) {
        let caster = crate::passes::caster::CasterKey {
            cut_out: false,
            blended: false,
            slope_bias_bits: ShadowSettings::default().slope_bias.to_bits(),
        };
        self.casters.get(&self.ctx.device, &self.layouts, caster);
        self.casters.clear_tile(&self.ctx.device);
        let mut counts = vec![1];
        if msaa && self.ctx.msaa4 {
            counts.push(crate::target::MSAA_SAMPLES);
        }
        for samples in counts {
            for model in RasterModel::ALL {
                for brdf in PipelineBrdf::ALL {
                    for mirrored in [false, true] {
                        let stages: &[bool] = if model == RasterModel::Flat {
                            &[false, true]
                        } else {
                            &[false]
                        };
                        for &flat_per_pixel in stages {
                            for shadowed in [false, true] {
                                // Flat draws are per pixel whenever the frame has maps.
                                if shadowed && model == RasterModel::Flat && !flat_per_pixel {
                                    continue;
                                }
                                let key = PipelineKey {
                                    model,
                                    brdf: model.pipeline_brdf(brdf),
                                    mirrored,
                                    samples,
                                    flat_per_pixel,
                                    topology: Topology::Triangles,
                                    double_sided: false,
                                    coverage: Coverage::Opaque,
                                    shadowed,
                                };
                                self.pipelines.get(&self.ctx.device, &self.layouts, key);
                            }
                        }
                    }
                }
            }
        }
    }

    /// Renders `world` as seen from `camera` into `target`, and reports what it did.
    ///
    /// Run [`propagate_transforms`](radiant_scene::propagate_transforms) first. Entities need a
    /// `Handle<Mesh>`; those without a `Handle<Material>` use
    /// [`Material::default`](radiant_scene::Material::default), those without a
    /// `GlobalTransform` sit at the origin, and those without [`Shading`] are drawn with Phong.
    /// Errors are returned, never panicked: a mesh that fails validation is left out and named
    /// in [`FrameStats::invalid`]. The frame is submitted, not waited for.
    pub fn render(
        &mut self,
        world: &World,
        assets: &impl RenderAssets,
        camera: Entity,
        target: &RenderTarget,
        settings: &RenderSettings,
    ) -> Result<FrameStats, RenderError> {
        let mut list = std::mem::take(&mut self.list);
        let options = GatherOptions {
            force: settings.force,
            force_lobe: settings.force_lobe,
        };
        list.gather(world, assets, options);
        let result = self.render_gathered(world, &list, assets, camera, target, settings);
        self.list = list;
        result
    }

    /// [`render`](Self::render) from a frame's [`DrawList`], gathered by the caller (who
    /// reads it for its own passes too): the list's shading options apply, not `settings`'s
    /// `force` and `force_lobe`. `world` is read for the camera alone.
    pub fn render_gathered(
        &mut self,
        world: &World,
        list: &DrawList,
        assets: &impl RenderAssets,
        camera: Entity,
        target: &RenderTarget,
        settings: &RenderSettings,
    ) -> Result<FrameStats, RenderError> {
        let start = Instant::now();
        let validation = self
            .ctx
            .device
            .push_error_scope(wgpu::ErrorFilter::Validation);
        let oom = self
            .ctx
            .device
            .push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let result = self.render_inner(world, list, assets, camera, target, settings);
        let oom_err = pollster::block_on(oom.pop());
        let validation_err = pollster::block_on(validation.pop());
        if let Some(e) = validation_err.or(oom_err) {
            self.shadow_cache.forget();
            return Err(RenderError::Gpu(e.to_string()));
        }
        if result.is_err() {
            self.shadow_cache.forget();
        }
        let mut stats = result?;
        stats.frame_time = start.elapsed();
        Ok(stats)
    }

    /// A frame's stages, in order: extract, prepare, shadows, queue, encode and submit.
    fn render_inner(
        &mut self,
        world: &World,
        list: &DrawList,
        assets: &impl RenderAssets,
        camera: Entity,
        target: &RenderTarget,
        settings: &RenderSettings,
    ) -> Result<FrameStats, RenderError> {
        self.timer.collect(&self.ctx)?;
        self.frames += 1;
        let size = (target.width(), target.height());
        let max_table_bytes = self.ctx.device.limits().max_storage_buffer_binding_size;
        let mut uploads = Uploads::default();
        let environment = self.environment.prepare(
            (&self.ctx.device, &self.ctx.queue),
            list,
            assets,
            (
                &mut uploads.environment_bytes,
                &mut uploads.environment_time,
            ),
        );
        let mut frame = extract(
            world,
            list,
            assets,
            camera,
            size,
            settings,
            max_table_bytes,
            environment,
        )?;

        let samples = if settings.msaa && self.ctx.msaa4 {
            crate::target::MSAA_SAMPLES
        } else {
            1
        };
        self.prepare_meshes(assets, &list.poses, &mut frame, &mut uploads);
        let gpu = (&self.ctx.device, &self.ctx.queue);
        let hair = self
            .hair
            .prepare(gpu, &list.hair, assets, size, samples > 1, &mut uploads);
        let shadow_settings = self.shadow_settings(settings);
        let mut plan = self.plan_shadows(&mut frame, &shadow_settings, &mut uploads);
        self.prepare_buffers(&frame, assets, &mut uploads);

        // Queue the camera's view and each shadow layer's casters; then the instances every
        // view queued.
        let mut instances = Vec::new();
        let shadowed = !plan.slots.is_empty();
        let (items, flat_stage) = (&frame.items, settings.flat_stage);
        let camera_view = queue(
            &frame.views[0],
            items,
            &self.meshes,
            flat_stage,
            shadowed,
            &mut instances,
        );
        let caster_draws =
            self.queue_casters(&frame, assets, &mut plan, &shadow_settings, &mut instances);
        let gpu = (&self.ctx.device, &self.ctx.queue);
        uploads.instance_bytes = self.buffers.upload_instances(gpu, &instances);

        let setup = TargetSetup {
            samples,
            background: settings.background.unwrap_or(frame.lights.ambient),
            shadowed,
            sky: settings.background.is_none() && frame.lights.environment.params[3] > 0.0,
        };
        let shadow_views = (
            frame.views.len() - plan.layers.len(),
            shadow_settings.slope_bias,
        );
        let passes = self.encode_and_submit(
            &camera_view,
            &mut plan,
            shadow_views,
            &caster_draws,
            target,
            &setup,
        )?;
        let msaa = samples > 1;
        Ok(self.frame_stats(frame, &camera_view, passes, uploads, msaa, plan.stats, hair))
    }

    /// What the frame did.
    #[allow(clippy::too_many_arguments)]
    fn frame_stats(
        &self,
        frame: FrameData,
        camera_view: &ViewQueue,
        passes: Vec<PassStats>,
        uploads: Uploads,
        msaa: bool,
        shadows: shadow::ShadowStats,
        hair: HairStats,
    ) -> FrameStats {
        FrameStats {
            frame: self.frames,
            skipped: camera_view
                .skipped(&frame.hidden)
                .into_iter()
                .map(|(m, r)| (m.shading(), r))
                .collect(),
            substitutions: substitutions(frame.substituted),
            visible_entities: camera_view.drawn(),
            culled_entities: camera_view.culled(),
            hidden_entities: frame.hidden.values().sum(),
            invalid: frame.problems.into_list(),
            lights: frame.lights.count as usize,
            uploads,
            timing: self.timer.timing(),
            pass_times: self.timer.latest().cloned(),
            msaa,
            shadows,
            hair,
            passes,
            frame_time: Duration::ZERO,
        }
    }

    /// Uploads the meshes the frame's items and shadow-only casters draw, where new or changed.
    fn prepare_meshes(
        &mut self,
        assets: &impl RenderAssets,
        poses: &[radiant_scene::DrawnPose],
        frame: &mut FrameData,
        uploads: &mut Uploads,
    ) {
        let gpu = (&self.ctx.device, &self.ctx.queue);
        let (layouts, problems) = (&self.layouts, &mut frame.problems);
        self.meshes
            .prepare(gpu, layouts, assets, &frame.items, poses, uploads, problems);
        if !frame.shadow_only.is_empty() {
            self.meshes.prepare(
                gpu,
                layouts,
                assets,
                &frame.shadow_only,
                poses,
                uploads,
                problems,
            );
        }
    }

    /// The frame's shadow settings, the map resolution within the device's limit.
    fn shadow_settings(&self, settings: &RenderSettings) -> ShadowSettings {
        let mut s = settings.shadows;
        s.resolution = s
            .resolution
            .clamp(1, self.ctx.device.limits().max_texture_dimension_2d);
        s
    }

    /// The shadow stage's plan: which lights get maps, from the bounds of what receives and
    /// casts shadows (meshes and hair); a view for each of their layers, appended to the
    /// frame's views; the atlas sized for them.
    fn plan_shadows(
        &mut self,
        frame: &mut FrameData,
        settings: &ShadowSettings,
        uploads: &mut Uploads,
    ) -> shadow::ShadowPlan {
        let camera = &frame.views[0];
        let (mut receivers, mut casters) =
            shadow::bounds(&frame.items, &frame.shadow_only, &self.meshes, camera);
        let (hair_casters, hair_receivers) = self.hair.bounds();
        casters.extend(hair_casters);
        receivers.extend(
            hair_receivers
                .into_iter()
                .filter(|s| camera.frustum.intersects_sphere(s.center, s.radius)),
        );
        let max_dimension = self.ctx.device.limits().max_texture_dimension_2d;
        let plan = shadow::plan(
            &frame.lights.set,
            &receivers,
            &casters,
            camera,
            settings,
            max_dimension,
        );
        self.shadow_maps = plan.infos();
        frame
            .views
            .extend(plan.layers.iter().map(|l| l.view.clone()));
        let gpu = (&self.ctx.device, &self.ctx.queue);
        uploads.shadow_bytes = self.shadows.prepare(gpu, &plan, settings);
        plan
    }

    /// Uploads the frame's uniforms, lights, materials and tables, and its items' maps.
    fn prepare_buffers(
        &mut self,
        frame: &FrameData,
        assets: &impl RenderAssets,
        uploads: &mut Uploads,
    ) {
        let gpu = (&self.ctx.device, &self.ctx.queue);
        self.buffers.prepare(
            gpu,
            &self.layouts,
            frame,
            assets,
            (&self.shadows, &self.environment),
            uploads,
        );
        let maps = frame
            .items
            .iter()
            .chain(&frame.shadow_only)
            .filter_map(|i| i.maps);
        self.maps
            .prepare(gpu, &self.layouts.maps, assets, maps, uploads);
    }

    /// Queues each rendered shadow layer's casters into `instances`; a layer whose signature
    /// the atlas already holds is reused: its casters' instances are dropped again, and
    /// nothing is drawn into its tile. The layers to draw, with their casters.
    fn queue_casters(
        &mut self,
        frame: &FrameData,
        assets: &impl RenderAssets,
        plan: &mut shadow::ShadowPlan,
        settings: &ShadowSettings,
        instances: &mut Vec<InstanceData>,
    ) -> Vec<(usize, Vec<shadow::CasterDraw>)> {
        let texture_generation = |t| assets.textures().generation(t).unwrap_or(0);
        let inputs = CasterInputs {
            meshes: &self.meshes,
            texture_generation: &texture_generation,
            materials: shadow::words_hash(&frame.material_words),
            slope_bias: settings.slope_bias,
            hair: self.hair.caster_signature(),
        };
        let atlas = (self.shadows.generation, plan.tile, plan.grid);
        let mut caster_draws = Vec::new();
        for (i, layer) in plan.layers.iter().enumerate().filter(|(_, l)| l.render) {
            let first_instance = instances.len();
            let items = frame.items.iter().chain(&frame.shadow_only);
            let draws = shadow::queue_casters(&layer.view, items, &self.meshes, instances);
            let signature = shadow::signature(&layer.view, &draws, instances, &inputs);
            if self.shadow_cache.holds(atlas, i, signature) {
                instances.truncate(first_instance);
                plan.stats.maps_reused += 1;
            } else {
                caster_draws.push((i, draws));
            }
        }
        plan.stats.maps_rendered = caster_draws.len() as u32;
        caster_draws
    }

    /// Encodes the shadow layers' caster passes (`shadow_views`: the first layer's view and
    /// the slope bias) and the camera's view into `target`, and submits them without waiting.
    /// The camera view's passes.
    fn encode_and_submit(
        &mut self,
        camera_view: &ViewQueue,
        plan: &mut shadow::ShadowPlan,
        (first_layer_view, slope_bias): (usize, f32),
        caster_draws: &[(usize, Vec<shadow::CasterDraw>)],
        target: &RenderTarget,
        setup: &TargetSetup,
    ) -> Result<Vec<PassStats>, RenderError> {
        let slot = self.timer.free_slot(&self.ctx)?;
        let mut encoder = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("radiant frame"),
            });
        let sky = setup.sky.then(|| {
            self.environment
                .sky(&self.ctx.device, &self.layouts, setup.samples)
        });
        let mut encode = Encoder {
            sky,
            ctx: &self.ctx,
            layouts: &self.layouts,
            pipelines: &mut self.pipelines,
            meshes: &self.meshes,
            buffers: &self.buffers,
            maps: &self.maps,
            timer: &self.timer,
            casters: &mut self.casters,
            shadows: &self.shadows,
            hair: &mut self.hair,
        };
        let shadow_passes: Vec<ShadowPass<'_>> = caster_draws
            .iter()
            .map(|(layer, draws)| {
                let (x, y) = plan.tile_origin(*layer);
                ShadowPass {
                    view: first_layer_view + layer,
                    tile: (x, y, plan.tile),
                    draws,
                }
            })
            .collect();
        plan.stats.caster_draws = encode.encode_shadows(&mut encoder, &shadow_passes, slope_bias);
        let passes = encode.encode_view(&mut encoder, 0, camera_view, target, setup, 0);
        self.timer.resolve(&mut encoder, slot, passes.len());
        let submitted = Instant::now();
        let submission = self.ctx.queue.submit([encoder.finish()]);
        let models = passes.iter().map(|p| p.model).collect();
        self.timer.submitted(
            &self.ctx.queue,
            slot,
            (self.frames, submission),
            models,
            submitted,
        );
        Ok(passes)
    }

    /// Waits for the GPU to finish every frame submitted so far and returns the pass times of
    /// the latest timed one (normally the last frame rendered). Frames themselves never wait;
    /// a benchmark or a one-shot render calls this to see its own frame's times.
    pub fn finish(&mut self) -> Result<Option<PassTimes>, RenderError> {
        self.timer.wait(&self.ctx)?;
        Ok(self.timer.latest().cloned())
    }

    /// Blends `pixels` over `rect` of `target` on the GPU: each `Some` radiance replaces the
    /// target's pixel, each `None` keeps it. `pixels` runs row by row over `rect`. Only the
    /// rectangle is uploaded, and nothing is read back; see the `overlay` module.
    ///
    /// A rectangle outside the target, or a pixel count that does not fill it, is an error.
    pub fn composite(
        &mut self,
        target: &RenderTarget,
        rect: radiant_scene::Region,
        pixels: &[Option<Vec3>],
    ) -> Result<OverlayStats, RenderError> {
        self.overlay.composite(&self.ctx, target, rect, pixels)
    }

    /// Tone-maps `target` onto a window's surface texture (`view`, of format `format`), with
    /// `exposure`. The sRGB encoding is done by the format if it is an `*Srgb` one, and in the
    /// shader otherwise, so the surface shows what the PNG output would.
    pub fn present(
        &mut self,
        target: &RenderTarget,
        view: &wgpu::TextureView,
        format: wgpu::TextureFormat,
        exposure: Exposure,
    ) {
        self.presenter
            .present(&self.ctx, target, view, format, exposure);
    }
}

/// The frame's stand-ins, as [`FrameStats::substitutions`] lists them.
fn substitutions(substituted: BTreeMap<(Shading, Shading), usize>) -> Vec<Substitution> {
    substituted
        .into_iter()
        .map(|((requested, drawn_with), entities)| Substitution {
            requested,
            drawn_with,
            entities,
            reason: RAY_TRACED_STAND_IN_REASON,
        })
        .collect()
}
