//! Stage 3, *queue*: for one view, the draw items it can see, culled on their bounding
//! spheres and grouped into instanced draws by pipeline and mesh; blended items are drawn one
//! by one, sorted back to front, after the rest.

use std::collections::{BTreeMap, HashMap};
use std::ops::Range;

use radiant_scene::{Handle, Mesh, Topology};

use crate::extract::{DrawItem, Hidden, View};
use crate::layout::InstanceData;
use crate::maps::MapsKey;
use crate::passes::{Coverage, PipelineBrdf, RasterModel};
use crate::prepare::MeshCache;
use crate::renderer::FlatStage;
use crate::stats::SkipReason;

/// What a draw's pipeline is made for, apart from the target's sample count.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(crate) struct DrawKey {
    pub model: RasterModel,
    pub brdf: PipelineBrdf,
    /// Clockwise front faces, for instances whose transform has a negative determinant.
    pub mirrored: bool,
    /// Flat only: the face colour is computed per covered pixel rather than per corner.
    pub flat_per_pixel: bool,
    /// Triangles, lines or points (the last two always in the unlit model).
    pub topology: Topology,
    /// Not culled, and lit from behind with the normal reversed.
    pub double_sided: bool,
    /// How the materials' alpha is used.
    pub coverage: Coverage,
    /// The frame has shadow maps: the pipeline looks them up (the WGSL's `SHADOWED`).
    pub shadowed: bool,
}

/// One instanced draw: every instance of one mesh with one key.
pub(crate) struct Draw {
    pub key: DrawKey,
    pub mesh: Handle<Mesh>,
    /// The base-colour texture its group 1 binds.
    pub maps: Option<MapsKey>,
    /// The instances' range in the frame's instance buffer.
    pub instances: Range<u32>,
}

/// How a model's entities fared in one view.
#[derive(Default, Clone, Copy)]
pub(crate) struct ModelCount {
    pub drawn: usize,
    pub culled: usize,
}

/// One view's draws: the opaque (and cut-out) ones in key order, so each model's draws are
/// consecutive, and the blended ones, one instance each, back to front.
pub(crate) struct ViewQueue {
    pub draws: Vec<Draw>,
    pub blended: Vec<Draw>,
    pub counts: HashMap<RasterModel, ModelCount>,
}

/// One render pass of a view: a model's opaque draws, or a run of consecutive blended draws
/// of one model.
pub(crate) struct PassPlan<'q> {
    pub model: RasterModel,
    pub blended: bool,
    pub draws: Vec<&'q Draw>,
}

impl ViewQueue {
    /// The view's passes in order: each model with opaque draws, in the fixed model order,
    /// then the blended draws back to front, a pass for each run of one model.
    pub(crate) fn passes(&self) -> Vec<PassPlan<'_>> {
        let mut out: Vec<PassPlan<'_>> = RasterModel::ALL
            .into_iter()
            .map(|model| PassPlan {
                model,
                blended: false,
                draws: self.draws.iter().filter(|d| d.key.model == model).collect(),
            })
            .filter(|p| !p.draws.is_empty())
            .collect();
        for d in &self.blended {
            match out.last_mut() {
                Some(p) if p.blended && p.model == d.key.model => p.draws.push(d),
                _ => out.push(PassPlan {
                    model: d.key.model,
                    blended: true,
                    draws: vec![d],
                }),
            }
        }
        out
    }

    /// Each model with nothing to draw in this view, and why.
    pub(crate) fn skipped(&self, hidden: &Hidden) -> Vec<(RasterModel, SkipReason)> {
        RasterModel::ALL
            .into_iter()
            .filter_map(|m| {
                let c = self.counts.get(&m).copied().unwrap_or_default();
                let reason = if c.drawn > 0 {
                    return None;
                } else if c.culled > 0 {
                    SkipReason::AllCulled
                } else if hidden.get(&m).is_some_and(|&n| n > 0) {
                    SkipReason::AllHidden
                } else {
                    SkipReason::NoEntities
                };
                Some((m, reason))
            })
            .collect()
    }

    /// Entities this view culled.
    pub(crate) fn culled(&self) -> usize {
        self.counts.values().map(|c| c.culled).sum()
    }

    /// Entities this view draws.
    pub(crate) fn drawn(&self) -> usize {
        self.counts.values().map(|c| c.drawn).sum()
    }
}

