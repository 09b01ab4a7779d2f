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
    pub indices: wgpu::Buffer,
    pub index_count: u32,
    /// Triangles, lines or points.
    pub topology: radiant_scene::Topology,
    pub sphere: BoundingSphere,
    /// The flat pass's view of the mesh: vertices and indices as storage buffers.
    pub storage_group: wgpu::BindGroup,
    /// Whether the flat pass's face records were made (only for a mesh that some entity draws
    /// flat; the others bind a record of zeros).
    pub faces: bool,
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

/// Floats per face record of the flat pass (`flat.wgsl`'s `FACE_WORDS`).
pub(crate) const FACE_WORDS: usize = 10;

/// Per triangle of a triangle mesh, what the flat pass shades it with: the centroid and the
/// edges' cross product (object space; the pass maps them to world space with the model and
/// normal matrices), and the centroid's uvs in both sets. A line or point mesh gets one
/// record of zeros, so that the binding is never empty.
fn face_records(mesh: &Mesh) -> Vec<f32> {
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

/// Validates `mesh` and uploads it. Returns the slot and the bytes uploaded.
pub(crate) fn upload_mesh(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    storage_layout: &wgpu::BindGroupLayout,
    separate_index_storage: bool,
    mesh: &Mesh,
    generation: u64,
    faces: bool,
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
    let records = if faces {
        face_records(mesh)
    } else {
        vec![0.0; FACE_WORDS]
    };
    let face_bytes: &[u8] = bytemuck::cast_slice(&records);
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
    let vertices = create(
        "radiant vertices",
        wgpu::BufferUsages::VERTEX | storage,
        &stream,
    );
    let (indices, index_storage, extra) = if separate_index_storage {
        let i = create("radiant indices", wgpu::BufferUsages::INDEX, index_bytes);
        let s = create("radiant index storage", storage, index_bytes);
        (i, Some(s), index_bytes.len() as u64)
    } else {
        (
            create(
                "radiant indices",
                wgpu::BufferUsages::INDEX | storage,
                index_bytes,
            ),
            None,
            0,
        )
    };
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
                resource: index_storage
                    .as_ref()
                    .unwrap_or(&indices)
                    .as_entire_binding(),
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
        + extra;
    (
        MeshSlot::Ready(GpuMesh {
            generation,
            vertices,
            surface_offset,
            vertex_bytes: vertex_bytes.len() as u64,
            indices,
            index_count: mesh.indices.len() as u32,
            topology: mesh.topology,
            sphere: mesh.bounding_sphere(),
            storage_group,
            faces,
        }),
        bytes,
    )
}
