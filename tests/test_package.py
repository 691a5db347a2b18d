"""The package installs and runs outside its checkout.

A wheel is built from the checkout (PEP 517, no build isolation: the environment's setuptools),
installed into a scratch folder outside it (``pip install --target``, no dependencies: the
environment's own are reused) and the smoke commands run from another directory with only that
folder on ``PYTHONPATH``: ``gym.make`` of every registered id, ``spaceplane demo``, ``spaceplane
evaluate``, ``spaceplane replay --rrd`` and ``python -m train.evaluate`` with a model directory
given by path. Any file the code reads at run time that the wheel lacks fails one of them; the
first test also compares the installed configs with the checkout's, file by file.

The installed copy's numba cache is primed from the checkout's (same sources, their modification
times copied so that numba's stamps match): the test is about packaging, not compile time.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("spaceplane_env", "baselines", "train")
MODEL = ROOT / "models" / "ppo_residual_rolltvc_seed0"


def _run(args, cwd, env, timeout=600):
    out = subprocess.run(
        args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout, check=False
    )
    assert out.returncode == 0, f"{' '.join(map(str, args))} failed:\n{out.stdout}\n{out.stderr}"
    return out


def _prime_numba_cache(site: Path) -> None:
    """Copy the checkout's numba cache next to the installed sources (same file names, the
    checkout's modification times on the installed sources)."""
    for pkg in PACKAGES:
        for src in (ROOT / pkg).rglob("*.py"):
            dst = site / src.relative_to(ROOT)
            if not dst.is_file() or dst.read_bytes() != src.read_bytes():
                continue
            st = src.stat()
            os.utime(dst, ns=(st.st_atime_ns, st.st_mtime_ns))
            cache = src.parent / "__pycache__"
            if cache.is_dir():
                target = dst.parent / "__pycache__"
                target.mkdir(exist_ok=True)
                for f in cache.glob(src.stem + ".*.nb[ic]"):
                    shutil.copy2(f, target / f.name)


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("package")
    dist = tmp / "dist"
    # setuptools' build folder keeps what earlier builds copied there: start from none
    shutil.rmtree(ROOT / "build", ignore_errors=True)
    build = subprocess.run(
        [sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", str(dist)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    assert build.returncode == 0, build.stdout + build.stderr
    wheels = list(dist.glob("spaceplane_env-*.whl"))
    assert len(wheels) == 1, wheels
    site = tmp / "site"
    _run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-index", "--target",
         str(site), str(wheels[0])],
        cwd=tmp,
        env=dict(os.environ),
    )  # fmt: skip
    _prime_numba_cache(site)
    work = tmp / "elsewhere"
    work.mkdir()
    env = dict(os.environ, PYTHONPATH=str(site), MPLBACKEND="Agg")
    env.pop("NUMBA_CACHE_DIR", None)
    return {"build": build, "wheel": wheels[0], "site": site, "work": work, "env": env}


def _cli(inst, *args, timeout=600):
    return _run([sys.executable, "-m", "spaceplane_env.cli", *args], inst["work"], inst["env"],
                timeout)  # fmt: skip


def test_wheel_metadata_and_configs(installed):
    build_log = installed["build"].stdout + installed["build"].stderr
    warnings = [ln for ln in build_log.splitlines() if "deprecat" in ln.lower()]
    assert not warnings, "building the wheel warned:\n" + "\n".join(warnings)
    with zipfile.ZipFile(installed["wheel"]) as zf:
        names = set(zf.namelist())
        meta = next(n for n in names if n.endswith(".dist-info/METADATA"))
        text = zf.read(meta).decode()
    assert "License-Expression: MIT" in text
    shipped = {p.relative_to(ROOT / "configs").as_posix() for p in (ROOT / "configs").rglob("*")
               if p.is_file()}  # fmt: skip
    in_wheel = {n[len("spaceplane_env/_configs/") :] for n in names
                if n.startswith("spaceplane_env/_configs/")}  # fmt: skip
    assert shipped <= in_wheel, f"configs missing from the wheel: {sorted(shipped - in_wheel)}"
    for data in ("spaceplane_env/aero/data/CL0.csv",):
        assert data in names


def test_every_registered_env_makes_outside_the_checkout(installed):
    code = (
        "import json, gymnasium as gym, spaceplane_env\n"
        "from spaceplane_env.resources import configs_dir\n"
        "ids = sorted(k for k in gym.registry if k.startswith('spaceplane_env/'))\n"
        "for i in ids:\n"
        "    env = gym.make(i)\n"
        "    env.reset(seed=0)\n"
        "    env.step(env.action_space.sample())\n"
        "print(json.dumps({'file': spaceplane_env.__file__, 'configs': str(configs_dir()),\n"
        "                  'ids': ids, 'version': spaceplane_env.__version__}))\n"
    )
    out = _run([sys.executable, "-c", code], installed["work"], installed["env"])
    info = json.loads(out.stdout.strip().splitlines()[-1])
    site = str(installed["site"])
    assert info["file"].startswith(site) and info["configs"].startswith(site), info
    assert info["ids"], "no env registered"
    version = _cli(installed, "--version").stdout.strip()
    assert version == f"spaceplane_env {info['version']}"


def test_demo_evaluate_and_replay_outside_the_checkout(installed):
    work = installed["work"]
    demo = _cli(installed, "demo", "--out", "demo", "--json").stdout
    assert json.loads(demo[demo.index("{") :])["metrics"]["success"] is True
    assert list((work / "demo").glob("*.rrd")) and list((work / "demo").glob("*.png"))
    ev = _cli(
        installed, "evaluate", "--controller", "indi", "--mach", "15", "--command", "alpha=1",
        "--fault", "out:2", "--json",
    )  # fmt: skip
    assert json.loads(ev.stdout)["success"] is True
    _cli(installed, "replay", "--controller", "indi", "--mach", "12", "--rrd", "r.rrd")
    assert (work / "r.rrd").stat().st_size > 0


def test_train_evaluate_loads_a_model_by_path(installed):
    out = installed["work"] / "eval"
    _run(
        [sys.executable, "-m", "train.evaluate", "--policies", f"agent={MODEL}", "--suite",
         "none", "--mach", "15", "--seeds", "0", "--out", str(out), "--no-progress"],
        installed["work"],
        installed["env"],
    )  # fmt: skip
    assert any(out.iterdir())


def test_a_missing_extra_is_named(monkeypatch):
    import importlib

    from spaceplane_env.extras import EXTRA_OF, require

    real = importlib.import_module

    def fake(name, *a, **k):
        if name in EXTRA_OF:
            raise ImportError(f"No module named {name!r}")
        return real(name, *a, **k)

    monkeypatch.setattr(importlib, "import_module", fake)
    for module, extra in (("rerun", "viz"), ("torch", "rl"), ("ray", "cluster")):
        with pytest.raises(ImportError, match=rf"pip install 'spaceplane_env\[{extra}\]'"):
            require(module, "this command")
    with pytest.raises(ValueError, match="module must be one of"):
        require("numpy", "this command")
