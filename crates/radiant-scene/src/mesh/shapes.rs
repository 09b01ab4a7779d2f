//! Procedural meshes with exact normals and UVs.
//!
//! Every generator clamps its parameters to a sane range instead of panicking: at least 3
//! segments around, at least 1 ring or subdivision, and sizes taken by absolute value. Each
//! shape's normals are the analytic surface normals, not face averages.

use std::collections::HashMap;
use std::f32::consts::{PI, TAU};

use glam::{Vec2, Vec3};

use super::Mesh;

/// The largest icosphere level [`Mesh::icosphere`] builds: 20·4⁸ ≈ 1.3 M triangles.
pub const MAX_ICOSPHERE_LEVEL: u32 = 8;

/// The most segments, rings or subdivisions along one parameter of a generator.
pub const MAX_SEGMENTS: u32 = 4096;

fn segs(n: u32, min: u32) -> u32 {
    n.clamp(min, MAX_SEGMENTS)
}

/// Builds the two triangles of every cell of a `(rows+1) × (cols+1)` vertex grid, wound so that
/// each faces along its vertices' normals. Cells whose triangles collapse (at a pole) emit only
/// the triangle that has area.
fn grid_triangles(mesh: &mut Mesh, base: u32, rows: u32, cols: u32) {
    let at = |i: u32, j: u32| base + i * (cols + 1) + j;
    for i in 0..rows {
        for j in 0..cols {
            let quad = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
            for t in [[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]] {
                push_oriented(mesh, t);
            }
        }
    }
}

/// Appends triangle `t`, flipped if needed to face along its vertex normals, unless it is
/// degenerate.
fn push_oriented(mesh: &mut Mesh, t: [u32; 3]) {
    let p = t.map(|i| mesh.positions[i as usize]);
    if super::is_degenerate(p[0], p[1], p[2]) {
        return;
    }
    let face = (p[1] - p[0]).cross(p[2] - p[0]);
    let normal: Vec3 = t.iter().map(|&i| mesh.normals[i as usize]).sum();
    if face.dot(normal) >= 0.0 {
        mesh.indices.extend(t);
    } else {
        mesh.indices.extend([t[0], t[2], t[1]]);
    }
}

fn push_vertex(mesh: &mut Mesh, p: Vec3, n: Vec3, uv: Vec2) -> u32 {
    let i = mesh.positions.len() as u32;
    mesh.positions.push(p);
    mesh.normals.push(n);
    mesh.uvs.push(uv);
    i
}

/// The spherical UV of a unit direction: `u` is the azimuth from +Z towards +X over 2π, `v` is
/// the polar angle from +Y over π (so `v = 0` is the north pole, at the top of the image).
fn sphere_uv(d: Vec3) -> Vec2 {
    let mut u = d.x.atan2(d.z) / TAU;
    if u < 0.0 {
        u += 1.0;
    }
    Vec2::new(u, d.y.clamp(-1.0, 1.0).acos() / PI)
}

impl Mesh {
    /// A latitude–longitude sphere of `radius` around the origin, with `segments` around the Y
    /// axis and `rings` from pole to pole. The seam and the poles have duplicated vertices, so
    /// UVs are continuous everywhere else.
    pub fn uv_sphere(radius: f32, segments: u32, rings: u32) -> Self {
        let (radius, segments, rings) = (radius.abs(), segs(segments, 3), segs(rings, 2));
        let mut mesh = Mesh::default();
        for i in 0..=rings {
            let theta = PI * i as f32 / rings as f32;
            for j in 0..=segments {
                let phi = TAU * j as f32 / segments as f32;
                let d = Vec3::new(
                    theta.sin() * phi.sin(),
                    theta.cos(),
                    theta.sin() * phi.cos(),
                );
                let uv = Vec2::new(j as f32 / segments as f32, i as f32 / rings as f32);
                push_vertex(&mut mesh, d * radius, d, uv);
            }
        }
        grid_triangles(&mut mesh, 0, rings, segments);
        mesh
    }

