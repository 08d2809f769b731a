"""Discontinuities: abrupt variations between two consecutive laser readings (Figure 1(a)-(b)).

Scanning right to left (increasing angle), a jump from a near reading to a far one is a **right**
discontinuity ``r``: the near point is an edge with free space on its left, like the right jamb of
a door. A jump from far to near is a **left** discontinuity ``l``, like a door's left jamb. A door
seen by the laser is therefore an ``r`` followed by an ``l`` (Table 1: ``[0.92, -17.60, 4.80, r]``,
``[1.62, -7.54, 3.00, l]``).

The landmark is the **nearer** of the two readings, the edge itself: ``DL`` is its range,
``thetaL`` its bearing in degrees, and ``A`` the depth, the far reading's range minus the near one.
A beam that saw nothing reads the max range, so a jump from an edge to "nothing" is a
discontinuity with the depth to the max range.

A jump is abrupt when it exceeds both ``discontinuity_min_depth`` and the adaptive breakpoint
distance of Borges & Aldon (J. Intell. Robot. Syst. 2004) for the nearer range ``r``:

    D(r) = r * sin(dphi) / sin(lambda - dphi) + 3 * sigma

where ``dphi`` is the angle between the two beams and ``lambda`` (10 deg) the smallest incidence
angle at which a flat wall still looks continuous. A wall seen at grazing incidence, whose
consecutive readings spread apart with range, is thus not cut into false edges.

A jump is also not a discontinuity when the far point continues the straight surface of the near
side: it lies within ``continuation_tolerance`` (plus 5% of the jump) of the line through the near
point and the point two beams before it. A wall seen at an even lower incidence than ``lambda``
stays one surface.
"""

from __future__ import annotations

import math

import numpy as np

from tsrrlca.perception.config import DEFAULT_CONFIG, PerceptionConfig
from tsrrlca.perception.readings import LaserReadings, laser_readings
from tsrrlca.sim.sensors import Scan
from tsrrlca.vocabulary import Landmark, LandmarkKind


def breakpoint_distance(
    near_range: np.ndarray, beam_step: np.ndarray, config: PerceptionConfig = DEFAULT_CONFIG
) -> np.ndarray:
    """The smallest range jump (m) that is a discontinuity, for each pair of beams.

    Args:
        near_range: ``(K,)`` the nearer reading of each pair (m).
        beam_step: ``(K,)`` the angle between the two beams (rad), below the incidence angle.
    """
    incidence = math.radians(config.discontinuity_incidence_deg)
    adaptive = near_range * np.sin(beam_step) / np.sin(incidence - beam_step)
    return np.maximum(config.discontinuity_min_depth, adaptive + 3.0 * config.range_noise_std)


def discontinuity_indices(
    readings: LaserReadings, config: PerceptionConfig = DEFAULT_CONFIG
) -> tuple[np.ndarray, np.ndarray]:
    """Where the discontinuities are.

    Returns:
        ``near, far``: ``(K,)`` indices into ``readings`` of the near (edge) reading and of the far
        reading of each discontinuity, in scan order. ``far == near + 1`` is a right
        discontinuity, ``far == near - 1`` a left one.
    """
    if len(readings) < 2:
        empty = np.zeros(0, dtype=int)
        return empty, empty
    r = readings.ranges
    step = np.diff(readings.angles)
    comparable = (step > 0.0) & (step <= math.radians(config.max_beam_gap_deg))
    comparable &= step < math.radians(config.discontinuity_incidence_deg)
    near_range = np.minimum(r[:-1], r[1:])
    jump = np.abs(np.diff(r))
    with np.errstate(invalid="ignore"):
        threshold = breakpoint_distance(near_range, np.where(comparable, step, 0.0), config)
    pairs = np.flatnonzero(comparable & (jump > threshold))
    rising = r[pairs + 1] > r[pairs]
    near = np.where(rising, pairs, pairs + 1)
    far = np.where(rising, pairs + 1, pairs)
    keep = ~_continues_surface(readings, near, far, config)
    return near[keep], far[keep]


def _offset_from_line(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``(K,)`` distance (m) of points ``c`` from the lines through ``a`` and ``b`` (``(K, 2)``)."""
    ab, ac = b - a, c - a
    length = np.maximum(np.hypot(ab[:, 0], ab[:, 1]), 1e-9)
    return np.abs(ab[:, 0] * ac[:, 1] - ab[:, 1] * ac[:, 0]) / length


def _continues_surface(
    readings: LaserReadings, near: np.ndarray, far: np.ndarray, config: PerceptionConfig
) -> np.ndarray:
    """``(K,)`` True where the far point continues the straight surface of the near side.

    The near side is the near point and the two readings before it (away from the jump); they
    must be on one line themselves (the middle one within ``continuation_tolerance``) for the
    test to apply, and the far point must lie beyond the near point along that line.
    """
    if len(near) == 0:
        return np.zeros(0, dtype=bool)
    step = near - far  # +1 for a left discontinuity, -1 for a right one
    behind = near + 2 * step
    valid = (behind >= 0) & (behind < len(readings))
    behind = np.clip(behind, 0, len(readings) - 1)
    middle = np.clip(near + step, 0, len(readings) - 1)
    points = readings.points()
    a, m, b, c = points[behind], points[middle], points[near], points[far]
    valid &= readings.echo[far] & readings.echo[behind] & readings.echo[middle]
    valid &= _offset_from_line(a, b, m) <= config.continuation_tolerance
    ab, ac = b - a, c - a
    ahead = (ac * ab).sum(axis=1) > (ab * ab).sum(axis=1)  # c is beyond b, seen from a
    jump = np.abs(readings.ranges[far] - readings.ranges[near])
    tolerance = config.continuation_tolerance + 0.05 * jump
    return valid & ahead & (_offset_from_line(a, b, c) <= tolerance)


def find_discontinuities(
    readings: LaserReadings, config: PerceptionConfig = DEFAULT_CONFIG
) -> tuple[Landmark, ...]:
    """The ``r`` and ``l`` landmarks of ``readings``, in scan order (by angle)."""
    near, far = discontinuity_indices(readings, config)
    r, a = readings.ranges, readings.angles
    return tuple(
        Landmark(
            distance=float(r[n]),
            angle_deg=math.degrees(float(a[n])),
            attribute=float(r[f] - r[n]),
            kind=LandmarkKind.RIGHT_DISCONTINUITY if f > n else LandmarkKind.LEFT_DISCONTINUITY,
        )
        for n, f in zip(near.tolist(), far.tolist(), strict=True)
    )


def discontinuities(scan: Scan, config: PerceptionConfig = DEFAULT_CONFIG) -> tuple[Landmark, ...]:
    """The discontinuity landmarks (``r``, ``l``) of one scan, by angle."""
    return find_discontinuities(laser_readings(scan, config), config)
