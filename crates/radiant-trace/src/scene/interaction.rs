//! Interactions: what shading needs at a hit (the point with its error bound, normals,
//! texture coordinates and footprints).

use super::*;

/// The geometry at a hit, in world space.
#[derive(Clone, Copy, Debug)]
pub struct Interaction {
    /// The point, with its error bound.
    pub p: ErrPoint,
    /// Unit geometric normal of the front side (counter-clockwise winding; outwards on a
    /// sphere).
    pub ng: Vec3,
    /// Unit shading normal (interpolated vertex normals), on the same side as `ng`.
    pub ns: Vec3,
    /// Whether the ray arrived at the front side.
    pub front: bool,
    /// The triangle's corners in world space (all equal to `p` on a sphere).
    pub corners: [Vec3; 3],
    /// The vertices' world normals.
    pub vertex_normals: [Vec3; 3],
    /// The interpolated world tangent (xyz, handedness in w), where the mesh has tangents;
    /// the BSDF's shading frame follows it (see `radiant_shading::ShadingFrame`).
    pub tangent: Option<Vec4>,
    /// The interpolated texture coordinates, where the mesh has them.
    pub uv: Option<Vec2>,
    /// The interpolated coordinates of the second UV set, where the mesh has it.
    pub uv1: Option<Vec2>,
    /// The ray cone's footprint at the hit in the units of each UV set (the ellipse the maps
    /// are filtered over, which chooses their mip level and anisotropy); zero where the ray
    /// had no cone, which reads level 0.
    pub footprint: [UvAxes; 2],
    /// The interpolated vertex colour (RGB of `COLOR_0`), white where the mesh has none.
    pub color: Vec3,
    /// Both UV sets' coordinates at the triangle's corners, where the mesh has them (where
    /// the flat and Gouraud models read their maps).
    pub corner_uvs: [[Option<Vec2>; 2]; 3],
}

impl Interaction {
    /// Both UV sets' coordinates at the triangle's centroid: where flat shading reads the maps
    /// it evaluates the lighting with.
    pub fn centroid_uvs(&self) -> [Option<Vec2>; 2] {
        let [a, b, c] = self.corner_uvs;
        [0, 1].map(|set| Some((a[set]? + b[set]? + c[set]?) / 3.0))
    }

    /// Both UV sets' coordinates, as maps read them.
    pub fn uvs(&self) -> [Option<Vec2>; 2] {
        [self.uv, self.uv1]
    }

    /// The shading frame around `n` (the shading normal on the side being shaded): the
    /// mesh's tangent where it has one, otherwise any frame around `n`.
    pub fn frame(&self, n: Vec3) -> ShadingFrame {
        match self.tangent {
            Some(t) => ShadingFrame::from_normal_tangent(n, t),
            None => ShadingFrame::from_normal(n),
        }
    }
}

/// A hit on a fibre, in world space: what the hair models need.
#[derive(Clone, Copy, Debug)]
pub struct FibreHit {
    /// The point on the tube's surface.
    pub p: ErrPoint,
    /// The point on the axis nearest it.
    pub axis: Vec3,
    /// The tube's radius there.
    pub radius: f32,
    /// The unit tangent, root to tip.
    pub tangent: Vec3,
    /// The unit normal of the tube at the point.
    pub normal: Vec3,
    /// The strand's colour (its own, or the fibre's).
    pub color: Vec3,
    /// The fibre's optics.
    pub fibre: Fibre,
}

impl TraceScene {
    /// The geometry at `hit` of `ray`, in world space.
    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> Interaction {
        self.interaction_in_cone(ray, hit, None)
    }

