"""The one module that talks to Rerun (``rerun-sdk==0.41.*``): EpisodeTrace -> ``.rrd`` and back.

Rerun's Python API changes between minor releases, so every ``rerun`` call of the project lives
here, and ``rerun`` is imported lazily (:func:`require_rerun`): the core and the env never need it.

What a recording holds (entity paths; "per step" = one row per control step on the timeline
``time``, a duration in s since reset)::

    world                          static  ViewCoordinates FRD: the trajectory frame T
                                           (X along the velocity, Y right, Z down)
    world/velocity                 static  Arrows3D: the velocity direction
    world/vehicle                  per step Transform3D: attitude quaternion body -> T (xyzw)
    world/vehicle/body             static  Transform3D: shifts B so the COM sits at the origin
    world/vehicle/body/hull        static  Mesh3D: HORUS-like fuselage, delta wing, tip fins
    world/vehicle/body/nozzles     static  Mesh3D: one nozzle, drawn once per instance pose
                                   per step InstancePoses3D: per engine its gimbal point and
                                           R_z(psi) R_y(eps) (thrust direction, eq. 5.8); the
                                           viewer needs translations and rotations in the same
                                           row (static translations are not combined)
    world/vehicle/body/thrusters   per step Arrows3D, 5 arrows: 1-3 each engine's exhaust from
                                           its nozzle exit, length ~ thrust (aft, opposite the
                                           thrust force, so it gimbals with the nozzle); 4-5
                                           the roll-thruster force pair at the wing tips,
                                           length ~ roll torque; colours, radii, labels static
    world/vehicle/body/slosh       per step Points3D: slosh-mass positions (if any)
    plots/alpha                    per step Scalars [deg]: (response, command); same for
                                           plots/beta and plots/sigma
    plots/rates                    per step Scalars [deg/s]: p, q, r
    plots/omega_dot                per step Scalars [deg/s^2]: angular acceleration (x, y, z)
    plots/eta                      per step Scalars [-]: eta_x, eta_y, eta_z
    plots/gimbal                   per step Scalars [deg]: eps_1, psi_1, eps_2, psi_2, eps_3, psi_3
    plots/thrust                   per step Scalars [kN]: T_1, T_2, T_3
    plots/rcs                      per step Scalars [kN m]: roll-thruster torque M_x
    plots/reward                   per step Scalars
    plots/slosh                    per step Scalars [m]: (a, b) displacement per slosh mode
                                           (only with slosh modes)
    (each plots/* entity also has a static SeriesLines: names, colours, widths)
    events                         one row per fault event: TextLog at its onset time
    info                           static  TextDocument: design point, metadata
    __properties                   static  RecordingInfo: the recording's name

Cost (``benchmarks/bench_recording.py``): a recording is a fixed number of chunks, one per
entity, whatever the episode's length, built without Python loops over rows; the parts that are
the same in every recording (meshes, series styles, the blueprint's chunks) are built once per
process. Rerun's per-chunk cost dominates (Arrow IPC + LZ4 + the file footer, ~0.1-0.2 ms per
chunk). Embedding the blueprint needs a ``RecordingStream`` (sink and batcher threads) and a
second store, about doubling the cost; :func:`write_rrd` without it hands the chunks to Rerun's
file encoder in one call (``LazyChunkStream.write_rrd``), and ``RecordEpisodes`` writes the
layout once per folder instead (:func:`write_blueprint`).
"""

from __future__ import annotations

import hashlib
import json
import os
import uuid
import warnings
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from spaceplane_env.extras import require
from spaceplane_env.trace import N_ENGINES, EpisodeTrace, thrust_direction_b
from spaceplane_env.viz.geometry import WING_SEMI_SPAN_M, horus_mesh, nozzle_mesh

if TYPE_CHECKING:  # pragma: no cover
    import rerun

__all__ = [
    "APPLICATION_ID",
    "RERUN_MINOR",
    "RecordingData",
    "ascent_chunks",
    "blueprint",
    "log_trace",
    "read_rrd",
    "recording_id_for",
    "require_rerun",
    "temporal_entity_paths",
    "trace_chunks",
    "warm_up",
    "write_ascent_rrd",
    "write_blueprint",
    "write_rrd",
]

APPLICATION_ID = "spaceplane_env"
RERUN_MINOR = "0.41"
TIMELINE = "time"

