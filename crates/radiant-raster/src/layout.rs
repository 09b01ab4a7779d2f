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
    /// Clip from world; for a light's view, clip from `world − eye` (`View::from_eye`).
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
    /// World from clip, the inverse of `view_proj`: the sky pass's view rays.
    pub inverse_view_proj: [f32; 16],
    /// The environment image ([`crate::environment`]): its intensity, the cosine and sine of
    /// its turn about +Y, and 1 if the frame has one (0 otherwise).
    pub environment: [f32; 4],
    /// The environment image's mean radiance times its intensity (w unused): the constant
    /// environment of the shading that has no BRDF to filter it with (unlit, hair).
    pub environment_mean: [f32; 4],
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
    /// 1 if the entity receives no shadows (`info.z`).
    pub unshadowed: u32,
    pub pad: u32,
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
            unshadowed: 0,
            pad: 0,
        }
    }

    /// The same instance, receiving shadows or not.
    pub(crate) fn receiving(self, receives: bool) -> Self {
        Self {
            unshadowed: !receives as u32,
            ..self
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

/// One mesh vertex as every raster pass reads it: the vertex input `VertexIn` in
/// `passes/frame.wgsl`, and `VERTEX_WORDS` floats of the flat pass's storage view.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub(crate) struct GpuVertex {
    /// Location 0.
    pub position: [f32; 3],
    /// Location 1.
    pub normal: [f32; 3],
}

impl GpuVertex {
    /// Vertex `i` of `mesh` (which has passed validation).
    pub(crate) fn of(mesh: &radiant_scene::Mesh, i: usize) -> Self {
        Self {
            position: mesh.positions[i].to_array(),
            normal: mesh.normals[i].to_array(),
        }
    }

    /// The vertex attributes, at the offsets of this struct's fields.
    pub(crate) fn attributes() -> [wgpu::VertexAttribute; 2] {
        use std::mem::offset_of;
        [
            attribute(
                offset_of!(GpuVertex, position),
                0,
                wgpu::VertexFormat::Float32x3,
            ),
            attribute(
                offset_of!(GpuVertex, normal),
                1,
                wgpu::VertexFormat::Float32x3,
            ),
        ]
    }
}

/// What texture mapping adds to a vertex, in a second stream beside [`GpuVertex`]: the vertex
/// input `SurfaceIn` in `passes/frame.wgsl`. A pass that samples no texture binds only the
/// first stream, so it fetches 24 bytes a vertex, not 64.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub(crate) struct GpuSurface {
    /// Texture coordinates (location 10); zero where the mesh has none.
    pub uv: [f32; 2],
    /// Tangent, handedness in w (location 11); zero where the mesh has none, which the
    /// shading frame takes as "no tangent".
    pub tangent: [f32; 4],
    /// Vertex colour, linear RGBA (location 12); white where the mesh has none.
    pub color: [f32; 4],
    /// The second UV set (location 13); zero where the mesh has none.
    pub uv1: [f32; 2],
}

impl GpuSurface {
    /// Vertex `i` of `mesh` (which has passed validation).
    pub(crate) fn of(mesh: &radiant_scene::Mesh, i: usize) -> Self {
        Self {
            uv: mesh.uvs.get(i).map_or([0.0; 2], |uv| uv.to_array()),
            tangent: mesh
                .tangents
                .as_ref()
                .and_then(|t| t.get(i))
                .map_or([0.0; 4], |t| t.to_array()),
            color: mesh.colors.get(i).map_or([1.0; 4], |c| c.to_array()),
            uv1: mesh.uvs1.get(i).map_or([0.0; 2], |uv| uv.to_array()),
        }
    }

    /// The vertex attributes, at the offsets of this struct's fields.
    pub(crate) fn attributes() -> [wgpu::VertexAttribute; 4] {
        use std::mem::offset_of;
        [
            attribute(
                offset_of!(GpuSurface, uv),
                10,
                wgpu::VertexFormat::Float32x2,
            ),
            attribute(
                offset_of!(GpuSurface, tangent),
                11,
                wgpu::VertexFormat::Float32x4,
            ),
            attribute(
                offset_of!(GpuSurface, color),
                12,
                wgpu::VertexFormat::Float32x4,
            ),
            attribute(
                offset_of!(GpuSurface, uv1),
                13,
                wgpu::VertexFormat::Float32x2,
            ),
        ]
    }
}

