"""A robot around an obstacle in ten lines: load a scenario, run it, print, plot."""

import sidestep
from sidestep import plot

scenario = sidestep.load("mitjans_bug")
sim = scenario.simulator(controller="potential_field", seed=0)
(episode,) = sim.run()
print(episode.status, "-", episode.reason)
print({k: round(v, 3) for k, v in episode.metrics().items() if isinstance(v, float)})
plot.save(plot.figure(episode, sim.world, rays_at=[2.0]), "out/01_first_run.png")
