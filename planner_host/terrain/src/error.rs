//! Construction errors of the terrain inputs and settings (algorithm outcomes have their own
//! status types: [`crate::FootholdError`], [`crate::SwingError`]).

use std::fmt;

/// Why a terrain input or a settings struct was rejected.
#[derive(Clone, Debug, PartialEq)]
pub enum TerrainError {
    /// Grid resolution not a finite positive number (m).
    InvalidResolution(f64),
    /// Grid needs at least 2 × 2 cells.
    InvalidDimensions {
        /// Cells along x.
        nx: usize,
        /// Cells along y.
        ny: usize,
    },
    /// `heights.len()` is not `nx * ny`.
    LengthMismatch {
        /// `nx * ny`.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A value that must be finite is ±∞ or NaN (NaN heights are allowed: they mean "unknown").
    NonFinite(&'static str),
    /// A box with a negative or non-finite half extent, or a non-finite centre (its index).
    InvalidBox(usize),
    /// A polygon with fewer than 3 vertices, not convex, or not counter-clockwise (its index).
    InvalidPolygon(usize),
    /// A setting out of its documented range (its name).
    InvalidSetting(&'static str),
}

impl fmt::Display for TerrainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidResolution(r) => write!(f, "grid resolution {r} m is not finite positive"),
            Self::InvalidDimensions { nx, ny } => {
                write!(f, "grid of {nx} x {ny} cells: at least 2 x 2 needed")
            }
            Self::LengthMismatch { expected, got } => {
                write!(f, "{got} heights given for a grid of {expected} cells")
            }
            Self::NonFinite(what) => write!(f, "{what} is not finite"),
            Self::InvalidBox(i) => write!(f, "terrain box {i} has a non-finite or negative size"),
            Self::InvalidPolygon(i) => {
                write!(f, "polygon {i} is not a convex counter-clockwise polygon")
            }
            Self::InvalidSetting(name) => write!(f, "setting `{name}` out of range"),
        }
    }
}

impl std::error::Error for TerrainError {}
