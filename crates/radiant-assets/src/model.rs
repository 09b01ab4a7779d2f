//! glTF 2.0 import: a [`Model`] with meshes, materials, textures, cameras, lights and the node
//! hierarchy of one scene, ready to be spawned as entities.
//!
//! ## The material mapping (metallic-roughness → radiant's glTF BRDF)
//!
//! Every glTF material imports as a [`Brdf::Gltf`] material, the specification's
//! appendix-B BRDF, evaluated by `radiant-shading` in every pass:
//!
//! | glTF | radiant |
//! |---|---|
//! | `baseColorFactor` (linear RGB) | `kd`, the base colour |
//! | `metallicFactor`, `roughnessFactor` | [`MetallicRoughness`]'s `metallic`, `roughness` |
//! | `KHR_materials_specular` factor and colour (default 1) | its `specular`, `specular_color` |
//! | `KHR_materials_ior` | `ior` (default 1.5, so `f0 = 0.04`) |
//! | `emissiveFactor` × `KHR_materials_emissive_strength` | `emission` (radiance) |
//! | `KHR_materials_transmission` factor t > 0 | `kt = t`, `kd = baseColor·(1 − t)`, shading `RayTraced` |
//! | `KHR_materials_unlit` | shading `Unlit`, `emission = baseColor`, the base-colour texture as the emissive map |
//! | anything else | shading `Phong` (per pixel), `ka = baseColor·(1 − m) + mix(f0, baseColor, m)` |
//!
//! Transmission is a perfectly smooth refraction in the tracers; the glTF's rough
//! transmission is not modelled. Texture references (with `KHR_texture_transform`)
//! and samplers are kept in [`ModelMaterial::textures`]; the asset server turns them into
//! handles in the stored material's [`maps`](radiant_scene::Material::maps). Every pass
//! samples the base-colour texture (times `kd`, the factor), the metallic-roughness texture
//! (times the metallic and roughness factors) and the emissive texture (times the emission);
//! an unlit material's emission is its base colour, with the base-colour texture as its
//! emissive map. Normal and occlusion maps are not applied yet.
//!
//! ## Lights and units
//!
//! `KHR_lights_punctual` lights keep glTF's units: point and spot intensity in candela become
//! radiant's intensity, directional illuminance in lux its irradiance, with inverse-square
//! falloff and glTF's range window. A spot's outer cone is the cone half-angle and
//! `outer − inner` its soft edge. Radiance is then in the corresponding photometric unit; choose
//! the exposure as a glTF viewer would.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{Quat, Vec3};
use std::sync::Arc;

use radiant_scene::animation::AnimationClip;
use radiant_scene::pose::{Influences, MorphTargets};

use crate::pose::ModelSkin;
use radiant_scene::{
    AlphaMode, Brdf, Camera, DirectionalLight, Falloff, LightKind, Material, MaterialMaps, Mesh,
    MetallicRoughness, PointLight, Projection, Shading, SpotLight, Transform,
};

use crate::gltf::{GltfError, GltfFile, read_uri};
use crate::paths::AssetRoots;
use crate::texture::{ColorSpace, Filter, Sampler, Texture, Wrap, decode_texture};

/// The dielectric Fresnel reflectance at normal incidence of index `ior` in air.
fn dielectric_f0(ior: f32) -> f32 {
    let r = (ior - 1.0) / (ior + 1.0);
    r * r
}

/// Extensions the importer understands; a file that *requires* any other is rejected.
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_transmission",
    "KHR_materials_specular",
    "KHR_materials_unlit",
    "KHR_mesh_quantization",
    "KHR_texture_transform",
];

/// A texture reference of a material.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into [`Model::textures`].
    pub texture: usize,
    /// Which UV set.
    pub tex_coord: u32,
    /// `KHR_texture_transform`: offset, rotation (radians) and scale of the UVs.
    pub transform: Option<([f32; 2], f32, [f32; 2])>,
}

/// The textures a material uses.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaterialTextures {
    /// Base colour (sRGB).
    pub base_color: Option<TextureRef>,
    /// Metallic (blue) and roughness (green), linear.
    pub metallic_roughness: Option<TextureRef>,
    /// Tangent-space normals, linear.
    pub normal: Option<TextureRef>,
    /// Ambient occlusion (red), linear.
    pub occlusion: Option<TextureRef>,
    /// Emission (sRGB).
    pub emissive: Option<TextureRef>,
}

