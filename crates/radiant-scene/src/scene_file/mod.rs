//! Scene files: a camera, lights, named materials and entities, in TOML.
//!
//! ```toml
//! background = [0.1, 0.12, 0.15]  # radiance where nothing is hit (default: the environment)
//! environment = { file = "sky.hdr", intensity = 1.0, rotation = 0 }  # equirectangular, degrees
//!
//! [camera]
//! position = [0, 1.5, 6]
//! look_at = [0, 0.5, 0]
//! yfov = 40                      # degrees
//!
//! [[lights]]
//! type = "point"                 # point | spot | directional | ambient
//! position = [2, 4, 3]
//! intensity = 20                 # W/sr; one number or [r, g, b]
//! falloff = "inverse-square"     # inverse-square | inverse | { c = 1, l = 0.1, q = 0.01 }
//!
//! [[lights]]
//! type = "directional"
//! theta = 30                     # degrees from the zenith, or `direction = [x, y, z]`
//! phi = 45
//! irradiance = 1.5
//!
//! [materials.red]
//! kd = [0.7, 0.1, 0.1]
//! ks = 0.3
//! shininess = 50
//! lobe = "phong"                 # phong (r·v, the default) | blinn-phong (n·h)
//!
//! [materials.gold]
//! brdf = "gltf"                  # the glTF 2.0 metallic-roughness BRDF (default: empirical)
//! base_color = [1.0, 0.77, 0.34] # glTF's defaults: white, metallic 1, roughness 1
//! metallic = 1
//! roughness = 0.3
//!
//! [[entities]]
//! name = "duck"
//! model = "models/duck.glb"      # a glTF model instead of a `mesh`, placed by the transform
//!
//! [[entities]]
//! name = "ball"
//! mesh = { shape = "icosphere", radius = 1, level = 2 }
//! material = "red"
//! shading = "phong"              # unlit | flat | gouraud | phong | blinn-phong | ray-traced
//!                                # | radiosity; blinn-phong: phong, with the material's
//!                                # blinn-phong variant
//! translation = [0, 1, 0]
//! rotation = { euler = [0, 45, 0] }  # degrees, X then Y then Z; or { quat = [x, y, z, w] }
//! scale = 1
//! hair = { density = 3000, length = 0.1, curl = 4, color = [0.5, 0.3, 0.1] }
//!                                # fur grown on the shape: see below
//! ```
//!
//! `hair` grows fur on an entity's `mesh` (not on a `model`) with
//! [`grow_fur`](crate::grow_fur) and gives the entity a [`Hair`](crate::Hair). Its fields, all
//! optional, are the [`FurSettings`](crate::FurSettings) (`density` strands per unit area,
//! `length`, `length_jitter`, `segments`, `curl` in radians per unit length, `jitter`,
//! `droop`, `root_radius`, `tip_radius`, `seed`) and the [`Fibre`](crate::Fibre) (`color`,
//! `specular` and `exponent` for Kajiya-Kay; `roughness`, `azimuthal_roughness`, `tilt` in
//! degrees and `ior` for the path tracer's hair BSDF). A density that would grow more than
//! [`MAX_STRANDS`](crate::MAX_STRANDS) strands on the shape is an error. An asset server (or
//! [`SceneMapping::apply_hair`]) grows the strands; [`Scene::spawn`], which has no strand
//! store, leaves them out.
//!
//! Every table rejects unknown fields. An error names the file, the line and column, and the
//! field, and suggests the nearest valid name:
//!
//! ```text
//! showcase.toml:14:1: `materials.red.kdd`: unknown field `kdd`, expected one of … (did you mean `kd`?)
//! ```
//!
//! All angles in the file are in degrees; the components they become use radians.

mod error;
mod format;
mod mapping;
mod values;

pub use mapping::{Applied, SceneMapping};

use std::collections::BTreeMap;
use std::path::Path;

use hecs::{Entity, World};

pub use error::{Diagnostic, SceneError};
use error::{PathStep, format_path, line_column, span_of, suggestion_from_serde};

