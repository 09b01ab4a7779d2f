//! Meshing: each surface's triangles split into patches (what shoots) and elements (what
//! receives), by conforming longest-edge bisection.
//!
//! A triangle is split by marking edges: every triangle with a marked edge also marks its
//! longest edge (repeated until nothing changes), and is then bisected at its longest edge and
//! at the other marked ones, into 2, 3 or 4 triangles. Both triangles beside a marked edge
//! split it at the same midpoint, so the mesh stays conforming (no T-vertex, hence no crack in
//! the Gouraud-interpolated radiance), and splitting the longest edge first keeps the angles
//! away from zero (Rivara 1984). Uniform refinement marks the edges longer than a size;
//! adaptive refinement marks the longest edge of the elements whose radiance differs from a
//! neighbour's by more than a contrast.

use std::collections::{HashMap, HashSet};

use glam::{Affine3A, Vec2, Vec3, Vec4};
use radiant_scene::Mesh;

/// One surface's refined mesh, in the entity's local space and in world space, with the
/// attributes its display needs.
#[derive(Clone, Debug)]
pub struct SurfaceMesh {
    /// Local positions.
    pub local: Vec<Vec3>,
    /// World positions.
    pub world: Vec<Vec3>,
    /// Local unit normals.
    pub normals: Vec<Vec3>,
    /// Texture coordinates (set 0), or empty.
    pub uvs: Vec<Vec2>,
    /// Texture coordinates (set 1), or empty.
    pub uvs1: Vec<Vec2>,
    /// Vertex colours, or empty.
    pub colors: Vec<Vec4>,
    /// Triangles, counter-clockwise from the front.
    pub triangles: Vec<[u32; 3]>,
    /// Each triangle's patch, an index into the solver's patches.
    pub patch: Vec<u32>,
    midpoints: HashMap<(u32, u32), u32>,
}

/// Whether `p`, in the plane of triangle `[a, b, c]`, lies inside it.
fn inside(p: Vec3, [a, b, c]: [Vec3; 3]) -> bool {
    let n = (b - a).cross(c - a);
    [(a, b), (b, c), (c, a)]
        .iter()
        .all(|(u, v)| (*v - *u).cross(p - *u).dot(n) >= 0.0)
}

/// Face normals further apart than 60° meet at a crease ([`SurfaceMesh::new`] splits the
/// vertices there).
const CREASE_COS: f32 = 0.5;

