"""Reading a robot's bag: ROS 2 bags (sqlite3 or MCAP storage) and ROS 1 bags, with
``rosbags`` (pure Python: no ROS installed).

:func:`read_bag` returns the scans, the odometry, the commands and the goal of one robot as
arrays and :class:`~sidestep.sensors.Scan` objects, every message checked first: a missing
topic, a message of the wrong type, stamps out of order or repeated, scans whose size changes,
a truncated or corrupt file each raise :class:`BagError`, one line naming the bag, the topic
and the message. Times are the messages' header stamps (the bag's receive time for a bare
``geometry_msgs/msg/Twist``), in seconds.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from ..errors import SidestepError, require
from ..messages import (MessageError, goal_from_pose, pose_from_odometry, scan_from_laserscan,
                        stamp_nanoseconds)
from ..sensors import Scan

SCAN_TYPES = ("sensor_msgs/msg/LaserScan",)
ODOM_TYPES = ("nav_msgs/msg/Odometry",)
CMD_TYPES = ("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped")
GOAL_TYPES = ("geometry_msgs/msg/PoseStamped",)
META_KEY = "sidestep"  # rosbag2 custom_data key of a recording's robot and run (JSON)


class BagError(SidestepError):
    """A bag that cannot be replayed; names the bag, the topic and the problem."""


@dataclass(eq=False)
class BagData:
    """One robot's messages of a bag, checked and converted (times in s, stamps in ns)."""

    path: str
    topics: dict[str, str]  # the topics read: scan, odom, cmd, goal -> name ('' when absent)
    scan_ns: np.ndarray  # (n,) int
    scans: list[Scan]
    odom_ns: np.ndarray  # (m,) int
    odom_pose: np.ndarray  # (m, 3)
    odom_twist: np.ndarray  # (m, 2)
    cmd_ns: np.ndarray  # (c,) int
    cmd: np.ndarray  # (c, 2) [v, ω]
    goal: np.ndarray | None
    meta: dict[str, Any] = field(default_factory=dict)  # what a sidestep recording adds

    @property
    def scan_t(self) -> np.ndarray:
        return self.scan_ns / 1e9

    @property
    def duration(self) -> float:
        return float(self.scan_ns[-1] - self.scan_ns[0]) / 1e9 if len(self.scan_ns) else 0.0


def _increasing(ns: list[int], where: str) -> np.ndarray:
    a = np.asarray(ns, dtype=np.int64)
    d = np.diff(a)
    if (d <= 0).any():
        k = int(np.argmax(d <= 0)) + 1
        what = "repeats the stamp of" if d[k - 1] == 0 else "is stamped before"
        raise BagError(f"{where}: message {k} (t={a[k] / 1e9:.9f} s) {what} message {k - 1}")
    return a


def _open(path: Path) -> Any:
    require("rosbags", "logs", "sidestep replay")
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    # bags that carry no message definitions (rosbag2 before version 8) read with Humble's
    return AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))


def _messages(reader: Any, conns: list[Any]) -> Iterator[tuple[str, int, Any]]:
    for conn, t, raw in reader.messages(connections=conns):
        yield conn.topic, int(t), reader.deserialize(raw, conn.msgtype)


def _connection(reader: Any, path: Path, topic: str, types: tuple[str, ...], option: str,
                required: bool = True) -> Any:
    conns = [c for c in reader.connections if c.topic == topic]
    if not conns:
        if not required:
            return None
        have = ", ".join(sorted({c.topic for c in reader.connections})) or "none"
        raise BagError(f"{path}: no topic {topic!r} ({option}; the bag has: {have})")
    bad = [c.msgtype for c in conns if c.msgtype not in types]
    if bad:
        raise BagError(f"{path}: topic {topic!r} holds {bad[0]}, expected {' or '.join(types)}")
    return conns[0]


def _meta(reader: Any) -> dict[str, Any]:
    for r in reader.readers:
        r = getattr(r, "storage", r)  # rosbags' reader of a rosbag2 folder holds its metadata
        custom = getattr(getattr(r, "metadata", None), "custom", None) or {}
        if META_KEY in custom:
            try:
                return dict(json.loads(custom[META_KEY]))
            except (ValueError, TypeError):
                return {}
    return {}


