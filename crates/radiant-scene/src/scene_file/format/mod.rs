//! The TOML schema of scene files, as serde types, and its translation into a [`Scene`].
//!
//! Tables are flat structs with `deny_unknown_fields`, never internally tagged enums: serde
//! buffers tagged enums, which would lose the line, column and field of an error inside them.
//! Fields that apply only to some `type`s or `shape`s are checked by hand instead.

use std::collections::BTreeMap;

use glam::{EulerRot, Quat, Vec3};
use serde::Deserialize;

use super::error::{PathStep, nearest};
use super::values::{FalloffDef, ShadingDef, SizeDef, Vec3Def};
use super::{Scene, SceneCamera, SceneEntity, SceneGeometry};
use crate::camera::{Camera, Projection};
use crate::material::{Empirical, Lobe, Material, Normalization};
use crate::mesh::Shape;
use crate::transform::Transform;

mod hair;
mod lights;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileDef {
    background: Option<Vec3Def>,
    environment: Option<EnvironmentDef>,
    camera: Option<CameraDef>,
    #[serde(default)]
    lights: Vec<LightDef>,
    #[serde(default)]
    materials: BTreeMap<String, MaterialDef>,
    #[serde(default)]
    entities: Vec<EntityDef>,
}

/// `environment = { file = "sky.hdr", intensity = 1.0, rotation = 0 }`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvironmentDef {
    file: String,
    intensity: Option<f32>,
    /// Degrees about +Y.
    rotation: Option<f32>,
}

#[derive(Deserialize, Default, Clone, Copy, PartialEq)]
#[serde(rename_all = "kebab-case")]
enum ProjectionKind {
    #[default]
    Perspective,
    Orthographic,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraDef {
    position: Option<[f32; 3]>,
    look_at: Option<[f32; 3]>,
    up: Option<[f32; 3]>,
    rotation: Option<RotationDef>,
    #[serde(default)]
    projection: ProjectionKind,
    yfov: Option<f32>,
    height: Option<f32>,
    near: Option<f32>,
    far: Option<f32>,
    aspect: Option<f32>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
enum RotationDef {
    /// Degrees about X, then the new Y, then the new Z (glam's `EulerRot::XYZ`).
    Euler([f32; 3]),
    /// A unit quaternion `[x, y, z, w]`.
    Quat([f32; 4]),
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "kebab-case")]
enum LightType {
    Point,
    Spot,
    Directional,
    Ambient,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightDef {
    #[serde(rename = "type")]
    kind: LightType,
    name: Option<String>,
    position: Option<[f32; 3]>,
    direction: Option<[f32; 3]>,
    look_at: Option<[f32; 3]>,
    intensity: Option<Vec3Def>,
    irradiance: Option<Vec3Def>,
    radiance: Option<Vec3Def>,
    falloff: Option<FalloffDef>,
    range: Option<f32>,
    angle: Option<f32>,
    exponent: Option<f32>,
    soft_edge: Option<f32>,
    theta: Option<f32>,
    phi: Option<f32>,
    shadows: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialDef {
    ka: Option<Vec3Def>,
    kd: Option<Vec3Def>,
    ks: Option<Vec3Def>,
    shininess: Option<f32>,
    emission: Option<Vec3Def>,
    kr: Option<Vec3Def>,
    kt: Option<Vec3Def>,
    ior: Option<f32>,
    #[serde(default)]
    normalization: NormalizationDef,
    #[serde(default)]
    lobe: LobeDef,
    #[serde(default)]
    brdf: BrdfDef,
    base_color: Option<Vec3Def>,
    metallic: Option<f32>,
    roughness: Option<f32>,
}

#[derive(Deserialize, Default, Clone, Copy, PartialEq)]
#[serde(rename_all = "kebab-case")]
enum BrdfDef {
    #[default]
    Empirical,
    Gltf,
}

#[derive(Deserialize, Default, Clone, Copy, PartialEq)]
#[serde(rename_all = "kebab-case")]
enum NormalizationDef {
    #[default]
    Normalized,
    Classic,
}

#[derive(Deserialize, Default, Clone, Copy, PartialEq)]
#[serde(rename_all = "kebab-case")]
enum LobeDef {
    #[default]
    Phong,
    BlinnPhong,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "kebab-case")]
enum ShapeKind {
    UvSphere,
    Icosphere,
    Cube,
    Plane,
    Torus,
    Cylinder,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MeshDef {
    shape: ShapeKind,
    radius: Option<f32>,
    segments: Option<u32>,
    rings: Option<u32>,
    level: Option<u32>,
    size: Option<SizeDef>,
    subdivisions: Option<u32>,
    major: Option<f32>,
    minor: Option<f32>,
    sides: Option<u32>,
    height: Option<f32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EntityDef {
    name: Option<String>,
    mesh: Option<MeshDef>,
    model: Option<String>,
    material: Option<String>,
    shading: Option<ShadingDef>,
    translation: Option<[f32; 3]>,
    rotation: Option<RotationDef>,
    look_at: Option<[f32; 3]>,
    scale: Option<Vec3Def>,
    parent: Option<String>,
    visible: Option<bool>,
    cast_shadows: Option<bool>,
    receive_shadows: Option<bool>,
    hair: Option<HairDef>,
}

/// `hair = { … }` on an entity with a `mesh`: fur grown on the shape, and its fibre.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HairDef {
    density: Option<f32>,
    length: Option<f32>,
    length_jitter: Option<f32>,
    segments: Option<u32>,
    curl: Option<f32>,
    jitter: Option<f32>,
    droop: Option<f32>,
    root_radius: Option<f32>,
    tip_radius: Option<f32>,
    seed: Option<u64>,
    color: Option<Vec3Def>,
    specular: Option<Vec3Def>,
    exponent: Option<f32>,
    roughness: Option<f32>,
    azimuthal_roughness: Option<f32>,
    /// Degrees.
    tilt: Option<f32>,
    ior: Option<f32>,
}

/// A validation failure: the path of the field, the message and an optional suggestion.
pub(crate) struct Invalid {
    pub path: Vec<PathStep>,
    pub message: String,
    pub suggestion: Option<String>,
    /// Point at the key rather than the value (for fields that should not be there).
    pub at_key: bool,
}

type Check<T> = Result<T, Invalid>;

/// Builds paths and checks values while translating the file into a [`Scene`].
struct Cx {
    path: Vec<PathStep>,
}

impl Cx {
    fn fail<T>(&self, field: &str, message: impl Into<String>) -> Check<T> {
        Err(self.error(field, message))
    }

