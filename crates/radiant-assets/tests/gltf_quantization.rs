//! `KHR_mesh_quantization`: integer positions, normals, tangents and texture coordinates,
//! normalised or not, with the dequantising transform on the node. A sphere written here in
//! floats and in several quantized encodings (as gltfpack writes them) must import to the
//! same world-space geometry within the quantization step; the glTF-Validator's files of the
//! extension must load (`valid.gltf`) or load with a warning (the extension not required).

mod common;

use std::path::Path;

use glam::{Vec2, Vec3, Vec4};
use radiant_assets::Model;
use radiant_assets::gltf::load_flattened;
use radiant_testdata::gltf_writer::{Accessor, Component, GltfWriter};

/// A UV sphere off the origin: positions, normals, UVs in [0, 1] and tangents.
struct Sphere {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
    tangents: Vec<Vec4>,
    indices: Vec<u32>,
}

fn sphere() -> Sphere {
    let (center, radius) = (Vec3::new(3.0, -1.0, 2.0), 0.7);
    let (rings, segments) = (12u32, 24u32);
    let mut s = Sphere {
        positions: Vec::new(),
        normals: Vec::new(),
        uvs: Vec::new(),
        tangents: Vec::new(),
        indices: Vec::new(),
    };
    for r in 0..=rings {
        let v = r as f32 / rings as f32;
        let theta = v * std::f32::consts::PI;
        for g in 0..=segments {
            let u = g as f32 / segments as f32;
            let phi = u * std::f32::consts::TAU;
            let n = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            );
            s.positions.push(center + radius * n);
            s.normals.push(n);
            s.uvs.push(Vec2::new(u, v));
            s.tangents
                .push(Vec3::new(-phi.sin(), 0.0, phi.cos()).extend(1.0));
        }
    }
    let row = segments + 1;
    for r in 0..rings {
        for g in 0..segments {
            let (a, b) = (r * row + g, r * row + g + 1);
            let (c, d) = (a + row, b + row);
            s.indices.extend([a, c, b, b, c, d]);
        }
    }
    s
}

/// How one attribute is stored.
#[derive(Clone, Copy, Debug)]
struct Encoding {
    component: Component,
    normalized: bool,
}

const fn enc(component: Component, normalized: bool) -> Encoding {
    Encoding {
        component,
        normalized,
    }
}

/// The largest stored value of a normalised (or the span of an unnormalised) integer type.
fn range(e: Encoding) -> (f32, f32) {
    match e.component {
        Component::I8 => (-127.0, 127.0),
        Component::U8 => (0.0, 255.0),
        Component::I16 => (-32767.0, 32767.0),
        Component::U16 => (0.0, 65535.0),
        Component::U32 | Component::F32 => unreachable!("not a quantized type"),
    }
}

/// The parent node every variant shares: a rotation, a mirror and a non-uniform scale.
const PARENT: &str = r#""rotation":[0.2,0.4,-0.1,0.8888194417315589],"scale":[1.5,-0.75,2.0],"translation":[0.5,2.0,-1.0]"#;

