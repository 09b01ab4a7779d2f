//! Instances: an entity as the tracer holds it (geometry, transform, material and maps),
//! its texture lookups and its cut-outs.

use super::*;

/// A mesh as the tracer holds it: its hierarchy and its vertex data (for normals).
#[derive(Debug)]
pub struct MeshGeometry {
    /// The bottom-level hierarchy.
    pub blas: TriangleBlas,
    /// The mesh (positions, normals, indices).
    pub mesh: Mesh,
}

impl MeshGeometry {
    /// `self`'s hierarchy refitted to `mesh`, the same triangles with moved vertices; `None`
    /// where it cannot be (other triangles, or too far a drift: see
    /// [`TriangleBlas::refit`]).
    pub fn refit(&self, mesh: &Mesh) -> Option<TriangleBlas> {
        if mesh.topology != self.mesh.topology || mesh.indices != self.mesh.indices {
            return None;
        }
        self.blas.refit(&mesh.positions, &mesh.indices)
    }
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

impl Instance {
    /// `ray`'s origin and direction in this instance's space.
    #[inline]
    pub(super) fn local(&self, ray: &Ray) -> (Vec3, Vec3) {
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
    pub(super) fn local_prep<'a>(&self, world: &'a RayPrep, o: Vec3, d: Vec3) -> Cow<'a, RayPrep> {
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
    pub(super) fn texture_alpha_at(&self, prim: u32, b: [f32; 3]) -> f32 {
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
    pub(super) fn has_maps(&self) -> bool {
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
pub(super) fn nearest_uncut(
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
pub(super) fn blended_transmittance(
    inst: &Instance,
    g: &MeshGeometry,
    o: Vec3,
    d: Vec3,
    t_max: f32,
) -> f32 {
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
pub(super) fn texel_at(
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