/// One imported material.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelMaterial {
    /// Its name in the file.
    pub name: Option<String>,
    /// The mapped material (see the [module docs](self)).
    pub material: Material,
    /// The shading model it asks for.
    pub shading: Shading,
    /// Its textures.
    pub textures: MaterialTextures,
}

/// One drawable part of a mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelPrimitive {
    /// The geometry, in the node's space.
    pub mesh: Mesh,
    /// Index into [`Model::materials`], or `None` for glTF's default material.
    pub material: Option<usize>,
    /// Its vertices' joints and weights, for a skinned mesh.
    pub influences: Option<Arc<Influences>>,
    /// Its morph targets, if it has any.
    pub targets: Option<Arc<MorphTargets>>,
}

/// One node of the imported scene.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelNode {
    /// Its index in the file's `nodes` array.
    pub index: usize,
    /// Its name in the file.
    pub name: Option<String>,
    /// Its transform relative to its parent.
    pub transform: Transform,
    /// Index of its parent in [`Model::nodes`].
    pub parent: Option<usize>,
    /// Index into [`Model::meshes`].
    pub mesh: Option<usize>,
    /// Its camera.
    pub camera: Option<Camera>,
    /// Its light.
    pub light: Option<LightKind>,
    /// Index into [`Model::skins`]: the skin that poses its mesh.
    pub skin: Option<usize>,
    /// The morph weights its mesh starts with: the node's `weights`, else the mesh's (`None`
    /// when neither gives any).
    pub weights: Option<Vec<f32>>,
}

/// An imported glTF scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// The file.
    pub source: PathBuf,
    /// Meshes, each a list of primitives.
    pub meshes: Vec<Vec<ModelPrimitive>>,
    /// Materials.
    pub materials: Vec<ModelMaterial>,
    /// Decoded textures.
    pub textures: Vec<Texture>,
    /// The nodes of the chosen scene, parents before children.
    pub nodes: Vec<ModelNode>,
    /// The file's skins, in file order.
    pub skins: Vec<ModelSkin>,
    /// The file's animations, in file order ([`animation`](radiant_scene::animation)); their
    /// channels name nodes by their index in the file.
    pub animations: Vec<AnimationClip>,
    /// What was skipped or repaired, one line each.
    pub warnings: Vec<String>,
    /// Every other file the model was read from (external buffers and images).
    pub dependencies: Vec<PathBuf>,
}

impl Model {
    /// Imports the default scene of `path` (or scene `scene`), reading only files in the
    /// model's own folder and below. See [`load_in`](Self::load_in).
    pub fn load(path: &Path, scene: Option<usize>) -> Result<Model, GltfError> {
        Self::load_in(
            path,
            scene,
            &AssetRoots::new(path.parent().unwrap_or(Path::new("."))),
        )
    }

