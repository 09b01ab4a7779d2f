//! The glTF importer against every sample model, the glTF-Validator conformance suite (with its
//! reports of expected issues) and other projects' regression files, plus a mutation fuzzer.
//! Files are read in place from `../shared/testdata/gltf`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

mod common;

use common::{PANICS, count_panics, files, sample_files, testdata};
use proptest::prelude::*;
use radiant_assets::Model;

/// What an accepted file must satisfy: every mesh, material and transform is usable.
fn assert_sane(m: &Model, file: &Path) {
    for (i, prims) in m.meshes.iter().enumerate() {
        for (j, p) in prims.iter().enumerate() {
            if let Err(e) = p.mesh.validate() {
                panic!(
                    "{}: meshes[{i}].primitives[{j}] imported but invalid: {e}",
                    file.display()
                );
            }
            assert!(
                p.material.is_none_or(|k| k < m.materials.len()),
                "{}: bad material index",
                file.display()
            );
        }
    }
    for mat in &m.materials {
        mat.material
            .validate()
            .unwrap_or_else(|e| panic!("{}: material imported but invalid: {e}", file.display()));
    }
    for n in &m.nodes {
        let t = &n.transform;
        assert!(
            t.translation.is_finite() && t.rotation.is_finite() && t.scale.is_finite(),
            "{}: non-finite transform",
            file.display()
        );
        assert!(n.mesh.is_none_or(|k| k < m.meshes.len()));
    }
}

#[test]
fn every_sample_model_imports() {
    let Some(root) = testdata("every_sample_model_imports") else {
        return;
    };
    count_panics();
    let all = sample_files(&root);
    let mut table = Vec::new();
    for f in &all {
        let m = Model::load(f, None).unwrap_or_else(|e| panic!("{e}"));
        assert_sane(&m, f);
        let name = f.strip_prefix(&root).unwrap().display().to_string();
        let points_or_lines_only = m.triangle_count() == 0;
        assert!(
            !points_or_lines_only || name.contains("PrimitiveMode"),
            "{name}: no triangles"
        );
        table.push((
            name,
            m.triangle_count(),
            m.materials.len(),
            m.textures.len(),
            m.warnings.len(),
        ));
    }
    println!("{} sample files imported:", table.len());
    for (name, tris, mats, texs, warns) in &table {
        println!("  {name}: {tris} triangles, {mats} materials, {texs} textures, {warns} warnings");
    }
    let helmet = Model::load(
        &root.join("DamagedHelmet/glTF-Binary/DamagedHelmet.glb"),
        None,
    )
    .unwrap();
    assert_eq!(helmet.triangle_count(), 15_452);
    assert_eq!(
        helmet.textures.len(),
        5,
        "base colour, metal-rough, normal, occlusion, emissive"
    );
    assert_eq!(PANICS.load(Ordering::SeqCst), 0);
}

#[test]
fn the_validator_suite_gives_errors_or_sane_models() {
    let Some(root) = testdata("the_validator_suite_gives_errors_or_sane_models") else {
        return;
    };
    count_panics();
    let suite = root.join("_tricky/glTF-Validator");
    let mut reports = Vec::new();
    files(&suite, &mut reports, &[".report.json"]);
    assert!(reports.len() > 300, "found {} reports", reports.len());
    let (mut invalid, mut rejected, mut tolerated, mut valid, mut valid_loaded) = (0, 0, 0, 0, 0);
    let mut tolerated_codes: BTreeMap<String, usize> = BTreeMap::new();
    let mut valid_rejections: BTreeMap<String, String> = BTreeMap::new();
    for r in &reports {
        let file = PathBuf::from(r.to_string_lossy().trim_end_matches(".report.json"));
        if !file.exists() {
            continue;
        }
        let text = std::fs::read_to_string(r).unwrap();
        let num_errors: usize = text
            .split("\"numErrors\":")
            .nth(1)
            .and_then(|s| s.trim().split(',').next())
            .and_then(|s| s.trim().parse().ok())
            .unwrap_or(0);
        let result = Model::load(&file, None);
        if num_errors > 0 {
            invalid += 1;
            match result {
                Err(e) => {
                    assert!(
                        e.to_string().starts_with(&file.display().to_string()),
                        "the error names the file: {e}"
                    );
                    rejected += 1;
                }
                Ok(m) => {
                    // A documented tolerance: the error is in something radiant does not read.
                    assert_sane(&m, &file);
                    tolerated += 1;
                    for chunk in text.split("\"code\": \"").skip(1) {
                        let code = chunk.split('"').next().unwrap_or("?");
                        let error = chunk
                            .split("\"severity\": ")
                            .nth(1)
                            .is_some_and(|s| s.starts_with('0'));
                        if error {
                            *tolerated_codes.entry(code.to_string()).or_default() += 1;
                        }
                    }
                }
            }
        } else {
            valid += 1;
            match result {
                Ok(m) => {
                    assert_sane(&m, &file);
                    valid_loaded += 1;
                }
                Err(e) => {
                    let name = file
                        .strip_prefix(&suite)
                        .unwrap_or(&file)
                        .to_string_lossy()
                        .replace('\\', "/");
                    valid_rejections.insert(name, e.cause.clone());
                }
            }
        }
    }
    println!(
        "glTF-Validator suite: {invalid} invalid files: {rejected} rejected with an error, {tolerated} imported (errors in data radiant does not read)"
    );
    println!("  error codes of the imported invalid files: {tolerated_codes:?}");
    println!("  {valid} valid files: {valid_loaded} imported; rejected: {valid_rejections:?}");
    // The one valid file radiant cannot import: it fetches nothing from the network.
    let known: Vec<&str> = valid_rejections.keys().map(String::as_str).collect();
    assert_eq!(
        known,
        ["test/base/data/buffer/non_relative_uri.gltf"],
        "valid files rejected: {valid_rejections:?}"
    );
    assert_eq!(valid, 129, "the suite's valid files");
    assert_eq!(
        PANICS.load(Ordering::SeqCst),
        0,
        "panics while reading the suite"
    );
}

