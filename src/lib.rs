//! gearscan: parameter scans of nonlinear gear dynamics at SIMD speed.
//!
//! The gear-pair model of `docs/MODEL.md` ([`models::gear`]) and the
//! reference models beside it are integrated by a lane-batched Runge–Kutta
//! engine ([`engine`]) written once over a lane-generic real type
//! ([`lanes`]): many cases advance side by side in SIMD lanes, each with its
//! own adaptive step, spread over all cores. Each case reports its steady
//! state ([`engine::record::CaseRecord`]): time averages integrated with the
//! solution, extremes located on the dense output, impact regime, strobe
//! samples, period, Lyapunov exponents and a class.
//!
//! The layers, top to bottom (`ARCHITECTURE.md` has the rules):
//! [`jobs`] (what each command does, [`jobs::scan`] the one chunked,
//! resumable, shardable runner) → [`io`] (scenario files, one schema per
//! table, Parquet, the manifest) and [`plot`] → [`analysis`] (jumps,
//! windows, labels, multi-start, basins) → [`plan`] (the validated
//! [`plan::scenario::Scenario`], ranges, chains, chunks) → [`models`] →
//! [`engine`] → [`lanes`], [`error`].
//!
//! ```
//! use gearscan::models::gear::{Form, Gear, Params, Ste};
//! use gearscan::engine::batch::{collect, Chain, Settings};
//!
//! let p = Params { omega: 0.55, ..Params::paper() };
//! let model = Gear::new(Form::Relative, Ste::Sine, [&p]);
//! let chains = [Chain { id: 0, points: vec![p], start: None }];
//! let rows = collect::<gearscan::lanes::Wide, _>(&model, &Settings::default(), &chains, 1);
//! assert_eq!(rows[0].period, 1);
//! assert_eq!(rows[0].regime.as_str(), "single_sided");
//! ```
// Unsafe code only where allowed by name: `lanes`' register barrier.
#![deny(unsafe_code)]

pub mod analysis;
pub mod engine;
pub mod error;
pub mod io;
pub mod jobs;
pub mod lanes;
pub mod models;
pub mod plan;
pub mod plot;
