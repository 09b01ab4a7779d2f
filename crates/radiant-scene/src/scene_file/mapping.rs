//! The one mapping from a [`Scene`] to entities: what [`Scene::spawn`] does once, and what an
//! asset server does again each time the file changes.
//!
//! A [`SceneMapping`] remembers which entity each member of the scene became (the camera,
//! each light and each entity, by name, or by position when unnamed), which mesh each shape
//! became and which material each name became. Applying a scene again updates those entities
//! and stores in place: a component is written only when its value changed, a material only
//! when it differs, and a member that left the file is despawned. The entities an application
//! spawned itself are never touched.

use std::collections::{BTreeMap, HashMap, HashSet};

use hecs::{Entity, World};

use super::{LightKind, ModelSource, Scene, SceneGeometry, SpawnedScene};
use crate::asset::{Assets, Handle};
use crate::camera::Camera;
use crate::hair::{FurSettings, Hair, Strands, grow_fur};
use crate::material::{Lobe, Material};
use crate::mesh::{Mesh, Shape};
use crate::tags::{Name, NoShadows, NotShadowCaster, NotShadowReceiver, Visible};
use crate::transform::{Parent, Transform};

/// What a scene became in a world, so that applying it again updates it in place: the one
/// mapping from a [`Scene`] to entities, which [`Scene::spawn`] applies once and an asset
/// server again each time the file changes.
///
/// It remembers which entity each member of the scene became (the camera, each light and each
/// entity, by name, or by position when unnamed), which mesh each shape became and which
/// material each name became. Applying a scene again updates those entities and stores in
/// place: a component is written only when its value changed, a material only when it differs,
/// and a member that left the file is despawned. Entities the application spawned itself are
/// never touched. An entity whose shading model names a lobe (`blinn-phong`) gets a variant of
/// its material with that lobe, kept equal to it in everything else.
///
/// ```
/// use radiant_scene::{Assets, Scene, SceneMapping};
///
/// let (mut meshes, mut materials) = (Assets::new(), Assets::new());
/// let mut world = hecs::World::new();
/// let mut mapping = SceneMapping::default();
/// let v1 = Scene::parse("[[entities]]\nname = \"box\"\nmesh = { shape = \"cube\" }\n", "a.toml").unwrap();
/// mapping.apply(&v1, &mut world, &mut meshes, &mut materials, None);
/// let boxed = mapping.spawned().entities[0];
/// let v2 = Scene::parse("[[entities]]\nname = \"box\"\nmesh = { shape = \"cube\" }\ntranslation = [1, 0, 0]\n", "a.toml").unwrap();
/// let applied = mapping.apply(&v2, &mut world, &mut meshes, &mut materials, None);
/// assert!(applied.spawned.is_empty());
/// assert_eq!(mapping.spawned().entities[0], boxed, "moved in place");
/// ```
#[derive(Debug, Default)]
pub struct SceneMapping {
    materials: BTreeMap<String, Handle<Material>>,
    /// [`Material::default`], for entities that name none.
    default_material: Option<Handle<Material>>,
    shapes: Vec<(Shape, Handle<Mesh>)>,
    /// A material with another lobe, for entities whose shading model names one
    /// (`blinn-phong`), by the material it varies and the lobe.
    variants: HashMap<(Handle<Material>, Lobe), Handle<Material>>,
    /// Each member's entity, by key (`camera`, `light:NAME`, `entity:#3`).
    members: HashMap<String, Entity>,
    /// One strand asset per distinct shape and fur.
    furs: Vec<((Shape, FurSettings), Handle<Strands>)>,
    camera: Option<Entity>,
    lights: Vec<Entity>,
    entities: Vec<Entity>,
}

/// What one [`SceneMapping::apply`] changed, for a caller that keeps more than the mapping
/// does (an asset server tags what it spawned, and owns the models placed by `model = …`).
#[derive(Debug, Default, PartialEq)]
pub struct Applied {
    /// Entities spawned by this call.
    pub spawned: Vec<Entity>,
    /// Members no longer in the scene, despawned by this call.
    pub removed: Vec<Entity>,
    /// Entities whose [`ModelSource`] changed or went away: whatever was spawned for their
    /// old model is stale.
    pub models_changed: Vec<Entity>,
}

