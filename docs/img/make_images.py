"""Regenerate the README/docs images of the viz package (needs the env, rerun and Chromium).

    .venv/bin/python docs/img/make_images.py [--no-screenshot] [--wait 75]

- ``step_response_indi_m15.png``: INDI, 1 deg alpha step at Mach 15 (10 s), nominal and with
  engine 2 or engine 3 out from t = 0, overlaid as changes from trim (like thesis fig. 9.11).
- ``rerun_viewer.png``: the engine-2-out recording in Rerun's web viewer (served locally,
  captured by headless Chromium with software WebGL; see ``spaceplane_env.viz.webshot``).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--no-screenshot", action="store_true")
    ap.add_argument("--wait", type=float, default=75.0, help="seconds for the viewer to load")
    args = ap.parse_args()

    from spaceplane_env.cli.episode import make_env, make_policy, run_episode
    from spaceplane_env.viz.plots import plot_step_response
    from spaceplane_env.viz.rerun_adapter import write_rrd

    cases = [
        ("nominal", []),
        ("engine 2 out", [{"type": "engine_out", "engine": 2}]),
        ("engine 3 out", [{"type": "engine_out", "engine": 3}]),
    ]
    traces = []
    for label, faults in cases:
        env = make_env(15.0, None, faults, None, slosh=False)
        trace, *_ = run_episode(env, make_policy("indi", None, env), seed=0)
        trace.metadata.update({"controller": "indi", "faults": faults, "name": f"INDI M15 {label}"})
        traces.append(trace)
        env.close()
    plot_step_response(
        traces,
        labels=[c[0] for c in cases],
        relative=True,
        path=HERE / "step_response_indi_m15.png",
        title="INDI, 1 deg alpha step at Mach 15: nominal and engine out",
    )
    print(f"wrote {HERE / 'step_response_indi_m15.png'}")
    if not args.no_screenshot:
        from spaceplane_env.viz.webshot import screenshot

        rrd = write_rrd(traces[1], Path(tempfile.mkdtemp()) / "indi_m15_engine2_out.rrd")
        print(f"wrote {screenshot(rrd, HERE / 'rerun_viewer.png', wait_s=args.wait)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
