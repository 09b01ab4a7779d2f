//! Keeping GPU buffers in step with the world, uploading only what changed.

use radiant_scene::{BoundingSphere, Mesh, MeshError};

use crate::layout::{GpuSurface, GpuVertex};

/// A GPU buffer with a CPU shadow copy of its contents. [`sync`](Self::sync) writes only the
/// 256-byte blocks that differ from the shadow, so an unchanged frame writes nothing.
pub(crate) struct SyncedBuffer {
    pub buffer: wgpu::Buffer,
    capacity: u64,
    shadow: Vec<u8>,
    usage: wgpu::BufferUsages,
    label: &'static str,
    /// Bumped whenever the buffer is reallocated, so bind groups know to follow.
    pub generation: u64,
}

const BLOCK: usize = 256;

impl SyncedBuffer {
    pub fn new(
        device: &wgpu::Device,
        label: &'static str,
        usage: wgpu::BufferUsages,
        min_size: u64,
    ) -> Self {
        let usage = usage | wgpu::BufferUsages::COPY_DST;
        let capacity = min_size.max(16).next_multiple_of(16);
        Self {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: capacity,
                usage,
                mapped_at_creation: false,
            }),
            capacity,
            shadow: Vec::new(),
            usage,
            label,
            generation: 0,
        }
    }

    /// Makes the buffer hold `data` (a whole number of 4-byte words) and returns the number of
    /// bytes written to the GPU.
    pub fn sync(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &[u8]) -> u64 {
        debug_assert!(data.len().is_multiple_of(4));
        if data.len() as u64 > self.capacity {
            self.capacity = (data.len() as u64).next_power_of_two().max(256);
            self.buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size: self.capacity,
                usage: self.usage,
                mapped_at_creation: false,
            });
            self.generation += 1;
            queue.write_buffer(&self.buffer, 0, data);
            self.shadow = data.to_vec();
            return data.len() as u64;
        }
        let mut written = 0u64;
        let mut start = 0;
        while start < data.len() {
            let end = (start + BLOCK).min(data.len());
            if self.shadow.get(start..end) != Some(&data[start..end]) {
                // Extend the run over following changed blocks, then write it at once.
                let mut run_end = end;
                while run_end < data.len() {
                    let next = (run_end + BLOCK).min(data.len());
                    if self.shadow.get(run_end..next) == Some(&data[run_end..next]) {
                        break;
                    }
                    run_end = next;
                }
                queue.write_buffer(&self.buffer, start as u64, &data[start..run_end]);
                written += (run_end - start) as u64;
                start = run_end;
            } else {
                start = end;
            }
        }
        self.shadow.clear();
        self.shadow.extend_from_slice(data);
        written
    }
}

/// A mesh on the GPU.
pub(crate) struct GpuMesh {
    pub generation: u64,
    /// Both vertex streams in one buffer: positions and normals ([`GpuVertex`]) from 0 to
    /// `surface_offset`, then UVs and tangents ([`GpuSurface`]), the stream texture mapping
    /// binds. One allocation per mesh keeps a mesh's vertex data together.
    pub vertices: wgpu::Buffer,
    /// Where the second stream starts, in bytes: the first stream's length, rounded up to
    /// the device's storage offset alignment so that the flat pass can bind it.
    pub surface_offset: u64,
    /// The first stream's length in bytes.
    pub vertex_bytes: u64,
    /// Where the flat pass's face records start, in bytes.
    pub face_offset: u64,
    pub indices: wgpu::Buffer,
    pub index_count: u32,
    /// Triangles, lines or points.
    pub topology: radiant_scene::Topology,
    pub sphere: BoundingSphere,
    /// The flat pass's view of the mesh: vertices, the flat vertex map, surfaces and face
    /// records as storage buffers.
    pub storage_group: wgpu::BindGroup,
    /// The flat pass's index buffer ([`FlatDraw`]), for a mesh that some entity draws flat
    /// (the others bind a record of zeros and have none).
    pub flat_indices: Option<wgpu::Buffer>,
    /// The flat draw's vertices (about one a triangle; 0 without a flat draw).
    pub flat_vertices: u32,
}

/// The state of one mesh handle on the GPU side.
pub(crate) enum MeshSlot {
    Ready(GpuMesh),
    /// The mesh at this generation failed validation; it is not drawn until it changes.
    Invalid {
        generation: u64,
        error: MeshError,
    },
}

impl MeshSlot {
    pub fn generation(&self) -> u64 {
        match self {
            MeshSlot::Ready(m) => m.generation,
            MeshSlot::Invalid { generation, .. } => *generation,
        }
    }
}

