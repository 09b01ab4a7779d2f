//! glTF 2.0 geometry: reading `.gltf` (external buffers or data URIs) and `.glb` files into
//! [`Mesh`]es, and flattening a scene's node hierarchy.
//!
//! Errors name the file and the cause, with the JSON path where one applies
//! (`meshes[0].primitives[1].indices`). Every accessor and buffer view is bounds-checked
//! before it is read, so a malformed file gives an error, never a panic.
//!
//! Supported here: triangle lists, strips and fans (points and lines are skipped with a
//! warning); indexed and non-indexed primitives with u8/u16/u32 indices; normalised integer
//! attributes and sparse accessors (through the `gltf` crate's reader); node transforms given as
//! TRS or as a matrix; the default scene or a chosen one. Missing normals are computed with
//! [`NormalWeighting::AngleWeighted`].

use std::path::{Path, PathBuf};

use base64::Engine;
use glam::{Mat4, Vec2, Vec3};
use gltf::accessor::{DataType, Dimensions};
use radiant_scene::{Mesh, NormalWeighting};
use thiserror::Error;

use crate::paths::AssetRoots;

/// Why a glTF file could not be read.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("{file}: {}{cause}", json_path.as_ref().map(|p| format!("{p}: ")).unwrap_or_default())]
pub struct GltfError {
    /// The file.
    pub file: PathBuf,
    /// Where in the JSON, if the problem is in one object.
    pub json_path: Option<String>,
    /// What is wrong.
    pub cause: String,
    /// A file the glTF references that could not be read (one that is missing, say), so that
    /// a watcher can wait for it to appear.
    pub unreadable: Option<PathBuf>,
}

/// Why a URI could not be read: the cause, and the file it named, if it names one.
pub(crate) struct UriError {
    pub cause: String,
    pub unreadable: Option<PathBuf>,
}

impl From<&str> for UriError {
    fn from(cause: &str) -> Self {
        Self {
            cause: cause.to_string(),
            unreadable: None,
        }
    }
}

impl UriError {
    /// The glTF error for this URI of `file`, at `json_path`.
    pub(crate) fn at(self, file: &Path, json_path: Option<String>) -> GltfError {
        GltfError {
            file: file.to_path_buf(),
            json_path,
            cause: self.cause,
            unreadable: self.unreadable,
        }
    }
}

/// A parsed glTF document with its buffers loaded.
pub struct GltfFile {
    /// The file.
    pub path: PathBuf,
    /// The document.
    pub document: gltf::Document,
    /// Buffer data, by buffer index.
    pub buffers: Vec<Vec<u8>>,
    /// The files the buffers were read from (not the glTF itself; nothing for data URIs or
    /// the GLB chunk).
    pub dependencies: Vec<PathBuf>,
    /// The folders its files may come from.
    pub roots: AssetRoots,
    /// Things that were skipped (unsupported primitive modes and the like).
    pub warnings: Vec<String>,
}

impl GltfFile {
    pub(crate) fn err(
        &self,
        json_path: impl Into<Option<String>>,
        cause: impl Into<String>,
    ) -> GltfError {
        GltfError {
            file: self.path.clone(),
            json_path: json_path.into(),
            cause: cause.into(),
            unreadable: None,
        }
    }

    /// Warns, once per file, where primitive `p` uses the attribute types of
    /// `KHR_mesh_quantization` but the file does not require the extension (as the extension
    /// asks); such data is read all the same.
    fn note_quantization(&mut self, p: &gltf::Primitive<'_>, jp: &str) {
        const EXT: &str = "KHR_mesh_quantization";
        let json = self.document.as_json();
        if !uses_quantization(p)
            || json.extensions_required.iter().any(|e| e == EXT)
            || self.warnings.iter().any(|w| w.contains(EXT))
        {
            return;
        }
        let declared = if json.extensions_used.iter().any(|e| e == EXT) {
            "lists it as used but does not require it"
        } else {
            "does not declare it"
        };
        self.warnings.push(format!(
            "{jp}: has attributes of the integer types of {EXT}, but the file {declared}; they are read as the extension specifies"
        ));
    }

    /// Reads and parses `path` and loads every buffer it references, from the file's own
    /// folder and below. See [`open_in`](Self::open_in).
    pub fn open(path: &Path) -> Result<Self, GltfError> {
        Self::open_in(
            path,
            &AssetRoots::new(path.parent().unwrap_or(Path::new("."))),
        )
    }

    /// Reads and parses `path` and loads every buffer it references, refusing any file outside
    /// `roots`: the glTF itself, and every buffer URI (see [`paths`](crate::paths)).
    pub fn open_in(path: &Path, roots: &AssetRoots) -> Result<Self, GltfError> {
        let err = |json_path: Option<String>, cause: String| GltfError {
            file: path.to_path_buf(),
            json_path,
            cause,
            unreadable: None,
        };
        let real = roots
            .confine(path, &path.display().to_string())
            .map_err(|e| err(None, e.to_string()))?;
        let bytes =
            std::fs::read(real).map_err(|e| err(None, format!("cannot read the file: {e}")))?;
        check_glb_header(&bytes).map_err(|e| err(None, e))?;
        precheck_json(&bytes).map_err(|(jp, e)| err(jp, e))?;
        // The header check above covers the parser's known arithmetic on GLB lengths; the catch
        // is a last line of defence so that a malformed file is an error, never a crash.
        let parsed = std::panic::catch_unwind(|| parse_lenient(&bytes)).map_err(|_| {
            err(
                None,
                "not a valid glTF file: the parser failed on it".into(),
            )
        })?;
        let (gltf, mut warnings) =
            parsed.map_err(|e| err(None, format!("not a valid glTF file: {e}")))?;
        let version = &gltf.document.as_json().asset.version;
        if version.split('.').next() != Some("2") {
            return Err(err(
                Some("asset.version".into()),
                format!("glTF version {version} is not supported (only 2.x)"),
            ));
        }
        let base = path.parent().unwrap_or(Path::new("."));
        let mut blob = gltf.blob.clone();
        let mut buffers = Vec::new();
        let mut dependencies = Vec::new();
        for buffer in gltf.document.buffers() {
            let jp = Some(format!("buffers[{}]", buffer.index()));
            let data = match buffer.source() {
                gltf::buffer::Source::Bin => match blob.take() {
                    Some(data) => data,
                    // A buffer without a URI in a .gltf, or after the first in a GLB, is a
                    // placeholder the validator accepts: its bytes are read as zeros. A GLB's
                    // first buffer without its binary chunk is data that is missing.
                    None if buffer.length() <= MAX_PLACEHOLDER_BYTES
                        && (!bytes.starts_with(b"glTF") || buffer.index() > 0) =>
                    {
                        warnings.push(format!(
                            "{}: has no URI and the file no binary chunk; its {} bytes are read as zeros",
                            jp.as_deref().unwrap_or("buffers"),
                            buffer.length()
                        ));
                        vec![0; buffer.length()]
                    }
                    None => {
                        return Err(err(
                            jp,
                            "refers to the GLB binary chunk, but the file has none".into(),
                        ));
                    }
                },
                gltf::buffer::Source::Uri(uri) => {
                    let (data, file) =
                        read_uri(roots, base, uri).map_err(|e| e.at(path, jp.clone()))?;
                    dependencies.extend(file);
                    data
                }
            };
            if data.len() < buffer.length() {
                return Err(err(
                    jp,
                    format!(
                        "declares {} bytes but only {} could be read",
                        buffer.length(),
                        data.len()
                    ),
                ));
            }
            buffers.push(data);
        }
        Ok(Self {
            path: path.to_path_buf(),
            document: gltf.document,
            buffers,
            dependencies,
            roots: roots.clone(),
            warnings,
        })
    }

