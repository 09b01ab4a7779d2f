//! Radiosity: the baked per-vertex irradiance / π, interpolated (Gouraud) and multiplied by the
//! base colour per pixel, plus the emission; no light is evaluated.

/// The pass's WGSL: its entry points `vs` and `fs`.
pub(crate) const SOURCE: &str = include_str!("radiosity.wgsl");
