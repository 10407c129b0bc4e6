#!/usr/bin/env python3
"""Work–precision diagram: wall time against achieved error, every tool at
several tolerances, on the same gear cases.

Cases: a grid of the `paper` preset (relative form, sine STE) over
ω ∈ [0.1, 2] × f_p ∈ [0.5, 3] (64 × 32 = 2048 by default), 200 transient +
50 recorded periods, Lyapunov exponents off, from gearscan's rest state.
Tools, each at rtol = atol over a range of tolerances:

  * gearscan (`gearscan grid`, whole CLI run timed, Parquet read back):
    plain DP5 (`--integrator dp54 --crossings off`), crossing-aware DP5
    (`--integrator dp54`) and, when `gearscan grid --help` lists them,
    `--integrator vern7` and `--integrator auto` (the default: early
    transient coarser, see `--coarse-transient`; the Vern7 row runs the
    whole transient at rtol where the binary has that flag, so the two rows
    show what it saves);
  * Boost.Odeint's controlled runge_kutta_dopri5 and runge_kutta_fehlberg78
    and its bulirsch_stoer (scripts/peers/gear_odeint.cpp --stepper, Odeint's
    error norm, OpenMP over cases), built as bench_peers.py builds it;
  * SciPy `solve_ivp` RK45 and DOP853 on an evenly spread subset of the cases
    (128), one process per thread, the time extrapolated to the whole set.

Tolerances (rtol = atol): gearscan 1e-4 … 1e-11 in half decades, Boost
dopri5 1e-4 … 1e-11, bulirsch_stoer 1e-5 … 1e-12, fehlberg78 1e-4 … 1e-12
every second decade, SciPy RK45 1e-4 … 1e-8 and DOP853 1e-4 … 1e-10 (--tols
gives all tools one list). Each point is one run (--repeat N: the median of
N for gearscan and Boost; a SciPy point, 15–100 s, runs once), so timings are
as noisy as the machine.

Every tool reports per case x_rms over the record (from the same quadratures,
see bench_peers.py) and the state (x, x′) at the record's end,
t = (n_T + n_S)·T: the time of gearscan's last strobe sample (`strobe` table,
k = n_S − 1; a gearscan case starts at phase 0, t = 0, and sample k is taken
at τ = 0 as period n_T + k + 1 ends).

Reference: gearscan and Boost (bulirsch_stoer by default) at rtol = atol = 1e-12;
their agreement is printed and one of them (--reference) is the reference.
The error of a run is a quantile (--quantile, 0.95) over the periodic cases
(period found by the reference gearscan run, dividing the record; not
chaotic) of max(relative x_rms error, |Δ(x, x′)| / |(x, x′)_ref|). Times at
equal error are interpolated in log–log along each tool's Pareto front; a
level between the fastest run's error and the largest error of the tool's
runs takes the fastest run's time (it reaches a smaller error already).
SciPy's error is that quantile over its own cases, so its ratios are also
printed at equal error on those cases: gearscan's error over the same cases,
its time still that of the whole run. Fewer cases make SciPy's quantile
their maximum and its sample unlike the grid (16 cases read its time at
error 1e-5 a third low; docs/PERFORMANCE.md, section 19).

    python3 scripts/work_precision.py              # the full diagram and tables (~15 min on 2 idle cores; --repeat 3: ~25 min)
    python3 scripts/work_precision.py --smoke      # < 1 min; exit 1 if gearscan's error or the references are off
    python3 scripts/work_precision.py --exe PATH --csv   # another gearscan binary; raw points to a CSV

Writes docs/work-precision.png (--png; --smoke keeps no figure unless given
--png), and with --csv the points next to it (or to the path given).
Needs: g++ with OpenMP, libboost-dev (Debian), scipy, pandas, pyarrow,
matplotlib; a release build of gearscan (cargo build --release).
"""

import argparse
import math
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np
import pandas as pd

