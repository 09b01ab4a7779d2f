//! Compositing CPU-made pixels into a target on the GPU, without reading the target back.
//!
//! The caller (the ray tracer, through the facade) hands over a rectangle of pixels, each
//! either a radiance or `None` where the target's own pixel stays. They are written into an
//! overlay texture with coverage in alpha (1 or 0), only over that rectangle, and one
//! full-screen pass, scissored to it, blends the overlay over the target: `src·α + dst·(1−α)`.
//! With coverage 0 or 1 that is an exact replacement, so the result is the one a read-back,
//! CPU composite and upload gave, without the two whole-target copies.

use glam::Vec3;
use radiant_scene::Region;

use crate::context::GpuContext;
use crate::error::RenderError;
use crate::passes::HDR_FORMAT;
use crate::target::RenderTarget;

const SOURCE: &str = include_str!("overlay.wgsl");

/// What one composite wrote.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OverlayStats {
    /// Pixels that replaced the target's.
    pub covered: u64,
    /// Bytes written to the GPU (the rectangle of the overlay, 8 bytes a pixel).
    pub bytes: u64,
}

pub(crate) struct Overlay {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::RenderPipeline,
    /// The overlay texture and its bind group, sized to the last target.
    texture: Option<(wgpu::Texture, wgpu::BindGroup)>,
    /// The f16 texels of the last rectangle, kept so that a frame does not allocate them.
    staging: Vec<u8>,
}

impl Overlay {
    pub(crate) fn new(device: &wgpu::Device) -> Self {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("radiant overlay"),
            entries: &[crate::fullscreen::source_texture_entry(0)],
        });
        let pipeline = crate::fullscreen::pipeline(
            device,
            "radiant overlay",
            SOURCE,
            &layout,
            wgpu::ColorTargetState {
                format: HDR_FORMAT,
                // Colour: over, by coverage. Alpha: the target keeps its own.
                blend: Some(wgpu::BlendState {
                    color: wgpu::BlendComponent {
                        src_factor: wgpu::BlendFactor::SrcAlpha,
                        dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
                        operation: wgpu::BlendOperation::Add,
                    },
                    alpha: wgpu::BlendComponent {
                        src_factor: wgpu::BlendFactor::Zero,
                        dst_factor: wgpu::BlendFactor::One,
                        operation: wgpu::BlendOperation::Add,
                    },
                }),
                write_mask: wgpu::ColorWrites::ALL,
            },
        );
        Self {
            layout,
            pipeline,
            texture: None,
            staging: Vec::new(),
        }
    }

    /// Blends `pixels` (row by row over `rect`; `None` leaves the target's pixel) over
    /// `target`.
    pub(crate) fn composite(
        &mut self,
        ctx: &GpuContext,
        target: &RenderTarget,
        rect: Region,
        pixels: &[Option<Vec3>],
    ) -> Result<OverlayStats, RenderError> {
        let (w, h) = (target.width(), target.height());
        if !rect.fits(w, h) {
            return Err(RenderError::OverlayRect {
                rect,
                width: w,
                height: h,
            });
        }
        if pixels.len() as u64 != rect.area() {
            return Err(RenderError::OverlayPixels {
                expected: rect.area(),
                got: pixels.len(),
            });
        }
        if rect.area() == 0 {
            return Ok(OverlayStats::default());
        }
        let device = &ctx.device;
        if self
            .texture
            .as_ref()
            .is_some_and(|(t, _)| t.width() != w || t.height() != h)
        {
            self.texture = None;
        }
        let layout = &self.layout;
        let (texture, group) = self
            .texture
            .get_or_insert_with(|| overlay_texture(device, layout, w, h));

        let bytes = &mut self.staging;
        bytes.clear();
        let mut covered = 0;
        for p in pixels {
            let rgba = match p {
                Some(c) => {
                    covered += 1;
                    [c.x, c.y, c.z, 1.0]
                }
                None => [0.0; 4],
            };
            for v in rgba {
                // The target's own clamp: finite f16, never negative or NaN.
                let v = if v.is_nan() {
                    0.0
                } else {
                    v.clamp(0.0, 65504.0)
                };
                bytes.extend_from_slice(&half::f16::from_f32(v).to_bits().to_le_bytes());
            }
        }
        ctx.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d {
                    x: rect.x0,
                    y: rect.y0,
                    z: 0,
                },
                aspect: wgpu::TextureAspect::All,
            },
            bytes,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(rect.width() * 8),
                rows_per_image: Some(rect.height()),
            },
            wgpu::Extent3d {
                width: rect.width(),
                height: rect.height(),
                depth_or_array_layers: 1,
            },
        );
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("radiant overlay"),
        });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("radiant overlay"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target.color_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_scissor_rect(rect.x0, rect.y0, rect.width(), rect.height());
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &*group, &[]);
            pass.draw(0..3, 0..1);
        }
        ctx.queue.submit([encoder.finish()]);
        Ok(OverlayStats {
            covered,
            bytes: bytes.len() as u64,
        })
    }
}

/// A `width × height` overlay texture and its bind group.
fn overlay_texture(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    width: u32,
    height: u32,
) -> (wgpu::Texture, wgpu::BindGroup) {
    let usage = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST;
    let size = (width, height);
    let texture = crate::target::texture_2d(device, "radiant overlay", size, HDR_FORMAT, usage, 1);
    let view = texture.create_view(&Default::default());
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("radiant overlay"),
        layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::TextureView(&view),
        }],
    });
    (texture, group)
}
