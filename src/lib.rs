//! gearscan: parameter scans of nonlinear gear dynamics at SIMD speed.
//!
//! The gear-pair model of `docs/MODEL.md` ([`model`]) is integrated by a
//! lane-batched Runge–Kutta engine ([`integrator`], [`run`]) written once over
//! a lane-generic real type ([`lanes`]): many cases advance side by side in
//! SIMD lanes, each with its own adaptive step, spread over all cores.
//! Each case reports its steady state ([`record::CaseRecord`]): time averages
//! integrated with the solution, extremes located on the dense output, impact
//! regime, strobe samples, period, Lyapunov exponents and a class.
//!
//! Data flow: [`scenario::Scenario`] (validated input: flags, a preset or a
//! TOML file, [`scenario_file`]) → [`plan`] (chains of cases, cut into
//! chunks) → [`run`] (lane batches over rayon) → [`record::CaseRecord`] rows
//! → analysis ([`sweep`]: jumps refined by bisection and coexistence windows;
//! [`basin`]: attractor labels) → [`output`] (Parquet). [`scan`] runs a
//! scenario's chunks into a directory that [`manifest`] keeps resumable and
//! shardable; [`trace`] gives one case's dense time series and [`plot`]
//! draws any result directory.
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
#![forbid(unsafe_code)]

pub mod analysis;
pub mod engine;
pub mod error;
pub mod io;
pub mod jobs;
pub mod lanes;
pub mod models;
pub mod plan;
pub mod plot;
