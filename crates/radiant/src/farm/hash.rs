//! The scene's content hash: what a merge compares so that parts rendered from different
//! scenes (a file edited between two tasks, a node with another copy) are not put together.

use std::collections::HashMap;

use hecs::{Entity, World};
use radiant_assets::AssetStore;
use radiant_scene::{Camera, DrawList, GatherOptions, GlobalTransform, Handle, Mesh, Texture};

/// FNV-1a over 64-bit words (and the bytes of a tail): fixed for all time and every machine,
/// unlike the standard library's hasher, whose output may change between Rust releases.
struct Fnv(u64);

impl Fnv {
    const PRIME: u64 = 0x0000_0100_0000_01b3;

    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    fn bytes(&mut self, b: &[u8]) {
        let mut words = b.chunks_exact(8);
        for w in &mut words {
            self.0 ^= u64::from_le_bytes(w.try_into().expect("8 bytes"));
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
        for &x in words.remainder() {
            self.0 ^= x as u64;
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
        // The length, so that a run of zeros cannot be moved between fields.
        self.0 ^= b.len() as u64;
        self.0 = self.0.wrapping_mul(Self::PRIME);
    }

    /// `f`'s bits two at a time as words, without a copy of them (a model's textures are
    /// hundreds of megabytes), then the count.
    fn floats(&mut self, f: impl IntoIterator<Item = f32>) {
        let mut n = 0u64;
        let mut it = f.into_iter();
        while let Some(a) = it.next() {
            let b = it.next();
            n += 1 + b.is_some() as u64;
            self.0 ^= a.to_bits() as u64 | (b.map_or(0, f32::to_bits) as u64) << 32;
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
        self.word(n);
    }

    fn text(&mut self, s: &str) {
        self.bytes(s.as_bytes());
    }

    fn word(&mut self, w: u64) {
        self.bytes(&w.to_le_bytes());
    }
}

/// `s` without the handles and entity ids its Debug form names (`Handle<Mesh>(3v0)`,
/// `8v1`): they number assets and entities in the order a load finished, which differs
/// between two loads of the same scene; the contents they name are hashed instead.
fn without_ids(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(i) = rest.find("Handle<") {
        out.push_str(&rest[..i]);
        rest = &rest[i..];
        rest = rest.find(')').map_or("", |j| &rest[j + 1..]);
    }
    out.push_str(rest);
    out
}

/// A hash of what a frame of `world` from `camera` shows: each drawn entity's transform,
/// shading, material and the contents of the mesh, textures and measured table it uses;
/// the hair; the lights and the environment image; the camera. Asset handles and entity ids
/// are left out (two loads of one scene may number them differently), their contents are
/// not; the entities are hashed as a set. The same scene loaded on two machines hashes the
/// same, and an edit to any file it reads changes it (with 2⁻⁶⁴ odds of a collision).
pub fn content_hash(world: &World, store: &AssetStore, camera: Entity) -> u64 {
    let list = DrawList::of(world, store, GatherOptions::default());
    let mut meshes: HashMap<Handle<Mesh>, u64> = HashMap::new();
    let mut textures: HashMap<Handle<Texture>, u64> = HashMap::new();
    let mut mesh_hash = |h: Handle<Mesh>| {
        *meshes.entry(h).or_insert_with(|| {
            let mut f = Fnv::new();
            if let Some(m) = store.meshes.get(h) {
                f.floats(m.positions.iter().flat_map(|p| p.to_array()));
                f.floats(m.normals.iter().flat_map(|p| p.to_array()));
                f.floats(m.uvs.iter().chain(&m.uvs1).flat_map(|p| p.to_array()));
                f.floats(m.colors.iter().flat_map(|p| p.to_array()));
                f.floats(m.tangents.iter().flatten().flat_map(|p| p.to_array()));
                f.floats(m.indices.iter().map(|&i| f32::from_bits(i)));
                f.text(&format!("{:?}", m.topology));
            }
            f.0
        })
    };
    let mut texture_hash = |h: Handle<Texture>| {
        *textures.entry(h).or_insert_with(|| {
            let mut f = Fnv::new();
            if let Some(t) = store.textures.get(h) {
                f.text(&format!(
                    "{}×{} {:?} {:?}",
                    t.width, t.height, t.color_space, t.sampler
                ));
                f.floats(t.texels.iter().flatten().copied());
            }
            f.0
        })
    };
    let mut items: Vec<u64> = list
        .visible()
        .map(|item| {
            let mut f = Fnv::new();
            let m = &item.material;
            f.text(&without_ids(&format!(
                "{:?} {:?} {:?} {:?} {} {} {:?}",
                item.shading, m, item.sphere, item.transform, item.casts, item.receives, item.pose
            )));
            f.word(item.mesh.map_or(0, &mut mesh_hash));
            for slot in [
                m.maps.base_color,
                m.maps.metallic_roughness,
                m.maps.normal,
                m.maps.occlusion,
                m.maps.emissive,
            ]
            .into_iter()
            .flatten()
            {
                f.word(texture_hash(slot.texture));
            }
            if let Some(table) = m.measured_table().and_then(|t| store.measured.get(t)) {
                f.text(&format!("{:?}", table.dims()));
                f.floats(table.values().iter().flatten().copied());
            }
            f.0
        })
        .collect();
    items.sort_unstable();
    let mut h = Fnv::new();
    for i in items {
        h.word(i);
    }
    let mut hair: Vec<String> = list
        .hair
        .iter()
        .filter(|d| d.visible)
        .map(|d| {
            let strands = store
                .strands
                .get(d.hair.strands)
                .map(|s| format!("{s:?}"))
                .unwrap_or_default();
            let mut f = Fnv::new();
            f.text(&strands);
            without_ids(&format!("{:?} {:?} {:x}", d.hair, d.transform, f.0))
        })
        .collect();
    hair.sort();
    for s in hair {
        h.text(&s);
    }
    h.text(&without_ids(&format!("{:?}", list.lights)));
    if let Some(e) = list.lights.environment {
        h.word(texture_hash(e.map));
    }
    if let (Ok(c), Ok(g)) = (
        world.get::<&Camera>(camera),
        world.get::<&GlobalTransform>(camera),
    ) {
        h.text(&format!("{:?} {:?}", *c, *g));
    }
    h.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_left_out() {
        assert_eq!(
            without_ids("a Handle<Mesh>(3v0) b Some(Handle<Texture>(12v4)), c"),
            "a  b Some(), c"
        );
    }
}
