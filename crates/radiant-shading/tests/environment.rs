//! The prefiltered environment against direct numerical integration over the image: the
//! white furnace per family, the irradiance of a Lambert surface, the GGX-filtered map of an
//! image with a small sun, and the caching by content.

use std::f32::consts::PI;

use glam::{DVec3, Vec2, Vec3};
use radiant_scene::environment::{
    Environment, direction_to_uv, image_of as image, uv_to_direction,
};
use radiant_scene::{
    Brdf, Empirical, Lobe, Material, MeasuredBrdf, MetallicRoughness, Normalization, Texture,
};
use radiant_shading::environment::{PrefilteredEnvironment, SPECULAR_LEVELS};
use radiant_shading::metallic_roughness::ggx_d;
use radiant_shading::{GltfBrdf, environment_response, prefiltered, reflect};

/// A sky: a sun disc of angular radius `sun_deg` towards `sun`, a blue gradient above, a warm
/// ground below and a green panel towards +X.
fn sky(sun: Vec3, sun_deg: f32) -> impl Fn(Vec3) -> Vec3 {
    let sun = sun.normalize();
    let cos_sun = sun_deg.to_radians().cos();
    move |d: Vec3| {
        let mut c = if d.y > 0.0 {
            Vec3::new(0.3, 0.5, 1.0) * (0.4 + 0.6 * d.y)
        } else {
            Vec3::new(0.35, 0.25, 0.15)
        };
        if d.x > 0.8 && d.y.abs() < 0.3 {
            c += Vec3::new(0.1, 2.0, 0.2);
        }
        if d.dot(sun) > cos_sun {
            c += Vec3::new(400.0, 380.0, 340.0);
        }
        c
    }
}

/// Every texel of `map` as (direction, solid angle, radiance), in f64.
fn texels(map: &Texture) -> Vec<(DVec3, f64, DVec3)> {
    let (w, h) = (map.width, map.height);
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let uv = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
            let t0 = f64::from(y) / f64::from(h) * std::f64::consts::PI;
            let t1 = f64::from(y + 1) / f64::from(h) * std::f64::consts::PI;
            let omega = std::f64::consts::TAU * (t0.cos() - t1.cos()) / f64::from(w);
            let t = map.texel(x, y);
            (
                uv_to_direction(uv).as_dvec3(),
                omega,
                DVec3::new(t[0].into(), t[1].into(), t[2].into()),
            )
        })
        .collect()
}

/// Directions spread over the sphere, none on the image's seam or poles exactly.
fn directions(count: usize) -> Vec<Vec3> {
    let golden = PI * (3.0 - 5f32.sqrt());
    (0..count)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f32 + 0.5) / count as f32;
            let r = (1.0 - y * y).sqrt();
            let phi = golden * i as f32 + 0.1;
            Vec3::new(r * phi.cos(), y, r * phi.sin())
        })
        .collect()
}

fn relative(got: Vec3, want: DVec3) -> f64 {
    let d = (got.as_dvec3() - want).abs().max_element();
    d / want.max_element().max(1e-3)
}

#[test]
fn a_uniform_image_gives_its_radiance_at_every_roughness() {
    let pre = PrefilteredEnvironment::new(&image(64, 32, |_| Vec3::ONE));
    assert_eq!(pre.specular.len(), SPECULAR_LEVELS);
    for d in directions(50) {
        let e = pre.irradiance(d);
        assert!(
            (e - Vec3::ONE).abs().max_element() < 1e-5,
            "irradiance {e} at {d}"
        );
        for r in [0.0, 0.1, 0.25, 0.5, 0.77, 1.0] {
            let s = pre.specular(d, r);
            assert!(
                (s - Vec3::ONE).abs().max_element() < 1e-5,
                "specular {s} at {d}, r {r}"
            );
        }
    }
}

