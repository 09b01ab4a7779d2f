//! The textbook's third BRDF family: a measured (tabulated) BRDF beside the analytic BRDF it
//! was tabulated from, in the per-pixel raster pass (top row) and the path tracer (bottom
//! row), written to a PNG.
//!
//! Run with `cargo run --release --example measured_brdf [-- TABLE.binary [out.png]]`.
//! Without a table it uses the shipped `assets/brdfs/gltf-gold-roughness-0.5.binary`, a
//! 32 × 32 × 16 tabulation of glTF gold of roughness 0.5, and the left sphere is that analytic
//! BRDF; given a table in MERL's binary layout (a file of the MERL database, say), both
//! spheres show it, the left one tinted by half.

use radiant::glam::Vec3;
use radiant::{
    AmbientLight, AssetStore, Camera, Exposure, FrameSettings, Integrator, Material, Mesh,
    PointLight, Renderer, Shading, TraceSettings, Transform, load_measured, propagate_transforms,
};

const SHIPPED: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/brdfs/gltf-gold-roughness-0.5.binary"
);

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let given = args.next();
    let out = args.next().unwrap_or_else(|| "measured_brdf.png".into());
    let path = given.clone().unwrap_or_else(|| SHIPPED.into());
    let table = load_measured(path.as_ref()).map_err(|e| format!("{path}: {e}"))?;
    println!("{path}: {:?} cells (θh, θd, φd)", table.dims());

    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    let measured = Material::measured(store.measured.insert(table));
    let left = match given {
        // The analytic BRDF the shipped table was made from.
        None => Material::metallic_roughness(Vec3::new(1.0, 0.71, 0.29), 1.0, 0.5),
        Some(_) => Material {
            kd: Vec3::splat(0.5),
            ..measured
        },
    };
    let sphere = store.meshes.insert(Mesh::icosphere(0.9, 5));
    for (x, material) in [(-1.1, left), (1.1, measured)] {
        let m = store.materials.insert(material);
        world.spawn((
            Transform::from_translation(Vec3::new(x, 0.0, 0.0)),
            sphere,
            m,
            Shading::Phong,
        ));
    }
    world.spawn((
        PointLight::new(30.0),
        Transform::from_translation(Vec3::new(-2.0, 3.0, 4.0)),
    ));
    world.spawn((AmbientLight {
        radiance: Vec3::splat(0.15),
    },));
    let camera = world.spawn((
        Camera::orthographic(2.3, 0.1, 50.0),
        Transform::looking_at(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, Vec3::Y),
    ));
    propagate_transforms(&mut world);

    let mut renderer = Renderer::headless()?;
    let size = (640, 320);
    let raster = FrameSettings::default();
    let path = FrameSettings {
        integrator: Integrator::Path,
        trace: TraceSettings {
            spp: 64,
            ..TraceSettings::default()
        },
        ..FrameSettings::default()
    };
    let mut rows = Vec::new();
    for (name, settings) in [("raster (Phong pass)", raster), ("path traced", path)] {
        let (image, report) =
            renderer.render_image(&world, &store, camera, size, &settings, |done, total| {
                if total > 0 && done == total {
                    println!("{name}: done");
                }
            })?;
        println!("{name}: {report}");
        rows.push(image);
    }
    let mut sheet = radiant::image::Rgba32FImage::new(size.0, 2 * size.1);
    for (i, row) in rows.iter().enumerate() {
        for (x, y, p) in row.enumerate_pixels() {
            sheet.put_pixel(x, y + i as u32 * size.1, *p);
        }
    }
    radiant::output::save(&sheet, out.as_ref(), Exposure::default())?;
    println!("wrote {out}: analytic (left) and measured (right); raster above, path traced below");
    Ok(())
}
