"""The compiled inner loops of the wall search (:mod:`tsrrlca.perception.walls`), with numba.

Two kernels, each one call per Hough round:

* :func:`hough_lines` is OpenCV's ``cv2.HoughLinesPointSet`` step for step (OpenCV 4.x/5.x,
  ``modules/imgproc/src/hough.cpp``): the ``float32`` trigonometric table scaled by ``1 / rho``
  (:func:`trig_table`), the votes ``cvRound(x cos + y sin - rho_min / rho_step)`` in ``float32``
  (round half to even), the local maxima of the accumulator above ``threshold`` (strictly
  greater than the cells before them in rho and theta, at least the cells after), sorted by
  votes then by cell. It returns the same ``(votes, rho, theta)`` rows as OpenCV, with each
  row's index in the angle table; the tests and ``benchmarks/bench_perception.py --check``
  compare the two.
* :func:`walk_candidates` takes the candidates of one transform greedily as
  :func:`tsrrlca.perception.walls.find_wall_segments` says, and returns, for each wall it keeps,
  its points and the points its line is fitted on. It decides only: which candidates, which
  inliers, where the cuts are, which pieces are long enough. The walls' numbers are then
  computed by the numpy code of :mod:`walls` on exactly those points, so they are the same
  numbers to the last bit; the length of each piece is computed here too (sums in another
  order than numpy's, equal to about 1e-15 m), and the caller checks each decision against the
  exact length.

Numba compiles each kernel on its first call and keeps the machine code in its cache
(``__pycache__`` beside this file, or the user's cache directory when that is not writable;
``NUMBA_CACHE_DIR`` chooses another). Importing this module imports numba, so
:mod:`tsrrlca.perception.walls` imports it where the walls are searched, not at the top.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numba import njit

from tsrrlca.perception import numpy_blas

#: Whether :func:`search_fitted` can be called: numpy's BLAS routines are at hand
#: (:data:`tsrrlca.perception.numpy_blas.FOUND`).
EXACT_ENDS = numpy_blas.FOUND


@lru_cache(maxsize=8)
def trig_table(
    rho_step: float, min_theta: float, max_theta: float, theta_step: float
) -> tuple[np.ndarray, np.ndarray, int]:
    """OpenCV's ``createTrigTable`` and ``computeNumangle``: ``sin(angle) / rho_step`` and
    ``cos(angle) / rho_step`` as ``float32`` for the ``numangle`` angles ``min_theta + n *
    theta_step`` (rad, summed in ``float32`` as OpenCV does), and ``numangle``."""
    numangle = math.floor((max_theta - min_theta) / theta_step) + 1
    if numangle > 1 and abs(math.pi - (numangle - 1) * theta_step) < theta_step / 2:
        numangle -= 1
    irho = np.float32(1.0) / np.float32(rho_step)
    sines = np.empty(numangle, dtype=np.float32)
    cosines = np.empty(numangle, dtype=np.float32)
    angle = np.float32(min_theta)
    for n in range(numangle):
        sines[n] = np.float32(math.sin(float(angle)) * float(irho))
        cosines[n] = np.float32(math.cos(float(angle)) * float(irho))
        angle = np.float32(angle + np.float32(theta_step))
    sines.flags.writeable = False
    cosines.flags.writeable = False
    return sines, cosines, numangle


@njit(cache=True, nogil=True)
def hough_lines(
    points: np.ndarray,
    live: np.ndarray,
    lines_max: int,
    threshold: int,
    min_rho: float,
    max_rho: float,
    rho_step: float,
    min_theta: float,
    theta_step: float,
    sines: np.ndarray,
    cosines: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """``(L, 3)`` ``votes, rho, theta`` of ``cv2.HoughLinesPointSet`` over the points of
    ``points`` (``(B, 2)`` float64, m) whose ``live`` is above 0, taken as ``float32``, and the
    index of each line's angle in the table.

    Points farther than ``max_rho`` from the origin are outside OpenCV's accumulator (it
    writes past it); here their votes out of the rho range are dropped. The accumulator holds
    16-bit counts when there are fewer than 2**15 points (a cell has at most one vote per
    point): half the memory to clear and to vote into, the same counts."""
    numrho = int(np.rint((max_rho - min_rho + 1.0) / rho_step))
    cells = (sines.shape[0] + 2) * (numrho + 2) + 1
    xs = np.empty(points.shape[0], dtype=np.float32)
    ys = np.empty(points.shape[0], dtype=np.float32)
    count = 0
    for i in range(points.shape[0]):
        if live[i] > 0.0:
            xs[count] = np.float32(points[i, 0])
            ys[count] = np.float32(points[i, 1])
            count += 1
    if count < 2**15:
        accum16 = np.zeros(cells, dtype=np.int16)
        return _votes(accum16, xs, ys, count, lines_max, threshold, min_rho, numrho, rho_step,
                      min_theta, theta_step, sines, cosines)  # fmt: skip
    accum32 = np.zeros(cells, dtype=np.int32)
    return _votes(accum32, xs, ys, count, lines_max, threshold, min_rho, numrho, rho_step,
                  min_theta, theta_step, sines, cosines)  # fmt: skip


@njit(cache=True, nogil=True)
def _votes(
    accum: np.ndarray,
    xs: np.ndarray,
    ys: np.ndarray,
    count: int,
    lines_max: int,
    threshold: int,
    min_rho: float,
    numrho: int,
    rho_step: float,
    min_theta: float,
    theta_step: float,
    sines: np.ndarray,
    cosines: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The votes of the first ``count`` points ``xs, ys`` (float32, m) into the zeroed
    ``accum`` and the lines of its local maxima, for :func:`hough_lines`."""
    numangle = sines.shape[0]
    irho = np.float32(1.0) / np.float32(rho_step)
    irho_min = np.float32(min_rho) * irho
    width = numrho + 2
    # Point by point, as OpenCV: the cells of one point at every angle first, then its votes
    # (one per row of the accumulator, so no vote waits for the one before it). A vote beyond
    # max_rho, which OpenCV writes outside its accumulator, goes to a spare cell past the end.
    spare = accum.shape[0] - 1
    rows = np.empty(numangle, dtype=np.int64)
    for n in range(numangle):
        rows[n] = (n + 1) * width + 1
    voted = np.empty(numangle, dtype=np.int64)
    for i in range(count):
        x, y = xs[i], ys[i]
        for n in range(numangle):
            r = np.int64(np.rint(x * cosines[n] + y * sines[n] - irho_min))
            voted[n] = rows[n] + r if -1 <= r <= numrho else spare
        for n in range(numangle):
            accum[voted[n]] += 1
    found = []
    for n in range(numangle):  # OpenCV walks rho first; the order is undone by the sort
        row = (n + 1) * width + 1
        for r in range(numrho):
            base = row + r
            votes = accum[base]
            if (
                votes > threshold
                and votes > accum[base - 1]
                and votes >= accum[base + 1]
                and votes > accum[base - width]
                and votes >= accum[base + width]
            ):
                found.append(base)
    cells = np.array(found, dtype=np.int64)
    keys = np.empty(cells.shape[0], dtype=np.int64)
    for i in range(cells.shape[0]):
        keys[i] = -accum[cells[i]] * (1 << 40) + cells[i]  # votes down, then cell up
    order = np.argsort(keys)
    count = min(lines_max, cells.shape[0])
    out = np.empty((count, 3))
    angles = np.empty(count, dtype=np.int64)
    rho_min32, rho_step32 = np.float32(min_rho), np.float32(rho_step)
    theta_min32, theta_step32 = np.float32(min_theta), np.float32(theta_step)
    for i in range(count):
        idx = cells[order[i]]
        n = idx // width - 1
        r = idx - (n + 1) * width - 1
        out[i, 0] = accum[idx]
        out[i, 1] = rho_min32 + np.float32(r) * rho_step32
        out[i, 2] = theta_min32 + np.float32(n) * theta_step32
        angles[i] = n
    return out, angles