/// The flat pass's indexed draw. Flat interpolation takes a triangle's values from its
/// provoking vertex, so each triangle gets a vertex of its own there: an original vertex that
/// no earlier triangle took, or a new copy of one. The triangle's corners are rotated (its
/// winding kept) to put that vertex first, or last where the backend's provoking vertex is the
/// last (GL). Its other corners are shared, so the vertex stage runs about once a vertex, not
/// three times a triangle.
#[derive(Debug, PartialEq)]
pub(crate) struct FlatDraw {
    /// The triangles, over the vertices of `map`.
    pub indices: Vec<u32>,
    /// Per flat vertex: the original vertex it reads, and the triangle it is provoking for
    /// (meaningless where it provokes none).
    pub map: Vec<[u32; 2]>,
}

impl FlatDraw {
    pub(crate) fn of(indices: &[u32], vertex_count: usize, provoking_last: bool) -> Self {
        let mut map: Vec<[u32; 2]> = (0..vertex_count as u32).map(|v| [v, 0]).collect();
        let mut owned = vec![false; vertex_count];
        let mut out = Vec::with_capacity(indices.len());
        let at = if provoking_last { 2 } else { 0 };
        for (face, t) in indices.chunks_exact(3).enumerate() {
            let mut corners = [t[0], t[1], t[2]];
            let k = match (0..3).find(|&k| !owned[corners[k] as usize]) {
                Some(k) => {
                    owned[corners[k] as usize] = true;
                    map[corners[k] as usize][1] = face as u32;
                    k
                }
                None => {
                    map.push([corners[0], face as u32]);
                    corners[0] = map.len() as u32 - 1;
                    0
                }
            };
            out.extend((0..3).map(|j| corners[(k + 3 - at + j) % 3]));
        }
        Self { indices: out, map }
    }
}

/// Whether `mesh` can have a flat draw: only triangles do (lines and points are drawn unlit
/// whatever the entity's shading).
pub(crate) fn has_flat_draw(mesh: &Mesh) -> bool {
    mesh.topology == radiant_scene::Topology::Triangles
}

/// Floats per face record of the flat pass (`flat.wgsl`'s `FACE_WORDS`).
pub(crate) const FACE_WORDS: usize = 10;

/// Per triangle of a triangle mesh, what the flat pass shades it with: the centroid and the
/// edges' cross product (object space; the pass maps them to world space with the model and
/// normal matrices), and the centroid's uvs in both sets. A line or point mesh gets one
/// record of zeros, so that the binding is never empty.
pub(crate) fn face_records(mesh: &Mesh) -> Vec<f32> {
    if mesh.topology != radiant_scene::Topology::Triangles || mesh.indices.len() < 3 {
        return vec![0.0; FACE_WORDS];
    }
    let uv = |set: &[glam::Vec2], i: usize| set.get(i).copied().unwrap_or(glam::Vec2::ZERO);
    mesh.indices
        .chunks_exact(3)
        .flat_map(|t| {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
            let [p0, p1, p2] = [a, b, c].map(|i| mesh.positions[i]);
            let centroid = (p0 + p1 + p2) / 3.0;
            let normal = (p1 - p0).cross(p2 - p0);
            let uv0 = (uv(&mesh.uvs, a) + uv(&mesh.uvs, b) + uv(&mesh.uvs, c)) / 3.0;
            let uv1 = (uv(&mesh.uvs1, a) + uv(&mesh.uvs1, b) + uv(&mesh.uvs1, c)) / 3.0;
            [
                centroid.x, centroid.y, centroid.z, normal.x, normal.y, normal.z, uv0.x, uv0.y,
                uv1.x, uv1.y,
            ]
        })
        .collect()
}

