//! The raster passes, one module per shading model, each with its WGSL beside it, and the
//! pipelines built from them.
//!
//! Every pass's shader is radiant-shading's [`WGSL`](radiant_shading::WGSL), then
//! `frame.wgsl` (the bindings and the light loop they share), then the pass's own file.

pub(crate) mod caster;
mod flat;
mod gouraud;
mod phong;
mod unlit;

use std::collections::HashMap;

use radiant_scene::{Brdf, Lobe, Material, Shading, Topology};

/// The WGSL shared by every pass: bindings, instance input, the light loop.
pub(crate) const FRAME_WGSL: &str = include_str!("frame.wgsl");

use crate::layout::{
    FrameUniform, GpuSurface, GpuVertex, INSTANCE_STRIDE, InstanceData, SURFACE_STRIDE,
    VERTEX_STRIDE,
};

/// The colour format every pass renders into: linear HDR radiance.
pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// The depth format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The evaluation frequencies the rasteriser draws; each material's lobe is evaluated within
/// them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum RasterModel {
    Unlit,
    Flat,
    Gouraud,
    Phong,
    /// A baked radiosity mesh's vertex radiance, interpolated: the unlit pass's `STROKES`
    /// variant (`kd · colour · texture + emission`), whose vertex colour is the baked light.
    Radiosity,
}

impl RasterModel {
    pub(crate) const ALL: [RasterModel; 5] = [
        RasterModel::Unlit,
        RasterModel::Flat,
        RasterModel::Gouraud,
        RasterModel::Phong,
        RasterModel::Radiosity,
    ];

    /// The model for a shading choice; `None` for [`Shading::RayTraced`]. A radiosity entity
    /// is drawn [`RasterModel::Radiosity`] only with a baked mesh, which the extract stage
    /// checks.
    pub(crate) fn from_shading(s: Shading) -> Option<Self> {
        match s {
            Shading::Unlit => Some(RasterModel::Unlit),
            Shading::Flat => Some(RasterModel::Flat),
            Shading::Gouraud => Some(RasterModel::Gouraud),
            Shading::Phong => Some(RasterModel::Phong),
            Shading::Radiosity => Some(RasterModel::Radiosity),
            Shading::RayTraced => None,
        }
    }

    pub(crate) fn shading(self) -> Shading {
        match self {
            RasterModel::Unlit => Shading::Unlit,
            RasterModel::Flat => Shading::Flat,
            RasterModel::Gouraud => Shading::Gouraud,
            RasterModel::Phong => Shading::Phong,
            RasterModel::Radiosity => Shading::Radiosity,
        }
    }

    fn source(self) -> &'static str {
        match self {
            RasterModel::Unlit | RasterModel::Radiosity => unlit::SOURCE,
            RasterModel::Flat => flat::SOURCE,
            RasterModel::Gouraud => gouraud::SOURCE,
            RasterModel::Phong => phong::SOURCE,
        }
    }

    /// The BRDF a pipeline of this model is made for, given the material's: unlit shading
    /// and radiosity evaluate none, so one pipeline serves every material.
    pub(crate) fn pipeline_brdf(self, brdf: PipelineBrdf) -> PipelineBrdf {
        if matches!(self, RasterModel::Unlit | RasterModel::Radiosity) {
            PipelineBrdf::Empirical(Lobe::Phong)
        } else {
            brdf
        }
    }

    /// Flat shading pulls its vertices and face records from storage buffers instead of a
    /// vertex buffer.
    pub(crate) fn pulls_vertices(self) -> bool {
        self == RasterModel::Flat
    }
}

/// The bind group layouts shared by all pipelines.
pub(crate) struct Layouts {
    /// Group 0: the view's uniform (at a dynamic offset), lights, materials, the shading
    /// tables (the ambient table and measured BRDFs), the shadow maps and the environment's
    /// prefiltered maps.
    pub frame: wgpu::BindGroupLayout,
    /// Group 0 of the shadow casters: the view's uniform (at a dynamic offset), materials.
    pub caster: wgpu::BindGroupLayout,
    /// Group 1: a draw's base-colour texture, sampler and UV transform ([`crate::maps`]).
    pub maps: wgpu::BindGroupLayout,
    /// Group 2 of the flat pass: the mesh's vertices, indices, surfaces and face records as
    /// storage.
    pub mesh_storage: wgpu::BindGroupLayout,
}

