//! Caching: the casters each layer draws, and the signature that says whether the atlas
//! already holds a layer's map, so that an unchanged map is not rendered again.

use super::*;

/// One instanced caster draw: every instance of one mesh (and, for cut-outs, one set of maps).
pub(crate) struct CasterDraw {
    pub mesh: Handle<Mesh>,
    /// Alpha-tested: a cut-out, or `blended`.
    pub cut_out: bool,
    /// Blended: cast where the coverage is at least one half.
    pub blended: bool,
    pub maps: Option<MapsKey>,
    pub instances: Range<u32>,
}

/// The casters `layer` sees, grouped into instanced draws, their instances appended to
/// `instances`.
pub(crate) fn queue_casters<'i>(
    layer: &View,
    items: impl IntoIterator<Item = &'i DrawItem>,
    meshes: &MeshCache,
    instances: &mut Vec<InstanceData>,
) -> Vec<CasterDraw> {
    use std::collections::BTreeMap;
    type Key = (Handle<Mesh>, bool, bool, Option<MapsKey>);
    let mut groups: BTreeMap<Key, Vec<InstanceData>> = BTreeMap::new();
    for item in items.into_iter().filter(|i| i.casts) {
        let Some(gpu) = meshes.ready(item.mesh) else {
            continue;
        };
        if gpu.topology != radiant_scene::Topology::Triangles {
            continue;
        }
        let s = gpu.sphere.transformed(&item.transform.0);
        if !layer.frustum.intersects_sphere(s.center, s.radius) {
            continue;
        }
        // Blended surfaces cast where their coverage is at least one half (the tracers pass
        // light through by 1 − α).
        let blended = item.coverage == Coverage::Blended;
        let cut_out = blended || item.coverage == Coverage::CutOut;
        let maps = if cut_out { item.maps } else { None };
        groups
            .entry((item.mesh, cut_out, blended, maps))
            .or_default()
            .push(InstanceData::new(&item.transform, item.material));
    }
    groups
        .into_iter()
        .map(|((mesh, cut_out, blended, maps), group)| {
            let first = instances.len() as u32;
            instances.extend(group);
            CasterDraw {
                mesh,
                cut_out,
                blended,
                maps,
                instances: first..instances.len() as u32,
            }
        })
        .collect()
}

/// What each tile of the atlas was last rendered from, as a signature of everything that went
/// into it: a map whose signature is unchanged is not rendered again (its texels are still
/// in the atlas). A new atlas, or a new tiling of it, forgets every tile.
#[derive(Default)]
pub(crate) struct MapCache {
    /// The atlas's generation, tile size and grid that the signatures hold for.
    atlas: (u64, u32, (u32, u32)),
    tiles: Vec<Option<u64>>,
}

impl MapCache {
    /// Whether tile `i` of `atlas` already holds the map of `signature`. If not, it is
    /// recorded as holding it from now on (the caller renders it).
    pub(crate) fn holds(
        &mut self,
        atlas: (u64, u32, (u32, u32)),
        i: usize,
        signature: u64,
    ) -> bool {
        if self.atlas != atlas {
            self.atlas = atlas;
            self.tiles.clear();
        }
        if self.tiles.len() <= i {
            self.tiles.resize(i + 1, None);
        }
        let held = self.tiles[i] == Some(signature);
        self.tiles[i] = Some(signature);
        held
    }

    /// Forgets every tile (after a frame that may not have rendered what it recorded).
    pub(crate) fn forget(&mut self) {
        self.tiles.clear();
    }
}

/// What a caster's depth depends on besides its draw: the meshes' and textures' generations,
/// and the frame's packed materials (cut-outs read their alpha and cutoff).
pub(crate) struct CasterInputs<'a> {
    pub meshes: &'a MeshCache,
    pub texture_generation: &'a dyn Fn(Handle<radiant_scene::Texture>) -> u64,
    /// A hash of the frame's packed materials.
    pub materials: u64,
    pub slope_bias: f32,
    /// The hair's casters' signature ([`HairPass::caster_signature`](crate::hair::HairPass)).
    pub hair: u64,
}

/// A signature of everything one map's depth comes from: the layer's view, and each of its
/// caster draws (mesh and its generation, instances, and for cut-outs the materials and the
/// textures' generations).
pub(crate) fn signature(
    layer: &View,
    draws: &[CasterDraw],
    instances: &[InstanceData],
    inputs: &CasterInputs<'_>,
) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::hash::DefaultHasher::new();
    inputs.hair.hash(&mut h);
    layer
        .view_proj
        .to_cols_array()
        .map(f32::to_bits)
        .hash(&mut h);
    layer
        .from_eye
        .map(|m| m.to_cols_array().map(f32::to_bits))
        .hash(&mut h);
    layer.eye.to_array().map(f32::to_bits).hash(&mut h);
    layer.size.hash(&mut h);
    inputs.slope_bias.to_bits().hash(&mut h);
    for d in draws {
        d.mesh.hash(&mut h);
        inputs
            .meshes
            .ready(d.mesh)
            .map(|m| m.generation)
            .hash(&mut h);
        (d.cut_out, d.blended, d.maps).hash(&mut h);
        let range = d.instances.start as usize..d.instances.end as usize;
        bytemuck::cast_slice::<InstanceData, u8>(&instances[range]).hash(&mut h);
        if d.cut_out {
            inputs.materials.hash(&mut h);
            for t in d.maps.iter().flat_map(MapsKey::textures) {
                (inputs.texture_generation)(t).hash(&mut h);
            }
        }
    }
    h.finish()
}

/// A hash of `words` (the frame's packed materials), by their bits.
pub(crate) fn words_hash(words: &[f32]) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::hash::DefaultHasher::new();
    bytemuck::cast_slice::<f32, u8>(words).hash(&mut h);
    h.finish()
}
