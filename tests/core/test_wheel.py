"""flexjoint builds like any Python package: ``pip wheel .`` with build isolation in a
fresh virtual environment, and the installed wheel runs from any directory with its
run-time path to the Pinocchio libraries of the ``pin`` wheel.  Slow (a full native
build, about 2-3 minutes on 2 cores)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _run(cmd, **kw):
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=1500, **kw)
    assert done.returncode == 0, (
        f"{' '.join(map(str, cmd))}\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    )
    return done.stdout


@pytest.mark.slow
def test_wheel_builds_isolated_and_runs_anywhere(tmp_path):
    # the sources as a clean clone has them (no build folders, no virtual environment)
    files = _run(["git", "ls-files", "-z"], cwd=ROOT).split("\0")
    src = tmp_path / "src"
    for f in filter(None, files):
        if not (ROOT / f).is_file():
            continue
        (src / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, src / f)
    base = getattr(sys, "_base_executable", sys.executable)
    venv = tmp_path / "venv"
    _run([base, "-m", "venv", str(venv)])
    py = venv / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    pip = [str(py), "-m", "pip", "--disable-pip-version-check", "-q"]
    _run([*pip, "wheel", str(src), "-w", str(tmp_path / "wheels"), "--no-deps"], env=env)
    wheels = list((tmp_path / "wheels").glob("flexjoint-*.whl"))
    assert len(wheels) == 1, wheels
    import zipfile

    names = zipfile.ZipFile(wheels[0]).namelist()
    assert any(n.startswith("flexjoint/_core") and n.endswith(".so") for n in names), names
    # the C++ package (headers, static libraries, CMake config) is not part of the wheel
    dev = [n for n in names if n.endswith((".hpp", ".a", ".cmake")) or "/include/" in n]
    assert not dev, dev[:5]
    _run([*pip, "install", str(wheels[0])], env=env)
    # run it from an unrelated directory: nothing of the source tree on the path
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    probe = (
        "import flexjoint, flexjoint._core as c, subprocess\n"
        "from flexjoint.models import FlexibleJointRobot, InertiaLinks, Drive, Step\n"
        "from flexjoint.sim import MotorPD\n"
        "from flexjoint.scenarios import run\n"
        "r = flexjoint.simulate(FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4, D=17.0)),\n"
        "                       MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0), 10.0, reference=Step(0.1))\n"
        "print('theta', round(float(r.theta[-1, 0]), 3))\n"
        "print('module', c.__file__)\n"
        "from flexjoint.models import presets\n"
        "g = presets.panda_fjr().links.gravity([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])\n"
        "print('panda', len(g) == 7 and abs(float(g[1])) > 1.0)\n"
        "print('claims', run('kim2014-testbed', keep_results=False).all_hold)\n"
        "print(subprocess.run(['readelf', '-d', c.__file__], capture_output=True, text=True).stdout)\n"
    )
    out = _run([str(py), "-c", probe], cwd=elsewhere, env=env)
    assert "theta 0.1" in out, out
    assert f"module {venv}" in out and "/site-packages/flexjoint/" in out, out
    assert "panda True" in out and "claims True" in out, out
    assert "$ORIGIN/../cmeel.prefix/lib" in out, out