    fn unexpected(&self, field: &str, what: &str) -> Invalid {
        let mut e = self.error(field, format!("`{field}` does not apply to {what}"));
        e.at_key = true;
        e
    }

    fn error(&self, field: &str, message: impl Into<String>) -> Invalid {
        let mut path = self.path.clone();
        if !field.is_empty() {
            path.push(PathStep::Key(field.to_string()));
        }
        Invalid {
            path,
            message: message.into(),
            suggestion: None,
            at_key: false,
        }
    }

    fn with<T>(&mut self, seg: PathStep, f: impl FnOnce(&mut Self) -> Check<T>) -> Check<T> {
        self.path.push(seg);
        let r = f(self);
        self.path.pop();
        r
    }

    fn finite(&self, field: &str, v: f32) -> Check<f32> {
        if v.is_finite() {
            Ok(v)
        } else {
            self.fail(field, format!("must be a finite number, got {v}"))
        }
    }

    fn vec3(&self, field: &str, v: [f32; 3]) -> Check<Vec3> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(Vec3::from(v))
        } else {
            self.fail(field, format!("must be finite, got {v:?}"))
        }
    }

    fn non_negative(&self, field: &str, v: Vec3) -> Check<Vec3> {
        let v = self.vec3(field, v.to_array())?;
        if v.min_element() < 0.0 {
            return self.fail(field, format!("must not be negative, got {v}"));
        }
        Ok(v)
    }

    fn positive(&self, field: &str, v: f32) -> Check<f32> {
        let v = self.finite(field, v)?;
        if v > 0.0 {
            Ok(v)
        } else {
            self.fail(field, format!("must be greater than 0, got {v}"))
        }
    }

    fn in_range(&self, field: &str, v: f32, lo: f32, hi: f32) -> Check<f32> {
        let v = self.finite(field, v)?;
        if (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            self.fail(field, format!("must be between {lo} and {hi}, got {v}"))
        }
    }

