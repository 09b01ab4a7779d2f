//! An entity's `hair` table translated into fur settings, checked.

use super::super::SceneHair;
use super::{Check, Cx, HairDef};
use crate::hair::{Fibre, FurSettings, MAX_STRAND_SEGMENTS, MAX_STRANDS};
use crate::mesh::Shape;

impl HairDef {
    /// The fur and fibre, every value checked; `shape` is what the fur grows on (its area
    /// bounds the strand count).
    pub(super) fn resolve(self, cx: &mut Cx, shape: &Shape) -> Check<SceneHair> {
        let d = FurSettings::default();
        let f = Fibre::default();
        let unit = |cx: &Cx, field: &str, v: Option<f32>, default: f32| {
            cx.in_range(field, v.unwrap_or(default), 0.0, 1.0)
        };
        let roughness = |cx: &Cx, field: &str, v: Option<f32>, default: f32| {
            cx.in_range(field, v.unwrap_or(default), 0.01, 1.0)
        };
        let segments = self.segments.unwrap_or(d.segments);
        if !(1..=MAX_STRAND_SEGMENTS).contains(&segments) {
            return cx.fail(
                "segments",
                format!("must be between 1 and {MAX_STRAND_SEGMENTS}, got {segments}"),
            );
        }
        let root_radius = cx.positive("root_radius", self.root_radius.unwrap_or(d.root_radius))?;
        let tip_radius = cx.in_range(
            "tip_radius",
            self.tip_radius.unwrap_or(d.tip_radius),
            0.0,
            f32::MAX,
        )?;
        let fur = FurSettings {
            density: cx.in_range("density", self.density.unwrap_or(d.density), 0.0, f32::MAX)?,
            length: cx.positive("length", self.length.unwrap_or(d.length))?,
            length_jitter: unit(cx, "length_jitter", self.length_jitter, d.length_jitter)?,
            segments,
            curl: cx.finite("curl", self.curl.unwrap_or(d.curl))?,
            jitter: unit(cx, "jitter", self.jitter, d.jitter)?,
            droop: cx.finite("droop", self.droop.unwrap_or(d.droop))?,
            root_radius,
            tip_radius,
            seed: self.seed.unwrap_or(d.seed),
        };
        let area = shape.build().surface_area();
        let strands = f64::from(area) * f64::from(fur.density);
        if strands > MAX_STRANDS as f64 {
            return cx.fail(
                "density",
                format!(
                    "asks for about {strands:.0} strands on this shape (area {area}); at most {MAX_STRANDS} fit"
                ),
            );
        }
        let fibre = Fibre {
            color: cx.non_negative("color", self.color.map_or(f.color, |c| c.0))?,
            specular: cx.non_negative("specular", self.specular.map_or(f.specular, |c| c.0))?,
            exponent: cx.in_range("exponent", self.exponent.unwrap_or(f.exponent), 0.0, 1e4)?,
            longitudinal_roughness: roughness(
                cx,
                "roughness",
                self.roughness,
                f.longitudinal_roughness,
            )?,
            azimuthal_roughness: roughness(
                cx,
                "azimuthal_roughness",
                self.azimuthal_roughness,
                f.azimuthal_roughness,
            )?,
            scale_tilt: cx
                .in_range(
                    "tilt",
                    self.tilt.unwrap_or(f.scale_tilt.to_degrees()),
                    -10.0,
                    10.0,
                )?
                .to_radians(),
            ior: cx.in_range("ior", self.ior.unwrap_or(f.ior), 1.0, 3.0)?,
        };
        Ok(SceneHair { fur, fibre })
    }
}
