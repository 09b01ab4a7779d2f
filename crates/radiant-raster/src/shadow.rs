//! Shadow maps: which lights get one this frame, the views they are rendered from, the casters
//! each draws, and the GPU resources the lit passes read them from.
//!
//! A shadowed light gets one layer (a square tile of one `Depth32Float` atlas): a spot light
//! of half-angle up to [`WIDEST_SPOT_MAP`] a perspective map fitted to its cone; or six (a
//! point light, or a wider spot: a cube of 90° faces); or, for a directional light, one
//! orthographic cascade per slice of the camera's depth range over the visible receivers. One atlas rather than a texture array: on the GL backend
//! layers of an array past the first read back as if never rendered. Each layer is one more view through the frame's stages:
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
/// The most lights with shadow maps in one frame.
pub const MAX_SHADOWED_LIGHTS: usize = SHADOW_SLOTS;
/// The widest spot light (half-angle, radians) that gets one perspective map; a wider one gets
/// a cube (a single map's texels would spread too thin near its edge), as point lights do.
pub const WIDEST_SPOT_MAP: f32 = 60.0 * std::f32::consts::PI / 180.0;

/// How the raster passes shadow lights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowSettings {
    /// Render shadow maps at all. With `false` no light casts shadows in the raster passes.
    pub enabled: bool,
    /// Width and height of every map, texels.
    pub resolution: u32,
    /// The most lights with maps ([`MAX_SHADOWED_LIGHTS`] at most): the ones that light the
    /// visible receivers most. The others are unshadowed, and counted in
    /// [`ShadowStats::lights_over_budget`].
    pub max_lights: u32,
    /// Bilinear comparison taps per side of the PCF kernel (1 to 5), one texel apart and
    /// centred on the point: `n²` taps, a tent filter over `n + 1` texels. Two (four taps,
    /// three texels) keep edges within about a pixel of the ray-traced ones at the default
    /// resolution; each more widens the penumbra by a texel.
    pub pcf_taps: u32,
    /// How far a receiver's lookup moves along its normal, in texels of the map at the point,
    /// at grazing light (scaled by the sine of the light's angle to the normal).
    pub normal_offset: f32,
    /// The casters' slope-scaled depth bias (wgpu's `slope_scale`).
    pub slope_bias: f32,
    /// Cascades per directional light (1 to [`MAX_CASCADES`]): slices of the camera's depth
    /// range over the visible receivers, each with its own map, nearer slices thinner.
    pub cascades: u32,
}

/// The most cascades a directional light gets.
pub const MAX_CASCADES: u32 = 4;

/// The share of each cascade's depth range, at its far end, over which its lookup is blended
/// into the next cascade's, so the seam between them does not show.
pub const CASCADE_BLEND: f32 = 0.15;

/// How far the cascades' splits lean towards logarithmic (1) from even (0) spacing: the
/// "practical" split scheme of Zhang et al. (2006).
const CASCADE_LOG_SHARE: f32 = 0.85;

impl Default for ShadowSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            resolution: 2048,
            max_lights: MAX_SHADOWED_LIGHTS as u32,
            pcf_taps: 2,
            normal_offset: 1.5,
            slope_bias: 3.0,
            cascades: 3,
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
    /// Maps that no visible receiver can look up (a cube face or a cascade), not rendered.
    pub maps_skipped: u32,
    /// Maps rendered this frame (one per spot light, one per directional light's cascade, up
    /// to six per cube).
    pub maps_rendered: u32,
    /// Maps kept from an earlier frame, not rendered again: nothing in them moved or changed
    /// (their light, its view, their casters, those casters' meshes, materials and textures).
    pub maps_reused: u32,
    /// Instanced caster draws, over all maps.
    pub caster_draws: u32,
}

/// One shadow map of a frame, as [`Renderer::shadow_maps`](crate::Renderer::shadow_maps)
/// reports it: what a texel of it measures, to judge its resolution against the image's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowMapInfo {
    /// The light's index among the frame's lights.
    pub light: u32,
    /// A texel's world size (an orthographic map), or its size per unit of distance from
    /// the light (a perspective one).
    pub texel: f32,
    /// A perspective map (a spot light's, or a cube face).
    pub perspective: bool,
    /// A cascade's slice of the camera's view depth; `(0, 0)` for other maps.
    pub depths: (f32, f32),
    /// Whether a visible receiver can look it up (a cube face or a cascade may see none,
    /// and is then not rendered).
    pub used: bool,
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

