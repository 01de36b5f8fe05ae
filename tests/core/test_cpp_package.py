"""The C++ package: ``cmake --install <build> --component dev`` into a temporary prefix,
then the C++ examples (``cpp/examples``) built as a project of their own with
``find_package(flexjoint)`` and run; their controllers, built in C++ from the JSON of
``flexjoint design ... --json``, equal the ones the Python layer builds; the shipped design
files are what the design command prints today.

Reuses the libraries of the development build tree (``build/cp3*/``, see
``scripts/dev-build.sh``): only the examples are compiled (a few seconds)."""

from __future__ import annotations

import contextlib
import fcntl
import io
import json
import math
import os
import re
import shutil
import subprocess
import types
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "cpp" / "examples"
DATA = EXAMPLES / "data"
LOCK = "/tmp/flexjoint-build.lock"  # scripts/dev-build.sh's


def _build_tree() -> Path:
    trees = sorted(p.parent for p in ROOT.glob("build/cp3*/CMakeCache.txt"))
    if not trees:
        pytest.skip("no development build tree build/cp3*/ (run scripts/setup.sh)")
    return trees[0]


def _run(cmd, **kw) -> subprocess.CompletedProcess:
    done = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=900, **kw)
    assert done.returncode == 0, (
        f"{' '.join(map(str, cmd))}\n{done.stdout[-4000:]}\n{done.stderr[-4000:]}"
    )
    return done


def _env(base: Path | None = None) -> dict:
    # nothing but the prefix given on the command line may point CMake at flexjoint
    env = {k: v for k, v in os.environ.items() if k not in ("CMAKE_PREFIX_PATH", "flexjoint_DIR")}
    if base is not None:
        # ccache sees paths under the (per-session) temporary folder as relative ones, so a
        # later session reuses this one's objects
        env["CCACHE_BASEDIR"] = str(base)
    return env


def _configure(src: Path, build: Path, prefix: Path, *extra: str) -> subprocess.CompletedProcess:
    cmd = ["cmake", "-S", src, "-B", build, f"-DCMAKE_PREFIX_PATH={prefix}", *extra]
    if shutil.which("ninja"):
        cmd += ["-G", "Ninja"]
    if shutil.which("ccache"):
        cmd += ["-DCMAKE_CXX_COMPILER_LAUNCHER=ccache"]
    return _run(cmd, env=_env())


