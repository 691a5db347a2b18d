"""Learning curves (PNG) from the SB3 CSV logs (``progress.csv``) of one or more runs.

::

    python -m train.plot runs/sac/seed0 ppo=runs/ppo/seed0 --out docs/img/learning_curves.png

Three panels against environment steps: the training episodes' mean return
(``rollout/ep_rew_mean``, over SB3's last 100 episodes, random training faults), the
checkpoint-selection evaluations' mean return (``eval/mean_reward``) and success rate
(``eval/success_rate``) on the run's ``eval_faults`` suite (each run's ``config.yaml`` names
it; some older runs in ``models/`` selected on the held-out suite): the fixed
validation grid with ``eval_selection: success`` (train.callbacks.GridValidation), SB3's
EvalCallback with ``eval_selection: return``.
The return is the env's reward summed over an episode (at most 0, -250 extra on loss of
control; 250 steps).
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

PANELS = (
    ("rollout/ep_rew_mean", "training return (mean of last 100 episodes)"),
    ("eval/mean_reward", "selection-eval return (mean, eval_faults suite)"),
    ("eval/success_rate", "selection-eval success rate (eval_faults suite)"),
)


def read_progress(path: str | Path) -> dict[str, list[float]]:
    """Columns of an SB3 ``progress.csv`` as float lists (empty cells -> nan)."""
    path = Path(path)
    if path.is_dir():
        path = path / "progress.csv"
    if not path.is_file():
        raise ValueError(f"no SB3 progress log at {path}")
    cols: dict[str, list[float]] = {}
    with path.open(newline="") as f:
        for row in csv.DictReader(f):
            for key, text in row.items():
                try:
                    value = float(text) if text not in ("", None) else math.nan
                except ValueError:
                    value = math.nan
                cols.setdefault(key, []).append(value)
    return cols


def _label(run: Path) -> str:
    cfg = run / "config.yaml"
    if cfg.is_file():
        import yaml

        c = yaml.safe_load(cfg.read_text()) or {}
        residual = (c.get("hyperparams") or {}).get("residual")
        extra = f" (residual on {residual.get('base', '?')})" if residual else ""
        return f"{c.get('algo', run.name)}{extra} seed {c.get('seed', '?')}"
    return run.name


def _steps_formatter():
    from matplotlib.ticker import FuncFormatter

    def fmt(x: float, _pos) -> str:
        if abs(x) >= 1.0e6:
            return f"{x / 1.0e6:g}M"
        return f"{x / 1.0e3:g}k" if abs(x) >= 1.0e3 else f"{x:g}"

    return FuncFormatter(fmt)


def plot_learning_curves(runs: list[str | Path], out: str | Path) -> Path:
    """Write the three-panel learning-curve PNG of ``runs`` (directories) to ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(PANELS), figsize=(15, 4.2))
    for item in runs:
        # "label=path" names a curve; a bare path is labelled from its config.yaml
        text = str(item)
        name, sep, target = text.partition("=")
        run = Path(target if sep else text)
        label = name if sep else _label(run)
        cols = read_progress(run)
        steps = cols.get("time/total_timesteps", [])
        for ax, (key, _title) in zip(axes, PANELS, strict=True):
            ys = cols.get(key, [])
            pts = [(x, y) for x, y in zip(steps, ys, strict=False) if math.isfinite(y)]
            if pts:
                xs, vs = zip(*pts, strict=True)
                ax.plot(xs, vs, marker="." if len(pts) < 50 else None, label=label)
    for ax, (_key, title) in zip(axes, PANELS, strict=True):
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("environment steps")
        # Plain step counts overlap at a 5-inch panel width past 100 000 steps.
        ax.xaxis.set_major_formatter(_steps_formatter())
        ax.grid(alpha=0.3)
    axes[-1].set_ylim(-0.05, 1.05)
    handles, labels = axes[0].get_legend_handles_labels()
    if not handles:
        handles, labels = axes[1].get_legend_handles_labels()
    if handles:
        axes[0].legend(handles, labels, fontsize=8)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m train.plot", description=__doc__.split("\n")[0]
    )
    parser.add_argument(
        "runs", nargs="+", help="run directories (with progress.csv), optionally label=path"
    )
    parser.add_argument("--out", default="learning_curves.png")
    args = parser.parse_args(argv)
    print(f"wrote {plot_learning_curves(args.runs, args.out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