fn attribute(
    offset: usize,
    shader_location: u32,
    format: wgpu::VertexFormat,
) -> wgpu::VertexAttribute {
    wgpu::VertexAttribute {
        format,
        offset: offset as u64,
        shader_location,
    }
}

/// Bytes per vertex in the first stream.
pub(crate) const VERTEX_STRIDE: u64 = std::mem::size_of::<GpuVertex>() as u64;

/// Bytes per [`GpuSurface`].
pub(crate) const SURFACE_STRIDE: u64 = std::mem::size_of::<GpuSurface>() as u64;

#[cfg(test)]
pub(crate) mod tests {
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
            (
                "inverse_view_proj".into(),
                offset_of!(FrameUniform, inverse_view_proj),
            ),
            ("environment".into(), offset_of!(FrameUniform, environment)),
            (
                "environment_mean".into(),
                offset_of!(FrameUniform, environment_mean),
            ),
        ];
        let rust: Vec<(String, u32)> = rust.into_iter().map(|(n, o)| (n, o as u32)).collect();
        for model in RasterModel::ALL {
            let (wgsl, size) = struct_members(&validated(model), "Frame");
            assert_eq!(wgsl, rust, "{model:?}: Frame members (name, byte offset)");
            assert_eq!(size as usize, std::mem::size_of::<FrameUniform>());
        }
    }

    /// The shadow uniform's members sit where `ShadowUniform` writes them, its arrays are as
    /// long as the WGSL's constants say, and the caster shader validates too.
    #[test]
    fn the_shadow_uniform_matches_the_wgsl_shadow_struct() {
        use crate::shadow::{SHADOW_LAYERS, SHADOW_SLOTS, ShadowUniform};
        use std::mem::offset_of;
        let rust: Vec<(String, u32)> = [
            ("count", offset_of!(ShadowUniform, count)),
            ("params", offset_of!(ShadowUniform, params)),
            ("camera_eye", offset_of!(ShadowUniform, camera_eye)),
            ("camera_forward", offset_of!(ShadowUniform, camera_forward)),
            ("slots", offset_of!(ShadowUniform, slots)),
            ("view_proj", offset_of!(ShadowUniform, view_proj)),
            ("texel", offset_of!(ShadowUniform, texel)),
            ("tiles", offset_of!(ShadowUniform, tiles)),
            ("origins", offset_of!(ShadowUniform, origins)),
        ]
        .into_iter()
        .map(|(n, o)| (n.to_string(), o as u32))
        .collect();
        for model in RasterModel::ALL {
            let module = validated(model);
            let (wgsl, size) = struct_members(&module, "ShadowUniform");
            assert_eq!(wgsl, rust, "{model:?}: ShadowUniform members");
            assert_eq!(size as usize, std::mem::size_of::<ShadowUniform>());
            let constant = |name: &str| {
                let (_, c) = module
                    .constants
                    .iter()
                    .find(|(_, c)| c.name.as_deref() == Some(name))
                    .unwrap_or_else(|| panic!("no constant {name}"));
                match module.global_expressions[c.init] {
                    naga::Expression::Literal(naga::Literal::U32(v)) => v as usize,
                    ref e => panic!("{name} is {e:?}"),
                }
            };
            assert_eq!(constant("SHADOW_SLOTS"), SHADOW_SLOTS);
            assert_eq!(constant("SHADOW_LAYERS"), SHADOW_LAYERS);
        }
        let source = crate::passes::caster::shader_source();
        let module = naga::front::wgsl::parse_str(&source)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("caster: {}", e.emit_to_string(&source)));
    }

    /// The `Maps` uniform is as long as the words `maps.rs` writes into it.
    #[test]
    fn the_maps_uniform_matches_the_wgsl_maps_struct() {
        for model in RasterModel::ALL {
            let (_, size) = struct_members(&validated(model), "Maps");
            assert_eq!(size as usize, crate::maps::UNIFORM_WORDS * 4, "{model:?}");
        }
    }

    /// The instance input's locations and formats are the ones `attributes` declares, member
    /// by member of `InstanceIn`, and the struct's fields sit where the attributes read them.
    #[test]
    fn the_instance_attributes_match_the_wgsl_instance_input() {
        let attributes = InstanceData::attributes();
        assert_attributes_match(&validated(RasterModel::Phong), "InstanceIn", &attributes);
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

    /// The vertex streams' attributes are the `VertexIn` and `SurfaceIn` members, location and
    /// type, and the flat pass reads a vertex at the same word stride as the buffer holds.
    #[test]
    fn the_vertex_layout_matches_the_wgsl_vertex_input() {
        let phong = validated(RasterModel::Phong);
        assert_attributes_match(&phong, "VertexIn", &GpuVertex::attributes());
        let surface = GpuSurface::attributes();
        assert_attributes_match(&phong, "SurfaceIn", &surface);
        let words = module_constant(&validated(RasterModel::Flat), "VERTEX_WORDS");
        assert_eq!(words as u64 * 4, VERTEX_STRIDE);
        let words = module_constant(&validated(RasterModel::Flat), "SURFACE_WORDS");
        assert_eq!(words as u64 * 4, SURFACE_STRIDE);
        let words = module_constant(&validated(RasterModel::Flat), "FACE_WORDS");
        assert_eq!(words as usize, crate::sync::FACE_WORDS);
        // flat.wgsl's corner_color reads the colour 6 words into a vertex, corner_uv the
        // second UV set 10 words in.
        assert_eq!(surface[2].offset, 6 * 4);
        assert_eq!(surface[3].offset, 10 * 4);
        // Packing writes what the attributes read, zeros where the mesh has no UVs.
        let mut mesh = radiant_scene::Mesh::cube(1.0);
        mesh.uvs.clear();
        mesh.tangents = None;
        let v = GpuSurface::of(&mesh, 3);
        assert_eq!((v.uv, v.tangent, v.color), ([0.0; 2], [0.0; 4], [1.0; 4]));
        mesh.uvs = vec![glam::Vec2::new(0.25, 0.75); mesh.positions.len()];
        mesh.tangents = Some(vec![
            glam::Vec4::new(1.0, 0.0, 0.0, -1.0);
            mesh.positions.len()
        ]);
        let v = GpuSurface::of(&mesh, 3);
        let words: &[f32] = bytemuck::cast_slice(std::slice::from_ref(&v));
        assert_eq!(&words[surface[0].offset as usize / 4..][..2], &[0.25, 0.75]);
        assert_eq!(words[surface[1].offset as usize / 4 + 3], -1.0);
    }

    /// Each member of the WGSL vertex-input struct `name` has the location and the type of
    /// the attribute in the same place.
    fn assert_attributes_match(
        module: &naga::Module,
        name: &str,
        attributes: &[wgpu::VertexAttribute],
    ) {
        let (_, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no struct {name} in the WGSL"));
        let naga::TypeInner::Struct { members, .. } = &ty.inner else {
            panic!("{name} is not a struct");
        };
        assert_eq!(members.len(), attributes.len(), "{name}");
        for (m, a) in members.iter().zip(attributes) {
            let Some(naga::Binding::Location { location, .. }) = m.binding else {
                panic!("{name}.{:?} has no location", m.name);
            };
            assert_eq!(location, a.shader_location, "{name}.{:?}", m.name);
            let (size, scalar) = match a.format {
                wgpu::VertexFormat::Float32x2 => (naga::VectorSize::Bi, naga::Scalar::F32),
                wgpu::VertexFormat::Float32x3 => (naga::VectorSize::Tri, naga::Scalar::F32),
                wgpu::VertexFormat::Float32x4 => (naga::VectorSize::Quad, naga::Scalar::F32),
                wgpu::VertexFormat::Uint32x4 => (naga::VectorSize::Quad, naga::Scalar::U32),
                other => panic!("unexpected format {other:?}"),
            };
            assert_eq!(
                module.types[m.ty].inner,
                naga::TypeInner::Vector { size, scalar },
                "{name}.{:?}",
                m.name
            );
        }
    }

    pub(crate) fn module_constant(module: &naga::Module, name: &str) -> u32 {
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
