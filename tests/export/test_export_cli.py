"""``flexjoint export c|filter``: the files written (one JSON object with --json), the
default variant, a filter from the JSON of ``flexjoint design``, and one-line errors with
exit status 2 and nothing written."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from fj_export_helpers import need

from flexjoint.export import toolchain
from flexjoint.scenarios.loader import data_dir


def _cli(*args, cwd=None, stdin=None):
    return subprocess.run(
        [sys.executable, "-m", "flexjoint.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
        input=stdin,
    )


def _runs_and_passes(files, out_dir):
    need("gcc")
    sources = [f for f in files if f.endswith(".c")]
    exe = toolchain.compile_c("gcc", sources, out_dir / "t", ["-O2"])
    r = toolchain.run([exe])
    assert r.returncode == 0 and "PASS" in r.stdout, r.stdout


def test_export_c_json_lists_the_files_written(tmp_path):
    out = tmp_path / "kim"
    r = _cli(
        "export",
        "c",
        "kim2014-testbed",
        "--variant",
        "dob",
        "--out",
        out,
        "--precision",
        "float",
        "--prefix",
        "kim_dob",
        "--json",
    )
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in r.stdout.splitlines() if ln.strip()]
    assert len(lines) == 1
    info = json.loads(lines[0])
    assert sorted(os.path.basename(f) for f in info["files"]) == [
        "kim_dob.c",
        "kim_dob.h",
        "kim_dob_test.c",
    ]
    assert sorted(os.listdir(out)) == [".flexjoint", "kim_dob.c", "kim_dob.h", "kim_dob_test.c"]
    assert info["variant"] == "dob" and info["controller"] == "motor_dob(motor_pd)"
    assert info["precision"] == "float" and info["n"] == 1 and info["period_s"] == 0.002
    assert info["state_bytes"] == 16 and "theta_d" in info["inputs"]
    assert info["reads_setpoint"] and not info["has_setpoint"]  # no outer loop writes it
    header = (out / "kim_dob.h").read_text()
    for text in (
        "#define KIM_DOB_TS 0.002f",
        "#define KIM_DOB_N 1",
        "scenario kim2014-testbed",
        "typedef float kim_dob_real;",
        "void kim_dob_step(kim_dob_state *s",
    ):
        assert text in header, text
    _runs_and_passes(info["files"], out)


def test_export_c_default_variant_and_cascade_inner_loop(tmp_path):
    r = _cli("export", "c", "letien-ptp", "--out", tmp_path / "a")
    assert r.returncode == 0, r.stderr
    assert "variant c1-pid (of c1-pid, c2-setpoint" in r.stderr  # the first exportable
    r = _cli(
        "export", "c", "letien-7dof", "--variant", "c5-observer", "--out", tmp_path / "b", "--json"
    )
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["n"] == 7 and info["prefix"] == "letien_7dof_c5_observer"
    assert info["has_setpoint"] and info["reads_setpoint"]  # the outer loop writes it
    assert {"theta_d", "dtheta_d", "ddtheta_d", "tau_d", "dtau_d"} <= set(info["inputs"])
    header = (tmp_path / "b" / "letien_7dof_c5_observer.h").read_text()
    assert "void letien_7dof_c5_observer_motor_setpoint(" in header and "not generated" in header
    _runs_and_passes(info["files"], tmp_path / "b")


def test_export_filter_from_the_design_json(tmp_path):
    r = _cli(
        "design",
        "dob",
        "--num",
        "0.095",
        "--den",
        "1",
        "0",
        "-5.57",
        "--q",
        "binomial:3,1",
        "--tau",
        "0.2",
        "--ts",
        "0.01",
        "--method",
        "zoh",
        "--json",
    )
    assert r.returncode == 0, r.stderr
    design = tmp_path / "design.json"
    design.write_text(r.stdout)
    r = _cli(
        "export",
        "filter",
        "--from-json",
        design,
        "--name",
        "q31",
        "--out",
        tmp_path / "f",
        "--json",
    )
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert [f["prefix"] for f in info["filters"]] == ["q31_q", "q31_pn_inv_q"]
    for prefix in ("q31_q", "q31_pn_inv_q"):
        files = [str(tmp_path / "f" / f"{prefix}{s}") for s in (".c", "_test.c")]
        _runs_and_passes(files, tmp_path / "f")
    # the Kim & Chung inner controller C0(z) from standard input
    r = _cli(
        "design",
        "qfilter",
        "--q",
        "kim:3-2",
        "--tau",
        "0.01",
        "--bn",
        "2.3",
        "--dn",
        "0.01",
        "--ts",
        "0.002",
        "--json",
    )
    r = _cli(
        "export",
        "filter",
        "--from-json",
        "-",
        "--which",
        "c_z",
        "--name",
        "kim",
        "--out",
        tmp_path / "k",
        "--precision",
        "float",
        stdin=r.stdout,
    )
    assert r.returncode == 0, r.stderr
    assert sorted(os.listdir(tmp_path / "k")) == [
        ".flexjoint",
        "kim_c0.c",
        "kim_c0.h",
        "kim_c0_test.c",
    ]
    _runs_and_passes(
        [str(tmp_path / "k" / f) for f in ("kim_c0.c", "kim_c0_test.c")], tmp_path / "k"
    )
    r = _cli(
        "export",
        "filter",
        "--num",
        "0.1",
        "0.1",
        "--den",
        "1",
        "-0.8",
        "--dt",
        "0.001",
        "--name",
        "lp",
        "--out",
        tmp_path / "d",
    )
    assert r.returncode == 0, r.stderr
    _runs_and_passes([str(tmp_path / "d" / f) for f in ("lp.c", "lp_test.c")], tmp_path / "d")


def test_a_malformed_design_document_is_one_line_naming_the_field(tmp_path):
    from flexjoint.design.document import qfilter_document

    j = tmp_path / "d.json"
    j.write_text(
        qfilter_document(q="Q20", tau=0.2, ts=0.01).to_json().replace('"ts": 0.01', '"ts": "x"')
    )
    r = _cli("export", "filter", "--from-json", j, "--out", tmp_path / "out")
    assert r.returncode == 2 and not (tmp_path / "out").exists(), r.stdout + r.stderr
    assert r.stderr.strip().splitlines() == [
        f"flexjoint export: error: --from-json {j}: ts: got 'x', expected a positive number [s]"
    ]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["c", "kim2014-testbed", "--precision", "half"], "precision: got 'half', expected"),
        (["c", "kim2014-testbed", "--variant", "nope"], "--variant: got 'nope', expected one of"),
        (["c", "kim2014-testbed", "--prefix", "1x"], "--prefix: got '1x', expected a C identifier"),
        (["c", "no-such-scenario"], "not found, expected a TOML file or one of"),
        (
            ["filter", "--num", "1", "2", "3", "--den", "1", "0.5", "--dt", "0.01"],
            "expected a proper (causal) discrete filter",
        ),
        (["filter", "--num", "1", "--den", "1", "0.5"], "--dt: got None, expected --num, --den"),
        (["filter", "--num", "1", "--den", "1", "-0.5", "--dt", "-1"], "--dt: got '-1'"),
        (["filter", "--from-json", "JSON", "--which", "q_s"], "continuous-time filter"),
        (["filter", "--from-json", "JSON", "--which", "zz"], "--which: got 'zz', expected q_z"),
        (["filter", "--from-json", "JSON", "--which", "c_z"], "--which c_z: got '"),
    ],
)
def test_one_line_errors_and_nothing_written(tmp_path, args, message):
    from flexjoint.design.document import qfilter_document

    j = tmp_path / "in.json"  # a design document with q_s and q_z
    j.write_text(qfilter_document(q="Q20", tau=0.2, ts=0.01).to_json())
    out = tmp_path / "out"
    r = _cli("export", *[str(j) if a == "JSON" else a for a in args], "--out", out)
    assert r.returncode == 2, r.stdout + r.stderr
    err = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("flexjoint export: error: "), r.stderr
    assert message in err[0], err[0]
    assert sorted(os.listdir(tmp_path)) == ["in.json"]


PANDA_GRAVITY = """
name = "panda-gravity"
title = "Panda with gravity compensation"
duration = 0.1
h = 1e-4

