#!/usr/bin/env python3
# /// script
# requires-python = ">=3.9"
# dependencies = ["duckdb", "pandas"]
# ///
"""Example DuckDB queries on gearscan tables.

    python3 scripts/queries.py OUT_DIR [--query jumps|regimes|windows|basins|all]

- jumps:   jump frequencies against the line parameter (e.g. the load f_p),
           per direction: how the hysteresis loop moves with the load;
- regimes: the regime map of a scan as a pivot (rows: line value, columns:
           ω, cells: regime initial and period), from the up-sweeps;
- windows: coexistence windows per line;
- basins:  basin fractions per attractor (from `gearscan basin` output).
Each query is printed before its result, to copy into your own notebook.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import duckdb

QUERIES = {
    "jumps": """
        select line_param, line_value, direction, round(omega_jump, 5) as omega_jump,
               changed, round(x_rms_before, 4) as x_rms_before, round(x_rms_after, 4) as x_rms_after
        from '{d}/jumps/*.parquet'
        where changed like '%amplitude%'
        order by line_value, direction, omega_jump""",
    "regimes": """
        pivot (
            select line, round(omega, 4) as omega,
                   substr(regime, 1, 1) || period as cell
            from '{d}/cases/*.parquet' where direction = 'up'
        ) on omega using first(cell) group by line order by line""",
    "windows": """
        select line_param, line_value, omega_lo, omega_hi, points,
               round(x_rms_up, 4) as x_rms_up, period_up, class_up,
               round(x_rms_down, 4) as x_rms_down, period_down, class_down
        from '{d}/windows/*.parquet' order by line_value, omega_lo""",
    "basins": """
        select label, count(*) as n, round(count(*) / sum(count(*)) over (), 4) as fraction
        from '{d}/basins/*.parquet' group by label order by label""",
}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--query", choices=[*QUERIES, "all"], default="all")
    args = ap.parse_args()
    names = list(QUERIES) if args.query == "all" else [args.query]
    for name in names:
        table = {"regimes": "cases"}.get(name, name)
        if not any((args.out / table).glob("*.parquet")):
            if args.query != "all":
                print(f"{args.out}/{table} holds no Parquet files", file=sys.stderr)
                return 1
            continue
        sql = QUERIES[name].format(d=args.out)
        print(f"-- {name}:{sql}\n")
        print(duckdb.sql(sql).df().to_string(max_cols=30, max_colwidth=12))
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
