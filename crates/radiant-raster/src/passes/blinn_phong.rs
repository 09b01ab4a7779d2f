//! Blinn-Phong shading: as Phong, with the half-vector lobe.

/// The pass's WGSL: its entry points `vs` and `fs`.
pub(crate) const SOURCE: &str = include_str!("blinn_phong.wgsl");