@pytest.fixture(scope="module")
def prefix(tmp_path_factory) -> Path:
    """The package installed from the build tree (its libraries brought up to date first,
    under the build lock: normally a no-op)."""
    tree = _build_tree()
    out = tmp_path_factory.mktemp("cpp-package") / "prefix"
    with open(LOCK, "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        _run(["cmake", "--build", tree, "-j2", "--target", "flexjoint_core", "flexjoint_pinocchio"])
        _run(["cmake", "--install", tree, "--prefix", out, "--component", "dev"])
    return out


@pytest.fixture(scope="module")
def examples(prefix, tmp_path_factory) -> Path:
    """cpp/examples configured and built against the installed package."""
    build = tmp_path_factory.mktemp("cpp-examples") / "build"
    _configure(EXAMPLES, build, prefix)
    _run(["cmake", "--build", build, "-j2"], env=_env(tmp_path_factory.getbasetemp()))
    return build


def _example(build: Path, name: str, *args) -> str:
    return _run([build / f"example_{name}", *args]).stdout


def test_install_layout(prefix):
    cfg = prefix / "lib" / "cmake" / "flexjoint"
    for f in ("flexjointConfig.cmake", "flexjointConfigVersion.cmake", "flexjointTargets.cmake"):
        assert (cfg / f).is_file(), f
    for lib in ("libflexjoint_core.a", "libflexjoint_pinocchio.a"):
        assert (prefix / "lib" / lib).is_file(), lib
    headers = {p.name for p in (prefix / "include" / "flexjoint").glob("*.hpp")}
    shipped = {p.name for p in (ROOT / "cpp" / "include" / "flexjoint").glob("*.hpp")}
    assert headers == shipped
    # the control-law kernels the headers include (cpp/kernels)
    kernels = {p.name for p in (prefix / "include").glob("fj_*.h")}
    assert kernels == {p.name for p in (ROOT / "cpp" / "kernels").glob("fj_*.h")} != set()
    # the extension is component "python" (the wheel's), not part of the C++ package
    assert not list(prefix.rglob("_core*.so"))
    text = (cfg / "flexjointTargets.cmake").read_text()
    assert "add_library(flexjoint::core INTERFACE IMPORTED)" in text
    assert str(ROOT) not in text  # relocatable: no path of the source or build tree


def test_examples_build_against_the_package_and_pass(examples, prefix):
    cache = (examples / "CMakeCache.txt").read_text()
    assert f"flexjoint_DIR:PATH={prefix}/lib/cmake/flexjoint" in cache
    names = sorted(p.stem for p in EXAMPLES.glob("*.cpp"))
    assert {"motor_dob", "classic_dob", "realtime_loop", "run_testbed", "cascade_joint"} <= set(
        names
    )
    out = _run(["ctest", "--test-dir", examples, "--output-on-failure"]).stdout
    assert f"100% tests passed out of {len(names)}" in out, out


def _final(out: str, name: str) -> float:
    """``name``'s value on the example's line ``final <name> <value> <name> <value> ...``."""
    line = next((ln.split()[1:] for ln in out.splitlines() if ln.startswith("final ")), None)
    assert line and name in line[::2], out
    return float(line[line.index(name) + 1])


def _close(a: float, b: float, rel: float = 1e-12) -> bool:
    return abs(a - b) <= rel * max(abs(a), abs(b))


def test_motor_dob_from_json_equals_the_python_block(examples):
    """example_motor_dob builds its DOB from data/kim-3-2-testbed.json; the same closed
    loop with the block flexjoint.sim.controllers.MotorDOB builds gives the same run."""
    from flexjoint import _core
    from flexjoint.sim.blocks import MotorPD
    from flexjoint.sim.controllers import MotorDOB

    out = _example(examples, "motor_dob")
    assert "B_n = 2.3, D_n = 0.01, c1 = 689.99" in out and out.strip().endswith("ok"), out
    spec = MotorDOB(
        inner=MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0),
        Bn=2.3,
        Dn=0.01,
        order="3-2",
        tau=0.01,
        method="tustin",
    )
    block = spec.build(types.SimpleNamespace(n=1))
    B, J, K = 2.3, 1.0, 2e4
    d = _core.DriveParams()
    d.B, d.K, d.D = B, K, 2.0 * 0.08 * math.sqrt(K * B * J / (B + J))
    f = _core.FrictionParams()
    f.kind = _core.FrictionKind.lugre
    f.f_c, f.f_s, f.v_s, f.sigma0, f.sigma1, f.f_v = (
        12.0,
        14.0,
        0.05,
        5000.0,
        math.sqrt(5000.0 * B),
        0.01,
    )
    sim = _core.Simulator(
        _core.make_inertia_link(np.array([J])),
        [d],
        [f],
        [_core.SensorParams()],
        1e-4,
        _core.Integrator.rk4,
        1,
        1e6,
        0,
        0,
    )
    sim.add_block(block, 20)
    sig = _core.Signal()
    for a, t0 in ((10.0, 5.0), (-10.0, 6.5)):
        term = _core.SignalTerm()
        term.kind, term.a, term.t0 = _core.TermKind.ramp, a, t0
        sig.add(term)
    sim.set_external_torque(0, False, sig)
    sim.reset()
    while sim.time < 9.9 - 1e-9:
        sim.step()
    theta, theta_n = float(sim.state[2]), float(block.theta_n[0])
    assert _close(_final(out, "theta"), theta), (out, theta)
    assert _close(_final(out, "theta_n"), theta_n), (out, theta_n)


