//! Measured BRDFs (the textbook's third family): an isotropic BRDF tabulated over
//! Rusinkiewicz's half-difference angles, in the layout of the MERL database.
//!
//! A [`MeasuredBrdf`] holds `f` (1/sr, linear RGB) on a grid of `(θh, θd, φd)`: the angle of
//! the half vector from the normal, the angle of the incident direction from the half vector,
//! and the incident direction's azimuth about the half vector, over `[0, π)` because
//! reciprocity makes `φd` and `φd + π` the same. A material refers to one by handle
//! ([`Brdf::Measured`](crate::Brdf::Measured)), as it refers to textures, and renderers
//! follow the handle through [`RenderAssets::measured`](crate::RenderAssets::measured).
//!
//! The grid is MERL's: sample `i` of `n` along `θh` lies at `(i/n)²·π/2` (dense near the
//! specular peak), along `θd` at `(i/n)·π/2`, and along `φd` at `(i/n)·π`. What lies between
//! samples, and how a direction pair maps to the angles, is radiant-shading's business
//! (`radiant_shading::measured`); this module holds the data and reads and writes the file.
//!
//! ## The MERL binary layout
//!
//! Three little-endian `i32`s, the grid's sizes along `θh`, `θd` and `φd` (90, 90 and 180 for
//! the database's files), then `3·n` little-endian `f64`s: all of red, then green, then blue,
//! each `φd` fastest and `θh` slowest. A stored value times the channel's scale
//! ([`MERL_SCALE`]) is `f`; MERL marks samples it did not measure with negative values, which
//! read as 0. [`MeasuredBrdf::from_merl`] reads grids of any size (at least 2 along each
//! angle), [`MeasuredBrdf::to_merl`] writes them back.
//!
//! ```
//! use radiant_scene::MeasuredBrdf;
//!
//! // A Lambertian table of albedo 0.5 on a small grid, written and read back.
//! let table = MeasuredBrdf::from_fn([4, 4, 4], |_, _, _| [0.5 / std::f32::consts::PI; 3]).unwrap();
//! let again = MeasuredBrdf::from_merl(&table.to_merl()).unwrap();
//! assert_eq!(again.dims(), [4, 4, 4]);
//! assert!((again.value(1, 2, 3)[0] - 0.5 / std::f32::consts::PI).abs() < 1e-7);
//! ```

use std::f32::consts::{FRAC_PI_2, PI};
use std::sync::OnceLock;

use glam::Vec3;
use thiserror::Error;

/// What MERL's stored values are multiplied by, per channel, to give `f` in 1/sr.
pub const MERL_SCALE: [f64; 3] = [1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0];

/// The most grid cells a table may have: 4 × a MERL file's, 1.2 GB of `f64` on disk.
pub const MAX_CELLS: usize = 4 * 90 * 90 * 180;

/// A tabulated isotropic BRDF. See the [module docs](self).
#[derive(Clone, Debug)]
pub struct MeasuredBrdf {
    dims: [u32; 3],
    /// `f` per cell, RGB, `φd` fastest.
    values: Vec<[f32; 3]>,
    /// The directional albedo by `cos θo`, filled on first use by whoever integrates it
    /// (radiant-shading): it depends on the table alone.
    albedo: OnceLock<Vec<Vec3>>,
}

impl PartialEq for MeasuredBrdf {
    fn eq(&self, other: &Self) -> bool {
        self.dims == other.dims && self.values == other.values
    }
}

/// Why a table cannot be made or read.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum MeasuredError {
    /// The file ends before its three sizes.
    #[error("the file is {0} bytes long, shorter than its 12-byte header of three sizes")]
    NoHeader(usize),
    /// A size is below 2 (nothing to interpolate between) or the grid is too large.
    #[error(
        "the grid's sizes {dims:?} (θh, θd, φd) must each be at least 2, with at most {MAX_CELLS} cells in all"
    )]
    Dims {
        /// The sizes as written.
        dims: [i64; 3],
    },
    /// The file's length does not match its sizes.
    #[error(
        "a {dims:?} grid needs {expected} bytes (12 + 3 channels × 8 bytes × cells), the file has {got}"
    )]
    Length {
        /// The grid's sizes.
        dims: [u32; 3],
        /// The bytes the sizes call for.
        expected: usize,
        /// The bytes there are.
        got: usize,
    },
    /// A value is NaN or infinite.
    #[error("the value of cell {cell} in channel {channel} is not finite ({value})")]
    NotFinite {
        /// The cell, counting `φd` fastest.
        cell: usize,
        /// 0 red, 1 green, 2 blue.
        channel: usize,
        /// The value.
        value: f64,
    },
}