impl SceneMapping {
    /// Brings the world in line with `scene`, spawning members the first time and updating
    /// them in place after that. Top-level members get `Parent(root)` when `root` is given.
    pub fn apply(
        &mut self,
        scene: &Scene,
        world: &mut World,
        meshes: &mut Assets<Mesh>,
        materials: &mut Assets<Material>,
        root: Option<Entity>,
    ) -> Applied {
        let mut applied = Applied::default();
        self.sync_materials(scene, materials);
        let mut seen: HashSet<String> = HashSet::new();
        let mut variants_used: HashSet<(Handle<Material>, Lobe)> = HashSet::new();

        self.camera = scene.camera.as_ref().map(|c| {
            let e = self.upsert(
                world,
                &mut applied,
                &mut seen,
                root,
                "camera".into(),
                c.transform,
            );
            set::<Camera>(world, e, c.camera);
            set(world, e, Name("camera".into()));
            e
        });

        self.lights.clear();
        for (i, l) in scene.lights.iter().enumerate() {
            let key = format!("light:{}", member_name(&l.name, i));
            let e = self.upsert(world, &mut applied, &mut seen, root, key, l.transform);
            if LightKind::of(world, e) != Some(l.light) {
                l.light.insert(world, e);
            }
            if let Some(n) = &l.name {
                set(world, e, Name(n.clone()));
            }
            tag(world, e, NoShadows, !l.shadows);
            self.lights.push(e);
        }

        self.entities.clear();
        for (i, ent) in scene.entities.iter().enumerate() {
            let key = format!("entity:{}", member_name(&ent.name, i));
            let e = self.upsert(world, &mut applied, &mut seen, root, key, ent.transform);
            set(world, e, Visible(ent.visible));
            tag(world, e, NotShadowCaster, !ent.cast_shadows);
            tag(world, e, NotShadowReceiver, !ent.receive_shadows);
            if let Some(n) = &ent.name {
                set(world, e, Name(n.clone()));
            }
            let lobe = ent.shading.and_then(|m| m.lobe);
            let named = ent
                .material
                .as_ref()
                .and_then(|n| self.materials.get(n))
                .copied();
            let material = named.map(|h| self.with_lobe(h, lobe, materials, &mut variants_used));
            match &ent.geometry {
                SceneGeometry::Shape(shape) => {
                    if world.remove_one::<ModelSource>(e).is_ok() {
                        applied.models_changed.push(e);
                    }
                    let mesh = self.mesh_of(*shape, meshes);
                    let material = match material {
                        Some(m) => m,
                        None => {
                            let default = self.default_material(materials);
                            self.with_lobe(default, lobe, materials, &mut variants_used)
                        }
                    };
                    set(world, e, mesh);
                    set(world, e, material);
                    set(world, e, ent.shading.map(|m| m.shading).unwrap_or_default());
                }
                SceneGeometry::Model(path) => {
                    let _ = world.remove_one::<Handle<Mesh>>(e);
                    let source = ModelSource {
                        path: path.clone(),
                        base: scene.base.clone(),
                        shading: ent.shading.map(|m| m.shading),
                        material,
                    };
                    let changed = world
                        .get::<&ModelSource>(e)
                        .map(|s| *s != source)
                        .unwrap_or(true);
                    if changed {
                        let _ = world.insert_one(e, source);
                        applied.models_changed.push(e);
                    }
                }
            }
            self.entities.push(e);
        }
        // Variants no entity asks for any more (it changed its shading model, or its material
        // now has that lobe itself) leave the store.
        self.variants.retain(|key, &mut v| {
            let keep = variants_used.contains(key);
            if !keep {
                materials.remove(v);
            }
            keep
        });

        // Parents within the scene, or the root.
        for (i, ent) in scene.entities.iter().enumerate() {
            let parent = ent.parent.and_then(|p| self.entities.get(p).copied());
            if let Some(parent) = parent.or(root) {
                set(world, self.entities[i], Parent(parent));
            } else {
                let _ = world.remove_one::<Parent>(self.entities[i]);
            }
        }

        // Members no longer in the file.
        let gone: Vec<String> = self
            .members
            .keys()
            .filter(|k| !seen.contains(*k))
            .cloned()
            .collect();
        for k in gone {
            if let Some(e) = self.members.remove(&k) {
                let _ = world.despawn(e);
                applied.removed.push(e);
            }
        }
        applied
    }

