"""Build a world, a robot and its sensors in Python instead of YAML."""

import numpy as np

import sidestep
from sidestep import plot

world = sidestep.World.from_shapes(
    [sidestep.rectangle((0.0, 0.3), (0.6, 1.2)), sidestep.Circle((1.8, -0.4), 0.35)], margin=0.1
)
robot = sidestep.Agent(
    controller=sidestep.make("potential_field", sensing="scan", k_rep=0.4),
    start=[-2.5, 0.0, 0.0],
    goal=[3.0, 0.2],
    dynamics=sidestep.Unicycle(max_speed=0.8, max_omega=2.0),
    radius=0.15,
    sensors={"scan": sidestep.RangeFinder(n_beams=90, max_range=2.0, noise_std=0.01)},
)
sim = sidestep.Simulator(world, [robot], sidestep.SimConfig(dt=0.05, t_max=40), seed=7)
while not sim.done:  # the closed loop, one step at a time
    sim.step()
(episode,) = sim.episodes()
print(
    episode.status,
    f"{episode.metrics()['path_length']:.2f} m",
    f"min clearance {np.min(episode.clearance):.2f} m",
)
plot.save(plot.figure(episode, world, rays_at=[3.0]), "out/03_python_world.png")
