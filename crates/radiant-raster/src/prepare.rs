//! Stage 2, *prepare*: the frame data on the GPU. Meshes are uploaded once per asset
//! generation; views, lights, materials and instances are written only in the blocks that
//! changed (see [`SyncedBuffer`]).

use std::collections::HashMap;

use radiant_scene::pose::PoseInputs;
use radiant_scene::{Aabb, BoundingSphere, DrawnPose, Handle, Mesh, RenderAssets};

use crate::environment::GpuEnvironment;
use crate::extract::{DrawItem, FrameData, Problems, TableLayout};
use crate::layout::{FrameUniform, INSTANCE_STRIDE, InstanceData};
use crate::passes::Layouts;
use crate::shadow::ShadowMaps;
use crate::skin::{GpuPose, PoseKey, Skinner};
use crate::stats::{Problem, Uploads};
use crate::sync::{GpuMesh, MeshSlot, SyncedBuffer, has_flat_draw, upload_mesh};

/// The generation of a posed copy in [`MeshCache`]'s slots.
const POSED: u64 = u64::MAX;

/// The sphere around a box (empty: a negative radius, which culls everything).
fn sphere_of(b: Aabb) -> BoundingSphere {
    if b.is_empty() {
        return BoundingSphere {
            center: glam::Vec3::ZERO,
            radius: -1.0,
        };
    }
    BoundingSphere {
        center: b.center(),
        radius: (b.max - b.min).length() * 0.5,
    }
}

/// The GPU copies of every mesh drawn so far, by handle.
pub(crate) struct MeshCache {
    slots: HashMap<Handle<Mesh>, MeshSlot>,
    /// The posed meshes' GPU posing state, by their posed handle (whose slot in `slots` is
    /// the posed copy the passes draw).
    poses: HashMap<Handle<Mesh>, PoseSlot>,
    /// The posing pipelines, where the device runs compute shaders.
    skinner: Option<Skinner>,
    /// Whether to pose on the GPU where it can (see [`MeshCache::set_gpu_posing`]).
    gpu_posing: bool,
    /// Whether flat interpolation takes the last vertex of a triangle (GL), not the first.
    provoking_last: bool,
}

/// A posed mesh's posing: what its copy was made from, its GPU side (none: it is posed on
/// the CPU and uploaded), and the inputs it was last posed by.
pub(crate) struct PoseSlot {
    key: PoseKey,
    gpu: Option<GpuPose>,
    last: Option<PoseInputs>,
}

impl MeshCache {
    pub(crate) fn new(
        device: &wgpu::Device,
        downlevel: &wgpu::DownlevelCapabilities,
        provoking_last: bool,
        gpu_posing: bool,
    ) -> Self {
        Self {
            slots: HashMap::new(),
            poses: HashMap::new(),
            skinner: Skinner::new(device, downlevel),
            gpu_posing,
            provoking_last,
        }
    }

    /// Whether posed meshes are posed on the GPU.
    pub(crate) fn poses_on_gpu(&self) -> bool {
        self.skinner.is_some() && self.gpu_posing
    }

    /// Poses on the GPU (where the device can) or on the CPU; returns whether posing is on
    /// the GPU now. Every posed mesh is posed anew the next frame.
    pub(crate) fn set_gpu_posing(&mut self, on: bool) -> bool {
        if on != self.gpu_posing {
            self.gpu_posing = on;
            for (h, _) in self.poses.drain() {
                self.slots.remove(&h);
            }
        }
        self.poses_on_gpu()
    }

