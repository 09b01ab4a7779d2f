//! The scene cache: what is kept between frames and rebuilt only when its inputs change.

use super::*;

/// What the cache rebuilt for a scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BuildStats {
    /// Bottom-level hierarchies built (one per new or changed mesh that could not be
    /// refitted).
    pub blas_builds: u32,
    /// Bottom-level hierarchies refitted: a changed mesh whose triangles are the same and
    /// only its vertices moved (a posed mesh), within
    /// [`REFIT_COST_LIMIT`](crate::triangle::REFIT_COST_LIMIT) of the tree's built cost.
    pub blas_refits: u32,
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
    /// Instances merged into the merged hierarchy of small meshes (see [`MERGE_MAX_TRIANGLES`]).
    pub merged: u32,
    /// Whether that hierarchy was rebuilt (one of its instances moved, changed its mesh,
    /// came or went).
    pub merged_rebuilt: bool,
    /// Time spent building.
    pub build_time: Duration,
}

/// Keeps the traced scene between frames: each mesh's BLAS (by generation), each entity's
/// instance (by its inputs), the TLAS (by the instances' bounds) and the emitters (by the
/// emissive instances). [`BuildStats`] says what a build redid.
#[derive(Default)]
pub struct SceneCache {
    /// Per mesh, the generation seen and its geometry (`None`: it failed validation then).
    pub(super) meshes: HashMap<Handle<Mesh>, (u64, Option<Arc<MeshGeometry>>)>,
    /// Per texture, the generation seen and a shared copy.
    pub(super) textures: HashMap<Handle<Texture>, (u64, Arc<TracedTexture>)>,
    /// Per measured table, the generation seen and a shared copy.
    pub(super) measured: HashMap<Handle<MeasuredBrdf>, (u64, Arc<MeasuredBrdf>)>,
    /// Per strand asset, the generation seen and its hierarchy.
    pub(super) strands: HashMap<Handle<Strands>, (u64, Arc<HairGeometry>)>,
    pub(super) instances: HashMap<Entity, CachedInstance>,
    /// The instances of entities' [`Hair`] (beside any mesh the same entity has).
    pub(super) hair_instances: HashMap<Entity, CachedInstance>,
    pub(super) tlas_key: Vec<InstanceKey>,
    /// The environment, with its image's generation.
    pub(super) environment: Option<(u64, Arc<TracedEnvironment>)>,
    pub(super) tlas: Option<(Arc<Bvh>, Vec<u32>)>,
    pub(super) merged: Option<(Vec<MergedKey>, Arc<MergedMeshes>)>,
    pub(super) emitters: Option<CachedEmitters>,
    /// The world bounds, before and after, of every instance the last build made anew, added
    /// or dropped.
    pub(super) changed: Vec<Aabb>,
}

/// What the TLAS depends on: which instances there are and their world bounds. A mesh edit
/// that keeps its bounds changes nothing here, so only its BLAS is rebuilt.
#[derive(Clone, PartialEq)]
pub(super) struct InstanceKey {
    pub(super) entity: Entity,
    pub(super) bounds: [u32; 6],
}

impl InstanceKey {
    /// The instance's world bounds.
    pub(super) fn aabb(&self) -> Aabb {
        let b = self.bounds.map(f32::from_bits);
        Aabb {
            min: Vec3::new(b[0], b[1], b[2]),
            max: Vec3::new(b[3], b[4], b[5]),
        }
    }
}

/// What an instance is made from; the same inputs make the same instance.
#[derive(Clone, PartialEq)]
pub(super) struct InstanceInputs {
    /// The transform's bits (so a NaN never compares equal to itself and is always redone).
    pub(super) to_world: [u32; 12],
    pub(super) material: Material,
    /// The base-colour, metallic-roughness, emissive, normal and occlusion textures' handles
    /// and generations.
    pub(super) maps: [Option<(Handle<Texture>, u64)>; 5],
    /// The measured table's handle and generation.
    pub(super) measured: Option<(Handle<MeasuredBrdf>, u64)>,
    pub(super) shading: Shading,
    pub(super) geometry: GeometryInputs,
    /// Casts shadows, receives them.
    pub(super) shadows: (bool, bool),
}

#[derive(Clone, PartialEq)]
pub(super) enum GeometryInputs {
    Mesh(Handle<Mesh>, u64),
    Sphere(u32),
    Hair(Handle<Strands>, u64, Fibre),
}

