//! A rectangle of an image's pixels, the one type for the part of a frame that is traced,
//! composited or scissored.

/// A rectangle of pixels, `x0..x1 × y0..y1` (columns, then rows; pixel (0, 0) is the top
/// left). Empty where `x1 ≤ x0` or `y1 ≤ y0`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl Region {
    /// The whole image.
    pub fn full(width: u32, height: u32) -> Self {
        Self {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }

    /// Columns in the region.
    pub fn width(&self) -> u32 {
        self.x1.saturating_sub(self.x0)
    }

    /// Rows in the region.
    pub fn height(&self) -> u32 {
        self.y1.saturating_sub(self.y0)
    }

    /// Pixels in the region.
    pub fn area(&self) -> u64 {
        self.width() as u64 * self.height() as u64
    }

    /// Whether the region lies within a `width × height` image.
    pub fn fits(&self, width: u32, height: u32) -> bool {
        self.x1 <= width && self.y1 <= height
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_measure_and_fit() {
        let r = Region {
            x0: 5,
            y0: 2,
            x1: 8,
            y1: 4,
        };
        assert_eq!((r.width(), r.height(), r.area()), (3, 2, 6));
        assert!(r.fits(8, 6) && !r.fits(7, 6) && !r.fits(8, 3));
        let inverted = Region { x0: 9, ..r };
        assert_eq!((inverted.width(), inverted.area()), (0, 0));
        assert_eq!(Region::full(4, 3).area(), 12);
    }
}
