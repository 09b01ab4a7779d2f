//! glTF animations: imported clips sampled against poses computed here, independently (the
//! keys read from the file's bytes by hand, slerp and the Hermite spline in f64), on a
//! Khronos sample and on generated files, one per interpolation and per bad-data case.

use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3, Quat, Vec3};
use hecs::World;
use radiant_assets::{AssetServer, Model};
use radiant_scene::animation::{
    AnimationClips, AnimationPlayer, AnimationTargets, Interpolation, Property, sample_animations,
};
use radiant_scene::{GltfNode, Transform};

/// The little-endian floats of accessor `a` of a glTF JSON, read from `bin` by hand.
fn floats(json: &gltf::json::Root, bin: &[u8], a: usize) -> Vec<f32> {
    let acc = &json.accessors[a];
    let view = &json.buffer_views[acc.buffer_view.unwrap().value()];
    let start =
        view.byte_offset.map_or(0, |o| o.0) as usize + acc.byte_offset.map_or(0, |o| o.0) as usize;
    let n = acc.count.0 as usize * acc.type_.unwrap().multiplicity();
    (0..n)
        .map(|i| f32::from_le_bytes(bin[start + 4 * i..start + 4 * i + 4].try_into().unwrap()))
        .collect()
}

/// Slerp on the shortest arc, in f64.
fn slerp64(a: DQuat, b: DQuat, s: f64) -> DQuat {
    let (a, mut b) = (a.normalize(), b.normalize());
    if a.dot(b) < 0.0 {
        b = -b;
    }
    let theta = a.dot(b).clamp(-1.0, 1.0).acos();
    if theta < 1e-9 {
        return a;
    }
    (a * (((1.0 - s) * theta).sin() / theta.sin()) + b * ((s * theta).sin() / theta.sin()))
        .normalize()
}

fn testdata(test: &str) -> Option<PathBuf> {
    radiant_testdata::dir("gltf/CesiumMilkTruck/glTF", test).map(|d| d.join("CesiumMilkTruck.gltf"))
}

#[test]
fn the_milk_truck_s_wheels_turn_as_its_keys_say() {
    let Some(path) = testdata("the_milk_truck_s_wheels_turn_as_its_keys_say") else {
        return;
    };
    let text = std::fs::read(&path).unwrap();
    let json: gltf::json::Root = gltf::json::deserialize::from_slice(&text).unwrap();
    let bin = std::fs::read(path.with_file_name("CesiumMilkTruck_data.bin")).unwrap();
    let model = Model::load(&path, None).unwrap();
    assert_eq!(model.animations.len(), 1);
    let clip = &model.animations[0];
    assert_eq!(clip.name.as_deref(), Some("Wheels"));
    assert_eq!(clip.channels.len(), 2);
    assert!((clip.duration() - 1.25).abs() < 1e-6);

    let anim = &json.animations[0];
    for (ch, want) in clip.channels.iter().zip(&anim.channels) {
        assert_eq!(ch.node, want.target.node.value() as u32);
        assert_eq!(ch.property, Property::Rotation);
        assert_eq!(ch.interpolation, Interpolation::Linear);
        let sampler = &anim.samplers[want.sampler.value()];
        let times = floats(&json, &bin, sampler.input.value());
        let values = floats(&json, &bin, sampler.output.value());
        let key = |k: usize| {
            let v = &values[4 * k..4 * k + 4];
            DQuat::from_xyzw(v[0] as f64, v[1] as f64, v[2] as f64, v[3] as f64)
        };
        for t in [-0.5f32, 0.0, 0.013, 0.3, 0.77, 1.0, 1.249, 1.25, 3.0] {
            let k = times.partition_point(|&x| x <= t);
            let expected = if k == 0 {
                key(0).normalize()
            } else if k == times.len() {
                key(k - 1).normalize()
            } else {
                let s = (t - times[k - 1]) as f64 / (times[k] - times[k - 1]) as f64;
                slerp64(key(k - 1), key(k), s)
            };
            let mut got = [0.0f32; 4];
            ch.sample(t, &mut got);
            let got = Quat::from_array(got).as_dquat();
            assert!(
                got.dot(expected).abs() > 1.0 - 1e-6,
                "node {} at t = {t}: {got} against {expected}",
                ch.node
            );
        }
    }
}