use crate::asset::{Assets, Handle};
use crate::camera::Camera;
use crate::light::{AmbientLight, DirectionalLight, PointLight, SpotLight};
use crate::material::Material;
use crate::mesh::{Mesh, Shape};
use crate::shading::{Shading, ShadingModel};
use crate::transform::Transform;

/// A scene file's environment image: its file (relative to the scene file), intensity and
/// turn about +Y (radians; degrees in the file). The asset server loads the image and puts
/// an [`Environment`](crate::Environment) on the scene's root.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneEnvironment {
    /// The `.hdr` or OpenEXR file.
    pub file: std::path::PathBuf,
    /// Its radiance is multiplied by this.
    pub intensity: f32,
    /// Its turn about +Y, in radians.
    pub rotation: f32,
}

/// A parsed and validated scene file.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The directory of the file it was loaded from, against which model paths are resolved.
    pub base: Option<std::path::PathBuf>,
    /// Radiance where no surface is seen (`background = [r, g, b]`). Without it every pass
    /// shows the environment: the ambient light's radiance, or black.
    pub background: Option<glam::Vec3>,
    /// The environment image around the scene
    /// (`environment = { file = "sky.hdr", intensity = 1.0, rotation = 0 }`), if any.
    pub environment: Option<SceneEnvironment>,
    /// The camera, if the file has one.
    pub camera: Option<SceneCamera>,
    /// The lights, in file order.
    pub lights: Vec<SceneLight>,
    /// Named materials.
    pub materials: BTreeMap<String, Material>,
    /// The entities, in file order.
    pub entities: Vec<SceneEntity>,
}

/// The scene's camera and where it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneCamera {
    /// The camera component.
    pub camera: Camera,
    /// Its placement.
    pub transform: Transform,
}

/// One light of a scene file.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneLight {
    /// Its optional name.
    pub name: Option<String>,
    /// Its placement (the position of a point or spot light).
    pub transform: Transform,
    /// The light component.
    pub light: LightKind,
    /// Whether it casts shadows (`shadows = false` in the file gives its entity
    /// [`NoShadows`](crate::NoShadows)).
    pub shadows: bool,
}

/// The four light types.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// A point light.
    Point(PointLight),
    /// A spot light.
    Spot(SpotLight),
    /// A directional light.
    Directional(DirectionalLight),
    /// Ambient light.
    Ambient(AmbientLight),
}

impl LightKind {
    /// Makes `e` this light: inserts its component and removes any other light component.
    /// Does nothing if `e` does not exist.
    pub fn insert(self, world: &mut World, e: Entity) {
        let _ = world.remove_one::<PointLight>(e);
        let _ = world.remove_one::<SpotLight>(e);
        let _ = world.remove_one::<DirectionalLight>(e);
        let _ = world.remove_one::<AmbientLight>(e);
        let _ = match self {
            LightKind::Point(l) => world.insert_one(e, l),
            LightKind::Spot(l) => world.insert_one(e, l),
            LightKind::Directional(l) => world.insert_one(e, l),
            LightKind::Ambient(l) => world.insert_one(e, l),
        };
    }

    /// The light `e` holds, if it holds one (the first of point, spot, directional, ambient).
    pub fn of(world: &World, e: Entity) -> Option<LightKind> {
        let entity = world.entity(e).ok()?;
        (entity.get::<&PointLight>().map(|l| LightKind::Point(*l)))
            .or_else(|| entity.get::<&SpotLight>().map(|l| LightKind::Spot(*l)))
            .or_else(|| {
                entity
                    .get::<&DirectionalLight>()
                    .map(|l| LightKind::Directional(*l))
            })
            .or_else(|| {
                entity
                    .get::<&AmbientLight>()
                    .map(|l| LightKind::Ambient(*l))
            })
    }

    /// The type's name as written in scene files.
    pub fn name(&self) -> &'static str {
        match self {
            LightKind::Point(_) => "point",
            LightKind::Spot(_) => "spot",
            LightKind::Directional(_) => "directional",
            LightKind::Ambient(_) => "ambient",
        }
    }
}

/// What an entity of a scene file is made of.
#[derive(Clone, Debug, PartialEq)]
pub enum SceneGeometry {
    /// A procedural mesh.
    Shape(Shape),
    /// A glTF model (`model = "models/duck.glb"`): the path as written, resolved against the
    /// scene file's directory, then the asset root, by the asset server that loads it.
    Model(String),
}

