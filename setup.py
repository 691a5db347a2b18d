"""Build hook: the wheel and the sdist install carry the top-level ``configs/`` folder.

The repository keeps its configs at the top level (``configs/``); installed, they live inside
the package as ``spaceplane_env/_configs``, where :mod:`spaceplane_env.resources` finds them.
Everything else is declared in ``pyproject.toml``.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent


class BuildPyWithConfigs(build_py):
    """``build_py`` that also copies ``configs/`` to ``spaceplane_env/_configs`` in the build."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return  # an editable install reads the checkout's configs/ directly
        target = Path(self.build_lib) / "spaceplane_env" / "_configs"
        shutil.rmtree(target, ignore_errors=True)  # no file of an earlier build survives
        shutil.copytree(ROOT / "configs", target)


setup(cmdclass={"build_py": BuildPyWithConfigs})
