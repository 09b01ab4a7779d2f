//! The traced scene: a bottom-level hierarchy per mesh, a top-level one over entity instances,
//! and what shading needs at a hit.
//!
//! [`SceneCache`] keeps the scene between frames. It rebuilds a mesh's BLAS only when the
//! mesh's generation changes, an instance (its inverse transforms, bounds and material) only
//! when its inputs change, the TLAS only when an instance moved, appeared or disappeared, the
//! emitters only when an emissive instance changed, and nothing when nothing changed;
//! [`BuildStats`] says what it did.
//!
//! Small opaque meshes (at most [`FLATTEN_MAX_TRIANGLES`] triangles: walls, boxes, a lamp's
//! quad) are not walked as instances: their triangles are merged, in world space, into one
//! hierarchy beside the TLAS, so that a ray tests them in one walk instead of one instance at
//! a time. A hit still names its instance and its triangle in that instance's mesh.

use std::borrow::Cow;
use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::{Affine3A, Mat3, Vec2, Vec3, Vec4};
use hecs::{Entity, World};
use radiant_scene::{
    Aabb, AlphaMode, Fibre, Footprint, GlobalTransform, Hair, Handle, LightSet, Lobe, Material,
    MeasuredBrdf, Mesh, RenderAssets, Shading, Strands, Texture, UvTransform, Visible,
    collect_lights,
};

use radiant_shading::{ResolvedMaterial, ShadingFrame};

use crate::bvh::{Bvh, PrimBounds};
use crate::hair::{HairGeometry, axis_at};
use crate::ray::{ErrPoint, Ray, RayCone, gamma};
use crate::sphere::{AnalyticSphere, intersect_sphere, sphere_point};
use crate::triangle::{RayPrep, TriangleBlas, hit_point};

/// A mesh as the tracer holds it: its hierarchy and its vertex data (for normals).
#[derive(Debug)]
pub struct MeshGeometry {
    /// The bottom-level hierarchy.
    pub blas: TriangleBlas,
    /// The mesh (positions, normals, indices).
    pub mesh: Mesh,
}

/// What an instance is made of.
#[derive(Clone, Debug)]
pub enum Geometry {
    /// A triangle mesh.
    Mesh(Arc<MeshGeometry>),
    /// An exact sphere around the local origin.
    Sphere {
        /// Radius in local space.
        radius: f32,
    },
    /// Hair strands, and the fibre they are made of.
    Hair {
        /// The strands' segments and their hierarchy.
        strands: Arc<HairGeometry>,
        /// Their optics.
        fibre: Fibre,
    },
}

/// One entity in the traced scene.
#[derive(Clone, Debug)]
pub struct Instance {
    /// The entity.
    pub entity: Entity,
    /// Its geometry.
    pub geometry: Geometry,
    /// Local → world.
    pub to_world: Affine3A,
    /// World → local.
    pub to_object: Affine3A,
    /// Whether `to_world` is the identity, so that a world ray is already a local one (and
    /// its triangle-test preparation can be reused, not made again per instance).
    pub untransformed: bool,
    /// Local normals → world normals.
    pub normal_matrix: Mat3,
    /// Whether the transform mirrors space (so triangle winding flips).
    pub mirrored: bool,
    /// Its material.
    pub material: Material,
    /// Its material's base-colour texture, if it has one.
    pub base_color: Option<MapSlot>,
    /// Its material's metallic-roughness texture, if it has one.
    pub metallic_roughness: Option<MapSlot>,
    /// Its material's emissive texture, if it has one.
    pub emissive: Option<MapSlot>,
    /// Its material's normal map, if it has one ([`TraceScene::interaction`] applies it).
    pub normal: Option<MapSlot>,
    /// Its material's occlusion map, if it has one.
    pub occlusion: Option<MapSlot>,
    /// Its material's measured BRDF table, for a measured material whose table is in the
    /// store (shared with the cache).
    pub measured: Option<Arc<MeasuredBrdf>>,
    /// Its shading model.
    pub shading: Shading,
    /// It blocks shadow rays (its entity has no `NotShadowCaster`).
    pub casts_shadows: bool,
    /// Shadow rays are cast from it (its entity has no `NotShadowReceiver`); where not, every
    /// light reaches it unblocked.
    pub receives_shadows: bool,
}

/// A texture as the tracers sample it: level 0 and the coarser levels of its mip chain.
#[derive(Clone, Debug)]
pub struct TracedTexture {
    /// The texture (level 0, and its sampler).
    pub texture: Texture,
    /// Its mip levels from 1 on ([`Texture::mip_chain`]).
    pub coarser: Vec<radiant_scene::MipLevel>,
}

impl TracedTexture {
    /// `texture` with its mip chain.
    pub fn new(texture: Texture) -> Self {
        let coarser = texture.mip_chain().into_iter().skip(1).collect();
        Self { texture, coarser }
    }

    /// The texture over footprint `f` (the ray cone's ellipse on the surface, as
    /// [`Interaction::footprint`] gives it): filtered anisotropically as the GPU passes'
    /// samplers filter ([`Texture::sample_footprint`]); bilinear at level 0 for a zero
    /// footprint.
    pub fn sample(&self, f: &Footprint) -> [f32; 4] {
        self.texture.sample_footprint(&self.coarser, f)
    }
}

