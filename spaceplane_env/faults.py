"""Fault scenarios: validated specifications, named suites, and how they act on a vehicle.

A fault is a change to plant parameters or to the sensor/actuator path; it never lives inside
the physics. Every fault reaches the vehicle through one narrow interface,
:class:`spaceplane_env.envs.fault_interface.FaultInterface` (``env.unwrapped.fault_interface``).
The wrappers in :mod:`spaceplane_env.wrappers`, the random-fault wrapper and the batched vector
env all go through :func:`apply_fault`, so a scenario means the same thing everywhere.

A fault *spec* is a JSON/YAML-friendly dict. Angles in degrees, times in seconds, engines
numbered 1 (upper), 2 and 3 (lower) as in the thesis (ch. 9.3.2)::

    {"type": "engine_out", "engine": 2, "onset_s": 0.0}
    {"type": "stuck_nozzle", "engine": 1, "eps_deg": 4.0, "psi_deg": 4.0}
    {"type": "thrust_deviation", "scale": 0.8}                 # all engines, or
    {"type": "thrust_deviation", "scale": [1.0, 0.8, 1.0]}      # per engine
    {"type": "thrust_fluctuation", "amplitude": 0.2, "period_s": 1.0}
    {"type": "gimbal_dynamics", "rate_limit_dps": 20.0, "lag_s": 0.05}
    {"type": "sensor_noise", "signal": "angular_acceleration", "std": 1.0}
    {"type": "sensor_bias", "signal": "rates", "bias": [0.0, 0.1, 0.0]}
    {"type": "sensor_delay", "signal": "rates", "delay_s": 0.04}

Sensor units: ``rates`` in deg/s, ``angular_acceleration`` in deg/s^2 (the thesis quotes its
INDI noise levels 0.01, 0.1, 1 "deg/s" for the omega-dot measurement, ch. 9.4; we read them as
deg/s^2 on that signal).

The same faults in the one text grammar (:func:`parse_fault_text`; every command's ``--fault``,
the suites and the campaigns take it; angles in deg, times in s, ``@T`` sets the onset)::

    out:E                   engine E delivers no thrust      (also engine-out, engine_out)
    stuck:E:EPS:PSI         engine E's nozzle stuck          (also stuck_nozzle)
    thrust:SCALE[:E]        thrust times SCALE, all or E     (also thrust_deviation)
    fluct:AMP:PERIOD[:E]    thrust fluctuation               (also fluctuation, thrust_fluctuation)
    gimbal:RATE_DPS:LAG_S   gimbal rate limit and lag        (also gimbal_dynamics)
    noise:SIGNAL:STD        sensor noise                     (also sensor_noise)
    bias:SIGNAL:BX,BY,BZ    sensor bias                      (also sensor_bias)
    delay:SIGNAL:DELAY_S    sensor delay                     (also sensor_delay)
    {"type": ...}           a JSON spec as above

A *scenario* is a list of specs; a *suite* (``configs/faults/NAME.yaml``) is a named list of
scenarios with optional weights. A suite may also *generate* scenarios: each entry of its
``generate`` list is a scenario whose values may be draws, ``{uniform: [LO, HI]}`` or
``{choice: [A, B, ...]}``, expanded ``count`` times at load time from the suite's ``seed``
(so a suite is still a fixed, reproducible list: ``NAME_000``, ``NAME_001``, ...; the
entry's ``weight`` is shared among its copies)::

    seed: 19
    generate:
      - name: stuck_any
        count: 100
        weight: 3.0
        faults:
          - {type: stuck_nozzle, engine: {choice: [1, 2, 3]}, eps_deg: {uniform: [-4, 4]},
             psi_deg: {uniform: [-4, 4]}, onset_s: {uniform: [0.0, 6.0]}}
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from spaceplane_env.resources import config_path

N_ENGINES = 3
SENSOR_SIGNALS = ("rates", "angular_acceleration")
FAULT_TYPES = (
    "engine_out",
    "stuck_nozzle",
    "thrust_deviation",
    "thrust_fluctuation",
    "gimbal_dynamics",
    "sensor_noise",
    "sensor_bias",
    "sensor_delay",
)

_ALLOWED_KEYS = {
    "engine_out": {"engine"},
    "stuck_nozzle": {"engine", "eps_deg", "psi_deg"},
    "thrust_deviation": {"scale", "engine"},
    "thrust_fluctuation": {"amplitude", "period_s", "engines", "phase_deg"},
    "gimbal_dynamics": {"rate_limit_dps", "lag_s"},
    "sensor_noise": {"signal", "std"},
    "sensor_bias": {"signal", "bias"},
    "sensor_delay": {"signal", "delay_s"},
}


def check_engine(engine: Any, name: str = "engine") -> int:
    """Validate a 1-based engine number; return the 0-based index."""
    if isinstance(engine, bool) or not isinstance(engine, (int, np.integer)):
        raise ValueError(
            f"{name} must be an integer engine number in 1..{N_ENGINES}, got {engine!r}"
        )
    if not 1 <= int(engine) <= N_ENGINES:
        raise ValueError(
            f"{name}={engine} does not exist: engines are numbered 1 (upper), 2 and 3 (lower)"
        )
    return int(engine) - 1


def _finite(value: Any, name: str, lo: float = -math.inf, hi: float = math.inf) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or not lo <= v <= hi:
        raise ValueError(f"{name} must be finite and in [{lo}, {hi}], got {value!r}")
    return v


def _vec3(value: Any, name: str, lo: float = -math.inf, hi: float = math.inf) -> np.ndarray:
    if value is None or isinstance(value, str):
        raise ValueError(f"{name} must be a number or a list of 3 numbers, got {value!r}")
    if np.isscalar(value):
        return np.full(3, _finite(value, name, lo, hi))
    try:
        arr = list(value)
    except TypeError:
        raise ValueError(f"{name} must be a number or a list of 3 numbers, got {value!r}") from None
    if len(arr) != 3:
        raise ValueError(f"{name} must be a number or a list of 3 numbers, got {value!r}")
    return np.array([_finite(v, f"{name}[{i}]", lo, hi) for i, v in enumerate(arr)])


@dataclass(frozen=True)
class FaultSpec:
    """One validated fault: ``type``, its parameters (SI inside) and the onset time [s]."""

    type: str
    params: tuple  # tuple of (key, value) pairs, values hashable (floats, ints, tuples)
    onset_s: float = 0.0

    def get(self, key: str, default: Any = None) -> Any:
        return dict(self.params).get(key, default)

    def to_dict(self) -> dict:
        """Back to the JSON-friendly form (degrees, 1-based engines)."""
        out: dict[str, Any] = {"type": self.type}
        out.update(dict(self.params))
        out["onset_s"] = self.onset_s
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in out.items()}


# The text form of each fault type and its spellings (the form's own word first).
_TEXT = {
    "engine_out": ("out:ENGINE", ("out", "engine-out", "engine_out")),
    "stuck_nozzle": ("stuck:ENGINE:EPS_DEG:PSI_DEG", ("stuck", "stuck_nozzle")),
    "thrust_deviation": ("thrust:SCALE[:ENGINE]", ("thrust", "thrust_deviation")),
    "thrust_fluctuation": (
        "fluct:AMPLITUDE:PERIOD_S[:ENGINE]",
        ("fluct", "fluctuation", "thrust_fluctuation"),
    ),
    "gimbal_dynamics": ("gimbal:RATE_LIMIT_DPS:LAG_S", ("gimbal", "gimbal_dynamics")),
    "sensor_noise": ("noise:SIGNAL:STD", ("noise", "sensor_noise")),
    "sensor_bias": ("bias:SIGNAL:BX,BY,BZ", ("bias", "sensor_bias")),
    "sensor_delay": ("delay:SIGNAL:DELAY_S", ("delay", "sensor_delay")),
}
_KIND_OF = {alias: ftype for ftype, (_, aliases) in _TEXT.items() for alias in aliases}
#: The text forms, for messages and help texts.
FAULT_FORMS = tuple(form for form, _ in _TEXT.values())


def _text_number(text: str, what: str, whole: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"fault {whole!r}: {what} must be a number, got {text!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"fault {whole!r}: {what} must be finite, got {text!r}")
    return v


def _text_engine(text: str, whole: str) -> int:
    v = _text_number(text, "engine", whole)
    if v != int(v):
        raise ValueError(f"fault {whole!r}: engine must be an integer 1, 2 or 3, got {text!r}")
    return int(v)


def parse_fault_text(text: str) -> dict[str, Any]:
    """One fault in the text grammar of the module docstring -> its spec dict (not yet
    validated against the ranges: :func:`parse_fault` does that).

    Raises:
        ValueError: naming the part that is wrong and the accepted forms.
    """
    if not isinstance(text, str):
        raise ValueError(f"a fault in text form must be a string, got {text!r}")
    whole = text.strip()
    if whole.startswith("{"):
        try:
            spec = json.loads(whole)
        except json.JSONDecodeError as exc:
            raise ValueError(f"fault {whole!r}: invalid JSON ({exc.msg})") from None
        if not isinstance(spec, dict):
            raise ValueError(f"fault {whole!r}: a JSON fault spec must be an object")
        return spec
    body, at, onset = whole.partition("@")
    kind, *parts = body.split(":")
    ftype = _KIND_OF.get(kind.strip().lower())
    if ftype is None:
        raise ValueError(
            f"fault {whole!r}: unknown fault {kind!r}; use one of {', '.join(FAULT_FORMS)} "
            "or a JSON spec"
        )
    form = _TEXT[ftype][0]
    n_min = form.count(":") - form.count("[")
    n_max = form.count(":")
    if not n_min <= len(parts) <= n_max:
        raise ValueError(f"fault {whole!r}: expected {form}")
    num = lambda i, what: _text_number(parts[i], what, whole)  # noqa: E731
    spec: dict[str, Any] = {"type": ftype}
    if ftype == "engine_out":
        spec["engine"] = _text_engine(parts[0], whole)
    elif ftype == "stuck_nozzle":
        spec["engine"] = _text_engine(parts[0], whole)
        spec["eps_deg"] = num(1, "eps_deg")
        spec["psi_deg"] = num(2, "psi_deg")
    elif ftype == "thrust_deviation":
        spec["scale"] = num(0, "scale")
        if len(parts) == 2:
            spec["engine"] = _text_engine(parts[1], whole)
    elif ftype == "thrust_fluctuation":
        spec["amplitude"] = num(0, "amplitude")
        spec["period_s"] = num(1, "period_s")
        if len(parts) == 3:
            spec["engines"] = [_text_engine(parts[2], whole)]
    elif ftype == "gimbal_dynamics":
        spec["rate_limit_dps"] = num(0, "rate_limit_dps")
        spec["lag_s"] = num(1, "lag_s")
    else:
        if parts[0] not in SENSOR_SIGNALS:
            raise ValueError(f"fault {whole!r}: SIGNAL must be one of {SENSOR_SIGNALS}")
        spec["signal"] = parts[0]
        if ftype == "sensor_bias":
            bias = [_text_number(v, "bias", whole) for v in parts[1].split(",")]
            if len(bias) != 3:
                raise ValueError(f"fault {whole!r}: bias needs 3 comma-separated values")
            spec["bias"] = bias
        elif ftype == "sensor_noise":
            spec["std"] = num(1, "std")
        else:
            spec["delay_s"] = num(1, "delay_s")
    if at:
        spec["onset_s"] = _text_number(onset, "onset (after @)", whole)
    return spec


def parse_fault(
    spec: str | Mapping[str, Any] | FaultSpec, gimbal_limit_deg: float = 4.0
) -> FaultSpec:
    """Validate one fault; raise ValueError naming the bad field and its range.

    Args:
        spec: a dict as in the module docstring, its text form (:func:`parse_fault_text`) or an
            already parsed FaultSpec.
        gimbal_limit_deg: the engines' gimbal limit [deg]; a stuck angle beyond it is rejected.
    """
    if isinstance(spec, FaultSpec):
        return spec
    if isinstance(spec, str):
        text = spec
        try:
            return parse_fault(parse_fault_text(text), gimbal_limit_deg)
        except ValueError as exc:
            if str(exc).startswith("fault "):
                raise
            raise ValueError(f"fault {text.strip()!r}: {exc}") from None
    if not isinstance(spec, Mapping):
        raise ValueError(f"a fault spec must be a mapping with a 'type' key, got {spec!r}")
    ftype = spec.get("type")
    if ftype not in FAULT_TYPES:
        raise ValueError(f"fault type must be one of {FAULT_TYPES}, got {ftype!r}")
    unknown = set(spec) - _ALLOWED_KEYS[ftype] - {"type", "onset_s"}
    if unknown:
        raise ValueError(
            f"unknown keys {sorted(unknown)} for fault {ftype!r}; allowed: "
            f"{sorted(_ALLOWED_KEYS[ftype] | {'onset_s'})}"
        )
    onset = _finite(spec.get("onset_s", 0.0), "onset_s", 0.0)
    p: dict[str, Any] = {}
    if ftype == "engine_out":
        check_engine(spec.get("engine"))
        p["engine"] = int(spec["engine"])
    elif ftype == "stuck_nozzle":
        check_engine(spec.get("engine"))
        p["engine"] = int(spec["engine"])
        for key in ("eps_deg", "psi_deg"):
            v = _finite(spec.get(key, 0.0), key)
            if abs(v) > gimbal_limit_deg:
                raise ValueError(
                    f"stuck {key} of engine {p['engine']} must lie within the gimbal limit "
                    f"+-{gimbal_limit_deg:g} deg, got {v:g} deg"
                )
            p[key] = v
    elif ftype == "thrust_deviation":
        if "engine" in spec:
            check_engine(spec["engine"])
            s = _finite(spec.get("scale"), "scale", 0.0, 2.0)
            scale = np.ones(3)
            scale[int(spec["engine"]) - 1] = s
        else:
            scale = _vec3(spec.get("scale"), "scale", 0.0, 2.0)
        p["scale"] = tuple(float(s) for s in scale)
    elif ftype == "thrust_fluctuation":
        p["amplitude"] = _finite(spec.get("amplitude"), "amplitude", 0.0, 1.0)
        p["period_s"] = _finite(spec.get("period_s"), "period_s", 1.0e-3, 1.0e6)
        engines = spec.get("engines", [1, 2, 3])
        if np.isscalar(engines):
            engines = [engines]
        for e in engines:
            check_engine(e, "engines")
        p["engines"] = tuple(sorted({int(e) for e in engines}))
        p["phase_deg"] = _finite(spec.get("phase_deg", 0.0), "phase_deg", -360.0, 360.0)
    elif ftype == "gimbal_dynamics":
        rl = spec.get("rate_limit_dps", None)
        p["rate_limit_dps"] = math.inf if rl is None else _finite(rl, "rate_limit_dps", 1.0e-6)
        p["lag_s"] = _finite(spec.get("lag_s", 0.0), "lag_s", 0.0, 10.0)
    else:
        signal = spec.get("signal")
        if signal not in SENSOR_SIGNALS:
            raise ValueError(f"signal must be one of {SENSOR_SIGNALS}, got {signal!r}")
        p["signal"] = signal
        if ftype == "sensor_noise":
            p["std"] = tuple(float(v) for v in _vec3(spec.get("std"), "std", 0.0, 1.0e3))
        elif ftype == "sensor_bias":
            p["bias"] = tuple(float(v) for v in _vec3(spec.get("bias"), "bias", -1.0e3, 1.0e3))
        else:
            p["delay_s"] = _finite(spec.get("delay_s"), "delay_s", 0.0, 2.0)
    return FaultSpec(ftype, tuple(sorted(p.items())), onset)


def parse_scenario(
    faults: Sequence[str | Mapping[str, Any] | FaultSpec] | None, gimbal_limit_deg: float = 4.0
):
    """Validate a list of faults (a scenario: dicts, text forms or FaultSpecs, mixed as one
    likes); ``None`` or ``[]`` is the nominal case, one dict or FaultSpec a list of one. A bare
    string is refused (a suite name or a misspelt list would otherwise pass as one fault)."""
    if faults is None:
        return ()
    if isinstance(faults, (Mapping, FaultSpec)):
        faults = [faults]
    if isinstance(faults, (str, bytes)) or not isinstance(faults, Sequence):
        raise ValueError(
            "faults must be a list of fault specs (mappings with a 'type' key, or text such as "
            f"'out:2' or 'stuck:1:4:4@2') or one spec, got {faults!r}"
        )
    return tuple(parse_fault(f, gimbal_limit_deg) for f in faults)


def compose_thrust_scale(current: float, factor: float, engine: int, context: str = "") -> float:
    """Engine ``engine``'s thrust scale after a deviation ``factor`` (in [0, 2]) on top of its
    ``current`` scale: deviations multiply (an engine that is out stays out). ValueError when
    the product leaves the plant's [0, 2] (``context`` is added to the message)."""
    f = float(factor)
    if not (math.isfinite(f) and 0.0 <= f <= 2.0):
        raise ValueError(f"thrust scale must be in [0, 2], got {factor!r}")
    combined = float(current) * f
    if combined > 2.0:
        raise ValueError(
            f"the thrust deviations of engine {engine} multiply to a scale of {combined:.6g}"
            f"{context}; the combined scale must lie in [0, 2]"
        )
    return combined


