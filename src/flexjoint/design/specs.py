"""The design layer's vocabulary: Q-filter orders, discretisation methods, Q specs.

Every other layer (block specs, the scenario schema, the command line) takes these
names from here, so that a rule has one owner.  The module is light on purpose: it
imports neither python-control nor SciPy, so it can be imported when a parser or a
schema is built.  :mod:`flexjoint.design.qfilter` and :mod:`flexjoint.design.dob`
re-export the names that belong to them.
"""

from __future__ import annotations

import re
import typing
from collections.abc import Iterable
from typing import Any, Literal

from flexjoint.errors import ParameterError, check_choice

from ._common import check_order

__all__ = [
    "KimOrder",
    "Method",
    "CMethod",
    "DobMethod",
    "KIM_ORDERS",
    "METHODS",
    "C_METHODS",
    "DOB_METHODS",
    "Q_FAMILIES",
    "MAX_Q_ORDER",
    "parse_q_spec",
    "check_binomial_orders",
    "check_kim_order",
]

#: Q-filter orders of Kim & Chung (Remarks 1-3), as "relative degree" labels (the type
#: of a field taking one; the tuple below is derived from it).
KimOrder = Literal["1", "2-1", "3-1", "3-2"]
KIM_ORDERS: tuple[str, ...] = typing.get_args(KimOrder)

#: Methods of :func:`flexjoint.design.discretization.discretize`.
Method = Literal["zoh", "foh", "tustin", "matched", "backward_euler", "forward_euler"]
METHODS: tuple[str, ...] = typing.get_args(Method)

#: Methods for the proper part ``C_0(s)`` of Kim & Chung's inner controller
#: (:func:`flexjoint.design.dob.discretize_motor_dob`).
CMethod = Method
C_METHODS = METHODS

#: Methods of :func:`flexjoint.design.dob.discretize_dob` (the classic DOB filters).
DobMethod = Literal["zoh", "foh", "tustin", "matched", "backward_euler", "forward_euler", "exact"]
DOB_METHODS: tuple[str, ...] = typing.get_args(DobMethod)

#: Families of :func:`parse_q_spec`, as returned in its first element.
Q_FAMILIES = ("binomial", "butterworth", "kim")

#: Largest order of a binomial (``m``) or Butterworth (``N``) Q-filter.  The papers use 2
#: and 3; above about 10 the repeated poles of ``(tau s + 1)^m`` cannot be computed
#: from the coefficients (a root of multiplicity m moves by about eps^(1/m)), so a
#: higher order would be a silently wrong filter.
MAX_Q_ORDER = 10

_FORMS = {
    "binomial": "'binomial:M,N'",
    "butterworth": "'butterworth:N'",
    "kim": "'kim:" + "|".join(KIM_ORDERS) + "'",
}
_SHORT = re.compile(r"q([0-9])([0-9])")
_INT = re.compile(r"-?[0-9]+")
_DIGITS = re.compile(r"[0-9]+")


def check_binomial_orders(m: Any, n: Any) -> tuple[int, int]:
    """Return the orders ``(m, n)`` of a binomial ``Q_mn`` as ints, or raise.

    ``1 <= m <=`` :data:`MAX_Q_ORDER`, ``n >= 0`` and ``m > n`` (Lee & Jung eq. 13-14).

    References
    ----------
    Lee & Jung, eq. (13)-(14).

    Examples
    --------
    >>> check_binomial_orders(3.0, 1)
    (3, 1)
    """
    m = check_order(m, "m", 1, MAX_Q_ORDER)
    n = check_order(n, "n", 0)
    if m <= n:
        raise ParameterError(
            "m", m, f"an integer > n = {n} (Q_mn needs m > n to be strictly proper)"
        )
    return m, n


def check_kim_order(order: Any) -> str:
    """Return a Kim & Chung order as one of :data:`KIM_ORDERS`, or raise.

    References
    ----------
    Kim & Chung, IROS 2014, Remarks 1-3.

    Examples
    --------
    >>> check_kim_order(" 3-2 ")
    '3-2'
    """
    if order not in KIM_ORDERS:
        o = str(order).strip()
        if o not in KIM_ORDERS:
            raise ParameterError("order", order, "one of " + ", ".join(repr(x) for x in KIM_ORDERS))
        order = o
    return order