/// Both UV sets' footprints of a point read at level 0.
const NO_FOOTPRINT: [UvAxes; 2] = [UvAxes {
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

/// One of an instance's maps: the texture (shared with the cache), its UV transform, and the
/// mesh's UV set it reads (0 or 1).
#[derive(Clone, Debug)]
pub struct MapSlot {
    /// The texture, with its mip chain.
    pub texture: Arc<TracedTexture>,
    /// Its `KHR_texture_transform`.
    pub transform: UvTransform,
    /// The UV set: 0 (`Mesh::uvs`) or 1 (`Mesh::uvs1`).
    pub uv_set: u32,
}

/// The footprint of a ray cone `width` wide arriving along `d` at triangle `prim` (world
/// corners `world`, unit geometric normal `ng`), in the units of each of the mesh's UV sets:
/// the ellipse's world axes, mapped through the triangle's own linear map from its plane to
/// UV (zero for a set the mesh lacks, or a degenerate triangle).
fn uv_footprints(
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
fn uvs_at(mesh: &Mesh, prim: u32, b: [f32; 3]) -> [Option<Vec2>; 2] {
    let t = &mesh.indices[prim as usize * 3..prim as usize * 3 + 3];
    let at = |set: &[Vec2]| {
        (!set.is_empty()).then(|| {
            let uv = [0, 1, 2].map(|k| set.get(t[k] as usize).copied().unwrap_or_default());
            uv[0] * b[0] + uv[1] * b[1] + uv[2] * b[2]
        })
    };
    [at(&mesh.uvs), at(&mesh.uvs1)]
}

impl Instance {
    /// `ray`'s origin and direction in this instance's space.
    #[inline]
    fn local(&self, ray: &Ray) -> (Vec3, Vec3) {
        if self.untransformed {
            (ray.o, ray.d)
        } else {
            (
                self.to_object.transform_point3(ray.o),
                self.to_object.transform_vector3(ray.d),
            )
        }
    }

    /// The triangle-test preparation of the local ray `(o, d)` (from [`local`](Self::local)):
    /// the world ray's own, `world`, borrowed where the instance is not transformed.
    #[inline]
    fn local_prep<'a>(&self, world: &'a RayPrep, o: Vec3, d: Vec3) -> Cow<'a, RayPrep> {
        if self.untransformed {
            Cow::Borrowed(world)
        } else {
            Cow::Owned(RayPrep::new(&Ray {
                o,
                d,
                t_max: f32::INFINITY,
            }))
        }
    }

    /// The base colour at a hit: the material's `kd` times the hit's vertex colour, times its
    /// texture at the hit's uv (bilinear, level 0) where it has one.
    pub fn base_color_at(&self, it: &Interaction) -> Vec3 {
        let kd = self.material.kd * it.color;
        match texel_at(&self.base_color, it.uvs(), it.footprint) {
            Some(t) => kd * Vec3::new(t[0], t[1], t[2]),
            None => kd,
        }
    }

    /// The emission at texture coordinates `uvs` with footprints `footprints` (both UV sets;
    /// see [`Interaction::footprint`]): the material's, times its emissive texture.
    pub fn emission_at(&self, uvs: [Option<Vec2>; 2], footprints: [UvAxes; 2]) -> Vec3 {
        match texel_at(&self.emissive, uvs, footprints) {
            Some(t) => self.material.emission * Vec3::new(t[0], t[1], t[2]),
            None => self.material.emission,
        }
    }

    /// `material` (this instance's, as [`material_at`](Self::material_at) gives it) with the
    /// instance's measured table: what the shading functions and the BSDF evaluate.
    pub fn resolved<'a>(&'a self, material: &'a Material) -> ResolvedMaterial<'a> {
        ResolvedMaterial::new(material, self.measured.as_deref())
    }

    /// The material at a hit: its own, with the base colour of
    /// [`base_color_at`](Self::base_color_at), the emission of
    /// [`emission_at`](Self::emission_at) and its metallic-roughness and occlusion texels
    /// applied.
    pub fn material_at(&self, it: &Interaction) -> Material {
        let mut m = Material {
            kd: self.base_color_at(it),
            emission: self.emission_at(it.uvs(), it.footprint),
            ..self.material
        };
        if let Some(texel) = texel_at(&self.metallic_roughness, it.uvs(), it.footprint) {
            m = m.with_metallic_roughness_texel(texel);
        }
        if let Some(texel) = texel_at(&self.occlusion, it.uvs(), it.footprint) {
            m = m.with_occlusion_texel(texel);
        }
        m
    }

    /// What the raster models compute a hit's lighting split from (`shade_split`, whose
    /// `base` is then the hit's base colour): this instance's material with its own base-colour
    /// factor (the split of the empirical ambient term, `ka / kd`, is taken against it, so
    /// that the vertex colour and the base-colour map tint `ka` as they tint `kd`) and the
    /// emission of `m` (the material at the hit, as [`material_at`](Self::material_at) gives
    /// it). The metallic-roughness and occlusion maps are read at texture coordinates `uvs`
    /// at level 0 (where the flat and Gouraud passes evaluate the lighting: at the face's
    /// centroid and at each vertex), or taken from `m` where `uvs` is `None` (Phong: at the
    /// hit).
    pub fn material_for_lighting_at(
        &self,
        m: &Material,
        uvs: Option<[Option<Vec2>; 2]>,
    ) -> Material {
        let Some(uvs) = uvs else {
            return Material {
                kd: self.material.kd,
                ..*m
            };
        };
        let mut lit = Material {
            emission: m.emission,
            ..self.material
        };
        if let Some(texel) = texel_at(&self.metallic_roughness, uvs, NO_FOOTPRINT) {
            lit = lit.with_metallic_roughness_texel(texel);
        }
        if let Some(texel) = texel_at(&self.occlusion, uvs, NO_FOOTPRINT) {
            lit = lit.with_occlusion_texel(texel);
        }
        lit
    }

    /// The alpha of the base-colour texture times the vertex colour's at barycentric point `b`
    /// of triangle `prim` (1 where there is neither, and on a sphere): what the material's
    /// own alpha multiplies.
    fn texture_alpha_at(&self, prim: u32, b: [f32; 3]) -> f32 {
        let Geometry::Mesh(g) = &self.geometry else {
            return 1.0;
        };
        let t = &g.mesh.indices[prim as usize * 3..prim as usize * 3 + 3];
        // At level 0: cut-outs and coverage are decided inside traversal, without a cone.
        let texture = texel_at(&self.base_color, uvs_at(&g.mesh, prim, b), NO_FOOTPRINT)
            .map_or(1.0, |t| t[3]);
        let vertex = if g.mesh.colors.is_empty() {
            1.0
        } else {
            let a = [0, 1, 2].map(|k| g.mesh.colors.get(t[k] as usize).map_or(1.0, |c| c.w));
            a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
        };
        texture * vertex
    }

    /// Whether any texture map is applied to it.
    fn has_maps(&self) -> bool {
        self.base_color.is_some()
            || self.metallic_roughness.is_some()
            || self.emissive.is_some()
            || self.normal.is_some()
            || self.occlusion.is_some()
    }

    /// Whether hit `it` on this instance is culled as the raster passes cull it: the back of
    /// a single-sided triangle mesh drawn by a raster model (the radiosity pass draws both
    /// sides; a ray-traced entity is seen from both). The tracers' camera rays pass through
    /// it to what lies behind, as the GPU shows.
    pub fn culls(&self, it: &Interaction) -> bool {
        !it.front
            && !self.material.double_sided
            && matches!(self.geometry, Geometry::Mesh(_))
            && !matches!(self.shading, Shading::RayTraced | Shading::Radiosity)
    }

    /// Whether a cut-out material ([`AlphaMode::Mask`](radiant_scene::AlphaMode::Mask)) has no
    /// surface at barycentric point `b` of triangle `prim`: its alpha times the base-colour
    /// texture's and the vertex colour's alpha there is below the cutoff. Always false for
    /// any other material.
    pub fn is_cut_out_at(&self, prim: u32, b: [f32; 3]) -> bool {
        if !matches!(self.material.alpha_mode, AlphaMode::Mask { .. }) {
            return false;
        }
        self.material.is_cut_out(self.texture_alpha_at(prim, b))
    }

    /// The coverage at barycentric point `b` of triangle `prim`: for a blended material
    /// ([`AlphaMode::Blend`](radiant_scene::AlphaMode::Blend)) the fraction of what lies
    /// behind that the surface hides, its alpha times the texture's and the vertex colour's
    /// ([`Material::coverage`]); 1 for any other.
    pub fn coverage_at(&self, prim: u32, b: [f32; 3]) -> f32 {
        if self.material.alpha_mode != AlphaMode::Blend {
            return 1.0;
        }
        self.material.coverage(self.texture_alpha_at(prim, b))
    }
}

/// The nearest hit of (object-space) ray `o + t·d` on `g` that `inst` does not cut out, on
/// `(0, t_max)`: for a cut-out material the ray is continued past each cut-out hit, from a
/// point just beyond it, up to [`MAX_CUT_OUTS`] times. Returns the BLAS slot and the hit.
fn nearest_uncut(
    inst: &Instance,
    g: &MeshGeometry,
    o: Vec3,
    d: Vec3,
    t_max: f32,
) -> Option<(usize, crate::triangle::TriangleHit)> {
    let mut start = 0.0f32;
    for _ in 0..MAX_CUT_OUTS {
        let local = RayPrep::new(&Ray {
            o: o + d * start,
            d,
            t_max: t_max - start,
        });
        let (slot, mut h) = g.blas.intersect(&local, t_max - start)?;
        h.t += start;
        if !inst.is_cut_out_at(g.blas.prim[slot], h.b) {
            return Some((slot, h));
        }
        // Past the cut-out hit by a relative step, so the same triangle is not hit again.
        start = h.t * (1.0 + 1e-5) + 1e-7;
        if start >= t_max {
            return None;
        }
    }
    None
}

/// How many cut-out hits one ray passes through on one instance before it is taken to have
/// missed it (foliage cards rarely stack this deep); also how many blended surfaces one ray
/// crosses.
pub const MAX_CUT_OUTS: usize = 64;

/// `Π (1 − coverage)` over the hits of (object-space) ray `o + t·d` on `g` on `(0, t_max)`,
/// for a blended instance: each hit is passed by a relative step, as cut-outs are.
fn blended_transmittance(inst: &Instance, g: &MeshGeometry, o: Vec3, d: Vec3, t_max: f32) -> f32 {
    let mut through = 1.0f32;
    let mut start = 0.0f32;
    for _ in 0..MAX_CUT_OUTS {
        let local = RayPrep::new(&Ray {
            o: o + d * start,
            d,
            t_max: t_max - start,
        });
        let Some((slot, h)) = g.blas.intersect(&local, t_max - start) else {
            return through;
        };
        through *= 1.0 - inst.coverage_at(g.blas.prim[slot], h.b);
        start += h.t * (1.0 + 1e-5) + 1e-7;
        if through <= 0.0 || start >= t_max {
            return through;
        }
    }
    through
}

/// A map's texel at the point with texture coordinates `uvs` and footprints `footprints`
/// (both UV sets; a zero footprint reads level 0 bilinearly), where there is a map and the
/// mesh has its UV set.
#[inline]
fn texel_at(
    map: &Option<MapSlot>,
    uvs: [Option<Vec2>; 2],
    footprints: [UvAxes; 2],
) -> Option<[f32; 4]> {
    let slot = map.as_ref()?;
    let set = slot.uv_set as usize;
    let uv = uvs.get(set).copied().flatten()?;
    let axes = footprints.get(set).copied().unwrap_or_default();
    // The transform's linear part carries the footprint's axes with the coordinates.
    let footprint = Footprint {
        uv: slot.transform.apply(uv.to_array()),
        axis_a: slot.transform.apply_linear(axes.along.to_array()),
        axis_b: slot.transform.apply_linear(axes.across.to_array()),
    };
    Some(slot.texture.sample(&footprint))
}

/// What the cache rebuilt for a scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BuildStats {
    /// Bottom-level hierarchies built (one per new or changed mesh).
    pub blas_builds: u32,
    /// Strand hierarchies built (one per new or changed strand asset).
    pub strand_builds: u32,
    /// Whether the top-level hierarchy was rebuilt.
    pub tlas_rebuilt: bool,
    /// Instances made anew (new entities, or a changed transform, material, shading or mesh);
    /// every other instance was the previous frame's.
    pub instances_updated: u32,
    /// Whether the emissive triangles were gathered again (an emissive instance changed, came
    /// or went).
    pub emitters_rebuilt: bool,
    /// Instances merged into the flat hierarchy of small meshes (see [`FLATTEN_MAX_TRIANGLES`]).
    pub flattened: u32,
    /// Whether that hierarchy was rebuilt (one of its instances moved, changed its mesh,
    /// came or went).
    pub flat_rebuilt: bool,
    /// Time spent building.
    pub build_time: Duration,
}