#[test]
fn other_projects_regression_files_never_panic() {
    let Some(root) = testdata("other_projects_regression_files_never_panic") else {
        return;
    };
    count_panics();
    let mut all = Vec::new();
    for dir in ["assimp", "glTF-SDK", "gltf-rs", "tinygltf"] {
        files(
            &root.join("_tricky").join(dir),
            &mut all,
            &[".gltf", ".glb"],
        );
    }
    let (mut ok, mut err) = (0, 0);
    for f in &all {
        match Model::load(f, None) {
            Ok(m) => {
                assert_sane(&m, f);
                ok += 1;
            }
            Err(e) => {
                assert!(e.to_string().starts_with(&f.display().to_string()));
                err += 1;
            }
        }
    }
    println!(
        "{} regression files from assimp, glTF-SDK, gltf-rs and tinygltf: {ok} imported, {err} rejected, 0 panics",
        all.len()
    );
    assert!(all.len() > 20);
    assert_eq!(PANICS.load(Ordering::SeqCst), 0);
}

/// A sample file and its bytes.
type Input = (PathBuf, Vec<u8>);

/// The sample files the fuzzer mutates, read once; `None` (said once) without the test data.
fn fuzz_inputs() -> Option<&'static [Input]> {
    static INPUTS: std::sync::OnceLock<Option<Vec<Input>>> = std::sync::OnceLock::new();
    INPUTS
        .get_or_init(|| testdata("mutated_files_never_panic").map(|root| read_fuzz_inputs(&root)))
        .as_deref()
}

fn read_fuzz_inputs(root: &Path) -> Vec<Input> {
    [
        "Box/glTF-Binary/Box.glb",
        "Box/glTF-Embedded/Box.gltf",
        "Duck/glTF-Binary/Duck.glb",
        "SimpleSparseAccessor/glTF-Embedded/SimpleSparseAccessor.gltf",
        "MeshPrimitiveModes/glTF/MeshPrimitiveModes.gltf",
    ]
    .iter()
    .map(|p| {
        let path = root.join(p);
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        (path, bytes)
    })
    .collect()
}

/// The seed of the random cases: fixed, so that every run (CI's included) tests the same
/// cases and a failure reproduces, unless `PROPTEST_RNG_SEED` asks for others.
fn seed() -> proptest::test_runner::RngSeed {
    use proptest::test_runner::RngSeed;
    match ProptestConfig::default().rng_seed {
        RngSeed::Random => RngSeed::Fixed(0x6c7f_f022),
        chosen => chosen,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, rng_seed: seed(), ..ProptestConfig::default() })]

    /// Mutation fuzzing: flipped bytes, overwritten runs, truncations and insertions in real
    /// sample files never make the importer panic.
    #[test]
    fn mutated_files_never_panic(file in 0usize..5, edits in proptest::collection::vec((any::<u32>(), any::<u8>(), 0u8..4), 1..8)) {
        let Some(inputs) = fuzz_inputs() else {
            return Ok(());
        };
        count_panics();
        let (path, original) = &inputs[file];
        let mut bytes = original.clone();
        for (at, value, kind) in edits {
            if bytes.is_empty() { break; }
            let i = at as usize % bytes.len();
            match kind {
                0 => bytes[i] ^= value | 1,
                1 => { let end = (i + 1 + value as usize % 16).min(bytes.len()); bytes[i..end].fill(value); }
                2 => bytes.truncate(i),
                _ => bytes.insert(i, value),
            }
        }
        let dir = std::env::temp_dir().join(format!("radiant-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join(path.file_name().unwrap());
        std::fs::write(&out, &bytes).unwrap();
        let before = PANICS.load(Ordering::SeqCst);
        let loaded = Model::load(&out, None);
        // Nothing is left in the temporary directory; a failing case is reported by its file
        // and edits, which reproduce it.
        std::fs::remove_dir_all(&dir).ok();
        if let Ok(m) = loaded {
            assert_sane(&m, &out);
        }
        prop_assert_eq!(PANICS.load(Ordering::SeqCst), before, "the importer panicked on a mutation of {}", path.display());
    }
}
