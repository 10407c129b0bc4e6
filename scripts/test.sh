#!/usr/bin/env bash
# The tests, as the README gives them: the set-up beyond Rust
# (scripts/setup.sh), the Rust tests (`cargo test --release --locked`, with
# any arguments of this script passed on; they need Rust only), then the
# interop checks with the release binary: a small scan, a basin and a trace,
# their tables read by DuckDB and pandas (scripts/check_tables.py), and the
# example queries on the scan (scripts/queries.py). Honours CARGO_TARGET_DIR.
# Stops at the first failure with a non-zero status.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== set-up (scripts/setup.sh: Python packages, Boost headers, g++)"
scripts/setup.sh

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

echo "== Rust tests (cargo test --release --locked${*:+ $*})"
cargo test --release --locked "$@" 2>&1 | tee "$tmp/cargo-test.log"
# cargo prints one `test result: ok. N passed; 0 failed; K ignored; …` per test binary.
read -r rust_passed rust_ignored < <(awk '/^test result: /{
        for (i = 1; i <= NF; i++) {
            if ($(i+1) ~ /^passed/) p += $i
            if ($(i+1) ~ /^ignored/) g += $i
        }
    } END { print p + 0, g + 0 }' "$tmp/cargo-test.log")

echo "== interop: a small scan, a basin, a trace and a continuation by the release binary, read by DuckDB and pandas"
cargo build --release --locked --quiet --bin gearscan
gearscan="${CARGO_TARGET_DIR:-target}/release/gearscan"
"$gearscan" scan --preset default --omega 0.7:0.9:21 --values 0.161:0.181:3 \
    --line f_p --out "$tmp/scan" --quiet
interop=0
python3 scripts/check_tables.py "$tmp/scan" --tables cases strobe jumps windows
interop=$((interop + 1))
python3 scripts/queries.py "$tmp/scan" >"$tmp/queries.txt"
grep -q '^-- jumps:' "$tmp/queries.txt" && grep -q '^-- windows:' "$tmp/queries.txt"
echo "queries.py: $(grep -c '^-- ' "$tmp/queries.txt") example queries ran"
interop=$((interop + 1))
"$gearscan" basin --preset paper-light --omega 0.78 --x0 -3:6:12 --v0 -3:3:12 --out "$tmp/basin"
python3 scripts/check_tables.py "$tmp/basin" --tables basins attractors
interop=$((interop + 1))
"$gearscan" trace --preset paper-light --omega 0.8 --periods 0:3 --out "$tmp/trace"
python3 scripts/check_tables.py "$tmp/trace" --tables trace strobe cases
interop=$((interop + 1))
"$gearscan" continue --preset paper-light --omega 0.6:1.0 --seed 0.65 --out "$tmp/orbits"
python3 scripts/check_tables.py "$tmp/orbits" --tables branches bifurcations
interop=$((interop + 1))

echo "== summary: $rust_passed Rust tests and $interop interop checks passed"
if [ "$rust_ignored" -gt 0 ]; then
    echo "$((rust_passed + interop)) passed, 0 failed, $rust_ignored skipped"
else
    echo "$((rust_passed + interop)) passed, 0 failed"
fi
