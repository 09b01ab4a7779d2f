//! Keeping a world's scene and model instances in step with their assets: spawning a model's
//! parts under its root (and respawning them when it reloads), applying a changed scene file
//! in place, and despawning what left.

use std::sync::Arc;

use hecs::{Entity, World};
use radiant_scene::animation::{AnimationClips, AnimationTargets, MorphWeights};
use radiant_scene::pose::{Morph, PosedMesh, Skin};
use radiant_scene::{
    Assets, GltfNode, Handle, Material, Mesh, ModelSource, Name, Parent, Shading, Transform,
};

use super::{
    AssetServer, InstancePart, Key, ModelInstance, ModelParts, SceneAsset, SceneInstance,
    resolve_model,
};
use crate::error::AssetError;
use crate::model::Model;

impl AssetServer {
    /// Spawns or updates every scene and model instance whose asset changed.
    pub(super) fn sync_instances(&mut self, world: &mut World) {
        // Scenes first, so that the entities they place models with exist below. Within one
        // `update` a scene's model may load before the scene is applied; if the model's
        // instance were made only at the next update, an idle server would still lack it.
        let scene_roots: Vec<(Entity, Handle<SceneAsset>)> = world
            .query::<(Entity, &SceneInstance)>()
            .iter()
            .map(|(e, s)| (e, s.scene))
            .collect();
        for (root, h) in scene_roots {
            let generation = self.store.scenes.generation(h).unwrap_or(0);
            let Some(asset) = self.store.scenes.get(h) else {
                continue;
            };
            let state = self.scenes.entry(root).or_default();
            if state.generation == generation {
                continue;
            }
            state.generation = generation;
            let scene = asset.scene.clone();
            // The scene's environment lights the world from its root.
            match (&scene.environment, asset.environment) {
                (Some(e), Some(map)) => {
                    let _ = world.insert_one(
                        root,
                        radiant_scene::Environment {
                            map,
                            intensity: e.intensity,
                            rotation: e.rotation,
                        },
                    );
                }
                _ => {
                    let _ = world.remove_one::<radiant_scene::Environment>(root);
                }
            }
            let applied = state.mapping.apply(
                &scene,
                world,
                &mut self.store.meshes,
                &mut self.store.materials,
                Some(root),
            );
            state
                .mapping
                .apply_hair(&scene, world, &mut self.store.strands);
            for e in applied.spawned {
                let _ = world.insert_one(e, InstancePart { root });
            }
            // A model placed by an entity that changed or left is despawned with its parts;
            // the entity's new source, if any, is loaded below.
            for e in applied.models_changed {
                let _ = world.remove_one::<ModelInstance>(e);
                despawn_parts(world, &mut self.store.meshes, e);
            }
            for e in applied.removed {
                despawn_parts(world, &mut self.store.meshes, e);
            }
        }

        // Entities from scene files that reference a model become model instances.
        let sources: Vec<(Entity, ModelSource)> = world
            .query::<(Entity, &ModelSource)>()
            .without::<&ModelInstance>()
            .iter()
            .map(|(e, s)| (e, s.clone()))
            .collect();
        let roots = self.shared_roots();
        for (e, src) in sources {
            let base = src.base.clone().unwrap_or_else(|| self.root.clone());
            let model = match resolve_model(&roots, &base, &self.root, &src.path) {
                Ok(path) => self.load_model(path),
                Err(error) => {
                    let file = base.join(&src.path);
                    self.refuse_model(file.clone(), AssetError::Refused { file, error })
                }
            };
            let _ = world.insert_one(e, ModelInstance { model });
        }

        let model_roots: Vec<(Entity, Handle<Model>)> = world
            .query::<(Entity, &ModelInstance)>()
            .iter()
            .map(|(e, m)| (e, m.model))
            .collect();
        for (root, h) in model_roots {
            let Some(parts) = self.models.get(&h) else {
                continue;
            };
            let key = Key::Model(h);
            if self.instances.get(&root) == Some(&(parts.generation, key)) {
                continue;
            }
            let Some(model) = self.store.models.get(h) else {
                continue;
            };
            let overrides = world
                .get::<&ModelSource>(root)
                .ok()
                .map(|s| (s.shading, s.material));
            spawn_model_parts(
                world,
                &mut self.store.meshes,
                root,
                model,
                parts,
                overrides.unwrap_or((None, None)),
            );
            self.instances.insert(root, (parts.generation, key));
        }
        // Forget instances whose root is gone.
        self.instances.retain(|e, _| world.contains(*e));
        self.scenes.retain(|e, _| world.contains(*e));
    }
}

