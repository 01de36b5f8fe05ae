"""What the generated C cannot be made to do: a string put in a comment (the ``source``
note, a block's name) cannot end the comment or add code; a prefix cannot shadow a
standard header or land in a reserved name space; the header links from C++ (its own
``extern "C"``); every constant it defines is either used by the code or listed as
documentation; ``--json``'s ``has_setpoint`` says whether an outer loop writes the
set-point, per shipped variant."""

from __future__ import annotations

import contextlib
import io
import json
import re
import subprocess
import sys

import numpy as np
import pytest
from fj_export_helpers import SCENARIO_VARIANTS, need

from flexjoint.errors import ParameterError
from flexjoint.export import export_c, export_filter, toolchain
from flexjoint.export.c import comment_safe, generate_c
from flexjoint.export.ir import split_outer
from flexjoint.export.vectors import bus_index, scenario_recording
from flexjoint.models import Drive, FlexibleJointRobot, Friction, InertiaLinks
from flexjoint.scenarios import build, load
from flexjoint.sim.blocks import MotorPD
from flexjoint.sim.controllers import CascadeInner, LuGreCompensation, MotorDOB

ROBOT = FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4))
VISCOUS = Friction("viscous", f_v=0.5)
LUGRE = Friction.lugre(f_c=12.0, f_s=14.0, v_s=0.05, f_l=0.05, f_v=0.5, sigma0=1e5, sigma1=300.0)

NASTY = [
    "*/\n#include <evil.h>\n/*",
    "a */ int evil; /* b",
    "tail *",
    "x\\",  # a backslash before the comment's line break would join the next line
    "??/",  # the trigraph of a backslash (-std=c99)
    "/* nested",
    "line\r\nbreaks\u2028and\x00nul",
    "*" * 120 + "/" * 120,
]


def _code_of(text: str) -> str:
    """C text without its comments (a comment may not hold ``*/``: that is the point)."""
    return re.sub(r"/\*.*?\*/", " ", text, flags=re.S)


@pytest.mark.parametrize("nasty", NASTY)
def test_comment_safe_text_cannot_leave_a_comment(nasty):
    s = comment_safe(nasty)
    assert "*/" not in s and "/*" not in s and "??" not in s and "\\" not in s
    assert s.isprintable() and "\n" not in s


def test_source_and_block_names_stay_in_their_comments(tmp_path):
    gcc = need("gcc")
    evil = "*/\n#include <evil.h>\nint evil_global = 1;\n/*"
    dob = MotorDOB(inner=MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0, name=evil), Bn=2.3, name=evil)
    for k, (controller, source) in enumerate(
        [(MotorPD(rate_hz=500.0, name=evil), evil), (dob, evil + "\\"), (dob, "??/")]
    ):
        out = tmp_path / f"o{k}"
        files = export_c(controller, ROBOT, out, prefix="ctl", source=source)
        for f in files:
            code = _code_of(f.read_text())
            assert "evil" not in code and "include <evil" not in code, f
        header = (out / "ctl.h").read_text()
        assert "include <evil.h> int evil_global = 1;" in header  # shown, on one line
        # -Wall -Werror: a '/*' inside a comment would be a warning, hence an error
        exe = toolchain.compile_c("gcc", [out / "ctl.c", out / "ctl_test.c"], out / "t")
        r = toolchain.run([exe])
        assert r.returncode == 0 and "PASS" in r.stdout, r.stdout
        nm = subprocess.run(["nm", str(exe)], capture_output=True, text=True)
        assert "evil_global" not in nm.stdout
    assert gcc


@pytest.mark.parametrize(
    "prefix",
    [
        "math",
        "Math",
        "stddef",
        "stdio",
        "errno",
        "STDINT",
        "time",
        "mtx",
        "fe",
        "sig",
        "fj",
        "FJ_dss",
    ],
)
def test_a_prefix_that_collides_with_the_c_library_is_refused(tmp_path, prefix):
    with pytest.raises(ParameterError) as e:
        export_c(MotorPD(), ROBOT, tmp_path / "out", prefix=prefix)
    msg = str(e.value)
    assert msg.startswith(f"prefix: got {prefix!r}, expected a name") and "\n" not in msg
    with pytest.raises(ParameterError, match=rf"^name: got {prefix!r}, expected a name"):
        export_filter(_lowpass(), prefix, tmp_path / "f")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("prefix", ["dob_", "x_", "a_b_"])
def test_a_prefix_ending_in_an_underscore_is_refused(tmp_path, prefix):
    with pytest.raises(ParameterError, match=rf"^prefix: got {prefix!r}, .*not ending in one"):
        export_c(MotorPD(), ROBOT, tmp_path / "out", prefix=prefix)
    assert list(tmp_path.iterdir()) == []


def test_a_default_prefix_from_a_block_name_says_where_it_comes_from(tmp_path):
    with pytest.raises(ParameterError, match=r"^prefix: got 'stdio', .*block name 'stdio'"):
        export_c(MotorPD(name="stdio"), ROBOT, tmp_path / "out")
    export_c(MotorPD(name="stdio"), ROBOT, tmp_path / "ok", prefix="my_pd")
    assert sorted(p.name for p in (tmp_path / "ok").iterdir()) == [
        ".flexjoint",  # the output folder's marker (docs/reliability.md)
        "my_pd.c",
        "my_pd.h",
        "my_pd_test.c",
    ]


