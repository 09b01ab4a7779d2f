//! Texture mapping in the raster passes, against known answers: a magnified textured quad
//! (UV orientation, sRGB decoding, bilinear filtering) in every lit pass; a checker plane
//! receding to the horizon (minification), whose trilinear, anisotropic image must be far
//! closer to the box-filtered truth than point sampling without mipmaps; and textures that
//! upload once and again only when they change.
//!
//! Each runs on whatever adapter wgpu finds and is skipped without one, unless
//! `RADIANT_REQUIRE_GPU=1` (as in CI), where no adapter is a failure.

mod support;

use glam::{Vec2, Vec3};
use radiant_raster::RenderSettings;
use radiant_scene::{
    Camera, ColorSpace, DirectionalLight, Filter, Material, Mesh, Sampler, Shading, Texture,
    TextureSlot, Transform, UvTransform, Wrap,
};
use support::*;

/// An 8-bit sRGB value as linear light, as a decoder makes it.
fn srgb(v: u8) -> f32 {
    radiant_scene::srgb_to_linear(v as f32 / 255.0)
}

/// A 4 × 4 sRGB texture whose every texel differs, so that orientation, decoding and filtering
/// all show: red rises to the right, green downwards, blue is a checker.
fn test_texture(sampler: Sampler) -> Texture {
    let texels = (0..16)
        .map(|i| {
            let (x, y) = (i % 4, i / 4);
            [
                srgb(40 + 60 * x as u8),
                srgb(30 + 70 * y as u8),
                srgb(if (x + y) % 2 == 0 { 220 } else { 20 }),
                1.0,
            ]
        })
        .collect();
    Texture {
        width: 4,
        height: 4,
        texels,
        color_space: ColorSpace::Srgb,
        sampler,
    }
}

/// A unit quad in the z = 0 plane facing +z, uv (0, 0) at its top-left corner (−0.5, 0.5).
fn quad() -> Mesh {
    let mut m = Mesh::plane(1.0, 1.0, 1);
    // The plane lies in y = 0 facing +y; turn it to face the camera on +z.
    for p in &mut m.positions {
        *p = Vec3::new(p.x, -p.z, 0.0);
    }
    for n in &mut m.normals {
        *n = Vec3::Z;
    }
    m.uvs = m
        .positions
        .iter()
        .map(|p| Vec2::new(p.x + 0.5, 0.5 - p.y))
        .collect();
    m.tangents = None;
    m
}

/// A world whose orthographic camera, 1 high, looks down −z at [`quad`] from z = 2.
fn facing_quad_view(size: u32) -> Setup {
    Setup::new(
        Camera::orthographic(1.0, 0.1, 10.0),
        Transform::looking_at(Vec3::new(0.0, 0.0, 2.0), Vec3::ZERO, Vec3::Y),
        size,
        size,
    )
}

#[test]
fn a_magnified_textured_quad_matches_the_bilinear_texture_in_every_lit_pass() {
    let Some(mut r) = renderer_or_skip(
        "a_magnified_textured_quad_matches_the_bilinear_texture_in_every_lit_pass",
    ) else {
        return;
    };
    let size = 128;
    let texture = test_texture(Sampler {
        wrap_u: Wrap::ClampToEdge,
        wrap_v: Wrap::ClampToEdge,
        ..Sampler::default()
    });
    // The second UV set mirrors the first in u: a map on set 1 reads the texture mirrored
    // (glTF's texCoord 1).
    let mut mirrored = quad();
    mirrored.uvs1 = mirrored
        .uvs
        .iter()
        .map(|uv| Vec2::new(1.0 - uv.x, uv.y))
        .collect();
    for (shading, uv_set) in [
        (Shading::Phong, 0),
        (Shading::Gouraud, 0),
        (Shading::Flat, 0),
        (Shading::Phong, 1),
        (Shading::Gouraud, 1),
        (Shading::Flat, 1),
    ] {
        let mut s = facing_quad_view(size);
        let mesh = s.store.meshes.insert(mirrored.clone());
        let tex = s.store.textures.insert(texture.clone());
        let kd = Vec3::new(0.9, 0.8, 0.7);
        let mut material = Material::diffuse(kd);
        material.maps.base_color = Some(TextureSlot {
            texture: tex,
            uv_set,
            transform: UvTransform::default(),
        });
        let mat = s.store.materials.insert(material);
        s.world.spawn((Transform::IDENTITY, mesh, mat, shading));
        // Straight down the view axis: E cos = 3 everywhere on the quad.
        s.world
            .spawn((DirectionalLight::new(Vec3::splat(3.0), Vec3::NEG_Z),));
        let (img, stats) = s.render(&mut r, &RenderSettings::default());
        assert_eq!(stats.uploads.textures, 1, "the texture is uploaded");
        assert!(stats.uploads.texture_bytes >= 4 * 16, "{:?}", stats.uploads);
        let mut errors = Vec::new();
        for y in 0..size {
            for x in 0..size {
                let (o, d) = s.ray(x, y);
                let t = -o.z / d.z;
                let p = o + d * t;
                if p.x.abs() > 0.49 || p.y.abs() > 0.49 {
                    continue;
                }
                let u = if uv_set == 0 { p.x + 0.5 } else { 0.5 - p.x };
                let texel = texture.sample([u, 0.5 - p.y]);
                let want =
                    kd * Vec3::new(texel[0], texel[1], texel[2]) * (3.0 / std::f32::consts::PI);
                let got = rgb(&img, x, y);
                errors.push(((got - want).abs() / want.max(Vec3::splat(0.01))).max_element());
            }
        }
        let st = error_stats(&mut errors);
        println!(
            "{shading:?}, UV set {uv_set}: textured quad vs bilinear texture, relative error {st}"
        );
        assert!(st.count > 10_000, "{shading:?}: {} pixels", st.count);
        assert!(
            st.mean < 0.01,
            "{shading:?}: mean relative error {}",
            st.mean
        );
        assert!(st.p99 < 0.03, "{shading:?}: p99 relative error {}", st.p99);
    }
}

