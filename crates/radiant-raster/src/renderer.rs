//! The raster renderer: gather, sync, passes, statistics.

use std::collections::{BTreeMap, HashMap};
use std::time::{Duration, Instant};

use glam::{Mat3, Vec3};
use hecs::{Entity, World};
use radiant_scene::{
    Camera, GlobalTransform, Handle, Lobe, Material, Mesh, Projection, RenderAssets, Shading,
    Transform, Visible, collect_lights,
};
use radiant_shading::{LIGHT_WORDS, MATERIAL_WORDS, pack_light, pack_material};

use crate::context::GpuContext;
use crate::cull::Frustum;
use crate::error::RenderError;
use crate::output::Exposure;
use crate::passes::{INSTANCE_STRIDE, Layouts, PipelineKey, Pipelines, RasterModel};
use crate::stats::{FrameStats, PassStats, SkipReason, Substitution, Timing};
use crate::sync::{MeshSlot, SyncedBuffer, upload_mesh};
use crate::target::{RenderTarget, map_read};
use crate::tonemap::Presenter;

/// Per-frame choices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Draw every entity at this frequency instead of its own (the CLI's `--shading`).
    pub force: Option<Shading>,
    /// Evaluate every material with this lobe instead of its own (the CLI's
    /// `--shading blinn-phong`, with `force: Some(Shading::Phong)`).
    pub force_lobe: Option<Lobe>,
    /// What to do with [`Shading::RayTraced`] entities: draw them with this raster model, or
    /// (with `None`) leave them out, for a caller that traces them itself.
    pub ray_traced_stand_in: Option<Shading>,
    /// Radiance of the background, where no entity is drawn.
    pub background: Vec3,
    /// 4× multisample anti-aliasing. Ignored (and reported in [`FrameStats::msaa`]) where
    /// the adapter cannot multisample the HDR format.
    pub msaa: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            force: None,
            force_lobe: None,
            ray_traced_stand_in: Some(Shading::Phong),
            background: Vec3::ZERO,
            msaa: false,
        }
    }
}

/// The reason given when ray-traced entities are drawn by the rasteriser.
pub const RAY_TRACED_STAND_IN_REASON: &str =
    "the ray-traced pass is not available here; drawn by the rasteriser instead";

/// Renders a world's entities with the GPU raster passes, each with its own shading model.
///
/// It keeps GPU copies of meshes (uploaded once per asset generation), materials, lights and
/// instance transforms (written only where they changed), and pipelines (created the first time
/// a model is drawn).
pub struct Renderer {
    ctx: GpuContext,
    layouts: Layouts,
    pipelines: Pipelines,
    meshes: HashMap<Handle<Mesh>, MeshSlot>,
    frame_buf: SyncedBuffer,
    lights_buf: SyncedBuffer,
    materials_buf: SyncedBuffer,
    instances_buf: SyncedBuffer,
    frame_group: Option<(wgpu::BindGroup, [u64; 3])>,
    separate_index_storage: bool,
    timestamps: Option<Timestamps>,
    presenter: Presenter,
}

struct Timestamps {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
}

/// One draw: all instances of one mesh in one model with one winding.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
struct GroupKey {
    model: RasterModel,
    lobe: Lobe,
    mirrored: bool,
    mesh: Handle<Mesh>,
}

#[derive(Default, Clone, Copy)]
struct ModelCount {
    drawn: usize,
    culled: usize,
    hidden: usize,
}

const MAX_PASSES: u32 = RasterModel::ALL.len() as u32;

