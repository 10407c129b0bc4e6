//! Command-line flags (clap): what each command accepts. Their conversion
//! into checked scenarios is [`super::scenario`].

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use gearscan::error::{Error, Result};
use gearscan::models::Model;
use gearscan::plan::scenario::Scenario;

/// `--version`: the package version and the kernel that runs
/// ([`gearscan::lanes::KERNEL`]), such as `0.1.0 (x86-64-v3)`.
static VERSION: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| {
    format!(
        "{} ({})",
        env!("CARGO_PKG_VERSION"),
        gearscan::lanes::KERNEL
    )
});

/// Parameter scans of nonlinear gear dynamics at SIMD speed.
#[derive(Parser, Debug)]
#[command(version = VERSION.as_str(), about, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Integrate one case and print its steady state.
    Point(PointArgs),
    /// Independent cases on a grid of up to three axes, written as Parquet.
    Grid(GridArgs),
    /// Up- and down-sweeps in ω: jumps and coexistence windows.
    Sweep(SweepArgs),
    /// The main job: a 2-D map of sweeps from a scenario file or preset.
    Scan(ScanArgs),
    /// List the built-in scenario presets, or print one as an editable TOML file.
    Presets(PresetsArgs),
    /// Progress of a (sharded) scan from its output directory's manifests.
    Status(StatusArgs),
    /// Merge a scan directory's chunk files into about a thousand files per
    /// table (done by itself at the end of a scan of over 1000 chunks).
    Compact(CompactArgs),
    /// Basins of attraction over a grid of initial conditions (at one ω or across a range).
    Basin(BasinArgs),
    /// Bifurcation diagram in ω: strobe samples of up- and down-sweeps.
    Bifurcation(BifurcationArgs),
    /// Periodic orbits continued in ω (or any parameter): stable and unstable
    /// branches, Floquet multipliers, folds, period doublings, grazings.
    Continue(ContinueArgs),
    /// One case's dense time series over chosen periods, with its strobe samples.
    Trace(TraceArgs),
    /// PNG figures of a result directory: response curves, maps, bifurcation diagrams, basins, traces.
    Plot(PlotArgs),
    /// Published ensemble benchmarks in lanes: `lorenz` (DiffEqGPU) or `pendulum` (pyBasin).
    Ensemble(EnsembleArgs),
}

/// `--threads` above this many per core is refused.
const THREADS_PER_CORE: usize = 8;

