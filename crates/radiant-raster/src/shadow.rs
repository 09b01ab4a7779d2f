//! Shadow maps: which lights get one this frame, the views they are rendered from, the casters
//! each draws, and the GPU resources the lit passes read them from.
//!
//! A shadowed light gets one layer of a `Depth32Float` texture array: a spot light of
//! half-angle up to [`WIDEST_SPOT_MAP`] a perspective map fitted to its cone, a directional
//! light an orthographic map fitted to the visible receivers. Point lights (and wider spots)
//! would need a cube of six layers; the shaders can read one (`cube_face`), but the planner
//! gives none yet (see [`MAX_SHADOWED_LIGHTS`]). Each layer is one more view through the frame's stages:
//! its casters are culled against its frustum and drawn depth-only. The lit passes look the
//! layers up per fragment (`frame.wgsl`'s `slot_visibility`), with a normal offset and PCF.

use std::ops::Range;

use glam::Vec3;
use glam::camera::rh::proj::directx;
use glam::camera::rh::view::look_to_mat4;
use radiant_scene::mesh::BoundingSphere;
use radiant_scene::{Handle, LightSet, Mesh, WorldLight};

use crate::extract::{DrawItem, View};
use crate::layout::InstanceData;
use crate::maps::MapsKey;
use crate::passes::Coverage;
use crate::prepare::MeshCache;

/// Shadow slots the shaders have room for (`SHADOW_SLOTS` in `frame.wgsl`): each needs its
/// own interpolated colour in the Gouraud pass, and a stage passes at most 15 varyings.
pub(crate) const SHADOW_SLOTS: usize = 4;
/// Layers the shaders' uniform describes (`SHADOW_LAYERS`): six for each slot.
pub(crate) const SHADOW_LAYERS: usize = 6 * SHADOW_SLOTS;
/// The most lights with shadow maps in one frame, for now: one. Maps in layers past the
/// first of the array read back wrong on the GL backend (every texel in shadow), so a second
/// light, and a point light's cube, wait for an atlas in one layer.
pub const MAX_SHADOWED_LIGHTS: usize = 1;
/// The widest spot light (half-angle, radians) that gets a perspective map; a wider one would
/// need a cube (a single map's texels spread too thin near its edge), as point lights do.
pub const WIDEST_SPOT_MAP: f32 = 60.0 * std::f32::consts::PI / 180.0;

/// How the raster passes shadow lights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowSettings {
    /// Render shadow maps at all. With `false` (the default, while point lights and several
    /// shadowed lights are not done) no light casts shadows in the raster passes.
    pub enabled: bool,
    /// Width and height of every map, texels.
    pub resolution: u32,
    /// The most lights with maps ([`MAX_SHADOWED_LIGHTS`] at most): the ones that light the
    /// visible receivers most. The others are unshadowed, and counted in
    /// [`ShadowStats::lights_over_budget`].
    pub max_lights: u32,
    /// Radius of the PCF kernel, texels: `(2r + 1)²` bilinear comparison taps.
    pub pcf_radius: u32,
    /// How far a receiver's lookup moves along its normal, in texels of the map at the point,
    /// at grazing light (scaled by the sine of the light's angle to the normal).
    pub normal_offset: f32,
    /// The casters' slope-scaled depth bias (wgpu's `slope_scale`).
    pub slope_bias: f32,
}

impl Default for ShadowSettings {
    fn default() -> Self {
        Self {
            enabled: false,
            resolution: 2048,
            max_lights: MAX_SHADOWED_LIGHTS as u32,
            pcf_radius: 1,
            normal_offset: 2.0,
            slope_bias: 3.0,
        }
    }
}

/// What the shadow stage did in one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ShadowStats {
    /// Lights given shadow maps.
    pub lights_mapped: u32,
    /// Shadow-casting lights left unshadowed because more than
    /// [`ShadowSettings::max_lights`] reach a visible receiver (the least important ones).
    pub lights_over_budget: u32,
    /// Shadow-casting lights that reach no visible receiver, so need no map.
    pub lights_unreached: u32,
    /// Shadow-casting lights that would need a cube (point lights, spot lights wider than
    /// [`WIDEST_SPOT_MAP`]): not shadowed yet.
    pub lights_needing_cubes: u32,
    /// Maps rendered (one per spot or directional light).
    pub maps_rendered: u32,
    /// Instanced caster draws, over all maps.
    pub caster_draws: u32,
}

