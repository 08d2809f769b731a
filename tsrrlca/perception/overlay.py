"""Pictures and tables of one percept: the landmarks drawn over the scan, Table 1's layout."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from tsrrlca.perception.config import DEFAULT_CONFIG, PerceptionConfig
from tsrrlca.perception.percept import Analysis
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.maps import Map
from tsrrlca.vocabulary import Landmark, LandmarkKind

_STYLE = {
    LandmarkKind.RIGHT_DISCONTINUITY: ("#d62728", ">", "r: right discontinuity"),
    LandmarkKind.LEFT_DISCONTINUITY: ("#1f77b4", "<", "l: left discontinuity"),
    LandmarkKind.WALL: ("#2ca02c", "o", "w: wall (nearest point)"),
    LandmarkKind.CORNER: ("#ff7f0e", "s", "c: corner"),
    LandmarkKind.OBSTACLE: ("#9467bd", "X", "o: obstacle (sonar echo)"),
}


def landmark_table(landmarks: tuple[Landmark, ...] | list[Landmark]) -> str:
    """The landmarks as Table 1 of the paper: ``N  DL  thetaL  A  T``, two decimals."""
    lines = [f"{'N':>3}  {'DL':>6}  {'thetaL':>8}  {'A':>6}  T"]
    for n, m in enumerate(landmarks, start=1):
        lines.append(
            f"{n:>3}  {m.distance:6.2f}  {m.angle_deg:8.2f}  {m.attribute:6.2f}  {m.kind.value}"
        )
    return "\n".join(lines)


def _polar(distance: float, angle_deg: float) -> tuple[float, float]:
    a = math.radians(angle_deg)
    return distance * math.cos(a), distance * math.sin(a)


def draw_analysis(
    analysis: Analysis,
    path: str | Path,
    *,
    world: Map | None = None,
    pose: Pose | None = None,
    title: str = "",
    config: PerceptionConfig = DEFAULT_CONFIG,
) -> Path:
    """Draw the scan and its landmarks in the robot frame (x forward = up, y left = left).

    Args:
        analysis: from :func:`tsrrlca.perception.percept.analyse`.
        path: the PNG to write.
        world, pose: when given, the map's walls, seen from ``pose``, are drawn faintly beneath.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Wedge

    # Drawing axes: right = robot's -y (its right), up = robot's +x (forward).
    def view(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        return -p[:, 1], p[:, 0]

    fig, (ax, side) = plt.subplots(
        1, 2, figsize=(12.5, 7.5), dpi=110, gridspec_kw={"width_ratios": [3.2, 1.0]}
    )
    laser, percept = analysis.laser, analysis.percept
    reach = laser.max_range
    ax.add_patch(Wedge((0, 0), reach, 0, 180, color="#f4f4f4", zorder=0))
    if world is not None and pose is not None:
        for x1, y1, x2, y2 in world.segments:
            local = pose.to_robot_frame(np.array([[x1, y1], [x2, y2]]))
            ax.plot(*view(local), color="#bbbbbb", lw=1.0, zorder=1)
    echo = laser.echo
    pts = laser.points()
    ax.scatter(*view(pts[echo]), s=4, color="#555555", zorder=2, label="laser points")
    for p in pts[~echo]:
        ax.plot(*view(np.array([[0.0, 0.0], p])), color="#dddddd", lw=0.5, zorder=1)
    for seg in analysis.segments:
        ax.plot(
            *view(np.stack([seg.start, seg.end])),
            color=_STYLE[LandmarkKind.WALL][0],
            lw=3.0,
            alpha=0.7,
            solid_capstyle="round",
            zorder=3,
        )
    for door in percept.doors:
        jambs = np.array(
            [
                _polar(door.right.distance, door.right.angle_deg),
                _polar(door.left.distance, door.left.angle_deg),
            ]
        )
        ax.plot(*view(jambs), color="#17becf", lw=4.0, zorder=4)
        cx, cy = view(np.array([_polar(door.distance, door.angle_deg)]))
        ax.annotate(
            f"door {door.width:.2f} m",
            (cx[0], cy[0]),
            color="#0e7c86",
            fontsize=8,
            xytext=(0, -12),
            textcoords="offset points",
            ha="center",
        )
    seen: set[LandmarkKind] = set()
    for n, m in enumerate(percept.landmarks, start=1):
        colour, marker, label = _STYLE[m.kind]
        x, y = view(np.array([_polar(m.distance, m.angle_deg)]))
        ax.scatter(
            x,
            y,
            s=70,
            marker=marker,
            color=colour,
            edgecolor="black",
            linewidth=0.6,
            zorder=5,
            label=None if m.kind in seen else label,
        )
        seen.add(m.kind)
        ax.annotate(
            str(n), (x[0], y[0]), fontsize=8, xytext=(4, 4), textcoords="offset points", zorder=6
        )
    for a, r in zip(analysis.sonar.angles, analysis.sonar.ranges, strict=True):
        ax.plot(
            *view(np.array([[0.0, 0.0], [r * math.cos(a), r * math.sin(a)]])),
            color=_STYLE[LandmarkKind.OBSTACLE][0],
            lw=0.8,
            ls=":",
            zorder=2,
        )
    ax.add_patch(Circle((0, 0), 0.25, color="#333333", zorder=6))
    ax.arrow(0, 0, 0, 0.45, width=0.05, color="white", zorder=7, length_includes_head=True)
    extent = pts[echo] if echo.any() else np.zeros((1, 2))
    sonar = np.stack(
        [
            analysis.sonar.ranges * np.cos(analysis.sonar.angles),
            analysis.sonar.ranges * np.sin(analysis.sonar.angles),
        ],
        axis=1,
    )
    xs, ys = view(np.vstack([extent, [[0.0, 0.0]], sonar]))
    pad = 0.7
    ax.set_xlim(min(xs.min(), -1.0) - pad, max(xs.max(), 1.0) + pad)
    ax.set_ylim(min(ys.min(), -1.0) - pad, max(ys.max(), 1.0) + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("robot y (m), left positive")
    ax.set_ylabel("robot x, forward (m)")
    ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{-v:g}"))
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_title(f"{title}  place: {percept.place.value}".strip(), fontsize=11)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3, fontsize=8, frameon=False)
    side.axis("off")
    table = landmark_table(percept.landmarks)
    doors = "\n".join(
        f"door {r + 1}-{left + 1}: {d.distance:.2f} m, {d.angle_deg:.1f} deg"
        for d, (r, left) in zip(percept.doors, percept.door_indices(), strict=True)
    )
    text = f"{table}\n\n{doors}\nplace: {percept.place.value}"
    path = Path(path)
    fig.tight_layout()
    top = ax.get_position().y1
    fig.text(side.get_position().x0, top, text, family="monospace", fontsize=8, va="top")
    fig.savefig(path)
    plt.close(fig)
    return path


#: Colours of the places along a logged path.
PLACE_COLOURS = {
    "in-room": "#d62728",
    "in-corridor": "#1f77b4",
    "in-intersection": "#2ca02c",
    "in-door": "#ff7f0e",
}


def draw_log_places(
    poses: np.ndarray,
    points: list[np.ndarray],
    places: list[str],
    path: str | Path,
    *,
    title: str = "",
) -> Path:
    """Draw a real log's scans in its map frame and, over the robot's path, the place of each
    scan.

    Args:
        poses: ``(N, 3)`` the robot's pose of each scan (m, m, rad; the log's map frame).
        points: for each scan, ``(K, 2)`` its laser echoes in the map frame (m).
        places: the place of each scan (``Place.value``).
        path: the PNG to write.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    span = np.ptp(poses[:, :2], axis=0) + 16.0
    scale = 9.0 / max(float(span.max()), 1.0)
    fig, ax = plt.subplots(figsize=(span[0] * scale + 1.0, span[1] * scale + 1.0), dpi=110)
    cloud = np.vstack(points) if points else np.zeros((0, 2))
    ax.scatter(cloud[:, 0], cloud[:, 1], s=0.15, color="#444444", linewidths=0, zorder=1)
    ax.plot(poses[:, 0], poses[:, 1], color="#999999", lw=0.6, zorder=2)
    for place, colour in PLACE_COLOURS.items():
        mine = [i for i, p in enumerate(places) if p == place]
        if mine:
            ax.scatter(
                poses[mine, 0],
                poses[mine, 1],
                s=14,
                color=colour,
                zorder=3,
                label=f"{place} ({len(mine)})",
            )
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_title(title, fontsize=10)
    ax.legend(loc="best", fontsize=8, markerscale=1.5)
    path = Path(path)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
