//! Stage 4, *encode*: one view's queued draws as render passes, one per model present, in a
//! fixed order and sharing depth, then the blended draws back to front (a pass per run of one
//! model). The renderer records every pass of a frame into one
//! encoder and submits it once; nothing here waits for the GPU.

use glam::Vec3;

use crate::context::GpuContext;
use crate::hair::HairPass;
use crate::layout::INSTANCE_STRIDE;
use crate::maps::MapsCache;
use crate::passes::RasterModel;
use crate::passes::caster::{CasterKey, CasterPipelines};
use crate::passes::{Layouts, PipelineKey, Pipelines};
use crate::prepare::{FrameBuffers, MeshCache};
use crate::queue::{Draw, ViewQueue};
use crate::shadow::{CasterDraw, ShadowMaps};
use crate::stats::PassStats;
use crate::target::RenderTarget;
use crate::timer::GpuTimer;

/// What the encode stage draws with: the renderer's GPU state, borrowed for one frame.
pub(crate) struct Encoder<'a> {
    /// The sky pipeline, when the view shows the environment image behind everything.
    pub sky: Option<&'a wgpu::RenderPipeline>,
    pub ctx: &'a GpuContext,
    pub layouts: &'a Layouts,
    pub pipelines: &'a mut Pipelines,
    pub meshes: &'a MeshCache,
    pub buffers: &'a FrameBuffers,
    pub maps: &'a MapsCache,
    pub timer: &'a GpuTimer,
    pub casters: &'a mut CasterPipelines,
    pub shadows: &'a ShadowMaps,
    pub hair: &'a mut HairPass,
}

/// One shadow-map layer to render: its view's index in the frame, its tile in the atlas
/// (`x`, `y`, size in texels), its casters.
pub(crate) struct ShadowPass<'q> {
    pub view: usize,
    pub tile: (u32, u32, u32),
    pub draws: &'q [CasterDraw],
}

/// How a view's target is cleared and sampled, and whether its frame has shadow maps.
pub(crate) struct TargetSetup {
    pub samples: u32,
    pub background: Vec3,
    pub shadowed: bool,
    /// The background is the environment image (the sky pass), drawn over the clear.
    pub sky: bool,
}

impl Encoder<'_> {
    /// Records the passes of view `view` (its index in the frame) into `encoder`, drawing into
    /// `target`. The first pass clears it to the background; a view with nothing to draw gets
    /// one clearing pass. `timed_so_far` passes of this frame already hold timestamps.
    pub(crate) fn encode_view(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        view: usize,
        queue: &ViewQueue,
        target: &RenderTarget,
        setup: &TargetSetup,
        timed_so_far: usize,
    ) -> Vec<PassStats> {
        let clear = clear_color(setup.background);
        let passes = queue.passes();
        // The hair pass goes after the opaque passes, before the blended ones.
        let hair_at = passes
            .iter()
            .position(|p| p.blended)
            .unwrap_or(passes.len());
        let (group, offset) = self.buffers.group(view);
        let mut cleared = false;
        if let Some(sky) = self.sky {
            let mut pass = begin_pass(
                encoder,
                &self.ctx.device,
                target,
                setup.samples,
                Some(clear),
                None,
            );
            pass.set_bind_group(0, group, &[offset]);
            pass.set_pipeline(sky);
            pass.draw(0..3, 0..1);
            cleared = true;
        }
        if passes.is_empty() && !self.hair.has_draws() {
            if cleared {
                return Vec::new();
            }
            drop(begin_pass(
                encoder,
                &self.ctx.device,
                target,
                setup.samples,
                Some(clear),
                None,
            ));
            return Vec::new();
        }
        let mut stats = Vec::with_capacity(passes.len());
        for (i, plan) in passes.iter().enumerate() {
            if i == hair_at {
                self.encode_hair(encoder, target, setup, (group, offset), &mut cleared);
            }
            let mut ps = PassStats {
                model: plan.model.shading(),
                blended: plan.blended,
                draws: 0,
                instances: 0,
                triangles: 0,
                per_pixel_draws: 0,
            };
            let writes = self.timer.pass_writes(timed_so_far + i);
            let mut pass = begin_pass(
                encoder,
                &self.ctx.device,
                target,
                setup.samples,
                (!cleared).then_some(clear),
                writes,
            );
            cleared = true;
            pass.set_bind_group(0, group, &[offset]);
            for draw in &plan.draws {
                self.draw(&mut pass, draw, plan.model, setup.samples, &mut ps);
            }
            drop(pass);
            stats.push(ps);
        }
        if hair_at == passes.len() {
            self.encode_hair(encoder, target, setup, (group, offset), &mut cleared);
        }
        stats
    }

    /// The hair pass, if the frame has hair: clearing the target if nothing has yet.
    fn encode_hair(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        target: &RenderTarget,
        setup: &TargetSetup,
        (group, offset): (&wgpu::BindGroup, u32),
        cleared: &mut bool,
    ) {
        if !self.hair.has_draws() {
            return;
        }
        let clear = clear_color(setup.background);
        let mut pass = begin_pass(
            encoder,
            &self.ctx.device,
            target,
            setup.samples,
            (!*cleared).then_some(clear),
            None,
        );
        *cleared = true;
        pass.set_bind_group(0, group, &[offset]);
        self.hair.draw(
            &self.ctx.device,
            self.layouts,
            &mut pass,
            setup.samples,
            setup.shadowed,
        );
    }
}

