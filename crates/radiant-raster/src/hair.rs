//! The hair pass: every visible entity's [`Hair`] drawn as camera-facing ribbons lit by
//! Kajiya-Kay (`passes/hair.wgsl`), after the opaque mesh passes and before the blended ones,
//! sharing their depth.
//!
//! Each strand asset's segments are uploaded once per asset generation, 48 bytes a segment;
//! an entity's draw uniform (its transform and fibre) is written only when it changed. A
//! frame without hair encodes nothing and uploads nothing ([`HairStats`]).
//!
//! Hair casts into the shadow maps (ribbons facing the light, at their true width) and
//! receives them, so fur shadows the floor and itself, as the tracers' shadow rays see it.
//! Its shadow lookups start on the fibre's surface on the side facing the light, where the
//! tracers start their shadow rays, so a fibre does not shadow itself.

use std::collections::HashMap;

use bytemuck::{Pod, Zeroable};
use glam::{Mat3, Mat4};
use hecs::Entity;
use radiant_scene::{DrawnHair, Hair, Handle, RenderAssets, Strands};
use radiant_shading::KajiyaKay;

use crate::passes::{DEPTH_FORMAT, FRAME_WGSL, HDR_FORMAT, Layouts};
use crate::shadow::{SHADOW_FORMAT, Sphere};
use crate::stats::{SkipReason, Uploads};

/// The hair pass's own WGSL, after radiant-shading's and the frame's.
const HAIR_WGSL: &str = include_str!("passes/hair.wgsl");

/// `f32`s per segment in the storage buffer: (p0, r0), (p1, r1), (colour, has colour).
const SEGMENT_WORDS: usize = 12;

/// The WGSL `HairDraw` uniform.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
struct HairUniform {
    model: [f32; 16],
    diffuse: [f32; 4],
    specular: [f32; 4],
    params: [f32; 4],
    viewport: [f32; 4],
}

/// What the hair pass did in a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HairStats {
    /// Entities whose hair was drawn.
    pub entities: usize,
    /// Strands drawn.
    pub strands: usize,
    /// Segments drawn (two triangles each).
    pub segments: usize,
    /// Strand assets uploaded this frame (new or changed).
    pub uploaded: u32,
    /// Why the pass was not encoded, if it was not.
    pub skipped: Option<SkipReason>,
}

/// A strand asset on the GPU.
struct GpuStrands {
    generation: u64,
    segments: u32,
    strands: usize,
    /// The strands' bounds in their own space, found once at upload.
    bounds: radiant_scene::Aabb,
    buffer: wgpu::Buffer,
}

/// An entity's draw: its uniform and the bind group of its strands and uniform.
struct GpuHairDraw {
    strands: Handle<Strands>,
    generation: u64,
    uniform: wgpu::Buffer,
    words: HairUniform,
    group: wgpu::BindGroup,
}

/// The hair pass's GPU state, kept between frames.
pub(crate) struct HairPass {
    layout: wgpu::BindGroupLayout,
    pipelines: HashMap<(u32, bool), wgpu::RenderPipeline>,
    /// Shadow-caster pipelines, by the slope bias's bits.
    casters: HashMap<u32, wgpu::RenderPipeline>,
    assets: HashMap<Handle<Strands>, GpuStrands>,
    draws: HashMap<Entity, GpuHairDraw>,
    /// This frame's draws: entity, segment count, and whether it casts shadows.
    frame: Vec<(Entity, u32, bool)>,
    /// This frame's hair: the world bounds of each draw, and whether it casts and receives.
    spheres: Vec<(Sphere, bool, bool)>,
}