from bench_peers import PARAM_COLS, ROOT, _import_scipy, boost_input, build_boost, read_gearscan, run_boost, scipy_case


def decades(hi, lo, per=1):
    """Tolerances 10^-hi … 10^-lo, `per` to a decade (whole decades exactly 1e-k)."""
    xs = [hi + k / per for k in range(round((lo - hi) * per) + 1)]
    return [float(f"1e-{x:g}") if x == int(x) else 10.0 ** -x for x in xs]


# gearscan variants: row, flags, the --integrator value the binary must list;
# a flag the binary lacks is dropped with its value (`without`), so older
# binaries run the rows too.
GEARSCAN = [
    ("gearscan DP5 plain", ["--integrator", "dp54", "--crossings", "off"], "dp54"),
    ("gearscan DP5 crossing-aware", ["--integrator", "dp54"], "dp54"),
    # The pair alone: the whole transient at rtol (`auto` runs its early part coarser).
    ("gearscan Vern7", ["--integrator", "vern7", "--coarse-transient", "off"], "vern7"),
    ("gearscan auto", ["--integrator", "auto"], "auto"),
]
# gearscan's default: `auto` where the binary has it, else crossing-aware DP5
DEFAULT_GS = ("gearscan auto", "gearscan DP5 crossing-aware")


def without(flags, have):
    """`flags` less each `--flag value` pair whose flag is not in `have`."""
    out = []
    for i in range(0, len(flags), 2):
        if flags[i] in have:
            out += flags[i:i + 2]
    return out


def tool_list(a, have):
    """(name, kind, spec, tolerances) of every tool this run compares."""
    half = decades(4, 11, 2)
    tools = [(name, "gearscan", without(flags, have), half) for name, flags, need in GEARSCAN if need in have]
    # Fewer points where a run is dear or its error stops falling: fehlberg78's
    # error stalls near 1e-5 (its error estimate looks only at a step's ends,
    # so a backlash kink inside a step goes unseen); Bulirsch–Stoer's 1e-12
    # run is the reference's. SciPy (~5000× gearscan, so on a subset) runs
    # every decade: a chord over two decades misread its time at error 1e-5
    # by a third (docs/PERFORMANCE.md, section 18).
    tools += [("Boost dopri5", "boost", "dopri5", decades(4, 11)),
              ("Boost fehlberg78", "boost", "fehlberg78", decades(4, 12)[::2]),
              ("Boost bulirsch_stoer", "boost", "bulirsch_stoer", decades(5, 12)),
              ("SciPy RK45", "scipy", "RK45", decades(4, 8)),
              ("SciPy DOP853", "scipy", "DOP853", decades(4, 10))]
    if a.tols:
        lo, hi, n = a.tols.split(":")
        tols = list(np.logspace(math.log10(float(lo)), math.log10(float(hi)), int(n)))
        tools = [(nm, k, s, tols) for nm, k, s, _ in tools]
    if a.tools:
        want = [w.strip().lower() for w in a.tools.split(",")]
        tools = [t for t in tools if any(w in t[0].lower() for w in want)]
    return tools


def integrators(exe):
    """The values of `gearscan grid --integrator` that this binary lists, and
    the flags of `gearscan grid`."""
    r = subprocess.run([str(exe), "grid", "--help"], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"{exe} grid --help failed ({r.returncode}): {r.stderr}")
    lines = r.stdout.splitlines()
    for i, l in enumerate(lines):
        if l.lstrip().startswith("--integrator"):
            # The flag's help up to the next flag: clap's "- dp54: …" lines or "[possible values: …]".
            block = [l]
            for m in lines[i + 1:]:
                if m.lstrip().startswith("--") or m.lstrip().startswith("-h,"):
                    break
                block.append(m)
            text = " ".join(block)
            vals = set(re.findall(r"^\s*- (\w+):", "\n".join(block), re.M))
            m = re.search(r"\[possible values: ([^\]]*)\]", text)
            if m:
                vals |= {v.strip() for v in m.group(1).split(",")}
            return vals | set(re.findall(r"^\s+(--[a-z][a-z-]*)", r.stdout, re.M))
    sys.exit(f"{exe} grid --help does not list --integrator")


