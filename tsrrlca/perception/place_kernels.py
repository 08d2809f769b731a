"""The compiled inner loops of the place (:mod:`tsrrlca.perception.place`), numba.

* :func:`strip_nearest` is the free distance ahead of
  :func:`tsrrlca.perception.place.free_distances`: for each direction, the nearest laser point
  in a strip either side of it. Each point's coordinates along and across the direction are the
  same two products and one sum or difference as in the numpy code it replaces, and the nearest
  is a minimum, which does not depend on the order.
* :func:`nearest_centre` is the clusters' nearest centre
  (:meth:`tsrrlca.perception.place.PlaceClassifier.classify_features`), with numpy's
  arithmetic in numpy's order.

* :func:`line_features` is what the features take from the wall lines (the lines, the
  building's axis, the walled pairs, the corridor width), the Python arithmetic of
  :mod:`~tsrrlca.perception.place` in its order, with Python's own choices kept (which of two
  equal numbers ``min`` keeps, ``**`` as the C library's ``pow``).

So the features and the places are the same to the last bit.

Compiled on the first call and cached as :mod:`tsrrlca.perception.wall_kernels` says.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def strip_nearest(points: np.ndarray, directions: np.ndarray, half_width: float) -> np.ndarray:
    """``(D,)`` for each unit direction ``(cos, sin)`` of ``directions`` ``(D, 2)``: the
    smallest coordinate ``x cos + y sin`` > 0 along it of the points ``(E, 2)`` (m) whose
    coordinate across it, ``y cos - x sin``, is within ``half_width`` (m) of 0; ``inf`` when
    there is none."""
    out = np.full(directions.shape[0], math.inf)
    for d in range(directions.shape[0]):
        c, s = directions[d, 0], directions[d, 1]
        best = math.inf
        for i in range(points.shape[0]):
            x, y = points[i, 0], points[i, 1]
            along = x * c + y * s
            if along > 0.0 and abs(y * c - x * s) <= half_width and along < best:
                best = along
        out[d] = best
    return out


@njit(cache=True, nogil=True)
def nearest_centre(
    features: np.ndarray, mean: np.ndarray, scale: np.ndarray, centres: np.ndarray
) -> int:
    """The index of the centre of ``centres`` ``(K, F)`` nearest to the standardised features
    ``z = (features - mean) / scale``: ``np.argmin(((centres - z) ** 2).sum(axis=1))``, the
    same numbers for F <= 7, where numpy's ``sum`` adds a row's numbers in order as this loop
    does (beyond, it adds them in blocks; ``place.SEQUENTIAL_SUM_MAX``). The first of equal
    distances, or the first NaN should there be one, as ``argmin`` takes them."""
    count = features.shape[0]
    z = np.empty(count)
    for j in range(count):
        z[j] = (features[j] - mean[j]) / scale[j]
    best, best_distance = 0, math.inf
    for k in range(centres.shape[0]):
        distance = 0.0
        for j in range(count):
            d = centres[k, j] - z[j]
            distance += d * d
        if distance != distance:
            return k
        if distance < best_distance or k == 0:
            best, best_distance = k, distance
    return best


@njit(cache=True, nogil=True)
def line_features(
    coords: np.ndarray,
    lengths: np.ndarray,
    sonar_angles: np.ndarray,
    sonar_ranges: np.ndarray,
    sonar_max: float,
    use_sonar: bool,
    constants: np.ndarray,
) -> np.ndarray:
    """What the place features take from the wall lines, as :mod:`tsrrlca.perception.place`
    computes it in Python: :func:`~tsrrlca.perception.place.wall_lines` of the walls,
    :func:`~tsrrlca.perception.place.building_axis`, the two
    :func:`~tsrrlca.perception.place.walled_pair` and
    :func:`~tsrrlca.perception.place.corridor_width`.

    The same operations in the same order on the same numbers, with Python's choices kept:
    the walls taken longest first, equal lengths in their order (a stable sort); ``min`` and
    ``max`` of two numbers keep the first of equal ones, ``sorted`` of two swaps them only when
    the second is smaller; a line's weight ``length ** 2`` is the C library's ``pow`` (as
    Python's ``**``, which is not always ``length * length``), the exponent read from
    ``constants`` so that the compiler does not turn it into a product.

    Args:
        coords: ``(W, 6)`` each wall's ``x1, y1, x2, y2, ux, uy`` (``WallSegment.coords``).
        lengths: ``(W,)`` their lengths (m).
        sonar_angles, sonar_ranges, sonar_max: the back sonars (rad, m, m); ``use_sonar``
            False when the frame has none (``sonar`` None in ``place``).
        constants: ``LINE_MIN_WALL, cos(PARALLEL_DEG), LINE_OFFSET, LONG_LINE,
            PARTNER_LENGTH, LEVEL_MARGIN, cos(SONAR_CONE_DEG), 2.0``.

    Returns:
        ``(9,)``: the axis (rad); then 1.0 or 0.0 for "found" and the width and shorter
        side (m) of the pair of long lines (``partner_length=LONG_LINE``); the same for the
        pair of ``walled_pair(lines)``; 1.0 or 0.0 and the corridor width (m).
    """
    min_wall, parallel, line_offset = constants[0], constants[1], constants[2]
    long_line, partner, margin, cone, two = (
        constants[3], constants[4], constants[5], constants[6], constants[7],
    )  # fmt: skip
    walls = coords.shape[0]
    # wall_lines: ux, uy, offset, length, low, high of each line
    lines = np.empty((max(walls, 1), 6))
    count = 0
    for s in np.argsort(-lengths, kind="mergesort"):
        length = lengths[s]
        if length < min_wall:
            continue
        x1, y1, x2, y2, ux, uy = (
            coords[s, 0], coords[s, 1], coords[s, 2], coords[s, 3], coords[s, 4], coords[s, 5],
        )  # fmt: skip
        joined = False
        for k in range(count):
            lx, ly = lines[k, 0], lines[k, 1]
            if abs(lx * ux + ly * uy) >= parallel and (
                abs((y1 * lx - x1 * ly) - lines[k, 2]) <= line_offset
            ):
                a, b = x1 * lx + y1 * ly, x2 * lx + y2 * ly
                if b < a:
                    a, b = b, a
                lines[k, 3] += length
                if a < lines[k, 4]:
                    lines[k, 4] = a
                if b > lines[k, 5]:
                    lines[k, 5] = b
                joined = True
                break
        if not joined:
            a, b = x1 * ux + y1 * uy, x2 * ux + y2 * uy
            lines[count, 0], lines[count, 1] = ux, uy
            lines[count, 2], lines[count, 3] = y1 * ux - x1 * uy, length
            lines[count, 4] = b if b < a else a
            lines[count, 5] = b if b > a else a
            count += 1
    out = np.zeros(9)
    # building_axis
    s4 = c4 = 0.0
    for k in range(count):
        t = math.atan2(lines[k, 1], lines[k, 0])
        weight = math.pow(lines[k, 3], two)
        s4 += weight * math.sin(4.0 * t)
        c4 += weight * math.cos(4.0 * t)
    out[0] = math.atan2(s4, c4) / 4.0 if (s4 != 0.0 or c4 != 0.0) else 0.0
    # the two walled_pair
    for slot, least in ((1, long_line), (4, partner)):
        for i in range(count):
            if lines[i, 3] < long_line:
                continue
            for j in range(count):
                if j == i or lines[j, 3] < least:
                    continue
                dot = lines[i, 0] * lines[j, 0] + lines[i, 1] * lines[j, 1]
                if abs(dot) < parallel:
                    continue
                offset_b = lines[j, 2] if dot > 0.0 else -lines[j, 2]
                if lines[i, 2] * offset_b >= 0.0:
                    continue
                if dot > 0.0:
                    low, high = lines[j, 4], lines[j, 5]
                else:
                    low, high = -lines[j, 5], -lines[j, 4]
                if not low - margin <= 0.0 <= high + margin:
                    continue
                width = abs(lines[i, 2]) + abs(offset_b)
                if out[slot] == 0.0 or width < out[slot + 1]:
                    shorter = lines[j, 3] if lines[j, 3] < lines[i, 3] else lines[i, 3]
                    out[slot], out[slot + 1], out[slot + 2] = 1.0, width, shorter
    # corridor_width: the pair of walled_pair(lines), or a long line and a sonar echo
    out[7], out[8] = out[4], out[5]
    if use_sonar:
        for i in range(count):
            if lines[i, 3] < long_line:
                continue
            side = -math.copysign(1.0, lines[i, 2])
            for e in range(sonar_angles.shape[0]):
                echo = sonar_ranges[e]
                if not echo < sonar_max:
                    continue
                cx, cy = math.cos(sonar_angles[e]), math.sin(sonar_angles[e])
                along = side * (cy * lines[i, 0] - cx * lines[i, 1])
                if along >= cone:
                    width = abs(lines[i, 2]) + echo * along
                    if out[7] == 0.0 or width < out[8]:
                        out[7], out[8] = 1.0, width
    return out