/// `--threads N`: 0 (all cores) up to [`THREADS_PER_CORE`] per core; more
/// only oversubscribes the cores (and thousands of threads exhaust the
/// system before the run starts).
fn threads(text: &str) -> std::result::Result<usize, String> {
    let n: usize = text
        .trim()
        .parse()
        .map_err(|_| "expected a whole number of threads (0: all cores)".to_string())?;
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let max = THREADS_PER_CORE * cores;
    if n > max {
        return Err(format!(
            "at most {max} threads ({THREADS_PER_CORE} per core, {cores} cores); 0 uses all cores"
        ));
    }
    Ok(n)
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Integrator {
    /// The adaptive pair for the tolerance: Verner 7(6) from rtol 1e-4 down,
    /// Dormand–Prince 5(4) above (--rtol, --atol).
    Auto,
    /// Adaptive Dormand–Prince 5(4) (--rtol, --atol).
    Dp54,
    /// Adaptive Verner 7(6), the "most efficient" pair (--rtol, --atol).
    Vern7,
    /// Classic RK4, fixed steps (--steps-per-period).
    Rk4,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum OnOff {
    On,
    Off,
}

/// Model and integration flags shared by every command.
#[derive(Args, Debug, Clone)]
pub struct CaseArgs {
    /// The model: gear (the gear pair, default), or a reference model:
    /// duffing, pendulum (set its parameters by name with --set; a scenario
    /// file names it with `model = "..."`).
    #[arg(long, value_parser = ["gear", "duffing", "pendulum"])]
    pub model: Option<String>,
    /// Scenario preset the flags start from (`gearscan presets` lists them):
    /// paper (docs/MODEL.md's defaults), paper-light (f_p = 0.171), fig4a, … [default: paper].
    #[arg(long)]
    pub preset: Option<String>,
    /// Equation of motion: relative or absolute [default: the preset's].
    #[arg(long, value_parser = ["relative", "absolute"])]
    pub form: Option<String>,
    /// Static transmission error shape: sine or parabolic [default: the preset's].
    #[arg(long, value_parser = ["sine", "parabolic"])]
    pub ste: Option<String>,
    /// Any model parameter by its docs/MODEL.md name, e.g. --set k_a1=0.3 (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Initial x (relative displacement / half-backlash) [default: static deflection].
    #[arg(long, allow_hyphen_values = true)]
    pub x0: Option<f64>,
    /// Initial x′ [default: 0 with --x0, else at rest].
    #[arg(long, allow_hyphen_values = true)]
    pub v0: Option<f64>,
    /// Transient forcing periods n_T, or `auto` (clip(3000/T, 20, 300)) [default: auto].
    #[arg(long)]
    pub transient: Option<String>,
    /// Recorded forcing periods n_S, or `auto` (clip(2000/T, 64, 100)) [default: auto].
    #[arg(long)]
    pub record: Option<String>,
    /// Relative tolerance of the adaptive stepper [default: 1e-8].
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of the adaptive stepper [default: 1e-8].
    #[arg(long)]
    pub atol: Option<f64>,
    /// Stepping method [default: auto].
    #[arg(long, value_enum)]
    pub integrator: Option<Integrator>,
    /// RK4 steps per forcing period, even [default: 256].
    #[arg(long)]
    pub steps_per_period: Option<u32>,
    /// Lyapunov exponents from the variational equation [default: on].
    #[arg(long, value_enum)]
    pub lyapunov: Option<OnOff>,
    /// Relative tolerance of period detection [default: 1e-5].
    #[arg(long)]
    pub period_tol: Option<f64>,
    /// Crossing-aware DP5: land on every backlash-edge crossing [default: on].
    #[arg(long, value_enum)]
    pub crossings: Option<OnOff>,
    /// Records an unconverged case (not periodic, still contracting: by λ₁,
    /// or without exponents by its strobe samples closing in) may
    /// add before it is reported so, its record counted as transient
    /// [default: 4].
    #[arg(long)]
    pub extend: Option<u32>,
    /// Tolerance of the transient but its last --settle periods: `auto`
    /// (1000 × rtol, at most 3e-3 for vern7 and 1e-5 for dp54), `off`
    /// (rtol) or a value (rtol and atol scaled alike) [default: auto].
    #[arg(long, value_name = "auto|off|TOL")]
    pub coarse_transient: Option<String>,
    /// Transient periods before the record at the full tolerance
    /// [default: 30].
    #[arg(long)]
    pub settle: Option<u32>,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0, value_parser = threads)]
    pub threads: usize,
}

#[derive(Args, Debug)]
pub struct PointArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Mesh frequency ω / ω_n [default: the preset's, 0.5].
    #[arg(long)]
    pub omega: Option<f64>,
    /// Mean load f_p.
    #[arg(long, allow_hyphen_values = true)]
    pub fp: Option<f64>,
    /// Parabolic STE coefficient a.
    #[arg(long, allow_hyphen_values = true)]
    pub a: Option<f64>,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct ContinueArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// The range LO:HI of the continuation parameter when it is ω (the
    /// default); with --param NAME, ω's value.
    #[arg(long)]
    pub omega: Option<String>,
    /// The range LO:HI of a continuation parameter other than ω.
    #[arg(long)]
    pub range: Option<String>,
    /// The parameter value to seed at: the attractor there (from --x0/--v0
    /// or the rest state) is the first orbit (repeatable).
    #[arg(long, allow_hyphen_values = true)]
    pub seed: Vec<f64>,
    /// Shooting segments of the seed orbit [default: the attractor's period].
    #[arg(long)]
    pub period: Option<u32>,
    /// The continuation parameter, by name [default: omega].
    #[arg(long, default_value = "omega")]
    pub param: String,
    /// Seed from every stable periodic case of this sweep or scan directory
    /// (one branch per distinct orbit).
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Largest arclength step [default: 0.05].
    #[arg(long)]
    pub ds_max: Option<f64>,
    /// The longest orbit followed: `--from` cases of longer period seed
    /// nothing, and period doublings switch onto period-2n branches while
    /// 2n is at most this (1: no switching) [default: 8].
    #[arg(long)]
    pub max_period: Option<u32>,
    /// Write `DIR/branches/` and `DIR/bifurcations/` (Parquet).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct GridArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// ω as start:stop:count or one value [default grid: 0.05:1:96].
    #[arg(long)]
    pub omega: Option<String>,
    /// f_p as start:stop:count or one value [default grid: 0.1:2:5].
    #[arg(long, allow_hyphen_values = true)]
    pub fp: Option<String>,
    /// a as start:stop:count or one value.
    #[arg(long, allow_hyphen_values = true)]
    pub a: Option<String>,
    /// Output directory (must not exist or be empty) [default: gearscan-out/grid-<time>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Any parameter as an axis, NAME=start:stop:count (repeatable; the
    /// only axes besides --omega for --model duffing/pendulum).
    #[arg(long, value_name = "NAME=RANGE")]
    pub axis: Vec<String>,
    /// Also start every case from N initial conditions and count the
    /// attractors found there (see `scan --help`) [default: 0].
    #[arg(long, value_name = "N")]
    pub starts: Option<u32>,
    /// Allow grids beyond the size limits.
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub run: RunFlags,
}

