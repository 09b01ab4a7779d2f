//! Mutation fuzzing of the importers, on the stable toolchain: glTF (JSON, GLB and their
//! buffers), scene TOML, images and MERL tables. No input may panic (even one the loaders
//! catch), hang (each has `PER_INPUT` to finish) or grow the process past `MAX_RSS`.
//!
//! - Seed corpus: the sample models of `../shared/testdata/gltf` (the small ones, with the
//!   buffers and images beside them), its `_tricky` files, the scene files and measured table
//!   of `assets/`, the images found among the models and in `docs/`, and a triangle written
//!   here as .gltf and .glb (so that every target has seeds without the third-party data).
//! - Mutations: bytes (bit flips, random and boundary values, deleted, inserted, repeated and
//!   truncated runs), JSON structure (numbers set to boundary values, values of the wrong type,
//!   removed and duplicated members and elements, accessor counts and offsets, view lengths
//!   and strides, buffer lengths, indices pointing elsewhere), and GLB chunk lengths.
//! - Time: `RADIANT_FUZZ_SECS` (default 40), shared among the targets in turn; the inputs are
//!   a function of `RADIANT_FUZZ_SEED` (default 1) and their number, printed on a finding.
//! - Findings: written to `target/tmp/fuzz-findings/<target>-<n>/` with the test failing;
//!   copy that folder into `tests/fuzz-regressions/`, where
//!   `every_kept_finding_loads_without_a_panic` runs each one on every test run. An input
//!   that aborts the process (an allocation too large to be made aborts rather than panics)
//!   is left in `target/tmp/fuzz-current/`, where each input is written before it is read.

mod common;

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use common::{PANICS, count_panics};
use gltf::json::Value;
use radiant_assets::{ColorSpace, Model, Sampler, decode_texture};
use radiant_scene::{MeasuredBrdf, Scene};
use radiant_testdata::rng::SplitMix64;

/// The longest one input may take (a debug build; the slowest seed loads in well under 1 s).
const PER_INPUT: Duration = Duration::from_secs(20);
/// The largest resident size the process may reach.
const MAX_RSS: u64 = 3 << 30;
/// Seeds larger than this are left out (each run should try many inputs).
const MAX_SEED_BYTES: u64 = 1_200_000;

/// The shared seeded generator, with what the mutations draw.
struct Rng(SplitMix64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0.next_u64()
    }
    fn below(&mut self, n: usize) -> usize {
        self.0.below(n as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 <= p
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Target {
    Gltf,
    Glb,
    Toml,
    Image,
    Merl,
}

impl Target {
    const ALL: [Target; 5] = [
        Target::Gltf,
        Target::Glb,
        Target::Toml,
        Target::Image,
        Target::Merl,
    ];

    fn name(self) -> &'static str {
        match self {
            Target::Gltf => "gltf",
            Target::Glb => "glb",
            Target::Toml => "toml",
            Target::Image => "image",
            Target::Merl => "merl",
        }
    }

    /// Which target a kept finding's main file belongs to, by its extension.
    fn of(path: &Path) -> Option<Target> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "gltf" => Target::Gltf,
            "glb" => Target::Glb,
            "toml" => Target::Toml,
            "png" | "jpg" | "jpeg" => Target::Image,
            "binary" => Target::Merl,
            _ => return None,
        })
    }
}

/// An input: its main file and the files beside it (a .gltf's buffers and images).
#[derive(Clone)]
struct Input {
    target: Target,
    main: String,
    files: Vec<(String, Vec<u8>)>,
}

impl Input {
    fn main_bytes(&mut self) -> &mut Vec<u8> {
        let main = self.main.clone();
        &mut self
            .files
            .iter_mut()
            .find(|(n, _)| *n == main)
            .expect("the main file")
            .1
    }
}

