//! Where and how often an entity's material is evaluated, and the shading models scene files
//! and the command line name.

use std::fmt;
use std::str::FromStr;

use crate::asset::Handle;
use crate::material::{Lobe, Material};
use crate::mesh::Mesh;

/// Where and how often an entity's material is evaluated: its evaluation frequency, or the
/// tracer. What is evaluated, the BRDF and its lobe, is the material's. Renderers group
/// entities by this component and run one pass per frequency that is present; an entity
/// without it is drawn with [`Shading::Phong`].
///
/// The textbook's Blinn-Phong shading is Phong shading of a material with the Blinn-Phong
/// lobe ([`Lobe::BlinnPhong`]); [`ShadingModel`] spells it `blinn-phong`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub enum Shading {
    /// Emission and `ka·La` only; no light sources.
    Unlit,
    /// One evaluation per face, with the face's geometric normal at its centroid.
    Flat,
    /// The full BRDF per vertex, colour interpolated across the triangle.
    Gouraud,
    /// The normal interpolated and renormalised, the BRDF per fragment.
    #[default]
    Phong,
    /// Shaded by the CPU ray tracer: shadows, mirror reflection and refraction.
    RayTraced,
    /// Diffuse global illumination solved once by radiosity and shown by Gouraud
    /// interpolation of the baked per-vertex radiance ([`RadiosityMesh`]). For materials
    /// with a diffuse part ([`Material::diffuse_fraction`]); any other keeps its own pass
    /// (see [`Shading::resolve`]). Until a solution is baked, the entity is drawn Gouraud.
    Radiosity,
}

impl Shading {
    /// Every frequency, in a fixed order.
    pub const ALL: [Shading; 6] = [
        Shading::Unlit,
        Shading::Flat,
        Shading::Gouraud,
        Shading::Phong,
        Shading::RayTraced,
        Shading::Radiosity,
    ];

    /// The frequency's name as written in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Shading::Unlit => "unlit",
            Shading::Flat => "flat",
            Shading::Gouraud => "gouraud",
            Shading::Phong => "phong",
            Shading::RayTraced => "ray-traced",
            Shading::Radiosity => "radiosity",
        }
    }

    /// What an entity is shaded with in a frame: `force` if the frame forces one, else the
    /// entity's own component, else [`Shading::Phong`].
    pub fn in_frame(own: Option<&Shading>, force: Option<Shading>) -> Shading {
        force.unwrap_or_else(|| own.copied().unwrap_or_default())
    }

    /// What an entity with `material` is shaded with in a frame: [`in_frame`](Self::in_frame),
    /// except that radiosity applies only to a material with a diffuse part
    /// ([`Material::diffuse_fraction`]). A mirror, glass, a measured table or a blended
    /// surface asked for radiosity (by a forced `--shading radiosity`, say) keeps its own
    /// frequency, or [`Shading::Phong`] if that is radiosity too. Every pass decides with this.
    pub fn resolve(own: Option<&Shading>, force: Option<Shading>, material: &Material) -> Shading {
        let s = Self::in_frame(own, force);
        if s != Shading::Radiosity || material.diffuse_fraction().is_some() {
            return s;
        }
        match own.copied().unwrap_or_default() {
            Shading::Radiosity => Shading::Phong,
            own => own,
        }
    }
}

/// The baked radiosity of an entity: a refined copy of its mesh (in its local space) whose
/// vertex colours are the incident irradiance / π at each vertex times the fraction of the
/// base colour that reflects diffusely, so that `kd · colour · texture + emission` is the
/// radiance shown. Written by the radiosity solver (`radiant-radiosity`) into the entity and
/// the store; the raster passes and `--backend cpu` draw it for entities shaded
/// [`Shading::Radiosity`], the path tracer ignores it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RadiosityMesh(pub Handle<Mesh>);

impl fmt::Display for Shading {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A shading model as scene files, the command line and the textbook name it: a frequency,
/// and, for `blinn-phong`, a lobe as well. `phong` and the others leave the lobe to the
/// material.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ShadingModel {
    /// Where and how often.
    pub shading: Shading,
    /// The lobe it imposes, if any.
    pub lobe: Option<Lobe>,
}

impl ShadingModel {
    /// Blinn-Phong: Phong shading with the half-vector lobe.
    pub const BLINN_PHONG: ShadingModel = ShadingModel {
        shading: Shading::Phong,
        lobe: Some(Lobe::BlinnPhong),
    };

    /// Every model, in a fixed order: the six frequencies, with `blinn-phong` after `phong`.
    pub const ALL: [ShadingModel; 7] = [
        ShadingModel::of(Shading::Unlit),
        ShadingModel::of(Shading::Flat),
        ShadingModel::of(Shading::Gouraud),
        ShadingModel::of(Shading::Phong),
        ShadingModel::BLINN_PHONG,
        ShadingModel::of(Shading::RayTraced),
        ShadingModel::of(Shading::Radiosity),
    ];

