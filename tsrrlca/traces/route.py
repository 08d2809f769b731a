"""The goal a navigating robot relates to: the far goal itself, or the next sub-goal on its route.

The paper's r-state holds ``goal_position``: the orientation and distance of the navigation goal
from the robot, computed from the robot's localisation on the map. A reactive policy on such a
relation cannot know which door leads to a goal behind a wall; the person who demonstrates can,
because a person plans on the map. With the **route** relation the robot plans too, and relates
to a point it can see: the farthest point of its route, at most ``lookahead`` metres of route
ahead, that the straight line from the robot reaches without passing closer than ``sight``
metres to a wall or obstacle. Navigation becomes a chain of short tasks in sight, the kind the
relational policy transfers from one building to another (following shows it), and near the goal
the sub-goal is the goal itself.

* :class:`GoalRelation`: ``far`` (the paper's), ``route``, or ``trail``: the route for
  navigation, and for following the latest point of the target's trail that is in sight
  (:meth:`Route.trail_point`): a target that has turned a corner is followed to the corner,
  the way the person who demonstrates follows it, not straight at the wall between them.
* :class:`Route`: the sub-goal on the route to one goal, read from the planner's cost-to-go field
  (Dijkstra from the goal over the clearance-weighted grid of :mod:`tsrrlca.traces.planner`,
  computed once per goal and cached), so a sub-goal costs a pointer walk, not a search.
* :class:`GoalView`: what the robot perceives of the goal under a relation, the function every
  stage calls (cloning, learning, evaluation, running a policy), so all of them see one goal.

The robot's pose is its localisation (in the simulator, the true pose: the goal distance and
bearing of every frame already assume a localised robot, as the paper's robot was). Metres and
radians in the map frame.
"""

from __future__ import annotations

import math
from enum import StrEnum

import numpy as np

from tsrrlca.errors import TsrrlcaError
from tsrrlca.pipeline import goal_in_robot_frame
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.maps import ROBOT_RADIUS, Map
from tsrrlca.traces.planner import CostToGo, Planner, PlanningError

#: A point ``(x, y)`` in the map frame (m).
Point = tuple[float, float]

#: Metres of route ahead of the robot the sub-goal may lie.
LOOKAHEAD = 2.5
#: The straight line to the sub-goal keeps at least this clearance (m): the robot's radius.
SIGHT = ROBOT_RADIUS
#: Half-width (cells) of the window searched for a free cell next to a robot that stands closer
#: to a wall than the grid's inflation.
_WINDOW = 12
#: Route points and sight-line samples are taken every this many grid cells.
_EVERY = 2


class GoalRelation(StrEnum):
    """Which goal a navigating robot's ``goal_position`` relates to (module docstring)."""

    FAR = "far"  # the task's goal point (the paper)
    ROUTE = "route"  # the next sub-goal in sight on the planned route
    TRAIL = "trail"  # route, and following: the latest point of the target's trail in sight

    @classmethod
    def parse(cls, value: str, what: str = "--goal-relation") -> GoalRelation:
        try:
            return cls(value)
        except ValueError:
            raise TsrrlcaError(
                f"{what}: expected one of {', '.join(m.value for m in cls)}, got {value!r}"
            ) from None


