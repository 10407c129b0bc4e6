#!/usr/bin/env bash
# Two gearscan binaries side by side: the same runs with both, their tables
# compared (scripts/compare_tables.py), then the default scan timed with
# each in turn. For checking that a refactoring changed no result and no
# speed:
#
#   git worktree add /tmp/old <rev> && (cd /tmp/old && cargo build --release)
#   scripts/compare_builds.sh /tmp/old/target/release/gearscan target/release/gearscan [ROUNDS]
#
# Exits 1 if any table differs (listing which); needs /usr/bin/time (Debian: time).
set -euo pipefail
cd "$(dirname "$0")/.."
old=$1 new=$2 rounds=${3:-3}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

runs() { # BIN DIR
    local b=$1 o=$2
    "$b" scan --preset default --omega 0.7:0.9:21 --values 0.161:0.181:3 --line f_p --out "$o/scan" --quiet
    "$b" grid --preset paper-light --omega 0.3:1.2:16 --fp 0.15:0.2:3 --starts 3 --out "$o/grid" --quiet
    "$b" sweep --preset paper-light --omega 0.7:0.9:21 --starts 4 --out "$o/sweep" --quiet
    "$b" basin --preset paper-light --omega 0.78 --x0 -3:6:12 --v0 -3:3:12 --out "$o/basin" >/dev/null
    "$b" bifurcation --preset paper-light --omega 0.7:0.9:11 --out "$o/bifurcation" >/dev/null
    "$b" sweep --model duffing --omega 0.9:1.5:31 --out "$o/duffing" --quiet
    "$b" grid --model pendulum --omega 0.5:0.8:8 --out "$o/pendulum" --quiet
    "$b" trace --preset paper-light --omega 0.8 --periods 0:3 --out "$o/trace" >/dev/null
}

echo "== the same runs with both binaries"
runs "$old" "$tmp/old" >/dev/null
runs "$new" "$tmp/new" >/dev/null
status=0
for d in scan grid sweep bifurcation duffing pendulum; do
    echo "-- $d"
    python3 scripts/compare_tables.py "$tmp/old/$d" "$tmp/new/$d" \
        --tables cases strobe jumps windows starts || status=1
done
echo "-- basin"
python3 scripts/compare_tables.py "$tmp/old/basin" "$tmp/new/basin" --tables basins attractors || status=1
echo "-- trace"
python3 scripts/compare_tables.py "$tmp/old/trace" "$tmp/new/trace" --tables trace strobe cases || status=1

echo "== default scan, $rounds rounds, the binaries alternated (wall s, user s)"
for i in $(seq "$rounds"); do
    for which in old new; do
        b=$old; [ "$which" = new ] && b=$new
        rm -rf "$tmp/t"
        /usr/bin/time -f "$which %e %U" "$b" scan --quiet --out "$tmp/t" >/dev/null 2>"$tmp/time" || true
        tail -n 1 "$tmp/time"
    done
done | awk '{ n[$1]++; w[$1] += $2; u[$1] += $3; print }
    END { printf "mean wall: old %.2f s, new %.2f s (new/old %.2f); mean user: old %.2f s, new %.2f s\n",
          w["old"]/n["old"], w["new"]/n["new"], (w["new"]/n["new"])/(w["old"]/n["old"]), u["old"]/n["old"], u["new"]/n["new"] }'
exit $status
