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