_DEFAULT_COM_B = np.array([-24.23, 0.0, 0.0])  # thesis eq. 2.1 dry COM, x from the nose
_PLUME_LENGTH_M = 8.0  # exhaust arrow length at reference thrust
_RCS_LENGTH_M = 4.0  # roll-thruster arrow length at reference torque
_NOZZLE_LENGTH_M = 3.0
_RCS_STATION_B = np.array([-31.0, WING_SEMI_SPAN_M - 0.8, 1.7])

_ENGINE_COLORS = np.array([(230, 85, 60), (60, 140, 230), (70, 180, 90)], dtype=np.uint8)
_AXIS_COLORS = np.array([(220, 60, 60), (60, 170, 60), (60, 100, 230)], dtype=np.uint8)
_CMD_COLOR = (120, 120, 120)
_RCS_COLOR = (200, 80, 220)

_rr_cache: tuple[Any, Any] | None = None


def require_rerun():
    """Import rerun and rerun.blueprint (once); clear ImportError if it is not installed.

    Returns:
        ``(rerun, rerun.blueprint)``.
    """
    global _rr_cache
    if _rr_cache is None:
        rr = require("rerun", f"Rerun recordings (rerun-sdk {RERUN_MINOR}.*)")
        import rerun.blueprint as rrb

        if not rr.__version__.startswith(RERUN_MINOR + "."):
            warnings.warn(
                f"spaceplane_env's Rerun adapter is written for rerun-sdk {RERUN_MINOR}.*, "
                f"found {rr.__version__}; recordings may fail or differ",
                RuntimeWarning,
                stacklevel=2,
            )
        _rr_cache = (rr, rrb)
    return _rr_cache


# ---------------------------------------------------------------------- paths
_HULL = "world/vehicle/body/hull"
_NOZZLES = "world/vehicle/body/nozzles"
_THRUSTERS = "world/vehicle/body/thrusters"
_SLOSH = "world/vehicle/body/slosh"

_ANGLE_NAMES = ("alpha", "beta", "sigma")


@dataclass(frozen=True)
class _Plot:
    """One time-series entity: its path, and per series a name, an RGB colour and a width."""

    path: str
    names: tuple[str, ...]
    colors: tuple[tuple[int, int, int], ...]
    widths: tuple[float, ...]


def _rgb(c) -> tuple[int, int, int]:
    return tuple(int(v) for v in c)


_PLOTS = tuple(
    [
        _Plot(
            f"plots/{a}",
            (a, f"{a} command"),
            (_rgb(_AXIS_COLORS[i]), _CMD_COLOR),
            (2.0, 1.0),
        )
        for i, a in enumerate(_ANGLE_NAMES)
    ]
    + [
        _Plot("plots/rates", tuple("pqr"), tuple(map(_rgb, _AXIS_COLORS)), (1.5,) * 3),
        _Plot(
            "plots/omega_dot",
            ("dp/dt", "dq/dt", "dr/dt"),
            tuple(map(_rgb, _AXIS_COLORS)),
            (1.5,) * 3,
        ),
        _Plot("plots/eta", ("eta_x", "eta_y", "eta_z"), tuple(map(_rgb, _AXIS_COLORS)), (1.5,) * 3),
        _Plot(
            "plots/gimbal",
            tuple(f"{a}_{k}" for k in range(1, N_ENGINES + 1) for a in ("eps", "psi")),
            tuple(_rgb(c) for c in _ENGINE_COLORS for _ in range(2)),
            (2.0, 1.0) * N_ENGINES,
        ),
        _Plot(
            "plots/thrust",
            tuple(f"T_{k}" for k in range(1, N_ENGINES + 1)),
            tuple(map(_rgb, _ENGINE_COLORS)),
            (1.5,) * N_ENGINES,
        ),
        _Plot("plots/rcs", ("M_x roll thrusters",), (_RCS_COLOR,), (1.5,)),
        _Plot("plots/reward", ("reward",), ((90, 90, 90),), (1.5,)),
    ]
)


def _slosh_plot(n_modes: int) -> _Plot:
    return _Plot(
        "plots/slosh",
        tuple(f"mode {j} {c}" for j in range(1, n_modes + 1) for c in "ab"),
        tuple(_rgb(c) for _ in range(n_modes) for c in _AXIS_COLORS[:2]),
        (1.5,) * (2 * n_modes),
    )


