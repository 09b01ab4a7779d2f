//! The textbook's figure 5.1: a point light, a spot light and a directional light, each alone
//! on the same plane, side by side in one PNG.
//!
//! Run with `cargo run --example light_types [-- out.png]` (default `light_types.png`).
//!
//! The point light's pool falls off as 1/d²; the spot light is a cone (half-angle 25°,
//! `cos^8` profile, 5° soft edge); the directional light lights the plane uniformly.

use radiant::glam::Vec3;
use radiant::{
    AssetStore, Camera, DirectionalLight, Exposure, FrameSettings, Material, Mesh, PointLight,
    Renderer, Shading, SpotLight, Transform, propagate_transforms,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "light_types.png".into());
    let mut renderer = Renderer::headless()?;
    if let Some(ctx) = renderer.context() {
        println!("adapter: {}", ctx.adapter);
    }
    let (w, h) = (400u32, 320u32);
    let mut sheet = image::Rgba32FImage::new(w * 3, h);

    for panel in 0..3u32 {
        let mut world = radiant::hecs::World::new();
        let mut store = AssetStore::new();
        let plane = store.meshes.insert(Mesh::plane(6.0, 6.0, 32));
        let ball = store.meshes.insert(Mesh::icosphere(0.4, 3));
        let white =
            store
                .materials
                .insert(Material::phong(Vec3::splat(0.8), Vec3::splat(0.2), 20.0));
        world.spawn((Transform::IDENTITY, plane, white, Shading::Phong));
        world.spawn((
            Transform::from_translation(Vec3::new(0.6, 0.4, -0.3)),
            ball,
            white,
            Shading::Phong,
        ));
        let name = match panel {
            0 => {
                world.spawn((
                    PointLight::new(4.0),
                    Transform::from_translation(Vec3::new(-0.3, 1.2, 0.2)),
                ));
                "point"
            }
            1 => {
                let spot = SpotLight {
                    soft_edge: 5f32.to_radians(),
                    ..SpotLight::new(12.0, 25f32.to_radians(), 8.0)
                };
                world.spawn((
                    spot,
                    Transform::looking_at(
                        Vec3::new(-0.5, 2.5, 0.5),
                        Vec3::new(0.0, 0.0, -0.2),
                        Vec3::Y,
                    ),
                ));
                "spot"
            }
            _ => {
                world.spawn((DirectionalLight::from_angles(
                    Vec3::splat(2.0),
                    40f32.to_radians(),
                    200f32.to_radians(),
                ),));
                "directional"
            }
        };
        let camera = world.spawn((
            Camera::perspective(50f32.to_radians(), 0.1, 50.0),
            Transform::looking_at(Vec3::new(0.0, 3.0, 3.5), Vec3::new(0.0, 0.0, -0.3), Vec3::Y),
        ));
        propagate_transforms(&mut world);
        let settings = FrameSettings::default();
        let (img, report) =
            renderer.render_image(&world, &store, camera, (w, h), &settings, |_, _| {})?;
        let triangles = report.raster.as_ref().map_or(0, |s| s.triangles());
        println!(
            "{name} light: {triangles} triangles, {:.1} ms",
            report.total.as_secs_f64() * 1e3
        );
        for (x, y, p) in img.enumerate_pixels() {
            sheet.put_pixel(x + panel * w, y, *p);
        }
    }
    radiant::output::save(&sheet, out.as_ref(), Exposure::default())?;
    println!("wrote {out}: point, spot and directional light from left to right");
    Ok(())
}