#[test]
fn a_spawned_model_carries_its_clips_and_a_player_poses_its_nodes() {
    let Some(path) = testdata("a_spawned_model_carries_its_clips_and_a_player_poses_its_nodes")
    else {
        return;
    };
    let mut server = AssetServer::new(path.parent().unwrap());
    let mut world = World::new();
    let model = server.load_model(&path);
    let root = server.spawn_model(&mut world, model, Transform::IDENTITY);
    server.update_until_idle(&mut world, std::time::Duration::from_secs(30));
    let clips = (*world.get::<&AnimationClips>(root).unwrap()).clone();
    let targets = (*world.get::<&AnimationTargets>(root).unwrap()).clone();
    let (wheel, rest) = targets.0[0].expect("node 0 is in the scene");
    assert_eq!(*world.get::<&GltfNode>(wheel).unwrap(), GltfNode(0));
    assert_eq!(*world.get::<&Transform>(wheel).unwrap(), rest);

    let mut player = AnimationPlayer::new(0);
    player.seek(0.77);
    world.insert_one(root, player).unwrap();
    sample_animations(&mut world);
    let mut want = [0.0f32; 4];
    clips.0[0].channels[0].sample(0.77, &mut want);
    let got = world.get::<&Transform>(wheel).unwrap().rotation;
    assert_eq!(got, Quat::from_array(want));
    assert_eq!(
        world.get::<&Transform>(wheel).unwrap().translation,
        rest.translation,
        "what the clip does not drive keeps its value"
    );
}

/// A glTF of one node animated by one translation channel, its buffer in a data URI: key
/// `times` and `values` (three numbers per element), interpolation `interp`.
fn one_channel(times: &[f32], values: &[f32], interp: &str) -> String {
    let mut bytes = Vec::new();
    for v in times.iter().chain(values) {
        bytes.extend(v.to_le_bytes());
    }
    let b64 = base64(&bytes);
    let n_out = values.len() / 3;
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"name":"n"}}],
"animations":[{{"name":"move","channels":[{{"sampler":0,"target":{{"node":0,"path":"translation"}}}}],
"samplers":[{{"input":0,"output":1,"interpolation":"{interp}"}}]}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":{},"type":"SCALAR"}},
{{"bufferView":0,"byteOffset":{},"componentType":5126,"count":{n_out},"type":"VEC3"}}],
"bufferViews":[{{"buffer":0,"byteLength":{}}}],
"buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{b64}"}}]}}"#,
        times.len(),
        4 * times.len(),
        bytes.len(),
        bytes.len()
    )
}

