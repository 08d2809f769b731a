"""The compiled Gaussian-prior path of a continuous decision gives the numpy path's numbers,
to the last bit: ``lwr._gaussian_prior`` against ``lwr.kernel_weights`` then ``lwr.combine``."""

from __future__ import annotations

import numpy as np
import pytest

from tsrrlca.control import lwr
from tsrrlca.control.lwr import Combination, Kernel, LWROptions


def numpy_path(discrete, values, distances, selected, options):
    weights = np.where(
        selected, lwr.kernel_weights(distances, Kernel.GAUSSIAN, options.bandwidth), 0.0
    )
    speed, turn = lwr.combine(discrete, values, weights, Combination.PRIOR, options.prior_weight)
    return float(speed), float(turn), weights, int(np.count_nonzero(weights))


@pytest.mark.parametrize(
    "options",
    [LWROptions(), LWROptions(bandwidth=0.3, prior_weight=0.0), LWROptions(prior_weight=2.5)],
    ids=["defaults", "narrow-no-prior", "heavy-prior"],
)
def test_compiled_path_is_the_numpy_path(options):
    rng = np.random.default_rng(12)
    for _ in range(400):
        n = int(rng.integers(0, 300))
        distances = rng.exponential(1.5, n)
        distances[rng.uniform(size=n) < 0.2] = np.inf  # not triangulated
        selected = rng.uniform(size=n) < 0.6
        distances[~selected] = np.nan  # left out, as ElementTable.distances gives them
        if n and rng.uniform() < 0.1:
            distances[:] = 40.0  # weights that underflow to 0
        values = np.stack([rng.uniform(0.0, 0.7, n), rng.uniform(-90.0, 90.0, n)], axis=1)
        discrete = (float(rng.choice([0.0, 0.5])), float(rng.choice([0.0, -45.0, 45.0])))
        got = lwr._gaussian_prior(discrete, values, distances, selected, options)
        expected = numpy_path(discrete, values, distances, selected, options)
        assert got[0] == expected[0] and got[1] == expected[1]
        assert got[2].tobytes() == expected[2].tobytes()
        assert got[3] == expected[3]


def test_one_register_at_the_robots_place_pulls_by_its_weight():
    """Hand-made truth: d = 0 weighs exp(0) = 1 against the prior's 0.25, so the speed is
    (0.25 * 0.5 + 1 * 0.3) / 1.25 = 0.34 m/s and the turn (0.25 * 45 + 1 * 0) / 1.25 = 9 deg."""
    got = lwr._gaussian_prior(
        (0.5, 45.0), np.array([[0.3, 0.0]]), np.array([0.0]), np.array([True]), LWROptions()
    )
    assert got[0] == pytest.approx(0.34, abs=1e-15)
    assert got[1] == pytest.approx(9.0, abs=1e-13)
    assert got[2].tolist() == [1.0] and got[3] == 1