    /// Checks that an accessor's data lies within its buffer view and buffer, and that one
    /// without a view (zeros, or a sparse accessor's base) is not larger than radiant reads.
    pub(crate) fn check_accessor(&self, a: &gltf::Accessor<'_>, jp: &str) -> Result<(), GltfError> {
        let elem = a.size();
        if a.count() == 0 {
            // glTF requires at least one; the `gltf` crate's reader underflows on none.
            return Err(self.err(jp.to_string(), "has a count of 0; glTF requires at least 1"));
        }
        if a.view().is_none() && a.count() > MAX_VIEWLESS_ELEMENTS {
            return Err(self.err(
                jp.to_string(),
                format!(
                    "has no buffer view and {} elements, more than the {MAX_VIEWLESS_ELEMENTS} radiant reads as zeros",
                    a.count()
                ),
            ));
        }
        if let Some(view) = a.view() {
            let buf_len = self
                .buffers
                .get(view.buffer().index())
                .map_or(0, |b| b.len());
            if view.offset() + view.length() > buf_len {
                return Err(self.err(
                    format!("bufferViews[{}]", view.index()),
                    format!(
                        "bytes {}..{} are past the end of its {buf_len}-byte buffer",
                        view.offset(),
                        view.offset() + view.length()
                    ),
                ));
            }
            let stride = view.stride().unwrap_or(elem);
            if stride < elem {
                return Err(self.err(
                    format!("bufferViews[{}]", view.index()),
                    format!(
                        "its byteStride of {stride} is less than the {elem}-byte elements of accessors[{}]",
                        a.index()
                    ),
                ));
            }
            if a.count() > 0 {
                let end = a.offset() + stride * (a.count() - 1) + elem;
                if end > view.length() {
                    return Err(self.err(
                        jp.to_string(),
                        format!("{} elements from offset {} need {end} bytes, but its buffer view has {}", a.count(), a.offset(), view.length()),
                    ));
                }
            }
        }
        if let Some(sparse) = a.sparse() {
            for (what, view, offset, size) in [
                (
                    "indices",
                    sparse.indices().view(),
                    sparse.indices().offset(),
                    sparse.indices().index_type().size(),
                ),
                (
                    "values",
                    sparse.values().view(),
                    sparse.values().offset(),
                    elem,
                ),
            ] {
                let buf_len = self
                    .buffers
                    .get(view.buffer().index())
                    .map_or(0, |b| b.len());
                let end = view.offset() + offset + size * sparse.count();
                if view.offset() + view.length() > buf_len
                    || offset + size * sparse.count() > view.length()
                    || end > buf_len
                {
                    return Err(self.err(
                        format!("{jp}.sparse.{what}"),
                        "the sparse data is out of bounds".to_string(),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Reads one primitive as a mesh (in the primitive's own space): triangles, or a line or
    /// point list ([`Topology`](radiant_scene::Topology)), with strips, fans and loops
    /// unrolled. `Ok(None)` for a primitive without positions, which glTF says is not drawn.
    pub fn read_primitive(&mut self, mesh: usize, prim: usize) -> Result<Option<Mesh>, GltfError> {
        let jp = format!("meshes[{mesh}].primitives[{prim}]");
        let document = self.document.clone();
        let p = document
            .meshes()
            .nth(mesh)
            .and_then(|m| m.primitives().nth(prim))
            .ok_or_else(|| self.err(jp.clone(), "no such primitive"))?;
        use gltf::mesh::Mode;
        let mode = p.mode();
        let Some(pos_acc) = p.get(&gltf::Semantic::Positions) else {
            // glTF allows it, and asks that such a primitive not be drawn.
            self.warnings
                .push(format!("{jp}: has no POSITION attribute; skipped"));
            return Ok(None);
        };
        self.check_accessor(&pos_acc, &format!("accessors[{}]", pos_acc.index()))?;
        for (_, a) in p.attributes() {
            self.check_accessor(&a, &format!("accessors[{}]", a.index()))?;
        }
        if let Some(a) = p.indices() {
            let at = format!("{jp}.indices (accessors[{}])", a.index());
            self.check_accessor(&a, &at)?;
            if !accessor_is(
                &a,
                &[DataType::U8, DataType::U16, DataType::U32],
                Dimensions::Scalar,
            ) {
                return Err(self.err(
                    at,
                    format!(
                        "is {}; indices must be SCALAR of unsigned byte, short or int",
                        describe(&a)
                    ),
                ));
            }
        }
        // KHR_mesh_quantization widens the attribute types; a file that uses them without
        // requiring the extension is read the same, with a warning (once per file).
        if !accessor_is(&pos_acc, &[DataType::F32], Dimensions::Vec3)
            && !quantized(&pos_acc, QUANTIZED_POSITION, Dimensions::Vec3)
        {
            return Err(self.err(
                format!("accessors[{}]", pos_acc.index()),
                format!(
                    "is {}; POSITION must be VEC3 of float (or, with KHR_mesh_quantization, of byte, short, unsigned byte or unsigned short)",
                    describe(&pos_acc)
                ),
            ));
        }
        self.note_quantization(&p, &jp);
        // The optional attributes radiant reads: one of the wrong type is left out with a
        // warning (and computed where it can be), as unusable data is below.
        let mut usable = |semantic: gltf::Semantic, types: &[DataType], dims: Dimensions| {
            let a = p.get(&semantic)?;
            let widened = match semantic {
                gltf::Semantic::Normals | gltf::Semantic::Tangents => QUANTIZED_DIRECTION,
                gltf::Semantic::TexCoords(_) => QUANTIZED_TEXCOORD,
                _ => &[],
            };
            if accessor_is(&a, types, dims) || quantized(&a, widened, dims) {
                return Some(());
            }
            self.warnings.push(format!(
                "{jp}: {} (accessors[{}]) is {}, which glTF does not allow; ignored",
                semantic.to_string(),
                a.index(),
                describe(&a)
            ));
            None
        };
        let read_normals = usable(gltf::Semantic::Normals, &[DataType::F32], Dimensions::Vec3);
        let read_uvs = usable(
            gltf::Semantic::TexCoords(0),
            &[DataType::F32, DataType::U8, DataType::U16],
            Dimensions::Vec2,
        );
        let read_uvs1 = usable(
            gltf::Semantic::TexCoords(1),
            &[DataType::F32, DataType::U8, DataType::U16],
            Dimensions::Vec2,
        );
        let read_tangents = usable(gltf::Semantic::Tangents, &[DataType::F32], Dimensions::Vec4);
        let colors_dims = p
            .get(&gltf::Semantic::Colors(0))
            .map_or(Dimensions::Vec4, |a| a.dimensions());
        let read_colors = match colors_dims {
            Dimensions::Vec3 | Dimensions::Vec4 => usable(
                gltf::Semantic::Colors(0),
                &[DataType::F32, DataType::U8, DataType::U16],
                colors_dims,
            ),
            _ => usable(gltf::Semantic::Colors(0), &[], Dimensions::Vec4),
        };
        // An accessor without a buffer view (nor sparse data) holds zeros.
        let zeros = |a: Option<gltf::Accessor<'_>>| {
            a.filter(|a| a.view().is_none() && a.sparse().is_none())
                .map(|a| a.count())
        };
        let zero_positions = zeros(Some(pos_acc.clone()));
        let zero_indices = zeros(p.indices());
        let buffers = &self.buffers;
        let reader = p.reader(|b| buffers.get(b.index()).map(|d| d.as_slice()));
        // The reader is bounds-checked above; the catch is a last line of defence against a
        // malformed file the checks did not foresee, so that bad input is an error, not a crash.
        let read = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let attribute = |semantic: gltf::Semantic| p.get(&semantic);
            let positions: Option<Vec<Vec3>> = read_floats::<3>(&pos_acc, buffers)
                .map(|v| v.into_iter().map(Vec3::from).collect());
            let normals: Option<Vec<Vec3>> = read_normals
                .and_then(|()| read_floats::<3>(&attribute(gltf::Semantic::Normals)?, buffers))
                .map(|v| {
                    v.into_iter()
                        .map(|n| Vec3::from(n).normalize_or_zero())
                        .collect()
                });
            let uvs: Option<Vec<Vec2>> = read_uvs
                .and_then(|()| read_floats::<2>(&attribute(gltf::Semantic::TexCoords(0))?, buffers))
                .map(|v| v.into_iter().map(Vec2::from).collect());
            let uvs1: Option<Vec<Vec2>> = read_uvs1
                .and_then(|()| read_floats::<2>(&attribute(gltf::Semantic::TexCoords(1))?, buffers))
                .map(|v| v.into_iter().map(Vec2::from).collect());
            let indices: Option<Vec<u32>> = reader.read_indices().map(|it| it.into_u32().collect());
            let tangents: Option<Vec<glam::Vec4>> = read_tangents
                .and_then(|()| read_floats::<4>(&attribute(gltf::Semantic::Tangents)?, buffers))
                .map(|v| {
                    v.into_iter()
                        .map(|t| {
                            let xyz = Vec3::new(t[0], t[1], t[2]).normalize_or_zero();
                            xyz.extend(if t[3] < 0.0 { -1.0 } else { 1.0 })
                        })
                        .collect()
                });
            let colors: Option<Vec<glam::Vec4>> = read_colors
                .and_then(|()| reader.read_colors(0))
                .map(|it| it.into_rgba_f32().map(glam::Vec4::from).collect());
            (positions, normals, uvs, uvs1, indices, tangents, colors)
        }));
        let (positions, normals, uvs, uvs1, indices, tangents, colors) =
            read.map_err(|_| self.err(jp.clone(), "the accessor data is malformed"))?;
        let positions = positions.or_else(|| zero_positions.map(|n| vec![Vec3::ZERO; n]));
        let indices = indices.or_else(|| zero_indices.map(|n| vec![0; n]));
        let positions =
            positions.ok_or_else(|| self.err(jp.clone(), "its POSITION data could not be read"))?;
        let n = positions.len() as u32;
        let raw: Vec<u32> = indices.unwrap_or_else(|| (0..n).collect());
        if let Some(bad) = raw.iter().find(|&&i| i >= n) {
            return Err(self.err(
                format!("{jp}.indices"),
                format!("index {bad} is past the last of {n} vertices"),
            ));
        }
        use radiant_scene::Topology;
        let topology = match mode {
            Mode::Points => Topology::Points,
            Mode::Lines | Mode::LineLoop | Mode::LineStrip => Topology::Lines,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan => Topology::Triangles,
        };
        let indices = match mode {
            Mode::Points => raw.clone(),
            Mode::Lines => raw[..raw.len() / 2 * 2].to_vec(),
            Mode::LineStrip => raw.windows(2).flatten().copied().collect(),
            Mode::LineLoop => {
                let mut out: Vec<u32> = raw.windows(2).flatten().copied().collect();
                if raw.len() > 2 {
                    out.extend([raw[raw.len() - 1], raw[0]]);
                }
                out
            }
            Mode::Triangles => raw[..raw.len() / 3 * 3].to_vec(),
            Mode::TriangleStrip => {
                let mut out = Vec::new();
                for i in 2..raw.len() {
                    let t = if i % 2 == 0 {
                        [raw[i - 2], raw[i - 1], raw[i]]
                    } else {
                        [raw[i - 1], raw[i - 2], raw[i]]
                    };
                    out.extend(t);
                }
                out
            }
            Mode::TriangleFan => {
                let mut out = Vec::new();
                for i in 2..raw.len() {
                    out.extend([raw[i - 1], raw[i], raw[0]]);
                }
                out
            }
        };
        if let Some(v) = positions.iter().position(|p| !p.is_finite()) {
            return Err(self.err(
                format!("accessors[{}]", pos_acc.index()),
                format!("POSITION of vertex {v} is not finite ({})", positions[v]),
            ));
        }
        let mut mesh = Mesh {
            positions,
            normals: Vec::new(),
            uvs: uvs
                .filter(|u| u.len() == n as usize && u.iter().all(|v| v.is_finite()))
                .unwrap_or_default(),
            uvs1: uvs1
                .filter(|u| u.len() == n as usize && u.iter().all(|v| v.is_finite()))
                .unwrap_or_default(),
            tangents: None,
            colors: colors
                .filter(|c| c.len() == n as usize && c.iter().all(|v| v.is_finite()))
                .unwrap_or_default(),
            indices,
            topology,
        };
        if topology != Topology::Triangles {
            // Lines and points have no surface: they are drawn unlit, and need no normals.
            mesh.normals = vec![Vec3::ZERO; n as usize];
            return Ok(Some(mesh));
        }
        match normals {
            Some(nr)
                if nr.len() == n as usize
                    && nr.iter().all(|v| v.is_finite() && v.length_squared() > 0.0) =>
            {
                mesh.normals = nr
            }
            Some(_) => {
                self.warnings.push(format!("{jp}: NORMAL data is unusable (zero, non-finite or miscounted); computed from the faces"));
                mesh.compute_normals(NormalWeighting::AngleWeighted);
            }
            None => mesh.compute_normals(NormalWeighting::AngleWeighted),
        }
        mesh.tangents = match tangents {
            Some(t) if t.len() == n as usize && t.iter().all(|v| v.is_finite()) => Some(t),
            _ if !mesh.uvs.is_empty() => Some(compute_tangents(&mesh)),
            _ => None,
        };
        Ok(Some(mesh))
    }

    /// Every triangle primitive of `scene` (the default scene if `None`, else the first) with
    /// its node's world matrix, walking the hierarchy. Cycles (invalid glTF) are cut.
    pub fn scene_primitives(
        &self,
        scene: Option<usize>,
    ) -> Result<Vec<(usize, usize, Mat4)>, GltfError> {
        let scene = match scene {
            Some(i) => self
                .document
                .scenes()
                .nth(i)
                .ok_or_else(|| self.err(format!("scenes[{i}]"), "no such scene"))?,
            None => match self
                .document
                .default_scene()
                .or_else(|| self.document.scenes().next())
            {
                Some(s) => s,
                None => return Err(self.err(None, "the file has no scene")),
            },
        };
        let mut out = Vec::new();
        let mut stack: Vec<(gltf::Node<'_>, Mat4, usize)> =
            scene.nodes().map(|n| (n, Mat4::IDENTITY, 0)).collect();
        let limit = self.document.nodes().len() + 1;
        while let Some((node, parent, depth)) = stack.pop() {
            if depth > limit {
                return Err(self.err(
                    format!("nodes[{}]", node.index()),
                    "the node hierarchy has a cycle",
                ));
            }
            let local = Mat4::from_cols_array_2d(&node.transform().matrix());
            let world = parent * local;
            if !world.is_finite() {
                return Err(self.err(
                    format!("nodes[{}]", node.index()),
                    "its transform is not finite",
                ));
            }
            if let Some(mesh) = node.mesh() {
                for p in mesh.primitives() {
                    out.push((mesh.index(), p.index(), world));
                }
            }
            for child in node.children() {
                stack.push((child, world, depth + 1));
            }
        }
        Ok(out)
    }
}

/// Per-vertex tangents from positions, normals and UVs: each triangle's UV-space derivative
/// accumulated at its corners, made orthogonal to the normal (Gram–Schmidt), with the
/// bitangent's handedness in w, as glTF defines it. Degenerate UV mappings get any tangent
/// perpendicular to the normal.
pub fn compute_tangents(mesh: &Mesh) -> Vec<glam::Vec4> {
    let n = mesh.positions.len();
    let mut tan = vec![Vec3::ZERO; n];
    let mut bit = vec![Vec3::ZERO; n];
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
        if a >= n || b >= n || c >= n {
            continue;
        }
        let (e1, e2) = (
            mesh.positions[b] - mesh.positions[a],
            mesh.positions[c] - mesh.positions[a],
        );
        let (d1, d2) = (mesh.uvs[b] - mesh.uvs[a], mesh.uvs[c] - mesh.uvs[a]);
        let det = d1.x * d2.y - d2.x * d1.y;
        if det.abs() < 1e-20 || !det.is_finite() {
            continue;
        }
        let r = 1.0 / det;
        let t_dir = (e1 * d2.y - e2 * d1.y) * r;
        let b_dir = (e2 * d1.x - e1 * d2.x) * r;
        for v in [a, b, c] {
            tan[v] += t_dir;
            bit[v] += b_dir;
        }
    }
    (0..n)
        .map(|i| {
            let nrm = mesh
                .normals
                .get(i)
                .copied()
                .filter(|v| v.is_finite())
                .unwrap_or(Vec3::Y)
                .normalize_or(Vec3::Y);
            let across = tan[i] - nrm * nrm.dot(tan[i]);
            // A UV direction within 10⁻⁴ rad of the normal leaves only rounding across it: as
            // degenerate as one along it. Overflowing UV derivatives (absurd UVs) count too.
            let t = if across.length_squared() <= 1e-8 * tan[i].length_squared()
                || !across.is_finite()
            {
                Vec3::ZERO
            } else {
                across.normalize()
            };
            let t = if t == Vec3::ZERO || !t.is_finite() {
                nrm.any_orthonormal_vector()
            } else {
                t
            };
            // glTF's v runs down the image and a normal map's +y up it (the convention of
            // MikkTSpace on glTF's flipped v): the bitangent `n × t · w` points along −∂p/∂v.
            let w = if nrm.cross(t).dot(bit[i]) > 0.0 {
                -1.0
            } else {
                1.0
            };
            t.extend(w)
        })
        .collect()
}

/// Rejects GLB headers whose declared lengths do not fit the file (the `gltf` crate subtracts
/// before it checks). Non-GLB input passes through to the JSON parser.
fn check_glb_header(bytes: &[u8]) -> Result<(), String> {
    if !bytes.starts_with(b"glTF") {
        return Ok(());
    }
    let word = |at: usize| {
        bytes
            .get(at..at + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    };
    let (Some(version), Some(length)) = (word(4), word(8)) else {
        return Err(format!("a truncated GLB header ({} bytes)", bytes.len()));
    };
    if version != 2 {
        return Err(format!("GLB version {version} is not supported (only 2)"));
    }
    if length < 20 {
        return Err(format!(
            "the GLB header declares a total length of {length} bytes, less than a header and one chunk"
        ));
    }
    if length > bytes.len() {
        return Err(format!(
            "the GLB header declares {length} bytes but the file has {}",
            bytes.len()
        ));
    }
    let mut at = 12;
    while at + 8 <= length {
        let chunk = word(at).unwrap_or(0);
        if at + 8 + chunk > length {
            return Err(format!(
                "a GLB chunk at byte {at} declares {chunk} bytes, past the end of the file"
            ));
        }
        at += 8 + chunk;
    }
    Ok(())
}

/// Checks, before the `gltf` crate validates a document, the references its validation follows
/// without a bounds check (a primitive's POSITION accessor), so that they give an error rather
/// than an index panic inside the crate.
fn precheck_json(bytes: &[u8]) -> Result<(), (Option<String>, String)> {
    let json: std::borrow::Cow<'_, [u8]> = if bytes.starts_with(b"glTF") {
        match gltf::binary::Glb::from_slice(bytes) {
            Ok(glb) => glb.json,
            Err(_) => return Ok(()), // the parser reports it properly
        }
    } else {
        bytes.into()
    };
    // As `parse_lenient` reads it, so that what it then validates has been checked here.
    let root = match gltf::json::Root::from_slice(&json) {
        Ok(root) => root,
        Err(_) => {
            let lenient = gltf::json::deserialize::from_slice::<gltf::json::Value>(&json)
                .ok()
                .and_then(|mut value| {
                    normalize_json(&mut value, &mut Vec::new());
                    gltf::json::deserialize::from_value::<gltf::json::Root>(value).ok()
                });
            match lenient {
                Some(root) => root,
                None => return Ok(()), // a syntax error: the parser reports it properly
            }
        }
    };
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            for (semantic, index) in &prim.attributes {
                if index.value() >= root.accessors.len() {
                    let name = match semantic {
                        gltf::json::validation::Checked::Valid(s) => s.to_string(),
                        gltf::json::validation::Checked::Invalid => "?".to_string(),
                    };
                    return Err((
                        Some(format!("meshes[{m}].primitives[{p}].attributes.{name}")),
                        format!(
                            "accessor {} does not exist (the file has {})",
                            index.value(),
                            root.accessors.len()
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// The largest buffer without data (no URI, no binary chunk) read as zeros; a larger one is
/// an error rather than an allocation a hostile file chose.
const MAX_PLACEHOLDER_BYTES: usize = 1 << 26;

/// Parses a glTF or GLB as the specification allows, where the `gltf` crate's stricter
/// types and validation would refuse it, and returns the document with what was tolerated:
///
/// - a file that parses as is goes on as is; otherwise integers written as floats (`1.0`)
///   become integers, a scene without `nodes` gets an empty list, and animation channels
///   without a target node (`KHR_animation_pointer`'s) are dropped, since radiant plays no
///   animation. If the file still does not parse, the first error is the one reported;
/// - validation runs as the crate's does, except that an accessor without a buffer view (its
///   data is zeros) and a texture without a source (ignored, with a warning) are allowed.
///   Every other validation error rejects the file, with the crate's message.
fn parse_lenient(bytes: &[u8]) -> Result<(gltf::Gltf, Vec<String>), String> {
    use gltf::json::validation::{Error as Invalid, Validate};
    let mut warnings = Vec::new();
    let (json, blob): (std::borrow::Cow<'_, [u8]>, Option<Vec<u8>>) = if bytes.starts_with(b"glTF")
    {
        // Bytes after the length the header declares are not part of the file (the header
        // check has made sure the declared length is there).
        let declared = bytes.get(8..12).map_or(bytes.len(), |b| {
            u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize
        });
        let glb_bytes = if bytes.len() > declared {
            warnings.push(format!(
                "{} bytes after the GLB's declared length are ignored",
                bytes.len() - declared
            ));
            &bytes[..declared]
        } else {
            bytes
        };
        let mut glb = gltf::binary::Glb::from_slice(glb_bytes).map_err(|e| e.to_string())?;
        let blob = glb.bin.take().map(|b| b.into_owned());
        (glb.json, blob)
    } else {
        (bytes.into(), None)
    };
    // Parsed as is first, for the error with its line and column if the file is bad.
    let direct = gltf::json::deserialize::from_slice::<gltf::json::Root>(&json).err();
    let mut value: gltf::json::Value = gltf::json::deserialize::from_slice(&json)
        .map_err(|e| direct.as_ref().map_or(e.to_string(), |d| d.to_string()))?;
    normalize_json(&mut value, &mut warnings);
    let root: gltf::json::Root = gltf::json::deserialize::from_value(value)
        .map_err(|e| direct.as_ref().map_or(e.to_string(), |d| d.to_string()))?;
    let mut fatal = Vec::new();
    root.validate(&root, gltf::json::Path::new, &mut |path, error| {
        let at = path().to_string();
        let allowed = (matches!(error, Invalid::Missing)
            && ((at.starts_with("accessors[") && at.ends_with("].bufferView"))
                || (at.starts_with("textures[") && at.ends_with("].source"))
                || (at.starts_with("meshes[") && at.ends_with(".attributes[\"POSITION\"]"))))
            // The crate knows fewer extensions than radiant reads; radiant checks the
            // required ones itself (`Model::load_in`).
            || (matches!(error, Invalid::Unsupported)
                && at.starts_with("extensionsRequired[")
                && crate::model::SUPPORTED_EXTENSIONS
                    .iter()
                    .any(|e| at.ends_with(&format!("\"{e}\""))));
        if allowed {
            if at.starts_with("textures[") {
                warnings.push(format!(
                    "{}: the texture has no image source; it is ignored",
                    at.trim_end_matches(".source")
                ));
            }
        } else {
            fatal.push((path(), error));
        }
    });
    if !fatal.is_empty() {
        return Err(gltf::Error::Validation(fatal).to_string());
    }
    Ok((
        gltf::Gltf {
            document: gltf::Document::from_json_without_validation(root),
            blob,
        },
        warnings,
    ))
}

/// What [`parse_lenient`] changes in JSON the crate's types refuse but glTF allows.
fn normalize_json(value: &mut gltf::json::Value, warnings: &mut Vec<String>) {
    use gltf::json::Value;
    fn integers(v: &mut Value) {
        match v {
            Value::Number(n) => {
                if let Some(f) = n.as_f64()
                    && !n.is_i64()
                    && !n.is_u64()
                    && f.fract() == 0.0
                    && f.abs() < 9.0e15
                {
                    *v = if f < 0.0 {
                        Value::from(f as i64)
                    } else {
                        Value::from(f as u64)
                    };
                }
            }
            Value::Array(items) => items.iter_mut().for_each(integers),
            Value::Object(map) => map.values_mut().for_each(integers),
            _ => {}
        }
    }
    integers(value);
    let Value::Object(root) = value else {
        return;
    };
    // Enumerations glTF leaves open: an accessor type or a light type this version does not
    // know. The crate's readers would panic on them, so the accessor becomes a SCALAR (any use
    // of it then fails the importer's type checks with a message) and the light emits nothing.
    if let Some(Value::Array(accessors)) = root.get_mut("accessors") {
        const TYPES: [&str; 7] = ["SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4"];
        for (i, a) in accessors.iter_mut().enumerate() {
            if let Some(t) = a.get_mut("type")
                && !t.as_str().is_some_and(|t| TYPES.contains(&t))
            {
                warnings.push(format!("accessors[{i}]: unknown type {t}; read as SCALAR"));
                *t = Value::from("SCALAR");
            }
        }
    }
    if let Some(Value::Array(lights)) = root
        .get_mut("extensions")
        .and_then(|e| e.get_mut("KHR_lights_punctual"))
        .and_then(|l| l.get_mut("lights"))
    {
        for (i, light) in lights.iter_mut().enumerate() {
            if let Value::Object(light) = light
                && !light
                    .get("type")
                    .and_then(Value::as_str)
                    .is_some_and(|t| ["point", "spot", "directional"].contains(&t))
            {
                warnings.push(format!(
                    "KHR_lights_punctual.lights[{i}]: unknown type {}; the light emits nothing",
                    light
                        .get("type")
                        .map_or("(none)".to_string(), |t| t.to_string())
                ));
                light.insert("type".into(), Value::from("point"));
                light.insert("intensity".into(), Value::from(0));
                light.remove("spot");
            }
        }
    }
    if let Some(Value::Array(scenes)) = root.get_mut("scenes") {
        for scene in scenes.iter_mut() {
            if let Value::Object(scene) = scene {
                scene
                    .entry("nodes")
                    .or_insert_with(|| Value::Array(Vec::new()));
            }
        }
    }
    if let Some(Value::Array(animations)) = root.get_mut("animations") {
        for (a, animation) in animations.iter_mut().enumerate() {
            let Some(Value::Array(channels)) = animation.get_mut("channels") else {
                continue;
            };
            let before = channels.len();
            channels.retain(|c| c.get("target").and_then(|t| t.get("node")).is_some());
            if channels.len() < before {
                warnings.push(format!(
                    "animations[{a}]: {} of its channels have no target node and are dropped \
                     (animations are not played)",
                    before - channels.len()
                ));
            }
        }
    }
}

/// The bytes behind a buffer or image URI: a base64 data URI, or a file relative to `base`
/// inside `roots` (returned too, so that it can be watched).
pub(crate) fn read_uri(
    roots: &AssetRoots,
    base: &Path,
    uri: &str,
) -> Result<(Vec<u8>, Option<PathBuf>), UriError> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let Some((_, data)) = rest.split_once(";base64,") else {
            // RFC 2397 without `;base64`: the data are the percent-decoded characters.
            let (_, data) = rest.split_once(',').ok_or("a data URI without a `,`")?;
            return Ok((percent_encoding::percent_decode_str(data).collect(), None));
        };
        return base64::engine::general_purpose::STANDARD
            .decode(data)
            .map(|bytes| (bytes, None))
            .map_err(|e| UriError {
                cause: format!("its data URI is not valid base64: {e}"),
                unreadable: None,
            });
    }
    let path = roots.resolve_uri(base, uri).map_err(|e| UriError {
        cause: e.to_string(),
        unreadable: None,
    })?;
    match std::fs::read(&path) {
        Ok(bytes) => Ok((bytes, Some(path))),
        Err(e) => Err(UriError {
            cause: format!("cannot read {}: {e}", path.display()),
            unreadable: Some(path),
        }),
    }
}

/// The triangles of a glTF file's scene in world space, merged into one mesh, as the
/// benchmark and the tracer's scene loading use them. Returns the mesh and any warnings.
pub fn load_flattened(path: &Path, scene: Option<usize>) -> Result<(Mesh, Vec<String>), GltfError> {
    let mut file = GltfFile::open(path)?;
    let prims = file.scene_primitives(scene)?;
    let mut merged = Mesh::default();
    for (mesh, prim, world) in prims {
        let Some(m) = file
            .read_primitive(mesh, prim)?
            .filter(|m| m.topology == radiant_scene::Topology::Triangles)
        else {
            continue;
        };
        let base = merged.positions.len() as u32;
        let normal = glam::Mat3::from_mat4(world).inverse().transpose();
        let flip = world.determinant() < 0.0;
        merged
            .positions
            .extend(m.positions.iter().map(|p| world.transform_point3(*p)));
        merged.normals.extend(
            m.normals
                .iter()
                .map(|n| (normal * *n).normalize_or(Vec3::Y)),
        );
        for t in m.indices.chunks_exact(3) {
            if flip {
                merged
                    .indices
                    .extend([base + t[0], base + t[2], base + t[1]]);
            } else {
                merged
                    .indices
                    .extend([base + t[0], base + t[1], base + t[2]]);
            }
        }
    }
    if merged.indices.is_empty() {
        return Err(file.err(None, "the scene has no triangles"));
    }
    Ok((merged, file.warnings))
}

/// Whether accessor `a` holds `dims` of one of `types`. The `gltf` crate's readers assume the
/// types glTF allows for each use, and panic on others.
fn accessor_is(a: &gltf::Accessor<'_>, types: &[DataType], dims: Dimensions) -> bool {
    types.contains(&a.data_type()) && a.dimensions() == dims
}

/// The most elements an accessor without a buffer view may have (its data are zeros, or a
/// sparse accessor's substitutions over zeros): 2²⁴, more vertices than any mesh radiant
/// draws, so that a count in a bad file cannot ask for terabytes.
const MAX_VIEWLESS_ELEMENTS: usize = 1 << 24;

/// The integer component types `KHR_mesh_quantization` allows for `POSITION`, normalised or
/// not.
const QUANTIZED_POSITION: &[(DataType, Normalized)] = &[
    (DataType::I8, Normalized::Either),
    (DataType::U8, Normalized::Either),
    (DataType::I16, Normalized::Either),
    (DataType::U16, Normalized::Either),
];
/// ... for `NORMAL` and `TANGENT`: normalised signed integers only.
const QUANTIZED_DIRECTION: &[(DataType, Normalized)] = &[
    (DataType::I8, Normalized::Yes),
    (DataType::I16, Normalized::Yes),
];
/// ... for `TEXCOORD_n`: every 8- and 16-bit type, normalised or not.
const QUANTIZED_TEXCOORD: &[(DataType, Normalized)] = QUANTIZED_POSITION;

/// Whether a quantized type must be normalised.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Normalized {
    Yes,
    Either,
}

/// Whether `a` has one of the `KHR_mesh_quantization` types in `allowed` and the shape `dims`.
fn quantized(a: &gltf::Accessor<'_>, allowed: &[(DataType, Normalized)], dims: Dimensions) -> bool {
    a.dimensions() == dims
        && allowed
            .iter()
            .any(|&(t, n)| t == a.data_type() && (n == Normalized::Either || a.normalized()))
}

/// Whether `p` has an attribute radiant reads in a type only `KHR_mesh_quantization` allows.
fn uses_quantization(p: &gltf::Primitive<'_>) -> bool {
    p.attributes().any(|(semantic, a)| {
        let core_integer = matches!(
            semantic,
            gltf::Semantic::TexCoords(_) | gltf::Semantic::Colors(_)
        ) && a.normalized()
            && matches!(a.data_type(), DataType::U8 | DataType::U16);
        !core_integer
            && a.data_type() != DataType::F32
            && matches!(
                semantic,
                gltf::Semantic::Positions
                    | gltf::Semantic::Normals
                    | gltf::Semantic::Tangents
                    | gltf::Semantic::TexCoords(_)
            )
    })
}

/// The elements of an accessor of `N` components as floats, dequantised as glTF specifies:
/// a normalised integer `c` of `b` bits maps to `c / (2ᵇ − 1)` unsigned and to
/// `max(c / (2ᵇ⁻¹ − 1), −1)` signed; an unnormalised one to its value (the node's transform
/// then carries the dequantising scale and offset). Sparse accessors are read too. `None`
/// where the data cannot be read (or the type is `UNSIGNED_INT`, which no attribute allows).
pub(crate) fn read_floats<const N: usize>(
    a: &gltf::Accessor<'_>,
    buffers: &[Vec<u8>],
) -> Option<Vec<[f32; N]>>
where
    [f32; N]: gltf::accessor::Item,
    [i8; N]: gltf::accessor::Item,
    [u8; N]: gltf::accessor::Item,
    [i16; N]: gltf::accessor::Item,
    [u16; N]: gltf::accessor::Item,
{
    use gltf::accessor::Iter;
    let get = |b: gltf::Buffer<'_>| buffers.get(b.index()).map(|d| d.as_slice());
    fn convert<T: Copy, const N: usize>(
        items: impl Iterator<Item = [T; N]>,
        f: impl Fn(T) -> f32,
    ) -> Vec<[f32; N]> {
        items.map(|v| v.map(&f)).collect()
    }
    let norm = a.normalized();
    Some(match a.data_type() {
        DataType::F32 => Iter::<[f32; N]>::new(a.clone(), get)?.collect(),
        DataType::I8 => convert(Iter::<[i8; N]>::new(a.clone(), get)?, |c| {
            dequantize(c.into(), 127.0, true, norm)
        }),
        DataType::U8 => convert(Iter::<[u8; N]>::new(a.clone(), get)?, |c| {
            dequantize(c.into(), 255.0, false, norm)
        }),
        DataType::I16 => convert(Iter::<[i16; N]>::new(a.clone(), get)?, |c| {
            dequantize(c.into(), 32767.0, true, norm)
        }),
        DataType::U16 => convert(Iter::<[u16; N]>::new(a.clone(), get)?, |c| {
            dequantize(c.into(), 65535.0, false, norm)
        }),
        DataType::U32 => return None,
    })
}

/// The elements of a SCALAR accessor as floats, dequantised as [`read_floats`] does.
pub(crate) fn read_scalars(a: &gltf::Accessor<'_>, buffers: &[Vec<u8>]) -> Option<Vec<f32>> {
    use gltf::accessor::Iter;
    let get = |b: gltf::Buffer<'_>| buffers.get(b.index()).map(|d| d.as_slice());
    let norm = a.normalized();
    Some(match a.data_type() {
        DataType::F32 => Iter::<f32>::new(a.clone(), get)?.collect(),
        DataType::I8 => Iter::<i8>::new(a.clone(), get)?
            .map(|c| dequantize(c.into(), 127.0, true, norm))
            .collect(),
        DataType::U8 => Iter::<u8>::new(a.clone(), get)?
            .map(|c| dequantize(c.into(), 255.0, false, norm))
            .collect(),
        DataType::I16 => Iter::<i16>::new(a.clone(), get)?
            .map(|c| dequantize(c.into(), 32767.0, true, norm))
            .collect(),
        DataType::U16 => Iter::<u16>::new(a.clone(), get)?
            .map(|c| dequantize(c.into(), 65535.0, false, norm))
            .collect(),
        DataType::U32 => return None,
    })
}

/// An integer component `c` as glTF reads it: `c / max` when normalised (at least −1 when
/// signed), `c` itself otherwise.
fn dequantize(c: f32, max: f32, signed: bool, norm: bool) -> f32 {
    match (norm, signed) {
        (false, _) => c,
        (true, true) => (c / max).max(-1.0),
        (true, false) => c / max,
    }
}

/// An accessor's shape and component type, as glTF names them: "VEC3 of float".
pub(crate) fn describe(a: &gltf::Accessor<'_>) -> String {
    let dims = match a.dimensions() {
        Dimensions::Scalar => "SCALAR",
        Dimensions::Vec2 => "VEC2",
        Dimensions::Vec3 => "VEC3",
        Dimensions::Vec4 => "VEC4",
        Dimensions::Mat2 => "MAT2",
        Dimensions::Mat3 => "MAT3",
        Dimensions::Mat4 => "MAT4",
    };
    let ty = match a.data_type() {
        DataType::I8 => "byte",
        DataType::U8 => "unsigned byte",
        DataType::I16 => "short",
        DataType::U16 => "unsigned short",
        DataType::U32 => "unsigned int",
        DataType::F32 => "float",
    };
    format!("{dims} of {ty}")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A UV direction along the vertex normal, exactly or 10⁻⁷ off it (bad data, or a normal
    /// map's tangent on a face seen edge-on in UV), gives the same fallback tangent: one
    /// perpendicular to the normal, never a direction made of rounding.
    #[test]
    fn a_tangent_nearly_along_the_normal_falls_back_as_one_along_it() {
        let mesh = |off: f32| Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Z],
            normals: vec![Vec3::new(1.0, off, off).normalize(); 3],
            uvs: vec![glam::Vec2::ZERO, glam::Vec2::X, glam::Vec2::Y],
            indices: vec![0, 2, 1],
            ..Mesh::default()
        };
        // (The fallback itself turns with the signs of the normal's components, as any field of
        // tangents over the sphere must somewhere; the same signs give the same one.)
        let exact = compute_tangents(&mesh(0.0));
        for off in [1e-7f32, 1e-5, -1e-7] {
            let t = compute_tangents(&mesh(off));
            for (a, b) in t.iter().zip(&exact) {
                assert!(
                    off < 0.0 || (a.truncate() - b.truncate()).length() < 1e-3,
                    "{off}: {a} against {b}"
                );
                let n = Vec3::new(1.0, off, off).normalize();
                assert!(
                    a.truncate().dot(n).abs() < 1e-5,
                    "{off}: {a} not across {n}"
                );
            }
        }
    }

    #[test]
    fn lenient_parsing_accepts_what_the_specification_allows() {
        let json = br#"{"asset":{"version":"2.0"},"scene":0.0,"scenes":[{}],
            "accessors":[{"componentType":5126,"count":3.0,"type":"VEC5"}],
            "textures":[{}],
            "animations":[{"channels":[{"sampler":0,"target":{"path":"pointer"}}],
                           "samplers":[{"input":0,"output":0}]}],
            "extensions":{"KHR_lights_punctual":{"lights":[{"type":"area","intensity":5}]}}}"#;
        let (gltf, warnings) = parse_lenient(json).unwrap_or_else(|e| panic!("{e}"));
        let root = gltf.document.as_json();
        assert_eq!(
            root.accessors[0].count.0, 3,
            "an integer written as a float"
        );
        assert_eq!(root.scenes[0].nodes.len(), 0, "a scene without nodes");
        assert_eq!(
            root.animations[0].channels.len(),
            0,
            "a channel without a node"
        );
        let text = warnings.join("\n");
        for expected in [
            "accessors[0]: unknown type \"VEC5\"; read as SCALAR",
            "textures[0]: the texture has no image source; it is ignored",
            "animations[0]: 1 of its channels have no target node",
            "KHR_lights_punctual.lights[0]: unknown type \"area\"; the light emits nothing",
        ] {
            assert!(text.contains(expected), "missing {expected:?} in:\n{text}");
        }
        // A genuine error keeps the parser's own message, with its line and column.
        let bad = br#"{"asset":{"version":"2.0"},"accessors":[{"componentType":5126,"count":1.5,"type":"SCALAR"}]}"#;
        let e = parse_lenient(bad).unwrap_err();
        assert!(e.contains("1.5") && e.contains("line 1"), "{e}");
        // Every other validation error still rejects the file.
        let dangling = br#"{"asset":{"version":"2.0"},"scenes":[{"nodes":[4]}]}"#;
        let e = parse_lenient(dangling).unwrap_err();
        assert!(e.starts_with("invalid glTF: scenes[0].nodes[0]"), "{e}");
    }
}
