"""The grid planner on a small building whose geometry can be checked by hand.

Two 5 x 6 m rooms (x 0-5 and x 7-12) are joined by a 2 m corridor 1.6 m wide (y 2.2-3.8)
through 0.9 m doors centred at y = 3.0 in the walls x = 5 and x = 7. The left room has a
1.0 x 0.6 m table at x 1.5-2.5, y 4.0-4.6.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tsrrlca.sim.maps import Door, Map, Obstacle, Region
from tsrrlca.traces.planner import (
    OccupancyGrid,
    Planner,
    PlannerConfig,
    PlanningError,
    arc_length,
    resample_path,
    smooth_path,
)
from tsrrlca.vocabulary import Place


def rect(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)


def two_rooms(sealed: bool = False) -> Map:
    """The building of the module docstring; ``sealed`` closes the right room's door."""
    walls = [
        [0, 0, 5, 0], [5, 0, 5, 2.55], [5, 3.45, 5, 6], [5, 6, 0, 6], [0, 6, 0, 0],
        [7, 0, 12, 0], [12, 0, 12, 6], [12, 6, 7, 6], [7, 6, 7, 3.45], [7, 2.55, 7, 0],
        [5, 2.2, 7, 2.2], [5, 3.8, 7, 3.8],
    ]  # fmt: skip
    if sealed:
        walls.append([7, 2.55, 7, 3.45])
    regions = (
        Region("door_a", Place.DOOR, rect(4.7, 2.55, 5.3, 3.45)),
        Region("door_b", Place.DOOR, rect(6.7, 2.55, 7.3, 3.45)),
        Region("room_a", Place.ROOM, rect(0, 0, 5, 6)),
        Region("corridor", Place.CORRIDOR, rect(5, 2.2, 7, 3.8)),
        Region("room_b", Place.ROOM, rect(7, 0, 12, 6)),
    )
    doors = (
        Door("a", np.array([[5.0, 2.55], [5.0, 3.45]])),
        Door("b", np.array([[7.0, 2.55], [7.0, 3.45]])),
    )
    return Map(
        name="two_rooms",
        width=12.0,
        height=6.0,
        walls=np.array(walls, dtype=float),
        doors=doors,
        obstacles=(Obstacle("table", rect(1.5, 4.0, 2.5, 4.6)),),
        regions=regions,
    )


@pytest.fixture(scope="module")
def planner() -> Planner:
    return Planner(two_rooms())


def y_where_x(path: np.ndarray, x: float) -> float:
    """The path's y where it crosses the vertical line at ``x`` (first crossing)."""
    i = int(np.argmax(path[:, 0] >= x))
    a, b = path[i - 1], path[i]
    return float(a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0]))


def test_free_cells_respect_inflation_and_obstacles(planner: Planner) -> None:
    grid = planner.grid
    inflation = planner.config.inflation
    assert inflation == pytest.approx(0.35)

    def free(x: float, y: float) -> bool:
        return bool(grid.free[grid.cell_of(np.array([x, y]))])

    assert free(1.0, 1.0)  # 1 m from the walls
    assert not free(0.2, 1.0)  # 0.2 m from the wall x = 0
    assert free(0.425, 1.0)  # centre of the cell 0.425 m from it
    assert not free(2.0, 4.3)  # inside the table
    assert not free(2.0, 3.7)  # 0.3 m below the table
    assert not free(6.0, 1.0)  # the solid block beside the corridor
    assert free(5.0, 3.0) and not free(5.0, 2.6)  # the door's middle, near its jamb
    # A cell centre's clearance is exact: (1.025, 2.025) is 1.025 m from the wall x = 0.
    assert grid.clearance[grid.cell_of(np.array([1.0, 2.0]))] == pytest.approx(1.025)


