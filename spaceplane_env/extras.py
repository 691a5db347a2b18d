"""Optional dependencies: which extra installs what, and a clear error when one is missing.

The core (env, plant, classic controllers, plots) needs only the base install. The extras:
``rl`` (PyTorch, stable-baselines3: training and trained models), ``viz`` (rerun-sdk:
recordings and replays), ``cluster`` (Ray: campaigns and sweeps on a cluster), ``tensorboard``
(TensorBoard event files of ``train.train``, written whenever it is installed), ``test``
(pytest, ruff, the cross-check packages).
"""

from __future__ import annotations

import importlib

#: The import name of each optional package and the extra that installs it.
EXTRA_OF = {
    "torch": "rl",
    "stable_baselines3": "rl",
    "rerun": "viz",
    "ray": "cluster",
}


def require(module: str, purpose: str):
    """Import and return the optional ``module``; ImportError naming the extra to install
    (``pip install 'spaceplane_env[EXTRA]'``) and what needed it if it is missing."""
    extra = EXTRA_OF.get(module)
    if extra is None:
        raise ValueError(f"module must be one of {sorted(EXTRA_OF)}, got {module!r}")
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(
            f"{purpose} needs {module}, from the {extra!r} extra: "
            f"pip install 'spaceplane_env[{extra}]'"
        ) from exc
