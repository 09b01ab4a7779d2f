//! Phong shading: the normal interpolated and renormalised, the BRDF with Phong's lobe per fragment.

/// The pass's WGSL: its entry points `vs` and `fs`.
pub(crate) const SOURCE: &str = include_str!("phong.wgsl");
