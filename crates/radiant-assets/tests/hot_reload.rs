//! Hot reload on a real file system, in temporary directories, with the real watcher.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use glam::Vec3;
use hecs::World;
use radiant_assets::{AssetEvent, AssetEventKind, AssetServer};
use radiant_scene::{Material, Name, PointLight, Transform};

struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let p = std::env::temp_dir().join(format!("radiant-hot-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Self(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn scene_text(intensity: f32, kd: f32) -> String {
    format!(
        "[[lights]]\nname = \"bulb\"\ntype = \"point\"\nposition = [0, 2, 0]\nintensity = {intensity}\n\n\
         [materials.paint]\nkd = {kd}\n\n\
         [[entities]]\nname = \"box\"\nmesh = {{ shape = \"cube\" }}\nmaterial = \"paint\"\ntranslation = [1, 0, 0]\n"
    )
}

/// Calls `update` until `done` says so (or 5 s pass), collecting events.
fn wait(
    server: &mut AssetServer,
    world: &mut World,
    mut done: impl FnMut(&World, &[AssetEvent]) -> bool,
) -> Vec<AssetEvent> {
    let start = Instant::now();
    let mut events = Vec::new();
    loop {
        events.extend(server.update(world));
        if done(world, &events) {
            return events;
        }
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "timed out; events so far: {events:#?}"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn light_of(world: &World) -> Option<(hecs::Entity, f32)> {
    world
        .query::<(hecs::Entity, &PointLight, &Name)>()
        .iter()
        .find(|(_, _, n)| n.0 == "bulb")
        .map(|(e, l, _)| (e, l.intensity.x))
}

fn write(path: &Path, text: &str) {
    std::fs::write(path, text).unwrap();
}

fn is_reload_of(e: &AssetEvent, path: &Path) -> bool {
    e.path == path && e.kind == AssetEventKind::Reloaded
}

#[test]
fn edits_garbage_and_fixes_on_a_scene_file() {
    let dir = TempDir::new("edit");
    let file = dir.0.join("scene.toml");
    write(&file, &scene_text(5.0, 0.5));
    let mut server = AssetServer::new(&dir.0);
    server.watch().unwrap();
    let file = server.resolve("scene.toml");
    let mut world = World::new();
    let scene = server.load_scene("scene.toml");
    server.spawn_scene(&mut world, scene);
    let mine = world.spawn((
        Name("mine".into()),
        Transform::from_translation(Vec3::splat(7.0)),
        PointLight::new(1.0),
    ));
    wait(&mut server, &mut world, |w, _| light_of(w).is_some());
    let (light, intensity) = light_of(&world).unwrap();
    assert_eq!(intensity, 5.0);

    // An edit shows the new data, on the same entity; the application's own light is untouched.
    write(&file, &scene_text(9.0, 0.5));
    let events = wait(&mut server, &mut world, |w, _| {
        light_of(w).is_some_and(|(_, i)| i == 9.0)
    });
    assert_eq!(
        light_of(&world).unwrap().0,
        light,
        "updated in place, not respawned"
    );
    assert!(events.iter().any(|e| is_reload_of(e, &file)), "{events:#?}");
    assert_eq!(world.get::<&PointLight>(mine).unwrap().intensity.x, 1.0);
    let latency = events
        .iter()
        .find(|e| is_reload_of(e, &file))
        .unwrap()
        .latency;
    println!("scene edit visible after {latency:?}");

    // Garbage: an error naming the file and the cause; the old data stays.
    write(&file, "[[lights]\nthis is not toml");
    let events = wait(&mut server, &mut world, |_, ev| {
        ev.iter()
            .any(|e| matches!(e.kind, AssetEventKind::Failed { .. }))
    });
    let failed = events
        .iter()
        .find(|e| matches!(e.kind, AssetEventKind::Failed { .. }))
        .unwrap();
    let AssetEventKind::Failed {
        error,
        kept_last_good,
    } = &failed.kind
    else {
        unreachable!()
    };
    assert!(*kept_last_good);
    assert!(error.to_string().contains("scene.toml:1:"), "{error}");
    assert_eq!(
        light_of(&world).unwrap().1,
        9.0,
        "the last good version stays in use"
    );
    assert!(server.error("scene.toml").is_some());

    // The fix recovers.
    write(&file, &scene_text(3.0, 0.25));
    wait(&mut server, &mut world, |w, _| {
        light_of(w).is_some_and(|(_, i)| i == 3.0)
    });
    assert!(server.error("scene.toml").is_none());
    let kd: Vec<f32> = world
        .query::<&Handle<Material>>()
        .iter()
        .filter_map(|h| server.store.materials.get(*h).map(|m| m.kd.x))
        .collect();
    assert!(kd.contains(&0.25), "the material was updated: {kd:?}");
}

use radiant_scene::Handle;

#[test]
fn a_first_load_failure_recovers() {
    let dir = TempDir::new("first");
    let mut server = AssetServer::new(&dir.0);
    server.watch().unwrap();
    let mut world = World::new();
    // The file does not exist yet.
    let scene = server.load_scene("late.toml");
    server.spawn_scene(&mut world, scene);
    let events = wait(&mut server, &mut world, |_, ev| !ev.is_empty());
    assert!(
        matches!(&events[0].kind, AssetEventKind::Failed { kept_last_good: false, error } if error.to_string().contains("late.toml: cannot read")),
        "{events:#?}"
    );
    // Then it appears, broken: still an error.
    write(
        &dir.0.join("late.toml"),
        "[[entities]]\nmesh = { shape = \"cube\", radius = 1 }\n",
    );
    wait(&mut server, &mut world, |_, ev| {
        ev.iter().any(|e| matches!(&e.kind, AssetEventKind::Failed { error, .. } if error.to_string().contains("`radius` does not apply")))
    });
    // Then fixed: it loads.
    write(&dir.0.join("late.toml"), &scene_text(2.0, 0.5));
    let events = wait(&mut server, &mut world, |w, _| light_of(w).is_some());
    assert!(
        events.iter().any(|e| e.kind == AssetEventKind::Loaded),
        "{events:#?}"
    );
}

#[test]
fn rename_and_delete_create_saves_are_seen() {
    let dir = TempDir::new("rename");
    let file = dir.0.join("scene.toml");
    write(&file, &scene_text(1.0, 0.5));
    let mut server = AssetServer::new(&dir.0);
    server.watch().unwrap();
    let mut world = World::new();
    let scene = server.load_scene("scene.toml");
    server.spawn_scene(&mut world, scene);
    wait(&mut server, &mut world, |w, _| light_of(w).is_some());

    // Write a temporary file, then rename it over the original (vim, many IDEs).
    let tmp = dir.0.join(".scene.toml.swp");
    write(&tmp, &scene_text(2.0, 0.5));
    std::fs::rename(&tmp, &file).unwrap();
    wait(&mut server, &mut world, |w, _| {
        light_of(w).is_some_and(|(_, i)| i == 2.0)
    });

    // Delete, then create (some editors and build tools).
    std::fs::remove_file(&file).unwrap();
    std::thread::sleep(Duration::from_millis(5));
    write(&file, &scene_text(4.0, 0.5));
    wait(&mut server, &mut world, |w, _| {
        light_of(w).is_some_and(|(_, i)| i == 4.0)
    });
}

#[test]
fn a_hundred_rapid_writes_give_few_reloads_and_the_last_wins() {
    let dir = TempDir::new("rapid");
    let file = dir.0.join("scene.toml");
    write(&file, &scene_text(0.0, 0.5));
    let mut server = AssetServer::new(&dir.0);
    server.watch().unwrap();
    let resolved = server.resolve("scene.toml");
    let mut world = World::new();
    let scene = server.load_scene("scene.toml");
    server.spawn_scene(&mut world, scene);
    wait(&mut server, &mut world, |w, _| light_of(w).is_some());
    for i in 1..=100 {
        write(&file, &scene_text(i as f32, 0.5));
    }
    let events = wait(&mut server, &mut world, |w, _| {
        light_of(w).is_some_and(|(_, i)| i == 100.0)
    });
    // Give any stragglers time to arrive, then count.
    std::thread::sleep(Duration::from_millis(100));
    let mut all = events;
    all.extend(server.update(&mut world));
    let reloads = all.iter().filter(|e| is_reload_of(e, &resolved)).count();
    println!("100 rapid writes: {reloads} reloads");
    assert!(reloads <= 5, "{reloads} reloads for one burst of writes");
    assert_eq!(light_of(&world).unwrap().1, 100.0, "the last content wins");
}

/// A minimal glTF with an external buffer: one triangle.
fn write_triangle_gltf(dir: &Path, z: f32) {
    let mut bin = Vec::new();
    for v in [[0.0f32, 0.0, z], [1.0, 0.0, z], [0.0, 1.0, z]] {
        for c in v {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    std::fs::write(dir.join("tri.bin"), &bin).unwrap();
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,{z}],"max":[1,1,{z}]}}],
        "bufferViews":[{{"buffer":0,"byteLength":36}}],
        "buffers":[{{"uri":"tri.bin","byteLength":36}}]}}"#
    );
    std::fs::write(dir.join("tri.gltf"), json).unwrap();
}