/// A bounding sphere in world space.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sphere {
    pub center: Vec3,
    pub radius: f32,
}

impl Sphere {
    fn of(s: BoundingSphere) -> Option<Self> {
        (s.radius >= 0.0 && s.center.is_finite() && s.radius.is_finite()).then_some(Self {
            center: s.center,
            radius: s.radius,
        })
    }
}

/// One shadowed light: its index in the frame's lights, and its layers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Slot {
    pub light: u32,
    pub cube: bool,
    pub first_layer: u32,
}

/// One layer of the map array: the view it is rendered from.
pub(crate) struct Layer {
    pub view: View,
    /// A texel's world size (orthographic), or its size per unit of depth (perspective).
    pub texel: f32,
    pub perspective: bool,
    /// Whether any visible receiver can look it up (always, for one-layer lights; a cube's
    /// face may see none).
    pub render: bool,
}

/// The frame's shadow maps.
#[derive(Default)]
pub(crate) struct ShadowPlan {
    pub slots: Vec<Slot>,
    pub layers: Vec<Layer>,
    pub stats: ShadowStats,
}

/// The world-space spheres of the items that receive shadows and that the camera sees, and of
/// the items that cast them.
pub(crate) fn bounds(
    items: &[DrawItem],
    meshes: &MeshCache,
    camera: &View,
) -> (Vec<Sphere>, Vec<Sphere>) {
    let (mut receivers, mut casters) = (Vec::new(), Vec::new());
    for item in items {
        let Some(gpu) = meshes.ready(item.mesh) else {
            continue;
        };
        if gpu.topology != radiant_scene::Topology::Triangles {
            continue;
        }
        let Some(s) = Sphere::of(gpu.sphere.transformed(&item.transform.0)) else {
            continue;
        };
        if item.casts {
            casters.push(s);
        }
        if item.receives
            && item.model != crate::passes::RasterModel::Unlit
            && camera.frustum.intersects_sphere(s.center, s.radius)
        {
            receivers.push(s);
        }
    }
    (receivers, casters)
}

/// Which lights get maps this frame and the views of their layers. Nothing is planned
/// without casters or visible receivers: such a frame costs no shadow pass.
pub(crate) fn plan(
    lights: &LightSet,
    receivers: &[Sphere],
    casters: &[Sphere],
    camera: &View,
    settings: &ShadowSettings,
) -> ShadowPlan {
    let mut out = ShadowPlan::default();
    if !settings.enabled || casters.is_empty() || receivers.is_empty() {
        return out;
    }
    let res = settings.resolution.max(1);
    // Each shadow-casting light that reaches a visible receiver, with its importance: the
    // most irradiance it brings to one of them.
    let mut reaching: Vec<(f32, usize)> = Vec::new();
    for (i, light) in lights.lights.iter().enumerate() {
        if !lights.casts_shadows(i) {
            continue;
        }
        let cube = match light {
            WorldLight::Point { .. } => true,
            WorldLight::Spot { light, .. } => light.angle > WIDEST_SPOT_MAP,
            WorldLight::Directional { .. } => false,
        };
        if cube {
            out.stats.lights_needing_cubes += 1;
            continue;
        }
        match importance(light, receivers) {
            Some(w) => reaching.push((w, i)),
            None => out.stats.lights_unreached += 1,
        }
    }
    reaching.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let budget = (settings.max_lights as usize).min(MAX_SHADOWED_LIGHTS);
    out.stats.lights_over_budget = reaching.len().saturating_sub(budget) as u32;
    let everything: Vec<Sphere> = receivers.iter().chain(casters).copied().collect();
    for &(_, i) in reaching.iter().take(budget) {
        let first_layer = out.layers.len() as u32;
        let (layers, cube) = match lights.lights[i] {
            WorldLight::Directional { direction, .. } => (
                vec![directional_layer(
                    direction, receivers, casters, camera, res, settings,
                )],
                false,
            ),
            WorldLight::Spot {
                position,
                axis,
                light,
            } if light.angle <= WIDEST_SPOT_MAP => (
                vec![spot_layer(
                    position,
                    axis,
                    light.angle,
                    &everything,
                    res,
                    settings,
                )],
                false,
            ),
            // Left out of `reaching` above.
            WorldLight::Spot { .. } | WorldLight::Point { .. } => continue,
        };
        out.slots.push(Slot {
            light: i as u32,
            cube,
            first_layer,
        });
        out.layers.extend(layers);
    }
    out.stats.lights_mapped = out.slots.len() as u32;
    out.stats.maps_rendered = out.layers.iter().filter(|l| l.render).count() as u32;
    out
}

