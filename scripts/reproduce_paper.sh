#!/usr/bin/env bash
# Reproduce the seed paper's Figs. 4–9 with gearscan and plot each.
#
#   scripts/reproduce_paper.sh [OUT] [--docs]   (default OUT: gearscan-out/paper)
#
# With --docs it also redraws the figures of docs/REPRODUCTION.md at 800 × 520
# pixels into docs/*.png.
#
# Runs the presets with their own ranges (nothing coarsened: the whole script
# takes about three minutes on two cores), writes one result directory per
# figure under OUT and its PNG figures under OUT/<run>/plots/, then prints
# the jumps and coexistence windows (with python3 + pandas, as installed by
# scripts/requirements.txt; skipped without them). docs/REPRODUCTION.md
# compares these numbers with the paper's.
#
# Runs (see docs/REPRODUCTION.md for why each exists):
#   fig4a, fig4b       the literal load f_p = 2, relative / absolute form, sine STE
#   fig4a-light,       the same at the light load f_p = 0.171 (preset paper-light),
#   fig4b-light        where the paper's jumps and windows appear
#   fig5               f_p = 1 and 3, one line each
#   fig6               parabolic STE (a = 10.1), absolute form, ω ∈ [0.01, 2]
#   fig7               f_p = 1: its strobe table is the bifurcation diagram
#   fig8-omega-W       traces at f_p = 1, ω = 0.1, 0.3, 0.6 (time series, phase portraits)
#   fig9-omega-W       2000-period traces at f_p = 1, ω = 0.5, 0.6 (Poincaré maps)
#   fig9-light-omega-W the same at the light load, ω = 0.85, 0.95 (chaotic there)
#   forms-omega-W      traces of both forms at ω = 0.3, 0.6, 0.8 at tolerance 1e-11:
#                      relative vs absolute x(t), printed at the end
set -euo pipefail
cd "$(dirname "$0")/.."

out=${1:-gearscan-out/paper}
docs=${2:-}
if [ -e "$out" ] && [ -n "$(ls -A "$out" 2>/dev/null)" ]; then
    echo "error: $out exists and is not empty; remove it or name another folder" >&2
    exit 2
fi
mkdir -p "$out"

cargo build --release --locked --quiet
gs=./target/release/gearscan
start=$(date +%s)

run() { # run NAME ARGS...: one gearscan run into $out/NAME, then its figures
    local name=$1
    shift
    local t0
    t0=$(date +%s)
    "$gs" "$@" --out "$out/$name" > "$out/$name.log"
    "$gs" plot "$out/$name" >> "$out/$name.log"
    echo "$name: $(($(date +%s) - t0)) s ($*)"
}

run fig4a sweep --preset fig4a --quiet
run fig4b sweep --preset fig4b --quiet
run fig4a-light sweep --preset paper-light --quiet
run fig4b-light sweep --preset paper-light --form absolute --quiet
run fig5 sweep --preset fig5 --quiet
run fig6 sweep --preset fig6 --quiet
run fig7 sweep --preset fig7 --quiet
for w in 0.1 0.3 0.6; do
    run "fig8-omega-$w" trace --preset fig7 --omega "$w" --periods 0:20 --per-period 200
done
for w in 0.5 0.6; do
    run "fig9-omega-$w" trace --preset fig7 --omega "$w" --periods 0:2000 --per-period 20
done
for w in 0.85 0.95; do
    run "fig9-light-omega-$w" trace --preset paper-light --omega "$w" --periods 0:2000 --per-period 20
done
for w in 0.3 0.6 0.8; do
    for form in relative absolute; do
        run "forms-omega-$w-$form" trace --preset fig4a --form "$form" --omega "$w" \
            --periods 0:5 --per-period 100 --rtol 1e-11 --atol 1e-11
    done
done
echo "all runs: $(($(date +%s) - start)) s; figures in $out/*/plots/"

if [ "$docs" = "--docs" ]; then
    # docs/<name>.png ← <run>/plots/<figure>.png, drawn at 800 × 520.
    mkdir -p docs
    while read -r name run figure; do
        "$gs" plot "$out/$run" --out "$out/docs/$run" --width 800 --height 520 > /dev/null
        cp "$out/docs/$run/$figure" "docs/$name.png"
    done << 'LIST'
