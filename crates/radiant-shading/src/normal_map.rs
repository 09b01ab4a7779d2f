//! Normal mapping: glTF's tangent-space normal maps, applied to a shading normal.

use glam::{Vec3, Vec4};

/// The shading normal `n` (unit) perturbed by a tangent-space normal-map texel, glTF's
/// convention: the texel's red, green and blue encode the normal's x (along the tangent), y
/// (along the bitangent `n × t · w`) and z (along `n`) as `2·c − 1`; `scale` multiplies x and
/// y. The tangent (xyz, handedness in w) is made orthogonal to `n` first.
///
/// Without a usable tangent (zero, parallel to `n`, or not finite) the map cannot be
/// oriented, and `n` is returned unchanged; so is `n` where the mapped normal degenerates.
/// The WGSL twin is `rd_normal_mapped`.
///
/// # Example
///
/// ```
/// use glam::{Vec3, Vec4};
/// use radiant_shading::normal_mapped;
///
/// // The flat texel (0.5, 0.5, 1) keeps the normal.
/// let n = normal_mapped(Vec3::Z, Vec4::new(1.0, 0.0, 0.0, 1.0), [0.5, 0.5, 1.0, 1.0], 1.0);
/// assert!((n - Vec3::Z).length() < 1e-6);
/// // A texel leaning along +x leans the normal towards the tangent.
/// let n = normal_mapped(Vec3::Z, Vec4::new(1.0, 0.0, 0.0, 1.0), [1.0, 0.5, 0.5, 1.0], 1.0);
/// assert!((n - Vec3::new(1.0, 0.0, 0.0)).length() < 1e-6);
/// ```
pub fn normal_mapped(n: Vec3, tangent: Vec4, texel: [f32; 4], scale: f32) -> Vec3 {
    let given = tangent.truncate();
    let t = given - n * n.dot(given);
    if !t.is_finite() || t.length_squared() <= 1e-8 * given.length_squared() {
        return n;
    }
    let t = t.normalize();
    let sign = if tangent.w < 0.0 { -1.0 } else { 1.0 };
    let b = n.cross(t) * sign;
    let local = Vec3::new(
        (2.0 * texel[0] - 1.0) * scale,
        (2.0 * texel[1] - 1.0) * scale,
        2.0 * texel[2] - 1.0,
    );
    let mapped = t * local.x + b * local.y + n * local.z;
    let len2 = mapped.length_squared();
    if len2 > 0.0 && len2.is_finite() {
        mapped / len2.sqrt()
    } else {
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bitangent_follows_the_handedness() {
        let texel = [0.5, 1.0, 0.5, 1.0];
        let right = normal_mapped(Vec3::Z, Vec4::new(1.0, 0.0, 0.0, 1.0), texel, 1.0);
        let left = normal_mapped(Vec3::Z, Vec4::new(1.0, 0.0, 0.0, -1.0), texel, 1.0);
        assert!((right - Vec3::Y).length() < 1e-6, "{right}");
        assert!((left + Vec3::Y).length() < 1e-6, "{left}");
    }

    #[test]
    fn scale_zero_flattens_and_a_missing_tangent_keeps_the_normal() {
        let n = Vec3::new(0.0, 0.6, 0.8);
        let texel = [0.9, 0.2, 0.7, 1.0];
        let flat = normal_mapped(n, Vec4::new(1.0, 0.0, 0.0, 1.0), texel, 0.0);
        assert!((flat - n).length() < 1e-6);
        assert_eq!(normal_mapped(n, Vec4::ZERO, texel, 1.0), n);
        assert_eq!(normal_mapped(n, n.extend(1.0), texel, 1.0), n);
        assert_eq!(normal_mapped(n, Vec4::splat(f32::NAN), texel, 1.0), n);
        // A texel that encodes the zero vector degenerates: the normal is kept.
        assert_eq!(
            normal_mapped(n, Vec4::new(1.0, 0.0, 0.0, 1.0), [0.5; 4], 1.0),
            n
        );
    }

    #[test]
    fn the_mapped_normal_is_unit_and_the_tangent_is_orthogonalised() {
        // A tangent with a component along n gives the same result as its projection.
        let n = Vec3::Z;
        let texel = [0.8, 0.3, 0.9, 1.0];
        let a = normal_mapped(n, Vec4::new(1.0, 0.0, 0.7, 1.0), texel, 1.3);
        let b = normal_mapped(n, Vec4::new(2.0, 0.0, 0.0, 1.0), texel, 1.3);
        assert!((a - b).length() < 1e-6);
        assert!((a.length() - 1.0).abs() < 1e-6);
    }
}
