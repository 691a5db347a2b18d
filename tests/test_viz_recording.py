"""RecordEpisodes: records every N-th episode, and changes nothing about the run."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("rerun")

from spaceplane_env.trace import EpisodeTrace  # noqa: E402
from spaceplane_env.viz.recording import RecordEpisodes  # noqa: E402
from spaceplane_env.viz.rerun_adapter import read_rrd  # noqa: E402
from spaceplane_env.viz.synthetic import DEFAULT_ENGINE_POSITIONS_B  # noqa: E402


class _NoisyIntegrator(gym.Env):
    """Test double of the env's trace contract: x' = u + noise, one trace row per step."""

    metadata = {"render_modes": []}

    def __init__(self, n_steps: int = 12):
        self.observation_space = gym.spaces.Box(-10.0, 10.0, (3,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
        self.n_steps = n_steps
        self.trace = None

    def _row(self, reward: float, eta) -> None:
        self.trace.append(
            0.04 * self._k,
            self._x,
            [0.01, 0, 0],
            self._x * 0.1,
            np.zeros(3),
            eta,
            np.zeros(6),
            np.full(3, 8e5),
            0.0,
            reward=reward,
        )

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._k = 0
        self._x = self.np_random.normal(size=3) * 0.01
        self.trace = EpisodeTrace(0.04, 15.0, DEFAULT_ENGINE_POSITIONS_B, metadata={"seed": seed})
        self._row(0.0, np.zeros(3))
        return self._x.astype(np.float32), {}

    def step(self, action):
        self._k += 1
        self._x = self._x + 0.04 * np.asarray(action) + 1e-3 * self.np_random.normal(size=3)
        reward = -float(np.sum(self._x**2))
        self._row(reward, action)
        return self._x.astype(np.float32), reward, False, self._k >= self.n_steps, {"k": self._k}


def _run(env, episodes=5, seed=7):
    out = []
    rng = np.random.default_rng(0)
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        done = False
        while not done:
            obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 3))
            out.append((obs.copy(), r, term, trunc, info["k"]))
            done = term or trunc
    return out


@pytest.mark.parametrize("background", [True, False])
def test_records_every_n_and_changes_nothing(tmp_path, background):
    plain = _run(_NoisyIntegrator())
    env = RecordEpisodes(
        _NoisyIntegrator(), tmp_path, every=2, metadata={"controller": "toy"}, background=background
    )
    recorded = _run(env)
    env.flush()
    assert len(plain) == len(recorded)
    for a, b in zip(plain, recorded, strict=True):
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:] == b[1:]
    assert [p.name for p in env.paths] == [f"episode-{i:05d}.rrd" for i in (0, 2, 4)]
    for p in env.paths:
        rec = read_rrd(p)
        assert rec.temporal["plots/alpha"].n_rows == 13  # reset row + 12 steps
    # The env's own trace keeps its metadata; the recording gets the extra entries.
    assert env.unwrapped.trace.metadata == {"seed": 11}
    info = read_rrd(env.paths[0]).static["info"].components["TextDocument:text"][0][0]
    assert "toy" in str(info)


def test_cut_short_episode_written_on_reset_and_close(tmp_path):
    env = RecordEpisodes(_NoisyIntegrator(n_steps=100), tmp_path, every=1)
    env.reset(seed=0)
    for _ in range(3):
        env.step(env.action_space.sample())
    env.reset(seed=1)  # episode 0 cut short: written now
    assert len(env.paths) == 1
    env.flush()
    assert read_rrd(env.paths[0]).temporal["plots/eta"].n_rows == 4
    env.step(env.action_space.sample())
    env.close()
    assert len(env.paths) == 2


def test_write_errors_surface(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    env = RecordEpisodes(_NoisyIntegrator(n_steps=2), blocker / "sub", every=1)
    # The failed write surfaces at the next wrapper call that looks (step/reset) or at close.
    with pytest.raises(OSError):
        _run(env, episodes=1)
        env.close()


@pytest.mark.parametrize(
    "kwargs, match",
    [({"every": 0}, "every"), ({"every": 1.5}, "every"), ({"name_prefix": "a/b"}, "name_prefix")],
)
def test_bad_arguments(tmp_path, kwargs, match):
    with pytest.raises(ValueError, match=match):
        RecordEpisodes(_NoisyIntegrator(), tmp_path, **kwargs)


@pytest.mark.parametrize("embed", [False, True])
def test_layout_once_per_folder_or_in_every_file(tmp_path, embed):
    from rerun.chunk import RrdReader

    env = RecordEpisodes(
        _NoisyIntegrator(n_steps=3), tmp_path, every=1, background=False, embed_blueprint=embed
    )
    _run(env, episodes=2)
    env.close()
    assert len(env.paths) == 2
    assert [read_rrd(p).blueprints for p in env.paths] == [int(embed)] * 2
    if embed:
        assert env.blueprint_path is None and not list(tmp_path.glob("*.rbl"))
    else:
        assert env.blueprint_path == tmp_path / "episode.rbl"
        layout = RrdReader(env.blueprint_path)
        assert len(layout.blueprints()) == 1 and not layout.recordings()