/// An 8 × 8 texture stretched over 200 pixels, each texel 25 pixels wide, with glTF's default
/// sampler (linear, mipmapped: anisotropic where the adapter filters so): magnification must
/// be bilinear on every driver. llvmpipe's anisotropic filter drew it as round blobs, 11 %
/// off on average (p99 94 %) on Vulkan and GL alike, until `sample_map` filtered magnified
/// maps bilinearly itself; 0.43 % now (p99 1.1 %), the 8-bit storage's rounding.
#[test]
fn an_8x8_texture_magnified_over_200_pixels_is_bilinear_in_every_lit_pass() {
    let Some(mut r) =
        renderer_or_skip("an_8x8_texture_magnified_over_200_pixels_is_bilinear_in_every_lit_pass")
    else {
        return;
    };
    let size = 200;
    let texels = (0..64)
        .map(|i| {
            let (x, y) = (i % 8, i / 8);
            [
                srgb(20 + 30 * x as u8),
                srgb(230 - 25 * y as u8),
                srgb(if (x + y) % 2 == 0 { 200 } else { 40 }),
                1.0,
            ]
        })
        .collect();
    let texture = Texture {
        width: 8,
        height: 8,
        texels,
        color_space: ColorSpace::Srgb,
        // glTF's default sampler: linear, mipmapped, so anisotropic where the adapter can.
        sampler: Sampler {
            wrap_u: Wrap::ClampToEdge,
            wrap_v: Wrap::ClampToEdge,
            mag: Filter::Linear,
            min: Filter::Linear,
            mipmaps: true,
        },
    };
    for shading in [Shading::Phong, Shading::Gouraud, Shading::Flat] {
        let mut s = facing_quad_view(size);
        let mesh = s.store.meshes.insert(quad());
        let tex = s.store.textures.insert(texture.clone());
        let kd = Vec3::splat(0.9);
        let mut material = Material::diffuse(kd);
        material.maps.base_color = Some(TextureSlot {
            texture: tex,
            uv_set: 0,
            transform: UvTransform::default(),
        });
        let mat = s.store.materials.insert(material);
        s.world.spawn((Transform::IDENTITY, mesh, mat, shading));
        s.world
            .spawn((DirectionalLight::new(Vec3::splat(3.0), Vec3::NEG_Z),));
        let (img, _) = s.render(&mut r, &RenderSettings::default());
        let mut errors = Vec::new();
        for y in 0..size {
            for x in 0..size {
                let (o, d) = s.ray(x, y);
                let p = o + d * (-o.z / d.z);
                if p.x.abs() > 0.49 || p.y.abs() > 0.49 {
                    continue;
                }
                let texel = texture.sample([p.x + 0.5, 0.5 - p.y]);
                let want =
                    kd * Vec3::new(texel[0], texel[1], texel[2]) * (3.0 / std::f32::consts::PI);
                let got = rgb(&img, x, y);
                errors.push(((got - want).abs() / want.max(Vec3::splat(0.01))).max_element());
            }
        }
        let st = error_stats(&mut errors);
        println!("{shading:?}: 8 × 8 texture over {size} pixels vs bilinear, relative error {st}");
        assert!(st.count > 30_000, "{shading:?}: {} pixels", st.count);
        assert!(
            st.mean < 0.005,
            "{shading:?}: mean relative error {}",
            st.mean
        );
        assert!(st.p99 < 0.02, "{shading:?}: p99 relative error {}", st.p99);
    }
}

/// The checker's value at a uv: 1 or 0 in squares of 1/16.
fn checker(uv: Vec2) -> f32 {
    let (i, j) = ((uv.x * 16.0).floor() as i64, (uv.y * 16.0).floor() as i64);
    if (i + j).rem_euclid(2) == 0 { 1.0 } else { 0.0 }
}

fn checker_texture(sampler: Sampler) -> Texture {
    let side = 256u32;
    let texels = (0..side * side)
        .map(|i| {
            let uv = Vec2::new(
                ((i % side) as f32 + 0.5) / side as f32,
                ((i / side) as f32 + 0.5) / side as f32,
            );
            let v = checker(uv);
            [v, v, v, 1.0]
        })
        .collect();
    Texture {
        width: side,
        height: side,
        texels,
        color_space: ColorSpace::Linear,
        sampler,
    }
}

