//! The bake's tests: closed boxes against E/(1 − ρ), a lit floor, moving geometry, bad
//! inputs and entities leaving radiosity.

use super::*;
use glam::Quat;
use radiant_assets::AssetStore;
use radiant_scene::{PointLight, Transform, propagate_transforms};

/// A unit cube whose faces are wound towards its inside.
fn inward_cube() -> Mesh {
    let mut m = Mesh::cube(1.0);
    for t in m.indices.chunks_exact_mut(3) {
        t.swap(1, 2);
    }
    for n in &mut m.normals {
        *n = -*n;
    }
    m
}

fn settings() -> RadiositySettings {
    RadiositySettings {
        patch_size: 0.25,
        element_size: 0.12,
        refine_passes: 0,
        convergence: Convergence {
            tolerance: 1e-3,
            ..Convergence::default()
        },
        ..RadiositySettings::default()
    }
}

#[test]
fn a_closed_emitting_box_bakes_e_over_one_minus_rho() {
    let (e, rho) = (Vec3::new(0.5, 1.0, 2.0), 0.6);
    let mut world = World::new();
    let mut store = AssetStore::new();
    let cube = store.meshes.insert(inward_cube());
    let m = store.materials.insert(Material {
        emission: e,
        ..Material::diffuse(Vec3::splat(rho))
    });
    let box_ = world.spawn((Transform::IDENTITY, cube, m, Shading::Radiosity));
    propagate_transforms(&mut world);
    let mut r = Radiosity::new(settings());
    let report = r.update(&world, &store, None, |_| {});
    assert_eq!(report.outcome, Outcome::Solved);
    assert!(report.unshot <= 1e-3, "{report:?}");
    r.install(&mut world, &mut store.meshes);
    let baked = world.get::<&RadiosityMesh>(box_).expect("baked").0;
    let mesh = store.meshes.get(baked).unwrap();
    // What is shown: kd · colour + emission, with colour the irradiance / π.
    let exact = e / (1.0 - rho);
    for c in &mesh.colors {
        let l = e + rho * c.truncate();
        let err = ((l - exact) / exact).abs().max_element();
        assert!(err < 0.02, "radiance {l} against {exact}");
    }
    // Nothing changed: reused, nothing shot, nothing to install.
    let again = r.update(&world, &store, None, |_| {});
    assert_eq!((again.outcome, again.shots), (Outcome::Reused, 0));
    let generation = store.meshes.generation(baked);
    r.install(&mut world, &mut store.meshes);
    assert_eq!(store.meshes.generation(baked), generation);
}

/// The defect of Mitsuba's Cornell box: a floor patch that runs under a closed box shot
/// the light of its lit part from the part under the box too, into the box's inside, and
/// the bake then showed the brighter inside of the box's faces. Light leaves a patch only
/// where it fell, so the inside of a closed box stays dark and every face shows its
/// outside, for boxes turned about one axis or several, large or small, resting on the
/// floor or sunk into it.
#[test]
fn a_closed_box_on_a_lit_floor_stays_dark_inside() {
    let turns = [
        Quat::from_rotation_y(-17f32.to_radians()),
        Quat::from_rotation_y(0.0),
        Quat::from_euler(glam::EulerRot::YXZ, 0.4, 0.0, 0.0),
    ];
    for (k, (turn, size, sink)) in [
        (turns[0], 0.6, 0.0),
        (turns[1], 1.5, 0.0),
        (turns[2], 0.8, 0.2),
    ]
    .into_iter()
    .enumerate()
    {
        let mut world = World::new();
        let mut store = AssetStore::new();
        let floor = store.meshes.insert(Mesh::plane(4.0, 4.0, 1));
        let cube = store.meshes.insert(Mesh::cube(1.0));
        let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.8)));
        world.spawn((Transform::IDENTITY, floor, grey, Shading::Radiosity));
        let block = world.spawn((
            Transform {
                translation: Vec3::new(0.3, size * 0.5 - sink, 0.2),
                rotation: turn,
                scale: Vec3::splat(size),
            },
            cube,
            grey,
            Shading::Radiosity,
        ));
        world.spawn((
            PointLight::new(40.0),
            Transform::from_translation(Vec3::new(1.2, 3.0, 1.5)),
        ));
        propagate_transforms(&mut world);
        let mut r = Radiosity::new(RadiositySettings {
            patch_size: 0.25,
            element_size: 0.08,
            ..RadiositySettings::default()
        });
        let report = r.update(&world, &store, None, |_| {});
        assert_eq!(report.outcome, Outcome::Solved);
        let state = r.state.as_ref().unwrap();
        let s = state.surfaces.iter().find(|s| s.entity == block).unwrap();
        let (mut inside, mut outside, mut area) = (0.0, 0.0, 0.0);
        for e in elements_of(s, &state.solver) {
            inside += luminance(e.irradiance[BACK]) * e.area;
            outside += luminance(e.irradiance[FRONT]) * e.area;
            area += e.area;
        }
        let (inside, outside) = (inside / area, outside / area);
        println!("box {k}: irradiance/π inside {inside:.3e}, outside {outside:.3e}");
        assert!(
            inside < 1e-3 * outside,
            "box {k}: light inside the closed box: {inside:.3e} against {outside:.3e} outside"
        );
        assert!(
            shown_sides(s, &state.solver)
                .iter()
                .all(|&side| side == FRONT)
        );
    }
}

