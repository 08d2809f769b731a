"""The compiled triangulation gives the numpy triangulation's distances to the last bit.

``triangulation._pair_distances`` runs the exact method through
``tsrrlca.control.triangulation_kernels``; ``triangulation._numpy_pair_distances`` is the same
arithmetic in numpy. Random element tables (NaN where a register lacks an element, coinciding
elements, far and near ones, every option of the exact method) must give equal arrays.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tsrrlca.control import triangulation
from tsrrlca.control.triangulation import (
    Baseline,
    Pairing,
    TriangulationOptions,
    _cartesian,
    _layout,
    stacked_distances,
)


def random_table(rng: np.random.Generator, k: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """This robot's ``(k, 2)`` elements and ``n`` registers' ``(n, k, 2)``: the same elements
    seen from robots nearby with noise, some missing (NaN), some elements repeated."""
    robot = np.stack([rng.uniform(0.0, 8.0, k), rng.uniform(-180.0, 180.0, k)], axis=1)
    if k > 2 and rng.uniform() < 0.3:
        robot[1] = robot[0]  # E and E' at the same place
    registers = robot[None, :, :] + rng.normal(0.0, [0.3, 15.0], size=(n, k, 2))
    registers[..., 0] = np.abs(registers[..., 0])
    registers[rng.uniform(size=(n, k)) < 0.2] = np.nan
    return robot, registers


def both(robot, registers, options) -> tuple[np.ndarray, np.ndarray]:
    slots = _layout(registers, _cartesian(registers))
    columns = np.arange(registers.shape[1])
    compiled = triangulation._pair_distances(robot, slots, columns, options)
    numpy = triangulation._numpy_pair_distances(robot, slots, columns, options)
    return compiled, numpy


OPTIONS = [
    TriangulationOptions(),
    TriangulationOptions(baseline=Baseline.OWN),
    TriangulationOptions(pairing=Pairing.NEAREST),
    TriangulationOptions(baseline=Baseline.OWN, pairing=Pairing.NEAREST, max_elements=3),
    TriangulationOptions(min_baseline=0.0, max_baseline_mismatch=float("inf")),
]


@pytest.mark.parametrize("options", OPTIONS, ids=range(len(OPTIONS)))
def test_compiled_distances_are_numpys(options):
    rng = np.random.default_rng(7)
    for _ in range(300):
        robot, registers = random_table(rng, int(rng.integers(0, 9)), int(rng.integers(0, 40)))
        compiled, numpy = both(robot, registers, options)
        assert compiled.dtype == numpy.dtype and compiled.shape == numpy.shape
        assert compiled.tobytes() == numpy.tobytes()


@settings(max_examples=80, deadline=None)
@given(
    seed=st.integers(min_value=0, max_value=2**32 - 1),
    k=st.integers(min_value=0, max_value=8),
    n=st.integers(min_value=0, max_value=30),
    scale=st.sampled_from([1e-12, 1e-3, 1.0, 1e3]),
)
def test_compiled_distances_are_numpys_at_any_scale(seed, k, n, scale):
    rng = np.random.default_rng(seed)
    robot, registers = random_table(rng, k, n)
    robot[:, 0] *= scale
    registers[..., 0] *= scale
    compiled, numpy = both(robot, registers, TriangulationOptions())
    assert compiled.tobytes() == numpy.tobytes()


def test_a_register_at_the_robots_own_place_is_at_distance_zero():
    """Hand-made truth: the same two corners seen from the same pose give d = 0; seen from a
    pose 1 m to the left (corners at (3, 0) and (3, 2): from (0, 1) they are at sqrt(10) m,
    -18.43 deg and sqrt(10) m, 18.43 deg) d = 1."""
    robot = np.array([[3.0, 0.0], [np.hypot(3.0, 2.0), np.degrees(np.arctan2(2.0, 3.0))]])
    left = np.array([[np.hypot(3.0, 1.0), np.degrees(np.arctan2(-1.0, 3.0))]] * 2)
    left[1, 1] = -left[0, 1]
    d = stacked_distances(robot, np.stack([robot, left]), TriangulationOptions())
    assert d[0] == 0.0
    assert d[1] == pytest.approx(1.0, abs=1e-12)
