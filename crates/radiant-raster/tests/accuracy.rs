//! The raster passes against ground truth: radiant-shading evaluated on the CPU at exact
//! geometry, one ray per pixel centre. These tests also check the WGSL twin against the Rust.
//!
//! Each runs on whatever adapter wgpu finds and is skipped without one, unless
//! `RADIANT_REQUIRE_GPU=1` (as in CI), where no adapter is a failure.

mod support;

use glam::Vec3;
use radiant_raster::RenderSettings;
use radiant_scene::{
    Camera, DirectionalLight, Empirical, Falloff, LightSet, Material, Mesh, Normalization,
    PointLight, Shading, SpotLight, Transform, WorldLight, collect_lights,
};
use radiant_shading::{Lobe, Surface, shade};
use support::*;

fn sphere_setup(size: u32) -> Setup {
    Setup::new(
        Camera::perspective(32f32.to_radians(), 0.1, 100.0),
        Transform::looking_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, Vec3::Y),
        size,
        size,
    )
}

fn add_sphere_lights(s: &mut Setup) {
    s.world.spawn((DirectionalLight::new(
        Vec3::new(1.6, 1.5, 1.4),
        Vec3::new(-1.0, -1.0, -0.6),
    ),));
    s.world.spawn((
        PointLight::new(6.0),
        Transform::from_translation(Vec3::new(-2.0, 1.0, 3.0)),
    ));
    s.world.spawn((radiant_scene::AmbientLight {
        radiance: Vec3::splat(0.05),
    },));
}

/// Per-pixel reference and raster values over the sphere's interior pixels: those whose exact
/// hit faces the eye with n·v > `min_cos` (well away from the silhouette, where a tessellated
/// sphere and the true one cover different pixels).
fn sphere_errors(
    s: &Setup,
    img: &image::Rgba32FImage,
    material: &Material,
    lobe: Lobe,
    min_cos: f32,
) -> (Vec<f32>, f32) {
    let lights = collect_lights(&s.world);
    let (_, g) = s.camera();
    let eye = g.translation();
    let material = &material.with_lobe(lobe);
    let mut pairs = Vec::new();
    for y in 0..s.height {
        for x in 0..s.width {
            let (o, d) = s.ray(x, y);
            let Some(p) = hit_sphere(o, d, Vec3::ZERO, 1.0) else {
                continue;
            };
            let n = p.normalize();
            if n.dot(-d) < min_cos {
                continue;
            }
            let want = shade(
                &Surface {
                    position: p,
                    normal: n,
                },
                eye,
                material,
                &lights,
            );
            pairs.push((want, rgb(img, x, y)));
        }
    }
    let peak = pairs
        .iter()
        .map(|(w, _)| w.max_element())
        .fold(0.0f32, f32::max);
    let errors = pairs
        .iter()
        .map(|(w, g)| (*w - *g).abs().max_element() / peak)
        .collect();
    (errors, peak)
}

#[test]
fn phong_on_a_fine_sphere_matches_the_analytic_sphere() {
    let Some(mut r) = renderer_or_skip("phong_on_a_fine_sphere_matches_the_analytic_sphere") else {
        return;
    };
    let mut s = sphere_setup(160);
    let material = Material {
        ka: Vec3::new(0.6, 0.3, 0.2),
        ..Material::phong(Vec3::new(0.6, 0.3, 0.2), Vec3::splat(0.4), 40.0)
    };
    let mesh = s.store.meshes.insert(Mesh::icosphere(1.0, 6));
    let mat = s.store.materials.insert(material);
    s.world
        .spawn((Transform::IDENTITY, mesh, mat, Shading::Phong));
    add_sphere_lights(&mut s);
    let (img, _) = s.render(&mut r, &RenderSettings::default());
    let (mut errors, peak) = sphere_errors(&s, &img, &material, Lobe::Phong, 0.2);
    let st = error_stats(&mut errors);
    // Metric: per pixel, the largest channel's |raster − reference| divided by the reference's
    // peak radiance, over interior pixels (exact hit with n·v ≥ 0.2).
    println!("Phong, icosphere level 6, vs analytic sphere (peak {peak:.4}): {st}");
    assert!(st.count > 5000, "too few interior pixels: {}", st.count);
    assert!(
        st.mean <= 0.005,
        "mean error {:.5} of peak > tolerance 0.005 ({st})",
        st.mean
    );
    assert!(
        st.p99 <= 0.02,
        "p99 error {:.5} of peak > tolerance 0.02 ({st})",
        st.p99
    );
}

