"""Pictures of maps: place regions, walls, doors, obstacles, goals, starts, and a robot's rays.

Drawing uses matplotlib's object interface on a :class:`~matplotlib.figure.Figure` rendered by the
Agg canvas, so it needs no display and leaves pyplot's global state alone. Coordinates are the
map frame (metres, x right, y up).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Polygon, Wedge
from shapely.geometry import Point
from shapely.geometry import Polygon as ShapelyPolygon
from shapely.ops import polylabel, unary_union

from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.maps import ROBOT_RADIUS, Map
from tsrrlca.sim.sensors import LaserConfig, Scan, SonarConfig, read_scan
from tsrrlca.vocabulary import Place

#: Fill colour of each kind of place region.
PLACE_COLOURS: dict[Place, str] = {
    Place.ROOM: "#f6e7bf",
    Place.CORRIDOR: "#bcd8ee",
    Place.INTERSECTION: "#f2a07b",
    Place.DOOR: "#8fd18f",
}
WALL_COLOUR = "#202020"
OBSTACLE_COLOUR = "#7a6a5a"
DOOR_COLOUR = "#1b7a1b"
GOAL_COLOUR = "#c0127a"
START_COLOUR = "#1f3fbf"
LASER_COLOUR = "#d62020"
SONAR_COLOUR = "#7b2fbf"
ROBOT_COLOUR = "#2a9d8f"


def draw_structure(ax: Axes, world: Map, *, light: bool = False) -> None:
    """The place regions, obstacles, walls and doors of ``world`` on ``ax``: as :func:`draw_map`
    shows a map, or ``light`` (faded regions and obstacles, thinner lines) for a plan under
    paths drawn over it."""
    for region in world.regions:
        ax.add_patch(
            Polygon(
                region.polygon,
                closed=True,
                facecolor=PLACE_COLOURS[region.place],
                edgecolor="none" if light else "white",
                linewidth=0.8,
                alpha=0.45 if light else None,
                zorder=1,
            )
        )
    for obstacle in world.obstacles:
        ax.add_patch(
            Polygon(
                obstacle.polygon,
                closed=True,
                facecolor=OBSTACLE_COLOUR,
                edgecolor="#3b3026",
                linewidth=0.6 if light else 0.8,
                hatch=None if light else "///",
                alpha=0.6 if light else None,
                zorder=2 if light else 3,
            )
        )
    lines = 3 if light else 4  # the walls' and doors' zorder
    walls = np.asarray(world.walls, dtype=float).reshape(-1, 2, 2)
    ax.add_collection(
        LineCollection(
            walls,
            colors=WALL_COLOUR,
            linewidths=1.8 if light else 2.2,
            capstyle=None if light else "projecting",
            zorder=lines,
        )
    )
    openings = np.array([d.jambs for d in world.doors]).reshape(-1, 2, 2)
    if len(openings):
        ax.add_collection(
            LineCollection(
                openings,
                colors=DOOR_COLOUR,
                linewidths=1.0 if light else 1.2,
                linestyles="--",
                zorder=lines,
            )
        )
        if not light:
            jambs = openings.reshape(-1, 2)
            ax.plot(jambs[:, 0], jambs[:, 1], "o", color=DOOR_COLOUR, markersize=2.5, zorder=5)


def legend_below(
    ax: Axes, handles: list[Line2D], *, gap: float = 0.07, fontsize: float = 7.0
) -> None:
    """The legend of a map picture: ``handles`` in two columns under the axes, ``gap`` (a
    share of the axes' height) below them, with no frame."""
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, -gap),
        ncol=2,
        fontsize=fontsize,
        frameon=False,
    )


