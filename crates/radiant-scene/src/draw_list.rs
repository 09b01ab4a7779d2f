//! The frame's one walk of the world: [`DrawList`], what every pass of a frame draws.
//!
//! Each pass used to walk the world itself, filter the visible entities, resolve their
//! [`Shading`] and look up their material and mesh: the raster extract, the raster hair, the
//! tracer's cache and its hair, the radiosity bake, the facade's covered region and its
//! compositing decision, and `radiant inspect`'s summary. Now one walk makes a [`DrawList`]
//! and they all read it, so a per-entity feature (a posed mesh, say) lands here once.
//!
//! The list is plain data, remade every frame. It keeps one thing between frames: each
//! mesh's bounding box, by generation, so that the world bounds of every item cost no pass
//! over its vertices while the mesh is unchanged. The passes' own caches (the tracer's
//! instances and hierarchies, the raster's GPU buffers, the radiosity solution) compare what
//! they read from the list with what they read last time, as they compared the world before.

use std::collections::HashMap;

use glam::Vec3;
use hecs::{Entity, World};

use crate::asset::{Handle, RenderAssets};
use crate::hair::Hair;
use crate::light::{LightSet, collect_lights};
use crate::material::{Lobe, Material};
use crate::mesh::{Aabb, Mesh};
use crate::pose::{PoseInputs, PosedMesh};
use crate::shading::{RadiosityMesh, Shading};
use crate::tags::{NotShadowCaster, NotShadowReceiver, Visible};
use crate::transform::GlobalTransform;

/// Marks an entity to be traced as an exact sphere of this radius around its local origin,
/// instead of its mesh. The raster passes still draw the mesh; the tracers, and therefore the
/// analytic reference images, see the true sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalyticSphere {
    /// Radius in the entity's local space (its transform may scale it).
    pub radius: f32,
}

/// What a frame forces on every entity: the CLI's `--shading`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GatherOptions {
    /// Every entity is shaded at this frequency instead of its own (see [`Shading::resolve`]).
    pub force: Option<Shading>,
    /// Every material is evaluated with this lobe instead of its own.
    pub force_lobe: Option<Lobe>,
}

/// One entity with a mesh or an [`AnalyticSphere`], as the frame sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drawn {
    /// The entity.
    pub entity: Entity,
    /// Its shading in this frame: its own, or the forced one, with radiosity kept to diffuse
    /// materials ([`Shading::resolve`]). What it is drawn with may differ; see
    /// [`shown`](Self::shown).
    pub shading: Shading,
    /// Its material's handle, if it names one.
    pub material_handle: Option<Handle<Material>>,
    /// Its material (the store's, or [`Material::default`] where it names none or the store
    /// lacks it), with the frame's lobe applied.
    pub material: Material,
    /// Its own mesh, if it has one (an entity may have only an [`AnalyticSphere`]).
    pub mesh: Option<Handle<Mesh>>,
    /// Its baked radiosity mesh ([`RadiosityMesh`]), where the store holds it.
    pub baked: Option<Handle<Mesh>>,
    /// The radius of its [`AnalyticSphere`], if it is traced as one.
    pub sphere: Option<f32>,
    /// Where it is (the origin if it has no [`GlobalTransform`]).
    pub transform: GlobalTransform,
    /// It casts shadows (no [`NotShadowCaster`]).
    pub casts: bool,
    /// Shadows fall on it (no [`NotShadowReceiver`]).
    pub receives: bool,
    /// It is shown ([`Visible`] absent or true). Hidden entities are in the list too, so that
    /// the passes can count what they skip.
    pub visible: bool,
    /// Its world bounds: the sphere's if it has one, else its own mesh's (a posed mesh's: the
    /// [`PoseBounds`](crate::pose::PoseBounds) of its pose); empty if the mesh is not in the
    /// store (or has no finite position).
    pub bounds: Aabb,
    /// Where it is posed (a [`PosedMesh`] with its [`PoseInputs`]): its index in
    /// [`DrawList::poses`].
    pub pose: Option<u32>,
}

/// A posed entity's pose as the frame sees it: what a pass that poses on the GPU needs (the
/// rest mesh, its influences and morph targets, the palette and weights), where the store's
/// posed mesh is what a CPU pass reads.
#[derive(Clone, Debug, PartialEq)]
pub struct DrawnPose {
    /// The posed entity's [`PosedMesh`].
    pub mesh: PosedMesh,
    /// Its palette and weights this frame.
    pub inputs: PoseInputs,
}

/// What an entity is drawn with by a pass that shows baked radiosity: the frequency and the
/// mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shown {
    /// The frequency it is drawn at.
    pub shading: Shading,
    /// The mesh drawn.
    pub mesh: Handle<Mesh>,
    /// It asked for radiosity, which is not baked yet: it is drawn Gouraud instead.
    pub unbaked: bool,
}

impl Drawn {
    /// What the raster passes and the Whitted tracer draw for a mesh entity: an entity shaded
    /// [`Shading::Radiosity`] shows its baked mesh, and is drawn [`Shading::Gouraud`] until
    /// there is one; every other entity shows its own mesh at its own shading. `None` for an
    /// entity without a mesh.
    pub fn shown(&self) -> Option<Shown> {
        let mesh = self.mesh?;
        Some(match (self.shading, self.baked) {
            (Shading::Radiosity, Some(baked)) => Shown {
                shading: Shading::Radiosity,
                mesh: baked,
                unbaked: false,
            },
            (Shading::Radiosity, None) => Shown {
                shading: Shading::Gouraud,
                mesh,
                unbaked: true,
            },
            (shading, _) => Shown {
                shading,
                mesh,
                unbaked: false,
            },
        })
    }
}

