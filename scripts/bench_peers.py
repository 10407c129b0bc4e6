#!/usr/bin/env python3
"""Benchmark gearscan against the tools a researcher would otherwise use.

Runs the same gear cases (one line of ω of a preset, relative form, sine STE,
fixed transient and record periods, Lyapunov exponents off) through

  * gearscan (`gearscan grid`, whole CLI run timed, Parquet read back),
  * a C++ program on Boost.Odeint's runge_kutta_dopri5 with OpenMP over cases
    (scripts/peers/gear_odeint.cpp, built here with g++ -O3 -march=native
    -fopenmp into a temporary directory), with Odeint's default error norm
    and, as a second row, with gearscan's norm,
  * SciPy `solve_ivp(method='RK45')` on an evenly spread subset of the cases,
    one process per thread (multiprocessing), its rate extrapolated to the
    whole set,

all at the same rtol/atol and from the same initial state (gearscan's rest
state), and compares x_rms with gearscan's over the cases gearscan finds
periodic with a period that divides the record (where the averaging windows
are identical and the dynamics is not chaotic).

Every peer computes x_mean and x_rms as gearscan does: quadrature states
Q1 = ∫(x − c), Q2 = ∫(x − c)² (c = x at the start of the record) integrated
with the solution over the record window.

    python3 scripts/bench_peers.py                 # the full table (~1–2 min)
    python3 scripts/bench_peers.py --smoke         # seconds; exit 1 on disagreement

Needs: g++ with OpenMP, libboost-dev (Debian), scipy, pandas, pyarrow.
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

ROOT = Path(__file__).resolve().parent.parent
CPP = ROOT / "scripts" / "peers" / "gear_odeint.cpp"
PRESET_FP = {"paper": 2.0, "paper-light": 0.171}
PARAM_COLS = ["omega", "xi", "eta", "f_p", "lambda_pa1", "phi_p1", "lambda_ga1", "phi_g1",
              "k_a1", "phi_k1", "e_0", "e_r1", "phi_r1"]


def rest_state(f_p, eta):
    """gearscan's default initial state: static deflection under the mean load."""
    load = f_p * (1.0 + eta)
    x = 1.0 + load if load > 0 else (-1.0 + load if load < 0 else 0.0)
    return x, 0.0


# ---------------------------------------------------------------- SciPy peer
def scipy_case(job):
    """One case with solve_ivp (RK45, or the method named sixth in the job):
    transient, then record with quadratures; also the state at the record's end."""
    from scipy.integrate import solve_ivp

    p, n_t, n_s, rtol, atol = job[:5]
    method = job[5] if len(job) > 5 else "RK45"
    w, xi, eta, f_p = p["omega"], p["xi"], p["eta"], p["f_p"]
    split = lambda a, ph: (a * math.cos(ph), a * math.sin(ph))
    pc, ps = split(p["lambda_pa1"], p["phi_p1"])
    gc, gs = split(p["lambda_ga1"], p["phi_g1"])
    kc, ks = split(p["k_a1"], p["phi_k1"])
    ec, es = split(p["e_r1"], p["phi_r1"])
    two_xi, inv1 = 2.0 * xi, 1.0 / (1.0 + eta)
    w2 = w * w
    sin, cos = math.sin, math.cos
    shift = [0.0]

    def rhs(t, y):
        th = w * t
        s, c = sin(th), cos(th)
        lp = 1.0 + pc * c - ps * s
        lg = 1.0 + gc * c - gs * s
        k = 1.0 + kc * c - ks * s
        edd = -w2 * (ec * c - es * s)
        lam = lp * lp + eta * lg * lg
        x, v = y[0], y[1]
        fx = x - 1.0 if x > 1.0 else (x + 1.0 if x < -1.0 else 0.0)
        u = x - shift[0]
        return [v, f_p * (lp + eta * lg) - edd - two_xi * lam * v - lam * k * inv1 * fx, u, u * u]

    T = 2.0 * math.pi / w
    x0, v0 = rest_state(f_p, eta)
    t0 = time.perf_counter()
    a = solve_ivp(rhs, (0.0, n_t * T), [x0, v0, 0.0, 0.0], method=method, rtol=rtol, atol=atol)
    c = a.y[0, -1]
    shift[0] = c
    b = solve_ivp(rhs, (n_t * T, (n_t + n_s) * T), [c, a.y[1, -1], 0.0, 0.0], method=method,
                  rtol=rtol, atol=atol)
    secs = time.perf_counter() - t0
    tw = n_s * T
    m, q2 = b.y[2, -1] / tw, b.y[3, -1] / tw
    ok = a.status == 0 and b.status == 0
    return {"x_mean": c + m, "x_rms": math.sqrt(max(0.0, q2 + c * (2 * m + c))) if ok else math.nan,
            "nfev": a.nfev + b.nfev, "secs": secs,
            "x_end": b.y[0, -1] if ok else math.nan, "v_end": b.y[1, -1] if ok else math.nan}


