"""The classic controllers as stable-baselines3-style policies of the TVC attitude env.

``IndiPolicy.from_env(env)`` (and :class:`NdiPolicy`, :class:`NdiTssPolicy`,
:class:`LqrPolicy`, :class:`MfLqrPolicy`) builds the controller of :mod:`baselines.controllers`
from the *nominal* configuration at the env's design point (never the faulted plant) and offers
SB3's ``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``,
so classic and learned policies share ``stable_baselines3.common.evaluation.evaluate_policy``.

The policy reads only the observation (sensor outputs, commands, flight condition; layout in
:class:`spaceplane_env.envs.TVCAttitudeEnv`), so it works under any wrapper. With a batch of
observations (a VecEnv) it keeps one controller per sub-env; ``episode_start`` (as SB3 passes
it) resets the controller of each sub-env that starts an episode; call :meth:`reset` when
driving it by hand. In ``action_mode="gimbal"`` the moment fractions go through the nominal
allocator of the env's assignment and come out as normalised gimbal commands.

A Mach range env is handled by building (and caching) the nominal model at the Mach number the
observation reports. ``schedule="design_points"`` (what :meth:`ClassicPolicy.from_env` picks
for ``TVCAscent-v0``, the whole ascent) is the gain schedule of a flight whose Mach moves: each
row flies the controller of the integer-Mach design point nearest the measured Mach, and on
passing to the next it takes that point's model, gains and authority and keeps its memory
(:meth:`baselines.controllers.Controller.adopt_design`; the batched kernels' memory row stays),
as ``baselines.ascent.fly_ascent`` schedules its controllers.

TVCAttitude-v1's ``action_mode="gimbal_cutoff"`` takes the gimbal-mode actions and three cutoff
channels (-1: keep the engine, +1: cut it). ``fdi="onboard"`` (gimbal modes of v1) adds onboard
fault detection (:class:`baselines.fdi.OnboardFdi`) from v1's sensors: each row's detections
replace the oracle in its fault-aware allocator and in the shutdown plan, whose engines the
policy cuts through the cutoff channels (``fdi_shutdown=False``: told, never cut).
:class:`IndiFtPolicy` (``indi-ft``) is INDI so, with the roll-capable assignment.

Every controller (and the allocators of ``action_mode="gimbal"``) runs for the whole batch in
two compiled passes (:mod:`baselines.batch_kernels`: the controller's, then the action
mode's), each row with its design point's parameters and its own memory; it equals the
controllers of :mod:`baselines.controllers` and the allocators of
:mod:`spaceplane_env.allocation` driven row by row to round-off
(tests/test_policies_batched.py; ``batched=False`` drives them so).
"""

from __future__ import annotations

import numpy as np

from baselines.fdi import FDI_MODES
from spaceplane_env.envs import layout as EL

__all__ = [
    "ClassicPolicy",
    "IndiFtPolicy",
    "IndiPolicy",
    "AdaptiveIndiPolicy",
    "BATCHED_CONTROLLERS",
    "LqiPolicy",
    "LqrPolicy",
    "MfLqiPolicy",
    "MfLqrPolicy",
    "NdiPolicy",
    "NdiTssPolicy",
    "POLICIES",
    "SCHEDULES",
    "make_policy",
]


# Nominal models and designed controllers, shared by every policy of the process (never mutated:
# each sub-env works on its own shallow copy).
_MODELS: dict[tuple, object] = {}
_PROTOTYPES: dict[tuple, object] = {}


