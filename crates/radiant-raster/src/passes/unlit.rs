//! Unlit: emission and `ka·La` only, no light sources.

/// The pass's WGSL: its entry points `vs` and `fs`.
pub(crate) const SOURCE: &str = include_str!("unlit.wgsl");
