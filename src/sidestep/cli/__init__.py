"""The ``sidestep`` command line: :mod:`.app` (scenarios, controllers, schema, run) and one
module per adapter's commands (:mod:`.bench`, :mod:`.logs` (replay, record), :mod:`.ros2`,
:mod:`.tune`), with the report of a run in :mod:`.report`.

The top layer: it may import every other; nothing imports it. Each command imports what it
runs when it runs, so ``sidestep --help`` stays light.
"""

from __future__ import annotations

from .app import main

__all__ = ["main"]
