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

/// The components of accessor `a` of a glTF JSON as f64, read from its buffer in `bins` by
/// hand (floats, unsigned bytes and shorts, with the view's stride).
fn components(json: &gltf::json::Root, bins: &[Vec<u8>], a: usize) -> Vec<f64> {
    let acc = &json.accessors[a];
    let view = &json.buffer_views[acc.buffer_view.unwrap().value()];
    let bin = &bins[view.buffer.value()];
    let start =
        view.byte_offset.map_or(0, |o| o.0) as usize + acc.byte_offset.map_or(0, |o| o.0) as usize;
    let comps = acc.type_.unwrap().multiplicity();
    let (size, read): (usize, fn(&[u8]) -> f64) = match acc.component_type.unwrap().0 {
        gltf::json::accessor::ComponentType::F32 => {
            (4, |b| f32::from_le_bytes(b.try_into().unwrap()) as f64)
        }
        gltf::json::accessor::ComponentType::U16 => {
            (2, |b| u16::from_le_bytes(b.try_into().unwrap()) as f64)
        }
        gltf::json::accessor::ComponentType::U8 => (1, |b| b[0] as f64),
        other => panic!("component type {other:?}"),
    };
    let stride = view.byte_stride.map_or(comps * size, |s| s.0);
    let mut out = Vec::new();
    for e in 0..acc.count.0 as usize {
        for c in 0..comps {
            let at = start + e * stride + c * size;
            out.push(read(&bin[at..at + size]));
        }
    }
    out
}