# ---------------------------------------------------------------- runners
def run_gearscan(a, flags, tol, out):
    """One gearscan grid run; (wall s, per-case frame in chain order)."""
    cmd = [str(a.exe), "grid", "--preset", "paper", "--form", "relative", "--ste", "sine",
           "--omega", f"{a.omega_lo}:{a.omega_hi}:{a.n_omega}", "--fp", f"{a.fp_lo}:{a.fp_hi}:{a.n_fp}",
           "--rtol", repr(float(tol)), "--atol", repr(float(tol)), "--transient", str(a.transient), "--record", str(a.record),
           "--lyapunov", "off", "--threads", str(a.threads), "--quiet", "--out", str(out),
           # exactly transient + record periods, as the peers integrate
           "--extend", "0"] + flags
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"gearscan failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr}{r.stdout}")
    d = read_gearscan(out)
    # The state of the last strobe sample, k = n_S − 1: t = (n_T + n_S)·T.
    s = pd.read_parquet(out / "strobe", columns=["chain", "k", "x", "v"])
    s = s[s["k"] == a.record - 1].rename(columns={"x": "x_end_strobe", "v": "v_end_strobe"})
    d = d.merge(s[["chain", "x_end_strobe", "v_end_strobe"]], on="chain", how="left")
    d["steps_all"] = d["steps"] + d["rejected"]
    shutil.rmtree(out, ignore_errors=True)
    return wall, d


def run_peer_boost(a, exe, inp, stepper, tol):
    ns = argparse.Namespace(rtol=float(tol), atol=float(tol), threads=a.threads)
    wall, _, res = run_boost(exe, inp, ns, "odeint", stepper)
    res["steps_all"] = res["steps"] + res["rejected"]
    return wall, res


def run_peer_scipy(a, pool, params, sub, method, tol, n):
    jobs = [(params[i], a.transient, a.record, float(tol), float(tol), method) for i in sub]
    t0 = time.perf_counter()
    sp = pool.map(scipy_case, jobs, chunksize=1)
    wall = time.perf_counter() - t0
    res = pd.DataFrame(np.nan, index=range(n), columns=["x_rms", "x_end", "v_end", "steps_all"])
    stages = 12 if method == "DOP853" else 6
    for i, r in zip(sub, sp):
        res.loc[i, ["x_rms", "x_end", "v_end", "steps_all"]] = [r["x_rms"], r["x_end"], r["v_end"],
                                                                (r["nfev"] - 2) / stages]
    return wall * n / len(sub), res


# ---------------------------------------------------------------- errors
def case_errors(res, ref):
    """Per case: max of the relative x_rms error and the relative (x, x′) error at the record's end."""
    ex = np.abs(res["x_rms"].to_numpy() - ref["x_rms"]) / np.abs(ref["x_rms"])
    dx = res["x_end"].to_numpy() - ref["x_end"]
    dv = res["v_end"].to_numpy() - ref["v_end"]
    es = np.hypot(dx, dv) / np.hypot(ref["x_end"], ref["v_end"])
    e = np.fmax(ex, es)
    e[~np.isfinite(e)] = np.inf  # a case a tool failed counts as infinitely wrong
    return e


def quantile(e, q):
    return float(np.quantile(e, q, method="higher")) if len(e) else math.nan


def pareto(points):
    """The (error, time) points no other point beats in both, by increasing time."""
    front, best = [], math.inf
    for e, t in sorted(points, key=lambda p: (p[1], p[0])):
        if e < best and math.isfinite(e) and e > 0:
            front.append((e, t))
            best = e
    return front


