"""The loop a user runs first: plan an experiment, try it in simulation, identify from
the toolkit's own time series (per-joint columns theta[0], u[0] ... with their units in
the Parquet metadata)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from flexjoint.identify import DataError, identify, load_data
from flexjoint.identify.plan import write_plan
from flexjoint.scenarios import load, run


def test_plan_run_identify_from_the_timeseries(tmp_path):
    paths = write_plan("chirp", tmp_path / "plan", duration=20.0)
    res = run(load(paths["scenario.toml"])).results["rig"]
    log = tmp_path / "rig.parquet"
    res.to_parquet(log)
    est = identify(log, "motor").estimates
    assert est["Bn"] == pytest.approx(2.3, rel=0.03)
    assert est["Dn"] == pytest.approx(0.01, rel=0.03)


def test_joint_selection_and_units_from_the_metadata(tmp_path):
    t = np.arange(0.0, 2.0, 1e-3)
    df = pd.DataFrame(
        {
            "t": t,
            "theta[0]": np.sin(t),
            "u[0]": np.cos(t),
            "theta[1]": 2 * np.sin(t),
            "u[1]": np.cos(t),
            "dq[0]": t,
        }
    )
    df.attrs["units"] = {
        "t": "s",
        "theta[0]": "deg",
        "u[0]": "Nm",
        "theta[1]": "rad",
        "u[1]": "Nm",
        "dq[0]": "rad/s",
    }
    p = tmp_path / "two.parquet"
    df.to_parquet(p)
    d0 = load_data(p)
    np.testing.assert_allclose(d0.theta, np.deg2rad(np.sin(t)))  # the file's unit, deg
    d1 = load_data(p, joint=1)
    np.testing.assert_allclose(d1.theta, 2 * np.sin(t))
    with pytest.raises(
        DataError, match=r"joint: got 2, expected one of the file's joints \[0, 1\]"
    ):
        load_data(p, joint=2)
