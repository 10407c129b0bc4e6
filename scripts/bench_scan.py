#!/usr/bin/env python3
"""Thread scaling of a whole `gearscan scan`: 1 thread vs 2 threads, side by side.

Runs the same scan (the built-in `default` scenario unless narrowed) with
`--threads 1` and `--threads 2`, alternating, `--repeat` times each, into
fresh temporary directories, and prints the median wall times, cases per
second, the ratio, and the share of the two cores the 2-thread runs kept
busy (CPU time / (2 × wall), which other load on the host disturbs far
less than the times). The tables of the two runs are compared too: a
lane's result must not depend on the thread count, so they must be
identical. With `--baseline BIN` every run is also made with that binary,
in turn with this one, and the baseline/this ratios of the medians (and
fastest runs) are printed; `--grid` times the work–precision grid
(`gearscan grid`, 2048 cases of the paper preset at rtol 1e-4, Lyapunov
off) instead of the scan.

    python3 scripts/bench_scan.py                 # the default scan, 3 repeats
    python3 scripts/bench_scan.py --smoke         # a small scan, seconds
    python3 scripts/bench_scan.py --grid --baseline OLD/gearscan --repeat 10
"""

from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parent.parent


# The work–precision grid (scripts/work_precision.py) at its loosest gearscan point.
GRID = ["grid", "--preset", "paper", "--form", "relative", "--ste", "sine", "--omega", "0.1:2:64",
        "--fp", "0.5:3:32", "--transient", "200", "--record", "50", "--lyapunov", "off",
        "--rtol", "1e-4", "--atol", "1e-4", "--extend", "0"]


def run(binary: Path, args: list[str], threads: int, out: Path) -> tuple[float, float]:
    """Wall time and CPU time (user + system) of one run."""
    cmd = [str(binary), *args, "--threads", str(threads), "--quiet", "--out", str(out)]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def table(out: Path, name: str) -> pd.DataFrame:
    frame = pd.read_parquet(out / name)
    keys = [c for c in ("line", "direction", "chain", "index", "k") if c in frame.columns]
    return frame.sort_values(keys).reset_index(drop=True)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--binary", type=Path, default=ROOT / "target/release/gearscan")
    p.add_argument("--baseline", type=Path, help="another gearscan binary, timed in turn with --binary")
    p.add_argument("--grid", action="store_true", help="the work–precision grid instead of the scan")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--smoke", action="store_true", help="a small scan (seconds)")
    p.add_argument("scan_args", nargs="*", help="extra arguments of `gearscan scan` (or `grid`)")
    a = p.parse_args()
    args = (GRID if a.grid else ["scan"]) + list(a.scan_args)
    if a.smoke:
        if not a.grid:
            args += ["--omega", "0.7:0.9:41", "--line", "f_p", "--values", "0.161:0.181:4"]
        a.repeat = 1
    bins = {"this": a.binary} | ({"baseline": a.baseline} if a.baseline else {})
    times = {(b, t): [] for b in bins for t in (1, 2)}
    busy = {(b, t): [] for b in bins for t in (1, 2)}
    cpus = {(b, t): [] for b in bins for t in (1, 2)}
    tables = ("cases", "strobe") if a.grid else ("cases", "strobe", "jumps", "windows")
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(a.repeat):
            for threads in (1, 2):
                for b, binary in bins.items():
                    wall, cpu = run(binary, args, threads, Path(tmp) / f"{b}-t{threads}-{r}")
                    times[b, threads].append(wall)
                    busy[b, threads].append(cpu / (threads * wall))
                    cpus[b, threads].append(cpu)
        first = Path(tmp) / "this-t1-0"
        cases = len(pd.read_parquet(first / "cases"))
        same = all(table(first, t).equals(table(Path(tmp) / "this-t2-0", t)) for t in tables)
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"{' '.join(args)}: {cases} cases, {a.repeat} run(s) each")
    for b, binary in bins.items():
        for t in (1, 2):
            runs = ", ".join(f"{x:.2f}" for x in times[b, t])
            print(f"  {b:8} {t} thread{'s' if t > 1 else ' '}: {med[b, t]:7.2f} s  {cases / med[b, t]:8.0f} cases/s"
                  f"  (runs: {runs})")
        # Other load on the host only slows a run: the fastest runs and the
        # runs made one after the other say more than the medians when it varies.
        pairs = statistics.median(x / y for x, y in zip(times[b, 1], times[b, 2]))
        print(f"  {b:8} 2 threads / 1 thread: {med[b, 1] / med[b, 2]:.2f}x"
              f" (fastest runs: {min(times[b, 1]) / min(times[b, 2]):.2f}x,"
              f" median of the {a.repeat} side-by-side pairs: {pairs:.2f}x)")
        # CPU time / (threads × wall): the share of the cores the run kept
        # busy, which other load on the host changes far less than the times.
        print(f"  {b:8} cores busy, 2 threads: {statistics.median(busy[b, 2]):.3f}"
              f" (runs: {', '.join(f'{x:.3f}' for x in busy[b, 2])})")
        # The ratio is 2 × busy / this: above 1 when the 2-thread runs did
        # more work, or the host gave each of their CPU seconds less speed.
        cpu = statistics.median(cpus[b, 2]) / statistics.median(cpus[b, 1])
        print(f"  {b:8} CPU time, 2 threads / 1 thread: {cpu:.3f}")
    if a.baseline:
        for t in (1, 2):
            fast = min(times["baseline", t]) / min(times["this", t])
            print(f"  baseline / this, {t} thread{'s' if t > 1 else ''}: {med['baseline', t] / med['this', t]:.2f}x"
                  f" (fastest runs: {fast:.2f}x)")
    print(f"  tables identical for 1 and 2 threads: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
