"""Link-side rigid-body models and the flexible-joint robot that combines them with drives
and friction.

Closed-form models (independent inertias, the inverted stick, the planar 2-link arm) and
any URDF robot through Pinocchio.  Each ``LinkModel`` is a frozen description; ``build()``
creates a fresh native instance (with its own workspace) for a simulation or a
model-based controller.
"""

from __future__ import annotations

import os
import re
import typing
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from flexjoint._util import ContentCache
from flexjoint.errors import (
    ParameterError,
    as_numbers,
    check_finite,
    check_nonnegative,
    check_positive,
)
from flexjoint.models._fields import check_fields, checked
from flexjoint.models.drive import Drive
from flexjoint.models.friction import Friction

PANDA_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))


class LinkModel:
    """Base class of link models: ``n`` joints, ``build()`` -> native model."""

    @property
    def n(self) -> int:  # pragma: no cover - abstract
        """Number of joints."""
        raise NotImplementedError

    def build(self):  # pragma: no cover - abstract
        raise NotImplementedError

    # Convenience wrappers around the native model (allocate: for design and tests).
    def gravity(self, q) -> np.ndarray:
        return np.asarray(self.build().gravity(np.asarray(q, float)))

    def mass_matrix(self, q) -> np.ndarray:
        return np.asarray(self.build().mass_matrix(np.asarray(q, float)))


@dataclass(frozen=True)
class InertiaLinks(LinkModel):
    """``n`` independent link inertias ``J`` [kg m^2] without gravity (1-DOF testbeds)."""

    J: tuple = (1.0,)

    def __post_init__(self):
        J = np.atleast_1d(as_numbers("robot.J", self.J, "one or more link inertias [kg m^2]"))
        if J.ndim != 1 or J.size == 0:
            raise ParameterError("robot.J", self.J, "one or more link inertias [kg m^2]")
        vals = tuple(check_positive(f"robot.J[{i}]", v, "kg m^2") for i, v in enumerate(J))
        object.__setattr__(self, "J", vals)

    @property
    def n(self) -> int:
        return len(self.J)

    def build(self):
        from flexjoint import _core

        return _core.make_inertia_link(np.asarray(self.J))


@dataclass(frozen=True)
class InvertedStick(LinkModel):
    """Inverted stick (Lee & Jung's one-wheel robot): ``I q'' - m g l sin(q) = tau``.

    ``inertia`` = M L^2 + I [kg m^2], ``mgl`` = M g L [Nm].  The paper's robot:
    ``InvertedStick.one_wheel()`` = 10.5 q'' - 58.5 sin q.
    """

    inertia: float = checked(check_positive, "kg m^2", default=10.5)
    mgl: float = checked(check_nonnegative, "Nm", default=58.5)

    def __post_init__(self):
        check_fields(self, "robot")

    @classmethod
    def one_wheel(cls) -> InvertedStick:
        return cls(10.5, 58.5)

    n = 1

    def build(self):
        from flexjoint import _core

        return _core.make_inverted_stick(self.inertia, self.mgl)


@dataclass(frozen=True)
class PlanarArm2(LinkModel):
    """Two-link arm in a vertical plane (closed form).

    ``q1`` is measured from the horizontal, ``q2`` relative to link 1; gravity ``g``
    [m/s^2] acts along -y.  Masses [kg], lengths and centre-of-mass distances [m],
    inertias about the centres of mass [kg m^2].
    """

    m1: float = checked(check_positive, "kg", default=1.0)
    m2: float = checked(check_positive, "kg", default=1.0)
    l1: float = checked(check_positive, "m", default=0.5)
    l2: float = checked(check_positive, "m", default=0.5)
    lc1: float = checked(check_nonnegative, "m", default=0.25)
    lc2: float = checked(check_nonnegative, "m", default=0.25)
    I1: float = checked(check_nonnegative, "kg m^2", default=0.02)
    I2: float = checked(check_nonnegative, "kg m^2", default=0.02)
    g: float = checked(check_nonnegative, "m/s^2", default=9.81)

    def __post_init__(self):
        check_fields(self, "robot")

    n = 2

    def build(self):
        from flexjoint import _core

        return _core.make_planar2(
            self.m1, self.m2, self.l1, self.l2, self.lc1, self.lc2, self.I1, self.I2, self.g
        )


