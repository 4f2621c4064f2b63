"""A controller on its own, as on a robot: no simulator, no scenario file.

A robot's driver gives a pose estimate (odometry or localisation), the velocity it is moving
at and a laser scan as two arrays, ranges and beam angles. Here a few lines of numpy stand in
for both: a unicycle integrated by hand and a 180-beam scan of one round post, cast by hand.
Each control period builds an :class:`~sidestep.Observation` from them, asks the dynamic
window for a command and applies it. Headless; writes the command log to
out/10_commands.csv.
"""

from pathlib import Path

import numpy as np

import sidestep

POST, POST_RADIUS = np.array([1.5, 0.1]), 0.3  # what the laser sees (m)
MAX_RANGE = 3.0  # m
ANGLES = np.linspace(-np.pi / 2, np.pi / 2, 180)  # beam angles in the robot frame (rad)
DT = 0.1  # control period (s)


def laser(pose: np.ndarray) -> np.ndarray:
    """Ranges (m) of every beam to the post: the nearest root of |p + s·d − c| = r, s ≥ 0."""
    d = np.stack([np.cos(pose[2] + ANGLES), np.sin(pose[2] + ANGLES)], axis=1)
    m = pose[:2] - POST
    b = d @ m
    disc = b**2 - (m @ m - POST_RADIUS**2)
    s = -b - np.sqrt(np.maximum(disc, 0.0))
    return np.where((disc > 0) & (s > 0), np.minimum(s, MAX_RANGE), MAX_RANGE)


# or any other that reads a scan: make("vfh_plus"), make("potential_field", sensing="scan")
controller = sidestep.make("dwa")
robot = sidestep.RobotModel(
    sidestep.Unicycle(max_speed=0.6, max_omega=1.5, max_accel=1.0), radius=0.2
)
goal = np.array([3.0, 0.0])
controller.reset(goal, robot)

pose = np.array([0.0, 0.0, 0.0])  # x, y (m), heading (rad)
velocity = np.zeros(2)  # v (m/s), ω (rad/s): the command applied last period
log = []
for k in range(300):
    ranges = laser(pose)
    scan = sidestep.Scan(angles=ANGLES, ranges=ranges, max_range=MAX_RANGE, hit=ranges < MAX_RANGE)
    obs = sidestep.Observation(
        t=k * DT, pose=pose.copy(), velocity=velocity.copy(), goal=goal, dt=DT, scan=scan
    )
    v, w = controller.compute(obs)
    if k % 10 == 0:
        print(
            f"t = {k * DT:4.1f} s  pose ({pose[0]:5.2f}, {pose[1]:5.2f}, {pose[2]:5.2f})  "
            f"command v = {v:.2f} m/s, ω = {w:+.2f} rad/s  nearest {ranges.min():.2f} m"
        )
    log.append((k * DT, *pose, v, w))
    # the robot's side: its motors realise (v, ω) for one period (Euler step of the unicycle)
    pose = pose + DT * np.array([v * np.cos(pose[2]), v * np.sin(pose[2]), w])
    velocity = np.array([v, w])
    if np.linalg.norm(pose[:2] - POST) < POST_RADIUS + robot.radius:
        raise SystemExit(f"hit the post at t = {k * DT:.1f} s")
    if np.linalg.norm(pose[:2] - goal) < 0.1:
        print(f"reached the goal at t = {(k + 1) * DT:.1f} s")
        break
else:
    raise SystemExit("did not reach the goal in 30 s")

Path("out").mkdir(exist_ok=True)
np.savetxt(
    "out/10_commands.csv", log, fmt="%.4f", delimiter=",", header="t,x,y,theta,v,omega", comments=""
)
print("wrote out/10_commands.csv")
