"""Who is on a topic, read from the ROS graph, and what to do when the two ends of ``cmd_vel``
do not agree on its type.

A publisher and a subscriber of the same topic name but different types never match in DDS:
no message passes and neither side is told. The simulator (``--stamped`` or not) and the
controller node (``node.stamped``) each compare the other side's type with their own
(``Node.get_publishers_info_by_topic``, ``get_subscriptions_info_by_topic``) and say it, with
the fix, in the same words (:func:`publisher_mismatch`, :func:`subscriber_mismatch`). No rclpy
import: the functions read the endpoint records rclpy returns.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

TWIST = "geometry_msgs/msg/Twist"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"


def cmd_type(stamped: bool) -> str:
    """The ROS type name of a cmd_vel that is (or is not) stamped."""
    return TWIST_STAMPED if stamped else TWIST


def node_name(info: Any) -> str:
    """The fully qualified name of the node of an endpoint record (``/ns/name``)."""
    ns = info.node_namespace.rstrip("/")
    return f"{ns}/{info.node_name}"


def endpoints(infos: Iterable[Any]) -> str:
    """``/ns/a (type), /ns/b (type)``: the nodes of endpoint records with their types."""
    return ", ".join(f"{node_name(e)} ({e.topic_type})" for e in infos)


def cmd_fix(sim_stamped: bool) -> str:
    """What makes the controller's cmd_vel the simulator's type again, the simulator taking
    TwistStamped (``sim_stamped``) or Twist and the controller publishing the other."""
    if sim_stamped:
        return "start the controller with --set node.stamped=true, or run the simulator without --stamped"
    return "run the simulator with --stamped, or start the controller without node.stamped=true"


def type_fix(expected: str, found: str) -> str:
    """The fix for a cmd_vel of type ``found`` where ``expected`` is taken (the simulator's
    side: ``expected`` is what it subscribes)."""
    if {expected, found} == {TWIST, TWIST_STAMPED}:
        return cmd_fix(expected == TWIST_STAMPED)
    return f"publish {expected} on it"


def publisher_mismatch(stamped: bool, others: Sequence[Any]) -> str:
    """The simulator's side: it subscribes cmd_vel stamped (or not) and ``others`` (endpoint
    records) publish it with another type."""
    expected = cmd_type(stamped)
    flag = "--stamped" if stamped else "no --stamped"
    return (
        f"the simulator subscribes {expected} ({flag}), {endpoints(others)} "
        f"publish{'es' if len(others) == 1 else ''} it, and DDS delivers no message "
        f"across types: {type_fix(expected, others[0].topic_type)}"
    )


def subscriber_mismatch(topic: str, stamped: bool, others: Sequence[Any]) -> str:
    """The controller's side: it publishes ``topic`` stamped (or not) and ``others`` (endpoint
    records) subscribe it with another type."""
    mine = cmd_type(stamped)
    twists = {mine, others[0].topic_type} == {TWIST, TWIST_STAMPED}
    fix = cmd_fix(not stamped) if twists else f"subscribe {mine} there"
    return (
        f"cmd_vel type mismatch on {topic}: this node publishes {mine} (node.stamped="
        f"{str(stamped).lower()}), {endpoints(others)} "
        f"subscribe{'s' if len(others) == 1 else ''} it, and DDS delivers no message "
        f"across types, so none of this node's commands arrive there: {fix}"
    )


__all__ = [
    "TWIST",
    "TWIST_STAMPED",
    "cmd_fix",
    "cmd_type",
    "endpoints",
    "node_name",
    "publisher_mismatch",
    "subscriber_mismatch",
    "type_fix",
]