#[test]
fn a_changed_bin_reloads_its_gltf() {
    let dir = TempDir::new("bin");
    write_triangle_gltf(&dir.0, 0.0);
    let mut server = AssetServer::new(&dir.0);
    server.watch().unwrap();
    let mut world = World::new();
    let model = server.load_model("tri.gltf");
    server.spawn_model(&mut world, model, Transform::IDENTITY);
    let z_of = |server: &AssetServer, world: &World| -> Option<f32> {
        world
            .query::<&Handle<radiant_scene::Mesh>>()
            .iter()
            .find_map(|h| server.store.meshes.get(*h).map(|m| m.positions[0].z))
    };
    let start = Instant::now();
    while z_of(&server, &world).is_none() {
        server.update(&mut world);
        assert!(start.elapsed() < Duration::from_secs(5));
        std::thread::sleep(Duration::from_millis(2));
    }
    assert_eq!(z_of(&server, &world), Some(0.0));
    // Only the .bin changes.
    let mut bin = Vec::new();
    for v in [[0.0f32, 0.0, 2.0], [1.0, 0.0, 2.0], [0.0, 1.0, 2.0]] {
        for c in v {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    std::fs::write(dir.0.join("tri.bin"), &bin).unwrap();
    let start = Instant::now();
    while z_of(&server, &world) != Some(2.0) {
        server.update(&mut world);
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "the .bin edit never reached the model"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    // A broken .bin keeps the last good model.
    std::fs::write(dir.0.join("tri.bin"), [1u8, 2, 3]).unwrap();
    let events = wait(&mut server, &mut world, |_, ev| {
        ev.iter()
            .any(|e| matches!(e.kind, AssetEventKind::Failed { .. }))
    });
    let err = events.iter().find_map(|e| match &e.kind {
        AssetEventKind::Failed { error, .. } => Some(error.to_string()),
        _ => None,
    });
    assert!(
        err.as_deref()
            .is_some_and(|e| e.contains("tri.gltf") && e.contains("buffers[0]")),
        "{err:?}"
    );
    assert_eq!(z_of(&server, &world), Some(2.0));
}

#[test]
fn scene_files_place_and_override_models() {
    let dir = TempDir::new("models");
    std::fs::create_dir_all(dir.0.join("models")).unwrap();
    write_triangle_gltf(&dir.0.join("models"), 0.0);
    let scene = |x: f32| {
        format!(
            "[materials.gold]\nkd = [0.8, 0.6, 0.2]\n\n[[entities]]\nname = \"tri\"\nmodel = \"models/tri.gltf\"\nmaterial = \"gold\"\nshading = \"flat\"\ntranslation = [{x}, 0, 0]\n"
        )
    };
    std::fs::create_dir_all(dir.0.join("scenes")).unwrap();
    write(&dir.0.join("scenes/s.toml"), &scene(1.0));
    let mut server = AssetServer::new(&dir.0);
    server.watch().unwrap();
    let mut world = World::new();
    let h = server.load_scene("scenes/s.toml");
    server.spawn_scene(&mut world, h);
    // The model path is resolved against the asset root (there is no scenes/models/ directory).
    let parts = |w: &World| -> Vec<(radiant_scene::Shading, Handle<Material>)> {
        w.query::<(
            &Handle<radiant_scene::Mesh>,
            &radiant_scene::Shading,
            &Handle<Material>,
        )>()
        .iter()
        .map(|(_, s, m)| (*s, *m))
        .collect()
    };
    wait(&mut server, &mut world, |w, _| !parts(w).is_empty());
    let (shading, material) = parts(&world)[0];
    assert_eq!(
        shading,
        radiant_scene::Shading::Flat,
        "the scene's shading overrides the model's"
    );
    assert_eq!(
        server.store.materials.get(material).unwrap().kd,
        Vec3::new(0.8, 0.6, 0.2)
    );
    let root_x = |w: &World| {
        w.query::<(&Transform, &Name)>()
            .iter()
            .find(|(_, n)| n.0 == "tri")
            .map(|(t, _)| t.translation.x)
    };
    assert_eq!(root_x(&world), Some(1.0));
    // Moving it in the scene file moves it in place.
    write(&dir.0.join("scenes/s.toml"), &scene(3.0));
    wait(&mut server, &mut world, |w, _| root_x(w) == Some(3.0));
    assert_eq!(parts(&world).len(), 1, "still one triangle entity, not two");
}

/// A one-triangle glTF whose node is translated by `z`, with its buffer in `tri.bin`.
fn triangle_at(z: f32) -> String {
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0,"translation":[0,0,{z}]}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}}],
        "bufferViews":[{{"buffer":0,"byteLength":36}}],
        "buffers":[{{"uri":"tri.bin","byteLength":36}}]}}"#
    )
}

