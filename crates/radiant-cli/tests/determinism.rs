//! The same command gives the same bytes: `radiant render` run in several processes, each
//! with another number of threads, writes identical EXR files (every f32 of every pixel) for
//! a file with several cameras, a scene file whose models and textures load in parallel on
//! worker threads, and the scene files in `assets/`. Tiles rendered by different processes on
//! a farm depend on it: no hash map's order (which changes from process to process) and no
//! thread's timing may reach an image.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Renders `args` in one process with `threads` worker threads (rayon's, and llvmpipe's), to
/// `out`; returns the file's bytes.
fn render(args: &[&str], threads: usize, out: &Path) -> Vec<u8> {
    let _ = std::fs::remove_file(out);
    let output = Command::new(env!("CARGO_BIN_EXE_radiant"))
        .arg("render")
        .args(args)
        .arg("-o")
        .arg(out)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .env("LP_NUM_THREADS", threads.to_string())
        .output()
        .expect("run radiant");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "radiant render {args:?} failed: {stderr}"
    );
    std::fs::read(out).unwrap_or_else(|e| panic!("{}: {e}", out.display()))
}

/// Whether `render` can use a GPU adapter here (the raster cases need one).
fn has_adapter() -> bool {
    Command::new(env!("CARGO_BIN_EXE_radiant"))
        .arg("adapters")
        .output()
        .is_ok_and(|o| o.status.success() && String::from_utf8_lossy(&o.stdout).contains("picked:"))
}