fn seed_corpus() -> Vec<Input> {
    let mut corpus = Vec::new();
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    let read = |p: &Path| std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let mut scenes = Vec::new();
    common::files(&assets.join("scenes"), &mut scenes, &[".toml"]);
    for p in scenes {
        corpus.push(single(Target::Toml, &p, read(&p)));
    }
    // The repository's own images, and a triangle as .gltf and .glb: every target has seeds
    // even without the third-party data.
    let mut images = Vec::new();
    common::files(&assets.join("../docs"), &mut images, &[".png"]);
    for p in images {
        if std::fs::metadata(&p).is_ok_and(|m| m.len() < 300_000) {
            corpus.push(single(Target::Image, &p, read(&p)));
        }
    }
    let (json, bin) = triangle();
    corpus.push(Input {
        target: Target::Gltf,
        main: "triangle.gltf".into(),
        files: vec![
            ("triangle.gltf".into(), json.clone().into_bytes()),
            ("triangle.bin".into(), bin.clone()),
        ],
    });
    let glb_json = json.replace(r#""uri":"triangle.bin","#, "");
    corpus.push(Input {
        target: Target::Glb,
        main: "triangle.glb".into(),
        files: vec![("triangle.glb".into(), glb(glb_json.as_bytes(), &bin))],
    });
    let merl = assets.join("brdfs/gltf-gold-roughness-0.5.binary");
    corpus.push(single(Target::Merl, &merl, read(&merl)));
    let small = MeasuredBrdf::from_fn([2, 3, 4], |a, b, c| [a, b, c]).unwrap();
    corpus.push(Input {
        target: Target::Merl,
        main: "small.binary".into(),
        files: vec![("small.binary".into(), small.to_merl())],
    });
    if let Some(root) = common::testdata("the_importers_survive_mutated_inputs") {
        let mut models = Vec::new();
        common::files(&root, &mut models, &[".gltf", ".glb"]);
        for p in models {
            let size = std::fs::metadata(&p).map_or(u64::MAX, |m| m.len());
            if size > MAX_SEED_BYTES {
                continue;
            }
            let is_glb = p.extension().is_some_and(|e| e.eq_ignore_ascii_case("glb"));
            let target = if is_glb { Target::Glb } else { Target::Gltf };
            let mut input = single(target, &p, read(&p));
            // A .gltf's external buffers and images travel with it (where they are small).
            if !is_glb && let Some(dir) = p.parent() {
                let mut total = size;
                let mut siblings: Vec<PathBuf> = std::fs::read_dir(dir)
                    .map(|d| d.flatten().map(|e| e.path()).collect())
                    .unwrap_or_default();
                siblings.sort();
                for s in siblings {
                    let name = s
                        .file_name()
                        .unwrap_or_default()
                        .to_string_lossy()
                        .to_string();
                    let ext = s
                        .extension()
                        .map(|e| e.to_string_lossy().to_ascii_lowercase());
                    let wanted = matches!(ext.as_deref(), Some("bin" | "png" | "jpg" | "jpeg"));
                    let len = std::fs::metadata(&s).map_or(u64::MAX, |m| m.len());
                    if !wanted || !s.is_file() || total + len > 2 * MAX_SEED_BYTES {
                        continue;
                    }
                    total += len;
                    if ext.as_deref() != Some("bin") && len < 300_000 {
                        corpus.push(single(Target::Image, &s, read(&s)));
                    }
                    input.files.push((name, read(&s)));
                }
            }
            corpus.push(input);
        }
    }
    corpus
}

/// A one-triangle glTF (its JSON, with the buffer `triangle.bin`) and the buffer: positions,
/// normals, UVs and 16-bit indices.
fn triangle() -> (String, Vec<u8>) {
    let mut bin = Vec::new();
    for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        bin.extend(v.to_le_bytes());
    }
    for v in [0.0f32, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0] {
        bin.extend(v.to_le_bytes());
    }
    for v in [0.0f32, 0.0, 1.0, 0.0, 0.0, 1.0] {
        bin.extend(v.to_le_bytes());
    }
    for i in [0u16, 1, 2, 0] {
        bin.extend(i.to_le_bytes());
    }
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0,"translation":[0,0,-2]}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2}},"indices":3,"material":0}}]}}],"materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[0.8,0.2,0.1,1]}}}}],"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},{{"bufferView":0,"byteOffset":36,"componentType":5126,"count":3,"type":"VEC3"}},{{"bufferView":1,"componentType":5126,"count":3,"type":"VEC2"}},{{"bufferView":2,"componentType":5123,"count":3,"type":"SCALAR"}}],"bufferViews":[{{"buffer":0,"byteLength":72}},{{"buffer":0,"byteOffset":72,"byteLength":24}},{{"buffer":0,"byteOffset":96,"byteLength":6}}],"buffers":[{{"uri":"triangle.bin","byteLength":{}}}]}}"#,
        bin.len()
    );
    (json, bin)
}