    /// Uploads the meshes of `items` that are new or changed, forgets those that left the
    /// store, poses the posed ones whose pose changed (`poses`: the draw list's), and names
    /// each item whose mesh failed validation.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn prepare(
        &mut self,
        (device, queue): (&wgpu::Device, &wgpu::Queue),
        layouts: &Layouts,
        assets: &impl RenderAssets,
        items: &[DrawItem],
        poses: &[DrawnPose],
        uploads: &mut Uploads,
        problems: &mut Problems,
    ) {
        self.slots.retain(|h, _| assets.meshes().contains(*h));
        self.poses.retain(|h, _| assets.meshes().contains(*h));
        let drawn_flat: std::collections::HashSet<Handle<Mesh>> = items
            .iter()
            .filter(|i| i.model == crate::passes::RasterModel::Flat)
            .map(|i| i.mesh)
            .collect();
        let mut encoder = None;
        for item in items {
            if let Some(pose) = item.pose.and_then(|i| poses.get(i as usize)) {
                let flat = drawn_flat.contains(&item.mesh) && has_flat_draw(&pose.mesh.rest);
                self.prepare_posed(
                    (device, queue),
                    layouts,
                    item.mesh,
                    pose,
                    flat,
                    &mut encoder,
                    uploads,
                );
            } else {
                self.prepare_mesh(
                    (device, queue),
                    layouts,
                    assets,
                    item.mesh,
                    &drawn_flat,
                    uploads,
                );
            }
            if let Some(MeshSlot::Invalid { error, .. }) = self.slots.get(&item.mesh) {
                problems.add(Problem::InvalidMesh {
                    mesh: item.mesh,
                    error: error.clone(),
                });
            }
        }
        if let Some(encoder) = encoder {
            queue.submit([encoder.finish()]);
        }
    }

    /// Uploads mesh `h` from the store if it is new or changed.
    fn prepare_mesh(
        &mut self,
        (device, queue): (&wgpu::Device, &wgpu::Queue),
        layouts: &Layouts,
        assets: &impl RenderAssets,
        h: Handle<Mesh>,
        drawn_flat: &std::collections::HashSet<Handle<Mesh>>,
        uploads: &mut Uploads,
    ) {
        let Some(mesh) = assets.meshes().get(h) else {
            return;
        };
        let generation = assets.meshes().generation(h).unwrap_or(0);
        // The flat pass's face records are made for the meshes it draws: a mesh first
        // drawn another way is uploaded again, with them, when an entity draws it flat.
        let flat = drawn_flat.contains(&h) && has_flat_draw(mesh);
        if self.slots.get(&h).is_none_or(|s| {
            s.generation() != generation
                || (flat && matches!(s, MeshSlot::Ready(m) if m.flat_indices.is_none()))
        }) {
            let (slot, bytes) = upload_mesh(
                device,
                queue,
                &layouts.mesh_storage,
                self.provoking_last,
                mesh,
                generation,
                flat,
                false,
            );
            if bytes > 0 {
                uploads.mesh_bytes += bytes;
                uploads.meshes += 1;
            }
            self.slots.insert(h, slot);
            // A posed mesh drawn unposed now (its pose components gone) is posed anew if it
            // is posed again.
            self.poses.remove(&h);
        }
    }

    /// Makes posed mesh `h`'s copy show `pose`: uploads its rest mesh and statics when they
    /// are new (or it is first drawn flat), then, where the pose changed, poses it on the
    /// GPU (encoding into `encoder`) or on the CPU; and bounds it by the pose.
    #[allow(clippy::too_many_arguments)]
    fn prepare_posed(
        &mut self,
        (device, queue): (&wgpu::Device, &wgpu::Queue),
        layouts: &Layouts,
        h: Handle<Mesh>,
        pose: &DrawnPose,
        flat: bool,
        encoder: &mut Option<wgpu::CommandEncoder>,
        uploads: &mut Uploads,
    ) {
        // A posed copy's generation is no store generation, so that the plain path uploads
        // the store's mesh over it if the entity is drawn unposed.
        let upload = |mesh: &Mesh, posable| {
            upload_mesh(
                device,
                queue,
                &layouts.mesh_storage,
                self.provoking_last,
                mesh,
                POSED,
                flat,
                posable,
            )
        };
        if self
            .poses
            .get(&h)
            .is_none_or(|p| !p.key.matches(pose, flat))
        {
            let (slot, mut bytes) = upload(&pose.mesh.rest, true);
            let skinner = self.skinner.as_ref().filter(|_| self.gpu_posing);
            let gpu = match (&slot, skinner) {
                (MeshSlot::Ready(m), Some(skinner)) => {
                    GpuPose::new((device, queue), skinner, pose, m, self.provoking_last).map(
                        |(g, statics)| {
                            bytes += statics;
                            g
                        },
                    )
                }
                _ => None,
            };
            uploads.mesh_bytes += bytes;
            uploads.meshes += 1;
            self.slots.insert(h, slot);
            let key = PoseKey::of(pose, flat);
            self.poses.insert(
                h,
                PoseSlot {
                    key,
                    gpu,
                    last: None,
                },
            );
        }
        let Some(p) = self.poses.get_mut(&h) else {
            return;
        };
        if p.last.as_ref() != Some(&pose.inputs) {
            match (&mut p.gpu, &self.skinner, self.slots.get(&h)) {
                (Some(gpu), Some(skinner), Some(MeshSlot::Ready(mesh))) => {
                    let encoder = encoder.get_or_insert_with(|| {
                        device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                            label: Some("radiant posing"),
                        })
                    });
                    uploads.pose_bytes += gpu.encode((device, queue), skinner, pose, mesh, encoder);
                    uploads.posed_on_gpu += 1;
                }
                (None, _, Some(MeshSlot::Ready(_))) => {
                    let posed = radiant_scene::pose::pose_mesh(&pose.mesh, &pose.inputs);
                    let (slot, bytes) = upload(&posed, false);
                    uploads.mesh_bytes += bytes;
                    uploads.meshes += 1;
                    self.slots.insert(h, slot);
                }
                _ => {}
            }
            p.last = Some(pose.inputs.clone());
        }
        if let Some(MeshSlot::Ready(m)) = self.slots.get_mut(&h) {
            m.sphere = sphere_of(pose.mesh.bounds.posed(&pose.inputs));
        }
    }

    /// The mesh on the GPU, if it is there and valid.
    pub(crate) fn ready(&self, mesh: Handle<Mesh>) -> Option<&GpuMesh> {
        match self.slots.get(&mesh)? {
            MeshSlot::Ready(m) => Some(m),
            MeshSlot::Invalid { .. } => None,
        }
    }
}