/// A block moving over a lit floor, frame after frame: solved from the start each frame
/// under [`WhileMoving::Resolve`]; under [`WhileMoving::StandIn`], the stand-in (no baked
/// mesh, so the raster passes draw Gouraud) while it moves, and solved once it holds
/// still for a frame.
#[test]
fn moving_geometry_is_solved_again_or_shown_by_the_stand_in() {
    for moving in [WhileMoving::Resolve, WhileMoving::StandIn] {
        let mut world = World::new();
        let mut store = AssetStore::new();
        let floor = store.meshes.insert(Mesh::plane(4.0, 4.0, 1));
        let cube = store.meshes.insert(Mesh::cube(0.5));
        let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.7)));
        let ground = world.spawn((Transform::IDENTITY, floor, grey, Shading::Radiosity));
        let block = world.spawn((
            Transform::from_translation(Vec3::Y * 0.25),
            cube,
            grey,
            Shading::Radiosity,
        ));
        world.spawn((
            PointLight::new(20.0),
            Transform::from_translation(Vec3::new(0.5, 3.0, 0.5)),
        ));
        let mut r = Radiosity::new(RadiositySettings {
            moving,
            ..settings()
        });
        let mut frame = |world: &mut World, store: &mut AssetStore| {
            propagate_transforms(world);
            let report = r.update(world, store, None, |_| {});
            r.install(world, &mut store.meshes);
            report.outcome
        };
        assert_eq!(
            frame(&mut world, &mut store),
            Outcome::Solved,
            "{moving:?}: first frame"
        );
        assert!(world.get::<&RadiosityMesh>(ground).is_ok());
        for step in 1..=3 {
            world.get::<&mut Transform>(block).unwrap().translation.x = 0.2 * step as f32;
            let outcome = frame(&mut world, &mut store);
            match moving {
                WhileMoving::Resolve => assert_eq!(outcome, Outcome::Solved),
                WhileMoving::StandIn => {
                    assert_eq!(outcome, Outcome::StandIn, "step {step}");
                    for e in [ground, block] {
                        assert!(
                            world.get::<&RadiosityMesh>(e).is_err(),
                            "step {step}: a stale baked mesh is still shown"
                        );
                    }
                }
            }
        }
        // It holds still: solved (stand-in), or already solved and now reused.
        let held = frame(&mut world, &mut store);
        let want = match moving {
            WhileMoving::Resolve => Outcome::Reused,
            WhileMoving::StandIn => Outcome::Solved,
        };
        assert_eq!(held, want, "{moving:?}: the first still frame");
        assert!(
            world.get::<&RadiosityMesh>(ground).is_ok(),
            "{moving:?}: baked again"
        );
        assert_eq!(frame(&mut world, &mut store), Outcome::Reused, "{moving:?}");
    }
}

