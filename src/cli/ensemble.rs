//! `gearscan ensemble`: the published Lorenz and pendulum ensemble benchmarks
//! run with [`gearscan::engine::flow`], timed, checked and optionally written out.

use std::path::Path;
use std::time::Instant;

use gearscan::engine::flow::{Case, Flow, FlowEnd, FlowMethod, integrate};
use gearscan::engine::record::Status;
use gearscan::io::parquet::{prepare_output_dir, write_table};
use gearscan::io::table::{Column, Metadata, Values};
use gearscan::lanes::{Wide4, Wide8};
use gearscan::models::pendulum::PendulumParams;
use gearscan::models::protocols::{self as protocol, Attractor};

use crate::cli::args::{EnsembleArgs, FixedMethod, Protocol};

/// Lane width used when `--width` is not given, by measurement on an
/// AVX-512 machine (see `benches/protocols.rs`): eight lanes for both.
const DEFAULT_WIDTH: usize = 8;

/// CPU time (user + system, all threads) of this process so far, from
/// `/proc/self/stat` (Linux; ticks of 1/100 s).
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &stat[stat.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// The timing line: wall time, throughput and the CPU time it took.
fn timing(n: usize, secs: f64, cpu: Option<f64>, threads: usize) -> String {
    let cpu = cpu.map_or(String::new(), |c| {
        format!(
            "; cpu {c:.2} s (≈ {:.3} s on {threads} idle cores)",
            c / threads as f64
        )
    });
    format!("time: {secs:.3} s, {:.3e} cases/s{cpu}", n as f64 / secs)
}

/// Run `integrate` with the lane type of `width`.
fn run_width<F: Flow<N>, const N: usize>(
    width: usize,
    flow: &F,
    cases: &[Case<F::Params, N>],
    span: (f64, f64),
    method: FlowMethod,
    threads: usize,
) -> Vec<FlowEnd<N>> {
    match width {
        1 => integrate::<f64, F, N>(flow, cases, span, method, threads),
        4 => integrate::<Wide4, F, N>(flow, cases, span, method, threads),
        _ => integrate::<Wide8, F, N>(flow, cases, span, method, threads),
    }
}

/// The command.
pub fn run(a: &EnsembleArgs) -> anyhow::Result<()> {
    let (n, t_end) = a.checked()?;
    let width = a.width.as_deref().map_or(DEFAULT_WIDTH, |w| {
        w.parse().expect("clap admits only 1, 4 and 8")
    });
    let _lock = a.out.as_deref().map(prepare_output_dir).transpose()?;
    let threads = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads)
        .build()
        .map_or(1, |p| p.current_num_threads());
    let lanes = if width == 1 {
        "scalar f64".to_string()
    } else {
        format!("f64x{width}")
    };
    match a.protocol {
        Protocol::Lorenz => lorenz(a, n, t_end, width, &lanes, threads),
        Protocol::Pendulum => pendulum(a, n, t_end, width, &lanes, threads),
    }
}

fn lorenz(
    a: &EnsembleArgs,
    n: usize,
    t_end: f64,
    width: usize,
    lanes: &str,
    threads: usize,
) -> anyhow::Result<()> {
    let steps = protocol::LORENZ_STEPS;
    let (method, name) = match a.method {
        FixedMethod::Rk4 => (FlowMethod::Rk4 { steps }, "RK4"),
        FixedMethod::Dp5 => (FlowMethod::Dp5Fixed { steps }, "DP5 (fixed)"),
    };
    let flow = protocol::LORENZ;
    let cases = protocol::lorenz_cases(n);
    let span = (protocol::LORENZ_SPAN.0, t_end);
    println!(
        "gearscan: ensemble lorenz: {n} trajectories, σ = {}, β = {}, ρ ∈ [0, {}], {name} {steps} steps over [0, {t_end}], {lanes}, {threads} threads",
        flow.sigma,
        flow.beta,
        protocol::RHO_MAX
    );
    let (start, cpu0) = (Instant::now(), cpu_seconds());
    let out = run_width(width, &flow, &cases, span, method, a.threads);
    let secs = start.elapsed().as_secs_f64();
    let cpu = cpu_seconds().zip(cpu0).map(|(b, a)| b - a);
    println!(
        "{}, {:.3e} steps/s",
        timing(n, secs, cpu, threads),
        (n as u64 * steps) as f64 / secs
    );
    let sum: f64 = out.iter().map(|o| o.y.iter().sum::<f64>()).sum();
    let bad = out.iter().filter(|o| o.status != Status::Ok).count();
    println!("checksum Σ(x + y + z) over all trajectories: {sum:.15e} (not finite: {bad})");
    for i in [0, n / 2, n - 1] {
        let [x, y, z] = out[i].y;
        println!(
            "  case {i:>7}: ρ = {:<20} u(t_end) = ({x:.15e}, {y:.15e}, {z:.15e})",
            cases[i].params
        );
    }
    if let Some(dir) = &a.out {
        let mut cols = vec![
            Column {
                name: "case".into(),
                values: Values::U64((0..n as u64).collect()),
            },
            Column {
                name: "rho".into(),
                values: Values::F64(cases.iter().map(|c| c.params).collect()),
            },
        ];
        cols.extend(state_columns(&out, &["x", "y", "z"]));
        write(dir, a, &cols)?;
    }
    Ok(())
}

