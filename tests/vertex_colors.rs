//! Vertex colours (`COLOR_0`) multiply the base colour in every pass, for every BRDF family:
//! the raster passes (GPU), `--backend cpu` and the path tracer must agree on a vertex-coloured
//! sphere under a directional light and the ambient light, for the empirical family (its
//! `ka` tinted as its `kd` is), the glTF BRDF at metallic 0 and 1 (a metal reflects its base
//! colour as F0) and a measured table; and on Khronos' `BoxVertexColors.gltf`, which has no
//! material, so that glTF's default material (metallic 1, roughness 1, white) applies.
//!
//! The defect: the raster passes and `--backend cpu` were 8 % brighter than the path tracer on
//! `BoxVertexColors.gltf`, and pastel where it showed deep blue and magenta. The importer gave a
//! file without materials an empirical material with a white ambient `ka`, which the vertex
//! colour did not tint. Metric: the relative difference of each channel's image mean, and the
//! mean per-pixel relative error (`hdr_stats`), against the path tracer at 256 spp.

use std::path::Path;

use radiant::crates::raster::testing::{hdr_stats, renderer_or_skip};
use radiant::glam::{Vec3, Vec4};
use radiant::{
    AmbientLight, AssetStore, Backend, Camera, DefaultLights, DirectionalLight, FrameSettings,
    Integrator, LoadOptions, Material, Mesh, Renderer, Shading, TraceSettings, Transform,
    load_measured, load_world, propagate_transforms,
};

const SIZE: (u32, u32) = (96, 96);

/// A unit icosphere whose vertex colours run from saturated blue (bottom) through magenta to
/// yellow (top) and vary around it, under a sun from the upper left and an ambient light.
fn sphere_world(material: Material) -> (hecs::World, AssetStore, hecs::Entity) {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let mut mesh = Mesh::icosphere(1.0, 5);
    mesh.colors = mesh
        .positions
        .iter()
        .map(|p| {
            let t = 0.5 + 0.5 * p.y;
            let around = 0.5 + 0.5 * (3.0 * p.x).sin() * p.z.signum();
            Vec4::new(
                0.9 * t + 0.1 * around,
                0.15 + 0.6 * t * t * around,
                0.95 * (1.0 - t) + 0.05,
                1.0,
            )
        })
        .collect();
    let mesh = store.meshes.insert(mesh);
    let material = store.materials.insert(material);
    world.spawn((Transform::IDENTITY, mesh, material, Shading::Phong));
    world.spawn((DirectionalLight::new(
        Vec3::splat(2.5),
        Vec3::new(0.6, -0.7, -0.4),
    ),));
    world.spawn((AmbientLight {
        radiance: Vec3::splat(0.35),
    },));
    let camera = world.spawn((
        Camera::perspective(35f32.to_radians(), 0.1, 20.0),
        Transform::looking_at(Vec3::new(0.4, 0.8, 3.6), Vec3::ZERO, Vec3::Y),
    ));
    propagate_transforms(&mut world);
    (world, store, camera)
}

fn path_settings() -> FrameSettings {
    FrameSettings {
        integrator: Integrator::Path,
        trace: TraceSettings {
            spp: 256,
            max_depth: 4,
            seed: 3,
            ..TraceSettings::default()
        },
        ..FrameSettings::default()
    }
}

fn model_settings(backend: Backend) -> FrameSettings {
    FrameSettings {
        backend,
        ..FrameSettings::default()
    }
}

/// Renders with each renderer and compares with the path tracer: each channel's image mean
/// within `mean_tol`, the mean per-pixel error within `pixel_tol`.
fn agree(
    name: &str,
    (world, store, camera): (&hecs::World, &AssetStore, hecs::Entity),
    gpu: Option<&mut Renderer>,
    (mean_tol, pixel_tol): (f32, f32),
) {
    let render = |renderer: &mut Renderer, settings: &FrameSettings| {
        renderer
            .render_image(world, store, camera, SIZE, settings, |_, _| {})
            .unwrap_or_else(|e| panic!("{name}: {e}"))
            .0
    };
    let reference = render(&mut Renderer::cpu_only(), &path_settings());
    let mut images = vec![(
        "--backend cpu",
        render(&mut Renderer::cpu_only(), &model_settings(Backend::Cpu)),
    )];
    if let Some(gpu) = gpu {
        images.push(("GPU raster", render(gpu, &model_settings(Backend::Gpu))));
    }
    for (who, image) in images {
        let (stats, _) = hdr_stats(&image, &reference);
        println!("{name}, {who} against the path tracer: {stats}");
        assert!(
            stats.image_mean <= mean_tol && stats.pixels.mean <= pixel_tol,
            "{name}: {who} against the path tracer: {stats}; tolerance: means {} %, pixel mean {pixel_tol}",
            mean_tol * 100.0
        );
    }
}

/// Makes a case's material, adding what it refers to (a measured table) to the store.
type MaterialMaker = Box<dyn Fn(&mut AssetStore) -> Material>;

#[test]
fn vertex_colours_tint_every_family_alike_in_every_pass() {
    let name = "vertex_colours_tint_every_family_alike_in_every_pass";
    let mut gpu = renderer_or_skip(name).map(|g| Renderer::new(g.context().clone()));
    let table = load_measured(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/brdfs/gltf-gold-roughness-0.5.binary"),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let lambert = Material {
        ka: Vec3::splat(0.8),
        ..Material::diffuse(Vec3::splat(0.8))
    };
    let cases: Vec<(&str, MaterialMaker)> = vec![
        ("empirical Lambert, ka = kd", Box::new(move |_| lambert)),
        (
            "glTF metallic 0, roughness 0.5",
            Box::new(|_| Material::metallic_roughness(Vec3::ONE, 0.0, 0.5)),
        ),
        (
            "glTF metallic 1, roughness 0.5",
            Box::new(|_| Material::metallic_roughness(Vec3::ONE, 1.0, 0.5)),
        ),
        (
            "glTF metallic 1, roughness 1 (glTF's default material)",
            Box::new(|_| Material::metallic_roughness(Vec3::ONE, 1.0, 1.0)),
        ),
        (
            "measured (gold, roughness 0.5)",
            Box::new(move |s: &mut AssetStore| {
                Material::measured(s.measured.insert(table.clone()))
            }),
        ),
    ];
    for (case, material) in cases {
        let mut store_for_material = AssetStore::new();
        let m = material(&mut store_for_material);
        let (world, mut store, camera) = sphere_world(m);
        // The measured table lives in the store the world's material refers to.
        store.measured = store_for_material.measured;
        agree(case, (&world, &store, camera), gpu.as_mut(), (0.01, 0.03));
    }
}

#[test]
fn a_vertex_coloured_box_without_a_material_agrees_with_the_path_tracer() {
    let name = "a_vertex_coloured_box_without_a_material_agrees_with_the_path_tracer";
    let Some(gltf) = radiant_testdata::dir("gltf", name) else {
        return;
    };
    let mut gpu = renderer_or_skip(name).map(|g| Renderer::new(g.context().clone()));
    let options = LoadOptions {
        aspect: 1.0,
        default_lights: DefaultLights::Auto,
        ..LoadOptions::default()
    };
    let loaded = load_world(
        Some(&gltf.join("BoxVertexColors/glTF/BoxVertexColors.gltf")),
        &options,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    agree(
        "BoxVertexColors.gltf",
        (&loaded.world, &loaded.server.store, loaded.camera),
        gpu.as_mut(),
        (0.015, 0.03),
    );
}