    fn rotation(&self, r: Option<RotationDef>) -> Check<Quat> {
        match r {
            None => Ok(Quat::IDENTITY),
            Some(RotationDef::Euler(e)) => {
                let e = self.vec3("rotation", e)?;
                Ok(Quat::from_euler(
                    EulerRot::XYZ,
                    e.x.to_radians(),
                    e.y.to_radians(),
                    e.z.to_radians(),
                ))
            }
            Some(RotationDef::Quat(q)) => {
                let q = Quat::from_array(q);
                if !q.is_finite() || q.length() < 1e-6 {
                    return self.fail(
                        "rotation",
                        format!("quaternion {q} is not a valid rotation"),
                    );
                }
                Ok(q.normalize())
            }
        }
    }
}

impl FileDef {
    /// Checks every value and resolves references, producing the scene.
    pub(crate) fn into_scene(self) -> Check<Scene> {
        let mut cx = Cx { path: Vec::new() };
        let camera = match self.camera {
            Some(c) => Some(cx.with(PathStep::Key("camera".into()), |cx| c.resolve(cx))?),
            None => None,
        };
        let mut lights = Vec::new();
        for (i, l) in self.lights.into_iter().enumerate() {
            lights.push(cx.with(PathStep::Key("lights".into()), |cx| {
                cx.with(PathStep::Index(i), |cx| l.resolve(cx))
            })?);
        }
        let mut materials = BTreeMap::new();
        for (name, m) in self.materials {
            let material = cx.with(PathStep::Key("materials".into()), |cx| {
                cx.with(PathStep::Key(name.clone()), |cx| m.resolve(cx))
            })?;
            materials.insert(name, material);
        }
        let names: Vec<Option<String>> = self.entities.iter().map(|e| e.name.clone()).collect();
        let mut entities = Vec::new();
        for (i, e) in self.entities.into_iter().enumerate() {
            entities.push(cx.with(PathStep::Key("entities".into()), |cx| {
                cx.with(PathStep::Index(i), |cx| {
                    e.resolve(cx, i, &names, &materials)
                })
            })?);
        }
        let background = match self.background {
            Some(b) => Some(cx.non_negative("background", b.0)?),
            None => None,
        };
        let environment = match self.environment {
            Some(e) => Some(cx.with(PathStep::Key("environment".into()), |cx| {
                let intensity = cx.finite("intensity", e.intensity.unwrap_or(1.0))?;
                if intensity < 0.0 {
                    return cx.fail(
                        "intensity",
                        format!("must not be negative, got {intensity}"),
                    );
                }
                let rotation = cx.finite("rotation", e.rotation.unwrap_or(0.0))?;
                if e.file.trim().is_empty() {
                    return cx.fail("file", "must name an image file".to_string());
                }
                Ok(super::SceneEnvironment {
                    file: e.file.into(),
                    intensity,
                    rotation: rotation.to_radians(),
                })
            })?),
            None => None,
        };
        Ok(Scene {
            base: None,
            background,
            environment,
            camera,
            lights,
            materials,
            entities,
        })
    }
}

impl CameraDef {
    fn resolve(self, cx: &mut Cx) -> Check<SceneCamera> {
        let position = cx.vec3("position", self.position.unwrap_or([0.0, 0.0, 5.0]))?;
        let transform = place(cx, position, self.look_at, self.up, self.rotation)?;
        let near = cx.positive("near", self.near.unwrap_or(0.1))?;
        let far = match self.far {
            Some(f) if f == f32::INFINITY => f,
            Some(f) => cx.positive("far", f)?,
            None => 1000.0,
        };
        if far <= near {
            return cx.fail(
                "far",
                format!("must be greater than `near` ({near}), got {far}"),
            );
        }
        let projection = match self.projection {
            ProjectionKind::Perspective => {
                if self.height.is_some() {
                    return Err(cx.unexpected("height", "a perspective camera (use `yfov`)"));
                }
                let yfov = cx.in_range("yfov", self.yfov.unwrap_or(45.0), 0.0, 179.0)?;
                if yfov <= 0.0 {
                    return cx.fail("yfov", "must be greater than 0 degrees");
                }
                Projection::Perspective {
                    yfov: yfov.to_radians(),
                    near,
                    far,
                }
            }
            ProjectionKind::Orthographic => {
                if self.yfov.is_some() {
                    return Err(cx.unexpected("yfov", "an orthographic camera (use `height`)"));
                }
                Projection::Orthographic {
                    height: cx.positive("height", self.height.unwrap_or(2.0))?,
                    near,
                    far,
                }
            }
        };
        let aspect = match self.aspect {
            Some(a) => Some(cx.positive("aspect", a)?),
            None => None,
        };
        Ok(SceneCamera {
            camera: Camera { projection, aspect },
            transform,
        })
    }
}

/// A transform at `position`, aimed by `look_at` (with `up`) or turned by `rotation`.
fn place(
    cx: &Cx,
    position: Vec3,
    look_at: Option<[f32; 3]>,
    up: Option<[f32; 3]>,
    rotation: Option<RotationDef>,
) -> Check<Transform> {
    if look_at.is_some() && rotation.is_some() {
        return Err(cx.unexpected("rotation", "an object that already has `look_at`"));
    }
    match look_at {
        Some(target) => {
            let target = cx.vec3("look_at", target)?;
            let up = cx.vec3("up", up.unwrap_or([0.0, 1.0, 0.0]))?;
            if target == position {
                return cx.fail("look_at", "must differ from the position");
            }
            Ok(Transform::looking_at(position, target, up))
        }
        None => {
            if up.is_some() {
                return Err(cx.unexpected("up", "an object without `look_at`"));
            }
            Ok(Transform {
                translation: position,
                rotation: cx.rotation(rotation)?,
                scale: Vec3::ONE,
            })
        }
    }
}

impl MaterialDef {
    /// The material: the family's own parameters ([`Brdf`]'s variant, and its base colour),
    /// then what every family has.
    fn resolve(self, cx: &mut Cx) -> Check<Material> {
        let family = match self.brdf {
            BrdfDef::Empirical => self.empirical(cx)?,
            BrdfDef::Gltf => self.gltf(cx)?,
        };
        self.shared(cx, family)
    }

