"""The compiled inner loop of the place features (:mod:`tsrrlca.perception.place`), numba.

:func:`strip_nearest` is the free distance of :func:`tsrrlca.perception.place.free_distances`
in front of the robot: for each direction, the nearest laser point in a strip either side of it.
Its numbers are those of the numpy code it replaces (each point's coordinates along and across
the direction are the same two products and one sum or difference, and the nearest is a
minimum, which does not depend on the order), so the features are the same to the last bit.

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
