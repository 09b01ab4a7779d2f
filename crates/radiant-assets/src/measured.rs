//! Measured BRDF tables from files: MERL's binary layout (`.binary`), read into a
//! [`MeasuredBrdf`] that a [`Material::measured`](radiant_scene::Material::measured) names.
//!
//! ```no_run
//! use radiant_assets::{AssetStore, load_measured};
//! use radiant_scene::Material;
//!
//! let mut store = AssetStore::new();
//! let table = load_measured("assets/brdfs/gltf-gold-roughness-0.5.binary".as_ref())?;
//! let gold = store.materials.insert(Material::measured(store.measured.insert(table)));
//! # Ok::<(), radiant_assets::MeasuredFileError>(())
//! ```

use std::path::Path;

use radiant_scene::{MeasuredBrdf, MeasuredError};
use thiserror::Error;

/// Why a table file could not be loaded.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum MeasuredFileError {
    /// The file could not be read.
    #[error("cannot read the file: {0}")]
    Read(String),
    /// Its contents are not a table in MERL's layout.
    #[error("not a MERL BRDF table: {0}")]
    Parse(#[from] MeasuredError),
}

/// Reads a measured BRDF table in MERL's binary layout (see
/// [`MeasuredBrdf::from_merl`]).
pub fn load_measured(path: &Path) -> Result<MeasuredBrdf, MeasuredFileError> {
    let bytes = std::fs::read(path).map_err(|e| MeasuredFileError::Read(e.to_string()))?;
    Ok(MeasuredBrdf::from_merl(&bytes)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_file_says_why() {
        let dir = std::env::temp_dir().join(format!("radiant-measured-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let short = dir.join("short.binary");
        std::fs::write(&short, [0u8; 5]).unwrap();
        let err = load_measured(&short).unwrap_err();
        assert!(err.to_string().contains("12-byte header"), "{err}");
        let missing = load_measured(&dir.join("missing.binary")).unwrap_err();
        assert!(matches!(missing, MeasuredFileError::Read(_)), "{missing}");
        let t = MeasuredBrdf::from_fn([2, 2, 2], |_, _, _| [0.25; 3]).unwrap();
        let ok = dir.join("ok.binary");
        std::fs::write(&ok, t.to_merl()).unwrap();
        assert_eq!(load_measured(&ok).unwrap(), t);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
