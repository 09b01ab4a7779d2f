//! An emissive surface is a light: the Cornell box, lit only by its emissive ceiling quad, as a
//! glTF file, gets no default light rig, and its path-traced image matches a converged
//! reference.
//!
//! The box comes from the shared test data (`cornell/mitsuba3-cbox`: Mitsuba 3's OBJ meshes,
//! RGB reflectances, area emitter and camera), turned into a glTF at test time in a temporary
//! folder, so that nothing of it is copied into the repository. The lamp's radiance is
//! `emissiveFactor × KHR_materials_emissive_strength`, and every surface is Lambertian
//! (`KHR_materials_specular` factor 0, roughness 1).
//!
//! The reference, `tests/references/cornell-emissive.exr`, is this test's own render at
//! 8192 spp (`RADIANT_BLESS=1 cargo test --release --test emissive_gltf`). Its image mean,
//! 0.11502, is within 0.04 % of Mitsuba 3's (`scalar_rgb`, 1024 spp, on the same
//! `cbox-rgb.xml` at 64×64: 0.11507), measured once by hand. Metric: linear radiance, the
//! relative difference of the image means and the per-pixel relative error
//! (`radiant::crates::raster::testing::compare_hdr_with_reference`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use radiant::crates::raster::testing::{
    HdrTolerance, blessing, compare_hdr_against, compare_hdr_with_reference,
};
use radiant::output::downsample;
use radiant::{
    Backend, DefaultLights, FrameSettings, Integrator, LoadOptions, RadiosityOutcome, Renderer,
    Shading, TraceSettings, load_world,
};

/// The image's side, in pixels.
const SIDE: u32 = 64;
/// Samples per pixel side of the radiosity display (box-filtered to the reference's pixels).
const SUPERSAMPLE: u32 = 4;
/// Samples per pixel of the test's render, and of the reference when blessing.
const SPP: u32 = 64;
const REFERENCE_SPP: u32 = 8192;

/// One shape of the Cornell box: its polygons' corners, reflectance and emitted radiance.
struct Shape {
    name: String,
    positions: Vec<[f32; 3]>,
    indices: Vec<u32>,
    reflectance: [f32; 3],
    emission: [f32; 3],
}

/// The `value` attribute of the first `<tag … name="name" …/>` in `xml`.
fn attribute_of<'a>(xml: &'a str, tag: &str, name: &str) -> Option<&'a str> {
    let at = xml.find(&format!("<{tag} name=\"{name}\""))?;
    let rest = &xml[at..];
    let v = rest.find("value=\"")? + 7;
    Some(&rest[v..v + rest[v..].find('"')?])
}

fn numbers(s: &str) -> Vec<f32> {
    s.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| t.parse().unwrap_or_else(|_| panic!("not a number: {t:?}")))
        .collect()
}

fn rgb(s: &str) -> [f32; 3] {
    numbers(s).try_into().expect("three numbers")
}

/// The quoted value of `key="…"` in `text`.
fn quoted<'a>(text: &'a str, key: &str) -> Option<&'a str> {
    let at = text.find(&format!("{key}=\""))? + key.len() + 2;
    Some(&text[at..at + text[at..].find('"')?])
}

/// An OBJ file's vertices and its polygons, fanned into triangles.
fn read_obj(path: &Path) -> (Vec<[f32; 3]>, Vec<u32>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let (mut positions, mut indices) = (Vec::new(), Vec::new());
    for line in text.lines() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let v = numbers(&words.collect::<Vec<_>>().join(" "));
                positions.push([v[0], v[1], v[2]]);
            }
            Some("f") => {
                let corners: Vec<u32> = words
                    .map(|w| w.split('/').next().unwrap().parse::<u32>().unwrap() - 1)
                    .collect();
                for i in 1..corners.len() - 1 {
                    indices.extend([corners[0], corners[i], corners[i + 1]]);
                }
            }
            _ => {}
        }
    }
    (positions, indices)
}

