"""Typed schema of a scenario file (TOML), validated with pydantic 2.

Every table forbids unknown keys (``extra="forbid"``).  Numbers carry units in their
error messages; per-joint quantities accept a scalar (broadcast to every joint) or one
value a joint.  The format is documented in ``docs/scenarios.md``.

Structure::

    name, title, paper, description, duration [s], h [s], integrator, seed, log_every
    [robot]        kind = inertia | inverted_stick | planar2 | urdf | panda
    [drive]        B [kg m^2], K [Nm/rad], D [Nm s/rad], tau_max [Nm]
                   (not with robot.preset, which supplies the drives)
    [friction]     kind = none | viscous | coulomb | stribeck | lugre | letien
    [sensors]      encoder resolution / noise, JTS noise / bias, delay
    [[signals.<channel>]]   reference, external_torque_link, external_torque_motor, feedforward
    [[variants]]   name, label, [[variants.controllers]] (outer first, each a table of
                   a flexjoint.sim block description: kind + its keyword arguments)
    [[metrics]]    name, kind, series, window, joint, variants
    [[claims]]     id, text, published, metric, op, value | ref, ...
    [[plots]]      kind, title, series, variants, window
"""

from __future__ import annotations

import dataclasses
import math
import re
from typing import TYPE_CHECKING, Annotated, Any, Literal, Union, get_args

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    StrictBool,
    StrictStr,
    create_model,
)

from flexjoint.errors import (
    ParameterError,
    check_finite,
    check_int,
    check_nonnegative,
    check_positive,
    is_finite_number,
    is_number,
)
from flexjoint.models.robots import Dynamics, InvertedStick, PlanarArm2
from flexjoint.models.sensors import Sensors
from flexjoint.scenarios.metrics import MetricKind
from flexjoint.sim.experiment import MAX_SEED, MAX_STEPS

__all__ = ["ScenarioModel"]


# ---------------------------------------------------------------------------------------
# Scalar and per-joint number types with readable errors
# ---------------------------------------------------------------------------------------
def _u(unit: str) -> str:
    return f" [{unit}]" if unit else ""


def _number(v: Any) -> float:
    if not is_number(v):
        raise ValueError
    try:
        return float(v)
    except OverflowError:  # an integer beyond the float range
        raise ValueError from None


def _checker(kind: str, unit: str, allow_inf: bool = False):
    what = {
        "pos": "a positive number",
        "nonneg": "a non-negative number",
        "finite": "a finite number",
    }[kind]
    if allow_inf:
        what += " or inf"
    what += _u(unit)

    def check(v: Any) -> float:
        try:
            x = _number(v)
        except ValueError:
            raise ValueError(what) from None
        if math.isnan(x) or (math.isinf(x) and not (allow_inf and x > 0)):
            raise ValueError(what)
        if kind == "pos" and not x > 0:
            raise ValueError(what)
        if kind == "nonneg" and not x >= 0:
            raise ValueError(what)
        return x

    return check, what


#: a per-joint value of a table: one number for every joint, or one per joint
PerJoint = Union[float, list[float]]  # noqa: UP007  (pydantic evaluates it at run time)


def Num(kind: str, unit: str = "", allow_inf: bool = False) -> BeforeValidator:
    """Validator of a float, for ``Annotated[float, Num(...)]``: ``kind`` in pos /
    nonneg / finite."""
    check, _ = _checker(kind, unit, allow_inf)
    return BeforeValidator(check)


def Vec(kind: str, unit: str = "", allow_inf: bool = False) -> BeforeValidator:
    """Validator of a per-joint value, for ``Annotated[PerJoint, Vec(...)]``: a number or
    a non-empty list of numbers."""
    check, what = _checker(kind, unit, allow_inf)

    def vcheck(v: Any):
        if isinstance(v, (list, tuple)):
            if not v:
                raise ValueError(f"{what}, or a non-empty list of them (one per joint)")
            out = []
            for x in v:
                try:
                    out.append(check(x))
                except ValueError:
                    raise ValueError(
                        f"a list of {what.replace('a ', '', 1)}s (one per joint)"
                    ) from None
            return out
        try:
            return check(v)
        except ValueError:
            raise ValueError(f"{what}, or a list of them (one per joint)") from None

    return BeforeValidator(vcheck)


