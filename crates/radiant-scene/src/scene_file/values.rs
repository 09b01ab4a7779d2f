//! The scene file's values that TOML may write in more than one form: a colour as one number
//! or three, a plane's size as one number or two, a falloff as a name or a polynomial, a
//! shading model by its name.

use std::fmt;

use glam::Vec3;
use serde::Deserialize;
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};

use crate::light::Falloff;
use crate::shading::ShadingModel;

/// A colour or vector: one number for all three components, or an array of three.
#[derive(Clone, Copy)]
pub(super) struct Vec3Def(pub(super) Vec3);

impl<'de> Deserialize<'de> for Vec3Def {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Vec3Def;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number or an array of three numbers")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Vec3Def, E> {
                Ok(Vec3Def(Vec3::splat(v as f32)))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Vec3Def, E> {
                Ok(Vec3Def(Vec3::splat(v as f32)))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Vec3Def, E> {
                Ok(Vec3Def(Vec3::splat(v as f32)))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Vec3Def, A::Error> {
                let a = <[f32; 3]>::deserialize(de::value::SeqAccessDeserializer::new(seq))?;
                Ok(Vec3Def(Vec3::from(a)))
            }
        }
        d.deserialize_any(V)
    }
}

/// A plane's size: one number for a square, or `[x, z]`.
#[derive(Clone, Copy)]
pub(super) struct SizeDef(pub(super) [f32; 2]);

impl<'de> Deserialize<'de> for SizeDef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = SizeDef;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number or an array of two numbers")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<SizeDef, E> {
                Ok(SizeDef([v as f32; 2]))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<SizeDef, E> {
                Ok(SizeDef([v as f32; 2]))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<SizeDef, E> {
                Ok(SizeDef([v as f32; 2]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<SizeDef, A::Error> {
                Ok(SizeDef(<[f32; 2]>::deserialize(
                    de::value::SeqAccessDeserializer::new(seq),
                )?))
            }
        }
        d.deserialize_any(V)
    }
}

/// `"inverse-square"`, `"inverse"`, or a table `{ c = …, l = …, q = … }`.
#[derive(Clone, Copy)]
pub(super) struct FalloffDef(pub(super) Falloff);

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PolynomialDef {
    #[serde(default)]
    c: f32,
    #[serde(default)]
    l: f32,
    #[serde(default)]
    q: f32,
}

const FALLOFF_NAMES: &[&str] = &["inverse-square", "inverse"];

impl<'de> Deserialize<'de> for FalloffDef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = FalloffDef;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(r#""inverse-square", "inverse", or a table { c = …, l = …, q = … }"#)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<FalloffDef, E> {
                match v {
                    "inverse-square" => Ok(FalloffDef(Falloff::InverseSquare)),
                    "inverse" => Ok(FalloffDef(Falloff::Inverse)),
                    _ => Err(E::unknown_variant(v, FALLOFF_NAMES)),
                }
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<FalloffDef, A::Error> {
                let p = PolynomialDef::deserialize(de::value::MapAccessDeserializer::new(map))?;
                Ok(FalloffDef(Falloff::Polynomial {
                    c: p.c,
                    l: p.l,
                    q: p.q,
                }))
            }
        }
        d.deserialize_any(V)
    }
}

const SHADING_NAMES: &[&str] = &[
    "unlit",
    "flat",
    "gouraud",
    "phong",
    "blinn-phong",
    "ray-traced",
];

#[derive(Clone, Copy)]
pub(super) struct ShadingDef(pub(super) ShadingModel);

impl<'de> Deserialize<'de> for ShadingDef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        ShadingModel::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .map(ShadingDef)
            .ok_or_else(|| de::Error::unknown_variant(&s, SHADING_NAMES))
    }
}