[robot]
kind = "panda"
preset = "panda_fjr"

[[variants]]
name = "gpd"
[[variants.controllers]]
kind = "gravity_comp_pd"
Kc = 100.0
Kd = 10.0
rate_hz = 1000.0
"""


def test_a_scenario_file_and_a_block_that_cannot_be_generated(tmp_path):
    shipped = tmp_path / "testbed.toml"
    shipped.write_text((data_dir() / "kim2014-testbed.toml").read_text())
    r = _cli("export", "c", shipped, "--variant", "reshaping", "--out", tmp_path / "ok", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["controller"] == "inertia_reshaping(motor_pd)"
    bad = tmp_path / "bad.toml"
    bad.write_text(PANDA_GRAVITY)
    r = _cli("export", "c", bad, "--out", tmp_path / "out")
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith(
        "flexjoint export: error: panda-gravity variant gpd: "
        "gravity_comp_pd.model: got 'UrdfRobot', expected closed-form"
    )
    assert not (tmp_path / "out").exists()


def test_output_folder_that_cannot_be_written(tmp_path):
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    for out, message in ((a_file, "expected a folder"), (a_file / "sub", "Not a directory")):
        r = _cli("export", "c", "kim2014-testbed", "--out", out)
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
        assert message in r.stderr
    r = _cli(
        "export", "filter", "--num", "1", "--den", "1", "-0.5", "--dt", "0.1", "--out", a_file / "x"
    )
    assert r.returncode == 2 and "Not a directory" in r.stderr
    assert os.listdir(tmp_path) == ["a_file"]