/// The little-endian floats of accessor `a`, read by hand.
fn floats(json: &gltf::json::Root, bins: &[Vec<u8>], a: usize) -> Vec<f32> {
    components(json, bins, a)
        .into_iter()
        .map(|v| v as f32)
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
    let bin = vec![std::fs::read(path.with_file_name("CesiumMilkTruck_data.bin")).unwrap()];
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

/// A Khronos skinned sample, posed by its first clip at `times`, against the pose computed
/// here from the file's JSON and bytes alone: every node's TRS (its LINEAR channels sampled
/// in f64, rotations by slerp), the node hierarchy, the skin's joint matrices, and every
/// vertex moved by `Σ w · G_joint · IBM`. Returns the worst vertex error.
fn check_sample_against_its_bytes(dir: &Path, file: &str, times: &[f32], bends: f64) -> f64 {
    use glam::{DMat4, DVec4};
    let path = dir.join(file);
    let json: gltf::json::Root =
        gltf::json::deserialize::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let bins: Vec<Vec<u8>> = json
        .buffers
        .iter()
        .map(|b| std::fs::read(dir.join(b.uri.as_deref().expect("a file buffer"))).unwrap())
        .collect();

    let mut server = AssetServer::new(dir);
    let mut world = World::new();
    let model = server.load_model(&path);
    let root = server.spawn_model(&mut world, model, Transform::IDENTITY);
    server.update_until_idle(&mut world, std::time::Duration::from_secs(30));
    let (part, skin) = world
        .query::<(hecs::Entity, &radiant_scene::pose::PosedMesh)>()
        .iter()
        .map(|(e, s)| (e, s.clone()))
        .next()
        .expect("a skinned part");
    assert_eq!(
        skin.skin.as_ref().unwrap().joints.len(),
        json.skins[0].joints.len()
    );

    // The reference: each node's TRS, its animated properties from the clip's channels.
    let anim = &json.animations[0];
    let channel = |node: usize, path: &str, t: f64| -> Option<Vec<f64>> {
        let ch = anim.channels.iter().find(|c| {
            c.target.node.value() == node
                && format!("{:?}", c.target.path.unwrap()).to_lowercase() == path
        })?;
        let sampler = &anim.samplers[ch.sampler.value()];
        let times = components(&json, &bins, sampler.input.value());
        let values = components(&json, &bins, sampler.output.value());
        let w = values.len() / times.len();
        let k = times.partition_point(|&x| x <= t);
        let key = |i: usize| values[i * w..(i + 1) * w].to_vec();
        if k == 0 {
            return Some(key(0));
        }
        if k == times.len() {
            return Some(key(k - 1));
        }
        let s = (t - times[k - 1]) / (times[k] - times[k - 1]);
        let (a, b) = (key(k - 1), key(k));
        if w == 4 {
            let q = slerp64(
                DQuat::from_xyzw(a[0], a[1], a[2], a[3]),
                DQuat::from_xyzw(b[0], b[1], b[2], b[3]),
                s,
            );
            return Some(q.to_array().to_vec());
        }
        Some(a.iter().zip(&b).map(|(a, b)| a + (b - a) * s).collect())
    };
    let local = |i: usize, t: f64| -> DMat4 {
        let n = &json.nodes[i];
        if let Some(m) = n.matrix {
            return DMat4::from_cols_array(&m.map(|x| x as f64));
        }
        let mut tr = n
            .translation
            .map_or(DVec3::ZERO, |v| DVec3::from(v.map(|x| x as f64)));
        let mut ro = n.rotation.map_or(DQuat::IDENTITY, |r| {
            let r = r.0.map(|x| x as f64);
            DQuat::from_xyzw(r[0], r[1], r[2], r[3])
        });
        let mut sc = n
            .scale
            .map_or(DVec3::ONE, |v| DVec3::from(v.map(|x| x as f64)));
        if let Some(v) = channel(i, "translation", t) {
            tr = DVec3::new(v[0], v[1], v[2]);
        }
        if let Some(q) = channel(i, "rotation", t) {
            ro = DQuat::from_xyzw(q[0], q[1], q[2], q[3]).normalize();
        }
        if let Some(v) = channel(i, "scale", t) {
            sc = DVec3::new(v[0], v[1], v[2]);
        }
        DMat4::from_scale_rotation_translation(sc, ro, tr)
    };
    let parent = |i: usize| {
        json.nodes.iter().position(|n| {
            n.children
                .as_ref()
                .is_some_and(|c| c.iter().any(|c| c.value() == i))
        })
    };
    let global = |i: usize, t: f64| -> DMat4 {
        let mut m = local(i, t);
        let mut at = i;
        while let Some(p) = parent(at) {
            m = local(p, t) * m;
            at = p;
        }
        m
    };
    let mesh = json
        .nodes
        .iter()
        .find(|n| n.skin.is_some())
        .and_then(|n| n.mesh)
        .expect("a skinned node")
        .value();
    let prim = &json.meshes[mesh].primitives[0];
    let attr = |name: &str| {
        prim.attributes
            .iter()
            .find(|(k, _)| format!("{:?}", k.as_ref().unwrap()).contains(name))
            .map(|(_, a)| a.value())
            .unwrap()
    };
    let positions = components(&json, &bins, attr("Positions"));
    let joints = components(&json, &bins, attr("Joints"));
    let weights = components(&json, &bins, attr("Weights"));
    let ibm = components(
        &json,
        &bins,
        json.skins[0].inverse_bind_matrices.unwrap().value(),
    );
    let skin_joints: Vec<usize> = json.skins[0].joints.iter().map(|j| j.value()).collect();

    let mut player = AnimationPlayer::new(0);
    player.paused = true;
    world.insert_one(root, player).unwrap();
    let mut worst = 0.0f64;
    let mut moved_most = 0.0f64;
    for &t in times {
        world.get::<&mut AnimationPlayer>(root).unwrap().seek(t);
        sample_animations(&mut world);
        radiant_scene::propagate_transforms(&mut world);
        radiant_scene::pose::pose_meshes(&mut world, &mut server.store.meshes);
        let g = world
            .get::<&radiant_scene::GlobalTransform>(part)
            .unwrap()
            .0;
        let posed = server.store.meshes.get(skin.posed).unwrap().clone();
        let palette: Vec<DMat4> = skin_joints
            .iter()
            .enumerate()
            .map(|(j, &node)| {
                let m = DMat4::from_cols_slice(&ibm[16 * j..16 * j + 16]);
                global(node, t as f64) * m
            })
            .collect();
        let mut scale = 0.0f64;
        let mut moved = 0.0f64;
        for v in 0..positions.len() / 3 {
            let p = DVec4::new(
                positions[3 * v],
                positions[3 * v + 1],
                positions[3 * v + 2],
                1.0,
            );
            let mut want = DVec4::ZERO;
            for k in 0..4 {
                want += palette[joints[4 * v + k] as usize] * p * weights[4 * v + k];
            }
            let got = g.transform_point3(posed.positions[v]).as_dvec3();
            let rest = g.transform_point3(skin.rest.positions[v]).as_dvec3();
            moved = moved.max((got - rest).length());
            scale = scale.max(want.truncate().length());
            worst = worst.max((got - want.truncate()).length());
        }
        assert!(
            worst < 1e-4 * scale.max(1.0),
            "{file}, t = {t}: off by {worst} (scale {scale})"
        );
        println!("{file}, t = {t}: vertices moved up to {moved:.3} from the mesh as stored");
        moved_most = moved_most.max(moved);
    }
    assert!(
        moved_most > bends,
        "{file}: the bones bend the mesh: {moved_most}"
    );
    println!(
        "{file}: worst vertex error {worst:.2e} over {} times",
        times.len()
    );
    worst
}

/// RiggedSimple's cylinder, posed by its animated bone (translation, rotation and scale
/// channels on one node), and SimpleSkin's strip, by a rotation channel on its second
/// joint, each against the pose computed from its bytes.
#[test]
fn the_skinned_samples_are_posed_as_computed_from_their_bytes() {
    let test = "the_skinned_samples_are_posed_as_computed_from_their_bytes";
    if let Some(dir) = radiant_testdata::dir("gltf/RiggedSimple/glTF", test) {
        check_sample_against_its_bytes(&dir, "RiggedSimple.gltf", &[0.0, 0.3, 0.9, 1.4, 2.0], 0.5);
    }
    if let Some(dir) = radiant_testdata::dir("gltf/SimpleSkin/glTF", test) {
        check_sample_against_its_bytes(
            &dir,
            "SimpleSkin.gltf",
            &[0.0, 0.5, 1.25, 2.5, 4.0, 5.5],
            0.1,
        );
    }
}

/// A triangle with one morph target (every vertex +1 in y), the mesh's default weight 0.25,
/// and a clip that drives the weight from 0 to 1 over a second.
fn morphing_triangle() -> String {
    let mut bytes = Vec::new();
    let floats: [f32; 9 + 9 + 2 + 2] = [
        0., 0., 0., 1., 0., 0., 0., 0., 1., // positions
        0., 1., 0., 0., 1., 0., 0., 1., 0., // the target's deltas
        0., 1., // key times
        0., 1., // weights
    ];
    for v in floats {
        bytes.extend(v.to_le_bytes());
    }
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
"nodes":[{{"name":"tri","mesh":0}}],
"meshes":[{{"weights":[0.25],"primitives":[{{"attributes":{{"POSITION":0}},"targets":[{{"POSITION":1}}]}}]}}],
"animations":[{{"name":"rise","channels":[{{"sampler":0,"target":{{"node":0,"path":"weights"}}}}],
"samplers":[{{"input":2,"output":3,"interpolation":"LINEAR"}}]}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,0,1]}},
{{"bufferView":0,"byteOffset":36,"componentType":5126,"count":3,"type":"VEC3"}},
{{"bufferView":0,"byteOffset":72,"componentType":5126,"count":2,"type":"SCALAR"}},
{{"bufferView":0,"byteOffset":80,"componentType":5126,"count":2,"type":"SCALAR"}}],
"bufferViews":[{{"buffer":0,"byteLength":{}}}],
"buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{}"}}]}}"#,
        bytes.len(),
        bytes.len(),
        base64(&bytes)
    )
}

