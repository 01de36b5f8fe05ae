"""``flexjoint.design.analysis`` and ``flexjoint.design``: one namespace over the topic modules."""

import importlib
import subprocess
import sys

import pytest

import flexjoint.design as design
from flexjoint.design import analysis

TOPICS = (
    "responses",
    "noise",
    "robustness",
    "intervals",
    "bounds",
    "l2gain",
    "outer_loop",
    "sampled",
    "nyquist",
)


def test_analysis_reexports_every_topic_name_once():
    owners = {}
    for topic in TOPICS:
        mod = importlib.import_module(f"flexjoint.design.{topic}")
        for name in mod.__all__:
            assert name not in owners, f"{name} defined in {owners.get(name)} and {topic}"
            owners[name] = topic
            assert getattr(analysis, name) is getattr(mod, name)
    assert sorted(owners) == sorted(analysis.__all__)


@pytest.mark.parametrize("name", design.__all__)
def test_package_names_resolve(name):
    value = getattr(design, name)
    assert value is not None and name in dir(design)


def test_package_import_is_light():
    code = (
        "import sys, flexjoint.design as d; "
        "print('control' in sys.modules, 'scipy.signal' in sys.modules, d.KIM_ORDERS)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.split()[:2] == ["False", "False"]
