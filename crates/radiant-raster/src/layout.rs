//! The bytes the raster passes read, as `#[repr(C)]` structs: the per-view uniform, the
//! per-instance vertex input and the mesh vertex. Each is checked against the WGSL with naga
//! (in this module's tests), as radiant-shading checks its light and material structs.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use radiant_scene::GlobalTransform;

/// The per-view uniform: WGSL `Frame` in `passes/frame.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub(crate) struct FrameUniform {
    /// Clip from world.
    pub view_proj: [f32; 16],
    /// The eye, in world space.
    pub eye: [f32; 3],
    /// Lights in the light buffer.
    pub light_count: u32,
    /// Ambient radiance.
    pub ambient: [f32; 3],
    /// 1 for an orthographic view, whose view direction is `view_dir` everywhere.
    pub orthographic: u32,
    /// Unit vector towards the camera, for orthographic views.
    pub view_dir: [f32; 3],
    pub pad: f32,
}

/// One instance: the vertex input `InstanceIn` in `passes/frame.wgsl` (locations 2 to 9).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub(crate) struct InstanceData {
    /// Model matrix columns (locations 2–5).
    pub model: [[f32; 4]; 4],
    /// Normal matrix columns, each padded to four floats (locations 6–8).
    pub normal: [[f32; 4]; 3],
    /// Index into the material buffer (location 9, `info.x`).
    pub material: u32,
    /// 1 if the transform mirrors, so the winding is reversed (`info.y`).
    pub mirrored: u32,
    pub pad: [u32; 2],
}

impl InstanceData {
    pub(crate) fn new(global: &GlobalTransform, material: u32) -> Self {
        let n = global.normal_matrix();
        let col = |v: Vec3| [v.x, v.y, v.z, 0.0];
        Self {
            model: Mat4::from(global.0).to_cols_array_2d(),
            normal: [col(n.x_axis), col(n.y_axis), col(n.z_axis)],
            material,
            mirrored: global.flips_winding() as u32,
            pad: [0; 2],
        }
    }

    /// The vertex attributes, at the offsets of this struct's fields.
    pub(crate) fn attributes() -> [wgpu::VertexAttribute; 8] {
        let f = wgpu::VertexFormat::Float32x4;
        let at = |offset: usize, shader_location, format| wgpu::VertexAttribute {
            format,
            offset: offset as u64,
            shader_location,
        };
        let model = std::mem::offset_of!(InstanceData, model);
        let normal = std::mem::offset_of!(InstanceData, normal);
        [
            at(model, 2, f),
            at(model + 16, 3, f),
            at(model + 32, 4, f),
            at(model + 48, 5, f),
            at(normal, 6, f),
            at(normal + 16, 7, f),
            at(normal + 32, 8, f),
            at(
                std::mem::offset_of!(InstanceData, material),
                9,
                wgpu::VertexFormat::Uint32x4,
            ),
        ]
    }
}

/// Bytes per instance.
pub(crate) const INSTANCE_STRIDE: u64 = std::mem::size_of::<InstanceData>() as u64;

/// One mesh vertex: locations 0 and 1 of the vertex-buffer passes, and `VERTEX_WORDS` floats
/// of the flat pass's storage view.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub(crate) struct GpuVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
}

impl GpuVertex {
    /// The vertex attributes, at the offsets of this struct's fields.
    pub(crate) fn attributes() -> [wgpu::VertexAttribute; 2] {
        [
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x3,
                offset: std::mem::offset_of!(GpuVertex, position) as u64,
                shader_location: 0,
            },
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x3,
                offset: std::mem::offset_of!(GpuVertex, normal) as u64,
                shader_location: 1,
            },
        ]
    }
}