/// Writes the sphere with positions, normals, tangents and UVs in the given encodings
/// (`None`: float). Positions are quantized over the sphere's bounds, per axis, and the
/// child node below `PARENT` carries the dequantising scale and offset; normals and tangents
/// are stored in the quantized frame (normals scaled by the dequantising scale, tangents by
/// its inverse, as the node's transform then maps them back).
fn write(
    dir: &Path,
    stem: &str,
    position: Option<Encoding>,
    direction: Option<Encoding>,
    uv: Option<Encoding>,
) -> std::path::PathBuf {
    let s = sphere();
    let mut w = GltfWriter::new("radiant quantization test");
    let (lo, hi) = s.positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    // p = offset + scale · q for stored values q (normalised ones as the reader scales them).
    let (offset, scale) = match position {
        None => (Vec3::ZERO, Vec3::ONE),
        Some(e) => {
            let (qmin, qmax) = range(e);
            let (qmin, qmax) = if e.normalized {
                (qmin / qmax.abs().max(1.0), 1.0)
            } else {
                (qmin, qmax)
            };
            let scale = (hi - lo) / (qmax - qmin);
            (lo - scale * qmin, scale)
        }
    };
    let stored = |x: f32, e: Option<Encoding>| -> f64 {
        match e {
            Some(e) if e.normalized => (x * range(e).1) as f64,
            _ => x as f64,
        }
    };
    let vec_accessor = |values: Vec<f64>, kind: &'static str, e: Option<Encoding>, bounds| {
        let e = e.unwrap_or(enc(Component::F32, false));
        Accessor {
            component: e.component,
            normalized: e.normalized,
            kind,
            values,
            target: Some(34962),
            bounds,
        }
    };
    let positions: Vec<f64> = s
        .positions
        .iter()
        .flat_map(|p| ((*p - offset) / scale).to_array())
        .map(|q| stored(q, position))
        .collect();
    let normals: Vec<f64> = s
        .normals
        .iter()
        .flat_map(|n| (*n * scale).normalize().to_array())
        .map(|c| stored(c, direction))
        .collect();
    let tangents: Vec<f64> = s
        .tangents
        .iter()
        .flat_map(|t| (t.truncate() / scale).normalize().extend(t.w).to_array())
        .map(|c| stored(c, direction))
        .collect();
    let uvs: Vec<f64> = s
        .uvs
        .iter()
        .flat_map(|u| u.to_array())
        .map(|c| match uv {
            Some(e) if !e.normalized => (c * 4.0).round() as f64,
            _ => stored(c, uv),
        })
        .collect();
    let p = w.accessor(vec_accessor(positions, "VEC3", position, true));
    let n = w.accessor(vec_accessor(normals, "VEC3", direction, false));
    let t = w.accessor(vec_accessor(tangents, "VEC4", direction, false));
    let u = w.accessor(vec_accessor(uvs, "VEC2", uv, false));
    let i = w.accessor(Accessor::indices(&s.indices));
    let mesh = w.mesh(&format!(
        r#"{{"attributes":{{"POSITION":{p},"NORMAL":{n},"TANGENT":{t},"TEXCOORD_0":{u}}},"indices":{i}}}"#
    ));
    let child = w.node(&format!(
        r#"{{"mesh":{mesh},"translation":{:?},"scale":{:?}}}"#,
        offset.to_array(),
        scale.to_array()
    ));
    w.node(&format!(r#"{{"children":[{child}],{PARENT}}}"#));
    if position.is_some() || direction.is_some() || uv.is_some() {
        w.extensions_used.push("KHR_mesh_quantization".into());
        w.extensions_required.push("KHR_mesh_quantization".into());
    }
    w.write_gltf(dir, stem)
}

/// The largest world-space distance one quantization step of `e` can move a position.
fn position_step(e: Option<Encoding>) -> f32 {
    let s = sphere();
    let (lo, hi) = s.positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let Some(e) = e else { return 1e-5 };
    let (qmin, qmax) = range(e);
    let span = (hi - lo) / (qmax - qmin);
    // Half a step on each axis, through the parent's largest scale (2).
    2.0 * 0.5 * span.length() + 1e-5
}

#[test]
fn quantized_spheres_import_as_their_float_original() {
    let dir = std::env::temp_dir().join(format!("radiant-quantization-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let original = write(&dir, "float", None, None, None);
    let (want, warnings) = load_flattened(&original, None).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    use Component::*;
    let variants = [
        (
            "u16",
            Some(enc(U16, false)),
            Some(enc(I16, true)),
            Some(enc(U16, true)),
        ),
        (
            "i16n",
            Some(enc(I16, true)),
            Some(enc(I8, true)),
            Some(enc(U8, true)),
        ),
        (
            "u16n",
            Some(enc(U16, true)),
            Some(enc(I16, true)),
            Some(enc(I16, true)),
        ),
        (
            "i8",
            Some(enc(I8, false)),
            Some(enc(I8, true)),
            Some(enc(I8, true)),
        ),
        ("u8n", Some(enc(U8, true)), None, Some(enc(U16, false))),
        ("floatpos", None, Some(enc(I8, true)), Some(enc(U8, false))),
    ];
    for (stem, position, direction, uv) in variants {
        let path = write(&dir, stem, position, direction, uv);
        let (got, warnings) = load_flattened(&path, None).unwrap_or_else(|e| panic!("{e}"));
        assert!(warnings.is_empty(), "{stem}: {warnings:?}");
        assert_eq!(got.indices, want.indices, "{stem}");
        let step = position_step(position);
        for (v, (a, b)) in got.positions.iter().zip(&want.positions).enumerate() {
            assert!(
                a.distance(*b) <= step,
                "{stem}: vertex {v} at {a}, the original at {b} (step {step})"
            );
        }
        // One step of a normalised i8 turns a unit vector by at most ~0.4° (of an i16, by
        // ~0.003°); the parent's non-uniform scale can stretch that by its ratio of scales
        // (≈ 2.7).
        let max_angle = match direction.map(|e| e.component) {
            Some(I8) => 1.5f32,
            Some(_) => 0.02,
            None => 1e-3,
        };
        for (v, (a, b)) in got.normals.iter().zip(&want.normals).enumerate() {
            // atan2, not acos: acos of a dot product a rounding below 1 is already 0.02°.
            let angle = a.cross(*b).length().atan2(a.dot(*b)).to_degrees();
            assert!(
                angle <= max_angle,
                "{stem}: normal {v} is {a}, the original's {b} ({angle}° apart)"
            );
        }
        let model = Model::load(&path, None).unwrap();
        let mesh = &model.meshes[0][0].mesh;
        let s = sphere();
        for (v, (got, want)) in mesh.uvs.iter().zip(&s.uvs).enumerate() {
            // Normalised UVs read as fractions; unnormalised ones as the integers they are.
            let (want, tol) = match uv {
                Some(e) if !e.normalized => ((*want * 4.0).round(), 0.0),
                Some(e) => (*want, 0.5 / range(e).1 + 1e-6),
                None => (*want, 1e-6),
            };
            assert!(
                (*got - want).abs().max_element() <= tol,
                "{stem}: uv {v} is {got}, expected {want}"
            );
        }
        let tangents = mesh.tangents.as_ref().expect("the file's tangents");
        for (v, t) in tangents.iter().enumerate() {
            assert!(
                (t.truncate().length() - 1.0).abs() < 1e-4 && t.w == 1.0,
                "{stem}: tangent {v} is {t}, not a unit vector with sign +1"
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn quantized_attributes_without_the_required_extension_load_with_a_warning() {
    let dir = std::env::temp_dir().join(format!("radiant-quantization-w-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = write(
        &dir,
        "undeclared",
        Some(enc(Component::U16, false)),
        None,
        None,
    );
    // The same file without extensionsUsed/Required.
    let text = std::fs::read_to_string(&path).unwrap();
    let cut = text
        .split(r#","extensionsUsed":["KHR_mesh_quantization"],"extensionsRequired":["KHR_mesh_quantization"]"#)
        .collect::<String>();
    assert_ne!(cut, text, "the writer's JSON changed: fix the test");
    std::fs::write(&path, cut).unwrap();
    let (mesh, warnings) = load_flattened(&path, None).unwrap();
    assert_eq!(mesh.positions.len(), sphere().positions.len());
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0].contains("KHR_mesh_quantization") && warnings[0].contains("does not declare"),
        "{warnings:?}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_validators_quantization_files_load() {
    let Some(root) = common::testdata("the_validators_quantization_files_load") else {
        return;
    };
    let dir = root.join("_tricky/glTF-Validator/test/ext/KHR_mesh_quantization/data/primitive");
    let mut file = radiant_assets::gltf::GltfFile::open(&dir.join("valid.gltf")).unwrap();
    // Normalised unsigned-byte positions without a buffer view: three vertices at zero.
    let mesh = file.read_primitive(0, 0).unwrap().expect("a triangle");
    assert_eq!(mesh.positions, vec![Vec3::ZERO; 3]);
    assert!(file.warnings.is_empty(), "{:?}", file.warnings);
    // Listed as used but not required: an error to the validator, read here with a warning.
    let mut file = radiant_assets::gltf::GltfFile::open(&dir.join("non_required.gltf")).unwrap();
    file.read_primitive(0, 0).unwrap().expect("a triangle");
    assert!(
        file.warnings
            .iter()
            .any(|w| w.contains("lists it as used but does not require it")),
        "{:?}",
        file.warnings
    );
}
