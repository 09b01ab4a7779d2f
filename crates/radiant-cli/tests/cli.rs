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
    let model = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/testdata/gltf/Duck/glTF-Binary/Duck.glb"
    );
    let (code, out, err) = radiant(&["inspect", model]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("added a default rig"), "{out}");
    assert!(
        out.contains("camera: perspective, yfov 37.8°"),
        "the duck's own camera: {out}"
    );
    assert!(out.contains("4212"), "the duck's triangles: {out}");
    let boxed = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/testdata/gltf/Box/glTF/Box.gltf"
    );
    let (code, out, err) = radiant(&["inspect", boxed]);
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

#[test]
fn watch_rerenders_after_a_change_and_reports_errors() {
    use std::io::{BufRead, BufReader};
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
    let mut child = Command::new(env!("CARGO_BIN_EXE_radiant"))
        .args([
            "watch",
            scene.to_str().unwrap(),
            "--backend",
            "cpu",
            "--width",
            "32",
            "--height",
            "24",
            "-o",
            out_png.to_str().unwrap(),
            "--max-renders",
            "2",
        ])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let mut seen = Vec::new();
    // Wait until it watches, then break the file, then fix it.
    for line in lines.by_ref() {
        let line = line.unwrap();
        seen.push(line.clone());
        if line.starts_with("watching") {
            break;
        }
    }
    std::fs::write(&scene, "[[lights]\nbroken").unwrap();
    for line in lines.by_ref() {
        let line = line.unwrap();
        seen.push(line.clone());
        if line.starts_with("error:") {
            break;
        }
    }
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
