//! Stage 1, *extract*: what the world holds, copied into plain frame data (views, lights,
//! materials, draw items), with one camera lookup. Nothing here touches the GPU.

use std::collections::{BTreeMap, HashMap};

use crate::environment::EnvironmentUniform;
use glam::{Mat4, Vec3};
use hecs::{Entity, World};
use radiant_scene::{
    Camera, DrawList, GlobalTransform, Handle, Material, MeasuredBrdf, Mesh, Projection,
    RenderAssets, Shading,
};
use radiant_shading::measured::{GPU_HEADER_WORDS, gpu_words};
use radiant_shading::{AmbientTable, LIGHT_WORDS, pack_light, pack_material_with_table};

use crate::cull::Frustum;
use crate::error::RenderError;
use crate::layout::FrameUniform;
use crate::maps::MapsKey;
use crate::passes::{Coverage, PipelineBrdf, RasterModel};
use crate::renderer::RenderSettings;
use crate::stats::{Invalid, Problem};

/// One view of the scene: where it is seen from and what it sees. The camera's view today; a
/// light's shadow view or another offscreen target is another `View` through the same stages.
#[derive(Clone)]
pub(crate) struct View {
    pub view_proj: Mat4,
    pub eye: Vec3,
    /// Unit vector towards the viewer, for orthographic views.
    pub toward_viewer: Vec3,
    pub orthographic: bool,
    pub frustum: Frustum,
    /// The target's size in pixels.
    pub size: (u32, u32),
    /// A light's view: clip from `world − eye`, made without the eye's translation, so that a
    /// map far from the origin keeps its depth precision (a perspective map's depth is
    /// steep near its light, and a matrix holding the light's large position loses it). The
    /// caster pass and the lit passes' lookups use it; `view_proj`, the same transform, culls.
    pub from_eye: Option<Mat4>,
}

impl View {
    /// The view of `camera` into a `width × height` target.
    pub(crate) fn of_camera(
        world: &World,
        camera: Entity,
        width: u32,
        height: u32,
    ) -> Result<Self, RenderError> {
        let (cam, global) = Camera::placed(world, camera).ok_or(RenderError::NoCamera(camera))?;
        let view_proj =
            cam.projection_matrix(cam.aspect_for(width, height)) * Camera::view_matrix(&global);
        Ok(Self {
            view_proj,
            eye: global.translation(),
            toward_viewer: global.transform_vector(Vec3::Z).normalize_or(Vec3::Z),
            orthographic: matches!(cam.projection, Projection::Orthographic { .. }),
            frustum: Frustum::new(&view_proj),
            size: (width, height),
            from_eye: None,
        })
    }

    /// A light's view of one shadow-map layer from `eye`, `resolution` texels square:
    /// `from_eye` is clip from `world − eye` (see [`View::from_eye`]), `toward_light` the unit
    /// vector back along its direction of view.
    pub(crate) fn of_light(
        from_eye: Mat4,
        eye: Vec3,
        toward_light: Vec3,
        orthographic: bool,
        resolution: u32,
    ) -> Self {
        let view_proj = from_eye * Mat4::from_translation(-eye);
        Self {
            view_proj,
            eye,
            toward_viewer: toward_light,
            orthographic,
            frustum: Frustum::new(&view_proj),
            size: (resolution, resolution),
            from_eye: Some(from_eye),
        }
    }

    /// How far `p` lies from the eye, along the view direction for an orthographic view: what
    /// blended draws are sorted by.
    pub(crate) fn distance(&self, p: Vec3) -> f32 {
        if self.orthographic {
            (self.eye - p).dot(self.toward_viewer)
        } else {
            (p - self.eye).length()
        }
    }

