//! A small glTF 2.0 writer for tests: scenes built at test time from numbers (Mitsuba's
//! Cornell box, generated scenes, quantized copies of a model), so that no third-party file
//! is copied into the repository and no test depends on an exporter.
//!
//! It writes what the tests need and no more: accessors of any component type (normalised or
//! not), meshes of one primitive each, materials, cameras, `KHR_lights_punctual` lights and
//! nodes, all given as JSON fragments, with one buffer written beside the `.gltf` or packed
//! into a `.glb`.
//!
//! ```
//! use radiant_testdata::gltf_writer::{Accessor, GltfWriter};
//!
//! let mut w = GltfWriter::new("doc test");
//! let positions = w.accessor(Accessor::vec3_f32(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]));
//! let mesh = w.mesh(&format!(r#"{{"attributes":{{"POSITION":{positions}}}}}"#));
//! w.node(&format!(r#"{{"mesh":{mesh}}}"#));
//! let json = w.json();
//! assert!(json.contains(r#""POSITION":0"#));
//! ```

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// glTF's component types.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Component {
    /// `BYTE` (5120).
    I8,
    /// `UNSIGNED_BYTE` (5121).
    U8,
    /// `SHORT` (5122).
    I16,
    /// `UNSIGNED_SHORT` (5123).
    U16,
    /// `UNSIGNED_INT` (5125).
    U32,
    /// `FLOAT` (5126).
    F32,
}

impl Component {
    /// The glTF code.
    pub fn code(self) -> u32 {
        match self {
            Component::I8 => 5120,
            Component::U8 => 5121,
            Component::I16 => 5122,
            Component::U16 => 5123,
            Component::U32 => 5125,
            Component::F32 => 5126,
        }
    }

    /// Bytes per component.
    pub fn size(self) -> usize {
        match self {
            Component::I8 | Component::U8 => 1,
            Component::I16 | Component::U16 => 2,
            Component::U32 | Component::F32 => 4,
        }
    }

    /// The little-endian bytes of `v`, converted to this type (rounded and saturated for the
    /// integer types).
    fn bytes(self, v: f64, out: &mut Vec<u8>) {
        match self {
            Component::I8 => out.push((v.round().clamp(-128.0, 127.0) as i8) as u8),
            Component::U8 => out.push(v.round().clamp(0.0, 255.0) as u8),
            Component::I16 => out.extend((v.round().clamp(-32768.0, 32767.0) as i16).to_le_bytes()),
            Component::U16 => out.extend((v.round().clamp(0.0, 65535.0) as u16).to_le_bytes()),
            Component::U32 => {
                out.extend((v.round().clamp(0.0, u32::MAX as f64) as u32).to_le_bytes())
            }
            Component::F32 => out.extend((v as f32).to_le_bytes()),
        }
    }
}

/// One accessor's data, before it is written.
#[derive(Clone, Debug)]
pub struct Accessor {
    /// The component type.
    pub component: Component,
    /// Whether integer components are normalised.
    pub normalized: bool,
    /// `SCALAR`, `VEC2`, `VEC3` or `VEC4`.
    pub kind: &'static str,
    /// The values, `count × components`, as numbers of the stored type (not yet normalised).
    pub values: Vec<f64>,
    /// The `bufferView` target (34962 vertex data, 34963 indices), if any.
    pub target: Option<u32>,
    /// Whether to write `min` and `max` (glTF requires them for `POSITION`).
    pub bounds: bool,
}

impl Accessor {
    /// Components per element.
    pub fn width(&self) -> usize {
        match self.kind {
            "SCALAR" => 1,
            "VEC2" => 2,
            "VEC3" => 3,
            "VEC4" | "MAT2" => 4,
            "MAT3" => 9,
            "MAT4" => 16,
            _ => 1,
        }
    }

    /// Float `VEC3`s with bounds (positions).
    pub fn vec3_f32(v: &[[f32; 3]]) -> Accessor {
        Accessor {
            component: Component::F32,
            normalized: false,
            kind: "VEC3",
            values: v.iter().flatten().map(|&x| x as f64).collect(),
            target: Some(34962),
            bounds: true,
        }
    }

