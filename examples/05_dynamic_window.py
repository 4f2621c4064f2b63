"""The dynamic window in the U trap: plain dwa is stuck, global_dwa (NF1) gets out.

PYTHONPATH=src python examples/05_dynamic_window.py [out_dir]
"""

from __future__ import annotations

import sys
from pathlib import Path

import sidestep
from sidestep import plot
from sidestep.plot import velocity_space


def main(out: Path) -> None:
    scenario = sidestep.load("u_trap")
    world = scenario.world()
    for name in ("dwa", "global_dwa", "cvm"):
        (ep,) = scenario.run(controller=name, seed=0, sim={"record_info": True})
        print(f"{name:<11} {ep.status:<8} {ep.reason}")
        plot.save(plot.figure(ep, world, title=f"{name} on u_trap"), out / f"{name}_u_trap.png")
        k = min(60, len(ep.info) - 1)
        plot.save(velocity_space.figure(ep, k, world), out / f"{name}_velocity_space.png")


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/examples"))