fn base64(bytes: &[u8]) -> String {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for i in 0..4 {
            if i <= c.len() {
                out.push(A[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn scratch(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("radiant-animation-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn x_at(model: &Model, t: f32) -> f32 {
    let mut v = [0.0f32; 3];
    model.animations[0].channels[0].sample(t, &mut v);
    v[0]
}

#[test]
fn each_interpolation_reads_as_the_specification_defines_it() {
    let dir = scratch("interp");
    let step = write(
        &dir,
        "step.gltf",
        &one_channel(
            &[0.0, 1.0, 3.0],
            &[0., 0., 0., 4., 0., 0., 9., 0., 0.],
            "STEP",
        ),
    );
    let m = Model::load(&step, None).unwrap();
    assert_eq!(x_at(&m, 0.99), 0.0);
    assert_eq!(x_at(&m, 1.0), 4.0);
    assert_eq!(x_at(&m, 2.5), 4.0);
    assert_eq!(x_at(&m, 7.0), 9.0);

    let linear = write(
        &dir,
        "linear.gltf",
        &one_channel(
            &[0.0, 1.0, 3.0],
            &[0., 0., 0., 4., 0., 0., 9., 0., 0.],
            "LINEAR",
        ),
    );
    let m = Model::load(&linear, None).unwrap();
    assert_eq!(x_at(&m, 0.25), 1.0);
    assert_eq!(x_at(&m, 2.0), 6.5);
    assert_eq!(x_at(&m, -1.0), 0.0);

    // CUBICSPLINE: per key in-tangent, value, out-tangent. Keys at 0.5 and 2.5 (Δ = 2).
    let (v0, b0, a1, v1) = (1.0f64, 3.0f64, -2.0f64, 5.0f64);
    let cubic = write(
        &dir,
        "cubic.gltf",
        &one_channel(
            &[0.5, 2.5],
            &[
                7., 0., 0., v0 as f32, 0., 0., b0 as f32, 0., 0., //
                a1 as f32, 0., 0., v1 as f32, 0., 0., 7., 0., 0.,
            ],
            "CUBICSPLINE",
        ),
    );
    let m = Model::load(&cubic, None).unwrap();
    for t in [0.5f32, 0.9, 1.5, 2.2, 2.5] {
        let s = (t as f64 - 0.5) / 2.0;
        let want = (2.0 * s.powi(3) - 3.0 * s * s + 1.0) * v0
            + (s.powi(3) - 2.0 * s * s + s) * 2.0 * b0
            + (-2.0 * s.powi(3) + 3.0 * s * s) * v1
            + (s.powi(3) - s * s) * 2.0 * a1;
        let got = x_at(&m, t) as f64;
        assert!((got - want).abs() < 1e-5, "t = {t}: {got} against {want}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_animation_data_is_a_clear_error() {
    let dir = scratch("bad");
    let cases = [
        (
            "order.gltf",
            one_channel(&[0.0, 2.0, 1.0], &[0.0; 9], "LINEAR"),
            "key 2's time 1 s does not follow key 1's 2 s",
        ),
        (
            "counts.gltf",
            one_channel(&[0.0, 1.0], &[0.0; 9], "LINEAR"),
            "2 key times but 9 output numbers",
        ),
        (
            "cubic-counts.gltf",
            one_channel(&[0.0, 1.0], &[0.0; 6], "CUBICSPLINE"),
            "expected 18",
        ),
        (
            "nan.gltf",
            one_channel(&[0.0, f32::NAN], &[0.0; 6], "LINEAR"),
            "key 1's time is not finite",
        ),
        (
            "nan-value.gltf",
            one_channel(&[0.0, 1.0], &[0.0, f32::NAN, 0.0, 0.0, 0.0, 0.0], "LINEAR"),
            "output number 1 is not finite",
        ),
    ];
    for (name, text, cause) in cases {
        let p = write(&dir, name, &text);
        let err = Model::load(&p, None).expect_err(name).to_string();
        assert!(
            err.contains(name) && err.contains("animations[0].channels[0]") && err.contains(cause),
            "{name}: {err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_translation_channel_moves_a_node_in_world_space() {
    let dir = scratch("world");
    let p = write(
        &dir,
        "linear.gltf",
        &one_channel(&[0.0, 2.0], &[0., 0., 0., 2., 4., 0.], "LINEAR"),
    );
    let mut server = AssetServer::new(&dir);
    let mut world = World::new();
    let model = server.load_model(&p);
    let root = server.spawn_model(&mut world, model, Transform::from_translation(Vec3::Z));
    server.update_until_idle(&mut world, std::time::Duration::from_secs(30));
    let mut player = AnimationPlayer::new(0);
    player.seek(0.5);
    world.insert_one(root, player).unwrap();
    radiant_scene::animation::animate(&mut world, 0.5);
    radiant_scene::propagate_transforms(&mut world);
    let (node, _) = world.get::<&AnimationTargets>(root).unwrap().0[0].unwrap();
    let g = world
        .get::<&radiant_scene::GlobalTransform>(node)
        .unwrap()
        .0;
    let at = g.translation.as_dvec3();
    assert!((at - DVec3::new(1.0, 2.0, 1.0)).length() < 1e-6, "{at}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_resaved_model_keeps_playing_at_its_clip_time() {
    let dir = scratch("reload");
    let p = write(
        &dir,
        "m.gltf",
        &one_channel(&[0.0, 2.0], &[0., 0., 0., 2., 0., 0.], "LINEAR"),
    );
    let mut server = AssetServer::new(&dir);
    server.watch().unwrap();
    let mut world = World::new();
    let model = server.load_model(&p);
    let root = server.spawn_model(&mut world, model, Transform::IDENTITY);
    server.update_until_idle(&mut world, std::time::Duration::from_secs(30));
    world.insert_one(root, AnimationPlayer::new(0)).unwrap();
    radiant_scene::animation::animate(&mut world, 0.5);
    let x = |world: &World| {
        let (node, _) = world.get::<&AnimationTargets>(root).unwrap().0[0].unwrap();
        world.get::<&Transform>(node).unwrap().translation.x
    };
    assert_eq!(x(&world), 0.5);
    // The save doubles the path; the player, on the root, is not touched by the respawn.
    write(
        &dir,
        "m.gltf",
        &one_channel(&[0.0, 2.0], &[0., 0., 0., 4., 0., 0.], "LINEAR"),
    );
    let start = std::time::Instant::now();
    loop {
        server.update(&mut world);
        sample_animations(&mut world);
        if x(&world) == 1.0 {
            break;
        }
        assert!(
            start.elapsed() < std::time::Duration::from_secs(5),
            "never reloaded"
        );
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    assert_eq!(world.get::<&AnimationPlayer>(root).unwrap().time, 0.5);
    // A bad save keeps the last good clips.
    write(
        &dir,
        "m.gltf",
        &one_channel(&[0.0, 0.0], &[0.0; 6], "LINEAR"),
    );
    let start = std::time::Instant::now();
    while start.elapsed() < std::time::Duration::from_millis(600) {
        server.update(&mut world);
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    sample_animations(&mut world);
    assert_eq!(x(&world), 1.0);
    let _ = std::fs::remove_dir_all(&dir);
}