/// Spawns (or respawns) the entities of a model under `root`.
fn spawn_model_parts(
    world: &mut World,
    meshes: &mut Assets<Mesh>,
    root: Entity,
    model: &Model,
    parts: &ModelParts,
    overrides: (Option<Shading>, Option<Handle<Material>>),
) {
    despawn_parts(world, meshes, root);
    // Skinned parts, bound to their joints once every node has its entity.
    type Pending<'m> = (
        Entity,
        Option<usize>,
        &'m crate::model::ModelPrimitive,
        Handle<Mesh>,
    );
    let mut skinned: Vec<Pending<'_>> = Vec::new();
    let mut node_entities: Vec<Entity> = Vec::with_capacity(model.nodes.len());
    for node in &model.nodes {
        let parent = node
            .parent
            .and_then(|p| node_entities.get(p).copied())
            .unwrap_or(root);
        let e = world.spawn((
            node.transform,
            Parent(parent),
            InstancePart { root },
            GltfNode(node.index as u32),
        ));
        if let Some(n) = &node.name {
            let _ = world.insert_one(e, Name(n.clone()));
        }
        if let Some(c) = node.camera {
            let _ = world.insert_one(e, c);
        }
        if let Some(light) = node.light {
            light.insert(world, e);
        }
        if let Some(mesh) = node.mesh {
            for (j, prim) in model.meshes.get(mesh).into_iter().flatten().enumerate() {
                let Some(&mesh_h) = parts.meshes.get(mesh).and_then(|v| v.get(j)) else {
                    continue;
                };
                let (material, shading) = match prim
                    .material
                    .and_then(|m| model.materials.get(m).map(|mm| (m, mm)))
                {
                    Some((m, mm)) => (parts.materials[m], mm.shading),
                    None => (parts.default_material, Shading::Phong),
                };
                let material = overrides.1.unwrap_or(material);
                let shading = Shading::in_frame(Some(&shading), overrides.0);
                // A skinned or morphed part shows a posed copy of its mesh, its own to
                // rewrite.
                let skin = node.skin.filter(|_| prim.influences.is_some());
                let posed = skin.is_some() || prim.targets.is_some();
                let shown = if posed {
                    meshes.insert(prim.mesh.clone())
                } else {
                    mesh_h
                };
                let part = world.spawn((
                    Transform::IDENTITY,
                    Parent(e),
                    InstancePart { root },
                    shown,
                    material,
                    shading,
                ));
                if posed {
                    skinned.push((part, skin, prim, shown));
                }
            }
            let targets = model
                .meshes
                .get(mesh)
                .into_iter()
                .flatten()
                .filter_map(|p| p.targets.as_ref().map(|t| t.len()))
                .max();
            if let Some(n) = targets {
                let mut w = node.weights.clone().unwrap_or_default();
                w.resize(n, 0.0);
                let _ = world.insert_one(e, MorphWeights(w));
            }
        }
        node_entities.push(e);
    }
    let entity_of = |index: usize| {
        model
            .nodes
            .iter()
            .position(|n| n.index == index)
            .map(|i| node_entities[i])
    };
    for (part, skin, prim, posed) in skinned {
        let skin = skin
            .and_then(|s| model.skins.get(s))
            .zip(prim.influences.as_ref())
            .map(|(skin, influences)| Skin {
                influences: influences.clone(),
                joints: skin
                    .joints
                    .iter()
                    // A joint outside the scene (invalid glTF) poses as the identity.
                    .map(|&j| entity_of(j).unwrap_or(Entity::DANGLING))
                    .collect(),
                inverse_bind: Arc::from(skin.inverse_bind.clone()),
            });
        // The part's parent is its node, whose weights drive the targets.
        let node = world.get::<&Parent>(part).map(|p| p.0).ok();
        let morph = prim
            .targets
            .clone()
            .zip(node)
            .map(|(targets, weights)| Morph { targets, weights });
        let _ = world.insert_one(
            part,
            PosedMesh::new(Arc::new(prim.mesh.clone()), morph, skin, posed),
        );
    }
    animation_targets(world, root, model, parts, &node_entities);
}

/// On a model's root: its clips and the entity of each glTF node they drive, with the node's
/// transform in the file; nothing for a model without animations (a reload that removed them
/// removes them). An [`AnimationPlayer`](radiant_scene::AnimationPlayer) the application put
/// there stays, with its clip time.
fn animation_targets(
    world: &mut World,
    root: Entity,
    model: &Model,
    parts: &ModelParts,
    node_entities: &[Entity],
) {
    let Some(clips) = &parts.clips else {
        let _ = world.remove::<(AnimationClips, AnimationTargets)>(root);
        return;
    };
    let slots = model.nodes.iter().map(|n| n.index + 1).max().unwrap_or(0);
    let mut targets = vec![None; slots];
    for (node, &e) in model.nodes.iter().zip(node_entities) {
        targets[node.index] = Some((e, node.transform));
    }
    let _ = world.insert(root, (clips.clone(), AnimationTargets(targets)));
}

/// Despawns the entities spawned for the instance rooted at `root`, and their posed meshes.
fn despawn_parts(world: &mut World, meshes: &mut Assets<Mesh>, root: Entity) {
    let parts: Vec<(Entity, Option<Handle<Mesh>>)> = world
        .query::<(Entity, &InstancePart, Option<&PosedMesh>)>()
        .iter()
        .filter(|(_, p, _)| p.root == root)
        .map(|(e, _, s)| (e, s.map(|s| s.posed)))
        .collect();
    for (e, posed) in parts {
        if let Some(h) = posed {
            meshes.remove(h);
        }
        let _ = world.despawn(e);
    }
}
