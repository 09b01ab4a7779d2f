//! Posing on the GPU: a skinned or morphed entity's mesh is posed by a compute shader
//! (`skin.wgsl`, the twin of radiant-scene's `morph_mesh` and `skin_mesh`) straight into the
//! vertex buffer every raster pass and the shadow casters draw, from its rest mesh and its
//! [`PoseInputs`] (joint palette and morph weights).
//!
//! The rest vertices, the influences, the morph deltas and the indices are uploaded once per
//! posed mesh (its "statics"); a frame whose pose changed writes only the palette and the
//! weights, and dispatches two passes: one invocation a vertex (morph, then skin: positions
//! by the blended matrix, normals by its inverse transpose, tangents by it), then one a
//! triangle (the winding reversed where the skin mirrors a triangle, and for a mesh drawn
//! flat its flat indices and face records). Nothing is read back: the CPU never sees these
//! vertices, and culling uses the pose's bounds ([`PoseBounds`](radiant_scene::pose::PoseBounds)).
//!
//! A device without compute shaders (or with too few storage bindings) poses on the CPU
//! instead and uploads the posed mesh, as the tracers' poses are made.

use std::sync::Arc;

use radiant_scene::pose::{Influences, MorphTargets};
use radiant_scene::{DrawnPose, Mesh, Topology};

use crate::sync::{FlatDraw, GpuMesh};

/// The posing shader.
pub(crate) const WGSL: &str = include_str!("skin.wgsl");

/// Storage buffers the posing shader binds.
const STORAGE_BINDINGS: u32 = 6;
/// Invocations per workgroup (`@workgroup_size` in the shader).
const GROUP: u32 = 64;
/// Words per rest vertex in the statics (position, normal, tangent).
const REST_WORDS: usize = 10;

// The shader's `flags`.
const SKINNED: u32 = 1;
const TANGENTS: u32 = 2;
const MORPH_NORMALS: u32 = 4;
const MORPH_TANGENTS: u32 = 8;
const FACES: u32 = 16;
const PROVOKING_LAST: u32 = 32;

/// The two posing pipelines and their bind group layout.
pub(crate) struct Skinner {
    layout: wgpu::BindGroupLayout,
    vertices: wgpu::ComputePipeline,
    faces: wgpu::ComputePipeline,
    max_groups: u32,
    max_binding: u64,
}

impl Skinner {
    /// The pipelines, or `None` where the device runs no compute shaders or binds fewer
    /// storage buffers than the shader needs (posed meshes are then posed on the CPU).
    pub(crate) fn new(
        device: &wgpu::Device,
        downlevel: &wgpu::DownlevelCapabilities,
    ) -> Option<Self> {
        let limits = device.limits();
        if !downlevel
            .flags
            .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
            || limits.max_storage_buffers_per_shader_stage < STORAGE_BINDINGS
            || limits.max_compute_invocations_per_workgroup < GROUP
            || limits.max_compute_workgroup_size_x < GROUP
        {
            return None;
        }
        let buffer = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let read = wgpu::BufferBindingType::Storage { read_only: true };
        let write = wgpu::BufferBindingType::Storage { read_only: false };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("radiant posing"),
            entries: &[
                buffer(0, wgpu::BufferBindingType::Uniform),
                buffer(1, read),
                buffer(2, read),
                buffer(3, write),
                buffer(4, write),
                buffer(5, write),
                buffer(6, write),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("radiant posing"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("radiant posing"),
            source: wgpu::ShaderSource::Wgsl(WGSL.into()),
        });
        let pipeline = |entry| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        Some(Self {
            vertices: pipeline("pose_vertices"),
            faces: pipeline("pose_faces"),
            layout,
            max_groups: limits.max_compute_workgroups_per_dimension.max(1),
            max_binding: limits.max_storage_buffer_binding_size,
        })
    }

    /// Workgroups for `n` invocations, as a two-dimensional grid within the device's limit
    /// per dimension (the shader numbers them row by row).
    fn grid(&self, n: u32) -> (u32, u32) {
        let groups = n.div_ceil(GROUP).max(1);
        let x = groups.min(self.max_groups);
        (x, groups.div_ceil(x))
    }
}

