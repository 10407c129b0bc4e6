#!/usr/bin/env python3
# /// script
# requires-python = ">=3.9"
# dependencies = ["duckdb", "pandas", "pyarrow"]
# ///
"""Check that a gearscan output directory reads as tables with DuckDB and pandas.

Each table is a folder of Parquet files, OUT_DIR/<table>/*.parquet. For every
table named, this script

* counts the rows with DuckDB (``select count(*) from 'OUT_DIR/<table>/*.parquet'``)
  and with pandas (``pd.read_parquet('OUT_DIR/<table>')``) and checks they agree
  (and, for ``cases``, equal ``--expect-cases`` when given);
* checks the columns gearscan always writes exist with sane types in every
  file (Parquet schema), in the table as a whole (``describe`` in DuckDB,
  dtypes in pandas), and that the text columns hold known names;
* checks every file's key-value metadata carries ``gearscan.scenario`` as JSON
  (the same scenario in every file) and the version, commit and lane width.

It prints a short summary and exits with status 1 and a message naming each
problem when anything is wrong. Example:

    python3 scripts/check_tables.py out --tables cases strobe --expect-cases 6
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import duckdb
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

# Columns every file of a table has, by kind: "uint", "int", "float", "str" or
# "bool".
# Tables not listed here are checked for readability and metadata only.
# The gear model's own columns, which a zoo model's tables (`--model`, with a
# `model` column naming it) have instead of its parameters.
GEAR_ONLY = {"form", "ste", "xi", "eta", "f_p", "e_0", "a", "n_p"} | {
    "lambda_pa1", "phi_p1", "lambda_ga1", "phi_g1", "k_a1", "phi_k1", "e_r1", "phi_r1"
}

REQUIRED = {
    "cases": {
        "chain": "uint",
        "index": "uint",
        "form": "str",
        "ste": "str",
        **{p: "float" for p in ["omega", "xi", "eta", "f_p", "e_0", "a", "n_p"]},
        **{p: "float" for p in ["lambda_pa1", "phi_p1", "lambda_ga1", "phi_g1"]},
        **{p: "float" for p in ["k_a1", "phi_k1", "e_r1", "phi_r1"]},
        **{c: "float" for c in ["x_mean", "x_rms", "x_std", "x_min", "x_max"]},
        "regime": "str",
        "impacts_per_period": "float",
        "period": "uint",
        "lyap_1": "float",
        "lyap_2": "float",
        "lyap_sum_residual": "float",
        "class": "str",
        "status": "str",
        "transient": "uint",
        "record": "uint",
        "steps": "uint",
        "rejected": "uint",
        "x_end": "float",
        "v_end": "float",
    },
    "strobe": {
        "chain": "uint",
        "index": "uint",
        "omega": "float",
        "k": "uint",
        "x": "float",
        "v": "float",
    },
    "basins": {
        "omega": "float",
        "ix": "uint",
        "iv": "uint",
        "x0": "float",
        "v0": "float",
        "label": "int",
        "period": "uint",
        "class": "str",
        "x_rms": "float",
        "periods": "uint",
        "rounds": "uint",
    },
    "attractors": {
        "omega": "float",
        "label": "int",
        "period": "uint",
        "regime": "str",
        "class": "str",
        "x_mean": "float",
        "x_rms": "float",
        "x_min": "float",
        "x_max": "float",
        "lyap_1": "float",
        "basin_fraction": "float",
        "count": "uint",
        "x0": "float",
        "v0": "float",
        "orbit_x": "str",
        "orbit_v": "str",
    },
    "windows": {
        "line": "uint",
        "source": "str",
        "omega_lo": "float",
        "omega_hi": "float",
        "points": "uint",
        "confirmed": "bool",
    },
    "starts": {
        "start": "uint",
        "x0": "float",
        "v0": "float",
        "label": "int",
        "omega": "float",
        "x_rms": "float",
        "period": "uint",
        "status": "str",
    },
    "branches": {
        "branch": "uint",
        "index": "uint",
        "arclength": "float",
        "omega": "float",
        "period": "uint",
        "stable": "bool",
        **{c: "float" for c in ["mu1_re", "mu1_im", "mu2_re", "mu2_im", "det_residual"]},
        "newton_iterations": "uint",
        **{c: "float" for c in ["x_rms", "x_min", "x_max"]},
        "regime": "str",
        "x0": "float",
        "v0": "float",
    },
    "bifurcations": {
        "branch": "uint",
        "kind": "str",
        "omega": "float",
        "period": "uint",
        **{c: "float" for c in ["x_rms", "x_min", "x_max"]},
        **{c: "float" for c in ["mu1_re", "mu1_im", "mu2_re", "mu2_im"]},
        **{c: "float" for c in ["x0", "v0", "arclength", "edge"]},
        "child": "int",
    },
    "trace": {
        "t": "float",
        "period": "uint",
        "phase": "float",
        "x": "float",
        "xd": "float",
        "y": "float",
        "yd": "float",
        "e": "float",
        "contact": "str",
    },
}

# The names gearscan writes into its text columns (record.rs, model.rs, trace.rs).
KNOWN_VALUES = {
    "form": {"relative", "absolute"},
    "ste": {"sine", "parabolic"},
    "regime": {"no_impact", "single_sided", "double_sided", "unbounded"},
    "class": {"periodic", "quasi_periodic", "chaotic", "unconverged", "aperiodic", "unbounded"},
    "status": {"ok", "diverged", "stalled"},
    "contact": {"back", "free", "drive"},
    "source": {"sweeps", "starts"},
    "kind": {"fold", "period_doubling", "grazing"},
}

DUCKDB_TYPES = {
    "uint": {"UTINYINT", "USMALLINT", "UINTEGER", "UBIGINT"},
    "int": {"TINYINT", "SMALLINT", "INTEGER", "BIGINT"},
    "float": {"DOUBLE", "FLOAT"},
    "str": {"VARCHAR"},
    "bool": {"BOOLEAN"},
}

ARROW_TYPES = {
    "uint": pa.types.is_unsigned_integer,
    "int": pa.types.is_signed_integer,
    "float": pa.types.is_floating,
    "str": lambda t: pa.types.is_string(t) or pa.types.is_large_string(t),
    "bool": pa.types.is_boolean,
}

META_KEYS = [
    "gearscan.scenario",
    "gearscan.version",
    "gearscan.commit",
    "gearscan.lane_width",
    "gearscan.kernel",
]


def pandas_kind_ok(dtype, kind: str) -> bool:
    """Whether a pandas dtype fits a column kind."""
    api = pd.api.types
    if kind == "uint":
        return api.is_unsigned_integer_dtype(dtype)
    if kind == "int":
        return api.is_signed_integer_dtype(dtype)
    if kind == "float":
        return api.is_float_dtype(dtype)
    if kind == "bool":
        return api.is_bool_dtype(dtype)
    return api.is_string_dtype(dtype) or api.is_object_dtype(dtype)


def sql_string(text: str) -> str:
    """A SQL string literal."""
    return "'" + text.replace("'", "''") + "'"


def check_table(out: Path, table: str, problems: list[str]) -> dict | None:
    """Check one table folder; append problems; return its summary or None."""
    folder = out / table
    if not folder.is_dir():
        problems.append(f"{table}: no folder {folder}")
        return None
    files = sorted(folder.glob("*.parquet"))
    if not files:
        problems.append(f"{table}: no *.parquet files in {folder}")
        return None
    leftovers = sorted(p.name for p in folder.glob(".*.tmp"))
    if leftovers:
        print(f"warning: {table}: temporary files left by an interrupted write: {leftovers}")

    glob = sql_string(str(folder / "*.parquet"))
    try:
        n_duck = duckdb.sql(f"select count(*) from {glob}").fetchall()[0][0]
        described = duckdb.sql(f"describe select * from {glob}").fetchall()
        duck_types = {row[0]: row[1] for row in described}
    except duckdb.Error as e:
        problems.append(f"{table}: DuckDB cannot read {folder}/*.parquet: {e}")
        return None
    try:
        frame = pd.read_parquet(folder)
    except Exception as e:  # pyarrow raises many types; any is a failure here
        problems.append(f"{table}: pandas cannot read {folder}: {e}")
        return None

    if len(frame) != n_duck:
        problems.append(f"{table}: DuckDB counts {n_duck} rows, pandas {len(frame)}")
    zoo = "model" in duck_types
    required = {c: k for c, k in REQUIRED.get(table, {}).items() if not (zoo and c in GEAR_ONLY)}
    for column, kind in required.items():
        if column not in duck_types:
            problems.append(f"{table}: column `{column}` is missing")
            continue
        if duck_types[column] not in DUCKDB_TYPES[kind]:
            problems.append(
                f"{table}: column `{column}` is {duck_types[column]} in DuckDB, expected {kind}"
            )
        if column not in frame.columns:
            problems.append(f"{table}: column `{column}` is missing in pandas")
        elif not pandas_kind_ok(frame[column].dtype, kind):
            problems.append(
                f"{table}: column `{column}` is {frame[column].dtype} in pandas, expected {kind}"
            )
    for column, known in KNOWN_VALUES.items():
        if column in REQUIRED.get(table, {}) and column in frame.columns:
            unknown = set(frame[column].dropna().unique()) - known
            if unknown:
                problems.append(f"{table}: column `{column}` holds unknown values {sorted(unknown)}")

    scenarios = set()
    meta = {}
    for f in files:
        # Per file: a table read as a whole takes its schema from one file.
        md = pq.read_metadata(f)
        schema = md.schema.to_arrow_schema()
        for column, kind in required.items():
            if column not in schema.names:
                problems.append(f"{table}: {f.name} lacks column `{column}`")
            elif not ARROW_TYPES[kind](schema.field(column).type):
                found = schema.field(column).type
                problems.append(f"{table}: {f.name}: column `{column}` is {found}, expected {kind}")
        kv = {k.decode(): v.decode() for k, v in (md.metadata or {}).items()}
        missing = [k for k in META_KEYS if k not in kv]
        if missing:
            problems.append(f"{table}: {f.name} lacks metadata {missing}")
            continue
        try:
            json.loads(kv["gearscan.scenario"])
        except json.JSONDecodeError as e:
            problems.append(f"{table}: {f.name}: gearscan.scenario is not JSON ({e})")
            continue
        scenarios.add(kv["gearscan.scenario"])
        meta = {k: kv[k] for k in META_KEYS}
    if len(scenarios) > 1:
        problems.append(f"{table}: its files carry {len(scenarios)} different scenarios")
    return {"files": len(files), "rows": n_duck, "columns": len(duck_types), "meta": meta}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out_dir", type=Path, help="a gearscan output directory (--out)")
    parser.add_argument(
        "--tables",
        nargs="+",
        default=["cases", "strobe"],
        metavar="TABLE",
        help="table folders to check (default: cases strobe)",
    )
    parser.add_argument(
        "--expect-cases", type=int, metavar="N", help="the number of rows the cases table must have"
    )
    args = parser.parse_args()

    if not args.out_dir.is_dir():
        print(f"error: {args.out_dir} is not a directory", file=sys.stderr)
        return 1
    problems: list[str] = []
    summaries = {t: check_table(args.out_dir, t, problems) for t in args.tables}
    if args.expect_cases is not None:
        cases = summaries.get("cases")
        if "cases" not in args.tables:
            problems.append("--expect-cases needs the cases table in --tables")
        elif cases is not None and cases["rows"] != args.expect_cases:
            problems.append(f"cases: {cases['rows']} rows, expected {args.expect_cases}")
    scenarios = {s["meta"].get("gearscan.scenario") for s in summaries.values() if s and s["meta"]}
    if len(scenarios) > 1:
        problems.append(f"the tables carry {len(scenarios)} different scenarios")

    for table, s in summaries.items():
        if s:
            print(f"{table:<10} {s['files']:>4} files {s['rows']:>10} rows {s['columns']:>4} columns")
    meta = next((s["meta"] for s in summaries.values() if s and s["meta"]), None)
    if meta:
        scenario = meta["gearscan.scenario"]
        short = scenario if len(scenario) <= 70 else scenario[:67] + "..."
        print(
            f"gearscan {meta['gearscan.version']}, commit {meta['gearscan.commit']}, "
            f"lane width {meta['gearscan.lane_width']}, kernel {meta['gearscan.kernel']}, "
            f"scenario {short}"
        )
    if problems:
        print(f"FAILED: {len(problems)} problem(s) in {args.out_dir}:", file=sys.stderr)
        for p in problems:
            print(f"  - {p}", file=sys.stderr)
        return 1
    print("OK")
    return 0


if __name__ == "__main__":
    sys.exit(main())
