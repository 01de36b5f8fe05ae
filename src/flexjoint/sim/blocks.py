"""Python descriptions of the controller blocks run by the native engine.

A block description is frozen, typed and keyword-only: gains and a rate.  It is the one
owner of its parameters: their names, types, defaults and rules.  The Python API and a
scenario file's controller table (``kind = "motor_pd"`` ...) go through the same
constructor, so both accept and reject exactly the same inputs with the same message
(:func:`from_table` turns a table into a description).  ``build(robot)`` creates the
native block (fresh state) for one simulation.  Controllers of the papers live in
:mod:`flexjoint.sim.controllers`; this module has the engine's basic blocks.

Rules read from the field types, for every description:

* a field typed ``Literal[...]`` takes one of its values (from the shared constants of
  the design layer, e.g. :data:`flexjoint.design.qfilter.KIM_ORDERS`);
* a field typed ``bool`` takes ``True`` or ``False`` (not 0/1);
* a field typed ``float`` (or ``float | None``) takes a number, ``int`` an integer: never
  a string (``"5"``) nor a bool (numpy scalars are numbers);
* a field whose ``metadata`` says ``table=False`` holds a Python object (a model, a
  transfer function, a callback) and has no key in a scenario table.
"""

from __future__ import annotations

import dataclasses
import math
import os
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from flexjoint.errors import (
    ParameterError,
    as_numbers,
    check_choice,
    check_positive,
    check_vector,
    did_you_mean,
    is_number,
)

__all__ = [
    "CompiledController",
    "NATIVE_OPT_IN",
    "compiled_in",
    "native_refusal",
    "replace_compiled",
    "with_native",
    "ControllerSpec",
    "BlockSpec",
    "OpenLoop",
    "MotorPD",
    "PythonController",
    "BLOCK_KINDS",
    "from_table",
    "table_keys",
    "gains",
    "check_gain_signs",
    "period_steps",
    "OBJECT",
]

#: TOML ``kind`` -> description class (filled as the classes are defined)
BLOCK_KINDS: dict[str, type] = {}

#: ``field(metadata=OBJECT)``: a Python object, not a key of a scenario table
OBJECT = {"table": False}
_HINTS: dict[type, dict] = {}


def period_steps(rate_hz: float, h: float, name: str) -> int:
    """Number of physics steps per tick of a block at ``rate_hz`` [Hz] with the physics
    step ``h`` [s]; raises :class:`ParameterError` ``<name>.rate_hz`` unless it is a
    whole number (the one rate rule of the engine, used by ``simulate`` and scenarios)."""
    tick = rate_hz * h
    steps = 1.0 / tick if tick > 0 else math.inf
    if not steps <= 2**31 - 1:  # the engine counts steps in a C int
        raise ParameterError(
            f"{name}.rate_hz",
            rate_hz,
            f"a rate whose period is at most 2^31-1 physics steps h = {h:g} s",
        )
    k = int(round(steps))
    if k < 1 or abs(steps - k) > 1e-6 * max(1.0, steps):
        raise ParameterError(
            f"{name}.rate_hz",
            rate_hz,
            f"a rate whose period is an integer multiple of the physics step h = {h:g} s "
            f"(e.g. {1.0 / (h * max(1, k)):g} Hz)",
        )
    return k