#[test]
fn a_receding_checker_is_filtered_far_better_than_point_sampling() {
    let Some(mut r) =
        renderer_or_skip("a_receding_checker_is_filtered_far_better_than_point_sampling")
    else {
        return;
    };
    let (w, h) = (160u32, 120u32);
    // A plane 200 × 200 with the checker repeated 50 times, seen from 1 above it, looking at
    // the horizon: near squares are large, far ones far smaller than a pixel.
    let repeats = 50.0;
    let render = |r: &mut radiant_raster::Renderer, sampler: Sampler| {
        let mut s = Setup::new(
            Camera::perspective(50f32.to_radians(), 0.05, 500.0),
            Transform::looking_at(
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(0.0, 0.6, -10.0),
                Vec3::Y,
            ),
            w,
            h,
        );
        let mut plane = Mesh::plane(200.0, 200.0, 1);
        plane.uvs = plane
            .positions
            .iter()
            .map(|p| Vec2::new(p.x / 200.0 + 0.5, p.z / 200.0 + 0.5) * repeats)
            .collect();
        let mesh = s.store.meshes.insert(plane);
        let tex = s.store.textures.insert(checker_texture(sampler));
        let mut material = Material {
            ka: Vec3::ONE,
            kd: Vec3::ONE,
            ..Material::diffuse(Vec3::ONE)
        };
        material.maps.base_color = Some(TextureSlot {
            texture: tex,
            uv_set: 0,
            transform: UvTransform::default(),
        });
        let mat = s.store.materials.insert(material);
        s.world
            .spawn((Transform::IDENTITY, mesh, mat, Shading::Phong));
        // Light from straight above, irradiance π: radiance = the checker's value.
        s.world.spawn((DirectionalLight::new(
            Vec3::splat(std::f32::consts::PI),
            Vec3::NEG_Y,
        ),));
        let (img, _) = s.render(r, &RenderSettings::default());
        (img, s)
    };
    let filtered = Sampler {
        wrap_u: Wrap::Repeat,
        wrap_v: Wrap::Repeat,
        mag: Filter::Linear,
        min: Filter::Linear,
        mipmaps: true,
    };
    let point = Sampler {
        mag: Filter::Nearest,
        min: Filter::Nearest,
        mipmaps: false,
        ..filtered
    };
    // Trilinear without anisotropy: a nearest magnification filter turns anisotropic filtering
    // off (wgpu allows it only where every filter is linear) and changes only the few
    // magnified pixels near the camera.
    let isotropic = Sampler {
        mag: Filter::Nearest,
        ..filtered
    };
    let (good, s) = render(&mut r, filtered);
    let (bad, _) = render(&mut r, point);
    let (iso, _) = render(&mut r, isotropic);
    // The truth: the checker box-filtered over each pixel with 16 × 16 rays.
    let (mut e_good, mut e_bad, mut e_iso, mut n) = (0.0f64, 0.0f64, 0.0f64, 0usize);
    for y in 0..h {
        for x in 0..w {
            let mut sum = 0.0f64;
            let mut hits = 0;
            for k in 0..256 {
                let (dx, dy) = ((k % 16) as f32 + 0.5, (k / 16) as f32 + 0.5);
                let (o, d) = s.ray_at(x as f32 + dx / 16.0, y as f32 + dy / 16.0);
                if d.y >= -1e-6 {
                    continue;
                }
                let t = -o.y / d.y;
                let p = o + d * t;
                if p.x.abs() > 100.0 || p.z.abs() > 100.0 {
                    continue;
                }
                let uv = Vec2::new(p.x / 200.0 + 0.5, p.z / 200.0 + 0.5) * repeats;
                sum += checker(uv - uv.floor()) as f64;
                hits += 1;
            }
            // Only pixels wholly on the plane.
            if hits < 256 {
                continue;
            }
            let want = sum / 256.0;
            e_good += (rgb(&good, x, y).x as f64 - want).powi(2);
            e_bad += (rgb(&bad, x, y).x as f64 - want).powi(2);
            e_iso += (rgb(&iso, x, y).x as f64 - want).powi(2);
            n += 1;
        }
    }
    let (rmse_good, rmse_bad) = ((e_good / n as f64).sqrt(), (e_bad / n as f64).sqrt());
    let rmse_iso = (e_iso / n as f64).sqrt();
    println!(
        "receding checker, {n} pixels, against 256 rays a pixel: RMSE trilinear + anisotropic {rmse_good:.4}, trilinear alone {rmse_iso:.4}, point sampling without mipmaps {rmse_bad:.4} (anisotropic filtering available: {})",
        r.context()
            .downlevel
            .flags
            .contains(wgpu::DownlevelFlags::ANISOTROPIC_FILTERING)
    );
    assert!(n > 5000, "{n} pixels on the plane");
    assert!(
        rmse_good < 0.5 * rmse_bad,
        "filtering helps too little: {rmse_good} against {rmse_bad}"
    );
    // Isotropic trilinear filtering blurs the receding squares: anisotropy must do better.
    if r.context()
        .downlevel
        .flags
        .contains(wgpu::DownlevelFlags::ANISOTROPIC_FILTERING)
    {
        assert!(
            rmse_good < 0.9 * rmse_iso,
            "anisotropic filtering helps too little: {rmse_good} against trilinear {rmse_iso}"
        );
    }
}

