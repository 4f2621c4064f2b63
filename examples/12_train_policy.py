"""A small policy trained with stable-baselines3 (PPO) in ``sidestep/Navigate-v0``, compared
with the random policy and a classic controller (``dwa``) on the same held-out forests.

Needs the ``rl`` extra (``pip install "sidestep[rl]"``: stable-baselines3 and PyTorch). Without
it the example says so, evaluates the two baselines alone and exits normally. The figure of
the success rates and mean returns is ``out/12_policies.png``. SIDESTEP_QUICK (the test
suite) trains for a few hundred steps only: a smoke run, not a trained policy.
"""

import os
from pathlib import Path

import gymnasium
import numpy as np

import sidestep.envs  # noqa: F401 - registers sidestep/Navigate-v0
from sidestep.envs import ControllerPolicy

quick = bool(os.environ.get("SIDESTEP_QUICK"))
Path("out").mkdir(exist_ok=True)
OPTIONS = {"forest": 0.15, "sim": {"t_max": 6.0 if quick else 40.0}}
HELD_OUT = range(10_000, 10_002 if quick else 10_020)  # seeds never seen in training


def evaluate(act, env) -> tuple[float, float]:
    """Success rate and mean return of ``act(obs, env)`` over the held-out forests."""
    wins, returns = 0, []
    for seed in HELD_OUT:
        obs, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            obs, r, terminated, truncated, info = env.step(act(obs, env))
            total, done = total + r, terminated or truncated
        wins += info["status"] == "reached"
        returns.append(total)
    return wins / len(HELD_OUT), float(np.mean(returns))


results = {}
env = gymnasium.make("sidestep/Navigate-v0", **OPTIONS)
env.action_space.seed(0)
results["random"] = evaluate(lambda obs, e: e.action_space.sample(), env)
dwa = ControllerPolicy(env, "dwa")
results["dwa"] = evaluate(lambda obs, e: dwa(obs), env)

try:
    from stable_baselines3 import PPO
except ImportError:
    print(
        'stable-baselines3 is not installed (pip install "sidestep[rl]"): '
        "no policy trained, the baselines alone"
    )
else:
    steps = 256 if quick else 200_000
    train = gymnasium.make("sidestep/Navigate-v0", **OPTIONS)
    model = PPO(
        "MlpPolicy", train, n_steps=128 if quick else 2048, batch_size=64, seed=0, verbose=0
    )
    model.learn(total_timesteps=steps)
    results[f"PPO ({steps:,} steps)"] = evaluate(
        lambda obs, e: model.predict(obs, deterministic=True)[0], env
    )

for name, (success, ret) in results.items():
    print(f"{name:>22}: success {success:4.0%}, mean return {ret:7.2f}")

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.5))
names = list(results)
a1.bar(names, [results[n][0] for n in names], color="tab:green")
a1.set_ylabel("success rate")
a2.bar(names, [results[n][1] for n in names], color="tab:blue")
a2.set_ylabel("mean return")
for ax in (a1, a2):
    ax.tick_params(axis="x", labelrotation=15)
fig.suptitle(f"held-out forests ({len(HELD_OUT)} seeds)")
fig.tight_layout()
fig.savefig("out/12_policies.png")