impl HairPass {
    pub(crate) fn new(device: &wgpu::Device) -> Self {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("radiant hair"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: true },
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(
                            std::mem::size_of::<HairUniform>() as u64
                        ),
                    },
                    count: None,
                },
            ],
        });
        Self {
            layout,
            pipelines: HashMap::new(),
            casters: HashMap::new(),
            assets: HashMap::new(),
            draws: HashMap::new(),
            frame: Vec::new(),
            spheres: Vec::new(),
        }
    }

    /// Uploads what this frame's hair needs (strand assets once per generation, each draw's
    /// uniform when it changed) and notes the draws. `msaa` says whether alpha goes to
    /// coverage.
    pub(crate) fn prepare(
        &mut self,
        (device, queue): (&wgpu::Device, &wgpu::Queue),
        hair: &[DrawnHair],
        assets: &impl RenderAssets,
        viewport: (u32, u32),
        msaa: bool,
        uploads: &mut Uploads,
    ) -> HairStats {
        let mut stats = HairStats::default();
        self.frame.clear();
        self.spheres.clear();
        self.assets.retain(|h, _| assets.strands().contains(*h));
        let max_bytes = device.limits().max_storage_buffer_binding_size as usize;
        let mut seen = HashMap::with_capacity(self.draws.len());
        let mut any = false;
        let mut hidden = 0;
        for item in hair {
            let (entity, hair) = (item.entity, &item.hair);
            any = true;
            if !item.visible {
                hidden += 1;
                continue;
            }
            let (Some(strands), Some(generation)) = (
                assets.strands().get(hair.strands),
                assets.strands().generation(hair.strands),
            ) else {
                continue;
            };
            if strands.segment_count() == 0
                || strands.segment_count() * SEGMENT_WORDS * 4 > max_bytes
            {
                continue;
            }
            let gpu = match self.assets.get(&hair.strands) {
                Some(g) if g.generation == generation => g,
                _ => {
                    let words = segment_words(strands);
                    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("radiant strands"),
                        size: (words.len() * 4) as u64,
                        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    });
                    queue.write_buffer(&buffer, 0, bytemuck::cast_slice(&words));
                    uploads.strand_bytes += (words.len() * 4) as u64;
                    stats.uploaded += 1;
                    self.assets.insert(
                        hair.strands,
                        GpuStrands {
                            generation,
                            segments: strands.segment_count() as u32,
                            strands: strands.strand_count(),
                            bounds: strands.bounds(),
                            buffer,
                        },
                    );
                    &self.assets[&hair.strands]
                }
            };
            let to_world = item.transform.0;
            let words = uniform_of(hair, &to_world, viewport, msaa, item.receives);
            let draw = match self.draws.remove(&entity) {
                Some(d) if d.strands == hair.strands && d.generation == generation => {
                    if d.words != words {
                        queue.write_buffer(&d.uniform, 0, bytemuck::bytes_of(&words));
                        uploads.instance_bytes += std::mem::size_of::<HairUniform>() as u64;
                    }
                    GpuHairDraw { words, ..d }
                }
                _ => {
                    let uniform = device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("radiant hair draw"),
                        size: std::mem::size_of::<HairUniform>() as u64,
                        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    });
                    queue.write_buffer(&uniform, 0, bytemuck::bytes_of(&words));
                    uploads.instance_bytes += std::mem::size_of::<HairUniform>() as u64;
                    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("radiant hair"),
                        layout: &self.layout,
                        entries: &[
                            wgpu::BindGroupEntry {
                                binding: 0,
                                resource: gpu.buffer.as_entire_binding(),
                            },
                            wgpu::BindGroupEntry {
                                binding: 1,
                                resource: uniform.as_entire_binding(),
                            },
                        ],
                    });
                    GpuHairDraw {
                        strands: hair.strands,
                        generation,
                        uniform,
                        words,
                        group,
                    }
                }
            };
            stats.entities += 1;
            stats.strands += gpu.strands;
            stats.segments += gpu.segments as usize;
            self.frame.push((entity, gpu.segments, item.casts));
            let b = gpu.bounds.transformed(&to_world);
            self.spheres.push((
                Sphere {
                    center: b.center(),
                    radius: 0.5 * b.size().length(),
                },
                item.casts,
                item.receives,
            ));
            seen.insert(entity, draw);
        }
        self.draws = seen;
        stats.skipped = match (any, self.frame.is_empty(), hidden > 0) {
            (false, _, _) => Some(SkipReason::NoEntities),
            (true, true, true) => Some(SkipReason::AllHidden),
            (true, true, false) => Some(SkipReason::NoEntities),
            (true, false, _) => None,
        };
        stats
    }

    /// Whether this frame has hair to draw.
    pub(crate) fn has_draws(&self) -> bool {
        !self.frame.is_empty()
    }

    /// The bounds of this frame's hair that casts shadows, and of the hair that receives
    /// them, for the shadow plan.
    pub(crate) fn bounds(&self) -> (Vec<Sphere>, Vec<Sphere>) {
        let pick = |f: fn(&(Sphere, bool, bool)) -> bool| {
            self.spheres.iter().filter(|s| f(s)).map(|s| s.0).collect()
        };
        (pick(|s| s.1), pick(|s| s.2))
    }

    /// A hash of everything this frame's hair casts into a shadow map from: which draws,
    /// their transforms, radii and strand assets.
    pub(crate) fn caster_signature(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::hash::DefaultHasher::new();
        for (entity, _, casts) in self.frame.iter().filter(|f| f.2) {
            if let Some(d) = self.draws.get(entity) {
                (entity, casts, d.strands, d.generation).hash(&mut h);
                bytemuck::bytes_of(&d.words.model).hash(&mut h);
                d.words.params[1].to_bits().hash(&mut h);
            }
        }
        h.finish()
    }

    /// Draws this frame's shadow-casting hair into a shadow-map `pass` whose group 0 (the
    /// layer's view, the casters' layout) is bound, with the slope-scaled depth `bias`.
    /// Returns the draws.
    pub(crate) fn draw_casters(
        &mut self,
        device: &wgpu::Device,
        layouts: &Layouts,
        pass: &mut wgpu::RenderPass<'_>,
        bias: f32,
    ) -> u32 {
        if !self.frame.iter().any(|f| f.2) {
            return 0;
        }
        let layout = &self.layout;
        let pipeline = self
            .casters
            .entry(bias.to_bits())
            .or_insert_with(|| create_caster_pipeline(device, layouts, layout, bias));
        pass.set_pipeline(pipeline);
        let mut draws = 0;
        for (entity, segments, _) in self.frame.iter().filter(|f| f.2) {
            if let Some(d) = self.draws.get(entity) {
                pass.set_bind_group(2, &d.group, &[]);
                pass.draw(0..segments * 6, 0..1);
                draws += 1;
            }
        }
        draws
    }

    /// Draws this frame's hair into `pass`, whose group 0 (the view) is bound.
    pub(crate) fn draw(
        &mut self,
        device: &wgpu::Device,
        layouts: &Layouts,
        pass: &mut wgpu::RenderPass<'_>,
        samples: u32,
        shadowed: bool,
    ) {
        if self.frame.is_empty() {
            return;
        }
        let layout = &self.layout;
        let pipeline = self
            .pipelines
            .entry((samples, shadowed))
            .or_insert_with(|| create_pipeline(device, layouts, layout, samples, shadowed));
        pass.set_pipeline(pipeline);
        for (entity, segments, _) in &self.frame {
            if let Some(d) = self.draws.get(entity) {
                pass.set_bind_group(2, &d.group, &[]);
                pass.draw(0..segments * 6, 0..1);
            }
        }
    }
}

