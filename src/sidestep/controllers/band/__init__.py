"""The bubble band (Quinlan & Khatib 1993; Mitjans 2014 §1.2.3): the elastic band of free-space bubbles
(:mod:`.bubble_band`, its update in :mod:`.elastic`) over the conservative distance field of the prior map and the scan
(:mod:`.field`)."""

from __future__ import annotations

from .bubble_band import BandInfo, BubbleBand, BubbleBandParams
from .field import BandField

__all__ = ["BandField", "BandInfo", "BubbleBand", "BubbleBandParams"]