/// One entity's [`Hair`], as the frame sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrawnHair {
    /// The entity.
    pub entity: Entity,
    /// Its strands and fibre.
    pub hair: Hair,
    /// Where it is.
    pub transform: GlobalTransform,
    /// It casts shadows.
    pub casts: bool,
    /// Shadows fall on it.
    pub receives: bool,
    /// It is shown.
    pub visible: bool,
}

/// What a frame draws, made by one walk of the world: every entity with a mesh or an
/// [`AnalyticSphere`] (hidden ones included, flagged), every entity's hair, and the lights.
/// Items are in the world's iteration order; a pass that needs another order sorts. Its tests
/// (`radiant-assets/tests/draw_list.rs`) read it over an `AssetStore`.
#[derive(Clone, Debug, Default)]
pub struct DrawList {
    /// What the list was gathered under.
    pub options: GatherOptions,
    /// The entities with a mesh or an analytic sphere.
    pub items: Vec<Drawn>,
    /// The entities with hair.
    pub hair: Vec<DrawnHair>,
    /// The lights, in world space.
    pub lights: LightSet,
    /// The poses of the posed items ([`Drawn::pose`]).
    pub poses: Vec<DrawnPose>,
    /// Each mesh's local bounds, by handle, with the generation they were taken at.
    mesh_bounds: HashMap<Handle<Mesh>, (u64, Aabb)>,
}

impl DrawList {
    /// A list of `world` under `options`: one walk.
    pub fn of(world: &World, assets: &impl RenderAssets, options: GatherOptions) -> Self {
        let mut list = Self::default();
        list.gather(world, assets, options);
        list
    }

    /// Walks `world` once and replaces the list with what it holds now, under `options`.
    pub fn gather(&mut self, world: &World, assets: &impl RenderAssets, options: GatherOptions) {
        self.options = options;
        self.items.clear();
        self.hair.clear();
        self.poses.clear();
        self.mesh_bounds.retain(|h, _| assets.meshes().contains(*h));
        for (entity, (mesh, sphere, hair), material_h, shading, global, visible, flags) in world
            .query::<(
                Entity,
                (
                    Option<&Handle<Mesh>>,
                    Option<&AnalyticSphere>,
                    Option<&Hair>,
                ),
                Option<&Handle<Material>>,
                Option<&Shading>,
                Option<&GlobalTransform>,
                Option<&Visible>,
                (
                    Option<&NotShadowCaster>,
                    Option<&NotShadowReceiver>,
                    Option<&RadiosityMesh>,
                    Option<(&PosedMesh, &PoseInputs)>,
                ),
            )>()
            .iter()
        {
            let (no_cast, no_receive, baked, posed) = flags;
            let transform = global.copied().unwrap_or_default();
            let visible = visible.is_none_or(|v| v.0);
            if let Some(hair) = hair {
                self.hair.push(DrawnHair {
                    entity,
                    hair: *hair,
                    transform,
                    casts: no_cast.is_none(),
                    receives: no_receive.is_none(),
                    visible,
                });
            }
            if mesh.is_none() && sphere.is_none() {
                continue;
            }
            let material = material_h
                .and_then(|h| assets.materials().get(*h))
                .copied()
                .unwrap_or_default();
            let shading = Shading::resolve(shading, options.force, &material);
            let sphere = sphere.map(|s| s.radius.abs());
            // A posed entity shows its posed mesh, the handle it holds.
            let posed = posed.filter(|(p, _)| mesh == Some(&p.posed));
            let bounds = match (sphere, mesh, posed) {
                (Some(r), _, _) => Aabb {
                    min: Vec3::splat(-r),
                    max: Vec3::splat(r),
                },
                (None, Some(_), Some((p, inputs))) => p.bounds.posed(inputs),
                (None, Some(h), None) => self.local_bounds(*h, assets),
                (None, None, _) => Aabb::EMPTY,
            }
            .transformed(&transform.0);
            let pose = posed.map(|(p, inputs)| {
                self.poses.push(DrawnPose {
                    mesh: p.clone(),
                    inputs: inputs.clone(),
                });
                self.poses.len() as u32 - 1
            });
            self.items.push(Drawn {
                entity,
                shading,
                material_handle: material_h.copied(),
                material: options
                    .force_lobe
                    .map_or(material, |lobe| material.with_lobe(lobe)),
                mesh: mesh.copied(),
                baked: baked.map(|b| b.0).filter(|h| assets.meshes().contains(*h)),
                sphere,
                transform,
                casts: no_cast.is_none(),
                receives: no_receive.is_none(),
                visible,
                bounds,
                pose,
            });
        }
        self.lights = collect_lights(world);
    }

    /// The items shown ([`Drawn::visible`]).
    pub fn visible(&self) -> impl Iterator<Item = &Drawn> {
        self.items.iter().filter(|d| d.visible)
    }

    /// Whether a visible entity is ray-traced: whether a frame has a ray-traced part.
    pub fn has_ray_traced(&self) -> bool {
        self.visible().any(|d| d.shading == Shading::RayTraced)
    }

    /// Mesh `h`'s bounds in its own space, from the last frame's while its generation is the
    /// same; empty if the store lacks it.
    fn local_bounds(&mut self, h: Handle<Mesh>, assets: &impl RenderAssets) -> Aabb {
        let Some(generation) = assets.meshes().generation(h) else {
            return Aabb::EMPTY;
        };
        match self.mesh_bounds.get(&h) {
            Some((g, b)) if *g == generation => *b,
            _ => {
                let b = assets.meshes().get(h).map_or(Aabb::EMPTY, Mesh::aabb);
                self.mesh_bounds.insert(h, (generation, b));
                b
            }
        }
    }
}