/// Queues what `view` sees of `items`, appending their instances to `instances`. Items whose
/// mesh is not on the GPU (it failed validation) are left out. `flat` says in which stage the
/// flat draws compute their face colours, unless the frame has shadow maps (`shadowed`): then
/// they are always computed per pixel.
pub(crate) fn queue(
    view: &View,
    items: &[DrawItem],
    meshes: &MeshCache,
    flat: FlatStage,
    shadowed: bool,
    instances: &mut Vec<InstanceData>,
) -> ViewQueue {
    /// One draw's instances, and the pixels they are estimated to cover.
    #[derive(Default)]
    struct Group {
        instances: Vec<InstanceData>,
        pixels: f32,
    }
    let mut groups: BTreeMap<(DrawKey, Handle<Mesh>, Option<MapsKey>), Group> = BTreeMap::new();
    // Blended items are drawn one by one, sorted by their distance from the eye.
    let mut blended: Vec<(f32, Draw, InstanceData)> = Vec::new();
    let mut counts: HashMap<RasterModel, ModelCount> = HashMap::new();
    for item in items {
        let Some(gpu) = meshes.ready(item.mesh) else {
            continue;
        };
        // Lines and points have no surface to light: they are drawn unlit, in their base
        // colour, whatever the entity's shading model.
        let model = match gpu.topology {
            Topology::Triangles => item.model,
            Topology::Lines | Topology::Points => RasterModel::Unlit,
        };
        let count = counts.entry(model).or_default();
        let sphere = gpu.sphere.transformed(&item.transform.0);
        if !view.frustum.intersects_sphere(sphere.center, sphere.radius) {
            count.culled += 1;
            continue;
        }
        count.drawn += 1;
        let key = DrawKey {
            model,
            brdf: model.pipeline_brdf(item.brdf),
            mirrored: item.transform.flips_winding(),
            flat_per_pixel: false,
            topology: gpu.topology,
            double_sided: item.double_sided,
            coverage: item.coverage,
            shadowed,
        };
        if item.coverage == Coverage::Blended {
            let instance =
                InstanceData::new(&item.transform, item.material).receiving(item.receives);
            let draw = Draw {
                key,
                mesh: item.mesh,
                maps: item.maps,
                instances: 0..0,
            };
            blended.push((view.distance(sphere.center), draw, instance));
            continue;
        }
        let group = groups.entry((key, item.mesh, item.maps)).or_default();
        if model == RasterModel::Flat {
            group.pixels += view.pixels_covered(sphere.center, sphere.radius);
        }
        group
            .instances
            .push(InstanceData::new(&item.transform, item.material).receiving(item.receives));
    }
    let draws = groups
        .into_iter()
        .map(|((mut key, mesh, maps), group)| {
            key.shadowed = shadowed;
            if key.model == RasterModel::Flat {
                // In the vertex stage, a draw evaluates about once a flat vertex (an indexed
                // draw reuses shared corners) an instance; per pixel, about once a covered
                // pixel.
                let corners = meshes.ready(mesh).map_or(0, |g| g.flat_vertices) as f32
                    * group.instances.len() as f32;
                // With shadow maps, per pixel always: shadows are looked up per fragment.
                key.flat_per_pixel = shadowed
                    || match flat {
                        FlatStage::Auto => group.pixels < corners,
                        FlatStage::Vertex => false,
                        FlatStage::Fragment => true,
                    };
            }
            let first = instances.len() as u32;
            instances.extend(group.instances);
            Draw {
                key,
                mesh,
                maps,
                instances: first..instances.len() as u32,
            }
        })
        .collect();
    // Far to near; equal distances keep the items' order.
    blended.sort_by(|a, b| b.0.total_cmp(&a.0));
    let blended = blended
        .into_iter()
        .map(|(_, draw, instance)| {
            instances.push(instance);
            let at = instances.len() as u32;
            Draw {
                instances: at - 1..at,
                ..draw
            }
        })
        .collect();
    ViewQueue {
        draws,
        blended,
        counts,
    }
}
