//! Rendering errors.

use thiserror::Error;

use crate::context::GpuError;

/// Why a frame could not be rendered.
#[derive(Debug, Error)]
pub enum RenderError {
    /// No device.
    #[error(transparent)]
    Device(#[from] GpuError),
    /// The camera entity does not exist or has no `Camera` component.
    #[error("the camera entity {0:?} has no Camera component (or does not exist)")]
    NoCamera(hecs::Entity),
    /// A target size of zero or beyond the device's limit.
    #[error(
        "a {width}×{height} target is not possible: each side must be between 1 and {max} pixels"
    )]
    TargetSize {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// The device's limit.
        max: u32,
    },
    /// An overlay rectangle that does not fit in its target.
    #[error("the overlay rectangle {rect:?} does not fit in a {width}×{height} target")]
    OverlayRect {
        /// The rectangle.
        rect: radiant_scene::Region,
        /// The target's width.
        width: u32,
        /// The target's height.
        height: u32,
    },
    /// An overlay whose pixels do not fill its rectangle.
    #[error("an overlay rectangle of {expected} pixels was given {got}")]
    OverlayPixels {
        /// Pixels in the rectangle.
        expected: u64,
        /// Pixels given.
        got: usize,
    },
    /// The GPU reported an error (validation, out of memory, device lost).
    #[error("GPU error: {0}")]
    Gpu(String),
    /// A part of a frame (a tile or a sample batch) that the frame does not have.
    #[error("{0}")]
    Part(String),
}
