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
