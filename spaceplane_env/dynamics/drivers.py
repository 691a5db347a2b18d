"""Parallel batch drivers of the plant: which driver steps a batch, and on which threads.

The physics lives in :mod:`.integrator` (one vehicle) and :mod:`.lanes` (lockstep groups),
where every vehicle's step is independent of the others, and the compiled batch entry points
in :mod:`.batch`; this module only decides how rows are spread over cores:

- :func:`step_batch_threads` splits the rows between the calling thread and persistent
  workers, ``numba.get_num_threads()`` threads in all. On Linux x86-64 the workers never take
  the GIL (:mod:`.native_rows`, built on :mod:`._sync`); elsewhere, or with
  ``SPACEPLANE_NATIVE_ROWS=0``, they are Python threads (:mod:`.threads`). Results equal the
  serial driver bit for bit.
- :func:`parallel_min_batch` is the smallest batch for which waking the workers pays off.
  Below it a worker's wake-up costs more than its share of the rows saves; the thresholds are
  measured with ``benchmarks/bench_plant.py --batch B --threads 2`` and
  ``benchmarks/bench_threads.py`` (figures in docs/history.md).
"""

from __future__ import annotations

import functools

import numba

from . import batch
from .layout import N_RIGID
from .threads import run_rows

#: Rigid vehicles, Python workers (a wake-up costs about as much as tens of vehicle-steps).
PARALLEL_MIN_BATCH = 96
#: Slosh on, vehicle by vehicle (the env's rows; a slosh vehicle-step costs several rigid ones).
PARALLEL_MIN_BATCH_SLOSH = 16
#: Slosh on in lockstep groups of up to 32 vehicles (:func:`.lanes.run_lanes`): a thread's
#: share must fill its groups.
PARALLEL_MIN_BATCH_SLOSH_LOCKSTEP = 64
#: The same two with the GIL-free workers, whose wake-up costs a tenth of a Python worker's.
PARALLEL_MIN_BATCH_NATIVE = 8
PARALLEL_MIN_BATCH_SLOSH_LOCKSTEP_NATIVE = 16


def parallel_min_batch(n_x: int, lockstep: bool = False, native: bool = False) -> int:
    """Smallest batch that takes the parallel driver for states of ``n_x`` entries
    (``lockstep``: the plant's slosh batches, which run in lockstep groups; ``native``: the
    driver's workers are native_rows' GIL-free ones)."""
    if n_x <= N_RIGID:
        return PARALLEL_MIN_BATCH_NATIVE if native else PARALLEL_MIN_BATCH
    if lockstep:
        return (
            PARALLEL_MIN_BATCH_SLOSH_LOCKSTEP_NATIVE
            if native
            else PARALLEL_MIN_BATCH_SLOSH_LOCKSTEP
        )
    return PARALLEL_MIN_BATCH_SLOSH


def step_batch_threads(X, U, P, AT, MT, MT_index, XO, AUX):
    """As :func:`.batch.step_batch_indexed_parallel`, with the rows split between the calling
    thread and persistent workers (see the module docstring). Same results as the serial
    driver bit for bit (the vehicles are independent)."""
    k = min(numba.get_num_threads(), X.shape[0])
    native = native_driver()
    if k >= 2 and native is not None:
        native.step_batch_native(X, U, P, AT, MT, MT_index, XO, AUX, k)
    else:
        run_rows(batch.step_rows_indexed, X.shape[0], X, U, P, AT, MT, MT_index, XO, AUX)


@functools.cache
def native_driver():
    """:mod:`.native_rows` where it runs (``_sync.available()``), else None; imported on first
    use (building its workers compiles code)."""
    from . import native_rows

    return native_rows if native_rows.available() else None
