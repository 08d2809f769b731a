"""The bundled maps, the validation maps and the map model's queries, checked against the
maps' hand-made layout."""

from __future__ import annotations

import math
from collections import deque
from functools import cache

import numpy as np
import pytest
from shapely.geometry import LineString, Polygon, box
from shapely.ops import unary_union

from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.mapfile import bundled_map, bundled_maps, validation_maps
from tsrrlca.sim.maps import ROBOT_RADIUS, Map
from tsrrlca.sim.sensors import read_scan
from tsrrlca.vocabulary import Place

MAPS = ("map1", "map2", "map3")
SIZES = {"map1": (15.0, 9.0), "map2": (20.0, 15.0), "map3": (8.0, 8.0)}  # the paper, Section 7
#: Buildings for choosing designs (maps/validation/), kept apart from Maps 2 and 3.
VALIDATION = ("val1", "val2")
VALIDATION_SIZES = {"val1": (22.0, 12.0), "val2": (16.0, 14.0)}
ALL_MAPS = MAPS + VALIDATION
#: Door widths (m): the bundled maps keep to 0.8-1.0 m; the validation maps vary them from the
#: narrowest the demonstrator's planner passes (0.75 m: its inflation is 0.35 m) up to the
#: format's 1.2 m.
DOOR_WIDTHS = {**dict.fromkeys(MAPS, (0.8, 1.0)), **dict.fromkeys(VALIDATION, (0.75, 1.2))}


@cache
def _map(name: str) -> Map:
    return bundled_map(name)


def test_the_three_maps_are_bundled() -> None:
    assert set(MAPS) <= set(bundled_maps())


def test_the_validation_maps_are_shipped_apart() -> None:
    assert set(VALIDATION) <= set(validation_maps())
    assert not set(validation_maps()) & set(bundled_maps())


@pytest.mark.parametrize("name", ALL_MAPS)
def test_map_has_the_papers_size(name: str) -> None:
    world = _map(name)
    assert world.name == name
    assert (world.width, world.height) == {**SIZES, **VALIDATION_SIZES}[name]
    walls = np.asarray(world.walls)
    assert walls[:, [0, 2]].min() == 0.0 and walls[:, [0, 2]].max() == world.width
    assert walls[:, [1, 3]].min() == 0.0 and walls[:, [1, 3]].max() == world.height


@pytest.mark.parametrize("name", ALL_MAPS)
def test_regions_tile_the_map_without_overlap(name: str) -> None:
    world = _map(name)
    shapes = [Polygon(r.polygon) for r in world.regions]
    assert all(s.is_valid for s in shapes)
    # Each bundled map's outer wall is its bounding box, so the regions (which may cover
    # obstacles) tile exactly that box: equal total area and equal union means no overlap.
    area = world.width * world.height
    assert sum(s.area for s in shapes) == pytest.approx(area, abs=1e-6)
    assert (
        unary_union(shapes).symmetric_difference(box(0, 0, world.width, world.height)).area < 1e-6
    )