    /// Float vectors of `N` components, no bounds (normals, UVs, colours, tangents).
    pub fn floats<const N: usize>(v: &[[f32; N]]) -> Accessor {
        Accessor {
            component: Component::F32,
            normalized: false,
            kind: match N {
                1 => "SCALAR",
                2 => "VEC2",
                3 => "VEC3",
                _ => "VEC4",
            },
            values: v.iter().flatten().map(|&x| x as f64).collect(),
            target: Some(34962),
            bounds: false,
        }
    }

    /// `u32` triangle indices.
    pub fn indices(i: &[u32]) -> Accessor {
        Accessor {
            component: Component::U32,
            normalized: false,
            kind: "SCALAR",
            values: i.iter().map(|&x| x as f64).collect(),
            target: Some(34963),
            bounds: false,
        }
    }

    /// Float scalars with bounds and no target (animation inputs, and other non-vertex data).
    pub fn scalars(v: &[f32]) -> Accessor {
        Accessor {
            component: Component::F32,
            normalized: false,
            kind: "SCALAR",
            values: v.iter().map(|&x| x as f64).collect(),
            target: None,
            bounds: true,
        }
    }
}

/// A glTF document being built: JSON fragments for every array, and one binary buffer.
#[derive(Clone, Debug, Default)]
pub struct GltfWriter {
    generator: String,
    bin: Vec<u8>,
    views: Vec<String>,
    accessors: Vec<String>,
    meshes: Vec<String>,
    materials: Vec<String>,
    cameras: Vec<String>,
    lights: Vec<String>,
    nodes: Vec<String>,
    images: Vec<String>,
    textures: Vec<String>,
    samplers: Vec<String>,
    /// Extra top-level members, written as they are (`"animations":[…]`, say).
    pub extra: Vec<String>,
    /// `extensionsUsed`.
    pub extensions_used: Vec<String>,
    /// `extensionsRequired`.
    pub extensions_required: Vec<String>,
    /// The scene's root nodes; `None` for every node that is no other's child, in order.
    pub roots: Option<Vec<usize>>,
}

fn push(list: &mut Vec<String>, json: &str) -> usize {
    list.push(json.to_string());
    list.len() - 1
}

impl GltfWriter {
    /// An empty document; `generator` goes into `asset.generator`.
    pub fn new(generator: &str) -> GltfWriter {
        GltfWriter {
            generator: generator.to_string(),
            ..GltfWriter::default()
        }
    }