def check_thrust_scales(scales, specs: Sequence[FaultSpec]) -> None:
    """Raise ValueError if applying ``specs`` in onset order to the engines' present thrust
    ``scales`` (3,) would take an engine's combined scale outside [0, 2].

    Thrust deviations multiply (two +50 % deviations give 2.25), so faults that are valid one
    by one can together exceed the plant's range; the fault interface checks a vehicle's whole
    schedule when the faults are scheduled (at reset), not when the last one's onset comes.
    """
    cur = [float(v) for v in scales]
    for spec in sorted(specs, key=lambda f: f.onset_s):
        if spec.type == "engine_out":
            cur[int(spec.get("engine")) - 1] = 0.0
        elif spec.type == "thrust_deviation":
            for e, s in enumerate(spec.get("scale")):
                where = f" (thrust_deviation from onset {spec.onset_s:g} s)"
                cur[e] = compose_thrust_scale(cur[e], s, e + 1, where)


def apply_fault(fi, spec: FaultSpec, index: int = 0, time_s: float = 0.0) -> None:
    """Apply one parsed fault to vehicle ``index`` through a FaultInterface ``fi`` at ``time_s``.

    Composes with what is already active: two thrust deviations multiply, sensor noise and bias
    add up per signal, the stricter actuator dynamics wins.
    """
    t = spec.type
    if t == "engine_out":
        fi.set_thrust_scale(spec.get("engine"), 0.0, index=index)
    elif t == "stuck_nozzle":
        fi.set_stuck(spec.get("engine"), spec.get("eps_deg"), spec.get("psi_deg"), index=index)
    elif t == "thrust_deviation":
        check_thrust_scales(fi.thrust_scale[index], [spec])
        for e, s in enumerate(spec.get("scale"), start=1):
            fi.set_thrust_scale(e, fi.thrust_scale[index, e - 1] * s, index=index)
    elif t == "thrust_fluctuation":
        for e in spec.get("engines"):
            fi.set_fluctuation(
                e, spec.get("amplitude"), spec.get("period_s"), spec.get("phase_deg"), index=index
            )
    elif t == "gimbal_dynamics":
        fi.set_actuator_dynamics(spec.get("rate_limit_dps"), spec.get("lag_s"), index=index)
    elif t == "sensor_noise":
        fi.set_sensor_noise(spec.get("signal"), spec.get("std"), index=index)
    elif t == "sensor_bias":
        fi.set_sensor_bias(spec.get("signal"), spec.get("bias"), index=index)
    elif t == "sensor_delay":
        fi.set_sensor_delay(spec.get("signal"), spec.get("delay_s"), index=index)
    else:  # pragma: no cover - parse_fault rejects unknown types
        raise ValueError(f"unknown fault type {t!r}")
    fi.record(spec, time_s, index=index)