#[test]
fn textures_upload_once_and_again_when_they_change() {
    let Some(mut r) = renderer_or_skip("textures_upload_once_and_again_when_they_change") else {
        return;
    };
    let mut s = facing_quad_view(32);
    let mesh = s.store.meshes.insert(quad());
    let tex = s.store.textures.insert(test_texture(Sampler::default()));
    let slot = TextureSlot {
        texture: tex,
        uv_set: 0,
        transform: UvTransform::default(),
    };
    // Two materials share the texture: it is uploaded once.
    for kd in [Vec3::ONE, Vec3::splat(0.5)] {
        let mut m = Material::diffuse(kd);
        m.maps.base_color = Some(slot);
        let mat = s.store.materials.insert(m);
        s.world
            .spawn((Transform::IDENTITY, mesh, mat, Shading::Phong));
    }
    let (_, first) = s.render(&mut r, &RenderSettings::default());
    // 4×4, 2×2 and 1×1 levels, 4 bytes a texel.
    assert_eq!(
        (first.uploads.textures, first.uploads.texture_bytes),
        (1, 4 * (16 + 4 + 1))
    );
    let (_, second) = s.render(&mut r, &RenderSettings::default());
    assert_eq!(
        (second.uploads.textures, second.uploads.texture_bytes),
        (0, 0)
    );
    // A changed texture (as a hot reload makes it) is uploaded again.
    if let Some(t) = s.store.textures.get_mut(tex) {
        t.texels[0] = [0.0; 4];
    }
    let (_, third) = s.render(&mut r, &RenderSettings::default());
    assert_eq!(third.uploads.textures, 1);
}

/// The metallic-roughness map (blue metalness, green roughness) changes the glTF BRDF per
/// pixel in the Phong pass: a quad whose left half is a smooth metal and right half a rough
/// dielectric matches radiant-shading's `shade` with the texel applied, pixel by pixel.
#[test]
fn the_metallic_roughness_map_changes_the_brdf_per_pixel() {
    let Some(mut r) = renderer_or_skip("the_metallic_roughness_map_changes_the_brdf_per_pixel")
    else {
        return;
    };
    use radiant_scene::{LightSet, PointLight, WorldLight, collect_lights};
    use radiant_shading::{Surface, shade};
    let map = Texture {
        width: 2,
        height: 1,
        // Left: metal, roughness 77/255 ≈ 0.3; right: dielectric, roughness 204/255 = 0.8
        // (factors are 1; values an 8-bit texture holds exactly).
        texels: vec![
            [0.0, 77.0 / 255.0, 1.0, 1.0],
            [0.0, 204.0 / 255.0, 0.0, 1.0],
        ],
        color_space: ColorSpace::Linear,
        sampler: Sampler {
            wrap_u: Wrap::ClampToEdge,
            wrap_v: Wrap::ClampToEdge,
            mag: Filter::Nearest,
            min: Filter::Nearest,
            mipmaps: false,
        },
    };
    let size = 128;
    let mut s = facing_quad_view(size);
    let mesh = s.store.meshes.insert(quad());
    let tex = s.store.textures.insert(map.clone());
    let mut material = Material::metallic_roughness(Vec3::new(0.95, 0.7, 0.3), 1.0, 1.0);
    material.maps.metallic_roughness = Some(TextureSlot {
        texture: tex,
        uv_set: 0,
        transform: UvTransform::default(),
    });
    let mat = s.store.materials.insert(material);
    s.world
        .spawn((Transform::IDENTITY, mesh, mat, Shading::Phong));
    s.world.spawn((
        PointLight::new(2.0),
        Transform::from_translation(Vec3::new(0.1, 0.2, 1.0)),
    ));
    let (img, _) = s.render(&mut r, &RenderSettings::default());
    let lights: LightSet = collect_lights(&s.world);
    assert!(matches!(lights.lights[0], WorldLight::Point { .. }));
    let (mut errors, mut halves) = (Vec::new(), [0.0f32; 2]);
    for y in 0..size {
        for x in 0..size {
            let (o, d) = s.ray(x, y);
            let p = o + d * (-o.z / d.z);
            // Away from the quad's edge and from the seam between the two texels.
            if p.x.abs() > 0.45 || p.y.abs() > 0.45 || p.x.abs() < 0.02 {
                continue;
            }
            let uv = [p.x + 0.5, 0.5 - p.y];
            let m = material.with_metallic_roughness_texel(map.sample(uv));
            // The camera is orthographic, looking down −z: the eye is far along +z.
            let want = shade(
                &Surface {
                    position: p,
                    normal: Vec3::Z,
                },
                p + Vec3::Z * 1e6,
                &m,
                &lights,
            );
            let got = rgb(&img, x, y);
            errors.push(((got - want).abs() / want.max(Vec3::splat(0.01))).max_element());
            halves[(p.x > 0.0) as usize] += got.x;
        }
    }
    let st = error_stats(&mut errors);
    println!("metallic-roughness map, Phong pass vs shade() with the texel: relative error {st}");
    assert!(st.count > 10_000);
    assert!(st.mean < 0.01 && st.p99 < 0.03, "{st}");
    assert!(
        (halves[0] - halves[1]).abs() > 0.1 * halves[0].max(halves[1]),
        "the two halves look alike: {halves:?}"
    );
}

