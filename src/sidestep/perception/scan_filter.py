"""A range scan's noise, filtered where the range finder declares one: a running median over
the neighbouring beams that see the same surface.

A lidar's range noise draws each return a few σ short or long (the Hokuyo UTM-30LX: ±30 mm,
σ = 15 mm taken as half of it). A method that asks whether a disc grown by a few centimetres
stays off *every* return is ruled by the shortest of many noisy returns: of 20 beams on a
surface 1 cm beyond the grown disc each reads inside it one time in four (P(ε < −0.67σ)),
and one of them almost always does (1 − 0.75²⁰). The running median (Tukey, *Exploratory Data
Analysis*, 1977, on smoothing sequences; the median filter of signal processing) over the w
beams centred on each one,

    r̃_i = median{ r_j : |j − i| ≤ h,  |r_j − r_i| ≤ kσ },   h = (w − 1)/2,

shrinks the noise of a smooth surface to ≈ σ·√(π/(2w)) (the median's large-sample spread;
0.56σ for w = 5). ROS's ``laser_filters`` takes the same median per beam over successive
scans in time (``LaserArrayFilter``, ``LaserMedianFilter``); across the beams of one sweep it
needs no memory, and holds on a robot that moves between sweeps.

One choice beyond the plain median: a neighbour whose range differs from the beam's own by
more than the noise explains (k·σ, k = ``bound``, 5 by default: two draws of the noise differ
by more than 5σ four times in 10⁴) sees another surface and is left out of that beam's median.
So a beam moves by at most kσ, an edge between a near and a far surface stays where it is, and
an obstacle one or two beams wide standing more than kσ before what is behind it, which a plain
median of 5 would erase, is kept; a return drawn 4σ short keeps most of its neighbours within
reach and is mended. A miss (no return) stays a miss and a hit a hit; the beams at the ends of
a scan narrower than a full turn have fewer neighbours (a full turn wraps around). The
filtered scan declares the noise left, σ·√(π/(2w)). A scan that declares no noise (``noise_std`` 0) is
returned as it is, the very object.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..sensors.range import Scan

BOUND = 5.0  # k: a neighbour farther than k·σ from a beam's range sees another surface


def median_ranges(
    ranges: np.ndarray, width: int, wrap: bool = False, within: float = np.inf
) -> np.ndarray:
    """The running median of ``ranges`` (B,) over the ``width`` (odd) beams centred on each
    one, of those within ``within`` (m) of its own range; at the ends of the scan over the
    beams there are, or around the turn where ``wrap``."""
    r = np.asarray(ranges, dtype=float)
    h = width // 2
    if h == 0 or len(r) < 2:
        return r.copy()
    h = min(h, len(r) - 1)
    padded = np.pad(r, h, mode="wrap") if wrap else np.pad(r, h, constant_values=np.nan)
    windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * h + 1)
    windows = np.where(np.abs(windows - r[:, None]) <= within, windows, np.nan)
    return np.nanmedian(windows, axis=1)  # the beam itself is always among them


def denoise(scan: Scan, width: int = 5, bound: float = BOUND) -> Scan:
    """``scan`` with each hit's range replaced by the running median of the ``width`` beams
    centred on it that lie within ``bound``·σ of its range (σ = ``scan.noise_std``;
    :func:`median_ranges`); misses and the hit flags unchanged, the noise left declared.
    ``scan`` itself when it declares no noise or ``width`` is 1."""
    sigma = float(scan.noise_std)
    if sigma <= 0 or width <= 1 or len(scan.ranges) < 2:
        return scan
    if width % 2 == 0:
        raise ValueError(f"median width must be odd, got {width}")
    a = np.asarray(scan.angles, dtype=float)
    step = abs(float(a[1] - a[0]))
    wrap = abs(float(a[-1] - a[0])) + 1.5 * step >= 2 * np.pi
    r = np.asarray(scan.ranges, dtype=float)
    med = median_ranges(r, width, wrap, bound * sigma)
    out = np.where(scan.hit, np.minimum(med, scan.max_range), r)
    return replace(scan, ranges=out, noise_std=sigma * median_spread(width))


def median_spread(width: int) -> float:
    """σ_med/σ: the standard deviation of the median of ``width`` independent Gaussian ranges
    over theirs, √(π/(2w)) (the median's large-sample variance πσ²/(2w); a little above the
    exact figure for small w: 0.536 for w = 5 against 0.560)."""
    return float(np.sqrt(np.pi / (2.0 * width)))


__all__ = ["BOUND", "denoise", "median_ranges", "median_spread"]