/// An emissive triangle, in world space: an area light.
#[derive(Clone, Copy, Debug)]
pub struct Emitter {
    /// Corners.
    pub p: [Vec3; 3],
    /// Unit normal of the emitting (front) side.
    pub n: Vec3,
    /// Area, m².
    pub area: f32,
    /// Emitted radiance (the material's factor; see [`TraceScene::emitter_radiance`]).
    pub radiance: Vec3,
    /// The instance it belongs to, in [`TraceScene::instances`].
    pub instance: u32,
    /// The corners' texture coordinates, where the mesh has them.
    pub uv: Option<[Vec2; 3]>,
    /// The corners' coordinates in the second UV set, where the mesh has it.
    pub uv1: Option<[Vec2; 3]>,
}

/// Opaque meshes of at most this many triangles, which cast shadows, are merged into a
/// scene's flat hierarchy (in world space) instead of being walked as instances of the TLAS.
/// Larger meshes stay instances, so that copies of one mesh share its hierarchy.
pub const FLATTEN_MAX_TRIANGLES: usize = 256;

/// Whether `instance` goes into the flat hierarchy.
fn flattens(instance: &Instance) -> bool {
    matches!(&instance.geometry, Geometry::Mesh(g) if g.blas.triangle_count() <= FLATTEN_MAX_TRIANGLES)
        && instance.material.alpha_mode == AlphaMode::Opaque
        && instance.casts_shadows
}

/// The flat instances' triangles, in world space, in one hierarchy.
#[derive(Debug, Default)]
struct FlatMeshes {
    /// The hierarchy over every flat instance's triangles.
    blas: TriangleBlas,
    /// Each merged triangle's instance (counted from the first flat instance) and its index
    /// in that instance's mesh.
    owner: Vec<(u32, u32)>,
}

impl FlatMeshes {
    /// Merges `instances`' meshes, each vertex moved to world space once (so that triangles
    /// sharing a vertex still share it exactly, and the mesh stays watertight).
    fn new<'a>(instances: impl Iterator<Item = &'a Instance>) -> Self {
        let (mut positions, mut indices, mut owner) = (Vec::new(), Vec::new(), Vec::new());
        for (k, inst) in instances.enumerate() {
            let Geometry::Mesh(g) = &inst.geometry else {
                continue;
            };
            let base = positions.len() as u32;
            positions.extend(g.mesh.positions.iter().map(|&p| {
                if inst.untransformed {
                    p
                } else {
                    inst.to_world.transform_point3(p)
                }
            }));
            let n = g.mesh.positions.len() as u32;
            for (t, tri) in g.mesh.indices.chunks_exact(3).enumerate() {
                // An index out of range stays out of range, so that the builder drops it.
                indices.extend(tri.iter().map(|&i| if i < n { base + i } else { u32::MAX }));
                owner.push((k as u32, t as u32));
            }
        }
        Self {
            blas: TriangleBlas::from_triangles(&positions, &indices),
            owner,
        }
    }

    /// The flat instance and its mesh's triangle, of the hit in slot `s`.
    #[inline]
    fn owner_of(&self, s: usize) -> (u32, u32) {
        self.owner[self.blas.prim[s] as usize]
    }
}

/// What the flat hierarchy was built from: each flat instance's entity, transform and mesh.
#[derive(Clone)]
struct FlatKey {
    entity: Entity,
    to_world: [u32; 12],
    mesh: Arc<MeshGeometry>,
}

impl PartialEq for FlatKey {
    fn eq(&self, other: &Self) -> bool {
        (self.entity, self.to_world) == (other.entity, other.to_world)
            && Arc::ptr_eq(&self.mesh, &other.mesh)
    }
}

impl FlatKey {
    fn of(instance: &Instance) -> Option<Self> {
        match &instance.geometry {
            Geometry::Mesh(g) => Some(Self {
                entity: instance.entity,
                to_world: affine_bits(&instance.to_world),
                mesh: g.clone(),
            }),
            _ => None,
        }
    }
}

/// A scene ready for ray casting.
#[derive(Debug, Default)]
pub struct TraceScene {
    /// Instances: first those of the TLAS, in its leaf order, then the flat ones (see
    /// [`FLATTEN_MAX_TRIANGLES`]).
    pub instances: Vec<Instance>,
    tlas: Arc<Bvh>,
    /// The small opaque meshes' triangles in one hierarchy.
    flat: Arc<FlatMeshes>,
    /// The index in `instances` of the first flat instance.
    flat_base: u32,
    /// Point, spot and directional lights, and the ambient radiance.
    pub lights: LightSet,
    /// Emissive triangles (shared with the cache, which keeps them while nothing emissive
    /// changes).
    pub emitters: Arc<Vec<Emitter>>,
    /// Cumulative emitted power of `emitters`, for sampling them in proportion to power.
    pub emitter_cdf: Arc<Vec<f32>>,
    /// The emitter of each emissive `(instance, triangle)` (for MIS when a ray hits one).
    pub emitter_of: Arc<HashMap<(u32, u32), u32>>,
    /// Whether any instance is blended (shadow rays then add up their transmittance).
    pub has_blended: bool,
}