def draw_map(ax: Axes, world: Map, *, names: bool = True) -> None:
    """Draw regions (coloured by place), walls, doors, obstacles, goals and starts on ``ax``."""
    draw_structure(ax, world)
    for region in world.regions if names else ():
        if region.place != Place.DOOR:
            x, y = _label_point(region.polygon, world)
            ax.text(
                x,
                y,
                region.name.replace("_", " "),
                fontsize=7,
                color="#555555",
                ha="center",
                va="center",
                style="italic",
                zorder=5,
            )
    for name, (x, y) in world.goals.items():
        ax.plot(
            x,
            y,
            "*",
            color=GOAL_COLOUR,
            markersize=9,
            markeredgecolor="white",
            markeredgewidth=0.5,
            zorder=6,
        )
        if names:
            ax.annotate(
                name,
                (x, y),
                xytext=(4, 4),
                textcoords="offset points",
                fontsize=5.5,
                color=GOAL_COLOUR,
                zorder=6,
            )
    for name, pose in world.starts.items():
        _draw_start(ax, pose)
        if names:
            ax.annotate(
                name,
                (pose.x, pose.y),
                xytext=(4, -8),
                textcoords="offset points",
                fontsize=5.5,
                color=START_COLOUR,
                zorder=6,
            )
    margin = 0.3
    ax.set_xlim(-margin, world.width + margin)
    ax.set_ylim(-margin, world.height + margin)
    ax.set_aspect("equal")
    ax.set_xticks(np.arange(0.0, world.width + 1e-9, 1.0))
    ax.set_yticks(np.arange(0.0, world.height + 1e-9, 1.0))
    ax.tick_params(labelsize=7)
    ax.grid(True, color="#999999", linewidth=0.3, alpha=0.5, zorder=0)
    ax.set_axisbelow(True)
    ax.set_xlabel("x (m)", fontsize=8)
    ax.set_ylabel("y (m)", fontsize=8)


def draw_robot(
    ax: Axes,
    pose: Pose,
    scan: Scan | None = None,
    *,
    radius: float = ROBOT_RADIUS,
    sonar: SonarConfig | None = None,
) -> None:
    """Draw the robot disc and heading at ``pose`` and, if given, its laser and sonar rays.

    ``scan`` is in the robot frame (as :func:`~tsrrlca.sim.sensors.read_scan` returns it);
    laser beams are drawn to their end points, each sonar as its cone to the echo's range.
    """
    if scan is not None:
        ends = pose.to_map_frame(scan.laser_points())
        origin = np.broadcast_to(pose.xy, ends.shape)
        ax.add_collection(
            LineCollection(
                np.stack([origin, ends], axis=1),
                colors=LASER_COLOUR,
                linewidths=0.4,
                alpha=0.45,
                zorder=7,
            )
        )
        hits = scan.laser_ranges < scan.laser_max_range
        ax.plot(ends[hits, 0], ends[hits, 1], ".", color=LASER_COLOUR, markersize=2, zorder=7)
        half_cone = (sonar or SonarConfig()).cone_deg / 2.0
        for axis, distance in zip(scan.sonar_angles, scan.sonar_ranges, strict=True):
            heading = math.degrees(pose.theta + axis)
            ax.add_patch(
                Wedge(
                    pose.xy,
                    distance,
                    heading - half_cone,
                    heading + half_cone,
                    facecolor=SONAR_COLOUR,
                    alpha=0.25,
                    edgecolor=SONAR_COLOUR,
                    linewidth=0.6,
                    zorder=7,
                )
            )
    ax.add_patch(
        Circle(pose.xy, radius, facecolor=ROBOT_COLOUR, edgecolor="black", linewidth=0.8, zorder=8)
    )
    tip = pose.xy + radius * np.array([math.cos(pose.theta), math.sin(pose.theta)])
    ax.plot([pose.x, tip[0]], [pose.y, tip[1]], color="black", linewidth=1.2, zorder=9)