class ControllerSpec:
    """Base class of a controller description: one block, or a factory of several
    (e.g. :class:`flexjoint.sim.controllers.LetienController`).

    ``kind`` is its name in scenario files; ``blocks(robot)`` the block descriptions it
    stands for, outer loop first.
    """

    kind: ClassVar[str] = ""
    name: str

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        kind = cls.__dict__.get("kind")
        if kind:
            BLOCK_KINDS[kind] = cls

    def blocks(self, robot) -> list:
        """The block descriptions this controller stands for, outer loop first."""
        return [self]

    # -- the scenario-table form ------------------------------------------------------
    def to_table(self) -> dict[str, Any]:
        """The scenario-table form of this description: ``{"kind": ..., <field>: ...}``,
        plain data (numbers, strings, booleans, lists, tables) that TOML holds and
        :func:`from_table` turns back into an equal description.

        Every table key (:func:`table_keys`) is written, except a field that is None by
        default and is None (the table then leaves it out).  A nested description
        (``inner``, ``outer``) becomes a nested table, numpy arrays and tuples lists,
        numpy scalars Python numbers.  ``name`` is not part of a table, nor is a
        compiled controller's run-time opt-in ``allow_native`` (a scenario run gets it
        from ``--allow-native``); any other Python object (a model, a transfer function,
        a friction compensation, a callback) has no table form and raises
        :class:`ParameterError` naming the field.

        >>> MotorPD(Kc=30.0, rate_hz=1000.0).to_table()
        {'kind': 'motor_pd', 'Kc': 30.0, 'Kd': 5.0, 'rate_hz': 1000.0, 'track_velocity': False}
        """
        me: Any = self  # a dataclass instance (every concrete description is one)
        if not self.kind or BLOCK_KINDS.get(self.kind) is not type(self):
            raise ParameterError(
                self.name, type(self).__name__, "a description with a scenario-table kind"
            )
        table: dict[str, Any] = {"kind": self.kind}
        for f in dataclasses.fields(me):
            if not f.init or f.name in _NOT_DATA:
                continue
            value = getattr(self, f.name)
            if not f.metadata.get("table", True):
                if value is not None:
                    raise ParameterError(
                        f"{self.name}.{f.name}",
                        _shown(value),
                        "None for a scenario table (a Python object has no table form)",
                    )
                continue
            if value is None:
                if f.default is None:
                    continue
                raise ParameterError(
                    f"{self.name}.{f.name}", None, "a value (a scenario table has no None)"
                )
            table[f.name] = self._table_value(f.name, value)
        return table

    def _table_value(self, key: str, value: Any) -> Any:
        """Field ``key``'s ``value`` as plain table data (kinds whose fields hold other
        objects extend this)."""
        return _plain(value, f"{self.name}.{key}")

    # -- field rules from the types ----------------------------------------------------
    @classmethod
    def _hints(cls) -> dict:
        hints = _HINTS.get(cls)
        if hints is None:
            hints = _HINTS[cls] = typing.get_type_hints(cls)
        return hints

    def _check_fields(self) -> None:
        """Check every ``Literal`` and ``bool`` field against its type."""
        hints = self._hints()
        me: Any = self  # a dataclass instance (every concrete description is one)
        for f in dataclasses.fields(me):
            if not f.init:
                continue
            tp = hints.get(f.name)
            value = getattr(self, f.name)
            for choices, optional in _literal_choices(tp):
                if value is None and optional:
                    break
                check_choice(f"{self.name}.{f.name}", value, choices)
            if tp is bool and not isinstance(value, (bool, np.bool_)):
                raise ParameterError(f"{self.name}.{f.name}", value, "true or false")
            number = _number_type(tp)
            if number is not None and value is not None:
                if number is int and not (
                    isinstance(value, (int, np.integer)) and is_number(value)
                ):
                    raise ParameterError(f"{self.name}.{f.name}", value, "an integer")
                if number is float and not is_number(value):
                    raise ParameterError(f"{self.name}.{f.name}", value, "a number")


#: fields of a description that are not part of its table (see ControllerSpec.to_table)
_NOT_DATA = ("name", "allow_native")


def _shown(value: Any) -> str:
    """A short description of a value for an error message."""
    text = repr(value)
    return text if len(text) <= 60 else f"{type(value).__name__}(...)"


def _plain(value: Any, name: str) -> Any:
    """``value`` as TOML-ready plain data: a nested description as its table, arrays and
    tuples as lists, numpy scalars as Python ones; anything else raises
    :class:`ParameterError` ``name``."""
    if isinstance(value, ControllerSpec):
        return value.to_table()
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, str):
        return value
    if isinstance(value, np.ndarray):
        return _plain(value.tolist(), name)
    if isinstance(value, (list, tuple)):
        return [_plain(v, f"{name}.{i}") for i, v in enumerate(value)]
    if isinstance(value, Mapping) and all(isinstance(k, str) for k in value):
        return {k: _plain(v, f"{name}.{k}") for k, v in value.items()}
    raise ParameterError(
        name, _shown(value), "plain data for a scenario table (numbers, strings, lists, tables)"
    )


def _number_type(tp):
    """``float`` or ``int`` when ``tp`` is that type (or it or None), else None."""
    if tp in (float, int):
        return tp
    origin = typing.get_origin(tp)
    if origin is typing.Union or str(origin) == "<class 'types.UnionType'>":
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1 and args[0] in (float, int):
            return args[0]
    return None


def _literal_choices(tp):
    """``[(choices, optional)]`` when ``tp`` is ``Literal[...]`` or ``Optional[Literal]``."""
    origin = typing.get_origin(tp)
    if origin is typing.Literal:
        return [(typing.get_args(tp), False)]
    if origin is typing.Union or str(origin) == "<class 'types.UnionType'>":
        args = typing.get_args(tp)
        lits = [a for a in args if typing.get_origin(a) is typing.Literal]
        if lits:
            return [(tuple(x for a in lits for x in typing.get_args(a)), type(None) in args)]
    return []


