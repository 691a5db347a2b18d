"""Step-response figures like the thesis's figs. 9.2-9.7 (matplotlib, imported lazily).

- :func:`plot_step_response`: one or many episodes overlaid (e.g. every design Mach, fig. 9.2 /
  9.6): alpha, beta, sigma against their commands; p, q, r; moment fractions eta; gimbal
  elevation and azimuth per engine; thrust per engine.
- :func:`plot_metrics_vs_mach`: performance indices against Mach (figs. 9.3-9.5, 9.7) from a
  campaign's rows (dicts with ``"mach"`` and numeric metrics).
- :func:`trace_rgb_array`: the step-response figure as an (H, W, 3) uint8 image, for an env's
  ``render_mode="rgb_array"``.

Figures are built with ``matplotlib.figure.Figure`` (no pyplot state, no GUI backend). Degrees
on the axes; the traces hold radians.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from spaceplane_env.trace import N_ENGINES, EpisodeTrace

__all__ = ["plot_ascent", "plot_metrics_vs_mach", "plot_step_response", "trace_rgb_array"]

_ENGINE_STYLES = ("-", "--", ":")


def _figure(figsize):
    from matplotlib.figure import Figure

    return Figure(figsize=figsize, layout="constrained")


def _colors(n: int):
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [cmap(x) for x in (np.linspace(0.0, 0.9, n) if n > 1 else [0.35])]


def plot_step_response(
    traces: EpisodeTrace | Sequence[EpisodeTrace],
    labels: Sequence[str] | None = None,
    path: str | Path | None = None,
    title: str | None = None,
    legend: bool | None = None,
    relative: bool = False,
    dpi: int = 120,
):
    """Overlay the responses of one or more episodes on a 5 x 3 grid of panels.

    Rows: (alpha, beta, sigma) with commands dashed [deg]; (p, q, r) [deg/s]; (eta_x, eta_y,
    eta_z); (eps_T per engine, psi_T per engine [deg], thrust per engine [kN]); roll-thruster
    torque [kN m], angular acceleration q-dot [deg/s^2], reward.

    Args:
        traces: one trace or a sequence (coloured in order, viridis).
        labels: one label per trace (default: "M <mach>").
        path: if given, the figure is saved there (PNG/PDF/SVG by suffix).
        title: figure title.
        legend: show the legend (default: only for up to 8 traces, as the thesis drops it
            when the lines are alike).
        relative: plot angles and commands as changes from each episode's first row (the
            trim state), so design points with different trim alpha overlay (fig. 9.2).
        dpi: resolution when saving.

    Returns:
        the ``matplotlib.figure.Figure``.
    """
    if isinstance(traces, EpisodeTrace):
        traces = [traces]
    traces = list(traces)
    if not traces:
        raise ValueError("traces must hold at least one EpisodeTrace")
    for tr in traces:
        if len(tr) < 2:
            raise ValueError(f"each trace needs at least 2 rows to plot, got {len(tr)}")
    if labels is None:
        labels = [f"M {tr.mach:g}" for tr in traces]
    if len(labels) != len(traces):
        raise ValueError(f"labels must have one entry per trace ({len(traces)}), got {len(labels)}")
    legend = len(traces) <= 8 if legend is None else legend

    fig = _figure((13.0, 13.0))
    axes = fig.subplots(5, 3, sharex=True)
    colors = _colors(len(traces))
    names = (r"$\alpha$", r"$\beta$", r"$\sigma$")
    for tr, lab, col in zip(traces, labels, colors, strict=True):
        t = tr.t_s
        ang, cmd = np.rad2deg(tr.angles_rad), np.rad2deg(tr.angles_cmd_rad)
        if relative:
            ang, cmd = ang - ang[0], cmd - ang[0]
        rates = np.rad2deg(tr.omega_b_radps)
        gim = np.rad2deg(tr.gimbal_rad)
        for i in range(3):
            axes[0, i].plot(t, ang[:, i], color=col, label=lab)
            axes[0, i].plot(t, cmd[:, i], color=col, ls="--", lw=0.8, alpha=0.7)
            axes[1, i].plot(t, rates[:, i], color=col)
            axes[2, i].plot(t, tr.eta[:, i], color=col)
        for k in range(N_ENGINES):
            ls = _ENGINE_STYLES[k]
            axes[3, 0].plot(t, gim[:, k, 0], color=col, ls=ls, label=f"engine {k + 1}")
            axes[3, 1].plot(t, gim[:, k, 1], color=col, ls=ls, label=f"engine {k + 1}")
            axes[3, 2].plot(t, tr.thrust_n[:, k] * 1e-3, color=col, ls=ls, label=f"engine {k + 1}")
        axes[4, 0].plot(t, tr.m_rcs_x_nm * 1e-3, color=col)
        axes[4, 1].plot(t, np.rad2deg(tr.omega_dot_b_radps2[:, 1]), color=col)
        axes[4, 2].plot(t, tr.reward, color=col)
        for ev in tr.events:
            for ax in axes.flat:
                ax.axvline(ev.t_s, color="tab:red", lw=0.8, alpha=0.5)
    ylabels = [
        [(r"$\Delta$" if relative else "") + f"{n} [deg]" for n in names],
        ["p [deg/s]", "q [deg/s]", "r [deg/s]"],
        [r"$\eta_x$ [-]", r"$\eta_y$ [-]", r"$\eta_z$ [-]"],
        [r"$\epsilon_T$ [deg]", r"$\psi_T$ [deg]", "thrust [kN]"],
        [r"roll thrusters $M_x$ [kN m]", r"$\dot q$ [deg/s$^2$]", "reward [-]"],
    ]
    for r in range(5):
        for c in range(3):
            axes[r, c].set_ylabel(ylabels[r][c])
            axes[r, c].grid(True, alpha=0.3)
    limit = np.rad2deg(traces[0].gimbal_limit_rad)
    for c in (0, 1):
        for s in (-1, 1):
            axes[3, c].axhline(s * limit, color="k", lw=0.6, ls=":")
    for c in range(3):
        axes[-1, c].set_xlabel("time [s]")
    if legend:
        axes[0, 0].legend(fontsize="small", loc="best")
    if len(traces) == 1:
        axes[3, 0].legend(fontsize="small", loc="best")
    if title:
        fig.suptitle(title)
    if path is not None:
        fig.savefig(path, dpi=dpi)
    return fig


# Metric keys as ``spaceplane_env.metrics`` names them, with axis labels; others are plotted
# under their own name.
_METRIC_LABELS = {
    "delay_time": "delay time [s]",
    "rise_time": "rise time [s]",
    "peak_time": "peak time [s]",
    "settling_time": "settling time [s]",
    "overshoot": "max. overshoot [-]",
    "steady_state_error": "steady-state error",
    "undershoot": "undershoot [-]",
}


def plot_metrics_vs_mach(
    rows: Sequence[Mapping[str, Any]],
    keys: Sequence[str] | None = None,
    path: str | Path | None = None,
    title: str | None = None,
    group_by: str | None = None,
    dpi: int = 120,
):
    """Performance indices against Mach, one panel per metric (thesis figs. 9.3-9.5, 9.7).

    Args:
        rows: campaign results: each a mapping with ``"mach"`` and numeric metrics (nested
            mappings are flattened with ``.``, e.g. ``{"int": {"alpha_err": 1}}`` ->
            ``"int.alpha_err"``). Non-finite values (an unsettled response) are left out.
        keys: metrics to plot (default: every numeric key present, ``mach`` excluded).
        path: if given, the figure is saved there.
        title: figure title.
        group_by: optional key whose values split the rows into lines (e.g. "controller").
        dpi: resolution when saving.

    Returns:
        the ``matplotlib.figure.Figure``.
    """
    flat = [_flatten(r) for r in rows]
    if not flat:
        raise ValueError("rows must hold at least one result")
    if any("mach" not in r for r in flat):
        raise ValueError("every row needs a 'mach' entry")
    if keys is None:
        keys = []
        for r in flat:
            for k, v in r.items():
                if k != "mach" and k != group_by and _is_number(v) and k not in keys:
                    keys.append(k)
    if not keys:
        raise ValueError("no numeric metrics to plot")
    groups: dict[Any, list[dict]] = {}
    for r in flat:
        groups.setdefault(r.get(group_by) if group_by else None, []).append(r)
    ncol = min(3, len(keys))
    nrow = -(-len(keys) // ncol)
    fig = _figure((4.2 * ncol, 3.0 * nrow))
    axes = np.atleast_1d(fig.subplots(nrow, ncol, squeeze=False)).ravel()
    colors = _colors(len(groups))
    for (g, grows), col in zip(groups.items(), colors, strict=True):
        grows = sorted(grows, key=lambda r: float(r["mach"]))
        m = np.array([float(r["mach"]) for r in grows])
        for ax, key in zip(axes, keys, strict=False):
            v = np.array([float(r[key]) if _is_number(r.get(key)) else np.nan for r in grows])
            ok = np.isfinite(v)
            ax.plot(m[ok], v[ok], "o-", color=col, ms=3, label=None if g is None else str(g))
    for ax, key in zip(axes, keys, strict=False):
        ax.set_ylabel(_METRIC_LABELS.get(key, key))
        ax.set_xlabel("Mach [-]")
        ax.grid(True, alpha=0.3)
    for ax in axes[len(keys) :]:
        ax.set_visible(False)
    if group_by:
        axes[0].legend(fontsize="small")
    if title:
        fig.suptitle(title)
    if path is not None:
        fig.savefig(path, dpi=dpi)
    return fig


def trace_rgb_array(trace: EpisodeTrace, width_px: int = 960, height_px: int = 960) -> np.ndarray:
    """The step-response figure of ``trace`` rendered to an (H, W, 3) uint8 array."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    if width_px < 64 or height_px < 64:
        raise ValueError(f"image size must be at least 64 x 64 px, got {width_px} x {height_px}")
    fig = plot_step_response(trace, legend=False)
    dpi = 100
    fig.set_dpi(dpi)
    fig.set_size_inches(width_px / dpi, height_px / dpi)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    img = np.asarray(canvas.buffer_rgba())[..., :3].copy()
    return img