def test_the_cli_refuses_a_standard_header_name(tmp_path):
    for args in (
        ["c", "kim2014-testbed", "--prefix", "math"],
        ["filter", "--num", "1", "--den", "1", "-0.5", "--dt", "0.1", "--name", "stdio"],
    ):
        r = subprocess.run(
            [sys.executable, "-m", "flexjoint.cli", "export", *args, "--out", tmp_path / "o"],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert r.returncode == 2, r.stderr
        assert r.stderr.count("\n") == 1 and "standard C header" in r.stderr, r.stderr
    assert list(tmp_path.iterdir()) == []


CPP_MAIN = """
#include <cstdio>
#include "ctl.h"
#include "lp.h"
int main() {
    ctl_state s;
    ctl_input in = {};
    ctl_real u[CTL_N];
    lp_state f;
    ctl_init(&s);
    in.theta[0] = 0.01;
    in.q_d[0] = 0.0;
    ctl_step(&s, &in, u);
    lp_init(&f);
    lp_step(&f, 1.0); /* 0.1/(z - 0.9): one sample of delay */
    double y = lp_step(&f, 1.0);
    std::printf("%.17g %.17g %d\\n", u[0], y, ctl_sim_n());
    return 0;
}
"""


def test_the_header_links_from_cpp(tmp_path):
    need("gcc")
    gxx = need("g++")
    export_c(MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0), ROBOT, tmp_path, prefix="ctl")
    export_filter(_lowpass(), "lp", tmp_path)
    objs = []
    for c in ("ctl", "lp"):
        objs.append(toolchain.compile_c("gcc", [tmp_path / f"{c}.c"], tmp_path / f"{c}.o", ["-c"]))
    (tmp_path / "main.cpp").write_text(CPP_MAIN)
    exe = tmp_path / "main"
    cmd = [gxx, "-std=c++11", "-Wall", "-Wextra", "-Werror", "-pedantic", "-I", tmp_path]
    r = subprocess.run(
        [str(x) for x in [*cmd, tmp_path / "main.cpp", *objs, "-lm", "-o", exe]],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr  # without extern "C": undefined reference ctl_init()
    out = toolchain.run([exe])
    u, y, n = out.stdout.split()
    assert float(u) == -50.0 * 0.01 and float(y) == 0.1 and n == "1"


def _lowpass():
    import control

    return control.tf([0.1], [1.0, -0.9], 0.001)


def _sections(header: str, prefix: str) -> tuple:
    """(used, documentation-only) macro names of the parameter sections of a header."""
    used_part, _, doc_part = header.partition("/* Documentation only")
    used_part = used_part.split(f"/* The constants {prefix}.c computes with. */", 1)[1]
    names = lambda text: re.findall(r"^#define (\w+) ", text, re.M)  # noqa: E731
    return names(used_part.split("typedef", 1)[0]), names(doc_part.split("typedef", 1)[0])


@pytest.mark.parametrize(
    "controller",
    [
        MotorDOB(inner=MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0), Bn=2.3, Dn=0.01),
        MotorDOB(inner=MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0), Bn=2.3, passivity_epsilon=0.01),
        CascadeInner(integrators=False, rate_hz=1000.0),
        CascadeInner(KI=10.0, rate_hz=1000.0, friction=LuGreCompensation(friction=LUGRE)),
        CascadeInner(KI=10.0, rate_hz=1000.0, friction=LuGreCompensation(friction=VISCOUS)),
    ],
)
def test_every_constant_is_used_or_listed_as_documentation(tmp_path, controller):
    gen = generate_c(controller, ROBOT, prefix="ctl", ticks=64)
    header, code = gen.files["ctl.h"], _code_of(gen.files["ctl.c"])
    used, doc = _sections(header, "ctl")
    words = set(re.findall(r"\b\w+\b", code))
    assert used and all(m in words for m in used), [m for m in used if m not in words]
    assert all(m not in words for m in doc), [m for m in doc if m in words]
    api = {"CTL_H", "CTL_N", "CTL_TS", "CTL_TS_SECONDS"} | {f"CTL_K_{j}" for j in range(1)}
    every = set(re.findall(r"^#define (\w+)", header, re.M))
    assert every == set(used) | set(doc) | (api & every), every - set(used) - set(doc) - api
    if isinstance(controller, MotorDOB):  # Bn, Dn: the code runs the exact-ZOH coefficients
        assert {"CTL_DOB_BN_0", "CTL_DOB_DN_0"} <= set(doc)
        assert "CTL_DOB_EPS_0" in used  # a kernel parameter (0: the term is off)


def _export_json(scenario: str, variant: str, out) -> dict:
    from flexjoint.cli import main

    buf, err = io.StringIO(), io.StringIO()
    argv = ["export", "c", scenario, "--variant", variant, "--out", str(out), "--json"]
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(err):
        assert main(argv) == 0, err.getvalue()
    return json.loads(buf.getvalue())


@pytest.mark.parametrize(("scenario", "variant"), SCENARIO_VARIANTS)
def test_json_has_setpoint_is_whether_an_outer_loop_writes_it(tmp_path, scenario, variant):
    sc = load(scenario)
    blocks = build.controllers(sc, sc.model.variants[sc.variants.index(variant)])
    outer, _ = split_outer(blocks, build.robot(sc))
    info = _export_json(scenario, variant, tmp_path)
    _, _, rec = scenario_recording(sc, variant, ticks=8, excite=True)
    seen = rec.bus[:, bus_index("has_setpoint", 0, sc.n)]  # what the native block saw
    assert np.all(seen == seen[0])
    assert info["has_setpoint"] is bool(seen[0] == 1.0) is (outer is not None)
    header = next(p for p in info["files"] if p.endswith(".h"))
    text = open(header).read()
    assert info["reads_setpoint"] is ("int has_setpoint;" in text) is ("theta_d" in info["inputs"])
    assert info["reads_setpoint"] or not info["has_setpoint"]