def test_path_goes_through_the_middle_of_doors_and_corridor(planner: Planner) -> None:
    path = planner.plan(np.array([1.0, 1.0]), np.array([11.0, 5.0]))
    np.testing.assert_allclose(path[0], [1.0, 1.0])
    np.testing.assert_allclose(path[-1], [11.0, 5.0])
    for x in (5.0, 6.0, 7.0):  # door a, the corridor, door b: all centred on y = 3.0
        assert y_where_x(path, x) == pytest.approx(3.0, abs=0.08), x
    # Shortest route through the door centres: sqrt(4^2 + 2^2) + 2 + sqrt(4^2 + 2^2) = 10.94 m.
    shortest = 2 * math.hypot(4.0, 2.0) + 2.0
    assert shortest - 0.05 <= arc_length(path)[-1] <= 1.1 * shortest


def test_path_keeps_clear_of_walls(planner: Planner) -> None:
    path = planner.plan(np.array([1.0, 5.3]), np.array([10.0, 1.0]))
    clearance = planner.map.clearance(path)
    assert clearance.min() >= planner.config.smooth_clearance - 1e-9
    assert not planner.map.obstacles[0].contains(path).any()


def test_clearance_cost_keeps_away_from_walls_in_rooms() -> None:
    m = two_rooms()
    start, goal = np.array([0.5, 3.0]), np.array([4.3, 3.0])
    # A straight run 3 m from the bottom wall and 1.4 m below the table: it stays straight.
    flat = Planner(m, PlannerConfig(clearance_weight=0.0)).plan(start, goal)
    assert np.abs(flat[:, 1] - 3.0).max() < 0.05
    # Along the wall x = 0.5 from (0.5, 0.5) to (0.5, 5.5) a weighted planner moves inwards.
    a, b = np.array([0.5, 0.6]), np.array([0.5, 5.4])
    plain = Planner(m, PlannerConfig(clearance_weight=0.0)).plan(a, b)
    careful = Planner(m, PlannerConfig(clearance_weight=8.0)).plan(a, b)
    assert np.median(m.clearance(careful)) > np.median(m.clearance(plain)) + 0.2


def test_path_to_from_the_cost_to_go_field_matches_plan(planner: Planner) -> None:
    start, goal = np.array([2.0, 2.0]), np.array([10.0, 4.5])
    direct = planner.plan(start, goal)
    via_field = planner.path_to(start, goal)
    assert arc_length(via_field)[-1] == pytest.approx(arc_length(direct)[-1], rel=0.03)
    np.testing.assert_allclose(via_field[-1], goal)
    field = planner.cost_to_go(goal)
    assert planner.cost_to_go(goal) is field  # cached
    # Costs grow away from the goal: the left room is farther than the right room.
    near = field.cost[planner.grid.cell_of(np.array([9.0, 4.0]))]
    far = field.cost[planner.grid.cell_of(np.array([2.0, 2.0]))]
    assert 0.0 < near < far < math.inf


def test_unreachable_goal_raises() -> None:
    sealed = Planner(two_rooms(sealed=True))
    with pytest.raises(PlanningError, match="no collision-free path"):
        sealed.plan(np.array([1.0, 1.0]), np.array([10.0, 3.0]))
    with pytest.raises(PlanningError, match="not reachable"):
        sealed.path_to(np.array([1.0, 1.0]), np.array([10.0, 3.0]))
    assert not sealed.grid.connected(np.array([1.0, 1.0]), np.array([10.0, 3.0]))
    assert sealed.grid.connected(np.array([1.0, 1.0]), np.array([6.0, 3.0]))


def test_reweighted_planner_shares_the_clearance(planner: Planner) -> None:
    other = planner.reweighted(8.0)
    assert other.grid.clearance is planner.grid.clearance
    assert other.config.clearance_weight == 8.0
    assert (other.grid.cost >= planner.grid.cost).all()


