"""Command line, plans, design auto and the fit report."""

from __future__ import annotations

import json

import pytest

from flexjoint.cli import main
from flexjoint.identify.robust import design_auto, verify_design


def test_design_auto_kim_20_percent_bn_has_no_unstable_run(kim_data):
    from flexjoint.identify import identify

    r = identify(kim_data, "motor")
    Bn, Dn = r.estimates["Bn"], r.estimates["Dn"]
    d = design_auto(Bn, Dn, kim_data.Ts, B_interval=(0.8 * Bn, 1.2 * Bn),
                    D_interval=r.ci["Dn"], noise_theta=3e-7, delay=r.info["delay_samples"])  # fmt: skip
    assert d.feasible and d.order in ("1", "2-1", "3-1", "3-2")
    assert d.tau > kim_data.Ts
    v = verify_design(d, runs=12)
    assert v["unstable"] == 0 and v["passed"], v


def test_design_auto_names_the_bound_when_no_tau_exists():
    d = design_auto(2.3, 0.01, 1e-3, B_interval=(2.3 / 20, 2.3 * 20), delay=3)
    assert not d.feasible
    assert "sampled robust stability bound" in d.reason and "Ts = 0.001 s" in d.reason


def test_cli_design_auto_from_data(tmp_path, kim_data, capsys):
    kim_data.to_parquet(tmp_path / "kim.parquet")
    rc = main(["design", "auto", "--data", str(tmp_path / "kim.parquet"), "--bn-range", "0.2",
               "--runs", "6", "--json"])  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["feasible"] and out["verification"]["unstable"] == 0
    assert 'kind = "motor_dob"' in out["toml"]
    rc = main(["design", "auto", "--bn", "2.3", "--ts", "0.001", "--bn-range", "0.95",
               "--delay", "3", "--runs", "0"])  # fmt: skip
    assert rc == 1 and "NO DESIGN" in capsys.readouterr().out


def test_cli_identify_json_and_report(tmp_path, kim_data, capsys):
    kim_data.to_csv(tmp_path / "kim.csv")
    rc = main(["identify", str(tmp_path / "kim.csv"), "--model", "motor", "--json",
               "--report", str(tmp_path / "fit.html")])  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and set(out) >= {"estimates", "ci", "warnings"}
    assert abs(out["estimates"]["Bn"] - 2.3) < 0.03 * 2.3 and len(out["ci"]["Bn"]) == 2
    page = (tmp_path / "fit.html").read_text()
    assert page.count("data:image/png;base64") >= 2 and "coherence" in page


@pytest.mark.parametrize(
    "content, needle",
    [
        ("t,torque,theta\n0,0,0\n", "column 'u'"),
        ("t,u,theta\n" + "".join(f"{k * 1e-3},0,0\n" for k in range(5)), "at least 256"),
    ],
)
def test_cli_bad_input_one_line_exit_2(tmp_path, capsys, content, needle):
    p = tmp_path / "bad.csv"
    p.write_text(content)
    rep = tmp_path / "r.html"
    rc = main(["identify", str(p), "--model", "motor", "--report", str(rep)])
    err = capsys.readouterr().err
    assert rc == 2 and needle in err and err.count("\n") == 1
    assert not rep.exists()


def test_plan_writes_a_scenario_that_runs(tmp_path, capsys):
    from flexjoint.scenarios import load, run

    out = tmp_path / "plan"
    rc = main(["identify", "plan", "multisine", "--out", str(out), "--period", "2",
               "--periods", "2", "--amplitude", "5"])  # fmt: skip
    assert rc == 0 and (out / "signal.csv").exists()
    res = run(load(str(out / "scenario.toml")))
    assert not res.diverged and res.metrics["rig.theta_rms"] > 0
    rc = main(["identify", "plan", "plateaus", "--out", str(tmp_path / "p2"), "--levels", "2",
               "--v-min", "0.1", "--travel", "0", "--hold", "0.5", "--rig", "letien"])  # fmt: skip
    assert rc == 0
    assert not run(load(str(tmp_path / "p2" / "scenario.toml"))).diverged
    rc = main(["identify", "plan", "chirp", "--out", str(tmp_path / "p3"), "--f-max", "900"])
    assert rc == 2 and not (tmp_path / "p3").exists()


def test_viscous_motor_keeps_the_2_1_and_3_2_families():
    """Bn = 0.85, Dn = 0.35: the tau search stays below each family's own validity
    (2 Bn/Dn = 4.9 s, 3 Bn/Dn = 7.3 s) instead of reporting 'unstable for every tau'."""
    from flexjoint.design.qfilter import kim_tau_validity
    from flexjoint.identify.robust import design_auto

    assert kim_tau_validity("2-1", 0.85, 0.35) == pytest.approx(2 * 0.85 / 0.35)
    assert kim_tau_validity("3-2", 0.85, 0.35) == pytest.approx(3 * 0.85 / 0.35)
    assert kim_tau_validity("3-1", 0.85, 0.35) == float("inf")
    d = design_auto(0.85, 0.35, 0.001, B_interval=(0.8, 0.9), D_interval=(0.3, 0.4))
    for order in ("2-1", "3-2"):
        c = d.candidates[order]
        assert c["outcome"] == "feasible", c
        assert c["tau"] < c["tau_validity"]


def test_the_chosen_design_is_the_best_one_that_passes_its_verification(capsys):
    """At 250 Hz the widest band (order 1) fails its Monte Carlo: the next candidate
    that passes is returned, and the failure is reported."""
    from flexjoint.cli import main

    argv = ["design", "auto", "--bn", "2.3", "--dn", "0.01", "--ts", "0.004", "--runs", "6"]
    assert main(argv + ["--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["order"] != "1" and out["verification"]["passed"]
    assert out["candidates"]["1"]["verification"].startswith("verification failed:")
    assert out["candidates"][out["order"]]["verification"] == "passed"


def test_verification_runs_on_the_users_joint(capsys, monkeypatch):
    import flexjoint.identify.robust as robust
    from flexjoint.cli import main

    seen = []
    real = robust.verify_design

    def spy(design, runs=20, **kw):
        seen.append(kw)
        return real(design, runs=runs, **kw)

    monkeypatch.setattr(robust, "verify_design", spy)
    argv = ["design", "auto", "--bn", "2.3", "--dn", "0.01", "--ts", "0.001", "--runs", "4"]
    argv += ["--joint-k", "5000", "--link-inertia", "0.4", "--joint-d", "3"]
    assert main(argv) == 0
    assert seen and seen[0] == {"K": 5000.0, "J": 0.4, "D_joint": 3.0}
    assert main(argv[:-2] + ["--joint-d", "-1"]) == 2
    assert "--joint-d: got -1" in capsys.readouterr().err


def test_default_box_is_at_least_ten_percent_and_says_why(kim_data, tmp_path, capsys):
    from flexjoint.cli import main

    p = tmp_path / "kim.parquet"
    kim_data.to_parquet(p)
    assert main(["design", "auto", "--data", str(p), "--runs", "0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    lo, hi = out["box"]["B"]
    Bn = out["box"]["Bn"]
    assert lo <= 0.9 * Bn * (1 + 1e-12) and hi >= 1.1 * Bn * (1 - 1e-12)
    assert "+-10%" in out["box"]["why"] and "95 % interval" in out["box"]["why"]
