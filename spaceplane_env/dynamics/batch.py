"""The compiled batch entry points of the plant: serial, ``prange`` and row-range steps.

Each steps rows of the batch arrays (C-contiguous: X, XO (nb, n_x), U (nb, 7), P (nb,
N_PARAM), AT (nb, n_alpha, AT_COLS), MT (nb or m, n_mt), AUX (nb, N_AUX)) through
:func:`_run_chunk`: one vehicle at a time (:mod:`.integrator`), or, with slosh states and two
or more vehicles, in lockstep groups (:mod:`.lanes`). Which entry point a batch takes, and on
how many threads, is decided in :mod:`.drivers`.
"""

import os

import numba
import numpy as np
from numba import njit, prange

from .equations import (
    slosh_n_modes,
)
from .integrator import (
    advance_row,
    keep_alive,
    ws_size,
    ws_views,
)
from .lanes import (
    run_lanes,
)
from .layout import N_RIGID

# Threading layer of the parallel batch drivers, chosen before any parallel launch unless the user
# picked one (NUMBA_THREADING_LAYER or numba.config); it applies to the whole process's numba
# code and does not support nested parallel launches. workqueue sleeps between launches: it
# neither collapses under load (OpenMP's default spin-wait does, on a loaded machine) nor breaks
# fork(). OpenMP with OMP_WAIT_POLICY=PASSIVE sleeps too and launches faster on an idle machine,
# but GNU OpenMP is not fork-safe: a process that forks after a parallel launch
# (multiprocessing's default on Linux, the campaign's worker pool) aborts its children ("fork()
# called from a process already using GNU OpenMP"). Set both variables before starting Python
# to opt in where nothing forks; docs/history.md has the measured launch costs.
if "NUMBA_THREADING_LAYER" not in os.environ and numba.config.THREADING_LAYER == "default":
    numba.config.THREADING_LAYER = "workqueue"


@njit(cache=True)
def _run_each(X, U, P, AT, MT, MT_index, XO, AUX, b0, b1):
    """Vehicles b0 <= b < b1 of the batch one at a time, one workspace for all (``MT_index``
    None: vehicle b uses mass-table row b). References no lockstep code, so its callers do not
    compile it."""
    n = X.shape[1]
    WS = np.zeros(ws_size(n))
    K, H, D, W = ws_views(WS, n)
    for b in range(b0, b1):
        if MT_index is None:
            m = b
        else:
            m = MT_index[b]
        advance_row(X, U, P, AT, MT, m, XO, AUX, b, K, H, D, W)
    return keep_alive(WS)


@njit(cache=True)
def _run_chunk(X, U, P, AT, MT, MT_index, XO, AUX, b0, b1):
    """Vehicles b0 <= b < b1 of the batch: in lockstep groups when the batch has slosh states
    and two vehicles or more, else one at a time."""
    # lockstep only from two vehicles: a lone one is faster alone (the lane layout's copies
    # cost more than they save for one vehicle). The choice depends on the whole batch's size,
    # not on the rows of this chunk, so that thread counts do not change any result.
    if slosh_n_modes(X.shape[1]) > 0 and X.shape[0] > 1:
        # the lane code (most of the plant's compile time) in one specialization: an index
        # array, and run-time row bounds (np.int64(0), not the literal 0, at every call site)
        if MT_index is None:
            return run_lanes(X, U, P, AT, MT, np.arange(X.shape[0]), XO, AUX, b0, b1)
        return run_lanes(X, U, P, AT, MT, MT_index, XO, AUX, b0, b1)
    return _run_each(X, U, P, AT, MT, MT_index, XO, AUX, b0, b1)


@njit(cache=True)
def step_batch_serial(X, U, P, AT, MT, XO, AUX):
    """Advance every vehicle of the batch by one control step, one after the other.

    Batch arrays are C-contiguous: X, XO (nb, n_x), U (nb, 7), P (nb, N_PARAM), AT (nb,
    n_alpha, AT_COLS), MT (nb, n_mt), AUX (nb, N_AUX)."""
    _run_chunk(X, U, P, AT, MT, None, XO, AUX, np.int64(0), X.shape[0])


# Parallel drivers: the batch is cut into contiguous chunks, each with its own workspaces
# (allocated once per chunk, not per vehicle): at least 16 chunks (one per vehicle below that),
# about 32 vehicles each in large batches. The chunk count must not depend on the thread count
# (numba.get_num_threads() in compiled code defeats the on-disk cache); vehicles are independent,
# so the result does not depend on the chunking.
PAR_MIN_CHUNKS = 16
PAR_CHUNK = 32


@njit(cache=True)
def _n_chunks(nb):
    nc = nb // PAR_CHUNK
    if nc < PAR_MIN_CHUNKS:
        nc = PAR_MIN_CHUNKS
    return nb if nc > nb else nc


@njit(cache=True)
def step_batch_indexed_serial(X, U, P, AT, MT, MT_index, XO, AUX):
    """As :func:`step_batch_serial`, with vehicle b's mass-table row ``MT[MT_index[b]]``: a
    few distinct tables (~2 MB each) shared by a large batch."""
    _run_chunk(X, U, P, AT, MT, MT_index, XO, AUX, np.int64(0), X.shape[0])


@njit(cache=True, parallel=True)
def step_batch_indexed_parallel(X, U, P, AT, MT, MT_index, XO, AUX):
    """As :func:`step_batch_indexed_serial`, in parallel over the batch (``MT_index`` None:
    vehicle b uses mass-table row b)."""
    nb = X.shape[0]
    nc = _n_chunks(nb)
    for c in prange(nc):
        _run_chunk(X, U, P, AT, MT, MT_index, XO, AUX, c * nb // nc, (c + 1) * nb // nc)


@njit(cache=True)
def step_batch_parallel(X, U, P, AT, MT, XO, AUX):
    """Advance every vehicle of the batch by one control step, in parallel over the batch."""
    step_batch_indexed_parallel(X, U, P, AT, MT, None, XO, AUX)


@njit(cache=True)
def step_each_serial(X, U, P, AT, MT, MT_index, XO, AUX):
    """As :func:`step_batch_indexed_serial`, every vehicle one at a time (a slosh batch too, to
    round-off equal to its lockstep step): what the batch of one and rigid batches take, since
    it does not compile the lockstep code (most of a cold start's compile time)."""
    _run_each(X, U, P, AT, MT, MT_index, XO, AUX, np.int64(0), X.shape[0])


def serial_driver(n_x: int, n: int):
    """The serial compiled driver for ``n`` vehicles with ``n_x`` states, by the rule of
    :func:`_run_chunk` (lockstep from two slosh vehicles on): :func:`step_batch_indexed_serial`
    for such batches, else :func:`step_each_serial`, which compiles no lockstep code."""
    return step_batch_indexed_serial if n_x > N_RIGID and n > 1 else step_each_serial


@njit(cache=True, nogil=True)
def step_rows_indexed(X, U, P, AT, MT, MT_index, XO, AUX, b0, b1):
    """As :func:`step_batch_indexed_serial` for vehicles b0 <= b < b1 only, without the GIL: the
    row-range driver of :func:`step_batch_threads` (one call per thread)."""
    _run_chunk(X, U, P, AT, MT, MT_index, XO, AUX, b0, b1)
