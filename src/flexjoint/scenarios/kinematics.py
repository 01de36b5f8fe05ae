"""Where a scenario's robot comes from (URDF paths) and its end-effector kinematics
(Pinocchio's Python bindings), for Cartesian metrics."""

from __future__ import annotations

import hashlib
import os
import threading
from collections import OrderedDict

import numpy as np

from flexjoint.errors import ParameterError
from flexjoint.models.robots import PANDA_JOINTS, panda_urdf_path

__all__ = ["urdf_path", "urdf_file", "ee_frame", "end_effector", "cartesian_error"]


def urdf_path(r, base_dir: str) -> str:
    """The URDF file of a ``kind = "urdf"`` robot table, relative to ``base_dir``."""
    return r.urdf if os.path.isabs(r.urdf) else os.path.join(base_dir, r.urdf)


def urdf_file(sc) -> str | None:
    """URDF path of the robot (for forward kinematics), or None for closed-form robots."""
    r = sc.model.robot
    if r.kind == "panda":
        return str(panda_urdf_path())
    if r.kind == "urdf":
        return urdf_path(r, sc.base_dir)
    return None


def ee_frame(sc) -> str | None:
    """The robot table's ``ee_frame`` (None: the model's last frame)."""
    return getattr(sc.model.robot, "ee_frame", None)


class _FK:
    """End-effector position of a URDF robot (Pinocchio Python bindings).

    One instance per file, joints and frame (:meth:`get`), shared by every run of the
    process, also by the threads of a sweep: the model is read only, and each thread
    computes in its own Pinocchio ``Data`` (the algorithms' scratch space)."""

    _cache: dict = {}
    _cache_lock = threading.Lock()

    def __init__(self, urdf: str, joints: tuple[str, ...], frame: str | None):
        import pinocchio as pin

        full = pin.buildModelFromUrdf(urdf)
        lock = [full.getJointId(nm) for nm in full.names[1:] if nm not in joints]
        model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
        self.pin = pin
        self.model = model
        self._data = threading.local()  # each thread's Data (see data)
        if frame is None:
            frame = model.frames[-1].name
        elif not model.existFrame(frame):
            raise ParameterError("robot.ee_frame", frame, f"a frame of {os.path.basename(urdf)}")
        self.frame = model.getFrameId(frame)
        self._positions: OrderedDict = OrderedDict()  # content of Q -> positions
        self._lock = threading.Lock()  # guards the memo
        order = [model.names[i] for i in range(1, model.njoints)]
        self.perm = [order.index(j) for j in joints]

    @property
    def data(self):
        """This thread's Pinocchio ``Data`` of the model (made on first use)."""
        d = getattr(self._data, "data", None)
        if d is None:
            d = self._data.data = self.model.createData()
        return d

    @classmethod
    def get(cls, urdf: str, joints: tuple[str, ...], frame: str | None) -> _FK:
        key = (urdf, joints, frame)
        with cls._cache_lock:  # (one parse of the file, whichever thread asks first)
            if key not in cls._cache:
                cls._cache[key] = cls(urdf, joints, frame)
            return cls._cache[key]

    def positions(self, Q: np.ndarray) -> np.ndarray:
        """End-effector positions (samples x 3) at the joint angles ``Q`` (samples x n).
        Kept for the last few distinct ``Q`` by content (the bytes of the array): the runs
        of a sweep share their reference trajectory, whose positions are computed once."""
        Q = np.ascontiguousarray(Q, dtype=float)
        key = (Q.shape, hashlib.blake2b(Q.tobytes(), digest_size=20).digest())
        with self._lock:
            hit = self._positions.get(key)
            if hit is not None:
                self._positions.move_to_end(key)
                return hit.copy()
        out = self._positions_of(Q)
        with self._lock:
            self._positions[key] = out.copy()
            while len(self._positions) > 8:
                self._positions.popitem(last=False)
        return out

    def _positions_of(self, Q: np.ndarray) -> np.ndarray:
        """The joint placements (``forwardKinematics``) and then the end-effector frame's
        alone (``updateFramePlacement``: the product ``framesForwardKinematics`` forms for
        every frame, so the same numbers bit for bit), each sample's configuration a row
        of one array (no per-sample scatter when the joints are in the model's order)."""
        pin, model, data, frame = self.pin, self.model, self.data, self.frame
        out = np.empty((Q.shape[0], 3))
        if self.perm == list(range(model.nq)):
            rows = Q
        else:
            rows = np.zeros((Q.shape[0], model.nq))
            rows[:, self.perm] = Q
        kinematics, placement = pin.forwardKinematics, pin.updateFramePlacement
        for i, q in enumerate(rows):
            kinematics(model, data, q)
            out[i] = placement(model, data, frame).translation
        return out


def end_effector(sc) -> _FK:
    """Forward kinematics of the scenario's URDF robot to ``robot.ee_frame`` (default:
    the model's last frame).  Raises ParameterError ``robot.ee_frame`` for a frame the
    URDF does not have."""
    r = sc.model.robot
    urdf = urdf_file(sc)
    if urdf is None:
        raise ParameterError(
            "robot.kind", r.kind, "a robot with a URDF (urdf or panda) for end-effector kinematics"
        )
    joints = PANDA_JOINTS if r.kind == "panda" else tuple(r.joints)
    return _FK.get(urdf, tuple(joints), ee_frame(sc))


def cartesian_error(res, sc) -> np.ndarray:
    """||p(q_d) - p(q)|| [m] of the end effector at every logged sample."""
    fk = end_effector(sc)
    return np.linalg.norm(fk.positions(res.q_d) - fk.positions(res.q), axis=1)
