//! Gouraud shading: the full BRDF, specular included, evaluated per vertex; colour interpolated.

/// The pass's WGSL: its entry points `vs` and `fs`.
pub(crate) const SOURCE: &str = include_str!("gouraud.wgsl");