class Route:
    """Sub-goals on the routes of one map (one planner, one cost-to-go field per goal).

    Args:
        planner: the planner of the map (the demonstrator's, so that the teacher and the route
            share their cached fields).
        lookahead: metres of route ahead of the robot the sub-goal may lie.
        sight: the clearance (m) the straight line from the robot to the sub-goal keeps.
    """

    def __init__(
        self, planner: Planner, *, lookahead: float = LOOKAHEAD, sight: float = SIGHT
    ) -> None:
        if not lookahead > 0.0:
            raise ValueError(f"Route: lookahead must be positive, got {lookahead}")
        self.planner = planner
        self.grid = planner.grid
        self.lookahead = lookahead
        self.sight = sight

    @property
    def map(self) -> Map:
        return self.planner.map

    def subgoal(self, xy: Point, goal: Point) -> Point:
        """The sub-goal (m, map frame) for a robot at ``xy`` heading for ``goal``.

        The route is the pointer walk of the goal's cost-to-go field from the free cell nearest
        the robot. The sub-goal is ``goal`` itself when it is in sight and at most ``lookahead``
        metres of route away; otherwise the farthest route point within ``lookahead`` metres
        that is in sight (the first route point if none is). Where the goal cannot be reached
        from the robot's cell, the goal itself.
        """
        try:
            field = self.planner.cost_to_go(np.asarray(goal, dtype=float))
        except PlanningError:
            return goal
        cell = self._start_cell(xy, field)
        if cell is None:
            return goal
        points = self._route_ahead(cell, field)
        if points is None:  # the goal lies within the lookahead
            if self.in_sight(xy, goal):
                return goal
            points = self._route_ahead(cell, field, to_goal=True)
            assert points is not None
        points = np.vstack([points[-1:0:-_EVERY][::-1], points[-1:]]) if len(points) > 2 else points
        seen = np.flatnonzero(self.sight_mask(xy, points))
        k = int(seen[-1]) if len(seen) else 0
        return float(points[k, 0]), float(points[k, 1])

    def trail_point(self, xy: Point, trail: np.ndarray) -> Point:
        """The latest point of ``trail`` ``(K, 2)`` (where the target has been, oldest first,
        the target now last; m) in sight from ``xy``: the target itself when it is in sight or
        when no point of its trail is."""
        trail = np.asarray(trail, dtype=float).reshape(-1, 2)
        target = (float(trail[-1, 0]), float(trail[-1, 1]))
        # the target first, sampled as the whole trail would be: usually it is in sight, and
        # one sight line replaces the trail's
        reach = float(np.hypot(*(trail - np.asarray(xy, dtype=float)).T).max())
        if self.sight_mask(xy, trail[-1:], reach)[0]:
            return target
        seen = np.flatnonzero(self.sight_mask(xy, trail[:-1], reach))
        if not len(seen):
            return target
        k = int(seen[-1])
        return float(trail[k, 0]), float(trail[k, 1])

    def to_go(self, xy: Point, goal: Point) -> float:
        """The route's cost from ``xy`` to ``goal``: metres, weighted up next to walls as the
        planner weighs them (inf where the goal cannot be reached)."""
        try:
            field = self.planner.cost_to_go(np.asarray(goal, dtype=float))
        except PlanningError:
            return math.inf
        cell = self._start_cell(xy, field)
        return math.inf if cell is None else float(field.cost[cell])

    def in_sight(self, a: Point, b: Point) -> bool:
        """Whether the straight line from ``a`` to ``b`` keeps ``sight`` metres from every wall
        and obstacle (sampled every two grid cells; the first ``sight`` metres from ``a`` excepted,
        where a robot that touches a wall stands)."""
        return bool(self.sight_mask(a, np.asarray([b], dtype=float))[0])

    def sight_mask(self, a: Point, points: np.ndarray, reach: float | None = None) -> np.ndarray:
        """:meth:`in_sight` from ``a`` to each of ``points`` ``(K, 2)``, in one array pass:
        every line sampled as finely as the longest (or a line of ``reach`` metres) needs."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        origin = np.asarray(a, dtype=float)
        delta = points - origin
        length = np.hypot(delta[:, 0], delta[:, 1])
        step = _EVERY * self.grid.config.resolution
        longest = float(length.max(initial=0.0)) if reach is None else reach
        n = max(2, math.ceil(longest / step) + 1)
        t = np.linspace(0.0, 1.0, n)
        along = length[:, None] * t[None, :]  # (K, n) metres from a
        samples = origin + t[None, :, None] * delta[:, None, :]  # (K, n, 2)
        clear = self.grid.clearance_at(samples.reshape(-1, 2)).reshape(len(points), n)
        ignored = (along < self.sight) | (along > length[:, None] - 0.05)
        return np.all((clear >= self.sight) | ignored, axis=1)

    # ------------------------------------------------------------------ internals
    def _start_cell(self, xy: Point, field: CostToGo) -> tuple[int, int] | None:
        """The robot's cell, or the nearest free cell with a finite cost in a window around it
        (a robot next to a wall stands in the grid's inflation zone)."""
        grid = self.grid
        row, col = grid.cell_of(np.asarray(xy, dtype=float))
        if grid.free[row, col] and math.isfinite(field.cost[row, col]):
            return row, col
        r0, r1 = max(0, row - _WINDOW), min(grid.rows, row + _WINDOW + 1)
        c0, c1 = max(0, col - _WINDOW), min(grid.cols, col + _WINDOW + 1)
        ok = grid.free[r0:r1, c0:c1] & np.isfinite(field.cost[r0:r1, c0:c1])
        rows, cols = np.nonzero(ok)
        if len(rows) == 0:
            try:
                cell = grid.nearest_free_cell(np.asarray(xy, dtype=float))
            except PlanningError:
                return None
            return cell if math.isfinite(field.cost[cell]) else None
        d = (rows + r0 - row) ** 2 + (cols + c0 - col) ** 2
        k = int(np.argmin(d))
        return int(rows[k] + r0), int(cols[k] + c0)

    def _route_ahead(
        self, cell: tuple[int, int], field: CostToGo, *, to_goal: bool = False
    ) -> np.ndarray | None:
        """Route points ``(K, 2)`` (m) from ``cell`` along the field's pointers up to
        ``lookahead`` metres; None when the goal cell comes first (unless ``to_goal``, which
        returns the points up to it, the goal included)."""
        res = self.grid.config.resolution
        width = field.width
        cells = [cell]
        travelled = 0.0
        current = cell
        while travelled < self.lookahead:
            if current == field.goal_cell:
                if not to_goal:
                    return None
                break
            nxt = int(field.next_cell[current])
            if nxt < 0:
                break
            following = (nxt // width - 1, nxt % width - 1)
            travelled += res * math.hypot(following[0] - current[0], following[1] - current[1])
            cells.append(following)
            current = following
        points = self.grid.centre_of(np.array(cells))
        if to_goal:
            points = np.vstack([points, np.asarray(field.goal, dtype=float)])
        return points


class GoalView:
    """What the robot perceives of its goal: distance (m) and bearing (rad, robot frame).

    Under ``route`` and ``trail`` navigation relates to the sub-goal on the planned route
    (:meth:`Route.subgoal`); following relates to the target itself under ``far`` and
    ``route``, and under ``trail`` to the latest point of the target's trail in sight
    (:meth:`Route.trail_point`).

    Args:
        relation: the goal relation.
        route: the map's :class:`Route` (needed by ``route``; made from ``planner`` if absent).
        planner: the map's planner, to make the route from (optional under ``far``).
    """

    def __init__(
        self,
        relation: GoalRelation = GoalRelation.FAR,
        route: Route | None = None,
        *,
        planner: Planner | None = None,
    ) -> None:
        self.relation = GoalRelation(relation)
        if route is None and planner is not None:
            route = Route(planner)
        if self.relation is not GoalRelation.FAR and route is None:
            raise ValueError(f"GoalView: the {self.relation} relation needs a route or a planner")
        #: The map's routes (None under ``far`` when no planner was given).
        self.route = route

    def point(self, pose: Pose, goal: Point, kind: str, trail: np.ndarray | None = None) -> Point:
        """The point (m, map frame) the robot relates to: under ``far`` the goal itself;
        navigating under ``route`` or ``trail``, the sub-goal; following under ``trail``, the
        latest point of ``trail`` (where the target has been, the target now last) in sight."""
        if self.relation is GoalRelation.FAR:
            return goal
        assert self.route is not None
        if kind == "navigate":
            return self.route.subgoal((pose.x, pose.y), goal)
        if self.relation is GoalRelation.TRAIL and trail is not None and len(trail):
            return self.route.trail_point((pose.x, pose.y), trail)
        return goal

    def polar(
        self, pose: Pose, goal: Point, kind: str, trail: np.ndarray | None = None
    ) -> tuple[float, float]:
        """Distance (m) and bearing (rad, robot frame, CCW positive) of :meth:`point`."""
        return goal_in_robot_frame(pose, self.point(pose, goal, kind, trail))
