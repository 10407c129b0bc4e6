#!/usr/bin/env python3
# /// script
# requires-python = ">=3.9"
# dependencies = ["pandas", "pyarrow"]
# ///
"""Check that two gearscan output directories hold the same tables.

Rows are compared as sets (each table sorted by all its columns), so two runs
agree when they produced the same rows with the same values, whatever the
chunking of the files: an interrupted-and-resumed run against an
uninterrupted one, or the union of n shards against one run. NaN equals NaN.

    python3 scripts/compare_tables.py A_DIR B_DIR [--tables cases strobe jumps windows]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd


def load(d: Path, table: str) -> pd.DataFrame | None:
    folder = d / table
    if not folder.is_dir() or not any(folder.glob("*.parquet")):
        return None
    df = pd.read_parquet(folder)
    return df.sort_values(list(df.columns), kind="mergesort").reset_index(drop=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--tables", nargs="+", default=["cases", "strobe", "jumps", "windows"])
    args = ap.parse_args()
    bad = []
    for t in args.tables:
        x, y = load(args.a, t), load(args.b, t)
        if x is None and y is None:
            continue
        if x is None or y is None:
            bad.append(f"{t}: present in only one directory")
        elif list(x.columns) != list(y.columns):
            bad.append(f"{t}: columns differ")
        elif len(x) != len(y):
            bad.append(f"{t}: {len(x)} rows vs {len(y)}")
        elif not x.equals(y):
            diff = (x != y) & ~(x.isna() & y.isna())
            cols = [c for c in x.columns if diff[c].any()]
            bad.append(f"{t}: values differ in {cols}")
        else:
            print(f"{t}: {len(x)} rows identical")
    for b in bad:
        print(f"DIFFER {b}", file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
