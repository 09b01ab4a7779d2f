//! Light components, with the textbook's parameters and physical units.
//!
//! All quantities are linear RGB, one value per channel:
//!
//! | light | parameter | unit |
//! |---|---|---|
//! | [`PointLight`], [`SpotLight`] | intensity `I` | W/sr (radiant intensity) |
//! | [`DirectionalLight`] | irradiance `E` | W/m² at normal incidence |
//! | [`AmbientLight`] | radiance `La` | W/(m²·sr) |
//!
//! A point or spot light sits at its entity's world position. A spot light's axis and a
//! directional light's direction are given in the entity's local space and turned by its
//! [`GlobalTransform`]; with no transform, they are taken as world directions.
//!
//! [`collect_lights`] gathers a world's lights into a [`LightSet`] in world space: the form
//! every renderer consumes. The math that turns a light into irradiance at a point lives in
//! `radiant-shading`.

use glam::Vec3;
use hecs::World;

use crate::tags::{NoShadows, Visible};
use crate::transform::GlobalTransform;

/// How a point or spot light's irradiance falls off with distance `d`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Falloff {
    /// `E = I / d²`: the physical law, and the default.
    #[default]
    InverseSquare,
    /// `E = I / d`: the textbook's simplified falloff.
    Inverse,
    /// `E = I / (c + l·d + q·d²)`: the classic constant–linear–quadratic attenuation.
    Polynomial {
        /// Constant term.
        c: f32,
        /// Linear term, per metre.
        l: f32,
        /// Quadratic term, per square metre.
        q: f32,
    },
}

/// A light that radiates equally in all directions from a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    /// Radiant intensity `I`, W/sr per channel.
    pub intensity: Vec3,
    /// Distance falloff.
    pub falloff: Falloff,
    /// Optional range `r`: the light is multiplied by glTF's smooth window
    /// `clamp(1 − (d/r)⁴, 0, 1)²`, which reaches 0 at `d = r`.
    pub range: Option<f32>,
}

impl PointLight {
    /// A white point light of intensity `intensity` W/sr with inverse-square falloff.
    pub fn new(intensity: f32) -> Self {
        Self {
            intensity: Vec3::splat(intensity),
            falloff: Falloff::InverseSquare,
            range: None,
        }
    }
}

/// A point light restricted to a cone: `I·cos^e θ` inside the cone, 0 outside, where θ is the
/// angle from the axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpotLight {
    /// Radiant intensity `I` on the axis, W/sr per channel.
    pub intensity: Vec3,
    /// Distance falloff.
    pub falloff: Falloff,
    /// Optional range window, as for [`PointLight::range`].
    pub range: Option<f32>,
    /// The axis in the entity's local space (default −Z, as in glTF).
    pub direction: Vec3,
    /// Cone half-angle α, radians, in `[0, π]`.
    pub angle: f32,
    /// Exponent `e` of the `cos^e θ` profile (0 gives a uniform cone).
    pub exponent: f32,
    /// Width of a soft edge, radians, inside the cone's boundary. 0 is a hard edge. Within the
    /// band `[α − w, α]` the light fades out along glTF's curve: the square of a linear ramp in
    /// `cos θ`. glTF's inner and outer cone angles import as `α = outer`, `w = outer − inner`.
    pub soft_edge: f32,
}

impl SpotLight {
    /// A white spot light with a hard cone of half-angle `angle` (radians) and exponent
    /// `exponent`, pointing down its entity's −Z axis.
    pub fn new(intensity: f32, angle: f32, exponent: f32) -> Self {
        Self {
            intensity: Vec3::splat(intensity),
            falloff: Falloff::InverseSquare,
            range: None,
            direction: Vec3::NEG_Z,
            angle,
            exponent,
            soft_edge: 0.0,
        }
    }
}

/// A light infinitely far away: parallel rays of irradiance `E`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionalLight {
    /// Irradiance `E` on a surface facing the light, W/m² per channel.
    pub irradiance: Vec3,
    /// The direction the light travels, in the entity's local space (default −Z, as in glTF).
    pub direction: Vec3,
}

impl DirectionalLight {
    /// A light travelling along `direction` (not necessarily normalised).
    pub fn new(irradiance: Vec3, direction: Vec3) -> Self {
        Self {
            irradiance,
            direction,
        }
    }

    /// A light that comes *from* the direction with polar angle `theta` (from +Y, the zenith)
    /// and azimuth `phi` (from +X towards +Z), both in radians. `theta = 0` is a sun straight
    /// overhead, shining down −Y.
    pub fn from_angles(irradiance: Vec3, theta: f32, phi: f32) -> Self {
        Self::new(irradiance, -direction_from_angles(theta, phi))
    }
}

/// The unit vector with polar angle `theta` from +Y and azimuth `phi` from +X towards +Z.
pub fn direction_from_angles(theta: f32, phi: f32) -> Vec3 {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    Vec3::new(st * cp, ct, st * sp)
}

/// Uniform light from every direction. Several ambient lights add up.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct AmbientLight {
    /// Radiance `La`, W/(m²·sr) per channel.
    pub radiance: Vec3,
}

/// One light, resolved to world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WorldLight {
    /// A point light at `position`.
    Point {
        /// World position.
        position: Vec3,
        /// The light's parameters.
        light: PointLight,
    },
    /// A spot light at `position` pointing along the unit vector `axis`.
    Spot {
        /// World position.
        position: Vec3,
        /// Unit world-space axis of the cone.
        axis: Vec3,
        /// The light's parameters (its `direction` is superseded by `axis`).
        light: SpotLight,
    },
    /// A directional light travelling along the unit vector `direction`.
    Directional {
        /// Unit world-space direction of travel.
        direction: Vec3,
        /// Irradiance at normal incidence, W/m².
        irradiance: Vec3,
    },
}