/// The three ways editors and tools save a file.
#[derive(Clone, Copy, Debug)]
enum Save {
    TruncateAndWrite,
    TempThenRename,
    DeleteThenCreate,
}

impl Save {
    fn write(self, path: &Path, text: &str) {
        match self {
            Save::TruncateAndWrite => write(path, text),
            Save::TempThenRename => {
                let tmp = path.with_extension("gltf.tmp");
                write(&tmp, text);
                std::fs::rename(&tmp, path).unwrap();
            }
            Save::DeleteThenCreate => {
                std::fs::remove_file(path).unwrap();
                write(path, text);
            }
        }
    }
}

/// Issue 12: a process that reads files in the watched tree (an image viewer polling the
/// output, a game reading its assets) must not delay or swallow reloads. Real watcher, real
/// files: a thread reads the model every millisecond while the model is saved 20 times in
/// each of three ways. (Before the fix, each read's open event restarted the watcher's wait
/// and no reload ran until the reader stopped.)
#[test]
fn every_save_is_reloaded_while_another_thread_reads_the_tree() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
    let dir = TempDir::new("busy");
    let file = dir.0.join("tri.gltf");
    write_triangle_gltf(&dir.0, 0.0);
    write(&file, &triangle_at(0.0));
    let mut server = AssetServer::new(&dir.0);
    server.watch().unwrap();
    let mut world = World::new();
    let model = server.load_model("tri.gltf");
    server.spawn_model(&mut world, model, Transform::IDENTITY);
    let z_of = |server: &AssetServer| {
        server
            .store
            .models
            .get(model)
            .map(|m| m.nodes[0].transform.translation.z)
    };
    server.update_until_idle(&mut world, Duration::from_secs(5));
    assert_eq!(z_of(&server), Some(0.0));

    let stop = Arc::new(AtomicBool::new(false));
    let reads = Arc::new(AtomicU64::new(0));
    let reader = {
        let (stop, reads, file) = (stop.clone(), reads.clone(), file.clone());
        std::thread::spawn(move || {
            while !stop.load(Ordering::Relaxed) {
                if std::fs::read(&file).is_ok() {
                    reads.fetch_add(1, Ordering::Relaxed);
                }
                std::thread::sleep(Duration::from_millis(1));
            }
        })
    };
    let mut report = Vec::new();
    let mut z = 0.0;
    for save in [
        Save::TruncateAndWrite,
        Save::TempThenRename,
        Save::DeleteThenCreate,
    ] {
        let mut latencies = Vec::new();
        for _ in 0..20 {
            z += 1.0;
            let start = Instant::now();
            save.write(&file, &triangle_at(z));
            while z_of(&server) != Some(z) {
                server.update(&mut world);
                assert!(
                    start.elapsed() < Duration::from_secs(5),
                    "{save:?}: save {z} was not reloaded within 5 s (the model is at {:?})",
                    z_of(&server)
                );
                std::thread::sleep(Duration::from_micros(500));
            }
            latencies.push(start.elapsed());
        }
        latencies.sort();
        report.push(format!(
            "{save:?}: 20 of 20 reloaded, p50 {:.1} ms, p95 {:.1} ms",
            latencies[9].as_secs_f64() * 1e3,
            latencies[18].as_secs_f64() * 1e3
        ));
    }
    stop.store(true, Ordering::Relaxed);
    reader.join().unwrap();
    let reads = reads.load(Ordering::Relaxed);
    println!("with a thread reading the model every millisecond ({reads} reads):");
    for line in report {
        println!("  {line}");
    }
    assert!(
        reads > 100,
        "the reader must have run during the saves: {reads} reads"
    );
}

