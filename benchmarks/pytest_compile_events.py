"""A pytest plugin that lists what numba compiled in each test process, and for how long.

    rm -rf /tmp/nc && NUMBA_CACHE_DIR=/tmp/nc .venv/bin/spaceplane warm-up --all
    NUMBA_CACHE_DIR=/tmp/nc PYTHONPATH=benchmarks COMPILE_EVENTS_DIR=/tmp/ce \\
        .venv/bin/python -m pytest -q -p pytest_compile_events

Writes ``COMPILE_EVENTS_DIR/compile_<worker>.txt`` (``main`` without pytest-xdist) at exit:
one line per compiled specialization, slowest first: its own compile time [s] (nested
compiles taken out), its time with them, its nesting depth, the function and its argument
types. The same function and types in two workers' lists were compiled twice (each worker
compiles what the on-disk cache does not hold yet when it first needs it).
"""

from __future__ import annotations

import atexit
import os
import time
from pathlib import Path

from numba.core import event


class _Recorder(event.Listener):
    def __init__(self) -> None:
        self.stack: list[list[float]] = []
        self.rows: list[tuple[float, float, int, str, str]] = []

    def on_start(self, ev) -> None:
        self.stack.append([time.perf_counter(), 0.0])

    def on_end(self, ev) -> None:
        start, nested = self.stack.pop()
        dur = time.perf_counter() - start
        f = getattr(ev.data["dispatcher"], "py_func", None)
        name = f"{f.__module__}.{f.__qualname__}" if f is not None else str(ev.data["dispatcher"])
        self.rows.append((dur - nested, dur, len(self.stack), name, str(ev.data.get("args"))))
        if self.stack:
            self.stack[-1][1] += dur


_RECORDER = _Recorder()
event.register("numba:compile", _RECORDER)


def _dump() -> None:
    out = Path(os.environ.get("COMPILE_EVENTS_DIR", "compile_events"))
    out.mkdir(parents=True, exist_ok=True)
    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
    rows = sorted(_RECORDER.rows, reverse=True)
    with open(out / f"compile_{worker}.txt", "w") as f:
        f.write(f"# {sum(r[0] for r in rows):.1f} s of compile in all\n")
        for own, total, depth, name, args in rows:
            f.write(f"{own:8.2f} {total:8.2f} d{depth} {name} {args}\n")


atexit.register(_dump)