def _or_word(word: str, kind: str, unit: str):
    """BeforeValidator: the string ``word`` or a per-joint number / list (see :func:`Vec`)."""
    vcheck: Any = Vec(kind, unit).func

    def check(v: Any):
        if v == word:
            return v
        try:
            return vcheck(v)
        except ValueError as e:
            raise ValueError(f'{e}, or "{word}"') from None

    return check


def _int_checker(minimum: int, what: str, maximum: int | None = None) -> BeforeValidator:
    def check(v: Any) -> int:
        try:  # the one integer rule (numpy integers too, never a bool or a float)
            return check_int("", v, minimum, maximum)
        except ParameterError:
            raise ValueError(what) from None

    return BeforeValidator(check)


def _window(v: Any):
    if (
        not isinstance(v, (list, tuple))
        or len(v) != 2
        or not all(is_finite_number(x) for x in v)
        or not 0 <= v[0] < v[1]
    ):
        raise ValueError("a time window [t0, t1] with 0 <= t0 < t1 [s]")
    return (float(v[0]), float(v[1]))


def _joint_sel(v: Any):
    if v == "all":
        return "all"
    if isinstance(v, int) and not isinstance(v, bool) and v >= 0:
        return v
    if (
        isinstance(v, list)
        and v
        and all(isinstance(j, int) and not isinstance(j, bool) and j >= 0 for j in v)
    ):
        return list(v)
    raise ValueError('a joint index >= 0, a list of indices, or "all"')


def Pred(pred, what: str):
    """A BeforeValidator that accepts values satisfying ``pred`` and otherwise reports
    ``what`` as the expectation."""

    def check(v: Any) -> Any:
        if not pred(v):
            raise ValueError(what)
        return v

    return BeforeValidator(check)


def _is_num(x: Any) -> bool:
    return is_finite_number(x)


_SLUG = re.compile(r"^[a-z0-9][a-z0-9_-]*$")


def _slug(v: Any) -> str:
    if not isinstance(v, str) or not _SLUG.match(v):
        raise ValueError("a name of lower-case letters, digits, '-' and '_'")
    return v


Pos = Annotated[float, Num("pos")]
Slug = Annotated[str, BeforeValidator(_slug)]
Window = Annotated[tuple, BeforeValidator(_window)]
JointSel = Annotated[int | str | list, BeforeValidator(_joint_sel)]
#: a count the engine keeps in a C int (log_every, sensors.delay)
Count = Annotated[int, _int_checker(1, f"an integer in [1, {MAX_STEPS}]", MAX_STEPS)]
Delay = Annotated[int, _int_checker(0, f"an integer in [0, {MAX_STEPS}] [samples]", MAX_STEPS)]
#: the seed of the sensor-noise generator (64 bits)
Seed = Annotated[int, _int_checker(0, "an integer in [0, 2^64)", MAX_SEED)]


