//! The scene's content hash: what a merge compares so that parts rendered from different
//! scenes (a file edited between two tasks, a node with another copy) are not put together.

use hecs::{Entity, World};
use radiant_assets::AssetStore;
use radiant_scene::{Camera, DrawList, GatherOptions, GlobalTransform};

/// FNV-1a over 64-bit words (and the bytes of a tail): fixed for all time and every machine,
/// unlike the standard library's hasher, whose output may change between Rust releases.
struct Fnv(u64);

impl Fnv {
    const PRIME: u64 = 0x0000_0100_0000_01b3;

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

    fn floats(&mut self, f: impl IntoIterator<Item = f32>) {
        let bytes: Vec<u8> = f.into_iter().flat_map(f32::to_le_bytes).collect();
        self.bytes(&bytes);
    }

    fn text(&mut self, s: &str) {
        self.bytes(s.as_bytes());
    }
}

/// A hash of everything in `world` and `store` that a frame from `camera` shows: the drawn
/// entities (transforms, meshes, materials, shading), the lights and the environment, the
/// camera, and the contents of every mesh, texture, material and measured table in the store.
/// The same scene loaded on two machines hashes the same; any edit to a file it reads
/// changes it (with 2⁻⁶⁴ odds of a collision).
pub fn content_hash(world: &World, store: &AssetStore, camera: Entity) -> u64 {
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    let list = DrawList::of(world, store, GatherOptions::default());
    // Debug forms print every f32 so that it reads back exactly, and the list is in the
    // world's order, which loading fixes.
    for item in list.visible() {
        h.text(&format!("{item:?}"));
    }
    h.text(&format!("{:?}", list.lights));
    for hair in &list.hair {
        h.text(&format!("{hair:?}"));
    }
    if let (Ok(c), Ok(g)) = (
        world.get::<&Camera>(camera),
        world.get::<&GlobalTransform>(camera),
    ) {
        h.text(&format!("{:?} {:?}", *c, *g));
    }
    for (handle, m) in store.meshes.iter() {
        h.text(&format!("mesh {}", handle.index()));
        h.floats(m.positions.iter().flat_map(|p| p.to_array()));
        h.floats(m.normals.iter().flat_map(|p| p.to_array()));
        h.floats(m.uvs.iter().chain(&m.uvs1).flat_map(|p| p.to_array()));
        h.floats(m.colors.iter().flat_map(|p| p.to_array()));
        h.floats(m.tangents.iter().flatten().flat_map(|p| p.to_array()));
        let idx: Vec<u8> = m.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        h.bytes(&idx);
        h.text(&format!("{:?}", m.topology));
    }
    for (handle, t) in store.textures.iter() {
        h.text(&format!(
            "texture {} {}×{} {:?} {:?}",
            handle.index(),
            t.width,
            t.height,
            t.color_space,
            t.sampler
        ));
        h.floats(t.texels.iter().flatten().copied());
    }
    for (handle, m) in store.materials.iter() {
        h.text(&format!("material {} {m:?}", handle.index()));
    }
    for (handle, m) in store.measured.iter() {
        h.text(&format!("measured {} {:?}", handle.index(), m.dims()));
        h.floats(m.values().iter().flatten().copied());
    }
    h.0
}
