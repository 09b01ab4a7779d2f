//! The shadow casters' pipelines: depth only, into one layer of the shadow-map array, with
//! the slope-scaled depth bias of [`ShadowSettings`](crate::shadow::ShadowSettings). Both
//! faces are drawn (the tracers see both sides of every surface too); cut-outs discard where
//! their alpha is below the cutoff, blended surfaces where it is below one half.

use std::collections::HashMap;

use crate::passes::{Layouts, VertexStreams};
use crate::shadow::SHADOW_FORMAT;

/// The pass's WGSL: its entry points `vs` and `fs`.
pub(crate) const SOURCE: &str = include_str!("caster.wgsl");

/// What a caster pipeline is made for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct CasterKey {
    /// Discard below the material's alpha cutoff (a fragment stage), or depth only.
    pub cut_out: bool,
    /// A blended material: discard where its coverage is below one half.
    pub blended: bool,
    /// The slope-scaled depth bias, as its bits (a key must be hashable).
    pub slope_bias_bits: u32,
}

/// Caster pipelines, created the first time a key is drawn, and kept.
#[derive(Default)]
pub(crate) struct CasterPipelines {
    cache: HashMap<CasterKey, wgpu::RenderPipeline>,
    clear: Option<wgpu::RenderPipeline>,
}

impl CasterPipelines {
    /// The pipeline for `key`.
    pub(crate) fn get(
        &mut self,
        device: &wgpu::Device,
        layouts: &Layouts,
        key: CasterKey,
    ) -> &wgpu::RenderPipeline {
        self.cache
            .entry(key)
            .or_insert_with(|| create(device, layouts, key))
    }

    /// The pipeline that clears one tile of the atlas (the viewport's) to the far plane: a
    /// triangle over it at depth 1, written whatever is there. A render pass can only clear
    /// a whole attachment, and the other tiles hold maps reused from earlier frames.
    pub(crate) fn clear_tile(&mut self, device: &wgpu::Device) -> &wgpu::RenderPipeline {
        self.clear.get_or_insert_with(|| create_clear(device))
    }
}

/// The tile-clearing shader: one triangle over the viewport, at the far plane.
const CLEAR_WGSL: &str = "
@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 1.0, 1.0);
}
";

fn create_clear(device: &wgpu::Device) -> wgpu::RenderPipeline {
    let label = "radiant shadow tile clear";
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(CLEAR_WGSL.into()),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: SHADOW_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Always),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: None,
        multiview_mask: None,
        cache: None,
    })
}

/// The caster shader: radiant-shading's WGSL, the frame WGSL (bindings, instance input,
/// `coverage`), the caster's own.
pub(crate) fn shader_source() -> String {
    format!(
        "{}\n{}\n{}",
        radiant_shading::WGSL,
        super::FRAME_WGSL,
        SOURCE
    )
}

fn create(device: &wgpu::Device, layouts: &Layouts, key: CasterKey) -> wgpu::RenderPipeline {
    let label = match (key.cut_out, key.blended) {
        (_, true) => "radiant shadow caster blended",
        (true, false) => "radiant shadow caster cut-out",
        (false, false) => "radiant shadow caster",
    };
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(shader_source().into()),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(&layouts.caster), Some(&layouts.maps)],
        immediate_size: 0,
    });
    let streams = VertexStreams::new();
    let buffers = streams.all();
    let constants = [("BLENDED_CASTER", key.blended as u32 as f64)];
    let compilation_options = wgpu::PipelineCompilationOptions {
        constants: &constants,
        ..Default::default()
    };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: compilation_options.clone(),
            buffers: &buffers,
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            cull_mode: None,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: SHADOW_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: Default::default(),
            bias: wgpu::DepthBiasState {
                constant: 0,
                slope_scale: f32::from_bits(key.slope_bias_bits),
                clamp: 0.0,
            },
        }),
        multisample: Default::default(),
        fragment: key.cut_out.then_some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options,
            targets: &[],
        }),
        multiview_mask: None,
        cache: None,
    })
}