/// The coarse sphere: an icosphere of level 1 (80 faces) with a tight highlight (e = 100).
///
/// Where the highlight falls relative to the vertices decides how badly Gouraud smears or
/// loses it, so one orientation is a matter of luck: the error is averaged over eight fixed
/// orientations of the mesh (the analytic sphere is the same in all). The metric is the mean,
/// over interior pixels, of the largest channel's |raster − reference| / peak reference.
#[test]
fn coarse_sphere_errors_are_ordered_flat_gouraud_phong() {
    let Some(mut r) = renderer_or_skip("coarse_sphere_errors_are_ordered_flat_gouraud_phong")
    else {
        return;
    };
    let material = Material::phong(Vec3::new(0.6, 0.3, 0.2), Vec3::splat(0.1), 100.0);
    let models = [Shading::Flat, Shading::Gouraud, Shading::Phong];
    let mut mean = [0.0f32; 3];
    let mut rmse = [0.0f32; 3];
    let orientations = 8;
    for k in 0..orientations {
        let k = k as f32;
        let rotation = glam::Quat::from_euler(glam::EulerRot::XYZ, k * 0.7, k * 1.3, k * 0.4);
        for (i, model) in models.into_iter().enumerate() {
            let mut s = sphere_setup(128);
            let mesh = s.store.meshes.insert(Mesh::icosphere(1.0, 1));
            let mat = s.store.materials.insert(material);
            s.world
                .spawn((Transform::from_rotation(rotation), mesh, mat, model));
            add_sphere_lights(&mut s);
            let (img, _) = s.render(&mut r, &RenderSettings::default());
            let (mut errors, _) = sphere_errors(&s, &img, &material, Lobe::Phong, 0.3);
            let st = error_stats(&mut errors);
            mean[i] += st.mean / orientations as f32;
            rmse[i] += st.rmse / orientations as f32;
        }
    }
    for (i, model) in models.iter().enumerate() {
        println!(
            "{:<8} icosphere level 1, e = 100, mean of {orientations} orientations: mean error {:.5}, rmse {:.5} (of peak)",
            model.name(),
            mean[i],
            rmse[i]
        );
    }
    assert!(
        mean[0] > mean[1] && mean[1] > mean[2],
        "expected mean error flat > Gouraud > Phong, got flat {:.5}, Gouraud {:.5}, Phong {:.5}",
        mean[0],
        mean[1],
        mean[2]
    );
}

/// Pixels whose 3×3 neighbourhood hits one triangle, with that triangle and its barycentrics.
fn face_interior_pixels(
    s: &Setup,
    positions: &[Vec3],
    indices: &[u32],
) -> Vec<(u32, u32, usize, f64, f64)> {
    let w = s.width as usize;
    let mut ids = vec![None; w * s.height as usize];
    for y in 0..s.height {
        for x in 0..s.width {
            let (o, d) = s.ray(x, y);
            ids[y as usize * w + x as usize] = nearest_triangle(o, d, positions, indices);
        }
    }
    let mut out = Vec::new();
    for y in 1..s.height - 1 {
        for x in 1..s.width - 1 {
            let Some((tri, _, u, v)) = ids[y as usize * w + x as usize] else {
                continue;
            };
            let same = (-1i32..=1).all(|dy| {
                (-1i32..=1).all(|dx| {
                    let i = (y as i32 + dy) as usize * w + (x as i32 + dx) as usize;
                    ids[i].is_some_and(|h| h.0 == tri)
                })
            });
            if same {
                out.push((x, y, tri, u, v));
            }
        }
    }
    out
}