    /// [`interaction`](Self::interaction) of a ray with footprint `cone`, whose maps are read
    /// at the mip level the cone's width there calls for ([`Interaction::footprint`]).
    pub fn interaction_in_cone(&self, ray: &Ray, hit: &Hit, cone: Option<RayCone>) -> Interaction {
        let inst = &self.instances[hit.instance as usize];
        let local = LocalSurface::at(inst, ray, hit);
        let m = &inst.to_world;
        let lin = Mat3::from(m.matrix3);
        let p = world_point(m, local.p);
        let to_world_n = |n: Vec3| (inst.normal_matrix * n).normalize_or_zero();
        // The normal matrix (the inverse transpose) keeps the object's sides: the object-space
        // winding normal becomes the world normal of the same side, the front side glTF
        // defines (a mirroring transform reverses the world winding, not the side), and the
        // side the vertex normals are on. (It was negated for mirroring instances, which put
        // the shading normal behind the face and shaded a mirrored sphere inside out.)
        let mut ng = to_world_n(local.ng);
        if ng == Vec3::ZERO {
            ng = -ray.d.normalize_or(Vec3::Z);
        }
        let mut ns = to_world_n(local.ns);
        if ns == Vec3::ZERO {
            ns = ng;
        } else if ns.dot(ng) < 0.0 {
            // A shading normal on the far side of the surface would make the BRDF see light
            // from behind; bring it to the front side.
            ns = to_front(ns, ng);
        }
        let tangent = tangent_at(inst, hit, lin);
        let (uv, uv1, corner_uvs, color) = vertex_attributes(inst, hit);
        let world_corners = local.corners.map(|c| m.transform_point3(c));
        let footprint = match (&inst.geometry, cone) {
            // Footprints only choose texture levels: without maps there is nothing to choose.
            (Geometry::Mesh(g), Some(cone)) if inst.has_maps() => {
                let width = cone.width_at(hit.t * ray.d.length());
                uv_footprints(&g.mesh, hit.prim, world_corners, ng, ray.d, width)
            }
            _ => NO_FOOTPRINT,
        };
        // The normal map bends the shading normal (kept on the front side of the surface, as
        // the interpolated one is).
        if let (Some(texel), Some(t)) = (texel_at(&inst.normal, [uv, uv1], footprint), tangent) {
            let mapped =
                radiant_shading::normal_mapped(ns, t, texel, inst.material.maps.normal_scale);
            ns = if mapped.dot(ng) < 0.0 {
                to_front(mapped, ng)
            } else {
                mapped
            };
        }
        Interaction {
            p,
            ng,
            ns,
            tangent,
            uv,
            uv1,
            footprint,
            color,
            corner_uvs,
            front: ray.d.dot(ng) < 0.0,
            corners: world_corners,
            vertex_normals: local.vertex_normals.map(|n| {
                let w = to_world_n(n);
                if w == Vec3::ZERO { ng } else { w }
            }),
        }
    }

    /// The fibre at `hit`, in world space, where `hit` is on an instance's [`Hair`](radiant_scene::Hair); `it` is
    /// the hit's [`interaction`](Self::interaction).
    pub fn fibre_at(&self, hit: &Hit, it: &Interaction) -> Option<FibreHit> {
        let inst = &self.instances[hit.instance as usize];
        let Geometry::Hair { strands, fibre } = &inst.geometry else {
            return None;
        };
        let seg = strands.segment(hit.prim);
        let (axis, _) = axis_at(seg, hit.b[1]);
        let axis = inst.to_world.transform_point3(axis);
        let tangent = it.tangent.map_or(Vec3::X, |t| t.truncate());
        Some(FibreHit {
            p: it.p,
            axis,
            radius: it.p.p.distance(axis),
            tangent,
            normal: it.ng,
            color: it.color,
            fibre: *fibre,
        })
    }
}

/// A hit in its instance's own space: the point with its error bound, the geometric and the
/// interpolated normal, the triangle's corners and their normals (the point and its normal
/// for a sphere or a strand).
struct LocalSurface {
    p: ErrPoint,
    ng: Vec3,
    ns: Vec3,
    corners: [Vec3; 3],
    vertex_normals: [Vec3; 3],
}

impl LocalSurface {
    /// Where `ray` hit `inst`, as each geometry kind knows it.
    fn at(inst: &Instance, ray: &Ray, hit: &Hit) -> Self {
        match &inst.geometry {
            Geometry::Mesh(g) => {
                let t = &g.mesh.indices[hit.prim as usize * 3..hit.prim as usize * 3 + 3];
                let c = [0, 1, 2].map(|k| g.mesh.positions[t[k] as usize]);
                let n = [0, 1, 2].map(|k| g.mesh.normals[t[k] as usize]);
                Self {
                    p: hit_point(hit.b, c[0], c[1], c[2]),
                    ng: (c[1] - c[0]).cross(c[2] - c[0]),
                    ns: n[0] * hit.b[0] + n[1] * hit.b[1] + n[2] * hit.b[2],
                    corners: c,
                    vertex_normals: n,
                }
            }
            Geometry::Sphere { radius } => {
                let o = inst.to_object.transform_point3(ray.o);
                let d = inst.to_object.transform_vector3(ray.d);
                let p = sphere_point(o, d, hit.t, *radius);
                Self {
                    p,
                    ng: p.p,
                    ns: p.p,
                    corners: [p.p; 3],
                    vertex_normals: [p.p; 3],
                }
            }
            Geometry::Hair { strands, .. } => {
                // The normal from the axis to the point on the tube.
                let seg = strands.segment(hit.prim);
                let o = inst.to_object.transform_point3(ray.o);
                let d = inst.to_object.transform_vector3(ray.d);
                let q = o + d * hit.t;
                let (axis, _) = axis_at(seg, hit.b[1]);
                let n = q - axis;
                Self {
                    p: ErrPoint {
                        p: q,
                        err: (o.abs() + (d * hit.t).abs()) * gamma(4),
                    },
                    ng: n,
                    ns: n,
                    corners: [q; 3],
                    vertex_normals: [n; 3],
                }
            }
        }
    }
}

