//! The environment image as a radiosity source: its irradiance on each element side, with
//! visibility, shot as direct light beside the punctual lights.
//!
//! An image is light from every direction, not from a patch, so it cannot shoot as patches
//! do. Each element side gathers it instead, with the path tracer's next-event estimate: `N`
//! directions drawn from the image's luminance distribution (which finds a small sun) and
//! `N` from the cosine (which finds a broad sky), each weighed against the other by the
//! power heuristic, and a shadow ray for each direction that carries light:
//!
//! ```text
//! H/π ≈ 1/N Σᵢ [ w(pₑ, p꜀) L(ωᵢ) V(ωᵢ) cos θᵢ / (π pₑ(ωᵢ)) ]      ωᵢ ~ the image
//!     + 1/N Σⱼ [ w(p꜀, pₑ) L(ωⱼ) V(ωⱼ) ]                           ωⱼ ~ cos θ / π
//! ```
//!
//! The points are Owen-scrambled Sobol points with a stream per element side, so the estimate
//! is the same at any thread count. What the image lights is then reflected by the solve like
//! any other direct light, and an edited image (a new intensity, turn or file) is re-shot as
//! the difference, as an edited lamp is.

use std::f32::consts::PI;

use glam::Vec3;
use radiant_trace::environment::TracedEnvironment;
use radiant_trace::sampling::{Sampler, Sobol, cosine_hemisphere, power_heuristic};

use crate::solver::Visibility;

/// The seed of the gathering's points (any fixed number: it names the point set).
const SEED: u64 = 0x5eed_0e17;

/// An environment image and how many directions each element side gathers it from.
#[derive(Clone, Copy, Debug)]
pub struct EnvironmentSource<'a> {
    /// The image, ready for sampling.
    pub environment: &'a TracedEnvironment,
    /// Directions drawn from the image per element side, and as many from the cosine.
    pub samples: u32,
}

