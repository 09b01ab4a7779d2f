//! What the asset tests share: where the test data is, walking it, and small images.

#![allow(dead_code)] // Each test file uses part of it.

use std::path::{Path, PathBuf};

/// The glTF test data (`gltf/` of the shared test data, read in place), or `None` when test
/// `test` is to be skipped without it. See `radiant_testdata::dir`.
pub fn testdata(test: &str) -> Option<PathBuf> {
    radiant_testdata::dir("gltf", test)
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
pub fn sample_files(testdata: &Path) -> Vec<PathBuf> {
    let mut all = Vec::new();
    for entry in std::fs::read_dir(testdata).unwrap().flatten() {
        if !entry.file_name().to_string_lossy().starts_with('_') {
            files(&entry.path(), &mut all, &[".gltf", ".glb"]);
        }
    }
    all
}

/// A 2×2 PNG of one colour.
pub fn png_of(rgba: [u8; 4]) -> Vec<u8> {
    let img = image::RgbaImage::from_pixel(2, 2, image::Rgba(rgba));
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .unwrap();
    bytes
}

/// Every panic in the process, including those the importers catch as a last resort.
pub static PANICS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Installs (once) the hook that counts panics into [`PANICS`], then calls the default one.
pub fn count_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let default_hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            PANICS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            default_hook(info);
        }));
    });
}
