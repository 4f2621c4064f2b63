"""The Bug family on the built-in scenarios: Bug1, Bug2, TangentBug and Mitjans 2014's own Bug.

Prints each one's status, path length and path-length ratio (path over the shortest
collision-free path), and writes one figure per scenario with the paths coloured by mode.

    python examples/07_bug_family.py [output-folder]
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import sidestep
from sidestep.plot import save
from sidestep.plot.bug import plot_bug_family
from sidestep.sim.episode import path_length_ratio
from sidestep.sim.metrics import format_table

BUGS = ("bug1", "bug2", "tangent_bug", "bug_mitjans")
# Bug1 goes once round every obstacle it meets: it vouches for that arc as progress
# (Controller.progress), so the scenarios' own stuck windows apply
SIM = {"record_info": True}


def main(
    out: Path,
    scenarios: tuple[str, ...] = ("mitjans_bug", "mitjans_multi", "u_trap", "goal_enclosed"),
) -> list[dict]:
    rows = []
    for name in scenarios:
        scenario = sidestep.load(name)
        episodes = []
        for controller in BUGS:
            sim = scenario.simulator(controller, sim=SIM)
            (ep,) = sim.run()
            episodes.append(ep)
            m = ep.metrics()
            rows.append(
                {
                    "scenario": name,
                    "controller": controller,
                    "status": ep.status,
                    "path_length": m["path_length"],
                    "ratio": path_length_ratio(ep, sim.world),
                }
            )
        save(plot_bug_family(episodes, sim.world, title=name), out / f"bug_family_{name}.png")
    print(format_table(rows))
    return rows


if __name__ == "__main__":
    quick = (
        ("mitjans_bug",) if os.environ.get("SIDESTEP_QUICK") else None
    )  # the test suite's short run
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out")
    main(out, quick) if quick else main(out)
