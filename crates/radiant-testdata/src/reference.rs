//! Known answers written from the specifications, in f64, sharing no code with the engine,
//! for the tests of every pass to compare with.

use std::f64::consts::PI;

/// A vector of three f64s.
pub type V3 = [f64; 3];

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn unit(a: V3) -> V3 {
    let l = dot(a, a).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}

/// The glTF 2.0 metallic-roughness BRDF as the specification's appendix B writes it, without
/// extensions (`ior` 1.5): `mix(dielectric, metal, metallic)`, `α = roughness²`, GGX `D`,
/// the height-correlated Smith `V`, Schlick's Fresnel with `f0 = 0.04` for the dielectric and
/// the base colour for the metal. `n`, `l`, `v` are unit; zero unless both `n·l` and `n·v`
/// are positive.
pub fn gltf_brdf(base: V3, metallic: f64, roughness: f64, n: V3, l: V3, v: V3) -> V3 {
    let (nl, nv) = (dot(n, l), dot(n, v));
    if nl <= 0.0 || nv <= 0.0 {
        return [0.0; 3];
    }
    let h = unit([l[0] + v[0], l[1] + v[1], l[2] + v[2]]);
    let (nh, vh) = (dot(n, h), dot(v, h));
    let a = roughness * roughness;
    let a2 = a * a;
    let d = a2 / (PI * (nh * nh * (a2 - 1.0) + 1.0).powi(2));
    let vis =
        0.5 / (nl * (nv * nv * (1.0 - a2) + a2).sqrt() + nv * (nl * nl * (1.0 - a2) + a2).sqrt());
    let spec = vis * d;
    let schlick = (1.0 - vh.abs()).powi(5);
    let fr = 0.04 + 0.96 * schlick;
    let mut out = [0.0; 3];
    for (o, b) in out.iter_mut().zip(base) {
        let dielectric = (1.0 - fr) * b / PI + fr * spec;
        let metal = (b + (1.0 - b) * schlick) * spec;
        *o = dielectric * (1.0 - metallic) + metal * metallic;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rough_dielectric_seen_and_lit_along_the_normal() {
        // n = l = v: h = n, D = 1/(π α²), V = 1/(4α) … at roughness 1, α = 1: D = 1/π,
        // V = 1/4, F = 0.04: f = 0.96·b/π + 0.04/(4π).
        let z = [0.0, 0.0, 1.0];
        let f = gltf_brdf([0.5; 3], 0.0, 1.0, z, z, z);
        let want = 0.96 * 0.5 / PI + 0.04 / (4.0 * PI);
        assert!((f[0] - want).abs() < 1e-12, "{} vs {want}", f[0]);
    }
}