#[test]
fn an_entity_that_stops_placing_a_model_loses_its_parts() {
    let dir = TempDir::new("unmodel");
    write_triangle_gltf(&dir.0, 0.0);
    let scene = |geometry: &str| format!("[[entities]]\nname = \"thing\"\n{geometry}\n");
    write(&dir.0.join("s.toml"), &scene("model = \"tri.gltf\""));
    let mut server = AssetServer::new(&dir.0);
    server.watch().unwrap();
    let mut world = World::new();
    let h = server.load_scene("s.toml");
    server.spawn_scene(&mut world, h);
    // The triangle counts of the world's meshes, once `done` holds for them (or 5 s pass).
    let mut meshes_once = |server: &mut AssetServer, done: &dyn Fn(&[usize]) -> bool| {
        let start = Instant::now();
        loop {
            server.update(&mut world);
            let counts: Vec<usize> = world
                .query::<&Handle<radiant_scene::Mesh>>()
                .iter()
                .filter_map(|m| server.store.meshes.get(*m).map(|m| m.triangle_count()))
                .collect();
            if done(&counts) || start.elapsed() > Duration::from_secs(5) {
                return counts;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    };
    let counts = meshes_once(&mut server, &|c| !c.is_empty());
    assert_eq!(counts, vec![1], "the model's one triangle");
    // The same entity becomes a cube: the triangle must go with the model.
    write(&dir.0.join("s.toml"), &scene("mesh = { shape = \"cube\" }"));
    meshes_once(&mut server, &|c| c.contains(&12));
    std::thread::sleep(Duration::from_millis(50));
    let counts = meshes_once(&mut server, &|_| true);
    assert_eq!(counts, vec![12], "only the cube is left");
}

/// A scene and the model it places, both parsed before one `update`: when that update returns
/// the model is placed, so a loader that waits for the server to be idle sees it. (Seen in CI:
/// the model's instance used to be made only at the next update, after the idle server had
/// been read, and `radiant inspect` printed no entities.)
#[test]
fn one_update_that_applies_a_scene_and_its_model_places_the_model() {
    let dir = TempDir::new("oneupdate");
    write_triangle_gltf(&dir.0, 0.0);
    write(
        &dir.0.join("s.toml"),
        "[[entities]]\nmodel = \"tri.gltf\"\n",
    );
    let mut server = AssetServer::new(&dir.0);
    let mut world = World::new();
    // The application asks for the model itself first, so both loads are in flight at once.
    let model = server.load_model("tri.gltf");
    let scene = server.load_scene("s.toml");
    server.spawn_scene(&mut world, scene);
    // Let both parse (each takes well under a millisecond), then apply both in one update.
    std::thread::sleep(Duration::from_millis(300));
    let events = server.update(&mut world);
    assert_eq!(events.len(), 2, "the scene and the model: {events:#?}");
    assert!(server.is_idle());
    let placed = world
        .query::<&radiant_assets::ModelInstance>()
        .iter()
        .filter(|m| m.model == model)
        .count();
    let triangles: usize = world
        .query::<&Handle<radiant_scene::Mesh>>()
        .iter()
        .filter_map(|h| server.store.meshes.get(*h).map(|m| m.triangle_count()))
        .sum();
    assert_eq!(
        (placed, triangles),
        (1, 1),
        "placed once, its triangle drawn"
    );
}

/// A glTF material's textures are stored beside its meshes, and the stored material names
/// them by handle (its maps). Editing the image replaces the texture under the same handle.
#[test]
fn a_textured_models_material_names_its_stored_texture() {
    let dir = TempDir::new("textured");
    write_triangle_gltf(&dir.0, 0.0);
    std::fs::write(dir.0.join("a.png"), common::png_of([255, 0, 0, 255])).unwrap();
    let json = std::fs::read_to_string(dir.0.join("tri.gltf")).unwrap();
    let json = json
        .replace(
            r#""attributes":{"POSITION":0}"#,
            r#""attributes":{"POSITION":0},"material":0"#,
        )
        .trim_end()
        .trim_end_matches('}')
        .to_string()
        + r#","materials":[{"pbrMetallicRoughness":{"baseColorTexture":{"index":0,"extensions":{"KHR_texture_transform":{"scale":[2,3]}}}}}],"textures":[{"source":0}],"images":[{"uri":"a.png"}],"extensionsUsed":["KHR_texture_transform"]}"#;
    std::fs::write(dir.0.join("tri.gltf"), json).unwrap();
    let mut server = AssetServer::new(&dir.0);
    server.watch().unwrap();
    let mut world = World::new();
    let model = server.load_model("tri.gltf");
    server.spawn_model(&mut world, model, Transform::IDENTITY);
    let red_of =
        |server: &AssetServer, world: &World| -> Option<(Handle<radiant_scene::Texture>, f32)> {
            let material = world
                .query::<&Handle<Material>>()
                .iter()
                .find_map(|h| server.store.materials.get(*h).copied())?;
            let slot = material.maps.base_color?;
            assert_eq!(slot.transform.scale, [2.0, 3.0], "the UV transform is kept");
            let texture = server.store.textures.get(slot.texture)?;
            Some((slot.texture, texture.texel(0, 0)[0]))
        };
    let until = |server: &mut AssetServer, world: &mut World, want: &dyn Fn(f32) -> bool| {
        let start = Instant::now();
        while !red_of(server, world).is_some_and(|(_, r)| want(r)) {
            server.update(world);
            assert!(
                start.elapsed() < Duration::from_secs(5),
                "the texture never arrived"
            );
            std::thread::sleep(Duration::from_millis(2));
        }
    };
    until(&mut server, &mut world, &|_| true);
    let (handle, red) = red_of(&server, &world).unwrap();
    assert!((red - 1.0).abs() < 1e-6, "red texel {red}");
    assert_eq!(server.store.textures.len(), 1);

    std::fs::write(dir.0.join("a.png"), common::png_of([0, 0, 255, 255])).unwrap();
    until(&mut server, &mut world, &|r| r == 0.0);
    let (again, _) = red_of(&server, &world).unwrap();
    assert_eq!(again, handle, "the texture keeps its handle");
    assert_eq!(server.store.textures.len(), 1, "replaced, not added");
}

/// A model whose first load fails because a file it references is missing loads once that
/// file appears, without touching the model itself.
#[test]
fn a_missing_bin_that_appears_later_loads_its_model() {
    let dir = TempDir::new("late-bin");
    write_triangle_gltf(&dir.0, 1.5);
    let bin = std::fs::read(dir.0.join("tri.bin")).unwrap();
    std::fs::remove_file(dir.0.join("tri.bin")).unwrap();
    let mut server = AssetServer::new(&dir.0);
    server.watch().unwrap();
    let mut world = World::new();
    let model = server.load_model("tri.gltf");
    server.spawn_model(&mut world, model, Transform::IDENTITY);
    let events = wait(&mut server, &mut world, |_, ev| {
        ev.iter()
            .any(|e| matches!(e.kind, AssetEventKind::Failed { .. }))
    });
    let failed = events
        .iter()
        .find_map(|e| match &e.kind {
            AssetEventKind::Failed { error, .. } => Some(error.to_string()),
            _ => None,
        })
        .unwrap();
    assert!(failed.contains("tri.bin"), "{failed}");
    std::fs::write(dir.0.join("tri.bin"), &bin).unwrap();
    wait(&mut server, &mut world, |w, _| {
        w.query::<&Handle<radiant_scene::Mesh>>()
            .iter()
            .next()
            .is_some()
    });
    let z = world
        .query::<&Handle<radiant_scene::Mesh>>()
        .iter()
        .find_map(|h| server.store.meshes.get(*h).map(|m| m.positions[0].z));
    assert_eq!(z, Some(1.5));
}

/// A measured BRDF table follows its file: an edit replaces the table behind the same handle,
/// a truncated save is reported with its cause and keeps the last good table.
#[test]
fn a_measured_table_reloads_and_a_bad_save_keeps_the_last_good() {
    use radiant_scene::MeasuredBrdf;
    let dir = TempDir::new("measured");
    let table = |v: f32| MeasuredBrdf::from_fn([2, 3, 4], |_, _, _| [v; 3]).unwrap();
    std::fs::write(dir.0.join("paint.binary"), table(0.1).to_merl()).unwrap();
    let mut server = AssetServer::new(&dir.0);
    server.watch().unwrap();
    let file = server.resolve("paint.binary");
    let mut world = World::new();
    let h = server.load_measured("paint.binary");
    assert_eq!(
        server.load_measured("paint.binary"),
        h,
        "one handle per path"
    );
    let of = |file: &Path, kind: fn(&AssetEventKind) -> bool| {
        let file = file.to_path_buf();
        move |_: &World, ev: &[AssetEvent]| ev.iter().any(|e| e.path == file && kind(&e.kind))
    };
    wait(
        &mut server,
        &mut world,
        of(&file, |k| *k == AssetEventKind::Loaded),
    );
    let value = |server: &AssetServer| server.store.measured.get(h).map(|t| t.value(1, 2, 3)[0]);
    assert!((value(&server).unwrap() - 0.1).abs() < 1e-6);

    std::fs::write(&file, table(0.3).to_merl()).unwrap();
    wait(
        &mut server,
        &mut world,
        of(&file, |k| *k == AssetEventKind::Reloaded),
    );
    assert!((value(&server).unwrap() - 0.3).abs() < 1e-6);

    let mut truncated = table(0.5).to_merl();
    truncated.truncate(100);
    std::fs::write(&file, truncated).unwrap();
    let events = wait(
        &mut server,
        &mut world,
        of(&file, |k| matches!(k, AssetEventKind::Failed { .. })),
    );
    let AssetEventKind::Failed {
        error,
        kept_last_good,
    } = &events
        .iter()
        .find(|e| matches!(e.kind, AssetEventKind::Failed { .. }))
        .unwrap()
        .kind
    else {
        unreachable!()
    };
    assert!(*kept_last_good);
    let message = error.to_string();
    assert!(
        message.contains("paint.binary") && message.contains("bytes"),
        "{message}"
    );
    assert!(
        (value(&server).unwrap() - 0.3).abs() < 1e-6,
        "the last good table stays"
    );
}

fn hair_text(density: &str) -> String {
    format!(
        "[[entities]]\nname = \"ball\"\nmesh = {{ shape = \"icosphere\", radius = 0.5, level = 2 }}\n\
         hair = {{ {density}, length = 0.1, segments = 3 }}\n"
    )
}

/// The ball's hair's strand asset, if it has hair.
fn hair_handle(world: &World) -> Option<Handle<radiant_scene::Strands>> {
    let mut query = world.query::<(&radiant_scene::Hair, &Name)>();
    query
        .iter()
        .find(|(_, n)| n.0 == "ball")
        .map(|(h, _)| h.strands)
}

/// The strand count of the ball's hair, if it has hair and its strands are in the store.
fn hair_of(world: &World, server: &AssetServer) -> Option<usize> {
    server
        .store
        .strands
        .get(hair_handle(world)?)
        .map(|s| s.strand_count())
}

#[test]
fn hair_regrows_on_an_edit_and_a_bad_save_keeps_it() {
    let dir = TempDir::new("hair");
    let file = dir.0.join("fur.toml");
    write(&file, &hair_text("density = 200"));
    let mut server = AssetServer::new(&dir.0);
    server.watch().unwrap();
    let mut world = World::new();
    let scene = server.load_scene("fur.toml");
    server.spawn_scene(&mut world, scene);
    wait(&mut server, &mut world, |w, _| hair_handle(w).is_some());
    let first_handle = hair_handle(&world);
    let first = hair_of(&world, &server).expect("strands in the store");
    // A sphere of radius 0.5 (an icosphere a little smaller): about 200 π strands.
    assert!((500..=640).contains(&first), "{first}");

    // Twice as dense: grown again, and the old strands leave the store.
    write(&file, &hair_text("density = 400"));
    wait(&mut server, &mut world, |w, _| {
        hair_handle(w) != first_handle
    });
    let second = hair_of(&world, &server).unwrap();
    assert!((2 * first).abs_diff(second) <= 2, "{first} then {second}");
    assert_eq!(server.store.strands.len(), 1);

    // A typo in the hair table: an error naming it; the fur stays.
    write(&file, &hair_text("densty = 400"));
    let events = wait(&mut server, &mut world, |_, ev| {
        ev.iter()
            .any(|e| matches!(e.kind, AssetEventKind::Failed { .. }))
    });
    let failed = events
        .iter()
        .find_map(|e| match &e.kind {
            AssetEventKind::Failed {
                error,
                kept_last_good,
            } => Some((error.to_string(), *kept_last_good)),
            _ => None,
        })
        .unwrap();
    assert!(failed.1, "the last good scene is kept");
    assert!(failed.0.contains("hair.densty"), "{}", failed.0);
    assert_eq!(hair_of(&world, &server), Some(second));
}

fn write_exr(path: &Path, value: f32) {
    let img = image::Rgba32FImage::from_pixel(8, 4, image::Rgba([value, value, value, 1.0]));
    img.save(path).unwrap();
}

/// A scene file's environment image: loaded beside it and put on the scene's root; re-saved,
/// reloaded; saved broken, the last good image stays and the error names the file; fixed,
/// it reloads again. A bad `environment` table is the scene file's error.
#[test]
fn a_scene_s_environment_image_reloads_and_a_bad_save_keeps_the_last() {
    let dir = TempDir::new("environment");
    let sky = dir.0.join("sky.exr");
    write_exr(&sky, 0.5);
    let scene = dir.0.join("scene.toml");
    write(
        &scene,
        "environment = { file = \"sky.exr\", intensity = 2, rotation = 90 }\n\n[[entities]]\nmesh = { shape = \"cube\" }\n",
    );
    let mut server = AssetServer::new(&dir.0);
    let mut world = World::new();
    let h = server.load_scene(&scene);
    server.spawn_scene(&mut world, h);
    server.update_until_idle(&mut world, Duration::from_secs(10));
    let env = *world
        .query::<&radiant_scene::Environment>()
        .iter()
        .next()
        .expect("the scene's root carries its environment");
    assert_eq!(env.intensity, 2.0);
    assert!((env.rotation - 90f32.to_radians()).abs() < 1e-6);
    let texel = |server: &AssetServer| server.store.textures.get(env.map).map(|t| t.texels[0][0]);
    assert_eq!(texel(&server), Some(0.5));
    server.watch().unwrap();

    write_exr(&sky, 0.75);
    wait(&mut server, &mut world, |_, ev| {
        ev.iter().any(|e| is_reload_of(e, &sky))
    });
    assert_eq!(texel(&server), Some(0.75), "re-saved, reloaded");

    std::fs::write(&sky, b"v/1\x01 not an image").unwrap();
    wait(&mut server, &mut world, |_, ev| {
        ev.iter()
            .any(|e| e.path == sky && matches!(e.kind, AssetEventKind::Failed { .. }))
    });
    assert_eq!(
        texel(&server),
        Some(0.75),
        "a bad save keeps the last good image"
    );
    let err = server.error(&sky).expect("the failure is kept").to_string();
    assert!(err.contains("sky.exr"), "{err}");

    write_exr(&sky, 0.25);
    wait(&mut server, &mut world, |_, ev| {
        ev.iter().any(|e| is_reload_of(e, &sky))
    });
    assert_eq!(texel(&server), Some(0.25), "fixed, reloaded");

    // A negative intensity is the scene file's error, naming the field.
    write(
        &scene,
        "environment = { file = \"sky.exr\", intensity = -1 }\n",
    );
    wait(&mut server, &mut world, |_, ev| {
        ev.iter()
            .any(|e| e.path == scene && matches!(e.kind, AssetEventKind::Failed { .. }))
    });
    let err = server.error(&scene).unwrap().to_string();
    assert!(
        err.contains("environment") && err.contains("intensity"),
        "{err}"
    );
}
