#!/usr/bin/env python3
# /// script
# requires-python = ">=3.9"
# dependencies = ["duckdb"]
# ///
"""Files, bytes and DuckDB query times of a large scan directory.

    python3 scripts/scale_queries.py DIR [--omega LO HI] [--fp LO HI]

Prints, per table, the number of Parquet files and their bytes, then times
(wall, one DuckDB connection, the OS cache as it is) for: count(*) of
`cases` and `strobe`, a group-by over `class`, and a filtered window query
(the cases in a small ω × f_p window, each with the change of x_rms from its
neighbour in ω: lag() over f_p ordered by ω), which DuckDB answers from the
row groups whose min/max statistics overlap the window. docs/PERFORMANCE.md
quotes its output for the 10⁶-case grid.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import duckdb


def timed(con, what: str, sql: str) -> None:
    t = time.perf_counter()
    rows = con.sql(sql).fetchall()
    dt = time.perf_counter() - t
    shown = rows if len(rows) <= 6 else rows[:5] + [("…",)]
    print(f"{dt:7.3f} s  {what}: {shown}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", type=Path)
    ap.add_argument("--omega", nargs=2, type=float, default=[0.90, 0.95])
    ap.add_argument("--fp", nargs=2, type=float, default=[0.15, 0.16])
    a = ap.parse_args()
    for t in sorted(p.name for p in a.dir.iterdir() if p.is_dir()):
        files = list((a.dir / t).glob("*.parquet"))
        size = sum(f.stat().st_size for f in files)
        if files:
            print(f"{t:>13}: {len(files):6d} files, {size / 1e6:9.1f} MB")
    con = duckdb.connect()
    cases = f"'{a.dir}/cases/*.parquet'"
    strobe = f"'{a.dir}/strobe/*.parquet'"
    timed(con, "count(*) cases", f"select count(*) from {cases}")
    timed(con, "count(*) strobe", f"select count(*) from {strobe}")
    timed(
        con,
        "group by class",
        f"select class, count(*) from {cases} group by class order by 2 desc",
    )
    (o0, o1), (f0, f1) = a.omega, a.fp
    timed(
        con,
        f"window query, omega in [{o0}, {o1}], f_p in [{f0}, {f1}]",
        f"""select count(*), max(abs(dx)) from (
              select x_rms - lag(x_rms) over (partition by f_p order by omega) as dx
              from {cases}
              where omega between {o0} and {o1} and f_p between {f0} and {f1})""",
    )
    timed(
        con,
        f"strobe samples with f_p in [{f0}, {f1}] (join on chain)",
        f"""select count(*), avg(s.x) from {strobe} s join (
              select chain from {cases} where f_p between {f0} and {f1}) c
            using (chain)""",
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