/// The emissive map multiplies the emission per pixel in every pass, unlit included: a dark
/// quad with no light shows `emission · texture(uv)`.
#[test]
fn the_emissive_map_is_applied_per_pixel_in_every_pass() {
    let Some(mut r) = renderer_or_skip("the_emissive_map_is_applied_per_pixel_in_every_pass")
    else {
        return;
    };
    let size = 96;
    let texture = test_texture(Sampler {
        wrap_u: Wrap::ClampToEdge,
        wrap_v: Wrap::ClampToEdge,
        ..Sampler::default()
    });
    let emission = Vec3::new(2.0, 1.5, 1.0);
    for shading in [
        Shading::Unlit,
        Shading::Flat,
        Shading::Gouraud,
        Shading::Phong,
    ] {
        let mut s = facing_quad_view(size);
        let mesh = s.store.meshes.insert(quad());
        let tex = s.store.textures.insert(texture.clone());
        let mut material = Material::emissive(emission);
        material.maps.emissive = Some(TextureSlot {
            texture: tex,
            uv_set: 0,
            transform: UvTransform::default(),
        });
        let mat = s.store.materials.insert(material);
        s.world.spawn((Transform::IDENTITY, mesh, mat, shading));
        let (img, _) = s.render(&mut r, &RenderSettings::default());
        let mut errors = Vec::new();
        for y in 0..size {
            for x in 0..size {
                let (o, d) = s.ray(x, y);
                let p = o + d * (-o.z / d.z);
                if p.x.abs() > 0.49 || p.y.abs() > 0.49 {
                    continue;
                }
                let t = texture.sample([p.x + 0.5, 0.5 - p.y]);
                let want = emission * Vec3::new(t[0], t[1], t[2]);
                errors.push(((rgb(&img, x, y) - want).abs() / want).max_element());
            }
        }
        let st = error_stats(&mut errors);
        println!("{shading:?}: emissive map, relative error {st}");
        assert!(st.mean < 0.01 && st.p99 < 0.03, "{shading:?}: {st}");
    }
}

/// The normal map in the Phong pass: a quad whose left half's map leans the normal towards
/// +x, lit from +x, shows `shade()` at the mapped normal (`normal_mapped`, the Rust twin),
/// with the tangent's handedness and the map's scale. The occlusion map scales the ambient
/// term in every lit pass: per pixel in Phong, at the vertices in Gouraud and at the centroid
/// in flat shading (here a uniform map, where the three agree).
#[test]
fn normal_and_occlusion_maps_match_the_rust_twin() {
    let Some(mut r) = renderer_or_skip("normal_and_occlusion_maps_match_the_rust_twin") else {
        return;
    };
    use glam::Vec4;
    use radiant_scene::{AmbientLight, collect_lights};
    use radiant_shading::{Surface, normal_mapped, shade};
    let nearest = Sampler {
        wrap_u: Wrap::ClampToEdge,
        wrap_v: Wrap::ClampToEdge,
        mag: Filter::Nearest,
        min: Filter::Nearest,
        mipmaps: false,
    };
    // Multiples of 1/255, which the 8-bit upload keeps exactly.
    let normals = Texture {
        width: 2,
        height: 1,
        texels: vec![
            [204.0 / 255.0, 77.0 / 255.0, 230.0 / 255.0, 1.0],
            [128.0 / 255.0, 128.0 / 255.0, 1.0, 1.0],
        ],
        color_space: ColorSpace::Linear,
        sampler: nearest,
    };
    let occlusion = Texture {
        width: 1,
        height: 1,
        texels: vec![[51.0 / 255.0, 0.0, 0.0, 1.0]],
        color_space: ColorSpace::Linear,
        sampler: nearest,
    };
    let size = 96;
    for (shading, handedness) in [
        (Shading::Phong, 1.0),
        (Shading::Phong, -1.0),
        (Shading::Gouraud, 1.0),
        (Shading::Flat, 1.0),
    ] {
        let tangent = Vec4::new(1.0, 0.0, 0.0, handedness);
        let mut s = facing_quad_view(size);
        let mut mesh = quad();
        mesh.tangents = Some(vec![tangent; mesh.positions.len()]);
        let mesh = s.store.meshes.insert(mesh);
        let slot = |texture| {
            Some(TextureSlot {
                texture,
                uv_set: 0,
                transform: UvTransform::default(),
            })
        };
        let mut material = Material::metallic_roughness(Vec3::new(0.8, 0.7, 0.6), 0.0, 0.6);
        material.maps.normal = slot(s.store.textures.insert(normals.clone()));
        material.maps.occlusion = slot(s.store.textures.insert(occlusion.clone()));
        material.maps.normal_scale = 0.7;
        material.maps.occlusion_strength = 0.8;
        let mat = s.store.materials.insert(material);
        s.world.spawn((Transform::IDENTITY, mesh, mat, shading));
        s.world.spawn((DirectionalLight::new(
            Vec3::splat(3.0),
            Vec3::new(-0.6, 0.1, -1.0),
        ),));
        s.world.spawn((AmbientLight {
            radiance: Vec3::splat(0.6),
        },));
        let (img, _) = s.render(&mut r, &RenderSettings::default());
        let lights = collect_lights(&s.world);
        let (mut errors, mut halves) = (Vec::new(), [0.0f32; 2]);
        for y in 0..size {
            for x in 0..size {
                let (o, d) = s.ray(x, y);
                let p = o + d * (-o.z / d.z);
                if p.x.abs() > 0.45 || p.y.abs() > 0.45 || p.x.abs() < 0.03 {
                    continue;
                }
                let uv = [p.x + 0.5, 0.5 - p.y];
                let n = if shading == Shading::Phong {
                    normal_mapped(Vec3::Z, tangent, normals.sample(uv), 0.7)
                } else {
                    // Flat and Gouraud evaluate the BRDF per face or vertex, with the
                    // geometric or vertex normal: the normal map is a per-pixel detail.
                    Vec3::Z
                };
                let m = material.with_occlusion_texel(occlusion.sample(uv));
                let want = shade(
                    &Surface {
                        position: p,
                        normal: n,
                    },
                    p + Vec3::Z * 1e6,
                    &m,
                    &lights,
                );
                let got = rgb(&img, x, y);
                errors.push(((got - want).abs() / want.max(Vec3::splat(0.01))).max_element());
                halves[(p.x > 0.0) as usize] += got.x;
            }
        }
        let st = error_stats(&mut errors);
        println!(
            "{shading:?}, handedness {handedness}: normal and occlusion maps vs the Rust twin, relative error {st}"
        );
        assert!(st.count > 5_000);
        assert!(st.mean < 0.01 && st.p99 < 0.03, "{shading:?}: {st}");
        if shading == Shading::Phong && handedness > 0.0 {
            assert!(
                halves[0] > 1.1 * halves[1],
                "the leaning half is not brighter: {halves:?}"
            );
        }
    }
}

