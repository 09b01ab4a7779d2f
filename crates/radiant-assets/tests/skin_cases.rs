//! Generated skinned files, one per special case the glTF specification allows: a
//! non-uniformly scaled joint, a mirrored one, eight influences per vertex, a skinned node
//! with a transform of its own (which glTF says is ignored), a morph target and a skin on one
//! mesh, and two clips on one skeleton crossfaded. Each is loaded through the asset server,
//! played by the ECS systems and posed; every vertex is compared with the pose computed here
//! in f64 from the case's parameters alone (not from the file, nor with radiant's code).

use std::path::PathBuf;
use std::time::Duration;

use glam::{DMat3, DMat4, DQuat, DVec3, Vec3};
use hecs::World;
use radiant_assets::AssetServer;
use radiant_scene::animation::{AnimationPlayer, advance_animations, sample_animations};
use radiant_scene::pose::{PosedMesh, pose_meshes};
use radiant_scene::{GlobalTransform, Transform, propagate_transforms};
use radiant_testdata::gltf_writer::{Accessor, Component, GltfWriter};

/// Segments of the strip along x (from 0 to 4), two vertices each end.
const SEGMENTS: usize = 12;
/// Where joint 1 sits in the bind pose.
const JOINT_X: f64 = 2.0;
/// The clips: "bend" turns joint 1 about z by up to this, "twist" about x by up to
/// `TWIST`, both LINEAR over one second.
const BEND: f64 = std::f64::consts::FRAC_PI_2;
const TWIST: f64 = std::f64::consts::FRAC_PI_3;
/// The morph target's delta, and the mesh's default weight for it.
const MORPH: [f32; 3] = [0.0, 0.0, 0.3];
const MORPH_WEIGHT: f64 = 0.5;

#[derive(Clone, Copy, Debug)]
struct Case {
    name: &'static str,
    /// Joint 1's scale in its node (the bind pose is drawn at rest).
    scale: [f32; 3],
    /// `JOINTS_n` / `WEIGHTS_n` sets (four influences each).
    sets: usize,
    /// The skinned node's own transform, which must be ignored.
    node_moved: bool,
    morph: bool,
}

/// The strip's rest positions, and joint 1's weight at each (0 up to x = 1, 1 from x = 3).
fn strip() -> (Vec<[f32; 3]>, Vec<f64>) {
    let mut p = Vec::new();
    let mut w = Vec::new();
    for i in 0..=SEGMENTS {
        let x = 4.0 * i as f64 / SEGMENTS as f64;
        for y in [-0.5, 0.5] {
            p.push([x as f32, y as f32, 0.0]);
            let s = ((x - 1.0) / 2.0).clamp(0.0, 1.0);
            w.push(s * s * (3.0 - 2.0 * s));
        }
    }
    (p, w)
}

/// Joint 1's bind transform (its node's, under joint 0 at the origin).
fn bind(case: &Case) -> DMat4 {
    DMat4::from_translation(DVec3::new(JOINT_X, 0.0, 0.0))
        * DMat4::from_scale(Vec3::from(case.scale).as_dvec3())
}