fn single(target: Target, path: &Path, bytes: Vec<u8>) -> Input {
    let main = path.file_name().unwrap().to_string_lossy().to_string();
    Input {
        target,
        main: main.clone(),
        files: vec![(main, bytes)],
    }
}

const BOUNDARY_U32: [u32; 10] = [
    0,
    1,
    2,
    3,
    0x7f,
    0xff,
    0xffff,
    0x7fff_ffff,
    0x8000_0000,
    u32::MAX,
];

/// One to eight byte-level changes.
fn mutate_bytes(rng: &mut Rng, bytes: &mut Vec<u8>) {
    for _ in 0..1 + rng.below(8) {
        let len = bytes.len();
        let at = rng.below(len.max(1));
        match rng.below(8) {
            0 if len > 0 => bytes[at] ^= 1 << rng.below(8),
            1 if len > 0 => bytes[at] = rng.next() as u8,
            2 if len >= 4 => {
                let at = rng.below(len - 3);
                let v = BOUNDARY_U32[rng.below(BOUNDARY_U32.len())];
                bytes[at..at + 4].copy_from_slice(&v.to_le_bytes());
            }
            3 if len > 0 => {
                let n = 1 + rng.below(64.min(len - at));
                bytes.drain(at..at + n.min(len - at));
            }
            4 => {
                let n = 1 + rng.below(64);
                let fill: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
                bytes.splice(at..at, fill);
            }
            5 if len > 0 => {
                let n = 1 + rng.below(256.min(len - at));
                let run = bytes[at..at + n].to_vec();
                let to = rng.below(len);
                bytes.splice(to..to, run);
            }
            6 if len > 0 => bytes.truncate(rng.below(len)),
            _ if len > 0 => {
                let b = [0u8, 0xff, 0x7f, 0x80, b'"', b'{', b'[', b'0', b'-', b'.'][rng.below(10)];
                bytes[at] = b;
            }
            _ => bytes.push(rng.next() as u8),
        }
    }
}