/// The segments of `strands` as the WGSL reads them.
fn segment_words(strands: &Strands) -> Vec<f32> {
    let mut words = Vec::with_capacity(strands.segment_count() * SEGMENT_WORDS);
    for s in strands.segments() {
        let (color, has) = match strands.color(s.strand as usize) {
            Some(c) => (c, 1.0),
            None => (glam::Vec3::ZERO, 0.0),
        };
        words.extend_from_slice(&[s.p0.x, s.p0.y, s.p0.z, s.r0]);
        words.extend_from_slice(&[s.p1.x, s.p1.y, s.p1.z, s.r1]);
        words.extend_from_slice(&[color.x, color.y, color.z, has]);
    }
    words
}

/// An entity's draw uniform.
fn uniform_of(
    hair: &Hair,
    to_world: &glam::Affine3A,
    viewport: (u32, u32),
    msaa: bool,
    receives: bool,
) -> HairUniform {
    let f = hair.fibre.sanitized();
    let kk = KajiyaKay::new(&f, f.color);
    // Radii scale by the transform's mean scale (exact for a uniform one).
    let scale = Mat3::from(to_world.matrix3).determinant().abs().cbrt();
    let scale = if scale.is_finite() { scale } else { 1.0 };
    HairUniform {
        model: Mat4::from(*to_world).to_cols_array(),
        diffuse: kk.diffuse.extend(0.0).to_array(),
        specular: kk.specular.extend(kk.exponent).to_array(),
        params: [
            kk.normalization,
            scale,
            receives as u32 as f32,
            msaa as u32 as f32,
        ],
        viewport: [viewport.0 as f32, viewport.1 as f32, 0.0, 0.0],
    }
}

