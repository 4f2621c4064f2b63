"""A bare install (``pip install -e .``, no extra) runs every command and every controller.

Each check runs in a fresh interpreter in which the optional extras' packages cannot be imported
(an import hook refuses them, as they would be absent from a bare environment), so a module that
imports one at the top level, or a registry that imports every module it finds, fails here
first. ``.ci/run`` also runs the README's set-up-and-run command in a really bare environment.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# the packages that only the optional extras bring (fast, bench, logs, envs, tune, rl, ros, test)
EXTRAS_ONLY = (
    "numba",
    "llvmlite",
    "dask",
    "distributed",
    "pandas",
    "rosbags",
    "foxglove",
    "mcap",
    "mcap_ros2",
    "gymnasium",
    "pettingzoo",
    "optuna",
    "stable_baselines3",
    "torch",
    "rclpy",
    "pyrvo",
    "jsonschema",
    "hypothesis",
)

BARE = f"""
import sys
BLOCKED = {EXTRAS_ONLY!r}

class Bare:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {{name!r}} (a bare install)", name=name)
        return None

sys.meta_path.insert(0, Bare())
sys.path.insert(0, {str(ROOT / "src")!r})
"""


def _bare(code: str, tmp_path: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "SIDESTEP_KERNELS"}
    env["MPLBACKEND"] = "Agg"
    return subprocess.run(
        [sys.executable, "-c", BARE + code],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        timeout=600,
    )


def test_the_readme_demo_and_the_listings_run_without_any_extra(tmp_path: Path) -> None:
    out = _bare(
        """
from sidestep.cli.app import main
for argv in (["controllers"], ["scenarios"], ["run", "mitjans_bug", "--plot", "mitjans_bug.png"],
             ["bench", "builtin", "-c", "dwa", "--seeds", "1", "--no-plots", "--out", "b", "-q"]):
    rc = main(argv)
    assert rc == 0, (argv, rc)
print("extras imported:", sorted(m for m in sys.modules if m.split(".")[0] in BLOCKED))
""",
        tmp_path,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert "reached" in out.stdout and "extras imported: []" in out.stdout
    assert (tmp_path / "mitjans_bug.png").stat().st_size > 10_000
    assert (tmp_path / "b" / "summary.csv").is_file()


def test_every_controller_drives_the_demo_without_any_extra(tmp_path: Path) -> None:
    """Each registered controller, built by name with its defaults, runs the demo scenario to
    an outcome of its own (the numpy kernels stand in for the compiled ones)."""
    out = _bare(
        """
import json, sidestep
from sidestep.controllers import names
statuses = {}
for name in names():
    sim = sidestep.load("mitjans_bug").simulator(controller=name, seed=0)
    episode, = sim.run()
    statuses[name] = episode.status
print(json.dumps(statuses))
""",
        tmp_path,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    statuses = json.loads(out.stdout.strip().splitlines()[-1])
    assert {"dwa", "mppi", "mpc", "potential_field", "bug2", "vfh_plus", "orca"} <= set(statuses)
    assert "error" not in statuses.values(), statuses
    assert statuses["mppi"] == statuses["dwa"] == statuses["potential_field"] == "reached"


@pytest.mark.parametrize(
    "argv, needs",
    [
        (["tune", "potential_field", "barn", "--trials", "1"], "sidestep[tune]"),
        (["replay", "run.mcap", "-c", "dwa"], "sidestep[logs]"),
        (["ros2", "sim", "mitjans_bug"], "sidestep[ros]"),
    ],
)
def test_an_adapter_without_its_extra_names_the_extra_in_one_line(
    tmp_path: Path, argv: list[str], needs: str
) -> None:
    (tmp_path / "run.mcap").write_bytes(b"")
    out = _bare(
        f"""
from sidestep.cli.app import main
sys.exit(main({json.dumps(argv)}))
""",
        tmp_path,
    )
    assert out.returncode == 2, (out.stdout[-500:], out.stderr[-2000:])
    assert needs in out.stderr and "Traceback" not in out.stderr