/// What a posed mesh's GPU copy was made from: its rest mesh, influences and morph targets,
/// by identity (held, so the addresses are never reused), and whether it has the flat draw.
pub(crate) struct PoseKey {
    rest: Arc<Mesh>,
    influences: Option<Arc<Influences>>,
    targets: Option<Arc<MorphTargets>>,
    flat: bool,
}

impl PoseKey {
    pub(crate) fn of(pose: &DrawnPose, flat: bool) -> Self {
        Self {
            rest: pose.mesh.rest.clone(),
            influences: pose.mesh.skin.as_ref().map(|s| s.influences.clone()),
            targets: pose.mesh.morph.as_ref().map(|m| m.targets.clone()),
            flat,
        }
    }

    /// Whether `pose` (drawn flat or not) is posed from the same data.
    pub(crate) fn matches(&self, pose: &DrawnPose, flat: bool) -> bool {
        fn same<T>(a: &Option<Arc<T>>, b: Option<&Arc<T>>) -> bool {
            match (a, b) {
                (None, None) => true,
                (Some(a), Some(b)) => Arc::ptr_eq(a, b),
                _ => false,
            }
        }
        Arc::ptr_eq(&self.rest, &pose.mesh.rest)
            && same(
                &self.influences,
                pose.mesh.skin.as_ref().map(|s| &s.influences),
            )
            && same(&self.targets, pose.mesh.morph.as_ref().map(|m| &m.targets))
            && self.flat == flat
    }
}

/// One posed mesh on the GPU: its statics, its pose and params buffers, its mirrored flags,
/// and the bind group over them and its [`GpuMesh`]'s buffers.
pub(crate) struct GpuPose {
    statics: wgpu::Buffer,
    layout: StaticsLayout,
    params: wgpu::Buffer,
    pose: wgpu::Buffer,
    pose_capacity: u64,
    mirrored: wgpu::Buffer,
    /// The flat indices' stand-in for a mesh without a flat draw.
    no_flat: wgpu::Buffer,
    group: Option<wgpu::BindGroup>,
    provoking_last: bool,
}

/// Where each part of the statics starts, in words, and what the mesh has.
#[derive(Clone, Copy, Debug)]
struct StaticsLayout {
    vertices: u32,
    per_vertex: u32,
    influences_at: u32,
    targets: u32,
    morph_at: u32,
    indices_at: u32,
    flat_at: u32,
    triangles: u32,
    tangents: bool,
    skinnable: bool,
}

