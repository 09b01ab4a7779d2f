//! No asset reaches outside its approved folders: buffer and image URIs of a glTF, and a scene
//! file's `model = …` paths, by `../`, absolute paths, `file:` URIs, percent-encoded dots and
//! symbolic links. A refusal names the file, the JSON path and the URI, and nothing about the
//! file it refused.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use hecs::World;
use radiant_assets::{AssetError, AssetEventKind, AssetRoots, AssetServer, Model};

/// `outside/secret.bin` (648 bytes) and `outside/secret.png` beside `assets/`, which holds
/// `textures/a.png` and `tri.bin`.
struct Tree {
    top: PathBuf,
}

impl Tree {
    fn new(name: &str) -> Self {
        let top =
            std::env::temp_dir().join(format!("radiant-confine-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&top);
        std::fs::create_dir_all(top.join("assets/textures")).unwrap();
        let top = std::fs::canonicalize(top).unwrap();
        std::fs::write(top.join("secret.bin"), [7u8; 648]).unwrap();
        std::fs::write(top.join("secret.png"), png()).unwrap();
        std::fs::write(top.join("assets/textures/a.png"), png()).unwrap();
        std::fs::write(top.join("assets/tri.bin"), triangle_bin()).unwrap();
        Self { top }
    }

    fn assets(&self) -> PathBuf {
        self.top.join("assets")
    }

    /// A glTF in `assets/` with this buffer URI and, if given, a textured material with this
    /// image URI.
    fn gltf(&self, name: &str, buffer_uri: &str, image_uri: Option<&str>) -> PathBuf {
        let textured = match image_uri {
            Some(uri) => format!(
                r#","materials":[{{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0}}}}}}],
                "textures":[{{"source":0}}],"images":[{{"uri":{}}}]"#,
                json_string(uri)
            ),
            None => String::new(),
        };
        let material = if image_uri.is_some() {
            r#","material":0"#
        } else {
            ""
        };
        let json = format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}{material}}}]}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}}],
            "bufferViews":[{{"buffer":0,"byteLength":36}}],
            "buffers":[{{"uri":{},"byteLength":36}}]{textured}}}"#,
            json_string(buffer_uri)
        );
        let p = self.assets().join(name);
        std::fs::write(&p, json).unwrap();
        p
    }
}

impl Drop for Tree {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.top);
    }
}