/// A ray's nearest hit.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// Ray parameter.
    pub t: f32,
    /// Index into [`TraceScene::instances`].
    pub instance: u32,
    /// The triangle's index in its mesh (0 for a sphere).
    pub prim: u32,
    /// Barycentric weights of the triangle's vertices.
    pub b: [f32; 3],
}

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

/// Keeps the traced scene between frames: each mesh's BLAS (by generation), each entity's
/// instance (by its inputs), the TLAS (by the instances' bounds) and the emitters (by the
/// emissive instances). [`BuildStats`] says what a build redid.
#[derive(Default)]
pub struct SceneCache {
    /// Per mesh, the generation seen and its geometry (`None`: it failed validation then).
    meshes: HashMap<Handle<Mesh>, (u64, Option<Arc<MeshGeometry>>)>,
    /// Per texture, the generation seen and a shared copy.
    textures: HashMap<Handle<Texture>, (u64, Arc<TracedTexture>)>,
    /// Per measured table, the generation seen and a shared copy.
    measured: HashMap<Handle<MeasuredBrdf>, (u64, Arc<MeasuredBrdf>)>,
    /// Per strand asset, the generation seen and its hierarchy.
    strands: HashMap<Handle<Strands>, (u64, Arc<HairGeometry>)>,
    instances: HashMap<Entity, CachedInstance>,
    /// The instances of entities' [`Hair`] (beside any mesh the same entity has).
    hair_instances: HashMap<Entity, CachedInstance>,
    tlas_key: Vec<InstanceKey>,
    tlas: Option<(Arc<Bvh>, Vec<u32>)>,
    flat: Option<(Vec<FlatKey>, Arc<FlatMeshes>)>,
    emitters: Option<CachedEmitters>,
    /// The world bounds, before and after, of every instance the last build made anew, added
    /// or dropped.
    changed: Vec<Aabb>,
}

/// What the TLAS depends on: which instances there are and their world bounds. A mesh edit
/// that keeps its bounds changes nothing here, so only its BLAS is rebuilt.
#[derive(Clone, PartialEq)]
struct InstanceKey {
    entity: Entity,
    bounds: [u32; 6],
}

impl InstanceKey {
    /// The instance's world bounds.
    fn aabb(&self) -> Aabb {
        let b = self.bounds.map(f32::from_bits);
        Aabb {
            min: Vec3::new(b[0], b[1], b[2]),
            max: Vec3::new(b[3], b[4], b[5]),
        }
    }
}

/// What an instance is made from; the same inputs make the same instance.
#[derive(Clone, PartialEq)]
struct InstanceInputs {
    /// The transform's bits (so a NaN never compares equal to itself and is always redone).
    to_world: [u32; 12],
    material: Material,
    /// The base-colour, metallic-roughness, emissive, normal and occlusion textures' handles
    /// and generations.
    maps: [Option<(Handle<Texture>, u64)>; 5],
    /// The measured table's handle and generation.
    measured: Option<(Handle<MeasuredBrdf>, u64)>,
    shading: Shading,
    geometry: GeometryInputs,
    /// Casts shadows, receives them.
    shadows: (bool, bool),
}

#[derive(Clone, PartialEq)]
enum GeometryInputs {
    Mesh(Handle<Mesh>, u64),
    Sphere(u32),
    Hair(Handle<Strands>, u64, Fibre),
}

struct CachedInstance {
    inputs: InstanceInputs,
    instance: Instance,
    key: InstanceKey,
}

/// The emitters and what they were gathered from.
struct CachedEmitters {
    key: Vec<EmissiveInstance>,
    emitters: Arc<Vec<Emitter>>,
    cdf: Arc<Vec<f32>>,
    of: Arc<HashMap<(u32, u32), u32>>,
}

/// What an emissive instance's emitters depend on: its place in the scene, entity, transform,
/// emission and mesh (held, so the comparison is by identity and the address is never reused).
struct EmissiveInstance {
    index: u32,
    entity: Entity,
    to_world: [u32; 12],
    emission: [u32; 3],
    mesh: Arc<MeshGeometry>,
}

impl PartialEq for EmissiveInstance {
    fn eq(&self, other: &Self) -> bool {
        (self.index, self.entity, self.to_world, self.emission)
            == (other.index, other.entity, other.to_world, other.emission)
            && Arc::ptr_eq(&self.mesh, &other.mesh)
    }
}