def _import_scipy(*_):
    import scipy.integrate  # noqa: F401


# ---------------------------------------------------------------- runners
def run_gearscan(exe, a, out):
    cmd = [str(exe), "grid", "--preset", a.preset, "--omega", f"{a.omega_lo}:{a.omega_hi}:{a.cases}",
           "--fp", repr(a.fp), "--rtol", repr(a.rtol), "--atol", repr(a.atol),
           "--transient", str(a.transient), "--record", str(a.record), "--lyapunov", "off",
           # exactly transient + record periods, as the peers integrate
           # (no extra records for a case still closing in)
           "--extend", "0",
           "--threads", str(a.threads), "--quiet", "--out", str(out)]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"gearscan failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr}{r.stdout}")
    m = re.search(r"grid: (\d+) cases in ([0-9.]+) s", r.stdout + r.stderr)
    inner = float(m.group(2)) if m else math.nan
    return wall, inner, cmd


def read_gearscan(out):
    d = pd.read_parquet(out / "cases").sort_values("chain").reset_index(drop=True)
    extra = [c for c in d.columns if re.fullmatch(r"(lambda_pa|phi_p|lambda_ga|phi_g|k_a|phi_k|e_r|phi_r)([2-9]|\d\d+)", c)]
    if extra and (d[extra].abs().to_numpy() != 0).any():
        sys.exit(f"peers model first harmonics only; the cases carry {extra}")
    if set(d["form"]) != {"relative"} or set(d["ste"]) != {"sine"}:
        sys.exit("peers model the relative form with the sine STE only")
    return d


def boost_input(d, a):
    lines = []
    for _, r in d.iterrows():
        x0, v0 = rest_state(r["f_p"], r["eta"])
        vals = [repr(float(r[c])) for c in PARAM_COLS] + [repr(x0), repr(v0), str(a.transient), str(a.record)]
        lines.append(" ".join(vals))
    return "\n".join(lines) + "\n"


def run_boost(exe, inp, a, norm, stepper="dopri5"):
    cmd = [str(exe), "--rtol", repr(a.rtol), "--atol", repr(a.atol), "--threads", str(a.threads), "--norm", norm,
           "--stepper", stepper]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, input=inp, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"gear_odeint failed ({r.returncode}): {r.stderr}")
    inner = float(re.search(r"integration_s ([0-9.]+)", r.stderr).group(1))
    rows = [l.split() for l in r.stdout.splitlines()]
    res = pd.DataFrame({"x_mean": [float(x[1]) for x in rows], "x_rms": [float(x[2]) for x in rows],
                        "steps": [int(x[3]) for x in rows], "rejected": [int(x[4]) for x in rows],
                        "x_end": [float(x[5]) for x in rows], "v_end": [float(x[6]) for x in rows]})
    return wall, inner, res


def build_boost(build_dir):
    exe = build_dir / "gear_odeint"
    cmd = ["g++", "-O3", "-march=native", "-fopenmp", "-std=c++17", str(CPP), "-o", str(exe)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"building the Boost.Odeint peer failed:\n{' '.join(cmd)}\n{r.stderr}\n"
                 "(Debian: apt-get install -y libboost-dev)")
    return exe


def rel_diff(peer, ref):
    return np.abs(np.asarray(peer) - np.asarray(ref)) / np.abs(np.asarray(ref))


