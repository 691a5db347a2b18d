"""Recording overhead: a 30 s INDI episode at Mach 15, with and without RecordEpisodes.

    .venv/bin/python benchmarks/bench_recording.py [--repeats 9] [--duration 30] [--mach 15]
        [--fault stuck:1:4:4] [--synthetic]

Prints the wall time (min and median over the repeats) of the episode without recording and with
``RecordEpisodes(background=False)`` (the ``.rrd`` written inside the last ``step``: the whole
cost lands on the episode, on the calling thread and Rerun's own threads alike), once with the
default layout handling (the blueprint written once to ``episode.rbl`` in the folder, the episode
files without one) and once with ``embed_blueprint=True`` (the blueprint in every file). The
runs alternate episode by episode, so load drift hits them alike; besides min and median of
each, the median over repeats of (recorded - plain) / plain for the plain episode run just
before is printed ("paired"). Target (issue 9): recording adds less than 20 % to the episode's
wall time. On a loaded machine Rerun's own threads (file writer, encoder runtime) wait for a core
and the wall-time overhead grows while the CPU time (all threads, printed too) does not.

Then, for the default background writer: blocks of ``repeats`` plain episodes and of
``repeats`` recorded episodes (final flush included) alternate twice, and the faster block of
each kind is compared; it is timed apart from the interleaved pair so that the writer thread
never overlaps a plain or in-step episode. Last, ``write_rrd`` alone for the same trace, with
the process CPU time (all threads) next to the wall time. The machine's load average is printed
before and after. JIT compilation, the Rerun import, the once-per-process parts of a recording
(static meshes, series styles, the blueprint) and the first recordings are warmed up before
timing; their one-off cost is printed too.

``--synthetic`` times only ``write_rrd`` on a closed-form 30 s trace (no env or policy needed).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


KINDS = ("plain", "sync", "sync_embed", "background")


def _load() -> str:
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def _time_write(
    trace, directory: Path, repeats: int, with_blueprint: bool = True
) -> tuple[list[float], list[float]]:
    """Wall and CPU (process, all threads) seconds of ``write_rrd`` per repeat."""
    from spaceplane_env.viz.rerun_adapter import write_rrd

    wall, cpu = [], []
    for i in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        write_rrd(trace, directory / f"w{i}.rrd", with_blueprint=with_blueprint)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return wall, cpu


def _stats(xs: list[float]) -> tuple[float, float]:
    return min(xs), statistics.median(xs)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--duration", type=float, default=30.0, help="episode length [s]")
    ap.add_argument("--mach", type=float, default=15.0)
    ap.add_argument("--controller", default="indi")
    ap.add_argument("--fault", action="append", help="fault shorthand as for spaceplane replay")
    ap.add_argument("--synthetic", action="store_true", help="time write_rrd only")
    args = ap.parse_args(argv)
    if args.repeats < 1:
        ap.error(f"--repeats must be >= 1, got {args.repeats}")
    if not args.duration > 0:
        ap.error(f"--duration must be > 0 s, got {args.duration}")

    from spaceplane_env.viz import rerun_adapter

    print(f"before: {_load()} ({os.cpu_count()} CPUs)")
    t0 = time.perf_counter()
    rr, _ = rerun_adapter.require_rerun()
    rerun_adapter.warm_up()
    once = time.perf_counter() - t0
    tmp = Path(tempfile.mkdtemp(prefix="bench-rrd-"))
    print(
        f"rerun-sdk {rr.__version__}; {args.repeats} repeats; files in {tmp}; once per process: "
        f"Rerun import and static parts {1e3 * once:.0f} ms"
    )

    if args.synthetic:
        from spaceplane_env.viz.synthetic import second_order_step_trace

        trace = second_order_step_trace(duration_s=args.duration)
        _time_write(trace, tmp, 2)  # warm-up
        w, c = _time_write(trace, tmp, args.repeats)
        print(
            f"write_rrd, {len(trace)} rows (synthetic): wall min / median "
            f"{1e3 * min(w):.1f} / {1e3 * statistics.median(w):.1f} ms, "
            f"CPU median {1e3 * statistics.median(c):.1f} ms"
        )
        print(f"after: {_load()}")
        return 0

    from spaceplane_env.cli.episode import make_env, make_policy, run_episode
    from spaceplane_env.faults import parse_fault_text
    from spaceplane_env.viz.recording import RecordEpisodes

    faults = [parse_fault_text(f) for f in (args.fault or [])]

    def build(record: str | None):
        env = make_env(args.mach, None, faults, args.duration, slosh=False)
        if record:
            env = RecordEpisodes(
                env,
                tmp / record,
                every=1,
                background=record == "background",
                embed_blueprint=record == "sync_embed",
            )
        return env, make_policy(args.controller, None, env)

    runs = {name: build(None if name == "plain" else name) for name in KINDS}
    # Warm-up: compiled kernels, policy set-up and the first recordings.
    for env, pol in runs.values():
        for seed in range(2):
            run_episode(env, pol, seed=seed)
        if isinstance(env, RecordEpisodes):
            env.flush()

    def episode(name: str, seed: int) -> tuple[float, float, int, object]:
        env, pol = runs[name]
        t0, c0 = time.perf_counter(), time.process_time()
        tr, _, _, n = run_episode(env, pol, seed=seed)
        return time.perf_counter() - t0, time.process_time() - c0, n, tr

    # 1. plain and recorded-in-step episodes, alternating
    interleaved = ("plain", "sync", "sync_embed")
    wall: dict[str, list[float]] = {name: [] for name in interleaved}
    cpu: dict[str, list[float]] = {name: [] for name in interleaved}
    n_steps, trace = 0, None
    for i in range(args.repeats):
        for name in interleaved:
            w, c, n_steps, tr = episode(name, i)
            wall[name].append(w)
            cpu[name].append(c)
            if name == "plain":
                trace = tr

    # 2. background writer: alternating blocks, the writer's tail (final flush) included
    blocks: dict[str, list[float]] = {"plain": [], "background": []}
    for _ in range(2):
        for name in ("plain", "background"):
            t0 = time.perf_counter()
            for i in range(args.repeats):
                episode(name, i)
            if name == "background":
                runs[name][0].flush()
            blocks[name].append(time.perf_counter() - t0)

    # 3. write_rrd alone, without and with the embedded blueprint
    w_wall, w_cpu = _time_write(trace, tmp, args.repeats, with_blueprint=False)
    e_wall, e_cpu = _time_write(trace, tmp, args.repeats, with_blueprint=True)
    for env, _ in runs.values():
        env.close()

    (p_min, p_med) = _stats(wall["plain"])
    print(
        f"episode: {args.controller} at Mach {args.mach:g}, {n_steps} steps "
        f"({n_steps * 0.04:.1f} s simulated), faults {faults or 'none'}; min / median of "
        f"{args.repeats}"
    )
    print(f"  without recording           : {1e3 * p_min:8.1f} / {1e3 * p_med:8.1f} ms")
    labels = {
        "sync": "recorded, written in step   ",
        "sync_embed": "  same, blueprint in file   ",
    }
    for name, label in labels.items():
        s_min, s_med = _stats(wall[name])
        # Each recorded episode against the plain one run just before it: load drift cancels.
        paired = statistics.median(
            (s - p) / p for s, p in zip(wall[name], wall["plain"], strict=True)
        )
        print(
            f"  {label}: {1e3 * s_min:8.1f} / {1e3 * s_med:8.1f} ms  "
            f"-> overhead {100 * (s_min - p_min) / p_min:5.1f} % / "
            f"{100 * (s_med - p_med) / p_med:5.1f} %, paired median {100 * paired:5.1f} %  "
            f"(target < 20 %)"
        )
    cp, cs, ce = (statistics.median(cpu[k]) for k in interleaved)
    print(
        f"  CPU time (all threads)      : {1e3 * cp:8.1f} ms plain, {1e3 * cs:8.1f} / "
        f"{1e3 * ce:.1f} ms recorded in step (layout file / embedded) -> overhead "
        f"{100 * (cs - cp) / cp:5.1f} % / {100 * (ce - cp) / cp:.1f} % (median)"
    )
    pb, bb = min(blocks["plain"]), min(blocks["background"])
    print(
        f"  recorded, background writer: {1e3 * bb:8.1f} ms for {args.repeats} episodes incl. "
        f"final flush vs {1e3 * pb:8.1f} ms plain -> overhead {100 * (bb - pb) / pb:5.1f} % "
        f"(faster of 2 blocks each)"
    )
    for label, (ww, wc) in (
        ("write_rrd alone             ", (w_wall, w_cpu)),
        ("  same, blueprint in file   ", (e_wall, e_cpu)),
    ):
        print(
            f"  {label}: {1e3 * min(ww):8.1f} / {1e3 * statistics.median(ww):8.1f} ms wall, "
            f"CPU median {1e3 * statistics.median(wc):.1f} ms ({len(trace)} rows)"
        )
    print(f"after: {_load()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