    /// Imports the default scene of `path` (or scene `scene`), refusing every file outside
    /// `roots`: the model itself, its buffers and its images (see [`paths`](crate::paths)).
    pub fn load_in(
        path: &Path,
        scene: Option<usize>,
        roots: &AssetRoots,
    ) -> Result<Model, GltfError> {
        let mut file = GltfFile::open_in(path, roots)?;
        let err = |jp: Option<String>, cause: String| GltfError {
            file: path.to_path_buf(),
            json_path: jp,
            cause,
            unreadable: None,
        };
        for ext in file.document.extensions_required() {
            if !SUPPORTED_EXTENSIONS.contains(&ext) {
                return Err(err(
                    Some("extensionsRequired".into()),
                    format!(
                        "requires the extension {ext}, which radiant does not support (supported: {})",
                        SUPPORTED_EXTENSIONS.join(", ")
                    ),
                ));
            }
        }
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let mut dependencies: Vec<PathBuf> = file.dependencies.clone();

        // Textures, decoded once per (image, colour space) they are used with.
        let document = file.document.clone();
        let mut textures: Vec<Texture> = Vec::new();
        let mut texture_index: HashMap<(usize, bool), usize> = HashMap::new();
        let mut warnings = Vec::new();
        let mut texture_ref = |info: Option<TexInfo<'_>>,
                               srgb: bool,
                               jp: String,
                               file: &GltfFile,
                               dependencies: &mut Vec<PathBuf>,
                               warnings: &mut Vec<String>|
         -> Result<Option<TextureRef>, GltfError> {
            let Some((tex, tex_coord, transform)) = info else {
                return Ok(None);
            };
            // A texture without a source is valid glTF (the parser warned about it); the
            // crate's `Texture::source` would panic on it.
            if file.document.as_json().textures[tex.index()].source.value()
                >= file.document.as_json().images.len()
            {
                return Ok(None);
            }
            let image = tex.source();
            let key = (image.index(), srgb);
            if let Some(&i) = texture_index.get(&key) {
                return Ok(Some(TextureRef {
                    texture: i,
                    tex_coord,
                    transform,
                }));
            }
            // `Image::source` unwraps these two, so they are checked first.
            let json = &file.document.as_json().images[image.index()];
            if json.buffer_view.is_some() && json.mime_type.is_none() {
                return Err(err(
                    Some(format!("images[{}]", image.index())),
                    "is stored in a buffer view but has no mimeType".into(),
                ));
            }
            if json.buffer_view.is_none() && json.uri.is_none() {
                return Err(err(
                    Some(format!("images[{}]", image.index())),
                    "has neither a uri nor a bufferView".into(),
                ));
            }
            let bytes = match image.source() {
                gltf::image::Source::View { view, .. } => {
                    let data = &file.buffers[view.buffer().index()];
                    let end = view.offset() + view.length();
                    if end > data.len() {
                        return Err(err(
                            Some(format!("images[{}]", image.index())),
                            "its buffer view is out of bounds".into(),
                        ));
                    }
                    data[view.offset()..end].to_vec()
                }
                gltf::image::Source::Uri { uri, .. } => {
                    let (bytes, path) = read_uri(&file.roots, &base, uri).map_err(|e| {
                        e.at(&file.path, Some(format!("images[{}]", image.index())))
                    })?;
                    dependencies.extend(path);
                    bytes
                }
            };
            let s = tex.sampler();
            let wrap = |w: gltf::texture::WrappingMode| match w {
                gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
                gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
                gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
            };
            use gltf::texture::{MagFilter, MinFilter};
            let sampler = Sampler {
                wrap_u: wrap(s.wrap_s()),
                wrap_v: wrap(s.wrap_t()),
                mag: match s.mag_filter() {
                    Some(MagFilter::Nearest) => Filter::Nearest,
                    _ => Filter::Linear,
                },
                min: match s.min_filter() {
                    Some(
                        MinFilter::Nearest
                        | MinFilter::NearestMipmapNearest
                        | MinFilter::NearestMipmapLinear,
                    ) => Filter::Nearest,
                    _ => Filter::Linear,
                },
                mipmaps: !matches!(s.min_filter(), Some(MinFilter::Nearest | MinFilter::Linear)),
            };
            let color_space = if srgb {
                ColorSpace::Srgb
            } else {
                ColorSpace::Linear
            };
            match decode_texture(&bytes, color_space, sampler) {
                Ok(t) => {
                    textures.push(t);
                    texture_index.insert(key, textures.len() - 1);
                    Ok(Some(TextureRef {
                        texture: textures.len() - 1,
                        tex_coord,
                        transform,
                    }))
                }
                Err(e) => {
                    warnings.push(format!(
                        "{jp}: image {} could not be decoded ({e}); the texture is left out",
                        image.index()
                    ));
                    let _ = jp;
                    Ok(None)
                }
            }
        };

        // First every material's textures (decoding them), then the factors.
        let mut material_textures = Vec::new();
        for m in document.materials() {
            let jp = format!("materials[{}]", m.index().unwrap_or(0));
            let pbr = m.pbr_metallic_roughness();
            material_textures.push(MaterialTextures {
                base_color: texture_ref(
                    info_of(pbr.base_color_texture()),
                    true,
                    jp.clone(),
                    &file,
                    &mut dependencies,
                    &mut warnings,
                )?,
                metallic_roughness: texture_ref(
                    info_of(pbr.metallic_roughness_texture()),
                    false,
                    jp.clone(),
                    &file,
                    &mut dependencies,
                    &mut warnings,
                )?,
                normal: texture_ref(
                    m.normal_texture().map(|n| {
                        let t = json_transform(n.extension_value("KHR_texture_transform"));
                        (n.texture(), n.tex_coord(), t)
                    }),
                    false,
                    jp.clone(),
                    &file,
                    &mut dependencies,
                    &mut warnings,
                )?,
                occlusion: texture_ref(
                    m.occlusion_texture().map(|n| {
                        let t = json_transform(n.extension_value("KHR_texture_transform"));
                        (n.texture(), n.tex_coord(), t)
                    }),
                    false,
                    jp.clone(),
                    &file,
                    &mut dependencies,
                    &mut warnings,
                )?,
                emissive: texture_ref(
                    info_of(m.emissive_texture()),
                    true,
                    jp.clone(),
                    &file,
                    &mut dependencies,
                    &mut warnings,
                )?,
            });
        }
        let mut materials = Vec::new();
        for (m, mut textures) in document.materials().zip(material_textures) {
            let jp = format!("materials[{}]", m.index().unwrap_or(0));
            let pbr = m.pbr_metallic_roughness();
            // The base-colour, metallic-roughness and emissive textures are sampled by every
            // pass; the factors alone go into the material.
            let base = Vec3::from_slice(&pbr.base_color_factor()[..3]).max(Vec3::ZERO);
            let (metallic, roughness) = (
                pbr.metallic_factor().clamp(0.0, 1.0),
                pbr.roughness_factor().clamp(0.0, 1.0),
            );
            let (specular, specular_color) = match m.specular() {
                Some(s) => (s.specular_factor(), Vec3::from(s.specular_color_factor())),
                None => (1.0, Vec3::ONE),
            };
            let emission = Vec3::from(m.emissive_factor()) * m.emissive_strength().unwrap_or(1.0);
            let transmission = m
                .transmission()
                .map_or(0.0, |t| t.transmission_factor())
                .clamp(0.0, 1.0);
            let ior = m.ior().unwrap_or(1.5).max(1e-3);
            let base = base * (1.0 - transmission);
            let f0 = (specular_color * specular * dielectric_f0(ior)).lerp(base, metallic);
            let mut material = Material {
                brdf: Brdf::Gltf(MetallicRoughness {
                    metallic,
                    roughness,
                    specular: specular.clamp(0.0, 1.0),
                    specular_color: specular_color.max(Vec3::ZERO),
                }),
                ka: base * (1.0 - metallic) + f0,
                kd: base,
                emission,
                kt: Vec3::splat(transmission),
                ior,
                double_sided: m.double_sided(),
                alpha: pbr.base_color_factor()[3].clamp(0.0, 1.0),
                alpha_mode: match m.alpha_mode() {
                    gltf::material::AlphaMode::Mask => AlphaMode::Mask {
                        cutoff: m.alpha_cutoff().filter(|c| c.is_finite()).unwrap_or(0.5),
                    },
                    gltf::material::AlphaMode::Blend => AlphaMode::Blend,
                    gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
                },
                // Texture indices become handles when the asset server stores the model
                // (`ModelMaterial::textures` keeps them until then); the factors are kept.
                maps: MaterialMaps {
                    normal_scale: m.normal_texture().map_or(1.0, |n| n.scale()),
                    occlusion_strength: m
                        .occlusion_texture()
                        .map_or(1.0, |o| o.strength().clamp(0.0, 1.0)),
                    ..Default::default()
                },
                ..Material::default()
            };
            let shading = if m.unlit() {
                // Unlit shading shows the emission: the base colour, with its texture.
                material.emission = base;
                textures.emissive = textures.base_color.clone();
                Shading::Unlit
            } else if transmission > 0.0 {
                Shading::RayTraced
            } else {
                Shading::Phong
            };
            if material.validate().is_err() {
                warnings.push(format!(
                    "{jp}: parameters out of range; the default material is used"
                ));
                material = Material::default();
            }
            materials.push(ModelMaterial {
                name: m.name().map(str::to_string),
                material,
                shading,
                textures,
            });
        }

        let mut meshes = Vec::new();
        for mesh in document.meshes() {
            let mut prims = Vec::new();
            for p in mesh.primitives() {
                if let Some(m) = file.read_primitive(mesh.index(), p.index())? {
                    let influences = file
                        .read_influences(mesh.index(), p.index(), m.positions.len())?
                        .map(Arc::new);
                    let targets = file
                        .read_morph_targets(mesh.index(), p.index(), m.positions.len())?
                        .map(Arc::new);
                    prims.push(ModelPrimitive {
                        mesh: m,
                        material: p.material().index(),
                        influences,
                        targets,
                    });
                }
            }
            meshes.push(prims);
        }

        // The chosen scene's nodes, parents first.
        let scene = match scene {
            Some(i) => Some(
                document
                    .scenes()
                    .nth(i)
                    .ok_or_else(|| err(Some(format!("scenes[{i}]")), "no such scene".into()))?,
            ),
            None => document
                .default_scene()
                .or_else(|| document.scenes().next()),
        };
        if scene.is_none() {
            warnings.push("the file has no scene, so nothing is placed (its meshes and materials are still imported)".into());
        }
        let mut nodes = Vec::new();
        let mut stack: Vec<(gltf::Node<'_>, Option<usize>, usize)> = scene
            .iter()
            .flat_map(|s| s.nodes())
            .map(|n| (n, None, 0))
            .collect();
        stack.reverse();
        let limit = document.nodes().len() + 1;
        while let Some((node, parent, depth)) = stack.pop() {
            if depth > limit {
                return Err(err(
                    Some(format!("nodes[{}]", node.index())),
                    "the node hierarchy has a cycle".into(),
                ));
            }
            let transform = match node.transform() {
                gltf::scene::Transform::Decomposed {
                    translation,
                    rotation,
                    scale,
                } => Transform {
                    translation: Vec3::from(translation),
                    rotation: Quat::from_array(rotation).normalize(),
                    scale: Vec3::from(scale),
                },
                gltf::scene::Transform::Matrix { matrix } => {
                    Transform::from_matrix(glam::Mat4::from_cols_array_2d(&matrix))
                }
            };
            if !(transform.translation.is_finite()
                && transform.rotation.is_finite()
                && transform.scale.is_finite())
            {
                return Err(err(
                    Some(format!("nodes[{}]", node.index())),
                    "its transform is not finite".into(),
                ));
            }
            let camera = node.camera().map(|c| match c.projection() {
                gltf::camera::Projection::Perspective(p) => Camera {
                    projection: Projection::Perspective {
                        yfov: p.yfov().clamp(1e-3, 3.1),
                        near: p.znear().max(1e-4),
                        far: p.zfar().filter(|f| *f > p.znear()).unwrap_or(f32::INFINITY),
                    },
                    aspect: p.aspect_ratio().filter(|a| *a > 0.0),
                },
                gltf::camera::Projection::Orthographic(o) => Camera {
                    projection: Projection::Orthographic {
                        height: (2.0 * o.ymag()).abs().max(1e-4),
                        near: o.znear(),
                        far: o.zfar().max(o.znear() + 1e-4),
                    },
                    aspect: (o.ymag() != 0.0).then(|| (o.xmag() / o.ymag()).abs()),
                },
            });
            let light = node.light().map(|l| {
                let color = Vec3::from(l.color()) * l.intensity().max(0.0);
                let range = l.range().filter(|r| *r > 0.0);
                match l.kind() {
                    gltf::khr_lights_punctual::Kind::Point => LightKind::Point(PointLight {
                        intensity: color,
                        falloff: Falloff::InverseSquare,
                        range,
                    }),
                    gltf::khr_lights_punctual::Kind::Spot {
                        inner_cone_angle,
                        outer_cone_angle,
                    } => {
                        let outer = outer_cone_angle.clamp(0.0, std::f32::consts::FRAC_PI_2);
                        LightKind::Spot(SpotLight {
                            intensity: color,
                            falloff: Falloff::InverseSquare,
                            range,
                            direction: Vec3::NEG_Z,
                            angle: outer,
                            exponent: 0.0,
                            soft_edge: (outer - inner_cone_angle.clamp(0.0, outer)).max(0.0),
                        })
                    }
                    gltf::khr_lights_punctual::Kind::Directional => {
                        LightKind::Directional(DirectionalLight::new(color, Vec3::NEG_Z))
                    }
                }
            });
            let index = nodes.len();
            nodes.push(ModelNode {
                index: node.index(),
                name: node.name().map(str::to_string),
                transform,
                parent,
                mesh: node.mesh().map(|m| m.index()),
                camera,
                light,
                skin: node.skin().map(|s| s.index()),
                weights: node
                    .weights()
                    .or_else(|| node.mesh().and_then(|m| m.weights()))
                    .map(|w| {
                        w.iter()
                            .map(|x| if x.is_finite() { *x } else { 0.0 })
                            .collect()
                    }),
            });
            for child in node.children().collect::<Vec<_>>().into_iter().rev() {
                stack.push((child, Some(index), depth + 1));
            }
        }
        let animations = file.read_animations(&mut warnings)?;
        let skins = file.read_skins()?;
        check_joints(&nodes, &meshes, &skins).map_err(|(jp, cause)| GltfError {
            file: path.to_path_buf(),
            json_path: Some(jp),
            cause,
            unreadable: None,
        })?;
        warnings.append(&mut file.warnings);
        dependencies.sort();
        dependencies.dedup();
        Ok(Model {
            source: path.to_path_buf(),
            meshes,
            materials,
            textures,
            nodes,
            skins,
            animations,
            warnings,
            dependencies,
        })
    }

    /// The number of triangles in the meshes the scene's nodes use.
    pub fn triangle_count(&self) -> usize {
        self.nodes
            .iter()
            .filter_map(|n| n.mesh)
            .map(|m| {
                self.meshes.get(m).map_or(0, |p| {
                    p.iter().map(|p| p.mesh.triangle_count()).sum::<usize>()
                })
            })
            .sum()
    }
}

type TexInfo<'a> = (gltf::Texture<'a>, u32, Option<([f32; 2], f32, [f32; 2])>);