# ---------------------------------------------------------------- main
def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--smoke", action="store_true", help="a few cases and periods (seconds), for CI")
    ap.add_argument("--preset", default="paper", choices=sorted(PRESET_FP))
    ap.add_argument("--omega", default="0.2:1.0", help="ω range LO:HI of the line of cases")
    ap.add_argument("--cases", type=int, default=1024, help="cases for gearscan and Boost")
    ap.add_argument("--scipy-cases", type=int, default=16, help="evenly spread subset run by SciPy")
    ap.add_argument("--transient", type=int, default=200)
    ap.add_argument("--record", type=int, default=64, help="recorded periods (a power of 2 keeps period-2^k cases comparable)")
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--atol", type=float, default=1e-8)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3, help="alternating runs of gearscan and Boost; the median is reported")
    ap.add_argument("--tol", type=float, default=1e-6, help="largest relative x_rms difference accepted")
    ap.add_argument("--reference", type=int, default=128, help="cases also run by Boost.Odeint at --ref-tol")
    ap.add_argument("--ref-tol", type=float, default=1e-12, help="rtol = atol of the reference run")
    ap.add_argument("--gearscan", default=str(ROOT / "target" / "release" / "gearscan"))
    a = ap.parse_args()
    if a.smoke:
        a.cases, a.scipy_cases, a.transient, a.record, a.repeat, a.reference = 16, 4, 20, 8, 1, 16
    a.omega_lo, a.omega_hi = (float(x) for x in a.omega.split(":"))
    a.fp = PRESET_FP[a.preset]

    tmp = Path(tempfile.mkdtemp(prefix="gearscan-peers-"))
    try:
        return bench(a, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def bench(a, tmp):
    exe = build_boost(tmp)
    print(f"cases: preset {a.preset} (f_p = {a.fp}), relative form, sine STE, ω ∈ [{a.omega_lo}, {a.omega_hi}] "
          f"× {a.cases}, transient {a.transient} + record {a.record} periods, rtol {a.rtol:g}, atol {a.atol:g}, "
          f"Lyapunov off, {a.threads} threads", flush=True)

    # gearscan and both Boost variants alternate, so that load from elsewhere
    # on the machine hits them alike; medians are reported.
    gs_times, b_times, b2_times = [], [], []
    d = None
    for k in range(a.repeat):
        out = tmp / f"gs-{k}"
        wall, inner, cmd = run_gearscan(a.gearscan, a, out)
        gs_times.append((wall, inner))
        if d is None:
            d = read_gearscan(out)
            inp = boost_input(d, a)
        shutil.rmtree(out, ignore_errors=True)
        w1, i1, b = run_boost(exe, inp, a, "odeint")
        b_times.append((w1, i1))
        w2, i2, b2 = run_boost(exe, inp, a, "rms2")
        b2_times.append((w2, i2))
    n = len(d)
    print("gearscan: " + " ".join(cmd[:-1] + ["DIR"]), flush=True)

    # Comparable cases: periodic with a period dividing the record, so every
    # tool averages over the same window (gearscan averages over the last
    # whole number of periods), and the dynamics is not chaotic.
    per = d["period"].to_numpy()
    comparable = ((d["status"] == "ok") & (per > 0) & (a.record % np.maximum(per, 1) == 0)).to_numpy()
    n_cmp = int(comparable.sum())

    # SciPy on an evenly spread subset, one process per thread.
    sub = np.unique(np.linspace(0, n - 1, a.scipy_cases).round().astype(int))
    jobs = [({c: float(d.loc[i, c]) for c in PARAM_COLS}, a.transient, a.record, a.rtol, a.atol) for i in sub]
    with Pool(a.threads, initializer=_import_scipy) as pool:
        pool.map(_import_scipy, range(a.threads))  # workers started and SciPy imported before timing
        t0 = time.perf_counter()
        sp = pool.map(scipy_case, jobs, chunksize=1)
        sp_wall = time.perf_counter() - t0
    sp_cpu = sum(r["secs"] for r in sp)
    sp_x = np.full(n, math.nan)
    sp_x[sub] = [r["x_rms"] for r in sp]

    # Reference: Boost.Odeint at rtol = atol = --ref-tol on a spread subset
    # (SciPy's cases included), to tell which tool is off when they disagree.
    ref_idx = np.union1d(np.unique(np.linspace(0, n - 1, min(a.reference, n)).round().astype(int)), sub)
    ra = argparse.Namespace(**{**vars(a), "rtol": a.ref_tol, "atol": a.ref_tol})
    ref_inp = "".join(inp.splitlines(keepends=True)[i] for i in ref_idx)
    _, _, rb = run_boost(exe, ref_inp, ra, "odeint")
    ref = np.full(n, math.nan)
    ref[ref_idx] = rb["x_rms"].to_numpy()

    gs = d["x_rms"].to_numpy()

    def vs(x, base):
        """(max relative difference, cases within tol, cases) over the comparable cases both have."""
        m = comparable & ~np.isnan(x) & ~np.isnan(base)
        r = rel_diff(x[m], base[m])
        return (float(r.max()) if r.size else math.nan), int((r <= a.tol).sum()), int(m.sum())

    gs_wall = statistics.median(t[0] for t in gs_times)
    gs_inner = statistics.median(t[1] for t in gs_times)
    gs_rate = n / gs_wall
    rows = []
    steps_gs = float(np.mean(d["steps"] + d["rejected"]))
    rows.append(("gearscan, whole CLI run", a.threads, n, gs_wall, 1.0, None, vs(gs, ref), steps_gs))
    rows.append(("gearscan, its own timer", a.threads, n, gs_inner, gs_rate / (n / gs_inner), None, None, None))
    agreement = {}
    for name, times, res in (("Boost.Odeint, odeint norm", b_times, b),
                             ("Boost.Odeint, gearscan norm", b2_times, b2)):
        w = statistics.median(t[0] for t in times)
        i = statistics.median(t[1] for t in times)
        x = res["x_rms"].to_numpy()
        agreement[name] = vs(x, gs)
        st = float(np.mean(res["steps"] + res["rejected"]))
        rows.append((name + ", whole process", a.threads, n, w, gs_rate / (n / w), agreement[name], vs(x, ref), st))
        rows.append((name + ", OpenMP loop", a.threads, n, i, gs_rate / (n / i), None, None, None))
    sp_rate = len(sub) / sp_wall
    agreement["SciPy RK45"] = vs(sp_x, gs)
    sp_steps = float(np.mean([(r["nfev"] - 2) / 6 for r in sp]))
    rows.append((f"SciPy RK45, {a.threads} processes", a.threads, len(sub), sp_wall, gs_rate / sp_rate,
                 agreement["SciPy RK45"], vs(sp_x, ref), sp_steps))
    rows.append(("SciPy RK45, 1 process (sum of solve_ivp)", 1, len(sub), sp_cpu, gs_rate / (len(sub) / sp_cpu),
                 None, None, None))

    def fmt(v):
        if v is None:
            return f"{'':>14s} {'':>9s}"
        mx, ok, m = v
        return f"{mx:14.2e} {ok:4d}/{m:<4d}"

    print(f"\n{'tool':43s} {'thr':>3s} {'cases':>5s} {'wall s':>8s} {'cases/s':>9s} {'gs ×':>7s} "
          f"{'Δx_rms vs gs':>14s} {'≤tol':>9s} {'err vs ref':>14s} {'≤tol':>9s} {'steps/case':>10s}")
    for name, thr, cases, wall, ratio, ag, er, st in rows:
        print(f"{name:43s} {thr:3d} {cases:5d} {wall:8.3f} {cases / wall:9.2f} {ratio:7.1f} {fmt(ag)} {fmt(er)} "
              f"{'' if st is None else f'{st:.0f}':>10s}")
    print(f"""
gs ×: gearscan's cases/s (whole CLI run, {a.threads} threads) divided by the row's. gearscan's own timer
  covers integration and Parquet writing, not process start-up (it prints no integration-only time).
SciPy ran {len(sub)} of the {n} cases (evenly spread in ω); its rate is extrapolated to the whole set.
Δx_rms vs gs: largest relative x_rms difference from gearscan, and how many cases are within --tol {a.tol:g}.
err vs ref: the same against Boost.Odeint at rtol = atol = {a.ref_tol:g} on {len(ref_idx)} spread cases.
Only cases gearscan finds periodic with a period dividing the record are compared ({n_cmp} of {n};
  periods {dict(sorted((int(k), int(v)) for k, v in d['period'].value_counts().items()))}). steps/case: accepted + rejected.
runs (wall s): gearscan {', '.join(f'{w:.3f}' for w, _ in gs_times)}; Boost {', '.join(f'{w:.3f}' for w, _ in b_times)}; \
Boost gearscan-norm {', '.join(f'{w:.3f}' for w, _ in b2_times)}""")
    med = []
    for name, x in (("gearscan", gs), ("Boost odeint norm", b["x_rms"].to_numpy()),
                    ("Boost gearscan norm", b2["x_rms"].to_numpy()), ("SciPy", sp_x)):
        m = comparable & ~np.isnan(x) & ~np.isnan(ref)
        if m.any():
            med.append(f"{name} {np.median(rel_diff(x[m], ref[m])):.1e}")
    print("median relative error vs ref: " + ", ".join(med))
    om = d["omega"].to_numpy()
    for name, x in (("Boost.Odeint, odeint norm", b["x_rms"].to_numpy()), ("gearscan vs ref", gs)):
        base = gs if name.startswith("Boost") else ref
        m = comparable & ~np.isnan(base) & (rel_diff(x, base) > a.tol)
        if m.any():
            print(f"{name}: beyond {a.tol:g} at {int(m.sum())} cases, ω ∈ [{om[m].min():.4f}, {om[m].max():.4f}]")

    bad = [f"{k}: largest relative x_rms difference from gearscan {v[0]:.3g} ({v[2] - v[1]} of {v[2]} cases "
           f"beyond {a.tol:g})" for k, v in agreement.items() if v[2] == 0 or not (v[0] <= a.tol)]
    if bad:
        print("DISAGREEMENT:\n  " + "\n  ".join(bad))
        return 1
    print(f"agreement: every peer's x_rms within {a.tol:g} relative of gearscan's on the compared cases")
    return 0


if __name__ == "__main__":
    sys.exit(main())