fn write(case: &Case, dir: &std::path::Path) -> PathBuf {
    let (positions, w1) = strip();
    let n = positions.len();
    let mut g = GltfWriter::new("radiant skin_cases");
    let mut indices = Vec::new();
    for i in 0..SEGMENTS as u32 {
        let a = 2 * i;
        indices.extend([a, a + 2, a + 1, a + 1, a + 2, a + 3]);
    }
    let pos = g.accessor(Accessor::vec3_f32(&positions));
    let normals = g.accessor(Accessor::floats(&vec![[0.0f32, 0.0, 1.0]; n]));
    let idx = g.accessor(Accessor::indices(&indices));
    let mut attributes = format!(r#""POSITION":{pos},"NORMAL":{normals}"#);
    // Each joint's weight split evenly over its slots: joint 0 in the first half of the
    // slots, joint 1 in the second.
    let slots = 4 * case.sets;
    for s in 0..case.sets {
        let mut joints = Vec::new();
        let mut weights = Vec::new();
        for &w in &w1 {
            for k in 0..4 {
                let slot = 4 * s + k;
                let on_one = slot >= slots / 2;
                joints.push(if on_one { 1.0 } else { 0.0 });
                let share = if on_one { w } else { 1.0 - w } / (slots / 2) as f64;
                weights.push(share);
            }
        }
        let j = g.accessor(Accessor {
            component: Component::U16,
            normalized: false,
            kind: "VEC4",
            values: joints,
            target: Some(34962),
            bounds: false,
        });
        let wt = g.accessor(Accessor {
            component: Component::F32,
            normalized: false,
            kind: "VEC4",
            values: weights,
            target: Some(34962),
            bounds: false,
        });
        attributes += &format!(r#","JOINTS_{s}":{j},"WEIGHTS_{s}":{wt}"#);
    }
    let mut primitive = format!(r#"{{"attributes":{{{attributes}}},"indices":{idx}"#);
    let mut mesh_extra = String::new();
    if case.morph {
        let delta = g.accessor(Accessor::vec3_f32(&vec![MORPH; n]));
        primitive += &format!(r#","targets":[{{"POSITION":{delta}}}]"#);
        mesh_extra = format!(r#","weights":[{MORPH_WEIGHT}]"#);
    }
    primitive.push('}');
    g.mesh_json(&format!(r#"{{"primitives":[{primitive}]{mesh_extra}}}"#));
    // Inverse bind matrices: identity for joint 0, the inverse of joint 1's bind transform.
    let ibm: Vec<f64> = [DMat4::IDENTITY, bind(case).inverse()]
        .iter()
        .flat_map(|m| m.to_cols_array())
        .collect();
    let ibm = g.accessor(Accessor {
        component: Component::F32,
        normalized: false,
        kind: "MAT4",
        values: ibm,
        target: None,
        bounds: false,
    });
    // Two clips on joint 1's rotation.
    let times = g.accessor(Accessor::scalars(&[0.0, 1.0]));
    let key = |axis: DVec3, angle: f64| {
        let q = DQuat::from_axis_angle(axis, angle);
        [q.x, q.y, q.z, q.w]
    };
    let rotations = |axis, max| Accessor {
        component: Component::F32,
        normalized: false,
        kind: "VEC4",
        values: [key(axis, 0.0), key(axis, max)].concat(),
        target: None,
        bounds: false,
    };
    let bend = g.accessor(rotations(DVec3::Z, BEND));
    let twist = g.accessor(rotations(DVec3::X, TWIST));
    // Nodes: 0 joint 0 (parent of 1), 1 joint 1, 2 the skinned mesh.
    let s = case.scale;
    g.node(r#"{"name":"root joint","children":[1]}"#);
    g.node(&format!(
        r#"{{"name":"joint","translation":[{JOINT_X},0,0],"scale":[{},{},{}]}}"#,
        s[0], s[1], s[2]
    ));
    let own = if case.node_moved {
        r#","translation":[0,100,-7],"rotation":[0.3826834,0,0,0.9238795],"scale":[3,3,3]"#
    } else {
        ""
    };
    g.node(&format!(r#"{{"name":"strip","mesh":0,"skin":0{own}}}"#));
    g.extra.push(format!(
        r#""skins":[{{"joints":[0,1],"inverseBindMatrices":{ibm}}}]"#
    ));
    g.extra.push(format!(
        r#""animations":[{{"name":"bend","channels":[{{"sampler":0,"target":{{"node":1,"path":"rotation"}}}}],"samplers":[{{"input":{times},"output":{bend}}}]}},{{"name":"twist","channels":[{{"sampler":0,"target":{{"node":1,"path":"rotation"}}}}],"samplers":[{{"input":{times},"output":{twist}}}]}}]"#
    ));
    std::fs::create_dir_all(dir).unwrap();
    g.write_gltf(dir, case.name)
}

/// Every vertex of `case` with joint 1 turned by `rotation` (in its node, before its scale),
/// in world space: `Σ w · G · IBM · (v + morph)`, the skinned node's own transform ignored.
fn reference(case: &Case, rotation: DQuat) -> Vec<DVec3> {
    let (positions, w1) = strip();
    let g1 = DMat4::from_translation(DVec3::new(JOINT_X, 0.0, 0.0))
        * DMat4::from_quat(rotation)
        * DMat4::from_scale(Vec3::from(case.scale).as_dvec3());
    let m1 = g1 * bind(case).inverse();
    positions
        .iter()
        .zip(&w1)
        .map(|(p, &w)| {
            let mut v = Vec3::from(*p).as_dvec3();
            if case.morph {
                v += Vec3::from(MORPH).as_dvec3() * MORPH_WEIGHT;
            }
            v * (1.0 - w) + m1.transform_point3(v) * w
        })
        .collect()
}

/// The posed strip in world space (its posed mesh taken to the world by its entity), and
/// its normals there.
fn posed(world: &World, server: &AssetServer) -> (Vec<DVec3>, Vec<DVec3>, Vec<u32>) {
    let (p, g) = world
        .query::<(&PosedMesh, &GlobalTransform)>()
        .iter()
        .map(|(p, g)| (p.clone(), g.0))
        .next()
        .expect("a posed strip");
    let mesh = server.store.meshes.get(p.posed).expect("posed mesh");
    let m = glam::Mat4::from(g).as_dmat4();
    let normal = DMat3::from_mat4(m).inverse().transpose();
    (
        mesh.positions
            .iter()
            .map(|v| m.transform_point3(v.as_dvec3()))
            .collect(),
        mesh.normals
            .iter()
            .map(|n| (normal * n.as_dvec3()).normalize())
            .collect(),
        mesh.indices.clone(),
    )
}

fn load(case: &Case, dir: &std::path::Path) -> (World, AssetServer, hecs::Entity) {
    let path = write(case, dir);
    let mut server = AssetServer::new(dir);
    let mut world = World::new();
    let model = server.load_model(&path);
    let root = server.spawn_model(&mut world, model, Transform::IDENTITY);
    server.update_until_idle(&mut world, Duration::from_secs(30));
    assert!(
        world.query::<&PosedMesh>().iter().next().is_some(),
        "{}: {:?}",
        case.name,
        server.error(&path)
    );
    (world, server, root)
}

fn pose(world: &mut World, server: &mut AssetServer) {
    sample_animations(world);
    propagate_transforms(world);
    pose_meshes(world, &mut server.store.meshes);
}

/// Positions within 1e-4 of the reference (the strip is 4 long), and every triangle facing
/// the way its posed normals do (a mirrored joint reverses the winding).
fn check(case: &Case, what: &str, got: &(Vec<DVec3>, Vec<DVec3>, Vec<u32>), want: &[DVec3]) {
    let (p, n, indices) = got;
    assert_eq!(p.len(), want.len(), "{}: vertex count", case.name);
    let worst = p
        .iter()
        .zip(want)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-4,
        "{} {what}: a vertex is {worst:e} from the reference",
        case.name
    );
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| p[t[k] as usize]);
        let face = (b - a).cross(c - a);
        if face.length() > 1e-9 {
            assert!(
                face.dot(n[t[0] as usize]) > 0.0,
                "{} {what}: a triangle faces away from its normal",
                case.name
            );
        }
    }
}

const CASES: [Case; 6] = [
    Case {
        name: "plain",
        scale: [1.0, 1.0, 1.0],
        sets: 1,
        node_moved: false,
        morph: false,
    },
    Case {
        name: "non_uniform_joint",
        scale: [1.0, 2.0, 0.5],
        sets: 1,
        node_moved: false,
        morph: false,
    },
    Case {
        name: "mirrored_joint",
        scale: [-1.0, 1.0, 1.0],
        sets: 1,
        node_moved: false,
        morph: false,
    },
    Case {
        name: "eight_influences",
        scale: [1.0, 1.0, 1.0],
        sets: 2,
        node_moved: false,
        morph: false,
    },
    Case {
        name: "node_transform_ignored",
        scale: [1.0, 1.0, 1.0],
        sets: 1,
        node_moved: true,
        morph: false,
    },
    Case {
        name: "morph_and_skin",
        scale: [1.5, 0.7, 1.0],
        sets: 2,
        node_moved: true,
        morph: true,
    },
];

#[test]
fn each_special_case_poses_as_computed_independently() {
    let dir = std::env::temp_dir().join(format!("radiant-skin-cases-{}", std::process::id()));
    for case in &CASES {
        let (mut world, mut server, root) = load(case, &dir.join(case.name));
        let mut player = AnimationPlayer::new(0);
        player.paused = true;
        world.insert_one(root, player).unwrap();
        for t in [0.0, 0.3, 0.75, 1.0] {
            world
                .get::<&mut AnimationPlayer>(root)
                .unwrap()
                .seek(t as f32);
            pose(&mut world, &mut server);
            let want = reference(case, DQuat::from_rotation_z(BEND * t));
            check(case, &format!("at {t} s"), &posed(&world, &server), &want);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two clips on one skeleton: "bend" playing, then a crossfade to "twist" over a second
/// (the Fox sample's Survey / Walk / Run case): joint 1's rotation is the slerp of the two
/// clips' rotations at their own times by the fade's weight.
#[test]
fn a_crossfade_between_two_clips_blends_the_skeleton() {
    let dir = std::env::temp_dir().join(format!("radiant-skin-fade-{}", std::process::id()));
    let case = CASES[5];
    let (mut world, mut server, root) = load(&case, &dir);
    let mut player = AnimationPlayer::new(0);
    player.seek(0.5);
    world.insert_one(root, player).unwrap();
    world
        .get::<&mut AnimationPlayer>(root)
        .unwrap()
        .crossfade_to(1, 1.0);
    for step in 0..4 {
        advance_animations(&mut world, 0.2);
        pose(&mut world, &mut server);
        let p = *world.get::<&AnimationPlayer>(root).unwrap();
        let fade = p.fade.expect("still fading");
        let (w, from_t, to_t) = (fade.weight() as f64, fade.from_time as f64, p.time as f64);
        assert!((w - 0.2 * (step + 1) as f64).abs() < 1e-5, "weight {w}");
        let from = DQuat::from_rotation_z(BEND * from_t.min(1.0));
        let to = DQuat::from_rotation_x(TWIST * to_t.min(1.0));
        let want = reference(&case, from.slerp(to, w));
        check(
            &case,
            &format!("fade step {step}"),
            &posed(&world, &server),
            &want,
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
