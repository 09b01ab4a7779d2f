//! Full-screen passes (presenting, compositing): one triangle that covers the target, and a
//! fragment shader that reads a texture at its own pixel.

/// The vertex stage every full-screen pass shares; the pass's WGSL follows it.
const VERTEX_WGSL: &str = include_str!("fullscreen.wgsl");

/// A full-screen pipeline: `fragment_wgsl` (with an `fs` entry point, its bindings in group 0
/// of `layout`) drawing into `target`.
pub(crate) fn pipeline(
    device: &wgpu::Device,
    label: &str,
    fragment_wgsl: &str,
    layout: &wgpu::BindGroupLayout,
    target: wgpu::ColorTargetState,
) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(format!("{VERTEX_WGSL}\n{fragment_wgsl}").into()),
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(layout)],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(target)],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// The layout entry of the texture a full-screen pass reads at its own pixel (`textureLoad`,
/// so unfilterable), at `binding`, in the fragment stage.
pub(crate) fn source_texture_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}
