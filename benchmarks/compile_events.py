"""numba's compile events, recorded: what was compiled, by whom, for how long.

:class:`CompileRecorder` listens to numba's ``numba:compile`` events and keeps, per compiled
specialization, its own compile time (nested compiles taken out), its time with them, its
nesting depth, the function and its argument types; the top-level compile time per phase.
``bench_compile.py`` records its cold runs with it. As a pytest plugin it lists what each
test process compiled:

    rm -rf /tmp/nc && NUMBA_CACHE_DIR=/tmp/nc .venv/bin/spaceplane warm-up --all
    NUMBA_CACHE_DIR=/tmp/nc PYTHONPATH=benchmarks COMPILE_EVENTS_DIR=/tmp/ce \\
        .venv/bin/python -m pytest -q -p compile_events

which writes ``COMPILE_EVENTS_DIR/compile_<worker>.txt`` (``main`` without pytest-xdist) at
the end of the session, slowest first. The same function and types in two workers' lists were
compiled twice (each worker compiles what the on-disk cache does not hold yet when it first
needs it).
"""

from __future__ import annotations

import collections
import os
import time
from pathlib import Path

from numba.core import event


class CompileRecorder(event.Listener):
    """Records numba's compile events from :meth:`install` on."""

    def __init__(self) -> None:
        self._stack: list[list[float]] = []
        #: (own [s], with nested [s], depth, function, argument types), in completion order
        self.rows: list[tuple[float, float, int, str, str]] = []
        #: the phase that top-level compile time is booked to (set by the caller)
        self.phase = "import"
        self.by_phase: dict[str, float] = collections.defaultdict(float)

    @classmethod
    def install(cls) -> CompileRecorder:
        rec = cls()
        event.register("numba:compile", rec)
        return rec

    def on_start(self, ev) -> None:
        self._stack.append([time.perf_counter(), 0.0])

    def on_end(self, ev) -> None:
        start, nested = self._stack.pop()
        dur = time.perf_counter() - start
        f = getattr(ev.data["dispatcher"], "py_func", None)
        name = f"{f.__module__}.{f.__qualname__}" if f is not None else str(ev.data["dispatcher"])
        self.rows.append((dur - nested, dur, len(self._stack), name, str(ev.data.get("args"))))
        if self._stack:
            self._stack[-1][1] += dur
        else:
            self.by_phase[self.phase] += dur

    def own_by_function(self) -> list[tuple[str, float]]:
        """Each function's own compile time [s], all its specializations summed, slowest
        first."""
        own: dict[str, float] = collections.defaultdict(float)
        for t, _, _, name, _ in self.rows:
            own[name] += t
        return sorted(own.items(), key=lambda kv: -kv[1])


_RECORDER: CompileRecorder | None = None


def pytest_configure(config) -> None:
    global _RECORDER
    _RECORDER = CompileRecorder.install()


def pytest_unconfigure(config) -> None:
    out = Path(os.environ.get("COMPILE_EVENTS_DIR", "compile_events"))
    out.mkdir(parents=True, exist_ok=True)
    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
    rows = sorted(_RECORDER.rows, reverse=True)
    with open(out / f"compile_{worker}.txt", "w") as f:
        f.write(f"# {sum(r[0] for r in rows):.1f} s of compile in all\n")
        for own, total, depth, name, args in rows:
            f.write(f"{own:8.2f} {total:8.2f} d{depth} {name} {args}\n")
