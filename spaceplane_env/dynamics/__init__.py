"""Rotational plant of the FSSC-12 upper stage: compiled kernel and its Python API.

See :mod:`spaceplane_env.dynamics.plant` and docs/plant.md. Layouts of the flat arrays are in
:mod:`spaceplane_env.dynamics.layout`; fault hooks in :mod:`spaceplane_env.dynamics.params`.
"""

from . import layout, params
from .plant import (
    BETA_LIMIT_RAD,
    AeroSpec,
    ConstantMass,
    ControlEffectiveness,
    EngineSpec,
    Plant,
    aero_table,
    build_param_row,
    stack_plants,
    trim_table,
)
from .trim import TrimResult, format_trim_table, trim

__all__ = [
    "BETA_LIMIT_RAD",
    "AeroSpec",
    "ConstantMass",
    "ControlEffectiveness",
    "EngineSpec",
    "Plant",
    "TrimResult",
    "aero_table",
    "build_param_row",
    "format_trim_table",
    "layout",
    "params",
    "stack_plants",
    "trim",
    "trim_table",
]
