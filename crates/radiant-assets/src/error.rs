//! Why an asset did not load: one type for every failure the asset server reports.

use std::path::PathBuf;
use std::sync::Arc;

use radiant_scene::SceneError;
use thiserror::Error;

use crate::gltf::GltfError;
use crate::paths::PathError;
use crate::texture::TextureError;

/// Why an asset file could not be loaded or reloaded. Every variant names the file; its
/// `Display` is the message to show (`scene.toml:3:7: …`, `model.gltf: buffers[0]: …`).
#[derive(Clone, Debug, Error)]
pub enum AssetError {
    /// A scene file that cannot be read, parsed or validated.
    #[error(transparent)]
    Scene(Arc<SceneError>),
    /// A glTF file that cannot be read or imported.
    #[error(transparent)]
    Model(GltfError),
    /// An image that cannot be read or decoded.
    #[error("{}: {error}", file.display())]
    Texture {
        /// The image file.
        file: PathBuf,
        /// The cause.
        error: TextureError,
    },
    /// A measured BRDF table that cannot be read or parsed.
    #[error("{}: {error}", file.display())]
    Measured {
        /// The table file.
        file: PathBuf,
        /// The cause.
        error: crate::measured::MeasuredFileError,
    },
    /// A file outside the approved folders (see [`paths`](crate::paths)).
    #[error("{}: {error}", file.display())]
    Refused {
        /// The file, as asked for.
        file: PathBuf,
        /// Why it was refused.
        error: PathError,
    },
    /// A scene file whose `model = …` path leaves the approved folders.
    #[error("{}: entities[{entity}].model: {error}", file.display())]
    ModelReference {
        /// The scene file.
        file: PathBuf,
        /// The index of the entity in the file.
        entity: usize,
        /// Why the path was refused.
        error: PathError,
    },
    /// The loader itself failed (a bug in it or a library it uses); the server stays up.
    #[error("{}: the loader failed on this file", file.display())]
    LoaderFailed {
        /// The file it was reading.
        file: PathBuf,
    },
}

/// Two errors are equal when they say the same thing: the scene error inside one may hold an
/// `std::io::Error`, which has no equality of its own.
impl PartialEq for AssetError {
    fn eq(&self, other: &Self) -> bool {
        self.to_string() == other.to_string()
    }
}

impl From<SceneError> for AssetError {
    fn from(e: SceneError) -> Self {
        AssetError::Scene(Arc::new(e))
    }
}

impl From<GltfError> for AssetError {
    fn from(e: GltfError) -> Self {
        AssetError::Model(e)
    }
}

/// Why [`AssetServer::watch`](crate::AssetServer::watch) could not start watching.
#[derive(Debug, Error)]
pub enum WatchError {
    /// The file watcher refused the root.
    #[error("{}: cannot watch: {source}", root.display())]
    Watcher {
        /// The asset root.
        root: PathBuf,
        /// The watcher's error.
        #[source]
        source: notify::Error,
    },
    /// The thread that turns file events into reloads could not be started.
    #[error("cannot start the watcher thread: {0}")]
    Thread(#[source] std::io::Error),
}
