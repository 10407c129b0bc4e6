//! gearscan's integration tests, one binary (`autotests = false`):
//! one link step on two cores. Modules by theme:

/// Basins of attraction, label continuation across ω, the `basin` and `bifurcation` commands.
mod basins;
/// The command line as a user runs it, and the corpus of bad input.
mod cli;
/// Case builders, runners, the bitwise record comparison, the binary and table checks.
mod common;
/// Compaction: merged files, resume and shards across it, kill -9 at any
/// write of it, a large scan compacting itself.
mod compact;
/// Crossing-aware DP5 vs plain: agreement, invariants, evaluations, lanes.
mod crossings;
/// The kernel choice: `GEARSCAN_KERNEL`, the same tables, one-line refusals.
mod dispatch;
/// Ensembles of first-order flows: lanes vs scalar, orders, pendulum, `ensemble`.
mod flow;
/// Lanes vs scalar, batch independence, padding, permutations, chains.
mod invariants;
/// Periodic orbits: shooting, continuation, Floquet multipliers, bifurcations.
mod orbits;
/// Exact linear response, form equivalence, Lyapunov sum, order, divergence.
mod physics;
/// `gearscan plot`: valid, non-blank PNGs of small result directories; bad directories.
mod plot;
/// `tests/data/points.json`: observables of an independent implementation.
mod reference;
/// kill -9 and resume, Ctrl-C, shards, the Slurm script.
mod resume;
/// `--strobe N`: the trimmed strobe table, bad values, resume, the dry run's size estimate.
mod strobe;
/// Sweeps: Duffing hysteresis vs harmonic balance, grid refinement, lanes, reference sweeps.
mod sweeps;
/// Traces against the strobe samples, their columns, and the `trace` command.
mod traces;
/// Limits, broken pipes, damaged manifests, foreign files, stale
/// temporaries, one-line messages (issue 14).
mod trust;
/// The tables of reference runs by the binary from before the restructuring, bit for bit.
mod unchanged;
