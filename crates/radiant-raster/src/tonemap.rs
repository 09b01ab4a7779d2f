//! Presenting an HDR target on a surface: exposure, tone curve and sRGB encoding on the GPU.

use std::collections::HashMap;

use crate::context::GpuContext;
use crate::output::{Exposure, ToneMap};
use crate::target::RenderTarget;

const SOURCE: &str = include_str!("tonemap.wgsl");

pub(crate) struct Presenter {
    layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    pipelines: HashMap<wgpu::TextureFormat, wgpu::RenderPipeline>,
}

impl Presenter {
    pub fn new(device: &wgpu::Device) -> Self {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("radiant present"),
            entries: &[
                crate::fullscreen::source_texture_entry(0),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("radiant present params"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            layout,
            params,
            pipelines: HashMap::new(),
        }
    }

    pub fn present(
        &mut self,
        ctx: &GpuContext,
        target: &RenderTarget,
        view: &wgpu::TextureView,
        format: wgpu::TextureFormat,
        exposure: Exposure,
    ) {
        let device = &ctx.device;
        let layout = &self.layout;
        let pipeline = self.pipelines.entry(format).or_insert_with(|| {
            crate::fullscreen::pipeline(device, "radiant present", SOURCE, layout, format.into())
        });
        let curve = match exposure.tone_map {
            ToneMap::Clamp => 0u32,
            ToneMap::Reinhard => 1,
            ToneMap::AcesFilmic => 2,
        };
        let words = [
            exposure.ev.exp2().to_bits(),
            curve,
            (!format.is_srgb()) as u32,
            0,
        ];
        ctx.queue
            .write_buffer(&self.params, 0, bytemuck::cast_slice(&words));
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("radiant present"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&target.color_view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: self.params.as_entire_binding(),
                },
            ],
        });
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("radiant present"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.draw(0..3, 0..1);
        }
        ctx.queue.submit([encoder.finish()]);
    }
}
