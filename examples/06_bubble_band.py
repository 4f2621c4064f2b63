"""A bubble band on mitjans_multi: the band drawn at chosen instants over the trajectory
(Mitjans 2014's figure 1.4). Headless; writes out/06_bubble_band.png.

    PYTHONPATH=src python examples/06_bubble_band.py
"""

from __future__ import annotations

import sidestep
from sidestep.plot import save
from sidestep.plot.band import plot_band_episode

scenario = sidestep.load("mitjans_multi")
sim = scenario.simulator(controller="bubble_band", prior_map="world", sim={"record_info": True})
(episode,) = sim.run()
print(episode.status, episode.reason, episode.extra)

ax = plot_band_episode(episode, sim.world, at=(0.0, 3.0, 6.0), title="bubble band on mitjans_multi")
print("wrote", save(ax.figure, "out/06_bubble_band.png"))