/// The statics of `pose`: the rest vertices, the influences (joint, weight bits), the morph
/// deltas (zeros where a target does not move an attribute), the indices and the flat
/// indices, as words; and where each starts.
fn statics(pose: &DrawnPose, flat: Option<&FlatDraw>) -> (Vec<u32>, StaticsLayout) {
    let rest = &pose.mesh.rest;
    let n = rest.positions.len();
    let mut words: Vec<u32> = Vec::with_capacity(n * REST_WORDS);
    for v in 0..n {
        let p = rest.positions[v];
        let nrm = rest.normals.get(v).copied().unwrap_or_default();
        let t = rest
            .tangents
            .as_ref()
            .and_then(|t| t.get(v))
            .copied()
            .unwrap_or_default();
        words.extend([p.x, p.y, p.z, nrm.x, nrm.y, nrm.z, t.x, t.y, t.z, t.w].map(f32::to_bits));
    }
    let influences_at = words.len() as u32;
    let skin = pose
        .mesh
        .skin
        .as_ref()
        .map(|s| &*s.influences)
        .filter(|i| i.per_vertex > 0 && i.vertices() == n);
    let per_vertex = skin.map_or(0, |i| i.per_vertex) as u32;
    if let Some(i) = skin {
        for (j, w) in i.joints.iter().zip(&i.weights) {
            words.extend([u32::from(*j), w.to_bits()]);
        }
    }
    let morph_at = words.len() as u32;
    let targets = pose.mesh.morph.as_ref().map(|m| &*m.targets);
    let target_count = targets.map_or(0, MorphTargets::len);
    if let Some(t) = targets {
        let zero = glam::Vec3::ZERO;
        let at = |d: Option<&Vec<glam::Vec3>>, v: usize| {
            d.filter(|d| d.len() == n).map_or(zero, |d| d[v])
        };
        for i in 0..t.len() {
            for v in 0..n {
                let [p, nrm, tan] = [
                    at(t.positions.get(i), v),
                    at(t.normals.get(i), v),
                    at(t.tangents.get(i), v),
                ];
                words.extend(
                    [p.x, p.y, p.z, nrm.x, nrm.y, nrm.z, tan.x, tan.y, tan.z].map(f32::to_bits),
                );
            }
        }
    }
    let triangles = if rest.topology == Topology::Triangles {
        rest.indices.len() / 3
    } else {
        0
    };
    let indices_at = words.len() as u32;
    words.extend_from_slice(&rest.indices[..3 * triangles]);
    let flat_at = words.len() as u32;
    if let Some(f) = flat {
        words.extend_from_slice(&f.indices);
    }
    if words.is_empty() {
        words.push(0);
    }
    (
        words,
        StaticsLayout {
            vertices: n as u32,
            per_vertex,
            influences_at,
            targets: target_count as u32,
            morph_at,
            indices_at,
            flat_at,
            triangles: triangles as u32,
            tangents: rest.tangents.is_some(),
            skinnable: skin.is_some(),
        },
    )
}

