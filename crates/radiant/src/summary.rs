//! A structured description of a world: what `radiant inspect` prints.

use std::collections::BTreeMap;

use glam::Vec3;
use hecs::{Entity, World};
use radiant_assets::{AssetStore, Handle};
use radiant_scene::{
    Aabb, AmbientLight, Camera, DirectionalLight, DrawList, GatherOptions, GlobalTransform,
    Material, Name, PointLight, Projection, ShadingModel, SpotLight,
};

/// One renderable entity.
#[derive(Clone, Debug, PartialEq)]
pub struct EntitySummary {
    /// The entity.
    pub entity: Entity,
    /// Its [`Name`], if any.
    pub name: Option<String>,
    /// Its shading model as the textbook names it: its frequency (Phong if it has none),
    /// `blinn-phong` for Phong shading of a Blinn-Phong material.
    pub shading: ShadingModel,
    /// Its material's name, when known.
    pub material: Option<String>,
    /// Triangles in its mesh.
    pub triangles: usize,
    /// Vertices in its mesh.
    pub vertices: usize,
    /// Degenerate triangles in its mesh (counted by `Mesh::validate`).
    pub degenerate_triangles: usize,
    /// Its bounds in world space.
    pub world_bounds: Aabb,
    /// Whether it is drawn.
    pub visible: bool,
    /// Why its mesh cannot be drawn, if it cannot.
    pub mesh_error: Option<String>,
}

/// One light.
#[derive(Clone, Debug, PartialEq)]
pub struct LightSummary {
    /// Its [`Name`], if any.
    pub name: Option<String>,
    /// `"point"`, `"spot"`, `"directional"` or `"ambient"`.
    pub kind: &'static str,
    /// A one-line description of its parameters, with units.
    pub description: String,
}

/// Everything `radiant inspect` reports about a world.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneSummary {
    /// A description of each camera.
    pub cameras: Vec<String>,
    /// The lights.
    pub lights: Vec<LightSummary>,
    /// The named materials.
    pub materials: Vec<(String, Material)>,
    /// The renderable entities (those with a mesh).
    pub entities: Vec<EntitySummary>,
    /// The sum of all entities' triangles.
    pub triangles: usize,
    /// The union of the visible entities' world bounds.
    pub bounds: Aabb,
    /// Each entity with [`Hair`](radiant_scene::Hair), in entity order.
    pub hair: Vec<HairSummary>,
    /// Each animated model's clips, one line each: index, name, duration, channels, targets
    /// and interpolations (empty without animations).
    pub animations: Vec<String>,
    /// Each skinned or morphed entity, one line each: its node's name, the skin's joints and
    /// the morph targets (empty without any).
    pub posed: Vec<String>,
}

/// One entity's hair in a [`SceneSummary`].
#[derive(Clone, Debug, PartialEq)]
pub struct HairSummary {
    /// The entity.
    pub entity: Entity,
    /// Its name, if it has one.
    pub name: Option<String>,
    /// Its strands (0 when the asset is not loaded).
    pub strands: usize,
    /// Their segments.
    pub segments: usize,
    /// Whether the strand asset is missing from the store.
    pub missing: bool,
}

fn fmt_v(v: Vec3) -> String {
    if v.x == v.y && v.y == v.z {
        format!("{}", v.x)
    } else {
        format!("[{}, {}, {}]", v.x, v.y, v.z)
    }
}

