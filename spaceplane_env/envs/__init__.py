"""Gymnasium environments of spaceplane_env, registered on import (cheaply: nothing compiled).

``gymnasium.make("spaceplane_env/TVCAttitude-v0", ...)`` (or ``-v1``: the vehicle's own sensors
and engine cutoff, :class:`TVCAttitudeV1Env`) builds :class:`TVCAttitudeEnv` with a
``TimeLimit`` of 250 control steps (10 s); ``gymnasium.make_vec("spaceplane_env/TVCAttitude-v0",
num_envs=N, ...)`` builds the batched :class:`TVCAttitudeVectorEnv` (one kernel call per step).
The classes are imported on first use, so ``import spaceplane_env`` stays light.
"""

import warnings

import gymnasium

ENV_ID = "spaceplane_env/TVCAttitude-v0"
#: TVCAttitude-v1: v0 with the vehicle's own sensors and engine cutoff (see TVCAttitudeV1Env).
ENV_ID_V1 = "spaceplane_env/TVCAttitude-v1"
MAX_EPISODE_STEPS = 250

for _id, _cls in ((ENV_ID, "TVCAttitude"), (ENV_ID_V1, "TVCAttitudeV1")):
    if _id not in gymnasium.registry:
        gymnasium.register(
            id=_id,
            entry_point=f"spaceplane_env.envs.tvc_attitude:{_cls}Env",
            vector_entry_point=f"spaceplane_env.envs.vector:{_cls}VectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
        )

#: The whole ascent Mach 5 to 20 as one episode (spaceplane_env.envs.ascent.TVCAscentEnv).
ASCENT_ENV_ID = "spaceplane_env/TVCAscent-v0"
ASCENT_MAX_EPISODE_STEPS = 15000
if ASCENT_ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ASCENT_ENV_ID,
        entry_point="spaceplane_env.envs.ascent:TVCAscentEnv",
        vector_entry_point="spaceplane_env.envs.ascent:TVCAscentVectorEnv",
        max_episode_steps=ASCENT_MAX_EPISODE_STEPS,
    )

# Gymnasium calls an env id "out of date" once a higher version is registered. v0 is not
# deprecated: it is the thesis's benchmark (the perfect INDI sensor, an oracle's information),
# v1 the one posed with the vehicle's own sensors; both stay in use.
warnings.filterwarnings("ignore", message=r".*spaceplane_env/TVCAttitude-v0 is out of date")

_LAZY = {
    "TVCAttitudeEnv": "spaceplane_env.envs.tvc_attitude",
    "OBSERVATION_NAMES": "spaceplane_env.envs.tvc_attitude",
    "TVCAttitudeVectorEnv": "spaceplane_env.envs.vector",
    "TVCAttitudeV1Env": "spaceplane_env.envs.tvc_attitude",
    "TVCAttitudeV1VectorEnv": "spaceplane_env.envs.vector",
    "V1_OBSERVATION_NAMES": "spaceplane_env.envs.tvc_attitude",
    "FaultInterface": "spaceplane_env.envs.fault_interface",
    "TVCAscentEnv": "spaceplane_env.envs.ascent",
    "TVCAscentVectorEnv": "spaceplane_env.envs.ascent",
}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'spaceplane_env.envs' has no attribute {name!r}")


__all__ = [
    "ASCENT_ENV_ID",
    "ASCENT_MAX_EPISODE_STEPS",
    "ENV_ID",
    "ENV_ID_V1",
    "MAX_EPISODE_STEPS",
    "OBSERVATION_NAMES",
    "FaultInterface",
    "TVCAscentEnv",
    "TVCAscentVectorEnv",
    "TVCAttitudeEnv",
    "TVCAttitudeV1Env",
    "TVCAttitudeV1VectorEnv",
    "TVCAttitudeVectorEnv",
    "V1_OBSERVATION_NAMES",
]