fn storage_buffer(device: &wgpu::Device, label: &str, bytes: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes.next_multiple_of(4).max(16),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl GpuPose {
    /// The GPU side of `pose` for its posed copy `mesh` (uploaded from the rest mesh, with
    /// [`upload_mesh`](crate::sync::upload_mesh)'s `posable`), or `None` where a buffer would
    /// pass the device's storage binding limit (the mesh is then posed on the CPU). Returns
    /// the bytes uploaded too.
    pub(crate) fn new(
        (device, queue): (&wgpu::Device, &wgpu::Queue),
        skinner: &Skinner,
        pose: &DrawnPose,
        mesh: &GpuMesh,
        provoking_last: bool,
    ) -> Option<(Self, u64)> {
        let flat = mesh.flat_indices.is_some().then(|| {
            FlatDraw::of(
                &pose.mesh.rest.indices,
                pose.mesh.rest.positions.len(),
                provoking_last,
            )
        });
        let (words, layout) = statics(pose, flat.as_ref());
        let bytes = (words.len() * 4) as u64;
        if bytes > skinner.max_binding || mesh.vertices.size() > skinner.max_binding {
            return None;
        }
        let statics = storage_buffer(device, "radiant pose statics", bytes);
        queue.write_buffer(&statics, 0, bytemuck::cast_slice(&words));
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("radiant pose params"),
            size: 64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mirrored = storage_buffer(
            device,
            "radiant pose mirrored",
            u64::from(layout.vertices) * 4,
        );
        let no_flat = storage_buffer(device, "radiant pose no flat", 16);
        Some((
            Self {
                statics,
                layout,
                params,
                pose: storage_buffer(device, "radiant pose", 16),
                pose_capacity: 16,
                mirrored,
                no_flat,
                group: None,
                provoking_last,
            },
            bytes,
        ))
    }

    /// Poses `mesh` by `pose`'s inputs: writes the palette, the weights and the params, and
    /// encodes the two passes. Returns the bytes written.
    pub(crate) fn encode(
        &mut self,
        (device, queue): (&wgpu::Device, &wgpu::Queue),
        skinner: &Skinner,
        pose: &DrawnPose,
        mesh: &GpuMesh,
        encoder: &mut wgpu::CommandEncoder,
    ) -> u64 {
        let inputs = &pose.inputs;
        let mut floats: Vec<f32> = inputs
            .palette
            .iter()
            .flat_map(|m| m.to_cols_array())
            .collect();
        let weights = &inputs.weights[..inputs.weights.len().min(self.layout.targets as usize)];
        floats.extend_from_slice(weights);
        floats.resize(
            floats.len() + self.layout.targets as usize - weights.len(),
            0.0,
        );
        if floats.is_empty() {
            floats.push(0.0);
        }
        let bytes = (floats.len() * 4) as u64;
        if bytes > self.pose_capacity {
            self.pose_capacity = bytes.next_power_of_two();
            self.pose = storage_buffer(device, "radiant pose", self.pose_capacity);
            self.group = None;
        }
        queue.write_buffer(&self.pose, 0, bytemuck::cast_slice(&floats));
        let params = self.params(pose, mesh);
        queue.write_buffer(&self.params, 0, bytemuck::cast_slice(&params));
        fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: buffer.as_entire_binding(),
            }
        }
        let group = self.group.get_or_insert_with(|| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("radiant posing"),
                layout: &skinner.layout,
                entries: &[
                    entry(0, &self.params),
                    entry(1, &self.statics),
                    entry(2, &self.pose),
                    entry(3, &mesh.vertices),
                    entry(4, &self.mirrored),
                    entry(5, &mesh.indices),
                    entry(6, mesh.flat_indices.as_ref().unwrap_or(&self.no_flat)),
                ],
            })
        });
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("radiant posing"),
            timestamp_writes: None,
        });
        pass.set_bind_group(0, &*group, &[]);
        pass.set_pipeline(&skinner.vertices);
        let (x, y) = skinner.grid(self.layout.vertices);
        pass.dispatch_workgroups(x, y, 1);
        drop(pass);
        if self.layout.triangles > 0 {
            // A second pass: every vertex's mirrored flag and position is written first.
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("radiant posing faces"),
                timestamp_writes: None,
            });
            pass.set_bind_group(0, &*group, &[]);
            pass.set_pipeline(&skinner.faces);
            let (x, y) = skinner.grid(self.layout.triangles);
            pass.dispatch_workgroups(x, y, 1);
        }
        bytes + params.len() as u64 * 4
    }

    /// The shader's `Params` for this pose of `mesh`.
    fn params(&self, pose: &DrawnPose, mesh: &GpuMesh) -> [u32; 16] {
        let l = &self.layout;
        let inputs = &pose.inputs;
        let n = l.vertices as usize;
        // As `morph_mesh`: normals (tangents) are renormalised where a weighed target moved
        // them.
        let moved = |of: fn(&MorphTargets) -> &Vec<Vec<glam::Vec3>>| {
            pose.mesh.morph.as_ref().is_some_and(|m| {
                of(&m.targets)
                    .iter()
                    .zip(&inputs.weights)
                    .any(|(d, w)| *w != 0.0 && d.len() == n)
            })
        };
        let mut flags = 0;
        if l.skinnable && !inputs.palette.is_empty() {
            flags |= SKINNED;
        }
        if l.tangents {
            flags |= TANGENTS;
        }
        if moved(|t| &t.normals) {
            flags |= MORPH_NORMALS;
        }
        if l.tangents && moved(|t| &t.tangents) {
            flags |= MORPH_TANGENTS;
        }
        if mesh.flat_indices.is_some() {
            flags |= FACES;
        }
        if self.provoking_last {
            flags |= PROVOKING_LAST;
        }
        [
            l.vertices,
            l.per_vertex,
            l.targets,
            inputs.palette.len() as u32,
            (mesh.surface_offset / 4) as u32,
            (mesh.face_offset / 4) as u32,
            l.triangles,
            flags,
            l.influences_at,
            l.morph_at,
            l.indices_at,
            l.flat_at,
            0,
            0,
            0,
            0,
        ]
    }
}

