"""The Vector Field Histogram family in the cul-de-sac: VFH+ takes the locally best valley into
the dead end and stalls; VFH*'s look-ahead tree sees that the valley closes and goes round.

Prints a table and writes the trajectory beside the polar histogram (Mitjans 2014's fig. 1.3).
"""

from __future__ import annotations

import sidestep
from sidestep.plot import save
from sidestep.plot.vfh import figure_histogram
from sidestep.sim.metrics import format_table

scenario = sidestep.load("vfh_dead_end")
rows = []
for name, params in (("vfh_plus", {}), ("vfh_star", {"n_g": 3})):
    sim = scenario.simulator(name, params, sim={"record_info": True})
    (ep,) = sim.run()
    m = ep.metrics()
    rows.append(
        {
            "controller": name,
            "status": ep.status,
            "time": m["time_to_goal"],
            "path_length": m["path_length"],
            "compute_ms": m["compute_ms_median"],
        }
    )
    save(figure_histogram(ep, sim.world, at=min(4.0, float(ep.t[-1]))), f"out/09_{name}.png")
print(format_table(rows))