impl SceneCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// What the last build changed: the world bounds, before and after, of every instance it
    /// made anew (a new entity, or a changed transform, material, shading, mesh or texture),
    /// and of every instance that is gone. A ray that meets none of these boxes sees the
    /// scene as the build before saw it, lights and emitters aside ([`BuildStats`] says
    /// whether the emitters changed; the lights are the caller's to compare). After the first
    /// build, every instance is in it.
    pub fn changed(&self) -> &[Aabb] {
        &self.changed
    }

    /// How many meshes have a hierarchy in the cache.
    pub fn meshes(&self) -> usize {
        self.meshes.values().filter(|(_, g)| g.is_some()).count()
    }

    /// Gathers the visible entities of `world` into a traced scene; `include` chooses the
    /// entities by shading.
    pub fn build(
        &mut self,
        world: &World,
        assets: &impl RenderAssets,
        include: impl Fn(Shading) -> bool,
    ) -> (TraceScene, BuildStats) {
        self.build_with(world, assets, None, None, include)
    }

    /// [`build`](Self::build), with every entity's shading replaced by `force` and every
    /// material's lobe by `force_lobe`, where given (the CLI's `--shading`). `include` sees the
    /// forced shading.
    ///
    /// An entity shaded [`Shading::Radiosity`] is traced with its baked mesh
    /// ([`RadiosityMesh`](radiant_scene::RadiosityMesh)), whose vertex colours hold its light;
    /// without one it stands in as [`Shading::Gouraud`], as in the raster passes.
    pub fn build_with(
        &mut self,
        world: &World,
        assets: &impl RenderAssets,
        force: Option<Shading>,
        force_lobe: Option<Lobe>,
        include: impl Fn(Shading) -> bool,
    ) -> (TraceScene, BuildStats) {
        self.gather(world, assets, force, force_lobe, true, include)
    }

    /// [`build_with`](Self::build_with) for the path tracer: radiosity entities keep their
    /// own meshes and are shaded by their BRDFs like every other entity (the path tracer is
    /// the reference radiosity is measured against).
    pub fn build_unbaked(
        &mut self,
        world: &World,
        assets: &impl RenderAssets,
        force: Option<Shading>,
        force_lobe: Option<Lobe>,
    ) -> (TraceScene, BuildStats) {
        self.gather(world, assets, force, force_lobe, false, |_| true)
    }

    fn gather(
        &mut self,
        world: &World,
        assets: &impl RenderAssets,
        force: Option<Shading>,
        force_lobe: Option<Lobe>,
        baked: bool,
        include: impl Fn(Shading) -> bool,
    ) -> (TraceScene, BuildStats) {
        let start = Instant::now();
        let mut stats = BuildStats::default();
        self.changed.clear();
        self.meshes.retain(|h, _| assets.meshes().contains(*h));
        self.textures.retain(|h, _| assets.textures().contains(*h));
        self.measured.retain(|h, _| assets.measured().contains(*h));
        let mut gathered: Vec<(InstanceKey, Instance)> = Vec::new();
        let mut seen: HashMap<Entity, CachedInstance> =
            HashMap::with_capacity(self.instances.len());
        for (
            entity,
            mesh_h,
            material_h,
            shading,
            global,
            visible,
            sphere,
            (no_cast, no_receive, radiosity),
        ) in world
            .query::<(
                Entity,
                Option<&Handle<Mesh>>,
                Option<&Handle<Material>>,
                Option<&Shading>,
                Option<&GlobalTransform>,
                Option<&Visible>,
                Option<&AnalyticSphere>,
                (
                    Option<&radiant_scene::NotShadowCaster>,
                    Option<&radiant_scene::NotShadowReceiver>,
                    Option<&radiant_scene::RadiosityMesh>,
                ),
            )>()
            .iter()
        {
            if visible.is_some_and(|v| !v.0) || (mesh_h.is_none() && sphere.is_none()) {
                continue;
            }
            let material = material_h
                .and_then(|h| assets.materials().get(*h))
                .copied()
                .unwrap_or_default();
            let mut shading = Shading::resolve(shading, force, &material);
            let mut mesh_h = mesh_h;
            if shading == Shading::Radiosity && baked && sphere.is_none() {
                match radiosity.filter(|r| assets.meshes().contains(r.0)) {
                    Some(r) => mesh_h = Some(&r.0),
                    None => shading = Shading::Gouraud,
                }
            }
            if !include(shading) {
                continue;
            }
            let to_world = global.copied().unwrap_or_default().0;
            let material = material.with_lobe(force_lobe.unwrap_or(material.lobe));
            let geometry = match (sphere, mesh_h) {
                (Some(s), _) => GeometryInputs::Sphere(s.radius.abs().to_bits()),
                (None, Some(h)) => {
                    GeometryInputs::Mesh(*h, assets.meshes().generation(*h).unwrap_or(0))
                }
                (None, None) => continue,
            };
            // Radiant meshes have two UV sets: a slot on another is not applied (as on the GPU).
            let slot = |s: Option<radiant_scene::TextureSlot>| {
                let s = s.filter(|s| s.uv_set <= 1)?;
                Some((s.texture, assets.textures().generation(s.texture)?))
            };
            let inputs = InstanceInputs {
                to_world: affine_bits(&to_world),
                material,
                maps: [
                    slot(material.maps.base_color),
                    slot(material.maps.metallic_roughness),
                    slot(material.maps.emissive),
                    slot(material.maps.normal),
                    slot(material.maps.occlusion),
                ],
                measured: material
                    .measured_table()
                    .and_then(|h| Some((h, assets.measured().generation(h)?))),
                shading,
                geometry,
                shadows: (no_cast.is_none(), no_receive.is_none()),
            };
            let old = self.instances.remove(&entity);
            let Some(cached) =
                self.reuse_or_make(old, entity, inputs, to_world, assets, &mut stats)
            else {
                continue;
            };
            gathered.push((cached.key.clone(), cached.instance.clone()));
            seen.insert(entity, cached);
        }
        // What is left was not seen this time: it is gone.
        self.changed
            .extend(self.instances.values().map(|c| c.key.aabb()));
        self.instances = seen;
        self.gather_hair(world, assets, &mut gathered, &mut stats);
        gathered.sort_by_key(|(k, _)| k.entity.to_bits());
        let (flat, gathered): (Vec<_>, Vec<_>) =
            gathered.into_iter().partition(|(_, i)| flattens(i));
        let flat: Vec<Instance> = flat.into_iter().map(|(_, i)| i).collect();
        let flat_keys: Vec<FlatKey> = flat.iter().filter_map(FlatKey::of).collect();
        let flat_meshes = match &self.flat {
            Some((k, f)) if *k == flat_keys => f.clone(),
            _ => {
                let f = Arc::new(FlatMeshes::new(flat.iter()));
                stats.flat_rebuilt = true;
                self.flat = Some((flat_keys, f.clone()));
                f
            }
        };
        stats.flattened = flat.len() as u32;
        let keys: Vec<InstanceKey> = gathered.iter().map(|(k, _)| k.clone()).collect();
        let (tlas, order) = match &self.tlas {
            Some((t, order)) if keys == self.tlas_key => (t.clone(), order.clone()),
            _ => {
                let bounds: Vec<PrimBounds> =
                    gathered.iter().map(|(_, i)| world_bounds(i)).collect();
                let bvh = Bvh::build(&bounds);
                let order = bvh.order.clone();
                let t = Arc::new(bvh);
                stats.tlas_rebuilt = true;
                self.tlas = Some((t.clone(), order.clone()));
                self.tlas_key = keys;
                (t, order)
            }
        };
        let mut slots: Vec<Option<Instance>> = gathered.into_iter().map(|(_, i)| Some(i)).collect();
        let mut instances: Vec<Instance> = order
            .iter()
            .filter_map(|&i| slots[i as usize].take())
            .collect();
        let flat_base = instances.len() as u32;
        instances.extend(flat);

        let has_blended = instances
            .iter()
            .any(|i| i.material.alpha_mode == AlphaMode::Blend);
        let mut scene = TraceScene {
            instances,
            tlas,
            flat: flat_meshes,
            flat_base,
            lights: collect_lights(world),
            has_blended,
            ..TraceScene::default()
        };
        stats.emitters_rebuilt = self.emitters_of(&mut scene);
        stats.build_time = start.elapsed();
        (scene, stats)
    }

    /// Adds every visible entity's [`Hair`] to `gathered`, reusing the instances whose inputs
    /// are unchanged and each strand asset's hierarchy while its generation is the same.
    fn gather_hair(
        &mut self,
        world: &World,
        assets: &impl RenderAssets,
        gathered: &mut Vec<(InstanceKey, Instance)>,
        stats: &mut BuildStats,
    ) {
        self.strands.retain(|h, _| assets.strands().contains(*h));
        let mut seen = HashMap::with_capacity(self.hair_instances.len());
        for (entity, hair, global, visible, (no_cast, no_receive)) in world
            .query::<(
                Entity,
                &Hair,
                Option<&GlobalTransform>,
                Option<&Visible>,
                (
                    Option<&radiant_scene::NotShadowCaster>,
                    Option<&radiant_scene::NotShadowReceiver>,
                ),
            )>()
            .iter()
        {
            if visible.is_some_and(|v| !v.0) {
                continue;
            }
            let Some(generation) = assets.strands().generation(hair.strands) else {
                continue;
            };
            let to_world = global.copied().unwrap_or_default().0;
            let inputs = InstanceInputs {
                to_world: affine_bits(&to_world),
                material: Material::default(),
                maps: [None; 5],
                measured: None,
                shading: Shading::Phong,
                geometry: GeometryInputs::Hair(hair.strands, generation, hair.fibre.sanitized()),
                shadows: (no_cast.is_none(), no_receive.is_none()),
            };
            let old = self.hair_instances.remove(&entity);
            let Some(cached) = self.reuse_or_make(old, entity, inputs, to_world, assets, stats)
            else {
                continue;
            };
            gathered.push((cached.key.clone(), cached.instance.clone()));
            seen.insert(entity, cached);
        }
        self.changed
            .extend(self.hair_instances.values().map(|c| c.key.aabb()));
        self.hair_instances = seen;
    }

    /// `old` if it was made from `inputs`; otherwise a new instance of `entity` (`None` if it
    /// cannot be traced), with the old one's bounds and the new one's noted as changed.
    fn reuse_or_make(
        &mut self,
        old: Option<CachedInstance>,
        entity: Entity,
        inputs: InstanceInputs,
        to_world: Affine3A,
        assets: &impl RenderAssets,
        stats: &mut BuildStats,
    ) -> Option<CachedInstance> {
        match old {
            Some(c) if c.inputs == inputs => Some(c),
            old => {
                if let Some(old) = old {
                    self.changed.push(old.key.aabb());
                }
                let c = self.instance(entity, inputs, to_world, assets, stats)?;
                stats.instances_updated += 1;
                self.changed.push(c.key.aabb());
                Some(c)
            }
        }
    }

    /// A new instance of `entity` from `inputs`, building its mesh's BLAS if that mesh is new
    /// or changed. `None` if it cannot be traced: a degenerate or non-finite transform, or a
    /// mesh that is missing, fails validation, or is a line or point list.
    fn instance(
        &mut self,
        entity: Entity,
        inputs: InstanceInputs,
        to_world: Affine3A,
        assets: &impl RenderAssets,
        stats: &mut BuildStats,
    ) -> Option<CachedInstance> {
        let det = Mat3::from(to_world.matrix3).determinant();
        if !det.is_finite() || det.abs() < 1e-30 || !to_world.translation.is_finite() {
            return None;
        }
        let geometry = match inputs.geometry {
            GeometryInputs::Sphere(radius) => Geometry::Sphere {
                radius: f32::from_bits(radius),
            },
            GeometryInputs::Mesh(h, generation) => {
                let geom = match self.meshes.get(&h) {
                    Some((g, geom)) if *g == generation => geom.clone(),
                    _ => {
                        let mesh = assets.meshes().get(h)?;
                        // Lines and points have no surface for a ray to hit.
                        let traceable = mesh.topology == radiant_scene::Topology::Triangles
                            && mesh.validate().is_ok();
                        let geom = traceable.then(|| {
                            stats.blas_builds += 1;
                            Arc::new(MeshGeometry {
                                blas: TriangleBlas::new(mesh),
                                mesh: mesh.clone(),
                            })
                        });
                        self.meshes.insert(h, (generation, geom.clone()));
                        geom
                    }
                };
                Geometry::Mesh(geom?)
            }
            GeometryInputs::Hair(h, generation, fibre) => {
                let strands = match self.strands.get(&h) {
                    Some((g, geom)) if *g == generation => geom.clone(),
                    _ => {
                        let geom = Arc::new(HairGeometry::new(assets.strands().get(h)?));
                        stats.strand_builds += 1;
                        self.strands.insert(h, (generation, geom.clone()));
                        geom
                    }
                };
                if strands.segment_count() == 0 {
                    return None;
                }
                Geometry::Hair { strands, fibre }
            }
        };
        let mut texture = |key: Option<(Handle<Texture>, u64)>,
                           slot: Option<radiant_scene::TextureSlot>| {
            let (h, generation) = key?;
            let texture = match self.textures.get(&h) {
                Some((g, t)) if *g == generation => t.clone(),
                _ => {
                    let t = Arc::new(TracedTexture::new(assets.textures().get(h)?.clone()));
                    self.textures.insert(h, (generation, t.clone()));
                    t
                }
            };
            let slot = slot?;
            Some(MapSlot {
                texture,
                transform: slot.transform,
                uv_set: slot.uv_set,
            })
        };
        let base_color = texture(inputs.maps[0], inputs.material.maps.base_color);
        let metallic_roughness = texture(inputs.maps[1], inputs.material.maps.metallic_roughness);
        let emissive = texture(inputs.maps[2], inputs.material.maps.emissive);
        let normal = texture(inputs.maps[3], inputs.material.maps.normal);
        let occlusion = texture(inputs.maps[4], inputs.material.maps.occlusion);
        let measured = inputs.measured.and_then(|(h, generation)| {
            Some(match self.measured.get(&h) {
                Some((g, t)) if *g == generation => t.clone(),
                _ => {
                    let t = Arc::new(assets.measured().get(h)?.clone());
                    self.measured.insert(h, (generation, t.clone()));
                    t
                }
            })
        });
        let instance = Instance {
            entity,
            geometry,
            to_world,
            to_object: to_world.inverse(),
            untransformed: to_world == Affine3A::IDENTITY,
            normal_matrix: Mat3::from(to_world.matrix3).inverse().transpose(),
            mirrored: det < 0.0,
            material: inputs.material,
            base_color,
            metallic_roughness,
            emissive,
            normal,
            occlusion,
            measured,
            shading: inputs.shading,
            casts_shadows: inputs.shadows.0,
            receives_shadows: inputs.shadows.1,
        };
        let b = world_bounds(&instance);
        let key = InstanceKey {
            entity,
            bounds: [b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z].map(f32::to_bits),
        };
        Some(CachedInstance {
            inputs,
            instance,
            key,
        })
    }

    /// Gives `scene` its emitters: the cached ones if the emissive instances are as they were,
    /// otherwise gathered anew. Returns whether they were gathered.
    fn emitters_of(&mut self, scene: &mut TraceScene) -> bool {
        let key: Vec<EmissiveInstance> = scene
            .instances
            .iter()
            .enumerate()
            .filter(|(_, i)| i.material.emission.max_element() > 0.0)
            .filter_map(|(index, i)| {
                let Geometry::Mesh(g) = &i.geometry else {
                    return None;
                };
                Some(EmissiveInstance {
                    index: index as u32,
                    entity: i.entity,
                    to_world: affine_bits(&i.to_world),
                    emission: i.material.emission.to_array().map(f32::to_bits),
                    mesh: g.clone(),
                })
            })
            .collect();
        let rebuilt = !self.emitters.as_ref().is_some_and(|c| c.key == key);
        if rebuilt {
            let (emitters, cdf, of) = gather_emitters(&scene.instances);
            self.emitters = Some(CachedEmitters {
                key,
                emitters: Arc::new(emitters),
                cdf: Arc::new(cdf),
                of: Arc::new(of),
            });
        }
        if let Some(c) = &self.emitters {
            scene.emitters = c.emitters.clone();
            scene.emitter_cdf = c.cdf.clone();
            scene.emitter_of = c.of.clone();
        }
        rebuilt
    }
}