# Hand-picked points of each map and the place a person would say the robot is in.
PLACES = {
    "map1": [
        ((5.0, 4.5), Place.CORRIDOR, "west_corridor"),
        ((9.9, 4.5), Place.INTERSECTION, "crossing"),
        ((9.9, 7.0), Place.CORRIDOR, "north_corridor"),
        ((9.9, 1.0), Place.CORRIDOR, "south_corridor"),
        ((13.0, 4.5), Place.CORRIDOR, "east_corridor"),
        ((2.45, 5.5), Place.DOOR, "office_1_door"),  # in the opening
        ((2.45, 5.85), Place.DOOR, "office_1_door"),  # 0.35 m into office_1
        ((2.45, 6.0), Place.ROOM, "office_1"),
        ((2.45, 5.2), Place.DOOR, "office_1_door"),  # 0.3 m into the corridor
        ((4.5, 7.8), Place.DOOR, "offices_door"),
        ((12.0, 2.0), Place.ROOM, "lounge"),
        ((7.5, 3.0), Place.ROOM, "kitchen"),
        ((13.0, 8.5), Place.ROOM, "meeting_room"),
    ],
    "map2": [
        ((10.0, 10.8), Place.INTERSECTION, "junction"),
        ((10.0, 5.0), Place.CORRIDOR, "spine"),
        ((3.0, 10.8), Place.CORRIDOR, "west_corridor"),
        ((18.0, 10.8), Place.CORRIDOR, "east_corridor"),
        ((15.5, 5.0), Place.ROOM, "hall"),
        ((4.5, 10.0), Place.DOOR, "library_door"),
        ((11.2, 6.5), Place.DOOR, "hall_door"),
        ((8.0, 4.0), Place.ROOM, "workshop"),  # the workshop's arm north of the storage room
        ((8.0, 2.0), Place.ROOM, "storage"),
        ((1.0, 7.0), Place.ROOM, "library"),
    ],
    "map3": [
        ((4.05, 5.0), Place.CORRIDOR, "hallway"),
        ((4.05, 3.0), Place.DOOR, "hallway_door"),
        ((3.3, 4.2), Place.DOOR, "bathroom_door"),
        ((4.0, 1.5), Place.ROOM, "living_room"),
        ((2.0, 4.5), Place.ROOM, "bathroom"),
        ((6.0, 7.5), Place.ROOM, "study"),
        ((6.45, 2.8), Place.DOOR, "kitchen_door"),
    ],
    "val1": [
        ((7.5, 5.9), Place.CORRIDOR, "corridor_west"),
        ((10.8, 5.9), Place.INTERSECTION, "junction"),
        ((10.8, 2.5), Place.CORRIDOR, "side_corridor"),
        ((14.0, 5.9), Place.CORRIDOR, "corridor_east"),
        ((17.5, 5.9), Place.CORRIDOR, "corridor_north"),  # the bend: a corner, not a crossing
        ((17.5, 10.0), Place.CORRIDOR, "corridor_north"),
        ((4.0, 5.9), Place.ROOM, "lobby"),  # the corridor enters the lobby without a door
        ((6.45, 6.8), Place.DOOR, "room_01_door"),
        ((16.6, 9.95), Place.DOOR, "room_04_door"),
        ((17.5, 4.8), Place.DOOR, "breakfast_door"),
        ((19.5, 4.3), Place.ROOM, "breakfast_room"),
        ((20.0, 10.0), Place.ROOM, "room_10"),
        ((6.0, 3.0), Place.ROOM, "room_05"),
    ],
    "val2": [
        ((5.25, 5.6), Place.ROOM, "hall"),
        ((3.5, 1.5), Place.ROOM, "hall"),  # the hall's arm east of the quiet room
        ((1.5, 1.5), Place.ROOM, "quiet_room"),
        ((1.475, 3.0), Place.DOOR, "quiet_door"),
        ((10.5, 3.55), Place.DOOR, "meeting_door"),
        ((13.0, 6.5), Place.ROOM, "office"),
        ((7.0, 8.5), Place.DOOR, "corridor_door"),
        ((6.9, 11.5), Place.CORRIDOR, "corridor"),
        ((3.0, 10.6), Place.ROOM, "archive"),
        ((1.875, 11.5), Place.DOOR, "storage_door"),
        ((3.0, 12.8), Place.ROOM, "storage"),
        ((12.0, 9.0), Place.ROOM, "workshop"),
    ],
}


@pytest.mark.parametrize("name", ALL_MAPS)
def test_place_at_hand_picked_points(name: str) -> None:
    world = _map(name)
    for (x, y), place, region in PLACES[name]:
        assert world.place_at(x, y) == place, (x, y)
        assert world.region_at(x, y).name == region, (x, y)


def test_place_at_shared_edges_and_outside() -> None:
    world = _map("map1")
    # On the edge between the west corridor and the crossing: in one of the two, never None.
    assert world.place_at(9.0, 4.5) in (Place.CORRIDOR, Place.INTERSECTION)
    assert world.place_at(0.0, 4.5) == Place.CORRIDOR  # on the outer wall
    assert world.place_at(-0.5, 4.5) is None
    assert world.place_at(15.5, 4.5) is None