    /// `brdf = "gltf"`: base colour, metallic and roughness (glTF's defaults: white, 1, 1).
    /// The empirical lobe's fields do not apply.
    fn gltf(&self, cx: &mut Cx) -> Check<Material> {
        const WHAT: &str =
            "a `brdf = \"gltf\"` material (it has `base_color`, `metallic` and `roughness`)";
        let empirical = [
            ("kd", self.kd.is_some()),
            ("ks", self.ks.is_some()),
            ("shininess", self.shininess.is_some()),
            (
                "normalization",
                self.normalization != NormalizationDef::Normalized,
            ),
            ("lobe", self.lobe != LobeDef::Phong),
        ];
        if let Some((field, _)) = empirical.iter().find(|(_, set)| *set) {
            return Err(cx.unexpected(field, WHAT));
        }
        let base = match self.base_color {
            Some(v) => cx.non_negative("base_color", v.0)?,
            None => Vec3::ONE,
        };
        let metallic = cx.in_range("metallic", self.metallic.unwrap_or(1.0), 0.0, 1.0)?;
        let roughness = cx.in_range("roughness", self.roughness.unwrap_or(1.0), 0.0, 1.0)?;
        Ok(Material::metallic_roughness(base, metallic, roughness))
    }

    /// The empirical family (the default): `kd` and the lobe's `ks`, `shininess`, `lobe` and
    /// `normalization`. The glTF BRDF's fields do not apply.
    fn empirical(&self, cx: &mut Cx) -> Check<Material> {
        const WHAT: &str = "an empirical material (write `brdf = \"gltf\"` for the glTF BRDF)";
        let gltf = [
            ("base_color", self.base_color.is_some()),
            ("metallic", self.metallic.is_some()),
            ("roughness", self.roughness.is_some()),
        ];
        if let Some((field, _)) = gltf.iter().find(|(_, set)| *set) {
            return Err(cx.unexpected(field, WHAT));
        }
        let d = Empirical::default();
        let shininess = cx.finite("shininess", self.shininess.unwrap_or(d.shininess))?;
        if shininess < 0.0 {
            return cx.fail(
                "shininess",
                format!("must not be negative, got {shininess}"),
            );
        }
        let params = Empirical {
            ks: colour(cx, "ks", self.ks, d.ks)?,
            shininess,
            lobe: match self.lobe {
                LobeDef::Phong => Lobe::Phong,
                LobeDef::BlinnPhong => Lobe::BlinnPhong,
            },
            normalization: match self.normalization {
                NormalizationDef::Normalized => Normalization::Normalized,
                NormalizationDef::Classic => Normalization::Classic,
            },
        };
        let kd = colour(cx, "kd", self.kd, Material::default().kd)?;
        Ok(Material::empirical(kd, params))
    }

