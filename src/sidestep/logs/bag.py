"""Reading a robot's bag: ROS 2 bags (sqlite3 or MCAP storage) and ROS 1 bags, with
``rosbags`` (pure Python: no ROS installed), and the Foxglove MCAP a sidestep recording
writes, with ``mcap`` (:mod:`.foxglove_read`).

A rosbag2 is read as its folder, whether the path names the folder or a storage file
(``.mcap``, ``.db3``) inside it: the folder's ``metadata.yaml`` keeps what a sidestep recording
says of its robot, which its storage file alone does not (:func:`bag_source`).

:func:`read_bag` returns the scans, the odometry, the commands and the goal of one robot as
arrays and :class:`~sidestep.sensors.range.Scan` objects, every message checked first: a missing
topic, a message of the wrong type, stamps out of order or repeated, scans whose size changes,
a truncated or corrupt file each raise :class:`BagError`, one line naming the bag, the topic
and the message. Times are the messages' header stamps (the bag's receive time for a bare
``geometry_msgs/msg/Twist``), in seconds.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import SidestepError, require
from ..ros2.messages import (
    MessageError,
    goal_from_pose,
    pose_from_odometry,
    scan_from_laserscan,
    stamp_nanoseconds,
    yaw_from_quaternion,
)
from ..sensors.range import Scan
from .bagdata import BagData, BagError, _increasing

SCAN_TYPES = ("sensor_msgs/msg/LaserScan",)
ODOM_TYPES = ("nav_msgs/msg/Odometry",)
CMD_TYPES = ("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped")
GOAL_TYPES = ("geometry_msgs/msg/PoseStamped",)
TF_TYPES = ("tf2_msgs/msg/TFMessage",)
META_KEY = "sidestep"  # rosbag2 custom_data key of a recording's robot and run (JSON)
STORAGE_SUFFIXES = (".mcap", ".db3")  # a rosbag2's storage files


def bag_source(path: Path) -> Path:
    """The path to read a bag by: the rosbag2 folder of a storage file (``.mcap``, ``.db3``)
    that its ``metadata.yaml`` lists, else ``path`` itself."""
    meta = path.parent / "metadata.yaml"
    if not (path.is_file() and path.suffix in STORAGE_SUFFIXES and meta.is_file()):
        return path
    from ruamel.yaml import YAML  # rosbags' own YAML library

    try:
        info = YAML(typ="safe").load(meta.read_text())["rosbag2_bagfile_information"]
        files = {Path(str(f)).name for f in info["relative_file_paths"]}
    except Exception:
        return path.parent
    return path.parent if path.name in files else path


def is_foxglove_mcap(path: Path) -> bool:
    """Whether ``path`` is an MCAP file of another profile than ROS 2's (a Foxglove one)."""
    if not (path.is_file() and path.suffix == ".mcap"):
        return False
    require("mcap", "logs", "sidestep replay")
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        return make_reader(f).get_header().profile != "ros2"


def _open(path: Path) -> Any:
    require("rosbags", "logs", "sidestep replay")
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    # bags that carry no message definitions (rosbag2 before version 8) read with Humble's
    return AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))


def _messages(reader: Any, conns: list[Any]) -> Iterator[tuple[str, int, Any]]:
    for conn, t, raw in reader.messages(connections=conns):
        yield conn.topic, int(t), reader.deserialize(raw, conn.msgtype)


def _connection(
    reader: Any, path: str, topic: str, types: tuple[str, ...], option: str, required: bool = True
) -> Any:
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


def read_bag(
    path: str | Path,
    scan: str = "/scan",
    odom: str = "/odom",
    cmd: str = "/cmd_vel",
    goal: str = "/goal_pose",
    scan_offset: tuple[float, float, float] | None = None,
) -> BagData:
    """The scans, odometry, commands and goal of the bag at ``path``: a rosbag2 folder or a
    storage file inside it (read as the folder), a ROS 1 ``.bag`` file, or a sidestep
    Foxglove MCAP (:func:`~.foxglove_read.read_foxglove`). ``cmd`` and ``goal`` may be absent
    from the bag, or '' to skip.

    Scans are moved into the base frame (the odometry's ``child_frame_id``): by
    ``scan_offset`` (x, y, yaw) when given, else by the bag's ``/tf_static`` transform from the
    base to the scan's ``frame_id`` when it has one (else they are taken as in the base frame,
    and :attr:`BagData.note` says so)."""
    path = Path(path)
    if not path.exists():
        raise BagError(f"{path}: no such bag")
    try:
        source = bag_source(path)
        if is_foxglove_mcap(source):
            from .foxglove_read import read_foxglove

            return read_foxglove(source, str(path), scan, odom, cmd, goal, scan_offset)
        return _read(source, str(path), scan, odom, cmd, goal, scan_offset)
    except (BagError, SidestepError):
        raise
    except Exception as e:
        text = " ".join(str(e).split()) or type(e).__name__
        raise BagError(f"{path}: not a readable bag, truncated or corrupt ({text})") from None


def _static_transforms(msgs: list[Any]) -> dict[tuple[str, str], tuple[float, float, float]]:
    out = {}
    for m in msgs:
        for tf in m.transforms:
            tr, q = tf.transform.translation, tf.transform.rotation
            key = (tf.header.frame_id.lstrip("/"), tf.child_frame_id.lstrip("/"))
            out[key] = (float(tr.x), float(tr.y), yaw_from_quaternion(q))
    return out


