//! Small marker and label components.

/// A human-readable name, shown by `radiant inspect` and used by scene files to refer to
/// entities (for example as a parent).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Name(pub String);

/// Whether an entity is drawn (or, for a light, whether it shines). An entity without this
/// component is visible.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Visible(pub bool);

impl Default for Visible {
    fn default() -> Self {
        Self(true)
    }
}