#[test]
fn flat_shading_gives_each_face_one_colour() {
    let Some(mut r) = renderer_or_skip("flat_shading_gives_each_face_one_colour") else {
        return;
    };
    let mut s = sphere_setup(200);
    let mesh_data = Mesh::icosphere(1.0, 1);
    let material = Material::phong(Vec3::new(0.5, 0.4, 0.3), Vec3::splat(0.5), 20.0);
    let mesh = s.store.meshes.insert(mesh_data.clone());
    let mat = s.store.materials.insert(material);
    s.world
        .spawn((Transform::IDENTITY, mesh, mat, Shading::Flat));
    add_sphere_lights(&mut s);
    let (img, _) = s.render(&mut r, &RenderSettings::default());
    let lights = collect_lights(&s.world);
    let eye = s.camera().1.translation();

    let pixels = face_interior_pixels(&s, &mesh_data.positions, &mesh_data.indices);
    let mut per_face: std::collections::BTreeMap<usize, Vec<Vec3>> = Default::default();
    for (x, y, tri, _, _) in &pixels {
        per_face.entry(*tri).or_default().push(rgb(&img, *x, *y));
    }
    assert!(per_face.len() >= 20, "only {} faces seen", per_face.len());
    let mut worst_ref = 0.0f32;
    for (tri, colours) in &per_face {
        let first = colours[0];
        for c in colours {
            assert_eq!(
                *c, first,
                "face {tri}: pixels differ ({first} vs {c}); flat shading must give one colour per face"
            );
        }
        // And that colour is the CPU's evaluation at the centroid with the geometric normal.
        let t = &mesh_data.indices[tri * 3..tri * 3 + 3];
        let p: Vec<Vec3> = t.iter().map(|&i| mesh_data.positions[i as usize]).collect();
        let centroid = (p[0] + p[1] + p[2]) / 3.0;
        let normal = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        let want = shade(
            &Surface {
                position: centroid,
                normal,
            },
            eye,
            &material,
            &lights,
        );
        let err = (want - first).abs().max_element() / want.max_element().max(1e-3);
        worst_ref = worst_ref.max(err);
    }
    println!(
        "flat: {} faces, {} interior pixels; worst relative error vs CPU centroid shading {worst_ref:.5}",
        per_face.len(),
        pixels.len()
    );
    assert!(
        worst_ref <= 0.005,
        "face colour differs from the CPU centroid evaluation by {worst_ref:.5} > tolerance 0.005"
    );
}

#[test]
fn gouraud_interpolates_cpu_vertex_colours() {
    let Some(mut r) = renderer_or_skip("gouraud_interpolates_cpu_vertex_colours") else {
        return;
    };
    let mut s = sphere_setup(200);
    let mesh_data = Mesh::icosphere(1.0, 1);
    let material = Material::phong(Vec3::new(0.5, 0.4, 0.3), Vec3::splat(0.5), 20.0);
    let mesh = s.store.meshes.insert(mesh_data.clone());
    let mat = s.store.materials.insert(material);
    s.world
        .spawn((Transform::IDENTITY, mesh, mat, Shading::Gouraud));
    add_sphere_lights(&mut s);
    // The textbook's Gouraud: with shadow maps, the shadowed lights' parts are scaled per
    // fragment (the sphere's own shadow cuts the interpolation at the terminator; see
    // tests/shadows.rs), so this compares the pass without them.
    let no_shadows = RenderSettings {
        shadows: radiant_raster::ShadowSettings {
            enabled: false,
            ..Default::default()
        },
        ..RenderSettings::default()
    };
    let (img, _) = s.render(&mut r, &no_shadows);
    let lights = collect_lights(&s.world);
    let eye = s.camera().1.translation();
    let vertex_colour: Vec<Vec3> = mesh_data
        .positions
        .iter()
        .zip(&mesh_data.normals)
        .map(|(p, n)| {
            shade(
                &Surface {
                    position: *p,
                    normal: *n,
                },
                eye,
                &material,
                &lights,
            )
        })
        .collect();
    let peak = vertex_colour
        .iter()
        .map(|c| c.max_element())
        .fold(0.0f32, f32::max);
    let pixels = face_interior_pixels(&s, &mesh_data.positions, &mesh_data.indices);
    let mut errors: Vec<f32> = pixels
        .iter()
        .map(|&(x, y, tri, u, v)| {
            let t = &mesh_data.indices[tri * 3..tri * 3 + 3];
            let c = |k: usize| vertex_colour[t[k] as usize];
            let want = c(0) * (1.0 - u - v) as f32 + c(1) * u as f32 + c(2) * v as f32;
            (want - rgb(&img, x, y)).abs().max_element() / peak
        })
        .collect();
    let st = error_stats(&mut errors);
    // Metric: largest channel |GPU − barycentric mix of CPU vertex colours| / peak vertex colour.
    println!("Gouraud vs barycentric interpolation of CPU vertex colours: {st}");
    assert!(st.count > 10_000, "too few pixels: {}", st.count);
    assert!(
        st.max <= 0.004,
        "max error {:.5} of peak > tolerance 0.004 ({st})",
        st.max
    );
}