/// The point and its error bound carried to world space by `m` (pbrt-v4's Transform of a
/// Point3fi).
fn world_point(m: &Affine3A, p: ErrPoint) -> ErrPoint {
    let lin = Mat3::from(m.matrix3);
    let abs = Mat3::from_cols(lin.x_axis.abs(), lin.y_axis.abs(), lin.z_axis.abs());
    ErrPoint {
        p: m.transform_point3(p.p),
        err: (abs * p.err) * (1.0 + gamma(3))
            + (abs * p.p.abs() + Vec3::from(m.translation).abs()) * gamma(3),
    }
}

/// `n`, which points behind the surface of geometric normal `ng`, brought just in front of it.
fn to_front(n: Vec3, ng: Vec3) -> Vec3 {
    (n - ng * (1.0001 * n.dot(ng))).normalize_or(ng)
}

/// The tangent at the hit, in world space (`lin` is the instance's linear part), with its
/// handedness: a mesh's interpolated tangent, a strand's direction; none for a sphere.
/// Tangents are directions in the surface: they transform as vectors, and a mirroring
/// transform flips the handedness.
fn tangent_at(inst: &Instance, hit: &Hit, lin: Mat3) -> Option<Vec4> {
    match &inst.geometry {
        Geometry::Mesh(g) => g.mesh.tangents.as_ref().and_then(|ts| {
            let t = &g.mesh.indices[hit.prim as usize * 3..hit.prim as usize * 3 + 3];
            let v = [0, 1, 2].map(|k| ts.get(t[k] as usize).copied().unwrap_or(Vec4::ZERO));
            let xyz = v[0].truncate() * hit.b[0]
                + v[1].truncate() * hit.b[1]
                + v[2].truncate() * hit.b[2];
            let w = if inst.mirrored { -v[0].w } else { v[0].w };
            let world = lin * xyz;
            (world.is_finite() && world != Vec3::ZERO).then(|| world.extend(w))
        }),
        Geometry::Sphere { .. } => None,
        Geometry::Hair { strands, .. } => {
            let seg = strands.segment(hit.prim);
            Some((lin * (seg.p1 - seg.p0)).normalize_or_zero().extend(1.0))
        }
    }
}

/// The hit's texture coordinates in both UV sets, each corner's, and its colour (the vertex
/// colours interpolated, a strand's colour, else white).
#[allow(clippy::type_complexity)]
fn vertex_attributes(
    inst: &Instance,
    hit: &Hit,
) -> (Option<Vec2>, Option<Vec2>, [[Option<Vec2>; 2]; 3], Vec3) {
    let [uv, uv1] = match &inst.geometry {
        Geometry::Mesh(g) => uvs_at(&g.mesh, hit.prim, hit.b),
        _ => [None, None],
    };
    let corner_uvs = match &inst.geometry {
        Geometry::Mesh(g) => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
            .map(|b| uvs_at(&g.mesh, hit.prim, b)),
        _ => [[None, None]; 3],
    };
    let color = match &inst.geometry {
        Geometry::Hair { strands, fibre } => strands
            .color(strands.segment(hit.prim).strand)
            .unwrap_or(fibre.color),
        Geometry::Mesh(g) if !g.mesh.colors.is_empty() => {
            let t = &g.mesh.indices[hit.prim as usize * 3..hit.prim as usize * 3 + 3];
            let c = [0, 1, 2].map(|k| {
                g.mesh
                    .colors
                    .get(t[k] as usize)
                    .map_or(Vec3::ONE, |c| c.truncate())
            });
            c[0] * hit.b[0] + c[1] * hit.b[1] + c[2] * hit.b[2]
        }
        _ => Vec3::ONE,
    };
    (uv, uv1, corner_uvs, color)
}
