//! The environment as the tracers see it: its radiance by direction, and for the path
//! tracer's next-event estimation a distribution over directions in proportion to it.
//!
//! The distribution is piecewise constant over the image's texels, each weighted by its
//! luminance times `sin θ` (a texel's solid angle is `(2π/W)(π/H) sin θ`), sampled as a
//! marginal over rows and a conditional over each row's columns (pbrt's `Distribution2D`).
//! A direction's density is that of its texel over the Jacobian `2π² sin θ`. The radiance
//! itself is read bilinearly, as Mitsuba reads it; the density need not follow it exactly,
//! since multiple importance sampling weighs each estimate by the densities it actually has.

use std::f32::consts::PI;
use std::sync::{Arc, OnceLock};

use glam::{Vec2, Vec3};
use radiant_scene::Texture;
use radiant_scene::environment::{Environment, direction_to_uv, mean_radiance, uv_to_direction};
use radiant_shading::{Bsdf, PrefilteredEnvironment, luminance};

use crate::integrator::Tally;
use crate::ray::{ErrPoint, spawn_ray};
use crate::sampling::{Sampler, power_heuristic};
use crate::scene::TraceScene;

/// An environment ready for tracing.
#[derive(Debug)]
pub struct TracedEnvironment {
    /// The component.
    pub environment: Environment,
    /// Its image.
    pub map: Arc<Texture>,
    /// Each texel's weight, row by row.
    weights: Vec<f32>,
    /// Per row, the cumulative weights of its columns (`width + 1` each, from 0).
    rows: Vec<f64>,
    /// The cumulative weights of the rows (`height + 1`, from 0).
    marginal: Vec<f64>,
    /// The mean radiance over the sphere of directions (solid-angle weighted), times the
    /// intensity: what a pass that cannot read the image answers with, as a constant
    /// environment.
    pub mean: Vec3,
    /// The image prefiltered for the split sum (Whitted's non-mirror surfaces), made on
    /// first use.
    prefiltered: OnceLock<Arc<PrefilteredEnvironment>>,
}