#: Fault types that change the plant (its parameter row); the others corrupt the sensors.
PLANT_FAULT_TYPES = (
    "engine_out",
    "stuck_nozzle",
    "thrust_deviation",
    "thrust_fluctuation",
    "gimbal_dynamics",
)


def apply_to_row(P: np.ndarray, spec: FaultSpec) -> None:
    """Apply one parsed plant fault to one vehicle's parameter row ``P`` (N_PARAM,) in place,
    composing with the faults the row already holds as :func:`apply_fault` does (thrust
    deviations multiply, an engine out stays out, the stricter gimbal dynamics wins).

    This is the plant-level path (``Plant.step`` with a faulted row); envs go through their
    :class:`~spaceplane_env.envs.FaultInterface` with :func:`apply_fault` instead. Sensor
    faults act on measurements, not on the row: ValueError.
    """
    from spaceplane_env.dynamics import layout as L
    from spaceplane_env.dynamics import params

    if np.ndim(P) != 1:
        raise ValueError(f"P must be one parameter row, got shape {np.shape(P)}")
    t = spec.type
    if t not in PLANT_FAULT_TYPES:
        raise ValueError(
            f"{t} acts on the sensors, not on the plant's parameter row; fly it through the env "
            f"(spaceplane_env.wrappers.FaultScenario), plant faults are {PLANT_FAULT_TYPES}"
        )
    if t == "engine_out":
        params.set_thrust_scale(P, spec.get("engine"), 0.0)
    elif t == "stuck_nozzle":
        eps, psi = math.radians(spec.get("eps_deg")), math.radians(spec.get("psi_deg"))
        params.set_stuck(P, spec.get("engine"), eps, psi)  # checks the row's gimbal limits
    elif t == "thrust_deviation":
        for e, s in enumerate(spec.get("scale"), start=1):
            current = float(P[L.engine_slot(e, L.E_SCALE)])
            params.set_thrust_scale(P, e, compose_thrust_scale(current, s, e))
    elif t == "thrust_fluctuation":
        for e in spec.get("engines"):
            params.set_thrust_fluctuation(
                P,
                e,
                spec.get("amplitude"),
                spec.get("period_s"),
                math.radians(spec.get("phase_deg")),
            )
    else:
        rate = float(P[L.P_RATE_LIMIT]) or math.inf
        lag_gain = float(P[L.P_LAG_GAIN])
        lag = 0.0 if lag_gain >= 1.0 else -float(P[L.P_DT]) / math.log1p(-lag_gain)
        params.set_gimbal_dynamics(
            P,
            min(rate, math.radians(spec.get("rate_limit_dps"))),
            max(lag, spec.get("lag_s")),
        )