class ClassicPolicy:
    """A classic controller behind SB3's ``predict``; see the module docstring.

    ``batched=False`` keeps one controller object per row (the reference the compiled batch
    is tested against).
    """

    controller_name = ""

    def __init__(
        self,
        action_mode: str = "moment_fractions",
        allocation: str = "thesis",
        slosh: bool = False,
        plant_config=None,
        controller_config: dict | None = None,
        controller: str | None = None,
        batched: bool = True,
        fdi: str = "none",
        fdi_shutdown: bool = True,
        schedule: str = "exact",
    ):
        from spaceplane_env.envs.core import ALLOCATIONS, N_ACTION, V1_ACTION_MODES

        name = controller or self.controller_name
        from baselines.simulate import CONTROLLERS

        if name not in CONTROLLERS:
            raise ValueError(f"controller must be one of {CONTROLLERS}, got {name!r}")
        if action_mode not in V1_ACTION_MODES:
            raise ValueError(f"action_mode must be one of {V1_ACTION_MODES}, got {action_mode!r}")
        if allocation not in ALLOCATIONS:
            raise ValueError(f"allocation must be one of {ALLOCATIONS}, got {allocation!r}")
        if fdi not in FDI_MODES_POLICY:
            raise ValueError(f"fdi must be one of {FDI_MODES_POLICY}, got {fdi!r}")
        if fdi == "onboard" and action_mode == "moment_fractions":
            raise ValueError(
                "fdi='onboard' allocates the moments itself: it needs action_mode 'gimbal' or "
                "'gimbal_cutoff' (TVCAttitude-v1), got 'moment_fractions'"
            )
        if schedule not in SCHEDULES:
            raise ValueError(f"schedule must be one of {SCHEDULES}, got {schedule!r}")
        if schedule == "design_points" and fdi == "onboard":
            raise ValueError("fdi='onboard' reads TVCAttitude-v1's sensors; schedule "
                             "'design_points' is the ascent's (TVCAscent-v0)")  # fmt: skip
        self.schedule = schedule
        self.fdi = fdi
        self.fdi_shutdown = bool(fdi_shutdown)
        self.n_action = N_ACTION[action_mode]
        self.name = name
        self.action_mode = action_mode
        self.allocation = allocation
        self.slosh = bool(slosh)
        self.plant_config = plant_config
        self.controller_config = controller_config
        self._protos: dict[float, object] = {}
        self._ctrl: list = []
        self._alloc: list = []
        self._mach: list[float] = []
        # the batched path (INDI): per-row parameter rows, memory, design point and a flag for
        # rows whose memory starts afresh at their next step
        self._batched = bool(batched)
        self._designs: dict[float, int] = {}
        self._design_list: list[tuple] = []
        self._alloc_opts = (2, 1.0e-4)
        self._PR = np.zeros((0, 0))
        self._dr = None
        self._MEM = np.zeros((0, 0))
        self._row_mach = np.zeros(0)
        self._row_design = np.zeros(0, np.int64)
        self._fresh = np.zeros(0, dtype=bool)
        # onboard FDI (fdi="onboard"): detectors, and per row the fault-aware allocator built
        # from the detections (None: nominal), the engines the policy cut, the last gimbal
        # command and the last two control moments
        self._fdi = None
        if fdi == "onboard":
            from baselines.fdi import FdiConfig, OnboardFdi
            from baselines.simulate import load_controller_config

            cfg = load_controller_config() if controller_config is None else controller_config
            self._fdi = OnboardFdi(FdiConfig.from_dict(cfg.get("fdi")))
        self._ft_alloc: list = []
        self._iinv: dict[float, np.ndarray] = {}
        self._cut = np.zeros((0, 3), dtype=bool)
        self._u_cmd = np.zeros((0, 6))
        self._m_hist = np.zeros((0, 2, 3))

    @classmethod
    def from_env(cls, env, controller: str | None = None, **kwargs) -> ClassicPolicy:
        """The policy for ``env`` (any wrapper stack over the TVC attitude env, or its vector
        env): same action mode, allocation, slosh setting and plant configuration."""
        base = env.unwrapped
        if getattr(base, "coupled", None) is not None:  # TVCAscent-v0, single or vector
            kwargs.setdefault("allocation", base.allocation)
            kwargs.setdefault("schedule", "design_points")
            pol = cls(
                action_mode=base.action_mode,
                slosh=base.coupled.slosh,
                controller=controller,
                **kwargs,
            )
            pol._model(5.0)
            return pol
        fleet = getattr(base, "fleet", None)
        if fleet is None:
            raise ValueError(
                f"from_env needs a spaceplane_env TVCAttitude or TVCAscent env, got {base!r}"
            )
        kwargs.setdefault("allocation", fleet.allocation)
        pol = cls(
            action_mode=fleet.action_mode,
            slosh=fleet.slosh,
            plant_config=fleet.cfg["plant_config"],
            controller=controller,
            **kwargs,
        )
        if pol.fdi == "onboard" and fleet.version < 1:
            raise ValueError(
                "fdi='onboard' detects faults from TVCAttitude-v1's sensors (thrust, gimbal "
                "positions); this env is TVCAttitude-v0"
            )
        # Warm the model cache with the nominal vehicle(s) of the env's design point(s).
        for lo, _hi in fleet.mach_ranges[:1]:
            pol._model(lo)
        return pol

    # ------------------------------------------------------------------ models
    def _model(self, mach: float):
        key = (round(float(mach), 6), self.allocation, self.slosh, str(self.plant_config))
        model = _MODELS.get(key)
        if model is None:
            from baselines.model import NominalModel
            from spaceplane_env.dynamics.plant import Plant

            plant = Plant.from_config(key[0], self.plant_config, slosh=self.slosh)
            model = NominalModel(plant, allocation=self.allocation)
            _MODELS[key] = model
        return model

    def _scheduled(self, mach):
        """The Mach number (array or float) whose design point flies at ``mach``: rounded to
        6 decimals, or with ``schedule="design_points"`` the ascent's design point
        (:func:`spaceplane_env.envs.ascent.nearest_point`)."""
        if self.schedule == "design_points":
            from spaceplane_env.envs.ascent import nearest_point

            return nearest_point(mach)
        return np.round(mach, 6)

    def _controller(self, i: int, mach: float):
        import copy

        while len(self._ctrl) <= i:
            self._ctrl.append(None)
            self._alloc.append(None)
            self._mach.append(float("nan"))
        key = float(self._scheduled(float(mach)))
        if self._ctrl[i] is not None and self._mach[i] != key and self.schedule != "exact":
            # the gain schedule's switch: the next point's design, this row's memory; its
            # allocator on the point's geometry, warm-started from the last command
            self._ctrl[i].adopt_design(self._controller_proto(key))
            if self._alloc[i] is not None:
                new = self._model(key).make_allocator()
                new.continue_from(self._alloc[i])
                self._alloc[i] = new
            self._mach[i] = key
        if self._ctrl[i] is None or self._mach[i] != key:
            # each sub-env gets its own shallow copy of the design point's controller, with
            # fresh memory
            ctrl = copy.copy(self._controller_proto(key))
            ctrl.reset()
            self._ctrl[i] = ctrl
            model = self._model(key)
            self._alloc[i] = (
                model.make_allocator() if self.action_mode != "moment_fractions" else None
            )
            self._mach[i] = key
        return self._ctrl[i]

    def reset(self, index: int | None = None) -> None:
        """Forget the controllers' memory (all sub-envs, or sub-env ``index``), and with
        onboard detection what was detected and cut."""
        if index is None:
            self._fresh[:] = True
        elif 0 <= index < self._fresh.size:
            self._fresh[index] = True
        if self._fdi is not None:
            self._reset_ft(np.arange(self._cut.shape[0]) if index is None else np.array([index]))
        for i, c in enumerate(self._ctrl):
            if c is not None and (index is None or i == index):
                c.reset()
                if self._alloc[i] is not None:
                    self._alloc[i].reset()

    # ------------------------------------------------------------------ SB3 interface
    def predict(
        self,
        observation,
        state=None,
        episode_start=None,
        deterministic: bool = True,
        rows=None,
    ):
        """Actions for ``observation`` (n_obs,) or (n_envs, n_obs); returns (actions, state).

        ``state`` is passed through (the controllers keep their own memory per sub-env);
        ``deterministic`` is accepted for SB3 compatibility (the controllers are deterministic).
        ``rows``: the sub-envs the observations belong to (default 0 .. n - 1), so that a few
        sub-envs can be stepped alone (an autoreset's first observation).
        """
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        batch = obs[None] if single else obs
        if batch.ndim != 2 or batch.shape[1] < EL.N_OBS_BASE:
            raise ValueError(f"observation must be (n_obs,) or (n_envs, n_obs), got {obs.shape}")
        if not np.all(np.isfinite(batch)):
            raise ValueError("observation contains non-finite values")
        n_act = self.n_action
        if self.fdi == "onboard" and batch.shape[1] < EL.N_OBS_BASE + n_act + EL.N_OBS_V1:
            raise ValueError(
                f"fdi='onboard' reads TVCAttitude-v1's thrust and cut columns: observations "
                f"need {EL.N_OBS_BASE + n_act + EL.N_OBS_V1} entries, got {batch.shape[1]}"
            )
        starts = (
            np.zeros(len(batch), dtype=bool)
            if episode_start is None
            else np.broadcast_to(np.asarray(episode_start, dtype=bool), (len(batch),))
        )
        rows = np.arange(len(batch)) if rows is None else np.asarray(rows, dtype=np.int64)
        if rows.shape != (len(batch),) or (rows.size and rows.min() < 0):
            raise ValueError(f"rows must be {len(batch)} sub-env indices >= 0, got {rows!r}")
        if self._batched or self.fdi == "onboard":
            out = self._predict_batched(batch, starts, n_act, rows)
            return (out[0] if single else out), state
        actions = np.zeros((len(batch), n_act), dtype=np.float32)
        for k, o in enumerate(batch):
            i = int(rows[k])
            ctrl = self._controller(i, o[EL.O_MACH])
            if starts[k]:
                ctrl.reset()
                if self._alloc[i] is not None:
                    self._alloc[i].reset()
            meas = o[EL.O_ANGLES : EL.O_OMEGA_DOT + 3]
            eta = ctrl.command(meas, o[EL.O_CMD : EL.O_CMD + 3])
            if self.action_mode == "moment_fractions":
                actions[k] = eta
            else:
                alloc = self._alloc[i]
                u = alloc(eta)
                actions[k, :7] = np.clip(u / self._limits(alloc.geometry), -1.0, 1.0)
                actions[k, 7:] = -1.0  # gimbal_cutoff: keep every engine
        return (actions[0] if single else actions), state

    def __call__(self, observation):
        return self.predict(observation)[0]

    # ------------------------------------------------------------------ batched path
    def _design_index(self, mach: float) -> int:
        """Row of design point ``mach`` in the kernel's parameter and plant arrays (added on
        first use: the env's Mach grid bounds their number)."""
        d = self._designs.get(mach)
        if d is not None:
            return d
        from baselines import batch_kernels as BK

        ctrl = self._controller_proto(mach)
        model = ctrl.model
        g = model.geometry
        row = np.zeros(BK.N_PR)
        if self.name not in BATCHED_CONTROLLERS:
            pass  # its controller runs per row (_predict_batched); the row serves allocation
        elif hasattr(ctrl.gains, "k"):
            row[BK.PR_K : BK.PR_K + 18] = np.asarray(ctrl.gains.k, dtype=float).ravel()
        else:
            row[BK.PR_KP : BK.PR_KP + 3] = ctrl.gains.kp
            row[BK.PR_KD : BK.PR_KD + 3] = ctrl.gains.kd
        row[BK.PR_MMAX : BK.PR_MMAX + 3] = ctrl.moment_max_b
        row[BK.PR_R : BK.PR_R + 9] = g.r_com_b.ravel()
        row[BK.PR_THRUST : BK.PR_THRUST + 3] = g.thrust_n
        row[BK.PR_EPS0 : BK.PR_EPS0 + 3] = g.eps0_rad
        row[BK.PR_PSI0 : BK.PR_PSI0 + 3] = g.psi0_rad
        row[BK.PR_EPS_MAX : BK.PR_EPS_MAX + 3] = g.eps_max_rad
        row[BK.PR_PSI_MAX : BK.PR_PSI_MAX + 3] = g.psi_max_rad
        row[BK.PR_RCS_MAX] = g.rcs_max_nm
        alloc = model.make_allocator()
        if self.allocation == "thesis":
            row[BK.PR_M0 : BK.PR_M0 + 3] = alloc.zero_moment_b
            row[BK.PR_DE], row[BK.PR_DP] = alloc.sensitivities
        else:
            self._alloc_opts = (alloc.iterations, alloc.regularisation)
        plant = model.plant
        from spaceplane_env.dynamics.plant import ideal_actuator

        P = plant.params
        self._design_list.append(
            (
                row,
                P,
                plant.aero_table,
                plant.mass_table,
                model.x_nom,
                model.u_trim,
                ideal_actuator(P),
            )
        )
        self._stack_designs()
        d = len(self._design_list) - 1
        self._designs[mach] = d
        return d

    def _stack_designs(self) -> None:
        from baselines import batch_kernels as BK

        rows = self._design_list
        na = max(r[2].shape[0] for r in rows)
        width = max(r[3].size for r in rows)
        AT = np.empty((len(rows), na, rows[0][2].shape[1]))
        MT = np.zeros((len(rows), width))
        for d, r in enumerate(rows):
            # past its own knots a table repeats its last one (P_N_ALPHA bounds the lookup)
            AT[d, : r[2].shape[0]] = r[2]
            AT[d, r[2].shape[0] :] = r[2][-1]
            MT[d, : r[3].size] = r[3]
        self._PR = np.array([r[0] for r in rows])
        self._dr = BK.DesignRows(
            np.array([r[1] for r in rows]),
            AT,
            MT,
            np.array([r[4] for r in rows]),
            np.array([r[5] for r in rows]),
            np.array([r[6] for r in rows], dtype=np.bool_),
        )

    def _controller_proto(self, mach: float):
        """The designed controller of design point ``mach`` (shared, never stepped): the gain
        design (e.g. the LQR's Riccati search) runs once per design point."""
        from baselines.simulate import make_controller

        ck = (self.name, mach, self.allocation, self.slosh, str(self.plant_config))
        proto = _PROTOTYPES.get(ck) if self.controller_config is None else self._protos.get(mach)
        if proto is None:
            proto = make_controller(self.name, self._model(mach), self.controller_config)
            if self.controller_config is None:
                _PROTOTYPES[ck] = proto
            else:
                self._protos[mach] = proto
        return proto

    def _predict_batched(
        self, batch: np.ndarray, starts: np.ndarray, n_act: int, rows: np.ndarray
    ) -> np.ndarray:
        from baselines import batch_kernels as BK

        n_rows = int(rows.max()) + 1 if rows.size else 0
        if self._MEM.shape[0] < n_rows:
            grow = n_rows - self._MEM.shape[0]
            self._MEM = np.vstack([self._MEM.reshape(-1, BK.N_MEM), np.zeros((grow, BK.N_MEM))])
            self._row_mach = np.concatenate([self._row_mach, np.full(grow, np.nan)])
            self._row_design = np.concatenate([self._row_design, np.zeros(grow, np.int64)])
            self._fresh = np.concatenate([self._fresh, np.ones(grow, dtype=bool)])
        mach = self._scheduled(batch[:, EL.O_MACH])
        moved = mach != self._row_mach[rows]
        for k in np.flatnonzero(moved).tolist():
            # a new design point: its parameters, and memory started afresh (kept, in the
            # gain schedule of design_points: a bumpless switch)
            i = int(rows[k])
            self._row_design[i] = self._design_index(float(mach[k]))
            self._row_mach[i] = mach[k]
        self._fresh[rows] |= starts | (moved if self.schedule == "exact" else False)
        restart = self._fresh[rows].copy()  # (the controller's pass takes the flags down)
        # the controller's pass (each row's control moment), then the action mode's
        n = len(batch)
        M = np.empty((n, 3))
        common = (batch, rows, EL.O_ANGLES, EL.O_CMD, self._row_design, self._fresh, self._PR)
        tail = (self._dr, self._MEM, True if self.slosh else None, M)
        if self.name == "indi":
            BK.indi_moments(*common, *tail)
        elif self.name in ("ndi", "ndi-tss"):
            BK.ndi_moments(True if self.name == "ndi-tss" else None, *common, *tail)
        elif self.name in ("lqr", "mf-lqr"):
            BK.lqr_moments(True if self.name == "mf-lqr" else None, *common, *tail)
        else:
            # no batched kernel (aindi, the LQIs): each row's own controller object
            for k in range(n):
                i = int(rows[k])
                ctrl = self._controller(i, float(mach[k]))
                if self._fresh[i]:
                    # a new episode: the controller's memory and the allocator's (as the
                    # batched kernels' _start_row clears it)
                    ctrl.reset()
                    self._MEM[i, BK.MEM_U_PREV : BK.MEM_U_PREV + 7] = 0.0
                    self._fresh[i] = False
                meas = batch[k, EL.O_ANGLES : EL.O_OMEGA_DOT + 3]
                eta = ctrl.command(meas, batch[k, EL.O_CMD : EL.O_CMD + 3])
                M[k] = eta * ctrl.moment_max_b
        out = np.empty((n, min(n_act, 7)))
        if self.action_mode == "moment_fractions":
            BK.moment_fractions(M, rows, self._row_design, self._PR, out)
        elif self.allocation == "thesis":
            BK.thesis_allocation(M, rows, self._row_design, self._PR, self._MEM, out)
        else:
            iterations, reg = self._alloc_opts
            BK.roll_tvc_allocation(
                M, rows, self._row_design, self._PR, self._MEM, iterations, reg, out
            )
        if n_act == 10:  # gimbal_cutoff: every engine kept unless the FDI's plan cuts it
            out = np.concatenate([out, -np.ones((n, 3))], axis=1)
        if self._fdi is not None:
            self._fault_tolerant(batch, restart, rows, M, out)
        return out.astype(np.float32)

    # ------------------------------------------------------------------ onboard FDI
    def _grow_ft(self, n_rows: int) -> None:
        m = self._cut.shape[0]
        if n_rows <= m:
            return
        g = n_rows - m
        self._ft_alloc += [None] * g
        self._cut = np.vstack([self._cut, np.zeros((g, 3), dtype=bool)])
        self._u_cmd = np.vstack([self._u_cmd, np.full((g, 6), np.nan)])
        self._m_hist = np.concatenate([self._m_hist, np.full((g, 2, 3), np.nan)])

    def _fault_tolerant(self, batch, starts, rows, M, out) -> None:
        """The onboard-FDI part of a step (module docstring): update the detectors from this
        observation, re-plan the rows whose detections changed, allocate their moments with
        their fault-aware allocators and cut what their plans cut."""
        from spaceplane_env.allocation import ActuatorFaults

        fdi = self._fdi
        n_rows = int(rows.max()) + 1 if rows.size else 0
        self._grow_ft(n_rows)
        if rows.size:  # the detectors count time in the env's control steps
            fdi.dt_s = float(self._model(float(self._row_mach[rows[0]])).dt_s)
        fresh = np.flatnonzero(starts)
        if fresh.size:
            self._reset_ft(rows[fresh])
        o = EL.N_OBS_BASE + self.n_action
        thrust = batch[:, o : o + 3]
        cut_obs = batch[:, o + 3 : o + 6]
        PR = self._PR[self._row_design[rows]]
        from baselines import batch_kernels as BK

        iinv = self._inv_inertia_diag(rows)
        changed = fdi.update(
            rows,
            gimbal_rad=batch[:, EL.O_GIMBAL : EL.O_GIMBAL + 6],
            command_rad=self._u_cmd[rows],
            thrust_frac=thrust,
            engine_cut=cut_obs,
            omega_dot=batch[:, EL.O_OMEGA_DOT : EL.O_OMEGA_DOT + 3],
            dm_expected=iinv * (self._m_hist[rows, 1] - self._m_hist[rows, 0]),
            wdot_scale=PR[:, BK.PR_MMAX : BK.PR_MMAX + 3] * iinv,
        )
        for k in np.flatnonzero(changed).tolist():
            i = int(rows[k])
            model = self._model(float(self._row_mach[i]))
            det = fdi.known(i)
            cut = tuple(int(e) + 1 for e in np.flatnonzero(self._cut[i]))
            known = ActuatorFaults(
                out=tuple(sorted(set(det.out) | set(cut))),
                stuck={e: v for e, v in det.stuck.items() if e not in cut},
            )
            if known.stuck and self.action_mode == "gimbal_cutoff" and self.fdi_shutdown:
                plan = model.plan_shutdowns(known, margin=self._margin())
                for e in plan.shutdown:
                    self._cut[i, e - 1] = True
                known = plan.faults
            self._ft_alloc[i] = model.make_allocator(known) if (known.out or known.stuck) else None
        # the rows told of a fault allocate with their own allocator (the others keep the
        # batched nominal allocation)
        for k in range(len(rows)):
            alloc = self._ft_alloc[int(rows[k])]
            if alloc is not None:
                u = alloc(np.clip(M[k] / alloc.moment_max_b, -1.0, 1.0))
                out[k, :7] = np.clip(u / self._limits(alloc.geometry), -1.0, 1.0)
        if out.shape[1] == 10:
            out[:, 7:] = np.where(self._cut[rows], 1.0, -1.0)
        lim6 = np.empty((len(rows), 6))
        lim6[:, 0::2] = PR[:, BK.PR_EPS_MAX : BK.PR_EPS_MAX + 3]
        lim6[:, 1::2] = PR[:, BK.PR_PSI_MAX : BK.PR_PSI_MAX + 3]
        self._u_cmd[rows] = np.clip(out[:, :6], -1.0, 1.0) * lim6
        self._m_hist[rows, 0] = self._m_hist[rows, 1]
        self._m_hist[rows, 1] = M

    def _reset_ft(self, r: np.ndarray) -> None:
        """Rows ``r`` start afresh: no detections, no cuts, no command history."""
        r = r[r < self._cut.shape[0]]
        self._fdi.reset(r)
        self._cut[r] = False
        self._u_cmd[r] = np.nan
        self._m_hist[r] = np.nan
        for i in r.tolist():
            self._ft_alloc[i] = None

    def _inv_inertia_diag(self, rows) -> np.ndarray:
        """(m, 3) the inverse of each row's nominal inertia's diagonal at its design point
        (the moment residual's scale; the products of inertia are small beside it)."""
        out = np.empty((len(rows), 3))
        for k, i in enumerate(np.asarray(rows).tolist()):
            mach = float(self._row_mach[i])
            d = self._iinv.get(mach)
            if d is None:
                model = self._model(mach)
                inertia = model.inertia_b(model.theta_nom, np.zeros(3))
                d = 1.0 / np.diag(inertia)
                self._iinv[mach] = d
            out[k] = d
        return out

    @staticmethod
    def _limits(g) -> np.ndarray:
        """The seven command limits of engine geometry ``g`` (gimbal angles [rad], roll torque
        [N m]): a gimbal-mode action is ``u / limits``."""
        lim = np.empty(7)
        lim[0:6:2], lim[1:6:2], lim[6] = g.eps_max_rad, g.psi_max_rad, g.rcs_max_nm
        return lim

    def detections(self, index: int = 0) -> list[dict]:
        """Sub-env ``index``'s onboard detections so far (``fdi="onboard"``; else none)."""
        return [] if self._fdi is None else self._fdi.detections(index)

    def _margin(self) -> float:
        """The shutdown plan's margin of the onboard FDI (``fdi.shutdown_margin``)."""
        return self._fdi.config.shutdown_margin