impl Layouts {
    pub(crate) fn new(device: &wgpu::Device) -> Self {
        let vf = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let storage = |binding, visibility| wgpu::BindGroupLayoutEntry {
            binding,
            visibility,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: true },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let env_texture = |binding, visibility| wgpu::BindGroupLayoutEntry {
            binding,
            visibility,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let frame = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("radiant frame"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: vf,
                    // One `FrameUniform` per view, each at its own offset.
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: wgpu::BufferSize::new(
                            std::mem::size_of::<FrameUniform>() as u64,
                        ),
                    },
                    count: None,
                },
                storage(1, vf),
                storage(2, vf),
                storage(3, vf),
                // The shadow maps (`shadow.rs`): their uniform, the depth atlas, the
                // comparison sampler. Looked up per fragment (the vertex stages' light loops name them
                // but leave the shadowed lights out).
                wgpu::BindGroupLayoutEntry {
                    binding: 4,
                    visibility: vf,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<
                            crate::shadow::ShadowUniform,
                        >() as u64),
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 5,
                    visibility: vf,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 6,
                    visibility: vf,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
                // The environment image prefiltered (`environment.rs`): the specular chain,
                // the irradiance, their sampler. Read where the BRDF is evaluated, so per
                // vertex in Gouraud and flat shading too.
                env_texture(7, vf),
                env_texture(8, vf),
                wgpu::BindGroupLayoutEntry {
                    binding: 9,
                    visibility: vf,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        // Group 0 of the shadow casters: a layer's view and the materials (for cut-outs),
        // without the maps they render into.
        let caster = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("radiant shadow casters"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: vf,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: wgpu::BufferSize::new(
                            std::mem::size_of::<FrameUniform>() as u64,
                        ),
                    },
                    count: None,
                },
                storage(2, vf),
            ],
        });
        let mesh_storage = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("radiant mesh storage"),
            entries: &[
                storage(0, wgpu::ShaderStages::VERTEX),
                storage(1, wgpu::ShaderStages::VERTEX),
                storage(2, wgpu::ShaderStages::VERTEX),
                storage(3, wgpu::ShaderStages::VERTEX),
            ],
        });
        // The base-colour map is read per pixel; the metallic-roughness map where the pass
        // evaluates the BRDF, so per vertex in Gouraud and flat shading too.
        let texture = |binding, visibility| wgpu::BindGroupLayoutEntry {
            binding,
            visibility,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let sampler = |binding, visibility| wgpu::BindGroupLayoutEntry {
            binding,
            visibility,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        };
        let fragment = wgpu::ShaderStages::FRAGMENT;
        let maps = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("radiant maps"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: vf,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(
                            (crate::maps::UNIFORM_WORDS * 4) as u64,
                        ),
                    },
                    count: None,
                },
                texture(1, fragment),
                sampler(2, fragment),
                texture(3, vf),
                sampler(4, vf),
                texture(5, fragment),
                sampler(6, fragment),
                texture(7, fragment),
                sampler(8, fragment),
                // Occlusion scales the ambient term, evaluated per vertex in Gouraud shading.
                texture(9, vf),
                sampler(10, vf),
            ],
        });
        Self {
            frame,
            caster,
            maps,
            mesh_storage,
        }
    }
}

/// The BRDF a pipeline evaluates: an empirical lobe, the glTF metallic-roughness BRDF, or a
/// measured table. The
/// WGSL sees it as the `BRDF` and `LOBE` override constants, so a pipeline's branch on the
/// family is resolved when it is compiled (llvmpipe runs both sides of a per-material branch),
/// and draws are grouped by it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum PipelineBrdf {
    /// The empirical family, with its lobe.
    Empirical(Lobe),
    /// The glTF metallic-roughness BRDF (it has no lobe to choose).
    MetallicRoughness,
    /// A measured BRDF, read from the shading tables buffer.
    Measured,
}

impl PipelineBrdf {
    /// Every BRDF a pipeline can be made for.
    pub(crate) const ALL: [PipelineBrdf; 4] = [
        PipelineBrdf::Empirical(Lobe::Phong),
        PipelineBrdf::Empirical(Lobe::BlinnPhong),
        PipelineBrdf::MetallicRoughness,
        PipelineBrdf::Measured,
    ];

    /// What a material is evaluated with, `force_lobe` replacing an empirical material's lobe.
    pub(crate) fn of(material: &Material, force_lobe: Option<Lobe>) -> Self {
        match material.brdf {
            Brdf::Empirical(p) => PipelineBrdf::Empirical(force_lobe.unwrap_or(p.lobe)),
            Brdf::Gltf(_) => PipelineBrdf::MetallicRoughness,
            Brdf::Measured(_) => PipelineBrdf::Measured,
        }
    }

