//! What the glTF tests share: where the test data is, and walking it.

#![allow(dead_code)] // Each test file uses part of it.

use std::path::{Path, PathBuf};

/// `../shared/testdata/gltf`, read in place; a test fails if it is missing.
pub fn testdata() -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/testdata/gltf");
    assert!(
        p.is_dir(),
        "the shared test data is missing at {}",
        p.display()
    );
    p
}

/// Every file below `dir` whose name ends with one of `suffixes`, in sorted order.
pub fn files(dir: &Path, out: &mut Vec<PathBuf>, suffixes: &[&str]) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = entries.flatten().map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            files(&p, out, suffixes);
        } else if suffixes.iter().any(|s| p.to_string_lossy().ends_with(s)) {
            out.push(p);
        }
    }
}

/// The sample models' `.gltf` and `.glb` files: everything outside the `_`-prefixed folders
/// (which hold the conformance and regression suites).
pub fn sample_files() -> Vec<PathBuf> {
    let mut all = Vec::new();
    for entry in std::fs::read_dir(testdata()).unwrap().flatten() {
        if !entry.file_name().to_string_lossy().starts_with('_') {
            files(&entry.path(), &mut all, &[".gltf", ".glb"]);
        }
    }
    all
}
