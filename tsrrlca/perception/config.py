"""The settings of landmark extraction, one frozen dataclass with the values used everywhere.

The same :data:`DEFAULT_CONFIG` is used on every map (nothing is tuned per map); the reasons for
each value are in ``docs/perception.md``. Lengths are metres, angles degrees unless a name ends in
``_rad``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class PerceptionConfig:
    """Thresholds of the discontinuity, wall, corner and door detectors."""

    # --- readings -------------------------------------------------------------------------
    laser_range: float = 8.0
    """Range (m) of the paper's laser. Any laser is read as this one: a reading beyond it (the
    50-82 m of real SICK lasers) saw nothing, as a reading at the max range does."""
    fallback_laser_max_range: float = 8.0
    """Max range (m) used when a scan's own ``laser_max_range`` is not a positive number."""
    fallback_sonar_max_range: float = 6.0
    """Max range (m) used when a scan's own ``sonar_max_range`` is not a positive number."""

    # --- discontinuities ------------------------------------------------------------------
    discontinuity_min_depth: float = 0.30
    """Smallest range jump (m) between consecutive readings that counts as a discontinuity."""
    discontinuity_incidence_deg: float = 10.0
    """Adaptive part of the threshold: a jump is abrupt only if a flat surface would have to be
    seen at an incidence below this angle to produce it (Borges & Aldon's breakpoint rule)."""
    range_noise_std: float = 0.01
    """Range noise (m) of the laser; three of it are added to the adaptive threshold."""
    continuation_tolerance: float = 0.05
    """A jump whose far point continues the near side's straight surface within this distance (m)
    is a wall seen nearly edge-on, not a discontinuity."""
    max_beam_gap_deg: float = 5.0
    """Consecutive usable readings further apart than this (after dropping bad readings) are not
    compared: the reading between them is unknown."""

    # --- walls ----------------------------------------------------------------------------
    hough_rho_step: float = 0.08
    """Distance resolution (m) of the Hough accumulator."""
    hough_theta_step_deg: float = 2.0
    """Angle resolution (deg) of the Hough accumulator."""
    hough_candidates: int = 40
    """Lines asked from one Hough transform; they are taken greedily by votes."""
    hough_rounds: int = 2
    """Hough transforms run at most, each over the points no wall has claimed yet."""
    hough_band: float = 0.10
    """Half-width (m) of the band around a Hough line whose points seed the least-squares fit."""
    inlier_tolerance: float = 0.05
    """Largest distance (m) of a point from a fitted wall line to belong to the wall."""
    wall_min_points: int = 4
    """Fewest laser points on a wall."""
    wall_min_length: float = 0.15
    """Shortest wall (m) kept; the paper's ``small`` walls start here."""
    wall_split_gap: float = 0.25
    """A wall is split where consecutive points along it are further apart than this (m) and at
    least one beam between them saw something else (a door, an occluding obstacle)."""
    wall_split_gap_always: float = 1.0
    """A wall is split where consecutive points along it are further apart than this (m) even when
    no beam fell between them."""

    # --- corners --------------------------------------------------------------------------
    corner_min_angle_deg: float = 45.0
    """Smallest angle (deg) between two walls that makes a corner; the largest is 180 minus it."""
    corner_reach: float = 0.30
    """The meeting point of two walls must be within this distance (m) of both walls' points."""
    corner_seen_tolerance: float = 0.30
    """A beam within one step of the corner's bearing must read the corner's distance within this
    many metres: the corner itself is seen, neither hidden nor an opening."""
    corner_merge_distance: float = 0.20
    """Corners closer together than this (m) are one corner."""

    # --- doors ----------------------------------------------------------------------------
    door_min_width: float = 0.50
    """Narrowest door (m) between the jambs of an ``r`` followed by an ``l``."""
    door_max_width: float = 1.40
    """Widest door (m); wider openings (corridor mouths) are not doors."""
    door_jamb_reach: float = 0.15
    """A wall whose end is within this distance (m) of a jamb ends at that jamb."""
    door_wall_angle_deg: float = 25.0
    """A wall ending at a jamb must run within this angle (deg) of the line between the jambs."""

    # --- place ----------------------------------------------------------------------------
    place_model: str = "clusters"
    """The place classifier :func:`tsrrlca.perception.percept.perceive` uses when it is given
    none: ``"clusters"`` (the committed k-means model, the default every r-state is made with),
    ``"forest"`` (geometric features and a random forest, :mod:`place_forest`, trained on Map
    1 and stretched copies of it) or ``"buildings"`` (a forest of the same kind with the channel
    features, trained on Map 1 and floor plans drawn at random, with the door predicate)."""

    @property
    def hough_theta_step_rad(self) -> float:
        return math.radians(self.hough_theta_step_deg)


DEFAULT_CONFIG = PerceptionConfig()

#: Scans and clusters of the committed place model (``tsrrlca train-place`` defaults).
DEFAULT_TRAINING_POSES = 3000
DEFAULT_CLUSTERS = 128

#: Names of the place models (``PerceptionConfig.place_model``, ``--place-model``).
PLACE_MODELS = ("clusters", "forest", "buildings")
