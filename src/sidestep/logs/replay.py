"""Replaying a bag through a controller, open loop.

For each recorded scan k at stamp t_k the controller is given what the robot had then:

    pose_k, velocity_k = odometry interpolated to t_k      (:mod:`.odometry`)
    u_k = controller.compute(observe(t_k, pose_k, velocity_k, goal, dt, scan_k, goal_tolerance))

and its command (in unicycle terms, v and ω) is set beside the one the robot recorded: the
first command stamped at or after t_k and before t_{k+1} (the answer to that scan), NaN when
none. The robot does not move by the computed commands (open loop): the replay asks what the
controller would have said, step by step, to what the robot saw. ``dt`` is the median scan
period; ``goal_tolerance`` the simulator's default unless one is given; the goal is the bag's
last ``goal_pose`` (beside the scan topic: ``/east/goal_pose`` for ``/east/scan``) unless one
is given; the robot model is the one a sidestep recording keeps in the bag's metadata, else a
unicycle of radius 0.2 m, either overridden by ``robot`` settings. Scans outside the odometry's
time span are skipped (no
extrapolation) and counted.
"""

from __future__ import annotations

import csv
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np

from ..controllers import make
from ..controllers.base import ControllerFailure
from ..controllers.observation import GOAL_TOLERANCE, observe
from ..core.errors import ParameterError
from ..core.params import Invalid, validate
from ..robot.dynamics import MODELS, RobotModel
from .bag import BagData, BagError, read_bag
from .odometry import interpolate_odometry

CSV_COLUMNS = ["t", "v_recorded", "omega_recorded", "v", "omega", "closest", "compute_time"]


@dataclass(eq=False)
class ReplayResult:
    """Per replayed scan: ``t`` (s), the recorded and computed commands (n, 2) [v, ω], the
    closest return (m, NaN without one), compute time (s); the poses replayed (n, 3)."""

    bag: BagData
    controller: str
    params: dict[str, Any]
    goal: np.ndarray
    t: np.ndarray
    recorded: np.ndarray
    computed: np.ndarray
    closest: np.ndarray
    compute_time: np.ndarray
    pose: np.ndarray
    index: np.ndarray  # the bag's scan index of each row
    skipped: int = 0  # scans outside the odometry's time span
    ended: str = ""  # why the replay stopped early (the controller failed or raised), or ''
    wall_time: float = 0.0  # s, reading the bag and replaying it
    infos: list[Any] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """Agreement of the commands (RMS and largest difference, correlation, per v and ω)
        over the rows with a recorded command, and the compute time (median, p95, ms)."""
        ok = np.isfinite(self.recorded).all(axis=1)
        out: dict[str, Any] = {
            "scans": len(self.t),
            "skipped": self.skipped,
            "with_recorded_command": int(ok.sum()),
            "duration_s": float(self.t[-1] - self.t[0]) if len(self.t) else 0.0,
        }
        for j, name in enumerate(("v", "omega")):
            a, b = self.recorded[ok, j], self.computed[ok, j]
            d = b - a
            out[f"{name}_rms_diff"] = float(np.sqrt(np.mean(d**2))) if d.size else float("nan")
            out[f"{name}_max_diff"] = float(np.max(np.abs(d))) if d.size else float("nan")
            out[f"{name}_corr"] = (
                float(np.corrcoef(a, b)[0, 1])
                if d.size > 1 and a.std() > 0 and b.std() > 0
                else float("nan")
            )
        ct = self.compute_time * 1e3
        out["compute_ms_median"] = float(np.median(ct)) if ct.size else float("nan")
        out["compute_ms_p95"] = float(np.percentile(ct, 95)) if ct.size else float("nan")
        out["real_time_factor"] = (
            out["duration_s"] / self.wall_time if self.wall_time > 0 else float("nan")
        )
        if self.ended:
            out["ended"] = self.ended
        if self.bag.note:
            out["note"] = self.bag.note
        return out


def robot_from(meta: Mapping[str, Any], settings: Mapping[str, Any], agent: str = "") -> RobotModel:
    """The robot model of a recording's ``meta`` (see :func:`.record.robot_meta`) with
    ``settings`` (``model``, ``radius``, ``footprint`` or a dynamics parameter) over it;
    ``agent`` picks one robot of a recording of several (by default the first)."""
    base = dict(meta.get("robot") or {})
    if meta.get("agents"):
        mine = [a for a in meta["agents"] if a.get("agent") == agent] or meta["agents"][:1]
        base = dict(mine[0].get("robot") or {})
    model = settings.get("model", base.get("model", "unicycle"))
    if model not in MODELS:
        raise ParameterError(f"robot.model {model!r}: expected one of {', '.join(MODELS)}")
    dyn = dict(base.get("dynamics") or {}) if model == base.get("model", "unicycle") else {}
    dyn |= {k: v for k, v in settings.items() if k not in ("model", "radius", "footprint")}
    try:
        dynamics = validate(MODELS[model], dyn, "robot")
        body = {
            "radius": settings.get("radius", base.get("radius", 0.2)),
            "footprint": settings.get("footprint", base.get("footprint")),
        }
        return validate(RobotModel, {"dynamics": dynamics, **body}, "robot")
    except Invalid as e:
        raise ParameterError(f"{e.path}: {e}") from None


