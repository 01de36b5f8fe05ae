"""Malformed scenario files: exit status 2 and one line on stderr naming the file, the
field and what was expected; no traceback.  Through the CLI, in subprocesses."""

import os
import subprocess
import sys

import pytest

# the console script next to this interpreter (not `from conftest import ...`: with
# several test folders collected together, `conftest` may be another folder's)
FLEXJOINT = os.path.join(os.path.dirname(sys.executable), "flexjoint")

BASE = """name = "bad"
title = "a malformed scenario"
duration = 1.0
h = 1e-4
[robot]
kind = "inertia"
J = [1.0]
[drive]
B = 2.3
K = 2e4
[friction]
kind = "lugre"
f_c = 1.0
sigma0 = 1000.0
[[signals.external_torque_link]]
kind = "pulse"
amplitude = 1.0
t_on = 0.1
t_off = 0.5
[[variants]]
name = "pd"
[[variants.controllers]]
kind = "motor_pd"
Kc = 50.0
Kd = 5.0
rate_hz = 500.0
[[metrics]]
name = "err"
kind = "rms"
series = "q - q_d"
[[claims]]
id = "c"
text = "t"
metric = "pd.err"
op = "<"
value = 1.0
"""


def sub(old, new):
    assert old in BASE, old
    return BASE.replace(old, new, 1)


def add(text):
    return BASE + text


DOB = """[[variants]]
name = "dob"
[[variants.controllers]]
kind = "motor_dob"
tau = 0.01
Bn = 2.3
[variants.controllers.inner]
kind = "motor_pd"
rate_hz = 500.0
"""

LETIEN = """[[variants]]
name = "c4"
[[variants.controllers]]
kind = "letien"
number = 4
inner_rate_hz = 2000.0
"""
PANDA = '[robot]\nkind = "panda"\npreset = "panda_fjr"'
INERTIA = '[robot]\nkind = "inertia"\nJ = [1.0]'