/// The paths of every value in `v` (object keys and array indices).
fn value_paths(v: &Value, path: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    out.push(path.clone());
    match v {
        Value::Object(m) => {
            for (k, child) in m {
                path.push(Step::Key(k.clone()));
                value_paths(child, path, out);
                path.pop();
            }
        }
        Value::Array(a) => {
            for (i, child) in a.iter().enumerate() {
                path.push(Step::Index(i));
                value_paths(child, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Index(usize),
}

fn at_path<'v>(v: &'v mut Value, path: &[Step]) -> Option<&'v mut Value> {
    let mut v = v;
    for s in path {
        v = match (s, v) {
            (Step::Key(k), Value::Object(m)) => m.get_mut(k)?,
            (Step::Index(i), Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(v)
}

/// A number glTF readers get wrong: boundaries of every integer width, negatives, fractions,
/// and huge values.
fn boundary_number(rng: &mut Rng) -> Value {
    let n: f64 = [
        -1.0,
        0.0,
        1.0,
        2.0,
        3.0,
        4.0,
        255.0,
        256.0,
        65535.0,
        65536.0,
        2147483647.0,
        2147483648.0,
        4294967295.0,
        4294967296.0,
        1e15,
        1e300,
        -1e300,
        0.5,
        -0.0,
        5121.0,
        5123.0,
        5125.0,
        5126.0,
        34962.0,
    ][rng.below(24)];
    if n.fract() == 0.0 && n.abs() < 9e15 {
        Value::from(n as i64)
    } else {
        serde_json_number(n)
    }
}

fn serde_json_number(n: f64) -> Value {
    gltf::json::deserialize::from_str(&format!("{n:e}")).unwrap_or(Value::Null)
}

/// One to four structural changes of a glTF's JSON.
fn mutate_json(rng: &mut Rng, v: &mut Value) {
    for _ in 0..1 + rng.below(4) {
        // Half the time, a field where the importer's arithmetic lives.
        if rng.chance(0.5) {
            let fields: [(&str, &str); 10] = [
                ("accessors", "count"),
                ("accessors", "byteOffset"),
                ("accessors", "componentType"),
                ("accessors", "bufferView"),
                ("bufferViews", "byteLength"),
                ("bufferViews", "byteOffset"),
                ("bufferViews", "byteStride"),
                ("buffers", "byteLength"),
                ("images", "bufferView"),
                ("textures", "source"),
            ];
            let (array, field) = fields[rng.below(fields.len())];
            if let Some(Value::Array(items)) = v.get_mut(array)
                && !items.is_empty()
            {
                let i = rng.below(items.len());
                if let Value::Object(m) = &mut items[i] {
                    m.insert(field.into(), boundary_number(rng));
                    continue;
                }
            }
        }
        let mut paths = Vec::new();
        value_paths(v, &mut Vec::new(), &mut paths);
        let path = paths[rng.below(paths.len())].clone();
        let choice = rng.below(6);
        let Some(target) = at_path(v, &path) else {
            continue;
        };
        match (choice, &mut *target) {
            (0 | 1, Value::Number(_)) => *target = boundary_number(rng),
            (0, Value::String(s)) => {
                *s = [
                    "",
                    "../outside.bin",
                    "/etc/passwd",
                    "data:application/octet-stream;base64,AAAA",
                    "data:;base64,!!!",
                    "http://example.com/x.bin",
                    "a%2e%2e/b",
                    "SCALAR",
                    "MAT4",
                ][rng.below(9)]
                .to_string()
            }
            (1, Value::Array(a)) if !a.is_empty() => {
                let i = rng.below(a.len());
                let dup = a[i].clone();
                a.insert(rng.below(a.len() + 1), dup);
            }
            (2, Value::Array(a)) if !a.is_empty() => {
                a.remove(rng.below(a.len()));
            }
            (2, Value::Object(m)) if !m.is_empty() => {
                let keys: Vec<String> = m.keys().cloned().collect();
                m.remove(&keys[rng.below(keys.len())]);
            }
            (3, _) => {
                *target = [
                    Value::Null,
                    Value::Bool(true),
                    Value::from("x"),
                    Value::Array(Vec::new()),
                    Value::Object(Default::default()),
                    Value::from(-1),
                ][rng.below(6)]
                .clone()
            }
            (4, Value::Object(m)) => {
                let keys = ["indices", "material", "mesh", "children", "camera", "scene"];
                m.insert(keys[rng.below(keys.len())].into(), boundary_number(rng));
            }
            _ => *target = boundary_number(rng),
        }
    }
}

/// The JSON chunk of a GLB and its binary chunk, or `None` if the container is broken.
fn split_glb(bytes: &[u8]) -> Option<(Vec<u8>, Vec<u8>)> {
    let word =
        |at: usize| Some(u32::from_le_bytes(bytes.get(at..at + 4)?.try_into().ok()?) as usize);
    let json_len = word(12)?;
    let json = bytes.get(20..20 + json_len)?.to_vec();
    let bin_at = 20 + json_len;
    let bin = match word(bin_at) {
        Some(len) => bytes.get(bin_at + 8..bin_at + 8 + len)?.to_vec(),
        None => Vec::new(),
    };
    Some((json, bin))
}

fn glb(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let mut json = json.to_vec();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::with_capacity(total);
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((json.len() as u32).to_le_bytes());
    out.extend(0x4E4F_534Au32.to_le_bytes());
    out.extend(json);
    if !bin.is_empty() {
        out.extend((bin.len() as u32).to_le_bytes());
        out.extend(0x004E_4942u32.to_le_bytes());
        out.extend(bin);
    }
    out
}

/// A mutant of `seed`: its bytes, its JSON structure (glTF), its GLB chunks, or the buffers
/// and images beside it.
fn mutate(rng: &mut Rng, seed: &Input) -> Input {
    let mut input = seed.clone();
    let structural = rng.chance(0.6);
    match input.target {
        Target::Gltf if structural => {
            let bytes = input.main_bytes();
            if let Ok(mut v) = gltf::json::deserialize::from_slice::<Value>(bytes) {
                mutate_json(rng, &mut v);
                *bytes = gltf::json::serialize::to_vec(&v).unwrap_or_default();
            } else {
                mutate_bytes(rng, bytes);
            }
        }
        Target::Glb if structural => {
            let bytes = input.main_bytes();
            match split_glb(bytes) {
                Some((json, mut bin)) => {
                    let json = match gltf::json::deserialize::from_slice::<Value>(&json) {
                        Ok(mut v) if rng.chance(0.7) => {
                            mutate_json(rng, &mut v);
                            gltf::json::serialize::to_vec(&v).unwrap_or_default()
                        }
                        _ => json,
                    };
                    if rng.chance(0.3) {
                        mutate_bytes(rng, &mut bin);
                    }
                    let mut out = glb(&json, &bin);
                    // The container's lengths: total, JSON chunk, binary chunk.
                    if rng.chance(0.3) {
                        let at = [8, 12, 20 + json.len().next_multiple_of(4)][rng.below(3)];
                        if at + 4 <= out.len() {
                            let v = BOUNDARY_U32[rng.below(BOUNDARY_U32.len())];
                            out[at..at + 4].copy_from_slice(&v.to_le_bytes());
                        }
                    }
                    *bytes = out;
                }
                None => mutate_bytes(rng, bytes),
            }
        }
        Target::Gltf if input.files.len() > 1 && rng.chance(0.5) => {
            // A buffer or image beside the JSON.
            let i = 1 + rng.below(input.files.len() - 1);
            mutate_bytes(rng, &mut input.files[i].1);
        }
        _ => mutate_bytes(rng, input.main_bytes()),
    }
    input
}

/// What the input's importer says (the error text, or `Ok`).
fn import(dir: &Path, input: &Input) -> Result<(), String> {
    let main = dir.join(&input.main);
    match input.target {
        Target::Gltf | Target::Glb => Model::load(&main, None).map(|_| ()).map_err(|e| {
            let text = e.to_string();
            assert!(
                text.starts_with(&main.display().to_string()),
                "an error that does not name the file: {text}"
            );
            text
        }),
        Target::Toml => {
            let text = String::from_utf8_lossy(&input.files[0].1).to_string();
            let scene = Scene::parse(&text, "fuzz.toml").map_err(|e| e.to_string())?;
            let mut world = hecs::World::new();
            let mut meshes = radiant_assets::Assets::default();
            let mut materials = radiant_assets::Assets::default();
            scene.spawn(&mut world, &mut meshes, &mut materials);
            Ok(())
        }
        Target::Image => decode_texture(&input.files[0].1, ColorSpace::Srgb, Sampler::default())
            .map(|_| ())
            .map_err(|e| e.to_string()),
        Target::Merl => MeasuredBrdf::from_merl(&input.files[0].1)
            .map(|_| ())
            .map_err(|e| e.to_string()),
    }
}

/// The process's resident size, in bytes (0 where /proc is not there).
fn rss() -> u64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1)?.parse::<u64>().ok())
        .map_or(0, |pages| pages * 4096)
}

/// Why an input failed, if it did.
enum Finding {
    Panic(String),
    Hang,
    Memory(u64),
}

/// Writes `input` into `dir` and imports it on a thread of its own, waiting `PER_INPUT`:
/// whether the importer accepted it, or why it is a finding.
fn run(dir: &Path, input: &Input) -> Result<bool, Finding> {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).unwrap();
    for (name, bytes) in &input.files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let before = PANICS.load(Ordering::SeqCst);
    let (tx, rx) = std::sync::mpsc::channel();
    let (d, i) = (dir.to_path_buf(), input.clone());
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| import(&d, &i)));
        let _ = tx.send(r.map(|imported| imported.is_ok()));
    });
    let outcome = match rx.recv_timeout(PER_INPUT) {
        Err(_) => Err(Finding::Hang),
        Ok(Err(_)) => Err(Finding::Panic(
            "a panic (see the test's output above)".into(),
        )),
        Ok(Ok(_)) if PANICS.load(Ordering::SeqCst) != before => Err(Finding::Panic(
            "a panic the importer caught (see the test's output above)".into(),
        )),
        Ok(Ok(accepted)) => match rss() {
            r if r > MAX_RSS => Err(Finding::Memory(r)),
            _ => Ok(accepted),
        },
    };
    if outcome.is_ok() {
        let _ = std::fs::remove_dir_all(dir);
    }
    outcome
}

