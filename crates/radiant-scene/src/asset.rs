//! Typed, generational handles and the in-memory store they point into.
//!
//! A [`Handle<T>`] is a small copyable key. An [`Assets<T>`] owns the values. Two numbers keep
//! both sides honest:
//!
//! - the handle's **epoch** tells a live slot from a reused one, so a handle to a removed asset
//!   never reads the asset that later took its slot;
//! - the slot's **generation** goes up every time the value is replaced or mutably borrowed, so
//!   a renderer that remembers `(handle, generation)` knows exactly what to upload again.
//!   Generations come from one counter for the whole process, so they never repeat, even
//!   across stores: a renderer shown a second store whose handles coincide with the first's
//!   still sees different generations and uploads again.
//!
//! A handle can be [reserved](Assets::reserve) before its value exists. That is how loading from
//! files works: the application gets the handle at once and the value arrives later, through
//! [`Assets::replace`], without the handle changing.
//!
//! # Example
//!
//! ```
//! use radiant_scene::Assets;
//!
//! let mut names: Assets<String> = Assets::new();
//! let h = names.insert("first".to_string());
//! let g0 = names.generation(h).unwrap();
//! names.replace(h, "second".to_string());
//! assert_eq!(names.get(h).map(String::as_str), Some("second"));
//! assert!(names.generation(h).unwrap() > g0);
//! ```

use std::fmt;
use std::hash::{Hash, Hasher};
use std::marker::PhantomData;
use std::sync::atomic::{AtomicU64, Ordering};

/// The source of every generation number, shared by all stores.
static GENERATIONS: AtomicU64 = AtomicU64::new(1);

/// A typed key into an [`Assets<T>`].
///
/// Handles are `Copy`, compare by value and can be used as hash-map keys. A handle stays valid
/// until its asset is [removed](Assets::remove); after that, every lookup returns `None`, even
/// once the slot is reused.
pub struct Handle<T> {
    index: u32,
    epoch: u32,
    _marker: PhantomData<fn() -> T>,
}

impl<T> Handle<T> {
    fn new(index: u32, epoch: u32) -> Self {
        Self {
            index,
            epoch,
            _marker: PhantomData,
        }
    }

    /// The slot index, dense from 0. Useful as a key into renderer-side arrays.
    pub fn index(self) -> u32 {
        self.index
    }
}

impl<T> Clone for Handle<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Handle<T> {}
impl<T> PartialEq for Handle<T> {
    fn eq(&self, other: &Self) -> bool {
        self.index == other.index && self.epoch == other.epoch
    }
}
impl<T> Eq for Handle<T> {}
impl<T> Hash for Handle<T> {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.index.hash(state);
        self.epoch.hash(state);
    }
}
impl<T> PartialOrd for Handle<T> {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl<T> Ord for Handle<T> {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        (self.index, self.epoch).cmp(&(other.index, other.epoch))
    }
}
impl<T> fmt::Debug for Handle<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let full = std::any::type_name::<T>();
        let short = full.rsplit("::").next().unwrap_or(full);
        write!(f, "Handle<{short}>({}v{})", self.index, self.epoch)
    }
}

struct Slot<T> {
    epoch: u32,
    live: bool,
    generation: u64,
    value: Option<T>,
}

/// An in-memory store of assets of one type, addressed by [`Handle<T>`].
///
/// Every change to a value (through [`replace`](Self::replace), [`get_mut`](Self::get_mut) or
/// [`insert`](Self::insert)) gives its slot a new generation, taken from one counter shared by
/// all stores, so generations never repeat. Renderers compare generations to decide what to
/// upload; see [`generation`](Self::generation).
///
/// When *not* to use `get_mut`: it bumps the generation even if you change nothing, which makes
/// renderers re-upload the asset. Read through [`get`](Self::get) when you only look.
pub struct Assets<T> {
    slots: Vec<Slot<T>>,
    free: Vec<u32>,
}

impl<T> Default for Assets<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: fmt::Debug> fmt::Debug for Assets<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_map().entries(self.iter()).finish()
    }
}

impl<T> Assets<T> {
    /// An empty store.
    pub fn new() -> Self {
        Self {
            slots: Vec::new(),
            free: Vec::new(),
        }
    }

    fn next_generation(&mut self) -> u64 {
        GENERATIONS.fetch_add(1, Ordering::Relaxed)
    }

    fn slot(&self, handle: Handle<T>) -> Option<&Slot<T>> {
        self.slots
            .get(handle.index as usize)
            .filter(|s| s.live && s.epoch == handle.epoch)
    }

    fn slot_mut(&mut self, handle: Handle<T>) -> Option<&mut Slot<T>> {
        self.slots
            .get_mut(handle.index as usize)
            .filter(|s| s.live && s.epoch == handle.epoch)
    }

    /// Allocates a handle with no value yet. [`get`](Self::get) returns `None` until
    /// [`replace`](Self::replace) fills it. This is what file loading uses: the handle exists
    /// before the file has been read.
    ///
    /// # Panics
    ///
    /// If the store would hold more than 2³² slots.
    pub fn reserve(&mut self) -> Handle<T> {
        if let Some(index) = self.free.pop() {
            let slot = &mut self.slots[index as usize];
            slot.epoch = slot.epoch.wrapping_add(1);
            slot.live = true;
            slot.generation = 0;
            slot.value = None;
            Handle::new(index, slot.epoch)
        } else {
            let index =
                u32::try_from(self.slots.len()).expect("more than 2^32 assets in one store");
            self.slots.push(Slot {
                epoch: 0,
                live: true,
                generation: 0,
                value: None,
            });
            Handle::new(index, 0)
        }
    }