def table_keys(cls: Any) -> tuple[str, ...]:
    """The keys a scenario table of this description may have (besides ``kind``)."""
    return tuple(
        f.name
        for f in dataclasses.fields(cls)
        if f.init and f.metadata.get("table", True) and f.name != "name"
    )


def _nested(cls, key: str) -> bool:
    """Does field ``key`` hold a nested controller description (``inner``, ``outer``)?"""
    return key in getattr(cls, "nested_fields", ())


def from_table(table: Any, where: str = "controller") -> ControllerSpec:
    """The controller description of a scenario table ``{kind = ..., <field> = ...}``.

    Every key is a keyword of the description's constructor (see :func:`table_keys`);
    nested tables (``inner``, ``outer``: the class's ``nested_fields``) become nested
    descriptions.
    Errors are :class:`ParameterError` named by the dotted path from ``where``, with the
    constructor's own expectation, e.g.
    ``controllers.0.tau: got 0.001, expected a time constant above ...``.

    >>> from_table({"kind": "motor_pd", "Kc": 30.0, "rate_hz": 1000.0})
    MotorPD(Kc=30.0, Kd=5.0, rate_hz=1000.0, track_velocity=False, name='motor_pd')
    """
    if not isinstance(table, Mapping):
        raise ParameterError(where, table, "a table with a 'kind' key (a controller)")
    kinds = ", ".join(sorted(BLOCK_KINDS))
    if "kind" not in table:
        raise ParameterError(f"{where}.kind", None, f"one of {kinds}")
    kind = table["kind"]
    cls = BLOCK_KINDS.get(kind) if isinstance(kind, str) else None
    if cls is None:
        raise ParameterError(
            f"{where}.kind", kind, f"one of {kinds}" + did_you_mean(kind, BLOCK_KINDS)
        )
    allowed = table_keys(cls)
    kw = {}
    for key, value in table.items():
        if key == "kind":
            continue
        if key not in allowed:
            raise ParameterError(
                f"{where}.{key}",
                value,
                f"no such key in a {kind} table: one of {', '.join(allowed)}"
                + did_you_mean(key, allowed),
            )
        if _nested(cls, key) and isinstance(value, Mapping):
            value = from_table(value, f"{where}.{key}")
        kw[key] = _frozen(value)
    try:
        return cls(**kw)
    except ParameterError as e:
        raise rehome(e, where) from None


def rehome(err: ParameterError, where: str) -> ParameterError:
    """``err`` (named ``<kind>.<field>``) renamed to ``<where>.<field>``; errors already
    under ``where`` (from a nested table) are kept."""
    if err.name == where or err.name.startswith(where + "."):
        return err
    leaf = err.name.split(".", 1)[1] if "." in err.name else err.name
    return ParameterError(f"{where}.{leaf}", err.value, err.expected)


def _frozen(v: Any) -> Any:
    """Lists of a table as tuples (descriptions are frozen and hashable)."""
    if isinstance(v, list):
        return tuple(_frozen(x) for x in v)
    return v


def gains(name: str, value: Any, n: int, unit: str, allow_zero: bool = True) -> np.ndarray:
    """Validate a per-joint gain vector (scalar broadcasts); non-negative entries."""
    v = check_vector(name, value, n, unit)
    bad = v < 0 if allow_zero else v <= 0
    if np.any(bad):
        what = "non-negative" if allow_zero else "positive"
        raise ParameterError(name, value, f"{n} {what} gains [{unit}]")
    return v


def check_gain_signs(name: str, value: Any, unit: str, positive: bool = False) -> None:
    """Check at construction that a gain (scalar or per joint) is finite and >= 0 (> 0)."""
    arr = np.atleast_1d(as_numbers(name, value, f"a number or one per joint [{unit}]"))
    if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
        raise ParameterError(name, value, f"a finite number or one per joint [{unit}]")
    bad = arr <= 0 if positive else arr < 0
    if np.any(bad):
        raise ParameterError(
            name, value, f"{'positive' if positive else 'non-negative'} values [{unit}]"
        )


class BlockSpec(ControllerSpec):
    """Base class: one block with a rate [Hz] and a ``build(robot)`` method."""

    rate_hz: float
    name: str = "block"

    def build(self, robot):  # pragma: no cover - abstract
        raise NotImplementedError

    def _check_rate(self) -> None:
        object.__setattr__(
            self, "rate_hz", check_positive(f"{self.name}.rate_hz", self.rate_hz, "Hz")
        )
        self._check_fields()


