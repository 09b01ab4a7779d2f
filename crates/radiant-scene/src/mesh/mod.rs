//! Triangle meshes: the [`Mesh`] asset, its validation, bounds, procedural generators and
//! vertex-normal computation.
//!
//! A mesh is an indexed triangle list with counter-clockwise front faces (as in glTF), or,
//! with a [`Topology`] of lines or points, an indexed line or point list (glTF's other
//! primitive modes, which have no surface: the raster passes draw them unlit, in their base
//! colour, and the tracers leave them out). Every vertex has a position and a normal (zero
//! for lines and points); UVs and tangents are optional. Meshes reach entities
//! through [`Handle<Mesh>`](crate::Handle) components that point into an
//! [`Assets<Mesh>`](crate::Assets) store.

mod bounds;
mod normals;
mod shapes;

pub use bounds::{Aabb, BoundingSphere};
pub use normals::{NormalWeighting, compute_vertex_normals};
pub use shapes::{MAX_ICOSPHERE_LEVEL, MAX_SEGMENTS, Shape};

use glam::{Vec2, Vec3, Vec4};
use thiserror::Error;

/// How a mesh's indices assemble into primitives: glTF's primitive `mode`, with strips, fans
/// and loops unrolled into lists.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Topology {
    /// Three indices per triangle (the default).
    #[default]
    Triangles,
    /// Two indices per line segment.
    Lines,
    /// One index per point.
    Points,
}

impl Topology {
    /// Indices per primitive.
    pub fn arity(self) -> usize {
        match self {
            Topology::Triangles => 3,
            Topology::Lines => 2,
            Topology::Points => 1,
        }
    }
}

/// An indexed triangle mesh, or line or point list (see [`Topology`]).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Mesh {
    /// Vertex positions, in the entity's local space.
    pub positions: Vec<Vec3>,
    /// Unit vertex normals, one per position.
    pub normals: Vec<Vec3>,
    /// Texture coordinates, one per position, or empty. `(0, 0)` is the top-left of the image,
    /// as in glTF.
    pub uvs: Vec<Vec2>,
    /// A second set of texture coordinates (glTF's `TEXCOORD_1`), one per position, or empty:
    /// what a [`TextureSlot`](crate::TextureSlot) with `uv_set` 1 reads. Tangents follow set 0.
    pub uvs1: Vec<Vec2>,
    /// Tangents (xyz, with the bitangent sign in w), one per position, if present.
    pub tangents: Option<Vec<Vec4>>,
    /// Linear RGBA vertex colours (glTF's `COLOR_0`), one per position, or empty. The colour
    /// multiplies the material's base colour.
    pub colors: Vec<Vec4>,
    /// Three indices per triangle, counter-clockwise seen from the front (or two per line, one
    /// per point, as `topology` says).
    pub indices: Vec<u32>,
    /// How the indices assemble into primitives.
    pub topology: Topology,
}

/// What is wrong with a mesh that cannot be rendered. See [`Mesh::validate`].
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum MeshError {
    /// The mesh has no vertices or no triangles.
    #[error("the mesh is empty ({vertices} vertices, {indices} indices)")]
    Empty {
        /// Number of vertices.
        vertices: usize,
        /// Number of indices.
        indices: usize,
    },
    /// The index count is not a multiple of three.
    #[error("{0} indices is not a whole number of triangles")]
    PartialTriangle(usize),
    /// A line list's index count is odd.
    #[error("{0} indices is not a whole number of line segments")]
    PartialLine(usize),
    /// An index points past the last vertex.
    #[error(
        "triangle {triangle} uses vertex {index}, but the mesh has only {vertex_count} vertices"
    )]
    IndexOutOfRange {
        /// The number of the triangle (or, for lines and points, the segment or point).
        triangle: usize,
        /// The offending index.
        index: u32,
        /// The number of vertices.
        vertex_count: usize,
    },
    /// A vertex attribute is NaN or infinite.
    #[error("{attribute} of vertex {vertex} is not finite")]
    NonFinite {
        /// `"position"`, `"normal"`, `"uv"` or `"tangent"`.
        attribute: &'static str,
        /// The vertex's index.
        vertex: usize,
    },
    /// An attribute array's length differs from the number of positions.
    #[error("the mesh has {len} {attribute}s for {expected} positions")]
    AttributeLength {
        /// The attribute.
        attribute: &'static str,
        /// Its length.
        len: usize,
        /// The number of positions.
        expected: usize,
    },
}