class IndiPolicy(ClassicPolicy):
    """Incremental NDI (thesis 6.3), the thesis's controller of choice."""

    controller_name = "indi"


class NdiPolicy(ClassicPolicy):
    """Basic NDI (thesis 6.1)."""

    controller_name = "ndi"


class NdiTssPolicy(ClassicPolicy):
    """NDI with time-scale separation (thesis 6.2)."""

    controller_name = "ndi-tss"


class IndiFtPolicy(ClassicPolicy):
    """``indi-ft``: INDI with the roll-capable assignment, onboard fault detection from
    TVCAttitude-v1's sensors and engine cutoff (``action_mode="gimbal_cutoff"``): a detected
    stuck engine the others cannot hold is cut, and the allocator is told what was found."""

    controller_name = "indi"
    policy_name = "indi-ft"

    def __init__(self, **kwargs):
        kwargs.setdefault("allocation", "roll-tvc")
        kwargs.setdefault("fdi", "onboard")
        kwargs.setdefault("action_mode", "gimbal_cutoff")
        super().__init__(**kwargs)

    @classmethod
    def from_env(cls, env, controller: str | None = None, **kwargs) -> ClassicPolicy:
        fleet = getattr(env.unwrapped, "fleet", None)
        if fleet is not None and fleet.action_mode != "gimbal_cutoff":
            raise ValueError(
                "indi-ft cuts engines: it needs TVCAttitude-v1 with action_mode="
                f"'gimbal_cutoff', got action_mode={fleet.action_mode!r}"
            )
        kwargs.setdefault("allocation", "roll-tvc")
        return super().from_env(env, controller, **kwargs)


