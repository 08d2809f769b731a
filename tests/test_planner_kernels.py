"""The compiled route smoothing gives the numpy loop's numbers, to the last bit:
``planner_kernels.smooth_on_grid`` against ``planner.elastic_smoothing`` with the grid's
``clearance_of``, on routes the planner makes on the bundled maps and on random polylines that
run into walls and off the grid."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tsrrlca.sim.mapfile import bundled_map
from tsrrlca.traces import planner_kernels
from tsrrlca.traces.planner import (
    Planner,
    PlanningError,
    elastic_smoothing,
    grid_smoothing_floor,
    resample_path,
)


def numpy_smoothing(planner: Planner, route: np.ndarray, iterations: int = 120) -> np.ndarray:
    original = resample_path(route, 0.1)
    floor = grid_smoothing_floor(planner.config, planner.grid)
    return elastic_smoothing(original, planner.grid.clearance_of, floor, iterations, 0.08, 0.4)


def compiled_smoothing(planner: Planner, route: np.ndarray, iterations: int = 120) -> np.ndarray:
    original = resample_path(route, 0.1)
    grid = planner.grid
    return planner_kernels.smooth_on_grid(
        np.ascontiguousarray(original.T),
        grid.corner_table(),
        grid.rows,
        grid.cols,
        grid.config.resolution,
        grid_smoothing_floor(planner.config, grid),
        iterations,
        0.08,
        0.4,
    ).T


@pytest.mark.parametrize("name", ["map1", "map2", "map3"])
def test_planned_routes_smooth_to_the_same_bits(name: str) -> None:
    planner = Planner(bundled_map(name))
    rng = np.random.default_rng(7)
    free = np.argwhere(planner.grid.free)
    compared = 0
    while compared < 12:
        a, b = free[rng.integers(len(free), size=2)]
        start = planner.grid.centre_of(a)[0] + rng.uniform(-0.02, 0.02, 2)
        goal = planner.grid.centre_of(b)[0]
        try:
            cells = planner.grid_path(start, goal)
        except PlanningError:
            continue
        raw = np.vstack([start, cells, goal])
        expected = numpy_smoothing(planner, raw)
        got = compiled_smoothing(planner, raw)
        assert got.shape == expected.shape
        assert np.array_equal(got, expected), f"{name}: route {compared} differs"
        compared += 1


def test_random_polylines_through_walls_and_off_the_grid_smooth_to_the_same_bits() -> None:
    planner = Planner(bundled_map("map1"))
    rng = np.random.default_rng(11)
    width, height = planner.map.width, planner.map.height
    for _ in range(40):
        k = int(rng.integers(3, 12))
        route = rng.uniform([-1.0, -1.0], [width + 1.0, height + 1.0], size=(k, 2))
        iterations = int(rng.integers(0, 150))
        expected = numpy_smoothing(planner, route, iterations)
        got = compiled_smoothing(planner, route, iterations)
        assert np.array_equal(got, expected)


def test_the_ends_stay_and_a_straight_free_route_stays_straight() -> None:
    planner = Planner(bundled_map("map1"))
    grid = planner.grid
    row, col = np.unravel_index(np.argmax(grid.clearance), grid.clearance.shape)
    centre = grid.centre_of(np.array([row, col]))[0]
    assert grid.clearance[row, col] > 1.0  # the most open cell of Map 1: room for 0.6 m either way
    step = np.array([0.6, 0.0])
    route = np.array([centre - step, centre, centre + step])
    got = compiled_smoothing(planner, route)
    np.testing.assert_array_equal(got[0], route[0])
    np.testing.assert_array_equal(got[-1], route[-1])
    np.testing.assert_allclose(got[:, 1], centre[1], atol=1e-12)
    np.testing.assert_allclose(np.diff(got[:, 0]), 0.1, atol=1e-12)


@pytest.mark.parametrize("name", ["map1", "map2", "map3"])
def test_the_compiled_search_gives_the_python_searchs_costs_and_predecessors(name: str) -> None:
    """A* to a goal and Dijkstra over the whole grid: every cost and predecessor equal, so
    the heap met its ties in the same order."""
    planner = Planner(bundled_map(name))
    rng = np.random.default_rng(3)
    free = np.flatnonzero(np.asarray(planner._free))
    for k, (source, target) in enumerate(rng.choice(free, size=(4, 2))):
        target = None if k == 0 else int(target)
        dist, parent = planner._search(int(source), target)
        got_dist, got_parent = planner.search(int(source), target)
        assert np.array_equal(got_dist, np.array(dist))
        assert np.array_equal(got_parent, np.array(parent))


def test_a_grid_path_by_hand_on_a_small_grid() -> None:
    """An empty 2 x 2 m room on 0.5 m cells, no clearance cost: from the bottom-left cell to
    the top-right one the path is the diagonal, three steps of sqrt(2) * 0.5 m."""
    from tsrrlca.sim.maps import Map, Region
    from tsrrlca.traces.planner import OccupancyGrid, PlannerConfig
    from tsrrlca.vocabulary import Place

    walls = np.array([[0, 0, 2, 0], [2, 0, 2, 2], [2, 2, 0, 2], [0, 2, 0, 0]], dtype=float)
    square = np.array([[0, 0], [2, 0], [2, 2], [0, 2]], dtype=float)
    world = Map("square", 2.0, 2.0, walls, regions=(Region("room", Place.ROOM, square),))
    config = PlannerConfig(resolution=0.5, inflation=0.0, preferred_clearance=0.1)
    planner = Planner(OccupancyGrid(world, config, clearance=np.full((4, 4), 1.0)))
    cells = planner.grid_path(np.array([0.25, 0.25]), np.array([1.75, 1.75]))
    np.testing.assert_allclose(cells, [[0.25, 0.25], [0.75, 0.75], [1.25, 1.25], [1.75, 1.75]])
    dist, _ = planner.search(planner._flat((0, 0)), planner._flat((3, 3)))
    assert dist[planner._flat((3, 3))] == pytest.approx(3 * math.sqrt(2.0) * 0.5)