/// How a run that writes a directory proceeds.
#[derive(Args, Debug, Clone)]
pub struct RunFlags {
    /// Continue the run in its --out directory, skipping finished chunks.
    #[arg(long)]
    pub resume: bool,
    /// With --resume: go on with a directory another gearscan version
    /// started (its chunks then mix both versions' results).
    #[arg(long)]
    pub allow_version: bool,
    /// Run only shard I of N (chunks with id % N == I), e.g. --shard 3/8.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// No progress output (the final summary is still printed).
    #[arg(long, short)]
    pub quiet: bool,
    /// Print the number of cases and chunks, an estimated run time and
    /// size on disk, then stop.
    #[arg(long)]
    pub dry_run: bool,
    /// Keep at most N strobe samples per case in the `strobe` table: a
    /// periodic case keeps its last period (one whole orbit), any other
    /// its last N; `k` keeps numbering the record's samples, and jumps,
    /// windows and starts still see every sample [default: all, or the
    /// file's `strobe`].
    #[arg(long, value_name = "N")]
    pub strobe: Option<u32>,
}

impl RunFlags {
    /// Apply `--strobe` to `s` (before it is checked).
    pub fn apply<M: Model>(&self, s: &mut Scenario<M>) {
        if let Some(n) = self.strobe {
            s.strobe = Some(n);
        }
    }

    /// The shard as (i, n); (0, 1) when not sharded.
    pub fn shard(&self) -> Result<(usize, usize)> {
        let Some(text) = &self.shard else {
            return Ok((0, 1));
        };
        let err = |why: &str| Error::Parse {
            name: "--shard".into(),
            text: text.clone(),
            why: why.into(),
        };
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| err("expected I/N, e.g. 3/8"))?;
        let i: usize = i
            .trim()
            .parse()
            .map_err(|_| err("I is not a whole number"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| err("N is not a whole number"))?;
        if n == 0 || i >= n {
            return Err(err("needs 0 <= I < N"));
        }
        Ok((i, n))
    }
}

#[derive(Args, Debug)]
pub struct StatusArgs {
    /// A scan's output directory.
    pub dir: PathBuf,
    /// Check every finished chunk's files against the sizes, row counts
    /// and checksums their manifest recorded; exit 2 on any damage.
    #[arg(long)]
    pub verify: bool,
}

#[derive(Args, Debug)]
pub struct CompactArgs {
    /// A scan's output directory (no run may be writing into it).
    pub dir: PathBuf,
    /// Cases per merged file, at least [default: 1000, or more so that a
    /// table has at most 1000 files].
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=100_000_000))]
    pub min_cases: Option<u64>,
}

/// Flags shared by `sweep` and `scan`.
#[derive(Args, Debug)]
pub struct SweepFlags {
    /// ω as start:stop:count [default: the preset's or file's].
    #[arg(long)]
    pub omega: Option<String>,
    /// The parameter that differs between lines, e.g. f_p (with --values).
    #[arg(long, requires = "values")]
    pub line: Option<String>,
    /// Values of the line parameter as start:stop:count or one value.
    #[arg(long, requires = "line", allow_hyphen_values = true)]
    pub values: Option<String>,
    /// Sweep directions [default: both].
    #[arg(long, value_parser = ["up", "down", "both"])]
    pub direction: Option<String>,
    /// Refine each jump by bisection (to --refine-width in ω) [default: on].
    #[arg(long, value_enum)]
    pub refine: Option<OnOff>,
    /// Bracket width the bisection stops at [default: 1e-4].
    #[arg(long)]
    pub refine_width: Option<f64>,
    /// Also start every point from N initial conditions (Halton points in a
    /// box around its response) and count the attractors found there
    /// [default: 0, or the file's `starts`].
    #[arg(long, value_name = "N")]
    pub starts: Option<u32>,
    /// Allow maps beyond the size limits.
    #[arg(long)]
    pub force: bool,
}

