"""numpy's BLAS routines called from compiled code give numpy's ``@`` to the last bit, and the
walls whose ends are computed with them are the walls of numpy's products.

The project installs numpy's wheel from PyPI, which carries the OpenBLAS these routines come
from, so :data:`numpy_blas.FOUND` holds here.
"""

from __future__ import annotations

import importlib

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tsrrlca.perception import numpy_blas, wall_kernels
from tsrrlca.perception.readings import laser_readings
from tsrrlca.perception.sampling import random_free_poses
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.sim.sensors import LaserConfig, read_scan

walls = importlib.import_module("tsrrlca.perception.walls")


def test_numpys_routines_are_found_in_its_wheel():
    assert numpy_blas.FOUND and wall_kernels.EXACT_ENDS


@settings(max_examples=150, deadline=None)
@given(
    count=st.integers(min_value=2, max_value=400),
    offset=st.integers(min_value=0, max_value=5),
    seed=st.integers(min_value=0, max_value=2**32 - 1),
)
def test_scatter_and_coordinates_are_numpys_products(count, offset, seed):
    """Rows of a larger array, as the walls' points are (a slice starting anywhere), on a
    noisy line or anywhere, of any scale."""
    rng = np.random.default_rng(seed)
    rows = rng.normal(size=(count + 5, 2)) * rng.uniform(1e-3, 10.0)
    rows[:, 1] = rows[:, 1] * rng.uniform(0.0, 1.0) + 0.5 * rows[:, 0]
    part = rows[offset : offset + count]
    direction = np.array([np.cos(seed % 360), np.sin(seed % 360)])
    scatter, along = np.full(4, np.nan), np.full(count, np.nan)
    numpy_blas.scatter(part, scatter)
    numpy_blas.coordinates(part, direction, along)
    product = part.T @ part
    assert [scatter[0], scatter[1], scatter[3]] == [product[0, 0], product[0, 1], product[1, 1]]
    assert along.tolist() == (part @ direction).tolist()


def wall_numbers(segments) -> list:
    return [(w.start.tolist(), w.end.tolist(), w.indices.tolist(), w.length) for w in segments]


def test_walls_with_numpys_routines_are_the_walls_of_numpys_products(monkeypatch):
    """The ends computed in the kernel (``EXACT_ENDS``) against the same search with each wall
    computed by numpy's ``@`` in Python, and against the numpy search, on 181-, 180- and
    360-beam frames of three buildings."""
    frames = []
    for name in ("map1", "map2", "maps/validation/val2.yaml"):
        world = load_map(resolve_map_path(name))
        rng = np.random.default_rng(17)
        for beams in (181, 180, 360):
            laser = LaserConfig(beams=beams)
            frames += [
                laser_readings(read_scan(pose, world.segments, laser=laser, rng=rng))
                for pose in random_free_poses(world, 12, rng)
            ]
    fitted = [wall_numbers(walls.find_wall_segments(r)) for r in frames]
    monkeypatch.setattr(wall_kernels, "EXACT_ENDS", False)
    in_python = [wall_numbers(walls.find_wall_segments(r)) for r in frames]
    in_numpy = [wall_numbers(walls.search_walls(r)) for r in frames]
    assert sum(len(f) for f in fitted) > 4 * len(frames)  # the frames do have walls
    assert fitted == in_python == in_numpy