/// What [`Mesh::validate`] found in a mesh that is usable. Degenerate triangles and zero-length
/// normals are counted, not fatal: renderers skip or repair them.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct MeshReport {
    /// Number of vertices.
    pub vertices: usize,
    /// Number of triangles.
    pub triangles: usize,
    /// Triangles with (numerically) zero area or a repeated index.
    pub degenerate_triangles: usize,
    /// The first degenerate triangle, for error messages.
    pub first_degenerate: Option<usize>,
    /// Vertices whose normal has zero length.
    pub zero_normals: usize,
}

/// Whether a triangle has (numerically) zero area: a repeated vertex, or an area below f32
/// precision relative to its longest edge.
pub fn is_degenerate(a: Vec3, b: Vec3, c: Vec3) -> bool {
    let e1 = b - a;
    let e2 = c - a;
    let e3 = c - b;
    let longest = e1
        .length_squared()
        .max(e2.length_squared())
        .max(e3.length_squared());
    let twice_area = e1.cross(e2).length();
    // Written so that a NaN area also counts as degenerate.
    let has_area = twice_area > 1e-7 * longest;
    !has_area || longest == 0.0
}

impl Mesh {
    /// The total area of the triangles (0 for lines and points); indices out of range count
    /// nothing.
    pub fn surface_area(&self) -> f32 {
        if self.topology != Topology::Triangles {
            return 0.0;
        }
        let at = |i: u32| self.positions.get(i as usize).copied();
        self.indices
            .chunks_exact(3)
            .filter_map(|t| Some((at(t[0])?, at(t[1])?, at(t[2])?)))
            .map(|(a, b, c)| 0.5 * (b - a).cross(c - a).length())
            .sum()
    }

    /// A mesh from positions and indices, with normals computed by
    /// [`NormalWeighting::AngleWeighted`] and no UVs.
    pub fn from_triangles(positions: Vec<Vec3>, indices: Vec<u32>) -> Self {
        let mut mesh = Self {
            positions,
            indices,
            ..Self::default()
        };
        mesh.compute_normals(NormalWeighting::AngleWeighted);
        mesh
    }

    /// The number of triangles (0 for lines and points).
    pub fn triangle_count(&self) -> usize {
        self.triangle_indices().len() / 3
    }

