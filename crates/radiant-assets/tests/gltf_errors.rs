//! Each way a glTF file can be broken gives an error naming the file and the cause, with the
//! JSON path where one applies.

use std::path::{Path, PathBuf};

use radiant_assets::Model;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("radiant-gltf-errors-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A triangle with an embedded buffer; `f` edits the pieces first.
fn triangle(
    dir: &Path,
    name: &str,
    positions: [[f32; 3]; 3],
    indices: [u16; 3],
    extra_json: &str,
    view_len: usize,
) -> PathBuf {
    let mut bin = Vec::new();
    for p in positions {
        for c in p {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in indices {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    use base64::Engine;
    let b64 = base64::engine::general_purpose::STANDARD.encode(&bin);
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},{extra_json}"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
                     {{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}}],
        "bufferViews":[{{"buffer":0,"byteLength":{view_len}}},{{"buffer":0,"byteOffset":36,"byteLength":6}}],
        "buffers":[{{"uri":"data:application/octet-stream;base64,{b64}","byteLength":{}}}]}}"#,
        bin.len()
    );
    let p = dir.join(name);
    std::fs::write(&p, json).unwrap();
    p
}

fn error(p: &Path) -> String {
    let e = Model::load(p, None)
        .expect_err("expected an error")
        .to_string();
    assert!(
        e.starts_with(&p.display().to_string()),
        "the error must name the file: {e}"
    );
    e
}

const TRI: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

#[test]
fn each_failure_names_the_file_and_the_cause() {
    let d = dir("all");
    let good = triangle(&d, "good.gltf", TRI, [0, 1, 2], "", 36);
    assert_eq!(Model::load(&good, None).unwrap().triangle_count(), 1);

    let missing = d.join("missing.gltf");
    assert!(
        error(&missing).ends_with("cannot read the file: No such file or directory (os error 2)"),
        "{}",
        error(&missing)
    );

    let bytes = std::fs::read(&good).unwrap();
    let truncated = d.join("truncated.gltf");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    assert!(
        error(&truncated).contains(": not a valid glTF file: EOF while parsing"),
        "{}",
        error(&truncated)
    );

    let malformed = d.join("malformed.gltf");
    std::fs::write(&malformed, b"{ \"asset\": 12 }").unwrap();
    assert!(
        error(&malformed).contains(": not a valid glTF file: invalid type"),
        "{}",
        error(&malformed)
    );

    let oob = triangle(&d, "oob.gltf", TRI, [0, 1, 2], "", 48);
    assert_eq!(
        error(&oob),
        format!(
            "{}: bufferViews[0]: bytes 0..48 are past the end of its 42-byte buffer",
            oob.display()
        )
    );

    let index = triangle(&d, "index.gltf", TRI, [0, 1, 7], "", 36);
    assert_eq!(
        error(&index),
        format!(
            "{}: meshes[0].primitives[0].indices: index 7 is past the last of 3 vertices",
            index.display()
        )
    );

    let nan = triangle(
        &d,
        "nan.gltf",
        [[0.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]],
        [0, 1, 2],
        "",
        36,
    );
    assert_eq!(
        error(&nan),
        format!(
            "{}: accessors[0]: POSITION of vertex 1 is not finite ([NaN, 0, 0])",
            nan.display()
        )
    );

    let inf = triangle(
        &d,
        "inf.gltf",
        [[0.0, 0.0, 0.0], [0.0, f32::INFINITY, 0.0], [0.0, 1.0, 0.0]],
        [0, 1, 2],
        "",
        36,
    );
    assert!(
        error(&inf).contains("accessors[0]: POSITION of vertex 1 is not finite"),
        "{}",
        error(&inf)
    );

    // An accessor of a type glTF does not allow where it is used (the `gltf` crate's readers
    // panic on these): the indices pointed at the float positions, a bit flip away in a real
    // file.
    let text = std::fs::read_to_string(&good).unwrap();
    // The good file with each `(from, to)` replaced, written as `name`.
    let edited = |name: &str, edits: &[(&str, &str)]| {
        let p = d.join(name);
        let json = edits.iter().fold(text.clone(), |t, (a, b)| t.replace(a, b));
        std::fs::write(&p, json).unwrap();
        p
    };
    let float_indices = edited(
        "float-indices.gltf",
        &[(r#""indices":1"#, r#""indices":0"#)],
    );
    assert_eq!(
        error(&float_indices),
        format!(
            "{}: meshes[0].primitives[0].indices (accessors[0]): is VEC3 of float; indices must be SCALAR of unsigned byte, short or int",
            float_indices.display()
        )
    );
    // Unsigned ints are not among the types POSITION may have, even quantized.
    let int_positions = edited(
        "int-positions.gltf",
        &[(
            r#""componentType":5126,"count":3,"type":"VEC3""#,
            r#""componentType":5125,"count":3,"type":"VEC3""#,
        )],
    );
    assert_eq!(
        error(&int_positions),
        format!(
            "{}: accessors[0]: is VEC3 of unsigned int; POSITION must be VEC3 of float (or, with KHR_mesh_quantization, of byte, short, unsigned byte or unsigned short)",
            int_positions.display()
        )
    );
    let short_stride = edited(
        "short-stride.gltf",
        &[(
            r#"{"buffer":0,"byteLength":36}"#,
            r#"{"buffer":0,"byteLength":36,"byteStride":8}"#,
        )],
    );
    assert_eq!(
        error(&short_stride),
        format!(
            "{}: bufferViews[0]: its byteStride of 8 is less than the 12-byte elements of accessors[0]",
            short_stride.display()
        )
    );
    for (image, cause) in [
        (
            r#"{"bufferView":1}"#,
            "is stored in a buffer view but has no mimeType",
        ),
        (
            r#"{"name":"nothing"}"#,
            "has neither a uri nor a bufferView",
        ),
    ] {
        let textured = triangle(
            &d,
            "image.gltf",
            TRI,
            [0, 1, 2],
            &format!(
                r#""images":[{image}],"textures":[{{"source":0}}],"materials":[{{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0}}}}}}],"#
            ),
            36,
        );
        assert_eq!(
            error(&textured),
            format!("{}: images[0]: {cause}", textured.display())
        );
    }
    // An optional attribute of the wrong type is left out with a warning, and the normals are
    // computed from the faces instead.
    let bad_normals = edited(
        "bad-normals.gltf",
        &[(
            r#""attributes":{"POSITION":0}"#,
            r#""attributes":{"POSITION":0,"NORMAL":1,"TEXCOORD_0":1}"#,
        )],
    );
    let m = Model::load(&bad_normals, None).unwrap();
    assert_eq!(m.triangle_count(), 1);
    let warned = |what: &str| {
        m.warnings.iter().any(|w| {
            w.contains(what)
                && w.contains("(accessors[1]) is SCALAR of unsigned short, which glTF does not allow; ignored")
        })
    };
    assert!(
        warned(": NORMAL (") && warned(": TEXCOORD_0 ("),
        "{:?}",
        m.warnings
    );

    let ext = triangle(
        &d,
        "ext.gltf",
        TRI,
        [0, 1, 2],
        r#""extensionsUsed":["KHR_draco_mesh_compression"],"extensionsRequired":["KHR_draco_mesh_compression"],"#,
        36,
    );
    assert_eq!(
        error(&ext),
        format!(
            "{}: not a valid glTF file: invalid glTF: extensionsRequired[0] = \"KHR_draco_mesh_compression\": Unsupported extension;",
            ext.display()
        )
    );
    std::fs::remove_dir_all(&d).ok();
}