@dataclass(frozen=True, kw_only=True)
class OpenLoop(BlockSpec):
    """No feedback: the motor torque is the simulation's ``feedforward`` signal."""

    kind: ClassVar[str] = "open_loop"
    rate_hz: float = 1000.0
    name: str = field(default="open_loop", metadata=OBJECT)

    def __post_init__(self):
        self._check_rate()

    def build(self, robot):
        from flexjoint import _core

        return _core.OpenLoop(robot.n)


@dataclass(frozen=True, kw_only=True)
class MotorPD(BlockSpec):
    """Motor-side PD / impedance (Kim & Chung):
    ``u = -K_C (theta - theta_d) - K_D dtheta`` with ``theta_d = q_d``, or the set-point of
    an outer block.  ``K_C`` [Nm/rad], ``K_D`` [Nm s/rad], scalars or one per joint.
    With ``track_velocity`` the damping acts on ``dtheta - dtheta_d``.
    """

    kind: ClassVar[str] = "motor_pd"
    Kc: Any = 50.0
    Kd: Any = 5.0
    rate_hz: float = 500.0
    track_velocity: bool = False
    name: str = field(default="motor_pd", metadata=OBJECT)

    def __post_init__(self):
        self._check_rate()
        check_gain_signs(f"{self.name}.Kc", self.Kc, "Nm/rad")
        check_gain_signs(f"{self.name}.Kd", self.Kd, "Nm s/rad")

    def build(self, robot):
        from flexjoint import _core

        n = robot.n
        return _core.MotorPD(
            gains(f"{self.name}.Kc", self.Kc, n, "Nm/rad"),
            gains(f"{self.name}.Kd", self.Kd, n, "Nm s/rad"),
            bool(self.track_velocity),
        )


@dataclass(frozen=True, kw_only=True)
class PythonController(BlockSpec):
    """A user controller written in Python: ``fn(bus)`` sets ``bus.u`` (n torques [Nm]).

    ``bus`` exposes the measurements (``theta``, ``dtheta``, ``q``, ``dq``, ``tau_s``,
    ``dtau_s``), the reference (``q_d``, ``dq_d``, ``ddq_d``), the time ``t`` [s] and any
    outer set-point (``theta_d``, ``tau_d``).  This is the explicitly slow path: the
    interpreter runs at every tick.  ``bus`` is a view of the engine's bus, valid only
    during the call: copy what you want to keep (its array properties already return
    copies).  It has no scenario-table form (a callable is not data).
    """

    fn: Callable | None = field(default=None, metadata=OBJECT)
    rate_hz: float = 500.0
    name: str = field(default="python", metadata=OBJECT)

    def __post_init__(self):
        self._check_rate()
        if not callable(self.fn):
            raise ParameterError("python_controller.fn", self.fn, "a callable fn(bus)")

    def build(self, robot):
        from flexjoint import _core

        fn = self.fn
        assert fn is not None  # __post_init__ refuses anything but a callable

        def call(bus):
            fn(bus)

        return _core.CallbackBlock(robot.n, call)


#: what a compiled controller without the opt-in is refused with (the rest of the line
#: names the library): its shared object runs native code in this process when loaded
NATIVE_OPT_IN = (
    "an explicit opt-in to load it: a compiled controller runs the native code of its "
    "shared object in this process (pass --allow-native on the command line, "
    "allow_native=True in Python)"
)


