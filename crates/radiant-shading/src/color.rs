//! Colour quantities the passes share.

use glam::Vec3;

/// The luminance of linear Rec. 709 / sRGB colour `c` (the Y of CIE XYZ), unclamped: a
/// negative channel lowers it.
pub fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// [`luminance`], at least 0: a weight for choosing a part in proportion to what it
/// reflects.
pub(crate) fn weight(c: Vec3) -> f32 {
    luminance(c).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_has_unit_luminance_and_green_weighs_most() {
        assert!((luminance(Vec3::ONE) - 1.0).abs() < 1e-6);
        assert!(luminance(Vec3::Y) > luminance(Vec3::X));
        assert!(luminance(Vec3::X) > luminance(Vec3::Z));
        // The dot product it replaced gives the same bits.
        let c = Vec3::new(0.3, 0.77, -0.05);
        assert_eq!(luminance(c), c.dot(Vec3::new(0.2126, 0.7152, 0.0722)));
    }
}
