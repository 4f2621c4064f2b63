"""How far a study is: which trials are finished, the best trial so far, and the line on stderr
that says it while a tune runs (:class:`Progress`). The report (:mod:`.report`) reads the best
trial the same way."""

from __future__ import annotations

import math
import time
from typing import Any, Protocol

from .split import Split


class _Setup(Protocol):
    """What :class:`Progress` reads of a tune (a :class:`~sidestep.tune.study.Setup`)."""

    controller: str
    split: Split
    trials: int


def finished(t: Any) -> bool:
    """Complete, pruned, or failed for its parameters — not a trial that was interrupted."""
    from optuna.trial import TrialState

    return t.state in (TrialState.COMPLETE, TrialState.PRUNED) or (
        t.state == TrialState.FAIL and "invalid" in t.user_attrs
    )


def best_trial(study: Any) -> Any | None:
    """The best complete trial: highest objective, ties broken by the shorter mean time to goal
    (then the earlier trial); with two objectives, chosen so on the Pareto front."""
    from optuna.trial import TrialState

    pool = (
        study.best_trials
        if len(study.directions) > 1
        else study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    )
    if not pool:
        return None

    def key(t: Any) -> tuple[float, float, int]:
        tm = t.user_attrs.get("mean_time")
        return (t.values[0], -(tm if tm is not None else math.inf), -t.number)

    return max(pool, key=key)


class Progress:
    """A line on stderr: trials finished of N, the running one's chunk, the best so far."""

    def __init__(self, setup: _Setup, enabled: bool | None) -> None:
        import sys

        self.setup, self.t0 = setup, time.monotonic()
        self.tty = sys.stderr.isatty() if enabled is None else enabled
        self.stream = sys.stderr
        self.enabled = enabled is not False

    def line(self, study: Any, trial: int | None, chunk: int | None) -> str:
        from collections import Counter

        trials = study.get_trials(deepcopy=False)
        done = sum(finished(t) for t in trials)
        n, width = self.setup.trials, 20
        fill = int(round(min(done, n) / n * width)) if n else width
        states = Counter(t.state.name.lower() for t in trials if finished(t))
        best = best_trial(study)
        best_s = f"best {best.values[0]:.4f} (trial {best.number})" if best else "best –"
        now = (
            f"  trial {trial} chunk {chunk + 1}/{len(self.setup.split.chunks)}"
            if trial is not None and chunk is not None
            else ""
        )
        counts = " ".join(f"{k} {v}" for k, v in sorted(states.items()))
        return (
            f"tune {self.setup.controller} [{'#' * fill}{'.' * (width - fill)}] {done}/{n}"
            f" ({counts}){now}  {best_s}  {time.monotonic() - self.t0:.0f} s"
        )

    def show(self, study: Any, trial: int | None = None, chunk: int | None = None) -> None:
        if not self.enabled:
            return
        if self.tty:
            self.stream.write("\r\x1b[2K" + self.line(study, trial, chunk))
        elif trial is None:  # a log: one line per finished trial
            self.stream.write(self.line(study, None, None) + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()


__all__ = ["Progress", "best_trial", "finished"]