/// The bits of an affine transform, for comparing inputs exactly.
fn affine_bits(a: &Affine3A) -> [u32; 12] {
    let mut bits = [0u32; 12];
    for (b, v) in bits.iter_mut().zip(a.to_cols_array()) {
        *b = v.to_bits();
    }
    bits
}

/// The emissive triangles of `instances` in world space, their cumulative power, and each
/// one's `(instance, triangle)`.
#[allow(clippy::type_complexity)]
fn gather_emitters(instances: &[Instance]) -> (Vec<Emitter>, Vec<f32>, HashMap<(u32, u32), u32>) {
    let (mut emitters, mut cdf, mut of) = (Vec::new(), Vec::new(), HashMap::new());
    let mut power = 0.0f32;
    for (ii, inst) in instances.iter().enumerate() {
        let e = inst.material.emission;
        if e.max_element() <= 0.0 {
            continue;
        }
        let Geometry::Mesh(g) = &inst.geometry else {
            continue;
        };
        for (ti, t) in g.mesh.indices.chunks_exact(3).enumerate() {
            let p = [0, 1, 2].map(|k| {
                inst.to_world
                    .transform_point3(g.mesh.positions[t[k] as usize])
            });
            let mut n = (p[1] - p[0]).cross(p[2] - p[0]);
            let area = 0.5 * n.length();
            if !area.is_finite() || area <= 0.0 {
                continue;
            }
            n = n.normalize();
            if inst.mirrored {
                n = -n;
            }
            power += area * (e.x + e.y + e.z);
            of.insert((ii as u32, ti as u32), emitters.len() as u32);
            let corners = |set: &[Vec2]| {
                (!set.is_empty())
                    .then(|| [0, 1, 2].map(|k| set.get(t[k] as usize).copied().unwrap_or_default()))
            };
            emitters.push(Emitter {
                p,
                n,
                area,
                radiance: e,
                instance: ii as u32,
                uv: corners(&g.mesh.uvs),
                uv1: corners(&g.mesh.uvs1),
            });
            cdf.push(power);
        }
    }
    (emitters, cdf, of)
}

