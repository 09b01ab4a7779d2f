//! Planning: which lights get a map this frame, and the view of each of their layers (a spot's
//! perspective map, a cube's six faces, a directional light's cascades).

use super::*;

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
    pub(super) fn code(self) -> (u32, u32) {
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
pub(super) fn needs_cube(light: &WorldLight) -> bool {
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
pub(super) fn importance(light: &WorldLight, receivers: &[Sphere]) -> Option<f32> {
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
pub(super) fn perpendicular(d: Vec3) -> Vec3 {
    let other = if d.y.abs() < 0.9 { Vec3::Y } else { Vec3::X };
    d.cross(other).normalize()
}

/// A cascade's slice of the camera's view depth: it is used over `depths`, and fitted from
/// `from` (a little before `depths.0`, where the previous cascade blends into it).
#[derive(Clone, Copy, Debug)]
pub(super) struct Slice {
    depths: (f32, f32),
    from: f32,
}

/// The view depths (along the camera's forward direction from its eye) that split the
/// visible receivers' depth range into `count` cascades: `count + 1` increasing values, the
/// first the nearest receiver's depth (at least the camera's near plane), the last the
/// farthest's. Fewer where the range is empty.
pub(super) fn cascade_splits(camera: &View, receivers: &[Sphere], count: u32) -> Vec<f32> {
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
pub(super) fn camera_depths(camera: &View) -> (f32, f32) {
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
pub(super) fn stable_size(size: f32) -> f32 {
    2f32.powf((size.max(1e-12).log2() * 4.0).ceil() / 4.0)
}

/// The orthographic map of one cascade of a directional light travelling along `direction`:
/// square around the visible receivers in the camera's `slice` (clipped to the frustum's
/// slice), deep enough for every caster in front of them. Its size is [`stable_size`], its
/// centre and depth range snapped to whole texels, so that it does not shimmer as the camera
/// moves.
pub(super) fn directional_layer(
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
pub(super) fn frustum_slice(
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
pub(super) fn depth_range(eye: Vec3, spheres: &[Sphere]) -> (f32, f32) {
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
pub(super) fn spot_layer(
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
pub(super) const CUBE_FACES: [(Vec3, Vec3); 6] = [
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
pub(super) fn cube_layers(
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
