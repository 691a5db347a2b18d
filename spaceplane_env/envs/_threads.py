"""The env step on the plant's GIL-free workers (``_vehicle.step_path`` ``"plant"``).

A row's env step is its bookkeeping before the plant (the clipped action, the plant command:
``_kernels.pre_rows``), the plant step, and its bookkeeping after (state, clock, sensors,
observation, reward: ``_kernels.post_rows``). Here the workers of
:mod:`spaceplane_env.dynamics.native_rows` step the plant of the rows past the caller's share,
while the caller steps its own share's plant and then runs its post-plant pass; once the
workers are done it runs the post-plant pass of their rows. The caller's share is smaller than
a worker's by the cost of that pass, so that both finish together. Every row goes through the
same arithmetic as in ``_kernels.step_rows``: the results equal the serial pass bit for bit.

Imported only where those workers run (:func:`spaceplane_env.dynamics.drivers.native_driver`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from spaceplane_env.dynamics.batch import step_rows_indexed
from spaceplane_env.dynamics.native_rows import publish_plant, run_with_workers, wait_workers
from spaceplane_env.envs._kernels import post_rows, pre_rows

__all__ = ["POST_TO_PLANT", "caller_rows", "step_on_workers"]

#: The post-plant pass's cost per row relative to the plant step's, rigid vehicles (about a
#: ninth: ``benchmarks/bench_train.py`` and the two kernels timed alone); it sets the
#: caller's share. With slosh the plant costs more and the share is a little too small, which
#: costs the workers' idle time only, not a result.
POST_TO_PLANT = 0.11


def caller_rows(n: int, k: int) -> int:
    """The rows the calling thread steps itself out of ``n`` on ``k`` threads (``k - 1``
    workers): its plant step and post-plant pass take as long as a worker's plant step."""
    return int(n / ((k - 1) * (1.0 + POST_TO_PLANT) + 1.0))


@njit(cache=True, nogil=True)
def _step(CC, seq, sysc, a_in, active, plant, actions, clock, readings, config, trace, faults,
          sensors, b_split):  # fmt: skip
    """One env step of all rows (the bundles of ``_kernels.step_rows``), rows ``[b_split, n)``
    of the plant on the workers of ``CC``. Returns whether any range raised: then the step is
    incomplete (some rows may have moved on, others not), and the caller raises."""
    x, u, p, at, mt, mt_index, xo, aux = plant
    n = a_in.shape[0]
    zero = np.int64(0)
    # the workers' rows first, so that they start as early as they can
    pre_rows(a_in, active, actions, u, b_split, n)
    publish_plant(CC, seq, x, u, p, at, mt, mt_index, True, xo, aux, b_split, sysc)
    pre_rows(a_in, active, actions, u, zero, b_split)
    bad = False
    try:
        step_rows_indexed(x, u, p, at, mt, mt_index, xo, aux, zero, b_split)
    except Exception:
        bad = True
    if not bad:
        try:
            post_rows(active, plant, actions, clock, readings, config, trace, faults, sensors,
                      zero, b_split)  # fmt: skip
        except Exception:  # the workers still write into these arrays: wait for them first
            bad = True
    if wait_workers(CC, seq, sysc):
        bad = True
    if not bad:
        post_rows(active, plant, actions, clock, readings, config, trace, faults, sensors,
                  b_split, np.int64(n))  # fmt: skip
    return bad


def step_on_workers(k: int, a_in, active, bundles, trace, faults, sensors) -> bool:
    """One env step of all rows on ``k`` threads (k >= 2, the caller's included); ``bundles``
    the fleet's (``PlantRows``, ``ActionRows``, ``ClockRows``, ``Readings``, ``RewardConfig``)
    as plain tuples. Returns whether a plant range raised (see :func:`_step`)."""
    b_split = np.int64(caller_rows(a_in.shape[0], k))
    return run_with_workers(_step, k, a_in, active, *bundles, trace, faults, sensors, b_split)