def test_places_at_agrees_with_place_at() -> None:
    world = _map("map2")
    rng = np.random.default_rng(3)
    points = rng.uniform((-1.0, -1.0), (21.0, 16.0), size=(400, 2))
    points[:5] = [[9.0, 10.0], [11.0, 11.6], [0.0, 0.0], [20.0, 15.0], [9.0, 5.0]]
    places = world.places_at(points)
    assert places == [world.place_at(x, y) for x, y in points]
    inside = (points >= 0.0).all(axis=1) & (points <= (20.0, 15.0)).all(axis=1)
    assert all(p is not None for p, i in zip(places, inside, strict=True) if i)
    assert all(p is None for p, i in zip(places, inside, strict=True) if not i)


def _door_sides(world: Map, door_name: str) -> tuple[str, str]:
    door = next(d for d in world.doors if d.name == door_name)
    along = (door.jambs[1] - door.jambs[0]) / door.width
    normal = np.array([-along[1], along[0]])
    a, b = (world.region_at(*(door.centre + s * 0.6 * normal)) for s in (-1.0, 1.0))
    return a.name, b.name


@pytest.mark.parametrize("name", ALL_MAPS)
def test_doors_are_gaps_of_door_width_between_two_places(name: str) -> None:
    world = _map(name)
    assert world.doors
    narrowest, widest = DOOR_WIDTHS[name]
    for door in world.doors:
        assert narrowest - 1e-9 <= door.width <= widest + 1e-9, door.name
        side_a, side_b = _door_sides(world, door.name)
        assert side_a != side_b
        assert Place.DOOR not in (
            world.region_named(side_a).place,
            world.region_named(side_b).place,
        )
        # A laser beam through the door centre, square to the wall, passes the wall line.
        along = (door.jambs[1] - door.jambs[0]) / door.width
        normal = math.atan2(along[0], -along[1])
        for heading in (normal, normal + math.pi):
            start = door.centre - 0.3 * np.array([math.cos(heading), math.sin(heading)])
            scan = read_scan(Pose(start[0], start[1], heading), world.segments)
            assert scan.laser_ranges[90] > 0.6, door.name  # the beam straight ahead


def test_door_connections_are_the_designed_ones() -> None:
    assert sorted(_door_sides(_map("map1"), "offices_door")) == ["office_1", "office_2"]
    assert sorted(_door_sides(_map("map1"), "kitchen_door")) == ["kitchen", "south_corridor"]
    assert sorted(_door_sides(_map("map2"), "workshop_door")) == ["library", "workshop"]
    assert sorted(_door_sides(_map("map2"), "hall_door")) == ["hall", "spine"]
    assert sorted(_door_sides(_map("map3"), "hallway_door")) == ["hallway", "living_room"]
    assert sorted(_door_sides(_map("val1"), "room_04_door")) == ["corridor_north", "room_04"]
    assert sorted(_door_sides(_map("val1"), "breakfast_door")) == [
        "breakfast_room",
        "corridor_north",
    ]
    assert sorted(_door_sides(_map("val2"), "storage_door")) == ["archive", "storage"]
    assert sorted(_door_sides(_map("val2"), "corridor_door")) == ["corridor", "hall"]
    assert sorted(_door_sides(_map("val2"), "quiet_door")) == ["hall", "quiet_room"]


@pytest.mark.parametrize("name", ALL_MAPS)
def test_obstacles_leave_room_to_pass(name: str) -> None:
    """Each obstacle stands against a wall (distance 0) or keeps 0.8 m; the same between two."""
    world = _map(name)
    walls = [LineString(w.reshape(2, 2)) for w in np.asarray(world.walls)]
    shapes = {o.name: Polygon(o.polygon) for o in world.obstacles}
    for obstacle_name, shape in shapes.items():
        others = [s for n, s in shapes.items() if n != obstacle_name]
        for other in walls + others:
            gap = shape.distance(other)
            assert gap < 1e-9 or gap >= 0.8 - 1e-9, (obstacle_name, gap)