fn pendulum(
    a: &EnsembleArgs,
    n: usize,
    t_end: f64,
    width: usize,
    lanes: &str,
    threads: usize,
) -> anyhow::Result<()> {
    let p = PendulumParams::BSTAB;
    let cases = protocol::pendulum_cases(n, a.seed, p);
    let method = protocol::PENDULUM_METHOD;
    let FlowMethod::Dp54 { rtol, atol, .. } = method else {
        unreachable!("the pendulum protocol is adaptive")
    };
    let [(t0, t1), (w0, w1)] = protocol::pendulum_box(&p);
    println!(
        "gearscan: ensemble pendulum: {n} ICs uniform in θ ∈ [{t0:.4}, {t1:.4}], ω ∈ [{w0}, {w1}] (seed {}), δ = {}, τ = {}, k = {}, DP5(4) rtol {rtol:e} atol {atol:e} over [0, {t_end}], {lanes}, {threads} threads",
        a.seed, p.delta, p.torque, p.k
    );
    let span = (protocol::PENDULUM_SPAN.0, t_end);
    let (start, cpu0) = (Instant::now(), cpu_seconds());
    let out = run_width(
        width,
        &gearscan::models::pendulum::Pendulum,
        &cases,
        span,
        method,
        a.threads,
    );
    let secs = start.elapsed().as_secs_f64();
    let cpu = cpu_seconds().zip(cpu0).map(|(b, a)| b - a);
    let steps: u64 = out.iter().map(|o| o.steps).sum();
    let rejects: u64 = out.iter().map(|o| o.rejects).sum();
    println!(
        "{}, {steps} steps (+{rejects} rejected), {:.1} steps per case",
        timing(n, secs, cpu, threads),
        steps as f64 / n as f64
    );
    let classes: Vec<Attractor> = out
        .iter()
        .map(|o| match o.status {
            Status::Ok => protocol::classify(o.y),
            _ => Attractor::Other,
        })
        .collect();
    let count = |c: Attractor| classes.iter().filter(|&&k| k == c).count();
    let frac = |k: usize| {
        let f = k as f64 / n as f64;
        (f, (f * (1.0 - f) / n as f64).sqrt())
    };
    let (fp, lc, other) = (
        count(Attractor::FixedPoint),
        count(Attractor::LimitCycle),
        count(Attractor::Other),
    );
    let failed = out.iter().filter(|o| o.status != Status::Ok).count();
    let (ffp, efp) = frac(fp);
    let (flc, elc) = frac(lc);
    println!(
        "basin stability: FP {ffp:.4} ± {efp:.4} ({fp}), LC {flc:.4} ± {elc:.4} ({lc}), other {other} (failed {failed}); bSTAB/pyBasin reference FP 0.152, LC 0.848 (N = 10000)"
    );
    if let Some(dir) = &a.out {
        let mut cols = vec![
            Column {
                name: "case".into(),
                values: Values::U64((0..n as u64).collect()),
            },
            Column {
                name: "theta0".into(),
                values: Values::F64(cases.iter().map(|c| c.y0[0]).collect()),
            },
            Column {
                name: "omega0".into(),
                values: Values::F64(cases.iter().map(|c| c.y0[1]).collect()),
            },
        ];
        cols.extend(state_columns(&out, &["theta", "omega"]));
        cols.push(Column {
            name: "class".into(),
            values: Values::Str(classes.iter().map(|c| c.as_str().to_string()).collect()),
        });
        write(dir, a, &cols)?;
    }
    Ok(())
}

/// The final state, steps, rejects and status of every trajectory.
fn state_columns<const N: usize>(out: &[FlowEnd<N>], names: &[&str; N]) -> Vec<Column> {
    let mut cols: Vec<Column> = (0..N)
        .map(|k| Column {
            name: format!("{}_end", names[k]),
            values: Values::F64(out.iter().map(|o| o.y[k]).collect()),
        })
        .collect();
    cols.push(Column {
        name: "steps".into(),
        values: Values::U64(out.iter().map(|o| o.steps).collect()),
    });
    cols.push(Column {
        name: "rejected".into(),
        values: Values::U64(out.iter().map(|o| o.rejects).collect()),
    });
    cols.push(Column {
        name: "status".into(),
        values: Values::Str(out.iter().map(|o| o.status.as_str().to_string()).collect()),
    });
    cols
}

fn write(dir: &Path, a: &EnsembleArgs, cols: &[Column]) -> anyhow::Result<()> {
    let meta = Metadata {
        scenario_json: serde_json::json!({
            "command": "ensemble",
            "protocol": format!("{:?}", a.protocol).to_lowercase(),
            "n": a.n, "t_end": a.t_end, "seed": a.seed,
            "method": format!("{:?}", a.method).to_lowercase(),
        })
        .to_string(),
        harmonics: 0,
        labels: Vec::new(),
    };
    let path = write_table(dir, "trajectories", "part-00000", cols, &meta)?;
    println!("table: {}", path.display());
    Ok(())
}