    /// The model of a frequency alone.
    pub const fn of(shading: Shading) -> Self {
        Self {
            shading,
            lobe: None,
        }
    }

    /// The model an entity shaded at `shading` with a material of lobe `lobe` shows:
    /// [`BLINN_PHONG`](Self::BLINN_PHONG) for Phong shading of a Blinn-Phong lobe, else the
    /// frequency alone (also for a material of a family without such a lobe, `None`).
    pub fn seen(shading: Shading, lobe: Option<Lobe>) -> Self {
        if shading == Shading::Phong && lobe == Some(Lobe::BlinnPhong) {
            Self::BLINN_PHONG
        } else {
            Self::of(shading)
        }
    }

    /// The model's name as written in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match (self.shading, self.lobe) {
            (Shading::Phong, Some(Lobe::BlinnPhong)) => "blinn-phong",
            (s, _) => s.name(),
        }
    }
}

impl From<Shading> for ShadingModel {
    fn from(shading: Shading) -> Self {
        Self::of(shading)
    }
}

impl fmt::Display for ShadingModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The error for a shading name that is not one of [`ShadingModel::ALL`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown shading model `{0}` (expected one of: unlit, flat, gouraud, phong, blinn-phong, ray-traced, radiosity)"
)]
pub struct UnknownShading(pub String);

impl FromStr for ShadingModel {
    type Err = UnknownShading;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let lower = s.to_ascii_lowercase().replace('_', "-");
        ShadingModel::ALL
            .into_iter()
            .find(|m| m.name() == lower)
            .or(match lower.as_str() {
                "blinnphong" | "blinn" => Some(ShadingModel::BLINN_PHONG),
                "raytraced" | "raytrace" | "ray-trace" => {
                    Some(ShadingModel::of(Shading::RayTraced))
                }
                _ => None,
            })
            .ok_or_else(|| UnknownShading(s.to_string()))
    }
}

/// A frequency by name; `blinn-phong`, which also names a lobe, is a [`ShadingModel`] and
/// not a `Shading`.
impl FromStr for Shading {
    type Err = UnknownShading;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.parse::<ShadingModel>()? {
            ShadingModel {
                shading,
                lobe: None,
            } => Ok(shading),
            _ => Err(UnknownShading(s.to_string())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for m in ShadingModel::ALL {
            assert_eq!(m.name().parse::<ShadingModel>(), Ok(m));
        }
        for s in Shading::ALL {
            assert_eq!(s.name().parse::<Shading>(), Ok(s));
        }
        assert_eq!(
            "Blinn_Phong".parse::<ShadingModel>(),
            Ok(ShadingModel::BLINN_PHONG)
        );
        assert!("blinn-phong".parse::<Shading>().is_err());
        assert!("toon".parse::<ShadingModel>().is_err());
    }

    #[test]
    fn blinn_phong_is_phong_shading_of_a_blinn_lobe() {
        let seen = |s, l| ShadingModel::seen(s, l).name();
        assert_eq!(seen(Shading::Phong, Some(Lobe::BlinnPhong)), "blinn-phong");
        assert_eq!(seen(Shading::Gouraud, Some(Lobe::BlinnPhong)), "gouraud");
        assert_eq!(seen(Shading::Phong, Some(Lobe::Phong)), "phong");
        assert_eq!(
            seen(Shading::Phong, None),
            "phong",
            "a family without the lobe"
        );
        assert_eq!(Shading::in_frame(Some(&Shading::Flat), None), Shading::Flat);
        assert_eq!(
            Shading::in_frame(Some(&Shading::Flat), Some(Shading::Gouraud)),
            Shading::Gouraud
        );
        assert_eq!(Shading::in_frame(None, None), Shading::Phong);
    }

    #[test]
    fn radiosity_applies_to_diffuse_materials_only() {
        let force = Some(Shading::Radiosity);
        let diffuse = Material::diffuse(glam::Vec3::splat(0.5));
        let mirror = Material::mirror(glam::Vec3::splat(0.9));
        assert_eq!(Shading::resolve(None, force, &diffuse), Shading::Radiosity);
        assert_eq!(
            Shading::resolve(Some(&Shading::RayTraced), force, &mirror),
            Shading::RayTraced
        );
        assert_eq!(
            Shading::resolve(Some(&Shading::Radiosity), None, &mirror),
            Shading::Phong
        );
        let metal = Material::metallic_roughness(glam::Vec3::ONE, 0.25, 0.5);
        assert_eq!(Shading::resolve(None, force, &metal), Shading::Radiosity);
    }
}