#[derive(Args, Debug)]
pub struct SweepArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    #[command(flatten)]
    pub sweep: SweepFlags,
    /// Also write the tables cases, strobe, jumps, windows into this directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub run: RunFlags,
}

#[derive(Args, Debug)]
pub struct ScanArgs {
    /// Scenario file (TOML; `gearscan presets NAME` prints one to start from).
    pub file: Option<PathBuf>,
    #[command(flatten)]
    pub case: CaseArgs,
    #[command(flatten)]
    pub sweep: SweepFlags,
    /// Output directory (must not exist or be empty) [default: gearscan-out/scan-<time>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub run: RunFlags,
}

#[derive(Args, Debug)]
pub struct PresetsArgs {
    /// Print this preset as a TOML scenario file.
    pub name: Option<String>,
}

/// Flags of `gearscan basin`. Its `--x0`/`--v0` are grids, so the single
/// initial state of [`CaseArgs`] is renamed (`--start-x0`, `--start-v0`,
/// hidden): it only moves the response that sizes the default grid.
#[derive(Args, Debug)]
#[command(mut_arg("x0", |a| a.long("start-x0").hide(true)))]
#[command(mut_arg("v0", |a| a.long("start-v0").hide(true)))]
#[command(mut_arg("transient", |a| {
    let h = "Transient periods of one settling round, or `auto` (clip(3000/T, 20, 300)) [default: 50]";
    a.help(h).long_help(h)
}))]
#[command(mut_arg("record", |a| {
    let h = "Recorded periods of one settling round, or `auto` (clip(2000/T, 64, 100)) [default: 32]";
    a.help(h).long_help(h)
}))]
pub struct BasinArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// ω: one value, or start:stop:count for basins across ω with labels continued
    /// from each ω to the next [default: the preset's, 0.5].
    #[arg(long)]
    pub omega: Option<String>,
    /// Initial x grid, lo:hi:n [default: the response from rest, x_min..x_max, widened by
    /// half its span on each side; n = 100, or 40 with an ω range].
    #[arg(
        id = "x0_grid",
        long = "x0",
        value_name = "LO:HI:N",
        allow_hyphen_values = true
    )]
    pub x0: Option<String>,
    /// Initial x′ grid, lo:hi:n [default: as --x0, from the extremes of x′].
    #[arg(
        id = "v0_grid",
        long = "v0",
        value_name = "LO:HI:N",
        allow_hyphen_values = true
    )]
    pub v0: Option<String>,
    /// Settling rounds: a case not yet periodic continues for another
    /// --transient + --record periods, up to this many rounds [default: 4].
    #[arg(long)]
    pub rounds: Option<u32>,
    /// Attractor matching tolerance, relative to the orbit's size [default: 1e-3].
    #[arg(long)]
    pub tol: Option<f64>,
    /// Continuation across ω: largest centroid distance (relative to the
    /// orbits' size) at which an attractor continues one at the previous ω [default: 0.3].
    #[arg(long)]
    pub match_tol: Option<f64>,
    /// Output directory (must not exist or be empty) [default: gearscan-out/basin-<time>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Allow grids beyond the size limits.
    #[arg(long)]
    pub force: bool,
}

/// Flags of `gearscan bifurcation`.
#[derive(Args, Debug)]
pub struct BifurcationArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// ω as start:stop:count [default: the preset's sweep range].
    #[arg(long)]
    pub omega: Option<String>,
    /// Strobe samples per ω: the recorded periods [default: --record, auto = clip(2000/T, 64, 100)].
    #[arg(long, conflicts_with = "record")]
    pub samples: Option<u32>,
    /// Sweep directions [default: both].
    #[arg(long, value_parser = ["up", "down", "both"])]
    pub direction: Option<String>,
    /// Output directory (must not exist or be empty) [default: gearscan-out/bifurcation-<time>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Allow maps beyond the size limits.
    #[arg(long)]
    pub force: bool,
}