#[test]
fn morph_targets_follow_the_default_and_the_animated_weights() {
    let dir = scratch("morph");
    let p = write(&dir, "tri.gltf", &morphing_triangle());
    let mut server = AssetServer::new(&dir);
    let mut world = World::new();
    let model = server.load_model(&p);
    let root = server.spawn_model(&mut world, model, Transform::IDENTITY);
    server.update_until_idle(&mut world, std::time::Duration::from_secs(30));
    let (posed, node) = world
        .query::<(&radiant_scene::pose::PosedMesh, &radiant_scene::Parent)>()
        .iter()
        .map(|(p, parent)| (p.posed, parent.0))
        .next()
        .expect("a morphed part");
    let y = |server: &AssetServer| server.store.meshes.get(posed).unwrap().positions[0].y;
    radiant_scene::propagate_transforms(&mut world);
    radiant_scene::pose::pose_meshes(&mut world, &mut server.store.meshes);
    assert!(
        (y(&server) - 0.25).abs() < 1e-6,
        "the mesh's default weight: {}",
        y(&server)
    );
    assert_eq!(
        world
            .get::<&radiant_scene::animation::MorphWeights>(node)
            .unwrap()
            .0,
        vec![0.25]
    );
    let mut player = AnimationPlayer::new(0);
    player.seek(0.5);
    world.insert_one(root, player).unwrap();
    sample_animations(&mut world);
    radiant_scene::pose::pose_meshes(&mut world, &mut server.store.meshes);
    assert!(
        (y(&server) - 0.5).abs() < 1e-6,
        "the clip's weight: {}",
        y(&server)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