def _is_number(v) -> bool:
    return isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)


def _flatten(row: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in row.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def plot_ascent(
    times_s: np.ndarray,
    mach: np.ndarray,
    altitude_m: np.ndarray,
    downrange_m: np.ndarray,
    alpha_rad: np.ndarray,
    alpha_cmd_rad: np.ndarray,
    path: str | Path,
    title: str = "",
) -> Path:
    """The ascent's figure: altitude against Mach beside Table 2.3's design points, altitude
    against downrange, and the angle of attack against its command over time; written to
    ``path`` (PNG)."""
    from spaceplane_env.mission import DESIGN_MACHS, design_point

    fig = _figure((12, 4))
    axs = fig.subplots(1, 3)
    dps = [design_point(float(m)) for m in DESIGN_MACHS]
    axs[0].plot(mach, np.asarray(altitude_m) / 1e3, label="flown")
    axs[0].plot(
        DESIGN_MACHS, [d.altitude_m / 1e3 for d in dps], "o", label="design points (Table 2.3)"
    )
    axs[0].set(xlabel="Mach", ylabel="altitude [km]")
    axs[0].legend()
    axs[1].plot(np.asarray(downrange_m) / 1e3, np.asarray(altitude_m) / 1e3)
    axs[1].set(xlabel="downrange [km]", ylabel="altitude [km]")
    axs[2].plot(times_s, np.degrees(alpha_rad), label="alpha")
    axs[2].plot(times_s, np.degrees(alpha_cmd_rad), "--", label="command")
    axs[2].set(xlabel="t [s]", ylabel="angle of attack [deg]")
    axs[2].legend()
    if title:
        fig.suptitle(title)
    out = Path(path)
    fig.savefig(out, dpi=100)
    return out
