//! Detectors that turn integrated samples into named phenomena.

pub mod period;
pub mod regime;