/// The white furnace per family: under a uniform environment of radiance `L` the response is
/// `L` times the family's directional albedo, at every roughness, view and turn of the image.
#[test]
fn the_furnace_gives_each_familys_albedo() {
    let pre = PrefilteredEnvironment::new(&image(32, 16, |_| Vec3::ONE));
    let env = Environment {
        map: radiant_scene::Assets::<Texture>::new().reserve(),
        intensity: 2.5,
        rotation: 1.1,
    };
    let n = Vec3::new(0.3, 0.8, -0.2).normalize();
    let views = [
        n,
        (n + Vec3::X * 0.7).normalize(),
        (n + Vec3::Z * 2.0).normalize(),
    ];
    let mut worst = 0.0f32;
    let mut check = |m: &Material, want: &dyn Fn(f32) -> Vec3, what: &str| {
        for v in views {
            let got = environment_response(m, &env, &pre, n, v) / env.intensity;
            let w = want(n.dot(v));
            let err = (got - w).abs().max_element();
            worst = worst.max(err);
            assert!(
                err < 1e-4,
                "{what}, n·v {}: {got} against the albedo {w}",
                n.dot(v)
            );
        }
    };
    for roughness in [0.05, 0.1, 0.4, 0.8, 1.0] {
        for metallic in [0.0, 0.5, 1.0] {
            let p = MetallicRoughness {
                metallic,
                roughness,
                ..MetallicRoughness::default()
            };
            let m = Material {
                kd: Vec3::new(0.9, 0.6, 0.3),
                brdf: Brdf::Gltf(p),
                ..Material::default()
            };
            let g = GltfBrdf::of(&m).expect("a glTF material");
            check(
                &m,
                &|mu| g.albedo(mu),
                &format!("glTF r {roughness} m {metallic}"),
            );
        }
    }
    for lobe in [Lobe::Phong, Lobe::BlinnPhong] {
        for shininess in [1.0, 10.0, 100.0, 1000.0] {
            let m = Material {
                kd: Vec3::new(0.5, 0.4, 0.2),
                brdf: Brdf::Empirical(Empirical {
                    ks: Vec3::splat(0.3),
                    shininess,
                    lobe,
                    normalization: Normalization::Normalized,
                }),
                ..Material::default()
            };
            // The normalised lobe's albedo is the approximation `lobe_albedo` documents.
            let p = match m.brdf {
                Brdf::Empirical(p) => p,
                _ => unreachable!(),
            };
            check(
                &m,
                &|mu| m.kd + Vec3::splat(0.3 * radiant_shading::empirical::lobe_albedo(&p, mu)),
                &format!("{lobe:?} e {shininess}"),
            );
        }
    }
    let table = radiant_shading::measured::tabulate([16, 16, 8], |n, wi, wo| {
        let m = Material {
            kd: Vec3::new(0.8, 0.5, 0.2),
            brdf: Brdf::Gltf(MetallicRoughness {
                metallic: 1.0,
                roughness: 0.4,
                ..MetallicRoughness::default()
            }),
            ..Material::default()
        };
        radiant_shading::brdf(&m, n, wi, wo) + Vec3::splat(0.05)
    })
    .expect("a table");
    let m = Material {
        kd: Vec3::new(1.0, 0.9, 0.8),
        brdf: Brdf::Measured(radiant_scene::Assets::<MeasuredBrdf>::new().reserve()),
        ..Material::default()
    };
    let resolved = radiant_shading::ResolvedMaterial::new(&m, Some(&table));
    for v in views {
        let got = environment_response(resolved, &env, &pre, n, v) / env.intensity;
        let want = m.kd * radiant_shading::measured::albedo(&table, n.dot(v));
        assert!(
            (got - want).abs().max_element() < 1e-4,
            "measured: {got} against {want}"
        );
    }
    println!("worst furnace error: {worst:.2e}");
}

/// A Lambert surface's irradiance from the prefiltered map against the sum over every texel
/// of a 512 × 256 image with a 2° sun, in f64: a few parts in a thousand, at any normal.
#[test]
fn the_irradiance_matches_direct_integration_over_the_image() {
    let map = image(512, 256, sky(Vec3::new(0.4, 0.6, -0.5), 2.0));
    let pre = PrefilteredEnvironment::new(&map);
    let all = texels(&map);
    let mut worst = 0.0f64;
    for n in directions(60) {
        let nd = n.as_dvec3();
        let want: DVec3 = all
            .iter()
            .map(|&(d, omega, l)| l * (nd.dot(d).max(0.0) * omega))
            .sum::<DVec3>()
            / std::f64::consts::PI;
        let err = relative(pre.irradiance(n), want);
        worst = worst.max(err);
        assert!(
            err < 0.02,
            "normal {n}: {} against {want}",
            pre.irradiance(n)
        );
    }
    println!("worst relative error of the irradiance: {worst:.4}");
}

/// The filtered map against the split sum's integral `∫ L(l) D(h) n·l dl / ∫ D(h) n·l dl`
/// with `n = v = d`, summed over every texel of the image, at roughness 0.5 and 1 with a
/// 1.5° sun 400 times as bright as the sky, which the mip-per-sample filter must neither lose
/// nor turn into sparkles. Measured: at most 4 % and 9 % (the latter where the sun is near
/// the lobe's horizon); away from the sun, 0.5 %.
#[test]
fn the_filtered_map_matches_direct_integration_of_the_ggx_lobe() {
    let map = image(1024, 512, sky(Vec3::new(-0.3, 0.5, 0.6), 1.5));
    let pre = PrefilteredEnvironment::new(&map);
    let all = texels(&map);
    let mut worst = [0.0f64; 2];
    for (k, level) in [3usize, 6].into_iter().enumerate() {
        let r = level as f32 / (SPECULAR_LEVELS - 1) as f32;
        let alpha = r * r;
        for d in directions(40) {
            let dd = d.as_dvec3();
            let (mut sum, mut weight) = (DVec3::ZERO, 0.0f64);
            for &(l, omega, radiance) in &all {
                let nl = dd.dot(l);
                if nl <= 0.0 {
                    continue;
                }
                let h = (dd + l).normalize();
                let w = f64::from(ggx_d(alpha, dd.dot(h) as f32)) * nl * omega;
                sum += radiance * w;
                weight += w;
            }
            let want = sum / weight;
            let got = pre.specular(d, r);
            let err = relative(got, want);
            worst[k] = worst[k].max(err);
            assert!(err < 0.12, "roughness {r} at {d}: {got} against {want}");
        }
    }
    println!(
        "worst relative error of the filtered map: r 0.5 {:.4}, r 1 {:.4}",
        worst[0], worst[1]
    );
}