@pytest.mark.parametrize("name", ALL_MAPS)
def test_corridors_are_long_and_narrow_and_rooms_are_wide(name: str) -> None:
    world = _map(name)
    for region in world.regions_of(Place.CORRIDOR):
        width, length = sorted(np.ptp(region.polygon, axis=0))
        assert 1.5 - 1e-9 <= width <= 2.5 + 1e-9, region.name
        assert length >= 1.9 * width, region.name
    for region in world.regions_of(Place.ROOM):
        assert min(np.ptp(region.polygon, axis=0)) >= 2.0, region.name
        assert Polygon(region.polygon).area >= 6.0, region.name


def _corridor_arms(world: Map, region_name: str) -> set[str]:
    crossing = Polygon(world.region_named(region_name).polygon)
    return {
        r.name
        for r in world.regions_of(Place.CORRIDOR)
        if crossing.intersection(Polygon(r.polygon)).length >= 1.0  # a shared edge >= 1 m
    }


def test_intersections_join_corridors() -> None:
    (crossing,) = _map("map1").regions_of(Place.INTERSECTION)
    assert _corridor_arms(_map("map1"), crossing.name) == {
        "west_corridor",
        "east_corridor",
        "north_corridor",
        "south_corridor",
    }  # a four-way crossing
    (junction,) = _map("map2").regions_of(Place.INTERSECTION)
    assert _corridor_arms(_map("map2"), junction.name) == {
        "west_corridor",
        "east_corridor",
        "spine",
    }  # a T-junction
    assert _map("map3").regions_of(Place.INTERSECTION) == ()
    (junction,) = _map("val1").regions_of(Place.INTERSECTION)
    assert _corridor_arms(_map("val1"), junction.name) == {
        "corridor_west",
        "corridor_east",
        "side_corridor",
    }  # a T-junction; the L's bend is no intersection
    assert _map("val2").regions_of(Place.INTERSECTION) == ()


def _shared_edge(world: Map, a: str, b: str) -> float:
    """Length (m) of the edge regions ``a`` and ``b`` share."""
    shared = Polygon(world.region_named(a).polygon).intersection(
        Polygon(world.region_named(b).polygon)
    )
    return shared.length if shared.area < 1e-9 else math.inf


def _door_links(world: Map) -> list[tuple[str, str]]:
    return [tuple(sorted(_door_sides(world, d.name))) for d in world.doors]


def test_val1_is_a_double_loaded_l_shaped_corridor() -> None:
    world = _map("val1")
    # The bend: two corridor arms meet square, with no intersection region between them.
    assert _shared_edge(world, "corridor_east", "corridor_north") >= 1.5
    # The lobby at the west end is entered from the corridor without a door.
    assert _shared_edge(world, "lobby", "corridor_west") >= 1.5
    assert not [link for link in _door_links(world) if "lobby" in link]
    # At least eight small rooms open onto the corridors, on both sides of the long arm.
    corridors = {r.name for r in world.regions_of(Place.CORRIDOR)}
    rooms = {
        room
        for link in _door_links(world)
        for room in link
        if room not in corridors and set(link) & corridors
    }
    small = {r for r in rooms if Polygon(world.region_named(r).polygon).area < 20.0}
    assert len(small) >= 8
    centres_y = [world.region_named(r).polygon[:, 1].mean() for r in small]
    assert min(centres_y) < 5.0 < 6.8 < max(centres_y)  # south and north of the long arm


