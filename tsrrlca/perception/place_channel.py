"""The channel: the two parallel walls either side of the robot, as a corridor has them.

A corridor, in any building, is free space between two long parallel walls that the laser sees
run on ahead of the robot, with little in between; an aisle between furniture is bounded by
short sides, a room by walls far apart or on one side only. :func:`channel_features` measures
that from the laser alone (no sonar, so a real log and a simulated frame mean the same), in the
frame of the building's axis (:func:`tsrrlca.perception.place.building_axis`), for the axis and
the direction square to it, and keeps the direction whose two walls are seen the longer:

* ``log_channel_width`` — the distance (m) between the left and the right wall: the offset
  across the direction where most laser points lie on each side (0.1 m bins), the cap when a
  side has no wall;
* ``channel_support`` — the share of the laser's echoes that lie within ``WALL_BAND`` of those
  two walls (a corridor's points are almost all on them);
* ``log_channel_span``, ``log_channel_span_max`` — how far along the direction (m) the shorter
  and the longer of the two walls are seen;
* ``channel_inside`` — the share of echoes strictly between the walls within ``NEAR`` m along
  the direction (furniture in an aisle; a corridor's far end wall is further);
* ``channel_far`` — the share of the beams within ``FAR_CONE_DEG`` of the direction (either
  way that the laser sees) that reach at least ``FAR_RANGE`` m or see nothing: a corridor runs
  on;
* ``channel_gaps`` — the openings along the two walls: gaps of at least ``GAP`` m between
  consecutive points of a wall (doors, side corridors, recesses; with 1 degree beams the
  points of a wall 1.5 m away are also that far apart beyond about 7 m, so the count also
  grows with how far the walls are seen, as a corridor's are).

Lengths are metres, logarithms where the name says ``log_``; all are capped (``CAP``).
"""

from __future__ import annotations

import math

import numpy as np

from tsrrlca.perception.place import building_axis, wall_lines
from tsrrlca.perception.readings import LaserReadings

#: Width of the bins (m) in which the side walls' offsets are found.
BIN = 0.1
#: A point within this distance (m) of a side wall's offset is on it.
WALL_BAND = 0.15
#: Points nearer than this (m) across the direction do not make a side wall (the robot's own
#: surroundings are not its walls).
MIN_OFFSET = 0.25
#: Furthest offset (m) a side wall is looked for; cap of the widths and spans.
CAP = 8.0
#: Along-distance (m) within which points between the walls count as inside the channel.
NEAR = 3.0
#: Beams within this angle of the direction (deg) that reach ``FAR_RANGE`` (m) run on.
FAR_CONE_DEG = 20.0
FAR_RANGE = 5.0
#: A gap of at least this much (m) between consecutive points of a side wall is an opening.
GAP = 0.6
#: A side wall has at least this many points.
MIN_POINTS = 4

#: The names of :func:`channel_features`, in its order.
CHANNEL_FEATURES = (
    "log_channel_width",
    "channel_support",
    "log_channel_span",
    "log_channel_span_max",
    "channel_inside",
    "channel_far",
    "channel_gaps",
)


def _side_wall(across: np.ndarray, along: np.ndarray) -> tuple[float, int, float, int] | None:
    """``(offset, points, span, gaps)`` of the wall on one side (``across`` > 0, m): the most
    populated ``BIN`` of offsets, its points within ``WALL_BAND``, their extent along and the
    openings between them; None with fewer than ``MIN_POINTS`` points there."""
    keep = (across >= MIN_OFFSET) & (across <= CAP)
    if int(keep.sum()) < MIN_POINTS:
        return None
    a, s = across[keep], along[keep]
    counts = np.bincount((a / BIN).astype(np.int64))
    offset = (int(np.argmax(counts)) + 0.5) * BIN
    on = np.abs(a - offset) <= WALL_BAND
    if int(on.sum()) < MIN_POINTS:
        return None
    offset = float(np.median(a[on]))
    on = np.abs(a - offset) <= WALL_BAND
    pts = np.sort(s[on])
    gaps = int((np.diff(pts) >= GAP).sum())
    return offset, int(on.sum()), float(pts[-1] - pts[0]), gaps


def _direction(
    t: float, pts: np.ndarray, angles: np.ndarray, ranges: np.ndarray, echo: np.ndarray
) -> dict[str, float]:
    ux, uy = math.cos(t), math.sin(t)
    along = pts[:, 0] * ux + pts[:, 1] * uy
    across = pts[:, 1] * ux - pts[:, 0] * uy
    left = _side_wall(across, along)
    right = _side_wall(-across, along)
    n = max(len(pts), 1)
    width = (left[0] if left else CAP) + (right[0] if right else CAP)
    spans = sorted([left[2] if left else 0.0, right[2] if right else 0.0])
    on = (left[1] if left else 0) + (right[1] if right else 0)
    lo = -(right[0] - WALL_BAND) if right else -CAP
    hi = (left[0] - WALL_BAND) if left else CAP
    inside = int(((across > lo) & (across < hi) & (np.abs(along) <= NEAR)).sum())
    cone = math.radians(FAR_CONE_DEG)
    far = 0
    total = 0
    for way in (t, t + math.pi):
        gap = np.abs(np.remainder(angles - way + math.pi, 2.0 * math.pi) - math.pi)
        beams = gap <= cone
        total += int(beams.sum())
        far += int((beams & ((~echo) | (ranges >= FAR_RANGE))).sum())
    return {
        "log_channel_width": math.log(min(max(width, 0.3), 2 * CAP)),
        "channel_support": on / n,
        "log_channel_span": math.log(min(max(spans[0], 0.1), CAP)),
        "log_channel_span_max": math.log(min(max(spans[1], 0.1), CAP)),
        "channel_inside": inside / n,
        "channel_far": far / total if total else 0.0,
        "channel_gaps": float((left[3] if left else 0) + (right[3] if right else 0)),
        "_key": spans[0],
    }


def channel_features(readings: LaserReadings, segments) -> dict[str, float]:
    """:data:`CHANNEL_FEATURES` of one frame (module docstring); laser only."""
    axis = building_axis(wall_lines(segments))
    echo = readings.echo
    pts = readings.echo_points()
    ranges = np.asarray(readings.ranges, dtype=float)
    angles = np.asarray(readings.angles, dtype=float)
    best = max(
        (_direction(axis + k * math.pi / 2, pts, angles, ranges, echo) for k in range(2)),
        key=lambda f: f["_key"],
    )
    best.pop("_key")
    return best
