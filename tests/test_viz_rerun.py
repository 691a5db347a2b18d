"""Rerun adapter: write a recording, read it back with rerun's chunk reader, check the data."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("rerun")

from spaceplane_env.trace import thrust_direction_b  # noqa: E402
from spaceplane_env.viz import rerun_adapter as ra  # noqa: E402
from spaceplane_env.viz.synthetic import second_order_step_trace  # noqa: E402


@pytest.fixture(scope="module")
def trace():
    return second_order_step_trace(duration_s=6.0, fault_at_s=2.0, seed=3)


@pytest.fixture(scope="module")
def recording(trace, tmp_path_factory):
    path = ra.write_rrd(trace, tmp_path_factory.mktemp("rrd") / "ep.rrd")
    return ra.read_rrd(path)


def _rotate(q_xyzw: np.ndarray, v: np.ndarray) -> np.ndarray:
    x, y, z, w = q_xyzw
    u = np.array([x, y, z])
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def test_expected_entities_one_row_per_step(trace, recording):
    n = len(trace)
    expected = ra.temporal_entity_paths(trace)
    missing = set(expected) - set(recording.temporal)
    assert not missing
    for path in expected:
        ent = recording.temporal[path]
        assert ent.n_rows == n, path
        np.testing.assert_allclose(ent.index["time"], trace.t_s, atol=1e-9)
    assert recording.application_id == ra.APPLICATION_ID
    assert recording.blueprints == 1
    static = ("world", "world/vehicle/body/hull", "world/vehicle/body/nozzles", "info")
    for path in static:
        assert path in recording.static, path


def test_time_series_values(trace, recording):
    alpha = recording.temporal["plots/alpha"].values("Scalars:scalars")
    assert alpha.shape == (len(trace), 2)
    np.testing.assert_allclose(alpha[:, 0], np.rad2deg(trace.alpha_rad), rtol=1e-12)
    np.testing.assert_allclose(alpha[:, 1], np.rad2deg(trace.alpha_cmd_rad), rtol=1e-12)
    gimbal = recording.temporal["plots/gimbal"].values("Scalars:scalars")
    np.testing.assert_allclose(gimbal.reshape(-1, 3, 2), np.rad2deg(trace.gimbal_rad))
    thrust = recording.temporal["plots/thrust"].values("Scalars:scalars")
    np.testing.assert_allclose(thrust, trace.thrust_n * 1e-3)


def test_attitude_and_gimbal_geometry(trace, recording):
    n = len(trace)
    q = recording.temporal["world/vehicle"].values("Transform3D:quaternion")[:, 0]
    np.testing.assert_allclose(q, trace.quat_bt_xyzw, atol=1e-6)  # stored as float32
    # One nozzle mesh, drawn once per engine at its gimbal point, rotated R_z(psi) R_y(eps).
    poses = recording.temporal["world/vehicle/body/nozzles"]
    qg = poses.values("InstancePoses3D:quaternions")
    pos = poses.values("InstancePoses3D:translations")
    assert qg.shape == (n, 3, 4) and pos.shape == (n, 3, 3)
    d = thrust_direction_b(trace.gimbal_rad)  # (n, 3, 3)
    got = np.array([[_rotate(qq, np.array([1.0, 0.0, 0.0])) for qq in row] for row in qg])
    np.testing.assert_allclose(got, d, atol=1e-6)
    np.testing.assert_allclose(pos, np.broadcast_to(trace.engine_positions_b, pos.shape))
    # Plumes: from each nozzle exit, opposite the thrust direction, length ~ thrust (0 when out).
    thrusters = recording.temporal["world/vehicle/body/thrusters"]
    vec = thrusters.values("Arrows3D:vectors")[:, :3]
    origins = thrusters.values("Arrows3D:origins")[:, :3]
    assert vec.shape == origins.shape == (n, 3, 3)
    length = np.linalg.norm(vec, axis=-1)
    ratio = trace.thrust_n / trace.thrust_n.max()
    np.testing.assert_allclose(length / length.max(), ratio, atol=1e-6)
    on = trace.thrust_n > 0
    np.testing.assert_allclose(vec[on] / length[on][:, None], -d[on], atol=1e-5)
    exit_centre = trace.engine_positions_b[None] - ra._NOZZLE_LENGTH_M * d
    np.testing.assert_allclose(origins, exit_centre, atol=1e-5)
    labels = recording.static["world/vehicle/body/thrusters"].components["Arrows3D:labels"][0]
    assert list(labels)[:3] == ["engine 1", "engine 2", "engine 3"]


def test_rcs_and_slosh(trace, recording):
    thrusters = recording.temporal["world/vehicle/body/thrusters"]
    rcs = thrusters.values("Arrows3D:vectors")[:, 3:]
    assert rcs.shape == (len(trace), 2, 3)
    tips = thrusters.values("Arrows3D:origins")[:, 3:]
    np.testing.assert_allclose(tips[:, 0, 1], -tips[:, 1, 1])  # right and left wing tip
    assert np.all(tips[:, 0, 1] > 8.0)
    # Force pair: opposite z on the two wing tips, sign of the roll torque on the right wing.
    np.testing.assert_allclose(rcs[:, 0, 2], -rcs[:, 1, 2])
    nz = np.abs(trace.m_rcs_x_nm) > 0
    assert np.all(np.sign(rcs[nz, 0, 2]) == np.sign(trace.m_rcs_x_nm[nz]))
    slosh = recording.temporal["world/vehicle/body/slosh"].values("Points3D:positions")
    np.testing.assert_allclose(slosh, trace.slosh_positions_b, atol=1e-5)


def test_fault_events(trace, recording):
    ev = recording.temporal["events"]
    assert ev.n_rows == len(trace.events) == 1
    np.testing.assert_allclose(ev.index["time"], [2.0])
    assert "engine_out" in str(ev.components["TextLog:text"][0][0])


@pytest.mark.parametrize("with_blueprint", [True, False])
def test_same_episode_same_data(tmp_path, with_blueprint):
    a = second_order_step_trace(duration_s=3.0, seed=5)
    b = second_order_step_trace(duration_s=3.0, seed=5)
    ra_, rb_ = (
        ra.read_rrd(ra.write_rrd(t, tmp_path / f"{i}.rrd", with_blueprint=with_blueprint))
        for i, t in enumerate((a, b))
    )
    assert ra_.recording_id == rb_.recording_id
    assert set(ra_.temporal) == set(rb_.temporal)
    assert set(ra_.static) == set(rb_.static)
    for path, ent in ra_.static.items():
        for comp, rows in ent.components.items():
            for r1, r2 in zip(rows, rb_.static[path].components[comp], strict=True):
                np.testing.assert_array_equal(r1, r2)
    for path, ent in ra_.temporal.items():
        other = rb_.temporal[path]
        for tl, v in ent.index.items():
            np.testing.assert_array_equal(v, other.index[tl])
        for comp, rows in ent.components.items():
            for r1, r2 in zip(rows, other.components[comp], strict=True):
                np.testing.assert_array_equal(r1, r2)
    # A different episode gets a different id.
    c = second_order_step_trace(duration_s=3.0, seed=6)
    assert ra.recording_id_for(c) != ra_.recording_id


def test_without_blueprint_same_recording(trace, recording, tmp_path):
    bare = ra.read_rrd(ra.write_rrd(trace, tmp_path / "bare.rrd", with_blueprint=False))
    assert bare.blueprints == 0
    assert bare.recording_id == recording.recording_id
    assert set(bare.temporal) == set(recording.temporal)
    assert set(bare.static) == set(recording.static)
    for path, ent in recording.temporal.items():
        for comp, rows in ent.components.items():
            for r1, r2 in zip(rows, bare.temporal[path].components[comp], strict=True):
                np.testing.assert_array_equal(r1, r2)
    name = bare.static["__properties"].components["RecordingInfo:name"][0][0]
    assert str(name) == "Mach 15"


def test_blueprint_file(tmp_path):
    from rerun.chunk import RrdReader

    layout = RrdReader(ra.write_blueprint(tmp_path / "sub" / "layout.rbl"))
    assert len(layout.blueprints()) == 1 and not layout.recordings()
    assert [p.name for p in (tmp_path / "sub").iterdir()] == ["layout.rbl"]  # no temp file left


def test_no_slosh_no_slosh_entities(tmp_path):
    tr = second_order_step_trace(duration_s=1.0, n_slosh_modes=0)
    rec = ra.read_rrd(ra.write_rrd(tr, tmp_path / "x.rrd", with_blueprint=False))
    assert "world/vehicle/body/slosh" not in rec.temporal
    assert rec.blueprints == 0
    assert set(ra.temporal_entity_paths(tr)) <= set(rec.temporal)


def test_bad_input(tmp_path):
    tr = second_order_step_trace(duration_s=1.0)
    empty = type(tr)(0.04, 15.0, tr.engine_positions_b)
    with pytest.raises(ValueError, match="no rows"):
        ra.write_rrd(empty, tmp_path / "e.rrd")
    with pytest.raises(ValueError, match="slosh_exaggeration"):
        ra.write_rrd(tr, tmp_path / "e.rrd", slosh_exaggeration=math.nan)


def test_rerun_is_imported_lazily():
    code = (
        "import sys, spaceplane_env.trace, spaceplane_env.viz.rerun_adapter, "
        "spaceplane_env.viz.plots, spaceplane_env.viz.recording; "
        "print('rerun' in sys.modules, 'matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]