/// A reference from an entity to a glTF model that an asset server resolves: it loads the model
/// and spawns its nodes as children of this entity. Scene files create it for `model = …`.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelSource {
    /// The path as written.
    pub path: String,
    /// The directory of the file that referenced it, to resolve `path` against first.
    pub base: Option<std::path::PathBuf>,
    /// A shading model for every part of the model, instead of the model's own.
    pub shading: Option<Shading>,
    /// A material for every part, instead of the model's own.
    pub material: Option<Handle<Material>>,
}

/// One entity of a scene file.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneEntity {
    /// Its optional, unique name.
    pub name: Option<String>,
    /// A procedural mesh or a model.
    pub geometry: SceneGeometry,
    /// The name of its material in [`Scene::materials`]; `None` uses [`Material::default`] for
    /// a shape and the model's own materials for a model.
    pub material: Option<String>,
    /// Its shading model; `None` is Phong for a shape and the model's own for a model.
    /// `blinn-phong` gives the entity its material with the Blinn-Phong lobe.
    pub shading: Option<ShadingModel>,
    /// Its placement relative to its parent.
    pub transform: Transform,
    /// The index of its parent in [`Scene::entities`].
    pub parent: Option<usize>,
    /// Whether it is drawn.
    pub visible: bool,
    /// Whether it casts shadows (`cast_shadows = false`: [`NotShadowCaster`](crate::NotShadowCaster)).
    pub cast_shadows: bool,
    /// Whether shadows fall on it (`receive_shadows = false`:
    /// [`NotShadowReceiver`](crate::NotShadowReceiver)).
    pub receive_shadows: bool,
    /// Fur grown on its shape (`hair = { … }`), if any.
    pub hair: Option<SceneHair>,
}

/// An entity's `hair = { … }`: fur grown on its shape by [`grow_fur`](crate::grow_fur), and
/// the fibre it is made of. [`SceneMapping::apply_hair`] turns it into a [`Hair`](crate::Hair).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneHair {
    /// How the fur grows.
    pub fur: crate::FurSettings,
    /// Its optics.
    pub fibre: crate::Fibre,
}

/// What [`Scene::spawn`] created.
#[derive(Clone, Debug, Default)]
pub struct SpawnedScene {
    /// The camera entity.
    pub camera: Option<Entity>,
    /// The light entities, in file order.
    pub lights: Vec<Entity>,
    /// The entities, in file order.
    pub entities: Vec<Entity>,
    /// The handle of each named material (and of `"default"` if an entity needed it).
    pub materials: BTreeMap<String, Handle<Material>>,
    /// One handle per distinct shape; entities with identical shapes share a mesh.
    pub meshes: Vec<(Shape, Handle<Mesh>)>,
}