impl SceneSummary {
    /// Describes `world`, whose meshes and materials are in `store`. `material_names` gives
    /// materials their names (as [`SpawnedScene::materials`](radiant_scene::SpawnedScene) does);
    /// run [`propagate_transforms`](radiant_scene::propagate_transforms) first so that world
    /// bounds are right.
    pub fn of(
        world: &World,
        store: &AssetStore,
        material_names: &BTreeMap<String, Handle<Material>>,
    ) -> Self {
        let name_of = |e: Entity| world.get::<&Name>(e).ok().map(|n| n.0.clone());
        let material_name: BTreeMap<Handle<Material>, &str> = material_names
            .iter()
            .map(|(n, h)| (*h, n.as_str()))
            .collect();

        let mut cameras = Vec::new();
        for (index, entity) in crate::framing::cameras(world).into_iter().enumerate() {
            let Ok(cam) = world.get::<&Camera>(entity) else {
                continue;
            };
            let g = world
                .get::<&GlobalTransform>(entity)
                .map(|g| *g)
                .unwrap_or_default();
            let p = g.translation();
            let fwd = g.transform_vector(Vec3::NEG_Z).normalize_or_zero();
            let proj = match cam.projection {
                Projection::Perspective { yfov, near, far } => {
                    format!(
                        "perspective, yfov {:.1}°, near {near}, far {far}",
                        yfov.to_degrees()
                    )
                }
                Projection::Orthographic { height, near, far } => {
                    format!("orthographic, height {height} m, near {near}, far {far}")
                }
            };
            let name = name_of(entity).map_or_else(String::new, |n| format!(" \"{n}\""));
            cameras.push(format!(
                "{index}{name}: {proj}, at ({:.2}, {:.2}, {:.2}) looking along ({:.2}, {:.2}, {:.2})",
                p.x, p.y, p.z, fwd.x, fwd.y, fwd.z
            ));
        }

        let mut lights = Vec::new();
        let place = |g: Option<&GlobalTransform>| g.copied().unwrap_or_default();
        for (e, l, g) in world
            .query::<(Entity, &PointLight, Option<&GlobalTransform>)>()
            .iter()
        {
            let p = place(g).translation();
            lights.push(LightSummary {
                name: name_of(e),
                kind: "point",
                description: format!(
                    "I = {} W/sr at ({}, {}, {}), {:?} falloff{}",
                    fmt_v(l.intensity),
                    p.x,
                    p.y,
                    p.z,
                    l.falloff,
                    l.range.map_or(String::new(), |r| format!(", range {r} m"))
                ),
            });
        }
        for (e, l, g) in world
            .query::<(Entity, &SpotLight, Option<&GlobalTransform>)>()
            .iter()
        {
            let g = place(g);
            let p = g.translation();
            let axis = g.transform_vector(l.direction).normalize_or_zero();
            lights.push(LightSummary {
                name: name_of(e),
                kind: "spot",
                description: format!(
                    "I = {} W/sr at ({}, {}, {}), axis ({:.2}, {:.2}, {:.2}), cone {:.1}°, cos^{} falloff, soft edge {:.1}°{}",
                    fmt_v(l.intensity),
                    p.x,
                    p.y,
                    p.z,
                    axis.x,
                    axis.y,
                    axis.z,
                    l.angle.to_degrees(),
                    l.exponent,
                    l.soft_edge.to_degrees(),
                    l.range.map_or(String::new(), |r| format!(", range {r} m"))
                ),
            });
        }
        for (e, l, g) in world
            .query::<(Entity, &DirectionalLight, Option<&GlobalTransform>)>()
            .iter()
        {
            let d = place(g).transform_vector(l.direction).normalize_or_zero();
            lights.push(LightSummary {
                name: name_of(e),
                kind: "directional",
                description: format!(
                    "E = {} W/m², travelling along ({:.3}, {:.3}, {:.3})",
                    fmt_v(l.irradiance),
                    d.x,
                    d.y,
                    d.z
                ),
            });
        }
        for (e, l) in world.query::<(Entity, &AmbientLight)>().iter() {
            lights.push(LightSummary {
                name: name_of(e),
                kind: "ambient",
                description: format!("La = {} W/(m²·sr)", fmt_v(l.radiance)),
            });
        }

        let materials = material_names
            .iter()
            .filter_map(|(n, h)| Some((n.clone(), *store.materials.get(*h)?)))
            .collect();

        let mut entities = Vec::new();
        let mut triangles = 0;
        let mut bounds = Aabb::EMPTY;
        let list = DrawList::of(world, store, GatherOptions::default());
        for item in &list.items {
            let Some(mesh) = item.mesh else {
                continue;
            };
            let (tris, verts, degenerate, mesh_error) = match store.meshes.get(mesh) {
                None => (0, 0, 0, Some("the mesh is not loaded".to_string())),
                Some(m) => {
                    let (degenerate, err) = match m.validate() {
                        Ok(r) => (r.degenerate_triangles, None),
                        Err(err) => (0, Some(err.to_string())),
                    };
                    (m.triangle_count(), m.positions.len(), degenerate, err)
                }
            };
            triangles += tris;
            if item.visible {
                bounds = bounds.union(item.bounds);
            }
            entities.push(EntitySummary {
                entity: item.entity,
                name: name_of(item.entity),
                shading: ShadingModel::seen(item.shading, item.material.lobe()),
                material: item
                    .material_handle
                    .and_then(|h| material_name.get(&h))
                    .map(|s| s.to_string()),
                triangles: tris,
                vertices: verts,
                degenerate_triangles: degenerate,
                world_bounds: item.bounds,
                visible: item.visible,
                mesh_error,
            });
        }
        entities.sort_by_key(|e| e.entity.id());
        let mut hair: Vec<HairSummary> = list
            .hair
            .iter()
            .map(|h| {
                let s = store.strands.get(h.hair.strands);
                HairSummary {
                    entity: h.entity,
                    name: name_of(h.entity),
                    strands: s.map_or(0, |s| s.strand_count()),
                    segments: s.map_or(0, |s| s.segment_count()),
                    missing: s.is_none(),
                }
            })
            .collect();
        hair.sort_by_key(|h| h.entity.id());
        lights.sort_by(|a, b| a.name.cmp(&b.name).then(a.kind.cmp(b.kind)));
        Self {
            cameras,
            lights,
            materials,
            entities,
            triangles,
            bounds,
            hair,
            animations: animation_lines(world),
            posed: posed_lines(world),
        }
    }
}