/// Lines and points have no surface to light: whatever the entity's shading model, they are
/// drawn unlit in their base colour plus emission. A horizontal line across the view and a
/// point show exactly `kd`, and nothing else is drawn.
#[test]
fn lines_and_points_show_their_base_colour() {
    let Some(mut r) = renderer_or_skip("lines_and_points_show_their_base_colour") else {
        return;
    };
    use radiant_scene::Topology;
    let size = 64;
    let kd = Vec3::new(0.2, 0.6, 0.9);
    for (topology, positions) in [
        (
            Topology::Lines,
            vec![Vec3::new(-0.4, 0.013, 0.0), Vec3::new(0.4, 0.013, 0.0)],
        ),
        (Topology::Points, vec![Vec3::new(0.0078, 0.0078, 0.0)]),
    ] {
        let mut s = facing_quad_view(size);
        let n = positions.len();
        let mesh = s.store.meshes.insert(Mesh {
            normals: vec![Vec3::ZERO; n],
            indices: (0..n as u32).collect(),
            positions,
            topology,
            ..Mesh::default()
        });
        let mat = s.store.materials.insert(Material::diffuse(kd));
        // Flat, so that the flat pass's draw (which lines and points have none of) is asked
        // for: they are drawn unlit all the same, and uploaded once.
        s.world
            .spawn((Transform::IDENTITY, mesh, mat, Shading::Flat));
        let (_, first) = s.render(&mut r, &RenderSettings::default());
        assert_eq!(first.uploads.meshes, 1, "{topology:?}");
        let (img, stats) = s.render(&mut r, &RenderSettings::default());
        assert_eq!(stats.uploads.mesh_bytes, 0, "{topology:?}: uploaded again");
        let lit: Vec<Vec3> = (0..size * size)
            .map(|i| rgb(&img, i % size, i / size))
            .filter(|c| c.max_element() > 0.0)
            .collect();
        let expected = match topology {
            Topology::Lines => 40..=60,
            _ => 1..=4,
        };
        assert!(
            expected.contains(&lit.len()),
            "{topology:?}: {} pixels drawn",
            lit.len()
        );
        for c in &lit {
            assert!((*c - kd).abs().max_element() < 2e-3, "{topology:?}: {c}");
        }
        assert_eq!(stats.triangles(), 0, "{topology:?}");
    }
}

