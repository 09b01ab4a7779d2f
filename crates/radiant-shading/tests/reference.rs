//! radiant-shading against an independent f64 evaluation, with property tests over hostile
//! inputs, and the energy of the normalised lobes by numerical integration.

use std::f64::consts::PI;

use glam::{DVec3, Vec3};
use proptest::prelude::*;
use radiant_scene::{
    Empirical, Falloff, LightSet, Material, Normalization, PointLight, SpotLight, WorldLight,
};
use radiant_shading::{Lobe, Surface, shade};

// ---------------------------------------------------------------------------------------------
// The f64 reference: written from the design's formulas, sharing no code with the crate.
// ---------------------------------------------------------------------------------------------

fn d3(v: Vec3) -> DVec3 {
    v.as_dvec3()
}

fn pow0(x: f64, e: f64) -> f64 {
    if e == 0.0 {
        1.0
    } else if x <= 0.0 {
        0.0
    } else {
        x.powf(e)
    }
}

/// Reference radiance, and whether the configuration sits within `margin` of a discontinuity
/// (a spot-cone edge, the horizon), where f32 and f64 may legitimately land on different sides.
fn reference(s: &Surface, eye: Vec3, m: &Material, lobe: Lobe, lights: &LightSet) -> (DVec3, bool) {
    let margin = 1e-4;
    let mut near_edge = false;
    let p = d3(s.position);
    let n = d3(s.normal).normalize_or_zero();
    let v = (d3(eye) - p).normalize_or_zero();
    let params = m.empirical_params().expect("an empirical material");
    let e = (params.shininess as f64).max(0.0);
    let mut out = d3(m.emission) + d3(m.ka) * d3(lights.ambient);
    if n == DVec3::ZERO {
        return (out, false);
    }
    for light in &lights.lights {
        let (l, irr) = match *light {
            WorldLight::Directional {
                direction,
                irradiance,
            } => (-d3(direction).normalize(), d3(irradiance)),
            WorldLight::Point { position, light } => {
                let (l, d) = to_light(d3(position), p);
                (
                    l,
                    d3(light.intensity) * atten(light.falloff, light.range, d),
                )
            }
            WorldLight::Spot {
                position,
                axis,
                light,
            } => {
                let (l, d) = to_light(d3(position), p);
                let cos_t = (-l).dot(d3(axis));
                let alpha = (light.angle as f64).clamp(0.0, PI);
                let cos_a = alpha.cos();
                if (cos_t - cos_a).abs() < margin {
                    near_edge = true;
                }
                let mut f = if cos_t < cos_a {
                    0.0
                } else {
                    pow0(cos_t, light.exponent as f64)
                };
                let w = (light.soft_edge as f64).clamp(0.0, alpha);
                if w > 0.0 && f > 0.0 {
                    let t =
                        ((cos_t - cos_a) / ((alpha - w).cos() - cos_a).max(1e-6)).clamp(0.0, 1.0);
                    f *= t * t;
                }
                (
                    l,
                    d3(light.intensity) * atten(light.falloff, light.range, d) * f,
                )
            }
        };
        let cos_l = n.dot(l);
        if cos_l.abs() < margin {
            near_edge = true;
        }
        if cos_l <= 0.0 {
            continue;
        }
        let lobe_cos = match lobe {
            Lobe::Phong => (2.0 * n.dot(l) * n - l).dot(v),
            Lobe::BlinnPhong => n.dot((l + v).normalize_or_zero()),
        };
        if lobe_cos.abs() < margin && e > 0.0 {
            near_edge = true;
        }
        let lp = pow0(lobe_cos, e);
        out += match params.normalization {
            Normalization::Classic => irr * (d3(m.kd) * cos_l + d3(params.ks) * lp),
            Normalization::Normalized => {
                let norm = match lobe {
                    Lobe::Phong => (e + 2.0) / (2.0 * PI),
                    Lobe::BlinnPhong => {
                        (e + 2.0) * (e + 4.0) / (8.0 * PI * (2f64.powf(-e / 2.0) + e))
                    }
                };
                (d3(m.kd) / PI + d3(params.ks) * norm * lp) * irr * cos_l
            }
        };
    }
    (out, near_edge)
}

fn to_light(light: DVec3, p: DVec3) -> (DVec3, f64) {
    let to = light - p;
    let d = to.length();
    (if d > 0.0 { to / d } else { DVec3::Y }, d)
}

fn atten(f: Falloff, range: Option<f32>, d: f64) -> f64 {
    let d = d.max(1e-4);
    let base = match f {
        Falloff::InverseSquare => 1.0 / (d * d),
        Falloff::Inverse => 1.0 / d,
        Falloff::Polynomial { c, l, q } => {
            1.0 / (c as f64 + l as f64 * d + q as f64 * d * d).max(1e-8)
        }
    };
    let window = match range {
        None => 1.0,
        Some(r) if r > 0.0 => {
            let x = d / r as f64;
            (1.0 - x.powi(4)).clamp(0.0, 1.0).powi(2)
        }
        Some(_) => 0.0,
    };
    base * window
}

