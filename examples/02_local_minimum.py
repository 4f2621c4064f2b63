"""The potential field's local minimum (Mitjans 2014's paper, configurations 1 and 2).

On both trap scenarios the attraction and the repulsion end parallel and equal and the robot
stops: the simulator ends the run `stuck`, with the reason.
"""

import numpy as np

import sidestep
from sidestep import plot

for name in ("pf_trap_wall", "pf_trap_symmetric"):
    sim = sidestep.load(name).simulator("potential_field", sim={"record_info": True})
    (ep,) = sim.run()
    last = ep.info[-1]
    print(f"{name}: {ep.status} ({ep.reason})")
    print(
        f"  |F_att| = {np.linalg.norm(last.f_att):.3f}, |F_rep| = {np.linalg.norm(last.f_rep):.3f}, "
        f"|F| = {np.linalg.norm(last.force):.4f}"
    )
    plot.save(plot.figure(ep, sim.world, title=f"{name}: potential field"), f"out/02_{name}.png")