@dataclass(frozen=True)
class FaultSuite:
    """A named set of fault scenarios to draw from (training) or to sweep (evaluation)."""

    name: str
    scenario_names: tuple[str, ...]
    scenarios: tuple[tuple[FaultSpec, ...], ...]
    weights: tuple[float, ...]
    description: str = ""

    def draw(self, rng: np.random.Generator) -> int:
        """Index of one scenario drawn with the suite's weights from ``rng``."""
        return int(rng.choice(len(self.scenarios), p=np.asarray(self.weights)))

    def __len__(self) -> int:
        return len(self.scenarios)


_DRAWS = ("uniform", "choice")


def _draw_value(value: Any, rng: np.random.Generator, where: str) -> Any:
    """A generated scenario's value: a draw (``{uniform: [lo, hi]}``, ``{choice: [...]}``) from
    ``rng``, or the value itself (lists too: a per-engine scale is a literal list)."""
    if not isinstance(value, Mapping):
        return value
    if len(value) != 1 or next(iter(value)) not in _DRAWS:
        raise ValueError(
            f"{where}: a drawn value is {{uniform: [LO, HI]}} or {{choice: [A, B, ...]}}, "
            f"got {dict(value)!r}"
        )
    kind, arg = next(iter(value.items()))
    if not isinstance(arg, Sequence) or isinstance(arg, str) or len(arg) < 1:
        raise ValueError(f"{where}: {kind} needs a list, got {arg!r}")
    if kind == "uniform":
        if len(arg) != 2:
            raise ValueError(f"{where}: uniform needs [LO, HI], got {arg!r}")
        lo = _finite(arg[0], f"{where} uniform LO")
        hi = _finite(arg[1], f"{where} uniform HI", lo)
        return float(rng.uniform(lo, hi))
    pick = arg[int(rng.integers(len(arg)))]
    return pick.item() if isinstance(pick, np.generic) else pick


