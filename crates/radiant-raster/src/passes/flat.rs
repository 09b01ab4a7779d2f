//! Flat shading: lighting evaluated once per face, with the face's geometric normal at its centroid, drawn indexed with a provoking vertex of its own per triangle (`FlatDraw`); the vertex shader reads its corner and its triangle's face record from storage buffers.

/// The pass's WGSL: its entry points `vs` and `fs`.
pub(crate) const SOURCE: &str = include_str!("flat.wgsl");