pub(super) struct CachedInstance {
    pub(super) inputs: InstanceInputs,
    pub(super) instance: Instance,
    pub(super) key: InstanceKey,
}

/// The emitters and what they were gathered from.
pub(super) struct CachedEmitters {
    pub(super) key: Vec<EmissiveInstance>,
    pub(super) emitters: Arc<Vec<Emitter>>,
    pub(super) cdf: Arc<Vec<f32>>,
    pub(super) of: Arc<HashMap<(u32, u32), u32>>,
}

/// What an emissive instance's emitters depend on: its place in the scene, entity, transform,
/// emission and mesh (held, so the comparison is by identity and the address is never reused).
pub(super) struct EmissiveInstance {
    pub(super) index: u32,
    pub(super) entity: Entity,
    pub(super) to_world: [u32; 12],
    pub(super) emission: [u32; 3],
    pub(super) mesh: Arc<MeshGeometry>,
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
        let list = DrawList::of(world, assets, GatherOptions { force, force_lobe });
        self.build_from(&list, assets, true, include)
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
        let list = DrawList::of(world, assets, GatherOptions { force, force_lobe });
        self.build_from(&list, assets, false, |_| true)
    }

    /// The traced scene of a frame's [`DrawList`]: its visible entities and hair, with
    /// radiosity entities drawn from their baked meshes if `baked` ([`Drawn::shown`](radiant_scene::Drawn::shown); the
    /// Whitted tracer), from their own and shaded by their BRDFs otherwise (the path tracer).
    /// `include` chooses the entities by the shading they are traced with.
    pub fn build_from(
        &mut self,
        list: &DrawList,
        assets: &impl RenderAssets,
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
        for item in list.visible() {
            let (shading, geometry) = match (item.sphere, baked) {
                // The tracers see the true sphere, whatever mesh the raster passes draw.
                (Some(r), _) => (item.shading, GeometryInputs::Sphere(r.to_bits())),
                (None, true) => match item.shown() {
                    Some(s) => (s.shading, mesh_inputs(s.mesh, assets)),
                    None => continue,
                },
                (None, false) => match item.mesh {
                    Some(h) => (item.shading, mesh_inputs(h, assets)),
                    None => continue,
                },
            };
            if !include(shading) {
                continue;
            }
            let to_world = item.transform.0;
            let material = item.material;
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
                shadows: (item.casts, item.receives),
            };
            let old = self.instances.remove(&item.entity);
            let Some(cached) =
                self.reuse_or_make(old, item.entity, inputs, to_world, assets, &mut stats)
            else {
                continue;
            };
            gathered.push((cached.key.clone(), cached.instance.clone()));
            seen.insert(item.entity, cached);
        }
        // What is left was not seen this time: it is gone.
        self.changed
            .extend(self.instances.values().map(|c| c.key.aabb()));
        self.instances = seen;
        self.gather_hair(list, assets, &mut gathered, &mut stats);
        gathered.sort_by_key(|(k, _)| k.entity.to_bits());
        let (merged, gathered): (Vec<_>, Vec<_>) =
            gathered.into_iter().partition(|(_, i)| is_merged(i));
        let merged: Vec<Instance> = merged.into_iter().map(|(_, i)| i).collect();
        let merged_keys: Vec<MergedKey> = merged.iter().filter_map(MergedKey::of).collect();
        let merged_meshes = match &self.merged {
            Some((k, f)) if *k == merged_keys => f.clone(),
            _ => {
                let f = Arc::new(MergedMeshes::new(merged.iter()));
                stats.merged_rebuilt = true;
                self.merged = Some((merged_keys, f.clone()));
                f
            }
        };
        stats.merged = merged.len() as u32;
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
        let merged_base = instances.len() as u32;
        instances.extend(merged);

        let has_blended = instances
            .iter()
            .any(|i| i.material.alpha_mode == AlphaMode::Blend);
        let environment = self.environment_of(list, assets);
        let lights = list.lights.clone();
        let mut scene = TraceScene {
            instances,
            tlas,
            merged: merged_meshes,
            merged_base,
            lights,
            has_blended,
            environment,
            ..TraceScene::default()
        };
        stats.emitters_rebuilt = self.emitters_of(&mut scene);
        stats.build_time = start.elapsed();
        (scene, stats)
    }

    /// The list's environment ready for tracing: its image's distribution, kept while the
    /// environment and its image's generation are the same; `None` without one (or while
    /// its image is not in the store, a load that has not finished or failed).
    fn environment_of(
        &mut self,
        list: &DrawList,
        assets: &impl RenderAssets,
    ) -> Option<Arc<TracedEnvironment>> {
        let Some(e) = list.lights.environment else {
            self.environment = None;
            return None;
        };
        let generation = assets.textures().generation(e.map)?;
        if let Some((g, t)) = &self.environment
            && *g == generation
            && t.environment == e
        {
            return Some(t.clone());
        }
        let map = Arc::new(assets.textures().get(e.map)?.clone());
        let t = Arc::new(TracedEnvironment::new(e, map));
        self.environment = Some((generation, t.clone()));
        Some(t)
    }

    /// Adds every visible entity's [`Hair`](radiant_scene::Hair) to `gathered`, reusing the instances whose inputs
    /// are unchanged and each strand asset's hierarchy while its generation is the same.
    pub(super) fn gather_hair(
        &mut self,
        list: &DrawList,
        assets: &impl RenderAssets,
        gathered: &mut Vec<(InstanceKey, Instance)>,
        stats: &mut BuildStats,
    ) {
        self.strands.retain(|h, _| assets.strands().contains(*h));
        let mut seen = HashMap::with_capacity(self.hair_instances.len());
        for item in list.hair.iter().filter(|h| h.visible) {
            let hair = &item.hair;
            let Some(generation) = assets.strands().generation(hair.strands) else {
                continue;
            };
            let to_world = item.transform.0;
            let inputs = InstanceInputs {
                to_world: affine_bits(&to_world),
                material: Material::default(),
                maps: [None; 5],
                measured: None,
                shading: Shading::Phong,
                geometry: GeometryInputs::Hair(hair.strands, generation, hair.fibre.sanitized()),
                shadows: (item.casts, item.receives),
            };
            let old = self.hair_instances.remove(&item.entity);
            let Some(cached) =
                self.reuse_or_make(old, item.entity, inputs, to_world, assets, stats)
            else {
                continue;
            };
            gathered.push((cached.key.clone(), cached.instance.clone()));
            seen.insert(item.entity, cached);
        }
        self.changed
            .extend(self.hair_instances.values().map(|c| c.key.aabb()));
        self.hair_instances = seen;
    }

    /// `old` if it was made from `inputs`; otherwise a new instance of `entity` (`None` if it
    /// cannot be traced), with the old one's bounds and the new one's noted as changed.
    pub(super) fn reuse_or_make(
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
    pub(super) fn instance(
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
                        let before = self.meshes.get(&h).and_then(|(_, g)| g.as_ref());
                        let geom = traceable.then(|| {
                            // A mesh whose vertices alone moved (a new pose) keeps its tree,
                            // refitted, until the pose drifts too far from the one it was
                            // built for.
                            let refitted = before.and_then(|b| b.refit(mesh));
                            let blas = match refitted {
                                Some(blas) => {
                                    stats.blas_refits += 1;
                                    blas
                                }
                                None => {
                                    stats.blas_builds += 1;
                                    TriangleBlas::new(mesh)
                                }
                            };
                            Arc::new(MeshGeometry {
                                blas,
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
    pub(super) fn emitters_of(&mut self, scene: &mut TraceScene) -> bool {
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
/// A mesh's inputs: its handle and generation.
fn mesh_inputs(h: Handle<Mesh>, assets: &impl RenderAssets) -> GeometryInputs {
    GeometryInputs::Mesh(h, assets.meshes().generation(h).unwrap_or(0))
}

pub(super) fn affine_bits(a: &Affine3A) -> [u32; 12] {
    let mut bits = [0u32; 12];
    for (b, v) in bits.iter_mut().zip(a.to_cols_array()) {
        *b = v.to_bits();
    }
    bits
}

/// The emissive triangles of `instances` in world space, their cumulative power, and each
/// one's `(instance, triangle)`.
#[allow(clippy::type_complexity)]
pub(super) fn gather_emitters(
    instances: &[Instance],
) -> (Vec<Emitter>, Vec<f32>, HashMap<(u32, u32), u32>) {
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

pub(super) fn world_bounds(i: &Instance) -> PrimBounds {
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