/// Level 0 is the image: a smooth image reads back as itself in the mirror direction.
#[test]
fn roughness_zero_reads_the_image() {
    let f = |d: Vec3| Vec3::new(1.0 + d.x, 1.0 + 0.5 * d.y, 1.0 - 0.3 * d.z);
    let pre = PrefilteredEnvironment::new(&image(2048, 1024, f));
    for d in directions(30) {
        let got = pre.specular(d, 0.0);
        assert!(
            (got - f(d)).abs().max_element() < 2e-3,
            "{got} against {} at {d}",
            f(d)
        );
    }
}

/// The environment's rotation turns what a surface sees: a panel towards the image's +X lights
/// a normal towards +X, and one towards the world's −Z once the image is turned by +90° (its
/// +X to the world's −Z).
#[test]
fn the_rotation_turns_the_response() {
    let map = image(256, 128, |d| {
        if d.x > 0.5 {
            Vec3::splat(4.0)
        } else {
            Vec3::ZERO
        }
    });
    let pre = PrefilteredEnvironment::new(&map);
    let m = Material::diffuse(Vec3::ONE);
    let mut env = Environment::new(radiant_scene::Assets::<Texture>::new().reserve());
    let lit = |env: &Environment, n: Vec3| environment_response(&m, env, &pre, n, n).x;
    assert!(lit(&env, Vec3::X) > 10.0 * lit(&env, Vec3::NEG_X));
    env.rotation = std::f32::consts::FRAC_PI_2;
    assert!(lit(&env, Vec3::NEG_Z) > 10.0 * lit(&env, Vec3::Z), "turned");
    assert!(direction_to_uv(env.to_map(Vec3::NEG_Z)).x > 0.2);
}

/// Prefiltering is made once per image content, and is the same bytes every time.
#[test]
fn prefiltering_is_kept_by_content_and_deterministic() {
    let a = image(128, 64, sky(Vec3::Y, 3.0));
    let b = image(128, 64, sky(Vec3::X, 3.0));
    let first = prefiltered(&a, |_, _| {});
    let mut heard = 0;
    let again = prefiltered(&a, |_, _| heard += 1);
    assert!(std::sync::Arc::ptr_eq(&first, &again));
    assert_eq!(heard, 0, "a kept image is not filtered again");
    // Another image is filtered for itself (not answered with the first one's maps), and
    // then kept too.
    let mut heard_b = 0;
    let other = prefiltered(&b, |_, _| heard_b += 1);
    assert!(heard_b > 0, "a new image is filtered");
    assert!(*other != *first);
    assert!(std::sync::Arc::ptr_eq(&other, &prefiltered(&b, |_, _| {})));
    assert_eq!(
        *first,
        PrefilteredEnvironment::new(&a),
        "the same texels every time"
    );
    let mut last = (0, 1);
    let _ = PrefilteredEnvironment::with_progress(&b, |d, t| {
        assert!(d >= last.0 && d <= t);
        last = (d, t);
    });
    assert_eq!(last.0, last.1, "progress ends at its total");
}

/// The reflected direction is where the specular map is read: a mirror-like glTF metal facing
/// a bright panel shows it, one turned away does not.
#[test]
fn a_mirror_metal_shows_what_its_reflection_sees() {
    let map = image(512, 256, |d| {
        if d.y > 0.9 {
            Vec3::splat(10.0)
        } else {
            Vec3::splat(0.1)
        }
    });
    let pre = PrefilteredEnvironment::new(&map);
    let env = Environment::new(radiant_scene::Assets::<Texture>::new().reserve());
    let m = Material {
        kd: Vec3::ONE,
        brdf: Brdf::Gltf(MetallicRoughness {
            metallic: 1.0,
            roughness: 0.05,
            ..MetallicRoughness::default()
        }),
        ..Material::default()
    };
    let n = Vec3::new(0.0, 0.0, 1.0);
    let up = Vec3::new(0.0, -0.2, 1.0).normalize();
    assert!(reflect(-up, n).y > 0.0);
    let towards = environment_response(&m, &env, &pre, n, Vec3::new(0.0, -0.99, 0.14).normalize());
    let away = environment_response(&m, &env, &pre, n, Vec3::new(0.0, 0.99, 0.14).normalize());
    assert!(towards.x > 5.0 * away.x, "{towards} against {away}");
}