impl Scene {
    /// Parses scene-file `text`. `file` names the source in error messages.
    ///
    /// # Example
    ///
    /// ```
    /// let err = radiant_scene::Scene::parse("[materials.red]\nkdd = 1\n", "demo.toml").unwrap_err();
    /// assert_eq!(
    ///     err.to_string(),
    ///     "demo.toml:2:1: `materials.red.kdd`: unknown field `kdd`, expected one of `ka`, `kd`, \
    ///      `ks`, `shininess`, `emission`, `kr`, `kt`, `ior`, `normalization`, `lobe`, `brdf`, \
    ///      `base_color`, `metallic`, `roughness` (did you mean `kd`?)"
    /// );
    /// ```
    pub fn parse(text: &str, file: &str) -> Result<Scene, SceneError> {
        let diag = |offset: Option<usize>, field: String, message: String, suggestion| {
            let (line, column) = match offset {
                Some(o) => {
                    let (l, c) = line_column(text, o);
                    (Some(l), Some(c))
                }
                None => (None, None),
            };
            Box::new(Diagnostic {
                file: file.to_string(),
                line,
                column,
                field,
                message,
                suggestion,
            })
        };
        let doc = toml::de::DeTable::parse(text).map_err(|e| {
            SceneError::Syntax(diag(
                e.span().map(|s| s.start),
                String::new(),
                e.message().trim().to_string(),
                None,
            ))
        })?;
        let root = doc.get_ref();
        let de = toml::de::Deserializer::from(doc.clone());
        let def: format::FileDef = serde_path_to_error::deserialize(de).map_err(|e| {
            let mut path = to_segments(e.path());
            let inner = e.into_inner();
            let message = inner.message().trim().to_string();
            let suggestion = suggestion_from_serde(&message);
            // For an unknown field, point at the field itself.
            let unknown_field = message
                .strip_prefix("unknown field `")
                .and_then(|r| r.split('`').next());
            let mut at_key = false;
            if let Some(name) = unknown_field {
                if path.last() != Some(&PathStep::Key(name.to_string())) {
                    path.push(PathStep::Key(name.to_string()));
                }
                at_key = true;
            }
            let offset = span_of(root, &path, at_key)
                .or(inner.span())
                .map(|s| s.start);
            SceneError::Invalid(diag(offset, format_path(&path), message, suggestion))
        })?;
        let scene = def.into_scene().map_err(|inv| {
            let offset = span_of(root, &inv.path, inv.at_key).map(|s| s.start);
            SceneError::Invalid(diag(
                offset,
                format_path(&inv.path),
                inv.message,
                inv.suggestion,
            ))
        })?;
        if let Some(i) = scene.parent_cycle() {
            let path = vec![
                PathStep::Key("entities".into()),
                PathStep::Index(i),
                PathStep::Key("parent".into()),
            ];
            let offset = span_of(root, &path, false).map(|s| s.start);
            return Err(SceneError::Invalid(diag(
                offset,
                format_path(&path),
                "the parents form a cycle".to_string(),
                None,
            )));
        }
        Ok(scene)
    }

    /// Reads and parses the scene file at `path`.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene, SceneError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            file: file.clone(),
            source,
        })?;
        let mut scene = Self::parse(&text, &file)?;
        scene.base = path.parent().map(|p| p.to_path_buf());
        Ok(scene)
    }

    /// The model files the scene references, as written, in file order without repeats.
    pub fn model_paths(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        for e in &self.entities {
            if let SceneGeometry::Model(p) = &e.geometry
                && !out.contains(&p.as_str())
            {
                out.push(p);
            }
        }
        out
    }

    /// The first entity on a parent cycle, if any.
    fn parent_cycle(&self) -> Option<usize> {
        (0..self.entities.len()).find(|&start| {
            let mut at = start;
            for _ in 0..=self.entities.len() {
                match self.entities[at].parent {
                    Some(p) if p == start => return true,
                    Some(p) => at = p,
                    None => return false,
                }
            }
            false
        })
    }

    /// Spawns the scene into `world`, adding its meshes and materials to the stores.
    ///
    /// Each entity gets `Name` (if named), `Transform`, `Parent` (if it has one),
    /// `Handle<Mesh>`, `Handle<Material>`, `Shading` and `Visible`. Identical shapes share one
    /// mesh. An entity made of a model gets a [`ModelSource`] instead, which an asset server
    /// resolves. Call [`propagate_transforms`](crate::propagate_transforms) afterwards.
    ///
    /// Hair needs a strand store: spawn with a [`SceneMapping`] and call
    /// [`SceneMapping::apply_hair`] after it (as `radiant_assets::AssetStore::spawn_scene`
    /// does); this method grows none.
    pub fn spawn(
        &self,
        world: &mut World,
        meshes: &mut Assets<Mesh>,
        materials: &mut Assets<Material>,
    ) -> SpawnedScene {
        let mut mapping = SceneMapping::default();
        mapping.apply(self, world, meshes, materials, None);
        mapping.spawned()
    }
}

fn to_segments(path: &serde_path_to_error::Path) -> Vec<PathStep> {
    use serde_path_to_error::Segment as S;
    path.iter()
        .filter_map(|s| match s {
            S::Seq { index } => Some(PathStep::Index(*index)),
            S::Map { key } => Some(PathStep::Key(key.clone())),
            S::Enum { variant } => Some(PathStep::Key(variant.clone())),
            S::Unknown => None,
        })
        .collect()
}
