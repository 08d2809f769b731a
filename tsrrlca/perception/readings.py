"""Usable readings of one scan: what perception does with NaN, inf, negative and missing values.

Every detector works on :class:`LaserReadings` and :class:`SonarReadings`, never on a raw
:class:`~tsrrlca.sim.sensors.Scan`, so a bad frame gives a defined result instead of an exception.
The rules, for laser and sonars alike:

=====================================  ===========================================================
reading                                becomes
=====================================  ===========================================================
NaN range, or NaN/inf angle            dropped
negative range, ``-inf``               dropped
``+inf`` range                         the max range: the beam saw nothing (``LaserScan`` custom)
range above the max range              the max range (clamped)
angles and ranges of unequal length    the longer array is cut to the shorter one
max range not a positive number        the fallback of :class:`PerceptionConfig` (8 m laser, 6 m
                                       sonar)
laser max range above 8 m              8 m (``PerceptionConfig.laser_range``, the paper's laser):
                                       a reading beyond it saw nothing
=====================================  ===========================================================

So any planar laser reads as the paper's: any beam count and field of view (the angles are the
scan's own), ranges beyond 8 m as nothing. A frame may have no sonars at all (empty sonar arrays,
as in real logs): :class:`SonarReadings` is then empty and the detectors that use it say what
they do without it.

Laser readings are then sorted by angle (right to left, as the laser scans). A range of exactly 0 is
kept: the sensor is touching something.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from tsrrlca.perception.config import DEFAULT_CONFIG, PerceptionConfig
from tsrrlca.sim.sensors import Scan


@dataclass(frozen=True)
class LaserReadings:
    """The usable laser readings of one scan, robot frame, sorted by angle (right to left).

    Attributes:
        angles: ``(B,)`` beam angles (rad), ascending.
        ranges: ``(B,)`` ranges (m) in ``[0, max_range]``.
        max_range: the laser's maximum range (m); a reading equal to it saw nothing.
    """

    angles: np.ndarray
    ranges: np.ndarray
    max_range: float

    def __len__(self) -> int:
        return len(self.ranges)

    @cached_property
    def echo(self) -> np.ndarray:
        """``(B,)`` True where the beam met something within range (read-only)."""
        return _read_only(self.ranges < self.max_range)

    @cached_property
    def _points(self) -> np.ndarray:
        cos, sin = beam_directions(self.angles)
        points = np.empty((len(self.ranges), 2))
        np.multiply(self.ranges, cos, out=points[:, 0])
        np.multiply(self.ranges, sin, out=points[:, 1])
        return _read_only(points)

    @cached_property
    def range_list(self) -> list[float]:
        """``ranges`` as Python numbers (computed once), for the per-beam arithmetic of the
        detectors that look at a few beams."""
        return self.ranges.tolist()

    @cached_property
    def angle_list(self) -> list[float]:
        """``angles`` as Python numbers (computed once)."""
        return self.angles.tolist()

    def points(self) -> np.ndarray:
        """``(B, 2)`` end points (m, robot frame), max-range readings included (read-only,
        computed once)."""
        return self._points

    @cached_property
    def _echo_points(self) -> np.ndarray:
        # take, not a boolean index: numpy's boolean index of a (B, 2) array costs 5-7 us
        return _read_only(self._points.take(np.flatnonzero(self.echo), axis=0))

    def echo_points(self) -> np.ndarray:
        """``(E, 2)`` the end points of the beams that met something, ``points()[echo]``
        (read-only, computed once)."""
        return self._echo_points


#: Cosines and sines of the beam angles of the lasers seen lately, by the angles' bytes: a laser
#: has the same beams in every scan, so its table is computed once.
_DIRECTIONS: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
_DIRECTIONS_KEPT = 16


def beam_directions(angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``cos(angles), sin(angles)`` (read-only ``(B,)``), kept for the last lasers' angles."""
    key = angles.tobytes()
    table = _DIRECTIONS.get(key)
    if table is None:
        if len(_DIRECTIONS) >= _DIRECTIONS_KEPT:
            _DIRECTIONS.clear()
        table = (_read_only(np.cos(angles)), _read_only(np.sin(angles)))
        _DIRECTIONS[key] = table
    return table


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


@dataclass(frozen=True)
class SonarReadings:
    """The usable sonar readings: ``(S,)`` axes (rad), ``(S,)`` ranges (m), the max range (m)."""

    angles: np.ndarray
    ranges: np.ndarray
    max_range: float


def _as_vector(values: object) -> np.ndarray:
    """A 1-D float64 array from whatever a scan holds; unreadable content gives an empty array."""
    try:
        array = np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError):
        return np.zeros(0)
    return array


def _usable_max_range(value: object, fallback: float) -> float:
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return fallback
    return number if math.isfinite(number) and number > 0.0 else fallback


def _clean(
    angles: object, ranges: object, max_range: object, fallback: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """The rules of the module docstring in numpy (what :func:`_usable`'s compiled pass is
    compared with): usable angles, ranges clamped to the max range, the max range."""
    a, r = _as_vector(angles), _as_vector(ranges)
    n = min(len(a), len(r))
    a, r = a[:n], r[:n]
    top = _usable_max_range(max_range, fallback)
    r = np.where(r == np.inf, top, r)
    keep = np.isfinite(a) & np.isfinite(r) & (r >= 0.0)
    a, r = (a.copy(), r) if keep.all() else (a[keep], r[keep])  # never a view of the scan
    return a, np.minimum(r, top), top


def laser_readings(scan: Scan, config: PerceptionConfig = DEFAULT_CONFIG) -> LaserReadings:
    """The usable laser readings of ``scan``, by the rules of the module docstring."""
    angles, ranges, top, ascending = _usable(
        scan.laser_angles,
        scan.laser_ranges,
        scan.laser_max_range,
        config.fallback_laser_max_range,
        config.laser_range,
    )
    if not ascending:  # a laser scans right to left: mostly sorted
        order = np.argsort(angles, kind="stable")
        angles, ranges = angles[order], ranges[order]
    return LaserReadings(angles=angles, ranges=ranges, max_range=top)


def sonar_readings(scan: Scan, config: PerceptionConfig = DEFAULT_CONFIG) -> SonarReadings:
    """The usable sonar readings of ``scan``, by the rules of the module docstring."""
    angles, ranges, top, _ = _usable(
        scan.sonar_angles,
        scan.sonar_ranges,
        scan.sonar_max_range,
        config.fallback_sonar_max_range,
        math.inf,
    )
    return SonarReadings(angles=angles, ranges=ranges, max_range=top)


def _usable(
    angles: object, ranges: object, max_range: object, fallback: float, cap: float
) -> tuple[np.ndarray, np.ndarray, float, bool]:
    """:func:`_clean`, then the max range capped at ``cap`` (m) and the ranges with it, in one
    compiled pass (:func:`tsrrlca.perception.readings_kernels.usable_readings`); and whether
    the angles are ascending."""
    from tsrrlca.perception import readings_kernels  # here: importing loads no numba

    a, r = _as_vector(angles), _as_vector(ranges)
    n = min(len(a), len(r))
    top = _usable_max_range(max_range, fallback)
    clamp = cap if top > cap else top
    a, r, ascending = readings_kernels.usable_readings(a[:n], r[:n], top, clamp)
    return a, r, clamp, ascending
