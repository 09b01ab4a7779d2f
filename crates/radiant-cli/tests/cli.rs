//! The `radiant` binary, run as a user would.

use std::process::Command;

fn radiant(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_radiant"))
        .args(args)
        .output()
        .expect("run radiant");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn inspect_default_scene() {
    let (code, out, err) = radiant(&["inspect"]);
    assert_eq!(code, 0, "stderr: {err}");
    for needle in [
        "showcase.toml (embedded)",
        "lights (4):",
        "entities (7):",
        "blinn-phong",
        "ray-traced",
        "triangles",
    ] {
        assert!(out.contains(needle), "missing {needle:?} in:\n{out}");
    }
}

#[test]
fn bad_scene_file_fails_cleanly() {
    let dir = std::env::temp_dir().join(format!("radiant-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("typo.toml");
    std::fs::write(&path, "[[lights]]\ntype = \"pointt\"\nintensity = 1\n").unwrap();
    let (code, out, err) = radiant(&["inspect", path.to_str().unwrap()]);
    assert_eq!(code, 1, "stdout: {out}");
    assert!(err.contains("typo.toml:2:8:"), "{err}");
    assert!(err.contains("did you mean `point`?"), "{err}");
    assert!(!err.contains("panicked"), "{err}");

    std::fs::write(&path, [0xff, 0xfe, 0x00, 0x41]).unwrap();
    let (code, _, err) = radiant(&["inspect", path.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("typo.toml"), "{err}");
    assert!(!err.contains("panicked"), "{err}");

    let (code, _, err) = radiant(&["inspect", dir.join("missing.toml").to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(
        err.contains("missing.toml: cannot read the scene file"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn help_explains_each_command() {
    let (code, out, _) = radiant(&["--help"]);
    assert_eq!(code, 0);
    assert!(out.contains("inspect"), "{out}");
    let (code, out, _) = radiant(&["inspect", "--help"]);
    assert_eq!(code, 0);
    assert!(out.contains("embedded showcase"), "{out}");
}

#[test]
fn inspect_and_render_accept_gltf_with_a_default_camera_and_rig() {
    let Some(gltf) = radiant_testdata::dir(
        "gltf",
        "inspect_and_render_accept_gltf_with_a_default_camera_and_rig",
    ) else {
        return;
    };
    let model = gltf.join("Duck/glTF-Binary/Duck.glb");
    let model = model.to_str().unwrap();
    let (code, out, err) = radiant(&["inspect", model]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("added a default rig"), "{out}");
    assert!(
        out.contains("camera: 0: perspective, yfov 37.8°"),
        "the duck's own camera: {out}"
    );
    assert!(out.contains("4212"), "the duck's triangles: {out}");
    let boxed = gltf.join("Box/glTF/Box.gltf");
    let (code, out, err) = radiant(&["inspect", boxed.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("framing its bounds automatically"), "{out}");
    let dir = std::env::temp_dir().join(format!("radiant-cli-gltf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("duck.png");
    let (code, out, err) = radiant(&[
        "render",
        model,
        "--backend",
        "cpu",
        "--width",
        "64",
        "--height",
        "48",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let img = image::open(&png).unwrap().into_rgb8();
    let lit = img.pixels().filter(|p| p.0.iter().any(|&c| c > 20)).count();
    assert!(lit > 100, "the duck should be visible: {lit} lit pixels");
    std::fs::remove_dir_all(&dir).ok();
}

type Lines = std::io::Lines<std::io::BufReader<std::process::ChildStdout>>;

/// `radiant watch SCENE` on the CPU backend, stopping after two renders, with its stdout.
fn spawn_watch(
    scene: &str,
    out: &std::path::Path,
    (w, h): (u32, u32),
) -> (std::process::Child, Lines) {
    use std::io::BufRead;
    let (w, h) = (w.to_string(), h.to_string());
    let mut child = Command::new(env!("CARGO_BIN_EXE_radiant"))
        .args([
            "watch",
            scene,
            "--backend",
            "cpu",
            "--width",
            &w,
            "--height",
            &h,
            "-o",
            out.to_str().unwrap(),
            "--max-renders",
            "2",
        ])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let lines = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
    (child, lines)
}

/// Reads lines into `seen` up to and including the first that starts with `prefix`.
fn read_until(lines: &mut Lines, seen: &mut Vec<String>, prefix: &str) {
    for line in lines.by_ref() {
        let line = line.unwrap();
        seen.push(line.clone());
        if line.starts_with(prefix) {
            break;
        }
    }
}

#[test]
fn watch_rerenders_after_a_change_and_reports_errors() {
    let dir = std::env::temp_dir().join(format!("radiant-cli-watch-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("s.toml");
    let text = |i: f32| {
        format!(
            "[[lights]]\ntype = \"point\"\nposition = [0, 3, 3]\nintensity = {i}\n\n[[entities]]\nmesh = {{ shape = \"icosphere\", level = 2 }}\n"
        )
    };
    std::fs::write(&scene, text(10.0)).unwrap();
    let out_png = dir.join("out.png");
    let (mut child, mut lines) = spawn_watch(scene.to_str().unwrap(), &out_png, (32, 24));
    let mut seen = Vec::new();
    // Wait until it watches, then break the file, then fix it.
    read_until(&mut lines, &mut seen, "watching");
    std::fs::write(&scene, "[[lights]\nbroken").unwrap();
    read_until(&mut lines, &mut seen, "error:");
    std::fs::write(&scene, text(20.0)).unwrap();
    for line in lines {
        seen.push(line.unwrap());
    }
    let status = child.wait().unwrap();
    let all = seen.join("\n");
    assert!(status.success(), "{all}");
    assert!(
        all.contains("(keeping the last good version)") && all.contains("s.toml:1:"),
        "{all}"
    );
    assert!(
        all.lines()
            .any(|l| l.starts_with("reloaded ") && l.contains("s.toml in ") && l.ends_with(" ms")),
        "{all}"
    );
    assert!(out_png.exists());
    std::fs::remove_dir_all(&dir).ok();
}

/// A watched scene that gains a light of its own loses the default rig, as a fresh load would
/// give it.
#[test]
fn watch_removes_the_default_rig_once_the_scene_has_lights() {
    let dir = TempDir::new("watch-rig");
    let ball = "[[entities]]\nmesh = { shape = \"icosphere\", level = 2 }\n";
    let scene = dir.write("s.toml", ball);
    let out_png = dir.0.join("out.png");
    let (mut child, mut lines) = spawn_watch(&scene, &out_png, (16, 12));
    let mut seen = Vec::new();
    read_until(&mut lines, &mut seen, "watching");
    dir.write(
        "s.toml",
        &format!("[[lights]]\ntype = \"point\"\nposition = [0, 3, 3]\nintensity = 10\n\n{ball}"),
    );
    for line in lines {
        seen.push(line.unwrap());
    }
    let status = child.wait().unwrap();
    let all = seen.join("\n");
    assert!(status.success(), "{all}");
    assert!(all.contains("added a default rig"), "{all}");
    assert!(
        all.contains("lit by its own 1 punctual light now: removed the default rig"),
        "{all}"
    );
}

#[test]
fn a_closed_stdout_ends_the_program_quietly() {
    // `radiant inspect | head -1`, with the reader gone before the first line is written.
    let (reader, writer) = std::io::pipe().expect("pipe");
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_radiant"))
        .arg("inspect")
        .stdout(writer)
        .output()
        .expect("run radiant");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(141), "stderr: {err}");
    assert!(!err.contains("panicked"), "stderr: {err}");
}

/// A temporary folder, removed on drop.
struct TempDir(std::path::PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let p = std::env::temp_dir().join(format!("radiant-cli-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Self(p)
    }

    fn write(&self, name: &str, text: &str) -> String {
        let p = self.0.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn the_default_rig_follows_the_scenes_lights_and_the_flags() {
    let dir = TempDir::new("rig");
    let glowing = dir.write(
        "glowing.toml",
        "[materials.lamp]\nkd = 0.5\nemission = [4, 4, 4]\n\n[[entities]]\nmesh = { shape = \"cube\" }\nmaterial = \"lamp\"\n",
    );
    let dark = dir.write("dark.toml", "[[entities]]\nmesh = { shape = \"cube\" }\n");
    let cases: [(&str, &[&str], &str); 5] = [
        (
            &glowing,
            &[],
            "the scene is lit by its own 1 emissive entity: no default rig",
        ),
        (
            &glowing,
            &["--default-lights"],
            "added the default rig as asked",
        ),
        (&dark, &[], "the scene has no lights: added a default rig"),
        (
            &dark,
            &["--no-default-lights"],
            "the scene has no lights and the default rig is off",
        ),
        (
            &glowing,
            &["--no-default-lights"],
            "the default rig is off: the scene is lit by its own 1 emissive entity",
        ),
    ];
    for (scene, flags, note) in cases {
        let mut args = vec!["inspect", scene];
        args.extend_from_slice(flags);
        let (code, out, err) = radiant(&args);
        assert_eq!(code, 0, "{args:?}: {err}");
        assert!(out.contains(note), "{args:?}: expected {note:?} in\n{out}");
        let lights = if note.contains("added") {
            "lights (2):"
        } else {
            "lights (0):"
        };
        assert!(
            out.contains(lights),
            "{args:?}: expected {lights:?} in\n{out}"
        );
    }
    let (code, _, err) = radiant(&["inspect", &dark, "--default-lights", "--no-default-lights"]);
    assert_eq!(code, 2, "the two flags contradict each other: {err}");
    assert!(err.contains("cannot be used with"), "{err}");
}

#[test]
fn a_scene_cannot_reach_outside_its_folder_unless_asset_root_widens_it() {
    let dir = TempDir::new("root");
    let bin: Vec<u8> = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
        .iter()
        .flatten()
        .flat_map(|c| c.to_le_bytes())
        .collect();
    std::fs::create_dir_all(dir.0.join("models")).unwrap();
    std::fs::write(dir.0.join("models/tri.bin"), bin).unwrap();
    dir.write(
        "models/tri.gltf",
        r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],
        "bufferViews":[{"buffer":0,"byteLength":36}],"buffers":[{"uri":"tri.bin","byteLength":36}]}"#,
    );
    let scene = dir.write(
        "scenes/level.toml",
        "[[entities]]\nmodel = \"../models/tri.gltf\"\n",
    );
    let (code, out, err) = radiant(&["inspect", &scene]);
    assert_eq!(code, 1, "{out}");
    assert!(
        err.contains("level.toml: entities[0].model: `../models/tri.gltf` is outside the approved asset folders"),
        "{err}"
    );
    assert!(err.trim_end().ends_with("refused"), "{err}");
    let root = dir.0.to_str().unwrap();
    let (code, out, err) = radiant(&["inspect", &scene, "--asset-root", root]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("entities (1):"), "{out}");
    // The file itself must lie inside the root it is given.
    let elsewhere = TempDir::new("elsewhere");
    let (code, _, err) = radiant(&[
        "inspect",
        &scene,
        "--asset-root",
        elsewhere.0.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("level.toml") && err.contains("refused"),
        "{err}"
    );
}

#[test]
fn render_and_inspect_show_an_animation_at_a_time() {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/models/animated.gltf"
    );
    let (code, out, err) = radiant(&["inspect", file]);
    assert_eq!(code, 0, "stderr: {err}");
    for needle in [
        "animations (3):",
        "0 \"bounce\": 1.000 s, 1 channels (1 translation CUBICSPLINE), nodes 0",
        "1 \"spin\": 4.000 s, 1 channels (1 rotation LINEAR), nodes 0",
        "2 \"pulse\": 1.000 s, 1 channels (1 scale STEP), nodes 0",
    ] {
        assert!(out.contains(needle), "missing {needle:?} in:\n{out}");
    }
    let dir = std::env::temp_dir().join(format!("radiant-cli-anim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let render = |name: &str, extra: &[&str]| -> Vec<u8> {
        let out = dir.join(name);
        let mut args = vec![
            "render",
            file,
            "--backend",
            "cpu",
            "--width",
            "64",
            "--height",
            "48",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let (code, stdout, err) = radiant(&args);
        assert_eq!(code, 0, "{extra:?}: {stdout}\n{err}");
        std::fs::read(&out).unwrap()
    };
    let rest = render("rest.png", &[]);
    let start = render("start.png", &["--animation", "bounce", "--time", "0"]);
    let top = render("top.png", &["--animation", "bounce", "--time", "0.5"]);
    let wrapped = render("wrapped.png", &["--animation", "0", "--time", "2.5"]);
    assert_eq!(rest, start, "the file's pose is the clip's first key");
    assert_ne!(start, top, "the cube is in the air at 0.5 s");
    assert_eq!(top, wrapped, "2.5 s of a 1 s clip is 0.5 s");

    let out = dir.join("x.png");
    let (code, _, err) = radiant(&[
        "render",
        file,
        "--animation",
        "walk",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("no animation \"walk\"; the model has 0 \"bounce\", 1 \"spin\", 2 \"pulse\""),
        "{err}"
    );
    let (code, _, err) = radiant(&["render", file, "--time", "nan", "-o", out.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("--time must be a finite number"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A skinned quad whose mesh lies at x = 100, far out of the camera's view, and whose one
/// joint (at `joint_x`) carries it back: with the joint at −100 the pose is in front of the
/// camera, and it must be drawn (bounds from the rest pose would cull it), by the GPU and by
/// `--backend cpu`, and by both with eight influences per vertex (two JOINTS/WEIGHTS sets).
fn skinned_quad(joint_x: f32, sets: usize) -> String {
    let mut bytes = Vec::new();
    for p in [
        [99.0f32, -1.0, 0.0],
        [101.0, -1.0, 0.0],
        [101.0, 1.0, 0.0],
        [99.0, 1.0, 0.0],
    ] {
        for c in p {
            bytes.extend(c.to_le_bytes());
        }
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        bytes.extend(i.to_le_bytes());
    }
    // Per set, per vertex: four joints (u16) then four weights (f32); the weight is split
    // evenly over every influence, all on joint 0.
    let w = 1.0 / (4 * sets) as f32;
    for _ in 0..sets {
        for _ in 0..4 {
            bytes.extend([0u8; 8]);
        }
    }
    for _ in 0..sets {
        for _ in 0..4 {
            for _ in 0..4 {
                bytes.extend(w.to_le_bytes());
            }
        }
    }
    let b64 = {
        const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut out = String::new();
        for c in bytes.chunks(3) {
            let n = (c[0] as u32) << 16
                | (*c.get(1).unwrap_or(&0) as u32) << 8
                | *c.get(2).unwrap_or(&0) as u32;
            for i in 0..4 {
                out.push(if i <= c.len() {
                    A[(n >> (18 - 6 * i) & 63) as usize] as char
                } else {
                    '='
                });
            }
        }
        out
    };
    let joints_at = 60;
    let weights_at = joints_at + 32 * sets;
    let mut attributes = String::from(r#""POSITION":0"#);
    let mut accessors = String::from(
        r#"{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[99,-1,0],"max":[101,1,0]},{"bufferView":0,"byteOffset":48,"componentType":5123,"count":6,"type":"SCALAR"}"#,
    );
    for s in 0..sets {
        attributes += &format!(r#","JOINTS_{s}":{},"WEIGHTS_{s}":{}"#, 2 + 2 * s, 3 + 2 * s);
        accessors += &format!(
            r#",{{"bufferView":0,"byteOffset":{},"componentType":5123,"count":4,"type":"VEC4"}},{{"bufferView":0,"byteOffset":{},"componentType":5126,"count":4,"type":"VEC4"}}"#,
            joints_at + 32 * s,
            weights_at + 64 * s
        );
    }
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0,1,2]}}],
"cameras":[{{"type":"perspective","perspective":{{"yfov":0.8,"znear":0.1,"zfar":100}}}}],
"nodes":[{{"camera":0,"translation":[0,0,5]}},{{"name":"joint","translation":[{joint_x},0,0]}},{{"name":"quad","mesh":0,"skin":0,"translation":[0,50,0]}}],
"skins":[{{"joints":[1]}}],
"meshes":[{{"primitives":[{{"attributes":{{{attributes}}},"indices":1}}]}}],
"accessors":[{accessors}],
"bufferViews":[{{"buffer":0,"byteLength":{}}}],
"buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{b64}"}}]}}"#,
        bytes.len(),
        bytes.len()
    )
}

#[test]
fn a_skinned_mesh_posed_into_view_is_drawn_though_its_rest_pose_is_not() {
    let dir = std::env::temp_dir().join(format!("radiant-cli-skin-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let center = |file: &str, backend: &str| -> [u8; 3] {
        let out = dir.join(format!("{file}-{backend}.png"));
        let (code, stdout, err) = radiant(&[
            "render",
            dir.join(file).to_str().unwrap(),
            "--backend",
            backend,
            "--width",
            "32",
            "--height",
            "32",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{file} {backend}: {stdout}\n{err}");
        let img = image::open(&out).unwrap().to_rgb8();
        img.get_pixel(16, 16).0
    };
    for sets in [1, 2] {
        std::fs::write(
            dir.join(format!("posed{sets}.gltf")),
            skinned_quad(-100.0, sets),
        )
        .unwrap();
        std::fs::write(
            dir.join(format!("away{sets}.gltf")),
            skinned_quad(0.0, sets),
        )
        .unwrap();
        for backend in ["gpu", "cpu"] {
            let away = center(&format!("away{sets}.gltf"), backend);
            let posed = center(&format!("posed{sets}.gltf"), backend);
            assert_ne!(
                posed, away,
                "{sets} sets, {backend}: the posed quad is drawn at the centre (the node's own translation is ignored)"
            );
            assert_eq!(
                posed,
                center(&format!("posed{sets}.gltf"), backend),
                "the same every run"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--environment`: a uniform image lights the scene and is its background (the path
/// tracer's primary rays that miss read it), scaled by `--environment-intensity`; a file
/// that is not radiance fails with its name and the cause.
#[test]
fn an_environment_image_lights_the_scene_and_is_its_background() {
    let dir = std::env::temp_dir().join(format!("radiant-cli-env-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, value: f32| {
        let img = image::Rgba32FImage::from_pixel(8, 4, image::Rgba([value, value, value, 1.0]));
        let p = dir.join(name);
        img.save(&p).unwrap();
        p
    };
    let sky = write("sky.exr", 0.5);
    let bad = write("bad.exr", f32::NAN);
    let model = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/models/animated.gltf"
    );
    let corner = |extra: &[&str]| -> Result<[f32; 3], String> {
        let out = dir.join("out.exr");
        let mut args = vec![
            "render",
            model,
            "--shading",
            "path",
            "--spp",
            "2",
            "--width",
            "32",
            "--height",
            "24",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let (code, stdout, err) = radiant(&args);
        if code != 0 {
            return Err(format!("{stdout}\n{err}"));
        }
        let img = image::open(&out).unwrap().to_rgba32f();
        let p = img.get_pixel(0, 0).0;
        Ok([p[0], p[1], p[2]])
    };
    let lit = corner(&["--environment", sky.to_str().unwrap()]).unwrap();
    assert_eq!(lit, [0.5; 3], "the background is the image");
    let brighter = corner(&[
        "--environment",
        sky.to_str().unwrap(),
        "--environment-intensity",
        "2",
    ])
    .unwrap();
    assert_eq!(brighter, [1.0; 3]);
    let err = corner(&["--environment", bad.to_str().unwrap()]).unwrap_err();
    assert!(
        err.contains("bad.exr") && err.contains("texels are not finite, non-negative radiance"),
        "{err}"
    );
    let err = corner(&["--environment", dir.join("missing.hdr").to_str().unwrap()]).unwrap_err();
    assert!(err.contains("missing.hdr"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
