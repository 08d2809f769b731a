"""Obstacles: sonar echoes within range (Figure 1(e)).

Each back sonar that hears an echo closer than its maximum range gives ``(DL, thetaL, 0, o)``: the
echo's range (m) and the sonar's axis (deg). A sonar at its maximum range heard nothing.
"""

from __future__ import annotations

import math

from tsrrlca.perception.config import DEFAULT_CONFIG, PerceptionConfig
from tsrrlca.perception.marks import landmark
from tsrrlca.perception.readings import SonarReadings, sonar_readings
from tsrrlca.sim.sensors import Scan
from tsrrlca.vocabulary import Landmark, LandmarkKind


def find_obstacles(readings: SonarReadings) -> tuple[Landmark, ...]:
    """The ``o`` landmarks of the sonar readings, by angle."""
    top = readings.max_range
    marks = (
        landmark(r, math.degrees(a), 0.0, LandmarkKind.OBSTACLE)
        for a, r in zip(readings.angles.tolist(), readings.ranges.tolist(), strict=True)
        if r < top
    )
    return tuple(sorted(marks, key=lambda m: m.angle_deg))


def obstacles(scan: Scan, config: PerceptionConfig = DEFAULT_CONFIG) -> tuple[Landmark, ...]:
    """The obstacle landmarks (``o``) of one scan, by angle."""
    return find_obstacles(sonar_readings(scan, config))