/// `doubleSided`: [`quad`] seen from behind, lit from behind. A single-sided material is
/// culled (nothing is drawn); a double-sided one is drawn in every lit pass and lit as
/// `shade()` with the normal reversed. From the front both look the same.
#[test]
fn double_sided_surfaces_are_drawn_and_lit_from_behind() {
    let Some(mut r) = renderer_or_skip("double_sided_surfaces_are_drawn_and_lit_from_behind")
    else {
        return;
    };
    use radiant_scene::collect_lights;
    use radiant_shading::{Surface, shade};
    let size = 64;
    let material = Material::metallic_roughness(Vec3::new(0.7, 0.5, 0.3), 0.0, 0.5);
    for shading in [Shading::Phong, Shading::Gouraud, Shading::Flat] {
        for double_sided in [false, true] {
            let mut s = Setup::new(
                Camera::orthographic(1.0, 0.1, 10.0),
                Transform::looking_at(Vec3::new(0.0, 0.0, -2.0), Vec3::ZERO, Vec3::Y),
                size,
                size,
            );
            let mesh = s.store.meshes.insert(quad());
            let mat = s.store.materials.insert(Material {
                double_sided,
                ..material
            });
            s.world.spawn((Transform::IDENTITY, mesh, mat, shading));
            // Travelling towards +z: it lights the quad's back (−z) side.
            s.world.spawn((DirectionalLight::new(
                Vec3::splat(3.0),
                Vec3::new(0.3, -0.2, 1.0),
            ),));
            let (img, _) = s.render(&mut r, &RenderSettings::default());
            let lights = collect_lights(&s.world);
            let mut errors = Vec::new();
            let mut drawn = 0;
            for y in 0..size {
                for x in 0..size {
                    let got = rgb(&img, x, y);
                    drawn += (got.max_element() > 0.0) as usize;
                    let (o, d) = s.ray(x, y);
                    let p = o + d * (-o.z / d.z);
                    if !double_sided || p.x.abs() > 0.45 || p.y.abs() > 0.45 {
                        continue;
                    }
                    let want = shade(
                        &Surface {
                            position: p,
                            normal: Vec3::NEG_Z,
                        },
                        p - Vec3::Z * 1e6,
                        &material,
                        &lights,
                    );
                    errors.push(((got - want).abs() / want.max(Vec3::splat(0.01))).max_element());
                }
            }
            if !double_sided {
                assert_eq!(drawn, 0, "{shading:?}: a single-sided back face was drawn");
                continue;
            }
            let st = error_stats(&mut errors);
            println!("{shading:?}: double-sided quad from behind vs shade() with −n: {st}");
            assert!(st.count > 2_000, "{shading:?}: {} pixels", st.count);
            assert!(st.mean < 0.01 && st.p99 < 0.03, "{shading:?}: {st}");
        }
    }
}

/// `COLOR_0` multiplies the base colour in every lit pass, interpolated per pixel. The
/// colours are an affine function of the position, which any triangulation interpolates
/// exactly, so a quad lit straight on shows `kd · colour(p) · E/π` everywhere.
#[test]
fn vertex_colours_multiply_the_base_colour_in_every_lit_pass() {
    let Some(mut r) = renderer_or_skip("vertex_colours_multiply_the_base_colour_in_every_lit_pass")
    else {
        return;
    };
    let colour = |p: Vec3| Vec3::new(0.2 + 0.6 * (p.x + 0.5), 0.3 + 0.5 * (0.5 - p.y), 0.9);
    let size = 64;
    let kd = Vec3::new(0.9, 0.8, 0.7);
    for shading in [Shading::Phong, Shading::Gouraud, Shading::Flat] {
        let mut s = facing_quad_view(size);
        let mut mesh = quad();
        mesh.colors = mesh
            .positions
            .iter()
            .map(|&p| colour(p).extend(1.0))
            .collect();
        let mesh = s.store.meshes.insert(mesh);
        let mat = s.store.materials.insert(Material::diffuse(kd));
        s.world.spawn((Transform::IDENTITY, mesh, mat, shading));
        s.world
            .spawn((DirectionalLight::new(Vec3::splat(3.0), Vec3::NEG_Z),));
        let (img, _) = s.render(&mut r, &RenderSettings::default());
        let mut errors = Vec::new();
        for y in 0..size {
            for x in 0..size {
                let (o, d) = s.ray(x, y);
                let p = o + d * (-o.z / d.z);
                if p.x.abs() > 0.48 || p.y.abs() > 0.48 {
                    continue;
                }
                let want = kd * colour(p) * (3.0 / std::f32::consts::PI);
                errors.push(((rgb(&img, x, y) - want).abs() / want).max_element());
            }
        }
        let st = error_stats(&mut errors);
        println!("{shading:?}: vertex colours vs kd·colour(p)·E/π: {st}");
        assert!(st.count > 3_000, "{shading:?}: {} pixels", st.count);
        assert!(st.mean < 0.01 && st.p99 < 0.03, "{shading:?}: {st}");
    }
}