#[test]
fn bad_meshes_and_transforms_are_left_out_without_a_panic() {
    let mut world = World::new();
    let mut store = AssetStore::new();
    let mut broken = Mesh::plane(1.0, 1.0, 1);
    broken.positions[0].x = f32::NAN;
    let broken = store.meshes.insert(broken);
    let floor = store.meshes.insert(Mesh::plane(2.0, 2.0, 1));
    let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.5)));
    let nan = world.spawn((Transform::IDENTITY, broken, grey, Shading::Radiosity));
    let flat = world.spawn((
        Transform {
            scale: Vec3::ZERO,
            ..Transform::IDENTITY
        },
        floor,
        grey,
        Shading::Radiosity,
    ));
    let good = world.spawn((Transform::IDENTITY, floor, grey, Shading::Radiosity));
    world.spawn((PointLight::new(2.0), Transform::from_translation(Vec3::Y)));
    propagate_transforms(&mut world);
    let mut r = Radiosity::new(settings());
    let report = r.update(&world, &store, None, |_| {});
    assert_eq!(report.surfaces, 1, "{report:?}");
    r.install(&mut world, &mut store.meshes);
    assert!(world.get::<&RadiosityMesh>(good).is_ok());
    assert!(world.get::<&RadiosityMesh>(nan).is_err());
    assert!(world.get::<&RadiosityMesh>(flat).is_err());
}

#[test]
fn entities_that_leave_radiosity_lose_their_baked_mesh() {
    let mut world = World::new();
    let mut store = AssetStore::new();
    let floor = store.meshes.insert(Mesh::plane(2.0, 2.0, 1));
    let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.5)));
    let e = world.spawn((Transform::IDENTITY, floor, grey, Shading::Radiosity));
    world.spawn((PointLight::new(2.0), Transform::from_translation(Vec3::Y)));
    propagate_transforms(&mut world);
    let mut r = Radiosity::new(settings());
    r.update(&world, &store, None, |_| {});
    r.install(&mut world, &mut store.meshes);
    let baked = world.get::<&RadiosityMesh>(e).unwrap().0;
    *world.get::<&mut Shading>(e).unwrap() = Shading::Phong;
    assert_eq!(
        r.update(&world, &store, None, |_| {}).outcome,
        Outcome::Nothing
    );
    r.install(&mut world, &mut store.meshes);
    assert!(world.get::<&RadiosityMesh>(e).is_err());
    assert!(!store.meshes.contains(baked));
}

/// The fraction of a uniform sky that the faces of the axis-aligned box `(lo, hi)` hide from
/// a point with normal +Y: the sum of the exact form factors of the faces that face it (a
/// convex box's faces do not overlap as seen from outside).
fn box_form_factor(at: Vec3, (lo, hi): (Vec3, Vec3)) -> f32 {
    let c = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    let faces = [
        (
            c(0.0, -1.0, 0.0),
            [
                c(lo.x, lo.y, lo.z),
                c(hi.x, lo.y, lo.z),
                c(hi.x, lo.y, hi.z),
                c(lo.x, lo.y, hi.z),
            ],
        ),
        (
            c(-1.0, 0.0, 0.0),
            [
                c(lo.x, lo.y, lo.z),
                c(lo.x, hi.y, lo.z),
                c(lo.x, hi.y, hi.z),
                c(lo.x, lo.y, hi.z),
            ],
        ),
        (
            c(1.0, 0.0, 0.0),
            [
                c(hi.x, lo.y, lo.z),
                c(hi.x, hi.y, lo.z),
                c(hi.x, hi.y, hi.z),
                c(hi.x, lo.y, hi.z),
            ],
        ),
        (
            c(0.0, 0.0, -1.0),
            [
                c(lo.x, lo.y, lo.z),
                c(hi.x, lo.y, lo.z),
                c(hi.x, hi.y, lo.z),
                c(lo.x, hi.y, lo.z),
            ],
        ),
        (
            c(0.0, 0.0, 1.0),
            [
                c(lo.x, lo.y, hi.z),
                c(hi.x, lo.y, hi.z),
                c(hi.x, hi.y, hi.z),
                c(lo.x, hi.y, hi.z),
            ],
        ),
    ];
    faces
        .iter()
        .filter(|(n, q)| n.dot(at - q[0]) > 0.0)
        .map(|(_, q)| crate::form_factor::point_to_polygon(at, Vec3::Y, q) as f32)
        .sum()
}

/// A sky of radiance 1 above the horizon and black below (so the floor's top is its brighter
/// side, the one its vertices show).
fn upper(d: Vec3) -> Vec3 {
    Vec3::splat((d.y > 0.0) as u32 as f32)
}

