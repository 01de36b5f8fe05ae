"""Every exportable block spec lowers itself: ``lower(robot)`` names the core's kernel and
gives one number per joint for fields of that kernel's parameter struct
(cpp/kernels/<kernel>.h), and the native block built from it (``build``) runs."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from flexjoint.models import Drive, FlexibleJointRobot, InertiaLinks
from flexjoint.sim.blocks import Lowered, MotorPD
from flexjoint.sim.controllers import (
    CascadeInner,
    GravityCompPD,
    InertiaReshaping,
    MotorPID,
    StateFeedback,
)

KERNELS = Path(__file__).resolve().parents[2] / "cpp" / "kernels"
ROBOT = FlexibleJointRobot(InertiaLinks((1.0, 0.7)), Drive(B=2.3, K=2e4))
PD = MotorPD(Kc=50.0, Kd=5.0, rate_hz=1000.0)


def _struct_fields(kernel: str) -> set:
    text = (KERNELS / f"{kernel}.h").read_text()
    body = re.search(r"typedef struct \{(.*?)\} " + kernel + ";", text, re.S)
    assert body, kernel
    return set(re.findall(r"\b(\w+);", re.sub(r"/\*.*?\*/", "", body.group(1), flags=re.S)))


@pytest.mark.parametrize(
    "spec",
    [
        PD,
        GravityCompPD(Kc=50.0, Kd=5.0, rate_hz=1000.0),
        InertiaReshaping(inner=PD, B_theta=0.6),
        MotorPID(KP=100.0, KI=10.0, KD=5.0, rate_hz=1000.0),
        CascadeInner(KI=10.0, rate_hz=1000.0),
        StateFeedback(rate_hz=1000.0),
    ],
    ids=lambda s: s.kind,
)
def test_spec_lowers_to_its_kernels_parameters(spec):
    low = spec.lower(ROBOT)
    assert isinstance(low, Lowered)
    assert set(low.params) <= _struct_fields(low.kernel), (low.kernel, set(low.params))
    assert all(len(v) == ROBOT.n and all(type(x) is float for x in v) for v in low.params.values())
    assert spec.build(ROBOT).n == ROBOT.n


def test_lowered_gains_are_the_specs_per_joint():
    low = MotorPD(Kc=[50.0, 40.0], Kd=5.0, track_velocity=True, rate_hz=500.0).lower(ROBOT)
    assert low.params == {"Kc": (50.0, 40.0), "Kd": (5.0, 5.0)}
    assert low.opts == {"track_velocity": True}
    cascade = CascadeInner(KI=10.0, rate_hz=1000.0, integrators=False).lower(ROBOT)
    assert cascade.params["KI"] == (0.0, 0.0) and cascade.params["J"] == (2.3, 2.3)
    assert cascade.opts["integrators"] is False and cascade.opts["hold"] == 1