/// A plane lit by `lights` alone, compared per pixel with radiant-shading's `shade`.
fn plane_matches_cpu(
    name: &str,
    lights: Vec<WorldLight>,
    material: Material,
    shading: Shading,
    tolerance: f32,
) {
    let Some(mut r) = renderer_or_skip(name) else {
        return;
    };
    let mut s = Setup::new(
        Camera::perspective(60f32.to_radians(), 0.1, 100.0),
        Transform::looking_at(Vec3::new(0.0, 3.0, 2.5), Vec3::new(0.0, 0.0, -0.3), Vec3::Y),
        128,
        128,
    );
    let mesh = s.store.meshes.insert(Mesh::plane(8.0, 8.0, 64));
    let mat = s.store.materials.insert(material);
    s.world.spawn((Transform::IDENTITY, mesh, mat, shading));
    let mut spawned_lights = 0;
    for l in &lights {
        match *l {
            WorldLight::Point { position, light } => {
                s.world
                    .spawn((light, Transform::from_translation(position)));
            }
            WorldLight::Spot {
                position,
                axis,
                light,
            } => {
                s.world.spawn((
                    SpotLight {
                        direction: axis,
                        ..light
                    },
                    Transform::from_translation(position),
                ));
            }
            WorldLight::Directional {
                direction,
                irradiance,
            } => {
                s.world
                    .spawn((DirectionalLight::new(irradiance, direction),));
            }
        }
        spawned_lights += 1;
    }
    let (img, stats) = s.render(&mut r, &RenderSettings::default());
    assert_eq!(stats.lights, spawned_lights);
    let set: LightSet = collect_lights(&s.world);
    let eye = s.camera().1.translation();
    let reference = |px: f32, py: f32| -> Option<Vec3> {
        let (o, d) = s.ray_at(px, py);
        if d.y >= -1e-6 {
            return None;
        }
        let t = -o.y / d.y;
        let p = o + d * t;
        (p.x.abs() < 3.9 && p.z.abs() < 3.9).then(|| {
            shade(
                &Surface {
                    position: p,
                    normal: Vec3::Y,
                },
                eye,
                &material,
                &set,
            )
        })
    };
    let mut pairs = Vec::new();
    let mut near_edge = 0;
    for y in 0..s.height {
        for x in 0..s.width {
            let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
            let Some(want) = reference(cx, cy) else {
                continue;
            };
            // Skip pixels at a discontinuity (a spot cone's edge, a range's end), where a hair's
            // difference in position may land on the other side.
            let jitter = [(0.05, 0.0), (-0.05, 0.0), (0.0, 0.05), (0.0, -0.05)];
            let stable = jitter.iter().all(|(dx, dy)| {
                reference(cx + dx, cy + dy).is_some_and(|j| {
                    (j - want).abs().max_element() <= 0.02 * want.max_element().max(1e-4)
                })
            });
            if !stable {
                near_edge += 1;
                continue;
            }
            pairs.push((want, rgb(&img, x, y)));
        }
    }
    let peak = pairs
        .iter()
        .map(|(w, _)| w.max_element())
        .fold(0.0f32, f32::max);
    assert!(peak > 0.0, "{name}: the reference is black everywhere");
    let mut errors: Vec<f32> = pairs
        .iter()
        .map(|(w, g)| ((*w - *g).abs() / (w.abs() + Vec3::splat(1e-3 * peak))).max_element())
        .collect();
    let st = error_stats(&mut errors);
    // Metric: per pixel, the largest channel's relative error |gpu − cpu| / (cpu + 0.001·peak).
    println!("{name}: {st}; {near_edge} pixels at discontinuities skipped; peak {peak:.5}");
    assert!(
        st.count > 8000,
        "{name}: too few pixels compared ({})",
        st.count
    );
    assert!(
        st.max <= tolerance,
        "{name}: max relative error {:.5} > tolerance {tolerance} ({st})",
        st.max
    );
}

fn diffuse() -> Material {
    Material::diffuse(Vec3::new(0.8, 0.7, 0.6))
}

fn point(position: Vec3, intensity: f32, falloff: Falloff, range: Option<f32>) -> WorldLight {
    WorldLight::Point {
        position,
        light: PointLight {
            intensity: Vec3::splat(intensity),
            falloff,
            range,
        },
    }
}

#[test]
fn point_light_inverse_square_matches_irradiance() {
    plane_matches_cpu(
        "point inverse-square",
        vec![point(
            Vec3::new(0.4, 1.2, -0.5),
            3.0,
            Falloff::InverseSquare,
            None,
        )],
        diffuse(),
        Shading::Phong,
        0.01,
    );
}

#[test]
fn point_light_inverse_matches_irradiance() {
    plane_matches_cpu(
        "point inverse",
        vec![point(
            Vec3::new(-0.4, 1.0, 0.2),
            1.0,
            Falloff::Inverse,
            None,
        )],
        diffuse(),
        Shading::Phong,
        0.01,
    );
}