    /// About how many pixels a sphere covers in this view: the area of its projected disc,
    /// at most the whole target (also when the eye is inside or next to it).
    pub(crate) fn pixels_covered(&self, center: Vec3, radius: f32) -> f32 {
        let (w, h) = (self.size.0 as f32, self.size.1 as f32);
        let full = w * h;
        let depth = if self.orthographic {
            1.0
        } else {
            let clip_w = (self.view_proj * center.extend(1.0)).w;
            if clip_w <= radius {
                return full;
            }
            clip_w
        };
        let scale = |row: usize| self.view_proj.row(row).truncate().length() * radius / depth;
        let (rx, ry) = (scale(0) * w * 0.5, scale(1) * h * 0.5);
        let area = std::f32::consts::PI * rx * ry;
        if area.is_finite() {
            area.min(full)
        } else {
            full
        }
    }

    /// The view's uniform, with the frame's light count, ambient radiance and environment.
    pub(crate) fn uniform(&self, lights: &Lights) -> FrameUniform {
        FrameUniform {
            view_proj: self.from_eye.unwrap_or(self.view_proj).to_cols_array(),
            eye: self.eye.to_array(),
            light_count: lights.count,
            ambient: lights.ambient.to_array(),
            orthographic: self.orthographic as u32,
            view_dir: self.toward_viewer.to_array(),
            pad: 0.0,
            inverse_view_proj: self.view_proj.inverse().to_cols_array(),
            environment: lights.environment.params,
            environment_mean: lights.environment.mean,
        }
    }
}

/// The frame's lights, packed as radiant-shading's `RdLight` array.
pub(crate) struct Lights {
    pub count: u32,
    /// The uniform ambient light (the environment image is read from its maps).
    pub ambient: Vec3,
    pub environment: EnvironmentUniform,
    /// At least one light's worth of words (zeros if there is no light): a storage buffer may
    /// not be empty.
    pub words: Vec<f32>,
    /// The lights in world space, in the order of `words`.
    pub set: radiant_scene::LightSet,
}

/// One visible entity to draw: its mesh, how it is drawn and where.
pub(crate) struct DrawItem {
    pub mesh: Handle<Mesh>,
    pub model: RasterModel,
    /// The BRDF its pipeline evaluates (see [`RasterModel::pipeline_brdf`]).
    pub brdf: PipelineBrdf,
    /// Its index in the material buffer.
    pub material: u32,
    /// Its material's maps, if any.
    pub maps: Option<MapsKey>,
    /// Its material is drawn from both sides.
    pub double_sided: bool,
    /// How its material's alpha is used.
    pub coverage: Coverage,
    pub transform: GlobalTransform,
    /// It casts shadows (no [`NotShadowCaster`](radiant_scene::NotShadowCaster)).
    pub casts: bool,
    /// Shadows fall on it (no [`NotShadowReceiver`](radiant_scene::NotShadowReceiver)).
    pub receives: bool,
    /// Its pose, if it is posed: an index into the draw list's
    /// [`poses`](radiant_scene::DrawList::poses). Its `mesh` is then posed from the pose's
    /// rest mesh, not read from the store.
    pub pose: Option<u32>,
}

/// Entities per model that never reach a view: hidden by [`Visible`](radiant_scene::Visible).
pub(crate) type Hidden = HashMap<RasterModel, usize>;

/// The problems met so far, each with its count, for [`FrameStats::invalid`](crate::FrameStats::invalid).
#[derive(Default)]
pub(crate) struct Problems(Vec<Invalid>);

impl Problems {
    pub(crate) fn add(&mut self, problem: Problem) {
        match self.0.iter_mut().find(|i| i.problem == problem) {
            Some(i) => i.entities += 1,
            None => self.0.push(Invalid {
                problem,
                entities: 1,
            }),
        }
    }

    pub(crate) fn into_list(self) -> Vec<Invalid> {
        self.0
    }
}