fn describe(f: &Finding) -> String {
    match f {
        Finding::Panic(s) => s.clone(),
        Finding::Hang => format!("no answer within {PER_INPUT:?}"),
        Finding::Memory(r) => format!("the process grew to {} MiB", r >> 20),
    }
}

#[test]
fn the_importers_survive_mutated_inputs() {
    count_panics();
    let corpus = seed_corpus();
    let secs: u64 = std::env::var("RADIANT_FUZZ_SECS")
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(40);
    let seed: u64 = std::env::var("RADIANT_FUZZ_SEED")
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(1);
    // Where each input is written before it is imported: an input that aborts the process
    // (an allocation too large to be made aborts, it does not panic) is left there.
    let scratch = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-current");
    let findings_dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-findings");
    let by_target: Vec<(Target, Vec<&Input>)> = Target::ALL
        .iter()
        .map(|&t| {
            (
                t,
                corpus.iter().filter(|i| i.target == t).collect::<Vec<_>>(),
            )
        })
        .filter(|(_, seeds)| !seeds.is_empty())
        .collect();
    assert_eq!(
        by_target.len(),
        Target::ALL.len(),
        "the seed corpus lacks targets: {:?}",
        by_target.iter().map(|(t, _)| t.name()).collect::<Vec<_>>()
    );
    let deadline = Instant::now() + Duration::from_secs(secs);
    let mut tried = vec![0usize; by_target.len()];
    let mut rejected = vec![0usize; by_target.len()];
    let mut findings = Vec::new();
    let mut n: u64 = 0;
    while Instant::now() < deadline && findings.is_empty() {
        let k = (n % by_target.len() as u64) as usize;
        let (target, seeds) = &by_target[k];
        // Each input depends on the seed and its number alone.
        let mut rng = Rng(SplitMix64(seed ^ n.wrapping_mul(0x2545_f491_4f6c_dd1d)));
        let base = seeds[rng.below(seeds.len())];
        let input = mutate(&mut rng, base);
        tried[k] += 1;
        match run(&scratch, &input) {
            Ok(true) => {}
            Ok(false) => rejected[k] += 1,
            Err(f) => {
                let keep = findings_dir.join(format!("{}-{n}", target.name()));
                let _ = std::fs::remove_dir_all(&keep);
                std::fs::create_dir_all(&keep).unwrap();
                for (name, bytes) in &input.files {
                    std::fs::write(keep.join(name), bytes).unwrap();
                }
                findings.push(format!(
                    "{} input {n} (RADIANT_FUZZ_SEED={seed}), a mutant of {}: {}; kept in {}",
                    target.name(),
                    base.main,
                    describe(&f),
                    keep.display()
                ));
            }
        }
        n += 1;
    }
    let _ = std::fs::remove_dir_all(&scratch);
    for (k, (target, seeds)) in by_target.iter().enumerate() {
        println!(
            "{}: {} mutants of {} seeds in {secs} s; {} rejected with an error, the rest imported",
            target.name(),
            tried[k],
            seeds.len(),
            rejected[k]
        );
    }
    assert!(
        findings.is_empty(),
        "the fuzzer found inputs that fail: copy each folder into crates/radiant-assets/tests/fuzz-regressions/ once fixed\n{}",
        findings.join("\n")
    );
}

#[test]
fn every_kept_finding_loads_without_a_panic() {
    count_panics();
    let kept = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-regressions");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&kept)
        .unwrap_or_else(|e| panic!("{}: {e}", kept.display()))
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    let scratch =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fuzz-kept-{}", std::process::id()));
    let mut failures = Vec::new();
    for dir in &dirs {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .collect();
        files.sort();
        let main = files
            .iter()
            .find(|p| {
                matches!(
                    Target::of(p),
                    Some(Target::Gltf | Target::Glb | Target::Toml | Target::Merl)
                )
            })
            .or_else(|| files.iter().find(|p| Target::of(p).is_some()))
            .unwrap_or_else(|| panic!("{}: no file of a fuzzed kind", dir.display()));
        let input = Input {
            target: Target::of(main).unwrap(),
            main: main.file_name().unwrap().to_string_lossy().to_string(),
            files: files
                .iter()
                .map(|p| {
                    (
                        p.file_name().unwrap().to_string_lossy().to_string(),
                        std::fs::read(p).unwrap(),
                    )
                })
                .collect(),
        };
        if let Err(f) = run(&scratch, &input) {
            failures.push(format!("{}: {}", dir.display(), describe(&f)));
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
    println!("{} kept findings", dirs.len());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
