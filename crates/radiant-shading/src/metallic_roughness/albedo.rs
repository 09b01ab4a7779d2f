//! The glTF BRDF's directional albedo under a uniform environment: the split-sum table of
//! image-based lighting ([`AmbientTable`]), which for a uniform environment is exact, and the
//! family's ambient split. See [`ambient`](crate::ambient) for the formulas.

use std::sync::OnceLock;

use glam::Vec3;

use super::{BaseSplit, GltfBrdf, ggx_alpha, sample_visible_normal, smith_g1, smith_v};
use crate::environment::EnvironmentWeights;
use crate::sampling::cosine_hemisphere;

/// Grid points along `μ = n·v` and along `√α`.
pub const AMBIENT_TABLE_SIZE: usize = 32;

/// The smallest `μ` integrated: at the horizon itself the view direction has no visible
/// normals.
const MIN_MU: f32 = 1e-3;

/// `A` and `B` on a grid of `(μ, √α)` and `C` on a grid of `μ`: see the [ambient module](crate::ambient).
#[derive(Clone, Debug, PartialEq)]
pub struct AmbientTable {
    /// `A` then `B` per grid point, row by row (`√α` major, `μ` minor), then `C` per `μ`.
    words: Vec<f32>,
}

/// Where a lookup falls in the grid: the lower index and the weight of the upper one.
fn tap(x: f32) -> (usize, usize, f32) {
    let last = (AMBIENT_TABLE_SIZE - 1) as f32;
    let t = (x.clamp(0.0, 1.0) * last).clamp(0.0, last);
    let i0 = (t.floor() as usize).min(AMBIENT_TABLE_SIZE - 2);
    (i0, i0 + 1, t - i0 as f32)
}

impl AmbientTable {
    /// The table, integrated on first use (0.1 to 0.2 s in a release build) and shared
    /// afterwards.
    pub fn get() -> &'static AmbientTable {
        static TABLE: OnceLock<AmbientTable> = OnceLock::new();
        TABLE.get_or_init(AmbientTable::integrate)
    }

    fn integrate() -> Self {
        let n = AMBIENT_TABLE_SIZE;
        let k = 64;
        let mu_at = |i: usize| (i as f32 / (n - 1) as f32).max(MIN_MU);
        let mut words = vec![0.0f32; 2 * n * n + n];
        for j in 0..n {
            // The grid runs over √α, so its first point is α = MIN_ALPHA's root at most.
            let root_alpha = j as f32 / (n - 1) as f32;
            let alpha = ggx_alpha(root_alpha);
            for i in 0..n {
                let mu = mu_at(i);
                let wo = Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
                let (mut a, mut b) = (0.0f64, 0.0f64);
                for s in 0..k * k {
                    let u = [
                        ((s % k) as f32 + 0.5) / k as f32,
                        ((s / k) as f32 + 0.5) / k as f32,
                    ];
                    let h = sample_visible_normal(wo, alpha, u);
                    let v_h = wo.dot(h);
                    let wi = 2.0 * v_h * h - wo;
                    if wi.z <= 0.0 || v_h <= 0.0 {
                        continue;
                    }
                    // f·cos/pdf for the specular term alone is G₂/G₁(wo).
                    let g2 = smith_v(alpha, wi.z, wo.z) * 4.0 * wi.z * wo.z;
                    let w = (g2 / smith_g1(alpha, wo.z)) as f64;
                    let schlick = ((1.0 - v_h).max(0.0) as f64).powi(5);
                    a += (1.0 - schlick) * w;
                    b += schlick * w;
                }
                let at = 2 * (j * n + i);
                words[at] = (a / (k * k) as f64) as f32;
                words[at + 1] = (b / (k * k) as f64) as f32;
            }
        }
        for i in 0..n {
            let mu = mu_at(i);
            let wo = Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
            let mut c = 0.0f64;
            for s in 0..k * k {
                let wi = cosine_hemisphere(
                    Vec3::Z,
                    ((s % k) as f32 + 0.5) / k as f32,
                    ((s / k) as f32 + 0.5) / k as f32,
                );
                let h = (wi + wo).normalize_or_zero();
                c += ((1.0 - wo.dot(h)).max(0.0) as f64).powi(5);
            }
            words[2 * n * n + i] = (c / (k * k) as f64) as f32;
        }
        Self { words }
    }

    /// The table as the raster passes' storage buffer holds it (`2·32·32 + 32` floats).
    pub fn words(&self) -> &[f32] {
        &self.words
    }

    /// `(A, B, C)` at `μ = n·v` and GGX `α`, interpolated bilinearly in `(μ, √α)`.
    pub fn lookup(&self, mu: f32, alpha: f32) -> (f32, f32, f32) {
        let n = AMBIENT_TABLE_SIZE;
        let (i0, i1, tx) = tap(mu);
        let (j0, j1, ty) = tap(alpha.max(0.0).sqrt());
        let at = |i: usize, j: usize, c: usize| self.words[2 * (j * n + i) + c];
        let bilinear = |c: usize| {
            let lo = at(i0, j0, c) + (at(i1, j0, c) - at(i0, j0, c)) * tx;
            let hi = at(i0, j1, c) + (at(i1, j1, c) - at(i0, j1, c)) * tx;
            lo + (hi - lo) * ty
        };
        let cs = &self.words[2 * n * n..];
        (bilinear(0), bilinear(1), cs[i0] + (cs[i1] - cs[i0]) * tx)
    }
}