// ---------------------------------------------------------------------------------------------
// Strategies: finite but hostile inputs.
// ---------------------------------------------------------------------------------------------

fn vec3(range: f32) -> impl Strategy<Value = Vec3> {
    (-range..range, -range..range, -range..range).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn colour() -> impl Strategy<Value = Vec3> {
    (0f32..1.0, 0f32..1.0, 0f32..1.0).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn shininess() -> impl Strategy<Value = f32> {
    prop_oneof![
        Just(0.0f32),
        0f32..10.0,
        10f32..1000.0,
        1000f32..=10_000.0,
        Just(10_000.0)
    ]
}

fn falloff() -> impl Strategy<Value = Falloff> {
    prop_oneof![
        Just(Falloff::InverseSquare),
        Just(Falloff::Inverse),
        (0f32..2.0, 0f32..2.0, 0f32..2.0).prop_map(|(c, l, q)| Falloff::Polynomial { c, l, q }),
    ]
}

fn light(near: Vec3) -> impl Strategy<Value = WorldLight> {
    let offset = prop_oneof![vec3(10.0), vec3(1e-3), Just(Vec3::ZERO)];
    prop_oneof![
        (
            offset.clone(),
            0f32..1e4,
            falloff(),
            proptest::option::of(0f32..20.0)
        )
            .prop_map(move |(o, i, f, range)| WorldLight::Point {
                position: near + o,
                light: PointLight {
                    intensity: Vec3::splat(i),
                    falloff: f,
                    range
                },
            }),
        (
            offset,
            vec3(1.0),
            0f32..1e4,
            0f32..=std::f32::consts::PI,
            shininess(),
            0f32..1.0
        )
            .prop_map(
                move |(o, axis, i, angle, exponent, soft)| WorldLight::Spot {
                    position: near + o,
                    axis: axis.normalize_or(Vec3::NEG_Y),
                    light: SpotLight {
                        soft_edge: soft * angle,
                        ..SpotLight::new(i, angle, exponent)
                    },
                }
            ),
        (vec3(1.0), colour()).prop_map(|(d, e)| WorldLight::Directional {
            direction: d.normalize_or(Vec3::NEG_Y),
            irradiance: e * 10.0,
        }),
    ]
}

fn material() -> impl Strategy<Value = Material> {
    (colour(), colour(), colour(), shininess(), any::<bool>()).prop_map(
        |(ka, kd, ks, e, classic)| Material {
            ka,
            ..Material::empirical(
                kd,
                Empirical {
                    ks,
                    shininess: e,
                    normalization: if classic {
                        Normalization::Classic
                    } else {
                        Normalization::Normalized
                    },
                    ..Empirical::default()
                },
            )
        },
    )
}

/// A surface point with a normal that may be zero-length or grazing, a light set and an eye.
fn scene() -> impl Strategy<Value = (Surface, Vec3, Material, Lobe, LightSet)> {
    (
        vec3(100.0),
        prop_oneof![
            vec3(1.0),
            Just(Vec3::ZERO),
            Just(Vec3::new(1e-20, 0.0, 0.0))
        ],
    )
        .prop_flat_map(|(p, n)| {
            (
                Just(Surface {
                    position: p,
                    normal: n,
                }),
                prop_oneof![vec3(50.0).prop_map(move |e| p + e), Just(p)],
                material(),
                prop_oneof![Just(Lobe::Phong), Just(Lobe::BlinnPhong)],
                (colour(), proptest::collection::vec(light(p), 0..4)).prop_map(
                    |(ambient, lights)| LightSet {
                        ambient,
                        lights,
                        ..Default::default()
                    },
                ),
            )
        })
}

/// The seed of the random cases: fixed, so that every run (CI's included) tests the same
/// cases and a failure reproduces, unless `PROPTEST_RNG_SEED` asks for others.
fn seed() -> proptest::test_runner::RngSeed {
    use proptest::test_runner::RngSeed;
    match ProptestConfig::default().rng_seed {
        RngSeed::Random => RngSeed::Fixed(0x5ead_e125),
        chosen => chosen,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4000, rng_seed: seed(), ..ProptestConfig::default() })]

    /// Finite, non-negative radiance for any finite input, including d → 0, grazing angles,
    /// zero-length vectors and e up to 10 000.
    #[test]
    fn shade_is_finite_and_non_negative((s, eye, m, lobe, lights) in scene()) {
        let l = shade(&s, eye, &m.with_lobe(lobe), &lights);
        prop_assert!(l.is_finite() && l.min_element() >= 0.0, "shade returned {l}");
    }

    /// f32 agrees with f64 to a relative tolerance of `2e-4 + 5e-7·e` (the lobe's power
    /// amplifies the relative error of its cosine e-fold), plus an absolute floor of 1e-6 of
    /// the scene's brightest term, except within 1e-4 of a discontinuity.
    #[test]
    fn f32_agrees_with_f64((s, eye, m, lobe, lights) in scene()) {
        let got = shade(&s, eye, &m.with_lobe(lobe), &lights).as_dvec3();
        let (want, near_edge) = reference(&s, eye, &m, lobe, &lights);
        prop_assume!(!near_edge);
        prop_assume!(want.is_finite() && want.max_element() < 1e30);
        let rel = 2e-4 + 5e-7 * m.empirical_params().map_or(0.0, |p| p.shininess) as f64;
        let floor = 1e-6 * want.max_element();
        for c in 0..3 {
            let tol = rel * want[c] + floor + 1e-30;
            prop_assert!(
                (got[c] - want[c]).abs() <= tol,
                "channel {c}: expected {}, got {}, |diff| {:e} > tolerance {:e}",
                want[c], got[c], (got[c] - want[c]).abs(), tol
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Energy: the directional albedo of each normalised specular lobe, ∫ f·cos θ dω, by quadrature.
// ---------------------------------------------------------------------------------------------

/// Albedo for light from polar angle `theta_i` with kd = 0, ks = 1. The integral is taken in
/// coordinates around the lobe's axis with the substitution t = cos^(e+1) α, which makes the
/// integrand smooth however sharp the lobe is.
fn albedo(lobe: Lobe, e: f32, theta_i: f64) -> f64 {
    let n = DVec3::Z;
    let l = DVec3::new(theta_i.sin(), 0.0, theta_i.cos());
    let (nt, np) = (1500, 360);
    let e64 = e as f64;
    let mut sum = 0.0;
    for i in 0..nt {
        let t = (i as f64 + 0.5) / nt as f64;
        let u = t.powf(1.0 / (e64 + 1.0)); // cos α
        let s = (1.0 - u * u).max(0.0).sqrt();
        for j in 0..np {
            let phi = (j as f64 + 0.5) / np as f64 * 2.0 * PI;
            // A unit vector at angle α from the lobe axis `a`.
            let around = |a: DVec3| {
                let (b1, b2) = a.any_orthonormal_pair();
                (a * u + (b1 * phi.cos() + b2 * phi.sin()) * s).normalize()
            };
            // g = (integrand / cos^e α) · (dω / dΩ_axis), so the lobe power is not evaluated.
            let g = match lobe {
                Lobe::Phong => {
                    let v = around(2.0 * n.dot(l) * n - l);
                    let cos_v = v.dot(n);
                    if cos_v <= 0.0 { 0.0 } else { cos_v }
                }
                Lobe::BlinnPhong => {
                    // Integrate over v through the half vector h: dω_v = 4 (v·h) dω_h.
                    let h = around(n);
                    let vh = l.dot(h);
                    let v = 2.0 * vh * h - l;
                    if v.dot(n) <= 0.0 || vh <= 0.0 {
                        0.0
                    } else {
                        v.dot(n) * 4.0 * vh
                    }
                }
            };
            sum += g;
        }
    }
    let norm = match lobe {
        Lobe::Phong => radiant_shading::phong_normalization(e) as f64,
        Lobe::BlinnPhong => radiant_shading::blinn_normalization(e) as f64,
    };
    // ∫ cos^e α · g · dcos α dφ = 1/(e+1) ∫ g dt dφ.
    norm * sum / (nt * np) as f64 * 2.0 * PI / (e64 + 1.0)
}

#[test]
fn normalised_lobes_conserve_energy() {
    let mut worst = (0.0f64, Lobe::Phong, 0.0f32, 0.0f64);
    for lobe in [Lobe::Phong, Lobe::BlinnPhong] {
        for e in [0.0f32, 1.0, 2.0, 5.0, 10.0, 50.0, 100.0, 1000.0, 10_000.0] {
            for deg in [0.0f64, 30.0, 60.0, 85.0] {
                let a = albedo(lobe, e, deg.to_radians());
                assert!(
                    a <= 1.0 + 1e-3,
                    "{lobe:?} e = {e}, θi = {deg}°: albedo {a} > 1 + tolerance 1e-3"
                );
                if deg == 0.0 {
                    assert!(
                        (a - 1.0).abs() <= 1e-3,
                        "{lobe:?} e = {e} at normal incidence: expected 1, got {a}, tolerance 1e-3"
                    );
                }
                if a > worst.0 {
                    worst = (a, lobe, e, deg);
                }
            }
        }
    }
    println!(
        "largest albedo: {:.6} ({:?}, e = {}, θi = {}°)",
        worst.0, worst.1, worst.2, worst.3
    );
}
