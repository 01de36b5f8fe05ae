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


def test_threads_sharing_one_model_get_their_own_positions():
    # a sweep on threads shares the _FK of a URDF between its runs: each thread's
    # kinematics must not see another's configuration (Pinocchio's Data is scratch space)
    import sys
    import threading

    fk = _fk()
    rng = np.random.default_rng(11)
    Qs = [rng.uniform(-1.0, 1.0, (400, 7)) for _ in range(4)]
    expected = [_fk()._positions_of(Q) for Q in Qs]
    got: dict[int, list] = {k: [] for k in range(len(Qs))}
    start = threading.Barrier(len(Qs))

    def work(k: int) -> None:
        start.wait()
        for _ in range(3):
            got[k].append(fk._positions_of(Qs[k]))

    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # switch threads as often as possible
    try:
        threads = [threading.Thread(target=work, args=(k,)) for k in range(len(Qs))]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(old)
    for k, runs in got.items():
        for p in runs:
            assert np.array_equal(p, expected[k])


def test_one_model_per_file_and_frame_also_across_threads(monkeypatch):
    import threading
    import time

    real = _FK.__init__

    def slow(self, *args):  # a parse long enough for every thread to ask meanwhile
        time.sleep(0.05)
        real(self, *args)

    monkeypatch.setattr(_FK, "__init__", slow)
    monkeypatch.setattr(_FK, "_cache", {})
    made = []
    start = threading.Barrier(4)

    def work() -> None:
        start.wait()
        made.append(_FK.get(str(panda_urdf_path()), tuple(PANDA_JOINTS), None))

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len({id(m) for m in made}) == 1