/// An environment image lights a radiosity floor with visibility: under a uniform sky of
/// radiance 1, a box hovering over the floor (an occluder of another pass) hides its form
/// factor, 1 − F at each baked vertex; the box turned and moved changes nothing in that.
/// A brighter image is re-shot as the difference, and a reloaded image (a new generation
/// of the same handle) too.
#[test]
fn an_environment_lights_a_floor_past_an_occluder_and_is_reshot_when_edited() {
    for (centre, size) in [
        (Vec3::new(0.0, 0.8, 0.0), 1.0),
        (Vec3::new(0.6, 0.5, -0.4), 0.6),
    ] {
        let mut world = World::new();
        let mut store = AssetStore::new();
        let floor = store.meshes.insert(Mesh::plane(4.0, 4.0, 1));
        let cube = store.meshes.insert(Mesh::cube(size));
        let white = store.materials.insert(Material::diffuse(Vec3::ONE));
        let ground = world.spawn((Transform::IDENTITY, floor, white, Shading::Radiosity));
        world.spawn((
            Transform::from_translation(centre),
            cube,
            white,
            Shading::Phong,
        ));
        let sky = store
            .textures
            .insert(radiant_scene::environment::image_of(64, 32, upper));
        let env = world.spawn((radiant_scene::Environment::new(sky),));
        propagate_transforms(&mut world);
        let mut r = Radiosity::new(RadiositySettings {
            environment_samples: 256,
            ..settings()
        });
        let frame = |r: &mut Radiosity, world: &mut World, store: &mut AssetStore| {
            let report = r.update(world, store, None, |_| {});
            r.install(world, &mut store.meshes);
            let baked = world.get::<&RadiosityMesh>(ground).expect("baked").0;
            let mesh = store.meshes.get(baked).unwrap();
            let values: Vec<(Vec3, Vec3)> = mesh
                .positions
                .iter()
                .zip(&mesh.colors)
                .map(|(p, c)| (*p, c.truncate()))
                .collect();
            (report, values)
        };
        let (report, first) = frame(&mut r, &mut world, &mut store);
        assert_eq!(report.outcome, Outcome::Solved);
        // Each element's direct light at its centre against the exact answer there (what
        // the gathering estimates), and each vertex (the mean of its elements) more loosely.
        let half = Vec3::splat(size / 2.0);
        let exact = |p: Vec3| 1.0 - box_form_factor(p, (centre - half, centre + half));
        let state = r.state.as_ref().expect("solved");
        let (mut worst, mut shaded) = (0.0f32, 0);
        for e in &state.solver.elements {
            if !e.receives {
                continue;
            }
            let expected = exact(e.centroid);
            let err = (e.direct[FRONT].x - expected).abs();
            worst = worst.max(err);
            shaded += (expected < 0.8) as usize;
            assert!(
                err < 0.025,
                "box at {centre}: element at {} has {}, 1 − F = {expected}",
                e.centroid,
                e.direct[FRONT]
            );
            // (the image is read bilinearly: its horizon row bleeds a little below)
            assert!(
                e.direct[BACK].max_element() < 2e-3,
                "{}: nothing below the horizon",
                e.direct[BACK]
            );
        }
        assert!(shaded > 4, "too few elements under the box ({shaded})");
        // The baked vertices (each the mean of its elements) show the shadow, and the open
        // floor around it.
        let darkest = first.iter().map(|(_, c)| c.x).fold(f32::INFINITY, f32::min);
        assert!(
            darkest < 0.85,
            "box at {centre}: no baked vertex is in shadow ({darkest})"
        );
        for (p, c) in first.iter().filter(|(p, _)| exact(*p) > 0.97) {
            assert!(c.x > 0.93, "box at {centre}: open floor at {p} shows {c}");
        }
        println!(
            "box at {centre}: worst |error| {worst:.4} over {} elements",
            state.solver.elements.len()
        );

        world
            .get::<&mut radiant_scene::Environment>(env)
            .unwrap()
            .intensity = 2.0;
        let (report, brighter) = frame(&mut r, &mut world, &mut store);
        assert_eq!(report.outcome, Outcome::Reshot);
        for ((_, a), (_, b)) in first.iter().zip(&brighter) {
            assert!(
                (*b - 2.0 * *a).abs().max_element() < 1e-4 * a.x.max(1.0),
                "{a} → {b}"
            );
        }

        store.textures.replace(
            sky,
            radiant_scene::environment::image_of(32, 16, |_| Vec3::ZERO),
        );
        let (report, dark) = frame(&mut r, &mut world, &mut store);
        assert_eq!(
            report.outcome,
            Outcome::Reshot,
            "a reloaded image is re-shot"
        );
        for (p, c) in &dark {
            assert!(c.abs().max_element() < 1e-4, "{p}: {c} under a black image");
        }
    }
}

