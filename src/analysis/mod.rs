//! Analyses of finished records: jumps along sweeps, coexistence windows,
//! attractor matching and labels, multi-start and basins. Pure functions of
//! [`crate::engine::record::CaseRecord`]s (and, where an analysis needs more
//! cases, runs of the engine); no tables or files here.

pub mod attractors;
pub mod basin;
pub mod continuation;
pub mod floquet;
pub mod jumps;
pub mod labels;
pub mod response;
pub mod shooting;
pub mod starts;
pub mod sweep;
pub mod windows;
