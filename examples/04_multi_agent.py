"""Four robots trading places: each one is a disc to the others' sensors.

ORCA (van den Berg et al. 2011) tracks the other robots in its scan and takes half of each
avoidance, trusting the other to take the rest; the robots turn a little right of the goal, so
the meeting in the middle becomes a roundabout rather than a standstill.
"""

import os

import sidestep
from sidestep import plot

sim = sidestep.load("swap").simulator("orca")
episodes = sim.run()
for ep in episodes:
    print(f"{ep.agent:>5}: {ep.status:8} {ep.reason}")
plot.save(plot.figure(episodes, sim.world, title="swap: ORCA"), "out/04_swap.png")
plot.animate(
    episodes,
    sim.world,
    "out/04_swap.gif",
    max_frames=20 if os.environ.get("SIDESTEP_QUICK") else 60,
)
if {ep.status for ep in episodes} != {"reached"}:
    raise SystemExit("not every robot traded places")