/// Validates `mesh` and uploads it. Returns the slot and the bytes uploaded. A `posable`
/// mesh's index buffers can be written by the posing shader ([`crate::skin`]) too.
#[allow(clippy::too_many_arguments)]
pub(crate) fn upload_mesh(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    storage_layout: &wgpu::BindGroupLayout,
    provoking_last: bool,
    mesh: &Mesh,
    generation: u64,
    faces: bool,
    posable: bool,
) -> (MeshSlot, u64) {
    if let Err(e) = mesh.validate() {
        return (
            MeshSlot::Invalid {
                generation,
                error: e,
            },
            0,
        );
    }
    let vertices: Vec<GpuVertex> = (0..mesh.positions.len())
        .map(|i| GpuVertex::of(mesh, i))
        .collect();
    let vertex_bytes: &[u8] = bytemuck::cast_slice(&vertices);
    let surfaces: Vec<GpuSurface> = (0..mesh.positions.len())
        .map(|i| GpuSurface::of(mesh, i))
        .collect();
    let surface_bytes: &[u8] = bytemuck::cast_slice(&surfaces);
    let faces = faces && has_flat_draw(mesh);
    let (records, flat) = if faces {
        let flat = FlatDraw::of(&mesh.indices, mesh.positions.len(), provoking_last);
        (face_records(mesh), flat)
    } else {
        let none = FlatDraw {
            indices: Vec::new(),
            map: vec![[0, 0]],
        };
        (vec![0.0; FACE_WORDS], none)
    };
    let face_bytes: &[u8] = bytemuck::cast_slice(&records);
    let map_bytes: &[u8] = bytemuck::cast_slice(&flat.map);
    let index_bytes: &[u8] = bytemuck::cast_slice(&mesh.indices);
    let create = |label, usage, bytes: &[u8]| {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: (bytes.len() as u64).next_multiple_of(4).max(4),
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        queue.write_buffer(&buffer, 0, bytes);
        buffer
    };
    let storage = wgpu::BufferUsages::STORAGE;
    // The surfaces start at an offset the flat pass can bind as storage.
    let align = device.limits().min_storage_buffer_offset_alignment.max(4) as usize;
    let surface_offset = vertex_bytes.len().next_multiple_of(align) as u64;
    let mut stream = vertex_bytes.to_vec();
    stream.resize(surface_offset as usize, 0);
    stream.extend_from_slice(surface_bytes);
    // Then the flat pass's face records, at an offset it can bind too.
    let face_offset = stream.len().next_multiple_of(align) as u64;
    stream.resize(face_offset as usize, 0);
    stream.extend_from_slice(face_bytes);
    // A posed copy may also be read back (to check it against the CPU's pose).
    let posed = if posable {
        storage | wgpu::BufferUsages::COPY_SRC
    } else {
        wgpu::BufferUsages::empty()
    };
    let vertices = create(
        "radiant vertices",
        wgpu::BufferUsages::VERTEX | storage | posed,
        &stream,
    );
    let index_usage = wgpu::BufferUsages::INDEX | posed;
    let indices = create("radiant indices", index_usage, index_bytes);
    let flat_index_bytes: &[u8] = bytemuck::cast_slice(&flat.indices);
    let flat_indices = faces.then(|| create("radiant flat indices", index_usage, flat_index_bytes));
    let map = create("radiant flat vertex map", storage, map_bytes);
    let storage_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("radiant mesh storage"),
        layout: storage_layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &vertices,
                    offset: 0,
                    size: wgpu::BufferSize::new(vertex_bytes.len() as u64),
                }),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &vertices,
                    offset: surface_offset,
                    size: wgpu::BufferSize::new(surface_bytes.len() as u64),
                }),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: map.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &vertices,
                    offset: face_offset,
                    size: wgpu::BufferSize::new(face_bytes.len() as u64),
                }),
            },
        ],
    });
    let bytes = vertex_bytes.len() as u64
        + surface_bytes.len() as u64
        + face_bytes.len() as u64
        + index_bytes.len() as u64
        + flat_index_bytes.len() as u64
        + map_bytes.len() as u64;
    (
        MeshSlot::Ready(GpuMesh {
            generation,
            vertices,
            surface_offset,
            vertex_bytes: vertex_bytes.len() as u64,
            face_offset,
            indices,
            index_count: mesh.indices.len() as u32,
            topology: mesh.topology,
            sphere: mesh.bounding_sphere(),
            storage_group,
            flat_vertices: if faces { flat.map.len() as u32 } else { 0 },
            flat_indices,
        }),
        bytes,
    )
}

#[cfg(test)]
mod flat_draw_tests {
    use super::FlatDraw;

    /// Each triangle keeps its corners and winding (a rotation of them), and its provoking
    /// corner is a vertex provoking for it alone; the vertex count stays near the triangle
    /// count, not three times it.
    #[test]
    fn every_triangle_gets_a_provoking_vertex_of_its_own() {
        let mesh = radiant_scene::Mesh::icosphere(1.0, 2);
        let triangles = mesh.indices.len() / 3;
        for provoking_last in [false, true] {
            let d = FlatDraw::of(&mesh.indices, mesh.positions.len(), provoking_last);
            assert_eq!(d.indices.len(), mesh.indices.len());
            let at = if provoking_last { 2 } else { 0 };
            let mut provoking = std::collections::HashSet::new();
            for (f, (t, o)) in mesh
                .indices
                .chunks_exact(3)
                .zip(d.indices.chunks_exact(3))
                .enumerate()
            {
                let src: Vec<u32> = o.iter().map(|&v| d.map[v as usize][0]).collect();
                let rotations = [[t[0], t[1], t[2]], [t[1], t[2], t[0]], [t[2], t[0], t[1]]];
                assert!(rotations.iter().any(|r| r[..] == src[..]), "triangle {f}");
                let p = o[at] as usize;
                assert_eq!(d.map[p][1] as usize, f);
                assert!(provoking.insert(p), "vertex {p} provokes two triangles");
            }
            // Every vertex that provokes none is one too many: a closed mesh has about half as
            // many vertices as triangles, so some are copied, and a few stay unused as
            // provoking vertices.
            println!("{} flat vertices for {triangles} triangles", d.map.len());
            assert!(d.map.len() <= triangles + mesh.positions.len() / 8);
        }
    }
}
