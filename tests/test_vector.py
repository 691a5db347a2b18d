"""The batched vector env equals N single envs stepped side by side, bit for bit."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import spaceplane_env.envs  # noqa: F401
from spaceplane_env.dynamics.layout import N_AUX, N_RIGID
from spaceplane_env.envs import ENV_ID, TVCAttitudeVectorEnv
from spaceplane_env.faults import parse_scenario
from spaceplane_env.wrappers import FaultScenario, RandomFault

SCENARIOS = [
    [],
    [{"type": "engine_out", "engine": 2, "onset_s": 0.2}],
    [{"type": "stuck_nozzle", "engine": 1, "eps_deg": 4.0, "psi_deg": 4.0}],
    [
        {"type": "sensor_noise", "signal": "angular_acceleration", "std": 1.0},
        {"type": "thrust_fluctuation", "amplitude": 0.2, "period_s": 1.0},
    ],
]


def side_by_side(vec, singles, seed, n_steps, rng):
    n = len(singles)
    vo, _ = vec.reset(seed=seed)
    so = np.stack([s.reset(seed=seed + i)[0] for i, s in enumerate(singles)])
    assert np.array_equal(vo, so)
    done = np.zeros(n, dtype=bool)
    n_ends = 0
    for _ in range(n_steps):
        a = rng.uniform(-0.3, 0.3, size=(n, vec.single_action_space.shape[0])).astype(np.float32)
        vo, vr, vt, vtr, _ = vec.step(a)
        for i, s in enumerate(singles):
            if done[i]:  # NEXT_STEP autoreset: this step resets the sub-env
                o, _ = s.reset()
                r, t, tr = 0.0, False, False
            else:
                o, r, t, tr, _ = s.step(a[i])
            assert np.array_equal(vo[i], o), f"sub-env {i} observation differs"
            assert vr[i] == r and vt[i] == t and vtr[i] == tr
            done[i] = t or tr
            n_ends += int(done[i])
    return n_ends


def test_make_vec_uses_the_batched_env():
    vec = gym.make_vec(ENV_ID, num_envs=3, mach=12.0)
    assert isinstance(vec.unwrapped, TVCAttitudeVectorEnv)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, _ = vec.reset(seed=0)
    assert obs.shape == (3, vec.single_observation_space.shape[0])
    assert vec.observation_space.contains(obs)


def test_vector_equals_single_envs_with_faults_and_autoreset():
    machs = [5.0, 10.0, 15.0, 20.0]
    vec = TVCAttitudeVectorEnv(4, mach=machs, faults=SCENARIOS, max_episode_steps=12)
    singles = [
        FaultScenario(gym.make(ENV_ID, mach=m, max_episode_steps=12), SCENARIOS[i])
        for i, m in enumerate(machs)
    ]
    n_ends = side_by_side(vec, singles, seed=7, n_steps=30, rng=np.random.default_rng(0))
    assert n_ends >= 8  # every sub-env went through at least two autoresets


@pytest.fixture
def small_parallel(monkeypatch):
    """Batches of 16 and more take the parallel driver (and the vector env's one-pass step)."""
    from spaceplane_env.dynamics import drivers

    monkeypatch.setattr(drivers, "PARALLEL_MIN_BATCH", 16)


@pytest.fixture(params=["rows", "plant"])
def parallel_path(request, monkeypatch):
    """Batches of 16 and more step on threads, by the path named (``_vehicle.step_path``):
    the whole env step split between Python workers, or the env's passes around the plant's
    GIL-free threaded batch step."""
    from spaceplane_env.dynamics import drivers
    from spaceplane_env.envs import _vehicle

    monkeypatch.setattr(drivers, "PARALLEL_MIN_BATCH", 16)
    if request.param == "plant":
        if drivers.native_driver() is None:
            pytest.skip("the plant's GIL-free workers do not run on this platform")
        monkeypatch.setattr(_vehicle, "PLANT_PATH_MIN_ROWS", 16)
    else:
        monkeypatch.setattr(_vehicle, "ROWS_PATH_MIN_ROWS", 16)
    return request.param


def test_vector_equals_single_envs_with_random_suite_parallel_kernel(parallel_path):
    n = 17  # a parallel path runs (parallel_path)
    vec = TVCAttitudeVectorEnv(
        n, mach=[8.0, 16.0], faults="training", task="random", max_episode_steps=10
    )
    assert vec.fleet.step_path == parallel_path
    singles = [
        RandomFault(
            gym.make(ENV_ID, mach=[8.0, 16.0], task="random", max_episode_steps=10), "training"
        )
        for _ in range(n)
    ]
    side_by_side(vec, singles, seed=100, n_steps=21, rng=np.random.default_rng(1))


def test_per_sub_env_faults_act_on_their_row_only():
    vec = TVCAttitudeVectorEnv(2, faults=[[], [{"type": "engine_out", "engine": 1}]])
    vec.reset(seed=0)
    fi = vec.fault_interface
    assert list(fi.thrust_scale[0]) == [1.0, 1.0, 1.0]
    assert list(fi.thrust_scale[1]) == [0.0, 1.0, 1.0]
    assert parse_scenario(SCENARIOS[1])[0].onset_s == pytest.approx(0.2)


def test_vector_bad_arguments():
    with pytest.raises(ValueError, match="num_envs"):
        TVCAttitudeVectorEnv(0)
    with pytest.raises(ValueError, match="engine"):
        TVCAttitudeVectorEnv(2, faults=[{"type": "engine_out", "engine": 7}])
    with pytest.raises(ValueError, match="design point"):
        TVCAttitudeVectorEnv(2, mach=[15.0, 30.0])
    vec = TVCAttitudeVectorEnv(2)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        vec.step(np.full((2, 3), np.nan, dtype=np.float32))


def test_vector_equals_single_envs_with_slosh_and_distinct_mass_tables():
    machs = [[10.0, 10.0], [15.0, 15.0]]
    vec = TVCAttitudeVectorEnv(2, mach=machs, slosh=True, max_episode_steps=8, record_trace=True)
    singles = [gym.make(ENV_ID, mach=m[0], slosh=True, max_episode_steps=8) for m in machs]
    side_by_side(vec, singles, seed=3, n_steps=10, rng=np.random.default_rng(2))
    # each design point's slosh block makes its own mass table; both are kept once
    assert vec.fleet.MT.shape[0] == 2 and list(vec.fleet.MT_index) == [0, 1]
    tr = singles[1].unwrapped.trace
    assert tr.n_slosh_modes > 0
    assert tr.slosh_disp_m.shape == (len(tr), tr.n_slosh_modes, 2)
    x = singles[1].unwrapped.state
    q = x[15 : 15 + 2 * tr.n_slosh_modes].reshape(-1, 2)
    assert np.array_equal(tr.slosh_disp_m[-1], q)


def test_env_batch_driver_equals_the_plant_kernel():
    """The env's batch driver (shared mass table) steps exactly as the plant's own batch step."""
    from spaceplane_env.dynamics import batch
    from spaceplane_env.envs._vehicle import build_vehicle, step_function

    assert step_function(3) is batch.step_batch_indexed_serial

    r = build_vehicle(15.0)
    rng = np.random.default_rng(0)
    n = 3
    x1 = np.tile(r.x0, (n, 1))
    x2 = x1.copy()
    p, at = np.tile(r.params, (n, 1)), np.tile(r.aero_table, (n, 1, 1))
    mt_rows = np.tile(r.mass_table, (n, 1))
    xo1, xo2 = np.zeros_like(x1), np.zeros_like(x1)
    a1, a2 = np.zeros((n, N_AUX)), np.zeros((n, N_AUX))
    mt_one, idx = np.ascontiguousarray(r.mass_table)[None].copy(), np.zeros(n, dtype=np.int64)
    mask = np.array([1, 1, 1, 1, 1, 1, 0])
    for _ in range(30):
        u = np.tile(r.u_trim, (n, 1)) + rng.uniform(-0.02, 0.02, (n, 7)) * mask
        batch.step_batch_serial(x1, u, p, at, mt_rows, xo1, a1)
        batch.step_batch_indexed_serial(x2, u, p, at, mt_one, idx, xo2, a2)
        x1[:], x2[:] = xo1, xo2
    assert np.array_equal(x1, x2) and np.array_equal(a1, a2)


@pytest.mark.parametrize(
    "action_mode, sensor_faults",
    [("moment_fractions", False), ("gimbal", False), ("moment_fractions", True)],
)
def test_parallel_step_equals_single_envs(action_mode, sensor_faults, parallel_path):
    """Large batches step on threads (either path); every sub-env still equals its single env
    (one serial pass) bit for bit, traces included, with sensor noise (drawn from the same
    generators), delay and bias too."""
    n = 20
    scen = [
        [],
        [{"type": "engine_out", "engine": 3, "onset_s": 0.12}],
        [{"type": "stuck_nozzle", "engine": 2, "eps_deg": -3.0, "psi_deg": 2.0}],
        [{"type": "thrust_fluctuation", "amplitude": 0.2, "period_s": 0.5}],
        [{"type": "gimbal_dynamics", "rate_limit_dps": 5.0, "lag_s": 0.05}],
    ]
    if sensor_faults:
        scen += [
            [{"type": "sensor_noise", "signal": "angular_acceleration", "std": 0.7}],
            [
                {"type": "sensor_delay", "signal": "rates", "delay_s": 0.08, "onset_s": 0.04},
                {"type": "sensor_bias", "signal": "rates", "bias": [0.0, 0.1, 0.0]},
            ],
            [{"type": "sensor_noise", "signal": "rates", "std": [0.1, 0.2, 0.0], "onset_s": 0.1}],
        ]
    scenarios = [scen[i % len(scen)] for i in range(n)]
    kw = dict(action_mode=action_mode, task="random", max_episode_steps=9, record_trace=True)
    vec = TVCAttitudeVectorEnv(n, mach=[6.0, 18.0], faults=scenarios, **kw)
    assert vec.fleet.step_path == parallel_path
    singles = [
        FaultScenario(gym.make(ENV_ID, mach=[6.0, 18.0], **kw), scenarios[i]) for i in range(n)
    ]
    n_ends = side_by_side(vec, singles, seed=3, n_steps=20, rng=np.random.default_rng(2))
    assert n_ends >= n  # autoresets happened
    assert vec.fleet.fi.sensor_corrupt == sensor_faults
    for i in (0, 7, 19):
        tv = vec.fleet.trace_columns(i)
        ts = singles[i].unwrapped.fleet.trace_columns(0)
        assert np.array_equal(tv, ts)


def test_parallel_step_with_slosh_equals_single_envs():
    """The one-pass parallel step carries the slosh states (51 per vehicle) like the plant's own
    batch drivers: sub-envs equal single envs bit for bit."""
    n = 17
    vec = TVCAttitudeVectorEnv(n, mach=15.0, slosh=True, max_episode_steps=8)
    assert vec.fleet.parallel
    singles = [gym.make(ENV_ID, mach=15.0, slosh=True, max_episode_steps=8) for _ in range(n)]
    n_ends = side_by_side(vec, singles, seed=5, n_steps=12, rng=np.random.default_rng(0))
    assert n_ends >= n


def test_batch_sizes_take_their_step_paths():
    """Small batches step in one serial pass (waking a worker costs more than it saves); mid
    batches of rigid vehicles or lockstep slosh take the plant's GIL-free threads where they
    run; large batches split the whole env step between Python workers, and so do slosh
    vehicles stepped one by one (the plant's batch step would group them)."""
    from spaceplane_env.dynamics import drivers
    from spaceplane_env.envs._vehicle import (
        PLANT_PATH_MIN_ROWS,
        ROWS_PATH_MIN_ROWS,
        step_path,
    )

    slosh_nx = N_RIGID + 2 * 3  # any state count above the rigid one
    for nx, lockstep in ((N_RIGID, False), (slosh_nx, True)):
        assert step_path(PLANT_PATH_MIN_ROWS - 1, nx, lockstep) == "serial"
        assert step_path(ROWS_PATH_MIN_ROWS, nx, lockstep) == "rows"
        if drivers.native_driver() is not None:
            assert step_path(PLANT_PATH_MIN_ROWS, nx, lockstep) == "plant"
            assert step_path(ROWS_PATH_MIN_ROWS - 1, nx, lockstep) == "plant"
    # slosh vehicles one by one: the Python workers' path from the plant's slosh threshold
    assert step_path(drivers.PARALLEL_MIN_BATCH_SLOSH - 1, slosh_nx) == "serial"
    assert step_path(drivers.PARALLEL_MIN_BATCH_SLOSH, slosh_nx) == "rows"
    assert TVCAttitudeVectorEnv(PLANT_PATH_MIN_ROWS - 1).fleet.step_path == "serial"
    vec = TVCAttitudeVectorEnv(ROWS_PATH_MIN_ROWS)
    assert vec.fleet.parallel and vec.fleet.step_fn is drivers.step_batch_threads


def _run_with_rejected_step(inject: bool, n_steps: int = 120):
    vec = TVCAttitudeVectorEnv(3, mach=(5.0, 20.0), task="random", faults="training")
    vec.reset(seed=3)
    rng = np.random.default_rng(0)
    obs, injected_at = [], None
    for k in range(n_steps):
        a = rng.uniform(-1.0, 1.0, (3, 3))
        if inject and injected_at is None and vec._autoreset.any():
            bad = a.copy()
            bad[np.flatnonzero(~vec._autoreset)[0], 0] = np.nan
            with pytest.raises(ValueError, match="actions of row .* must be finite"):
                vec.step(bad)
            with pytest.raises(ValueError, match=r"actions must have shape \(3, 3\)"):
                vec.step(a[:2])
            injected_at = k
        obs.append(vec.step(a)[0])
    return np.array(obs), injected_at


def test_a_rejected_vector_step_changes_nothing():
    """A NaN action (or a wrong shape) is refused before the pending autoresets run, so the
    rows' generators are not drawn and the run goes on exactly as without the bad call."""
    ref, _ = _run_with_rejected_step(False)
    got, k = _run_with_rejected_step(True)
    assert k is not None
    np.testing.assert_array_equal(got, ref)


def test_vector_reset_and_constructor_arguments_are_named():
    vec = TVCAttitudeVectorEnv(4)
    for seed in (1.5, "x", [1, 2, 3, 4.5]):
        with pytest.raises(ValueError, match="seed must be an int, a list of ints"):
            vec.reset(seed=seed)
    vec.reset(seed=np.arange(4))  # numpy integers are ints
    with pytest.raises(ValueError, match="options must be a dict"):
        vec.reset(options="x")
    with pytest.raises(ValueError, match="slosh must be True or False"):
        TVCAttitudeVectorEnv(2, slosh="no")


def _run_lockstep_pair(n, n_steps, seed=4, **extra):
    """A vector env with slosh stepped row by row and one with ``slosh_lockstep``, the same
    random actions and fault scenarios; per step, the largest relative state difference."""
    scen = [SCENARIOS[i % len(SCENARIOS)] for i in range(n)]
    kw = dict(mach=[[5, 20]] * n, slosh=True, max_episode_steps=15, faults=scen, **extra)
    ea = TVCAttitudeVectorEnv(n, **kw)
    eb = TVCAttitudeVectorEnv(n, slosh_lockstep=True, **kw)
    assert eb.fleet.lockstep and not ea.fleet.lockstep
    oa, _ = ea.reset(seed=seed)
    ob, _ = eb.reset(seed=seed)
    assert np.array_equal(oa, ob)
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(n_steps):
        # drawn for 70 rows and cut, so that the first rows act alike in every batch size
        a = rng.uniform(-0.5, 0.5, (70, ea.single_action_space.shape[0]))[:n].astype(np.float32)
        ra, rb = ea.step(a), eb.step(a)
        assert np.array_equal(ra[2], rb[2]) and np.array_equal(ra[3], rb[3])
        np.testing.assert_allclose(ra[0], rb[0], rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(ra[1], rb[1], rtol=1e-9, atol=1e-12)
        xa, xb = ea.fleet.X, eb.fleet.X
        worst = max(worst, float(np.max(np.abs(xa - xb) / (np.abs(xa) + 1e-9))))
    return eb, worst


@pytest.mark.parametrize(
    "n, extra",
    [(5, {}), (70, {}), (9, {"allocation": "roll-tvc"}), (9, {"action_mode": "gimbal"})],
)
def test_slosh_lockstep_equals_the_row_by_row_step_to_round_off(n, extra):
    """``slosh_lockstep``: the plant of all rows in the plant's lockstep groups (70 rows: two
    threads of 35, with sensor noise, engine-out, stuck-nozzle and fluctuation faults and
    autoresets; the external roll-tvc assignment; gimbal actions); states equal the single-env
    arithmetic to round-off, flags exactly."""
    eb, worst = _run_lockstep_pair(n, 40, **extra)
    assert eb.fleet.parallel == (n >= 64)
    assert worst < 1e-9


def test_slosh_lockstep_paths_agree_bit_for_bit(monkeypatch):
    """70 lockstep slosh rows through the plant's GIL-free threads and through the Python
    workers' split of the whole env step: the same numbers bit for bit."""
    from spaceplane_env.dynamics import drivers
    from spaceplane_env.envs import _vehicle

    if drivers.native_driver() is None:
        pytest.skip("the plant's GIL-free workers do not run on this platform")
    plant, _ = _run_lockstep_pair(70, 12, seed=11)
    monkeypatch.setattr(_vehicle, "ROWS_PATH_MIN_ROWS", 64)
    rows, _ = _run_lockstep_pair(70, 12, seed=11)
    assert (plant.fleet.step_path, rows.fleet.step_path) == ("plant", "rows")
    assert np.array_equal(plant.fleet.X, rows.fleet.X)
    assert np.array_equal(plant.fleet.obs, rows.fleet.obs)


def test_slosh_lockstep_rows_do_not_depend_on_the_batch():
    """A row's lockstep result depends on its own inputs only: the first 5 rows of a batch of
    70 (two threads) equal a batch of 5 bit for bit."""
    small, _ = _run_lockstep_pair(5, 12, seed=9)
    big, _ = _run_lockstep_pair(70, 12, seed=9)
    assert np.array_equal(small.fleet.X, big.fleet.X[:5])


def test_slosh_lockstep_is_checked_and_needs_slosh():
    with pytest.raises(ValueError, match="slosh_lockstep must be True or False"):
        TVCAttitudeVectorEnv(2, slosh=True, slosh_lockstep="yes")
    assert not TVCAttitudeVectorEnv(2, slosh_lockstep=True).fleet.lockstep  # rigid: no-op


def test_traces_longer_than_the_first_buffer_grow_and_keep_their_rows():
    """Episodes past the trace buffer's first 256 rows (it doubles): the single env's trace
    keeps every earlier row and equals the vector env's, whose rows restart at autoresets."""
    n_steps = 600
    single = gym.make(ENV_ID, mach=15.0, max_episode_steps=n_steps + 10)
    vec = TVCAttitudeVectorEnv(2, mach=15.0, max_episode_steps=n_steps + 10, record_trace=True)
    from baselines.policies import IndiPolicy

    policy = IndiPolicy.from_env(single)  # flies the whole episode (zero actions diverge)
    obs, _ = single.reset(seed=3)
    vec.reset(seed=3)
    early = None
    for k in range(n_steps):
        a, _ = policy.predict(obs, deterministic=True)
        obs, _, term, _, _ = single.step(a)
        vec.step(np.tile(np.asarray(a, dtype=np.float32), (2, 1)))
        assert not term
        if k == 200:
            early = single.unwrapped.fleet.trace_columns(0).copy()
    tr = single.unwrapped.fleet.trace_columns(0)
    assert tr.shape[0] == n_steps + 1 and single.unwrapped.fleet.tbuf.shape[1] >= n_steps + 1
    assert np.array_equal(tr[: early.shape[0]], early)
    assert np.array_equal(tr, vec.fleet.trace_columns(0))


def test_the_callers_share_of_the_plant_rows_leaves_it_time_for_its_post_pass():
    """On the plant path the calling thread steps fewer plant rows than each worker: it also
    runs the post-plant pass of its rows while they step theirs."""
    from spaceplane_env.dynamics import drivers

    if drivers.native_driver() is None:
        pytest.skip("the plant's GIL-free workers do not run on this platform")
    from spaceplane_env.envs._threads import POST_TO_PLANT, caller_rows

    for n in (32, 64, 100, 191):
        for k in (2, 3, 4):
            b = caller_rows(n, k)
            assert 0 < b <= (n - b) / (k - 1)
            # the most rows whose plant and post-plant pass take no longer than a worker's plant
            assert b * (1.0 + POST_TO_PLANT) <= (n - b) / (k - 1)
            assert (b + 1) * (1.0 + POST_TO_PLANT) > (n - b - 1) / (k - 1)


def test_a_step_path_is_checked_when_chosen():
    vec = TVCAttitudeVectorEnv(4, mach=15.0, slosh=True)
    with pytest.raises(ValueError, match=r"path must be one of \('serial', 'rows', 'plant'\)"):
        vec.fleet.use_step_path("fast")
    # slosh row by row: the plant's batch step would put the rows in lockstep groups
    with pytest.raises(ValueError, match="path 'plant' needs"):
        vec.fleet.use_step_path("plant")
    vec.fleet.use_step_path("rows")
    assert vec.fleet.parallel