    /// Gives the scene's entities their [`Hair`] after [`apply`](Self::apply) has placed them:
    /// each `hair = { … }` grown on its shape (once per distinct shape and fur; a strand asset
    /// no entity uses any more leaves the store), and the component removed from entities
    /// that no longer ask for it. Returns how many strand assets were grown.
    pub fn apply_hair(
        &mut self,
        scene: &Scene,
        world: &mut World,
        strands: &mut Assets<Strands>,
    ) -> usize {
        let mut grown = 0;
        let mut used = HashSet::new();
        for (ent, &e) in scene.entities.iter().zip(&self.entities) {
            let (Some(hair), SceneGeometry::Shape(shape)) = (&ent.hair, &ent.geometry) else {
                let _ = world.remove_one::<Hair>(e);
                continue;
            };
            let key = (*shape, hair.fur);
            let handle = match self.furs.iter().find(|(k, _)| *k == key) {
                Some((_, h)) => *h,
                None => match grow_fur(&shape.build(), &hair.fur) {
                    Ok(s) => {
                        grown += 1;
                        let h = strands.insert(s);
                        self.furs.push((key, h));
                        h
                    }
                    // The file's checks bound the settings and the count, so this is not
                    // reached; an entity whose fur cannot grow is left bald.
                    Err(_) => {
                        let _ = world.remove_one::<Hair>(e);
                        continue;
                    }
                },
            };
            used.insert(handle);
            set(
                world,
                e,
                Hair {
                    strands: handle,
                    fibre: hair.fibre,
                },
            );
        }
        self.furs.retain(|(_, h)| {
            let keep = used.contains(h);
            if !keep {
                strands.remove(*h);
            }
            keep
        });
        grown
    }

    /// The entities and handles the scene became, as [`Scene::spawn`] returns them.
    pub fn spawned(&self) -> SpawnedScene {
        SpawnedScene {
            camera: self.camera,
            lights: self.lights.clone(),
            entities: self.entities.clone(),
            materials: self.materials(),
            meshes: self.shapes.clone(),
        }
    }

    /// The handle of each named material, of `default` if an entity needed it, and of each
    /// variant with another lobe, named after its material (`red (blinn-phong)`).
    pub fn materials(&self) -> BTreeMap<String, Handle<Material>> {
        let mut out = self.materials.clone();
        if let Some(h) = self.default_material {
            out.entry("default".into()).or_insert(h);
        }
        for (&(base, lobe), &v) in &self.variants {
            if let Some(name) = out
                .iter()
                .find(|(_, h)| **h == base)
                .map(|(n, _)| n.clone())
            {
                let lobe = match lobe {
                    Lobe::Phong => "phong",
                    Lobe::BlinnPhong => "blinn-phong",
                };
                out.insert(format!("{name} ({lobe})"), v);
            }
        }
        out
    }

    /// One handle per name; a changed material replaces its value under the same handle.
    fn sync_materials(&mut self, scene: &Scene, materials: &mut Assets<Material>) {
        for (name, m) in &scene.materials {
            match self.materials.get(name) {
                Some(&h) => {
                    if materials.get(h) != Some(m) {
                        materials.replace(h, *m);
                    }
                }
                None => {
                    self.materials.insert(name.clone(), materials.insert(*m));
                }
            }
        }
    }

    fn default_material(&mut self, materials: &mut Assets<Material>) -> Handle<Material> {
        *self
            .default_material
            .get_or_insert_with(|| materials.insert(Material::default()))
    }

    /// `base`, or the variant of it with `lobe` (kept equal to `base` in everything else),
    /// noted in `used`. Only an empirical material has a lobe to vary; the other families
    /// keep `base`.
    fn with_lobe(
        &mut self,
        base: Handle<Material>,
        lobe: Option<Lobe>,
        materials: &mut Assets<Material>,
        used: &mut HashSet<(Handle<Material>, Lobe)>,
    ) -> Handle<Material> {
        let (Some(lobe), Some(m)) = (lobe, materials.get(base).copied()) else {
            return base;
        };
        if m.lobe().is_none_or(|own| own == lobe) {
            return base;
        }
        used.insert((base, lobe));
        let want = m.with_lobe(lobe);
        match self.variants.get(&(base, lobe)) {
            Some(&v) => {
                if materials.get(v) != Some(&want) {
                    materials.replace(v, want);
                }
                v
            }
            None => {
                let v = materials.insert(want);
                self.variants.insert((base, lobe), v);
                v
            }
        }
    }