impl Renderer {
    /// A renderer on a host's device, for embedding in an application that already has one.
    pub fn new(ctx: GpuContext) -> Self {
        let device = &ctx.device;
        let layouts = Layouts::new(device);
        let storage = wgpu::BufferUsages::STORAGE;
        let timestamps = ctx.adapter.timestamps.then(|| Timestamps {
            queries: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("radiant pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: MAX_PASSES * 2,
            }),
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("radiant timestamp resolve"),
                size: MAX_PASSES as u64 * 16,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            readback: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("radiant timestamp readback"),
                size: MAX_PASSES as u64 * 16,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            }),
        });
        // Where an index buffer may not also be bound as storage, the flat pass gets a copy.
        let separate_index_storage = !ctx
            .downlevel
            .flags
            .contains(wgpu::DownlevelFlags::UNRESTRICTED_INDEX_BUFFER);
        Self {
            frame_buf: SyncedBuffer::new(
                device,
                "radiant frame",
                wgpu::BufferUsages::UNIFORM,
                FRAME_BYTES as u64,
            ),
            lights_buf: SyncedBuffer::new(
                device,
                "radiant lights",
                storage,
                (LIGHT_WORDS * 4) as u64,
            ),
            materials_buf: SyncedBuffer::new(
                device,
                "radiant materials",
                storage,
                (MATERIAL_WORDS * 4) as u64,
            ),
            instances_buf: SyncedBuffer::new(
                device,
                "radiant instances",
                wgpu::BufferUsages::VERTEX,
                INSTANCE_STRIDE,
            ),
            presenter: Presenter::new(device),
            layouts,
            pipelines: Pipelines::default(),
            meshes: HashMap::new(),
            frame_group: None,
            separate_index_storage,
            timestamps,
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

    /// How many pipelines have been created so far (one per model and winding drawn).
    pub fn pipeline_count(&self) -> usize {
        self.pipelines.len()
    }

    /// Compiles every pipeline a frame could need (each model, both windings; with `msaa`, the
    /// multisampled ones too, where the device can), so that no later frame stalls on shader
    /// compilation. Pipelines are otherwise created the first time they are drawn.
    pub fn prepare_pipelines(&mut self, msaa: bool) {
        let mut counts = vec![1];
        if msaa && self.ctx.msaa4 {
            counts.push(crate::target::MSAA_SAMPLES);
        }
        for samples in counts {
            for model in RasterModel::ALL {
                for lobe in [Lobe::Phong, Lobe::BlinnPhong] {
                    for mirrored in [false, true] {
                        let key = PipelineKey {
                            model,
                            lobe: model.pipeline_lobe(lobe),
                            mirrored,
                            samples,
                        };
                        self.pipelines.get(&self.ctx.device, &self.layouts, key);
                    }
                }
            }
        }
    }

    /// Renders `world` as seen from `camera` into `target`, and reports what it did.
    ///
    /// Run [`propagate_transforms`](radiant_scene::propagate_transforms) first. Entities need a
    /// `Handle<Mesh>`; those without a `Handle<Material>` use [`Material::default`], those
    /// without a `GlobalTransform` sit at the origin, and those without [`Shading`] are drawn
    /// with Phong. Errors are returned, never panicked: a mesh that fails validation is left out
    /// and named in [`FrameStats::invalid`].
    pub fn render(
        &mut self,
        world: &World,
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
        let result = self.render_inner(world, assets, camera, target, settings);
        let oom_err = pollster::block_on(oom.pop());
        let validation_err = pollster::block_on(validation.pop());
        if let Some(e) = validation_err.or(oom_err) {
            return Err(RenderError::Gpu(e.to_string()));
        }
        let mut stats = result?;
        stats.frame_time = start.elapsed();
        Ok(stats)
    }

    fn render_inner(
        &mut self,
        world: &World,
        assets: &impl RenderAssets,
        camera: Entity,
        target: &RenderTarget,
        settings: &RenderSettings,
    ) -> Result<FrameStats, RenderError> {
        let mut stats = FrameStats {
            timing: if self.timestamps.is_some() {
                Timing::GpuTimestamps
            } else {
                Timing::CpuClock
            },
            ..FrameStats::default()
        };
        let (device, queue) = (self.ctx.device.clone(), self.ctx.queue.clone());

        // Camera.
        let cam = *world
            .get::<&Camera>(camera)
            .map_err(|_| RenderError::NoCamera(camera))?;
        let cam_global = world
            .get::<&GlobalTransform>(camera)
            .map(|g| *g)
            .or_else(|_| {
                world
                    .get::<&Transform>(camera)
                    .map(|t| GlobalTransform(t.to_affine()))
            })
            .unwrap_or_default();
        let aspect = cam.aspect_for(target.width(), target.height());
        let view_proj = cam.projection_matrix(aspect) * Camera::view_matrix(&cam_global);
        let frustum = Frustum::new(&view_proj);

        // Lights.
        let lights = collect_lights(world);
        stats.lights = lights.lights.len();
        let mut light_words: Vec<f32> =
            Vec::with_capacity(lights.lights.len().max(1) * LIGHT_WORDS);
        for l in &lights.lights {
            light_words.extend_from_slice(&pack_light(l));
        }
        if light_words.is_empty() {
            light_words.extend_from_slice(&[0.0; LIGHT_WORDS]);
        }
        stats.uploads.light_bytes =
            self.lights_buf
                .sync(&device, &queue, bytemuck::cast_slice(&light_words));

        // Frame uniform.
        let eye = cam_global.translation();
        let toward_camera = cam_global.transform_vector(Vec3::Z).normalize_or(Vec3::Z);
        let ortho = matches!(cam.projection, Projection::Orthographic { .. });
        let mut frame_words = [0f32; FRAME_BYTES / 4];
        frame_words[0..16].copy_from_slice(&view_proj.to_cols_array());
        frame_words[16..19].copy_from_slice(&eye.to_array());
        frame_words[19] = f32::from_bits(lights.lights.len() as u32);
        frame_words[20..23].copy_from_slice(&lights.ambient.to_array());
        frame_words[23] = f32::from_bits(ortho as u32);
        frame_words[24..27].copy_from_slice(&toward_camera.to_array());
        stats.uploads.frame_bytes =
            self.frame_buf
                .sync(&device, &queue, bytemuck::cast_slice(&frame_words));

        // Materials: index 0 is the default material, then every material in the store. The
        // lobe a draw evaluates (the frame's forced one, or the material's) is its pipeline's,
        // so forcing a lobe changes no material bytes.
        let mut material_words: Vec<f32> = pack_material(&Material::default()).to_vec();
        let mut material_index: HashMap<Handle<Material>, u32> = HashMap::new();
        for (i, (h, m)) in assets.materials().iter().enumerate() {
            material_words.extend_from_slice(&pack_material(m));
            material_index.insert(h, i as u32 + 1);
        }
        stats.uploads.material_bytes =
            self.materials_buf
                .sync(&device, &queue, bytemuck::cast_slice(&material_words));

        // Meshes: upload what is new or changed; forget what left the store.
        self.meshes.retain(|h, _| assets.meshes().contains(*h));

        // Gather: group visible entities by (model, winding, mesh).
        let mut groups: BTreeMap<GroupKey, Vec<[f32; 32]>> = BTreeMap::new();
        let mut counts: HashMap<RasterModel, ModelCount> = HashMap::new();
        let mut substituted: BTreeMap<(Shading, Shading), usize> = BTreeMap::new();
        let mut invalid: BTreeMap<String, usize> = BTreeMap::new();
        for (mesh_h, material_h, shading, global, visible) in world
            .query::<(
                &Handle<Mesh>,
                Option<&Handle<Material>>,
                Option<&Shading>,
                Option<&GlobalTransform>,
                Option<&Visible>,
            )>()
            .iter()
        {
            let requested = Shading::in_frame(shading, settings.force);
            let model = match RasterModel::from_shading(requested) {
                Some(m) => m,
                None => match settings
                    .ray_traced_stand_in
                    .and_then(RasterModel::from_shading)
                {
                    Some(m) => {
                        *substituted.entry((requested, m.shading())).or_default() += 1;
                        m
                    }
                    None => continue,
                },
            };
            let count = counts.entry(model).or_default();
            if visible.is_some_and(|v| !v.0) {
                count.hidden += 1;
                stats.hidden_entities += 1;
                continue;
            }
            let Some(mesh) = assets.meshes().get(*mesh_h) else {
                *invalid
                    .entry(format!("{mesh_h:?}: the mesh is not in the store"))
                    .or_default() += 1;
                continue;
            };
            let generation = assets.meshes().generation(*mesh_h).unwrap_or(0);
            if self
                .meshes
                .get(mesh_h)
                .is_none_or(|s| s.generation() != generation)
            {
                let (slot, bytes) = upload_mesh(
                    &device,
                    &queue,
                    &self.layouts.mesh_storage,
                    self.separate_index_storage,
                    mesh,
                    generation,
                );
                if bytes > 0 {
                    stats.uploads.mesh_bytes += bytes;
                    stats.uploads.meshes += 1;
                }
                self.meshes.insert(*mesh_h, slot);
            }
            let gpu = match &self.meshes[mesh_h] {
                MeshSlot::Ready(m) => m,
                MeshSlot::Invalid { error, .. } => {
                    *invalid.entry(format!("{mesh_h:?}: {error}")).or_default() += 1;
                    continue;
                }
            };
            let global = global.copied().unwrap_or_default();
            let sphere = gpu.sphere.transformed(&global.0);
            if !frustum.intersects_sphere(sphere.center, sphere.radius) {
                count.culled += 1;
                stats.culled_entities += 1;
                continue;
            }
            count.drawn += 1;
            stats.visible_entities += 1;
            let material = match material_h {
                None => 0,
                Some(h) => match material_index.get(h) {
                    Some(&i) => i,
                    None => {
                        *invalid
                            .entry(format!("{h:?}: the material is not in the store; drawn with the default material"))
                            .or_default() += 1;
                        0
                    }
                },
            };
            let lobe = settings.force_lobe.unwrap_or_else(|| {
                material_h
                    .and_then(|h| assets.materials().get(*h))
                    .map_or(Material::default().lobe, |m| m.lobe)
            });
            let mirrored = global.flips_winding();
            groups
                .entry(GroupKey {
                    model,
                    lobe: model.pipeline_lobe(lobe),
                    mirrored,
                    mesh: *mesh_h,
                })
                .or_default()
                .push(instance_words(&global, material, mirrored));
        }
        stats.invalid = invalid
            .into_iter()
            .map(|(what, n)| {
                if n > 1 {
                    format!("{what} ({n} entities)")
                } else {
                    what
                }
            })
            .collect();
        stats.substitutions = substituted
            .into_iter()
            .map(|((requested, drawn_with), entities)| Substitution {
                requested,
                drawn_with,
                entities,
                reason: RAY_TRACED_STAND_IN_REASON,
            })
            .collect();

        // Instances, in group order.
        let mut instance_words: Vec<f32> = Vec::new();
        let mut ranges: Vec<(GroupKey, std::ops::Range<u32>)> = Vec::new();
        for (key, list) in &groups {
            let first = (instance_words.len() / 32) as u32;
            for w in list {
                instance_words.extend_from_slice(w);
            }
            ranges.push((*key, first..first + list.len() as u32));
        }
        if instance_words.is_empty() {
            instance_words.extend_from_slice(&[0.0; 32]);
        }
        stats.uploads.instance_bytes =
            self.instances_buf
                .sync(&device, &queue, bytemuck::cast_slice(&instance_words));

        // The frame bind group follows buffer reallocations.
        let gens = [
            self.frame_buf.generation,
            self.lights_buf.generation,
            self.materials_buf.generation,
        ];
        if self.frame_group.as_ref().is_none_or(|(_, g)| *g != gens) {
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("radiant frame"),
                layout: &self.layouts.frame,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: self.frame_buf.buffer.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: self.lights_buf.buffer.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: self.materials_buf.buffer.as_entire_binding(),
                    },
                ],
            });
            self.frame_group = Some((group, gens));
        }

        // Passes: one per model present, in a fixed order.
        for model in RasterModel::ALL {
            let c = counts.get(&model).copied().unwrap_or_default();
            if c.drawn == 0 {
                let reason = if c.culled > 0 {
                    SkipReason::AllCulled
                } else if c.hidden > 0 {
                    SkipReason::AllHidden
                } else {
                    SkipReason::NoEntities
                };
                stats.skipped.push((model.shading(), reason));
            }
        }
        let models: Vec<RasterModel> = RasterModel::ALL
            .into_iter()
            .filter(|m| counts.get(m).is_some_and(|c| c.drawn > 0))
            .collect();
        let clear = settings
            .background
            .min(Vec3::splat(65504.0))
            .max(Vec3::ZERO);
        let clear = wgpu::Color {
            r: clear.x as f64,
            g: clear.y as f64,
            b: clear.z as f64,
            a: 1.0,
        };
        let samples = if settings.msaa && self.ctx.msaa4 {
            crate::target::MSAA_SAMPLES
        } else {
            1
        };
        stats.msaa = samples > 1;
        if models.is_empty() {
            let mut encoder = device.create_command_encoder(&Default::default());
            drop(begin_pass(
                &mut encoder,
                &device,
                target,
                samples,
                Some(clear),
                None,
            ));
            queue.submit([encoder.finish()]);
        }
        let mut cpu_times = Vec::new();
        for (pass_index, &model) in models.iter().enumerate() {
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("radiant pass"),
            });
            let mut ps = PassStats {
                model: model.shading(),
                draws: 0,
                instances: 0,
                triangles: 0,
                time: Duration::ZERO,
            };
            {
                let ts = self
                    .timestamps
                    .as_ref()
                    .map(|t| wgpu::RenderPassTimestampWrites {
                        query_set: &t.queries,
                        beginning_of_pass_write_index: Some(2 * pass_index as u32),
                        end_of_pass_write_index: Some(2 * pass_index as u32 + 1),
                    });
                let mut pass = begin_pass(
                    &mut encoder,
                    &device,
                    target,
                    samples,
                    (pass_index == 0).then_some(clear),
                    ts,
                );
                pass.set_bind_group(0, &self.frame_group.as_ref().expect("created above").0, &[]);
                for (key, range) in ranges.iter().filter(|(k, _)| k.model == model) {
                    let MeshSlot::Ready(gpu) = &self.meshes[&key.mesh] else {
                        continue;
                    };
                    let pipeline = self.pipelines.get(
                        &device,
                        &self.layouts,
                        PipelineKey {
                            model,
                            lobe: key.lobe,
                            mirrored: key.mirrored,
                            samples,
                        },
                    );
                    pass.set_pipeline(pipeline);
                    let instance_bytes =
                        range.start as u64 * INSTANCE_STRIDE..range.end as u64 * INSTANCE_STRIDE;
                    if model.pulls_vertices() {
                        pass.set_bind_group(1, &gpu.storage_group, &[]);
                        pass.set_vertex_buffer(0, self.instances_buf.buffer.slice(instance_bytes));
                        pass.draw(0..gpu.index_count, 0..range.len() as u32);
                    } else {
                        pass.set_vertex_buffer(0, gpu.vertices.slice(..));
                        pass.set_vertex_buffer(1, self.instances_buf.buffer.slice(instance_bytes));
                        pass.set_index_buffer(gpu.indices.slice(..), wgpu::IndexFormat::Uint32);
                        pass.draw_indexed(0..gpu.index_count, 0, 0..range.len() as u32);
                    }
                    ps.draws += 1;
                    ps.instances += range.len() as u32;
                    ps.triangles += (gpu.index_count / 3) as u64 * range.len() as u64;
                }
            }
            let t0 = Instant::now();
            queue.submit([encoder.finish()]);
            if self.timestamps.is_none() {
                device
                    .poll(wgpu::PollType::wait_indefinitely())
                    .map_err(|e| RenderError::Gpu(format!("waiting for the GPU: {e}")))?;
                cpu_times.push(t0.elapsed());
            }
            stats.passes.push(ps);
        }
        if let Some(t) = &self.timestamps
            && !models.is_empty()
        {
            let n = models.len() as u32 * 2;
            let mut encoder = device.create_command_encoder(&Default::default());
            encoder.resolve_query_set(&t.queries, 0..n, &t.resolve, 0);
            encoder.copy_buffer_to_buffer(&t.resolve, 0, &t.readback, 0, n as u64 * 8);
            queue.submit([encoder.finish()]);
            let bytes = map_read(&self.ctx, &t.readback)?;
            let ticks: &[u64] = bytemuck::cast_slice(&bytes[..n as usize * 8]);
            let period = queue.get_timestamp_period() as f64;
            for (i, p) in stats.passes.iter_mut().enumerate() {
                let dt = ticks[2 * i + 1].saturating_sub(ticks[2 * i]) as f64 * period;
                p.time = Duration::from_nanos(dt as u64);
            }
        } else {
            for (p, t) in stats.passes.iter_mut().zip(cpu_times) {
                p.time = t;
            }
        }
        Ok(stats)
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