/// The shapes of `mitsuba3-cbox`: meshes from `fragments/shapes.xml`, reflectances from
/// `fragments/bsdfs-rgb.xml`, the area emitter's radiance from `cbox-rgb.xml`.
fn cornell_shapes(cbox: &Path) -> Vec<Shape> {
    let read = |p: &str| std::fs::read_to_string(cbox.join(p)).unwrap();
    let bsdfs = read("fragments/bsdfs-rgb.xml");
    let reflectance = |id: &str| -> [f32; 3] {
        let block = bsdfs
            .split("<bsdf")
            .find(|b| quoted(b, "id") == Some(id))
            .unwrap_or_else(|| panic!("no bsdf {id}"));
        rgb(attribute_of(block, "rgb", "reflectance").unwrap())
    };
    let radiance = rgb(attribute_of(&read("cbox-rgb.xml"), "rgb", "radiance").unwrap());
    let mut shapes = Vec::new();
    for block in read("fragments/shapes.xml").split("<shape").skip(1) {
        let file = attribute_of(block, "string", "filename").unwrap();
        let (mut positions, indices) = read_obj(&cbox.join(file));
        if let Some(t) = block.find("<translate") {
            let t = &block[t..];
            let offset = ["x", "y", "z"].map(|k| quoted(t, k).map_or(0.0, |v| v.parse().unwrap()));
            for p in &mut positions {
                for (c, o) in p.iter_mut().zip(offset) {
                    *c += o;
                }
            }
        }
        let refs: Vec<&str> = block
            .split("<ref id=\"")
            .skip(1)
            .map(|r| &r[..r.find('"').unwrap()])
            .collect();
        let bsdf = refs.iter().find(|r| !r.contains("emitter")).unwrap();
        let emits = refs.iter().any(|r| r.contains("emitter"));
        shapes.push(Shape {
            name: file
                .rsplit('/')
                .next()
                .unwrap()
                .trim_end_matches(".obj")
                .into(),
            positions,
            indices,
            reflectance: reflectance(bsdf),
            emission: if emits { radiance } else { [0.0; 3] },
        });
    }
    assert_eq!(shapes.len(), 8, "the box has eight shapes");
    assert_eq!(shapes.iter().filter(|s| s.emission != [0.0; 3]).count(), 1);
    shapes
}