class AdaptiveIndiPolicy(ClassicPolicy):
    """Adaptive INDI (``aindi``: synchronised filtering, online control effectiveness)."""

    controller_name = "aindi"


class LqiPolicy(ClassicPolicy):
    """LQR in control moments with integral action (``lqi``)."""

    controller_name = "lqi"


class MfLqiPolicy(ClassicPolicy):
    """Moment-fraction LQR with integral action (``mf-lqi``)."""

    controller_name = "mf-lqi"


class LqrPolicy(ClassicPolicy):
    """LQR in control moments (App. D.3)."""

    controller_name = "lqr"


class MfLqrPolicy(ClassicPolicy):
    """Moment-fraction LQR (App. D.4)."""

    controller_name = "mf-lqr"


#: Policy class by controller name (the names of the CLI and the configs).
POLICIES = {
    c.controller_name: c for c in (IndiPolicy, NdiPolicy, NdiTssPolicy, LqrPolicy, MfLqrPolicy)
}
POLICIES.update(
    {
        c.policy_name if hasattr(c, "policy_name") else c.controller_name: c
        for c in (AdaptiveIndiPolicy, LqiPolicy, MfLqiPolicy, IndiFtPolicy)
    }
)
#: the controllers whose batch runs in one compiled pass (baselines.batch_kernels)
BATCHED_CONTROLLERS = ("indi", "ndi", "ndi-tss", "lqr", "mf-lqr")
#: how a policy picks its design point from the measured Mach (ClassicPolicy ``schedule``)
SCHEDULES = ("exact", "design_points")
#: the fault information a policy itself handles (the oracle is the env's: ``fault_aware``)
FDI_MODES_POLICY = FDI_MODES[:2]


def make_policy(name: str, env, **kwargs) -> ClassicPolicy:
    """``make_policy("indi", env)`` == ``IndiPolicy.from_env(env)``; names as in the CLI;
    ``kwargs`` (``fdi``, ``allocation``, ...) go to the policy."""
    if name not in POLICIES:
        raise ValueError(f"policy must be one of {sorted(POLICIES)}, got {name!r}")
    return POLICIES[name].from_env(env, **kwargs)