    /// One mesh per distinct shape.
    fn mesh_of(&mut self, shape: Shape, meshes: &mut Assets<Mesh>) -> Handle<Mesh> {
        match self.shapes.iter().find(|(s, _)| *s == shape) {
            Some((_, h)) => *h,
            None => {
                let h = meshes.insert(shape.build());
                self.shapes.push((shape, h));
                h
            }
        }
    }

    /// The member's entity with its transform set, spawned (under `root`, if given) if it is
    /// new or was despawned.
    fn upsert(
        &mut self,
        world: &mut World,
        applied: &mut Applied,
        seen: &mut HashSet<String>,
        root: Option<Entity>,
        key: String,
        transform: Transform,
    ) -> Entity {
        seen.insert(key.clone());
        match self
            .members
            .get(&key)
            .copied()
            .filter(|e| world.contains(*e))
        {
            Some(e) => {
                set(world, e, transform);
                e
            }
            None => {
                let e = world.spawn((transform,));
                if let Some(root) = root {
                    let _ = world.insert_one(e, Parent(root));
                }
                applied.spawned.push(e);
                self.members.insert(key, e);
                e
            }
        }
    }
}

/// A member's name for its key: its own, or `#index` when unnamed.
fn member_name(name: &Option<String>, index: usize) -> String {
    name.clone().unwrap_or_else(|| format!("#{index}"))
}

/// Sets `v` on `e` unless it already holds an equal value (so change detection sees only real
/// changes).
/// Gives `e` the marker `tag` if `on`, and takes it away otherwise.
fn tag<T: hecs::Component>(world: &mut World, e: Entity, tag: T, on: bool) {
    let has = world.get::<&T>(e).is_ok();
    if on && !has {
        let _ = world.insert_one(e, tag);
    } else if !on && has {
        let _ = world.remove_one::<T>(e);
    }
}

