"""Test configuration: import the package from this checkout's ``src``."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
os.environ.setdefault("MPLBACKEND", "Agg")
# the MPC's ddp compiles each new problem shape (10-30 s) by default; tests run it interpreted
# unless they ask for the compiler (tests/controllers/mpc/test_mpc_jit.py)
os.environ.setdefault("SIDESTEP_JIT", "0")
