//! Irradiance from each light type: falloff, range window and spot cone.

use glam::Vec3;
use radiant_scene::{Falloff, SpotLight, WorldLight};

/// The smallest distance (metres) used in a falloff. Closer points are treated as this far
/// away, so irradiance stays finite as `d → 0`.
pub const MIN_DISTANCE: f32 = 1e-4;

/// The light arriving at a point from one light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Incident {
    /// Unit vector from the point towards the light.
    pub direction: Vec3,
    /// Distance to the light, metres (`f32::INFINITY` for a directional light).
    pub distance: f32,
    /// Irradiance on a surface facing the light, W/m² per channel: `Eᵢ` in the design's
    /// equations. Multiply by `max(0, n·l)` for a tilted surface.
    pub irradiance: Vec3,
}

/// The falloff factor at distance `d`: `1/d²`, `1/d` or `1/(c + l·d + q·d²)`.
///
/// `d` is clamped to at least [`MIN_DISTANCE`] and the polynomial's denominator to at least
/// `1e-8`, so the result is finite and non-negative for any finite, non-negative parameters.
pub fn falloff(falloff: Falloff, d: f32) -> f32 {
    let d = d.max(MIN_DISTANCE);
    match falloff {
        Falloff::InverseSquare => 1.0 / (d * d),
        Falloff::Inverse => 1.0 / d,
        Falloff::Polynomial { c, l, q } => 1.0 / (c + l * d + q * d * d).max(1e-8),
    }
}

/// glTF's smooth range window: `clamp(1 − (d/r)⁴, 0, 1)²`, or 1 with no range.
pub fn range_window(range: Option<f32>, d: f32) -> f32 {
    match range {
        Some(r) if r > 0.0 => {
            let x = d / r;
            let w = (1.0 - x * x * x * x).clamp(0.0, 1.0);
            w * w
        }
        Some(_) => 0.0,
        None => 1.0,
    }
}

/// `x^e` for the cosine lobes, defined everywhere: 1 when `e = 0` (including `0⁰`), and 0 for
/// `x ≤ 0` otherwise. WGSL's `pow` is undefined at these points, so both twins use this.
pub fn safe_pow(x: f32, e: f32) -> f32 {
    if e == 0.0 {
        1.0
    } else if x <= 0.0 {
        0.0
    } else {
        x.powf(e)
    }
}

/// A spot light's angular factor for a direction at angle θ from its axis, given `cos θ`:
/// `cos^e θ` inside the cone (θ ≤ α) and exactly 0 outside, times the soft edge's fade.
///
/// With a soft edge of width `w`, the fade is glTF's: `t²` where `t` ramps linearly in `cos θ`
/// from 0 at `cos α` to 1 at `cos(α − w)`.
pub fn spot_factor(spot: &SpotLight, cos_theta: f32) -> f32 {
    let alpha = spot.angle.clamp(0.0, std::f32::consts::PI);
    let cos_outer = alpha.cos();
    if cos_theta < cos_outer {
        return 0.0;
    }
    let profile = safe_pow(cos_theta, spot.exponent.max(0.0));
    let w = spot.soft_edge.clamp(0.0, alpha);
    if w <= 0.0 {
        return profile;
    }
    let cos_inner = (alpha - w).cos();
    let t = ((cos_theta - cos_outer) / (cos_inner - cos_outer).max(1e-6)).clamp(0.0, 1.0);
    profile * t * t
}

/// The irradiance that `light` delivers at point `p`, or `None` if it delivers none there (the
/// point is outside a spot cone or past a range, or the light is black).
pub fn incident(light: &WorldLight, p: Vec3) -> Option<Incident> {
    let (direction, distance, irradiance) = match *light {
        WorldLight::Point { position, light } => {
            let (dir, d) = toward(position, p)?;
            let a = falloff(light.falloff, d) * range_window(light.range, d);
            (dir, d, light.intensity * a)
        }
        WorldLight::Spot {
            position,
            axis,
            light,
        } => {
            let (dir, d) = toward(position, p)?;
            let cone = spot_factor(&light, (-dir).dot(axis));
            let a = falloff(light.falloff, d) * range_window(light.range, d) * cone;
            (dir, d, light.intensity * a)
        }
        WorldLight::Directional {
            direction,
            irradiance,
        } => {
            let dir = (-direction).normalize_or_zero();
            if dir == Vec3::ZERO {
                return None;
            }
            (dir, f32::INFINITY, irradiance)
        }
    };
    // NaN-safe: a NaN irradiance is treated as no light.
    let lit = irradiance.max_element() > 0.0;
    if !lit {
        return None;
    }
    let irradiance = irradiance.min(Vec3::splat(f32::MAX));
    Some(Incident {
        direction,
        distance,
        irradiance,
    })
}