/// `AlphaMode::Mask`: a quad whose base-colour texture has alpha 0.2 on its left half and 1 on
/// its right, with cutoff 0.5, is cut out on the left in every pass (nothing drawn there) and
/// drawn on the right; opaque, the same quad is drawn whole.
#[test]
fn mask_materials_are_cut_out_in_every_pass() {
    let Some(mut r) = renderer_or_skip("mask_materials_are_cut_out_in_every_pass") else {
        return;
    };
    use radiant_scene::AlphaMode;
    let texture = Texture {
        width: 2,
        height: 1,
        texels: vec![[1.0, 1.0, 1.0, 0.2], [1.0, 1.0, 1.0, 1.0]],
        color_space: ColorSpace::Srgb,
        sampler: Sampler {
            wrap_u: Wrap::ClampToEdge,
            wrap_v: Wrap::ClampToEdge,
            mag: Filter::Nearest,
            min: Filter::Nearest,
            mipmaps: false,
        },
    };
    let size = 64;
    for shading in [
        Shading::Unlit,
        Shading::Flat,
        Shading::Gouraud,
        Shading::Phong,
    ] {
        for mode in [AlphaMode::Mask { cutoff: 0.5 }, AlphaMode::Opaque] {
            let mut s = facing_quad_view(size);
            let mesh = s.store.meshes.insert(quad());
            let tex = s.store.textures.insert(texture.clone());
            let mut material = Material::diffuse(Vec3::splat(0.8));
            material.emission = Vec3::splat(0.5);
            material.alpha_mode = mode;
            material.maps.base_color = Some(TextureSlot {
                texture: tex,
                uv_set: 0,
                transform: UvTransform::default(),
            });
            let mat = s.store.materials.insert(material);
            s.world.spawn((Transform::IDENTITY, mesh, mat, shading));
            s.world
                .spawn((DirectionalLight::new(Vec3::splat(3.0), Vec3::NEG_Z),));
            let (img, _) = s.render(&mut r, &RenderSettings::default());
            let mut drawn = [0usize; 2];
            let mut total = [0usize; 2];
            for y in 0..size {
                for x in 0..size {
                    let (o, d) = s.ray(x, y);
                    let p = o + d * (-o.z / d.z);
                    if p.x.abs() > 0.45 || p.y.abs() > 0.45 || p.x.abs() < 0.05 {
                        continue;
                    }
                    let half = (p.x > 0.0) as usize;
                    total[half] += 1;
                    drawn[half] += (rgb(&img, x, y).max_element() > 0.0) as usize;
                }
            }
            println!("{shading:?} {mode:?}: drawn {drawn:?} of {total:?} pixels (left, right)");
            assert_eq!(drawn[1], total[1], "{shading:?} {mode:?}: the right half");
            let left = if mode == AlphaMode::Opaque {
                total[0]
            } else {
                0
            };
            assert_eq!(drawn[0], left, "{shading:?} {mode:?}: the left half");
        }
    }
}

/// `AlphaMode::Blend` in every pass: blended quads over an opaque one show
/// `α·front + (1 − α)·behind`, layer by layer, in whichever order they were spawned (they are
/// sorted back to front, after every opaque draw, and write no depth). Each quad shows its
/// emission alone (kd = 0, no ambient), so the expected colours are exact.
#[test]
fn blended_surfaces_are_composited_back_to_front_in_every_pass() {
    let Some(mut r) =
        renderer_or_skip("blended_surfaces_are_composited_back_to_front_in_every_pass")
    else {
        return;
    };
    use radiant_scene::AlphaMode;
    let size = 32;
    let glow = |c: Vec3, alpha: f32| Material {
        kd: Vec3::ZERO,
        emission: c,
        alpha,
        alpha_mode: if alpha < 1.0 {
            AlphaMode::Blend
        } else {
            AlphaMode::Opaque
        },
        ..Material::default()
    };
    let (red, green, blue) = (Vec3::X, Vec3::Y, Vec3::Z);
    for shading in [
        Shading::Unlit,
        Shading::Flat,
        Shading::Gouraud,
        Shading::Phong,
    ] {
        for near_first in [false, true] {
            let mut s = facing_quad_view(size);
            let mesh = s.store.meshes.insert(quad());
            let at = |z: f32, scale: f32| Transform {
                translation: Vec3::new(0.0, 0.0, z),
                scale: Vec3::splat(scale),
                ..Transform::IDENTITY
            };
            let back = s.store.materials.insert(glow(blue, 1.0));
            let near = s.store.materials.insert(glow(red, 0.5));
            let far = s.store.materials.insert(glow(green, 0.5));
            // The near quad covers the left half of the view only, so the right half shows the
            // far one over the opaque one alone.
            let near_entity = (
                Transform {
                    translation: Vec3::new(-0.25, 0.0, 0.25),
                    scale: Vec3::new(0.5, 1.2, 1.0),
                    ..Transform::IDENTITY
                },
                mesh,
                near,
                shading,
            );
            let far_entity = (at(0.0, 1.2), mesh, far, shading);
            if near_first {
                s.world.spawn(near_entity);
                s.world.spawn(far_entity);
            } else {
                s.world.spawn(far_entity);
                s.world.spawn(near_entity);
            }
            s.world.spawn((at(-0.5, 3.0), mesh, back, shading));
            let (img, stats) = s.render(&mut r, &RenderSettings::default());
            let left = rgb(&img, size / 4, size / 2);
            let right = rgb(&img, 3 * size / 4, size / 2);
            let behind = green * 0.5 + blue * 0.5;
            let want_left = red * 0.5 + behind * 0.5;
            println!("{shading:?}, near spawned first {near_first}: left {left}, right {right}");
            assert!(
                (left - want_left).abs().max_element() < 2e-3,
                "{shading:?} {near_first}: left {left}, want {want_left}"
            );
            assert!(
                (right - behind).abs().max_element() < 2e-3,
                "{shading:?} {near_first}: right {right}, want {behind}"
            );
            let blended: Vec<_> = stats.passes.iter().filter(|p| p.blended).collect();
            assert_eq!(blended.len(), 1, "one blended pass: {:?}", stats.passes);
            assert_eq!((blended[0].draws, blended[0].instances), (2, 2));
            assert_eq!(stats.pass(shading).map(|p| p.instances), Some(1));
        }
    }
}
