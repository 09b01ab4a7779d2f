//! Builds a small world in code, with no scene file, and prints what it holds.
//!
//! Run with `cargo run --example spawn_scene`.
//!
//! It shows the whole data side of radiant: meshes and materials go into an `AssetStore`,
//! entities get components (a mesh handle, a material handle, a shading model, a transform),
//! lights are entities too, and `propagate_transforms` resolves the hierarchy.

use std::collections::BTreeMap;

use radiant::glam::{Quat, Vec3};
use radiant::{
    AmbientLight, AssetStore, Camera, DirectionalLight, Lobe, Material, Mesh, Name, Parent,
    PointLight, SceneSummary, Shading, ShadingModel, SpotLight, Transform, collect_lights,
    propagate_transforms,
};

fn main() {
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();

    // Assets: one mesh can serve many entities, and so can one material.
    let sphere = store.meshes.insert(Mesh::icosphere(0.5, 2));
    let floor_mesh = store.meshes.insert(Mesh::plane(10.0, 10.0, 4));
    let mut names = BTreeMap::new();
    let gold = store.materials.insert(Material::phong(
        Vec3::new(0.75, 0.55, 0.2),
        Vec3::splat(0.4),
        80.0,
    ));
    let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.5)));
    names.insert("gold".to_string(), gold);
    names.insert("grey".to_string(), grey);

    // A floor, and a row of spheres hanging off one parent so they move together.
    world.spawn((
        Name("floor".into()),
        Transform::IDENTITY,
        floor_mesh,
        grey,
        Shading::Phong,
    ));
    let rack = world.spawn((
        Name("rack".into()),
        Transform::from_translation(Vec3::new(0.0, 0.5, 0.0))
            .with_rotation(Quat::from_rotation_y(0.3)),
    ));
    // Flat, Gouraud, Phong and Blinn-Phong: Blinn-Phong is Phong shading of a material with
    // the half-vector lobe.
    let gold_blinn = store.materials.insert(
        store
            .materials
            .get(gold)
            .copied()
            .unwrap_or_default()
            .with_lobe(Lobe::BlinnPhong),
    );
    names.insert("gold (blinn-phong)".to_string(), gold_blinn);
    for (i, model) in ShadingModel::ALL[1..5].iter().enumerate() {
        let material = if model.lobe == Some(Lobe::BlinnPhong) {
            gold_blinn
        } else {
            gold
        };
        world.spawn((
            Name(format!("ball-{}", model.name())),
            Transform::from_translation(Vec3::new(i as f32 * 1.2 - 1.8, 0.0, 0.0)),
            Parent(rack),
            sphere,
            material,
            model.shading,
        ));
    }

    // One light of each type, and a camera.
    world.spawn((
        Name("bulb".into()),
        PointLight::new(30.0),
        Transform::from_translation(Vec3::new(-2.0, 4.0, 3.0)),
    ));
    world.spawn((
        Name("spot".into()),
        SpotLight::new(80.0, 25f32.to_radians(), 4.0),
        Transform::looking_at(Vec3::new(2.0, 5.0, 2.0), Vec3::ZERO, Vec3::Y),
    ));
    world.spawn((
        Name("sun".into()),
        DirectionalLight::from_angles(Vec3::splat(1.5), 40f32.to_radians(), 120f32.to_radians()),
    ));
    world.spawn((
        Name("sky".into()),
        AmbientLight {
            radiance: Vec3::splat(0.04),
        },
    ));
    world.spawn((
        Name("camera".into()),
        Camera::perspective(45f32.to_radians(), 0.1, 100.0),
        Transform::looking_at(Vec3::new(0.0, 2.5, 7.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y),
    ));

    let report = propagate_transforms(&mut world);
    println!(
        "propagate_transforms wrote {} world transforms",
        report.written
    );

    let summary = SceneSummary::of(&world, &store, &names);
    for cam in &summary.cameras {
        println!("camera: {cam}");
    }
    for l in &summary.lights {
        println!(
            "light {:<6} {:<12} {}",
            l.name.as_deref().unwrap_or("-"),
            l.kind,
            l.description
        );
    }
    for e in &summary.entities {
        println!(
            "entity {:<18} {:<12} {:>5} triangles, centre at {:?}",
            e.name.as_deref().unwrap_or("-"),
            e.shading.name(),
            e.triangles,
            e.world_bounds.center()
        );
    }
    let lights = collect_lights(&world);
    let (p, s, d) = lights.counts();
    println!(
        "{} entities, {} triangles; {p} point, {s} spot, {d} directional light(s), ambient {:?}",
        summary.entities.len(),
        summary.triangles,
        lights.ambient
    );
}