/// Writes the box as `dir/cornell.gltf` (+ `cornell.bin`), with Mitsuba's camera, and returns
/// the glTF's path.
fn write_gltf(cbox: &Path, dir: &Path) -> PathBuf {
    let base = std::fs::read_to_string(cbox.join("fragments/base.xml")).unwrap();
    let fov: f32 = attribute_of(&base, "float", "fov")
        .unwrap()
        .parse()
        .unwrap();
    let lookat = &base[base.find("<lookat").unwrap()..];
    let origin = rgb(quoted(lookat, "origin").unwrap());
    let target = rgb(quoted(lookat, "target").unwrap());
    assert_eq!(
        [target[0] - origin[0], target[1] - origin[1]],
        [0.0, 0.0],
        "the camera looks along +z, which a half turn about y gives a glTF camera"
    );
    let shapes = cornell_shapes(cbox);
    let mut bin: Vec<u8> = Vec::new();
    let (mut accessors, mut views, mut meshes, mut materials, mut nodes) = (
        String::new(),
        String::new(),
        String::new(),
        String::new(),
        String::new(),
    );
    for (i, s) in shapes.iter().enumerate() {
        let sep = if i == 0 { "" } else { "," };
        let (lo, hi) = s
            .positions
            .iter()
            .fold(([f32::MAX; 3], [f32::MIN; 3]), |(lo, hi), p| {
                (
                    [lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])],
                    [hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])],
                )
            });
        let at = bin.len();
        bin.extend(s.positions.iter().flatten().flat_map(|c| c.to_le_bytes()));
        let at_indices = bin.len();
        bin.extend(s.indices.iter().flat_map(|c| c.to_le_bytes()));
        let _ = write!(
            views,
            r#"{sep}{{"buffer":0,"byteOffset":{at},"byteLength":{}}},{{"buffer":0,"byteOffset":{at_indices},"byteLength":{}}}"#,
            s.positions.len() * 12,
            s.indices.len() * 4
        );
        let _ = write!(
            accessors,
            r#"{sep}{{"bufferView":{},"componentType":5126,"count":{},"type":"VEC3","min":{lo:?},"max":{hi:?}}},{{"bufferView":{},"componentType":5125,"count":{},"type":"SCALAR"}}"#,
            2 * i,
            s.positions.len(),
            2 * i + 1,
            s.indices.len()
        );
        let _ = write!(
            meshes,
            r#"{sep}{{"name":"{}","primitives":[{{"attributes":{{"POSITION":{}}},"indices":{},"material":{i}}}]}}"#,
            s.name,
            2 * i,
            2 * i + 1
        );
        let strength = s.emission.iter().cloned().fold(0.0, f32::max);
        let emissive = if strength > 0.0 {
            format!(
                r#","emissiveFactor":{:?},"extensions":{{"KHR_materials_specular":{{"specularFactor":0}},"KHR_materials_emissive_strength":{{"emissiveStrength":{strength}}}}}"#,
                s.emission.map(|e| e / strength)
            )
        } else {
            r#","extensions":{"KHR_materials_specular":{"specularFactor":0}}"#.to_string()
        };
        let [r, g, b] = s.reflectance;
        let _ = write!(
            materials,
            r#"{sep}{{"name":"{}","pbrMetallicRoughness":{{"baseColorFactor":[{r},{g},{b},1],"metallicFactor":0,"roughnessFactor":1}}{emissive}}}"#,
            s.name
        );
        let _ = write!(nodes, r#"{{"name":"{}","mesh":{i}}},"#, s.name);
    }
    let camera_node = shapes.len();
    let scene_nodes: Vec<usize> = (0..=camera_node).collect();
    let json = format!(
        r#"{{"asset":{{"version":"2.0","generator":"radiant tests/emissive_gltf.rs from mitsuba3-cbox"}},
        "extensionsUsed":["KHR_materials_specular","KHR_materials_emissive_strength"],
        "scene":0,"scenes":[{{"nodes":{scene_nodes:?}}}],
        "nodes":[{nodes}{{"name":"camera","camera":0,"translation":{origin:?},"rotation":[0,1,0,0]}}],
        "cameras":[{{"type":"perspective","perspective":{{"yfov":{},"aspectRatio":1,"znear":10,"zfar":2800}}}}],
        "meshes":[{meshes}],"materials":[{materials}],
        "accessors":[{accessors}],"bufferViews":[{views}],
        "buffers":[{{"uri":"cornell.bin","byteLength":{}}}]}}"#,
        fov.to_radians(),
        bin.len()
    );
    std::fs::write(dir.join("cornell.bin"), &bin).unwrap();
    let path = dir.join("cornell.gltf");
    std::fs::write(&path, json).unwrap();
    path
}

/// The mean radiance of an image, over pixels and channels.
fn mean(img: &radiant::image::Rgba32FImage) -> f64 {
    let sum: f64 = img
        .pixels()
        .flat_map(|p| &p.0[..3])
        .map(|&v| v as f64)
        .sum();
    sum / (img.width() * img.height() * 3) as f64
}

/// Loads the glTF as `radiant render` does and path-traces it.
fn render(
    gltf: &Path,
    default_lights: DefaultLights,
    spp: u32,
) -> (radiant::image::Rgba32FImage, Vec<String>) {
    let options = LoadOptions {
        aspect: 1.0,
        default_lights,
        asset_root: None,
        camera: None,
    };
    let loaded = load_world(Some(gltf), &options).unwrap_or_else(|e| panic!("{e}"));
    let settings = FrameSettings {
        integrator: Integrator::Path,
        trace: TraceSettings {
            spp,
            max_depth: 64,
            seed: 1,
            ..TraceSettings::default()
        },
        ..FrameSettings::default()
    };
    let (image, _) = Renderer::cpu_only()
        .render_image(
            &loaded.world,
            &loaded.server.store,
            loaded.camera,
            (SIDE, SIDE),
            &settings,
            |_, _| {},
        )
        .unwrap_or_else(|e| panic!("{e}"));
    (image, loaded.notes)
}