/// The hair pass's whole shader.
pub(crate) fn shader_source() -> String {
    format!("{}\n{}\n{}", radiant_shading::WGSL, FRAME_WGSL, HAIR_WGSL)
}

fn create_pipeline(
    device: &wgpu::Device,
    layouts: &Layouts,
    hair: &wgpu::BindGroupLayout,
    samples: u32,
    shadowed: bool,
) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("radiant hair"),
        source: wgpu::ShaderSource::Wgsl(shader_source().into()),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("radiant hair"),
        bind_group_layouts: &[Some(&layouts.frame), None, Some(hair)],
        immediate_size: 0,
    });
    let constants = [("SHADOWED", shadowed as u32 as f64)];
    let options = wgpu::PipelineCompilationOptions {
        constants: &constants,
        ..Default::default()
    };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("radiant hair"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: options.clone(),
            buffers: &[],
        },
        // Ribbons face the camera: nothing to cull.
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            cull_mode: None,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: samples,
            alpha_to_coverage_enabled: samples > 1,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: options,
            // The alpha is coverage only: the target keeps its own.
            targets: &[Some(wgpu::ColorTargetState {
                format: HDR_FORMAT,
                blend: None,
                write_mask: wgpu::ColorWrites::COLOR,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

fn create_caster_pipeline(
    device: &wgpu::Device,
    layouts: &Layouts,
    hair: &wgpu::BindGroupLayout,
    bias: f32,
) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("radiant hair caster"),
        source: wgpu::ShaderSource::Wgsl(shader_source().into()),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("radiant hair caster"),
        bind_group_layouts: &[Some(&layouts.caster), None, Some(hair)],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("radiant hair caster"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_caster"),
            compilation_options: Default::default(),
            buffers: &[],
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
                slope_scale: bias,
                clamp: 0.0,
            },
        }),
        multisample: Default::default(),
        fragment: None,
        multiview_mask: None,
        cache: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hair_shader_validates_and_its_uniform_matches_the_wgsl() {
        let source = shader_source();
        let module = naga::front::wgsl::parse_str(&source)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some("HairDraw"))
            .expect("HairDraw in the WGSL");
        let naga::TypeInner::Struct { members, .. } = &ty.inner else {
            panic!("HairDraw is not a struct");
        };
        use std::mem::offset_of;
        let rust = [
            ("model", offset_of!(HairUniform, model)),
            ("diffuse", offset_of!(HairUniform, diffuse)),
            ("specular", offset_of!(HairUniform, specular)),
            ("params", offset_of!(HairUniform, params)),
            ("viewport", offset_of!(HairUniform, viewport)),
        ];
        let wgsl: Vec<(&str, usize)> = members
            .iter()
            .map(|m| (m.name.as_deref().unwrap_or(""), m.offset as usize))
            .collect();
        assert_eq!(wgsl, rust);
        assert_eq!(
            layouter[handle].size as usize,
            std::mem::size_of::<HairUniform>()
        );
        for entry in ["vs", "vs_caster", "fs"] {
            assert!(
                module.entry_points.iter().any(|e| e.name == entry),
                "{entry}"
            );
        }
    }

    #[test]
    fn segments_are_laid_out_as_the_wgsl_reads_them() {
        let s = Strands::new(
            vec![vec![glam::Vec3::ZERO, glam::Vec3::X, glam::Vec3::Y]],
            0.2,
            0.1,
        )
        .unwrap()
        .with_colors(vec![glam::Vec3::new(0.1, 0.2, 0.3)])
        .unwrap();
        let w = segment_words(&s);
        assert_eq!(w.len(), 2 * SEGMENT_WORDS);
        assert_eq!(&w[..4], &[0.0, 0.0, 0.0, 0.2]);
        assert_eq!(&w[4..7], &[1.0, 0.0, 0.0]);
        assert_eq!(&w[8..12], &[0.1, 0.2, 0.3, 1.0]);
        assert_eq!(&w[16..19], &[0.0, 1.0, 0.0]);
        assert!((w[19] - 0.1).abs() < 1e-6);
    }
}
