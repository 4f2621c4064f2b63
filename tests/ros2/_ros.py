"""What the ROS 2 tests share: the processes a test starts (``sidestep ros2 ...`` on a DDS
domain of its own), a probe node in the test process, and the body of their ``ros`` fixture."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _env(domain: int) -> dict[str, str]:
    from sidestep.ros2.env import environment

    env = environment()
    env.update(PYTHONPATH=str(ROOT / "src"), ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
    return env


class Procs:
    """Processes started by a test, each ended (SIGINT, then SIGKILL) when it is done."""

    def __init__(self, tmp: Path, domain: int) -> None:
        self.tmp, self.domain, self.procs, self.files = tmp, domain, [], []

    def start(self, name: str, *args: str) -> subprocess.Popen:
        out = open(self.tmp / f"{name}.out", "w")  # noqa: SIM115 - closed in close()
        err = open(self.tmp / f"{name}.err", "w")  # noqa: SIM115
        self.files += [out, err]
        p = subprocess.Popen(
            [sys.executable, "-m", "sidestep", "ros2", *args],
            stdout=out,
            stderr=err,
            env=_env(self.domain),
            cwd=self.tmp,
        )
        p.name = name  # type: ignore[attr-defined]
        self.procs.append(p)
        return p

    def text(self, name: str, stream: str = "out") -> str:
        return (self.tmp / f"{name}.{stream}").read_text()

    def end(self, p: subprocess.Popen, timeout: float = 15.0) -> int:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
            try:
                p.wait(timeout)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout)
        return p.returncode

    def close(self) -> None:
        for p in self.procs:
            self.end(p)
        for f in self.files:
            f.close()


class Probe:
    """A node in the test process: publishers, subscribers and service calls on demand."""

    def __init__(self, domain: int, ns: str) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("probe", namespace=ns, context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.got: dict[str, list] = {}

    def listen(self, kind: type, topic: str, qos=10) -> list:
        self.got[topic] = []
        self.node.create_subscription(kind, topic, lambda msg: self.got[topic].append(msg), qos)
        return self.got[topic]

    def spin(self, seconds: float, until=lambda: False, each=None, period: float = 0.05) -> bool:
        end, last = time.monotonic() + seconds, -math.inf
        while time.monotonic() < end:
            if each is not None and time.monotonic() - last >= period:
                each()
                last = time.monotonic()
            self.executor.spin_once(timeout_sec=0.01)
            if until():
                return True
        return until()

    def call(self, srv_type: type, name: str, request, timeout: float = 10.0):
        client = self.node.create_client(srv_type, name)
        assert client.wait_for_service(timeout_sec=timeout), f"no service {name}"
        future = client.call_async(request)
        self.spin(timeout, until=future.done)
        assert future.done(), f"{name} did not answer"
        return future.result()

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


def nodes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[tuple[Procs, Probe, str]]:
    """The ``ros`` fixture's body: (processes, probe, namespace) on a DDS domain of this
    test's own, each ended after the test."""
    try:
        from sidestep.ros2.env import DEFAULTS, import_rclpy

        import_rclpy()
    except ImportError as e:
        pytest.skip(f"rclpy cannot be loaded: {e}")
    for k, v in DEFAULTS.items():
        monkeypatch.setenv(k, os.environ.get(k, v))
    # one DDS domain per pytest-xdist worker (within 1…101, the safe range), so that two
    # simulators' /clock never meet; the namespace keeps the rest apart as well
    worker = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw") or 0)
    domain = 1 + (os.getppid() % 5) * 20 + worker % 20
    ns = f"/t{os.getpid()}"
    procs = Procs(tmp_path, domain)
    probe = Probe(domain, ns)
    yield procs, probe, ns
    procs.close()
    probe.close()


def outcome(procs: Procs, name: str) -> dict:
    return json.loads(procs.text(name))


def closed_loop(ros, scenario: str, controller: list[str], sets: list[str]) -> tuple[dict, list]:
    """Run ``sidestep ros2 sim`` (lockstep, as fast as it goes) and a controller node on sim
    time in the probe's namespace; the sim's outcome and the controller's status messages."""
    from std_msgs.msg import String

    from sidestep.ros2.controller_node import LATCHED

    procs, probe, ns = ros
    status = probe.listen(String, "status", LATCHED)
    plans = probe.listen(__import__("nav_msgs.msg", fromlist=["Path"]).Path, "plan")
    common = ["--ros-args", "-r", f"__ns:={ns}"]
    ctl = procs.start(
        "ctl",
        "controller",
        *controller,
        *[f"--set={s}" for s in sets],
        "--set=node.stamped=true",
        *common,
        "-p",
        "use_sim_time:=true",
    )
    # the probe hears the controller's plan only once DDS has matched the two; on a busy
    # machine that can take longer than a lockstep run lasts, so the sim starts after it
    plan_topic = f"{ns}/plan"
    assert probe.spin(30, until=lambda: probe.node.count_publishers(plan_topic) > 0)
    sim = procs.start(
        "sim",
        "sim",
        scenario,
        "--speed",
        "0",
        "--lockstep",
        "--stamped",
        "--json",
        "--reply-timeout",
        "2",
        *common,
    )
    yield_time = time.monotonic() + 90
    while sim.poll() is None and time.monotonic() < yield_time:
        probe.spin(0.2)
    assert sim.poll() == 0, procs.text("sim", "err")[-2000:]
    probe.spin(3.0, until=lambda: any('"reached"' in s.data for s in status))
    assert procs.end(ctl) == 0, procs.text("ctl", "err")[-2000:]
    assert plans and max(len(p.poses) for p in plans) > 1  # the chosen arc or band, for RViz
    return outcome(procs, "sim"), [json.loads(s.data) for s in status]