/// The per-frame buffers and the bind group over them.
pub(crate) struct FrameBuffers {
    /// One [`FrameUniform`] per view, `view_stride` bytes apart.
    views: SyncedBuffer,
    view_stride: u64,
    lights: SyncedBuffer,
    materials: SyncedBuffer,
    /// The shading tables (`rd_tables`): radiant-shading's
    /// [`AmbientTable`](radiant_shading::AmbientTable), then the measured BRDFs, written when
    /// the [`TableLayout`] changes.
    tables: SyncedBuffer,
    tables_layout: Option<TableLayout>,
    pub instances: SyncedBuffer,
    group: Option<(wgpu::BindGroup, [u64; 7])>,
    caster_group: Option<(wgpu::BindGroup, [u64; 2])>,
}

impl FrameBuffers {
    pub(crate) fn new(device: &wgpu::Device) -> Self {
        let size = std::mem::size_of::<FrameUniform>() as u64;
        let align = device.limits().min_uniform_buffer_offset_alignment as u64;
        let storage = wgpu::BufferUsages::STORAGE;
        Self {
            views: SyncedBuffer::new(device, "radiant views", wgpu::BufferUsages::UNIFORM, size),
            view_stride: size.next_multiple_of(align.max(1)),
            lights: SyncedBuffer::new(
                device,
                "radiant lights",
                storage,
                (radiant_shading::LIGHT_WORDS * 4) as u64,
            ),
            materials: SyncedBuffer::new(
                device,
                "radiant materials",
                storage,
                (radiant_shading::MATERIAL_WORDS * 4) as u64,
            ),
            tables: SyncedBuffer::new(
                device,
                "radiant shading tables",
                storage,
                (TableLayout::black() as u64 + 1) * 4,
            ),
            tables_layout: None,
            instances: SyncedBuffer::new(
                device,
                "radiant instances",
                wgpu::BufferUsages::VERTEX,
                INSTANCE_STRIDE,
            ),
            group: None,
            caster_group: None,
        }
    }

