#!/usr/bin/env bash
# One gearscan binary for every x86-64 node: the default x86-64-v3 build
# (AVX2, FMA) with an x86-64-v4 build (AVX-512) of the same source embedded,
# which it runs in its own place on CPUs that have AVX-512 (src/dispatch.rs;
# GEARSCAN_KERNEL=avx2 keeps the AVX2 code).
#
#   scripts/build_release.sh [OUT]     # OUT: dist/gearscan unless given
#
# The image builds into its own target directory, TARGET/x86-64-v4 (its
# dependencies too: the first run compiles everything a second time), without
# debug info, which would more than double the binary. The outer binary is
# the ordinary `cargo build --release` with the image added, so the next plain
# build recompiles the gearscan crate (without it).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-dist/gearscan}
target=${CARGO_TARGET_DIR:-target}
# With an explicit --target, RUSTFLAGS reach only gearscan and its
# dependencies, not the build scripts and proc macros that run here: those
# would die of SIGILL on a build host without AVX-512.
host=$(rustc -vV | sed -n 's/^host: //p')
v4=$target/x86-64-v4
image=$v4/$host/release/gearscan

echo "== x86-64-v4 image -> $image"
# -prefer-256-bit: keep f64x8 in whole zmm registers (without it LLVM splits
# them into 256-bit halves and f64x8 sin_cos gets 3x slower).
RUSTFLAGS="-C target-cpu=x86-64-v4 -C target-feature=-prefer-256-bit" \
    CARGO_PROFILE_RELEASE_DEBUG=false CARGO_PROFILE_RELEASE_STRIP=debuginfo \
    cargo build --release --locked --bin gearscan --target-dir "$v4" --target "$host"

echo "== x86-64-v3 binary with the image -> $out"
GEARSCAN_EMBED_V4="$image" \
    cargo build --release --locked --bin gearscan --target-dir "$target"
mkdir -p "$(dirname "$out")"
cp "$target/release/gearscan" "$out"
# The release profile keeps line tables for profiling; a binary to copy to
# the nodes does not need them (152 MiB with, 42 MiB without).
if command -v strip >/dev/null; then
    strip --strip-debug "$out"
fi

mib() { echo "$(($(stat -c %s "$1") / 1048576)) MiB"; }
echo "$out: $(mib "$out"), of which the AVX-512 image $(mib "$image")"
if GEARSCAN_KERNEL=avx512 "$out" --version; then
    echo "this CPU has AVX-512: $out runs the image here"
else
    echo "this CPU lacks AVX-512: $out runs its AVX2 code here ($("$out" --version))"
fi