def _scan_offset(
    scan_msgs: list[Any], base: str, tf_static: list[Any], given: tuple[float, float, float] | None
) -> tuple[tuple[float, float, float], str]:
    if given is not None:
        return tuple(float(v) for v in given), ""  # type: ignore[return-value]
    frame = str(scan_msgs[0].header.frame_id).lstrip("/")
    if not frame or not base or frame == base:
        return (0.0, 0.0, 0.0), ""
    found = _static_transforms(tf_static).get((base, frame))
    if found is not None:
        return found, f"scan frame {frame!r} placed in {base!r} by /tf_static"
    return (0.0, 0.0, 0.0), (
        f"scan frame {frame!r} is not the base frame {base!r} and /tf_static "
        "has no transform between them: taken as the base frame (--scan-offset)"
    )


def _read(
    source: Path,
    name: str,
    scan_topic: str,
    odom_topic: str,
    cmd_topic: str,
    goal_topic: str,
    scan_offset: tuple[float, float, float] | None = None,
) -> BagData:
    reader = _open(source)
    with reader:
        c_scan = _connection(reader, name, scan_topic, SCAN_TYPES, "--scan")
        c_odom = _connection(reader, name, odom_topic, ODOM_TYPES, "--odom")
        c_cmd = (
            _connection(reader, name, cmd_topic, CMD_TYPES, "--cmd", False) if cmd_topic else None
        )
        c_goal = (
            _connection(reader, name, goal_topic, GOAL_TYPES, "", False) if goal_topic else None
        )
        c_tf = _connection(reader, name, "/tf_static", TF_TYPES, "", False)
        conns = [c for c in (c_scan, c_odom, c_cmd, c_goal, c_tf) if c is not None]
        scan_ns: list[int] = []
        scan_msgs: list[Any] = []
        tf_static: list[Any] = []
        odom_ns: list[int] = []
        poses, twists, cmd_ns, cmds = [], [], [], []
        goal, base = None, ""
        for topic, t, msg in _messages(reader, conns):
            where = f"{name}: {topic}"
            try:
                if topic == scan_topic:
                    n, n0 = (
                        len(msg.ranges),
                        len(scan_msgs[0].ranges) if scan_msgs else len(msg.ranges),
                    )
                    if n != n0:
                        raise BagError(
                            f"{where}: scan {len(scan_msgs)} has {n} beams, the first has {n0}"
                        )
                    scan_ns.append(stamp_nanoseconds(msg.header.stamp))
                    scan_msgs.append(msg)
                elif topic == "/tf_static":
                    tf_static.append(msg)
                elif topic == odom_topic:
                    base = base or str(msg.child_frame_id).lstrip("/")
                    p, v = pose_from_odometry(msg)
                    odom_ns.append(stamp_nanoseconds(msg.header.stamp))
                    poses.append(p)
                    twists.append(v)
                elif topic == cmd_topic:
                    tw = msg.twist if hasattr(msg, "twist") else msg
                    cmd_ns.append(
                        stamp_nanoseconds(msg.header.stamp) if hasattr(msg, "header") else t
                    )
                    cmds.append((float(tw.linear.x), float(tw.angular.z)))
                elif topic == goal_topic:
                    goal = goal_from_pose(msg)  # the latest goal of the bag
            except MessageError as e:
                raise BagError(
                    f"{where}: message {len(odom_ns) if topic == odom_topic else 0}: {e}"
                ) from None
        meta = _meta(reader)
    lone = source.is_file() and source.suffix in STORAGE_SUFFIXES  # without its metadata.yaml
    if not scan_msgs:
        raise BagError(f"{name}: topic {scan_topic!r} holds no message")
    offset, note = _scan_offset(scan_msgs, base, tf_static, scan_offset)
    if lone:
        alone = (
            "a rosbag2 storage file without its metadata.yaml: no recorded robot model (robot.*)"
        )
        note = f"{note}; {alone}" if note else alone
    scans: list[Scan] = []
    for k, msg in enumerate(scan_msgs):
        try:
            scans.append(scan_from_laserscan(msg, offset=offset))
        except MessageError as e:
            raise BagError(f"{name}: {scan_topic}: message {k}: {e}") from None
    if not odom_ns:
        raise BagError(f"{name}: topic {odom_topic!r} holds no message")
    return BagData(
        path=name,
        topics={
            "scan": scan_topic,
            "odom": odom_topic,
            "cmd": cmd_topic if c_cmd else "",
            "goal": goal_topic if c_goal else "",
        },
        scan_ns=_increasing(scan_ns, f"{name}: {scan_topic}"),
        scans=scans,
        odom_ns=_increasing(odom_ns, f"{name}: {odom_topic}"),
        odom_pose=np.array(poses).reshape(-1, 3),
        odom_twist=np.array(twists).reshape(-1, 2),
        cmd_ns=np.asarray(cmd_ns, dtype=np.int64),
        cmd=np.array(cmds, dtype=float).reshape(-1, 2),
        goal=goal,
        meta=meta,
        scan_offset=offset,
        note=note,
    )


__all__ = ["BagData", "BagError", "bag_source", "is_foxglove_mcap", "read_bag"]