    /// Writes the views, lights and materials of `frame`, and makes the bind group follow any
    /// buffer that was reallocated.
    pub(crate) fn prepare(
        &mut self,
        (device, queue): (&wgpu::Device, &wgpu::Queue),
        layouts: &Layouts,
        frame: &FrameData,
        assets: &impl RenderAssets,
        (shadows, environment): (&ShadowMaps, &GpuEnvironment),
        uploads: &mut Uploads,
    ) {
        if self.tables_layout.as_ref() != Some(&frame.tables) {
            let words = frame.tables.words(assets);
            uploads.table_bytes = self
                .tables
                .sync(device, queue, bytemuck::cast_slice(&words));
            self.tables_layout = Some(frame.tables.clone());
        }
        let mut view_bytes = Vec::new();
        for (i, view) in frame.views.iter().enumerate() {
            if i > 0 {
                view_bytes.resize(i * self.view_stride as usize, 0);
            }
            view_bytes.extend_from_slice(bytemuck::bytes_of(&view.uniform(&frame.lights)));
        }
        uploads.frame_bytes = self.views.sync(device, queue, &view_bytes);
        uploads.light_bytes =
            self.lights
                .sync(device, queue, bytemuck::cast_slice(&frame.lights.words));
        uploads.material_bytes =
            self.materials
                .sync(device, queue, bytemuck::cast_slice(&frame.material_words));
        let generations = [
            self.views.generation,
            self.lights.generation,
            self.materials.generation,
            self.tables.generation,
            shadows.uniform.generation,
            shadows.generation,
            environment.generation,
        ];
        let view_binding = || {
            wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: &self.views.buffer,
                offset: 0,
                size: wgpu::BufferSize::new(std::mem::size_of::<FrameUniform>() as u64),
            })
        };
        let entry = |binding, resource| wgpu::BindGroupEntry { binding, resource };
        let caster_generations = [self.views.generation, self.materials.generation];
        if self
            .caster_group
            .as_ref()
            .is_none_or(|(_, g)| *g != caster_generations)
        {
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("radiant shadow casters"),
                layout: &layouts.caster,
                entries: &[
                    entry(0, view_binding()),
                    entry(2, self.materials.buffer.as_entire_binding()),
                ],
            });
            self.caster_group = Some((group, caster_generations));
        }
        if self.group.as_ref().is_none_or(|(_, g)| *g != generations) {
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("radiant frame"),
                layout: &layouts.frame,
                entries: &[
                    entry(0, view_binding()),
                    entry(1, self.lights.buffer.as_entire_binding()),
                    entry(2, self.materials.buffer.as_entire_binding()),
                    entry(3, self.tables.buffer.as_entire_binding()),
                    entry(4, shadows.uniform.buffer.as_entire_binding()),
                    entry(5, wgpu::BindingResource::TextureView(&shadows.view)),
                    entry(6, wgpu::BindingResource::Sampler(&shadows.sampler)),
                    entry(7, wgpu::BindingResource::TextureView(&environment.specular)),
                    entry(
                        8,
                        wgpu::BindingResource::TextureView(&environment.irradiance),
                    ),
                    entry(9, wgpu::BindingResource::Sampler(&environment.sampler)),
                ],
            });
            self.group = Some((group, generations));
        }
    }

    /// Writes the instances the views queued; returns the bytes written.
    pub(crate) fn upload_instances(
        &mut self,
        (device, queue): (&wgpu::Device, &wgpu::Queue),
        instances: &[InstanceData],
    ) -> u64 {
        if instances.is_empty() {
            // A vertex buffer may not be empty.
            let none = <InstanceData as bytemuck::Zeroable>::zeroed();
            return self
                .instances
                .sync(device, queue, bytemuck::bytes_of(&none));
        }
        self.instances
            .sync(device, queue, bytemuck::cast_slice(instances))
    }

    /// The bind group of group 0 and the dynamic offset of view `index`'s uniform in it.
    /// The shadow casters' group 0 and the dynamic offset of view `index`.
    pub(crate) fn caster_group(&self, index: usize) -> (&wgpu::BindGroup, u32) {
        let (group, _) = self
            .caster_group
            .as_ref()
            .expect("FrameBuffers::prepare runs before any pass is encoded");
        (group, (index as u64 * self.view_stride) as u32)
    }

    pub(crate) fn group(&self, index: usize) -> (&wgpu::BindGroup, u32) {
        let (group, _) = self
            .group
            .as_ref()
            .expect("FrameBuffers::prepare runs before any pass is encoded");
        (group, (index as u64 * self.view_stride) as u32)
    }
}
