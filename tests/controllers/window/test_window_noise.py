"""The window methods on a noisy lidar: a scan that declares its range noise is filtered by the
running median of ``scan_median`` beams (perception/scan_filter.py) and the clearance allows
``noise_allowance`` times the noise left; an exact scan is used as it is."""

from __future__ import annotations

import numpy as np
import pytest
from _worlds import slot

from sidestep.scenarios import parse

SIGMA = 0.015  # m: the Jackal preset's lidar (Hokuyo UTM-30LX, ±30 mm taken as 2σ)


def _slot(noise: float, spare: float = 0.03):
    """The slot of ``tests/_worlds.py``: 1 cm beyond dwa's clearance on either side at the
    default ``spare``; the robot drives straight at it."""
    return parse(slot(noise, spare), "slot")


@pytest.mark.parametrize("seed", [0, 1])
def test_with_range_noise_the_filtered_window_passes_a_slot_the_raw_window_refuses(seed: int):
    """The raw returns on the slot's jambs, 1 cm beyond the grown disc, read inside it one in
    four (σ 15 mm): every forward arc approaches one of them and the robot stops in front of
    the slot. The median of 5 beams leaves them ≈ 8 mm of spread, and it drives through."""
    sc = _slot(SIGMA)
    bare = {"scan_median": 1, "noise_allowance": 0.0}
    (raw,) = sc.run(controller="dwa", params=bare, seed=seed)
    assert raw.status == "stuck", raw.reason
    assert raw.x[:, 0].max() < 0.0  # it never entered the slot
    (ep,) = sc.run(controller="dwa", params={"noise_allowance": 0.0}, seed=seed)
    assert ep.status == "reached", ep.reason
    assert ep.clearance.min() > 0.015  # the filtered ranges still keep it off the jambs


def test_allowing_the_noise_left_passes_a_slot_the_median_alone_refuses():
    """5 mm beyond the clearance on either side, the filtered jambs' nearest returns still read
    inside the grown disc; the clearance less the median's σ (≈ 8 mm) lets the robot through,
    and the nearest of the noisy returns keeps it 2 cm off the jambs all the same."""
    sc = _slot(SIGMA, spare=0.025)
    (median,) = sc.run(controller="dwa", params={"noise_allowance": 0.0}, seed=0)
    assert median.status == "stuck", median.reason
    (ep,) = sc.run(controller="dwa", seed=0)
    assert ep.status == "reached", ep.reason
    assert ep.clearance.min() > 0.015


def test_an_exact_scan_is_not_filtered():
    """Without declared noise the window sees the scan as it is: the run is the one without
    the filter, bit for bit."""
    sc = _slot(0.0)
    (ep,) = sc.run(controller="dwa", seed=0)
    (off,) = sc.run(controller="dwa", params={"scan_median": 1, "noise_allowance": 0.0}, seed=0)
    assert ep.status == "reached", ep.reason
    assert np.array_equal(ep.x, off.x) and np.array_equal(ep.u, off.u)


def test_an_even_median_is_refused():
    from sidestep.controllers import make
    from sidestep.core.errors import ParameterError

    with pytest.raises(ParameterError, match="scan_median"):
        make("dwa", scan_median=4)
