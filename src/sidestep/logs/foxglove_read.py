"""Reading back a Foxglove MCAP that sidestep recorded (:mod:`.foxglove_mcap`), with the
``mcap`` library's reader: the protobuf channels decoded by the schemas the file carries
(``mcap-protobuf-support``), the JSON channels by :func:`json.loads`.

The replay's topics are named as in a ROS 2 bag and read from their Foxglove counterparts
under the same namespace: ``/scan`` from ``/scan`` (``foxglove.LaserScan``), ``/odom`` from
``/pose`` (``foxglove.PoseInFrame``) with ``/velocity`` (``sidestep.Velocity``, the velocity
the controller was given), ``/cmd_vel`` from ``/cmd`` (``sidestep.Command``) and
``/goal_pose`` from ``/goal``; any other name is read as it is. The scan's range limits are
the ``/scan`` channel's metadata (``range_min``, ``range_max``), and the robot and run the
file's ``sidestep`` metadata record. A recording without ``/velocity`` or the range limits
(written by an earlier sidestep) is read with the previous command as the velocity and the
farthest return as the range limit, and :attr:`~.bag.BagData.note` says so.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..ros2.messages import MessageError, scan_from_laserscan, yaw_from_quaternion
from .bagdata import BagData, BagError
from .bagdata import _increasing as increasing

FOXGLOVE_NAMES = {"odom": "pose", "cmd_vel": "cmd", "goal_pose": "goal"}  # ROS 2 name -> Foxglove
SCAN_SCHEMA, POSE_SCHEMA = "foxglove.LaserScan", "foxglove.PoseInFrame"
COMMAND_SCHEMA, VELOCITY_SCHEMA = "sidestep.Command", "sidestep.Velocity"
META_NAME = "sidestep"  # the metadata record of a recording's robot and run


def foxglove_topic(topic: str) -> str:
    """The Foxglove topic of a replay topic: ``/east/odom`` -> ``/east/pose``."""
    ns, _, name = topic.rpartition("/")
    return f"{ns}/{FOXGLOVE_NAMES[name]}" if name in FOXGLOVE_NAMES else topic


def _stamp(msg: Any) -> int:
    return int(msg.timestamp.seconds) * 1_000_000_000 + int(msg.timestamp.nanos)


def _decoder_factories() -> list[Any]:
    """The decoders of a recording's channels: protobuf by the schemas the file carries,
    JSON (``/velocity``, ``/cmd``) by :func:`json.loads`."""
    from mcap.decoder import DecoderFactory
    from mcap.well_known import MessageEncoding
    from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory

    class JsonDecoderFactory(DecoderFactory):
        def decoder_for(self, message_encoding: str, schema: Any) -> Any:
            return json.loads if message_encoding == MessageEncoding.JSON else None

    return [ProtobufDecoderFactory(), JsonDecoderFactory()]


class _Scan:
    """A ``foxglove.LaserScan`` in the LaserScan fields :func:`scan_from_laserscan` reads."""

    def __init__(self, msg: Any, ranges: np.ndarray, range_min: float, range_max: float) -> None:
        self.ranges = ranges
        n = self.ranges.size
        self.angle_min, self.angle_max = float(msg.start_angle), float(msg.end_angle)
        # the recorder writes a LaserScan's float32 fields; the increment is one of them too
        self.angle_increment = (
            float(np.float32((self.angle_max - self.angle_min) / (n - 1))) if n > 1 else 0.0
        )
        self.range_min, self.range_max = range_min, range_max


def read_foxglove(
    path: Path,
    name: str,
    scan: str,
    odom: str,
    cmd: str,
    goal: str,
    scan_offset: tuple[float, float, float] | None,
) -> BagData:
    """The scans, poses, velocities, commands and goal of a sidestep Foxglove MCAP at
    ``path`` (``name``: how errors call it); the topics as :func:`~.bag.read_bag` takes them."""
    from mcap.reader import make_reader

    topics = {
        "scan": foxglove_topic(scan),
        "odom": foxglove_topic(odom),
        "cmd": foxglove_topic(cmd) if cmd else "",
        "goal": foxglove_topic(goal) if goal else "",
    }
    ns = topics["odom"].rpartition("/")[0]
    topics["velocity"] = f"{ns}/velocity"
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=_decoder_factories())
        summary = reader.get_summary()
        if summary is None:
            raise BagError(f"{name}: not a readable bag, truncated or corrupt (no MCAP summary)")
        channels = {c.topic: c for c in summary.channels.values()}
        schema_of = {
            t: summary.schemas[c.schema_id].name if c.schema_id in summary.schemas else ""
            for t, c in channels.items()
        }
        expected = {
            "scan": (SCAN_SCHEMA, "--scan"),
            "odom": (POSE_SCHEMA, "--odom"),
            "cmd": (COMMAND_SCHEMA, "--cmd"),
            "goal": (POSE_SCHEMA, ""),
            "velocity": (VELOCITY_SCHEMA, ""),
        }
        for key, (schema, option) in expected.items():
            topic = topics[key]
            if topic not in channels:
                if key in ("scan", "odom"):
                    have = ", ".join(sorted(channels)) or "none"
                    asked = scan if key == "scan" else odom
                    raise BagError(
                        f"{name}: no topic {topic!r} ({option} {asked}; the recording has: {have})"
                    )
                topics[key] = ""
            elif schema_of[topic] != schema:
                raise BagError(
                    f"{name}: topic {topic!r} holds {schema_of[topic] or 'no schema'}, "
                    f"expected {schema}"
                )
        meta = {m.name: m.metadata for m in reader.iter_metadata()}.get(META_NAME, {})
        scan_meta = channels[topics["scan"]].metadata
        wanted = [t for t in topics.values() if t]
        got: dict[str, list[tuple[int, Any]]] = {t: [] for t in wanted}
        for _, channel, message, msg in reader.iter_decoded_messages(topics=wanted):
            # a JSON message is stamped by its log time, a protobuf one by its own timestamp
            stamp = int(message.log_time) if channel.message_encoding == "json" else _stamp(msg)
            got[channel.topic].append((stamp, msg))
    return _bag_data(name, topics, got, scan_meta, meta, scan_offset)


def _bag_data(
    name: str,
    topics: dict[str, str],
    got: dict[str, list[tuple[int, Any]]],
    scan_meta: dict[str, str],
    meta: dict[str, str],
    scan_offset: tuple[float, float, float] | None,
) -> BagData:
    notes = []
    scans = got[topics["scan"]]
    if not scans:
        raise BagError(f"{name}: topic {topics['scan']!r} holds no message")
    ranges = [np.asarray(msg.ranges, dtype=float) for _, msg in scans]
    n0 = ranges[0].size
    for k, r in enumerate(ranges):
        if r.size != n0:
            raise BagError(
                f"{name}: {topics['scan']}: scan {k} has {r.size} beams, the first has {n0}"
            )
    if "range_max" in scan_meta:
        r_min, r_max = float(scan_meta.get("range_min", 0.0)), float(scan_meta["range_max"])
    else:
        finite = [v for r in ranges for v in r[np.isfinite(r)]]
        r_min, r_max = 0.0, float(np.nextafter(max(finite), np.inf)) if finite else 1.0
        notes.append(
            f"the recording keeps no range limit of its scans: taken as {r_max:.3f} m, "
            "the farthest return"
        )
    if scan_offset is None:  # the scan's own pose in its frame (the recorder writes none)
        p = scans[0][1].pose
        scan_offset = (float(p.position.x), float(p.position.y), yaw_from_quaternion(p.orientation))
    out = []
    for k, ((_, msg), r) in enumerate(zip(scans, ranges)):
        try:
            out.append(scan_from_laserscan(_Scan(msg, r, r_min, r_max), offset=scan_offset))
        except MessageError as e:
            raise BagError(f"{name}: {topics['scan']}: message {k}: {e}") from None
    poses = got[topics["odom"]]
    if not poses:
        raise BagError(f"{name}: topic {topics['odom']!r} holds no message")
    odom_ns = increasing([t for t, _ in poses], f"{name}: {topics['odom']}")
    pose = np.array(
        [
            [m.pose.position.x, m.pose.position.y, yaw_from_quaternion(m.pose.orientation)]
            for _, m in poses
        ],
        dtype=float,
    )
    cmds = got.get(topics["cmd"], []) if topics["cmd"] else []
    cmd_ns = np.array([t for t, _ in cmds], dtype=np.int64)
    cmd = np.array([(float(m["v"]), float(m["omega"])) for _, m in cmds], dtype=float).reshape(
        -1, 2
    )
    if topics["velocity"]:
        vel = got[topics["velocity"]]
        v_ns = increasing([t for t, _ in vel], f"{name}: {topics['velocity']}")
        i = np.minimum(np.searchsorted(v_ns, odom_ns), max(len(v_ns) - 1, 0))
        missing = v_ns[i] != odom_ns if len(v_ns) else np.ones(len(odom_ns), bool)
        if missing.any():
            k = int(np.argmax(missing))
            raise BagError(
                f"{name}: {topics['velocity']}: no velocity at pose {k} "
                f"(t={odom_ns[k] / 1e9:.9f} s)"
            )
        twist = np.array(
            [(float(vel[j][1]["v"]), float(vel[j][1]["omega"])) for j in i], dtype=float
        )
    else:  # the velocity a step was given is the command of the step before
        order = np.argsort(cmd_ns, kind="stable")
        j = np.searchsorted(cmd_ns[order], odom_ns, side="left") - 1
        twist = np.zeros((len(odom_ns), 2))
        twist[j >= 0] = cmd[order][j[j >= 0]]
        velocity = topics["odom"].rpartition("/")[0] + "/velocity"
        notes.append(
            f"the recording keeps no {velocity}: each pose's velocity taken as the command "
            "before it"
        )
    if not (np.isfinite(pose).all() and np.isfinite(twist).all()):
        raise BagError(f"{name}: {topics['odom']}: a non-finite pose or velocity")
    goals = got.get(topics["goal"], []) if topics["goal"] else []
    g = None
    if goals:
        p = goals[-1][1].pose.position  # the latest goal of the recording
        g = np.array([float(p.x), float(p.y)])
    try:
        run = {k: json.loads(v) for k, v in meta.items()}
    except ValueError:
        run = {}
    return BagData(
        path=name,
        topics={
            "scan": topics["scan"],
            "odom": topics["odom"],
            "cmd": topics["cmd"],
            "goal": topics["goal"],
        },
        scan_ns=increasing([t for t, _ in scans], f"{name}: {topics['scan']}"),
        scans=out,
        odom_ns=odom_ns,
        odom_pose=pose,
        odom_twist=twist,
        cmd_ns=cmd_ns,
        cmd=cmd,
        goal=g,
        meta=run,
        scan_offset=tuple(float(v) for v in scan_offset),  # type: ignore[arg-type]
        note="; ".join(notes),
    )


__all__ = ["foxglove_topic", "read_foxglove"]
