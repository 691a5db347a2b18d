"""``RecordEpisodes``: a Gymnasium wrapper that writes every N-th episode to a Rerun ``.rrd``.

It only reads ``env.unwrapped.trace`` (an :class:`~spaceplane_env.trace.EpisodeTrace`) when an
episode ends; observations, rewards, flags, ``info`` and every random stream pass through
untouched, so a recorded run is the same run as an unrecorded one. Works for any policy, classic
(``baselines``) or stable-baselines3 (wrap each sub-env of a ``DummyVecEnv``)::

    env = RecordEpisodes(gym.make("spaceplane_env/TVCAttitude-v0"), "runs/rrd", every=10)

Files are named ``{name_prefix}-{episode:05d}.rrd`` (episode counted from 0 since the wrapper
was made). An episode ends on ``terminated`` or ``truncated``; an episode cut short by
``reset()`` or ``close()`` is written too, if it has rows. Rerun is imported only when the first
file is written.

With ``background=True`` (the default) the file is written by one worker thread from a copy of
the trace, so the next episode starts at once; :meth:`flush` (called by ``close``) waits for the
pending writes and re-raises any error they met.

The viewer layout (:func:`~spaceplane_env.viz.rerun_adapter.blueprint`) goes once into
``{name_prefix}.rbl`` in the same folder (``rerun episode-00000.rrd episode.rbl``; the native
viewer keeps it for the application id afterwards), and the episode files carry none: embedding
it needs a Rerun recording stream per file and doubles a recording's cost.
``embed_blueprint=True`` embeds it in every file instead.
"""

from __future__ import annotations

import copy
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any

import gymnasium as gym

from spaceplane_env.trace import EpisodeTrace

__all__ = ["RecordEpisodes"]


class RecordEpisodes(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Record every ``every``-th episode of the wrapped env to ``directory``.

    Args:
        env: an env whose ``unwrapped`` exposes ``trace`` (an ``EpisodeTrace``).
        directory: folder for the ``.rrd`` files (created).
        every: record episodes 0, every, 2*every, ... (>= 1).
        name_prefix: file-name prefix.
        metadata: extra JSON-friendly data written into each recording's info panel
            (e.g. controller name, fault scenario).
        slosh_exaggeration: factor on slosh displacements in the 3D view (see the adapter).
        background: write files on a worker thread (default) instead of inside ``step``.
        embed_blueprint: embed the viewer layout in every file instead of writing it once to
            ``{name_prefix}.rbl`` in ``directory``.

    Attributes:
        paths: the files written (or being written, with ``background``) so far, in order.
        blueprint_path: the layout file (``None`` with ``embed_blueprint`` or before the first
            recording).
    """

    def __init__(
        self,
        env: gym.Env,
        directory: str | Path,
        every: int = 1,
        name_prefix: str = "episode",
        metadata: dict[str, Any] | None = None,
        slosh_exaggeration: float = 1.0,
        background: bool = True,
        embed_blueprint: bool = False,
    ) -> None:
        if int(every) != every or every < 1:
            raise ValueError(f"every must be an integer >= 1, got {every!r}")
        if not name_prefix or "/" in name_prefix:
            raise ValueError(f"name_prefix must be a non-empty file-name part, got {name_prefix!r}")
        gym.utils.RecordConstructorArgs.__init__(
            self,
            directory=str(directory),
            every=every,
            name_prefix=name_prefix,
            metadata=metadata,
            slosh_exaggeration=slosh_exaggeration,
            background=background,
            embed_blueprint=embed_blueprint,
        )
        gym.Wrapper.__init__(self, env)
        if not isinstance(getattr(env.unwrapped, "trace", None), EpisodeTrace | type(None)):
            raise ValueError("env.unwrapped.trace must be an EpisodeTrace (or None before reset)")
        self.directory = Path(directory)
        self.every = int(every)
        self.name_prefix = name_prefix
        self.extra_metadata = dict(metadata or {})
        self.slosh_exaggeration = float(slosh_exaggeration)
        self.background = bool(background)
        self.embed_blueprint = bool(embed_blueprint)
        self.paths: list[Path] = []
        self.blueprint_path: Path | None = None
        self._episode = -1
        self._pending = False
        self._pool: ThreadPoolExecutor | None = None
        self._futures: list[Future] = []

    def _recording_this_episode(self) -> bool:
        return self._episode >= 0 and self._episode % self.every == 0

    def _write(self) -> None:
        self._pending = False
        trace = getattr(self.env.unwrapped, "trace", None)
        if not isinstance(trace, EpisodeTrace) or len(trace) == 0:
            return
        from spaceplane_env.viz.rerun_adapter import require_rerun, write_blueprint, write_rrd

        require_rerun()  # import on this thread: a missing install fails here, not later
        if self.background:
            # A private copy: the env's trace is the env's state and may be refilled next episode.
            trace = EpisodeTrace.from_dict(trace.to_dict())
        else:
            # Written before the env runs again: sharing the arrays is safe; only the metadata
            # (extended below) must not be the env's own dict.
            trace = copy.copy(trace)
            trace.metadata = dict(trace.metadata)
        if self.extra_metadata:
            trace.metadata.update(self.extra_metadata)
            trace.metadata["episode"] = self._episode
        path = self.directory / f"{self.name_prefix}-{self._episode:05d}.rrd"
        self.paths.append(path)
        if not self.embed_blueprint and self.blueprint_path is None:
            self.blueprint_path = write_blueprint(self.directory / f"{self.name_prefix}.rbl")
        kwargs = {
            "slosh_exaggeration": self.slosh_exaggeration,
            "with_blueprint": self.embed_blueprint,
        }
        if not self.background:
            write_rrd(trace, path, **kwargs)
            return
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="rrd-writer")
        self._futures.append(self._pool.submit(write_rrd, trace, path, **kwargs))
        self._raise_done()

    def _raise_done(self) -> None:
        still = []
        for f in self._futures:
            if f.done():
                f.result()  # re-raises a failed write
            else:
                still.append(f)
        self._futures = still

    def flush(self) -> None:
        """Wait until every recording started so far is on disk (re-raises write errors)."""
        futures, self._futures = self._futures, []
        for f in futures:
            f.result()

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        if self._pending:
            self._write()
        self._episode += 1
        self._pending = self._recording_this_episode()
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        out = self.env.step(action)  # (obs, reward, terminated, truncated, info), passed through
        if self._pending and (out[2] or out[3]):
            self._write()
        return out

    def close(self) -> None:
        if self._pending:
            self._write()
        try:
            self.flush()
        finally:
            if self._pool is not None:
                self._pool.shutdown(wait=True)
                self._pool = None
            super().close()