    /// A geodesic sphere: an icosahedron subdivided `level` times (each level splits every
    /// triangle into four), projected onto the sphere of `radius`. Level 0 has 20 triangles,
    /// level `k` has 20·4ᵏ; `level` is capped at [`MAX_ICOSPHERE_LEVEL`]. UVs are spherical,
    /// with vertices duplicated along the seam and at the poles.
    pub fn icosphere(radius: f32, level: u32) -> Self {
        let radius = radius.abs();
        let t = (1.0 + 5f32.sqrt()) / 2.0;
        let mut dirs: Vec<Vec3> = [
            (-1.0, t, 0.0),
            (1.0, t, 0.0),
            (-1.0, -t, 0.0),
            (1.0, -t, 0.0),
            (0.0, -1.0, t),
            (0.0, 1.0, t),
            (0.0, -1.0, -t),
            (0.0, 1.0, -t),
            (t, 0.0, -1.0),
            (t, 0.0, 1.0),
            (-t, 0.0, -1.0),
            (-t, 0.0, 1.0),
        ]
        .iter()
        .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
        .collect();
        #[rustfmt::skip]
        let mut faces: Vec<[u32; 3]> = vec![
            [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
            [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
            [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
            [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
        ];
        for _ in 0..level.min(MAX_ICOSPHERE_LEVEL) {
            let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
            let mut mid = |a: u32, b: u32, dirs: &mut Vec<Vec3>| {
                *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    dirs.push((dirs[a as usize] + dirs[b as usize]).normalize());
                    dirs.len() as u32 - 1
                })
            };
            let mut next = Vec::with_capacity(faces.len() * 4);
            for [a, b, c] in faces {
                let ab = mid(a, b, &mut dirs);
                let bc = mid(b, c, &mut dirs);
                let ca = mid(c, a, &mut dirs);
                next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
            }
            faces = next;
        }

        let mut mesh = Mesh::default();
        for &d in &dirs {
            push_vertex(&mut mesh, d * radius, d, sphere_uv(d));
        }
        // Fix the UV seam: a triangle spanning u = 0/1 gets copies of its low-u vertices with
        // u + 1. At a pole, u is undefined: each triangle gets its own pole vertex with the mean
        // u of its other two corners.
        let mut seam_copy: HashMap<u32, u32> = HashMap::new();
        for face in faces {
            let mut tri = face;
            // Poles are original vertices, so `dirs` (indexed like the first vertices) suffices.
            let is_pole = |i: u32| {
                let d = dirs.get(i as usize).copied().unwrap_or(Vec3::X);
                d.x * d.x + d.z * d.z < 1e-10
            };
            let us: Vec<f32> = tri
                .iter()
                .filter(|&&i| !is_pole(i))
                .map(|&i| mesh.uvs[i as usize].x)
                .collect();
            let spans_seam = us.iter().cloned().fold(f32::MIN, f32::max)
                - us.iter().cloned().fold(f32::MAX, f32::min)
                > 0.5;
            for slot in tri.iter_mut() {
                let i = *slot;
                if spans_seam && !is_pole(i) && mesh.uvs[i as usize].x < 0.5 {
                    *slot = *seam_copy.entry(i).or_insert_with(|| {
                        let (p, n, uv) = (
                            mesh.positions[i as usize],
                            mesh.normals[i as usize],
                            mesh.uvs[i as usize],
                        );
                        push_vertex(&mut mesh, p, n, uv + Vec2::X)
                    });
                }
            }
            for k in 0..3 {
                let i = tri[k];
                if is_pole(i) {
                    let others: Vec<f32> = (0..3)
                        .filter(|&m| m != k)
                        .map(|m| mesh.uvs[tri[m] as usize].x)
                        .collect();
                    let u = others.iter().sum::<f32>() / others.len() as f32;
                    let (p, n, v) = (
                        mesh.positions[i as usize],
                        mesh.normals[i as usize],
                        mesh.uvs[i as usize].y,
                    );
                    tri[k] = push_vertex(&mut mesh, p, n, Vec2::new(u, v));
                }
            }
            push_oriented(&mut mesh, tri);
        }
        mesh
    }

    /// An axis-aligned cube of edge `size` centred on the origin: 24 vertices (4 per face, so
    /// each face has its own normal) and 12 triangles. Each face's UVs span `[0, 1]²`.
    pub fn cube(size: f32) -> Self {
        let h = size.abs() * 0.5;
        let mut mesh = Mesh::default();
        let faces = [
            (Vec3::X, Vec3::NEG_Z, Vec3::Y),
            (Vec3::NEG_X, Vec3::Z, Vec3::Y),
            (Vec3::Y, Vec3::X, Vec3::NEG_Z),
            (Vec3::NEG_Y, Vec3::X, Vec3::Z),
            (Vec3::Z, Vec3::X, Vec3::Y),
            (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
        ];
        for (n, right, up) in faces {
            let base = mesh.positions.len() as u32;
            for (du, dv) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
                let p = (n + right * (2.0 * du - 1.0) + up * (1.0 - 2.0 * dv)) * h;
                push_vertex(&mut mesh, p, n, Vec2::new(du, dv));
            }
            push_oriented(&mut mesh, [base, base + 1, base + 2]);
            push_oriented(&mut mesh, [base, base + 2, base + 3]);
        }
        mesh
    }

    /// A rectangle in the XZ plane, facing +Y, `size_x × size_z` metres, centred on the origin,
    /// split into `subdivisions × subdivisions` cells. UVs span `[0, 1]²`, `u` along +X and `v`
    /// along +Z.
    pub fn plane(size_x: f32, size_z: f32, subdivisions: u32) -> Self {
        let (sx, sz, n) = (size_x.abs(), size_z.abs(), segs(subdivisions, 1));
        let mut mesh = Mesh::default();
        for i in 0..=n {
            for j in 0..=n {
                let uv = Vec2::new(j as f32 / n as f32, i as f32 / n as f32);
                let p = Vec3::new((uv.x - 0.5) * sx, 0.0, (uv.y - 0.5) * sz);
                push_vertex(&mut mesh, p, Vec3::Y, uv);
            }
        }
        grid_triangles(&mut mesh, 0, n, n);
        mesh
    }

    /// A torus around the Y axis: the tube's centre circle has radius `major`, the tube has
    /// radius `minor`. `segments` go around the Y axis and `sides` around the tube. `u` follows
    /// the big circle, `v` the tube.
    pub fn torus(major: f32, minor: f32, segments: u32, sides: u32) -> Self {
        let (major, minor) = (major.abs(), minor.abs());
        let (segments, sides) = (segs(segments, 3), segs(sides, 3));
        let mut mesh = Mesh::default();
        for i in 0..=sides {
            let psi = TAU * i as f32 / sides as f32;
            for j in 0..=segments {
                let phi = TAU * j as f32 / segments as f32;
                let around = Vec3::new(phi.sin(), 0.0, phi.cos());
                let n = around * psi.cos() + Vec3::Y * psi.sin();
                let p = around * major + n * minor;
                let uv = Vec2::new(j as f32 / segments as f32, i as f32 / sides as f32);
                push_vertex(&mut mesh, p, n, uv);
            }
        }
        grid_triangles(&mut mesh, 0, sides, segments);
        mesh
    }

    /// A capped cylinder around the Y axis, `height` tall and centred on the origin, with
    /// `segments` around. The side has its own vertices (radial normals; `u` around, `v` down
    /// from the top), and each cap has its own (axial normals; planar UVs).
    pub fn cylinder(radius: f32, height: f32, segments: u32) -> Self {
        let (r, h, segments) = (radius.abs(), height.abs() * 0.5, segs(segments, 3));
        let mut mesh = Mesh::default();
        for (i, y) in [h, -h].into_iter().enumerate() {
            for j in 0..=segments {
                let phi = TAU * j as f32 / segments as f32;
                let n = Vec3::new(phi.sin(), 0.0, phi.cos());
                let uv = Vec2::new(j as f32 / segments as f32, i as f32);
                push_vertex(&mut mesh, n * r + Vec3::Y * y, n, uv);
            }
        }
        grid_triangles(&mut mesh, 0, 1, segments);
        for y in [h, -h] {
            let n = Vec3::Y * y.signum();
            let centre = push_vertex(&mut mesh, Vec3::Y * y, n, Vec2::splat(0.5));
            let ring = mesh.positions.len() as u32;
            for j in 0..segments {
                let phi = TAU * j as f32 / segments as f32;
                let (s, c) = phi.sin_cos();
                let uv = Vec2::new(0.5 + 0.5 * s, 0.5 - 0.5 * c * y.signum());
                push_vertex(&mut mesh, Vec3::new(s * r, y, c * r), n, uv);
            }
            for j in 0..segments {
                push_oriented(&mut mesh, [centre, ring + j, ring + (j + 1) % segments]);
            }
        }
        mesh
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all_shapes() -> Vec<(&'static str, Mesh)> {
        vec![
            ("uv_sphere", Mesh::uv_sphere(1.5, 32, 16)),
            ("icosphere0", Mesh::icosphere(1.0, 0)),
            ("icosphere3", Mesh::icosphere(2.0, 3)),
            ("cube", Mesh::cube(2.0)),
            ("plane", Mesh::plane(4.0, 2.0, 3)),
            ("torus", Mesh::torus(1.0, 0.25, 24, 12)),
            ("cylinder", Mesh::cylinder(0.5, 2.0, 20)),
        ]
    }

    #[test]
    fn every_shape_is_valid_and_faces_along_its_normals() {
        for (name, m) in all_shapes() {
            let report = m.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(report.degenerate_triangles, 0, "{name}");
            assert_eq!(m.uvs.len(), m.positions.len(), "{name}");
            for (t, [a, b, c]) in m.triangles().enumerate() {
                let p = [a, b, c].map(|i| m.positions[i as usize]);
                let face = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
                for i in [a, b, c] {
                    let n = m.normals[i as usize];
                    assert!(
                        (n.length() - 1.0).abs() < 1e-5,
                        "{name}: normal {n} not unit"
                    );
                    assert!(
                        face.dot(n) > 0.0,
                        "{name}: triangle {t} faces away from its normals"
                    );
                }
            }
        }
    }

    #[test]
    fn sphere_normals_are_exact() {
        for (name, m, r) in [
            ("uv_sphere", Mesh::uv_sphere(1.5, 48, 24), 1.5),
            ("icosphere", Mesh::icosphere(2.0, 4), 2.0),
        ] {
            let mut worst = 0.0f32;
            for (p, n) in m.positions.iter().zip(&m.normals) {
                worst = worst.max((*n - *p / r).length());
                worst = worst.max((p.length() - r).abs() / r);
            }
            assert!(
                worst <= 1e-6,
                "{name}: normal error {worst:e} > tolerance 1e-6"
            );
        }
    }

    #[test]
    fn icosphere_counts_and_seam() {
        for level in 0..4 {
            let m = Mesh::icosphere(1.0, level);
            assert_eq!(m.triangle_count(), 20 * 4usize.pow(level));
        }
        // No triangle's UVs may wrap around the seam.
        let m = Mesh::icosphere(1.0, 3);
        for [a, b, c] in m.triangles() {
            let us = [a, b, c].map(|i| m.uvs[i as usize].x);
            let span = us.iter().cloned().fold(f32::MIN, f32::max)
                - us.iter().cloned().fold(f32::MAX, f32::min);
            assert!(span < 0.5, "triangle spans u = {us:?}");
        }
    }

    #[test]
    fn uv_sphere_uvs_match_positions() {
        let m = Mesh::uv_sphere(1.0, 16, 8);
        for (p, uv) in m.positions.iter().zip(&m.uvs) {
            let v = p.y.clamp(-1.0, 1.0).acos() / PI;
            assert!((uv.y - v).abs() < 1e-5, "{p} {uv}");
            if p.x.abs() + p.z.abs() > 1e-3 {
                let u = sphere_uv(*p).x;
                let du = (uv.x - u).abs();
                assert!(du < 1e-5 || (du - 1.0).abs() < 1e-5, "{p} {uv} want u {u}");
            }
        }
    }

    #[test]
    fn silly_parameters_do_not_panic() {
        let m = Mesh::uv_sphere(-1.0, 0, 0);
        assert!(m.validate().is_ok());
        assert!(
            Mesh::torus(1.0, 0.0, 1, 1).validate().is_ok()
                || Mesh::torus(1.0, 0.0, 1, 1).indices.is_empty()
        );
        assert_eq!(
            Mesh::icosphere(1.0, 99).triangle_count(),
            20 * 4usize.pow(MAX_ICOSPHERE_LEVEL)
        );
    }
}

/// A procedural mesh and its parameters, as named in scene files. [`Shape::build`] makes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// [`Mesh::uv_sphere`].
    UvSphere {
        /// Radius, metres.
        radius: f32,
        /// Segments around the Y axis.
        segments: u32,
        /// Rings from pole to pole.
        rings: u32,
    },
    /// [`Mesh::icosphere`].
    Icosphere {
        /// Radius, metres.
        radius: f32,
        /// Subdivision level.
        level: u32,
    },
    /// [`Mesh::cube`].
    Cube {
        /// Edge length, metres.
        size: f32,
    },
    /// [`Mesh::plane`].
    Plane {
        /// Extent along X, metres.
        size_x: f32,
        /// Extent along Z, metres.
        size_z: f32,
        /// Cells along each side.
        subdivisions: u32,
    },
    /// [`Mesh::torus`].
    Torus {
        /// Radius of the tube's centre circle.
        major: f32,
        /// Radius of the tube.
        minor: f32,
        /// Segments around the Y axis.
        segments: u32,
        /// Segments around the tube.
        sides: u32,
    },
    /// [`Mesh::cylinder`].
    Cylinder {
        /// Radius, metres.
        radius: f32,
        /// Height, metres.
        height: f32,
        /// Segments around.
        segments: u32,
    },
}

impl Shape {
    /// Generates the mesh.
    pub fn build(&self) -> Mesh {
        match *self {
            Shape::UvSphere {
                radius,
                segments,
                rings,
            } => Mesh::uv_sphere(radius, segments, rings),
            Shape::Icosphere { radius, level } => Mesh::icosphere(radius, level),
            Shape::Cube { size } => Mesh::cube(size),
            Shape::Plane {
                size_x,
                size_z,
                subdivisions,
            } => Mesh::plane(size_x, size_z, subdivisions),
            Shape::Torus {
                major,
                minor,
                segments,
                sides,
            } => Mesh::torus(major, minor, segments, sides),
            Shape::Cylinder {
                radius,
                height,
                segments,
            } => Mesh::cylinder(radius, height, segments),
        }
    }

    /// The shape's name as written in scene files.
    pub fn name(&self) -> &'static str {
        match self {
            Shape::UvSphere { .. } => "uv-sphere",
            Shape::Icosphere { .. } => "icosphere",
            Shape::Cube { .. } => "cube",
            Shape::Plane { .. } => "plane",
            Shape::Torus { .. } => "torus",
            Shape::Cylinder { .. } => "cylinder",
        }
    }
}

impl std::fmt::Display for Shape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Shape::UvSphere {
                radius,
                segments,
                rings,
            } => {
                write!(f, "uv-sphere (radius {radius}, {segments}×{rings})")
            }
            Shape::Icosphere { radius, level } => {
                write!(f, "icosphere (radius {radius}, level {level})")
            }
            Shape::Cube { size } => write!(f, "cube (size {size})"),
            Shape::Plane {
                size_x,
                size_z,
                subdivisions,
            } => {
                write!(f, "plane ({size_x}×{size_z}, {subdivisions} subdivisions)")
            }
            Shape::Torus {
                major,
                minor,
                segments,
                sides,
            } => {
                write!(f, "torus ({major}/{minor}, {segments}×{sides})")
            }
            Shape::Cylinder {
                radius,
                height,
                segments,
            } => {
                write!(
                    f,
                    "cylinder (radius {radius}, height {height}, {segments} segments)"
                )
            }
        }
    }
}