@njit(cache=True, nogil=True)
def _moment_fit(points: np.ndarray, idx: np.ndarray) -> tuple[float, float, float, float]:
    """The moment fit (``walls.fit_moments``) of the points ``idx``, summed in that order:
    centroid and unit direction (the x axis through the origin for no points)."""
    n = idx.shape[0]
    sx = sy = sxx = sxy = syy = 0.0
    for j in range(n):
        x, y = points[idx[j], 0], points[idx[j], 1]
        sx += x
        sy += y
        sxx += x * x
        sxy += x * y
        syy += y * y
    if n == 0:
        return 0.0, 0.0, 1.0, 0.0
    cx, cy = sx / n, sy / n
    angle = 0.5 * math.atan2(2.0 * (sxy - cx * sy), (sxx - cx * sx) - (syy - cy * sy))
    return cx, cy, math.cos(angle), math.sin(angle)


@njit(cache=True, nogil=True)
def _inlier_indices(
    points: np.ndarray,
    live: np.ndarray,
    cx: float,
    cy: float,
    ux: float,
    uy: float,
    tol: float,
    out: np.ndarray,
) -> int:
    """The ascending indices of the unclaimed points within ``tol`` (m) of the line, written to
    ``out``; how many."""
    c = cy * ux - cx * uy
    n = 0
    for i in range(points.shape[0]):
        offset = points[i, 0] * uy - points[i, 1] * ux + c
        if abs(offset) <= tol and live[i] > 0.0:
            out[n] = i
            n += 1
    return n