def parse_q_spec(
    spec: str, families: Iterable[str] = Q_FAMILIES, name: str = "q"
) -> tuple[str, tuple]:
    """Parse and check a Q-filter text specification (the syntax of ``q_from_spec``).

    ====================== =================================
    text                   result
    ====================== =================================
    ``"binomial:M,N"``     ``("binomial", (M, N))``
    ``"QMN"``, e.g. "Q31"  ``("binomial", (M, N))``
    ``"butterworth:N"``    ``("butterworth", (N,))``
    ``"kim:ORDER"``        ``("kim", (ORDER,))``
    ====================== =================================

    Letter case is ignored, as are spaces around the arguments; ``"butter:N"`` is
    accepted for ``"butterworth:N"``.  The numbers are checked as the filter functions
    check them (``M > N >= 0``, ``1 <= M, N <=`` :data:`MAX_Q_ORDER`, ``ORDER`` in
    :data:`KIM_ORDERS`), so a
    spec that parses always builds a filter (given ``tau`` > 0, and ``Bn``, ``Dn``
    for the Kim family).

    Parameters
    ----------
    spec : str
    families : iterable of str
        The families accepted, a subset of :data:`Q_FAMILIES` (e.g.
        ``("binomial", "butterworth")`` where no ``Bn``, ``Dn`` are known).
    name : str
        Parameter name used in the error for a malformed text.

    Returns
    -------
    (str, tuple)
        The family (one of :data:`Q_FAMILIES`) and its parameters.

    Raises
    ------
    ParameterError
        A malformed text or a family not in ``families`` names ``name``, e.g.
        ``q: got 'foo:1', expected 'binomial:M,N', 'butterworth:N',
        'kim:1|2-1|3-1|3-2' or 'QMN'``; a number out of range names the number
        (``m: got 2, expected an integer > n = 2 ...``, ``order: got '4-1', ...``).

    References
    ----------
    Lee & Jung eq. (13)-(16); Kim & Chung Remarks 1-3.

    Examples
    --------
    >>> parse_q_spec("Q31"), parse_q_spec("butterworth:4"), parse_q_spec("kim:3-2")
    (('binomial', (3, 1)), ('butterworth', (4,)), ('kim', ('3-2',)))
    >>> try:
    ...     parse_q_spec("kim:3-1", families=("binomial", "butterworth"))
    ... except ValueError as e:
    ...     print(e)
    q: got 'kim:3-1', expected 'binomial:M,N', 'butterworth:N' or 'QMN'
    """
    fams = tuple(families)
    for f in fams:
        check_choice("families", f, Q_FAMILIES)
    expected = ", ".join(_FORMS[f] for f in fams)
    if "binomial" in fams:
        expected += " or 'QMN'"
    low = str(spec).strip().lower()
    short = _SHORT.fullmatch(low)
    if short and "binomial" in fams:
        return "binomial", check_binomial_orders(int(short.group(1)), int(short.group(2)))
    family, sep, args = low.partition(":")
    if family == "butter":
        family = "butterworth"
    if not sep or family not in fams:
        raise ParameterError(name, spec, expected)
    if family == "binomial":
        parts = [p for p in args.replace(" ", "").split(",") if p]
        if len(parts) != 2 or not all(_INT.fullmatch(p) for p in parts):
            raise ParameterError(name, spec, "'binomial:M,N' with integers M > N >= 0")
        return "binomial", check_binomial_orders(int(parts[0]), int(parts[1]))
    if family == "butterworth":
        if not _DIGITS.fullmatch(args.strip()):
            raise ParameterError(name, spec, "'butterworth:N' with an integer N >= 1")
        return "butterworth", (check_order(int(args), "order", 1, MAX_Q_ORDER),)
    return "kim", (check_kim_order(args.strip()),)
