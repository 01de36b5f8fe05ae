"""End-effector kinematics of the Cartesian metrics: positions kept by the content of the
joint angles (a sweep's runs share their reference trajectory)."""

import numpy as np

from flexjoint.models.robots import PANDA_JOINTS, panda_urdf_path
from flexjoint.scenarios.kinematics import _FK


def _fk() -> _FK:
    return _FK(str(panda_urdf_path()), tuple(PANDA_JOINTS), None)


def test_positions_are_computed_once_per_content_and_equal_the_direct_ones():
    fk = _fk()
    rng = np.random.default_rng(3)
    Q = rng.uniform(-1.0, 1.0, (20, 7))
    calls = []
    direct = fk._positions_of

    def counted(q):
        calls.append(1)
        return direct(q)

    fk._positions_of = counted
    p1 = fk.positions(Q)
    p2 = fk.positions(Q.copy())  # another array, the same numbers
    assert len(calls) == 1
    assert np.array_equal(p1, p2) and np.array_equal(p1, direct(Q))
    p2[:] = 0.0  # a caller's copy: the kept positions stay
    assert np.array_equal(fk.positions(Q), p1)
    Q2 = Q.copy()
    Q2[5, 3] = np.nextafter(Q2[5, 3], 2.0)  # one ulp in one sample: new content
    p3 = fk.positions(Q2)
    assert len(calls) == 2
    assert np.array_equal(p3, direct(Q2))
    assert not np.array_equal(p3[5], p1[5])


def test_the_memo_is_bounded():
    fk = _fk()
    for k in range(20):
        fk.positions(np.full((2, 7), 0.01 * k))
    assert len(fk._positions) <= 8


def _every_frame(fk: _FK, Q: np.ndarray) -> np.ndarray:
    """The positions as Pinocchio's ``framesForwardKinematics`` (every frame) gives them."""
    out = np.empty((Q.shape[0], 3))
    qv = np.zeros(fk.model.nq)
    for i in range(Q.shape[0]):
        qv[fk.perm] = Q[i]
        fk.pin.framesForwardKinematics(fk.model, fk.data, qv)
        out[i] = fk.data.oMf[fk.frame].translation
    return out


def test_positions_equal_every_frame_kinematics_bit_for_bit():
    # the end-effector frame alone is the same product as in the all-frames update
    rng = np.random.default_rng(11)
    cases = (
        (tuple(PANDA_JOINTS), None),
        (tuple(PANDA_JOINTS[:4]), "panda_link4"),  # joints 5-7 locked
        (tuple(reversed(PANDA_JOINTS[:4])), "panda_link4"),  # angles in another order
    )
    for joints, frame in cases:
        fk = _FK(str(panda_urdf_path()), joints, frame)
        Q = rng.uniform(-3.0, 3.0, (500, len(joints)))
        assert np.array_equal(fk._positions_of(Q), _every_frame(fk, Q))
