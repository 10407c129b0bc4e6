//! The lane engine: what it integrates ([`oscillator::Oscillator`],
//! [`flow::Flow`]), how ([`tableau`], [`crossing`], [`recorder`]) and the
//! lane batch that drives chains of cases over rayon ([`batch`]).
//!
//! Nothing here knows a particular model, a table or a file: models
//! implement the engine's interfaces, and everything above reads the
//! [`record::CaseRecord`]s it emits.

pub mod batch;
pub mod crossing;
pub mod flow;
pub mod oscillator;
pub mod period;
pub mod record;
pub mod recorder;
pub mod regime;
pub mod tableau;
pub mod trace;