/// One system handed a second world and store (as a benchmark or an editor that opens
/// another scene does): the entities and handles of the two are numbered alike, and the
/// second store's own meshes must be neither replaced nor removed by what the first bake
/// installed.
#[test]
fn a_second_world_keeps_its_own_meshes() {
    // The second store holds a cube where the first holds the baked floor.
    let scene = |light: f32, cube: bool| {
        let mut world = World::new();
        let mut store = AssetStore::new();
        let floor = store.meshes.insert(Mesh::plane(2.0, 2.0, 1));
        let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.5)));
        let ground = world.spawn((Transform::IDENTITY, floor, grey, Shading::Radiosity));
        let cube = cube.then(|| {
            let cube = store.meshes.insert(Mesh::cube(0.2));
            world.spawn((
                Transform::from_translation(Vec3::Y * 0.5),
                cube,
                grey,
                Shading::Phong,
            ));
            cube
        });
        world.spawn((PointLight::new(light), Transform::from_translation(Vec3::Y)));
        propagate_transforms(&mut world);
        (world, store, ground, (floor, cube))
    };
    let mut r = Radiosity::new(settings());
    let (mut first, mut first_store, first_ground, _) = scene(4.0, false);
    r.update(&first, &first_store, None, |_| {});
    r.install(&mut first, &mut first_store.meshes);
    let (mut second, mut store, ground, (floor, cube)) = scene(8.0, true);
    let cube = cube.expect("a cube");
    assert_eq!(
        ground, first_ground,
        "the two worlds number their entities alike"
    );
    assert_eq!(
        cube,
        first.get::<&RadiosityMesh>(first_ground).unwrap().0,
        "the second store's cube has the first bake's handle"
    );
    let (source, cube_source) = (
        store.meshes.get(floor).unwrap().clone(),
        store.meshes.get(cube).unwrap().clone(),
    );
    assert_eq!(
        r.update(&second, &store, None, |_| {}).outcome,
        Outcome::Solved
    );
    r.install(&mut second, &mut store.meshes);
    assert_eq!(
        store.meshes.get(floor).map(|m| m.positions.clone()),
        Some(source.positions),
        "the second store's floor mesh was replaced"
    );
    assert_eq!(
        store.meshes.get(cube).map(|m| m.positions.clone()),
        Some(cube_source.positions),
        "the second store's cube was replaced by a baked mesh"
    );
    let baked = second.get::<&RadiosityMesh>(ground).expect("baked").0;
    assert_ne!(baked, floor);
    assert!(
        store
            .meshes
            .get(baked)
            .is_some_and(|m| !m.colors.is_empty())
    );
}

/// A radiosity entity the tracers see as an exact sphere is meshed and lit on its mesh,
/// which lies inside that sphere: its own occlusion is its mesh, or the sphere would hide
/// every element from the light. A coarse sphere (its faces well inside) in a uniform image
/// of radiance 1 is lit to 1, with the sphere or without.
#[test]
fn an_analytic_sphere_does_not_hide_its_own_radiosity_mesh() {
    for analytic in [false, true] {
        let mut world = World::new();
        let mut store = AssetStore::new();
        let ball = store.meshes.insert(Mesh::icosphere(1.0, 1));
        let white = store.materials.insert(Material::diffuse(Vec3::ONE));
        let e = world.spawn((Transform::IDENTITY, ball, white, Shading::Radiosity));
        if analytic {
            world
                .insert_one(e, radiant_scene::AnalyticSphere { radius: 1.0 })
                .unwrap();
        }
        let sky = store
            .textures
            .insert(radiant_scene::environment::image_of(32, 16, |_| Vec3::ONE));
        world.spawn((radiant_scene::Environment::new(sky),));
        propagate_transforms(&mut world);
        let mut r = Radiosity::new(settings());
        r.update(&world, &store, None, |_| {});
        r.install(&mut world, &mut store.meshes);
        let baked = world.get::<&RadiosityMesh>(e).expect("baked").0;
        let mesh = store.meshes.get(baked).unwrap();
        // (the vertices the triangles use: refinement leaves some of the source's unused)
        let used: HashSet<u32> = mesh.indices.iter().copied().collect();
        assert!(used.len() > 100);
        for c in used.iter().map(|&i| mesh.colors[i as usize]) {
            assert!(
                (c.x - 1.0).abs() < 0.03,
                "analytic {analytic}: a vertex shows {c}, not the image's 1"
            );
        }
    }
}