def test_val2_is_an_open_hall_with_a_corridor_to_the_back() -> None:
    world = _map("val2")
    links = _door_links(world)
    # The storage room is reached only through the archive.
    assert [link for link in links if "storage" in link] == [("archive", "storage")]
    # The one corridor leads from the hall to the back rooms.
    (corridor,) = world.regions_of(Place.CORRIDOR)
    ends = sorted(r for link in links if corridor.name in link for r in link if r != corridor.name)
    assert ends == ["archive", "hall", "workshop"]
    # The hall holds free-standing furniture and columns (clear of every wall).
    hall = Polygon(world.region_named("hall").polygon)
    walls = [LineString(w.reshape(2, 2)) for w in np.asarray(world.walls)]
    shapes = [Polygon(o.polygon) for o in world.obstacles]
    free_standing = [
        shape for shape in shapes if hall.contains(shape) and min(map(shape.distance, walls)) > 0
    ]
    assert len(free_standing) >= 5
    # Doors of several widths.
    widths = sorted({round(d.width, 2) for d in world.doors})
    assert len(widths) >= 5 and widths[0] < 0.8 and widths[-1] > 1.1


def test_the_maps_are_different_layouts() -> None:
    def fingerprint(world: Map) -> tuple:
        return (
            len(world.regions_of(Place.ROOM)),
            len(world.regions_of(Place.CORRIDOR)),
            len(world.doors),
            sorted(round(Polygon(r.polygon).area, 1) for r in world.regions_of(Place.ROOM)),
        )

    prints = [fingerprint(_map(n)) for n in ALL_MAPS]
    assert len({repr(p) for p in prints}) == len(ALL_MAPS)