/// Bytes in the frame uniform.
const FRAME_BYTES: usize = 112;

fn instance_words(global: &GlobalTransform, material: u32, mirrored: bool) -> [f32; 32] {
    let mut w = [0f32; 32];
    w[0..16].copy_from_slice(&global.matrix().to_cols_array());
    let n: Mat3 = global.normal_matrix();
    w[16..19].copy_from_slice(&n.x_axis.to_array());
    w[20..23].copy_from_slice(&n.y_axis.to_array());
    w[24..27].copy_from_slice(&n.z_axis.to_array());
    w[28] = f32::from_bits(material);
    w[29] = f32::from_bits(mirrored as u32);
    w
}

fn begin_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    device: &wgpu::Device,
    target: &RenderTarget,
    samples: u32,
    clear: Option<wgpu::Color>,
    timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
) -> wgpu::RenderPass<'e> {
    // With MSAA every pass draws into the multisampled attachments and resolves into the HDR
    // target, so the target always holds the frame so far.
    let (color_view, resolve_target, depth_view) = if samples > 1 {
        let (c, d) = target.msaa_views(device);
        (c, Some(&target.color_view), d)
    } else {
        (&target.color_view, None, &target.depth_view)
    };
    let color_load = match clear {
        Some(c) => wgpu::LoadOp::Clear(c),
        None => wgpu::LoadOp::Load,
    };
    let depth_load = match clear {
        Some(_) => wgpu::LoadOp::Clear(1.0),
        None => wgpu::LoadOp::Load,
    };
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("radiant raster"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: color_view,
            depth_slice: None,
            resolve_target,
            ops: wgpu::Operations {
                load: color_load,
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth_view,
            depth_ops: Some(wgpu::Operations {
                load: depth_load,
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}