impl TracedEnvironment {
    /// The distribution of `map` for `environment`.
    pub fn new(environment: Environment, map: Arc<Texture>) -> Self {
        let (w, h) = (map.width as usize, map.height as usize);
        let mut weights = Vec::with_capacity(w * h);
        let mut rows = Vec::with_capacity(h * (w + 1));
        let mut marginal = Vec::with_capacity(h + 1);
        marginal.push(0.0f64);
        // The radiance is read bilinearly, so a texel's cell also shows its neighbours' light:
        // its weight is the brightest of the 3 × 3 texels around it, so that no cell's
        // density is far below the radiance read in it (a small bright sun would otherwise
        // bleed into dim cells and be found there at a tiny density: fireflies).
        let lum = |x: i64, y: i64| {
            let x = x.rem_euclid(w as i64) as u32;
            let y = y.clamp(0, h as i64 - 1) as u32;
            let t = map.texel(x, y);
            let l = Vec3::new(t[0], t[1], t[2]);
            if l.is_finite() {
                luminance(l.max(Vec3::ZERO))
            } else {
                0.0
            }
        };
        for y in 0..h {
            let sin = ((y as f32 + 0.5) / h as f32 * PI).sin();
            let mut sum = 0.0f64;
            rows.push(0.0);
            for x in 0..w {
                let (xi, yi) = (x as i64, y as i64);
                let mut brightest = 0.0f32;
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        brightest = brightest.max(lum(xi + dx, yi + dy));
                    }
                }
                let f = brightest * sin;
                weights.push(f);
                sum += f as f64;
                rows.push(sum);
            }
            let last = *marginal.last().unwrap_or(&0.0);
            marginal.push(last + sum);
        }
        let mean = mean_radiance(&map) * environment.intensity;
        Self {
            environment,
            map,
            weights,
            rows,
            marginal,
            mean,
            prefiltered: OnceLock::new(),
        }
    }

    /// The image prefiltered for the split sum ([`radiant_shading::prefiltered`], shared with
    /// the raster passes), made the first time a pass asks.
    pub fn prefiltered(&self) -> &PrefilteredEnvironment {
        self.prefiltered
            .get_or_init(|| radiant_shading::prefiltered(&self.map, |_, _| {}))
    }

    /// The radiance arriving from direction `d`.
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        self.environment.radiance(&self.map, d)
    }

    fn total(&self) -> f64 {
        *self.marginal.last().unwrap_or(&0.0)
    }

    /// A direction drawn from two uniform numbers in proportion to the image's luminance,
    /// and its density over solid angle; `None` for an image with no light.
    pub fn sample(&self, u: [f32; 2]) -> Option<(Vec3, f32)> {
        let total = self.total();
        let (w, h) = (self.map.width as usize, self.map.height as usize);
        if total.is_nan() || total <= 0.0 || w == 0 || h == 0 {
            return None;
        }
        // The row, then the column within it, each with the offset within the texel.
        let pick = |cdf: &[f64], target: f64| -> (usize, f64) {
            let i = cdf
                .partition_point(|&c| c <= target)
                .clamp(1, cdf.len() - 1)
                - 1;
            let span = cdf[i + 1] - cdf[i];
            let within = if span > 0.0 {
                (target - cdf[i]) / span
            } else {
                0.5
            };
            (i, within.clamp(0.0, 1.0 - 1e-7))
        };
        let (y, dy) = pick(&self.marginal, u[1] as f64 * total);
        let row = &self.rows[y * (w + 1)..(y + 1) * (w + 1)];
        let (x, dx) = pick(row, u[0] as f64 * row[w]);
        let uv = Vec2::new(
            ((x as f64 + dx) / w as f64) as f32,
            ((y as f64 + dy) / h as f64) as f32,
        );
        let d = self.environment.to_world(uv_to_direction(uv));
        let pdf = self.density(x, y, uv.y);
        (pdf > 0.0).then_some((d, pdf))
    }

    /// Next-event estimation of the image at a surface point: one direction drawn from the
    /// distribution, weighted against BSDF sampling by the power heuristic, and its shadow
    /// ray to infinity.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn direct(
        &self,
        scene: &TraceScene,
        bsdf: &Bsdf<'_>,
        p: &ErrPoint,
        (n_geo, n_sh): (Vec3, Vec3),
        wo: Vec3,
        rng: &mut impl Sampler,
        tally: &mut Tally<'_>,
    ) -> Vec3 {
        let Some((wi, pdf)) = self.sample(rng.next_2d()) else {
            return Vec3::ZERO;
        };
        let cos_s = n_sh.dot(wi);
        if cos_s <= 0.0 || n_geo.dot(wi) <= 0.0 {
            return Vec3::ZERO;
        }
        let f = bsdf.f(wo, wi) * cos_s;
        if f.max_element() <= 0.0 {
            return Vec3::ZERO;
        }
        tally.rays.shadow += 1;
        let v = scene.transmittance(&spawn_ray(p, n_geo, wi));
        if v <= 0.0 {
            return Vec3::ZERO;
        }
        let w = power_heuristic(pdf, bsdf.pdf(wo, wi));
        f * self.radiance(wi) * (w * v / pdf)
    }

    /// The density over solid angle with which [`sample`](Self::sample) draws direction `d`.
    pub fn pdf(&self, d: Vec3) -> f32 {
        let total = self.total();
        let (w, h) = (self.map.width as usize, self.map.height as usize);
        if total.is_nan() || total <= 0.0 || w == 0 || h == 0 {
            return 0.0;
        }
        let uv = direction_to_uv(self.environment.to_map(d));
        let x = ((uv.x * w as f32) as usize).min(w - 1);
        let y = ((uv.y * h as f32) as usize).min(h - 1);
        self.density(x, y, uv.y)
    }

    /// Texel (x, y)'s density over the image, over the Jacobian at v.
    fn density(&self, x: usize, y: usize, v: f32) -> f32 {
        let (w, h) = (self.map.width as f64, self.map.height as f64);
        let sin = (v * PI).sin();
        if sin <= 0.0 {
            return 0.0;
        }
        let f = self.weights[y * self.map.width as usize + x] as f64;
        // The texel's probability over its area in the unit square, then per steradian.
        let p_uv = f / self.total() * w * h;
        (p_uv / (2.0 * (PI as f64) * (PI as f64) * sin as f64)) as f32
    }
}