def time_at(front, level, worst=math.nan):
    """Wall time at error `level` interpolated in log–log along a Pareto front; NaN outside it.

    A level between the fastest run's error and `worst` (the largest error of
    any of the tool's runs) takes the fastest run's time: that run already
    reaches a smaller error, and the slower runs with errors above it are off
    the front. It is an upper bound on the tool's time at that level."""
    if front and front[0][0] < level <= worst:
        return front[0][1]
    for (e0, t0), (e1, t1) in zip(front, front[1:]):
        if e1 <= level <= e0:
            if e0 == e1:
                return t0
            f = (math.log(level) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + f * (math.log(t1) - math.log(t0)))
    if len(front) == 1 and front[0][0] == level:
        return front[0][1]
    return math.nan


# ---------------------------------------------------------------- main
def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--smoke", action="store_true", help="a few dozen cases and periods, 3 tolerances (< 1 min), for CI")
    ap.add_argument("--exe", default=str(ROOT / "target" / "release" / "gearscan"), help="the gearscan binary")
    ap.add_argument("--omega", default="0.1:2", help="ω range LO:HI")
    ap.add_argument("--fp", default="0.5:3", help="f_p range LO:HI")
    ap.add_argument("--cases", type=int, default=2048, help="cases, as a grid of about 2 ω per f_p")
    ap.add_argument("--grid", help="the grid as N_OMEGAxN_FP (e.g. 64x32), instead of --cases")
    ap.add_argument("--transient", type=int, default=200)
    ap.add_argument("--record", type=int, default=50)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=1, help="runs of every gearscan and Boost point; the median wall time is used (SciPy: one)")
    ap.add_argument("--scipy-cases", type=int, default=128, help="evenly spread subset run by SciPy")
    ap.add_argument("--tols", help="LO:HI:N log-spaced tolerances for every tool instead of their defaults")
    ap.add_argument("--tools", help="comma-separated parts of tool names to run (e.g. 'crossing,boost dopri5')")
    ap.add_argument("--quantile", type=float, default=0.95, help="quantile of the per-case errors that is the error")
    ap.add_argument("--ref-tol", type=float, default=1e-12, help="rtol = atol of the reference runs")
    ap.add_argument("--ref-stepper", default="bulirsch_stoer", choices=["bulirsch_stoer", "fehlberg78", "dopri5"],
                    help="the Boost reference run's stepper (fehlberg78 misses kinks: its error estimate samples only a step's ends)")
    ap.add_argument("--reference", default="gearscan", choices=["gearscan", "boost"],
                    help="which reference run the errors are measured against")
    ap.add_argument("--agree", type=float, default=1e-8,
                    help="--smoke: largest error quantile between the two references accepted")
    ap.add_argument("--png", help="the figure (default docs/work-precision.png; --smoke: a temporary file, not kept)")
    ap.add_argument("--csv", nargs="?", const="", help="write the points to a CSV (default: next to the PNG)")
    a = ap.parse_args()
    if a.smoke:
        a.grid, a.transient, a.record, a.scipy_cases = a.grid or "8x4", 100, 8, 4
        a.tols = a.tols or "1e-5:1e-9:3"
    if a.grid:
        a.n_omega, a.n_fp = (int(x) for x in a.grid.lower().split("x"))
    else:
        a.n_fp = max(1, round(math.sqrt(a.cases / 2)))
        a.n_omega = max(1, a.cases // a.n_fp)
    a.omega_lo, a.omega_hi = (float(x) for x in a.omega.split(":"))
    a.fp_lo, a.fp_hi = (float(x) for x in a.fp.split(":"))
    if not Path(a.exe).exists():
        sys.exit(f"no gearscan binary at {a.exe} (cargo build --release, or --exe PATH)")
    tmp = Path(tempfile.mkdtemp(prefix="gearscan-wp-"))
    a.keep_png = a.png is not None or not a.smoke
    if a.png is None:
        a.png = str(tmp / "work-precision.png") if a.smoke else str(ROOT / "docs" / "work-precision.png")
    try:
        return bench(a, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def bench(a, tmp):
    t_start = time.perf_counter()
    exe = build_boost(tmp)
    have = integrators(a.exe)
    tools = tool_list(a, have)
    n = a.n_omega * a.n_fp
    print(f"cases: preset paper, relative form, sine STE, ω ∈ [{a.omega_lo:g}, {a.omega_hi:g}] × {a.n_omega}, "
          f"f_p ∈ [{a.fp_lo:g}, {a.fp_hi:g}] × {a.n_fp} = {n}, transient {a.transient} + record {a.record} periods, "
          f"Lyapunov off, {a.threads} threads; gearscan {a.exe} (integrators: {', '.join(sorted(v for v in have if not v.startswith('--')))})", flush=True)

    # The references: gearscan (crossing-aware DP5, the whole transient at
    # --ref-tol) and Boost at --ref-tol.
    t0 = time.perf_counter()
    ref = without(["--integrator", "dp54", "--coarse-transient", "off"], have)
    gs_wall, d = run_gearscan(a, ref, a.ref_tol, tmp / "ref")
    inp = boost_input(d, a)
    params = [{c: float(d.loc[i, c]) for c in PARAM_COLS} for i in range(n)]
    b_wall, b = run_peer_boost(a, exe, inp, a.ref_stepper, a.ref_tol)
    done = {(a.ref_stepper, a.ref_tol): (b_wall, b)}  # the Boost reference is also a point of its stepper
    print(f"references at rtol = atol = {a.ref_tol:g}: gearscan {gs_wall:.1f} s, Boost {a.ref_stepper} {b_wall:.1f} s",
          flush=True)
    per = d["period"].to_numpy()
    periodic = ((d["status"] == "ok") & (d["class"] == "periodic") & (per > 0)
                & (a.record % np.maximum(per, 1) == 0)).to_numpy()
    n_per = int(periodic.sum())
    if n_per == 0:
        sys.exit("no periodic case to compare (longer --transient?)")
    strobe_vs_end = np.nanmax(np.abs(d["x_end_strobe"] - d["x_end"]) + np.abs(d["v_end_strobe"] - d["v_end"]))
    ref_gs = {"x_rms": d["x_rms"].to_numpy(), "x_end": d["x_end_strobe"].to_numpy(),
              "v_end": d["v_end_strobe"].to_numpy()}
    ref_b = {k: b[k].to_numpy() for k in ("x_rms", "x_end", "v_end")}
    e_refs = case_errors(pd.DataFrame(ref_b), ref_gs)[periodic]
    ex_refs = (np.abs(ref_b["x_rms"] - ref_gs["x_rms"]) / np.abs(ref_gs["x_rms"]))[periodic]
    print(f"reference agreement, gearscan vs Boost {a.ref_stepper} over the {n_per} periodic cases of {n}: "
          f"max {e_refs.max():.2e}, q{a.quantile * 100:g} {quantile(e_refs, a.quantile):.2e}, "
          f"median {np.median(e_refs):.2e} (x_rms alone: max {ex_refs.max():.2e}); "
          f"gearscan's last strobe sample vs its x_end, v_end: {strobe_vs_end:.1e}", flush=True)
    ref = ref_gs if a.reference == "gearscan" else ref_b
    print(f"reference: {a.reference}; periods of the periodic cases "
          f"{dict(sorted((int(k), int(v)) for k, v in d.loc[periodic, 'period'].value_counts().items()))}", flush=True)

    # Every tool at every tolerance.
    sub = np.unique(np.linspace(0, n - 1, min(a.scipy_cases, n)).round().astype(int))
    in_sub = np.zeros(n, bool)
    in_sub[sub] = True
    rows = []
    pool = None
    try:
        for name, kind, spec, tols in tools:
            for tol in tols:
                walls = []
                # A SciPy point takes 15–100 s: one run, its noise a small part of it.
                for _ in range(1 if kind == "scipy" else a.repeat):
                    if kind == "gearscan":
                        wall, res = run_gearscan(a, spec, tol, tmp / "run")
                        res = res.rename(columns={"x_end": "x_end_case", "x_end_strobe": "x_end",
                                                  "v_end": "v_end_case", "v_end_strobe": "v_end"})
                        mask = periodic
                    elif kind == "boost":
                        key = (spec, float(tol))
                        wall, res = done.pop(key) if key in done else run_peer_boost(a, exe, inp, spec, tol)
                        mask = periodic
                    else:
                        if pool is None:
                            pool = Pool(a.threads, initializer=_import_scipy)
                            pool.map(_import_scipy, range(a.threads))  # workers up, SciPy imported, before timing
                        wall, res = run_peer_scipy(a, pool, params, sub, spec, tol, n)
                        mask = periodic & in_sub
                    walls.append(wall)
                wall = statistics.median(walls)
                e_all = case_errors(res, ref)
                e = e_all[mask]
                rows.append({"tool": name, "rtol": tol, "wall_s": wall, "error": quantile(e, a.quantile),
                             # the same quantile over SciPy's cases, to compare with SciPy on its cases
                             "error_sub": quantile(e_all[periodic & in_sub], a.quantile),
                             "max_error": float(e.max()) if e.size else math.nan,
                             "failed": int((~np.isfinite(e)).sum()), "compared": int(e.size),
                             "steps_per_case": float(np.nanmean(res["steps_all"]))})
                r = rows[-1]
                print(f"  {name:28s} rtol {tol:7.1e}  {wall:8.2f} s  error {r['error']:9.2e}  max {r['max_error']:9.2e}"
                      f"  steps/case {r['steps_per_case']:9.0f}" + (f"  failed {r['failed']}" if r["failed"] else ""),
                      flush=True)
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    pts = pd.DataFrame(rows)
    status = report(a, pts, tools, n, n_per, len(sub), periodic, in_sub, e_refs)
    plot(a, pts, tools, n)
    if a.csv is not None:
        path = Path(a.csv) if a.csv else Path(a.png).with_suffix(".csv")
        pts.to_csv(path, index=False)
        print(f"points: {path}")
    print(f"run time {time.perf_counter() - t_start:.0f} s")
    return status


def report(a, pts, tools, n, n_per, n_sub, periodic, in_sub, e_refs):
    names = [t[0] for t in tools]
    gs_names = [nm for nm in names if nm.startswith("gearscan")]
    peers = [nm for nm in names if not nm.startswith("gearscan")]
    levels = [10.0 ** -k for k in range(4, 10)]

    def times(col, of):
        """Wall time at each level along each tool's front of error column `col`."""
        groups = dict(list(pts.groupby("tool")))
        out = {}
        for nm in of:
            g = groups.get(nm)
            front = pareto(list(zip(g[col], g["wall_s"]))) if g is not None else []
            worst = float(g[col].max()) if g is not None else math.nan
            out[nm] = [time_at(front, lv, worst) for lv in levels]
        return out

    w = max(len(nm) for nm in names)

    def header(label):
        print(f"{label:{w}s} " + " ".join(f"{lv:>9.0e}" for lv in levels))

    def row(nm, xs):
        print(f"{nm:{w}s} " + " ".join(f"{x:9.2f}" if math.isfinite(x) else f"{'-':>9s}" for x in xs))

    at = times("error", names)
    print(f"\nwall s at equal error (q{a.quantile * 100:g} over the periodic cases; SciPy's extrapolated from "
          f"{int((periodic & in_sub).sum())} periodic of its {n_sub} cases to {n}), interpolated along each tool's "
          "Pareto front (a level above the fastest run's error: that run's time); '-' outside the tool's errors")
    header("tool")
    for nm in names:
        row(nm, at[nm])
    for g in gs_names:
        print(f"\npeer time / {g} time at equal error")
        header("peer")
        for p in peers + [x for x in gs_names if x != g]:
            row(p, [tp / tg for tp, tg in zip(at[p], at[g])])

    # SciPy's error is a quantile over its subset only; at equal error on those
    # same cases, gearscan's fronts are its error there (its time stays the full run's).
    scipy = [p for p in peers if p.startswith("SciPy")]
    if scipy:
        sub_at = times("error_sub", gs_names)
        print(f"\nthe same on SciPy's {int((periodic & in_sub).sum())} periodic cases: error there for every tool, "
              f"gearscan's time that of its run over all {n}; wall s at equal error")
        header("tool")
        for nm in gs_names:
            row(nm, sub_at[nm])
        for g in gs_names:
            print(f"SciPy time / {g} time at equal error on SciPy's cases")
            for p in scipy:
                row(p, [tp / tg for tp, tg in zip(at[p], sub_at[g])])

    def one(tool, tol):
        m = pts[(pts["tool"] == tool) & np.isclose(pts["rtol"], tol, rtol=1e-9, atol=0)]
        return m.iloc[0] if len(m) else None

    dflt = next((d for d in DEFAULT_GS if d in names), DEFAULT_GS[-1])
    g, bo = one(dflt, 1e-8), one("Boost dopri5", 1e-8)
    if g is not None and bo is not None:
        print(f"\nequal tolerance, rtol = atol = 1e-8: Boost dopri5 {bo['wall_s']:.2f} s / {dflt} "
              f"{g['wall_s']:.2f} s = {bo['wall_s'] / g['wall_s']:.2f}× (errors {bo['error']:.1e} and {g['error']:.1e})")

    status = 0
    if a.smoke:
        tight = pts[pts["tool"] == dflt].sort_values("rtol")
        if len(tight):
            e = tight.iloc[0]["error"]
            ok = e <= 1e-6
            print(f"smoke: {dflt} at rtol {tight.iloc[0]['rtol']:.0e}: error {e:.2e} "
                  f"({'ok' if ok else 'BEYOND'} 1e-6)")
            status |= not ok
        q = quantile(e_refs, a.quantile)
        ok = q <= a.agree
        print(f"smoke: references agree to {q:.2e} ({'ok' if ok else 'BEYOND'} {a.agree:g})")
        status |= not ok
    return int(status)


def plot(a, pts, tools, n):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 6.5), dpi=110)
    styles = {"gearscan": ("-", "o"), "boost": ("--", "s"), "scipy": (":", "^")}
    for name, kind, _, _ in tools:
        g = pts[pts["tool"] == name].sort_values("rtol", ascending=False)
        g = g[np.isfinite(g["error"]) & (g["error"] > 0)]
        if not len(g):
            continue
        ls, mk = styles[kind]
        line, = ax.plot(g["error"], g["wall_s"], ls, marker=mk, ms=5, lw=1.6 if kind == "gearscan" else 1.2,
                        label=name + (" (extrapolated)" if kind == "scipy" else ""))
        for _, r in g.iloc[[0, -1]].iterrows():
            ax.annotate(f"{r['rtol']:.0e}", (r["error"], r["wall_s"]), textcoords="offset points", xytext=(4, 3),
                        fontsize=7, color=line.get_color())
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.invert_xaxis()
    ax.set_xlabel(f"error: q{a.quantile * 100:g} over periodic cases of max(rel. x_rms error, rel. strobe-state error)")
    ax.set_ylabel(f"wall time for {n} cases, s ({a.threads} threads)")
    ax.set_title(f"Work–precision, gear pair (paper preset), {a.n_omega}×{a.n_fp} cases (ω, f_p), "
                 f"{a.transient}+{a.record} periods", fontsize=10)
    ax.grid(True, which="major", alpha=0.4)
    ax.grid(True, which="minor", alpha=0.12)
    ax.legend(fontsize=8, loc="center left")
    fig.tight_layout()
    Path(a.png).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.png)
    print(f"figure: {a.png}" if getattr(a, "keep_png", True) else "figure: drawn, not kept (--smoke without --png)")


if __name__ == "__main__":
    sys.exit(main())
