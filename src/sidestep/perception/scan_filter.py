"""A range scan's noise, filtered where the range finder declares one: a running median over
neighbouring beams, each range moved by no more than the noise could have moved it.

A lidar's range noise draws each return a few σ short or long (the Hokuyo UTM-30LX: ±30 mm,
σ = 15 mm taken as half of it). A method that asks whether a disc grown by a few centimetres
stays off *every* return is ruled by the shortest of many noisy returns: of 20 beams on a
surface 4 cm beyond the disc of radius r + 2 cm, one or more reads inside it nine times in ten
(P(ε < −1.33σ) ≈ 0.09 per beam). The running median (Tukey, *Exploratory Data Analysis*, 1977,
ch. 7 "smoothing sequences"; the median filter of signal processing) over the w beams centred
on each one,

    r̃_i = median(r_{i−h}, …, r_{i+h}),   h = (w − 1)/2,

keeps a step between a near surface and a far one where it is (an edge survives a median
whose window it fills by more than half), and shrinks the noise of a smooth surface to
≈ σ·√(π/(2w)) (the median's asymptotic efficiency; 0.56σ for w = 5). ROS's ``laser_filters``
takes the same median per beam over successive scans in time (``LaserArrayFilter``,
``LaserMedianFilter``); across the beams of one sweep it needs no memory, and holds on a robot
that moves between the sweeps.

One choice beyond the median: each range moves by at most k·σ (k = ``bound``, 3 by default),

    r'_i = clip(r̃_i, r_i − kσ, r_i + kσ),

so that what noise cannot explain is kept: an obstacle narrower than h + 1 beams, which the
median alone would remove, is moved back by at most kσ, never erased. A miss (no return)
stays a miss and a hit a hit; the beams at the ends of a scan narrower than a full turn take
their window from the nearest beams (a full turn wraps around). A scan that declares no noise
(``noise_std`` 0) is returned as it is, the very object.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..sensors.range import Scan

BOUND = 3.0  # k: a range moves by at most k·σ


def median_ranges(ranges: np.ndarray, width: int, wrap: bool = False) -> np.ndarray:
    """The running median of ``ranges`` (B,) over windows of ``width`` (odd) beams centred on
    each one; the ends padded with the end beams, or around the turn where ``wrap``."""
    r = np.asarray(ranges, dtype=float)
    h = width // 2
    if h == 0 or len(r) < 2:
        return r.copy()
    h = min(h, len(r) - 1)
    padded = np.pad(r, h, mode="wrap" if wrap else "edge")
    windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * h + 1)
    return np.median(windows, axis=1)


def denoise(scan: Scan, width: int = 5, bound: float = BOUND) -> Scan:
    """``scan`` with each hit's range replaced by the running median of ``width`` beams
    (:func:`median_ranges`), moved by at most ``bound``·σ (σ = ``scan.noise_std``); misses and
    the hit flags unchanged. ``scan`` itself when it declares no noise or ``width`` is 1."""
    sigma = float(scan.noise_std)
    if sigma <= 0 or width <= 1 or len(scan.ranges) < 2:
        return scan
    if width % 2 == 0:
        raise ValueError(f"median width must be odd, got {width}")
    a = np.asarray(scan.angles, dtype=float)
    step = abs(float(a[1] - a[0]))
    wrap = abs(float(a[-1] - a[0])) + 1.5 * step >= 2 * np.pi
    r = np.asarray(scan.ranges, dtype=float)
    med = median_ranges(r, width, wrap)
    out = np.clip(med, r - bound * sigma, r + bound * sigma)
    out = np.where(scan.hit, np.minimum(out, scan.max_range), r)
    return replace(scan, ranges=out, noise_std=sigma * median_spread(width))


def median_spread(width: int) -> float:
    """σ_med/σ: the standard deviation of the median of ``width`` independent Gaussian ranges
    over theirs, √(π/(2w)) (the median's large-sample variance πσ²/(2w); a little above the
    exact figure for small w: 0.536 for w = 5 against 0.560)."""
    return float(np.sqrt(np.pi / (2.0 * width)))


__all__ = ["BOUND", "denoise", "median_ranges", "median_spread"]
