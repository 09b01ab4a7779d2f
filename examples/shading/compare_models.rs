//! The textbook's figure 5.7: the same coarse sphere shaded flat, Gouraud, Phong and
//! Blinn-Phong, side by side, written to a PNG.
//!
//! Run with `cargo run --example compare_models [-- out.png]` (default `compare_models.png`).
//!
//! The sphere is a 16 × 8 UV sphere (224 triangles) with a tight highlight (e = 60), lit by a
//! directional key light and a point fill light. Flat shading shows the facets, Gouraud smooths
//! the diffuse term but smears or loses the highlight, Phong and Blinn-Phong recover it.

use radiant::glam::Vec3;
use radiant::{
    AmbientLight, AssetStore, Camera, DirectionalLight, Exposure, FrameSettings, Lobe, Material,
    Mesh, PointLight, Renderer, Shading, Transform, propagate_transforms,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "compare_models.png".into());
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();

    let sphere = store.meshes.insert(Mesh::uv_sphere(0.9, 16, 8));
    let plastic_material = Material {
        ka: Vec3::new(0.7, 0.15, 0.1),
        ..Material::phong(Vec3::new(0.7, 0.15, 0.1), Vec3::splat(0.5), 60.0)
    };
    let plastic = store.materials.insert(plastic_material);
    // Blinn-Phong shading is Phong shading of the same plastic with the half-vector lobe.
    let blinn = store
        .materials
        .insert(plastic_material.with_lobe(Lobe::BlinnPhong));
    let models = [
        (Shading::Flat, plastic),
        (Shading::Gouraud, plastic),
        (Shading::Phong, plastic),
        (Shading::Phong, blinn),
    ];
    for (i, (shading, material)) in models.into_iter().enumerate() {
        let x = (i as f32 - 1.5) * 2.1;
        world.spawn((
            Transform::from_translation(Vec3::new(x, 0.0, 0.0)),
            sphere,
            material,
            shading,
        ));
    }
    world.spawn((DirectionalLight::new(
        Vec3::splat(2.2),
        Vec3::new(-0.4, -0.6, -1.0),
    ),));
    world.spawn((
        PointLight::new(10.0),
        Transform::from_translation(Vec3::new(3.0, 2.0, 4.0)),
    ));
    world.spawn((AmbientLight {
        radiance: Vec3::splat(0.05),
    },));
    let camera = world.spawn((
        Camera::orthographic(2.4, 0.1, 50.0),
        Transform::looking_at(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, Vec3::Y),
    ));
    propagate_transforms(&mut world);

    let mut renderer = Renderer::headless()?;
    if let Some(ctx) = renderer.context() {
        println!("adapter: {}", ctx.adapter);
    }
    let settings = FrameSettings::default();
    let (image, report) =
        renderer.render_image(&world, &store, camera, (1200, 320), &settings, |_, _| {})?;
    println!("{report}");
    radiant::output::save(&image, out.as_ref(), Exposure::default())?;
    println!("wrote {out}: flat, Gouraud, Phong, Blinn-Phong from left to right");
    Ok(())
}
