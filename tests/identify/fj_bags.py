"""ROS 2 bags for the tests, written by rosbags' own Writer (never by flexjoint)."""

from __future__ import annotations

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

TS = get_typestore(Stores.ROS2_HUMBLE)
JS = TS.types["sensor_msgs/msg/JointState"]
HEADER = TS.types["std_msgs/msg/Header"]
TIME = TS.types["builtin_interfaces/msg/Time"]
NAMES = ["j1", "j2", "j3"]


def js(t, pos, vel=None, eff=None, names=NAMES):
    """A JointState message stamped ``t`` [s]."""
    sec = int(t)
    return JS(
        header=HEADER(stamp=TIME(sec=sec, nanosec=int(round((t - sec) * 1e9))), frame_id=""),
        name=list(names),
        position=np.asarray(pos, float),
        velocity=np.asarray([] if vel is None else vel, float),
        effort=np.asarray([] if eff is None else eff, float),
    )


def write_bag(path, topics, plugin=StoragePlugin.SQLITE3):
    """topics: {name: [(t, msg), ...]} (or a msgtype override as (msgtype, [...]))."""
    with Writer(path, version=9, storage_plugin=plugin) as w:
        for topic, msgs in topics.items():
            mtype = JS.__msgtype__
            if isinstance(msgs, tuple):
                mtype, msgs = msgs
            c = w.add_connection(topic, mtype, typestore=TS)
            for k, (t, m) in enumerate(msgs):
                # the receive time is not the stamp: flexjoint must use the header
                w.write(c, int(t * 1e9) + 777_000 + k, TS.serialize_cdr(m, mtype))
    return path


def joint_bag(path, logs, names, plugin=StoragePlugin.MCAP, topic="/joint_states"):
    """One JointState topic from per-joint logs (dicts with t, u, theta) sharing the
    first log's stamps: position, effort (and no velocity)."""
    t = logs[0]["t"]
    msgs = []
    for k, tk in enumerate(t):
        pos = [lg["theta"][k] for lg in logs]
        eff = [lg["u"][k] for lg in logs]
        msgs.append((1000.0 + tk, js(1000.0 + tk, pos, eff=eff, names=names)))
    return write_bag(path, {topic: msgs}, plugin)
