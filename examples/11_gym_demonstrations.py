"""Demonstrations from a classic controller, collected through the Gymnasium environment.

The dynamic window (``dwa``) drives the robot of ``sidestep/Navigate-v0`` through forests (a
new one per seed); every step's observation vector, the action the controller's command maps
to, the reward and the episode ends are kept — a data set for imitation learning — in
``out/11_demonstrations.npz``, with a frame of the last episode in ``out/11_last_frame.png``.
"""

import os
from pathlib import Path

import gymnasium
import numpy as np

import sidestep.envs  # noqa: F401 - registers sidestep/Navigate-v0
from sidestep.envs import ControllerPolicy

quick = bool(os.environ.get("SIDESTEP_QUICK"))  # the test suite's short run
Path("out").mkdir(exist_ok=True)

env = gymnasium.make(
    "sidestep/Navigate-v0",
    forest=0.15,
    render_mode="rgb_array",
    sim={"t_max": 16.0 if quick else 60.0},
)
policy = ControllerPolicy(env, "dwa")
data: dict[str, list] = {"obs": [], "action": [], "reward": [], "terminated": [], "truncated": []}
for seed in range(1 if quick else 20):
    obs, info = env.reset(seed=seed)
    done = False
    while not done:
        action = policy(obs)
        next_obs, reward, terminated, truncated, info = env.step(action)
        for key, value in zip(data, (obs, action, reward, terminated, truncated)):
            data[key].append(value)
        obs, done = next_obs, terminated or truncated
    m = info["metrics"]
    print(
        f"seed {seed:2d}: {info['status']:8} after {m['duration']:5.2f} s, "
        f"path {m['path_length']:.2f} m"
    )

arrays = {k: np.asarray(v) for k, v in data.items()}
np.savez_compressed("out/11_demonstrations.npz", **arrays)
print(
    f"{len(arrays['obs'])} transitions: observations {arrays['obs'].shape}, "
    f"actions {arrays['action'].shape} -> out/11_demonstrations.npz"
)

import matplotlib.pyplot as plt

plt.imsave("out/11_last_frame.png", env.render())
env.close()
