"""The robot's exteroceptive sensors: a 180-degree front laser and four back sonars.

Both are ray casts against the map's segments (walls, obstacle edges) and discs (other robots).
Ranges are metres; a beam that meets nothing within range reports the maximum range, as
``sensor_msgs/LaserScan`` users expect. Angles are radians in the robot frame (x forward, y left,
counter-clockwise positive).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tsrrlca.sim.geometry import Pose, cast_rays


@dataclass(frozen=True)
class LaserConfig:
    """The front laser: ``beams`` beams evenly spread over ``fov`` radians centred ahead."""

    beams: int = 181
    fov: float = math.pi
    max_range: float = 8.0
    noise_std: float = 0.01  # Gaussian range noise (m)

    def __post_init__(self) -> None:
        if self.beams < 2:
            raise ValueError(f"LaserConfig.beams: expected >= 2, got {self.beams}")
        if not 0.0 < self.fov <= 2.0 * math.pi:
            raise ValueError(f"LaserConfig.fov: expected 0 < fov <= 2 pi rad, got {self.fov}")
        if self.max_range <= 0.0 or self.noise_std < 0.0:
            raise ValueError(
                f"LaserConfig: expected max_range > 0 and noise_std >= 0, got "
                f"{self.max_range} and {self.noise_std}"
            )

    @property
    def angles(self) -> np.ndarray:
        """``(beams,)`` beam directions in the robot frame (rad), right to left."""
        return np.linspace(-self.fov / 2.0, self.fov / 2.0, self.beams)


@dataclass(frozen=True)
class SonarConfig:
    """The back sonars: each a cone returning its nearest echo."""

    angles_deg: tuple[float, ...] = (-170.0, -150.0, 150.0, 170.0)
    max_range: float = 6.0
    cone_deg: float = 15.0
    rays_per_cone: int = 7
    noise_std: float = 0.01  # Gaussian range noise (m)

    def __post_init__(self) -> None:
        if self.rays_per_cone < 1 or self.cone_deg < 0.0 or self.max_range <= 0.0:
            raise ValueError(
                "SonarConfig: expected rays_per_cone >= 1, cone_deg >= 0 and max_range > 0, got "
                f"{self.rays_per_cone}, {self.cone_deg}, {self.max_range}"
            )

    @property
    def angles(self) -> np.ndarray:
        """``(S,)`` sonar axes in the robot frame (rad)."""
        return np.radians(np.asarray(self.angles_deg, dtype=float))

    @property
    def cone_offsets(self) -> np.ndarray:
        """``(rays_per_cone,)`` ray offsets (rad) within one cone, about its axis."""
        half = math.radians(self.cone_deg) / 2.0
        return (
            np.linspace(-half, half, self.rays_per_cone) if self.rays_per_cone > 1 else np.zeros(1)
        )


@dataclass(frozen=True)
class Scan:
    """One reading of the laser and the sonars (robot frame, radians, metres)."""

    laser_angles: np.ndarray  # (B,)
    laser_ranges: np.ndarray  # (B,), in [0, laser_max_range]
    laser_max_range: float
    sonar_angles: np.ndarray  # (S,)
    sonar_ranges: np.ndarray  # (S,), in [0, sonar_max_range]
    sonar_max_range: float

    def laser_points(self) -> np.ndarray:
        """``(B, 2)`` laser end points in the robot frame (m), max-range beams included."""
        return np.stack(
            [
                self.laser_ranges * np.cos(self.laser_angles),
                self.laser_ranges * np.sin(self.laser_angles),
            ],
            axis=1,
        )


def read_scan(
    pose: Pose,
    segments: np.ndarray,
    circles: np.ndarray | None = None,
    laser: LaserConfig = LaserConfig(),
    sonar: SonarConfig = SonarConfig(),
    rng: np.random.Generator | None = None,
) -> Scan:
    """The laser and sonar readings of a robot at ``pose``.

    Args:
        pose: the robot's pose in the map frame; the sensors sit at its centre.
        segments: ``(N, 4)`` occluding segments (m, map frame), e.g. ``Map.segments``.
        circles: ``(K, 3)`` occluding discs ``x, y, radius`` (m, map frame), e.g. another robot.
        laser, sonar: the sensor set-up.
        rng: the source of range noise; None gives noise-free readings.
    """
    laser_angles = laser.angles
    laser_ranges = cast_rays(
        (pose.x, pose.y), laser_angles + pose.theta, laser.max_range, segments, circles
    )
    sonar_axes = sonar.angles
    rays = (sonar_axes[:, None] + sonar.cone_offsets[None, :]).ravel()
    echoes = cast_rays((pose.x, pose.y), rays + pose.theta, sonar.max_range, segments, circles)
    sonar_ranges = echoes.reshape(len(sonar_axes), -1).min(axis=1)
    if rng is not None:
        laser_ranges = _noisy(laser_ranges, laser.max_range, laser.noise_std, rng)
        sonar_ranges = _noisy(sonar_ranges, sonar.max_range, sonar.noise_std, rng)
    return Scan(
        laser_angles=laser_angles,
        laser_ranges=laser_ranges,
        laser_max_range=laser.max_range,
        sonar_angles=sonar_axes,
        sonar_ranges=sonar_ranges,
        sonar_max_range=sonar.max_range,
    )


def _noisy(
    ranges: np.ndarray, max_range: float, std: float, rng: np.random.Generator
) -> np.ndarray:
    """Gaussian noise on real echoes; beams that saw nothing keep reporting the maximum range."""
    if std == 0.0:
        return ranges
    echo = ranges < max_range
    noisy = ranges + rng.normal(0.0, std, size=ranges.shape)
    return np.where(echo, np.clip(noisy, 0.0, max_range), max_range)
