//! Vertex normals computed from faces.

use glam::Vec3;

/// How [`compute_vertex_normals`] combines the normals of the faces around a vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum NormalWeighting {
    /// The textbook's `nᵢ = Σ nⱼ / K` over the K faces around the vertex, renormalised.
    /// Triangles that lie in one plane count as one face, as the textbook's faces are polygons:
    /// a cube corner gets `(1, 1, 1)/√3` however its squares were split into triangles.
    Average,
    /// Each face normal weighted by the face's angle at the vertex (Thürmer and Wüthrich).
    /// Independent of how a surface is triangulated; the default.
    #[default]
    AngleWeighted,
    /// Each face normal weighted by the face's area.
    AreaWeighted,
}

/// Unit normals for every vertex, from the triangles that use it.
///
/// Degenerate triangles contribute nothing, and indices out of range are skipped. A vertex that
/// no usable triangle touches gets +Y, so the result is always a unit vector and never NaN.
///
/// # Example
///
/// ```
/// use glam::Vec3;
/// use radiant_scene::{compute_vertex_normals, NormalWeighting};
///
/// let p = [Vec3::ZERO, Vec3::X, Vec3::Z];
/// let n = compute_vertex_normals(&p, &[0, 2, 1], NormalWeighting::Average);
/// assert!((n[0] - Vec3::Y).length() < 1e-6);
/// ```
pub fn compute_vertex_normals(
    positions: &[Vec3],
    indices: &[u32],
    weighting: NormalWeighting,
) -> Vec<Vec3> {
    let n = positions.len();
    let mut sums = vec![Vec3::ZERO; n];
    // For `Average`: the distinct face planes seen at each vertex.
    let mut seen: Vec<Vec<Vec3>> = match weighting {
        NormalWeighting::Average => vec![Vec::new(); n],
        _ => Vec::new(),
    };
    for t in indices.chunks_exact(3) {
        let idx = [t[0] as usize, t[1] as usize, t[2] as usize];
        if idx.iter().any(|&i| i >= n) {
            continue;
        }
        let [a, b, c] = idx.map(|i| positions[i]);
        if super::is_degenerate(a, b, c) || !(a.is_finite() && b.is_finite() && c.is_finite()) {
            continue;
        }
        let cross = (b - a).cross(c - a);
        let unit = cross.normalize();
        let corners = [(idx[0], a, b, c), (idx[1], b, c, a), (idx[2], c, a, b)];
        for (vertex, p, q, r) in corners {
            match weighting {
                NormalWeighting::Average => {
                    let planes = &mut seen[vertex];
                    if !planes.iter().any(|m| m.dot(unit) > 1.0 - 1e-6) {
                        planes.push(unit);
                        sums[vertex] += unit;
                    }
                }
                NormalWeighting::AngleWeighted => {
                    let angle = (q - p).angle_between(r - p);
                    if angle.is_finite() {
                        sums[vertex] += unit * angle;
                    }
                }
                NormalWeighting::AreaWeighted => sums[vertex] += cross,
            }
        }
    }
    sums.into_iter()
        .map(|s| {
            let len = s.length();
            if len > 0.0 && len.is_finite() {
                s / len
            } else {
                Vec3::Y
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube with 8 shared corners, split into 12 triangles with outward winding.
    fn shared_cube() -> (Vec<Vec3>, Vec<u32>) {
        let p: Vec<Vec3> = (0..8)
            .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32))
            .collect();
        #[rustfmt::skip]
        let quads = [
            [0, 2, 3, 1], // z = 0, normal -Z
            [4, 5, 7, 6], // z = 1, +Z
            [0, 1, 5, 4], // y = 0, -Y
            [2, 6, 7, 3], // y = 1, +Y
            [0, 4, 6, 2], // x = 0, -X
            [1, 3, 7, 5], // x = 1, +X
        ];
        let mut idx = Vec::new();
        for q in quads {
            idx.extend([q[0], q[1], q[2], q[0], q[2], q[3]]);
        }
        (p, idx)
    }

    #[test]
    fn cube_corner_average_is_textbook_formula() {
        let (p, idx) = shared_cube();
        for w in [NormalWeighting::Average, NormalWeighting::AngleWeighted] {
            let n = compute_vertex_normals(&p, &idx, w);
            for (i, (pos, normal)) in p.iter().zip(&n).enumerate() {
                // n = (n_x + n_y + n_z) / 3, normalised: the corner's direction from the centre.
                let want = (*pos - Vec3::splat(0.5)).normalize();
                let err = (*normal - want).length();
                assert!(
                    err < 1e-6,
                    "{w:?} corner {i}: expected {want}, got {normal}, |err| {err:e} > 1e-6"
                );
            }
        }
    }

    #[test]
    fn area_weighting_favours_big_faces() {
        // Two triangles meeting at vertex 0: a big one in the XZ plane and a small one in XY.
        let p = [
            Vec3::ZERO,
            Vec3::X * 10.0,
            Vec3::Z * -10.0,
            Vec3::X * 0.1,
            Vec3::Y * 0.1,
        ];
        let idx = [0, 1, 2, 0, 3, 4];
        let n = compute_vertex_normals(&p, &idx, NormalWeighting::AreaWeighted);
        assert!(n[0].y > 0.99, "{}", n[0]);
        let avg = compute_vertex_normals(&p, &idx, NormalWeighting::Average);
        let want = (Vec3::Y + Vec3::Z).normalize();
        assert!((avg[0] - want).length() < 1e-6, "{}", avg[0]);
    }

    #[test]
    fn untouched_and_bad_vertices_get_a_unit_normal() {
        let p = [Vec3::ZERO, Vec3::X, Vec3::X * 2.0, Vec3::NAN];
        let n = compute_vertex_normals(&p, &[0, 1, 2, 0, 1, 3, 0, 1, 9], NormalWeighting::Average);
        assert!(n.iter().all(|v| (v.length() - 1.0).abs() < 1e-6));
    }
}