/// Unit direction and distance from `p` to `light`. At the light's own position the direction
/// is undefined; +Y is used, with the distance clamped by [`falloff`].
fn toward(light: Vec3, p: Vec3) -> Option<(Vec3, f32)> {
    let to = light - p;
    let d = to.length();
    if !d.is_finite() {
        return None;
    }
    let dir = if d > 0.0 { to / d } else { Vec3::Y };
    Some((dir, d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use radiant_scene::PointLight;

    fn close(a: f32, b: f32, tol: f32) {
        assert!(
            (a - b).abs() <= tol,
            "expected {b}, got {a}, |diff| {} > {tol}",
            (a - b).abs()
        );
    }

    #[test]
    fn each_falloff_formula() {
        let d = 2.5f32;
        close(falloff(Falloff::InverseSquare, d), 1.0 / 6.25, 1e-7);
        close(falloff(Falloff::Inverse, d), 0.4, 1e-7);
        let poly = Falloff::Polynomial {
            c: 1.0,
            l: 0.5,
            q: 0.25,
        };
        close(falloff(poly, d), 1.0 / (1.0 + 1.25 + 1.5625), 1e-7);
        // d -> 0 stays finite.
        assert!(falloff(Falloff::InverseSquare, 0.0).is_finite());
        let zero = Falloff::Polynomial {
            c: 0.0,
            l: 0.0,
            q: 1.0,
        };
        assert!(falloff(zero, 0.0).is_finite());
    }

    #[test]
    fn range_window_is_gltf_curve() {
        close(range_window(None, 100.0), 1.0, 0.0);
        close(range_window(Some(10.0), 0.0), 1.0, 0.0);
        close(
            range_window(Some(10.0), 5.0),
            (1.0f32 - 0.0625).powi(2),
            1e-7,
        );
        close(range_window(Some(10.0), 10.0), 0.0, 0.0);
        close(range_window(Some(10.0), 20.0), 0.0, 0.0);
    }

    #[test]
    fn spot_is_zero_outside_and_cos_e_inside() {
        let alpha = 30f32.to_radians();
        let spot = SpotLight::new(1.0, alpha, 8.0);
        for i in 0..=180 {
            let theta = (i as f32).to_radians();
            let got = spot_factor(&spot, theta.cos());
            if theta > alpha + 1e-6 {
                assert_eq!(got, 0.0, "θ = {i}° is outside the {}° cone", 30);
            } else if theta < alpha - 1e-6 {
                close(got, theta.cos().powf(8.0), 1e-6);
            }
        }
        // Uniform 180° cone lights everything, including behind the light.
        let wide = SpotLight::new(1.0, std::f32::consts::PI, 0.0);
        close(spot_factor(&wide, -1.0), 1.0, 0.0);
        // 0° cone: only exactly on the axis.
        let needle = SpotLight::new(1.0, 0.0, 3.0);
        close(spot_factor(&needle, 1.0), 1.0, 0.0);
        assert_eq!(spot_factor(&needle, 0.999_999), 0.0);
    }

    #[test]
    fn soft_edge_fades_smoothly_to_zero_at_the_cone() {
        let mut spot = SpotLight::new(1.0, 30f32.to_radians(), 0.0);
        spot.soft_edge = 10f32.to_radians();
        close(spot_factor(&spot, 15f32.to_radians().cos()), 1.0, 1e-6);
        let mid = spot_factor(&spot, 25f32.to_radians().cos());
        assert!(mid > 0.0 && mid < 1.0, "{mid}");
        close(spot_factor(&spot, 30f32.to_radians().cos()), 0.0, 1e-6);
    }

    #[test]
    fn point_light_irradiance() {
        let light = WorldLight::Point {
            position: Vec3::new(0.0, 2.0, 0.0),
            light: PointLight::new(8.0),
        };
        let inc = incident(&light, Vec3::ZERO).unwrap();
        close(inc.irradiance.x, 2.0, 1e-6);
        close(inc.distance, 2.0, 1e-6);
        assert!((inc.direction - Vec3::Y).length() < 1e-6);
        let at_light = incident(&light, Vec3::new(0.0, 2.0, 0.0)).unwrap();
        assert!(at_light.irradiance.is_finite());
    }
}