    /// Stores a value and returns its new handle.
    pub fn insert(&mut self, value: T) -> Handle<T> {
        let handle = self.reserve();
        self.replace(handle, value);
        handle
    }

    /// Sets the value behind `handle` and gives it a new generation. Returns the previous value,
    /// or `None` if the slot was empty or the handle is stale (in which case nothing is stored).
    pub fn replace(&mut self, handle: Handle<T>, value: T) -> Option<T> {
        let generation = self.next_generation();
        let slot = self.slot_mut(handle)?;
        slot.generation = generation;
        slot.value.replace(value)
    }

    /// The value behind `handle`, if it is live and filled.
    pub fn get(&self, handle: Handle<T>) -> Option<&T> {
        self.slot(handle)?.value.as_ref()
    }

    /// Mutable access to the value behind `handle`. This counts as a change: the generation goes
    /// up whether or not the caller writes.
    pub fn get_mut(&mut self, handle: Handle<T>) -> Option<&mut T> {
        let generation = self.next_generation();
        let slot = self.slot_mut(handle)?;
        if slot.value.is_some() {
            slot.generation = generation;
        }
        slot.value.as_mut()
    }

    /// The generation of the value behind `handle`: 0 for a reserved, still-empty slot, and a
    /// new, larger number after every change. `None` for a stale handle.
    pub fn generation(&self, handle: Handle<T>) -> Option<u64> {
        self.slot(handle).map(|s| s.generation)
    }

    /// Whether `handle` refers to a live slot (filled or only reserved).
    pub fn contains(&self, handle: Handle<T>) -> bool {
        self.slot(handle).is_some()
    }

    /// Removes the asset and frees its slot. Later lookups through `handle` return `None`.
    pub fn remove(&mut self, handle: Handle<T>) -> Option<T> {
        let slot = self.slot_mut(handle)?;
        slot.live = false;
        let value = slot.value.take();
        self.free.push(handle.index);
        value
    }

    /// The number of live slots (filled or reserved).
    pub fn len(&self) -> usize {
        self.slots.len() - self.free.len()
    }

    /// Whether the store holds no live slot.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// All filled values with their handles, in slot order.
    pub fn iter(&self) -> impl Iterator<Item = (Handle<T>, &T)> {
        self.slots.iter().enumerate().filter_map(|(i, s)| {
            let value = s.value.as_ref().filter(|_| s.live)?;
            Some((Handle::new(i as u32, s.epoch), value))
        })
    }
}

/// What a renderer reads from an application's assets: its meshes and materials. The raster
/// passes and the tracer take any `impl RenderAssets`, so they need no asset server;
/// `radiant_assets::AssetStore` implements it.
pub trait RenderAssets {
    /// The meshes, by handle.
    fn meshes(&self) -> &Assets<crate::Mesh>;
    /// The materials, by handle.
    fn materials(&self) -> &Assets<crate::Material>;
    /// The textures, by handle, that materials' [`TextureSlot`](crate::TextureSlot)s name.
    fn textures(&self) -> &Assets<crate::Texture>;
    /// The measured BRDF tables, by handle, that [`Brdf::Measured`](crate::Brdf::Measured)
    /// materials name.
    fn measured(&self) -> &Assets<crate::MeasuredBrdf>;
    /// The strand assets, by handle, that [`Hair`](crate::Hair) components name.
    fn strands(&self) -> &Assets<crate::Strands>;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replace_bumps_generation_and_keeps_handle() {
        let mut a = Assets::new();
        let h = a.insert(1);
        let g1 = a.generation(h).unwrap();
        assert_eq!(a.replace(h, 2), Some(1));
        let g2 = a.generation(h).unwrap();
        assert!(g2 > g1, "generation {g2} should exceed {g1}");
        assert_eq!(a.get(h), Some(&2));
        *a.get_mut(h).unwrap() = 3;
        assert!(a.generation(h).unwrap() > g2);
    }

    #[test]
    fn reserved_handle_is_empty_until_filled() {
        let mut a: Assets<&str> = Assets::new();
        let h = a.reserve();
        assert!(a.contains(h));
        assert_eq!(a.get(h), None);
        assert_eq!(a.generation(h), Some(0));
        a.replace(h, "x");
        assert_eq!(a.get(h), Some(&"x"));
        assert_eq!(a.iter().count(), 1);
    }

    #[test]
    fn stale_handle_never_reads_reused_slot() {
        let mut a = Assets::new();
        let old = a.insert("old");
        assert_eq!(a.remove(old), Some("old"));
        let new = a.insert("new");
        assert_eq!(new.index(), old.index(), "slot should be reused");
        assert_ne!(new, old);
        assert_eq!(a.get(old), None);
        assert_eq!(a.replace(old, "evil"), None);
        assert_eq!(a.get(new), Some(&"new"));
        assert_eq!(a.len(), 1);
    }

    #[test]
    fn generations_never_repeat_even_across_stores() {
        let mut a = Assets::new();
        let h1 = a.insert(0);
        let h2 = a.insert(0);
        assert_ne!(a.generation(h1), a.generation(h2));
        let mut b = Assets::new();
        let h3 = b.insert(0);
        assert_eq!(h3, h1, "a fresh store hands out the same first handle");
        assert_ne!(
            b.generation(h3),
            a.generation(h1),
            "but never the same generation"
        );
    }
}
