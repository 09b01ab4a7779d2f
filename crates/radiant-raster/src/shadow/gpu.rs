//! The GPU side: the shadow atlas and the uniform the lit passes read the maps through.

use super::*;

/// The uniform the lit passes read (`ShadowUniform` in `frame.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct ShadowUniform {
    pub count: [u32; 4],
    pub params: [f32; 4],
    /// The camera's eye the cascades' depths are measured from; w is [`CASCADE_BLEND`].
    pub camera_eye: [f32; 4],
    /// The camera's forward direction.
    pub camera_forward: [f32; 4],
    pub slots: [[u32; 4]; SHADOW_SLOTS],
    pub view_proj: [[f32; 16]; SHADOW_LAYERS],
    pub texel: [[f32; 4]; SHADOW_LAYERS],
    pub tiles: [[f32; 4]; SHADOW_LAYERS],
    /// Per layer, the point its `view_proj` is relative to (the light's position for a
    /// perspective map, the origin for an orthographic one): see `View::from_eye`.
    pub origins: [[f32; 4]; SHADOW_LAYERS],
}

impl ShadowUniform {
    pub(crate) fn of(plan: &ShadowPlan, settings: &ShadowSettings) -> Self {
        let mut u = <Self as bytemuck::Zeroable>::zeroed();
        u.count = [
            plan.slots.len() as u32,
            plan.tile.max(1),
            settings.pcf_taps.clamp(1, 5),
            0,
        ];
        u.params = [settings.normal_offset, 0.0, 0.0, 0.0];
        let (eye, forward) = plan.camera;
        u.camera_eye = eye.extend(CASCADE_BLEND).into();
        u.camera_forward = forward.extend(0.0).into();
        for (k, s) in plan.slots.iter().enumerate() {
            let (kind, count) = s.layers.code();
            u.slots[k] = [s.light, kind, s.first_layer, count];
        }
        // The tiles' rectangles depend on the atlas's size: ShadowMaps::prepare writes them.
        for (i, l) in plan.layers.iter().enumerate() {
            u.view_proj[i] = l.view.from_eye.unwrap_or(l.view.view_proj).to_cols_array();
            u.origins[i] = l.view.eye.extend(1.0).into();
            u.texel[i] = [l.texel, l.perspective as u32 as f32, l.depths.0, l.depths.1];
        }
        u
    }
}

/// The shadow maps on the GPU: one depth atlas (reallocated when a frame needs a larger one),
/// the comparison sampler and the uniform.
pub(crate) struct ShadowMaps {
    texture: wgpu::Texture,
    /// The atlas, as the lit passes sample it and the caster pass renders into it.
    pub view: wgpu::TextureView,
    size: (u32, u32),
    pub sampler: wgpu::Sampler,
    pub uniform: crate::sync::SyncedBuffer,
    /// Bumped whenever the texture is reallocated, so bind groups know to follow.
    pub generation: u64,
}

/// The depth format of the maps.
pub(crate) const SHADOW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

impl ShadowMaps {
    pub(crate) fn new(device: &wgpu::Device) -> Self {
        let (texture, view) = Self::allocate(device, (1, 1));
        Self {
            texture,
            view,
            size: (1, 1),
            sampler: device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("radiant shadow maps"),
                address_mode_u: wgpu::AddressMode::ClampToEdge,
                address_mode_v: wgpu::AddressMode::ClampToEdge,
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                compare: Some(wgpu::CompareFunction::LessEqual),
                ..Default::default()
            }),
            uniform: crate::sync::SyncedBuffer::new(
                device,
                "radiant shadows",
                wgpu::BufferUsages::UNIFORM,
                std::mem::size_of::<ShadowUniform>() as u64,
            ),
            generation: 0,
        }
    }

    fn allocate(
        device: &wgpu::Device,
        (width, height): (u32, u32),
    ) -> (wgpu::Texture, wgpu::TextureView) {
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
        let texture = crate::target::texture_2d(
            device,
            "radiant shadow atlas",
            (width, height),
            SHADOW_FORMAT,
            usage,
            1,
        );
        let view = texture.create_view(&Default::default());
        (texture, view)
    }

    /// Makes the atlas big enough for `plan`'s tiles and writes the uniform; returns the bytes
    /// written. The atlas only grows (a frame with fewer maps uses a corner of it).
    pub(crate) fn prepare(
        &mut self,
        (device, queue): (&wgpu::Device, &wgpu::Queue),
        plan: &ShadowPlan,
        settings: &ShadowSettings,
    ) -> u64 {
        let mut u = ShadowUniform::of(plan, settings);
        if !plan.layers.is_empty() {
            let need = (plan.grid.0 * plan.tile, plan.grid.1 * plan.tile);
            if need.0 > self.size.0 || need.1 > self.size.1 {
                let size = (need.0.max(self.size.0), need.1.max(self.size.1));
                let (t, v) = Self::allocate(device, size);
                self.texture = t;
                self.view = v;
                self.size = size;
                self.generation += 1;
            }
            // The tiles' rectangles in the atlas's UV units.
            for (i, tile) in u.tiles.iter_mut().enumerate().take(plan.layers.len()) {
                let (x, y) = plan.tile_origin(i);
                *tile = [
                    x as f32 / self.size.0 as f32,
                    y as f32 / self.size.1 as f32,
                    plan.tile as f32 / self.size.0 as f32,
                    plan.tile as f32 / self.size.1 as f32,
                ];
            }
        }
        self.uniform.sync(device, queue, bytemuck::bytes_of(&u))
    }
}
