//! A scene's models are spawned in the order of the entities that place them, however their
//! loads finish: the entities' order reaches the tracers' hierarchies and the raster's draw
//! order, so the same file must give the same order every run.

use std::path::Path;
use std::time::Duration;

use hecs::{Entity, World};
use radiant_assets::{AssetServer, InstancePart};

/// A glTF of `triangles` triangles, positions in a `.bin` beside it.
fn write_model(dir: &Path, name: &str, triangles: usize) {
    let n = triangles * 3;
    let mut bin = Vec::with_capacity(n * 12);
    for i in 0..n {
        let t = i as f32 * 1e-3;
        for v in [t.sin(), t.cos(), (i % 3) as f32 * 0.01] {
            bin.extend_from_slice(&v.to_le_bytes());
        }
    }
    std::fs::write(dir.join(format!("{name}.bin")), &bin).unwrap();
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],"accessors":[{{"bufferView":0,"componentType":5126,"count":{n},"type":"VEC3","min":[-1,-1,0],"max":[1,1,0.02]}}],"bufferViews":[{{"buffer":0,"byteLength":{b}}}],"buffers":[{{"byteLength":{b},"uri":"{name}.bin"}}]}}"#,
        b = n * 12
    );
    std::fs::write(dir.join(format!("{name}.gltf")), json).unwrap();
}

#[test]
fn models_spawn_in_the_order_of_their_roots_however_their_loads_finish() {
    let dir = std::env::temp_dir().join(format!("radiant-load-order-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The first model takes far longer to load than the second: the second's load finishes
    // first, on the server's other worker.
    write_model(&dir, "big", 300_000);
    write_model(&dir, "small", 1);
    std::fs::write(
        dir.join("s.toml"),
        "[[entities]]\nname = \"big\"\nmodel = \"big.gltf\"\n\n\
         [[entities]]\nname = \"small\"\nmodel = \"small.gltf\"\n",
    )
    .unwrap();
    for run in 0..3 {
        let mut server = AssetServer::new(&dir);
        let mut world = World::new();
        let h = server.load_scene("s.toml");
        server.spawn_scene(&mut world, h);
        server.update_until_idle(&mut world, Duration::from_secs(60));
        // Each model's parts, with the name of the entity that placed it.
        let name = |e: Entity| {
            world
                .get::<&radiant_scene::Name>(e)
                .map(|n| n.0.clone())
                .unwrap_or_default()
        };
        let mut parts: Vec<(u32, String)> = world
            .query::<(
                Entity,
                &InstancePart,
                &radiant_scene::Handle<radiant_scene::Mesh>,
            )>()
            .iter()
            .map(|(e, p, _)| (e.id(), name(p.root)))
            .collect();
        parts.sort();
        let order: Vec<&str> = parts.iter().map(|(_, n)| n.as_str()).collect();
        assert_eq!(
            order,
            ["big", "small"],
            "run {run}: parts spawned as {parts:?}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