/// `KHR_texture_transform` from its JSON, for the normal and occlusion textures (whose
/// `gltf` crate types do not parse it): offset, rotation and scale, each defaulted as the
/// extension says.
fn json_transform(v: Option<&gltf::json::Value>) -> Option<([f32; 2], f32, [f32; 2])> {
    let v = v?;
    let pair = |key: &str, default: [f32; 2]| {
        v.get(key)
            .and_then(|a| a.as_array())
            .and_then(|a| Some([a.first()?.as_f64()? as f32, a.get(1)?.as_f64()? as f32]))
            .filter(|p| p.iter().all(|x| x.is_finite()))
            .unwrap_or(default)
    };
    let rotation = v
        .get("rotation")
        .and_then(gltf::json::Value::as_f64)
        .map(|r| r as f32)
        .filter(|r| r.is_finite())
        .unwrap_or(0.0);
    Some((
        pair("offset", [0.0, 0.0]),
        rotation,
        pair("scale", [1.0, 1.0]),
    ))
}

fn info_of(i: Option<gltf::texture::Info<'_>>) -> Option<TexInfo<'_>> {
    i.map(|i| {
        let t = i
            .texture_transform()
            .map(|t| (t.offset(), t.rotation(), t.scale()));
        (i.texture(), i.tex_coord(), t)
    })
}

/// Every skinned node's mesh names only joints its skin has.
fn check_joints(
    nodes: &[ModelNode],
    meshes: &[Vec<ModelPrimitive>],
    skins: &[ModelSkin],
) -> Result<(), (String, String)> {
    for node in nodes {
        let (Some(s), Some(m)) = (node.skin, node.mesh) else {
            continue;
        };
        let Some(skin) = skins.get(s) else {
            return Err((
                format!("nodes[{}]", node.index),
                format!("its skin {s} does not exist"),
            ));
        };
        for (p, prim) in meshes.get(m).into_iter().flatten().enumerate() {
            if let Some(j) = prim.influences.as_ref().and_then(|i| i.max_joint())
                && j as usize >= skin.joints.len()
            {
                return Err((
                    format!("meshes[{m}].primitives[{p}]"),
                    format!(
                        "names joint {j}, but skins[{s}] (of nodes[{}]) has {} joints",
                        node.index,
                        skin.joints.len()
                    ),
                ));
            }
        }
    }
    Ok(())
}
