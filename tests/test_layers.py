"""The import rules of :mod:`tests.import_rules` hold for the project, and the checker catches
each kind of breach (a reverse import, a private cross-import, a cycle) when one is added."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from tests.import_rules import PACKAGES, violations

ROOT = Path(__file__).resolve().parents[1]


def test_the_project_keeps_its_import_rules():
    assert violations(ROOT) == []


@pytest.fixture
def tree(tmp_path):
    """A copy of the project's packages to break."""
    for pkg in PACKAGES:
        shutil.copytree(ROOT / pkg, tmp_path / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    assert violations(tmp_path) == []
    return tmp_path


def _append(path: Path, text: str) -> None:
    path.write_text(path.read_text() + "\n" + text + "\n")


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
            "from spaceplane_env.dynamics.kernel import _run_chunk",
            "private name",
        ),
        (
            "train/envs.py",
            "from spaceplane_env.dynamics import kernel as KK\nKK._run_chunk",
            "uses the private name",
        ),
        # a cycle between two modules of one subpackage
        ("spaceplane_env/dynamics/layout.py", "from . import plant", "import cycle"),
    ],
)
def test_a_broken_rule_is_reported(tree, file, line, expected):
    _append(tree / file, line)
    found = violations(tree)
    assert any(expected in v for v in found), found


def test_private_names_inside_one_unit_are_allowed(tree):
    _append(
        tree / "spaceplane_env/envs/core.py", "from spaceplane_env.envs._kernels import wrap_pi"
    )
    assert violations(tree) == []
