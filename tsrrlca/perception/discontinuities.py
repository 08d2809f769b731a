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
from tsrrlca.perception.marks import landmark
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

    The beams are compared at once for the fixed least depth; the few jumps deeper than it are
    then tested one by one (the adaptive threshold, the continuation of the near surface).

    Returns:
        ``near, far``: ``(K,)`` indices into ``readings`` of the near (edge) reading and of the far
        reading of each discontinuity, in scan order. ``far == near + 1`` is a right
        discontinuity, ``far == near - 1`` a left one.
    """
    found = _found(readings, config)
    near = np.array([n for n, _ in found], dtype=int)
    far = np.array([f for _, f in found], dtype=int)
    return near, far


def _found(readings: LaserReadings, config: PerceptionConfig) -> list[tuple[int, int]]:
    """``(near, far)`` of each discontinuity, in scan order: the test of :func:`_abrupt`, run
    over every beam by :func:`tsrrlca.perception.discontinuity_kernels.discontinuity_pairs`."""
    if len(readings) < 2:
        return []
    from tsrrlca.perception import discontinuity_kernels  # here: importing loads no numba

    pairs = discontinuity_kernels.discontinuity_pairs(
        readings.angles,
        readings.ranges,
        readings.points(),
        float(readings.max_range),
        config.discontinuity_min_depth,
        math.radians(config.max_beam_gap_deg),
        math.radians(config.discontinuity_incidence_deg),
        3.0 * config.range_noise_std,
        config.continuation_tolerance,
    )
    return [(near, far) for near, far in pairs.tolist()]


def _found_in_python(readings: LaserReadings, config: PerceptionConfig) -> list[tuple[int, int]]:
    """:func:`_found` in Python and numpy (the comparison of the compiled test)."""
    if len(readings) < 2:
        return []
    r = readings.ranges
    deep = (np.abs(r[1:] - r[:-1]) > config.discontinuity_min_depth).nonzero()[0]
    return _abrupt(readings, deep.tolist(), config) if len(deep) else []


def _abrupt(
    readings: LaserReadings, pairs: list[int], config: PerceptionConfig
) -> list[tuple[int, int]]:
    """``(near, far)`` of the beam pairs ``(p, p + 1)`` whose jump is a discontinuity."""
    ranges, angles = readings.range_list, readings.angle_list
    max_step = math.radians(config.max_beam_gap_deg)
    incidence = math.radians(config.discontinuity_incidence_deg)
    noise = 3.0 * config.range_noise_std
    least = config.discontinuity_min_depth
    found = []
    for p in pairs:
        step = angles[p + 1] - angles[p]
        if not (0.0 < step <= max_step and step < incidence):
            continue
        near, far = (p, p + 1) if ranges[p + 1] > ranges[p] else (p + 1, p)
        adaptive = ranges[near] * math.sin(step) / math.sin(incidence - step) + noise
        jump = abs(ranges[far] - ranges[near])
        if jump <= max(least, adaptive):
            continue
        if not _continues_surface(readings, near, far, config):
            found.append((near, far))
    return found


def _offset(a: tuple[float, float], b: tuple[float, float], c: tuple[float, float]) -> float:
    """Distance (m) of point ``c`` from the line through ``a`` and ``b``."""
    abx, aby = b[0] - a[0], b[1] - a[1]
    length = max(math.hypot(abx, aby), 1e-9)
    return abs(abx * (c[1] - a[1]) - aby * (c[0] - a[0])) / length


def _continues_surface(
    readings: LaserReadings, near: int, far: int, config: PerceptionConfig
) -> bool:
    """True where the far point continues the straight surface of the near side.

    The near side is the near point and the two readings before it (away from the jump); they
    must be on one line themselves (the middle one within ``continuation_tolerance``) for the
    test to apply, and the far point must lie beyond the near point along that line.
    """
    step = near - far  # +1 for a left discontinuity, -1 for a right one
    behind, middle = near + 2 * step, near + step
    if not 0 <= behind < len(readings):
        return False
    ranges, top = readings.range_list, readings.max_range
    if not (ranges[far] < top and ranges[behind] < top and ranges[middle] < top):
        return False
    points = readings.points()
    a, m, b, c = points.take((behind, middle, near, far), axis=0).tolist()
    if _offset(a, b, m) > config.continuation_tolerance:
        return False
    abx, aby = b[0] - a[0], b[1] - a[1]
    acx, acy = c[0] - a[0], c[1] - a[1]
    if acx * abx + acy * aby <= abx * abx + aby * aby:  # c is not beyond b, seen from a
        return False
    tolerance = config.continuation_tolerance + 0.05 * abs(ranges[far] - ranges[near])
    return _offset(a, b, c) <= tolerance


def find_discontinuities(
    readings: LaserReadings, config: PerceptionConfig = DEFAULT_CONFIG
) -> tuple[Landmark, ...]:
    """The ``r`` and ``l`` landmarks of ``readings``, in scan order (by angle)."""
    found = _found(readings, config)
    if not found:
        return ()
    r, a = readings.range_list, readings.angle_list
    right, left = LandmarkKind.RIGHT_DISCONTINUITY, LandmarkKind.LEFT_DISCONTINUITY
    degrees = math.degrees
    return tuple(
        landmark(r[n], degrees(a[n]), r[f] - r[n], right if f > n else left) for n, f in found
    )


def discontinuities(scan: Scan, config: PerceptionConfig = DEFAULT_CONFIG) -> tuple[Landmark, ...]:
    """The discontinuity landmarks (``r``, ``l``) of one scan, by angle."""
    return find_discontinuities(laser_readings(scan, config), config)
