//! The per-entity choice of shading technique.

use std::fmt;
use std::str::FromStr;

/// Which technique renders an entity. Renderers group entities by this component and run one
/// pass per model that is present; an entity without it is drawn with [`Shading::Phong`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub enum Shading {
    /// Emission and `ka·La` only; no light sources.
    Unlit,
    /// One evaluation per face, with the face's geometric normal at its centroid.
    Flat,
    /// The full BRDF per vertex, colour interpolated across the triangle.
    Gouraud,
    /// The normal interpolated and renormalised, the BRDF (with the Phong lobe) per fragment.
    #[default]
    Phong,
    /// As [`Shading::Phong`], with the Blinn-Phong half-vector lobe.
    BlinnPhong,
    /// Shaded by the CPU ray tracer: shadows, mirror reflection and refraction.
    RayTraced,
}

impl Shading {
    /// Every model, in a fixed order.
    pub const ALL: [Shading; 6] = [
        Shading::Unlit,
        Shading::Flat,
        Shading::Gouraud,
        Shading::Phong,
        Shading::BlinnPhong,
        Shading::RayTraced,
    ];

    /// The model's name as written in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Shading::Unlit => "unlit",
            Shading::Flat => "flat",
            Shading::Gouraud => "gouraud",
            Shading::Phong => "phong",
            Shading::BlinnPhong => "blinn-phong",
            Shading::RayTraced => "ray-traced",
        }
    }

    /// Whether the specular lobe is Blinn-Phong's half vector (`true`) or Phong's mirror
    /// direction (`false`). Flat, Gouraud, Phong and ray-traced shading use Phong's lobe.
    pub fn uses_half_vector(self) -> bool {
        self == Shading::BlinnPhong
    }
}

impl fmt::Display for Shading {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The error for a shading name that is not one of [`Shading::ALL`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown shading model `{0}` (expected one of: unlit, flat, gouraud, phong, blinn-phong, ray-traced)"
)]
pub struct UnknownShading(pub String);

impl FromStr for Shading {
    type Err = UnknownShading;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let lower = s.to_ascii_lowercase().replace('_', "-");
        Shading::ALL
            .into_iter()
            .find(|m| m.name() == lower)
            .or(match lower.as_str() {
                "blinnphong" | "blinn" => Some(Shading::BlinnPhong),
                "raytraced" | "raytrace" | "ray-trace" => Some(Shading::RayTraced),
                _ => None,
            })
            .ok_or_else(|| UnknownShading(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for m in Shading::ALL {
            assert_eq!(m.name().parse::<Shading>(), Ok(m));
        }
        assert_eq!("Blinn_Phong".parse::<Shading>(), Ok(Shading::BlinnPhong));
        assert!("toon".parse::<Shading>().is_err());
    }
}