/// Renders `args` in two processes, with 1 and with 3 worker threads (more threads than CI's
/// two cores, so that the work is split unevenly), and requires identical bytes; returns
/// them. (A third process, with 2 threads, cost a third of the test's time in CI: the
/// radiosity scene's solve alone takes 30 s on one thread.)
fn same_bytes_every_run(name: &str, args: &[&str], dir: &Path) -> Vec<u8> {
    const THREADS: [usize; 2] = [1, 3];
    let runs: Vec<Vec<u8>> = THREADS
        .iter()
        .map(|&t| render(args, t, &dir.join(format!("{name}-{t}.exr"))))
        .collect();
    assert!(
        runs[1] == runs[0],
        "{name}: `radiant render {}` gave different bytes with {} threads than with {}; the files are in {}",
        args.join(" "),
        THREADS[1],
        THREADS[0],
        dir.display()
    );
    println!(
        "{name}: {} bytes, identical over 2 processes with {} and {} threads",
        runs[0].len(),
        THREADS[0],
        THREADS[1]
    );
    runs.into_iter().next().unwrap()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("radiant-determinism-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn a_file_with_several_cameras_renders_through_the_first_every_time() {
    let name = "a_file_with_several_cameras_renders_through_the_first_every_time";
    let Some(gltf) = radiant_testdata::dir("gltf", name) else {
        return;
    };
    let dir = temp_dir("cameras");
    let file = gltf.join("Cameras/glTF/Cameras.gltf");
    let file = file.to_str().unwrap();
    let small = ["--width", "64", "--height", "64"];
    let mut backends = vec!["cpu"];
    if has_adapter() {
        backends.push("gpu");
    }
    for backend in backends {
        let args = [&[file, "--backend", backend][..], &small].concat();
        let chosen = same_bytes_every_run(&format!("cameras-{backend}"), &args, &dir);
        // The first camera in the file's node order is the perspective one (node 1).
        let first = render(
            &[&args[..], &["--camera", "0"]].concat(),
            2,
            &dir.join("c0.exr"),
        );
        let second = render(
            &[&args[..], &["--camera", "1"]].concat(),
            2,
            &dir.join("c1.exr"),
        );
        assert!(chosen == first, "{backend}: the default is not camera 0");
        assert!(
            first != second,
            "{backend}: cameras 0 and 1 rendered the same image"
        );
    }
    // `inspect` lists them in that order, every time.
    for _ in 0..3 {
        let out = Command::new(env!("CARGO_BIN_EXE_radiant"))
            .args(["inspect", file])
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        let zero = text.find("camera: 0: perspective");
        let one = text.find("camera: 1: orthographic");
        assert!(zero.is_some() && one.is_some() && zero < one, "{text}");
    }
    // A camera that is not there is an error that lists the ones that are.
    let out = Command::new(env!("CARGO_BIN_EXE_radiant"))
        .args(["render", file, "--backend", "cpu", "--camera", "front"])
        .arg("-o")
        .arg(dir.join("none.png"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("no camera \"front\": the scene's cameras are 0: (unnamed), 1: (unnamed)"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Copies `files` (relative to `from`) into `to`, keeping their names.
fn copy(from: &Path, files: &[&str], to: &Path) {
    for f in files {
        let name = Path::new(f).file_name().unwrap();
        std::fs::copy(from.join(f), to.join(name))
            .unwrap_or_else(|e| panic!("{}: {e}", from.join(f).display()));
    }
}

#[test]
fn models_and_textures_loaded_in_parallel_give_the_same_image_every_time() {
    let name = "models_and_textures_loaded_in_parallel_give_the_same_image_every_time";
    let Some(gltf) = radiant_testdata::dir("gltf", name) else {
        return;
    };
    let dir = temp_dir("parallel");
    // Five models (the truck alone has several meshes and nodes) with nine images between
    // them, each loaded and decoded on a worker thread: which finishes first changes from
    // run to run.
    copy(
        &gltf,
        &[
            "CesiumMilkTruck/glTF/CesiumMilkTruck.gltf",
            "CesiumMilkTruck/glTF/CesiumMilkTruck.jpg",
            "CesiumMilkTruck/glTF/CesiumMilkTruck_data.bin",
            "Duck/glTF-Binary/Duck.glb",
            "Avocado/glTF/Avocado.gltf",
            "Avocado/glTF/Avocado.bin",
            "Avocado/glTF/Avocado_baseColor.png",
            "Avocado/glTF/Avocado_normal.png",
            "Avocado/glTF/Avocado_roughnessMetallic.png",
            "BoxTextured/glTF-Binary/BoxTextured.glb",
            "DamagedHelmet/glTF-Binary/DamagedHelmet.glb",
        ],
        &dir,
    );
    let scene = dir.join("yard.toml");
    std::fs::write(
        &scene,
        r#"
[camera]
position = [0, 3, 9]
look_at = [0, 0.5, 0]

[[lights]]
type = "directional"
direction = [-0.3, -1, -0.4]
irradiance = 3

[[lights]]
type = "point"
position = [2, 4, 3]
intensity = 30

[[lights]]
type = "ambient"
radiance = 0.2

[[entities]]
model = "CesiumMilkTruck.gltf"
translation = [-2, 0, 0]

[[entities]]
model = "Duck.glb"
translation = [1.5, 0, 0]
scale = 0.01

[[entities]]
model = "Avocado.gltf"
translation = [3, 0, 1]
scale = 20

[[entities]]
model = "BoxTextured.glb"
translation = [0, 0.5, 2]

[[entities]]
model = "DamagedHelmet.glb"
translation = [0, 1, -2]
shading = "ray-traced"
"#,
    )
    .unwrap();
    let scene = scene.to_str().unwrap();
    let small = ["--width", "96", "--height", "64"];
    same_bytes_every_run(
        "yard-cpu",
        &[&[scene, "--backend", "cpu"][..], &small].concat(),
        &dir,
    );
    same_bytes_every_run(
        "yard-path",
        &[&[scene, "--shading", "path", "--spp", "4"][..], &small].concat(),
        &dir,
    );
    if has_adapter() {
        same_bytes_every_run("yard-gpu", &[&[scene][..], &small].concat(), &dir);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_shipped_scene_files_give_the_same_image_every_time() {
    let dir = temp_dir("scenes");
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes");
    let small = ["--width", "64", "--height", "48"];
    for (scene, extra) in [
        ("showcase.toml", &["--backend", "cpu"][..]),
        ("radiosity.toml", &["--backend", "cpu"][..]),
        ("hair.toml", &["--shading", "path", "--spp", "2"][..]),
    ] {
        let path = scenes.join(scene);
        let path = path.to_str().unwrap();
        same_bytes_every_run(scene, &[&[path][..], extra, &small].concat(), &dir);
    }
    if has_adapter() {
        let path = scenes.join("showcase.toml");
        same_bytes_every_run(
            "showcase-gpu",
            &[path.to_str().unwrap()][..]
                .iter()
                .copied()
                .chain(small)
                .collect::<Vec<_>>(),
            &dir,
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