def map_figure(
    world: Map,
    robot: Pose | None = None,
    *,
    scan: Scan | None = None,
    laser: LaserConfig | None = None,
    sonar: SonarConfig | None = None,
    names: bool = True,
) -> Figure:
    """A figure of ``world`` with a legend; with ``robot``, the robot and its rays.

    Without ``scan``, the robot's readings are computed noise-free from the map's segments.
    """
    width_in = min(16.0, 0.62 * world.width + 3.2)
    height_in = width_in * (world.height + 1.2) / (world.width + 5.2)
    fig = Figure(figsize=(width_in, max(height_in, 4.0)))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_map(ax, world, names=names)
    title = f"{world.name}: {world.width:.1f} x {world.height:.1f} m"
    if robot is not None:
        if scan is None:
            scan = read_scan(
                robot, world.segments, laser=laser or LaserConfig(), sonar=sonar or SonarConfig()
            )
        draw_robot(ax, robot, scan, sonar=sonar)
        place = world.place_at(robot.x, robot.y)
        title += (
            f"; robot at ({robot.x:.2f}, {robot.y:.2f}), {math.degrees(robot.theta):.0f} deg, "
            f"{place.value if place else 'outside every region'}"
        )
    ax.set_title(title, fontsize=9)
    ax.legend(
        handles=_legend_handles(world, robot is not None),
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=7,
        frameon=False,
    )
    fig.tight_layout()
    return fig


def save_map_picture(
    world: Map,
    path: str | Path,
    robot: Pose | None = None,
    *,
    dpi: int = 120,
    scan: Scan | None = None,
) -> Path:
    """Write :func:`map_figure` to ``path`` (PNG); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    map_figure(world, robot, scan=scan).savefig(path, dpi=dpi)
    return path


def _legend_handles(world: Map, with_robot: bool) -> list:
    present = {r.place for r in world.regions}
    handles: list = [
        Patch(facecolor=PLACE_COLOURS[p], edgecolor="#888888", label=p.value)
        for p in Place
        if p in present
    ]
    handles += [
        Line2D([], [], color=WALL_COLOUR, linewidth=2.2, label="wall"),
        Line2D(
            [],
            [],
            color=DOOR_COLOUR,
            linewidth=1.2,
            linestyle="--",
            marker="o",
            markersize=2.5,
            label="door opening",
        ),
        Patch(facecolor=OBSTACLE_COLOUR, edgecolor="#3b3026", hatch="///", label="obstacle"),
        Line2D([], [], color=GOAL_COLOUR, marker="*", linestyle="", markersize=9, label="goal"),
        Line2D(
            [], [], color=START_COLOUR, marker=">", linestyle="", markersize=6, label="start pose"
        ),
    ]
    if with_robot:
        handles += [
            Patch(facecolor=ROBOT_COLOUR, edgecolor="black", label="robot (r = 0.25 m)"),
            Line2D([], [], color=LASER_COLOUR, linewidth=0.8, label="laser (181 beams)"),
            Patch(facecolor=SONAR_COLOUR, alpha=0.35, label="sonar cones"),
        ]
    return handles


def _draw_start(ax: Axes, pose: Pose, length: float = 0.45) -> None:
    dx, dy = length * math.cos(pose.theta), length * math.sin(pose.theta)
    ax.annotate(
        "",
        xy=(pose.x + dx, pose.y + dy),
        xytext=(pose.x, pose.y),
        arrowprops={"arrowstyle": "-|>", "color": START_COLOUR, "linewidth": 1.4},
        zorder=6,
    )
    ax.plot(pose.x, pose.y, "o", color=START_COLOUR, markersize=3, zorder=6)


def _label_point(polygon: np.ndarray, world: Map) -> tuple[float, float]:
    """A point for a region's name: the spot farthest from its edges, obstacles and markers."""
    shape = ShapelyPolygon(polygon)
    markers = [Point(xy) for xy in world.goals.values()]
    markers += [Point(p.x, p.y) for p in world.starts.values()]
    blocked = unary_union(
        [ShapelyPolygon(o.polygon).buffer(0.15) for o in world.obstacles]
        + [m.buffer(0.5) for m in markers]
    )
    if not blocked.is_empty:
        free = shape.difference(blocked)
        free_parts = sorted(getattr(free, "geoms", [free]), key=lambda g: -g.area)
        if free_parts and not free_parts[0].is_empty:
            shape = free_parts[0]
    point = polylabel(shape, tolerance=0.05)
    return float(point.x), float(point.y)