def temporal_entity_paths(trace: EpisodeTrace) -> list[str]:
    """Entity paths that carry exactly one row per control step for this trace."""
    paths = ["world/vehicle", _NOZZLES, _THRUSTERS]
    if trace.n_slosh_modes:
        paths.append(_SLOSH)
    paths += [p.path for p in _PLOTS]
    if trace.n_slosh_modes:
        paths.append("plots/slosh")
    return paths


def _plot_values(trace: EpisodeTrace) -> list[np.ndarray]:
    """Per plot of ``_PLOTS`` (then slosh, if any) its (rows, series) values in display units."""
    n = len(trace)
    ang = np.rad2deg(trace.angles_rad)
    cmd = np.rad2deg(trace.angles_cmd_rad)
    values = [np.stack([ang[:, i], cmd[:, i]], axis=1) for i in range(3)]
    values += [
        np.rad2deg(trace.omega_b_radps),
        np.rad2deg(trace.omega_dot_b_radps2),
        trace.eta,
        np.rad2deg(trace.gimbal_rad).reshape(n, 2 * N_ENGINES),
        trace.thrust_n * 1e-3,
        trace.m_rcs_x_nm * 1e-3,
        trace.reward,
    ]
    if trace.n_slosh_modes:
        values.append(trace.slosh_disp_m.reshape(n, 2 * trace.n_slosh_modes))
    return [np.ascontiguousarray(v, dtype=np.float64).reshape(n, -1) for v in values]


# ---------------------------------------------------------------------- math helpers
def _gimbal_quat_xyzw(gimbal_rad: np.ndarray) -> np.ndarray:
    """Quaternions of R_z(psi) R_y(eps) for (..., 2) gimbal angles: x_local -> thrust direction."""
    he, hp = 0.5 * gimbal_rad[..., 0], 0.5 * gimbal_rad[..., 1]
    ce, se, cp, sp = np.cos(he), np.sin(he), np.cos(hp), np.sin(hp)
    # (0, 0, sp, cp) * (0, se, 0, ce)
    return np.stack([-sp * se, cp * se, sp * ce, cp * ce], axis=-1)


def recording_id_for(trace: EpisodeTrace) -> str:
    """A recording id that depends only on the trace's content (same episode, same id)."""
    h = hashlib.blake2b(digest_size=16)
    h.update(json.dumps(_jsonable(trace.metadata), sort_keys=True).encode())
    h.update(np.float64([trace.dt_s, trace.mach]).tobytes())
    for name in ("t_s", "angles_rad", "omega_b_radps", "gimbal_rad", "thrust_n"):
        h.update(np.ascontiguousarray(getattr(trace, name)).tobytes())
    return str(uuid.UUID(bytes=h.digest()))


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def _ref_scale(values: np.ndarray, nominal: Any) -> float:
    if nominal is not None and float(nominal) > 0.0:
        return float(nominal)
    peak = float(np.max(np.abs(values))) if values.size else 0.0
    return peak if peak > 0.0 else 1.0


# ---------------------------------------------------------------------- static parts, built once
@lru_cache(maxsize=1)
def _static_scene() -> tuple[tuple[str, tuple], ...]:
    """The static entities that are the same in every recording, as ``(path, archetypes)``.

    Built once per process: constructing an archetype converts its arrays to Arrow, which for
    the meshes and the series styles costs more than logging them.
    """
    rr, _ = require_rerun()
    hull = horus_mesh()
    nozzle = nozzle_mesh(length_m=_NOZZLE_LENGTH_M)
    scene = [
        ("world", (rr.ViewCoordinates.FRD,)),
        (
            "world/velocity",
            (
                rr.Arrows3D(
                    vectors=[[20.0, 0.0, 0.0]],
                    origins=[[14.0, 0.0, 0.0]],
                    colors=[(250, 200, 40)],
                    labels=["V"],
                    radii=0.15,
                ),
            ),
        ),
        (
            _HULL,
            (
                rr.Mesh3D(
                    vertex_positions=hull.positions,
                    vertex_normals=hull.normals,
                    vertex_colors=hull.colors,
                ),
            ),
        ),
        # One mesh drawn once per engine: the per-step InstancePoses3D place and gimbal it.
        (
            _NOZZLES,
            (
                rr.Mesh3D(
                    vertex_positions=nozzle.positions,
                    vertex_normals=nozzle.normals,
                    vertex_colors=nozzle.colors,
                ),
            ),
        ),
        # Arrows 1-3: each engine's exhaust; 4-5: the roll-thruster forces at the wing tips.
        (
            _THRUSTERS,
            (
                rr.Arrows3D.from_fields(
                    colors=np.vstack([_ENGINE_COLORS, [_RCS_COLOR] * 2]),
                    radii=[0.3] * N_ENGINES + [0.2, 0.2],
                    labels=[f"engine {k}" for k in range(1, N_ENGINES + 1)]
                    + ["roll thruster", "roll thruster"],
                ),
            ),
        ),
    ]
    scene += [(p.path, (_series_lines(p),)) for p in _PLOTS]
    return tuple(scene)