def _generated(entry: Mapping, i: int, rng: np.random.Generator, gimbal_limit_deg: float):
    """The scenarios of generator ``i`` of a suite: (names, scenarios, weights)."""
    where = f"generate[{i}]"
    if not isinstance(entry, Mapping):
        raise ValueError(f"{where} must be a mapping (name, count, weight, faults)")
    unknown = set(entry) - {"name", "count", "weight", "faults"}
    if unknown:
        raise ValueError(f"{where}: unknown keys {sorted(unknown)}")
    name = str(entry.get("name", f"generated_{i}"))
    count = entry.get("count", 1)
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= 100_000:
        raise ValueError(f"{where}.count must be an integer in [1, 100000], got {count!r}")
    weight = _finite(entry.get("weight", 1.0), f"{where}.weight", 0.0)
    faults = entry.get("faults") or []
    if not isinstance(faults, list) or not all(isinstance(f, Mapping) for f in faults):
        raise ValueError(f"{where}.faults must be a list of fault mappings")
    names, scenarios = [], []
    for c in range(count):
        drawn = [
            {k: _draw_value(v, rng, f"{where}.faults[{j}].{k}") for k, v in f.items()}
            for j, f in enumerate(faults)
        ]
        try:
            scenarios.append(parse_scenario(drawn, gimbal_limit_deg))
        except ValueError as exc:
            raise ValueError(f"{where} ({name}), copy {c}: {exc}") from None
        names.append(f"{name}_{c:03d}")
    return names, scenarios, [weight / count] * count


