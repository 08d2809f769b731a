"""The route goal relation: the sub-goal in sight on the planned route (tsrrlca.traces.route).

Checked against the map itself: the straight line to a sub-goal keeps the robot's radius from
every wall by the map's exact clearance, the sub-goal lies on the route ahead (its cost to go is
lower than the robot's), and a goal in sight within the lookahead is its own sub-goal.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tsrrlca.errors import TsrrlcaError
from tsrrlca.pipeline import goal_in_robot_frame
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.mapfile import bundled_map
from tsrrlca.sim.maps import ROBOT_RADIUS
from tsrrlca.traces.demonstrator import Demonstrator
from tsrrlca.traces.route import LOOKAHEAD, GoalRelation, GoalView, Route


@pytest.fixture(scope="module")
def map1_route() -> Route:
    return Route(Demonstrator(bundled_map("map1")).planner())


def exact_line_clearance(route: Route, a, b) -> float:
    """The map's exact clearance along the segment a-b, past the robot's radius from a."""
    length = math.hypot(b[0] - a[0], b[1] - a[1])
    t = np.linspace(0.0, 1.0, max(2, math.ceil(length / 0.02) + 1))
    keep = (t * length >= ROBOT_RADIUS) & (t * length <= length - 0.05)
    if not keep.any():
        return math.inf
    t = t[keep]
    points = np.stack([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])], axis=1)
    return float(route.map.clearance(points).min())


def test_a_goal_in_sight_and_near_is_its_own_subgoal(map1_route: Route) -> None:
    # the west corridor (y 3.5-5.5) runs straight: 2 m along it is in sight
    assert map1_route.subgoal((4.0, 4.5), (6.0, 4.5)) == (6.0, 4.5)


def test_a_goal_behind_a_wall_gives_the_door_on_the_way(map1_route: Route) -> None:
    # from inside the lab to the meeting room the route leaves through the lab door,
    # jambs (3.0, 3.5)-(3.9, 3.5): the sub-goal is at that door, not at the far goal
    sub = map1_route.subgoal((2.5, 2.6), (13.0, 6.0))
    assert 3.0 <= sub[0] <= 3.9
    assert 2.9 <= sub[1] <= 4.2
    assert math.hypot(sub[0] - 2.5, sub[1] - 2.6) <= LOOKAHEAD + 1e-9


def test_far_relation_is_the_goal_itself() -> None:
    view = GoalView(GoalRelation.FAR)
    pose = Pose(1.0, 2.0, 0.3)
    assert view.polar(pose, (4.0, -1.0), "navigate") == goal_in_robot_frame(pose, (4.0, -1.0))


def test_following_relates_to_the_target_under_both_relations(map1_route: Route) -> None:
    view = GoalView(GoalRelation.ROUTE, map1_route)
    pose = Pose(2.5, 2.0, 0.0)
    assert view.point(pose, (13.0, 6.0), "follow") == (13.0, 6.0)


def test_route_needs_a_planner_and_bad_names_are_refused() -> None:
    with pytest.raises(ValueError, match="route relation needs"):
        GoalView(GoalRelation.ROUTE)
    with pytest.raises(TsrrlcaError, match="--goal-relation: expected one of far, route"):
        GoalRelation.parse("nearest")


def test_to_go_falls_along_the_route(map1_route: Route) -> None:
    goal = (13.0, 6.0)
    here, sub = (2.5, 2.6), map1_route.subgoal((2.5, 2.6), goal)
    assert map1_route.to_go(sub, goal) < map1_route.to_go(here, goal)
    assert map1_route.to_go(goal, goal) == pytest.approx(0.0, abs=0.1)


FREE = st.tuples(st.floats(0.4, 14.6), st.floats(0.4, 8.6))


@settings(max_examples=40, deadline=None)
@given(start=FREE, goal=FREE)
def test_every_subgoal_is_in_sight_ahead_and_within_the_lookahead(map1_route, start, goal):
    m = map1_route.map
    if not (m.is_free(*start, clearance=ROBOT_RADIUS) and m.is_free(*goal, clearance=0.4)):
        return
    if not map1_route.grid.connected(np.array(start), np.array(goal)):
        return
    sub = map1_route.subgoal(start, goal)
    assert math.hypot(sub[0] - start[0], sub[1] - start[1]) <= LOOKAHEAD + 0.2
    if sub != goal:
        # in sight by the map's exact geometry (the grid's bilinear clearance is within
        # resolution / sqrt(2) of it)
        assert exact_line_clearance(map1_route, start, sub) >= ROBOT_RADIUS - 0.04
        assert map1_route.to_go(sub, goal) <= map1_route.to_go(start, goal)