def _free_grid(world: Map, step: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """Grid points where the robot fits, and a component label for each (4-neighbour flood)."""
    xs = np.arange(step / 2, world.width, step)
    ys = np.arange(step / 2, world.height, step)
    gx, gy = np.meshgrid(xs, ys)
    points = np.column_stack([gx.ravel(), gy.ravel()])
    inside_obstacle = np.zeros(len(points), dtype=bool)
    for obstacle in world.obstacles:
        inside_obstacle |= obstacle.contains(points)
    free = (world.clearance(points) >= ROBOT_RADIUS) & ~inside_obstacle
    free = free.reshape(gx.shape)
    labels = np.full(free.shape, -1)
    component = 0
    for start in zip(*np.nonzero(free), strict=True):
        if labels[start] >= 0:
            continue
        labels[start] = component
        queue = deque([start])
        while queue:
            i, j = queue.popleft()
            for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
                inside = 0 <= a < free.shape[0] and 0 <= b < free.shape[1]
                if inside and free[a, b] and labels[a, b] < 0:
                    labels[a, b] = component
                    queue.append((a, b))
        component += 1
    return points, labels.ravel()


@pytest.mark.parametrize("name", ALL_MAPS)
def test_every_region_goal_and_start_is_reachable(name: str) -> None:
    """An independent flood fill over a 10 cm grid of the robot's free positions."""
    world = _map(name)
    points, labels = _free_grid(world)
    main = np.bincount(labels[labels >= 0]).argmax()
    reached = points[labels == main]
    for region in world.regions:
        assert region.contains(reached).any(), region.name
    targets = list(world.goals.items()) + [(n, (p.x, p.y)) for n, p in world.starts.items()]
    for target_name, xy in targets:
        assert world.is_free(*xy, clearance=ROBOT_RADIUS), target_name
        assert np.linalg.norm(reached - xy, axis=1).min() <= 0.1, target_name


def test_goals_named_after_a_region_lie_in_it() -> None:
    checked = 0
    for name in ALL_MAPS:
        world = _map(name)
        region_names = {r.name for r in world.regions}
        for goal, xy in world.goals.items():
            if goal in region_names:
                assert world.region_at(*xy).name == goal, (name, goal)
                checked += 1
    assert checked >= 20
    starts = _map("map1").starts
    assert starts["meeting_room"].theta == pytest.approx(math.pi)  # 180 degrees in the file
    assert starts["crossing"].theta == pytest.approx(math.pi / 2)


@pytest.mark.parametrize("name", VALIDATION)
def test_validation_goals_and_starts_cover_the_building(name: str) -> None:
    world = _map(name)
    assert 8 <= len(world.goals) <= 12
    goals = np.array(list(world.goals.values()))
    # Goals keep 0.6 m from every wall and obstacle edge, more than the robot's 0.25 m.
    assert world.clearance(goals).min() >= 0.6 - 1e-9
    # There is a goal in every kind of place region the map has (doors apart).
    kinds = {r.place for r in world.regions} - {Place.DOOR}
    assert {world.place_at(x, y) for x, y in goals} == kinds
    # Each start lies in the region it is named after, one start per region.
    for start_name, pose in world.starts.items():
        assert world.region_at(pose.x, pose.y).name == start_name, start_name


@pytest.mark.parametrize("name", VALIDATION)
def test_the_demonstrator_drives_on_the_validation_maps(
    name: str, tmp_path_factory: pytest.TempPathFactory
) -> None:
    """Every start and goal lies on the demonstrator's planning grid (inflated by the robot's
    radius and a margin, so a door too narrow for it shows here), and recorded tasks succeed
    without contact."""
    from tsrrlca.traces.demonstrator import Demonstrator
    from tsrrlca.traces.recording import record_traces

    world = _map(name)
    grid = Demonstrator(world).planner().grid
    points = [np.array(xy) for xy in world.goals.values()]
    points += [np.array([p.x, p.y]) for p in world.starts.values()]
    for point in points[1:]:
        assert grid.connected(points[0], point), point
    out = tmp_path_factory.mktemp(f"{name}-traces")
    for task in ("navigate", "follow"):
        summary = record_traces(world, task, 2, 3, out / task)
        assert len(summary.files) == 2 and not summary.failures, task
        assert all(a.outcome["collisions"] == 0 for a in summary.attempts), task


def test_clearance_and_free_space_by_hand() -> None:
    world = _map("map1")
    # Middle of the 2 m wide west corridor: 1 m to both of its walls.
    assert world.clearance(np.array([[5.0, 4.5]]))[0] == pytest.approx(1.0)
    # 0.3 m above the lab bench (top edge y = 1.8).
    assert world.clearance(np.array([[2.5, 2.1]]))[0] == pytest.approx(0.3)
    assert world.is_free(5.0, 4.5, clearance=ROBOT_RADIUS)
    assert not world.is_free(2.5, 1.4)  # on the lab bench
    assert not world.is_free(5.0, 5.6, clearance=ROBOT_RADIUS)  # 0.1 m from a wall


def test_laser_in_the_west_corridor_sees_its_walls() -> None:
    world = _map("map1")
    scan = read_scan(Pose(5.0, 4.5, 0.0), world.segments)
    left, ahead, right = scan.laser_ranges[180], scan.laser_ranges[90], scan.laser_ranges[0]
    assert left == pytest.approx(1.0)  # the corridor's north wall at y = 5.5
    assert right == pytest.approx(1.0)  # its south wall at y = 3.5
    assert ahead == pytest.approx(8.0)  # 10 m of corridor ahead: beyond the laser's range


def test_sample_free_point_respects_place_and_clearance() -> None:
    world = _map("map2")
    rng = np.random.default_rng(11)
    for place in Place:
        x, y = world.sample_free_point(rng, place=place)
        assert world.place_at(x, y) == place
        assert world.is_free(x, y, clearance=ROBOT_RADIUS)
    first = world.sample_free_point(np.random.default_rng(5))
    assert first == world.sample_free_point(np.random.default_rng(5))
    with pytest.raises(ValueError, match="no in-intersection region"):
        _map("map3").sample_free_point(rng, place=Place.INTERSECTION)


def test_region_named_and_regions_of() -> None:
    world = _map("map1")
    assert world.region_named("crossing").place == Place.INTERSECTION
    assert world.region_named("lab_door").place == Place.DOOR  # a door names its region
    with pytest.raises(KeyError, match="no region 'attic'"):
        world.region_named("attic")
    assert {r.name for r in world.regions_of(Place.ROOM)} == {
        "office_1",
        "office_2",
        "meeting_room",
        "lab",
        "kitchen",
        "lounge",
    }
    assert len(world.regions_of(Place.DOOR)) == len(world.doors) == 7
