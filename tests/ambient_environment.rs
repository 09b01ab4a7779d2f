//! The ambient light is one uniform environment in every pass: a glTF-BRDF sphere under
//! ambient light alone looks the same in the per-pixel raster pass (the BRDF's exact albedo
//! from radiant-shading's split-sum table) and in the path tracer (which samples the
//! environment with the BSDF), and in Whitted's tracer, which uses the same table; and every
//! pass shows that environment as the background.

use radiant::crates::raster::testing::renderer_or_skip;
use radiant::glam::Vec3;
use radiant::{
    AmbientLight, AssetStore, Backend, Camera, FrameSettings, Integrator, Material, MeasuredBrdf,
    Mesh, Renderer, Shading, TraceSettings, Transform, propagate_transforms,
};

#[path = "support/sphere.rs"]
mod sphere;

const SIDE: u32 = 96;

/// The sphere of `material`, or of the measured `table` where given.
fn world(
    material: Material,
    table: Option<&MeasuredBrdf>,
    shading: Shading,
) -> (hecs::World, AssetStore, hecs::Entity) {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let mesh = store.meshes.insert(Mesh::icosphere(1.0, 5));
    let material = match table {
        Some(t) => Material::measured(store.measured.insert(t.clone())),
        None => material,
    };
    let mat = store.materials.insert(material);
    world.spawn((Transform::IDENTITY, mesh, mat, shading));
    world.spawn((AmbientLight {
        radiance: Vec3::new(0.8, 0.9, 1.0),
    },));
    let camera = world.spawn((
        Camera::perspective(32f32.to_radians(), 0.1, 100.0),
        Transform::looking_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, Vec3::Y),
    ));
    propagate_transforms(&mut world);
    (world, store, camera)
}

#[test]
fn a_gltf_sphere_under_ambient_light_matches_in_raster_and_path_traced_images() {
    let name = "a_gltf_sphere_under_ambient_light_matches_in_raster_and_path_traced_images";
    let Some(gpu) = renderer_or_skip(name) else {
        return;
    };
    let mut facade = Renderer::new(gpu.context().clone());
    // And the shipped measured table (gold of roughness 0.5), whose albedo curve the raster
    // pass and Whitted read, and which the path tracer samples by the cosine.
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/brdfs/gltf-gold-roughness-0.5.binary"
    );
    let table = MeasuredBrdf::from_merl(&std::fs::read(path).expect(path)).expect(path);
    for (label, base, metallic, roughness, measured) in [
        ("gold", Vec3::new(1.0, 0.766, 0.336), 1.0, 0.3, None),
        ("blue plastic", Vec3::new(0.05, 0.15, 0.8), 0.0, 0.5, None),
        ("half metal", Vec3::splat(0.6), 0.5, 0.8, None),
        ("measured gold", Vec3::ONE, 1.0, 0.5, Some(&table)),
    ] {
        let material = Material::metallic_roughness(base, metallic, roughness);
        let render = |facade: &mut Renderer, shading, integrator, backend| {
            let (w, store, camera) = world(material, measured, shading);
            let settings = FrameSettings {
                integrator,
                backend,
                trace: TraceSettings {
                    spp: 256,
                    max_depth: 8,
                    seed: 3,
                    ..TraceSettings::default()
                },
                ..FrameSettings::default()
            };
            let (img, _) = facade
                .render_image(&w, &store, camera, (SIDE, SIDE), &settings, |_, _| {})
                .unwrap_or_else(|e| panic!("{e}"));
            (img, w, camera)
        };
        let (raster, w, camera) = render(
            &mut facade,
            Shading::Phong,
            Integrator::PerEntity,
            Backend::Gpu,
        );
        let (whitted, _, _) = render(
            &mut facade,
            Shading::RayTraced,
            Integrator::PerEntity,
            Backend::Cpu,
        );
        let (path, _, _) = render(&mut facade, Shading::Phong, Integrator::Path, Backend::Cpu);
        // Compared in 4×4 blocks of interior pixels: the path tracer's noise at 256 spp is a
        // few per cent per pixel, a quarter of that per block, while a wrong albedo (a
        // missing Fresnel term, a wrong table) moves whole regions.
        let blocks = |img| {
            sphere::blocks(img, SIDE, |x, y| {
                sphere::interior(&w, camera, (x, y), SIDE, 0.3)
            })
        };
        let reference = blocks(&path);
        let compare = |a| sphere::block_errors(&blocks(a), &reference, 1e-3);
        // Without a `background`, every pass shows the environment where nothing is hit.
        for (pass, img) in [("raster", &raster), ("Whitted", &whitted), ("path", &path)] {
            let corner = Vec3::from_slice(&img.get_pixel(0, 0).0[..3]);
            assert!(
                (corner - Vec3::new(0.8, 0.9, 1.0)).abs().max_element() < 1e-3,
                "{label}: the {pass} background is {corner}, not the environment"
            );
        }
        let ((r, r_all), (wt, w_all)) = (compare(&raster), compare(&whitted));
        println!(
            "{label}: raster vs path traced (256 spp), 4×4 blocks: {r}, whole sphere {r_all:.5}; \
             Whitted vs path traced: {wt}, whole sphere {w_all:.5}"
        );
        assert!(
            r.count > 200,
            "{label}: too few interior blocks ({})",
            r.count
        );
        for (pass, st, all) in [("raster", r, r_all), ("Whitted", wt, w_all)] {
            assert!(
                all < 0.005,
                "{label}: {pass}'s whole sphere differs by {all:.4}"
            );
            assert!(
                st.mean < 0.01,
                "{label}: {pass} differs by {:.4} per block",
                st.mean
            );
        }
    }
}