/// An edge's key, independent of direction.
fn edge(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

impl SurfaceMesh {
    /// The triangles of `mesh` placed by `to_world`, with vertices that share a position and
    /// (nearly) a normal welded, so that refinement and averaging see one mesh. `None` for a
    /// mesh that is not a valid triangle list.
    pub fn new(mesh: &Mesh, to_world: &Affine3A) -> Option<Self> {
        if mesh.topology != radiant_scene::Topology::Triangles || mesh.validate().is_err() {
            return None;
        }
        // Weld: same position bits and normals within about 1°.
        let mut welded: HashMap<[u32; 3], Vec<u32>> = HashMap::new();
        let mut remap = vec![0u32; mesh.positions.len()];
        let mut out = Self {
            local: Vec::new(),
            world: Vec::new(),
            normals: Vec::new(),
            uvs: Vec::new(),
            uvs1: Vec::new(),
            colors: Vec::new(),
            triangles: Vec::new(),
            patch: Vec::new(),
            midpoints: HashMap::new(),
        };
        let get = |v: &[Vec2], i: usize| v.get(i).copied().unwrap_or_default();
        for (i, p) in mesh.positions.iter().enumerate() {
            let n = mesh.normals.get(i).copied().unwrap_or(Vec3::Y);
            let key = p.to_array().map(f32::to_bits);
            let same = welded.entry(key).or_default();
            let found = same.iter().copied().find(|&j| {
                let j = j as usize;
                out.normals[j].dot(n) > 0.9998
                    && (mesh.uvs.is_empty() || get(&out.uvs, j) == get(&mesh.uvs, i))
                    && (mesh.colors.is_empty() || out.colors[j] == mesh.colors[i])
            });
            remap[i] = match found {
                Some(j) => j,
                None => {
                    let j = out.local.len() as u32;
                    out.local.push(*p);
                    out.world.push(to_world.transform_point3(*p));
                    out.normals.push(n);
                    if !mesh.uvs.is_empty() {
                        out.uvs.push(get(&mesh.uvs, i));
                    }
                    if !mesh.uvs1.is_empty() {
                        out.uvs1.push(get(&mesh.uvs1, i));
                    }
                    if !mesh.colors.is_empty() {
                        out.colors
                            .push(mesh.colors.get(i).copied().unwrap_or(Vec4::ONE));
                    }
                    same.push(j);
                    j
                }
            };
        }
        for t in mesh.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| remap[t[k] as usize]);
            if radiant_scene::mesh::is_degenerate(
                out.world[a as usize],
                out.world[b as usize],
                out.world[c as usize],
            ) {
                continue;
            }
            out.triangles.push([a, b, c]);
            out.patch.push(0);
        }
        out.drop_covered();
        out.split_creases(CREASE_COS);
        (!out.triangles.is_empty()).then_some(out)
    }

    /// Gives each vertex a copy of its own for every group of its triangles that meet at a
    /// crease (face normals more than 60° apart), so that the radiance of a box's top is not
    /// averaged into its sides: radiosity is discontinuous across a crease, and a vertex has
    /// one value.
    fn split_creases(&mut self, cos_max: f32) {
        let normals: Vec<Vec3> = (0..self.triangles.len()).map(|t| self.normal(t)).collect();
        let mut around: Vec<Vec<(usize, usize)>> = vec![Vec::new(); self.local.len()];
        for (t, tri) in self.triangles.iter().enumerate() {
            for (k, &v) in tri.iter().enumerate() {
                around[v as usize].push((t, k));
            }
        }
        for (v, corners) in around.into_iter().enumerate() {
            // Greedy groups, each led by its first triangle's normal; the first keeps `v`.
            let mut leaders: Vec<(Vec3, u32)> = Vec::new();
            for (t, k) in corners {
                let n = normals[t];
                let index = match leaders.iter().find(|(m, _)| m.dot(n) >= cos_max) {
                    Some(&(_, i)) => i,
                    None => {
                        let i = if leaders.is_empty() {
                            v as u32
                        } else {
                            self.copy_vertex(v)
                        };
                        leaders.push((n, i));
                        i
                    }
                };
                self.triangles[t][k] = index;
            }
        }
    }

    /// A new vertex with vertex `v`'s attributes.
    fn copy_vertex(&mut self, v: usize) -> u32 {
        let i = self.local.len() as u32;
        self.local.push(self.local[v]);
        self.world.push(self.world[v]);
        self.normals.push(self.normals[v]);
        if !self.uvs.is_empty() {
            self.uvs.push(self.uvs[v]);
        }
        if !self.uvs1.is_empty() {
            self.uvs1.push(self.uvs1[v]);
        }
        if !self.colors.is_empty() {
            self.colors.push(self.colors[v]);
        }
        i
    }

    /// Drops each triangle that lies in the plane of a larger one of the same mesh and whose
    /// centre is inside it: a coincident copy (Mitsuba's Cornell ceiling has one over the
    /// lamp, facing the other way). Tracers hit one of two coincident faces; radiosity would
    /// make both reflect, and gain energy. Planes with more than 256 triangles are not
    /// searched (the test is quadratic in them).
    fn drop_covered(&mut self) {
        let planes: Vec<(Vec3, f32)> = (0..self.triangles.len())
            .map(|t| {
                let n = self.normal(t);
                // The same plane whichever way it faces.
                let n = if n.x.abs() > n.y.abs().max(n.z.abs()) {
                    n * n.x.signum()
                } else if n.y.abs() > n.z.abs() {
                    n * n.y.signum()
                } else {
                    n * n.z.signum()
                };
                (n, n.dot(self.corners(t)[0]))
            })
            .collect();
        let scale = self
            .world
            .iter()
            .fold(0.0f32, |m, p| m.max(p.abs().max_element()))
            .max(1e-6);
        let key = |(n, d): (Vec3, f32)| {
            let q = |v: f32| (v * 1e3).round() as i64;
            [q(n.x), q(n.y), q(n.z), q(d / scale)]
        };
        let mut groups: HashMap<[i64; 4], Vec<usize>> = HashMap::new();
        for (t, p) in planes.iter().enumerate() {
            groups.entry(key(*p)).or_default().push(t);
        }
        let mut drop = vec![false; self.triangles.len()];
        for group in groups.values().filter(|g| g.len() > 1 && g.len() <= 256) {
            for &t in group {
                let [a, b, c] = self.corners(t);
                let centre = (a + b + c) / 3.0;
                drop[t] = group.iter().any(|&u| {
                    u != t
                        && !drop[u]
                        && self.area(u) > self.area(t)
                        && inside(centre, self.corners(u))
                });
            }
        }
        let mut t = 0;
        self.triangles.retain(|_| {
            t += 1;
            !drop[t - 1]
        });
        self.patch.truncate(self.triangles.len());
    }

    /// The world corners of triangle `t`.
    pub fn corners(&self, t: usize) -> [Vec3; 3] {
        self.triangles[t].map(|i| self.world[i as usize])
    }

    /// The world area of triangle `t`.
    pub fn area(&self, t: usize) -> f32 {
        let [a, b, c] = self.corners(t);
        (b - a).cross(c - a).length() * 0.5
    }

    /// The world unit normal of triangle `t` (its winding's).
    pub fn normal(&self, t: usize) -> Vec3 {
        let [a, b, c] = self.corners(t);
        (b - a).cross(c - a).normalize_or_zero()
    }

    fn length(&self, (a, b): (u32, u32)) -> f32 {
        self.world[a as usize].distance(self.world[b as usize])
    }

    /// Triangle `t`'s corners rotated (winding kept) so that its first edge is its longest.
    fn longest_first(&self, t: usize) -> [u32; 3] {
        let [a, b, c] = self.triangles[t];
        let l = [
            self.length((a, b)),
            self.length((b, c)),
            self.length((c, a)),
        ];
        if l[0] >= l[1] && l[0] >= l[2] {
            [a, b, c]
        } else if l[1] >= l[2] {
            [b, c, a]
        } else {
            [c, a, b]
        }
    }

    /// The midpoint vertex of edge `(a, b)`, made once and shared by both sides.
    fn midpoint(&mut self, a: u32, b: u32) -> u32 {
        if let Some(&m) = self.midpoints.get(&edge(a, b)) {
            return m;
        }
        let (i, j) = (a as usize, b as usize);
        let m = self.local.len() as u32;
        self.local.push((self.local[i] + self.local[j]) * 0.5);
        self.world.push((self.world[i] + self.world[j]) * 0.5);
        self.normals
            .push((self.normals[i] + self.normals[j]).normalize_or(self.normals[i]));
        if !self.uvs.is_empty() {
            self.uvs.push((self.uvs[i] + self.uvs[j]) * 0.5);
        }
        if !self.uvs1.is_empty() {
            self.uvs1.push((self.uvs1[i] + self.uvs1[j]) * 0.5);
        }
        if !self.colors.is_empty() {
            self.colors.push((self.colors[i] + self.colors[j]) * 0.5);
        }
        self.midpoints.insert(edge(a, b), m);
        m
    }

    /// Splits every triangle with a marked edge, after closing the marks (see the module
    /// guide). Returns, for each new triangle, the triangle it came from.
    pub fn split(&mut self, mut marked: HashSet<(u32, u32)>) -> Vec<u32> {
        loop {
            let mut changed = false;
            for t in 0..self.triangles.len() {
                let [a, b, c] = self.triangles[t];
                let any = [edge(a, b), edge(b, c), edge(c, a)]
                    .iter()
                    .any(|e| marked.contains(e));
                if any {
                    let [p, q, _] = self.longest_first(t);
                    changed |= marked.insert(edge(p, q));
                }
            }
            if !changed {
                break;
            }
        }
        let patches = std::mem::take(&mut self.patch);
        let count = self.triangles.len();
        let mut parent = Vec::with_capacity(count);
        let mut out = Vec::with_capacity(count);
        for t in 0..count {
            let [a, b, c] = self.longest_first(t);
            let mut push = |tri: [u32; 3], out: &mut Vec<[u32; 3]>| {
                out.push(tri);
                parent.push(t as u32);
            };
            if !marked.contains(&edge(a, b)) {
                push(self.triangles[t], &mut out);
                continue;
            }
            let m = self.midpoint(a, b);
            if marked.contains(&edge(c, a)) {
                let q = self.midpoint(c, a);
                push([c, q, m], &mut out);
                push([q, a, m], &mut out);
            } else {
                push([a, m, c], &mut out);
            }
            if marked.contains(&edge(b, c)) {
                let r = self.midpoint(b, c);
                push([b, r, m], &mut out);
                push([r, c, m], &mut out);
            } else {
                push([m, b, c], &mut out);
            }
        }
        self.triangles = out;
        self.patch = parent.iter().map(|&p| patches[p as usize]).collect();
        parent
    }

    /// Bisects until no edge is longer than `size`, or the mesh has `max_triangles`.
    pub fn refine_to(&mut self, size: f32, max_triangles: usize) {
        while self.triangles.len() < max_triangles {
            let marked: HashSet<(u32, u32)> = self
                .triangles
                .iter()
                .flat_map(|&[a, b, c]| [edge(a, b), edge(b, c), edge(c, a)])
                .filter(|&e| self.length(e) > size)
                .collect();
            if marked.is_empty() {
                break;
            }
            self.split(marked);
        }
    }

    /// Marks the longest edge of each triangle in `which`.
    pub fn split_triangles(&mut self, which: &[usize]) -> Vec<u32> {
        let marked = which
            .iter()
            .map(|&t| {
                let [a, b, _] = self.longest_first(t);
                edge(a, b)
            })
            .collect();
        self.split(marked)
    }

    /// Pairs of triangles that share an edge.
    pub fn neighbours(&self) -> Vec<(u32, u32)> {
        let mut by_edge: HashMap<(u32, u32), u32> = HashMap::new();
        let mut pairs = Vec::new();
        for (t, &[a, b, c]) in self.triangles.iter().enumerate() {
            for e in [edge(a, b), edge(b, c), edge(c, a)] {
                match by_edge.remove(&e) {
                    Some(other) => pairs.push((other, t as u32)),
                    None => {
                        by_edge.insert(e, t as u32);
                    }
                }
            }
        }
        pairs
    }

    /// The longest edge of triangle `t`.
    pub fn longest_edge(&self, t: usize) -> f32 {
        let [a, b, _] = self.longest_first(t);
        self.length((a, b))
    }

    /// The mesh in local space with `colors` as its vertex colours (tangents dropped: the
    /// baked display reads no normal map).
    pub fn to_mesh(&self, colors: Vec<Vec4>) -> Mesh {
        Mesh {
            positions: self.local.clone(),
            normals: self.normals.clone(),
            uvs: self.uvs.clone(),
            uvs1: self.uvs1.clone(),
            tangents: None,
            colors,
            indices: self.triangles.iter().flatten().copied().collect(),
            topology: radiant_scene::Topology::Triangles,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad() -> SurfaceMesh {
        let mesh = Mesh::from_triangles(
            vec![
                Vec3::ZERO,
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::new(2.0, 0.0, -1.0),
                Vec3::new(0.0, 0.0, -1.0),
            ],
            vec![0, 1, 2, 0, 2, 3],
        );
        SurfaceMesh::new(&mesh, &Affine3A::IDENTITY).unwrap()
    }

    /// Every edge is either on the boundary (one triangle) or shared by exactly two triangles
    /// with opposite directions: no T-vertex, winding kept.
    fn assert_conforming(m: &SurfaceMesh) {
        let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
        for &[a, b, c] in &m.triangles {
            for e in [(a, b), (b, c), (c, a)] {
                *directed.entry(e).or_default() += 1;
            }
        }
        for (&(a, b), &n) in &directed {
            assert_eq!(n, 1, "edge {a}-{b} used twice in one direction");
        }
        // A vertex lying inside another triangle's edge would be a T-vertex.
        for &[a, b, c] in &m.triangles {
            for (p, q) in [(a, b), (b, c), (c, a)] {
                if directed.contains_key(&(q, p)) {
                    continue;
                }
                let (pp, pq) = (m.world[p as usize], m.world[q as usize]);
                for (v, w) in m.world.iter().enumerate() {
                    if v as u32 == p || v as u32 == q {
                        continue;
                    }
                    let t = (*w - pp).dot(pq - pp) / (pq - pp).length_squared();
                    let off = (pp + (pq - pp) * t).distance(*w);
                    let inside = t > 1e-4 && t < 1.0 - 1e-4 && off < 1e-6;
                    assert!(!inside, "vertex {v} lies on boundary edge {p}-{q}");
                }
            }
        }
    }

    #[test]
    fn uniform_refinement_keeps_area_and_conformity() {
        let mut m = quad();
        m.refine_to(0.3, 100_000);
        let area: f32 = (0..m.triangles.len()).map(|t| m.area(t)).sum();
        assert!((area - 2.0).abs() < 1e-4, "area {area}");
        assert!((0..m.triangles.len()).all(|t| m.longest_edge(t) <= 0.3));
        assert!((0..m.triangles.len()).all(|t| m.normal(t).y > 0.999));
        assert_conforming(&m);
        // Angles stay bounded: longest-edge bisection never makes slivers.
        for t in 0..m.triangles.len() {
            let ratio = m.longest_edge(t).powi(2) / m.area(t);
            assert!(ratio < 8.0, "triangle {t}: edge² / area = {ratio}");
        }
    }

    #[test]
    fn adaptive_splits_stay_conforming() {
        let mut m = quad();
        m.refine_to(0.5, 100_000);
        for round in 0..4 {
            // Split the triangles near one corner.
            let near: Vec<usize> = (0..m.triangles.len())
                .filter(|&t| {
                    m.corners(t)
                        .iter()
                        .any(|p| p.length() < 0.6 / (round + 1) as f32)
                })
                .collect();
            m.split_triangles(&near);
            assert_conforming(&m);
        }
        let area: f32 = (0..m.triangles.len()).map(|t| m.area(t)).sum();
        assert!((area - 2.0).abs() < 1e-4);
    }

    #[test]
    fn a_coincident_copy_inside_a_larger_triangle_is_dropped() {
        // A unit quad and, inside it, a small quad facing the other way (as over the Cornell
        // box's lamp).
        let mesh = Mesh::from_triangles(
            vec![
                Vec3::ZERO,
                Vec3::X,
                Vec3::new(1.0, 0.0, -1.0),
                Vec3::new(0.0, 0.0, -1.0),
                Vec3::new(0.4, 0.0, -0.4),
                Vec3::new(0.6, 0.0, -0.4),
                Vec3::new(0.6, 0.0, -0.6),
                Vec3::new(0.4, 0.0, -0.6),
            ],
            vec![0, 1, 2, 0, 2, 3, 4, 6, 5, 4, 7, 6],
        );
        let m = SurfaceMesh::new(&mesh, &Affine3A::IDENTITY).unwrap();
        assert_eq!(m.triangles.len(), 2);
        let area: f32 = (0..2).map(|t| m.area(t)).sum();
        assert!((area - 1.0).abs() < 1e-6);
    }

    #[test]
    fn a_box_sharing_vertices_across_its_edges_is_split_at_its_creases() {
        // Eight corners shared by the six faces, as the Cornell box's blocks are.
        let p: Vec<Vec3> = (0..8)
            .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32))
            .collect();
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let indices = quads
            .iter()
            .flat_map(|q| [q[0], q[1], q[2], q[0], q[2], q[3]])
            .collect();
        let m = SurfaceMesh::new(&Mesh::from_triangles(p, indices), &Affine3A::IDENTITY).unwrap();
        // Each corner is on three faces: 24 vertices, and two triangles share a vertex only
        // within one face.
        assert_eq!(m.local.len(), 24);
        for (a, b) in m.neighbours() {
            assert!(m.normal(a as usize).dot(m.normal(b as usize)) > 0.99);
        }
        // A sphere keeps its vertices shared.
        let ball = Mesh::icosphere(1.0, 2);
        let s = SurfaceMesh::new(&ball, &Affine3A::IDENTITY).unwrap();
        assert_eq!(s.local.len(), ball.positions.len());
    }

    #[test]
    fn welding_joins_a_mesh_split_per_triangle() {
        let tri = Mesh::from_triangles(
            vec![
                Vec3::ZERO,
                Vec3::X,
                Vec3::new(1.0, 0.0, -1.0),
                Vec3::ZERO,
                Vec3::new(1.0, 0.0, -1.0),
                Vec3::new(0.0, 0.0, -1.0),
            ],
            vec![0, 1, 2, 3, 4, 5],
        );
        let m = SurfaceMesh::new(&tri, &Affine3A::IDENTITY).unwrap();
        assert_eq!(m.local.len(), 4);
        assert_eq!(m.neighbours().len(), 1);
    }
}