/// With `RADIANT_EXPORT_CORNELL=DIR`, copies the box's glTF (`cornell.gltf` and `cornell.bin`)
/// to `DIR`, for `docs/perf/path_efficiency.py`, which times the path tracer against Mitsuba 3
/// on it.
fn export_for_benchmarks(dir: &Path) {
    let Some(to) = std::env::var_os("RADIANT_EXPORT_CORNELL") else {
        return;
    };
    let to = Path::new(&to);
    std::fs::create_dir_all(to).unwrap_or_else(|e| panic!("{}: {e}", to.display()));
    for file in ["cornell.gltf", "cornell.bin"] {
        std::fs::copy(dir.join(file), to.join(file))
            .unwrap_or_else(|e| panic!("{}: {e}", to.join(file).display()));
    }
    println!("exported the Cornell glTF to {}", to.display());
}

#[test]
fn an_emissive_cornell_box_gets_no_default_rig_and_matches_its_reference() {
    let name = "an_emissive_cornell_box_gets_no_default_rig_and_matches_its_reference";
    let Some(cornell) = radiant_testdata::dir("cornell", name) else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("radiant-cornell-gltf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let gltf = write_gltf(&cornell.join("mitsuba3-cbox"), &dir);
    export_for_benchmarks(&dir);

    let spp = if blessing() { REFERENCE_SPP } else { SPP };
    let (image, notes) = render(&gltf, DefaultLights::Auto, spp);
    assert!(
        notes
            .iter()
            .any(|n| n == "the scene is lit by its own 1 emissive entity: no default rig"),
        "{notes:?}"
    );
    let refs = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/references");
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("image-tests");
    // Measured at 64 spp (seed 1, the same on any thread count): image mean +0.22 %, per-pixel
    // relative error 0.096 on average and 0.39 at the 99th percentile.
    let tolerance = HdrTolerance {
        image_mean: 0.03,
        pixel_mean: 0.15,
        pixel_p99: 0.6,
    };
    let stats =
        compare_hdr_with_reference("cornell-emissive", &image, &refs, &out, "cpu", tolerance)
            .unwrap_or_else(|e| panic!("{e}"));
    println!("{name}: {spp} spp against the 8192-spp reference: {stats}");

    // The defect this guards against: the rig on top of the lamp (1.30× as bright here).
    let (rigged, notes) = render(&gltf, DefaultLights::On, 4);
    assert!(
        notes
            .iter()
            .any(|n| n.starts_with("added the default rig as asked"))
    );
    let ratio = mean(&rigged) / mean(&image);
    println!("{name}: with the default rig forced, the mean is {ratio:.2}× the lamp's alone");
    assert!(ratio > 1.1, "the rig must show: {ratio:.2}×");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The Cornell box by radiosity (every surface forced to it), shown by `--backend cpu`, against
/// the same 8192-spp path-traced reference; then on the GPU against the CPU; then what a
/// second bake does after a camera move, a dimmer lamp and a moved block.
#[test]
fn radiosity_of_the_emissive_cornell_box_matches_the_path_traced_reference() {
    let name = "radiosity_of_the_emissive_cornell_box_matches_the_path_traced_reference";
    let Some(cornell) = radiant_testdata::dir("cornell", name) else {
        return;
    };
    let dir =
        std::env::temp_dir().join(format!("radiant-cornell-radiosity-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let gltf = write_gltf(&cornell.join("mitsuba3-cbox"), &dir);
    let options = LoadOptions {
        aspect: 1.0,
        default_lights: DefaultLights::Auto,
        asset_root: None,
        camera: None,
    };
    let mut loaded = load_world(Some(&gltf), &options).unwrap_or_else(|e| panic!("{e}"));
    let settings = FrameSettings {
        force: Some(Shading::Radiosity),
        backend: Backend::Cpu,
        ..FrameSettings::default()
    };
    let mut renderer = Renderer::cpu_only();
    let report = renderer.bake(
        &mut loaded.world,
        &mut loaded.server.store,
        &settings,
        |_| {},
    );
    println!("{name}: {report:?}");
    assert_eq!(report.outcome, RadiosityOutcome::Solved);
    assert!(report.surfaces >= 6 && report.unshot <= 0.011, "{report:?}");
    // The display samples each pixel once, at its centre; the reference is box-filtered over
    // each pixel. Rendering 4 × 4 samples a pixel and averaging them compares like with like
    // (without it the lamp's edge pixels alone move the mean by 4 %).
    let render =
        |renderer: &mut Renderer, loaded: &radiant::LoadedWorld, settings: &FrameSettings| {
            let (image, frame) = renderer
                .render_image(
                    &loaded.world,
                    &loaded.server.store,
                    loaded.camera,
                    (SIDE * SUPERSAMPLE, SIDE * SUPERSAMPLE),
                    settings,
                    |_, _| {},
                )
                .unwrap_or_else(|e| panic!("{e}"));
            (downsample(&image, SUPERSAMPLE), frame)
        };
    let (image, frame) = render(&mut renderer, &loaded, &settings);
    assert_eq!(
        frame.radiosity.map(|r| r.outcome),
        Some(RadiosityOutcome::Solved)
    );
    let refs = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/references");
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("image-tests");
    // The issue's bound on the mean (2 %). Measured with the default settings (10 009
    // elements): mean +0.68 %, per-pixel relative error 0.041 on average and 0.27 at the 99th
    // percentile, the largest in the blocks' soft shadows and at the corners.
    let tolerance = HdrTolerance {
        image_mean: 0.02,
        pixel_mean: 0.06,
        pixel_p99: 0.4,
    };
    let stats = compare_hdr_against(
        "cornell-emissive",
        &image,
        &refs.join("cornell-emissive.exr"),
        &out,
        "radiosity",
        tolerance,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    println!("{name}: radiosity against the 8192-spp path-traced reference: {stats}");

    // Colour bleeding: the white back wall is redder beside the red wall than beside the
    // green one, in the reference and in the radiosity image alike.
    let reference = radiant::image::open(refs.join("cornell-emissive.exr"))
        .unwrap()
        .into_rgba32f();
    let bleed = |img: &radiant::image::Rgba32FImage| {
        let ratio = |x: u32| {
            let (mut r, mut g) = (0.0, 0.0);
            for y in SIDE * 3 / 8..SIDE * 5 / 8 {
                let p = img.get_pixel(x, y).0;
                r += p[0];
                g += p[1];
            }
            r / g
        };
        // Columns on the back wall near each side wall; the side wall with more red is red.
        let (left, right) = (ratio(SIDE * 3 / 10), ratio(SIDE * 7 / 10));
        let red_left = ratio(SIDE / 16) > ratio(SIDE * 15 / 16);
        if red_left { left / right } else { right / left }
    };
    let (ours, theirs) = (bleed(&image), bleed(&reference));
    println!(
        "{name}: back wall red/green, red side over green side: radiosity {ours:.3}, reference {theirs:.3}"
    );
    assert!(
        ours > 1.05 && theirs > 1.05,
        "colour bleeding: {ours:.3}, {theirs:.3}"
    );
    assert!(
        (ours - theirs).abs() / theirs < 0.1,
        "{ours:.3} against {theirs:.3}"
    );

    // The GPU's radiosity pass draws the same baked meshes.
    if let Some(gpu) = radiant::crates::raster::testing::renderer_or_skip(name) {
        let mut gpu = Renderer::new(gpu.context().clone());
        let on_gpu = FrameSettings {
            backend: Backend::Gpu,
            ..settings
        };
        let (image_gpu, frame) = render(&mut gpu, &loaded, &on_gpu);
        let passes = frame.raster.expect("raster stats");
        println!("{name}: GPU {}", passes);
        let (stats, _) = radiant::crates::raster::testing::hdr_stats(&image_gpu, &image);
        println!("{name}: GPU against CPU: {stats}");
        assert!(stats.image_mean < 0.01 && stats.pixels.p99 < 0.1, "{stats}");
    }

    // A camera move reuses the solution.
    let cam = loaded.camera;
    if let Ok(mut t) = loaded.world.get::<&mut radiant::Transform>(cam) {
        t.translation.x += 0.05;
    }
    radiant::propagate_transforms(&mut loaded.world);
    let again = renderer.bake(
        &mut loaded.world,
        &mut loaded.server.store,
        &settings,
        |_| {},
    );
    assert_eq!(again.outcome, RadiosityOutcome::Reused);
    assert_eq!(again.shots, 0);
    // A dimmer lamp re-shoots only the difference, and halves the image.
    let lamp = loaded
        .world
        .query::<(&radiant::Handle<radiant::Material>,)>()
        .iter()
        .map(|(h,)| *h)
        .find(|h| {
            loaded
                .server
                .store
                .materials
                .get(*h)
                .is_some_and(|m| m.is_emissive())
        })
        .expect("the lamp's material");
    loaded
        .server
        .store
        .materials
        .get_mut(lamp)
        .unwrap()
        .emission *= 0.5;
    let reshot = renderer.bake(
        &mut loaded.world,
        &mut loaded.server.store,
        &settings,
        |_| {},
    );
    println!("{name}: lamp halved: {reshot:?}");
    assert_eq!(reshot.outcome, RadiosityOutcome::Reshot);
    assert!(
        reshot.shots < report.shots,
        "{} against {}",
        reshot.shots,
        report.shots
    );
    let (dim, _) = render(&mut renderer, &loaded, &settings);
    let ratio = mean(&dim) / mean(&image);
    assert!((ratio - 0.5).abs() < 0.01, "halved lamp: {ratio:.3}×");
    // Moving a surface solves again.
    let some = loaded
        .world
        .query::<(radiant::hecs::Entity, &radiant::Handle<radiant::Mesh>)>()
        .iter()
        .map(|(e, _)| e)
        .next()
        .unwrap();
    if let Ok(mut t) = loaded.world.get::<&mut radiant::Transform>(some) {
        t.translation.y += 0.01;
    } else {
        let _ = loaded.world.insert_one(
            some,
            radiant::Transform::from_translation(radiant::glam::Vec3::Y * 0.01),
        );
    }
    radiant::propagate_transforms(&mut loaded.world);
    let moved = renderer.bake(
        &mut loaded.world,
        &mut loaded.server.store,
        &settings,
        |_| {},
    );
    assert_eq!(moved.outcome, RadiosityOutcome::Solved);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Mitsuba 3's own Cornell box, `mi.cornell_box()` (its Python API's dictionary, rebuilt from
/// its numbers by `radiant_testdata::scenes`): rectangles for the walls and the lamp, a cube
/// per box placed by its `to_world` (the small one turned by −17°, the large one by 18.25°),
/// no normals in the file, no `doubleSided`. Written both ways a file can hold it: each
/// shape's transform on its node (as an exporter of Mitsuba's shapes writes it), and applied
/// to the vertices, with normals.
fn mitsuba_box(dir: &Path, baked: bool) -> PathBuf {
    let options = radiant_testdata::scenes::CornellOptions {
        baked,
        normals: baked,
    };
    let stem = if baked { "mitsuba-baked" } else { "mitsuba" };
    radiant_testdata::scenes::mitsuba_cornell_box(options).write_gltf(dir, stem)
}

/// The path tracer on Mitsuba's box against its converged reference,
/// `tests/references/mitsuba-cornell-box.exr` (this test at 8192 spp with `RADIANT_BLESS=1`).
/// The reference's mean is 0.14865. Mitsuba 3's own render of `mi.cornell_box()`
/// (`scalar_rgb`, 4096 spp, box filter, 64 × 64), measured once by hand, is 0.14710: radiant
/// is 1.05 % above it at full depth, and within 0.3 % of it path by path (radiant's depths 1,
/// 2 and 3: 0.11004, 0.12776, 0.13707; Mitsuba's `max_depth` 2, 3 and 4: 0.11016, 0.12747,
/// 0.13711), and a geometric extrapolation of those depths (about 0.1488) sides with radiant.
/// Where the remaining percent comes from was not found.
#[test]
fn mitsubas_cornell_box_path_traced_matches_its_reference() {
    let dir = std::env::temp_dir().join(format!("radiant-mitsuba-cbox-pt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let gltf = mitsuba_box(&dir, false);
    let spp = if blessing() { REFERENCE_SPP } else { SPP };
    let (image, notes) = render(&gltf, DefaultLights::Auto, spp);
    assert!(
        notes
            .iter()
            .any(|n| n == "the scene is lit by its own 1 emissive entity: no default rig"),
        "{notes:?}"
    );
    let refs = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/references");
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("image-tests");
    let tolerance = HdrTolerance {
        image_mean: 0.03,
        pixel_mean: 0.15,
        pixel_p99: 0.6,
    };
    let stats =
        compare_hdr_with_reference("mitsuba-cornell-box", &image, &refs, &out, "cpu", tolerance)
            .unwrap_or_else(|e| panic!("{e}"));
    println!("Mitsuba's box, path traced at {spp} spp against the reference: {stats}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Radiosity of Mitsuba's box (every surface forced to it, shown by `--backend cpu`) against
/// the path-traced reference. The defect this guards against: the floor's patches that run
/// under the small box shot the light of their lit part into the box's closed inside, and
/// the bake showed the brighter inside of the box's camera-facing face, ten times too
/// bright (relMSE 0.57 against Mitsuba, the mean 9 % high).
#[test]
fn radiosity_of_mitsubas_cornell_box_matches_the_path_traced_reference() {
    let dir = std::env::temp_dir().join(format!("radiant-mitsuba-cbox-rad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let refs = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/references");
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("image-tests");
    for baked in [false, true] {
        let gltf = mitsuba_box(&dir, baked);
        let options = LoadOptions {
            aspect: 1.0,
            default_lights: DefaultLights::Auto,
            asset_root: None,
            camera: None,
        };
        let mut loaded = load_world(Some(&gltf), &options).unwrap_or_else(|e| panic!("{e}"));
        let settings = FrameSettings {
            force: Some(Shading::Radiosity),
            backend: Backend::Cpu,
            ..FrameSettings::default()
        };
        let mut renderer = Renderer::cpu_only();
        let report = renderer.bake(
            &mut loaded.world,
            &mut loaded.server.store,
            &settings,
            |_| {},
        );
        println!("baked {baked}: {report:?}");
        assert_eq!(report.outcome, RadiosityOutcome::Solved);
        assert_eq!(
            (report.surfaces, report.emissive_surfaces),
            (8, 1),
            "{report:?}"
        );
        let (image, _) = renderer
            .render_image(
                &loaded.world,
                &loaded.server.store,
                loaded.camera,
                (SIDE * SUPERSAMPLE, SIDE * SUPERSAMPLE),
                &settings,
                |_, _| {},
            )
            .unwrap_or_else(|e| panic!("{e}"));
        let image = downsample(&image, SUPERSAMPLE);
        // Measured with the default settings: the mean +1.1 %, per-pixel relative error 0.041
        // on average and 0.23 at the 99th percentile (both files alike).
        let tolerance = HdrTolerance {
            image_mean: 0.02,
            pixel_mean: 0.06,
            pixel_p99: 0.4,
        };
        let adapter = if baked {
            "radiosity-baked"
        } else {
            "radiosity"
        };
        let stats = compare_hdr_against(
            "mitsuba-cornell-box",
            &image,
            &refs.join("mitsuba-cornell-box.exr"),
            &out,
            adapter,
            tolerance,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        println!("baked {baked}: radiosity against the path-traced reference: {stats}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
