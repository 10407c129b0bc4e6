//! Detectors that turn integrated samples into named phenomena.

pub mod attractors;
pub mod jumps;
pub mod period;
pub mod regime;
pub mod windows;
