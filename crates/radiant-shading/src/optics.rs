//! Reflection, refraction and Fresnel.

use glam::Vec3;

/// Mirrors incident direction `i` (pointing *towards* the surface) about unit normal `n`:
/// `i − 2(n·i)n`.
pub fn reflect(i: Vec3, n: Vec3) -> Vec3 {
    i - 2.0 * n.dot(i) * n
}

/// Refracts incident direction `i` (unit, pointing towards the surface) through a surface with
/// unit normal `n` (on the side `i` comes from, so `n·i < 0`), with `eta = η_incident /
/// η_transmitted`. Snell's law: `η₁ sin θ₁ = η₂ sin θ₂`.
///
/// Returns `None` on total internal reflection.
pub fn refract(i: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let cos_i = -n.dot(i);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t > 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some(eta * i + (eta * cos_i - cos_t) * n)
}

/// Schlick's approximation of Fresnel reflectance: `F₀ + (1 − F₀)(1 − cos θ)⁵`.
pub fn fresnel_schlick(cos_theta: f32, f0: f32) -> f32 {
    let m = (1.0 - cos_theta.clamp(0.0, 1.0)).powi(5);
    f0 + (1.0 - f0) * m
}

/// `F₀ = ((η₁ − η₂)/(η₁ + η₂))²` for Schlick's approximation, from the relative index
/// `eta = η₂/η₁`.
pub fn schlick_f0(eta: f32) -> f32 {
    let r = (eta - 1.0) / (eta + 1.0);
    r * r
}

/// The exact Fresnel reflectance of an unpolarised wave at a dielectric boundary, for
/// `cos_i = cos θᵢ ∈ [0, 1]` and relative index `eta = η_transmitted / η_incident`. Returns 1
/// under total internal reflection.
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    (0.5 * (rs * rs + rp * rp)).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(what: &str, got: f32, want: f32, tol: f32) {
        assert!(
            (got - want).abs() <= tol,
            "{what}: expected {want}, got {got}, tolerance {tol}"
        );
    }

    #[test]
    fn snell_law_holds() {
        let n = Vec3::Y;
        for deg in [0.0f32, 10.0, 30.0, 45.0, 60.0, 80.0, 89.0] {
            let th = deg.to_radians();
            let i = Vec3::new(th.sin(), -th.cos(), 0.0);
            let t = refract(i, n, 1.0 / 1.5).unwrap();
            close("|t|", t.length(), 1.0, 1e-6);
            let sin_t = t.x;
            close(
                &format!("sin θt at {deg}°"),
                1.0 * th.sin(),
                1.5 * sin_t,
                1e-6,
            );
            assert!(t.y < 0.0, "transmitted ray must continue downwards");
        }
    }

    #[test]
    fn total_internal_reflection_at_the_critical_angle() {
        // From glass (1.5) into air: critical angle asin(1/1.5) = 41.81°.
        let crit = (1.0f32 / 1.5).asin();
        let n = Vec3::Y;
        let at = |th: f32| refract(Vec3::new(th.sin(), -th.cos(), 0.0), n, 1.5);
        assert!(
            at(crit - 1e-3).is_some(),
            "just below the critical angle must refract"
        );
        assert!(
            at(crit + 1e-3).is_none(),
            "just above the critical angle must reflect totally"
        );
        let grazing = at(crit - 1e-3).unwrap();
        assert!(
            grazing.y.abs() < 0.1,
            "near the critical angle the ray leaves grazing: {grazing}"
        );
        close(
            "F beyond critical",
            fresnel_dielectric((crit + 1e-3).cos(), 1.0 / 1.5),
            1.0,
            0.0,
        );
    }

    #[test]
    fn fresnel_at_0_and_90_degrees() {
        let f0 = ((1.5f32 - 1.0) / 2.5).powi(2); // 0.04
        close("exact F(0°)", fresnel_dielectric(1.0, 1.5), f0, 1e-6);
        close(
            "Schlick F(0°)",
            fresnel_schlick(1.0, schlick_f0(1.5)),
            f0,
            1e-7,
        );
        close("exact F(90°)", fresnel_dielectric(0.0, 1.5), 1.0, 1e-6);
        close("Schlick F(90°)", fresnel_schlick(0.0, f0), 1.0, 1e-7);
    }

    #[test]
    fn reflect_mirrors() {
        let r = reflect(Vec3::new(1.0, -1.0, 0.0), Vec3::Y);
        assert_eq!(r, Vec3::new(1.0, 1.0, 0.0));
    }
}