/// The most irradiance (luminance) `light` brings to the centre of one of `receivers`, or
/// `None` if it reaches none of them (out of range, outside a spot's cone, or black).
fn importance(light: &WorldLight, receivers: &[Sphere]) -> Option<f32> {
    let lum = |c: Vec3| c.dot(Vec3::new(0.2126, 0.7152, 0.0722));
    let mut best: Option<f32> = None;
    for r in receivers {
        let w = match *light {
            WorldLight::Directional { irradiance, .. } => lum(irradiance),
            WorldLight::Point { position, light } => {
                let d = (r.center - position).length();
                if light.range.is_some_and(|range| d - r.radius > range) {
                    continue;
                }
                lum(light.intensity) / (d - r.radius).max(1e-3 * r.radius.max(1e-6)).powi(2)
            }
            WorldLight::Spot {
                position,
                axis,
                light,
            } => {
                let to = r.center - position;
                let d = to.length();
                if light.range.is_some_and(|range| d - r.radius > range) {
                    continue;
                }
                // Inside the cone widened by the sphere's angular radius?
                if d > r.radius {
                    let angle = (to / d).dot(axis).clamp(-1.0, 1.0).acos();
                    if angle - (r.radius / d).clamp(0.0, 1.0).asin() > light.angle {
                        continue;
                    }
                }
                lum(light.intensity) / (d - r.radius).max(1e-3 * r.radius.max(1e-6)).powi(2)
            }
        };
        if w > 0.0 {
            best = Some(best.map_or(w, |b: f32| b.max(w)));
        }
    }
    best
}

/// A unit vector perpendicular to `d`.
fn perpendicular(d: Vec3) -> Vec3 {
    let other = if d.y.abs() < 0.9 { Vec3::Y } else { Vec3::X };
    d.cross(other).normalize()
}

/// The orthographic map of a directional light travelling along `direction`: square around
/// the visible receivers (clipped to the camera's frustum up to the farthest of them), deep
/// enough for every caster in front of them, its centre snapped to whole texels so that the
/// map does not shimmer as the camera moves.
fn directional_layer(
    direction: Vec3,
    receivers: &[Sphere],
    casters: &[Sphere],
    camera: &View,
    res: u32,
    settings: &ShadowSettings,
) -> Layer {
    let up = perpendicular(direction);
    let light_view = look_to_mat4(Vec3::ZERO, direction, up);
    let to_light = |p: Vec3| light_view.transform_point3(p);
    // The receivers' box in light space.
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for r in receivers {
        let c = to_light(r.center);
        lo = lo.min(c - r.radius);
        hi = hi.max(c + r.radius);
    }
    // Clipped across the light (x, y) by the camera's frustum, cut at the farthest receiver.
    if let Some((flo, fhi)) = frustum_box(camera, receivers, &to_light) {
        lo = lo.max(flo.with_z(lo.z));
        hi = hi.min(fhi.with_z(hi.z));
        if lo.x > hi.x || lo.y > hi.y {
            lo = flo.with_z(lo.z);
            hi = fhi.with_z(hi.z);
        }
    }
    // Every caster across the box, however far towards the light.
    for c in casters {
        let p = to_light(c.center);
        if p.x + c.radius >= lo.x
            && p.x - c.radius <= hi.x
            && p.y + c.radius >= lo.y
            && p.y - c.radius <= hi.y
        {
            hi.z = hi.z.max(p.z + c.radius);
            lo.z = lo.z.min(p.z - c.radius);
        }
    }
    let margin = 2.0 * (settings.pcf_radius as f32 + 2.0);
    let size = (hi.x - lo.x).max(hi.y - lo.y).max(1e-6) * (1.0 + margin / res as f32);
    let texel = size / res as f32;
    let center = ((lo + hi) * 0.5 / texel).round() * texel;
    let h = size * 0.5;
    let depth = (hi.z - lo.z).max(1e-6);
    // View space looks down −z: near is −hi.z, far −lo.z, each padded by a little of the depth.
    let proj = directx::orthographic(
        center.x - h,
        center.x + h,
        center.y - h,
        center.y + h,
        -hi.z - 0.01 * depth,
        -lo.z + 0.01 * depth,
    );
    let view_proj = proj * light_view;
    Layer {
        view: View::of_light(view_proj, Vec3::ZERO, -direction, true, res),
        texel,
        perspective: false,
        render: true,
    }
}

