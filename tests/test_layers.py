"""The import rules of :mod:`tests.import_rules` hold for the project, and the checker catches
each kind of breach (a reverse import, a private cross-import, a cycle) when one is added."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.import_rules import violations

ROOT = Path(__file__).resolve().parents[1]


def test_the_project_keeps_its_import_rules():
    assert violations(ROOT) == []


def _appended(file: str, text: str) -> dict[str, str]:
    """The project with ``text`` appended to ``file`` (read instead of the file)."""
    return {file: (ROOT / file).read_text() + "\n" + text + "\n"}


@pytest.mark.parametrize(
    ("file", "line", "expected"),
    [
        # the library reaching up into the controllers (inside a function, too)
        (
            "spaceplane_env/envs/core.py",
            "def _f():\n    from baselines.policies import make_policy\n",
            "a layer above it",
        ),
        ("baselines/policies.py", "import train.envs", "a layer above it"),
        ("train/envs.py", "from spaceplane_env.cli import main", "a layer above it"),
        ("spaceplane_env/faults.py", "from spaceplane_env.cli import main", "a layer above it"),
        # private modules and names of another unit
        (
            "baselines/policies.py",
            "from spaceplane_env.envs._kernels import wrap_pi",
            "private module",
        ),
        (
            "spaceplane_env/envs/core.py",
            "from spaceplane_env.dynamics.batch import _run_chunk",
            "private name",
        ),
        (
            "train/envs.py",
            "from spaceplane_env.dynamics import batch as KK\nKK._run_chunk",
            "uses the private name",
        ),
        # a cycle between two modules of one subpackage
        ("spaceplane_env/dynamics/layout.py", "from . import plant", "import cycle"),
    ],
)
def test_a_broken_rule_is_reported(file, line, expected):
    found = violations(ROOT, _appended(file, line))
    assert any(expected in v for v in found), found


def test_private_names_inside_one_unit_are_allowed():
    extra = "from spaceplane_env.envs._kernels import wrap_pi"
    assert violations(ROOT, _appended("spaceplane_env/envs/core.py", extra)) == []