def _series_lines(plot: _Plot):
    rr, _ = require_rerun()
    return rr.SeriesLines(
        names=list(plot.names),
        colors=np.asarray(plot.colors, dtype=np.uint8),
        widths=np.asarray(plot.widths, dtype=np.float32),
    )


def _static_chunk(path: str, archetypes, index=()):
    """One chunk holding ``archetypes`` (one row; static when ``index`` is empty)."""
    from rerun.chunk import Chunk

    columns = [
        batch.partition([len(batch.as_arrow_array())])
        for arch in archetypes
        for batch in arch.as_component_batches()
    ]
    return Chunk.from_columns(path, indexes=list(index), columns=columns)


@lru_cache(maxsize=1)
def _static_scene_chunks() -> tuple:
    """:func:`_static_scene` as ready-made chunks, sent with one ``send_chunks`` per recording."""
    return tuple(_static_chunk(path, archetypes) for path, archetypes in _static_scene())


class _CallRecorder:
    """Stands in for a blueprint stream once, keeping the ``(path, archetypes)`` it is sent."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, list, bool]] = []

    def log(self, path: str, entity, *extra, static: bool = False) -> None:
        archetypes = []
        for item in (entity, *extra):
            archetypes += list(item) if isinstance(item, list | tuple) else [item]
        self.calls.append((path, archetypes, static))


@lru_cache(maxsize=1)
def _blueprint_chunks() -> tuple:
    """:func:`blueprint` as the chunks a blueprint stream would hold (built once).

    Rerun logs a blueprint on the ``blueprint`` timeline at sequence 0
    (``rerun.blueprint.api.create_in_memory_blueprint``); the same is done here, once.
    """
    rr, _ = require_rerun()
    rec = _CallRecorder()
    blueprint()._log_to_stream(rec)
    at_zero = [rr.TimeColumn("blueprint", sequence=[0])]
    return tuple(
        _static_chunk(path, archetypes, () if static else at_zero)
        for path, archetypes, static in rec.calls
    )


def _blueprint_storage(application_id: str):
    """A fresh in-memory blueprint store holding :func:`blueprint`, for one ``save``.

    ``save`` takes the store's messages, so each recording needs its own store; the chunks in
    it are built once per process.
    """
    rr, _ = require_rerun()
    from rerun import bindings

    stream = rr.RecordingStream._from_native(
        bindings.new_blueprint(
            application_id=application_id,
            make_default=False,
            make_thread_default=False,
            default_enabled=True,
        )
    )
    memory = stream.memory_recording()
    rr.send_chunks(_blueprint_chunks(), recording=stream)
    return memory.storage


def warm_up() -> None:
    """Build the once-per-process parts of a recording now (static scene, blueprint chunks).

    :func:`write_rrd` builds them on first use; this moves that one-off cost (tens of ms,
    mostly the meshes) out of the first recording, e.g. before timing.
    """
    _static_scene_chunks()
    _blueprint_chunks()


# ---------------------------------------------------------------------- blueprint
def blueprint():
    """Default layout: 3D attitude view and event log on the left, time series on the right."""
    _, rrb = require_rerun()

    def ts(origin: str, name: str):
        return rrb.TimeSeriesView(origin=origin, name=name)

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(origin="/world", name="Attitude (trajectory frame)"),
                rrb.TextLogView(origin="/events", name="Faults"),
                row_shares=[4, 1],
            ),
            rrb.Grid(
                ts("/plots/alpha", "alpha [deg]"),
                ts("/plots/beta", "beta [deg]"),
                ts("/plots/sigma", "sigma [deg]"),
                ts("/plots/rates", "p, q, r [deg/s]"),
                ts("/plots/eta", "moment fractions eta"),
                ts("/plots/gimbal", "gimbal eps, psi [deg]"),
                ts("/plots/thrust", "thrust [kN]"),
                ts("/plots/rcs", "roll thrusters [kN m]"),
                grid_columns=2,
            ),
            column_shares=[2, 3],
        ),
        collapse_panels=True,
    )


# ---------------------------------------------------------------------- logging
def log_trace(
    trace: EpisodeTrace,
    rec: rerun.RecordingStream,
    *,
    slosh_exaggeration: float = 1.0,
) -> None:
    """Log one episode into an open recording stream (static geometry and per-step columns).

    Args:
        trace: the episode (at least one row).
        rec: an open ``rerun.RecordingStream``.
        slosh_exaggeration: factor on slosh displacements in the 3D view only (they are
            centimetres on a 37 m vehicle); the plots always show true values.
    """
    rr, _ = require_rerun()
    rr.send_chunks(trace_chunks(trace, slosh_exaggeration=slosh_exaggeration), recording=rec)


def trace_chunks(trace: EpisodeTrace, *, slosh_exaggeration: float = 1.0) -> list:
    """The recording's content as ``rerun.chunk.Chunk`` objects (see :func:`log_trace`).

    One chunk per entity (a temporal entity holds the whole episode in one chunk) and no Python
    loop over rows: a recording costs a fixed number of calls, whatever the episode's length.
    The shared static scene comes from a per-process cache.
    """
    rr, _ = require_rerun()
    n = len(trace)
    if n == 0:
        raise ValueError("trace has no rows; nothing to record")
    if not (np.isfinite(slosh_exaggeration) and slosh_exaggeration > 0):
        raise ValueError(f"slosh_exaggeration must be > 0, got {slosh_exaggeration!r}")
    from rerun.chunk import Chunk

    idx = [rr.TimeColumn(TIMELINE, duration=np.asarray(trace.t_s, dtype=np.float64))]
    chunks = list(_static_scene_chunks())

    def per_step(path: str, columns) -> None:
        chunks.append(Chunk.from_columns(path, indexes=idx, columns=columns))

    def static(path: str, *archetypes) -> None:
        chunks.append(_static_chunk(path, archetypes))

    m = trace.n_slosh_modes

    # --- static parts that depend on this trace
    com_b = _DEFAULT_COM_B if trace.com_b is None else trace.com_b
    static("world/vehicle/body", rr.Transform3D(translation=-np.asarray(com_b, dtype=np.float64)))
    meta_lines = [
        f"# Episode at Mach {trace.mach:g}",
        "",
        f"- control step: {trace.dt_s} s",
        f"- rows: {n}",
    ]
    meta_lines += [f"- {k}: {json.dumps(_jsonable(v))}" for k, v in sorted(trace.metadata.items())]
    static("info", rr.TextDocument("\n".join(meta_lines), media_type=rr.MediaType.MARKDOWN))

    # --- attitude
    per_step("world/vehicle", rr.Transform3D.columns(quaternion=trace.quat_bt_xyzw))

    # --- engines: nozzles gimbal about their gimbal points (R_z(psi) R_y(eps)); the exhaust
    # leaves the nozzle exit opposite the thrust direction, length ~ thrust
    three = np.full(n, N_ENGINES)
    pos = np.asarray(trace.engine_positions_b, dtype=np.float64)
    per_step(
        _NOZZLES,
        rr.InstancePoses3D.columns(
            translations=np.tile(pos, (n, 1)),
            quaternions=_gimbal_quat_xyzw(trace.gimbal_rad).reshape(-1, 4),
        ).partition(three),
    )
    thrust = trace.thrust_n
    t_ref = _ref_scale(thrust, trace.metadata.get("thrust_nominal_n"))
    d = thrust_direction_b(trace.gimbal_rad)  # (n, 3, 3)
    origins = np.empty((n, N_ENGINES + 2, 3))
    vectors = np.zeros((n, N_ENGINES + 2, 3))
    origins[:, :N_ENGINES] = pos[None] - _NOZZLE_LENGTH_M * d
    vectors[:, :N_ENGINES] = d * (-_PLUME_LENGTH_M / t_ref * thrust)[..., None]
    # roll thrusters: a force pair at the wing tips, +Z_b on the right for +M_x
    origins[:, N_ENGINES] = _RCS_STATION_B
    origins[:, N_ENGINES + 1] = _RCS_STATION_B * np.array([1.0, -1.0, 1.0])
    m_x = trace.m_rcs_x_nm
    length = _RCS_LENGTH_M * m_x / _ref_scale(m_x, trace.metadata.get("rcs_torque_max_nm"))
    vectors[:, N_ENGINES, 2] = length
    vectors[:, N_ENGINES + 1, 2] = -length
    per_step(
        _THRUSTERS,
        rr.Arrows3D.columns(
            origins=origins.reshape(-1, 3), vectors=vectors.reshape(-1, 3)
        ).partition(np.full(n, N_ENGINES + 2)),
    )

    # --- slosh masses
    plots = _PLOTS
    if m:
        disp = trace.slosh_disp_m * slosh_exaggeration
        spos = trace.slosh_rest_b[None] + disp @ trace.slosh_axes_b
        mass = trace.slosh_mass_kg
        radii = 0.25 + 0.6 * np.cbrt(mass / max(float(np.max(mass)), 1e-12))
        static(_SLOSH, rr.Points3D.from_fields(radii=radii, colors=[(40, 200, 230)]))
        per_step(
            _SLOSH, rr.Points3D.columns(positions=spos.reshape(-1, 3)).partition(np.full(n, m))
        )
        slosh_plot = _slosh_plot(m)
        static(slosh_plot.path, _series_lines(slosh_plot))
        plots = (*_PLOTS, slosh_plot)

    # --- time series: one entity per plot, one scalar instance per line
    for plot, values in zip(plots, _plot_values(trace), strict=True):
        per_step(plot.path, rr.Scalars.columns(scalars=values))

    # --- faults as events
    if trace.events:
        chunks.append(
            Chunk.from_columns(
                "events",
                indexes=[rr.TimeColumn(TIMELINE, duration=[e.t_s for e in trace.events])],
                columns=rr.TextLog.columns(
                    text=[e.describe() for e in trace.events],
                    level=["WARN"] * len(trace.events),
                ),
            )
        )
    return chunks


def write_rrd(
    trace: EpisodeTrace,
    path: str | Path,
    *,
    recording_id: str | None = None,
    application_id: str = APPLICATION_ID,
    with_blueprint: bool = True,
    slosh_exaggeration: float = 1.0,
) -> Path:
    """Write one episode to an ``.rrd`` file (parents created) and return its path.

    The recording id defaults to :func:`recording_id_for` (content-derived), and no wall-clock
    recording properties are sent, so the same episode gives the same recorded data.

    ``with_blueprint`` (default) embeds :func:`blueprint` as the file's default layout; that
    needs a ``RecordingStream`` with a blueprint store beside the recording. Without it the
    chunks go to Rerun's file encoder in one synchronous call (no stream, no sink threads),
    about half the cost; give the viewer the layout from a blueprint file
    (:func:`write_blueprint`) or let it choose one.
    """
    rr, _ = require_rerun()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rid = recording_id or recording_id_for(trace)
    chunks = trace_chunks(trace, slosh_exaggeration=slosh_exaggeration)
    name = trace.metadata.get("name") or f"Mach {trace.mach:g}"
    # What ``send_recording_name`` sends: the recording's name as a static property.
    info = rr.archetypes.RecordingInfo(name=str(name))
    chunks.append(_static_chunk("/__properties", [info]))
    if not with_blueprint:
        from rerun.chunk import LazyChunkStream

        LazyChunkStream.from_iter(chunks).write_rrd(
            path, application_id=application_id, recording_id=rid
        )
        return path
    from rerun import bindings

    rec = rr.RecordingStream(application_id, recording_id=rid, send_properties=False)
    try:
        bindings.save(
            path=str(path),
            default_blueprint=_blueprint_storage(application_id),
            recording=rec.to_native(),
            write_footer=True,
        )
        rr.send_chunks(chunks, recording=rec)
    finally:
        rec.disconnect()  # flushes: the file is complete when this returns
    return path


def write_blueprint(path: str | Path, application_id: str = APPLICATION_ID) -> Path:
    """Write :func:`blueprint` to a ``.rbl`` file (parents created); open it in the viewer
    with recordings written without one (``rerun episode-00000.rrd layout.rbl``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # Written beside and renamed: wrappers of several (sub-)envs may share one folder.
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}")
    try:
        blueprint().save(application_id, tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


# ---------------------------------------------------------------------- reading back
@dataclass
class EntityData:
    """Data of one entity read back from a recording.

    ``index``: timeline name -> (rows,) array (``time`` in seconds); empty for static data.
    ``components``: component name (e.g. ``"Scalars:scalars"``) -> list with one numpy array
    per row (the row's instances), in time order.
    """

    static: bool
    index: dict[str, np.ndarray] = field(default_factory=dict)
    components: dict[str, list[np.ndarray]] = field(default_factory=dict)

    @property
    def n_rows(self) -> int:
        if not self.components:
            return 0
        return len(next(iter(self.components.values())))

    def values(self, component: str) -> np.ndarray:
        """Stack a component's rows into one array (rows, instances, ...)."""
        return np.stack(self.components[component])


@dataclass
class RecordingData:
    """A recording read back by :func:`read_rrd`: application/recording ids and entities
    (``temporal`` and ``static`` maps from entity path without the leading slash)."""

    application_id: str
    recording_id: str
    temporal: dict[str, EntityData]
    static: dict[str, EntityData]
    blueprints: int


def _iter_list(col) -> list[np.ndarray]:
    import pyarrow as pa

    offsets = np.asarray(col.offsets)
    flat = col.flatten()
    width = None
    if pa.types.is_fixed_size_list(flat.type):
        width = flat.type.list_size
        flat = flat.flatten()
    try:
        vals = flat.to_numpy(zero_copy_only=False)
    except (pa.ArrowInvalid, NotImplementedError):
        vals = np.array(flat.to_pylist(), dtype=object)
    if width is not None:
        vals = vals.reshape(-1, width)
    return [vals[offsets[i] : offsets[i + 1]] for i in range(len(offsets) - 1)]


def read_rrd(path: str | Path) -> RecordingData:
    """Read a recording back with Rerun's chunk reader (``rerun.chunk.RrdReader``).

    Chunks of the same entity are merged and sorted by the ``time`` timeline.
    """
    rr, _ = require_rerun()
    from rerun.chunk import RrdReader

    reader = RrdReader(Path(path))
    stores = reader.recordings()
    if not stores:
        raise ValueError(f"{path}: no recording store in this file")
    store = stores[0]
    temporal: dict[str, dict[str, list]] = {}
    static: dict[str, EntityData] = {}
    for chunk in reader.stream(store=store).to_chunks():
        ent = chunk.entity_path.lstrip("/")
        rb = chunk.to_record_batch()
        names = rb.schema.names
        data_cols = [
            nm
            for nm, f in zip(names, rb.schema, strict=True)
            if (f.metadata or {}).get(b"rerun:kind") == b"data"
        ]
        if chunk.is_static:
            e = static.setdefault(ent, EntityData(static=True))
            for nm in data_cols:
                e.components[nm] = _iter_list(rb.column(nm))
            continue
        acc = temporal.setdefault(ent, {"index": {}, "components": {}})
        for tl in chunk.timeline_names:
            arr = rb.column(tl)
            vals = np.asarray(arr.cast("int64").to_numpy(zero_copy_only=False))
            acc["index"].setdefault(tl, []).append(vals)
        for nm in data_cols:
            acc["components"].setdefault(nm, []).extend(_iter_list(rb.column(nm)))
    out: dict[str, EntityData] = {}
    for ent, acc in temporal.items():
        index = {tl: np.concatenate(v) for tl, v in acc["index"].items()}
        order = np.argsort(
            index[TIMELINE if TIMELINE in index else next(iter(index))], kind="stable"
        )
        index = {tl: v[order] for tl, v in index.items()}
        if TIMELINE in index:
            index[TIMELINE] = index[TIMELINE] * 1e-9
        comps = {nm: [rows[i] for i in order] for nm, rows in acc["components"].items()}
        out[ent] = EntityData(static=False, index=index, components=comps)
    return RecordingData(
        application_id=store.application_id,
        recording_id=store.recording_id,
        temporal=out,
        static=static,
        blueprints=len(reader.blueprints()),
    )


def ascent_chunks(
    times_s,
    mach,
    altitude_m,
    downrange_m,
    attitude_rad,
    alpha_cmd_rad,
    title: str = "",
) -> list:
    """An ascent's recording as chunks: ``trajectory/path`` (altitude [km] against downrange
    [km], static) with ``trajectory/vehicle`` moving along it, ``profile/design_points``
    (Table 2.3's Mach-altitude points, static) with ``profile/flown`` and the vehicle's point
    there, and the series ``plots/alpha`` (response, command) and ``plots/beta_sigma`` [deg],
    ``plots/mach`` and ``plots/altitude`` [km], on the ``time`` timeline."""
    rr, _ = require_rerun()
    from rerun.chunk import Chunk

    from spaceplane_env.mission import DESIGN_MACHS, design_point

    design_mach = np.asarray(DESIGN_MACHS, dtype=np.float64)
    design_altitude_m = np.array([design_point(float(m)).altitude_m for m in DESIGN_MACHS])
    t = np.asarray(times_s, dtype=np.float64)
    n = t.size
    if n == 0:
        raise ValueError("the ascent has no steps; nothing to record")
    idx = [rr.TimeColumn(TIMELINE, duration=t)]
    h_km = np.asarray(altitude_m, dtype=np.float64) / 1e3
    x_km = np.asarray(downrange_m, dtype=np.float64) / 1e3
    m = np.asarray(mach, dtype=np.float64)
    att = np.degrees(np.asarray(attitude_rad, dtype=np.float64))
    cmd = np.degrees(np.asarray(alpha_cmd_rad, dtype=np.float64))
    path = np.stack([x_km, h_km], axis=1)
    prof = np.stack([m, h_km], axis=1)
    chunks = [
        _static_chunk("trajectory/path", [rr.LineStrips2D([path], colors=[(60, 100, 230)])]),
        _static_chunk(
            "profile/design_points",
            [
                rr.Points2D(
                    np.stack([design_mach, np.asarray(design_altitude_m) / 1e3], axis=1),
                    colors=[(230, 120, 30)],
                    radii=0.15,
                )
            ],
        ),
        _static_chunk("profile/flown", [rr.LineStrips2D([prof], colors=[(60, 100, 230)])]),
        _static_chunk(
            "info", [rr.TextDocument(f"# {title or 'Ascent'}", media_type=rr.MediaType.MARKDOWN)]
        ),
    ]
    one = np.ones(n, dtype=np.int64)
    for name, pts in (("trajectory/vehicle", path), ("profile/vehicle", prof)):
        chunks.append(
            Chunk.from_columns(
                name, indexes=idx, columns=rr.Points2D.columns(positions=pts).partition(one)
            )
        )
    series = (
        ("plots/alpha", ("alpha", "command"), np.stack([att[:, 0], cmd], axis=1)),
        ("plots/beta_sigma", ("beta", "sigma"), att[:, 1:3]),
        ("plots/mach", ("Mach",), m[:, None]),
        ("plots/altitude", ("altitude [km]",), h_km[:, None]),
    )
    for name, names, values in series:
        plot = _Plot(
            name, names, tuple(_rgb(c) for c in _AXIS_COLORS[: len(names)]), (2.0,) * len(names)
        )
        chunks.append(_static_chunk(name, [_series_lines(plot)]))
        chunks.append(
            Chunk.from_columns(name, indexes=idx, columns=rr.Scalars.columns(scalars=values))
        )
    return chunks


def write_ascent_rrd(path: str | Path, chunks: list, title: str = "ascent") -> Path:
    """Write :func:`ascent_chunks` to an ``.rrd`` file (parents created); the viewer picks
    the layout."""
    rr, _ = require_rerun()
    from rerun.chunk import LazyChunkStream

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    info = rr.archetypes.RecordingInfo(name=str(title))
    chunks = [*chunks, _static_chunk("/__properties", [info])]
    rid = "ascent-" + uuid.uuid5(uuid.NAMESPACE_URL, str(title)).hex[:12]
    LazyChunkStream.from_iter(chunks).write_rrd(
        path, application_id=APPLICATION_ID, recording_id=rid
    )
    return path
