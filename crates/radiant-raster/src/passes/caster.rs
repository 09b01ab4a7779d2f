//! The shadow casters' pipelines: depth only, into one layer of the shadow-map array, with
//! the slope-scaled depth bias of [`ShadowSettings`](crate::shadow::ShadowSettings). Both
//! faces are drawn (the tracers see both sides of every surface too); cut-outs discard where
//! their alpha is below the cutoff, blended surfaces where it is below one half.

use std::collections::HashMap;

use crate::layout::{
    GpuSurface, GpuVertex, INSTANCE_STRIDE, InstanceData, SURFACE_STRIDE, VERTEX_STRIDE,
};
use crate::passes::Layouts;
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
    let vertex_attributes = GpuVertex::attributes();
    let instance_attributes = InstanceData::attributes();
    let surface_attributes = GpuSurface::attributes();
    let buffers = [
        Some(wgpu::VertexBufferLayout {
            array_stride: VERTEX_STRIDE,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &vertex_attributes,
        }),
        Some(wgpu::VertexBufferLayout {
            array_stride: INSTANCE_STRIDE,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &instance_attributes,
        }),
        Some(wgpu::VertexBufferLayout {
            array_stride: SURFACE_STRIDE,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &surface_attributes,
        }),
    ];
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