fig4a-response fig4a response.png
fig4a-light-response fig4a-light response.png
fig4a-light-bifurcation fig4a-light bifurcation.png
fig5-fp1-response fig5 response-line-00.png
fig5-fp3-response fig5 response-line-01.png
fig6-response fig6 response.png
fig7-bifurcation fig7 bifurcation.png
fig8-omega-0.1-time-series fig8-omega-0.1 time-series.png
fig8-omega-0.3-time-series fig8-omega-0.3 time-series.png
fig8-omega-0.6-time-series fig8-omega-0.6 time-series.png
fig8-omega-0.6-phase-portrait fig8-omega-0.6 phase-portrait.png
fig9-omega-0.5-poincare fig9-omega-0.5 poincare.png
fig9-omega-0.6-poincare fig9-omega-0.6 poincare.png
fig9-light-omega-0.95-poincare fig9-light-omega-0.95 poincare.png
LIST
    echo "docs figures: $(ls docs/fig*.png | wc -l) files in docs/"
fi

if ! python3 -c "import pandas, pyarrow" 2> /dev/null; then
    echo "(python3 with pandas and pyarrow not found: no summary; pip install -r scripts/requirements.txt)"
    exit 0
fi
python3 - "$out" << 'EOF'
import sys, pathlib
import pandas as pd

out = pathlib.Path(sys.argv[1])
pd.set_option("display.width", 200)
pd.set_option("display.max_rows", 200)
for run in ["fig4a", "fig4b", "fig4a-light", "fig4b-light", "fig5", "fig6", "fig7"]:
    d = out / run
    j = pd.read_parquet(d / "jumps")
    w = pd.read_parquet(d / "windows")
    c = pd.read_parquet(d / "cases")
    print(f"\n== {run}")
    peak = c.loc[c.groupby(["line", "direction"]).x_rms.idxmax()]
    print("peaks:", "; ".join(f"line {r.line} {r.direction}: x_rms {r.x_rms:.3f} at ω = {r.omega:.3f}"
                              for r in peak.itertuples()))
    amp = j[j.changed.str.contains("amplitude|class|period")]
    cols = ["line", "line_value", "direction", "omega_jump", "changed", "x_rms_before", "x_rms_after",
            "class_before", "class_after"]
    print("jumps of amplitude, period or class:" if len(amp) else "jumps of amplitude, period or class: none")
    if len(amp):
        print(amp[cols].round(4).to_string(index=False))
    print(f"other jumps (regime only): {len(j) - len(amp)}")
    if len(w):
        print(w[["line", "line_value", "omega_lo", "omega_hi", "points", "x_rms_up", "x_rms_down",
                 "class_up", "class_down"]].round(4).to_string(index=False))
    else:
        print("coexistence windows: none")
    imp = c[(c.direction == "up") & (c.regime != "no_impact")]
    if len(imp):
        print(f"first impacts (up-sweep): ω = {imp.groupby('line').omega.min().round(4).tolist()}")
    cls = c.groupby(["line", "direction"])["class"].value_counts().unstack(fill_value=0)
    print(cls.to_string())

print("\n== traces (Figs. 8, 9)")
for d in sorted(p for p in out.glob("fig[89]*") if p.is_dir()):
    c = pd.read_parquet(d / "cases").iloc[0]
    s = pd.read_parquet(d / "strobe")
    print(f"{d.name}: ω = {c.omega}, f_p = {c.f_p}: period {c.period}, {c['class']}, {c.regime}, "
          f"x_rms {c.x_rms:.4f}, λ₁ {c.lyap_1:.4f}, {len(s)} strobe samples")

print("\n== the two forms, tolerance 1e-11 (x of the relative displacement, both forms)")
for w in ["0.3", "0.6", "0.8"]:
    a = pd.read_parquet(out / f"forms-omega-{w}-relative" / "trace")
    b = pd.read_parquet(out / f"forms-omega-{w}-absolute" / "trace")
    dx = (a.x - b.x).abs().max()
    dv = (a.xd - b.xd).abs().max()
    print(f"ω = {w}: {len(a)} samples, max |Δx| = {dx:.2e}, max |Δx′| = {dv:.2e} (x up to {a.x.abs().max():.2f})")
EOF
