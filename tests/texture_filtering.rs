//! Minified maps read alike on the GPU and in `--backend cpu`: a plane with wood-like grain
//! in its base-colour and metallic-roughness maps, seen at grazing angles, drawn flat,
//! Gouraud and Phong by both backends, must agree pixel by pixel.
//!
//! The defect: the CPU's lookup was isotropic trilinear at the footprint's long axis, which
//! blurs the grain the GPU's anisotropic filter keeps (on Khronos' `TwoSidedPlane.gltf` at a
//! grazing view, mean per-pixel error 1.9 % flat, 1.1 % Gouraud, 0.7 % Phong). The CPU now
//! filters anisotropically (`Texture::sample_footprint`), and the GPU's per-vertex and
//! per-face passes read level 0 bilinearly where lavapipe's anisotropic sampler did not
//! (`sample_map_level0`, frame.wgsl). The scene varies: the grain's direction against the
//! view, the elevation, the scale (camera and plane together), the winding (seen from
//! behind, double-sided, and single-sided, which both backends cull: the CPU drew it).
//!
//! Metric: `hdr_stats`' per-pixel relative error (its mean and p99) of the CPU image against
//! the GPU's. On failure both images and the difference are written to
//! `target/test-failures/`.

use radiant::crates::raster::testing::{hdr_stats, renderer_or_skip};
use radiant::crates::raster::wgpu;
use radiant::crates::scene::{ColorSpace, Sampler, TextureSlot, UvTransform};
use radiant::glam::{Quat, Vec2, Vec3};
use radiant::{
    AmbientLight, AssetStore, Backend, Camera, DirectionalLight, FrameSettings, Material, Mesh,
    Renderer, Shading, Texture, Transform, propagate_transforms,
};

const SIZE: (u32, u32) = (192, 96);

/// A 256 × 256 texture of grain: stripes across u whose phase wanders along v, as wood's do.
/// `channels` makes a texel from the stripe's value in [0, 1].
fn grain(color_space: ColorSpace, channels: impl Fn(f32) -> [f32; 4]) -> Texture {
    let n = 256u32;
    let texels = (0..n * n)
        .map(|i| {
            let (u, v) = ((i % n) as f32 / n as f32, (i / n) as f32 / n as f32);
            let phase = 40.0 * u + 1.5 * (std::f32::consts::TAU * 3.0 * v).sin();
            channels(0.5 + 0.5 * (std::f32::consts::TAU * phase).sin())
        })
        .collect();
    Texture {
        width: n,
        height: n,
        texels,
        color_space,
        // glTF's default sampler: linear, mipmapped (anisotropic where the adapter can).
        sampler: Sampler {
            mipmaps: true,
            ..Sampler::default()
        },
    }
}

/// One view of the grained plane.
struct View {
    /// The plane's turn about the vertical, degrees (the grain's direction against the view).
    yaw: f32,
    /// The camera's elevation above the plane, degrees.
    elevation: f32,
    /// The plane's size and the camera's distance, together.
    scale: f32,
    /// Whether the plane's triangles are wound the other way and its normals reversed with
    /// them: the camera sees its back.
    reversed: bool,
    /// Whether its material is double-sided (else a back face is culled by both backends).
    double_sided: bool,
}

fn world(view: &View, shading: Shading) -> (hecs::World, AssetStore, hecs::Entity) {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let mut mesh = Mesh::plane(1.0, 1.0, 1);
    if view.reversed {
        for t in mesh.indices.chunks_mut(3) {
            t.swap(1, 2);
        }
        for n in &mut mesh.normals {
            *n = -*n;
        }
    }
    // Twice around the texture each way, so that the grain is fine on screen.
    for uv in &mut mesh.uvs {
        *uv *= Vec2::splat(2.0);
    }
    let base = store.textures.insert(grain(ColorSpace::Srgb, |s| {
        [0.25 + 0.6 * s, 0.12 + 0.3 * s, 0.05 + 0.1 * s, 1.0]
    }));
    let metal_rough = store.textures.insert(grain(ColorSpace::Linear, |s| {
        [0.0, 0.25 + 0.5 * s, 0.0, 1.0]
    }));
    let slot = |texture| {
        Some(TextureSlot {
            texture,
            uv_set: 0,
            transform: UvTransform::default(),
        })
    };
    let mut material = Material::metallic_roughness(Vec3::ONE, 0.0, 1.0);
    material.double_sided = view.double_sided;
    material.maps.base_color = slot(base);
    material.maps.metallic_roughness = slot(metal_rough);
    let mesh = store.meshes.insert(mesh);
    let material = store.materials.insert(material);
    let size = 8.0 * view.scale;
    world.spawn((
        Transform {
            rotation: Quat::from_rotation_y(view.yaw.to_radians()),
            scale: Vec3::new(size, 1.0, size),
            ..Transform::IDENTITY
        },
        mesh,
        material,
        shading,
    ));
    world.spawn((DirectionalLight::new(
        Vec3::splat(2.0),
        Vec3::new(-0.3, -1.0, -0.6),
    ),));
    world.spawn((AmbientLight {
        radiance: Vec3::splat(0.2),
    },));
    let e = view.elevation.to_radians();
    let eye = Vec3::new(0.0, e.sin(), e.cos()) * (2.5 * view.scale);
    let camera = world.spawn((
        Camera::perspective(40f32.to_radians(), 0.01 * view.scale, 100.0 * view.scale),
        Transform::looking_at(eye, Vec3::new(0.0, 0.0, -1.5 * view.scale), Vec3::Y),
    ));
    propagate_transforms(&mut world);
    (world, store, camera)
}