impl EnvironmentSource<'_> {
    /// The image's irradiance / π arriving at `from` on the side facing unit `n`, past what
    /// `vis` says blocks (a shadow ray of length `far` per direction that carries light), and
    /// the number of rays cast. `stream` names the side: each has its own points.
    pub fn irradiance(
        &self,
        from: Vec3,
        n: Vec3,
        stream: u64,
        far: f32,
        vis: &impl Visibility,
    ) -> (Vec3, u64) {
        let env = self.environment;
        if self.samples == 0 || env.mean == Vec3::ZERO {
            return (Vec3::ZERO, 0);
        }
        let mut sum = Vec3::ZERO;
        let mut rays = 0u64;
        let mut arrives = |d: Vec3, weight: f32| -> Vec3 {
            let l = env.radiance(d) * weight;
            if !l.is_finite() || l.max_element() <= 0.0 {
                return Vec3::ZERO;
            }
            rays += 1;
            if vis.visible(from, from + d * far) {
                l
            } else {
                Vec3::ZERO
            }
        };
        for i in 0..self.samples {
            let mut points = Sobol::new(SEED, stream, i);
            if let Some((d, pdf)) = env.sample(points.next_2d()) {
                let cos = n.dot(d);
                if cos > 0.0 {
                    let w = power_heuristic(pdf, cos / PI);
                    sum += arrives(d, w * cos / (PI * pdf));
                }
            }
            let u = points.next_2d();
            let d = cosine_hemisphere(n, u[0], u[1]);
            let cos = n.dot(d);
            if cos > 0.0 {
                sum += arrives(d, power_heuristic(cos / PI, env.pdf(d)));
            }
        }
        (sum / self.samples as f32, rays)
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glam::{Quat, Vec2};
    use radiant_scene::environment::{Environment, image_of, uv_to_direction};
    use radiant_scene::{Assets, Texture};

    use super::*;
    use crate::form_factor::point_to_polygon;
    use crate::solver::Unoccluded;

    fn traced(image: Texture, rotation: f32, intensity: f32) -> TracedEnvironment {
        let map = Assets::<Texture>::new().insert(image.clone());
        let environment = Environment {
            map,
            intensity,
            rotation,
        };
        TracedEnvironment::new(environment, Arc::new(image))
    }

    /// A sky brighter towards +Y, a warm sun of 3° and a blue panel low to one side.
    fn sky(d: Vec3) -> Vec3 {
        let sun = Vec3::new(0.3, 0.8, -0.5).normalize();
        let mut c = Vec3::new(0.3, 0.4, 0.6) * (0.5 + 0.5 * d.y.max(0.0)) + Vec3::splat(0.05);
        if d.dot(sun) > 3f32.to_radians().cos() {
            c += Vec3::new(300.0, 280.0, 250.0);
        }
        if d.x > 0.6 && d.y.abs() < 0.3 {
            c += Vec3::new(0.2, 0.3, 2.0);
        }
        c
    }

    /// The image's irradiance / π by direct summation over its texels (each its solid
    /// angle): the answer the gathering estimates.
    fn summed(env: &TracedEnvironment, n: Vec3) -> Vec3 {
        let (w, h) = (env.map.width, env.map.height);
        let mut sum = Vec3::ZERO;
        for y in 0..h {
            for x in 0..w {
                let uv = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
                let d = env.environment.to_world(uv_to_direction(uv));
                let solid = (2.0 * PI / w as f32) * (PI / h as f32) * (uv.y * PI).sin();
                let t = env.map.texel(x, y);
                sum += Vec3::new(t[0], t[1], t[2])
                    * env.environment.intensity
                    * n.dot(d).max(0.0)
                    * solid;
            }
        }
        sum / PI
    }

    /// What blocks: a one-sided-or-not square, by the ray's crossing of its plane.
    struct Square {
        centre: Vec3,
        u: Vec3,
        v: Vec3,
    }

    impl Square {
        fn corners(&self) -> Vec<Vec3> {
            vec![
                self.centre - self.u - self.v,
                self.centre + self.u - self.v,
                self.centre + self.u + self.v,
                self.centre - self.u + self.v,
            ]
        }
    }

    impl Visibility for Square {
        fn visible(&self, from: Vec3, to: Vec3) -> bool {
            let n = self.u.cross(self.v);
            let d = to - from;
            let denom = n.dot(d);
            if denom.abs() < 1e-12 {
                return true;
            }
            let t = n.dot(self.centre - from) / denom;
            if !(0.0..=1.0).contains(&t) {
                return true;
            }
            let q = from + d * t - self.centre;
            let (a, b) = (
                q.dot(self.u) / self.u.length_squared(),
                q.dot(self.v) / self.v.length_squared(),
            );
            a.abs() > 1.0 || b.abs() > 1.0
        }
    }

    #[test]
    fn a_uniform_image_gives_its_radiance_on_every_side() {
        for (rotation, intensity) in [(0.0, 1.0), (1.3, 2.5)] {
            let env = traced(image_of(64, 32, |_| Vec3::ONE), rotation, intensity);
            let source = EnvironmentSource {
                environment: &env,
                samples: 256,
            };
            for (k, n) in [
                Vec3::Y,
                -Vec3::Y,
                Vec3::X,
                Vec3::new(0.3, -0.5, 0.8).normalize(),
            ]
            .into_iter()
            .enumerate()
            {
                let (h, rays) = source.irradiance(Vec3::ZERO, n, k as u64, 10.0, &Unoccluded);
                let err = (h / intensity - Vec3::ONE).abs().max_element();
                println!("n {n}, turn {rotation}: error {err:.4}");
                assert!(err < 5e-3, "n {n}, turn {rotation}: {h} (error {err})");
                assert!(rays > 64, "{rays} rays");
            }
        }
    }

    /// A sky with a small sun and a coloured panel, against the image summed texel by texel,
    /// for normals all round, the image turned and scaled.
    #[test]
    fn a_sky_with_a_sun_matches_the_image_summed_texel_by_texel() {
        for (rotation, intensity) in [(0.0, 1.0), (2.1, 0.3)] {
            let env = traced(image_of(256, 128, sky), rotation, intensity);
            let source = EnvironmentSource {
                environment: &env,
                samples: 1024,
            };
            let mut worst = 0.0f32;
            for k in 0..24u64 {
                let q = Quat::from_euler(glam::EulerRot::YXZ, k as f32 * 1.1, k as f32 * 0.7, 0.0);
                let n = (q * Vec3::Y).normalize();
                let expected = summed(&env, n);
                let (h, _) = source.irradiance(Vec3::ZERO, n, k, 10.0, &Unoccluded);
                let err = ((h - expected).abs() / expected.max(Vec3::splat(1e-3))).max_element();
                worst = worst.max(err);
                assert!(
                    err < 0.03,
                    "n {n}, turn {rotation}: gathered {h}, summed {expected}"
                );
            }
            println!("turn {rotation}: worst relative error {worst:.4}");
        }
    }

    /// Under a uniform image of radiance 1, a point under a black square sees 1 − F, F the
    /// exact point-to-polygon form factor to the square: at several heights, sizes, offsets
    /// and orientations of the whole configuration.
    #[test]
    fn a_square_overhead_blocks_its_form_factor() {
        let env = traced(image_of(64, 32, |_| Vec3::ONE), 0.0, 1.0);
        let source = EnvironmentSource {
            environment: &env,
            samples: 1024,
        };
        let mut k = 0u64;
        let mut worst = 0.0f32;
        for (height, half, offset) in [(0.5, 0.5, 0.0), (1.0, 0.3, 0.4), (0.2, 2.0, 0.7)] {
            for turn in [
                Quat::IDENTITY,
                Quat::from_rotation_x(2.0),
                Quat::from_euler(glam::EulerRot::ZYX, 0.4, 1.2, -2.5),
            ] {
                let scale = 1.0 + k as f32 * 0.7;
                let at = Vec3::new(0.2, -0.3, 1.1);
                let n = turn * Vec3::Y;
                let square = Square {
                    centre: at + turn * Vec3::new(offset, height, 0.0) * scale,
                    u: turn * Vec3::X * half * scale,
                    v: turn * Vec3::Z * half * scale,
                };
                let blocked = point_to_polygon(at, n, &square.corners()).abs() as f32;
                let (h, _) = source.irradiance(at, n, k, 100.0 * scale, &square);
                let expected = 1.0 - blocked;
                let err = (h - Vec3::splat(expected)).abs().max_element();
                worst = worst.max(err);
                assert!(
                    err < 0.01,
                    "height {height}, half {half}, offset {offset}, turn {turn}: {h}, \
                     expected {expected} (F {blocked})"
                );
                k += 1;
            }
        }
        println!("worst error {worst:.4}");
    }

    #[test]
    fn a_black_image_casts_no_ray() {
        let env = traced(image_of(16, 8, |_| Vec3::ZERO), 0.0, 1.0);
        let source = EnvironmentSource {
            environment: &env,
            samples: 32,
        };
        assert_eq!(
            source.irradiance(Vec3::ZERO, Vec3::Y, 0, 1.0, &Unoccluded),
            (Vec3::ZERO, 0)
        );
    }
}