    /// Appends `bytes` to the buffer as a buffer view (4-byte aligned) and returns its index.
    pub fn view(&mut self, bytes: &[u8], target: Option<u32>, stride: Option<usize>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let at = self.bin.len();
        self.bin.extend_from_slice(bytes);
        let mut v = format!(
            r#"{{"buffer":0,"byteOffset":{at},"byteLength":{}"#,
            bytes.len()
        );
        if let Some(t) = target {
            let _ = write!(v, r#","target":{t}"#);
        }
        if let Some(s) = stride {
            let _ = write!(v, r#","byteStride":{s}"#);
        }
        v.push('}');
        push(&mut self.views, &v)
    }

    /// Writes an accessor's data into its own buffer view and returns the accessor's index.
    /// Vertex attributes of 1- and 2-byte components are padded to 4-byte elements, as glTF
    /// requires of vertex buffer views.
    pub fn accessor(&mut self, a: Accessor) -> usize {
        let width = a.width();
        let count = a.values.len() / width.max(1);
        let element = width * a.component.size();
        let stride = if a.target == Some(34962) && !element.is_multiple_of(4) {
            Some(element.next_multiple_of(4))
        } else {
            None
        };
        let mut bytes = Vec::new();
        for e in a.values.chunks(width) {
            for &v in e {
                a.component.bytes(v, &mut bytes);
            }
            if let Some(s) = stride {
                bytes.resize(bytes.len() + s - element, 0);
            }
        }
        let view = self.view(&bytes, a.target, stride);
        self.accessor_in(view, 0, &a, count)
    }

    /// An accessor over `count` elements of an existing buffer view, at `offset` bytes.
    /// `a.values` is used only for the bounds.
    pub fn accessor_in(&mut self, view: usize, offset: usize, a: &Accessor, count: usize) -> usize {
        let mut s = format!(
            r#"{{"bufferView":{view},"byteOffset":{offset},"componentType":{},"count":{count},"type":"{}""#,
            a.component.code(),
            a.kind
        );
        if a.normalized {
            s.push_str(r#","normalized":true"#);
        }
        if a.bounds && !a.values.is_empty() {
            let width = a.width();
            let mut lo = vec![f64::INFINITY; width];
            let mut hi = vec![f64::NEG_INFINITY; width];
            for e in a.values.chunks(width) {
                for (k, &v) in e.iter().enumerate() {
                    lo[k] = lo[k].min(v);
                    hi[k] = hi[k].max(v);
                }
            }
            let list = |v: &[f64]| {
                let items: Vec<String> = v
                    .iter()
                    .map(|&x| {
                        if a.component == Component::F32 {
                            format!("{:?}", x as f32)
                        } else {
                            format!("{}", x.round())
                        }
                    })
                    .collect();
                items.join(",")
            };
            let _ = write!(s, r#","min":[{}],"max":[{}]"#, list(&lo), list(&hi));
        }
        s.push('}');
        push(&mut self.accessors, &s)
    }

    /// Adds a mesh of one primitive (its JSON, `{"attributes":{…},…}`); returns its index.
    pub fn mesh(&mut self, primitive: &str) -> usize {
        let m = format!(r#"{{"primitives":[{primitive}]}}"#);
        push(&mut self.meshes, &m)
    }

    /// Adds a mesh given whole (`{"primitives":[…],…}`); returns its index.
    pub fn mesh_json(&mut self, mesh: &str) -> usize {
        push(&mut self.meshes, mesh)
    }

    /// Adds a material (its JSON); returns its index.
    pub fn material(&mut self, json: &str) -> usize {
        push(&mut self.materials, json)
    }

    /// Adds a camera (its JSON); returns its index.
    pub fn camera(&mut self, json: &str) -> usize {
        push(&mut self.cameras, json)
    }

    /// Adds a `KHR_lights_punctual` light (its JSON) and lists the extension; returns its
    /// index.
    pub fn light(&mut self, json: &str) -> usize {
        if !self
            .extensions_used
            .iter()
            .any(|e| e == "KHR_lights_punctual")
        {
            self.extensions_used.push("KHR_lights_punctual".into());
        }
        push(&mut self.lights, json)
    }

    /// Adds an image stored in the buffer (PNG bytes); returns its index.
    pub fn png_image(&mut self, png: &[u8]) -> usize {
        let view = self.view(png, None, None);
        let json = format!(r#"{{"bufferView":{view},"mimeType":"image/png"}}"#);
        push(&mut self.images, &json)
    }

    /// Adds a sampler (its JSON); returns its index.
    pub fn sampler(&mut self, json: &str) -> usize {
        push(&mut self.samplers, json)
    }

    /// Adds a texture (its JSON, `{"source":…,"sampler":…}`); returns its index.
    pub fn texture(&mut self, json: &str) -> usize {
        push(&mut self.textures, json)
    }

    /// Adds a node (its JSON); returns its index.
    pub fn node(&mut self, json: &str) -> usize {
        push(&mut self.nodes, json)
    }

    /// The buffer's length so far, in bytes.
    pub fn buffer_len(&self) -> usize {
        self.bin.len()
    }

    fn child_indices(&self) -> Vec<usize> {
        let mut children = Vec::new();
        for n in &self.nodes {
            if let Some(at) = n.find(r#""children":["#) {
                let rest = &n[at + 12..];
                let list = &rest[..rest.find(']').unwrap_or(0)];
                children.extend(
                    list.split(',')
                        .filter_map(|c| c.trim().parse::<usize>().ok()),
                );
            }
        }
        children
    }

    /// The document's JSON, its buffer referred to by `uri` (`None`: the GLB's own chunk).
    fn json_with(&self, uri: Option<&str>) -> String {
        let roots = self.roots.clone().unwrap_or_else(|| {
            let children = self.child_indices();
            (0..self.nodes.len())
                .filter(|i| !children.contains(i))
                .collect()
        });
        let list = |items: &[String]| items.join(",");
        let mut s = format!(
            r#"{{"asset":{{"version":"2.0","generator":"{}"}},"scene":0,"scenes":[{{"nodes":{roots:?}}}]"#,
            self.generator
        );
        let arrays = [
            ("nodes", &self.nodes),
            ("meshes", &self.meshes),
            ("materials", &self.materials),
            ("cameras", &self.cameras),
            ("accessors", &self.accessors),
            ("bufferViews", &self.views),
            ("images", &self.images),
            ("samplers", &self.samplers),
            ("textures", &self.textures),
        ];
        for (name, items) in arrays {
            if !items.is_empty() {
                let _ = write!(s, r#","{name}":[{}]"#, list(items));
            }
        }
        if !self.lights.is_empty() {
            let _ = write!(
                s,
                r#","extensions":{{"KHR_lights_punctual":{{"lights":[{}]}}}}"#,
                list(&self.lights)
            );
        }
        let quoted = |v: &[String]| {
            v.iter()
                .map(|e| format!("\"{e}\""))
                .collect::<Vec<_>>()
                .join(",")
        };
        if !self.extensions_used.is_empty() {
            let _ = write!(
                s,
                r#","extensionsUsed":[{}]"#,
                quoted(&self.extensions_used)
            );
        }
        if !self.extensions_required.is_empty() {
            let _ = write!(
                s,
                r#","extensionsRequired":[{}]"#,
                quoted(&self.extensions_required)
            );
        }
        if !self.bin.is_empty() {
            match uri {
                Some(u) => {
                    let _ = write!(
                        s,
                        r#","buffers":[{{"uri":"{u}","byteLength":{}}}]"#,
                        self.bin.len()
                    );
                }
                None => {
                    let _ = write!(s, r#","buffers":[{{"byteLength":{}}}]"#, self.bin.len());
                }
            }
        }
        for e in &self.extra {
            s.push(',');
            s.push_str(e);
        }
        s.push('}');
        s
    }

    /// The JSON of a `.glb` (its buffer the binary chunk).
    pub fn json(&self) -> String {
        self.json_with(None)
    }

    /// The buffer's bytes.
    pub fn bin(&self) -> &[u8] {
        &self.bin
    }

    /// Writes `dir/stem.gltf` and `dir/stem.bin`; returns the `.gltf`'s path.
    ///
    /// # Panics
    ///
    /// If the files cannot be written.
    pub fn write_gltf(&self, dir: &Path, stem: &str) -> PathBuf {
        let bin_name = format!("{stem}.bin");
        let path = dir.join(format!("{stem}.gltf"));
        std::fs::write(&path, self.json_with(Some(&bin_name)))
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        if !self.bin.is_empty() {
            std::fs::write(dir.join(&bin_name), &self.bin)
                .unwrap_or_else(|e| panic!("{}: {e}", dir.join(&bin_name).display()));
        }
        path
    }

    /// The bytes of the document as a binary glTF.
    pub fn glb(&self) -> Vec<u8> {
        glb_container(self.json(), self.bin.clone())
    }
}

/// A binary glTF file: the 12-byte header, then `json` and `bin` as its two chunks, each
/// padded to four bytes (the JSON with spaces, the binary with zeros).
pub fn glb_container(json: String, mut bin: Vec<u8>) -> Vec<u8> {
    let mut json = json.into_bytes();
    json.resize(json.len().next_multiple_of(4), b' ');
    bin.resize(bin.len().next_multiple_of(4), 0);
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roots_are_the_nodes_no_other_names_as_a_child() {
        let mut w = GltfWriter::new("t");
        w.node(r#"{"children":[2]}"#);
        w.node("{}");
        w.node("{}");
        assert!(
            w.json().contains(r#""scenes":[{"nodes":[0, 1]}]"#),
            "{}",
            w.json()
        );
    }

    #[test]
    fn short_vertex_attributes_are_padded_to_four_bytes() {
        let mut w = GltfWriter::new("t");
        let a = w.accessor(Accessor {
            component: Component::I16,
            normalized: true,
            kind: "VEC3",
            values: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            target: Some(34962),
            bounds: false,
        });
        assert_eq!(a, 0);
        assert_eq!(w.bin().len(), 16);
        assert!(w.json().contains(r#""byteStride":8"#));
        let glb = w.glb();
        assert_eq!(&glb[..4], b"glTF");
        assert_eq!(glb.len() % 4, 0);
    }
}
