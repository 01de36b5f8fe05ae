"""Sweep guardrails: a --runs below what the results folder holds is refused instead of
shrinking results.parquet (--force writes it), and the table carries units."""

import json
import os
import subprocess
import sys

import pandas as pd
import pytest
from sweep_fakes import analytic_runner

from flexjoint.sweep import SweepError, load_sweep, run_sweep

FLEXJOINT = os.path.join(os.path.dirname(sys.executable), "flexjoint")
SPEC = {
    "name": "fake",
    "scenario": "unused",
    "runs": 6,
    "seed": 3,
    "vary": [{"field": "a", "grid": [0.5, 1.0]}, {"field": "b", "grid": [0.1, 0.2, 0.3]}],
}


def _run(out, **kw):
    return run_sweep(
        load_sweep(json.loads(json.dumps(SPEC))),
        out,
        runner=analytic_runner,
        workers=1,
        progress=False,
        figures=False,
        **kw,
    )


def test_fewer_runs_than_the_folder_holds_is_refused(tmp_path):
    out = tmp_path / "out"
    r = _run(out)
    assert r.runs == 6
    before = (out / "results.parquet").read_bytes()
    with pytest.raises(SweepError, match=r"--runs: got 3, expected at least 6: .* --force"):
        _run(out, runs=3)
    assert (out / "results.parquet").read_bytes() == before  # not rewritten
    r = _run(out, runs=3, force=True)
    assert r.runs == 3 and len(pd.read_parquet(out / "results.parquet")) == 3
    assert len(os.listdir(out / "runs")) == 6  # the other records are kept
    assert _run(out).runs == 6  # and the full table comes back


def test_sweep_cli_refuses_then_forces_and_the_table_has_units(tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text(
        'name = "tiny"\ntitle = "two taus"\nscenario = "kim2014-testbed"\nseed = 1\n'
        '[[vary]]\nfield = "variants.dob.controllers.0.tau"\ngrid = [0.01, 0.02]\n'
    )
    out = tmp_path / "out"
    base = [FLEXJOINT, "sweep", str(sweep), "--out", str(out), "--workers", "1", "--quiet"]
    ok = subprocess.run(base + ["--no-figures"], capture_output=True, text=True, timeout=300)
    assert ok.returncode == 0, ok.stderr
    df = pd.read_parquet(out / "results.parquet")
    units = df.attrs["units"]
    assert units["metric:dob.realised_stiffness"] == "Nm/rad"
    assert units["metric:pd.deflection"] == "rad" and units["elapsed_s"] == "s"
    before = (out / "results.parquet").read_bytes()
    refused = subprocess.run(base + ["--runs", "1"], capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2
    assert refused.stderr.count("\n") == 1 and "--force" in refused.stderr
    assert (out / "results.parquet").read_bytes() == before
    forced = subprocess.run(
        base + ["--runs", "1", "--force", "--no-figures"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert forced.returncode == 0, forced.stderr
    assert len(pd.read_parquet(out / "results.parquet")) == 1
