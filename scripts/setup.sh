#!/usr/bin/env bash
# Everything gearscan's tests, checks and benchmarks need besides Rust:
# Python packages (DuckDB, pandas, pyarrow, SciPy, matplotlib) and, for the Boost.Odeint
# peer benchmark, Debian's libboost-dev (headers only) and g++ with OpenMP.
# Idempotent, and silent when everything is already there.
set -euo pipefail
cd "$(dirname "$0")/.."
# pip prints nothing when the requirements are already met (and then does not
# reach the index); its warning about running as root is switched off.
PIP_ROOT_USER_ACTION=ignore python3 -m pip install --quiet --disable-pip-version-check \
    -r scripts/requirements.txt
# strace kills runs at each rename and fsync in the fault-injection test.
if ! [ -e /usr/include/boost/numeric/odeint.hpp ] || ! command -v g++ >/dev/null \
    || ! command -v strace >/dev/null; then
    if command -v apt-get >/dev/null; then
        echo "setup: installing libboost-dev, g++ and strace (apt-get)" >&2
        sudo=""
        [ "$(id -u)" -eq 0 ] || sudo="sudo"
        $sudo apt-get update -qq
        $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libboost-dev g++ strace >/dev/null
    else
        echo "warning: no apt-get; install Boost headers and g++ for scripts/bench_peers.py, strace for the fault-injection test" >&2
    fi
fi