/// Bytes per vertex.
pub(crate) const VERTEX_STRIDE: u64 = std::mem::size_of::<GpuVertex>() as u64;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::passes::RasterModel;

    /// Every pass's whole shader, parsed and validated by naga.
    fn validated(model: RasterModel) -> naga::Module {
        let source = crate::passes::shader_source(model);
        let module = naga::front::wgsl::parse_str(&source)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{model:?}: {}", e.emit_to_string(&source)));
        module
    }

    fn struct_members(module: &naga::Module, name: &str) -> (Vec<(String, u32)>, u32) {
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no struct {name} in the WGSL"));
        let naga::TypeInner::Struct { members, .. } = &ty.inner else {
            panic!("{name} is not a struct");
        };
        let members = members
            .iter()
            .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
            .collect();
        (members, layouter[handle].size)
    }

    #[test]
    fn the_frame_uniform_matches_the_wgsl_frame_struct() {
        use std::mem::offset_of;
        let rust = vec![
            ("view_proj".to_string(), offset_of!(FrameUniform, view_proj)),
            ("eye".into(), offset_of!(FrameUniform, eye)),
            ("light_count".into(), offset_of!(FrameUniform, light_count)),
            ("ambient".into(), offset_of!(FrameUniform, ambient)),
            (
                "orthographic".into(),
                offset_of!(FrameUniform, orthographic),
            ),
            ("view_dir".into(), offset_of!(FrameUniform, view_dir)),
            ("pad".into(), offset_of!(FrameUniform, pad)),
        ];
        let rust: Vec<(String, u32)> = rust.into_iter().map(|(n, o)| (n, o as u32)).collect();
        for model in RasterModel::ALL {
            let (wgsl, size) = struct_members(&validated(model), "Frame");
            assert_eq!(wgsl, rust, "{model:?}: Frame members (name, byte offset)");
            assert_eq!(size as usize, std::mem::size_of::<FrameUniform>());
        }
    }

    /// The instance input's locations and formats are the ones `attributes` declares, member
    /// by member of `InstanceIn`, and the struct's fields sit where the attributes read them.
    #[test]
    fn the_instance_attributes_match_the_wgsl_instance_input() {
        let module = validated(RasterModel::Phong);
        let (_, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some("InstanceIn"))
            .expect("InstanceIn in frame.wgsl");
        let naga::TypeInner::Struct { members, .. } = &ty.inner else {
            panic!("InstanceIn is not a struct");
        };
        let attributes = InstanceData::attributes();
        assert_eq!(members.len(), attributes.len());
        for (m, a) in members.iter().zip(&attributes) {
            let Some(naga::Binding::Location { location, .. }) = m.binding else {
                panic!("{:?} has no location", m.name);
            };
            assert_eq!(location, a.shader_location, "{:?}", m.name);
            let inner = &module.types[m.ty].inner;
            let expected = match a.format {
                wgpu::VertexFormat::Float32x4 => naga::Scalar::F32,
                wgpu::VertexFormat::Uint32x4 => naga::Scalar::U32,
                other => panic!("unexpected format {other:?}"),
            };
            assert_eq!(
                inner,
                &naga::TypeInner::Vector {
                    size: naga::VectorSize::Quad,
                    scalar: expected
                },
                "{:?}",
                m.name
            );
        }
        // Packing writes what the attributes read.
        let g = GlobalTransform(glam::Affine3A::from_scale_rotation_translation(
            Vec3::new(-1.0, 2.0, 3.0),
            glam::Quat::from_rotation_y(0.3),
            Vec3::new(4.0, 5.0, 6.0),
        ));
        let inst = InstanceData::new(&g, 7);
        let words: &[u32] = bytemuck::cast_slice(std::slice::from_ref(&inst));
        let info = attributes[7].offset as usize / 4;
        assert_eq!(&words[info..info + 2], &[7, 1], "material, mirrored");
        let m3 = attributes[3].offset as usize / 4;
        assert_eq!(
            f32::from_bits(words[m3]),
            4.0,
            "translation.x, in the fourth column"
        );
        assert_eq!(INSTANCE_STRIDE, 128);
    }

    /// The vertex buffer's attributes are the Phong pass's `vs` inputs, and the flat pass reads
    /// a vertex's position at the same word stride as the buffer holds.
    #[test]
    fn the_vertex_layout_matches_the_wgsl_inputs() {
        let module = validated(RasterModel::Phong);
        let vs = module
            .entry_points
            .iter()
            .find(|e| e.name == "vs")
            .expect("vs in phong.wgsl");
        let locations: Vec<u32> = vs
            .function
            .arguments
            .iter()
            .filter_map(|a| match a.binding {
                Some(naga::Binding::Location { location, .. }) => Some(location),
                _ => None,
            })
            .collect();
        let attributes: Vec<u32> = GpuVertex::attributes()
            .iter()
            .map(|a| a.shader_location)
            .collect();
        assert_eq!(locations, attributes);

        let words = module_constant(&validated(RasterModel::Flat), "VERTEX_WORDS");
        assert_eq!(words as u64 * 4, VERTEX_STRIDE);
    }

    fn module_constant(module: &naga::Module, name: &str) -> u32 {
        let (_, c) = module
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no constant {name}"));
        match module.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => v,
            ref other => panic!("{name} = {other:?}"),
        }
    }
}