/// Everything a frame draws, as plain data.
pub(crate) struct FrameData {
    /// The views, the camera's first.
    pub views: Vec<View>,
    pub lights: Lights,
    /// Packed materials: index 0 is [`Material::default`], then the store's, in its order.
    pub material_words: Vec<f32>,
    /// Where the measured tables lie in the shading tables buffer.
    pub tables: TableLayout,
    pub items: Vec<DrawItem>,
    /// Entities the rasteriser does not draw (ray-traced ones left to the tracer) that cast
    /// shadows into the maps; their `model` means nothing.
    pub shadow_only: Vec<DrawItem>,
    /// Each model that some entity asked for, with the entities hidden.
    pub hidden: Hidden,
    /// Entities drawn with a raster stand-in: `(requested, drawn with) → entities` (ray-traced
    /// ones for a caller that does not trace, radiosity ones not baked yet).
    pub substituted: BTreeMap<(Shading, Shading), usize>,
    pub problems: Problems,
}

/// Extracts the frame `camera` sees in a `width × height` target, from the frame's `list`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn extract(
    world: &World,
    list: &DrawList,
    assets: &impl RenderAssets,
    camera: Entity,
    (width, height): (u32, u32),
    settings: &RenderSettings,
    max_table_bytes: u64,
    environment: EnvironmentUniform,
) -> Result<FrameData, RenderError> {
    let views = vec![View::of_camera(world, camera, width, height)?];
    let tables = TableLayout::of(assets, max_table_bytes);
    let (material_words, material_index) = materials(assets, &tables);
    let mut frame = FrameData {
        views,
        lights: lights(&list.lights, environment),
        material_words,
        tables,
        items: Vec::new(),
        shadow_only: Vec::new(),
        hidden: Hidden::new(),
        substituted: BTreeMap::new(),
        problems: Problems::default(),
    };
    for item in &list.items {
        // The rasteriser draws meshes; an entity with only an analytic sphere is the tracers'.
        let Some(shown) = item.shown() else {
            continue;
        };
        if shown.unbaked {
            *frame
                .substituted
                .entry((Shading::Radiosity, Shading::Gouraud))
                .or_default() += 1;
        }
        // An entity the rasteriser leaves out (ray-traced, for a caller that traces it) is
        // not drawn but still casts shadows into the maps.
        let (model, shadow_only) = match frame.raster_model(shown.shading, settings) {
            Some(m) => (m, false),
            None if item.casts => (RasterModel::Phong, true),
            None => continue,
        };
        if !item.visible {
            if !shadow_only {
                *frame.hidden.entry(model).or_default() += 1;
            }
            continue;
        }
        if !shadow_only {
            frame.hidden.entry(model).or_default();
        }
        if !assets.meshes().contains(shown.mesh) {
            frame.problems.add(Problem::MissingMesh(shown.mesh));
            continue;
        }
        let index = match item.material_handle {
            None => 0,
            Some(h) => material_index.get(&h).copied().unwrap_or_else(|| {
                frame.problems.add(Problem::MissingMaterial(h));
                0
            }),
        };
        let m = &item.material;
        if let Some(t) = m.measured_table()
            && frame.tables.offset(t).is_none()
        {
            frame.problems.add(Problem::MissingTable(t));
        }
        // The list's material has the frame's lobe already.
        let brdf = PipelineBrdf::of(m, None);
        let maps = MapsKey::of(m).filter(|k| k.textures().all(|h| assets.textures().contains(h)));
        let list = if shadow_only {
            &mut frame.shadow_only
        } else {
            &mut frame.items
        };
        list.push(DrawItem {
            mesh: shown.mesh,
            model,
            brdf: model.pipeline_brdf(brdf),
            material: index,
            maps,
            // Radiosity solves both sides of every surface (as the tracers see them): its
            // draws cull neither.
            double_sided: m.double_sided || model == RasterModel::Radiosity,
            coverage: Coverage::of(m.alpha_mode),
            transform: item.transform,
            casts: item.casts,
            // A radiosity draw's shadows are in its baked light: it reads no map.
            receives: item.receives && model != RasterModel::Radiosity,
            // A baked radiosity mesh shown instead is not posed.
            pose: item.pose.filter(|_| Some(shown.mesh) == item.mesh),
        });
    }
    Ok(frame)
}