impl MeasuredBrdf {
    /// A table of `dims` (θh, θd, φd) cells, `f` given per cell in 1/sr, `φd` fastest.
    /// Values that are not finite are refused; negative ones (MERL's "not measured") become 0.
    pub fn new(dims: [u32; 3], values: Vec<[f32; 3]>) -> Result<Self, MeasuredError> {
        let cells = cells(dims.map(i64::from))?;
        if values.len() != cells {
            return Err(MeasuredError::Length {
                dims,
                expected: merl_len(cells),
                got: merl_len(values.len()),
            });
        }
        let mut values = values;
        for (cell, v) in values.iter_mut().enumerate() {
            for (channel, x) in v.iter_mut().enumerate() {
                if !x.is_finite() {
                    return Err(MeasuredError::NotFinite {
                        cell,
                        channel,
                        value: *x as f64,
                    });
                }
                *x = x.max(0.0);
            }
        }
        Ok(Self {
            dims,
            values,
            albedo: OnceLock::new(),
        })
    }

    /// Tabulates `f(θh, θd, φd)` (radians, 1/sr) at the grid's samples.
    pub fn from_fn(
        dims: [u32; 3],
        f: impl Fn(f32, f32, f32) -> [f32; 3],
    ) -> Result<Self, MeasuredError> {
        let cells = cells(dims.map(i64::from))?;
        let mut values = Vec::with_capacity(cells);
        for ih in 0..dims[0] {
            for id in 0..dims[1] {
                for ip in 0..dims[2] {
                    let [th, td, pd] = Self::sample_angles(dims, [ih, id, ip]);
                    values.push(f(th, td, pd));
                }
            }
        }
        Self::new(dims, values)
    }

    /// Reads a table in the MERL binary layout (see the [module docs](self)).
    pub fn from_merl(bytes: &[u8]) -> Result<Self, MeasuredError> {
        let header = bytes
            .get(..12)
            .ok_or(MeasuredError::NoHeader(bytes.len()))?;
        let size = |i: usize| {
            let b: [u8; 4] = header[4 * i..4 * i + 4].try_into().unwrap_or([0; 4]);
            i64::from(i32::from_le_bytes(b))
        };
        let written = [size(0), size(1), size(2)];
        let n = cells(written)?;
        let dims = written.map(|d| d as u32);
        let expected = merl_len(n);
        if bytes.len() != expected {
            return Err(MeasuredError::Length {
                dims,
                expected,
                got: bytes.len(),
            });
        }
        let data = &bytes[12..];
        let mut values = vec![[0.0f32; 3]; n];
        for (channel, scale) in MERL_SCALE.iter().enumerate() {
            let plane = &data[channel * n * 8..(channel + 1) * n * 8];
            for (cell, chunk) in plane.chunks_exact(8).enumerate() {
                let b: [u8; 8] = chunk.try_into().unwrap_or([0; 8]);
                let stored = f64::from_le_bytes(b);
                if !stored.is_finite() {
                    return Err(MeasuredError::NotFinite {
                        cell,
                        channel,
                        value: stored,
                    });
                }
                values[cell][channel] = (stored * scale).max(0.0) as f32;
            }
        }
        Self::new(dims, values)
    }

    /// The table in the MERL binary layout, which [`from_merl`](Self::from_merl) reads back
    /// exactly (values are widened from f32 to f64).
    pub fn to_merl(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(merl_len(self.values.len()));
        for d in self.dims {
            out.extend_from_slice(&(d as i32).to_le_bytes());
        }
        for (channel, scale) in MERL_SCALE.iter().enumerate() {
            for v in &self.values {
                out.extend_from_slice(&(v[channel] as f64 / scale).to_le_bytes());
            }
        }
        out
    }

    /// The grid's sizes along `θh`, `θd` and `φd`.
    pub fn dims(&self) -> [u32; 3] {
        self.dims
    }

    /// `f` at sample `(ih, id, ip)`, indices clamped to the grid.
    pub fn value(&self, ih: u32, id: u32, ip: u32) -> [f32; 3] {
        let [nh, nd, np] = self.dims;
        let (ih, id, ip) = (ih.min(nh - 1), id.min(nd - 1), ip.min(np - 1));
        self.values[((ih * nd + id) * np + ip) as usize]
    }

    /// Every cell's `f`, `φd` fastest, `θh` slowest.
    pub fn values(&self) -> &[[f32; 3]] {
        &self.values
    }

    /// The angles `(θh, θd, φd)` of sample `index` on a grid of `dims`.
    pub fn sample_angles(dims: [u32; 3], index: [u32; 3]) -> [f32; 3] {
        let u = |k: usize| index[k] as f32 / dims[k].max(1) as f32;
        [u(0) * u(0) * FRAC_PI_2, u(1) * FRAC_PI_2, u(2) * PI]
    }

    /// The bytes the table's values take in memory.
    pub fn byte_size(&self) -> usize {
        std::mem::size_of_val(self.values.as_slice())
    }

