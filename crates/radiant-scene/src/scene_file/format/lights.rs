//! A scene file's `[[lights]]` tables translated into scene lights, each type's fields
//! checked.

use glam::Vec3;

use super::super::error::PathStep;
use super::super::values::Vec3Def;
use super::super::{LightKind, SceneLight};
use super::{Check, Cx, LightDef, LightType};
use crate::light::{
    AmbientLight, DirectionalLight, Falloff, PointLight, SpotLight, direction_from_angles,
};
use crate::transform::Transform;

impl LightDef {
    pub(super) fn resolve(self, cx: &mut Cx) -> Check<SceneLight> {
        let what = match self.kind {
            LightType::Point => "a point light",
            LightType::Spot => "a spot light",
            LightType::Directional => "a directional light",
            LightType::Ambient => "an ambient light",
        };
        // Which optional fields each type accepts.
        let allowed: &[&str] = match self.kind {
            LightType::Point => &["position", "intensity", "falloff", "range"],
            LightType::Spot => &[
                "position",
                "direction",
                "look_at",
                "intensity",
                "falloff",
                "range",
                "angle",
                "exponent",
                "soft_edge",
            ],
            LightType::Directional => &["direction", "theta", "phi", "irradiance"],
            LightType::Ambient => &["radiance"],
        };
        let present = [
            ("position", self.position.is_some()),
            ("direction", self.direction.is_some()),
            ("look_at", self.look_at.is_some()),
            ("intensity", self.intensity.is_some()),
            ("irradiance", self.irradiance.is_some()),
            ("radiance", self.radiance.is_some()),
            ("falloff", self.falloff.is_some()),
            ("range", self.range.is_some()),
            ("angle", self.angle.is_some()),
            ("exponent", self.exponent.is_some()),
            ("soft_edge", self.soft_edge.is_some()),
            ("theta", self.theta.is_some()),
            ("phi", self.phi.is_some()),
        ];
        for (field, is_set) in present {
            if is_set && !allowed.contains(&field) {
                return Err(cx.unexpected(field, what));
            }
        }
        let required = |cx: &Cx, field: &str, v: Option<Vec3Def>| -> Check<Vec3> {
            match v {
                Some(v) => cx.non_negative(field, v.0),
                None => cx.fail("", format!("{what} needs `{field}`")),
            }
        };
        let range = match self.range {
            Some(r) => Some(cx.positive("range", r)?),
            None => None,
        };
        let falloff = match self.falloff.map(|f| f.0) {
            Some(Falloff::Polynomial { c, l, q }) => {
                cx.with(PathStep::Key("falloff".into()), |cx| {
                    for (f, v) in [("c", c), ("l", l), ("q", q)] {
                        if cx.finite(f, v)? < 0.0 {
                            return cx.fail(f, format!("must not be negative, got {v}"));
                        }
                    }
                    if c + l + q <= 0.0 {
                        return cx.fail("", "at least one of `c`, `l`, `q` must be positive");
                    }
                    Ok(())
                })?;
                Falloff::Polynomial { c, l, q }
            }
            Some(f) => f,
            None => Falloff::InverseSquare,
        };
        let position = cx.vec3("position", self.position.unwrap_or([0.0; 3]))?;
        let (transform, light) = match self.kind {
            LightType::Point => (
                Transform::from_translation(position),
                LightKind::Point(PointLight {
                    intensity: required(cx, "intensity", self.intensity)?,
                    falloff,
                    range,
                }),
            ),
            LightType::Spot => {
                let direction = match (self.direction, self.look_at) {
                    (Some(_), Some(_)) => {
                        return Err(
                            cx.unexpected("look_at", "a spot light that already has `direction`")
                        );
                    }
                    (Some(d), None) => cx.vec3("direction", d)?,
                    (None, Some(t)) => cx.vec3("look_at", t)? - position,
                    (None, None) => {
                        return cx.fail("", "a spot light needs `direction` or `look_at`");
                    }
                };
                if direction.length_squared() == 0.0 {
                    return cx.fail("direction", "must not be the zero vector");
                }
                let angle = match self.angle {
                    Some(a) => cx.in_range("angle", a, 0.0, 180.0)?,
                    None => {
                        return cx.fail(
                            "",
                            "a spot light needs `angle` (the cone half-angle, degrees)",
                        );
                    }
                };
                let exponent = cx.finite("exponent", self.exponent.unwrap_or(0.0))?;
                if exponent < 0.0 {
                    return cx.fail("exponent", format!("must not be negative, got {exponent}"));
                }
                let soft_edge =
                    cx.in_range("soft_edge", self.soft_edge.unwrap_or(0.0), 0.0, angle)?;
                (
                    Transform::from_translation(position),
                    LightKind::Spot(SpotLight {
                        intensity: required(cx, "intensity", self.intensity)?,
                        falloff,
                        range,
                        direction: direction.normalize(),
                        angle: angle.to_radians(),
                        exponent,
                        soft_edge: soft_edge.to_radians(),
                    }),
                )
            }
            LightType::Directional => {
                let irradiance = required(cx, "irradiance", self.irradiance)?;
                let light = match (self.direction, self.theta, self.phi) {
                    (Some(d), None, None) => {
                        let d = cx.vec3("direction", d)?;
                        if d.length_squared() == 0.0 {
                            return cx.fail("direction", "must not be the zero vector");
                        }
                        DirectionalLight::new(irradiance, d.normalize())
                    }
                    (None, Some(theta), phi) => {
                        let theta = cx.in_range("theta", theta, 0.0, 180.0)?;
                        let phi = cx.finite("phi", phi.unwrap_or(0.0))?;
                        let from = direction_from_angles(theta.to_radians(), phi.to_radians());
                        DirectionalLight::new(irradiance, -from)
                    }
                    (Some(_), _, _) => {
                        let f = if self.theta.is_some() { "theta" } else { "phi" };
                        return Err(
                            cx.unexpected(f, "a directional light that already has `direction`")
                        );
                    }
                    (None, None, _) => {
                        return cx.fail(
                            "",
                            "a directional light needs `direction` or `theta` (and `phi`)",
                        );
                    }
                };
                (Transform::IDENTITY, LightKind::Directional(light))
            }
            LightType::Ambient => (
                Transform::IDENTITY,
                LightKind::Ambient(AmbientLight {
                    radiance: required(cx, "radiance", self.radiance)?,
                }),
            ),
        };
        Ok(SceneLight {
            name: self.name,
            transform,
            light,
            shadows: self.shadows.unwrap_or(true),
        })
    }
}
