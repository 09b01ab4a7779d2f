//! The environment image on the GPU: radiant-shading's prefiltered maps (the specular chain
//! and the irradiance, [`radiant_shading::environment`]) as two `Rgba16Float` textures of
//! group 0, uploaded once per image generation, and the sky pass that shows the image
//! behind everything where the scene names no background.
//!
//! Every lit raster model reads the maps where it evaluates the BRDF (`environment_split` in
//! `frame.wgsl`): per pixel in Phong shading, per vertex in Gouraud, per face in flat. The
//! prefiltering is shared with Whitted through [`radiant_shading::prefiltered`], which keeps
//! it by the image's content. Shadow maps are not driven by the environment: they belong to
//! the point, spot and directional lights alone.

use std::time::{Duration, Instant};

use glam::Vec3;
use radiant_scene::environment::Environment;
use radiant_scene::{DrawList, Handle, RenderAssets, Texture};

use crate::maps::{Level, upload_levels};
use crate::passes::{DEPTH_FORMAT, FRAME_WGSL, HDR_FORMAT, Layouts};

/// What the frame's uniform says of the environment (`FrameUniform::environment` and
/// `environment_mean`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct EnvironmentUniform {
    /// Intensity, cosine and sine of the turn, 1 if there is an image.
    pub params: [f32; 4],
    /// The mean radiance times the intensity.
    pub mean: [f32; 4],
}

/// The image of the frame, prefiltered and uploaded.
struct Uploaded {
    map: Handle<Texture>,
    generation: u64,
    /// Its mean radiance (before the intensity).
    mean: Vec3,
}

/// The environment's textures, sampler and sky pipelines.
pub(crate) struct GpuEnvironment {
    pub specular: wgpu::TextureView,
    pub irradiance: wgpu::TextureView,
    pub sampler: wgpu::Sampler,
    /// Changes whenever the views above do, so that group 0 is made again.
    pub generation: u64,
    uploaded: Option<Uploaded>,
    /// The sky pipeline per sample count.
    sky: Vec<(u32, wgpu::RenderPipeline)>,
}

impl GpuEnvironment {
    /// Black 1 × 1 maps, for frames without an image.
    pub(crate) fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Self {
        let (specular, irradiance) = black_maps(device, queue);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("radiant environment"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        Self {
            specular,
            irradiance,
            sampler,
            generation: 0,
            uploaded: None,
            sky: Vec::new(),
        }
    }

    /// Brings the maps up to the list's environment (prefiltering and uploading a new image
    /// or generation; black maps without one, or while its image is not in the store) and
    /// gives the frame's uniform part. `bytes` and `time` add what was uploaded and how long
    /// the prefiltering and upload took.
    pub(crate) fn prepare(
        &mut self,
        (device, queue): (&wgpu::Device, &wgpu::Queue),
        list: &DrawList,
        assets: &impl RenderAssets,
        (bytes, time): (&mut u64, &mut Duration),
    ) -> EnvironmentUniform {
        let found = list.lights.environment.and_then(|e| {
            let generation = assets.textures().generation(e.map)?;
            Some((e, generation, assets.textures().get(e.map)?))
        });
        let Some((env, generation, map)) = found else {
            if self.uploaded.take().is_some() {
                (self.specular, self.irradiance) = black_maps(device, queue);
                self.generation += 1;
            }
            return EnvironmentUniform::default();
        };
        let current = self
            .uploaded
            .as_ref()
            .is_some_and(|u| u.map == env.map && u.generation == generation);
        if !current {
            let start = Instant::now();
            let pre = radiant_shading::prefiltered(map, |_, _| {});
            let (specular, b0) =
                upload(device, queue, "radiant environment specular", &pre.specular);
            let (irradiance, b1) = upload(
                device,
                queue,
                "radiant environment irradiance",
                std::slice::from_ref(&pre.irradiance),
            );
            self.specular = specular;
            self.irradiance = irradiance;
            self.generation += 1;
            self.uploaded = Some(Uploaded {
                map: env.map,
                generation,
                mean: pre.mean,
            });
            *bytes += b0 + b1;
            *time += start.elapsed();
        }
        let mean = self.uploaded.as_ref().map_or(Vec3::ZERO, |u| u.mean) * env.intensity;
        uniform(&env, mean)
    }

    /// The sky pipeline for `samples` per pixel, made on first use.
    pub(crate) fn sky(
        &mut self,
        device: &wgpu::Device,
        layouts: &Layouts,
        samples: u32,
    ) -> &wgpu::RenderPipeline {
        let at = match self.sky.iter().position(|(s, _)| *s == samples) {
            Some(i) => i,
            None => {
                self.sky
                    .push((samples, sky_pipeline(device, layouts, samples)));
                self.sky.len() - 1
            }
        };
        &self.sky[at].1
    }
}

/// The uniform part of environment `env` with mean radiance `mean` (already times its
/// intensity).
fn uniform(env: &Environment, mean: Vec3) -> EnvironmentUniform {
    let (s, c) = env.rotation.sin_cos();
    EnvironmentUniform {
        params: [env.intensity, c, s, 1.0],
        mean: [mean.x, mean.y, mean.z, 0.0],
    }
}

/// 1 × 1 black specular and irradiance maps, for frames without an image.
fn black_maps(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
) -> (wgpu::TextureView, wgpu::TextureView) {
    let black = radiant_scene::environment::image_of(1, 1, |_| Vec3::ZERO);
    let map = |label| upload(device, queue, label, std::slice::from_ref(&black)).0;
    (
        map("radiant environment specular"),
        map("radiant environment irradiance"),
    )
}

/// `levels` (each half the size of the one before) as one `Rgba16Float` texture with that
/// mip chain; its view and the bytes written.
fn upload(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    levels: &[Texture],
) -> (wgpu::TextureView, u64) {
    let levels: Vec<Level> = levels
        .iter()
        .map(|t| {
            let data = t
                .texels
                .iter()
                .flat_map(|c| c.map(|v| half::f16::from_f32(v.clamp(0.0, 65504.0)).to_bits()))
                .flat_map(u16::to_le_bytes)
                .collect();
            (t.width, t.height, data)
        })
        .collect();
    let format = (wgpu::TextureFormat::Rgba16Float, 8);
    upload_levels(device, queue, label, format, &levels)
}

/// The sky pass's shader: radiant-shading's WGSL, the frame's, then `sky.wgsl`.
pub(crate) fn sky_source() -> String {
    format!(
        "{}\n{}\n{}",
        radiant_shading::WGSL,
        FRAME_WGSL,
        include_str!("sky.wgsl")
    )
}

/// A full-screen triangle behind everything: it neither tests nor writes depth, and the
/// passes after it draw over it.
fn sky_pipeline(device: &wgpu::Device, layouts: &Layouts, samples: u32) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("radiant sky"),
        source: wgpu::ShaderSource::Wgsl(sky_source().into()),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("radiant sky"),
        bind_group_layouts: &[Some(&layouts.frame)],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("radiant sky"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(false),
            depth_compare: Some(wgpu::CompareFunction::Always),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: samples,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: HDR_FORMAT,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}
