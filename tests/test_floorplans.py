"""Floor plans drawn at random (tsrrlca.sim.floorplans): every plan is a valid map, the same seed
gives the same plans, and the ground truth agrees with the geometry (a corridor region is as wide
as the walls either side of it, the door regions lie in the doors' gaps, the crossing is where
two corridors meet)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tsrrlca.sim.floorplans import (
    DOOR_WIDTH,
    WIDE_CORRIDORS,
    PlanRanges,
    generate_floorplan,
    generated_buildings,
)
from tsrrlca.sim.geometry import cast_rays
from tsrrlca.sim.mapfile import build_map
from tsrrlca.vocabulary import Place


def test_the_first_plan_of_seed_0_is_as_drawn_by_hand():
    """Plan 0 of seed 0, read off its picture (``tsrrlca show-map``): a 23.45 x 7.05 m floor, a
    1.7 m corridor (y 2.75-4.45) the whole width, five rooms either side, ten doors."""
    world = generated_buildings(1, seed=0)[0]
    assert (world.width, world.height) == (23.45, 7.05)
    assert len(world.doors) == 10
    assert len(world.regions_of(Place.ROOM)) == 10
    assert world.place_at(10.0, 3.6) == Place.CORRIDOR
    assert world.place_at(2.0, 1.0) == Place.ROOM and world.place_at(2.0, 6.0) == Place.ROOM
    assert world.place_at(0.85, 2.75) == Place.DOOR  # between the jambs (0.3 and 1.4, y 2.75)
    assert world.place_at(0.85, 2.4) == Place.DOOR  # 0.35 m into the room: still the doorway
    assert world.place_at(0.85, 2.3) == Place.ROOM  # 0.45 m: the room (reach 0.4 m)
    up, down = cast_rays((10.0, 3.6), np.array([math.pi / 2, -math.pi / 2]), 8.0, world.segments)
    assert up + down == pytest.approx(1.7)


def test_the_same_seed_gives_the_same_plans():
    a = generate_floorplan(np.random.default_rng(5), "a")
    b = generate_floorplan(np.random.default_rng(5), "a")
    c = generate_floorplan(np.random.default_rng(6), "a")
    assert a == b and a != c


def _corridor_width_at_centre(world, rect, along_x: bool) -> float:
    """Free width across a corridor region's centre line, measured by rays from its middle:
    the nearest wall on each side over points 0.1 m apart along the line, added."""
    x0, y0, x1, y1 = rect
    across = (math.pi / 2, -math.pi / 2) if along_x else (0.0, math.pi)
    # each side's nearest hit over the points from 0.25 m of the region's ends (within the 0.3 m
    # a jamb keeps from a wall's end): a door or an opening onto a hall only widens one side at
    # some of them, a cabinet narrows it; points in or on a cabinet are left out
    length = (x1 - x0) if along_x else (y1 - y0)
    sides = None
    for t in np.linspace(0.25 / length, 1.0 - 0.25 / length, max(7, int(length / 0.1))):
        point = (
            (x0 + t * (x1 - x0), (y0 + y1) / 2) if along_x else ((x0 + x1) / 2, y0 + t * (y1 - y0))
        )
        if world.place_at(*point) != Place.CORRIDOR or not world.is_free(*point, 0.05):
            continue
        hits = cast_rays(point, np.array(across), 8.0, world.segments)
        sides = hits if sides is None else np.minimum(sides, hits)
    assert sides is not None
    return float(sides.sum())


@settings(max_examples=12, deadline=None)
@given(st.integers(0, 10_000))
def test_plans_are_valid_maps_whose_regions_match_their_walls(seed):
    check_plan(seed, PlanRanges())


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 10_000))
def test_wide_corridor_plans_are_valid_maps_whose_regions_match_their_walls(seed):
    check_plan(seed, WIDE_CORRIDORS)


def test_wide_corridor_plans_have_long_wide_corridors_with_furniture():
    worlds = generated_buildings(6, seed=3, ranges=WIDE_CORRIDORS)
    assert all(w.width >= WIDE_CORRIDORS.building_width[0] for w in worlds)
    cabinets = [o for w in worlds for o in w.obstacles if "corridor" in o.name]
    assert len(cabinets) >= 6  # several pieces along the corridors, not one now and then


def check_plan(seed: int, ranges: PlanRanges) -> None:
    """The plan of ``seed`` drawn from ``ranges`` loads as a map whose corridor regions are as
    wide as the walls either side of them, whose doors lie between a room and another place,
    and whose crossings are where corridors meet."""
    document = generate_floorplan(np.random.default_rng(seed), "plan", ranges)
    world = build_map(document, source=f"plan of seed {seed}")  # every loader check passes
    corridors = [r for r in document["regions"] if r["label"] == "corridor"]
    assert corridors
    for region in corridors:
        x0, y0, x1, y1 = region["rect"]
        along_x = region["name"] not in ("corridor_north", "corridor_south")  # the cross one
        span = (y1 - y0) if along_x else (x1 - x0)
        assert ranges.corridor_width[0] - 1e-9 <= span <= ranges.corridor_width[1] + 1e-9
        if span > ((x1 - x0) if along_x else (y1 - y0)):
            # an arm shorter than it is wide may have its cabinets against its ends, as a
            # corridor of the other direction (floorplans' docstring): not measured here
            continue
        # the walls either side of the corridor are its region's edges (a cabinet narrows it;
        # with more than one piece a corridor, one on each side)
        width = _corridor_width_at_centre(world, region["rect"], along_x)
        narrowing = 0.55 if ranges.corridor_pieces == 1 else 1.05
        assert span - narrowing <= width <= span + 1e-6
    for door in world.doors:
        assert DOOR_WIDTH[0] - 1e-9 <= door.width <= DOOR_WIDTH[1] + 1e-9
        centre = door.jambs.mean(axis=0)
        assert world.place_at(*centre) == Place.DOOR
        along = (door.jambs[1] - door.jambs[0]) / door.width
        normal = np.array([-along[1], along[0]])
        sides = {world.place_at(*(centre + s * 0.6 * normal)) for s in (-1, 1)}
        assert Place.ROOM in sides and Place.DOOR not in sides  # a door leads into a room
    for region in document["regions"]:
        if region["label"] != "intersection":
            continue
        x0, y0, x1, y1 = region["rect"]
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        beyond = [(x0 - 0.3, cy), (x1 + 0.3, cy), (cx, y0 - 0.3), (cx, y1 + 0.3)]
        arms = [world.place_at(*p) for p in beyond]
        assert arms.count(Place.CORRIDOR) >= 3  # a T or an X of corridors