/// The light-space box (x, y) of the camera's frustum cut at the farthest point of any
/// receiver; `None` where the frustum is not finite.
fn frustum_box(
    camera: &View,
    receivers: &[Sphere],
    to_light: &impl Fn(Vec3) -> Vec3,
) -> Option<(Vec3, Vec3)> {
    let inv = camera.view_proj.inverse();
    let reach = receivers
        .iter()
        .map(|r| (r.center - camera.eye).length() + r.radius)
        .fold(0.0f32, f32::max);
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for (x, y) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
        let near = inv.project_point3(Vec3::new(x, y, 0.0));
        let mut far = inv.project_point3(Vec3::new(x, y, 1.0 - 1e-6));
        if !near.is_finite() {
            return None;
        }
        let along = far - near;
        if !far.is_finite() || along.length() > reach {
            far = near + along.normalize_or_zero() * reach;
        }
        for p in [near, far] {
            let q = to_light(p);
            lo = lo.min(q);
            hi = hi.max(q);
        }
    }
    (lo.is_finite() && hi.is_finite()).then_some((lo, hi))
}

/// Near and far distances from `eye` that hold every sphere of `spheres`: near at least
/// [`NEAR_FRACTION`] of far (depth precision: a sphere around the light, such as a floor's
/// under it, would put near at zero), never behind the eye.
fn depth_range(eye: Vec3, spheres: &[Sphere]) -> (f32, f32) {
    let mut near = f32::INFINITY;
    let mut far = 0.0f32;
    for s in spheres {
        let d = (s.center - eye).length();
        near = near.min(d - s.radius);
        far = far.max(d + s.radius);
    }
    let far = (far * 1.01).max(1e-6);
    (near.clamp(far * NEAR_FRACTION, far * 0.5), far)
}

/// The nearest a perspective map's near plane comes to its light, as a fraction of its far
/// plane: casters closer to the light than that are clipped (cast no shadow).
pub(crate) const NEAR_FRACTION: f32 = 2e-3;

/// A perspective map looking down a spot light's cone of half-angle `angle`, widened by the
/// PCF kernel.
fn spot_layer(
    position: Vec3,
    axis: Vec3,
    angle: f32,
    everything: &[Sphere],
    res: u32,
    settings: &ShadowSettings,
) -> Layer {
    let (near, far) = depth_range(position, everything);
    let margin = 2.0 * (settings.pcf_radius as f32 + 2.0) / res as f32;
    let half = (angle.tan() * (1.0 + margin)).atan().clamp(1e-3, 1.5);
    let view = look_to_mat4(position, axis, perpendicular(axis));
    let view_proj = directx::perspective(2.0 * half, 1.0, near, far) * view;
    Layer {
        view: View::of_light(view_proj, position, -axis, false, res),
        texel: 2.0 * half.tan() / res as f32,
        perspective: true,
        render: true,
    }
}

/// One instanced caster draw: every instance of one mesh (and, for cut-outs, one set of maps).
pub(crate) struct CasterDraw {
    pub mesh: Handle<Mesh>,
    pub cut_out: bool,
    pub maps: Option<MapsKey>,
    pub instances: Range<u32>,
}