impl WorldLight {
    /// Where the light is: a point or spot light's position; `None` for a directional light,
    /// which has none.
    pub fn position(&self) -> Option<Vec3> {
        match self {
            WorldLight::Point { position, .. } | WorldLight::Spot { position, .. } => {
                Some(*position)
            }
            WorldLight::Directional { .. } => None,
        }
    }
}

/// All of a world's lights in world space: what renderers consume.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LightSet {
    /// The sum of all ambient lights' radiance.
    pub ambient: Vec3,
    /// Point, spot and directional lights.
    pub lights: Vec<WorldLight>,
    /// For each of `lights`, in order: whether it casts shadows (its entity has no
    /// [`NoShadows`]).
    pub shadows: Vec<bool>,
    /// The environment image around the scene, if an entity carries one (the first visible
    /// one found).
    pub environment: Option<crate::environment::Environment>,
}

impl LightSet {
    /// Whether light `i` casts shadows (`false` for an index past the end).
    pub fn casts_shadows(&self, i: usize) -> bool {
        self.shadows.get(i).copied().unwrap_or(false)
    }

    /// Counts of (point, spot, directional) lights.
    pub fn counts(&self) -> (usize, usize, usize) {
        let mut c = (0, 0, 0);
        for l in &self.lights {
            match l {
                WorldLight::Point { .. } => c.0 += 1,
                WorldLight::Spot { .. } => c.1 += 1,
                WorldLight::Directional { .. } => c.2 += 1,
            }
        }
        c
    }
}

/// Gathers every light of `world` into world space.
///
/// Lights on entities with `Visible(false)` are off. A spot or directional light whose
/// direction has zero length (or becomes zero under its transform) is skipped, since it has no
/// defined direction.
pub fn collect_lights(world: &World) -> LightSet {
    let mut set = LightSet::default();
    let on = |v: Option<&Visible>| v.is_none_or(|v| v.0);
    for (light, vis) in world.query::<(&AmbientLight, Option<&Visible>)>().iter() {
        if on(vis) {
            set.ambient += light.radiance;
        }
    }
    set.environment = world
        .query::<(&crate::environment::Environment, Option<&Visible>)>()
        .iter()
        .find(|(_, vis)| on(*vis))
        .map(|(e, _)| *e);
    let place = |g: Option<&GlobalTransform>| g.copied().unwrap_or_default();
    type Placed<'a, L> = (
        &'a L,
        Option<&'a GlobalTransform>,
        Option<&'a Visible>,
        Option<&'a NoShadows>,
    );
    for (light, g, vis, dark) in world.query::<Placed<'_, PointLight>>().iter() {
        if on(vis) {
            set.lights.push(WorldLight::Point {
                position: place(g).translation(),
                light: *light,
            });
            set.shadows.push(dark.is_none());
        }
    }
    for (light, g, vis, dark) in world.query::<Placed<'_, SpotLight>>().iter() {
        let g = place(g);
        let axis = g.transform_vector(light.direction).normalize_or_zero();
        if on(vis) && axis != Vec3::ZERO {
            set.lights.push(WorldLight::Spot {
                position: g.translation(),
                axis,
                light: *light,
            });
            set.shadows.push(dark.is_none());
        }
    }
    for (light, g, vis, dark) in world.query::<Placed<'_, DirectionalLight>>().iter() {
        let direction = place(g)
            .transform_vector(light.direction)
            .normalize_or_zero();
        if on(vis) && direction != Vec3::ZERO {
            set.lights.push(WorldLight::Directional {
                direction,
                irradiance: light.irradiance,
            });
            set.shadows.push(dark.is_none());
        }
    }
    set
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transform::Transform;

    #[test]
    fn angles_follow_the_documented_convention() {
        let up = direction_from_angles(0.0, 1.234);
        assert!((up - Vec3::Y).length() < 1e-6);
        let x = direction_from_angles(std::f32::consts::FRAC_PI_2, 0.0);
        assert!((x - Vec3::X).length() < 1e-6);
        let z = direction_from_angles(std::f32::consts::FRAC_PI_2, std::f32::consts::FRAC_PI_2);
        assert!((z - Vec3::Z).length() < 1e-6);
        let sun = DirectionalLight::from_angles(Vec3::ONE, 0.0, 0.0);
        assert!((sun.direction - Vec3::NEG_Y).length() < 1e-6);
    }

    #[test]
    fn collect_resolves_world_space_and_skips_hidden() {
        let mut world = World::new();
        world.spawn((AmbientLight {
            radiance: Vec3::splat(0.1),
        },));
        world.spawn((AmbientLight {
            radiance: Vec3::splat(0.2),
        },));
        let t = Transform::looking_at(Vec3::new(0.0, 3.0, 0.0), Vec3::ZERO, Vec3::Z);
        world.spawn((
            SpotLight::new(1.0, 0.5, 1.0),
            GlobalTransform(t.to_affine()),
        ));
        world.spawn((PointLight::new(1.0), Visible(false)));
        world.spawn((DirectionalLight::new(Vec3::ONE, Vec3::ZERO),));
        let set = collect_lights(&world);
        assert!((set.ambient - Vec3::splat(0.3)).length() < 1e-6);
        assert_eq!(set.counts(), (0, 1, 0));
        let WorldLight::Spot { position, axis, .. } = set.lights[0] else {
            panic!("expected a spot light")
        };
        assert_eq!(position, Vec3::new(0.0, 3.0, 0.0));
        assert!((axis - Vec3::NEG_Y).length() < 1e-6, "{axis}");
    }
}
