//! Small marker and label components.

/// A human-readable name, shown by `radiant inspect` and used by scene files to refer to
/// entities (for example as a parent).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Name(pub String);

/// On an entity spawned for a glTF node: the node's index in the file's `nodes` array. It
/// orders the file's cameras ([`Camera`](crate::Camera)s are listed and chosen in node order)
/// and names the node an animation channel targets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct GltfNode(pub u32);

/// Whether an entity is drawn (or, for a light, whether it shines). An entity without this
/// component is visible.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Visible(pub bool);

impl Default for Visible {
    fn default() -> Self {
        Self(true)
    }
}

/// On a light's entity: the light casts no shadows (a scene file's `shadows = false`). Every
/// other light casts them, in the raster passes' shadow maps and Whitted's shadow rays alike.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct NoShadows;

/// On a drawn entity: it casts no shadow (a scene file's `cast_shadows = false`). It is
/// left out of every shadow map and of Whitted's shadow rays; it is still drawn and still
/// receives shadows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct NotShadowCaster;

/// On a drawn entity: no shadow falls on it (a scene file's `receive_shadows = false`); every
/// light reaches it as if nothing stood in the way. It still casts shadows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct NotShadowReceiver;