impl FrameData {
    /// The raster model an entity asking for `requested` is drawn with, noting a stand-in;
    /// `None` if the rasteriser leaves it out.
    fn raster_model(
        &mut self,
        requested: Shading,
        settings: &RenderSettings,
    ) -> Option<RasterModel> {
        if let Some(m) = RasterModel::from_shading(requested) {
            return Some(m);
        }
        let m = settings
            .ray_traced_stand_in
            .and_then(RasterModel::from_shading)?;
        *self
            .substituted
            .entry((requested, m.shading()))
            .or_default() += 1;
        Some(m)
    }
}

/// The frame's lights, with the environment's part of the uniform.
fn lights(set: &radiant_scene::LightSet, environment: EnvironmentUniform) -> Lights {
    let set = set.clone();
    let mut words: Vec<f32> = Vec::with_capacity(set.lights.len().max(1) * LIGHT_WORDS);
    for l in &set.lights {
        words.extend_from_slice(&pack_light(l));
    }
    if words.is_empty() {
        words.extend_from_slice(&[0.0; LIGHT_WORDS]);
    }
    Lights {
        count: set.lights.len() as u32,
        ambient: set.ambient,
        environment,
        words,
        set,
    }
}

/// The packed materials and each handle's index among them. A draw's lobe is its pipeline's,
/// so forcing a lobe changes no material bytes.
fn materials(
    assets: &impl RenderAssets,
    tables: &TableLayout,
) -> (Vec<f32>, HashMap<Handle<Material>, u32>) {
    let mut words: Vec<f32> = pack_material_with_table(&Material::default(), 0).to_vec();
    let mut index = HashMap::new();
    for (i, (h, m)) in assets.materials().iter().enumerate() {
        let table = m
            .measured_table()
            .map_or(0, |t| tables.offset(t).unwrap_or(TableLayout::black()));
        words.extend_from_slice(&pack_material_with_table(m, table));
        index.insert(h, i as u32 + 1);
    }
    (words, index)
}

/// Where the measured tables lie in the shading tables buffer (`rd_tables`): radiant-shading's
/// ambient table first, then an all-black table, which a material whose table is missing
/// reads, then every table of the store that fits, each with its generation and first word.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct TableLayout {
    pub tables: Vec<(Handle<MeasuredBrdf>, u64, u32)>,
}

/// The black table: a 2 × 2 × 2 grid of zeros, with a zero albedo curve.
const BLACK_TABLE_WORDS: usize = GPU_HEADER_WORDS + 3 * 8;

impl TableLayout {
    /// The store's tables, as many as fit in `max_bytes` (the device's storage binding limit).
    fn of(assets: &impl RenderAssets, max_bytes: u64) -> Self {
        let mut at = Self::black() as u64 + BLACK_TABLE_WORDS as u64;
        let mut tables = Vec::new();
        for (h, t) in assets.measured().iter() {
            let words = (GPU_HEADER_WORDS + 3 * t.values().len()) as u64;
            if (at + words) * 4 > max_bytes {
                continue;
            }
            tables.push((h, assets.measured().generation(h).unwrap_or(0), at as u32));
            at += words;
        }
        Self { tables }
    }

    /// The black table's first word.
    pub(crate) fn black() -> u32 {
        AmbientTable::get().words().len() as u32
    }

    /// The first word of table `h`, if it is in the buffer.
    pub(crate) fn offset(&self, h: Handle<MeasuredBrdf>) -> Option<u32> {
        self.tables.iter().find(|e| e.0 == h).map(|e| e.2)
    }

    /// The buffer's contents.
    pub(crate) fn words(&self, assets: &impl RenderAssets) -> Vec<f32> {
        let mut w = AmbientTable::get().words().to_vec();
        w.extend([2u32, 2, 2, 0].map(f32::from_bits));
        w.resize(w.len() + BLACK_TABLE_WORDS - 4, 0.0);
        for (h, _, at) in &self.tables {
            debug_assert_eq!(w.len(), *at as usize);
            if let Some(t) = assets.measured().get(*h) {
                w.extend(gpu_words(t));
            }
        }
        w
    }
}