def panda_urdf_path() -> Path:
    """Path of the Franka Panda URDF shipped by the ``example-robot-data`` wheel (looked
    up once per process; a path that is no longer a file is looked up again)."""
    global _PANDA_URDF
    if _PANDA_URDF is None or not _PANDA_URDF.is_file():
        _PANDA_URDF = _find_panda_urdf()
    return _PANDA_URDF


_PANDA_URDF: Path | None = None


def _find_panda_urdf() -> Path:
    import sysconfig

    candidates = [Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix"]
    try:
        import cmeel  # noqa: F401

        candidates.insert(0, Path(cmeel.__path__[0]).parent / "cmeel.prefix")
    except Exception:  # pragma: no cover
        pass
    for prefix in candidates:
        p = prefix / "share/example-robot-data/robots/panda_description/urdf/panda.urdf"
        if p.is_file():
            return p
    raise ParameterError("robot.urdf", "panda", "the example-robot-data wheel to be installed")


#: who computes a URDF robot's dynamics (UrdfRobot's ``dynamics``)
Dynamics = Literal["auto", "native", "pinocchio"]
DYNAMICS_BACKENDS: tuple[str, ...] = typing.get_args(Dynamics)


@dataclass(frozen=True)
class UrdfRobot(LinkModel):
    """Any URDF robot through Pinocchio; joints not listed are locked at zero.

    Parameters
    ----------
    path : URDF file
    joints : names of the kept 1-DOF joints, in kinematic order
    gravity : gravity vector in the world frame [m/s^2]
    dynamics : who computes forward and inverse dynamics, gravity and the computed-torque
        form M a + C v + g (the simulation's and the controllers' hot paths).
        ``"auto"`` (default): flexjoint's own recursive algorithms for revolute trees
        (forward dynamics 2.7x faster than Pinocchio's ABA on the Panda, equal to 1e-13),
        Pinocchio for anything else; ``"native"``: require the former; ``"pinocchio"``:
        always Pinocchio. Mass and Coriolis matrices always come from Pinocchio.
    """

    path: str
    joints: tuple
    gravity_vector: tuple = (0.0, 0.0, -9.81)
    dynamics: str = "auto"

    def __post_init__(self):
        path = os.fspath(self.path)
        if not os.path.isfile(path):
            raise ParameterError("robot.urdf", path, "an existing URDF file")
        object.__setattr__(self, "path", path)
        joints = tuple(self.joints)
        if not joints or not all(isinstance(j, str) for j in joints):
            raise ParameterError("robot.joints", self.joints, "a list of joint names")
        available = self.available_joints(path)
        for j in joints:
            if j not in available:
                raise ParameterError(
                    "robot.joints", j, f"a 1-DOF joint of {Path(path).name}: {', '.join(available)}"
                )
        object.__setattr__(self, "joints", joints)
        g = tuple(
            check_finite(f"robot.gravity[{i}]", v, "m/s^2")
            for i, v in enumerate(self.gravity_vector)
        )
        if len(g) != 3:
            raise ParameterError("robot.gravity", self.gravity_vector, "3 numbers [m/s^2]")
        object.__setattr__(self, "gravity_vector", g)
        if self.dynamics not in DYNAMICS_BACKENDS:
            raise ParameterError(
                "robot.dynamics", self.dynamics, " or ".join(repr(d) for d in DYNAMICS_BACKENDS)
            )

    @staticmethod
    def available_joints(path: str) -> list[str]:
        from flexjoint import _core

        path = os.fspath(path)
        key = _urdf_content(path)  # its own one-line error for a file that cannot be read
        try:
            names = _URDF_JOINTS.get(key, lambda: tuple(_core.urdf_joint_names(path)))
        except ValueError as e:
            raise ParameterError("robot.urdf", path, f"a URDF Pinocchio can parse ({e})") from None
        return list(names)

    @classmethod
    def panda(cls) -> UrdfRobot:
        """The Franka Panda's 7 arm joints (fingers locked), from example-robot-data."""
        return cls(str(panda_urdf_path()), PANDA_JOINTS)

    @property
    def n(self) -> int:
        return len(self.joints)

    def build(self):
        """A fresh native model: a copy (``clone()``, its own workspace) of the one parsed
        for this content of the URDF file, joints, gravity and backend (parsed once per
        process, :data:`_URDF_LINKS`: every run of a sweep builds the same robot)."""
        from flexjoint import _core

        key = (_urdf_content(self.path), self.joints, self.gravity_vector, self.dynamics)
        try:
            parsed = _URDF_LINKS.get(
                key,
                lambda: _core.make_urdf_link(
                    self.path, list(self.joints), np.asarray(self.gravity_vector), self.dynamics
                ),
            )
        except ValueError as e:
            if str(e).startswith("robot.dynamics"):
                raise ParameterError(
                    "robot.dynamics",
                    self.dynamics,
                    "'auto' or 'pinocchio': a kept joint is not revolute",
                ) from None
            # "robot.joints: joint 'NAME' DETAIL; expected WHAT" names one joint
            m = re.match(r"robot\.joints: joint '([^']+)' (.*); expected (.*)$", str(e))
            if m:
                name, detail, expected = m.groups()
                raise ParameterError(
                    "robot.joints", name, f"{expected}; '{name}' {detail}"
                ) from None
            raise ParameterError("robot.joints", list(self.joints), str(e)) from None
        return parsed.clone()


#: URDF models parsed by Pinocchio, by the content of what they are built from: the
#: native models (``UrdfRobot.build`` hands out clones) and the joint names of a file
_URDF_LINKS = ContentCache(16)
_URDF_JOINTS = ContentCache(16)


def _urdf_content(path: str) -> tuple[str, bytes]:
    """A URDF file's cache key: its path (meshes and includes are relative to it) and the
    BLAKE2b digest of its bytes, so that an edited file is parsed again."""
    import hashlib
    import stat

    try:
        h = hashlib.blake2b(digest_size=20)
        with open(path, "rb") as f:
            if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):  # a FIFO or device never ends
                raise ParameterError("robot.urdf", path, "a regular URDF file")
            for chunk in iter(lambda: f.read(1 << 20), b""):  # streamed: no file-sized buffer
                h.update(chunk)
        return path, h.digest()
    except OSError as e:  # gone or unreadable since the description was made
        raise ParameterError("robot.urdf", path, f"a readable URDF file ({e.strerror})") from None