    /// What every family has, over `family`'s defaults: `ka`, emission, the delta parts and
    /// the IOR. Scene files name no textures; glTF materials bring theirs.
    fn shared(&self, cx: &mut Cx, family: Material) -> Check<Material> {
        Ok(Material {
            ka: colour(cx, "ka", self.ka, family.ka)?,
            emission: colour(cx, "emission", self.emission, family.emission)?,
            kr: colour(cx, "kr", self.kr, family.kr)?,
            kt: colour(cx, "kt", self.kt, family.kt)?,
            ior: cx.positive("ior", self.ior.unwrap_or(family.ior))?,
            ..family
        })
    }
}

/// A colour field: `v` checked to be finite and non-negative, or `default` when absent.
fn colour(cx: &Cx, field: &str, v: Option<Vec3Def>, default: Vec3) -> Check<Vec3> {
    match v {
        Some(v) => cx.non_negative(field, v.0),
        None => Ok(default),
    }
}

impl MeshDef {
    fn resolve(self, cx: &mut Cx) -> Check<Shape> {
        let (what, allowed): (&str, &[&str]) = match self.shape {
            ShapeKind::UvSphere => ("a uv-sphere", &["radius", "segments", "rings"]),
            ShapeKind::Icosphere => ("an icosphere", &["radius", "level"]),
            ShapeKind::Cube => ("a cube", &["size"]),
            ShapeKind::Plane => ("a plane", &["size", "subdivisions"]),
            ShapeKind::Torus => ("a torus", &["major", "minor", "segments", "sides"]),
            ShapeKind::Cylinder => ("a cylinder", &["radius", "height", "segments"]),
        };
        let present = [
            ("radius", self.radius.is_some()),
            ("segments", self.segments.is_some()),
            ("rings", self.rings.is_some()),
            ("level", self.level.is_some()),
            ("size", self.size.is_some()),
            ("subdivisions", self.subdivisions.is_some()),
            ("major", self.major.is_some()),
            ("minor", self.minor.is_some()),
            ("sides", self.sides.is_some()),
            ("height", self.height.is_some()),
        ];
        for (field, is_set) in present {
            if is_set && !allowed.contains(&field) {
                return Err(cx.unexpected(field, what));
            }
        }
        let count = |cx: &Cx, field: &str, v: Option<u32>, default: u32, min: u32| -> Check<u32> {
            let v = v.unwrap_or(default);
            if !(min..=crate::mesh::MAX_SEGMENTS).contains(&v) {
                return cx.fail(
                    field,
                    format!(
                        "must be between {min} and {}, got {v}",
                        crate::mesh::MAX_SEGMENTS
                    ),
                );
            }
            Ok(v)
        };
        let length = |cx: &Cx, field: &str, v: Option<f32>, default: f32| {
            cx.positive(field, v.unwrap_or(default))
        };
        Ok(match self.shape {
            ShapeKind::UvSphere => Shape::UvSphere {
                radius: length(cx, "radius", self.radius, 1.0)?,
                segments: count(cx, "segments", self.segments, 32, 3)?,
                rings: count(cx, "rings", self.rings, 16, 2)?,
            },
            ShapeKind::Icosphere => {
                let level = self.level.unwrap_or(3);
                if level > crate::mesh::MAX_ICOSPHERE_LEVEL {
                    return cx.fail(
                        "level",
                        format!(
                            "must be at most {}, got {level}",
                            crate::mesh::MAX_ICOSPHERE_LEVEL
                        ),
                    );
                }
                Shape::Icosphere {
                    radius: length(cx, "radius", self.radius, 1.0)?,
                    level,
                }
            }
            ShapeKind::Cube => {
                let [s, _] = self.size.map_or([1.0; 2], |s| s.0);
                Shape::Cube {
                    size: cx.positive("size", s)?,
                }
            }
            ShapeKind::Plane => {
                let [x, z] = self.size.map_or([1.0; 2], |s| s.0);
                Shape::Plane {
                    size_x: cx.positive("size", x)?,
                    size_z: cx.positive("size", z)?,
                    subdivisions: count(cx, "subdivisions", self.subdivisions, 1, 1)?,
                }
            }
            ShapeKind::Torus => Shape::Torus {
                major: length(cx, "major", self.major, 1.0)?,
                minor: length(cx, "minor", self.minor, 0.25)?,
                segments: count(cx, "segments", self.segments, 48, 3)?,
                sides: count(cx, "sides", self.sides, 24, 3)?,
            },
            ShapeKind::Cylinder => Shape::Cylinder {
                radius: length(cx, "radius", self.radius, 0.5)?,
                height: length(cx, "height", self.height, 1.0)?,
                segments: count(cx, "segments", self.segments, 32, 3)?,
            },
        })
    }
}

impl EntityDef {
    fn resolve(
        self,
        cx: &mut Cx,
        index: usize,
        names: &[Option<String>],
        materials: &BTreeMap<String, Material>,
    ) -> Check<SceneEntity> {
        if let Some(name) = &self.name
            && names[..index].iter().any(|n| n.as_ref() == Some(name))
        {
            return cx.fail("name", format!("another entity is already named `{name}`"));
        }
        let geometry = match (self.mesh, self.model) {
            (Some(mesh), None) => {
                SceneGeometry::Shape(cx.with(PathStep::Key("mesh".into()), |cx| mesh.resolve(cx))?)
            }
            (None, Some(model)) => {
                if model.trim().is_empty() {
                    return cx.fail("model", "must name a .gltf or .glb file");
                }
                SceneGeometry::Model(model)
            }
            (Some(_), Some(_)) => {
                return Err(cx.unexpected("model", "an entity that already has a `mesh`"));
            }
            (None, None) => {
                return cx.fail(
                    "",
                    "an entity needs a `mesh` (a procedural shape) or a `model` (a glTF file)",
                );
            }
        };
        if let Some(m) = &self.material
            && !materials.contains_key(m)
        {
            let mut e = cx.error("material", format!("no material is named `{m}`"));
            e.suggestion = nearest(m, materials.keys().map(String::as_str));
            if materials.is_empty() {
                e.message.push_str(" (the file defines no [materials])");
            }
            return Err(e);
        }
        let parent = match &self.parent {
            None => None,
            Some(p) => match names.iter().position(|n| n.as_ref() == Some(p)) {
                Some(i) if i == index => {
                    return cx.fail("parent", "an entity cannot be its own parent");
                }
                Some(i) => Some(i),
                None => {
                    let mut e = cx.error("parent", format!("no entity is named `{p}`"));
                    e.suggestion = nearest(p, names.iter().flatten().map(String::as_str));
                    return Err(e);
                }
            },
        };
        let translation = cx.vec3("translation", self.translation.unwrap_or([0.0; 3]))?;
        let mut transform = place(cx, translation, self.look_at, None, self.rotation)?;
        if let Some(s) = self.scale {
            let s = cx.vec3("scale", s.0.to_array())?;
            if s.min_element().abs() == 0.0 || s.x * s.y * s.z == 0.0 {
                return cx.fail("scale", format!("must not be zero on any axis, got {s}"));
            }
            transform.scale = s;
        }
        let hair = match (self.hair, &geometry) {
            (None, _) => None,
            (Some(h), SceneGeometry::Shape(shape)) => {
                Some(cx.with(PathStep::Key("hair".into()), |cx| h.resolve(cx, shape))?)
            }
            (Some(_), SceneGeometry::Model(_)) => {
                return Err(cx.unexpected(
                    "hair",
                    "an entity made of a `model` (fur grows on a `mesh` shape)",
                ));
            }
        };
        Ok(SceneEntity {
            name: self.name,
            geometry,
            hair,
            material: self.material,
            shading: self.shading.map(|s| s.0),
            transform,
            parent,
            visible: self.visible.unwrap_or(true),
            cast_shadows: self.cast_shadows.unwrap_or(true),
            receive_shadows: self.receive_shadows.unwrap_or(true),
        })
    }
}