def test_classic_dob_from_json_equals_the_python_block(examples):
    """example_classic_dob builds its DOB from data/leejung-q20.json; the same closed loop
    with flexjoint.sim.controllers.ClassicDOB's block ends at the same tilt."""
    from flexjoint import _core
    from flexjoint.sim.blocks import MotorPD
    from flexjoint.sim.controllers import ClassicDOB

    out = _example(examples, "classic_dob")
    assert out.strip().endswith("ok"), out
    spec = ClassicDOB(
        outer=MotorPD(Kc=70.0, Kd=10.0, rate_hz=100.0),
        Pn={"num": [0.095], "den": [1.0, 0.0, -5.57]},
        Q="Q20",
        tau=0.2,
        method="zoh",
    )
    block = spec.build(types.SimpleNamespace(n=1))
    d = _core.DriveParams()
    d.B, d.K, d.D, d.tau_max = 0.01, 1e5, 44.0, 40.0
    sim = _core.Simulator(
        _core.make_inverted_stick(10.5, 58.5),
        [d],
        [_core.FrictionParams()],
        [_core.SensorParams()],
        1e-4,
        _core.Integrator.rk4,
        1,
        1e6,
        0,
        0,
    )
    sim.add_block(block, 100)
    term = _core.SignalTerm()
    term.kind, term.a, term.f, term.t0 = _core.TermKind.sine, 5.0, 0.5, 2.0
    sig = _core.Signal()
    sig.add(term)
    sim.set_external_torque(0, False, sig)
    sim.reset()
    while sim.time < 20.0 - 1e-9:
        sim.step()
    assert _close(_final(out, "q"), float(sim.state[0])), (out, float(sim.state[0]))


def test_examples_name_a_bad_design_file(examples, tmp_path):
    bad = tmp_path / "kim.json"
    bad.write_text('{"ts": 0.002, "c1": 1.0,}')
    for args, message in (
        ([tmp_path / "missing.json"], f"cannot read design file '{tmp_path}/missing.json'"),
        ([bad], f"{bad}:1:25: invalid JSON (syntax error), got '}}'"),
    ):
        done = subprocess.run(
            [examples / "example_motor_dob", *args], capture_output=True, text=True, timeout=60
        )
        assert done.returncode == 2, done
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and message in lines[0], done.stderr


def _design_commands() -> dict[str, list[str]]:
    """file name -> argv, from the table in cpp/examples/data/README.md."""
    found = re.findall(
        r"^    (\S+\.json): flexjoint (design .*)$", (DATA / "README.md").read_text(), re.M
    )
    return {name: cmd.split() for name, cmd in found}


def _same(a, b, path="") -> list[str]:
    """Differences between two JSON values (numbers to 1e-12 relative)."""
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return [f"{path}: keys {sorted(a)} != {sorted(b)}"]
        return [d for k in a for d in _same(a[k], b[k], f"{path}.{k}")]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} != {len(b)} values"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in _same(x, y, f"{path}[{i}]")]
    if isinstance(a, float) and isinstance(b, (int, float)) and not isinstance(b, bool):
        return [] if abs(a - b) <= 1e-12 * max(abs(a), abs(b), 1e-300) else [f"{path}: {a} != {b}"]
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]


#: the design outputs that are realisations of the discrete filters beside them
_REALISATIONS = {"q": "q_z", "pn_inv_q": "pn_inv_q_z", "c": "c_z"}