fn world_bounds(i: &Instance) -> PrimBounds {
    let (min, max) = match &i.geometry {
        Geometry::Mesh(g) => match g.blas.bvh.bounds() {
            Some(b) => b,
            None => (Vec3::ZERO, Vec3::ZERO),
        },
        Geometry::Sphere { radius } => (Vec3::splat(-radius), Vec3::splat(*radius)),
        Geometry::Hair { strands, .. } => strands
            .bounds()
            .map_or((Vec3::ZERO, Vec3::ZERO), |b| (b.min, b.max)),
    };
    let b = radiant_scene::Aabb { min, max }.transformed(&i.to_world);
    // Widen by the transform's rounding so a grazing ray cannot slip past.
    let pad = (b.max.abs().max(b.min.abs())) * gamma(3);
    PrimBounds {
        min: b.min - pad,
        max: b.max + pad,
    }
}

impl TraceScene {
    /// The number of instances.
    pub fn len(&self) -> usize {
        self.instances.len()
    }

    /// Whether the scene has no instance.
    pub fn is_empty(&self) -> bool {
        self.instances.is_empty()
    }

    /// The probability of choosing emitter `i` when sampling by power.
    pub fn emitter_probability(&self, i: usize) -> f32 {
        let total = *self.emitter_cdf.last().unwrap_or(&1.0);
        let prev = if i == 0 { 0.0 } else { self.emitter_cdf[i - 1] };
        (self.emitter_cdf[i] - prev) / total
    }

    /// Picks an emitter in proportion to its power, given `u ∈ [0, 1)`: its index, and `u`
    /// rescaled to `[0, 1)` across the chosen emitter's share of `[0, 1)`. The rescaled number
    /// is uniform, whichever emitter was chosen, and is meant to be used again (for a point on
    /// the emitter), so that stratified numbers stay stratified over all the emitters taken
    /// together, as over one quad's two triangles. It keeps fewer bits than `u`: about
    /// log₂ of the number of emitters fewer, for emitters of equal power.
    pub fn sample_emitter(&self, u: f32) -> Option<(usize, f32)> {
        let total = *self.emitter_cdf.last()?;
        let x = u * total;
        let i = self
            .emitter_cdf
            .partition_point(|&c| c <= x)
            .min(self.emitters.len() - 1);
        let low = if i == 0 { 0.0 } else { self.emitter_cdf[i - 1] };
        let share = self.emitter_cdf[i] - low;
        let rest = if share > 0.0 {
            ((x - low) / share).clamp(0.0, 1.0 - f32::EPSILON / 2.0)
        } else {
            0.0
        };
        Some((i, rest))
    }