fn save_failure(name: &str, images: [&radiant::image::Rgba32FImage; 2], diff: &image::RgbaImage) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/test-failures");
    let _ = std::fs::create_dir_all(&dir);
    for (who, img) in ["cpu", "gpu"].into_iter().zip(images) {
        let _ = image::DynamicImage::ImageRgba32F(img.clone())
            .save(dir.join(format!("{name}-{who}.exr")));
    }
    let _ = diff.save(dir.join(format!("{name}-difference.png")));
    eprintln!(
        "wrote {}-{{cpu,gpu}}.exr and -difference.png in {}",
        name,
        dir.display()
    );
}

#[test]
fn minified_maps_read_alike_on_the_gpu_and_the_cpu_at_grazing_views() {
    let name = "minified_maps_read_alike_on_the_gpu_and_the_cpu_at_grazing_views";
    let Some(raster) = renderer_or_skip(name) else {
        return;
    };
    // The CPU filters as an anisotropic sampler does: an adapter without anisotropic
    // filtering reads minified maps otherwise, and only the culled view is held to the CPU's
    // image there.
    let anisotropic = raster
        .context()
        .downlevel
        .flags
        .contains(wgpu::DownlevelFlags::ANISOTROPIC_FILTERING);
    let mut gpu = Renderer::new(raster.context().clone());
    let views = [
        View {
            yaw: 0.0,
            elevation: 8.0,
            scale: 1.0,
            reversed: false,
            double_sided: false,
        },
        View {
            yaw: 37.0,
            elevation: 15.0,
            scale: 40.0,
            reversed: false,
            double_sided: false,
        },
        View {
            yaw: 200.0,
            elevation: 25.0,
            scale: 1.0,
            reversed: false,
            double_sided: true,
        },
        // Seen from behind, lit with the normal reversed.
        View {
            yaw: 90.0,
            elevation: 5.0,
            scale: 0.02,
            reversed: true,
            double_sided: true,
        },
        // Culled from behind, on the CPU as on the GPU (the CPU drew it lit from behind).
        View {
            yaw: 300.0,
            elevation: 12.0,
            scale: 1.0,
            reversed: true,
            double_sided: false,
        },
    ];
    let mut failures = Vec::new();
    for (k, view) in views.iter().enumerate() {
        for shading in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
            let (world, store, camera) = world(view, shading);
            let render = |renderer: &mut Renderer, backend| {
                let settings = FrameSettings {
                    backend,
                    ..FrameSettings::default()
                };
                renderer
                    .render_image(&world, &store, camera, SIZE, &settings, |_, _| {})
                    .unwrap_or_else(|e| panic!("view {k}, {shading:?}: {e}"))
                    .0
            };
            let cpu = render(&mut Renderer::cpu_only(), Backend::Cpu);
            let on_gpu = render(&mut gpu, Backend::Gpu);
            let (stats, diff) = hdr_stats(&cpu, &on_gpu);
            let name = format!("grazing-grain-{k}-{shading:?}");
            println!(
                "view {k} (yaw {}°, elevation {}°, scale {}, reversed {}, double-sided {}), {shading:?}: CPU against GPU {stats}",
                view.yaw, view.elevation, view.scale, view.reversed, view.double_sided
            );
            // Measured on lavapipe: pixel means 0.013–0.020 and p99 0.09–0.11 with the
            // anisotropic CPU lookup (lavapipe's filter is elliptical, not probes); with the
            // isotropic one 0.017–0.058 and p99 0.18–0.46. Image means within 0.6 % either way.
            let minified = !view.reversed || view.double_sided;
            if !anisotropic && minified {
                println!("  (not held to it: the adapter does not filter anisotropically)");
                continue;
            }
            if stats.pixels.mean > 0.03 || stats.pixels.p99 > 0.15 || stats.image_mean > 0.01 {
                save_failure(&name, [&cpu, &on_gpu], &diff);
                failures.push(format!("{name}: {stats}"));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "the CPU's maps disagree with the GPU's (pixel mean ≤ 0.03, p99 ≤ 0.15, image mean ≤ 1 %):\n{}",
        failures.join("\n")
    );
}
