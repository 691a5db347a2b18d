"""Fault suites that generate their scenarios (``generate`` in configs/faults/*.yaml): the
expansion is reproducible, its draws stay in their ranges, and a bad generator is named."""

from __future__ import annotations

import numpy as np
import pytest

from spaceplane_env.faults import load_suite
from train.config import check_eval_suite

GEN = """
name: gen
seed: 7
scenarios:
  - {name: nominal, weight: 2.0, faults: []}
generate:
  - name: stuck
    count: 50
    weight: 3.0
    faults:
      - {type: stuck_nozzle, engine: {choice: [1, 2, 3]}, eps_deg: {uniform: [-4, 4]},
         psi_deg: {uniform: [-1, 2]}, onset_s: {uniform: [0.5, 6.0]}}
      - {type: thrust_deviation, scale: [1.0, 0.9, 1.0]}
"""


def _write(tmp_path, text, name="gen.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_generated_suite_is_reproducible_and_in_range(tmp_path):
    p = _write(tmp_path, GEN)
    a, b = load_suite(p), load_suite(p)
    assert a == b  # same seed, same scenarios
    assert (
        len(a) == 51 and a.scenario_names[1] == "stuck_000" and a.scenario_names[-1] == "stuck_049"
    )
    w = np.asarray(a.weights)
    assert w.sum() == pytest.approx(1.0) and w[0] == pytest.approx(2 / 5)
    np.testing.assert_allclose(w[1:], 3 / 5 / 50)
    stuck = [s[0] for s in a.scenarios[1:]]
    eps = np.array([f.get("eps_deg") for f in stuck])
    psi = np.array([f.get("psi_deg") for f in stuck])
    onset = np.array([f.onset_s for f in stuck])
    assert eps.min() >= -4 and eps.max() <= 4 and eps.std() > 1.5  # spread, not a constant
    assert psi.min() >= -1 and psi.max() <= 2
    assert onset.min() >= 0.5 and onset.max() <= 6.0
    assert {f.get("engine") for f in stuck} == {1, 2, 3}
    assert all(s[1].get("scale") == (1.0, 0.9, 1.0) for s in a.scenarios[1:])
    other = load_suite(_write(tmp_path, GEN.replace("seed: 7", "seed: 8"), "g8.yaml"))
    assert other.scenarios != a.scenarios


@pytest.mark.parametrize(
    "edit, match",
    [
        (("seed: 7\n", ""), "needs 'seed'"),
        (("{uniform: [-4, 4]}", "{uniform: [4, -4]}"), "uniform HI"),
        (("{uniform: [-4, 4]}", "{normal: [0, 1]}"), r"generate\[0\].*drawn value"),
        (("{uniform: [-4, 4]}", "{uniform: [-6, 6]}"), "gimbal limit"),
        (("count: 50", "count: 0"), r"generate\[0\]\.count"),
    ],
)
def test_bad_generators_are_named(tmp_path, edit, match):
    with pytest.raises(ValueError, match=match):
        load_suite(_write(tmp_path, GEN.replace(*edit)))


def test_v1_suites_load_and_the_heldout_one_is_refused_for_selection():
    for name in ("v1_training", "v1_validation", "v1_heldout"):
        s = load_suite(name)
        onsets = [f.onset_s for sc in s.scenarios for f in sc]
        assert max(onsets) > 1.0  # faults strike within the episode
    check_eval_suite("v1_validation")
    with pytest.raises(ValueError, match="held-out suite 'v1_heldout'"):
        check_eval_suite("v1_heldout")