@dataclass(frozen=True, kw_only=True)
class CompiledController(BlockSpec):
    """A compiled C controller run by the engine through function pointers: the code of
    :func:`flexjoint.export.export_c`, built as a shared object (``library``), whose
    ``<prefix>_sim_*`` functions the engine calls at every tick, with no Python in the
    loop (see docs/export.md for the interface).

    Loading a shared object runs its code (its constructors, then the controller), so the
    library is loaded only with ``allow_native=True``: here, or ``simulate(...,
    allow_native=True)`` (``--allow-native`` on the command line).  Without it the
    description is only checked (the file exists, the prefix is a C identifier) and a run
    is refused with one line naming the library and the opt-in.

    ``rate_hz`` defaults to the controller's own sampling period (``<prefix>_sim_period``),
    read when the library is loaded; another rate is refused then.  ``reads`` names
    set-point channels the controller cannot do without (e.g. ``("tau_d",)`` for an inner
    loop run at a multiple of its outer loop's rate); present set-points are read in any
    case.  Logs no signals.
    """

    kind: ClassVar[str] = "compiled"
    library: str | None = None
    prefix: str | None = None
    rate_hz: float = None  # type: ignore[assignment]  # None: the library's own rate
    reads: tuple = ()
    allow_native: bool = field(default=False, metadata=OBJECT)
    name: str = field(default="compiled", metadata=OBJECT)

    def __post_init__(self):
        nm = self.name
        lib = self.library
        if not isinstance(lib, (str, os.PathLike)) or not os.path.isfile(lib):
            raise ParameterError(f"{nm}.library", lib, "the path of an existing shared object")
        if not isinstance(self.prefix, str) or not self.prefix.isidentifier():
            raise ParameterError(
                f"{nm}.prefix",
                self.prefix,
                "the C symbol prefix of the generated controller (an identifier)",
            )
        reads = tuple(self.reads) if isinstance(self.reads, (list, tuple)) else None
        known = ("theta_d", "dtheta_d", "ddtheta_d", "tau_d", "dtau_d", "motor_setpoint")
        if reads is None or not all(r in known for r in reads):
            raise ParameterError(
                f"{nm}.reads", self.reads, f"a list of set-point channels from {list(known)}"
            )
        object.__setattr__(self, "reads", reads)
        object.__setattr__(self, "library", os.fspath(lib))
        if self.rate_hz is not None:
            self._check_rate()
        else:
            self._check_fields()
        if self.allow_native:
            self._check_library()

    def _check_library(self) -> None:
        """Load the library (runs its code: only with the opt-in), check its functions
        and take or check the rate against its own period."""
        import ctypes

        nm, lib = self.name, str(self.library)
        try:
            so = ctypes.CDLL(os.path.abspath(lib))
            period_fn = getattr(so, f"{self.prefix}_sim_period")
        except (OSError, AttributeError) as e:
            raise ParameterError(
                f"{nm}.library",
                str(lib),
                f"a shared object with the {self.prefix}_sim_* functions ({e})",
            ) from None
        period_fn.restype = ctypes.c_double
        own = float(period_fn())
        if not (own > 0.0 and np.isfinite(own)):
            raise ParameterError(
                f"{nm}.library", str(lib), f"a positive {self.prefix}_sim_period() (got {own!r})"
            )
        if self.rate_hz is None:
            object.__setattr__(self, "rate_hz", 1.0 / own)
            self._check_rate()
        if abs(1.0 / self.rate_hz - own) > 1e-9 * own:
            raise ParameterError(
                f"{nm}.rate_hz", self.rate_hz, f"None or the controller's own rate {1.0 / own:g} Hz"
            )

    def build(self, robot):
        from flexjoint import _core

        if not self.allow_native:
            raise native_refusal(self)
        try:
            return _core.CompiledBlock(
                os.path.abspath(str(self.library)), self.prefix, robot.n, list(self.reads)
            )
        except ValueError as e:
            raise ParameterError(f"{self.name}.library", self.library, str(e)) from None


def native_refusal(spec: CompiledController, name: str | None = None) -> ParameterError:
    """The one-line error of a compiled controller run without the opt-in (named
    ``<name>.library``, default the controller's own name)."""
    return ParameterError(f"{name or spec.name}.library", spec.library, NATIVE_OPT_IN)


def compiled_in(spec: Any) -> list[tuple[str, CompiledController]]:
    """The compiled controllers in a description, with the dotted path to each from it
    (``""`` for the description itself, ``".inner"`` for a wrapper's wrapped block ...)."""
    if isinstance(spec, CompiledController):
        return [("", spec)]
    out: list[tuple[str, CompiledController]] = []
    for key in getattr(type(spec), "nested_fields", ()):
        out.extend((f".{key}{p}", c) for p, c in compiled_in(getattr(spec, key, None)))
    return out


def replace_compiled(spec: Any, fn: Callable[[CompiledController], Any]) -> Any:
    """A copy of ``spec`` with each compiled controller ``c`` in it replaced by ``fn(c)``
    (the wrappers on the way rebuilt, so their checks run again); ``spec`` itself when
    it holds none."""
    if isinstance(spec, CompiledController):
        return fn(spec)
    changes = {}
    for key in getattr(type(spec), "nested_fields", ()):
        inner = getattr(spec, key, None)
        if compiled_in(inner):
            changes[key] = replace_compiled(inner, fn)
    return dataclasses.replace(spec, **changes) if changes else spec


def with_native(spec: Any) -> Any:
    """``spec`` with every compiled controller in it opted in (``allow_native=True``):
    each library is loaded now and its rate taken or checked."""

    def opt_in(c: CompiledController) -> CompiledController:
        return c if c.allow_native else dataclasses.replace(c, allow_native=True)

    if all(c.allow_native for _, c in compiled_in(spec)):
        return spec
    return replace_compiled(spec, opt_in)
