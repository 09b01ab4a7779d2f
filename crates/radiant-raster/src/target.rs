//! Render targets: the HDR colour and depth textures a frame is drawn into, and read-back.

use image::Rgba32FImage;

use crate::context::GpuContext;
use crate::error::RenderError;
use crate::passes::{DEPTH_FORMAT, HDR_FORMAT};

/// The sample count of multisampled rendering.
pub const MSAA_SAMPLES: u32 = 4;

/// An HDR colour texture (`Rgba16Float`, linear radiance) with its depth buffer.
///
/// Every frame is drawn into one. Read it back with [`read`](Self::read), or put it on a
/// window's surface with [`Renderer::present`](crate::Renderer::present).
pub struct RenderTarget {
    pub(crate) color: wgpu::Texture,
    pub(crate) color_view: wgpu::TextureView,
    pub(crate) depth_view: wgpu::TextureView,
    /// 4× multisampled colour and depth, made the first time a frame asks for MSAA; passes
    /// draw into them and resolve into `color`.
    msaa: std::sync::OnceLock<(wgpu::TextureView, wgpu::TextureView)>,
    width: u32,
    height: u32,
}

impl RenderTarget {
    /// A `width × height` target. Sizes are checked against the device's limits.
    pub fn new(ctx: &GpuContext, width: u32, height: u32) -> Result<Self, RenderError> {
        let max = ctx.device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::TargetSize { width, height, max });
        }
        let texture = |label, format, usage| {
            texture_2d(&ctx.device, label, (width, height), format, usage, 1)
        };
        let color = texture(
            "radiant hdr",
            HDR_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::COPY_DST
                | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let depth = texture(
            "radiant depth",
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        Ok(Self {
            color_view: color.create_view(&Default::default()),
            depth_view: depth.create_view(&Default::default()),
            color,
            msaa: std::sync::OnceLock::new(),
            width,
            height,
        })
    }

    /// The multisampled colour and depth views, created on first use.
    pub(crate) fn msaa_views(
        &self,
        device: &wgpu::Device,
    ) -> &(wgpu::TextureView, wgpu::TextureView) {
        self.msaa.get_or_init(|| {
            let size = (self.width, self.height);
            let make = |format| {
                let usage = wgpu::TextureUsages::RENDER_ATTACHMENT;
                texture_2d(device, "radiant msaa", size, format, usage, MSAA_SAMPLES)
                    .create_view(&Default::default())
            };
            (make(HDR_FORMAT), make(DEPTH_FORMAT))
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The HDR colour texture, for hosts that sample it themselves.
    pub fn color_texture(&self) -> &wgpu::Texture {
        &self.color
    }

    /// Copies the colour back to the CPU as linear f32 RGBA. Blocks until the GPU is done.
    pub fn read(&self, ctx: &GpuContext) -> Result<Rgba32FImage, RenderError> {
        let bytes_per_pixel = 8u32;
        let unpadded = self.width * bytes_per_pixel;
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded = unpadded.div_ceil(align) * align;
        let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("radiant readback"),
            size: padded as u64 * self.height as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.color,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
        ctx.queue.submit([encoder.finish()]);
        let bytes = map_read(ctx, &buffer)?;
        let mut image = Rgba32FImage::new(self.width, self.height);
        for (y, row) in bytes.chunks_exact(padded as usize).enumerate() {
            for x in 0..self.width as usize {
                let px = &row[x * 8..x * 8 + 8];
                let h = |i: usize| {
                    half::f16::from_bits(u16::from_le_bytes([px[2 * i], px[2 * i + 1]])).to_f32()
                };
                image.put_pixel(x as u32, y as u32, image::Rgba([h(0), h(1), h(2), h(3)]));
            }
        }
        Ok(image)
    }
}

impl RenderTarget {
    /// Replaces the colour with `image` (linear radiance, which must be the target's size),
    /// converted to f16 and clamped to its finite range. Hosts use it to put CPU-composited
    /// pixels back before presenting.
    pub fn write(&self, ctx: &GpuContext, image: &Rgba32FImage) -> Result<(), RenderError> {
        if image.dimensions() != (self.width, self.height) {
            return Err(RenderError::TargetSize {
                width: image.width(),
                height: image.height(),
                max: ctx.device.limits().max_texture_dimension_2d,
            });
        }
        let mut bytes = Vec::with_capacity(image.as_raw().len() * 2);
        for &v in image.as_raw() {
            let v = if v.is_nan() {
                0.0
            } else {
                v.clamp(-65504.0, 65504.0)
            };
            bytes.extend_from_slice(&half::f16::from_f32(v).to_bits().to_le_bytes());
        }
        ctx.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &self.color,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            &bytes,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(self.width * 8),
                rows_per_image: Some(self.height),
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
        Ok(())
    }
}

/// Maps `buffer` for reading, waits for it and returns its contents.
pub(crate) fn map_read(ctx: &GpuContext, buffer: &wgpu::Buffer) -> Result<Vec<u8>, RenderError> {
    let slice = buffer.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| RenderError::Gpu(format!("waiting for the GPU: {e}")))?;
    rx.recv()
        .map_err(|_| RenderError::Gpu("the read-back callback never ran".into()))?
        .map_err(|e| RenderError::Gpu(format!("mapping the read-back buffer: {e}")))?;
    let data = slice
        .get_mapped_range()
        .map_err(|e| RenderError::Gpu(format!("reading the mapped buffer: {e}")))?
        .to_vec();
    buffer.unmap();
    Ok(data)
}

/// A 2D texture of one mip level: what every target, atlas and overlay of the raster passes is.
pub(crate) fn texture_2d(
    device: &wgpu::Device,
    label: &str,
    (width, height): (u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
    sample_count: u32,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}