/// One line per clip of every animated model root: `index "name": duration, channels by
/// property and interpolation, the nodes they drive`.
fn animation_lines(world: &World) -> Vec<String> {
    use radiant_scene::animation::AnimationClips;
    let mut roots: Vec<(Entity, AnimationClips)> = world
        .query::<(Entity, &AnimationClips)>()
        .iter()
        .map(|(e, c)| (e, c.clone()))
        .collect();
    roots.sort_by_key(|(e, _)| e.id());
    let mut out = Vec::new();
    for (_, clips) in roots {
        for (i, clip) in clips.0.iter().enumerate() {
            let mut kinds: BTreeMap<(&str, &str), usize> = BTreeMap::new();
            for ch in &clip.channels {
                *kinds
                    .entry((ch.property.name(), ch.interpolation.name()))
                    .or_default() += 1;
            }
            let kinds: Vec<String> = kinds
                .iter()
                .map(|((p, i), n)| format!("{n} {p} {i}"))
                .collect();
            let mut nodes: Vec<u32> = clip.channels.iter().map(|c| c.node).collect();
            nodes.sort_unstable();
            nodes.dedup();
            let name = clip
                .name
                .as_deref()
                .map_or_else(String::new, |n| format!(" {n:?}"));
            out.push(format!(
                "{i}{name}: {:.3} s, {} channels ({}), nodes {}",
                clip.duration(),
                clip.channels.len(),
                kinds.join(", "),
                nodes
                    .iter()
                    .map(u32::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
    }
    out
}

/// One line per posed (skinned or morphed) entity: `name: skin of N joints, M morph targets
/// (weights …)`, in entity order.
fn posed_lines(world: &World) -> Vec<String> {
    use radiant_scene::animation::MorphWeights;
    use radiant_scene::pose::PosedMesh;
    let mut rows: Vec<(Entity, String)> = world
        .query::<(Entity, &PosedMesh, Option<&radiant_scene::Parent>)>()
        .iter()
        .map(|(e, p, parent)| {
            let node = parent.map_or(e, |p| p.0);
            let name = world
                .get::<&Name>(node)
                .map_or_else(|_| format!("entity {}", e.id()), |n| n.0.clone());
            let mut what = Vec::new();
            if let Some(s) = &p.skin {
                what.push(format!("skin of {} joints", s.joints.len()));
            }
            if let Some(m) = &p.morph {
                let weights = world
                    .get::<&MorphWeights>(m.weights)
                    .map(|w| w.0.clone())
                    .unwrap_or_default();
                what.push(format!(
                    "{} morph targets (weights {weights:?})",
                    m.targets.len()
                ));
            }
            (
                e,
                format!(
                    "{name}: {}, {} vertices",
                    what.join(", "),
                    p.rest.positions.len()
                ),
            )
        })
        .collect();
    rows.sort_by_key(|(e, _)| e.id());
    rows.into_iter().map(|(_, s)| s).collect()
}