def _per_joint(name: str, value, n: int, kind) -> tuple:
    if isinstance(value, kind):
        return (value,) * n
    try:
        items = tuple(value)
    except TypeError:
        raise ParameterError(name, value, f"a {kind.__name__} or {n} of them") from None
    if len(items) != n:
        raise ParameterError(name, f"{len(items)} entries", f"{n} (one per joint)")
    for i, it in enumerate(items):
        if not isinstance(it, kind):
            raise ParameterError(f"{name}[{i}]", it, f"a {kind.__name__}")
    return items


@dataclass(frozen=True)
class FlexibleJointRobot:
    """Links + one elastic drive and one friction model per joint.

    ``drives`` and ``friction`` take one object (used for every joint) or a sequence of
    ``n``.

    Examples
    --------
    >>> robot = FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4))
    >>> robot.n
    1
    """

    links: LinkModel
    drives: Sequence[Drive] | Drive = field(default_factory=lambda: Drive(1.0, 1000.0))
    friction: Sequence[Friction] | Friction = field(default_factory=Friction)

    def __post_init__(self):
        if not isinstance(self.links, LinkModel):
            raise ParameterError("robot.links", self.links, "a flexjoint LinkModel")
        n = self.links.n
        object.__setattr__(self, "drives", _per_joint("drives", self.drives, n, Drive))
        object.__setattr__(self, "friction", _per_joint("friction", self.friction, n, Friction))

    @property
    def n(self) -> int:
        return self.links.n
