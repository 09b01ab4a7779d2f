//! glTF geometry against the real sample models and the conformance suite's invalid files in
//! `../shared/testdata/gltf` (read in place, never copied).

mod common;

use common::{files, sample_files, testdata};
use radiant_assets::gltf::load_flattened;

#[test]
fn every_sample_model_flattens_to_triangles() {
    let Some(root) = testdata("every_sample_model_flattens_to_triangles") else {
        return;
    };
    let files = sample_files(&root);
    assert!(files.len() > 60, "found only {} sample files", files.len());
    let mut loaded = 0;
    let mut without_triangles = Vec::new();
    for f in &files {
        match load_flattened(f, None) {
            Ok((mesh, _)) => {
                mesh.validate()
                    .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
                loaded += 1;
            }
            Err(e) if e.cause.contains("no triangles") => without_triangles.push(f.clone()),
            Err(e) => panic!("{e}"),
        }
    }
    println!(
        "{loaded} of {} sample files flatten to triangles; {} hold only points or lines",
        files.len(),
        without_triangles.len()
    );
    for f in &without_triangles {
        let name = f.to_string_lossy();
        assert!(
            name.contains("PrimitiveMode"),
            "{name} should have triangles"
        );
    }
    let helmet = root.join("DamagedHelmet/glTF-Binary/DamagedHelmet.glb");
    let (mesh, _) = load_flattened(&helmet, None).unwrap();
    assert_eq!(mesh.triangle_count(), 15_452);
}

#[test]
fn no_invalid_file_panics() {
    let Some(root) = testdata("no_invalid_file_panics") else {
        return;
    };
    // Count every panic, including ones the loader catches as a last resort: there must be none.
    static PANICS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        PANICS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        default_hook(info);
    }));
    let mut paths = Vec::new();
    files(&root.join("_tricky"), &mut paths, &[".gltf", ".glb"]);
    assert!(paths.len() > 100, "found only {} files", paths.len());
    let (mut ok, mut errors) = (0, 0);
    for f in &paths {
        match load_flattened(f, None) {
            Ok(_) => ok += 1,
            Err(e) => {
                let msg = e.to_string();
                assert!(
                    msg.starts_with(&f.display().to_string()),
                    "the error must name the file: {msg}"
                );
                errors += 1;
            }
        }
    }
    let panics = PANICS.load(std::sync::atomic::Ordering::SeqCst);
    println!(
        "{} invalid or edge-case files: {ok} read, {errors} rejected with an error, {panics} panics",
        paths.len()
    );
    assert_eq!(
        panics, 0,
        "{panics} panics (caught or not) while reading invalid files"
    );
}

/// The tangents radiant computes for a mesh without them follow the convention of the ones
/// the sample's author exported (MikkTSpace on glTF's v, which runs down the image): on
/// NormalTangentMirrorTest, which has its own tangents and mirrored UVs, the computed
/// handedness agrees with the file's almost everywhere, and the tangents point the same way.
#[test]
fn computed_tangents_agree_with_the_exported_ones() {
    let Some(root) = testdata("computed_tangents_agree_with_the_exported_ones") else {
        return;
    };
    let file = root.join("NormalTangentMirrorTest/glTF/NormalTangentMirrorTest.gltf");
    let model = radiant_assets::Model::load(&file, None).unwrap_or_else(|e| panic!("{e}"));
    let (mut same_w, mut same_dir, mut total) = (0usize, 0usize, 0usize);
    let mut mirrored = 0usize;
    for p in model.meshes.iter().flatten() {
        let given = p.mesh.tangents.as_ref().expect("the file has tangents");
        let computed = radiant_assets::gltf::compute_tangents(&p.mesh);
        for (g, c) in given.iter().zip(&computed) {
            total += 1;
            same_w += (g.w.signum() == c.w.signum()) as usize;
            same_dir += (g.truncate().dot(c.truncate()) > 0.5) as usize;
            mirrored += (g.w < 0.0) as usize;
        }
    }
    let w_share = same_w as f32 / total as f32;
    let dir_share = same_dir as f32 / total as f32;
    println!(
        "NormalTangentMirrorTest: {total} vertices ({mirrored} mirrored), computed handedness agrees on {:.1} %, direction on {:.1} %",
        100.0 * w_share,
        100.0 * dir_share
    );
    assert!(mirrored > 0, "the file mirrors some UVs");
    assert!(w_share > 0.98, "{w_share}");
    assert!(dir_share > 0.95, "{dir_share}");
}

/// Points and lines import as point and line lists: strips and loops unrolled into segments
/// (a loop of n vertices has n segments, a strip n − 1), with zero normals and no triangles.
#[test]
fn points_and_lines_import_as_lists() {
    let Some(root) = testdata("points_and_lines_import_as_lists") else {
        return;
    };
    use radiant_scene::Topology;
    let dir = root.join("glTF-Asset-Generator/Mesh_PrimitiveMode");
    // Modes 0 points, 1 lines, 2 line loop, 3 line strip, without indices.
    for (file, topology) in [
        ("Mesh_PrimitiveMode_00.gltf", Topology::Points),
        ("Mesh_PrimitiveMode_01.gltf", Topology::Lines),
        ("Mesh_PrimitiveMode_02.gltf", Topology::Lines),
        ("Mesh_PrimitiveMode_03.gltf", Topology::Lines),
    ] {
        let model =
            radiant_assets::Model::load(&dir.join(file), None).unwrap_or_else(|e| panic!("{e}"));
        let mesh = &model.meshes[0][0].mesh;
        assert_eq!(mesh.topology, topology, "{file}");
        assert_eq!(mesh.triangle_count(), 0, "{file}");
        mesh.validate().unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(mesh.normals.iter().all(|n| *n == glam::Vec3::ZERO));
        let n = mesh.positions.len();
        let expected = match file {
            "Mesh_PrimitiveMode_00.gltf" => n,
            "Mesh_PrimitiveMode_01.gltf" => n / 2 * 2,
            "Mesh_PrimitiveMode_02.gltf" => 2 * n,
            _ => 2 * (n - 1),
        };
        assert_eq!(mesh.indices.len(), expected, "{file}: {n} vertices");
    }
}

/// `COLOR_0` is read, as floats or normalised integers, RGB or RGBA: BoxVertexColors and
/// VertexColorTest import with vertex colours that are not all white.
#[test]
fn vertex_colours_import() {
    let Some(root) = testdata("vertex_colours_import") else {
        return;
    };
    for rel in [
        "BoxVertexColors/glTF/BoxVertexColors.gltf",
        "VertexColorTest/glTF/VertexColorTest.gltf",
    ] {
        let model =
            radiant_assets::Model::load(&root.join(rel), None).unwrap_or_else(|e| panic!("{e}"));
        let coloured: Vec<_> = model
            .meshes
            .iter()
            .flatten()
            .filter(|p| !p.mesh.colors.is_empty())
            .collect();
        assert!(!coloured.is_empty(), "{rel}: no vertex colours read");
        for p in &coloured {
            p.mesh.validate().unwrap_or_else(|e| panic!("{rel}: {e}"));
            assert!(
                p.mesh
                    .colors
                    .iter()
                    .all(|c| c.min_element() >= 0.0 && c.max_element() <= 1.0)
            );
        }
        let non_white = coloured
            .iter()
            .flat_map(|p| &p.mesh.colors)
            .filter(|c| c.truncate().min_element() < 0.99)
            .count();
        println!(
            "{rel}: {} coloured primitives, {non_white} non-white vertices",
            coloured.len()
        );
        assert!(non_white > 0, "{rel}");
    }
}
