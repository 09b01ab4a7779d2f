//! Ray-cone footprints in UV units, and the texture coordinates at a point of a triangle.

use super::*;

/// Both UV sets' footprints of a point read at level 0.
pub(super) const NO_FOOTPRINT: [UvAxes; 2] = [UvAxes {
    along: Vec2::ZERO,
    across: Vec2::ZERO,
}; 2];

/// A ray cone's footprint on a surface in one UV set's units: the two axes (full widths) of
/// the ellipse the cone cuts from the surface's plane; zero where the ray had no cone.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UvAxes {
    /// Along the ray's direction in the plane: the cone's width over the cosine of its slant.
    pub along: Vec2,
    /// Across it: the cone's width.
    pub across: Vec2,
}

/// The footprint of a ray cone `width` wide arriving along `d` at triangle `prim` (world
/// corners `world`, unit geometric normal `ng`), in the units of each of the mesh's UV sets:
/// the ellipse's world axes, mapped through the triangle's own linear map from its plane to
/// UV (zero for a set the mesh lacks, or a degenerate triangle).
pub(super) fn uv_footprints(
    mesh: &Mesh,
    prim: u32,
    world: [Vec3; 3],
    ng: Vec3,
    d: Vec3,
    width: f32,
) -> [UvAxes; 2] {
    let d = d.normalize_or_zero();
    let cos = ng.dot(d).abs().max(1e-3);
    let (e1, e2) = (world[1] - world[0], world[2] - world[0]);
    // The ray's direction in the plane; any direction in it for a ray along the normal.
    let in_plane = d - ng * ng.dot(d);
    let along = if in_plane.length_squared() > 1e-12 {
        in_plane.normalize()
    } else {
        e1.normalize_or_zero()
    };
    let (along, across) = (along * (width / cos), ng.cross(along) * width);
    // A vector v in the plane is a e1 + b e2, with (a, b) from the Gram matrix of the edges.
    let (g11, g12, g22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let det = g11 * g22 - g12 * g12;
    let edge_coords = |v: Vec3| {
        let (r1, r2) = (v.dot(e1), v.dot(e2));
        ((g22 * r1 - g12 * r2) / det, (g11 * r2 - g12 * r1) / det)
    };
    let (a_along, a_across) = (edge_coords(along), edge_coords(across));
    let t = &mesh.indices[prim as usize * 3..prim as usize * 3 + 3];
    let of = |set: &[Vec2]| {
        if set.is_empty() {
            return UvAxes::default();
        }
        let uv = [0, 1, 2].map(|k| set.get(t[k] as usize).copied().unwrap_or_default());
        let (d1, d2) = (uv[1] - uv[0], uv[2] - uv[0]);
        let axes = UvAxes {
            along: d1 * a_along.0 + d2 * a_along.1,
            across: d1 * a_across.0 + d2 * a_across.1,
        };
        if axes.along.is_finite() && axes.across.is_finite() {
            axes
        } else {
            UvAxes::default()
        }
    };
    [of(&mesh.uvs), of(&mesh.uvs1)]
}

/// The texture coordinates of both of a mesh's UV sets at barycentric point `b` of triangle
/// `prim`, each where the mesh has it.
pub(super) fn uvs_at(mesh: &Mesh, prim: u32, b: [f32; 3]) -> [Option<Vec2>; 2] {
    let t = &mesh.indices[prim as usize * 3..prim as usize * 3 + 3];
    let at = |set: &[Vec2]| {
        (!set.is_empty()).then(|| {
            let uv = [0, 1, 2].map(|k| set.get(t[k] as usize).copied().unwrap_or_default());
            uv[0] * b[0] + uv[1] * b[1] + uv[2] * b[2]
        })
    };
    [at(&mesh.uvs), at(&mesh.uvs1)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    /// A triangle mapped to UV with a stretch along one edge, placed by assorted rotations,
    /// scales and windings: the footprint's axes in UV are the cone's ellipse on the plane
    /// (width across the ray, width / cos θ along it) carried by the triangle's own map.
    #[test]
    pub(super) fn footprints_are_the_cones_ellipse_in_uv_units() {
        let local = [
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, -1.0),
        ];
        // u = x / 2, v = −z / 4: one UV unit is 2 world units along x, 4 along z.
        let uv_of = |p: Vec3| Vec2::new(p.x / 2.0, -p.z / 4.0);
        for (k, (rotation, scale, reverse)) in [
            (Quat::IDENTITY, 1.0, false),
            (
                Quat::from_rotation_x(0.4) * Quat::from_rotation_z(1.1),
                3.0,
                false,
            ),
            (Quat::from_rotation_y(2.5), 0.01, true),
            (
                Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.2, 2.9),
                250.0,
                true,
            ),
        ]
        .into_iter()
        .enumerate()
        {
            let mut order = [0usize, 1, 2];
            if reverse {
                order.swap(1, 2);
            }
            let positions: Vec<Vec3> = order.iter().map(|&i| local[i]).collect();
            let uvs: Vec<Vec2> = positions.iter().map(|&p| uv_of(p)).collect();
            let mesh = Mesh {
                positions: positions.clone(),
                uvs,
                indices: vec![0, 1, 2],
                ..Mesh::default()
            };
            let world = [0, 1, 2].map(|i| rotation * (positions[i] * scale));
            let ng = (world[1] - world[0]).cross(world[2] - world[0]).normalize();
            // A ray 60° off the normal, leaning along the plane's local x.
            let x = rotation * Vec3::X;
            let d = (-ng * 0.5 + x * 0.75f32.sqrt()).normalize();
            let width = 0.1 * scale;
            let [f, none] = uv_footprints(&mesh, 0, world, ng, d, width);
            assert_eq!(none, UvAxes::default(), "case {k}: no second UV set");
            // Along: 2 × width along x, which is 1/2 a UV unit per world unit in u.
            let want_along = 2.0 * width / 2.0 / scale;
            assert!(
                (f.along.x.abs() - want_along).abs() < 1e-4 && f.along.y.abs() < 1e-4,
                "case {k}: along {:?}",
                f.along
            );
            // Across: width along z, 1/4 a UV unit per world unit in v.
            let want_across = width / 4.0 / scale;
            assert!(
                (f.across.y.abs() - want_across).abs() < 1e-4 && f.across.x.abs() < 1e-4,
                "case {k}: across {:?}",
                f.across
            );
            // Head on, both axes are the width; a degenerate triangle has no footprint.
            let [head_on, _] = uv_footprints(&mesh, 0, world, ng, -ng, width);
            let lengths = [head_on.along, head_on.across].map(|a| {
                // Back to world units through the map's scales.
                Vec2::new(a.x * 2.0, a.y * 4.0).length() * scale
            });
            assert!(
                lengths.iter().all(|l| (l - width).abs() < 1e-3 * width),
                "case {k}: head on {lengths:?}"
            );
            let flat = [world[0]; 3];
            let [degenerate, _] = uv_footprints(&mesh, 0, flat, ng, d, width);
            assert_eq!(degenerate, UvAxes::default(), "case {k}");
        }
    }
}