def _recorded(bag: BagData, scan_ns: np.ndarray) -> np.ndarray:
    """The first command at or after each scan's stamp and before the next scan's."""
    out = np.full((len(scan_ns), 2), np.nan)
    if not len(bag.cmd_ns):
        return out
    order = np.argsort(bag.cmd_ns, kind="stable")
    c_ns, cmd = bag.cmd_ns[order], bag.cmd[order]
    i = np.searchsorted(c_ns, scan_ns, side="left")
    nxt = np.append(scan_ns[1:], np.iinfo(np.int64).max)
    ok = i < len(c_ns)
    ok[ok] &= c_ns[i[ok]] < nxt[ok]
    out[ok] = cmd[i[ok]]
    return out


def replay(
    bag: str | Path | BagData,
    controller: str,
    params: Mapping[str, Any] | None = None,
    goal: Sequence[float] | None = None,
    robot: Mapping[str, Any] | None = None,
    scan: str = "/scan",
    odom: str = "/odom",
    cmd: str = "/cmd_vel",
    scan_offset: Sequence[float] | None = None,
    keep_info: bool = False,
    goal_tolerance: float = GOAL_TOLERANCE,
) -> ReplayResult:
    """Replay ``bag`` (a path or what :func:`~.bag.read_bag` read) through ``controller``
    (a registered name) with ``params``, toward ``goal`` within ``goal_tolerance`` (m); see
    the module docstring."""
    t_start = time.perf_counter()
    ns = scan.rsplit("/", 1)[0] if scan.count("/") > 1 else ""  # /east/scan: robot 'east'
    data = (
        bag
        if isinstance(bag, BagData)
        else read_bag(
            bag,
            scan,
            odom,
            cmd,
            goal=f"{ns}/goal_pose",
            scan_offset=None
            if scan_offset is None
            else cast("tuple[float, float, float]", tuple(scan_offset)),
        )
    )
    ctrl = make(controller, dict(params or {}))
    g = np.asarray(goal, dtype=float)[:2] if goal is not None else data.goal
    if g is None:
        raise BagError(f"{data.path}: no goal_pose in the bag; give one with --goal X,Y")
    needs = ctrl.needs - {"scan"}
    if needs:
        raise ParameterError(
            f"controller {controller!r} with these parameters reads "
            f"{', '.join(sorted(needs))}, which a bag does not hold"
        )
    model = robot_from(data.meta, robot or {}, ns.strip("/"))
    ctrl.reset(g, model)
    pose, twist, inside = interpolate_odometry(
        data.scan_ns / 1e9, data.odom_ns / 1e9, data.odom_pose, data.odom_twist
    )
    index = np.flatnonzero(inside)
    if not len(index):
        raise BagError(f"{data.path}: no scan lies within the odometry's time span")
    d_ns = np.diff(data.scan_ns)
    dt = float(np.median(d_ns)) / 1e9 if len(d_ns) else 0.1
    n = len(index)
    computed, ct, closest = np.full((n, 2), np.nan), np.zeros(n), np.full(n, np.nan)
    infos: list[Any] = []
    ended = ""
    rows = 0
    for row, k in enumerate(index):
        s = data.scans[k]
        obs = observe(
            float(data.scan_ns[k]) / 1e9,
            pose[k],
            twist[k],
            g,
            dt,
            {"scan": s},
            needs=ctrl.needs,
            goal_tolerance=goal_tolerance,
        )
        t0 = time.perf_counter()
        try:
            u = np.asarray(ctrl.compute(obs), dtype=float)
        except ControllerFailure as e:
            ended = f"{type(e).__name__} at t={obs.t:.3f} s: {e}"
            break
        except Exception as e:
            ended = f"controller raised {type(e).__name__} at t={obs.t:.3f} s: {e}"
            break
        ct[row] = time.perf_counter() - t0
        computed[row] = model.dynamics.to_unicycle(obs.pose, model.dynamics.clip(u))
        if s.hit.any():
            closest[row] = float(s.ranges[s.hit].min())
        if keep_info:
            infos.append(ctrl.info)
        rows = row + 1
    index = index[:rows]
    return ReplayResult(
        bag=data,
        controller=controller,
        params=dict(params or {}),
        goal=g,
        t=data.scan_ns[index] / 1e9,
        recorded=_recorded(data, data.scan_ns[index]),
        computed=computed[:rows],
        closest=closest[:rows],
        compute_time=ct[:rows],
        pose=pose[index],
        index=index,
        skipped=int(len(data.scans) - len(np.flatnonzero(inside))),
        ended=ended,
        wall_time=time.perf_counter() - t_start,
        infos=infos,
    )


def write_outputs(
    result: ReplayResult,
    out: str | Path,
    figure: bool = True,
    scans_at: Sequence[float] | None = None,
) -> list[Path]:
    """``OUT/replay.csv`` (and ``OUT/replay.png``), each written under a temporary name and
    renamed once every one is complete; on a failure none is left behind."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    targets = [out / "replay.csv"] + ([out / "replay.png"] if figure else [])
    temps = [p.with_name(f".{p.stem}.part{p.suffix}") for p in targets]
    try:
        with open(temps[0], "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(CSV_COLUMNS)
            for i in range(len(result.t)):
                w.writerow(
                    [
                        repr(float(result.t[i])),
                        *(repr(float(v)) for v in result.recorded[i]),
                        *(repr(float(v)) for v in result.computed[i]),
                        repr(float(result.closest[i])),
                        repr(float(result.compute_time[i])),
                    ]
                )
        if figure:
            from ..plot import save
            from ..plot.replay import replay_figure

            save(replay_figure(result, scans_at), temps[1])
        for tmp, p in zip(temps, targets):
            os.replace(tmp, p)
    except BaseException:
        for tmp in temps:
            tmp.unlink(missing_ok=True)
        raise
    return targets


__all__ = ["CSV_COLUMNS", "ReplayResult", "replay", "robot_from", "write_outputs"]