#[test]
fn point_light_polynomial_matches_irradiance() {
    plane_matches_cpu(
        "point polynomial",
        vec![point(
            Vec3::new(0.0, 0.8, -1.0),
            4.0,
            Falloff::Polynomial {
                c: 1.0,
                l: 0.5,
                q: 0.25,
            },
            None,
        )],
        diffuse(),
        Shading::Phong,
        0.01,
    );
}

#[test]
fn point_light_range_window_matches_irradiance() {
    plane_matches_cpu(
        "point with range",
        vec![point(
            Vec3::new(0.3, 0.7, -0.4),
            3.0,
            Falloff::InverseSquare,
            Some(2.5),
        )],
        diffuse(),
        Shading::Phong,
        0.01,
    );
}

#[test]
fn spot_light_hard_cone_matches_irradiance() {
    plane_matches_cpu(
        "spot hard cone",
        vec![WorldLight::Spot {
            position: Vec3::new(0.0, 2.0, -0.5),
            axis: Vec3::new(0.2, -1.0, 0.1).normalize(),
            light: SpotLight::new(6.0, 30f32.to_radians(), 0.0),
        }],
        diffuse(),
        Shading::Phong,
        0.01,
    );
}

#[test]
fn spot_light_exponent_and_soft_edge_match_irradiance() {
    plane_matches_cpu(
        "spot exponent + soft edge",
        vec![WorldLight::Spot {
            position: Vec3::new(0.5, 1.5, -0.5),
            axis: Vec3::new(-0.3, -1.0, 0.0).normalize(),
            light: SpotLight {
                soft_edge: 10f32.to_radians(),
                falloff: Falloff::Inverse,
                range: Some(6.0),
                ..SpotLight::new(6.0, 40f32.to_radians(), 12.0)
            },
        }],
        diffuse(),
        Shading::Phong,
        0.01,
    );
}

#[test]
fn directional_light_matches_irradiance() {
    plane_matches_cpu(
        "directional",
        vec![WorldLight::Directional {
            direction: -radiant_scene::direction_from_angles(
                35f32.to_radians(),
                70f32.to_radians(),
            ),
            irradiance: Vec3::new(1.5, 1.2, 1.0),
        }],
        diffuse(),
        Shading::Phong,
        0.01,
    );
}

#[test]
fn classic_and_blinn_specular_match_cpu() {
    let lights = vec![point(
        Vec3::new(0.3, 1.2, -0.8),
        2.0,
        Falloff::InverseSquare,
        None,
    )];
    let classic = Material::empirical(
        Vec3::new(0.5, 0.4, 0.3),
        Empirical {
            ks: Vec3::splat(0.4),
            shininess: 30.0,
            normalization: Normalization::Classic,
            ..Empirical::default()
        },
    );
    plane_matches_cpu(
        "classic Phong (5.3)",
        lights.clone(),
        classic,
        Shading::Phong,
        0.01,
    );
    // Blinn-Phong shading: the Phong pass with a Blinn-Phong material.
    let shiny = Material::blinn_phong(Vec3::new(0.5, 0.4, 0.3), Vec3::splat(0.6), 60.0);
    plane_matches_cpu(
        "normalised Blinn-Phong",
        lights,
        shiny,
        Shading::Phong,
        0.01,
    );
}

#[test]
fn a_thousand_and_twenty_four_lights_match_cpu() {
    // A deterministic scatter of 1024 point, spot and directional lights.
    let mut seed = 0x9e37_79b9u32;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 17;
        seed ^= seed << 5;
        seed as f32 / u32::MAX as f32
    };
    let mut lights = Vec::new();
    for i in 0..1024 {
        let position = Vec3::new(rnd() * 7.0 - 3.5, 0.3 + rnd() * 1.5, rnd() * 7.0 - 3.5);
        let colour = Vec3::new(rnd(), rnd(), rnd()) * 0.02;
        lights.push(match i % 8 {
            0 => WorldLight::Spot {
                position,
                axis: Vec3::new(rnd() - 0.5, -1.0, rnd() - 0.5).normalize(),
                light: SpotLight {
                    intensity: colour * 4.0,
                    ..SpotLight::new(1.0, (20.0 + rnd() * 40.0f32).to_radians(), rnd() * 4.0)
                },
            },
            1 if i < 40 => WorldLight::Directional {
                direction: Vec3::new(rnd() - 0.5, -1.0, rnd() - 0.5).normalize(),
                irradiance: colour,
            },
            _ => WorldLight::Point {
                position,
                light: PointLight {
                    intensity: colour,
                    falloff: Falloff::InverseSquare,
                    range: None,
                },
            },
        });
    }
    plane_matches_cpu("1024 lights", lights, diffuse(), Shading::Phong, 0.01);
}
