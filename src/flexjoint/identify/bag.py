"""ROS 2 bags (sqlite3 and MCAP) as identification logs, through the ``rosbags`` library.

A robot running ROS 2 records its joints as ``sensor_msgs/msg/JointState`` messages:
per message a header stamp and, per joint name, ``position``, ``velocity`` and
``effort``.  :func:`read_bag` takes one joint of one topic as a log:

=================  ==================  ===========================================
JointState field   flexjoint column    note
=================  ==================  ===========================================
``header.stamp``   ``t`` [s]           the time of each row (not the bag's
                                       receive time)
``position``       ``theta`` [rad]     the motor angle
``velocity``       ``dtheta`` [rad/s]  used when present (else differentiated)
``effort``         ``u`` [Nm]          the motor torque
=================  ==================  ===========================================

``columns={"tau_s": "/jts"}`` takes another JointState topic's ``effort`` of the same
joint (a joint-torque sensor) as a column, interpolated linearly onto the main topic's
stamps.  A bag is untrusted input: every problem (not a bag, a missing topic or joint,
a message of another type, stamps that go back) is one :class:`DataError` line.

Example
-------
>>> log = read_bag("run1", "/joint_states", joint="joint_3")      # doctest: +SKIP
>>> log.names, log.stamps["median_step_s"]                         # doctest: +SKIP
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from flexjoint.errors import did_you_mean

from .data import DataError, check_increasing, stamp_stats

__all__ = ["BagLog", "read_bag", "read_bag_joints", "bag_joint_names", "JOINT_STATE"]

#: the message type read from a bag
JOINT_STATE = "sensor_msgs/msg/JointState"
#: the largest number of messages read from one topic (a 1 kHz log of 10 hours)
MAX_MESSAGES = 36_000_000
_FIELDS = {"theta": "position", "dtheta": "velocity", "u": "effort"}


@dataclass
class BagLog:
    """One joint of a bag as columns (SI units, time from 0 at the first stamp).

    Attributes
    ----------
    columns : ``t``, ``theta`` and, when the messages carry them, ``dtheta``, ``u``,
        plus the extra columns asked for (``tau_s``)
    joint : the joint's name
    names : every joint name of the topic
    source : ``BAG:TOPIC``
    stamps : statistics of the header stamps (median, min, max step [s], gaps)
    """

    columns: dict[str, np.ndarray]
    joint: str
    names: list[str]
    source: str
    stamps: dict = field(default_factory=dict)


def _open(path: str | os.PathLike):
    try:
        from rosbags.rosbag2 import Reader
        from rosbags.typesys import Stores, get_typestore
    except ImportError:  # pragma: no cover - rosbags is a dependency of the test extra
        raise DataError(
            f"{os.fspath(path)}", "a ROS 2 bag", "the rosbags library (pip install rosbags)"
        ) from None
    p = os.fspath(path)
    if not os.path.exists(p):
        raise DataError(p, "no such file or folder", "a ROS 2 bag (folder or .mcap/.db3)")
    try:
        reader = Reader(p)
        reader.open()
    except Exception as e:  # rosbags raises its own and OS errors: one line either way
        msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise DataError(p, f"a file rosbags cannot read ({msg})", "a ROS 2 bag") from None
    return reader, get_typestore(Stores.LATEST)


def _connections(reader, path: str, topic: str):
    conns = [c for c in reader.connections if c.topic == topic]
    if not conns:
        topics = sorted({c.topic for c in reader.connections})
        raise DataError(
            f"{path}: topic",
            repr(topic),
            "one of " + ", ".join(topics) + did_you_mean(topic, topics),
        )
    bad = [c.msgtype for c in conns if c.msgtype != JOINT_STATE]
    if bad:
        raise DataError(f"{path}: topic {topic}", f"messages of type {bad[0]}", JOINT_STATE)
    return conns


def _read_topic(reader, typestore, path: str, topic: str):
    """(stamps [s], names, position, velocity, effort) of every message of ``topic``;
    the arrays hold one row a message and one column a joint (NaN where absent)."""
    conns = _connections(reader, path, topic)
    stamps: list[float] = []
    rows: dict[str, list] = {"position": [], "velocity": [], "effort": []}
    names: list[str] | None = None
    for k, (conn, _t, raw) in enumerate(reader.messages(connections=conns)):
        if k >= MAX_MESSAGES:
            raise DataError(
                f"{path}: topic {topic}", f"more than {MAX_MESSAGES} messages", "a shorter log"
            )
        try:
            msg = typestore.deserialize_cdr(raw, conn.msgtype)
        except Exception as e:
            raise DataError(
                f"{path}: topic {topic}, message {k + 1}",
                f"an undecodable message ({e})",
                JOINT_STATE,
            ) from None
        n_names = list(msg.name)
        if names is None:
            names = n_names
            if not names:
                raise DataError(
                    f"{path}: topic {topic}", "messages without joint names", "named joints"
                )
        elif n_names != names:
            raise DataError(
                f"{path}: topic {topic}, message {k + 1}",
                f"joints {n_names}",
                f"the joints of the first message {names}",
            )
        stamps.append(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
        for f in rows:
            arr = np.asarray(getattr(msg, f), float)
            if arr.size == 0:
                arr = np.full(len(names), math.nan)
            elif arr.size != len(names):
                raise DataError(
                    f"{path}: topic {topic}, message {k + 1}, {f}",
                    f"{arr.size} values",
                    f"{len(names)} (one per joint name) or none",
                )
            rows[f].append(arr)
    if names is None:
        raise DataError(f"{path}: topic {topic}", "no messages", "a recorded topic")
    t = np.asarray(stamps)
    where = f"{path}: topic {topic}"
    check_increasing(t, where, "message", "header stamp ", "increasing header stamps", ".9f")
    return t, names, {f: np.vstack(v) for f, v in rows.items()}


def _joint_index(names: list[str], joint: str | int | None, where: str) -> int:
    if joint is None:
        if len(names) == 1:
            return 0
        raise DataError(
            where, f"{len(names)} joints ({', '.join(names)})", "a joint name (--joint NAME)"
        )
    if isinstance(joint, (int, np.integer)) and not isinstance(joint, bool):
        if 0 <= joint < len(names):
            return int(joint)
        raise DataError(f"{where}: joint", str(joint), f"an index 0..{len(names) - 1} or a name")
    if joint not in names:
        raise DataError(
            f"{where}: joint",
            repr(joint),
            "one of " + ", ".join(names) + did_you_mean(str(joint), names),
        )
    return names.index(joint)


def bag_joint_names(path: str | os.PathLike, topic: str) -> list[str]:
    """The joint names of a topic (from its first message)."""
    reader, ts = _open(path)
    try:
        conns = _connections(reader, os.fspath(path), topic)
        for conn, _t, raw in reader.messages(connections=conns):
            return list(ts.deserialize_cdr(raw, conn.msgtype).name)
        return []
    finally:
        reader.close()


def read_bag(
    path: str | os.PathLike,
    topic: str,
    joint: str | int | None = None,
    columns: Mapping[str, str] | None = None,
) -> BagLog:
    """One joint of a JointState topic of a ROS 2 bag as a log (see the module doc).

    Parameters
    ----------
    path : the bag (its folder, or a .mcap / .db3 file)
    topic : the JointState topic, e.g. ``"/joint_states"``
    joint : the joint's name (or index); optional when the topic has one joint
    columns : extra columns from other JointState topics' ``effort`` of the same
        joint, e.g. ``{"tau_s": "/joint_torque_sensors"}``
    """
    return read_bag_joints(path, topic, [joint], columns)[0]


def read_bag_joints(
    path: str | os.PathLike,
    topic: str,
    joints: Sequence[str | int | None] | None = None,
    columns: Mapping[str, str] | None = None,
) -> list[BagLog]:
    """Several joints of a JointState topic in one pass over the bag (``None``: every
    joint of the topic), one :class:`BagLog` each; see :func:`read_bag`."""
    p = os.fspath(path)
    extra = dict(columns or {})
    for name in extra:
        if name != "tau_s":
            raise DataError(f"{p}: column", repr(name), "tau_s (a joint-torque topic's effort)")
    reader, ts = _open(p)
    try:
        t, names, f = _read_topic(reader, ts, p, topic)
        where = f"{p}:{topic}"
        if t.size < 2:
            raise DataError(where, f"{t.size} messages", "at least 2")
        wanted = list(range(len(names))) if joints is None else list(joints)
        idx = [_joint_index(names, j, f"{p}: topic {topic}") for j in wanted]
        others = {col: _read_topic(reader, ts, p, other) for col, other in extra.items()}
    finally:
        reader.close()
    stamps = stamp_stats(t)
    out = []
    for j in idx:
        cols: dict[str, np.ndarray] = {"t": t - t[0]}
        for col, fld in _FIELDS.items():
            v = f[fld][:, j]
            if np.all(np.isnan(v)):
                continue
            bad = np.flatnonzero(~np.isfinite(v))
            if bad.size:
                raise DataError(
                    f"{where}, {fld} of {names[j]}, message {int(bad[0]) + 1}",
                    repr(float(v[bad[0]])),
                    "a finite number",
                )
            cols[col] = v.copy()
        if "theta" not in cols:
            raise DataError(f"{where}, position of {names[j]}", "no values", "positions")
        for col, (t2, names2, f2) in others.items():
            other = extra[col]
            j2 = _joint_index(names2, names[j], f"{p}: topic {other}")
            eff = f2["effort"][:, j2]
            if not np.all(np.isfinite(eff)):
                raise DataError(
                    f"{p}: topic {other}, effort of {names[j]}", "missing values", "efforts"
                )
            if t2[0] > t[0] or t2[-1] < t[-1]:
                raise DataError(
                    f"{p}: topic {other}",
                    f"stamps {t2[0]:.6f}..{t2[-1]:.6f} s",
                    f"stamps spanning {topic}'s {t[0]:.6f}..{t[-1]:.6f} s",
                )
            cols[col] = np.interp(t, t2, eff)
        out.append(BagLog(cols, names[j], names, where, dict(stamps)))
    return out
