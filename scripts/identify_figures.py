"""Make the figures of docs/identify.md (PNG files under docs/img/identify/).

    .venv/bin/python scripts/identify_figures.py

Every figure comes from a simulated rig with known truth (tests/identify helpers) and the
fit report's own plotting functions (flexjoint.identify.report).
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "identify"))

from fj_identify_helpers import kim_record, letien_record  # noqa: E402
from fj_motion_rig import generate  # noqa: E402

from flexjoint.identify import identify  # noqa: E402
from flexjoint.identify.data import MeasuredData  # noqa: E402
from flexjoint.identify.report import (  # noqa: E402
    bode_figure,
    motion_figures,
    presliding_figure,
    stribeck_figure,
    validation_figure,
)

OUT = ROOT / "docs" / "img" / "identify"


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    kim = identify(kim_record(), "motor")
    bode_figure(kim).savefig(OUT / "kim-bode.png", dpi=90)
    validation_figure(kim).savefig(OUT / "kim-validation.png", dpi=90)
    fr = identify(letien_record(2), "friction")
    stribeck_figure(fr).savefig(OUT / "letien2-stribeck.png", dpi=90)
    presliding_figure(fr).savefig(OUT / "letien2-presliding.png", dpi=90)
    # a robot's trajectory log (no plateaus, jittered stamps, a torque offset): the
    # independent generator of tests/identify/fj_motion_rig.py, fitted from its motion
    logs = [MeasuredData(t=g["t"], u=g["u"], theta=g["theta"]) for g in generate([7], 20.0)]
    mo = identify(logs[0], "friction", delay=1)
    (_c1, over_time), (_c2, over_v) = motion_figures(mo)
    over_time.savefig(OUT / "motion-time.png", dpi=90)
    over_v.savefig(OUT / "motion-velocity.png", dpi=90)
    for p in sorted(OUT.glob("*.png")):
        print(p.relative_to(ROOT))


if __name__ == "__main__":
    main()
