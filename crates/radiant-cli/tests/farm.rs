//! The farm's commands through the binary: tiles rendered by separate processes, each with
//! another number of threads, merge to the single render's bytes (EXR and PNG); `--frame K`
//! is `--time K/fps`; and the errors a user meets name the cause.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn radiant(args: &[&str], threads: usize) -> Output {
    Command::new(env!("CARGO_BIN_EXE_radiant"))
        .args(args)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .output()
        .expect("run radiant")
}

fn ok(args: &[&str], threads: usize) {
    let out = radiant(args, threads);
    assert!(
        out.status.success(),
        "radiant {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("cli-farm")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const SCENE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../assets/scenes/cornell.toml"
);

#[test]
fn tiles_from_separate_processes_merge_to_the_single_render() {
    let d = dir("tiles");
    let opts = [
        "--shading",
        "path",
        "--spp",
        "8",
        "--width",
        "48",
        "--height",
        "40",
        "--backend",
        "cpu",
    ];
    let single = d.join("single.exr");
    let mut args = vec!["render", SCENE];
    args.extend(opts);
    ok(&[&args[..], &["-o", s(&single)]].concat(), 2);
    let mut parts = Vec::new();
    for k in 0..5 {
        let p = d.join(format!("tile-{k}.exr"));
        let tile = format!("{k}/5");
        ok(
            &[&args[..], &["--tile", &tile, "-o", s(&p)]].concat(),
            1 + k % 3,
        );
        parts.push(p);
    }
    let merged = d.join("merged.exr");
    let mut m = vec!["merge"];
    m.extend(parts.iter().map(|p| s(p)));
    ok(&[&m[..], &["-o", s(&merged)]].concat(), 2);
    assert_eq!(
        std::fs::read(&single).unwrap(),
        std::fs::read(&merged).unwrap()
    );
    // PNG too, tone-mapped as render does.
    let (single_png, merged_png) = (d.join("single.png"), d.join("merged.png"));
    ok(
        &[&args[..], &["--exposure", "1", "-o", s(&single_png)]].concat(),
        2,
    );
    ok(
        &[&m[..], &["--exposure", "1", "-o", s(&merged_png)]].concat(),
        2,
    );
    assert_eq!(
        std::fs::read(&single_png).unwrap(),
        std::fs::read(&merged_png).unwrap()
    );
    // A missing tile is refused, naming the gap.
    let out = radiant(
        &[
            "merge",
            s(&parts[0]),
            s(&parts[1]),
            "-o",
            s(&d.join("x.exr")),
        ],
        1,
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("gap"));
}

#[test]
fn a_frame_is_its_time_and_bad_requests_say_why() {
    let d = dir("frames");
    let rigged = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/testdata/gltf/RiggedSimple/glTF/RiggedSimple.gltf"
    );
    let opts = ["--width", "40", "--height", "30", "--backend", "cpu"];
    let present = Path::new(rigged).exists();
    if !present && std::env::var("RADIANT_REQUIRE_TESTDATA").as_deref() == Ok("1") {
        panic!("{rigged} is missing and RADIANT_REQUIRE_TESTDATA=1");
    }
    if present {
        let pattern = d.join("f_###.exr");
        ok(
            &[
                &["render", rigged, "--frames", "0..3", "--fps", "2"][..],
                &opts,
                &["-o", s(&pattern)],
            ]
            .concat(),
            2,
        );
        let at_one = d.join("t.exr");
        ok(
            &[
                &["render", rigged, "--time", "1"][..],
                &opts,
                &["-o", s(&at_one)],
            ]
            .concat(),
            2,
        );
        assert_eq!(
            std::fs::read(d.join("f_002.exr")).unwrap(),
            std::fs::read(&at_one).unwrap(),
            "frame 2 at 2 fps is not the pose at 1 s"
        );
        assert_ne!(
            std::fs::read(d.join("f_000.exr")).unwrap(),
            std::fs::read(&at_one).unwrap(),
            "the frames do not move"
        );
    }
    for (args, says) in [
        (vec!["render", "--tile", "0/2", "-o", "x.png"], "OpenEXR"),
        (
            vec!["render", "--samples", "0..4", "-o", "x.exr"],
            "--shading path",
        ),
        (
            vec![
                "render",
                "--shading",
                "path",
                "--spp",
                "8",
                "--samples",
                "4..16",
                "-o",
                "x.exr",
            ],
            "past --spp",
        ),
        (vec!["render", "--tile", "3/3", "-o", "x.exr"], "0 to N − 1"),
        (
            vec!["render", "--height", "4", "--tile", "1/8", "-o", "x.exr"],
            "at most 4 tiles",
        ),
        (vec!["render", "--frames", "3..3"], "empty"),
    ] {
        let out = radiant(&[&args[..], &["--backend", "cpu"]].concat(), 1);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(
            err.contains(says),
            "{args:?}: `{err}` does not say `{says}`"
        );
    }
}