CASES = {
    # unknown keys
    "unknown-top": (
        add('colour = "red"\n')
        .replace('colour = "red"\n', "")
        .replace('name = "bad"', 'name = "bad"\ncolour = "red"'),
        "colour",
    ),
    "unknown-drive": (sub("K = 2e4", "K = 2e4\nstiff = 1.0"), "drive.stiff"),
    "unknown-controller-key": (
        sub("Kd = 5.0", "Kd = 5.0\nKi = 1.0"),
        "variants.0.controllers.0.Ki",
    ),
    "unknown-friction-key": (sub("f_c = 1.0", "f_c = 1.0\nmu = 0.3"), "friction.mu"),
    "unknown-signal-key": (
        sub("t_off = 0.5", "t_off = 0.5\nwidth = 2"),
        "signals.external_torque_link.0.width",
    ),
    "unknown-robot-key": (sub("J = [1.0]", "J = [1.0]\nmass = 3.0"), "robot.mass"),
    # wrong types
    "duration-string": (sub("duration = 1.0", 'duration = "long"'), "duration"),
    "J-string": (sub("J = [1.0]", 'J = "one"'), "robot.J"),
    "Kc-bool": (sub("Kc = 50.0", "Kc = true"), "variants.0.controllers.0.Kc"),
    "variants-table": (
        sub('[[variants]]\nname = "pd"', '[variants]\nname = "pd"').replace(
            "[[variants.controllers]]", "[[variants.controllers]]"
        ),
        "variants",
    ),
    "seed-float": (sub("h = 1e-4", "h = 1e-4\nseed = 1.5"), "seed"),
    "exact-velocity-string": (add('[sensors]\nexact_velocity = "yes"\n'), "sensors.exact_velocity"),
    "toml-syntax": (BASE + "this is = = not toml\n", "(syntax)"),
    # missing required fields
    "missing-duration": (sub("duration = 1.0\n", ""), "duration"),
    "missing-robot": (sub('[robot]\nkind = "inertia"\nJ = [1.0]\n', ""), "robot"),
    "missing-drive-B": (sub("B = 2.3\n", ""), "drive.B"),
    "missing-variants": (BASE[: BASE.index("[[variants]]")], "variants"),
    "missing-pulse-t_on": (sub("t_on = 0.1\n", ""), "signals.external_torque_link.0.t_on"),
    "missing-kind": (sub('[robot]\nkind = "inertia"', "[robot]"), "robot.kind"),
    # negative or zero physical quantities
    "negative-B": (sub("B = 2.3", "B = -2.3"), "drive.B"),
    "zero-K": (sub("K = 2e4", "K = 0.0"), "drive.K"),
    "negative-J": (sub("J = [1.0]", "J = [-1.0]"), "robot.J"),
    "zero-duration": (sub("duration = 1.0", "duration = 0.0"), "duration"),
    "negative-h": (sub("h = 1e-4", "h = -1e-4"), "h"),
    "negative-friction": (sub("f_c = 1.0", "f_c = -1.0"), "friction.f_c"),
    "zero-sigma0-lugre": (sub("sigma0 = 1000.0", "sigma0 = 0.0"), "friction.sigma0"),
    "f_s-below-f_c": (sub("f_c = 1.0", "f_c = 1.0\nf_s = 0.5"), "friction.f_s"),
    "negative-rate": (
        sub("rate_hz = 500.0", "rate_hz = -500.0"),
        "variants.0.controllers.0.rate_hz",
    ),
    "negative-gain": (sub("Kc = 50.0", "Kc = -50.0"), "variants.0.controllers.0.Kc"),
    "zero-tau": (add(DOB.replace("tau = 0.01", "tau = 0.0")), "variants.1.controllers.0.tau"),
    "nan-B": (sub("B = 2.3", "B = nan"), "drive.B"),
    # unknown names
    "unknown-robot": (sub('kind = "inertia"', 'kind = "scara"'), "robot.kind"),
    "unknown-controller": (
        sub('kind = "motor_pd"', 'kind = "fuzzy"'),
        "variants.0.controllers.0.kind",
    ),
    "unknown-friction": (sub('kind = "lugre"', 'kind = "dahl"'), "friction.kind"),
    "unknown-dob-order": (
        add(DOB.replace("tau = 0.01", 'tau = 0.01\norder = "4-2"')),
        "variants.1.controllers.0.order",
    ),
    "unknown-metric-variant": (
        sub('series = "q - q_d"', 'series = "q - q_d"\nvariants = ["nope"]'),
        "metrics.0.variants",
    ),
    "unknown-claim-metric": (sub('metric = "pd.err"', 'metric = "pd.error"'), "claims.0.metric"),
    "unknown-series": (sub('series = "q - q_d"', 'series = "q * 2"'), "metrics.0.series"),
    # inconsistent rates / sizes / times
    "rate-not-multiple": (
        sub("rate_hz = 500.0", "rate_hz = 300.0"),
        "variants.0.controllers.0.rate_hz",
    ),
    "dob-inner-rate": (
        add(DOB.replace('kind = "motor_dob"', 'kind = "motor_dob"\nrate_hz = 1000.0')),
        "variants.1.controllers.0.rate_hz",
    ),
    "tau-below-period": (
        add(DOB.replace("tau = 0.01", "tau = 0.001")),
        "variants.1.controllers.0.tau",
    ),
    "drive-length": (sub("B = 2.3", "B = [2.3, 2.3]"), "drive.B"),
    "pulse-off-before-on": (
        sub("t_off = 0.5", "t_off = 0.05"),
        "signals.external_torque_link.0.t_off",
    ),
    "window-outside": (
        sub('series = "q - q_d"', 'series = "q - q_d"\nwindow = [0.5, 5.0]'),
        "metrics.0.window",
    ),
    "signal-joint": (
        sub("t_off = 0.5", "t_off = 0.5\njoint = 3"),
        "signals.external_torque_link.0.joint",
    ),
    "duplicate-variant": (
        add(BASE[BASE.index("[[variants]]") : BASE.index("[[metrics]]")]),
        "variants.1.name",
    ),
    # files
    # presets, initial deflection, outer-loop gains (in-process only, see SUBPROCESS)
    "preset-with-drive": (sub(INERTIA, PANDA), "drive"),
    "preset-unknown": (
        sub(INERTIA, PANDA.replace("panda_fjr", "lwr4")).replace("[drive]\nB = 2.3\nK = 2e4\n", ""),
        "robot.preset",
    ),
    "preset-negative-damping": (
        sub(INERTIA, PANDA + "\ndamping_ratio = -0.1").replace("[drive]\nB = 2.3\nK = 2e4\n", ""),
        "robot.damping_ratio",
    ),
    "damping-without-preset": (
        sub(INERTIA, '[robot]\nkind = "panda"\ndamping_ratio = 0.1'),
        "robot.damping_ratio",
    ),
    "missing-drive-table": (sub("[drive]\nB = 2.3\nK = 2e4\n", ""), "drive"),
    "theta0-word": (sub("h = 1e-4", 'h = 1e-4\ntheta0 = "hot"'), "theta0"),
    "theta0-length": (sub("h = 1e-4", "h = 1e-4\ntheta0 = [0.0, 0.1]"), "theta0"),
    "Kq-word": (add(LETIEN + 'Kq = "fast"\n'), "variants.1.controllers.0.Kq"),
    "Kq-negative": (add(LETIEN + "Kq = -1.0\n"), "variants.1.controllers.0.Kq"),
    "lugre-params-unknown": (
        add(LETIEN + 'lugre_scale = 0.7\nlugre_scale_params = ["mu"]\n'),
        "variants.1.controllers.0.lugre_scale_params",
    ),
    "lugre-params-without-scale": (
        add(LETIEN + 'lugre_scale_params = ["f_c"]\n'),
        "variants.1.controllers.0.lugre_scale_params",
    ),
    "urdf-missing": (
        sub(
            '[robot]\nkind = "inertia"\nJ = [1.0]',
            '[robot]\nkind = "urdf"\nurdf = "nowhere/robot.urdf"\njoints = ["j1"]',
        ),
        "robot.urdf",
    ),
    "dynamics-unknown": (
        sub(INERTIA, PANDA + '\ndynamics = "fast"').replace("[drive]\nB = 2.3\nK = 2e4\n", ""),
        "robot.dynamics",
    ),
}


