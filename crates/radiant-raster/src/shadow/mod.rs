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

mod cache;
mod gpu;
mod plan;

pub(crate) use cache::*;
pub(crate) use gpu::*;
pub(crate) use plan::*;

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
            environment: None,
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