fn json_string(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

fn triangle_bin() -> Vec<u8> {
    [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
        .iter()
        .flatten()
        .flat_map(|c| c.to_le_bytes())
        .collect()
}

fn png() -> Vec<u8> {
    common::png_of([200, 100, 50, 255])
}

/// The ways out of `assets/` to `outside/NAME`, as URIs. The symbolic link is made here.
fn ways_out(tree: &Tree, name: &str) -> Vec<String> {
    let secret = tree.top.join(name);
    let link = format!("link-to-{name}");
    #[cfg(unix)]
    std::os::unix::fs::symlink(&secret, tree.assets().join(&link)).unwrap();
    let mut uris = vec![
        format!("../{name}"),
        format!("textures/../../{name}"),
        format!("%2e%2e/{name}"),
        format!("%2E%2E%2F{name}"),
        secret.display().to_string(),
        format!("file://{}", secret.display()),
        format!("file:{}", secret.display()),
    ];
    if cfg!(unix) {
        uris.push(link);
    }
    uris
}

/// Asserts that `error` is a refusal naming `file`, `json_path` and `uri`, and that it says
/// nothing about the file: the same words whether it exists or not, and no size.
fn assert_refusal(error: &str, file: &Path, json_path: &str, uri: &str) {
    assert!(
        error.starts_with(&file.display().to_string()),
        "names the file: {error}"
    );
    assert!(error.contains(json_path), "names {json_path}: {error}");
    assert!(
        error.contains(&format!("`{uri}`")),
        "names the URI: {error}"
    );
    assert!(error.ends_with("; refused"), "{error}");
    for leak in ["648", "bytes", "exist", "No such file", "os error"] {
        assert!(
            !error.contains(leak),
            "says `{leak}` about the file: {error}"
        );
    }
}

#[test]
fn buffer_uris_that_leave_the_root_are_refused() {
    let tree = Tree::new("buffers");
    let roots = AssetRoots::new(tree.assets());
    let good = tree.gltf("good.gltf", "tri.bin", None);
    assert_eq!(
        Model::load_in(&good, None, &roots)
            .unwrap()
            .triangle_count(),
        1
    );
    for (i, uri) in ways_out(&tree, "secret.bin").into_iter().enumerate() {
        let file = tree.gltf(&format!("out{i}.gltf"), &uri, None);
        let error = Model::load_in(&file, None, &roots)
            .expect_err(&uri)
            .to_string();
        assert_refusal(&error, &file, "buffers[0]", &uri);
        // A file that does not exist out there gets the same words.
        if uri.starts_with("link-to-") {
            continue;
        }
        let missing = tree.gltf("missing.gltf", &uri.replace("secret", "nothing"), None);
        let error_missing = Model::load_in(&missing, None, &roots)
            .expect_err(&uri)
            .to_string();
        assert_eq!(
            error_missing
                .replace("nothing", "secret")
                .replace("missing.gltf", ""),
            error.replace(&format!("out{i}.gltf"), ""),
            "existence must not show"
        );
        // `Model::load` confines a model to its own folder by default.
        assert!(Model::load(&file, None).is_err(), "{uri}");
    }
}

#[test]
fn image_uris_that_leave_the_root_are_refused_and_a_detour_inside_loads() {
    let tree = Tree::new("images");
    let roots = AssetRoots::new(tree.assets());
    let detour = tree.gltf("detour.gltf", "tri.bin", Some("textures/../textures/a.png"));
    let model = Model::load_in(&detour, None, &roots).unwrap();
    assert_eq!(model.textures.len(), 1, "{:?}", model.warnings);
    assert!(
        model
            .dependencies
            .contains(&tree.assets().join("textures/a.png")),
        "the texture is watched at its resolved path: {:?}",
        model.dependencies
    );
    for (i, uri) in ways_out(&tree, "secret.png").into_iter().enumerate() {
        let file = tree.gltf(&format!("out{i}.gltf"), "tri.bin", Some(&uri));
        let error = Model::load_in(&file, None, &roots)
            .expect_err(&uri)
            .to_string();
        assert_refusal(&error, &file, "images[0]", &uri);
    }
}

#[test]
fn approving_a_folder_or_any_path_lets_it_through() {
    let tree = Tree::new("approve");
    let file = tree.gltf("up.gltf", "../secret.bin", None);
    let mut roots = AssetRoots::new(tree.assets());
    assert!(Model::load_in(&file, None, &roots).is_err());
    roots.approve(&tree.top);
    assert!(Model::load_in(&file, None, &roots).is_ok());
    assert!(Model::load_in(&file, None, &AssetRoots::any()).is_ok());
}

/// Runs `update` until an event for `path` arrives (or 10 s pass), and returns its error.
fn failure(server: &mut AssetServer, world: &mut World, path: &Path) -> Option<AssetError> {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(10) {
        for e in server.update(world) {
            if e.path == path {
                return match e.kind {
                    AssetEventKind::Failed { error, .. } => Some(error),
                    _ => None,
                };
            }
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    panic!("no event for {}", path.display());
}

#[test]
fn scene_file_models_that_leave_the_root_are_refused() {
    let tree = Tree::new("scenes");
    std::fs::create_dir_all(tree.assets().join("models")).unwrap();
    std::fs::create_dir_all(tree.top.join("elsewhere")).unwrap();
    let outside = tree.top.join("elsewhere/secret.gltf");
    std::fs::write(&outside, "{}").unwrap();
    std::fs::write(tree.top.join("elsewhere/tri.bin"), triangle_bin()).unwrap();
    tree.gltf("models/tri.gltf", "../tri.bin", None);
    let mut ways = vec![
        "../elsewhere/secret.gltf".to_string(),
        "models/../../elsewhere/secret.gltf".to_string(),
        outside.display().to_string(),
    ];
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(tree.top.join("elsewhere"), tree.assets().join("away")).unwrap();
        ways.push("away/secret.gltf".to_string());
    }
    let scene = |model: &str| format!("[[entities]]\nmodel = {}\n", json_string(model));
    for (i, way) in ways.iter().enumerate() {
        let name = format!("s{i}.toml");
        std::fs::write(tree.assets().join(&name), scene(way)).unwrap();
        let mut server = AssetServer::new(tree.assets());
        let mut world = World::new();
        let h = server.load_scene(&name);
        server.spawn_scene(&mut world, h);
        let path = server.resolve(&name);
        let error = failure(&mut server, &mut world, &path).expect(way);
        assert!(
            matches!(error, AssetError::ModelReference { entity: 0, .. }),
            "{error:?}"
        );
        assert_refusal(&error.to_string(), &path, "entities[0].model", way);
    }
    // A model inside the root, whose buffer is inside too, loads.
    std::fs::write(tree.assets().join("ok.toml"), scene("models/tri.gltf")).unwrap();
    let mut server = AssetServer::new(tree.assets());
    let mut world = World::new();
    let h = server.load_scene("ok.toml");
    server.spawn_scene(&mut world, h);
    let events = server.update_until_idle(&mut world, Duration::from_secs(10));
    assert!(
        events
            .iter()
            .all(|e| !matches!(e.kind, AssetEventKind::Failed { .. })),
        "{events:#?}"
    );
    assert_eq!(server.store.models.iter().count(), 1);
}

#[test]
fn the_server_refuses_top_level_paths_outside_its_root_unless_approved() {
    let tree = Tree::new("server");
    tree.gltf("../outside.gltf", "assets/tri.bin", None);
    let outside = tree.top.join("outside.gltf");
    let mut server = AssetServer::new(tree.assets());
    let mut world = World::new();
    let h = server.load_model(&outside);
    server.spawn_model(&mut world, h, Default::default());
    let error = failure(&mut server, &mut world, &outside).expect("refused");
    assert!(matches!(error, AssetError::Refused { .. }), "{error:?}");
    assert!(error.to_string().ends_with("; refused"), "{error}");

    let mut server = AssetServer::new(tree.assets());
    server.approve(&tree.top);
    let h = server.load_model(&outside);
    server.spawn_model(&mut world, h, Default::default());
    assert_eq!(failure(&mut server, &mut world, &outside), None);
}
