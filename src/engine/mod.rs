//! The lane engine: what it integrates ([`oscillator::Oscillator`],
//! [`flow::Flow`]), how ([`tableau`], [`control`], [`crossing`],
//! [`recorder`]), the lane batch that advances cases side by side
//! ([`stepper`], [`cases`], [`state`]) and the runs that drive chains of
//! cases through batches over rayon ([`batch`], [`settings`]) or trace one
//! densely ([`trace`], [`sample`]).
//!
//! Nothing here knows a particular model, a table or a file: models
//! implement the engine's interfaces, and everything above reads the
//! [`record::CaseRecord`]s it emits.

pub mod batch;
pub mod cases;
pub mod control;
pub mod crossing;
pub mod flow;
pub mod oscillator;
pub mod period;
pub mod record;
pub mod recorder;
pub mod regime;
pub mod sample;
pub mod settings;
pub mod state;
pub mod stepper;
pub mod tableau;
pub mod trace;
