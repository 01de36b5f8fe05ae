"""Design once: Le-Tien's ``Kq = "auto"`` gain design is cached by the content of its
inputs (issue 19, item 3), so validation, building and every run of a sweep share it."""

import shutil

import numpy as np

import flexjoint.design.cascade_gains as cg
from flexjoint import scenarios
from flexjoint.models.robots import UrdfRobot


def _misses():
    info = cg.design_cache_info()
    return info["minimal_Kq"]["misses"], info["worst_case_link_inertia"]["misses"]


def test_minimal_Kq_is_computed_once_per_distinct_joint():
    cg._MINIMAL_KQ.clear()
    a = cg.minimal_Kq(0.6322, 7743.0, 0.3405, 5.0)
    b = cg.minimal_Kq(0.6322, 7743.0, 0.3405, 5.0)  # equal content, new call
    assert a == b
    assert cg.design_cache_info()["minimal_Kq"] == {"hits": 1, "misses": 1}
    c = cg.minimal_Kq(0.6322, 7743.0 * 1.01, 0.3405, 5.0)  # another stiffness: a new design
    assert c != a
    assert cg.design_cache_info()["minimal_Kq"]["misses"] == 2


def test_cached_value_is_the_computed_one():
    cg._MINIMAL_KQ.clear()
    args = (0.6322, 7743.0, 0.3405, 5.0, cg.default_poles(0.6322, 7743.0, 0.3405, 5.0), 1.5)
    assert cg.minimal_Kq(*args) == cg._minimal_Kq(*args)
    assert cg.minimal_Kq(*args) == cg._minimal_Kq(*args)


def test_scenario_design_is_shared_by_variants_validation_build_and_overrides():
    cg._MINIMAL_KQ.clear()
    cg._LINK_INERTIA.clear()
    sc = scenarios.load("letien-7dof")  # three Kq = "auto" variants, validated
    first = _misses()
    assert first == (7, 1)  # one design per joint of the one robot, one inertia sweep
    sc2 = sc.with_overrides({"robot.damping_ratio": 0.0})  # the nominal value again
    from flexjoint.scenarios import build

    for v in sc2.model.variants:
        build.controllers(sc2, v)
    assert _misses() == first


def test_a_changed_urdf_is_a_new_robot(tmp_path):
    cg._LINK_INERTIA.clear()
    src = UrdfRobot.panda()
    path = tmp_path / "panda.urdf"
    shutil.copy(src.path, path)
    robot = UrdfRobot(str(path), src.joints[:2])
    m1 = cg.worst_case_link_inertia(robot, samples=8)
    assert np.array_equal(cg.worst_case_link_inertia(robot, samples=8), m1)
    assert cg.design_cache_info()["worst_case_link_inertia"]["misses"] == 1
    text = path.read_text()
    # heavier second link: same path, new content
    i = text.index('<link name="panda_link2"')
    j = text.index("<mass value=", i)
    k = text.index('"', j + len("<mass value=") + 1)
    old = text[j + len('<mass value="') : k]
    path.write_text(text[: j + len('<mass value="')] + str(3 * float(old)) + text[k:])
    m2 = cg.worst_case_link_inertia(robot, samples=8)
    assert cg.design_cache_info()["worst_case_link_inertia"]["misses"] == 2
    assert not np.array_equal(m1, m2)
    m2[0] = -1.0  # a caller's copy: mutating it does not touch the cache
    assert cg.worst_case_link_inertia(robot, samples=8)[0] != -1.0


def test_design_cascade_places_each_joint_once_per_content():
    # the pole placement and Lyapunov check of design_cascade, per joint: a second design
    # of the same robot and gains (another scenario object, a sweep run) computes nothing
    from flexjoint.models import presets

    robot = presets.panda_fjr()
    cg._JOINT_DESIGN.clear()
    d1 = cg.design_cascade(robot, Kq="auto", Lambda=5.0)
    assert cg.design_cache_info()["joint_design"] == {"hits": 0, "misses": robot.n}
    d2 = cg.design_cascade(robot, Kq="auto", Lambda=5.0)
    assert cg.design_cache_info()["joint_design"] == {"hits": robot.n, "misses": robot.n}
    for g in cg.GAIN_NAMES:
        assert np.array_equal(getattr(d1, g), getattr(d2, g))
    assert d1.check.conditions == d2.check.conditions
    d2.check.conditions.clear()  # a caller's list: the cached conditions stay
    d3 = cg.design_cascade(robot, Kq="auto", Lambda=5.0)
    assert d3.check.conditions == d1.check.conditions
    # one joint's Lambda changed: that joint alone is designed again, with new gains
    lam = [5.0] * robot.n
    lam[2] = 6.0
    d4 = cg.design_cascade(robot, Kq="auto", Lambda=lam)
    assert cg.design_cache_info()["joint_design"]["misses"] == robot.n + 1
    assert d4.KP[2] != d1.KP[2] and d4.KP[0] == d1.KP[0]


def test_cached_joint_design_equals_the_direct_computation():
    cg._JOINT_DESIGN.clear()
    J, K, M, Kq, Lam = 0.6322, 7743.0, 0.3405, 5.0, 5.0
    P = cg.default_poles(J, K, M, Lam)
    g = cg.place_cascade_poles(J, K, M, Kq, Lam, **P)
    conds = cg.check_lyapunov(J, K, Kq, Lam, g, joint=0).conditions
    for _ in range(2):  # the miss and the hit
        assert cg._joint_design(J, K, M, Kq, Lam, P, 0) == (g, conds)