fn set<T: hecs::Component + PartialEq>(world: &mut World, e: Entity, v: T) {
    let same = world.get::<&T>(e).map(|c| *c == v).unwrap_or(false);
    if !same {
        let _ = world.insert_one(e, v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::PointLight;

    fn scene(text: &str) -> Scene {
        Scene::parse(text, "test.toml").unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn applying_a_changed_scene_updates_members_in_place() {
        let first = scene(
            "[[lights]]\nname = \"bulb\"\ntype = \"point\"\nintensity = 5\n\n\
             [[lights]]\nname = \"fill\"\ntype = \"ambient\"\nradiance = 0.1\n\n\
             [materials.paint]\nkd = 0.5\n\n\
             [[entities]]\nname = \"box\"\nmesh = { shape = \"cube\" }\nmaterial = \"paint\"\n\n\
             [[entities]]\nmesh = { shape = \"cube\" }\n",
        );
        let (mut world, mut meshes, mut materials) =
            (World::new(), Assets::default(), Assets::default());
        let mine = world.spawn((PointLight::new(1.0),));
        let mut mapping = SceneMapping::default();
        let applied = mapping.apply(&first, &mut world, &mut meshes, &mut materials, None);
        assert_eq!(applied.spawned.len(), 4);
        let spawned = mapping.spawned();
        let (bulb, boxed) = (spawned.lights[0], spawned.entities[0]);
        assert_eq!(spawned.meshes.len(), 1, "two cubes share one mesh");
        let paint = spawned.materials["paint"];

        // The bulb brightens, the fill light and the unnamed cube go, the paint darkens.
        let second = scene(
            "[[lights]]\nname = \"bulb\"\ntype = \"point\"\nintensity = 9\n\n\
             [materials.paint]\nkd = 0.25\n\n\
             [[entities]]\nname = \"box\"\nmesh = { shape = \"cube\" }\nmaterial = \"paint\"\ntranslation = [1, 0, 0]\n",
        );
        let applied = mapping.apply(&second, &mut world, &mut meshes, &mut materials, None);
        assert!(applied.spawned.is_empty(), "{applied:?}");
        assert_eq!(applied.removed.len(), 2, "{applied:?}");
        assert!(applied.removed.iter().all(|e| !world.contains(*e)));
        let spawned = mapping.spawned();
        assert_eq!(
            (spawned.lights[0], spawned.entities[0]),
            (bulb, boxed),
            "same entities"
        );
        assert_eq!(
            LightKind::of(&world, bulb),
            Some(LightKind::Point(PointLight::new(9.0)))
        );
        assert_eq!(world.get::<&Transform>(boxed).unwrap().translation.x, 1.0);
        assert_eq!(spawned.materials["paint"], paint, "same handle");
        assert_eq!(materials.get(paint).unwrap().kd.x, 0.25);
        assert!(
            world.contains(mine),
            "the application's own light is untouched"
        );
        assert_eq!(world.get::<&PointLight>(mine).unwrap().intensity.x, 1.0);
    }

    #[test]
    fn a_root_parents_the_top_level_members() {
        let s = scene(
            "[camera]\nposition = [0, 0, 5]\n\n[[lights]]\ntype = \"ambient\"\nradiance = 1\n\n\
             [[entities]]\nname = \"a\"\nmesh = { shape = \"cube\" }\n\n\
             [[entities]]\nmesh = { shape = \"cube\" }\nparent = \"a\"\n",
        );
        let (mut world, mut meshes, mut materials) =
            (World::new(), Assets::default(), Assets::default());
        let root = world.spawn((Transform::IDENTITY,));
        let mut mapping = SceneMapping::default();
        mapping.apply(&s, &mut world, &mut meshes, &mut materials, Some(root));
        let spawned = mapping.spawned();
        let parent = |e: Entity| world.get::<&Parent>(e).ok().map(|p| p.0);
        assert_eq!(parent(spawned.camera.unwrap()), Some(root));
        assert_eq!(parent(spawned.lights[0]), Some(root));
        assert_eq!(parent(spawned.entities[0]), Some(root));
        assert_eq!(parent(spawned.entities[1]), Some(spawned.entities[0]));
        // Without a root, only the scene's own parenting.
        let mut fresh = World::new();
        let spawned = s.spawn(&mut fresh, &mut meshes, &mut materials);
        assert!(fresh.get::<&Parent>(spawned.entities[0]).is_err());
        assert!(fresh.get::<&Parent>(spawned.lights[0]).is_err());
    }

    /// A variant lives while an entity asks for it: switching the entity back, or giving the
    /// base material the lobe itself, takes the variant out of the store.
    #[test]
    fn lobe_variants_leave_the_store_when_no_entity_needs_them() {
        let text = |material_lobe: &str, shading: &str| {
            scene(&format!(
                "[materials.paint]\nkd = 0.5\nlobe = \"{material_lobe}\"\n\n\
                 [[entities]]\nmesh = {{ shape = \"cube\" }}\nmaterial = \"paint\"\nshading = \"{shading}\"\n"
            ))
        };
        let (mut world, mut meshes, mut materials) =
            (World::new(), Assets::default(), Assets::default());
        let mut mapping = SceneMapping::default();
        mapping.apply(
            &text("phong", "blinn-phong"),
            &mut world,
            &mut meshes,
            &mut materials,
            None,
        );
        assert_eq!(materials.len(), 2, "the paint and its Blinn-Phong variant");
        let e = mapping.spawned().entities[0];
        let variant = *world.get::<&Handle<Material>>(e).unwrap();
        assert_eq!(
            materials.get(variant).unwrap().lobe(),
            Some(Lobe::BlinnPhong)
        );

        mapping.apply(
            &text("phong", "phong"),
            &mut world,
            &mut meshes,
            &mut materials,
            None,
        );
        assert_eq!(materials.len(), 1, "back to Phong: the variant is gone");
        assert!(materials.get(variant).is_none());

        mapping.apply(
            &text("phong", "blinn-phong"),
            &mut world,
            &mut meshes,
            &mut materials,
            None,
        );
        assert_eq!(materials.len(), 2);
        mapping.apply(
            &text("blinn-phong", "blinn-phong"),
            &mut world,
            &mut meshes,
            &mut materials,
            None,
        );
        assert_eq!(
            materials.len(),
            1,
            "the paint has the lobe itself: no variant"
        );
        let paint = mapping.spawned().materials["paint"];
        assert_eq!(*world.get::<&Handle<Material>>(e).unwrap(), paint);
    }
}
