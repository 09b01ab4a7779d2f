//! Hot reload reaches the GPU as uploads of exactly what changed, as `FrameStats` shows.

use std::time::{Duration, Instant};

use radiant::crates::raster::testing::renderer_or_skip;
use radiant::{AssetServer, FrameSettings, Renderer, propagate_transforms};

#[test]
fn a_material_edit_uploads_materials_only() {
    let Some(raster) = renderer_or_skip("a_material_edit_uploads_materials_only") else {
        return;
    };
    let mut renderer = Renderer::new(raster.context().clone());
    let dir = std::env::temp_dir().join(format!("radiant-hot-gpu-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = |kd: f32| {
        format!(
            "[camera]\nposition = [0, 1, 5]\nlook_at = [0, 0, 0]\n\n[[lights]]\ntype = \"directional\"\ntheta = 30\nirradiance = 2\n\n\
             [materials.a]\nkd = {kd}\n\n[materials.b]\nkd = 0.3\n\n\
             [[entities]]\nname = \"one\"\nmesh = {{ shape = \"icosphere\", level = 3 }}\nmaterial = \"a\"\n\n\
             [[entities]]\nname = \"two\"\nmesh = {{ shape = \"cube\" }}\nmaterial = \"b\"\ntranslation = [2, 0, 0]\n"
        )
    };
    std::fs::write(dir.join("s.toml"), scene(0.5)).unwrap();
    let mut server = AssetServer::new(&dir);
    server.watch().unwrap();
    let mut world = hecs::World::new();
    let h = server.load_scene("s.toml");
    server.spawn_scene(&mut world, h);
    server.update_until_idle(&mut world, Duration::from_secs(10));
    propagate_transforms(&mut world);
    let camera = world
        .query::<(hecs::Entity, &radiant::Camera)>()
        .iter()
        .next()
        .unwrap()
        .0;
    let target = renderer.create_target(64, 48).unwrap();
    let settings = FrameSettings::default();
    let first = renderer
        .render(&world, &server.store, camera, &target, &settings)
        .unwrap();
    let uploads = |r: &radiant::FrameReport| r.raster.as_ref().unwrap().uploads;
    assert!(uploads(&first).mesh_bytes > 0);
    let same = renderer
        .render(&world, &server.store, camera, &target, &settings)
        .unwrap();
    assert_eq!(uploads(&same).total(), 0);

    std::fs::write(dir.join("s.toml"), scene(0.9)).unwrap();
    wait_for_reload(&mut server, &mut world);
    let after = renderer
        .render(&world, &server.store, camera, &target, &settings)
        .unwrap();
    let u = uploads(&after);
    println!("after editing one material in the scene file: {u:?}");
    assert_eq!(u.mesh_bytes, 0, "no mesh changed, none is uploaded");
    assert_eq!(u.instance_bytes, 0, "no transform changed");
    assert!(
        u.material_bytes > 0 && u.material_bytes <= 256,
        "only the changed material block: {u:?}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Waits until the server has applied a reload of the scene.
fn wait_for_reload(server: &mut AssetServer, world: &mut hecs::World) {
    let start = Instant::now();
    loop {
        let events = server.update(world);
        if events
            .iter()
            .any(|e| e.kind == radiant::AssetEventKind::Reloaded)
        {
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(5), "no reload");
        std::thread::sleep(Duration::from_millis(2));
    }
    propagate_transforms(world);
}

/// Hot reload of a scene file re-solves radiosity: a light edit shoots only the difference, a
/// moved surface solves from the start, and the frame report says which (no GPU needed).
#[test]
fn a_reloaded_radiosity_scene_is_solved_again() {
    let dir = std::env::temp_dir().join(format!("radiant-hot-radiosity-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = |intensity: f32, x: f32| {
        format!(
            "[camera]\nposition = [0, 1, 4]\nlook_at = [0, 0, 0]\n\n\
             [[lights]]\ntype = \"point\"\nposition = [0, 2, 0]\nintensity = {intensity}\n\n\
             [materials.grey]\nkd = 0.6\n\n\
             [[entities]]\nname = \"floor\"\nmesh = {{ shape = \"plane\", size = [3, 3] }}\nmaterial = \"grey\"\nshading = \"radiosity\"\n\n\
             [[entities]]\nname = \"box\"\nmesh = {{ shape = \"cube\", size = 0.5 }}\nmaterial = \"grey\"\nshading = \"radiosity\"\ntranslation = [{x}, 0.25, 0]\n"
        )
    };
    std::fs::write(dir.join("s.toml"), scene(4.0, 0.0)).unwrap();
    let mut server = AssetServer::new(&dir);
    server.watch().unwrap();
    let mut world = hecs::World::new();
    let h = server.load_scene("s.toml");
    server.spawn_scene(&mut world, h);
    server.update_until_idle(&mut world, Duration::from_secs(10));
    propagate_transforms(&mut world);
    let mut renderer = Renderer::cpu_only();
    let settings = FrameSettings {
        backend: radiant::Backend::Cpu,
        ..FrameSettings::default()
    };
    let mut bake = |world: &mut hecs::World, server: &mut AssetServer| {
        renderer
            .bake(world, &mut server.store, &settings, |_| {})
            .outcome
    };
    use radiant::RadiosityOutcome::{Reshot, Reused, Solved};
    assert_eq!(bake(&mut world, &mut server), Solved);
    assert_eq!(bake(&mut world, &mut server), Reused);
    std::fs::write(dir.join("s.toml"), scene(8.0, 0.0)).unwrap();
    wait_for_reload(&mut server, &mut world);
    assert_eq!(bake(&mut world, &mut server), Reshot, "a brighter light");
    std::fs::write(dir.join("s.toml"), scene(8.0, 0.5)).unwrap();
    wait_for_reload(&mut server, &mut world);
    assert_eq!(bake(&mut world, &mut server), Solved, "a moved box");
    std::fs::remove_dir_all(&dir).ok();
}