def test_smoothing_removes_the_staircase(planner: Planner) -> None:
    start, goal = np.array([1.0, 1.0]), np.array([4.0, 5.2])
    cells = planner.grid_path(start, goal)
    raw = np.vstack([start, cells, goal])
    smooth = smooth_path(raw, planner.map, planner.config)

    def turning(path: np.ndarray) -> float:
        d = np.diff(resample_path(path, 0.1), axis=0)
        heading = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
        return float(np.abs(np.diff(heading)).sum())

    assert turning(smooth) < 0.5 * turning(raw)
    assert planner.map.clearance(smooth).min() >= planner.config.smooth_clearance - 1e-9


def test_interpolated_clearance_is_within_its_bound(planner: Planner) -> None:
    rng = np.random.default_rng(1)
    points = rng.uniform([0.5, 0.5], [4.5, 5.5], size=(300, 2))
    points = points[~planner.map.obstacles[0].contains(points)]
    exact = planner.map.clearance(points)
    approx = planner.grid.clearance_at(points)
    bound = planner.config.resolution / math.sqrt(2.0)
    assert np.abs(exact - approx).max() <= bound + 1e-9


@settings(max_examples=40, deadline=None)
@given(
    points=st.lists(
        st.tuples(st.floats(-10, 10), st.floats(-10, 10)), min_size=2, max_size=12, unique=True
    ),
    spacing=st.floats(0.05, 1.0),
)
def test_resampling_keeps_ends_length_and_spacing(
    points: list[tuple[float, float]], spacing: float
) -> None:
    path = np.array(points)
    if arc_length(path)[-1] < 1e-6:
        return
    out = resample_path(path, spacing)
    np.testing.assert_allclose(out[0], path[0])
    np.testing.assert_allclose(out[-1], path[-1], atol=1e-9)
    steps = np.hypot(*np.diff(out, axis=0).T)
    assert steps.max() <= spacing + 1e-9
    assert arc_length(out)[-1] <= arc_length(path)[-1] + 1e-9


def test_clearance_grid_is_computed_once_per_map_geometry() -> None:
    from dataclasses import replace

    from tsrrlca.sim.mapfile import bundled_map
    from tsrrlca.traces.planner import cell_clearance

    first, again = bundled_map("map1"), bundled_map("map1")
    assert first is not again
    grid = cell_clearance(first, 0.25)
    assert cell_clearance(again, 0.25) is grid
    assert not grid.flags.writeable
    assert cell_clearance(first, 0.2) is not grid
    walls = np.array(first.walls, dtype=float)
    walls[0] += 0.5  # one wall moved: another geometry
    moved = replace(first, walls=walls)
    assert cell_clearance(moved, 0.25) is not grid
    assert not np.array_equal(cell_clearance(moved, 0.25), grid)


def test_clearance_at_is_the_bilinear_interpolation_of_the_cell_centres() -> None:
    from scipy.interpolate import RegularGridInterpolator

    from tsrrlca.sim.mapfile import bundled_map

    grid = OccupancyGrid(bundled_map("map1"), PlannerConfig(resolution=0.25))
    res = grid.config.resolution
    centres_x = (np.arange(grid.cols) + 0.5) * res
    centres_y = (np.arange(grid.rows) + 0.5) * res
    truth = RegularGridInterpolator((centres_y, centres_x), grid.clearance)
    rng = np.random.default_rng(7)
    points = rng.uniform([centres_x[0], centres_y[0]], [centres_x[-1], centres_y[-1]], (500, 2))
    expected = truth(points[:, ::-1])
    assert grid.clearance_at(points) == pytest.approx(expected, abs=1e-12)
    assert grid.clearance_of(np.ascontiguousarray(points.T)) == pytest.approx(expected, abs=1e-12)
    # outside the centres the value of the nearest edge of centres
    outside = np.array([[-1.0, centres_y[3]], [grid.map.width + 1.0, centres_y[3]]])
    assert grid.clearance_at(outside) == pytest.approx(grid.clearance[3, [0, -1]], abs=1e-12)