@njit(cache=True, nogil=True)
def _span_length(points: np.ndarray, idx: np.ndarray, a: int, b: int, fit: np.ndarray) -> float:
    """Length (m) of the wall of the points ``idx[a:b]`` on the line fitted to ``fit``."""
    n = fit.shape[0]
    sx = sy = 0.0
    for i in range(n):
        sx += points[fit[i], 0]
        sy += points[fit[i], 1]
    cx, cy = sx / n, sy / n
    sxx = sxy = syy = 0.0
    for i in range(n):
        dx, dy = points[fit[i], 0] - cx, points[fit[i], 1] - cy
        sxx += dx * dx
        sxy += dx * dy
        syy += dy * dy
    angle = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
    ux, uy = math.cos(angle), math.sin(angle)
    low = high = (points[idx[a], 0] - cx) * ux + (points[idx[a], 1] - cy) * uy
    for i in range(a + 1, b):
        t = (points[idx[i], 0] - cx) * ux + (points[idx[i], 1] - cy) * uy
        low = min(low, t)
        high = max(high, t)
    return high - low


@njit(cache=True, nogil=True)
def walk_candidates(
    points: np.ndarray,
    live: np.ndarray,
    lines: np.ndarray,
    cos_theta: np.ndarray,
    sin_theta: np.ndarray,
    band: float,
    tol: float,
    low: int,
    min_length: float,
    gap: float,
    gap_always: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The walls of one Hough round (``walls.find_wall_segments``' loop), ``live`` updated.

    Returns ``spans, fits, bounds, lengths``: wall ``w`` has the points ``spans[bounds[w, 0]:
    bounds[w, 1]]`` and its line is fitted on ``fits[bounds[w, 2]:bounds[w, 3]]`` (beam indices,
    ascending); ``bounds[w, 4]`` is 1 for a kept wall and 0 for a piece dropped as shorter than
    ``min_length``, whose length is ``lengths[w]`` as computed here.
    """
    count_lines = lines.shape[0]
    beams = points.shape[0]
    xs, ys = points[:, 0].copy(), points[:, 1].copy()
    unclaimed = np.empty(beams, dtype=np.bool_)
    for i in range(beams):
        unclaimed[i] = live[i] > 0.0
    # each candidate's band, and the unclaimed points in it (whole numbers, in any order)
    bands = np.empty((count_lines, beams), dtype=np.bool_)
    counts = np.zeros(count_lines, dtype=np.int64)
    for k in range(count_lines):
        c, s, rho = cos_theta[k], sin_theta[k], lines[k, 1]
        total = 0
        for i in range(beams):
            inside = abs((c * xs[i] + s * ys[i]) - rho) <= band
            bands[k, i] = inside
            total += inside & unclaimed[i]
        counts[k] = total
    seed_buffer = np.empty(beams, dtype=np.int64)
    inlier_buffer = np.empty(beams, dtype=np.int64)
    spans = []
    fits = []
    bounds = []
    lengths = []
    k = 0
    while True:
        while k < count_lines and counts[k] < low:
            k += 1
        if k == count_lines:
            break
        # the moments of the unclaimed points in the band, then of those within tol of that line
        n = 0
        for i in range(beams):
            if bands[k, i] and live[i] > 0.0:
                seed_buffer[n] = i
                n += 1
        k += 1
        cx, cy, ux, uy = _moment_fit(points, seed_buffer[:n])
        n = _inlier_indices(points, live, cx, cy, ux, uy, tol, seed_buffer)
        cx, cy, ux, uy = _moment_fit(points, seed_buffer[:n])
        if n < low:
            continue
        idx = inlier_buffer[: _inlier_indices(points, live, cx, cy, ux, uy, tol, inlier_buffer)]
        if idx.shape[0] < low:
            continue
        # the cuts (walls._cut_bounds) on the coordinates along the moments' direction
        cuts = [0]
        previous = points[idx[0], 0] * ux + points[idx[0], 1] * uy
        for j in range(1, idx.shape[0]):
            t = points[idx[j], 0] * ux + points[idx[j], 1] * uy
            step = abs(t - previous)
            if step > gap and (idx[j] - idx[j - 1] > 1 or step > gap_always):
                cuts.append(j)
            previous = t
        cuts.append(idx.shape[0])
        kept = False
        first_wall = len(bounds)
        seed_idx = seed_buffer[:n]
        for c in range(len(cuts) - 1):
            a, b = cuts[c], cuts[c + 1]
            uncut = len(cuts) == 2
            if not uncut and b - a < low:
                continue
            fit = seed_idx if uncut else idx[a:b]
            length = _span_length(points, idx, a, b, fit)
            keep = length >= min_length
            bounds.append(
                (len(spans), len(spans) + b - a, len(fits), len(fits) + fit.shape[0], int(keep))
            )
            for j in range(a, b):
                spans.append(idx[j])
            for j in range(fit.shape[0]):
                fits.append(fit[j])
            lengths.append(length)
            kept = kept or keep
        if kept:
            # claimed once every piece of this candidate is decided, as walls._pieces does;
            # each point claimed leaves the bands of the candidates still to be taken
            for w in range(first_wall, len(bounds)):
                first, last, _, _, keep = bounds[w]
                if keep:
                    for j in range(first, last):
                        point = spans[j]
                        if live[point] > 0.0:
                            live[point] = 0.0
                            for q in range(k, count_lines):
                                counts[q] -= bands[q, point]
    out_bounds = np.zeros((len(bounds), 5), dtype=np.int64)
    for w in range(len(bounds)):
        for j in range(5):
            out_bounds[w, j] = bounds[w][j]
    return (
        np.array(spans, dtype=np.int64),
        np.array(fits, dtype=np.int64),
        out_bounds,
        np.array(lengths, dtype=np.float64),
    )


@njit(cache=True, nogil=True)
def centred_points(
    points: np.ndarray, spans: np.ndarray, fits: np.ndarray, bounds: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each wall of :func:`walk_candidates`: the centroid of its fitted points, and its
    fitted points and its own points less that centroid (m).

    The centroid is the rows summed in order and divided by their count, as ``np.add.reduce``
    over the rows of a ``(K, 2)`` array sums them, so these are the numbers of
    :func:`tsrrlca.perception.walls.fit_line`. Returns ``(W, 2)``, ``(F, 2)`` and ``(S, 2)``
    arrays laid out as ``fits`` and ``spans``.
    """
    walls = bounds.shape[0]
    centroids = np.empty((walls, 2))
    centred_fit = np.empty((fits.shape[0], 2))
    centred_span = np.empty((spans.shape[0], 2))
    for w in range(walls):
        first, last, fit_first, fit_last = bounds[w, 0], bounds[w, 1], bounds[w, 2], bounds[w, 3]
        sx = points[fits[fit_first], 0]
        sy = points[fits[fit_first], 1]
        for j in range(fit_first + 1, fit_last):
            sx += points[fits[j], 0]
            sy += points[fits[j], 1]
        cx, cy = sx / (fit_last - fit_first), sy / (fit_last - fit_first)
        centroids[w, 0], centroids[w, 1] = cx, cy
        for j in range(fit_first, fit_last):
            centred_fit[j, 0] = points[fits[j], 0] - cx
            centred_fit[j, 1] = points[fits[j], 1] - cy
        for j in range(first, last):
            centred_span[j, 0] = points[spans[j], 0] - cx
            centred_span[j, 1] = points[spans[j], 1] - cy
    return centroids, centred_fit, centred_span


@njit(cache=True, nogil=True)
def search(
    points: np.ndarray,
    echo: np.ndarray,
    trig32: np.ndarray,
    trig64: np.ndarray,
    params: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The whole wall search of one frame: up to ``rounds`` transforms, each over the points
    no wall has claimed, and the greedy walk over its candidates; then
    :func:`centred_points`.

    Args:
        points: ``(B, 2)`` laser end points (m).
        echo: ``(B,)`` True where the beam met something.
        trig32: ``(2, A)`` OpenCV's ``float32`` table, sines then cosines (:func:`trig_table`).
        trig64: ``(2, A)`` the cosine and sine of each of the ``A`` angles, as numpy computes
            them (the candidates' bands).
        params: ``candidates, min_points, rounds, max_rho (m), rho_step (m), theta_step
            (rad), band, tolerance, min_length, gap, gap_always (m)``.

    Returns:
        ``spans, lengths, bounds, centroids, centred_fit, centred_span`` as
        :func:`walk_candidates` and :func:`centred_points` give them, over every round.
    """
    candidates, low, rounds = int(params[0]), int(params[1]), int(params[2])
    max_rho, rho_step, theta_step = params[3], params[4], params[5]
    live = np.zeros(points.shape[0])
    for i in range(points.shape[0]):
        if echo[i]:
            live[i] = 1.0
    spans = np.zeros(0, dtype=np.int64)
    fits = np.zeros(0, dtype=np.int64)
    bounds = np.zeros((0, 5), dtype=np.int64)
    lengths = np.zeros(0)
    for _ in range(rounds):
        if np.count_nonzero(live) < low:
            break
        lines, angles = hough_lines(
            points,
            live,
            candidates,
            low,
            -max_rho,
            max_rho,
            rho_step,
            0.0,
            theta_step,
            trig32[0],
            trig32[1],
        )
        cos_theta = np.empty(angles.shape[0])
        sin_theta = np.empty(angles.shape[0])
        for k in range(angles.shape[0]):
            cos_theta[k] = trig64[0, angles[k]]
            sin_theta[k] = trig64[1, angles[k]]
        new_spans, new_fits, new_bounds, new_lengths = walk_candidates(
            points,
            live,
            lines,
            cos_theta,
            sin_theta,
            params[6],
            params[7],
            low,
            params[8],
            params[9],
            params[10],
        )
        new_bounds[:, 0] += spans.shape[0]
        new_bounds[:, 1] += spans.shape[0]
        new_bounds[:, 2] += fits.shape[0]
        new_bounds[:, 3] += fits.shape[0]
        spans = np.concatenate((spans, new_spans))
        fits = np.concatenate((fits, new_fits))
        bounds = np.concatenate((bounds, new_bounds))
        lengths = np.concatenate((lengths, new_lengths))
        if not np.any(new_bounds[:, 4]):
            break
    centroids, centred_fit, centred_span = centred_points(points, spans, fits, bounds)
    return spans, lengths, bounds, centroids, centred_fit, centred_span


@njit(cache=True, nogil=True)
def wall_ends(
    centroids: np.ndarray, centred_fit: np.ndarray, centred_span: np.ndarray, bounds: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The ends of each wall of :func:`search` as ``walls.find_wall_segments`` computes them
    in numpy (``walls._exact_wall``), with numpy's own BLAS calls for its two products.

    For wall ``w``: the scatter ``c.T @ c`` of its fitted points less their centroid, the angle
    ``0.5 atan2(2 sxy, sxx - syy)``, the coordinates ``c @ (cos, sin)`` of its own points along
    that direction, their smallest and largest (taken as Python's ``min`` and ``max`` take them,
    the first of equal values), swapped when the last point's coordinate is below the first's,
    and the ends ``centroid + t * direction``.

    Returns:
        ``(W, 4)`` ends ``x1, y1, x2, y2`` (m) and ``(W,)`` True where they were computed; a
        wall with fewer than two fitted points or two points of its own, which numpy's ``@``
        does not hand to the same routines, is left to the caller.
    """
    walls = bounds.shape[0]
    ends = np.zeros((walls, 4))
    done = np.zeros(walls, dtype=np.bool_)
    scatter = np.empty(4)
    direction = np.empty(2)
    along = np.empty(max(centred_span.shape[0], 1))
    for w in range(walls):
        first, last, fit_first, fit_last = bounds[w, 0], bounds[w, 1], bounds[w, 2], bounds[w, 3]
        if fit_last - fit_first < 2 or last - first < 2:
            continue
        numpy_blas.scatter(centred_fit[fit_first:fit_last], scatter)
        angle = 0.5 * math.atan2(2.0 * scatter[1], scatter[0] - scatter[3])
        ux, uy = math.cos(angle), math.sin(angle)
        direction[0], direction[1] = ux, uy
        numpy_blas.coordinates(centred_span[first:last], direction, along)
        low = high = along[0]
        for j in range(1, last - first):
            t = along[j]
            if t < low:
                low = t
            if t > high:
                high = t
        if along[last - first - 1] < along[0]:
            low, high = high, low
        cx, cy = centroids[w, 0], centroids[w, 1]
        ends[w, 0], ends[w, 1] = cx + low * ux, cy + low * uy
        ends[w, 2], ends[w, 3] = cx + high * ux, cy + high * uy
        done[w] = True
    return ends, done


@njit(cache=True, nogil=True)
def search_fitted(
    points: np.ndarray,
    echo: np.ndarray,
    trig32: np.ndarray,
    trig64: np.ndarray,
    params: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`search`, then :func:`wall_ends`: ``spans, lengths, bounds, ends, done``. Only
    when :data:`EXACT_ENDS`."""
    spans, lengths, bounds, centroids, centred_fit, centred_span = search(
        points, echo, trig32, trig64, params
    )
    ends, done = wall_ends(centroids, centred_fit, centred_span, bounds)
    return spans, lengths, bounds, ends, done