    /// The `BRDF` and `LOBE` override constants.
    fn constants(self) -> (u32, u32) {
        match self {
            PipelineBrdf::Empirical(lobe) => (
                radiant_shading::brdf_id(&Brdf::default()),
                radiant_shading::lobe_id(lobe),
            ),
            PipelineBrdf::MetallicRoughness => (
                radiant_shading::brdf_id(&Brdf::Gltf(Default::default())),
                radiant_shading::lobe_id(Lobe::Phong),
            ),
            PipelineBrdf::Measured => (
                radiant_shading::MEASURED_BRDF_ID,
                radiant_shading::lobe_id(Lobe::Phong),
            ),
        }
    }
}

/// What a pipeline is made for: the pipeline key of a draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) struct PipelineKey {
    /// The evaluation frequency.
    pub model: RasterModel,
    /// The BRDF of the materials it draws (see [`RasterModel::pipeline_brdf`]).
    pub brdf: PipelineBrdf,
    /// Clockwise front faces, for instances whose transform has a negative determinant.
    pub mirrored: bool,
    /// The MSAA sample count (1 or 4).
    pub samples: u32,
    /// Flat only: compute the face colour in the fragment stage (see `flat.wgsl`).
    pub flat_per_pixel: bool,
    /// Triangles, or the lines and points the unlit pass draws in their base colour.
    pub topology: Topology,
    /// No culling, and the WGSL's `DOUBLE_SIDED`: back faces are lit with the normal reversed.
    pub double_sided: bool,
    /// How the materials' alpha is used: the WGSL's `ALPHA_MASK` and `ALPHA_BLEND`, and for a
    /// blended pipeline the blend state and no depth writes.
    pub coverage: Coverage,
    /// The WGSL's `SHADOWED`: the frame has shadow maps to look up. Without, the shadow code
    /// is compiled out (llvmpipe runs a branch's body even when no lane takes it: the lookups
    /// cost 70 % of the Phong pass in frames without a map).
    pub shadowed: bool,
}

/// How a draw's materials' alpha is used ([`AlphaMode`](radiant_scene::AlphaMode)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub(crate) enum Coverage {
    /// Not at all: the surface is opaque.
    #[default]
    Opaque,
    /// Fragments whose alpha is below the material's cutoff are discarded.
    CutOut,
    /// Alpha is the fragment's coverage, blended over what is behind; the draw comes after
    /// every opaque one, back to front, and writes no depth.
    Blended,
}

impl Coverage {
    /// How a material of `mode` is drawn.
    pub(crate) fn of(mode: radiant_scene::AlphaMode) -> Self {
        match mode {
            radiant_scene::AlphaMode::Opaque => Coverage::Opaque,
            radiant_scene::AlphaMode::Mask { .. } => Coverage::CutOut,
            radiant_scene::AlphaMode::Blend => Coverage::Blended,
        }
    }
}

/// Pipelines, created the first time a key is drawn, and kept.
#[derive(Default)]
pub(crate) struct Pipelines {
    cache: HashMap<PipelineKey, wgpu::RenderPipeline>,
}

impl Pipelines {
    /// How many pipelines exist.
    pub(crate) fn len(&self) -> usize {
        self.cache.len()
    }

    /// The pipeline for `key`.
    pub(crate) fn get(
        &mut self,
        device: &wgpu::Device,
        layouts: &Layouts,
        key: PipelineKey,
    ) -> &wgpu::RenderPipeline {
        self.cache
            .entry(key)
            .or_insert_with(|| create(device, layouts, key))
    }
}

/// A pass's whole shader: radiant-shading's WGSL, the shared frame WGSL, the pass's own.
pub(crate) fn shader_source(model: RasterModel) -> String {
    format!(
        "{}\n{}\n{}",
        radiant_shading::WGSL,
        FRAME_WGSL,
        model.source()
    )
}

/// `c·α + target·(1 − α)`; the target's alpha stays as it is.
const COVERAGE_BLEND: wgpu::BlendState = wgpu::BlendState {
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
};