/// The WGSL twin against radiant-scene's CPU posing, per vertex: meshes skinned by joints that
/// rotate, scale non-uniformly, mirror and translate, with one to eight influences (some
/// vertices on no joint), morphed by targets that move positions, normals and tangents, with
/// and without tangents, drawn flat or not.
#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glam::{EulerRot, Mat4, Quat, Vec3, Vec4};
    use radiant_scene::pose::{
        Influences, Morph, MorphTargets, PoseInputs, PosedMesh, Skin, pose_mesh,
    };
    use radiant_scene::{DrawnPose, Mesh};

    use super::{GpuPose, Skinner};
    use crate::passes::Layouts;
    use crate::sync::{FlatDraw, MeshSlot, face_records, upload_mesh};

    /// A small deterministic generator.
    struct Lcg(u32);
    impl Lcg {
        fn f(&mut self) -> f32 {
            self.0 = self.0.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (self.0 >> 8) as f32 / (1u32 << 24) as f32
        }
        fn v(&mut self) -> Vec3 {
            Vec3::new(self.f(), self.f(), self.f()) * 2.0 - 1.0
        }
    }

    fn case(seed: u32, per_vertex: usize, targets: usize, tangents: bool) -> DrawnPose {
        let mut r = Lcg(seed);
        let mut rest = Mesh::uv_sphere(1.0, 24, 12);
        let n = rest.positions.len();
        rest.tangents = tangents.then(|| {
            (0..n)
                .map(|i| {
                    let t = rest.normals[i].any_orthonormal_vector();
                    t.extend(if i % 2 == 0 { 1.0 } else { -1.0 })
                })
                .collect()
        });
        let joints = 6u16;
        let mut js = Vec::new();
        let mut ws = Vec::new();
        for v in 0..n {
            let mut w: Vec<f32> = (0..per_vertex).map(|_| r.f()).collect();
            // Some vertices on no joint, some with a zero weight among others.
            if v % 13 == 0 {
                w.iter_mut().for_each(|x| *x = 0.0);
            } else if per_vertex > 1 && v % 5 == 0 {
                w[0] = 0.0;
            }
            let sum: f32 = w.iter().sum();
            for (k, x) in w.iter().enumerate() {
                js.push(((v + 3 * k) % joints as usize) as u16);
                ws.push(if sum > 0.0 { x / sum } else { 0.0 });
            }
        }
        let influences = Influences {
            per_vertex,
            joints: js,
            weights: ws,
        };
        let morph_targets = MorphTargets {
            positions: (0..targets)
                .map(|_| (0..n).map(|_| r.v() * 0.2).collect())
                .collect(),
            // The last target moves no normals, and tangents only where the mesh has them.
            normals: (0..targets)
                .map(|t| {
                    if t + 1 == targets {
                        Vec::new()
                    } else {
                        (0..n).map(|_| r.v() * 0.3).collect()
                    }
                })
                .collect(),
            tangents: (0..targets)
                .map(|_| (0..n).map(|_| r.v() * 0.3).collect())
                .collect(),
        };
        let palette = (0..joints)
            .map(|j| {
                let mut s = Vec3::new(0.5 + r.f(), 0.5 + 2.0 * r.f(), 0.3 + r.f());
                if j == 2 {
                    s.x = -s.x; // a mirrored joint
                }
                Mat4::from_scale_rotation_translation(
                    s,
                    Quat::from_euler(EulerRot::XYZ, r.f() * 6.0, r.f() * 6.0, r.f() * 6.0),
                    r.v() * 3.0,
                )
            })
            .collect();
        let weights = (0..targets)
            .map(|t| if t == 1 { 0.0 } else { r.f() * 1.5 - 0.25 })
            .collect();
        let mut world = hecs::World::new();
        let node = world.spawn(());
        let mesh = PosedMesh::new(
            Arc::new(rest),
            (targets > 0).then(|| Morph {
                targets: Arc::new(morph_targets),
                weights: node,
            }),
            (per_vertex > 0).then(|| Skin {
                influences: Arc::new(influences),
                joints: Vec::new(),
                inverse_bind: Arc::from(Vec::new()),
            }),
            radiant_scene::Assets::<Mesh>::new().reserve(),
        );
        DrawnPose {
            mesh,
            inputs: PoseInputs {
                weights,
                palette: if per_vertex > 0 { palette } else { Vec::new() },
            },
        }
    }

    fn read(ctx: &crate::GpuContext, buffer: &wgpu::Buffer) -> Vec<u32> {
        let size = buffer.size();
        let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, size);
        ctx.queue.submit([encoder.finish()]);
        let slice = staging.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        ctx.device
            .poll(wgpu::PollType::wait_indefinitely())
            .expect("wait for the GPU");
        rx.recv().expect("map callback").expect("map");
        bytemuck::cast_slice(&slice.get_mapped_range().expect("mapped")).to_vec()
    }

    /// Within 1e-5 of the CPU's value, relative to its magnitude (at least 1).
    fn close(gpu: Vec3, cpu: Vec3) -> bool {
        (gpu - cpu).length() <= 1e-5 * cpu.length().max(1.0)
    }

    /// The shader validates, and its layout constants, flags and `Params` are this module's.
    #[test]
    fn the_shader_s_layout_is_the_rust_one() {
        let module = naga::front::wgsl::parse_str(super::WGSL)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string(super::WGSL)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(super::WGSL)));
        let constant = |name| crate::layout::tests::module_constant(&module, name);
        for (name, value) in [
            ("SKINNED", super::SKINNED),
            ("TANGENTS", super::TANGENTS),
            ("MORPH_NORMALS", super::MORPH_NORMALS),
            ("MORPH_TANGENTS", super::MORPH_TANGENTS),
            ("FACES", super::FACES),
            ("PROVOKING_LAST", super::PROVOKING_LAST),
            ("REST_WORDS", super::REST_WORDS as u32),
            ("FACE_WORDS", crate::sync::FACE_WORDS as u32),
            ("VERTEX_WORDS", (crate::layout::VERTEX_STRIDE / 4) as u32),
            (
                "SURFACE_WORDS",
                (std::mem::size_of::<crate::layout::GpuSurface>() / 4) as u32,
            ),
        ] {
            assert_eq!(constant(name), value, "{name}");
        }
        let params = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some("Params"))
            .map(|(_, t)| t.inner.size(module.to_ctx()))
            .expect("Params");
        assert_eq!(params as usize, std::mem::size_of::<[u32; 16]>());
        // The workgroup size the grid assumes.
        let entry = module
            .entry_points
            .iter()
            .find(|e| e.name == "pose_vertices")
            .unwrap();
        assert_eq!(entry.workgroup_size, [super::GROUP, 1, 1]);
    }

    #[test]
    fn gpu_posing_matches_the_cpu_per_vertex() {
        let Some(renderer) =
            crate::testing::renderer_or_skip("gpu_posing_matches_the_cpu_per_vertex")
        else {
            return;
        };
        let ctx = renderer.context();
        let Some(skinner) = Skinner::new(&ctx.device, &ctx.downlevel) else {
            panic!("this adapter runs no compute shaders: {}", ctx.adapter);
        };
        let layouts = Layouts::new(&ctx.device);
        let provoking_last = ctx.adapter.backend == format!("{:?}", wgpu::Backend::Gl);
        let cases = [
            ("skin (4) + morph + tangents", case(1, 4, 3, true)),
            ("skin (8), no tangents", case(2, 8, 0, false)),
            ("skin (1) + morph, no tangents", case(3, 1, 2, false)),
            ("morph only + tangents", case(4, 0, 3, true)),
        ];
        for (name, pose) in cases {
            for flat in [false, true] {
                let rest = &pose.mesh.rest;
                let (slot, _) = upload_mesh(
                    &ctx.device,
                    &ctx.queue,
                    &layouts.mesh_storage,
                    provoking_last,
                    rest,
                    0,
                    flat,
                    true,
                );
                let MeshSlot::Ready(mesh) = slot else {
                    panic!("{name}: the rest mesh is invalid");
                };
                let (mut gpu, _) = GpuPose::new(
                    (&ctx.device, &ctx.queue),
                    &skinner,
                    &pose,
                    &mesh,
                    provoking_last,
                )
                .expect("fits the device");
                let mut encoder = ctx.device.create_command_encoder(&Default::default());
                gpu.encode(
                    (&ctx.device, &ctx.queue),
                    &skinner,
                    &pose,
                    &mesh,
                    &mut encoder,
                );
                ctx.queue.submit([encoder.finish()]);

                let want = pose_mesh(&pose.mesh, &pose.inputs);
                let words = read(ctx, &mesh.vertices);
                let f = |i: usize| f32::from_bits(words[i]);
                let v3 = |i: usize| Vec3::new(f(i), f(i + 1), f(i + 2));
                let surface = (mesh.surface_offset / 4) as usize;
                let mut worst = 0.0f32;
                for v in 0..rest.positions.len() {
                    let (p, n) = (v3(6 * v), v3(6 * v + 3));
                    let what = format!("{name}, flat {flat}, vertex {v}");
                    assert!(
                        close(p, want.positions[v]),
                        "{what}: position {p} against {}",
                        want.positions[v]
                    );
                    assert!(
                        close(n, want.normals[v]),
                        "{what}: normal {n} against {}",
                        want.normals[v]
                    );
                    worst = worst.max(
                        (p - want.positions[v]).length() / want.positions[v].length().max(1.0),
                    );
                    if let Some(t) = &want.tangents {
                        let at = surface + 12 * v + 2;
                        let got = Vec4::new(f(at), f(at + 1), f(at + 2), f(at + 3));
                        assert!(
                            close(got.truncate(), t[v].truncate()),
                            "{what}: tangent {got} against {}",
                            t[v]
                        );
                        assert_eq!(got.w, t[v].w, "{what}: handedness");
                    }
                }
                eprintln!("{name}, flat {flat}: worst position error {worst:e} (relative)");
                // The winding, reversed where the skin mirrors a triangle, as on the CPU.
                let indices = read(ctx, &mesh.indices);
                assert_eq!(
                    &indices[..want.indices.len()],
                    &want.indices[..],
                    "{name}: indices"
                );
                if want.indices != rest.indices {
                    eprintln!(
                        "{name}: {} triangles mirrored",
                        want.indices
                            .chunks(3)
                            .zip(rest.indices.chunks(3))
                            .filter(|(a, b)| a != b)
                            .count()
                    );
                }
                if flat {
                    // Face records: the posed centroid and edge cross product.
                    let records = face_records(&want);
                    let at = (mesh.face_offset / 4) as usize;
                    for (t, r) in records.chunks_exact(10).enumerate() {
                        let c = v3(at + 10 * t);
                        let e = v3(at + 10 * t + 3);
                        assert!(
                            close(c, Vec3::from_slice(&r[0..3])),
                            "{name}: centroid of {t}"
                        );
                        assert!(
                            (e - Vec3::from_slice(&r[3..6])).length()
                                <= 1e-4 * Vec3::from_slice(&r[3..6]).length().max(1.0),
                            "{name}: face normal of {t}: {e} against {:?}",
                            &r[3..6]
                        );
                    }
                    // The flat indices: each triangle's corners in the posed winding, with
                    // the rest draw's provoking vertex.
                    let rest_flat =
                        FlatDraw::of(&rest.indices, rest.positions.len(), provoking_last);
                    let got = read(ctx, mesh.flat_indices.as_ref().expect("flat"));
                    let at = if provoking_last { 2 } else { 0 };
                    for (t, (g, w)) in got
                        .chunks_exact(3)
                        .zip(want.indices.chunks_exact(3))
                        .enumerate()
                    {
                        let corners: Vec<u32> =
                            g.iter().map(|&k| rest_flat.map[k as usize][0]).collect();
                        let rotations =
                            [[w[0], w[1], w[2]], [w[1], w[2], w[0]], [w[2], w[0], w[1]]];
                        assert!(
                            rotations.iter().any(|r| r[..] == corners[..]),
                            "{name}: flat triangle {t}"
                        );
                        assert_eq!(
                            g[at],
                            rest_flat.indices[3 * t + at],
                            "{name}: provoking vertex of {t}"
                        );
                    }
                }
            }
        }
    }
}