    /// The three vertex indices of every triangle (none for lines and points).
    pub fn triangles(&self) -> impl Iterator<Item = [u32; 3]> + '_ {
        self.triangle_indices()
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
    }

    /// The indices, if they are triangles; empty for lines and points.
    pub fn triangle_indices(&self) -> &[u32] {
        match self.topology {
            Topology::Triangles => &self.indices,
            Topology::Lines | Topology::Points => &[],
        }
    }

    /// Replaces the normals with ones computed from the faces. See [`compute_vertex_normals`].
    pub fn compute_normals(&mut self, weighting: NormalWeighting) {
        self.normals = compute_vertex_normals(&self.positions, &self.indices, weighting);
    }

    /// The bounding box of the positions.
    pub fn aabb(&self) -> Aabb {
        Aabb::from_points(&self.positions)
    }

    /// A bounding sphere of the positions.
    pub fn bounding_sphere(&self) -> BoundingSphere {
        BoundingSphere::from_points(&self.positions)
    }

    /// Checks that the mesh can be rendered: it is not empty, its indices are in range, its
    /// attribute arrays match, and every value is finite. Degenerate triangles and zero-length
    /// normals are counted in the report, not rejected.
    pub fn validate(&self) -> Result<MeshReport, MeshError> {
        let n = self.positions.len();
        if n == 0 || self.indices.is_empty() {
            return Err(MeshError::Empty {
                vertices: n,
                indices: self.indices.len(),
            });
        }
        if !self.indices.len().is_multiple_of(self.topology.arity()) {
            return Err(match self.topology {
                Topology::Lines => MeshError::PartialLine(self.indices.len()),
                _ => MeshError::PartialTriangle(self.indices.len()),
            });
        }
        if let Some(at) = self.indices.iter().position(|&i| i as usize >= n) {
            return Err(MeshError::IndexOutOfRange {
                triangle: at / self.topology.arity(),
                index: self.indices[at],
                vertex_count: n,
            });
        }
        let lengths = [
            ("normal", self.normals.len(), false),
            ("uv", self.uvs.len(), true),
            ("second uv", self.uvs1.len(), true),
            ("color", self.colors.len(), true),
            ("tangent", self.tangents.as_ref().map_or(n, Vec::len), false),
        ];
        for (attribute, len, may_be_empty) in lengths {
            if len != n && !(may_be_empty && len == 0) {
                return Err(MeshError::AttributeLength {
                    attribute,
                    len,
                    expected: n,
                });
            }
        }
        let non_finite = |attribute, bad: Option<usize>| match bad {
            Some(vertex) => Err(MeshError::NonFinite { attribute, vertex }),
            None => Ok(()),
        };
        non_finite(
            "position",
            self.positions.iter().position(|p| !p.is_finite()),
        )?;
        non_finite("normal", self.normals.iter().position(|p| !p.is_finite()))?;
        non_finite("uv", self.uvs.iter().position(|p| !p.is_finite()))?;
        non_finite("second uv", self.uvs1.iter().position(|p| !p.is_finite()))?;
        non_finite("color", self.colors.iter().position(|p| !p.is_finite()))?;
        if let Some(t) = &self.tangents {
            non_finite("tangent", t.iter().position(|p| !p.is_finite()))?;
        }
        let mut report = MeshReport {
            vertices: n,
            triangles: self.triangle_count(),
            zero_normals: self
                .normals
                .iter()
                .filter(|v| v.length_squared() == 0.0)
                .count(),
            ..MeshReport::default()
        };
        // Every index is in range (checked above).
        for (triangle, [a, b, c]) in self.triangles().enumerate() {
            let p = |i: u32| self.positions[i as usize];
            if a == b || b == c || a == c || is_degenerate(p(a), p(b), p(c)) {
                report.degenerate_triangles += 1;
                report.first_degenerate.get_or_insert(triangle);
            }
        }
        Ok(report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> Mesh {
        Mesh::from_triangles(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![0, 1, 2])
    }

    #[test]
    fn validate_reports_each_error() {
        assert_eq!(tri().validate().unwrap().triangles, 1);
        assert!(matches!(
            Mesh::default().validate(),
            Err(MeshError::Empty { .. })
        ));
        let mut m = tri();
        m.indices = vec![0, 1, 3];
        assert_eq!(
            m.validate(),
            Err(MeshError::IndexOutOfRange {
                triangle: 0,
                index: 3,
                vertex_count: 3
            })
        );
        let mut m = tri();
        m.indices.push(0);
        assert_eq!(m.validate(), Err(MeshError::PartialTriangle(4)));
        let mut m = tri();
        m.positions[1].y = f32::INFINITY;
        assert_eq!(
            m.validate(),
            Err(MeshError::NonFinite {
                attribute: "position",
                vertex: 1
            })
        );
        let mut m = tri();
        m.normals.pop();
        assert!(matches!(
            m.validate(),
            Err(MeshError::AttributeLength {
                attribute: "normal",
                ..
            })
        ));
    }

    #[test]
    fn degenerate_triangles_are_counted_not_fatal() {
        let mut m = Mesh::from_triangles(
            vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::X * 2.0],
            vec![0, 1, 2, 0, 1, 3, 2, 2, 1],
        );
        m.normals[3] = Vec3::ZERO;
        let r = m.validate().unwrap();
        assert_eq!(r.degenerate_triangles, 2, "{r:?}");
        assert_eq!(r.first_degenerate, Some(1));
        assert_eq!(r.zero_normals, 1);
    }
}