def test_shipped_designs_are_what_flexjoint_design_prints():
    """Every number of a shipped design file but the realisations is what the command
    prints, to 1e-12 relative (``_same``): a ZOH design's coefficients go through scipy's matrix
    exponential and LAPACK's eigenvalues, whose last digits depend on the BLAS kernels
    OpenBLAS picks for the CPU, and so do the figures computed from them.  The
    realisations (``ss``) are compared exactly: ``to_discrete_ss`` uses no BLAS or
    LAPACK, so the shipped file's matrices are the realisation of its own coefficients
    bit for bit on any machine, and a design printed with the same coefficients (a
    Tustin one, tests/design/test_dob_machine_independent.py) prints the same matrices."""
    import control

    from flexjoint.design.cli import main
    from flexjoint.design.realization import to_discrete_ss

    commands = _design_commands()
    assert set(commands) == {p.name for p in DATA.glob("*.json")}, commands
    for name, argv in commands.items():
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            assert main(argv) == 0, name
        shipped, printed = json.loads((DATA / name).read_text()), json.loads(buf.getvalue())
        regenerate = f"regenerate: flexjoint {' '.join(argv)} > cpp/examples/data/{name}"
        diff = _same(
            {k: v for k, v in shipped.items() if k != "ss"},
            {k: v for k, v in printed.items() if k != "ss"},
        )
        assert not diff, (
            f"cpp/examples/data/{name} is not what the design command prints now "
            f"({diff[:3]}); {regenerate}"
        )
        assert set(shipped["ss"]) <= set(_REALISATIONS), shipped["ss"].keys()
        for key, field in _REALISATIONS.items():
            if key not in shipped["ss"]:
                continue
            tf = control.tf(shipped[field]["num"], shipped[field]["den"], shipped["ts"])
            A, B, C, D = to_discrete_ss(tf)
            mats = {"A": A.tolist(), "B": B.tolist(), "C": C.tolist(), "D": D.tolist()}
            assert shipped["ss"][key] == mats, f"{name}: ss.{key}; {regenerate}"
            if printed[field] == shipped[field]:
                assert printed["ss"][key] == shipped["ss"][key], f"{name}: ss.{key}"


def test_minimal_consumer_from_a_moved_prefix(prefix, tmp_path):
    """docs/cpp-package.md's minimal project, against a copy of the prefix elsewhere."""
    moved = tmp_path / "elsewhere" / "flexjoint"
    shutil.copytree(prefix, moved)
    src = tmp_path / "app"
    src.mkdir()
    (src / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.18)\n"
        "project(app LANGUAGES CXX)\n"
        "find_package(flexjoint 0.1 CONFIG REQUIRED)\n"
        "add_executable(app main.cpp)\n"
        "target_link_libraries(app PRIVATE flexjoint::core)\n"
    )
    (src / "main.cpp").write_text(
        "#include <cstdio>\n"
        '#include "flexjoint/design_json.hpp"\n'
        '#include "flexjoint/motor_controllers.hpp"\n'
        "int main(int argc, char** argv) {\n"
        "  auto pd = std::make_shared<flexjoint::MotorPD>(flexjoint::Vec::Constant(1, 50.0),\n"
        "                                                flexjoint::Vec::Constant(1, 5.0));\n"
        "  auto dob = flexjoint::motor_dob_from_json(pd, argv[1]);\n"
        '  std::printf("%s %d\\n", dob->kind().c_str(), dob->n());\n'
        "  return argc == 2 ? 0 : 1;\n"
        "}\n"
    )
    build = tmp_path / "build"
    _configure(src, build, moved)
    cache = (build / "CMakeCache.txt").read_text()
    assert f"flexjoint_DIR:PATH={moved}/lib/cmake/flexjoint" in cache
    _run(["cmake", "--build", build], env=_env(tmp_path))
    assert _run([build / "app", DATA / "kim-3-2-testbed.json"]).stdout == "motor_dob 1\n"


def test_missing_dependencies_are_named(prefix, tmp_path):
    """A package config that cannot find Pinocchio says which and where it was built."""
    src = tmp_path / "app"
    src.mkdir()
    (src / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.18)\nproject(app LANGUAGES CXX)\n"
        "find_package(flexjoint CONFIG REQUIRED)\n"
    )
    cmd = ["cmake", "-S", src, "-B", tmp_path / "build", f"-DCMAKE_PREFIX_PATH={prefix}"]
    cmd += ["-DFLEXJOINT_CMEEL_PREFIX=/nonexistent", "-DCMAKE_FIND_USE_SYSTEM_PACKAGE_REGISTRY=OFF"]
    done = subprocess.run(
        [str(c) for c in cmd], capture_output=True, text=True, timeout=300, env=_env()
    )
    assert done.returncode != 0
    text = " ".join(done.stderr.split())
    assert "flexjoint needs" in text and "pinocchio" in text and "FLEXJOINT_CMEEL_PREFIX" in text, (
        done.stderr
    )