impl Encoder<'_> {
    /// Records one depth-only pass over the shadow atlas: each layer of `passes` in its own
    /// tile (viewport and scissor), the tile cleared to the far plane and its casters drawn
    /// with the slope-scaled depth `bias`. The other tiles keep what they hold (maps reused
    /// from earlier frames). Nothing is recorded without layers. Returns the caster draws.
    pub(crate) fn encode_shadows(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        passes: &[ShadowPass<'_>],
        bias: f32,
    ) -> u32 {
        if passes.is_empty() {
            return 0;
        }
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("radiant shadow maps"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.shadows.view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let mut draws = 0;
        for p in passes {
            let (x, y, size) = p.tile;
            pass.set_viewport(x as f32, y as f32, size as f32, size as f32, 0.0, 1.0);
            pass.set_scissor_rect(x, y, size, size);
            pass.set_pipeline(self.casters.clear_tile(&self.ctx.device));
            pass.draw(0..3, 0..1);
            let (group, offset) = self.buffers.caster_group(p.view);
            pass.set_bind_group(0, group, &[offset]);
            for d in p.draws {
                let Some(gpu) = self.meshes.ready(d.mesh) else {
                    continue;
                };
                let key = CasterKey {
                    cut_out: d.cut_out,
                    blended: d.blended,
                    slope_bias_bits: bias.to_bits(),
                };
                pass.set_pipeline(self.casters.get(&self.ctx.device, self.layouts, key));
                pass.set_bind_group(1, self.maps.group(d.maps), &[]);
                let range = &d.instances;
                let bytes =
                    range.start as u64 * INSTANCE_STRIDE..range.end as u64 * INSTANCE_STRIDE;
                pass.set_vertex_buffer(0, gpu.vertices.slice(..gpu.vertex_bytes));
                pass.set_vertex_buffer(1, self.buffers.instances.buffer.slice(bytes));
                pass.set_vertex_buffer(2, gpu.vertices.slice(gpu.surface_offset..));
                pass.set_index_buffer(gpu.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..gpu.index_count, 0, 0..range.len() as u32);
                draws += 1;
            }
            draws += self
                .hair
                .draw_casters(&self.ctx.device, self.layouts, &mut pass, bias);
        }
        draws
    }

    /// Records one draw of `model` into `pass`, counting it in `ps`.
    fn draw(
        &mut self,
        pass: &mut wgpu::RenderPass<'_>,
        draw: &Draw,
        model: RasterModel,
        samples: u32,
        ps: &mut PassStats,
    ) {
        let Some(gpu) = self.meshes.ready(draw.mesh) else {
            return;
        };
        let pipeline = self.pipelines.get(
            &self.ctx.device,
            self.layouts,
            PipelineKey {
                model,
                brdf: draw.key.brdf,
                mirrored: draw.key.mirrored,
                samples,
                flat_per_pixel: draw.key.flat_per_pixel,
                topology: draw.key.topology,
                double_sided: draw.key.double_sided,
                coverage: draw.key.coverage,
                shadowed: draw.key.shadowed,
            },
        );
        pass.set_pipeline(pipeline);
        let range = &draw.instances;
        let bytes = range.start as u64 * INSTANCE_STRIDE..range.end as u64 * INSTANCE_STRIDE;
        let instances = self.buffers.instances.buffer.slice(bytes);
        pass.set_bind_group(1, self.maps.group(draw.maps), &[]);
        if model.pulls_vertices() {
            // Prepare made the flat draw of every mesh an entity draws flat.
            let Some(flat) = &gpu.flat_indices else {
                return;
            };
            pass.set_bind_group(2, &gpu.storage_group, &[]);
            pass.set_vertex_buffer(0, instances);
            pass.set_index_buffer(flat.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..gpu.index_count, 0, 0..range.len() as u32);
        } else {
            pass.set_vertex_buffer(0, gpu.vertices.slice(..gpu.vertex_bytes));
            pass.set_vertex_buffer(1, instances);
            pass.set_vertex_buffer(2, gpu.vertices.slice(gpu.surface_offset..));
            pass.set_index_buffer(gpu.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..gpu.index_count, 0, 0..range.len() as u32);
        }
        ps.draws += 1;
        ps.per_pixel_draws += draw.key.flat_per_pixel as u32;
        ps.instances += range.len() as u32;
        if gpu.topology == radiant_scene::Topology::Triangles {
            ps.triangles += (gpu.index_count / 3) as u64 * range.len() as u64;
        }
    }
}

/// The background as a clear colour, clamped to what `Rgba16Float` holds.
fn clear_color(background: Vec3) -> wgpu::Color {
    let c = background.min(Vec3::splat(65504.0)).max(Vec3::ZERO);
    wgpu::Color {
        r: c.x as f64,
        g: c.y as f64,
        b: c.z as f64,
        a: 1.0,
    }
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