/// How a shadowed light's layers are laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SlotLayers {
    /// One map (a spot light's).
    Single,
    /// Six 90° faces around the light, in [`CUBE_FACES`]' order.
    Cube,
    /// A directional light's cascades, nearest slice first.
    Cascades(u32),
}

impl SlotLayers {
    /// The kind's code and layer count, as `frame.wgsl` reads them (`slots[k].yw`).
    fn code(self) -> (u32, u32) {
        match self {
            SlotLayers::Single => (0, 1),
            SlotLayers::Cube => (1, 6),
            SlotLayers::Cascades(n) => (2, n),
        }
    }
}

/// One shadowed light: its index in the frame's lights, and its layers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Slot {
    pub light: u32,
    pub layers: SlotLayers,
    pub first_layer: u32,
}

/// One layer of the map array: the view it is rendered from.
pub(crate) struct Layer {
    pub view: View,
    /// A texel's world size (orthographic), or its size per unit of depth (perspective).
    pub texel: f32,
    pub perspective: bool,
    /// Whether any visible receiver can look it up (always, for one-layer lights; a cube's
    /// face, or a cascade, may see none).
    pub render: bool,
    /// A cascade's slice of the camera's view depth: where it starts being used (the end of
    /// the previous cascade's) and where it stops; zero for other layers.
    pub depths: (f32, f32),
}

/// The frame's shadow maps.
#[derive(Default)]
pub(crate) struct ShadowPlan {
    pub slots: Vec<Slot>,
    /// Each layer's tile size in the atlas, texels.
    pub tile: u32,
    /// The atlas's tiles: (columns, rows).
    pub grid: (u32, u32),
    pub layers: Vec<Layer>,
    /// The camera's eye and forward direction, which the cascades' depths are measured from.
    pub camera: (Vec3, Vec3),
    pub stats: ShadowStats,
}

/// The world-space spheres of the drawn items that receive shadows and that the camera sees,
/// and of the items, drawn or `shadow_only`, that cast them.
pub(crate) fn bounds(
    items: &[DrawItem],
    shadow_only: &[DrawItem],
    meshes: &MeshCache,
    camera: &View,
) -> (Vec<Sphere>, Vec<Sphere>) {
    let (mut receivers, mut casters) = (Vec::new(), Vec::new());
    for (item, drawn) in items
        .iter()
        .map(|i| (i, true))
        .chain(shadow_only.iter().map(|i| (i, false)))
    {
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
        if drawn
            && item.receives
            && item.model != crate::passes::RasterModel::Unlit
            && camera.frustum.intersects_sphere(s.center, s.radius)
        {
            receivers.push(s);
        }
    }
    (receivers, casters)
}

impl ShadowPlan {
    /// Each layer, as the renderer reports it.
    pub(crate) fn infos(&self) -> Vec<ShadowMapInfo> {
        self.slots
            .iter()
            .flat_map(|s| {
                let count = s.layers.code().1 as usize;
                self.layers[s.first_layer as usize..][..count]
                    .iter()
                    .map(|l| ShadowMapInfo {
                        light: s.light,
                        texel: l.texel,
                        perspective: l.perspective,
                        depths: l.depths,
                        used: l.render,
                    })
            })
            .collect()
    }

    /// Where layer `i`'s tile starts in the atlas, texels: row by row, `grid.0` to a row.
    pub(crate) fn tile_origin(&self, i: usize) -> (u32, u32) {
        let cols = self.grid.0.max(1);
        ((i as u32 % cols) * self.tile, (i as u32 / cols) * self.tile)
    }
}

/// Whether `light` needs a cube of six maps (a point light, or a spot wider than
/// [`WIDEST_SPOT_MAP`]) rather than one.
fn needs_cube(light: &WorldLight) -> bool {
    match light {
        WorldLight::Point { .. } => true,
        WorldLight::Spot { light, .. } => light.angle > WIDEST_SPOT_MAP,
        WorldLight::Directional { .. } => false,
    }
}

