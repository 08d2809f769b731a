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


#: A target that walked west along the corridor and turned north through office_1's door
#: (jambs (2.0, 5.5)-(2.9, 5.5)) into the office.
TRAIL = np.array([(8.0, 4.5), (6.0, 4.5), (4.0, 4.5), (2.45, 4.5), (2.45, 5.5), (2.45, 7.0)])


def test_following_under_trail_goes_to_the_corner_the_target_turned(map1_route: Route) -> None:
    view = GoalView(GoalRelation.TRAIL, map1_route)
    # from (6, 4.5) the target (2.45, 7.0) is behind the corridor wall and the door's middle
    # passes 0.13 m from the jamb (2.9, 5.5): the latest trail point in sight is the turn
    assert view.point(Pose(6.0, 4.5, 0.0), (2.45, 7.0), "follow", TRAIL) == (2.45, 4.5)
    # once in the doorway's axis the target itself is in sight
    assert view.point(Pose(2.45, 4.6, 0.0), (2.45, 7.0), "follow", TRAIL) == (2.45, 7.0)
    # no trail given: the target itself; navigation: the route's sub-goal as under route
    assert view.point(Pose(6.0, 4.5, 0.0), (2.45, 7.0), "follow") == (2.45, 7.0)
    route_view = GoalView(GoalRelation.ROUTE, map1_route)
    assert view.point(Pose(2.5, 2.6, 0.0), (13.0, 6.0), "navigate") == route_view.point(
        Pose(2.5, 2.6, 0.0), (13.0, 6.0), "navigate"
    )


def test_a_trail_never_in_sight_gives_the_target(map1_route: Route) -> None:
    # the robot in the lab (south-west room), the whole trail in the corridor north of it
    trail = np.array([(8.0, 4.5), (6.0, 4.5)])
    assert map1_route.trail_point((1.5, 1.5), trail) == (6.0, 4.5)


def test_the_worlds_trail_is_the_path_passed_and_the_target_now() -> None:
    from tsrrlca.sim.world import World

    world = World(bundled_map("map1"), rng=np.random.default_rng(0))
    path = np.array([(5.0, 4.5), (7.0, 4.5), (8.0, 4.5)])
    world.reset(Pose(3.5, 4.5, 0.0), target_path=path, target_speed=0.4)
    assert world.target_trail.tolist() == [[5.0, 4.5]]  # not yet moved
    for _ in range(6):  # 3 s at 0.4 m/s: 1.2 m along the first leg
        world.step(0.0, 0.0)
    trail = world.target_trail
    assert trail[0].tolist() == [5.0, 4.5]
    assert len(trail) == 2
    assert trail[-1][0] == pytest.approx(world.target_pose.x)
    assert 5.5 < trail[-1][0] < 7.0


def test_route_needs_a_planner_and_bad_names_are_refused() -> None:
    with pytest.raises(ValueError, match="route relation needs"):
        GoalView(GoalRelation.ROUTE)
    with pytest.raises(ValueError, match="trail relation needs"):
        GoalView(GoalRelation.TRAIL)
    with pytest.raises(TsrrlcaError, match="--goal-relation: expected one of far, route, trail"):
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