fn create(device: &wgpu::Device, layouts: &Layouts, key: PipelineKey) -> wgpu::RenderPipeline {
    let PipelineKey {
        model,
        brdf,
        mirrored,
        samples,
        flat_per_pixel,
        topology,
        double_sided,
        coverage,
        shadowed,
    } = key;
    // The BRDF is a pipeline constant in both stages: Gouraud and flat shade per vertex.
    let (brdf_id, lobe_id) = brdf.constants();
    let mut constants = vec![
        ("BRDF", brdf_id as f64),
        ("LOBE", lobe_id as f64),
        ("DOUBLE_SIDED", double_sided as u32 as f64),
        ("ALPHA_MASK", (coverage == Coverage::CutOut) as u32 as f64),
        ("ALPHA_BLEND", (coverage == Coverage::Blended) as u32 as f64),
        ("SHADOWED", shadowed as u32 as f64),
    ];
    if model == RasterModel::Flat {
        constants.push(("FLAT_PER_PIXEL", flat_per_pixel as u32 as f64));
    }
    if matches!(model, RasterModel::Unlit | RasterModel::Radiosity) {
        let strokes = model == RasterModel::Radiosity || topology != Topology::Triangles;
        constants.push(("STROKES", strokes as u32 as f64));
    }
    let compilation_options = wgpu::PipelineCompilationOptions {
        constants: &constants,
        ..Default::default()
    };
    let source = shader_source(model);
    let label = format!(
        "radiant {model:?} {brdf:?}{}{}{}{}",
        if flat_per_pixel { " per pixel" } else { "" },
        if double_sided { " double-sided" } else { "" },
        match coverage {
            Coverage::Opaque => "",
            Coverage::CutOut => " cut-out",
            Coverage::Blended => " blended",
        },
        match topology {
            Topology::Triangles => "",
            Topology::Lines => " lines",
            Topology::Points => " points",
        }
    );
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(&label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let groups: Vec<Option<&wgpu::BindGroupLayout>> = if model.pulls_vertices() {
        vec![
            Some(&layouts.frame),
            Some(&layouts.maps),
            Some(&layouts.mesh_storage),
        ]
    } else {
        vec![Some(&layouts.frame), Some(&layouts.maps)]
    };
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(&label),
        bind_group_layouts: &groups,
        immediate_size: 0,
    });
    let streams = VertexStreams::new();
    let buffers: Vec<Option<wgpu::VertexBufferLayout<'_>>> = match model {
        // The flat pass pulls its vertices from storage: instances only.
        RasterModel::Flat => vec![Some(streams.instance())],
        RasterModel::Unlit | RasterModel::Gouraud | RasterModel::Phong | RasterModel::Radiosity => {
            streams.all().to_vec()
        }
    };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(&label),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: compilation_options.clone(),
            buffers: &buffers,
        },
        primitive: wgpu::PrimitiveState {
            topology: match topology {
                Topology::Triangles => wgpu::PrimitiveTopology::TriangleList,
                Topology::Lines => wgpu::PrimitiveTopology::LineList,
                Topology::Points => wgpu::PrimitiveTopology::PointList,
            },
            front_face: if mirrored {
                wgpu::FrontFace::Cw
            } else {
                wgpu::FrontFace::Ccw
            },
            // Lines and points have no faces to cull, nor do double-sided surfaces.
            cull_mode: (topology == Topology::Triangles && !double_sided)
                .then_some(wgpu::Face::Back),
            ..Default::default()
        },
        // A blended surface is tested against the depth of the opaque ones, and hides nothing.
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(coverage != Coverage::Blended),
            depth_compare: Some(wgpu::CompareFunction::Less),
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
            compilation_options,
            targets: &[Some(wgpu::ColorTargetState {
                format: HDR_FORMAT,
                blend: (coverage == Coverage::Blended).then_some(COVERAGE_BLEND),
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// The attributes of the three vertex streams every mesh draw binds: slot 0 the mesh's
/// vertices ([`GpuVertex`]), 1 the instances ([`InstanceData`]), 2 the surfaces
/// ([`GpuSurface`]: UVs, tangents, colours).
pub(crate) struct VertexStreams {
    vertex: [wgpu::VertexAttribute; 2],
    instance: [wgpu::VertexAttribute; 8],
    surface: [wgpu::VertexAttribute; 4],
}

impl VertexStreams {
    pub(crate) fn new() -> Self {
        Self {
            vertex: GpuVertex::attributes(),
            instance: InstanceData::attributes(),
            surface: GpuSurface::attributes(),
        }
    }

    /// The instances' stream alone.
    pub(crate) fn instance(&self) -> wgpu::VertexBufferLayout<'_> {
        wgpu::VertexBufferLayout {
            array_stride: INSTANCE_STRIDE,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &self.instance,
        }
    }

    /// All three streams, in their slots.
    pub(crate) fn all(&self) -> [Option<wgpu::VertexBufferLayout<'_>>; 3] {
        [
            Some(wgpu::VertexBufferLayout {
                array_stride: VERTEX_STRIDE,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &self.vertex,
            }),
            Some(self.instance()),
            Some(wgpu::VertexBufferLayout {
                array_stride: SURFACE_STRIDE,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &self.surface,
            }),
        ]
    }
}