    /// The directional albedo curve, computed by `integrate` the first time it is asked for
    /// and kept with the table (radiant-shading's `measured::albedo_curve` is the integrator).
    pub fn albedo_or_init(&self, integrate: impl FnOnce(&Self) -> Vec<Vec3>) -> &[Vec3] {
        self.albedo.get_or_init(|| integrate(self))
    }
}

fn cells(dims: [i64; 3]) -> Result<usize, MeasuredError> {
    let ok = dims.iter().all(|&d| (2..=MAX_CELLS as i64).contains(&d));
    let n = dims.iter().try_fold(1i64, |a, &d| a.checked_mul(d));
    match n {
        Some(n) if ok && n <= MAX_CELLS as i64 => Ok(n as usize),
        _ => Err(MeasuredError::Dims { dims }),
    }
}

fn merl_len(cells: usize) -> usize {
    12 + 3 * 8 * cells
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> MeasuredBrdf {
        MeasuredBrdf::from_fn([3, 4, 5], |th, td, pd| [th, td + 0.25, pd * 0.5]).unwrap()
    }

    #[test]
    fn the_merl_layout_round_trips_and_is_channel_planar() {
        let t = sample();
        let bytes = t.to_merl();
        assert_eq!(bytes.len(), 12 + 24 * 60);
        assert_eq!(&bytes[..4], &3i32.to_le_bytes());
        // Green of cell 0 is the first value of the second plane, stored divided by its scale.
        let g0 = f64::from_le_bytes(bytes[12 + 60 * 8..12 + 61 * 8].try_into().unwrap());
        assert!((g0 * MERL_SCALE[1] - 0.25).abs() < 1e-7);
        let back = MeasuredBrdf::from_merl(&bytes).unwrap();
        assert_eq!(back.dims(), [3, 4, 5]);
        for (a, b) in back.values().iter().zip(t.values()) {
            for c in 0..3 {
                assert!((a[c] - b[c]).abs() <= 1e-6 * b[c].abs().max(1.0));
            }
        }
        // Cell (ih, id, ip) = (2, 1, 3) holds the angles of that sample.
        let [th, td, pd] = MeasuredBrdf::sample_angles([3, 4, 5], [2, 1, 3]);
        assert!((th - (2.0f32 / 3.0).powi(2) * FRAC_PI_2).abs() < 1e-6);
        assert_eq!(back.value(2, 1, 3)[0], th);
        assert!((back.value(2, 1, 3)[1] - (td + 0.25)).abs() < 1e-6);
        assert!((back.value(2, 1, 3)[2] - pd * 0.5).abs() < 1e-6);
    }

    #[test]
    fn bad_files_are_refused_with_what_is_wrong() {
        assert_eq!(
            MeasuredBrdf::from_merl(&[1, 2, 3]),
            Err(MeasuredError::NoHeader(3))
        );
        let mut bytes = sample().to_merl();
        bytes.pop();
        assert!(matches!(
            MeasuredBrdf::from_merl(&bytes),
            Err(MeasuredError::Length { expected, got, .. }) if expected == got + 1
        ));
        let mut bytes = sample().to_merl();
        bytes[..4].copy_from_slice(&1i32.to_le_bytes());
        assert!(matches!(
            MeasuredBrdf::from_merl(&bytes),
            Err(MeasuredError::Dims { dims: [1, 4, 5] })
        ));
        bytes[..4].copy_from_slice(&i32::MAX.to_le_bytes());
        assert!(matches!(
            MeasuredBrdf::from_merl(&bytes),
            Err(MeasuredError::Dims { .. })
        ));
        let mut bytes = sample().to_merl();
        bytes[12 + 8 * 7..12 + 8 * 8].copy_from_slice(&f64::NAN.to_le_bytes());
        assert!(matches!(
            MeasuredBrdf::from_merl(&bytes),
            Err(MeasuredError::NotFinite {
                cell: 7,
                channel: 0,
                ..
            })
        ));
        // MERL's "not measured" reads as black.
        let mut bytes = sample().to_merl();
        bytes[12..20].copy_from_slice(&(-1.0f64).to_le_bytes());
        assert_eq!(
            MeasuredBrdf::from_merl(&bytes).unwrap().value(0, 0, 0)[0],
            0.0
        );
        let err = MeasuredError::Length {
            dims: [90, 90, 180],
            expected: 10,
            got: 9,
        };
        assert!(err.to_string().contains("10 bytes"), "{err}");
    }

    #[test]
    fn the_albedo_is_integrated_once() {
        let t = sample();
        let calls = std::cell::Cell::new(0);
        for _ in 0..3 {
            let a = t.albedo_or_init(|_| {
                calls.set(calls.get() + 1);
                vec![Vec3::ONE; 4]
            });
            assert_eq!(a.len(), 4);
        }
        assert_eq!(calls.get(), 1);
    }
}
