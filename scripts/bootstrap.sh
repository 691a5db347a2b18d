#!/usr/bin/env bash
# Create (or reuse) .venv and install the project with everything it needs.
# torch is pinned and installed first: an unpinned torch pulls a multi-GB CUDA build.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3.11}
command -v "$PY" >/dev/null 2>&1 || PY=python3
if [[ ! -x .venv/bin/python ]]; then
    "$PY" -m venv .venv
fi
stamp=.venv/.bootstrap-$(cat pyproject.toml scripts/bootstrap.sh | sha1sum | cut -c1-12)
if [[ ! -f $stamp ]]; then
    .venv/bin/python -m pip install -q --upgrade pip
    .venv/bin/python -m pip install -q "torch==2.13.0"
    .venv/bin/python -m pip install -q -e ".[all]"
    rm -f .venv/.bootstrap-*
    touch "$stamp"
fi
# Compile the kernels a first run needs into numba's cache (a line per step, with its time);
# arguments go to the warm-up (the test command passes --all: the suite steps every path).
.venv/bin/spaceplane warm-up "$@"
