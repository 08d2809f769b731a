"""Shared fixtures: small programmatic maps and a seeded generator.

The box map is a 6 x 4 m room, walls on the lines x = 0, x = 6, y = 0 and y = 4, one ``room``
region covering it all; distances in it can be worked out by hand.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.maps import Map, Obstacle, Region
from tsrrlca.vocabulary import Place

BOX_WIDTH = 6.0
BOX_HEIGHT = 4.0


def build_box_map(obstacles: tuple[Obstacle, ...] = ()) -> Map:
    """The 6 x 4 m box room, with optional obstacles."""
    w, h = BOX_WIDTH, BOX_HEIGHT
    corners = np.array([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]])
    walls = np.hstack([corners, np.roll(corners, -1, axis=0)])  # bottom, right, top, left
    return Map(
        name="box",
        width=w,
        height=h,
        walls=walls,
        obstacles=obstacles,
        regions=(Region("room", Place.ROOM, corners),),
        goals={"far corner": (5.0, 3.0)},
        starts={"home": Pose(1.0, 1.0, 0.0)},
    )


def square(name: str, x0: float, y0: float, x1: float, y1: float) -> Obstacle:
    """An axis-aligned rectangular obstacle with corners (x0, y0) and (x1, y1) (m)."""
    return Obstacle(name, np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]))


@pytest.fixture(scope="module")
def box_map() -> Map:
    """The empty 6 x 4 m box room."""
    return build_box_map()


@pytest.fixture(scope="module")
def make_box_map() -> Callable[..., Map]:
    """``make_box_map(obstacle, ...)``: the box room with the given obstacles."""
    return lambda *obstacles: build_box_map(tuple(obstacles))


@pytest.fixture(scope="module")
def make_square() -> Callable[..., Obstacle]:
    """``make_square(name, x0, y0, x1, y1)``: an axis-aligned rectangular obstacle."""
    return square


@pytest.fixture
def rng() -> np.random.Generator:
    """A generator with a fixed seed, fresh for every test."""
    return np.random.default_rng(20100901)