/// The tiles of the atlas: `(columns, rows, tile size)` for `layers` square tiles of at most
/// `resolution` texels in a texture of at most `max_dimension` a side.
pub(crate) fn atlas_grid(layers: usize, resolution: u32, max_dimension: u32) -> (u32, u32, u32) {
    let n = layers.max(1) as u32;
    let cols = (n as f32).sqrt().ceil() as u32;
    let rows = n.div_ceil(cols);
    let tile = resolution.min(max_dimension / cols.max(rows)).max(1);
    (cols, rows, tile)
}

/// Which lights get maps this frame and the views of their layers (tiles of the atlas, each
/// at most `max_dimension / columns` texels when many share it). Nothing is planned without
/// casters or visible receivers: such a frame costs no shadow pass.
pub(crate) fn plan(
    lights: &LightSet,
    receivers: &[Sphere],
    casters: &[Sphere],
    camera: &View,
    settings: &ShadowSettings,
    max_dimension: u32,
) -> ShadowPlan {
    let mut out = ShadowPlan::default();
    if !settings.enabled || casters.is_empty() || receivers.is_empty() {
        return out;
    }
    // Each shadow-casting light that reaches a visible receiver, with its importance: the
    // most irradiance it brings to one of them.
    let mut reaching: Vec<(f32, usize)> = Vec::new();
    for (i, light) in lights.lights.iter().enumerate() {
        if !lights.casts_shadows(i) {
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
    reaching.truncate(budget);
    let forward = -camera.toward_viewer;
    out.camera = (camera.eye, forward);
    let cascades = cascade_splits(camera, receivers, settings.cascades);
    let layout = |light: &WorldLight| match light {
        WorldLight::Directional { .. } => SlotLayers::Cascades(cascades.len() as u32 - 1),
        _ if needs_cube(light) => SlotLayers::Cube,
        _ => SlotLayers::Single,
    };
    let layers: usize = reaching
        .iter()
        .map(|&(_, i)| layout(&lights.lights[i]).code().1 as usize)
        .sum();
    let (cols, rows, res) = atlas_grid(layers, settings.resolution.max(1), max_dimension);
    out.tile = res;
    out.grid = (cols, rows);
    for &(_, i) in &reaching {
        let first_layer = out.layers.len() as u32;
        let light = &lights.lights[i];
        let slot_layers = layout(light);
        let layers = match *light {
            WorldLight::Directional { direction, .. } => cascades
                .windows(2)
                .enumerate()
                .map(|(c, w)| {
                    // Each slice reaches back over the previous one's blend band.
                    let start = if c == 0 {
                        w[0]
                    } else {
                        w[0] - CASCADE_BLEND * (w[0] - cascades[c - 1])
                    };
                    let slice = Slice {
                        depths: (w[0], w[1]),
                        from: start,
                    };
                    directional_layer(direction, receivers, casters, camera, slice, res, settings)
                })
                .collect(),
            WorldLight::Spot {
                position,
                axis,
                light,
            } if slot_layers == SlotLayers::Single => vec![spot_layer(
                position,
                axis,
                light.angle,
                casters,
                res,
                settings,
            )],
            WorldLight::Spot { position, .. } | WorldLight::Point { position, .. } => {
                cube_layers(position, casters, receivers, res, settings)
            }
        };
        out.slots.push(Slot {
            light: i as u32,
            layers: slot_layers,
            first_layer,
        });
        out.layers.extend(layers);
    }
    out.stats.lights_mapped = out.slots.len() as u32;
    // Counted before the cache is asked which of them it already holds.
    out.stats.maps_rendered = out.layers.iter().filter(|l| l.render).count() as u32;
    out.stats.maps_skipped = out.layers.len() as u32 - out.stats.maps_rendered;
    out
}

/// The most irradiance (luminance) `light` brings to the centre of one of `receivers`, or
/// `None` if it reaches none of them (out of range, outside a spot's cone, or black).
fn importance(light: &WorldLight, receivers: &[Sphere]) -> Option<f32> {
    let lum = radiant_shading::luminance;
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

/// A cascade's slice of the camera's view depth: it is used over `depths`, and fitted from
/// `from` (a little before `depths.0`, where the previous cascade blends into it).
#[derive(Clone, Copy, Debug)]
struct Slice {
    depths: (f32, f32),
    from: f32,
}

/// The view depths (along the camera's forward direction from its eye) that split the
/// visible receivers' depth range into `count` cascades: `count + 1` increasing values, the
/// first the nearest receiver's depth (at least the camera's near plane), the last the
/// farthest's. Fewer where the range is empty.
fn cascade_splits(camera: &View, receivers: &[Sphere], count: u32) -> Vec<f32> {
    let forward = -camera.toward_viewer;
    let (near_plane, far_plane) = camera_depths(camera);
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for r in receivers {
        let d = (r.center - camera.eye).dot(forward);
        lo = lo.min(d - r.radius);
        hi = hi.max(d + r.radius);
    }
    let lo = lo.max(near_plane);
    let hi = hi.min(far_plane);
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![near_plane.min(far_plane), far_plane.max(near_plane)];
    }
    let n = count.clamp(1, MAX_CASCADES);
    (0..=n)
        .map(|i| {
            let f = i as f32 / n as f32;
            let even = lo + (hi - lo) * f;
            if lo > 0.0 {
                CASCADE_LOG_SHARE * lo * (hi / lo).powf(f) + (1.0 - CASCADE_LOG_SHARE) * even
            } else {
                even
            }
        })
        .collect()
}

/// The camera's near and far planes as view depths (orthographic or perspective).
fn camera_depths(camera: &View) -> (f32, f32) {
    let inv = camera.view_proj.inverse();
    let forward = -camera.toward_viewer;
    let depth = |z: f32| (inv.project_point3(Vec3::new(0.0, 0.0, z)) - camera.eye).dot(forward);
    let (near, far) = (depth(0.0), depth(1.0 - 1e-6));
    (
        if near.is_finite() { near } else { 0.0 },
        if far.is_finite() { far } else { f32::MAX },
    )
}

/// Sizes of a cascade's map come in steps of 2^(1/4): a camera that turns or moves a little
/// keeps the same size, so with its centre snapped to whole texels the map does not shimmer,
/// and is reused (nothing in it changed). It costs up to a fifth of the resolution.
fn stable_size(size: f32) -> f32 {
    2f32.powf((size.max(1e-12).log2() * 4.0).ceil() / 4.0)
}

/// The orthographic map of one cascade of a directional light travelling along `direction`:
/// square around the visible receivers in the camera's `slice` (clipped to the frustum's
/// slice), deep enough for every caster in front of them. Its size is [`stable_size`], its
/// centre and depth range snapped to whole texels, so that it does not shimmer as the camera
/// moves.
fn directional_layer(
    direction: Vec3,
    receivers: &[Sphere],
    casters: &[Sphere],
    camera: &View,
    slice: Slice,
    res: u32,
    settings: &ShadowSettings,
) -> Layer {
    let up = perpendicular(direction);
    let light_view = look_to_mat4(Vec3::ZERO, direction, up);
    let to_light = |p: Vec3| light_view.transform_point3(p);
    let forward = -camera.toward_viewer;
    // The receivers in the slice: their box in light space.
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    let mut seen = false;
    for r in receivers {
        let d = (r.center - camera.eye).dot(forward);
        if d + r.radius < slice.from || d - r.radius > slice.depths.1 {
            continue;
        }
        seen = true;
        let c = to_light(r.center);
        lo = lo.min(c - r.radius);
        hi = hi.max(c + r.radius);
    }
    // Clipped across the light (x, y) by the camera's frustum over the slice.
    if let Some((flo, fhi)) = frustum_slice(camera, (slice.from, slice.depths.1), &to_light) {
        if seen {
            lo = lo.max(flo.with_z(lo.z));
            hi = hi.min(fhi.with_z(hi.z));
        }
        if !seen || lo.x > hi.x || lo.y > hi.y {
            lo = flo.with_z(lo.z.min(flo.z));
            hi = fhi.with_z(hi.z.max(fhi.z));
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
    let margin = 2.0 * (settings.pcf_taps as f32 + 2.0);
    let fitted = (hi.x - lo.x).max(hi.y - lo.y).max(1e-6) * (1.0 + margin / res as f32);
    let size = stable_size(fitted);
    let texel = size / res as f32;
    let center = ((lo + hi) * 0.5 / texel).round() * texel;
    let h = size * 0.5;
    // The depth range, padded and snapped outwards to whole steps of the map's size.
    let pad = 0.01 * (hi.z - lo.z).max(1e-6);
    let step = size * 0.25;
    let (z_near, z_far) = (
        ((hi.z + pad) / step).ceil() * step,
        ((lo.z - pad) / step).floor() * step,
    );
    let usable = seen && lo.is_finite() && hi.is_finite();
    // View space looks down −z: near is −z_near, far −z_far.
    let proj = directx::orthographic(
        center.x - h,
        center.x + h,
        center.y - h,
        center.y + h,
        -z_near,
        -z_far,
    );
    let view_proj = if usable {
        proj * light_view
    } else {
        glam::Mat4::IDENTITY
    };
    Layer {
        view: View::of_light(view_proj, Vec3::ZERO, -direction, true, res),
        texel,
        perspective: false,
        render: usable,
        depths: slice.depths,
    }
}

/// The light-space box of the camera's frustum between view depths `from` and `to`; `None`
/// where the frustum is not finite.
fn frustum_slice(
    camera: &View,
    (from, to): (f32, f32),
    to_light: &impl Fn(Vec3) -> Vec3,
) -> Option<(Vec3, Vec3)> {
    let inv = camera.view_proj.inverse();
    let forward = -camera.toward_viewer;
    let depth = |p: Vec3| (p - camera.eye).dot(forward);
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for (x, y) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
        let near = inv.project_point3(Vec3::new(x, y, 0.0));
        let far = inv.project_point3(Vec3::new(x, y, 1.0 - 1e-6));
        let (dn, df) = (depth(near), depth(far));
        if !(near.is_finite() && far.is_finite()) || df <= dn {
            return None;
        }
        for d in [from, to] {
            let p = near + (far - near) * ((d - dn) / (df - dn));
            let q = to_light(p);
            lo = lo.min(q);
            hi = hi.max(q);
        }
    }
    (lo.is_finite() && hi.is_finite()).then_some((lo, hi))
}

/// Near and far distances from `eye` that hold every sphere of `spheres` (the casters: a
/// receiver beyond the far plane is looked up at it, one nearer than the near plane is lit,
/// so the map need not reach the receivers, and does not change as the camera moves): near at least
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
/// PCF kernel, deep enough for `casters`.
fn spot_layer(
    position: Vec3,
    axis: Vec3,
    angle: f32,
    casters: &[Sphere],
    res: u32,
    settings: &ShadowSettings,
) -> Layer {
    let (near, far) = depth_range(position, casters);
    let margin = 2.0 * (settings.pcf_taps as f32 + 2.0) / res as f32;
    let half = (angle.tan() * (1.0 + margin)).atan().clamp(1e-3, 1.5);
    let view = look_to_mat4(Vec3::ZERO, axis, perpendicular(axis));
    let from_light = directx::perspective(2.0 * half, 1.0, near, far) * view;
    Layer {
        view: View::of_light(from_light, position, -axis, false, res),
        texel: 2.0 * half.tan() / res as f32,
        perspective: true,
        render: true,
        depths: (0.0, 0.0),
    }
}

/// The cube faces' directions and up vectors, in the order `cube_face` in `frame.wgsl` picks
/// them: +x, −x, +y, −y, +z, −z.
const CUBE_FACES: [(Vec3, Vec3); 6] = [
    (Vec3::X, Vec3::NEG_Y),
    (Vec3::NEG_X, Vec3::NEG_Y),
    (Vec3::Y, Vec3::Z),
    (Vec3::NEG_Y, Vec3::NEG_Z),
    (Vec3::Z, Vec3::NEG_Y),
    (Vec3::NEG_Z, Vec3::NEG_Y),
];

/// Six 90° perspective maps around a point light, each a little wider for the PCF kernel. A
/// face that sees no visible receiver is not rendered (nothing looks it up), and each face
/// draws only the casters in its own frustum: a cube costs about one pass over the casters
/// around the light, not six over the scene.
fn cube_layers(
    position: Vec3,
    casters: &[Sphere],
    receivers: &[Sphere],
    res: u32,
    settings: &ShadowSettings,
) -> Vec<Layer> {
    let (near, far) = depth_range(position, casters);
    let margin = 2.0 * (settings.pcf_taps as f32 + 2.0) / res as f32;
    let half = (1.0 + margin).atan();
    let proj = directx::perspective(2.0 * half, 1.0, near, far);
    CUBE_FACES
        .iter()
        .map(|&(dir, up)| {
            let from_light = proj * look_to_mat4(Vec3::ZERO, dir, up);
            let view = View::of_light(from_light, position, -dir, false, res);
            let render = receivers
                .iter()
                .any(|r| view.frustum.intersects_sphere(r.center, r.radius));
            Layer {
                view,
                texel: 2.0 * half.tan() / res as f32,
                perspective: true,
                render,
                depths: (0.0, 0.0),
            }
        })
        .collect()
}

/// One instanced caster draw: every instance of one mesh (and, for cut-outs, one set of maps).
pub(crate) struct CasterDraw {
    pub mesh: Handle<Mesh>,
    /// Alpha-tested: a cut-out, or `blended`.
    pub cut_out: bool,
    /// Blended: cast where the coverage is at least one half.
    pub blended: bool,
    pub maps: Option<MapsKey>,
    pub instances: Range<u32>,
}

/// The casters `layer` sees, grouped into instanced draws, their instances appended to
/// `instances`.
pub(crate) fn queue_casters<'i>(
    layer: &View,
    items: impl IntoIterator<Item = &'i DrawItem>,
    meshes: &MeshCache,
    instances: &mut Vec<InstanceData>,
) -> Vec<CasterDraw> {
    use std::collections::BTreeMap;
    type Key = (Handle<Mesh>, bool, bool, Option<MapsKey>);
    let mut groups: BTreeMap<Key, Vec<InstanceData>> = BTreeMap::new();
    for item in items.into_iter().filter(|i| i.casts) {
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
        // Blended surfaces cast where their coverage is at least one half (the tracers pass
        // light through by 1 − α).
        let blended = item.coverage == Coverage::Blended;
        let cut_out = blended || item.coverage == Coverage::CutOut;
        let maps = if cut_out { item.maps } else { None };
        groups
            .entry((item.mesh, cut_out, blended, maps))
            .or_default()
            .push(InstanceData::new(&item.transform, item.material));
    }
    groups
        .into_iter()
        .map(|((mesh, cut_out, blended, maps), group)| {
            let first = instances.len() as u32;
            instances.extend(group);
            CasterDraw {
                mesh,
                cut_out,
                blended,
                maps,
                instances: first..instances.len() as u32,
            }
        })
        .collect()
}

/// What each tile of the atlas was last rendered from, as a signature of everything that went
/// into it: a map whose signature is unchanged is not rendered again (its texels are still
/// in the atlas). A new atlas, or a new tiling of it, forgets every tile.
#[derive(Default)]
pub(crate) struct MapCache {
    /// The atlas's generation, tile size and grid that the signatures hold for.
    atlas: (u64, u32, (u32, u32)),
    tiles: Vec<Option<u64>>,
}

impl MapCache {
    /// Whether tile `i` of `atlas` already holds the map of `signature`. If not, it is
    /// recorded as holding it from now on (the caller renders it).
    pub(crate) fn holds(
        &mut self,
        atlas: (u64, u32, (u32, u32)),
        i: usize,
        signature: u64,
    ) -> bool {
        if self.atlas != atlas {
            self.atlas = atlas;
            self.tiles.clear();
        }
        if self.tiles.len() <= i {
            self.tiles.resize(i + 1, None);
        }
        let held = self.tiles[i] == Some(signature);
        self.tiles[i] = Some(signature);
        held
    }

    /// Forgets every tile (after a frame that may not have rendered what it recorded).
    pub(crate) fn forget(&mut self) {
        self.tiles.clear();
    }
}

/// What a caster's depth depends on besides its draw: the meshes' and textures' generations,
/// and the frame's packed materials (cut-outs read their alpha and cutoff).
pub(crate) struct CasterInputs<'a> {
    pub meshes: &'a MeshCache,
    pub texture_generation: &'a dyn Fn(Handle<radiant_scene::Texture>) -> u64,
    /// A hash of the frame's packed materials.
    pub materials: u64,
    pub slope_bias: f32,
    /// The hair's casters' signature ([`HairPass::caster_signature`](crate::hair::HairPass)).
    pub hair: u64,
}

/// A signature of everything one map's depth comes from: the layer's view, and each of its
/// caster draws (mesh and its generation, instances, and for cut-outs the materials and the
/// textures' generations).
pub(crate) fn signature(
    layer: &View,
    draws: &[CasterDraw],
    instances: &[InstanceData],
    inputs: &CasterInputs<'_>,
) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::hash::DefaultHasher::new();
    inputs.hair.hash(&mut h);
    layer
        .view_proj
        .to_cols_array()
        .map(f32::to_bits)
        .hash(&mut h);
    layer
        .from_eye
        .map(|m| m.to_cols_array().map(f32::to_bits))
        .hash(&mut h);
    layer.eye.to_array().map(f32::to_bits).hash(&mut h);
    layer.size.hash(&mut h);
    inputs.slope_bias.to_bits().hash(&mut h);
    for d in draws {
        d.mesh.hash(&mut h);
        inputs
            .meshes
            .ready(d.mesh)
            .map(|m| m.generation)
            .hash(&mut h);
        (d.cut_out, d.blended, d.maps).hash(&mut h);
        let range = d.instances.start as usize..d.instances.end as usize;
        bytemuck::cast_slice::<InstanceData, u8>(&instances[range]).hash(&mut h);
        if d.cut_out {
            inputs.materials.hash(&mut h);
            for t in d.maps.iter().flat_map(MapsKey::textures) {
                (inputs.texture_generation)(t).hash(&mut h);
            }
        }
    }
    h.finish()
}