/// Flags of `gearscan trace`.
#[derive(Args, Debug)]
pub struct TraceArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Mesh frequency ω / ω_n [default: the preset's, 0.5].
    #[arg(long)]
    pub omega: Option<f64>,
    /// Periods to trace, FIRST:END (END excluded), counted like the strobe samples
    /// from the end of the transient.
    #[arg(long, default_value = "0:10", value_name = "FIRST:END")]
    pub periods: String,
    /// Samples per period.
    #[arg(long, default_value_t = 200)]
    pub per_period: u32,
    /// Output directory (must not exist or be empty) [default: gearscan-out/trace-<time>].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Flags of `gearscan plot`.
#[derive(Args, Debug)]
pub struct PlotArgs {
    /// A result directory of gearscan (sweep, scan, grid, bifurcation, basin or trace).
    pub dir: PathBuf,
    /// Folder for the PNG files [default: DIR/plots].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Figure width in pixels.
    #[arg(long, default_value_t = gearscan::plot::WIDTH)]
    pub width: u32,
    /// Figure height in pixels.
    #[arg(long, default_value_t = gearscan::plot::HEIGHT)]
    pub height: u32,
}

impl PlotArgs {
    /// The plot options.
    pub fn options(&self) -> gearscan::plot::Options {
        gearscan::plot::Options {
            out: self.out.clone(),
            width: self.width,
            height: self.height,
        }
    }
}

/// The protocols of `gearscan ensemble`.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum Protocol {
    /// DiffEqGPU's Lorenz ensemble: ρ evenly over [0, 21], u₀ = (1, 0, 0), t ∈ [0, 1], 1000 fixed steps.
    Lorenz,
    /// pyBasin's pendulum: uniform ICs, t ∈ [0, 1000], adaptive DP5(4) at rtol 1e-8, atol 1e-6.
    Pendulum,
}

/// Fixed-step methods of the Lorenz protocol.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum FixedMethod {
    /// Classic RK4 (four evaluations per step).
    Rk4,
    /// Dormand–Prince's fifth-order solution without error control (six per step, like Tsit5).
    Dp5,
}

/// Flags of `gearscan ensemble`.
#[derive(Args, Debug)]
pub struct EnsembleArgs {
    /// The protocol to run.
    #[arg(value_enum)]
    pub protocol: Protocol,
    /// Trajectories [default: 524288 (lorenz), 100000 (pendulum)].
    #[arg(long)]
    pub n: Option<usize>,
    /// End time [default: 1 (lorenz, still 1000 steps), 1000 (pendulum)].
    #[arg(long)]
    pub t_end: Option<f64>,
    /// Lorenz stepping method [default: rk4].
    #[arg(long, value_enum, default_value = "rk4")]
    pub method: FixedMethod,
    /// Lanes per vector: 1 (scalar f64), 4 (f64x4) or 8 (f64x8) [default: the protocol's measured best].
    #[arg(long, value_parser = ["1", "4", "8"])]
    pub width: Option<String>,
    /// Seed of the pendulum's initial conditions.
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0, value_parser = threads)]
    pub threads: usize,
    /// Also write the per-trajectory table `trajectories/part-00000.parquet` here.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The most trajectories `gearscan ensemble` holds (2^25, a few GB with
/// their results).
pub const MAX_TRAJECTORIES: usize = 1 << 25;

impl EnsembleArgs {
    /// Trajectories and end time, checked: n ≥ 1, end time finite and > 0.
    pub fn checked(&self) -> Result<(usize, f64)> {
        let (n, t) = match self.protocol {
            Protocol::Lorenz => (
                gearscan::models::protocols::LORENZ_N,
                gearscan::models::protocols::LORENZ_SPAN.1,
            ),
            Protocol::Pendulum => (
                gearscan::models::protocols::PENDULUM_N,
                gearscan::models::protocols::PENDULUM_SPAN.1,
            ),
        };
        let n = self.n.unwrap_or(n);
        let t = self.t_end.unwrap_or(t);
        if n == 0 || n > MAX_TRAJECTORIES {
            return Err(Error::InvalidValue {
                name: "--n".into(),
                value: n.to_string(),
                why: format!(
                    "from 1 to {MAX_TRAJECTORIES} trajectories (the limit: all are held in memory)"
                ),
            });
        }
        if !(t.is_finite() && t > 0.0) {
            return Err(Error::InvalidValue {
                name: "--t-end".into(),
                value: t.to_string(),
                why: "must be a finite time > 0".into(),
            });
        }
        Ok((n, t))
    }
}