def load_suite(name_or_path: str | Path, gimbal_limit_deg: float = 4.0) -> FaultSuite:
    """Load a suite by name (``configs/faults/NAME.yaml``) or by path; validate every fault."""
    import yaml

    if not isinstance(name_or_path, (str, Path)):
        raise ValueError(f"suite must be a suite name or a YAML path, got {name_or_path!r}")
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        path = config_path("faults", f"{name_or_path}.yaml")
    if not path.is_file():
        known = sorted(p.stem for p in config_path("faults").glob("*.yaml"))
        raise ValueError(f"fault suite {name_or_path!r} not found; known suites: {known}")
    data = yaml.safe_load(path.read_text())
    entries = data.get("scenarios", []) if isinstance(data, Mapping) else None
    generators = data.get("generate", []) if isinstance(data, Mapping) else []
    if not entries and not generators:
        raise ValueError(f"fault suite {path} has no 'scenarios' and no 'generate'")
    if not isinstance(entries, list) or not all(isinstance(e, Mapping) for e in entries):
        raise ValueError(
            f"fault suite {path}: 'scenarios' must be a list of mappings (name, faults, weight)"
        )
    if not isinstance(generators, list):
        raise ValueError(f"fault suite {path}: 'generate' must be a list of generators")
    names, scenarios, weights = [], [], []
    for i, entry in enumerate(entries):
        names.append(str(entry.get("name", f"scenario_{i}")))
        scenarios.append(parse_scenario(entry.get("faults") or [], gimbal_limit_deg))
        weights.append(_finite(entry.get("weight", 1.0), f"scenarios[{i}].weight", 0.0))
    if generators:
        seed = data.get("seed")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ValueError(
                f"fault suite {path}: a suite that generates needs 'seed', an integer >= 0"
            )
        rng = np.random.default_rng(seed)
        for i, entry in enumerate(generators):
            try:
                g = _generated(entry, i, rng, gimbal_limit_deg)
            except ValueError as exc:
                raise ValueError(f"fault suite {path}: {exc}") from None
            names += g[0]
            scenarios += g[1]
            weights += g[2]
    w = np.asarray(weights)
    if w.sum() <= 0:
        raise ValueError(f"fault suite {path}: weights must not all be zero")
    w = w / w.sum()
    return FaultSuite(
        name=str(data.get("name", path.stem)),
        scenario_names=tuple(names),
        scenarios=tuple(scenarios),
        weights=tuple(float(x) for x in w),
        description=str(data.get("description", "")),
    )
