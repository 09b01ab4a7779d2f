//! Phong shading: the normal interpolated and renormalised, the BRDF with the material's lobe
//! per fragment (Blinn-Phong shading is this pass with a Blinn-Phong material).

/// The pass's WGSL: its entry points `vs` and `fs`.
pub(crate) const SOURCE: &str = include_str!("phong.wgsl");