/// A hash of `words` (the frame's packed materials), by their bits.
pub(crate) fn words_hash(words: &[f32]) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::hash::DefaultHasher::new();
    bytemuck::cast_slice::<f32, u8>(words).hash(&mut h);
    h.finish()
}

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
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("radiant shadow atlas"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: SHADOW_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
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

#[cfg(test)]
mod tests {
    use super::*;
    use radiant_scene::{PointLight, SpotLight};

    fn camera() -> View {
        let view_proj = directx::perspective(1.0, 1.0, 0.1, 100.0)
            * look_to_mat4(Vec3::ZERO, Vec3::NEG_Z, Vec3::Y);
        View::of_light(view_proj, Vec3::new(0.0, 2.0, 10.0), Vec3::Z, false, 256)
    }

    fn lights(lights: Vec<WorldLight>, shadows: Vec<bool>) -> LightSet {
        LightSet {
            ambient: Vec3::ZERO,
            lights,
            shadows,
        }
    }

    fn point(at: Vec3, intensity: f32) -> WorldLight {
        WorldLight::Point {
            position: at,
            light: PointLight::new(intensity),
        }
    }

    fn ball(x: f32, y: f32, z: f32) -> Sphere {
        Sphere {
            center: Vec3::new(x, y, z),
            radius: 0.5,
        }
    }

    /// A point light over one small receiver renders only the cube face that looks at it,
    /// and a light marked `NoShadows` gets nothing.
    #[test]
    fn a_cube_renders_only_the_faces_that_see_a_receiver() {
        let set = lights(
            vec![
                point(Vec3::new(0.0, 5.0, 0.0), 10.0),
                point(Vec3::new(3.0, 5.0, 0.0), 10.0),
            ],
            vec![true, false],
        );
        let receivers = [ball(0.0, 0.0, 0.0)];
        let settings = ShadowSettings {
            enabled: true,
            ..ShadowSettings::default()
        };
        let plan = plan(&set, &receivers, &receivers, &camera(), &settings, 8192);
        assert_eq!(plan.slots.len(), 1);
        assert_eq!(plan.slots[0].light, 0);
        assert_eq!(plan.slots[0].layers, SlotLayers::Cube);
        assert_eq!(plan.layers.len(), 6);
        let rendered: Vec<bool> = plan.layers.iter().map(|l| l.render).collect();
        // Only the −y face (index 3) sees the ball below the light.
        assert_eq!(rendered, [false, false, false, true, false, false]);
        assert_eq!((plan.stats.maps_rendered, plan.stats.maps_skipped), (1, 5));
    }

    /// With more shadowed lights than the budget, the ones that bring the receivers the most
    /// light get maps; the rest are counted. A light that reaches no receiver (a spot aimed
    /// away) is counted apart. Nothing at all is planned without casters.
    #[test]
    fn the_brightest_lights_get_the_maps() {
        let mut away = SpotLight::new(100.0, 0.3, 1.0);
        away.direction = Vec3::Y;
        let set = lights(
            vec![
                point(Vec3::new(0.0, 5.0, 0.0), 1.0),
                WorldLight::Directional {
                    direction: Vec3::NEG_Y,
                    irradiance: Vec3::splat(3.0),
                },
                point(Vec3::new(0.0, 3.0, 0.0), 50.0),
                WorldLight::Spot {
                    position: Vec3::new(0.0, 5.0, 0.0),
                    axis: Vec3::Y,
                    light: away,
                },
            ],
            vec![true; 4],
        );
        let receivers = [ball(0.0, 0.0, 0.0)];
        let settings = ShadowSettings {
            enabled: true,
            max_lights: 2,
            ..ShadowSettings::default()
        };
        let p = plan(&set, &receivers, &receivers, &camera(), &settings, 8192);
        let mapped: Vec<u32> = p.slots.iter().map(|s| s.light).collect();
        assert_eq!(mapped, [2, 1], "the 50 W/sr light, then the sun");
        assert_eq!(p.stats.lights_over_budget, 1);
        assert_eq!(p.stats.lights_unreached, 1);
        // Nine layers (a cube and three cascades) in a 3 × 3 grid of full-size tiles.
        assert_eq!(p.slots[1].layers, SlotLayers::Cascades(3));
        assert_eq!(p.layers.len(), 9);
        assert_eq!((p.grid, p.tile), ((3, 3), 2048));
        let none = plan(&set, &receivers, &[], &camera(), &settings, 8192);
        assert!(none.slots.is_empty() && none.layers.is_empty());
    }

    /// The cascades split the receivers' depth range from the nearest to the farthest, each
    /// slice longer than the one before; a camera moved a little moves every cascade's map by
    /// whole texels only (its size is the same), so its shadows do not shimmer.
    #[test]
    fn cascades_are_split_by_depth_and_move_by_whole_texels() {
        let floor: Vec<Sphere> = (0..40).map(|i| ball(0.0, 0.0, -(i as f32) * 2.0)).collect();
        let sun = lights(
            vec![WorldLight::Directional {
                direction: Vec3::new(-0.4, -1.0, -0.3).normalize(),
                irradiance: Vec3::ONE,
            }],
            vec![true],
        );
        let settings = ShadowSettings::default();
        let view_from = |x: f32| {
            // A camera's view, made as a light's is (relative to its eye).
            let eye_view = look_to_mat4(Vec3::ZERO, Vec3::new(0.0, -0.3, -1.0), Vec3::Y);
            let from_eye = directx::perspective(1.0, 16.0 / 9.0, 0.1, 200.0) * eye_view;
            let eye = Vec3::new(x, 3.0, 6.0);
            View::of_light(
                from_eye,
                eye,
                -Vec3::new(0.0, -0.3, -1.0).normalize(),
                false,
                1280,
            )
        };
        let a = plan(&sun, &floor, &floor, &view_from(0.0), &settings, 8192);
        assert_eq!(a.slots[0].layers, SlotLayers::Cascades(3));
        let depths: Vec<(f32, f32)> = a.layers.iter().map(|l| l.depths).collect();
        for w in depths.windows(2) {
            assert_eq!(w[0].1, w[1].0, "{depths:?}");
            assert!(w[1].1 - w[1].0 > w[0].1 - w[0].0, "{depths:?}");
        }
        assert!(a.layers.iter().all(|l| l.render));
        // The farthest receiver reaches 78 + 1 units down the floor.
        let farthest = depths[2].1;
        assert!(farthest > 70.0, "{depths:?}");
        let b = plan(&sun, &floor, &floor, &view_from(0.013), &settings, 8192);
        for (la, lb) in a.layers.iter().zip(&b.layers) {
            assert_eq!(la.texel, lb.texel, "the same size");
            let (pa, pb) = (
                la.view.view_proj.project_point3(Vec3::ZERO),
                lb.view.view_proj.project_point3(Vec3::ZERO),
            );
            let texels = (pb.truncate() - pa.truncate()) * 0.5 * 2048.0;
            let whole = texels.round();
            assert!(
                (texels - whole).abs().max_element() < 1e-2,
                "moved by {texels} texels"
            );
        }
    }

    /// Many tiles shrink to fit the device's largest texture.
    #[test]
    fn the_atlas_fits_the_device() {
        assert_eq!(atlas_grid(1, 2048, 8192), (1, 1, 2048));
        assert_eq!(atlas_grid(6, 2048, 8192), (3, 2, 2048));
        assert_eq!(atlas_grid(24, 2048, 8192), (5, 5, 1638));
    }
}