impl GltfBrdf {
    /// The ambient response as an affine function of the base colour: the directional albedo
    /// at `μ = n·v` from the [`AmbientTable`], split as [`albedo_split`](Self::albedo_split)
    /// splits it.
    pub fn ambient_split(&self, n: Vec3, v: Vec3) -> BaseSplit {
        let (a, b, c) = AmbientTable::get().lookup(n.dot(v).clamp(0.0, 1.0), self.alpha);
        self.albedo_split(a, b, c)
    }

    /// The weights on an environment image (see [`environment`](crate::environment)): the
    /// [ambient split](Self::ambient_split) parted into the dielectric's Lambert term, on the
    /// irradiance, and the specular lobes (the dielectric's and the metal's), on the map
    /// prefiltered at this roughness: the split sum.
    pub fn environment_weights(&self, n: Vec3, v: Vec3) -> EnvironmentWeights {
        let (a, b, c) = AmbientTable::get().lookup(n.dot(v).clamp(0.0, 1.0), self.alpha);
        let all = self.albedo_split(a, b, c);
        let f0_max = self.f0.max_element();
        let s = self.specular;
        let diffuse = BaseSplit {
            scale: Vec3::splat(
                (1.0 - self.metallic) * ((1.0 - s * f0_max) - s * (1.0 - f0_max) * c),
            ),
            offset: Vec3::ZERO,
        };
        EnvironmentWeights {
            diffuse,
            specular: BaseSplit {
                scale: all.scale - diffuse.scale,
                offset: all.offset,
            },
            roughness: self.alpha.sqrt(),
        }
    }

    /// The directional albedo `∫ f cos dω` for `μ = n·v`, from the [`AmbientTable`].
    pub fn albedo(&self, mu: f32) -> Vec3 {
        let (a, b, c) = AmbientTable::get().lookup(mu, self.alpha);
        self.albedo_from(a, b, c)
    }

    /// The albedo from the table's three values at this material's `μ` and `α`.
    pub fn albedo_from(&self, a: f32, b: f32, c: f32) -> Vec3 {
        self.albedo_split(a, b, c).at(self.base)
    }

    /// [`albedo_from`](Self::albedo_from) as an affine function of the base colour (see
    /// [`BaseSplit`]): `metal = base·A + B`, `dielectric = base·((1 − s·max f0) −
    /// s·(1 − max f0)·C) + s·(f0·A + B)`, mixed by metalness.
    pub fn albedo_split(&self, a: f32, b: f32, c: f32) -> BaseSplit {
        let f0_max = self.f0.max_element();
        let (s, m) = (self.specular, self.metallic);
        BaseSplit {
            scale: Vec3::splat((1.0 - m) * ((1.0 - s * f0_max) - s * (1.0 - f0_max) * c) + m * a),
            offset: (self.f0 * a + Vec3::splat(b)) * ((1.0 - m) * s) + Vec3::splat(m * b),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use radiant_scene::MetallicRoughness;

    /// The albedo by the balance-heuristic quadrature of the BRDF's own tests (cosine and
    /// `D(h) n·h` sampling, not the visible normals the table is integrated with).
    fn brute_albedo(b: &GltfBrdf, mu: f32) -> Vec3 {
        crate::metallic_roughness::tests::albedo(b, Vec3::new((1.0 - mu * mu).sqrt(), 0.0, mu))
    }

    #[test]
    fn the_table_gives_the_albedo() {
        let t0 = std::time::Instant::now();
        let table = AmbientTable::integrate();
        println!("integrating the table took {:?}", t0.elapsed());
        assert_eq!(
            &table,
            AmbientTable::get(),
            "the integration is deterministic"
        );
        let mut worst = 0.0f32;
        for (base, metallic, roughness, specular) in [
            (Vec3::new(1.0, 0.766, 0.336), 1.0, 0.3, 1.0),
            (Vec3::new(0.05, 0.15, 0.8), 0.0, 0.5, 1.0),
            (Vec3::splat(0.6), 0.5, 0.8, 1.0),
            (Vec3::new(0.9, 0.2, 0.4), 0.2, 0.65, 0.5),
            (Vec3::ONE, 0.0, 1.0, 1.0),
        ] {
            let p = MetallicRoughness {
                metallic,
                roughness,
                specular,
                specular_color: Vec3::ONE,
            };
            let b = GltfBrdf::new(base, &p, 1.5);
            for mu in [0.05f32, 0.2, 0.5, 0.8, 1.0] {
                let want = brute_albedo(&b, mu);
                let got = b.albedo(mu);
                let err = ((got - want).abs() / want.max(Vec3::splat(0.02))).max_element();
                worst = worst.max(err);
                assert!(
                    err < 0.01,
                    "base {base} metallic {metallic} roughness {roughness} μ {mu}: table {got}, integral {want}"
                );
            }
        }
        println!("worst relative error of the table's albedo: {worst:.5}");
    }
}
