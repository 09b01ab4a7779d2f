//! Flat shading: lighting evaluated once per face, with the face's geometric normal at its centroid, on the indexed mesh (no vertex splitting: the vertex shader reads the triangle's corners from storage buffers).

/// The pass's WGSL: its entry points `vs` and `fs`.
pub(crate) const SOURCE: &str = include_str!("flat.wgsl");
