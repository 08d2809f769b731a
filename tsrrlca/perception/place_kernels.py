"""The compiled inner loops of the place (:mod:`tsrrlca.perception.place`), numba.

* :func:`strip_nearest` is the free distance ahead of
  :func:`tsrrlca.perception.place.free_distances`: for each direction, the nearest laser point
  in a strip either side of it. Each point's coordinates along and across the direction are the
  same two products and one sum or difference as in the numpy code it replaces, and the nearest
  is a minimum, which does not depend on the order.
* :func:`nearest_centre` is the clusters' nearest centre
  (:meth:`tsrrlca.perception.place.PlaceClassifier.classify_features`), with numpy's
  arithmetic in numpy's order.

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