/// The casters `layer` sees, grouped into instanced draws, their instances appended to
/// `instances`.
pub(crate) fn queue_casters(
    layer: &View,
    items: &[DrawItem],
    meshes: &MeshCache,
    instances: &mut Vec<InstanceData>,
) -> Vec<CasterDraw> {
    use std::collections::BTreeMap;
    let mut groups: BTreeMap<(Handle<Mesh>, bool, Option<MapsKey>), Vec<InstanceData>> =
        BTreeMap::new();
    for item in items.iter().filter(|i| i.casts) {
        let Some(gpu) = meshes.ready(item.mesh) else {
            continue;
        };
        if gpu.topology != radiant_scene::Topology::Triangles {
            continue;
        }
        let s = gpu.sphere.transformed(&item.transform.0);
        if !layer.frustum.intersects_sphere(s.center, s.radius) {
            continue;
        }
        // Blended surfaces cast as opaque ones (the tracers pass light through by 1 − α).
        let cut_out = item.coverage == Coverage::CutOut;
        let maps = if cut_out { item.maps } else { None };
        groups
            .entry((item.mesh, cut_out, maps))
            .or_default()
            .push(InstanceData::new(&item.transform, item.material));
    }
    groups
        .into_iter()
        .map(|((mesh, cut_out, maps), group)| {
            let first = instances.len() as u32;
            instances.extend(group);
            CasterDraw {
                mesh,
                cut_out,
                maps,
                instances: first..instances.len() as u32,
            }
        })
        .collect()
}

/// The uniform the lit passes read (`ShadowUniform` in `frame.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct ShadowUniform {
    pub count: [u32; 4],
    pub params: [f32; 4],
    pub slots: [[u32; 4]; SHADOW_SLOTS],
    pub view_proj: [[f32; 16]; SHADOW_LAYERS],
    pub texel: [[f32; 4]; SHADOW_LAYERS],
}

impl ShadowUniform {
    pub(crate) fn of(plan: &ShadowPlan, settings: &ShadowSettings) -> Self {
        let mut u = <Self as bytemuck::Zeroable>::zeroed();
        u.count = [
            plan.slots.len() as u32,
            settings.resolution.max(1),
            settings.pcf_radius.min(4),
            0,
        ];
        u.params = [settings.normal_offset, 0.0, 0.0, 0.0];
        for (k, s) in plan.slots.iter().enumerate() {
            u.slots[k] = [s.light, s.cube as u32, s.first_layer, 0];
        }
        for (i, l) in plan.layers.iter().enumerate() {
            u.view_proj[i] = l.view.view_proj.to_cols_array();
            u.texel[i] = [l.texel, l.perspective as u32 as f32, 0.0, 0.0];
        }
        u
    }
}

/// The shadow maps on the GPU: the depth array (reallocated when a frame needs more layers or
/// another resolution), a view of each layer to render into, the comparison sampler and the
/// uniform.
pub(crate) struct ShadowMaps {
    texture: wgpu::Texture,
    /// The whole array, as the lit passes sample it.
    pub array_view: wgpu::TextureView,
    /// Each layer, as a caster pass renders into it.
    pub layer_views: Vec<wgpu::TextureView>,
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
        // Two layers: a one-layer array is taken for a plain 2D texture on GL.
        let (texture, array_view, layer_views) = Self::allocate(device, 1, 2);
        Self {
            texture,
            array_view,
            layer_views,
            size: (1, 2),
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
        resolution: u32,
        layers: u32,
    ) -> (wgpu::Texture, wgpu::TextureView, Vec<wgpu::TextureView>) {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("radiant shadow maps"),
            size: wgpu::Extent3d {
                width: resolution,
                height: resolution,
                depth_or_array_layers: layers,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: SHADOW_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let array_view = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("radiant shadow maps"),
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let layer_views = (0..layers)
            .map(|layer| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some("radiant shadow map layer"),
                    // A one-layer array view: on GL a 2D view of a layer past the first is
                    // attached as the first.
                    dimension: Some(wgpu::TextureViewDimension::D2Array),
                    base_array_layer: layer,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        (texture, array_view, layer_views)
    }

    /// Makes room for `plan`'s layers at `settings.resolution` and writes the uniform;
    /// returns the bytes written.
    pub(crate) fn prepare(
        &mut self,
        (device, queue): (&wgpu::Device, &wgpu::Queue),
        plan: &ShadowPlan,
        settings: &ShadowSettings,
    ) -> u64 {
        if !plan.layers.is_empty() {
            let res = settings.resolution.max(1);
            let layers = (plan.layers.len() as u32).max(2);
            if self.size.0 != res || self.size.1 < layers {
                let (t, a, l) = Self::allocate(device, res, layers);
                self.texture = t;
                self.array_view = a;
                self.layer_views = l;
                self.size = (res, layers);
                self.generation += 1;
            }
        }
        let u = ShadowUniform::of(plan, settings);
        self.uniform.sync(device, queue, bytemuck::bytes_of(&u))
    }
}
