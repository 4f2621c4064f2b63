"""Benchmark data that travels with the package (read-only files, no code below them).

- ``barn_train.npz``: 250 of the 300 BARN worlds (Perille et al., "Benchmarking Metric Ground
  Navigation", SSRR 2020), the training split of the BARN Challenge; the 50 worlds of its public
  test set (indices 0, 6, 12, …, 294) are left out.
- ``dynabarn_train.json``: 30 of the 60 DynaBARN worlds (Nair et al., "DynaBARN: Benchmarking
  Metric Ground Navigation in Dynamic Environments", SSRR 2022), the even indexes 300–358; the
  odd ones are left out.

Both were rebuilt from the world files and obstacle plugins of the public BARN Challenge
repository (MIT licence); ``README.md`` beside this file gives the formats and the rules.
``--data FILE`` (or ``$SIDESTEP_BARN``) still names another file of the same format.

Layer: the bottom, beside core; files only. May import: nothing of sidestep's.
"""

from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).resolve().parent

BARN_TRAIN = "barn_train.npz"
DYNABARN_TRAIN = "dynabarn_train.json"


def path(name: str) -> Path:
    """The file ``name`` of this folder (``BARN_TRAIN``, ``DYNABARN_TRAIN``) on disk."""
    p = HERE / name
    if not p.is_file():
        raise FileNotFoundError(
            f"{p}: not among sidestep's data files ({BARN_TRAIN}, "
            f"{DYNABARN_TRAIN}); reinstall the package"
        )
    return p


def barn_train() -> Path:
    """The BARN training split, ``barn_train.npz``."""
    return path(BARN_TRAIN)


def dynabarn_train() -> Path:
    """The DynaBARN training split, ``dynabarn_train.json``."""
    return path(DYNABARN_TRAIN)


__all__ = ["BARN_TRAIN", "DYNABARN_TRAIN", "barn_train", "dynabarn_train", "path"]
