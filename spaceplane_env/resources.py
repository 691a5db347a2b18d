"""Where the project's run-time files are: the configs that the defaults read.

In a checkout they are the repository's top-level ``configs/`` folder. A wheel or sdist install
carries the same tree inside the package, as ``spaceplane_env/_configs`` (``setup.py`` copies it
in at build time), found through :mod:`importlib.resources`. Code asks here for a default file
and never builds such paths from ``__file__``; a path a user passes is used as given
(:func:`resolve` also accepts the ``configs/...`` spelling of the docs from any directory).
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

#: The configs' folder inside an installed package.
PACKAGED = "_configs"


def configs_dir() -> Path:
    """The folder of the shipped configs (``configs/`` of the checkout, or the installed
    package's copy); FileNotFoundError naming both places if neither exists."""
    packaged = Path(str(files("spaceplane_env") / PACKAGED))
    if packaged.is_dir():
        return packaged
    checkout = Path(__file__).resolve().parents[1] / "configs"
    if checkout.is_dir() and (checkout.parent / "pyproject.toml").is_file():
        return checkout
    raise FileNotFoundError(
        f"spaceplane_env's configs are missing: neither {packaged} (an installed package) nor "
        f"{checkout} (a checkout) exists; reinstall spaceplane_env"
    )


def config_path(*parts: str) -> Path:
    """A shipped config file, e.g. ``config_path("faults", "training.yaml")``."""
    return configs_dir().joinpath(*parts)


def resolve(path: str | Path) -> Path:
    """A user's path: as given when it exists (or is absolute); a relative ``configs/...`` path
    that does not exist from the current directory is looked up in the shipped configs, so the
    spellings of the docs work from any directory."""
    p = Path(path)
    if p.is_absolute() or p.exists():
        return p
    if p.parts and p.parts[0] == "configs":
        shipped = configs_dir().joinpath(*p.parts[1:])
        if shipped.exists():
            return shipped
    return p