# Every case runs in-process through flexjoint.cli.main (fast); the first 30 also as a
# real `flexjoint run` subprocess (each costs ~2 s of interpreter start-up and imports).
SUBPROCESS = list(CASES)[:30]


def _cli(path, tmp_path):
    return [FLEXJOINT, "run", str(path), "--out", str(tmp_path / "out")]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    out = {}
    for name, (text, _) in CASES.items():
        p = d / f"{name}.toml"
        p.write_text(text)
        out[name] = p
    return d, out


@pytest.fixture(scope="module")
def results(files):
    from concurrent.futures import ThreadPoolExecutor

    d, paths = files

    def one(name):
        r = subprocess.run(_cli(paths[name], d), capture_output=True, text=True, timeout=120)
        return name, (paths[name], r.returncode, r.stdout, r.stderr)

    with ThreadPoolExecutor(max_workers=2) as ex:
        return dict(ex.map(one, SUBPROCESS))


def _check(name, path, rc, se):
    field = CASES[name][1]
    assert rc == 2, (rc, se)
    lines = se.strip().splitlines()
    assert len(lines) == 1, se
    line = lines[0]
    assert "Traceback" not in se
    assert path.name in line, line
    assert f": {field}:" in line, (field, line)
    assert "expected" in line, line


def test_at_least_30_cases():
    assert len(CASES) >= 30 and len(SUBPROCESS) >= 30


@pytest.mark.parametrize("name", SUBPROCESS)
def test_bad_file_subprocess(name, results):
    path, rc, so, se = results[name]
    _check(name, path, rc, se)
    assert not (path.parent / "out").exists()


@pytest.mark.parametrize("name", list(CASES))
def test_bad_file_in_process(name, files, capsys):
    from flexjoint.cli import main

    d, paths = files
    rc = main(_cli(paths[name], d)[1:])
    _check(name, paths[name], rc, capsys.readouterr().err)


def test_missing_file_and_unknown_name(tmp_path):
    r = subprocess.run(
        [FLEXJOINT, "run", str(tmp_path / "nothere.toml")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert (
        r.returncode == 2 and "nothere.toml" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    )
    r = subprocess.run(
        [FLEXJOINT, "reproduce", "no-such-scenario", "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and "no-such-scenario" in r.stderr
    assert not (tmp_path / "o").exists()