    /// The nearest hit of `ray`.
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let prep = RayPrep::new(ray);
        let mut best: Option<Hit> = None;
        let mut t_max = ray.t_max;
        if let Some((s, h)) = self.flat.blas.intersect(&prep, t_max) {
            let (k, prim) = self.flat.owner_of(s);
            t_max = h.t;
            best = Some(Hit {
                t: h.t,
                instance: self.flat_base + k,
                prim,
                b: h.b,
            });
        }
        self.tlas
            .traverse(ray.o, prep.inv_d, &mut t_max, |first, count, t_max| {
                for slot in first..first + count {
                    let inst = &self.instances[slot];
                    let (o, d) = inst.local(ray);
                    match &inst.geometry {
                        Geometry::Mesh(g) => {
                            let found = if inst.material.alpha_mode == AlphaMode::Opaque {
                                g.blas.intersect(&inst.local_prep(&prep, o, d), *t_max)
                            } else {
                                nearest_uncut(inst, g, o, d, *t_max)
                            };
                            if let Some((s, h)) = found {
                                *t_max = h.t;
                                best = Some(Hit {
                                    t: h.t,
                                    instance: slot as u32,
                                    prim: g.blas.prim[s],
                                    b: h.b,
                                });
                            }
                        }
                        Geometry::Sphere { radius } => {
                            if let Some(t) = intersect_sphere(o, d, *radius, *t_max) {
                                *t_max = t;
                                best = Some(Hit {
                                    t,
                                    instance: slot as u32,
                                    prim: 0,
                                    b: [1.0, 0.0, 0.0],
                                });
                            }
                        }
                        Geometry::Hair { strands, .. } => {
                            if let Some((seg, h)) = strands.intersect(o, d, *t_max) {
                                *t_max = h.t;
                                best = Some(Hit {
                                    t: h.t,
                                    instance: slot as u32,
                                    prim: seg,
                                    b: [1.0 - h.v, h.v, 0.0],
                                });
                            }
                        }
                    }
                }
                false
            });
        best
    }

    /// Whether anything that casts shadows blocks `ray` on `(0, t_max)` (instances with
    /// [`Instance::casts_shadows`] false let every ray through).
    pub fn occluded(&self, ray: &Ray) -> bool {
        let prep = RayPrep::new(ray);
        if self.flat.blas.occluded(&prep, ray.t_max) {
            return true;
        }
        let mut hit = false;
        let mut t_max = ray.t_max;
        self.tlas
            .traverse(ray.o, prep.inv_d, &mut t_max, |first, count, t_max| {
                for slot in first..first + count {
                    let inst = &self.instances[slot];
                    if !inst.casts_shadows {
                        continue;
                    }
                    let (o, d) = inst.local(ray);
                    let blocked = match &inst.geometry {
                        Geometry::Mesh(g) if inst.material.alpha_mode != AlphaMode::Opaque => {
                            nearest_uncut(inst, g, o, d, *t_max).is_some()
                        }
                        Geometry::Mesh(g) => g.blas.occluded(&inst.local_prep(&prep, o, d), *t_max),
                        Geometry::Sphere { radius } => {
                            intersect_sphere(o, d, *radius, *t_max).is_some()
                        }
                        Geometry::Hair { strands, .. } => strands.occluded(o, d, *t_max),
                    };
                    if blocked {
                        hit = true;
                        return true;
                    }
                }
                false
            });
        hit
    }

    /// How much of the light along `ray` on `(0, t_max)` gets through: 0 if an opaque (or
    /// uncut) surface blocks it, else the product of `1 − coverage` over every blended surface
    /// it crosses (up to [`MAX_CUT_OUTS`] on each instance). Instances that cast no shadows let
    /// it through. [`occluded`](Self::occluded)
    /// answers alone where the scene has no blended surface.
    pub fn transmittance(&self, ray: &Ray) -> f32 {
        if !self.has_blended {
            return if self.occluded(ray) { 0.0 } else { 1.0 };
        }
        let prep = RayPrep::new(ray);
        if self.flat.blas.occluded(&prep, ray.t_max) {
            return 0.0;
        }
        let mut through = 1.0f32;
        let mut t_max = ray.t_max;
        self.tlas
            .traverse(ray.o, prep.inv_d, &mut t_max, |first, count, t_max| {
                for slot in first..first + count {
                    let inst = &self.instances[slot];
                    if !inst.casts_shadows {
                        continue;
                    }
                    let (o, d) = inst.local(ray);
                    through *= match &inst.geometry {
                        Geometry::Mesh(g) if inst.material.alpha_mode == AlphaMode::Blend => {
                            blended_transmittance(inst, g, o, d, *t_max)
                        }
                        Geometry::Mesh(g) if inst.material.alpha_mode != AlphaMode::Opaque => {
                            nearest_uncut(inst, g, o, d, *t_max).map_or(1.0, |_| 0.0)
                        }
                        Geometry::Mesh(g) => {
                            if g.blas.occluded(&inst.local_prep(&prep, o, d), *t_max) {
                                0.0
                            } else {
                                1.0
                            }
                        }
                        Geometry::Sphere { radius }
                            if inst.material.alpha_mode == AlphaMode::Blend =>
                        {
                            // Each of the (at most two) crossings.
                            let a = inst.coverage_at(0, [1.0, 0.0, 0.0]);
                            let mut start = 0.0f32;
                            let mut through = 1.0;
                            for _ in 0..2 {
                                let Some(t) =
                                    intersect_sphere(o + d * start, d, *radius, *t_max - start)
                                else {
                                    break;
                                };
                                through *= 1.0 - a;
                                start += t * (1.0 + 1e-5) + 1e-7;
                            }
                            through
                        }
                        Geometry::Sphere { radius } => {
                            if intersect_sphere(o, d, *radius, *t_max).is_some() {
                                0.0
                            } else {
                                1.0
                            }
                        }
                        Geometry::Hair { strands, .. } => {
                            if strands.occluded(o, d, *t_max) {
                                0.0
                            } else {
                                1.0
                            }
                        }
                    };
                    if through <= 0.0 {
                        return true;
                    }
                }
                false
            });
        through.max(0.0)
    }

    /// The geometry at `hit` of `ray`, in world space.
    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> Interaction {
        self.interaction_in_cone(ray, hit, None)
    }

    /// [`interaction`](Self::interaction) of a ray with footprint `cone`, whose maps are read
    /// at the mip level the cone's width there calls for ([`Interaction::footprint`]).
    pub fn interaction_in_cone(&self, ray: &Ray, hit: &Hit, cone: Option<RayCone>) -> Interaction {
        let inst = &self.instances[hit.instance as usize];
        let m = &inst.to_world;
        let (p_obj, ng_obj, ns_obj, corners, vn) = match &inst.geometry {
            Geometry::Mesh(g) => {
                let t = &g.mesh.indices[hit.prim as usize * 3..hit.prim as usize * 3 + 3];
                let c = [0, 1, 2].map(|k| g.mesh.positions[t[k] as usize]);
                let n = [0, 1, 2].map(|k| g.mesh.normals[t[k] as usize]);
                let p = hit_point(hit.b, c[0], c[1], c[2]);
                let ng = (c[1] - c[0]).cross(c[2] - c[0]);
                let ns = n[0] * hit.b[0] + n[1] * hit.b[1] + n[2] * hit.b[2];
                (p, ng, ns, c, n)
            }
            Geometry::Sphere { radius } => {
                let o = inst.to_object.transform_point3(ray.o);
                let d = inst.to_object.transform_vector3(ray.d);
                let p = sphere_point(o, d, hit.t, *radius);
                (p, p.p, p.p, [p.p; 3], [p.p; 3])
            }
            Geometry::Hair { strands, .. } => {
                // The normal from the axis to the point on the tube.
                let seg = strands.segment(hit.prim);
                let o = inst.to_object.transform_point3(ray.o);
                let d = inst.to_object.transform_vector3(ray.d);
                let q = o + d * hit.t;
                let (axis, _) = axis_at(seg, hit.b[1]);
                let n = q - axis;
                let p = ErrPoint {
                    p: q,
                    err: (o.abs() + (d * hit.t).abs()) * gamma(4),
                };
                (p, n, n, [q; 3], [n; 3])
            }
        };
        // Transform the point and its error bound (pbrt-v4's Transform of a Point3fi).
        let p = m.transform_point3(p_obj.p);
        let lin = Mat3::from(m.matrix3);
        let abs = Mat3::from_cols(lin.x_axis.abs(), lin.y_axis.abs(), lin.z_axis.abs());
        let err = (abs * p_obj.err) * (1.0 + gamma(3))
            + (abs * p_obj.p.abs() + Vec3::from(m.translation).abs()) * gamma(3);
        let to_world_n = |n: Vec3| (inst.normal_matrix * n).normalize_or_zero();
        // The normal matrix (the inverse transpose) keeps the object's sides: the object-space
        // winding normal becomes the world normal of the same side, the front side glTF
        // defines (a mirroring transform reverses the world winding, not the side), and the
        // side the vertex normals are on. (It was negated for mirroring instances, which put
        // the shading normal behind the face and shaded a mirrored sphere inside out.)
        let mut ng = to_world_n(ng_obj);
        if ng == Vec3::ZERO {
            ng = -ray.d.normalize_or(Vec3::Z);
        }
        let mut ns = to_world_n(ns_obj);
        if ns == Vec3::ZERO {
            ns = ng;
        } else if ns.dot(ng) < 0.0 {
            // A shading normal on the far side of the surface would make the BRDF see light
            // from behind; bring it to the front side.
            ns = (ns - ng * (1.0001 * ns.dot(ng))).normalize_or(ng);
        }
        // Tangents are directions in the surface: they transform as vectors, and a mirroring
        // transform flips the handedness.
        let tangent = match &inst.geometry {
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
        };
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
        // The normal map bends the shading normal (kept on the front side of the surface, as
        // the interpolated one is).
        let world_corners = corners.map(|c| m.transform_point3(c));
        let footprint = match (&inst.geometry, cone) {
            // Footprints only choose texture levels: without maps there is nothing to choose.
            (Geometry::Mesh(g), Some(cone)) if inst.has_maps() => {
                let world = world_corners;
                let width = cone.width_at(hit.t * ray.d.length());
                uv_footprints(&g.mesh, hit.prim, world, ng, ray.d, width)
            }
            _ => NO_FOOTPRINT,
        };
        if let (Some(texel), Some(t)) = (texel_at(&inst.normal, [uv, uv1], footprint), tangent) {
            let mapped =
                radiant_shading::normal_mapped(ns, t, texel, inst.material.maps.normal_scale);
            ns = if mapped.dot(ng) < 0.0 {
                (mapped - ng * (1.0001 * mapped.dot(ng))).normalize_or(ng)
            } else {
                mapped
            };
        }
        Interaction {
            p: ErrPoint { p, err },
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
            vertex_normals: vn.map(|n| {
                let w = to_world_n(n);
                if w == Vec3::ZERO { ng } else { w }
            }),
        }
    }

    /// The fibre at `hit`, in world space, where `hit` is on an instance's [`Hair`]; `it` is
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

    /// The instance at `index`.
    pub fn instance(&self, index: u32) -> &Instance {
        &self.instances[index as usize]
    }

    /// The radiance an emitter sends from barycentric point `b`: its material's emission times
    /// the emissive texture there, as a ray that hits the point sees it.
    pub fn emitter_radiance(&self, emitter: &Emitter, b: [f32; 3]) -> Vec3 {
        let at = |uv: Option<[Vec2; 3]>| uv.map(|uv| uv[0] * b[0] + uv[1] * b[1] + uv[2] * b[2]);
        match self.instances.get(emitter.instance as usize) {
            Some(inst) if inst.emissive.is_some() => {
                inst.emission_at([at(emitter.uv), at(emitter.uv1)], NO_FOOTPRINT)
            }
            _ => emitter.radiance,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    /// A triangle mapped to UV with a stretch along one edge, placed by assorted rotations,
    /// scales and windings: the footprint's axes in UV are the cone's ellipse on the plane
    /// (width across the ray, width / cos θ along it) carried by the triangle's own map.
    #[test]
    fn footprints_are_the_cones_ellipse_in_uv_units() {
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