class _M(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


#: the table's rule of each check of :mod:`flexjoint.errors` a model's field declares
_RULES = {check_positive: "pos", check_nonnegative: "nonneg", check_finite: "finite"}


def declared(model: type, name: str, kind: Any = None, **after: Any) -> type[_M]:
    """The table of the frozen ``model``, from its fields' declarations
    (:func:`flexjoint.models._fields.checked`): each with its rule, unit and default (a
    ``bool`` field strict); ``kind``: the discriminator's literal type, first; ``after``:
    ``(type, default)`` of the table's own fields, last."""
    fields: dict[str, Any] = {} if kind is None else {"kind": (kind, ...)}
    for f in dataclasses.fields(model):
        check = f.metadata.get("check")
        if check is not None:
            typ: Any = Annotated[float, Num(_RULES[check], f.metadata["unit"])]
        elif f.type in ("bool", bool):
            typ = StrictBool
        else:  # (a model's field the tables cannot declare: a programming error)
            raise TypeError(f"{model.__name__}.{f.name}: no table rule for {f.type!r}")
        fields[f.name] = (typ, f.default)
    return create_model(name, __base__=_M, __doc__=model.__doc__, **fields, **after)


# ---------------------------------------------------------------------------------------
# Robot
# ---------------------------------------------------------------------------------------
class InertiaRobot(_M):
    """Independent link inertias, no gravity (1-DOF testbeds)."""

    kind: Literal["inertia"]
    J: Annotated[PerJoint, Vec("pos", "kg m^2")]


if TYPE_CHECKING:  # the tables below are made at run time; for mypy: any field

    class _Declared(_M):
        def __getattr__(self, name: str) -> Any: ...

    class StickRobot(_Declared):
        kind: Literal["inverted_stick"]

    class Planar2Robot(_Declared):
        kind: Literal["planar2"]

    class SensorsModel(_Declared): ...

else:
    #: Inverted stick ``inertia q'' - mgl sin q = tau`` (Lee & Jung)
    StickRobot = declared(InvertedStick, "StickRobot", kind=Literal["inverted_stick"])
    #: Two-link arm in a vertical plane
    Planar2Robot = declared(PlanarArm2, "Planar2Robot", kind=Literal["planar2"])


def _gravity(v: Any):
    if not isinstance(v, list) or len(v) != 3 or not all(is_finite_number(x) for x in v):
        raise ValueError("3 finite numbers [m/s^2]")
    return tuple(float(x) for x in v)


Gravity = Annotated[tuple, BeforeValidator(_gravity)]


class UrdfRobotModel(_M):
    """Any URDF robot (Pinocchio); ``urdf`` is relative to the scenario file."""

    kind: Literal["urdf"]
    urdf: StrictStr
    joints: list[StrictStr] = Field(min_length=1)
    gravity: Gravity = (0.0, 0.0, -9.81)
    ee_frame: StrictStr | None = None
    dynamics: Dynamics = "auto"


class PandaRobot(_M):
    """The Franka Panda's 7 arm joints from example-robot-data (fingers locked).

    ``preset = "panda_fjr"`` takes the elastic drives (B, K, D, tau_max) and the motor
    friction from :func:`flexjoint.models.presets.panda_fjr` (called with
    ``damping_ratio`` and ``torque_limits``); the scenario then has no ``[drive]`` table,
    and a ``[friction]`` table, if given, replaces the preset's friction.
    """

    kind: Literal["panda"]
    gravity: Gravity = (0.0, 0.0, -9.81)
    ee_frame: StrictStr = "panda_hand"
    preset: Literal["panda_fjr"] | None = None
    damping_ratio: Annotated[float, Num("nonneg", "-")] = 0.0
    torque_limits: StrictBool = True
    dynamics: Dynamics = "auto"


RobotModel = Annotated[
    InertiaRobot | StickRobot | Planar2Robot | UrdfRobotModel | PandaRobot,
    Field(discriminator="kind"),
]


# ---------------------------------------------------------------------------------------
# Drive, friction, sensors
# ---------------------------------------------------------------------------------------
class DriveModel(_M):
    B: Annotated[PerJoint, Vec("pos", "kg m^2")]
    K: Annotated[PerJoint, Vec("pos", "Nm/rad")]
    D: Annotated[PerJoint, Vec("nonneg", "Nm s/rad")] = 0.0
    tau_max: Annotated[PerJoint, Vec("pos", "Nm", allow_inf=True)] = math.inf


class FrictionModel(_M):
    """Motor-side friction; ``kind = "letien"`` takes the rows ``joints`` of Le-Tien Table II."""

    kind: Literal["none", "viscous", "coulomb", "stribeck", "lugre", "letien"] = "none"
    f_c: Annotated[PerJoint, Vec("nonneg", "Nm")] = 0.0
    f_s: Annotated[PerJoint, Vec("nonneg", "Nm")] | None = None
    v_s: Annotated[PerJoint, Vec("pos", "rad/s")] = 0.01
    f_v: Annotated[PerJoint, Vec("nonneg", "Nm s/rad")] = 0.0
    f_l: Annotated[PerJoint, Vec("nonneg", "-")] = 0.0
    sigma0: Annotated[PerJoint, Vec("nonneg", "Nm/rad")] = 0.0
    sigma1: Annotated[PerJoint, Vec("nonneg", "Nm s/rad")] = 0.0
    v_eps: Annotated[PerJoint, Vec("pos", "rad/s")] = 1e-3
    joints: (
        Annotated[
            list,
            Pred(
                lambda v: (
                    isinstance(v, list)
                    and v
                    and all(
                        isinstance(j, int) and not isinstance(j, bool) and 1 <= j <= 7 for j in v
                    )
                ),
                "a list of Le-Tien Table II rows 1..7 (one per joint)",
            ),
        ]
        | None
    ) = None
    f_s_over_f_c: Annotated[float, Num("pos", "-")] = 1.0
    scale: Annotated[float, Num("nonneg", "-")] = 1.0


if not TYPE_CHECKING:
    #: the sensors of every joint, and the bus's delay [sensor samples]
    SensorsModel = declared(Sensors, "SensorsModel", delay=(Delay, 0))


# ---------------------------------------------------------------------------------------
# Signals: lists of terms, summed per joint
# ---------------------------------------------------------------------------------------
NumOrList = Annotated[
    float | list,
    Pred(
        lambda v: _is_num(v) or (isinstance(v, list) and v and all(_is_num(x) for x in v)),
        "a finite number or a list of them (one per joint listed)",
    ),
]


def per_joint_fields(term: type[BaseModel]) -> tuple[str, ...]:
    """The fields of a kind of term typed :data:`NumOrList`: a number, or one per joint
    listed in its ``joint``."""
    (check,) = get_args(NumOrList)[1:]
    return tuple(k for k, f in term.model_fields.items() if check in f.metadata)


class _Term(_M):
    joint: JointSel = "all"


class ConstantTerm(_Term):
    kind: Literal["constant"]
    value: NumOrList


class StepTerm(_Term):
    kind: Literal["step"]
    amplitude: NumOrList
    t0: Annotated[float, Num("nonneg", "s")] = 0.0


class PulseTerm(_Term):
    kind: Literal["pulse"]
    amplitude: NumOrList
    t_on: Annotated[float, Num("nonneg", "s")]
    t_off: Annotated[float, Num("pos", "s")]
    ramp: Annotated[float, Num("nonneg", "s")] = 0.0


class SineTerm(_Term):
    kind: Literal["sine"]
    amplitude: NumOrList
    freq_hz: Annotated[float, Num("pos", "Hz")]
    phase: Annotated[float, Num("finite", "rad")] = 0.0
    offset: NumOrList = 0.0
    t0: Annotated[float, Num("nonneg", "s")] = 0.0


class QuinticTerm(_Term):
    kind: Literal["quintic"]
    t0: Annotated[float, Num("nonneg", "s")]
    t1: Annotated[float, Num("pos", "s")]
    y0: NumOrList = 0.0
    y1: NumOrList = 1.0


class RampTerm(_Term):
    kind: Literal["ramp"]
    slope: NumOrList
    t0: Annotated[float, Num("nonneg", "s")] = 0.0


class TableTerm(_Term):
    kind: Literal["table"]
    t: list[Annotated[float, Num("finite", "s")]] = Field(min_length=2)
    y: list[Annotated[float, Num("finite")]] = Field(min_length=2)


SignalTerm = Annotated[
    ConstantTerm | StepTerm | PulseTerm | SineTerm | QuinticTerm | RampTerm | TableTerm,
    Field(discriminator="kind"),
]


class SignalsModel(_M):
    reference: list[SignalTerm] = []
    external_torque_link: list[SignalTerm] = []
    external_torque_motor: list[SignalTerm] = []
    feedforward: list[SignalTerm] = []


# ---------------------------------------------------------------------------------------
# Controllers: the block descriptions of flexjoint.sim own their tables' keys and rules
# (flexjoint.sim.blocks.from_table); the schema only checks that each is a table.
# ---------------------------------------------------------------------------------------
ControllerTable = Annotated[
    dict,
    Pred(lambda v: isinstance(v, dict), 'a controller table (kind = "motor_pd", "motor_dob", ...)'),
]


# ---------------------------------------------------------------------------------------
# Variants, metrics, claims, plots
# ---------------------------------------------------------------------------------------
class VariantModel(_M):
    name: Slug
    label: StrictStr = ""
    controllers: list[ControllerTable] = Field(min_length=1)
    signals: SignalsModel | None = None
    sensors: SensorsModel | None = None
    seed: Seed | None = None


class MetricModel(_M):
    """One metric, computed for each listed variant and named ``<variant>.<name>``."""

    name: Slug
    kind: MetricKind
    #: None: ``u`` for ``effort_noise``, ``q`` for the other kinds
    series: StrictStr | None = None
    window: Window | None = None
    joint: JointSel = 0
    variants: list[Slug] | None = None
    load: StrictStr = "tau_ext_link"
    detrend_s: Annotated[float, Num("pos", "s")] = 0.5
    unit: StrictStr = ""
    description: StrictStr = ""


class ClaimModel(_M):
    """A published claim as a numeric criterion ``metric op value`` (or ``op factor * ref``)."""

    id: Slug
    text: StrictStr
    published: StrictStr = ""
    metric: StrictStr
    op: Literal["<", "<=", ">", ">=", "within", "between"]
    value: Annotated[float, Num("finite")] | None = None
    ref: StrictStr | None = None
    factor: Annotated[float, Num("finite")] = 1.0
    rel_tol: Annotated[float, Num("pos")] | None = None
    abs_tol: Annotated[float, Num("pos")] | None = None
    lo: Annotated[float, Num("finite")] | None = None
    hi: Annotated[float, Num("finite")] | None = None
    note: StrictStr = ""


class PlotModel(_M):
    kind: Literal["time", "bode", "cartesian_error"] = "time"
    title: StrictStr = ""
    series: list[StrictStr] = []
    variants: list[Slug] | None = None
    window: Window | None = None
    joint: JointSel = 0
    ylabel: StrictStr = ""


#: ``theta0``: motor angles [rad] per joint, or "static": theta0 = q0 + K^-1 g(q0), the
#: motors at the static deflection that holds the links at q0 against gravity.
ThetaInit = Annotated[str | float | list, BeforeValidator(_or_word("static", "finite", "rad"))]


class ScenarioModel(_M):
    name: Slug
    title: StrictStr
    paper: StrictStr = ""
    description: StrictStr = ""
    duration: Annotated[float, Num("pos", "s")]
    h: Annotated[float, Num("pos", "s")] = 1e-4
    integrator: Literal["rk4", "semi_implicit"] = "rk4"
    seed: Seed = 0
    log_every: Count = 1
    state_bound: Annotated[float, Num("pos")] = 1e6
    q0: Annotated[PerJoint, Vec("finite", "rad")] | None = None
    theta0: ThetaInit | None = None
    robot: RobotModel
    drive: DriveModel | None = None
    friction: FrictionModel = FrictionModel()
    sensors: SensorsModel = SensorsModel()
    signals: SignalsModel = SignalsModel()
    variants: list[VariantModel] = Field(min_length=1)
    metrics: list[MetricModel] = []
    claims: list[ClaimModel] = []
    plots: list[PlotModel] = []