def read_bag(path: str | Path, scan: str = "/scan", odom: str = "/odom", cmd: str = "/cmd_vel",
             goal: str = "/goal_pose") -> BagData:
    """The scans, odometry, commands and goal of the bag at ``path`` (a rosbag2 folder, or a
    ROS 1 ``.bag`` file). ``cmd`` and ``goal`` may be absent from the bag, or '' to skip."""
    path = Path(path)
    if not path.exists():
        raise BagError(f"{path}: no such bag")
    try:
        return _read(path, scan, odom, cmd, goal)
    except (BagError, SidestepError):
        raise
    except Exception as e:  # noqa: BLE001 - a reader's failure on a damaged file, named
        text = " ".join(str(e).split()) or type(e).__name__
        raise BagError(f"{path}: not a readable bag, truncated or corrupt ({text})") from None


def _read(path: Path, scan_topic: str, odom_topic: str, cmd_topic: str, goal_topic: str) -> BagData:
    reader = _open(path)
    with reader:
        c_scan = _connection(reader, path, scan_topic, SCAN_TYPES, "--scan")
        c_odom = _connection(reader, path, odom_topic, ODOM_TYPES, "--odom")
        c_cmd = _connection(reader, path, cmd_topic, CMD_TYPES, "--cmd", False) if cmd_topic else None
        c_goal = _connection(reader, path, goal_topic, GOAL_TYPES, "", False) if goal_topic else None
        conns = [c for c in (c_scan, c_odom, c_cmd, c_goal) if c is not None]
        scan_ns: list[int] = []
        scans: list[Scan] = []
        odom_ns: list[int] = []
        poses, twists, cmd_ns, cmds = [], [], [], []
        goal = None
        for topic, t, msg in _messages(reader, conns):
            where = f"{path}: {topic}"
            try:
                if topic == scan_topic:
                    s = scan_from_laserscan(msg)
                    if scans and s.ranges.size != scans[0].ranges.size:
                        raise BagError(f"{where}: scan {len(scans)} has {s.ranges.size} beams, "
                                       f"the first has {scans[0].ranges.size}")
                    scan_ns.append(stamp_nanoseconds(msg.header.stamp))
                    scans.append(s)
                elif topic == odom_topic:
                    p, v = pose_from_odometry(msg)
                    odom_ns.append(stamp_nanoseconds(msg.header.stamp))
                    poses.append(p)
                    twists.append(v)
                elif topic == cmd_topic:
                    tw = msg.twist if hasattr(msg, "twist") else msg
                    cmd_ns.append(stamp_nanoseconds(msg.header.stamp) if hasattr(msg, "header") else t)
                    cmds.append((float(tw.linear.x), float(tw.angular.z)))
                elif topic == goal_topic:
                    goal = goal_from_pose(msg)  # the latest goal of the bag
            except MessageError as e:
                raise BagError(f"{where}: message {_count(topic, scan_topic, odom_topic, scans, odom_ns)}: {e}") from None
        meta = _meta(reader)
    if not scans:
        raise BagError(f"{path}: topic {scan_topic!r} holds no message")
    if not odom_ns:
        raise BagError(f"{path}: topic {odom_topic!r} holds no message")
    return BagData(
        path=str(path),
        topics={"scan": scan_topic, "odom": odom_topic, "cmd": cmd_topic if c_cmd else "",
                "goal": goal_topic if c_goal else ""},
        scan_ns=_increasing(scan_ns, f"{path}: {scan_topic}"),
        scans=scans,
        odom_ns=_increasing(odom_ns, f"{path}: {odom_topic}"),
        odom_pose=np.array(poses).reshape(-1, 3),
        odom_twist=np.array(twists).reshape(-1, 2),
        cmd_ns=np.asarray(cmd_ns, dtype=np.int64),
        cmd=np.array(cmds, dtype=float).reshape(-1, 2),
        goal=goal,
        meta=meta,
    )


def _count(topic: str, scan_topic: str, odom_topic: str, scans: list, odom: list) -> int:
    return len(scans) if topic == scan_topic else len(odom) if topic == odom_topic else 0


__all__ = ["BagData", "BagError", "read_bag"]
