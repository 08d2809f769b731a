"""Triangulation (equations 1-4 and the exact circle intersection) against constructed geometry.

Elements E, E' and robots R, R' are placed in the plane; distances and bearings are computed
from the placement, and the estimates are compared with the true |R - R'|.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tsrrlca.control.triangulation import (
    Baseline,
    ElementTable,
    Method,
    Pairing,
    TriangulationOptions,
    baseline_length,
    candidate_pairs,
    correspondence,
    element_slots,
    element_values,
    exact_distance,
    pair_distance,
    paper_distance,
    robot_position,
    rstate_distance,
    wrap_degrees,
)
from tsrrlca.relational.rstate import Distance, Element, Orientation, RState
from tsrrlca.vocabulary import Place

# --- constructed geometry --------------------------------------------------------------------


def view(robot: tuple[float, float], heading_deg: float, point: tuple[float, float]):
    """Distance (m) and bearing (deg, robot frame) of ``point`` from a robot."""
    dx, dy = point[0] - robot[0], point[1] - robot[1]
    bearing = math.degrees(math.atan2(dy, dx)) - heading_deg
    return math.hypot(dx, dy), (bearing + 180.0) % 360.0 - 180.0


def measurements(e, e2, r, heading, r2, heading2):
    """``(a, b, alpha, a', b', beta)`` of two robots seeing E and E' (alpha, beta signed)."""
    a, th_e = view(r, heading, e)
    b, th_e2 = view(r, heading, e2)
    a2, th2_e = view(r2, heading2, e)
    b2, th2_e2 = view(r2, heading2, e2)
    return a, b, th_e2 - th_e, a2, b2, th2_e2 - th2_e


# E = (0, 0), E' = (4, 0), R = (0, 3), R' = (4, 3): a = 3, b = 5, a' = 5, b' = 3, d = 4.
E, E2, R, R2 = (0.0, 0.0), (4.0, 0.0), (0.0, 3.0), (4.0, 3.0)


def test_hand_example_measurements() -> None:
    a, b, alpha, a2, b2, beta = measurements(E, E2, R, 0.0, R2, 0.0)
    assert (a, b, a2, b2) == pytest.approx((3.0, 5.0, 5.0, 3.0))
    # From R: E at -90 deg, E' at atan2(-3, 4) = -36.87 deg; from R': E at -143.13, E' at -90.
    assert alpha == pytest.approx(math.degrees(math.acos(0.6)))
    assert beta == pytest.approx(math.degrees(math.acos(0.6)))
    assert float(baseline_length(a, b, alpha)) == pytest.approx(4.0)


def test_exact_hand_example() -> None:
    args = measurements(E, E2, R, 0.0, R2, 0.0)
    assert float(exact_distance(*args)) == pytest.approx(4.0, abs=1e-12)
    assert float(exact_distance(*args, baseline=Baseline.OWN)) == pytest.approx(4.0, abs=1e-12)


def test_paper_hand_example() -> None:
    # EE' = 4: a / EE' = 0.75, a' / EE' = 1.25 clamped to 1, so theta = 90 deg - asin(0.75)
    # and cos(theta) = 0.75: d = sqrt(9 + 25 - 2 * 3 * 5 * 0.75) = sqrt(11.5), not 4.
    a, b, alpha, a2, _, _ = measurements(E, E2, R, 0.0, R2, 0.0)
    assert float(paper_distance(a, b, alpha, a2)) == pytest.approx(math.sqrt(11.5), abs=1e-12)


def test_paper_exact_at_right_angles_on_the_same_side() -> None:
    # R and R' on the circle with diameter EE' (Thales): both see EE' at 90 deg. With
    # E = (-1, 0), E' = (1, 0), R at 60 deg and R' at 120 deg on the unit circle: a = sqrt(3),
    # a' = 1, omega = 60 deg, theta + omega = 30 deg, d = sqrt(3 + 1 - 2 sqrt(3) cos 30) = 1.
    e, e2 = (-1.0, 0.0), (1.0, 0.0)
    r = (math.cos(math.radians(60)), math.sin(math.radians(60)))
    r2 = (math.cos(math.radians(120)), math.sin(math.radians(120)))
    a, b, alpha, a2, b2, beta = measurements(e, e2, r, 10.0, r2, -35.0)
    assert abs(alpha) == pytest.approx(90.0)
    assert float(paper_distance(a, b, alpha, a2)) == pytest.approx(1.0, abs=1e-12)
    assert float(exact_distance(a, b, alpha, a2, b2, beta)) == pytest.approx(1.0, abs=1e-12)


def test_paper_exact_on_random_right_angle_configurations() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        centre = rng.uniform(-3, 3, 2)
        radius = rng.uniform(0.5, 3.0)
        direction = rng.uniform(0, 2 * math.pi)
        u = np.array([math.cos(direction), math.sin(direction)])
        e, e2 = centre - radius * u, centre + radius * u
        t1, t2 = rng.uniform(0.05, math.pi - 0.05, 2)  # both on the same side of EE'
        normal = np.array([-u[1], u[0]])
        r = centre + radius * (math.cos(t1) * u + math.sin(t1) * normal)
        r2 = centre + radius * (math.cos(t2) * u + math.sin(t2) * normal)
        a, b, alpha, a2, _, _ = measurements(
            e, e2, r, rng.uniform(-180, 180), r2, rng.uniform(-180, 180)
        )
        truth = float(np.hypot(*(r - r2)))
        assert float(paper_distance(a, b, alpha, a2)) == pytest.approx(truth, abs=1e-9)


@pytest.mark.parametrize("baseline", list(Baseline))
def test_exact_on_random_configurations(baseline: Baseline) -> None:
    rng = np.random.default_rng(11)
    checked = 0
    while checked < 500:
        e, e2, r, r2 = (tuple(rng.uniform(-5, 5, 2)) for _ in range(4))
        if min(math.dist(e, e2), math.dist(r, e), math.dist(r, e2)) < 0.1:
            continue
        if min(math.dist(r2, e), math.dist(r2, e2)) < 0.1:
            continue
        args = measurements(e, e2, r, rng.uniform(-180, 180), r2, rng.uniform(-180, 180))
        assert float(exact_distance(*args, baseline=baseline)) == pytest.approx(
            math.dist(r, r2), abs=1e-9
        )
        checked += 1


def test_paper_is_not_exact_in_general() -> None:
    rng = np.random.default_rng(5)
    errors = []
    for _ in range(200):
        e, e2, r, r2 = (tuple(rng.uniform(-5, 5, 2)) for _ in range(4))
        a, b, alpha, a2, _, _ = measurements(e, e2, r, 0.0, r2, 0.0)
        errors.append(abs(float(paper_distance(a, b, alpha, a2)) - math.dist(r, r2)))
    assert np.median(errors) > 0.1


def test_side_of_ee_from_the_order_of_the_bearings() -> None:
    # R and R' mirrored across EE': same distances, opposite signs of the bearing difference.
    e, e2, r, r2 = (0.0, 0.0), (4.0, 0.0), (2.0, 1.0), (2.0, -1.0)
    a, b, alpha, a2, b2, beta = measurements(e, e2, r, 30.0, r2, -60.0)
    assert (a, b) == pytest.approx((a2, b2))
    assert np.sign(alpha) == -np.sign(beta)
    assert float(exact_distance(a, b, alpha, a2, b2, beta)) == pytest.approx(2.0, abs=1e-12)
    # The same bearing difference on both sides would put them at the same point.
    assert float(exact_distance(a, b, alpha, a2, b2, alpha)) == pytest.approx(0.0, abs=1e-9)


def test_coincident_elements_give_the_radial_difference() -> None:
    for method in Method:
        d = pair_distance(method, 2.0, 2.0, 0.0, 3.0, 3.0, 0.0)
        assert float(d) == pytest.approx(1.0)
    assert float(paper_distance(0.0, 0.0, 0.0, 0.0)) == 0.0
    assert float(exact_distance(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)) == 0.0


def test_robot_position_when_the_circles_meet() -> None:
    # E = (0, 0), E' = (4, 0), the robot at (1, 2): a = sqrt(5), b = sqrt(13), left of EE'.
    x, y = robot_position(
        np.array(math.sqrt(5.0)), np.array(math.sqrt(13.0)), np.array(0.5), np.array(4.0)
    )
    assert (float(x), float(y)) == pytest.approx((1.0, 2.0))
    _, y = robot_position(
        np.array(math.sqrt(5.0)), np.array(math.sqrt(13.0)), np.array(-0.5), np.array(4.0)
    )
    assert float(y) == pytest.approx(-2.0)


@pytest.mark.parametrize(
    ("a", "b", "ee", "x"),
    [
        (1.0, 1.0, 3.0, 1.5),  # apart: closest points at x = 1 and x = 2
        (3.0, 1.0, 1.0, 2.5),  # the circle about E' inside the one about E: x = 3 and x = 2
        (1.0, 3.0, 1.0, -1.5),  # the circle about E inside the one about E': x = -1 and x = -2
    ],
)
def test_robot_position_when_the_circles_do_not_meet(a, b, ee, x) -> None:
    px, py = robot_position(np.array(a), np.array(b), np.array(1.0), np.array(ee))
    assert (float(px), float(py)) == pytest.approx((x, 0.0))


@pytest.mark.parametrize(("a", "b", "ee"), [(1.0, 2.0, 3.0), (3.0, 1.0, 2.0), (1.0, 3.0, 2.0)])
def test_robot_position_is_continuous_where_the_circles_touch(a, b, ee) -> None:
    touching = robot_position(np.array(a), np.array(b), np.array(1.0), np.array(ee))
    for step in (1e-7, -1e-7):
        near = robot_position(np.array(a), np.array(b), np.array(1.0), np.array(ee + step))
        assert float(near[0]) == pytest.approx(float(touching[0]), abs=1e-5)
        assert float(near[1]) == pytest.approx(float(touching[1]), abs=2e-3)


def test_noisy_baselines_mean_or_own() -> None:
    # The robots disagree on EE': R = (1, 2) measured E = (0, 0) and E' = (4, 0); R' = (3, 1)
    # measured E' at (4.4, 0). Each on its own baseline, they are where they measured: d = sqrt 5.
    r, r2, e2_r, e2_r2 = (1.0, 2.0), (3.0, 1.0), (4.0, 0.0), (4.4, 0.0)
    a, th_e = view(r, 0.0, E)
    b, th_e2 = view(r, 0.0, e2_r)
    a2, th2_e = view(r2, 0.0, E)
    b2, th2_e2 = view(r2, 0.0, e2_r2)
    args = (a, b, th_e2 - th_e, a2, b2, th2_e2 - th2_e)
    assert float(exact_distance(*args, baseline=Baseline.OWN)) == pytest.approx(math.sqrt(5.0))
    # On the mean baseline 4.2 both move: x = (a^2 - b^2 + 4.2^2) / 8.4, y = sqrt(a^2 - x^2).
    x1 = (5.0 - 13.0 + 4.2**2) / 8.4
    x2 = (10.0 - 2.96 + 4.2**2) / 8.4
    y1, y2 = math.sqrt(5.0 - x1**2), math.sqrt(10.0 - x2**2)
    expected = math.hypot(x1 - x2, y1 - y2)
    assert float(exact_distance(*args)) == pytest.approx(expected)
    assert expected == pytest.approx(1.941082, abs=1e-6)


def test_invalid_inputs_give_infinity_and_negative_distances_clamp() -> None:
    for bad in (math.nan, math.inf, -math.inf):
        assert float(paper_distance(bad, 1.0, 30.0, 1.0)) == math.inf
        assert float(paper_distance(1.0, 1.0, bad, 1.0)) == math.inf
        assert float(exact_distance(1.0, 1.0, 30.0, 1.0, bad, 20.0)) == math.inf
        assert float(exact_distance(1.0, 1.0, 30.0, 1.0, 1.0, bad)) == math.inf
    assert float(exact_distance(-2.0, 1.0, 30.0, 1.0, 1.0, 20.0)) == float(
        exact_distance(0.0, 1.0, 30.0, 1.0, 1.0, 20.0)
    )
    assert float(paper_distance(1.0, -1.0, 30.0, 2.0)) == float(paper_distance(1.0, 0.0, 30.0, 2.0))


def test_vectorised_over_arrays() -> None:
    configs = [
        measurements(E, E2, R, 0.0, R2, 0.0),
        measurements((0.0, 0.0), (4.0, 0.0), (2.0, 1.0), 30.0, (2.0, -1.0), -60.0),
    ]
    columns = [np.array(c) for c in zip(*configs, strict=True)]
    assert exact_distance(*columns) == pytest.approx([4.0, 2.0])


def test_wrap_degrees() -> None:
    assert wrap_degrees(np.array([180.0, -180.0, 190.0, -190.0, 540.0, 0.0])) == pytest.approx(
        [180.0, 180.0, -170.0, 170.0, 180.0, 0.0]
    )


# --- robustness: hypothesis ------------------------------------------------------------------

any_float = st.floats(allow_nan=True, allow_infinity=True)
moderate = st.floats(min_value=-1e300, max_value=1e300)
distance = st.floats(min_value=0.0, max_value=50.0)
angle = st.floats(min_value=-720.0, max_value=720.0)


@settings(max_examples=300, deadline=None)
@given(any_float, any_float, any_float, any_float, any_float, any_float)
def test_never_nan_never_raises(a, b, alpha, a2, b2, beta) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for d in (
            paper_distance(a, b, alpha, a2),
            exact_distance(a, b, alpha, a2, b2, beta),
            exact_distance(a, b, alpha, a2, b2, beta, Baseline.OWN),
        ):
            assert not np.isnan(d)
            assert d >= 0.0


@settings(max_examples=200, deadline=None)
@given(moderate, moderate, moderate, moderate, moderate, moderate)
def test_finite_inputs_give_finite_distances(a, b, alpha, a2, b2, beta) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.isfinite(paper_distance(a, b, alpha, a2))
        assert np.isfinite(exact_distance(a, b, alpha, a2, b2, beta))


@settings(max_examples=200, deadline=None)
@given(distance, distance, angle, distance, distance, angle)
def test_paper_distance_bounds(a, b, alpha, a2, b2, beta) -> None:
    # Equation 4 is a law of cosines: |a - a'| <= d <= a + a' whatever theta is.
    d = float(paper_distance(a, b, alpha, a2))
    assert abs(a - a2) - 1e-9 <= d <= a + a2 + 1e-9


@settings(max_examples=200, deadline=None)
@given(distance, distance, angle, distance, distance, angle)
def test_exact_distance_is_symmetric(a, b, alpha, a2, b2, beta) -> None:
    forward = float(exact_distance(a, b, alpha, a2, b2, beta))
    backward = float(exact_distance(a2, b2, beta, a, b, alpha))
    assert forward == pytest.approx(backward, rel=1e-9, abs=1e-9)


@settings(max_examples=200, deadline=None)
@given(
    distance, distance, angle, distance, distance, angle, st.floats(min_value=1e-3, max_value=1e3)
)
def test_homogeneous_in_the_distances(a, b, alpha, a2, b2, beta, k) -> None:
    # Degenerate pairs switch between the circle intersection and |a - a'| at a threshold
    # relative to the largest distance, so scaling never moves an input across it.
    for estimate in (
        lambda s: paper_distance(s * a, s * b, alpha, s * a2),
        lambda s: exact_distance(s * a, s * b, alpha, s * a2, s * b2, beta),
    ):
        tolerance = 1e-6 * k * (1.0 + max(a, b, a2, b2))
        assert float(estimate(k)) == pytest.approx(k * float(estimate(1.0)), abs=tolerance)


# --- elements, correspondence and pairs ------------------------------------------------------

LABELS = [
    (Orientation.FRONT, Distance.NEAR),
    (Orientation.LEFT_FRONT, Distance.NEAR),
    (Orientation.RIGHT_FRONT, Distance.NEAR),
    (Orientation.LEFT, Distance.CLOSE),
    (Orientation.RIGHT, Distance.FAR),
]


def corners_rstate(
    robot: tuple[float, float], heading_deg: float, points, labels=None, doors=()
) -> RState:
    """An r-state whose corners are ``points`` seen from the robot; labels by index."""
    labels = labels or LABELS
    corners = tuple(
        Element(*labels[k], *reversed(view(robot, heading_deg, p))) for k, p in enumerate(points)
    )
    return RState(
        Place.ROOM, tuple(doors), (), corners, (), (Orientation.FRONT, Distance.FAR), False
    )


def test_element_slots_rank_repeated_labels() -> None:
    labels = [("corners", ("front", "near")), ("walls", ("left", "near", "small"))]
    labels = [labels[0], labels[1], labels[0]]
    assert element_slots(labels) == [(labels[0], 0), (labels[1], 0), (labels[0], 1)]


def test_correspondence_pairs_equal_slots() -> None:
    x, y, z = ("corners", ("front", "near")), ("corners", ("left", "near")), ("doors", ("a", "b"))
    i, j = correspondence([x, y, x, z], [y, x, z])
    assert list(zip(i.tolist(), j.tolist(), strict=True)) == [(0, 1), (1, 0), (3, 2)]
    i, j = correspondence([x, y], [x, y])
    assert i.tolist() == j.tolist() == [0, 1]


def test_element_values_canonical_order_and_kinds() -> None:
    points = [(3.0, 1.0), (2.0, 2.0), (2.0, -1.5)]
    rstate = corners_rstate((0.0, 0.0), 0.0, points)
    elements = element_values(rstate, ("corners",))
    # Canonical order sorts by nominal description: front, left-front, right-front.
    assert [label[1] for label in elements.labels] == [
        ("front", "near"),
        ("left-front", "near"),
        ("right-front", "near"),
    ]
    assert elements.values[:, 0] == pytest.approx([math.hypot(*p) for p in points])
    assert element_values(rstate, ("doors", "walls")).values.shape == (0, 2)
    with pytest.raises(ValueError, match="element kind 'landmarks'"):
        element_values(rstate, ("landmarks",))


def test_candidate_pairs_nearest_first_and_short_baselines_left_out() -> None:
    # Elements at 1, 2 and 3 m straight ahead-ish; the first two only 0.1 m apart.
    values = np.array([[3.0, 40.0], [1.0, 0.0], [1.1, 0.0]])
    pairs = candidate_pairs(values, min_baseline=0.3, max_elements=8)
    assert pairs.tolist() == [[1, 0], [2, 0]]
    assert candidate_pairs(values, 0.0, 8).tolist() == [[1, 2], [1, 0], [2, 0]]
    assert candidate_pairs(values, 0.0, 2).tolist() == [[1, 2]]
    assert candidate_pairs(values[:1], 0.0, 8).shape == (0, 2)


CORNERS = [(3.0, 1.0), (2.0, 3.0), (2.5, -1.5), (5.0, 0.5)]


@pytest.mark.parametrize("pairing", list(Pairing))
def test_rstate_distance_on_constructed_geometry(pairing: Pairing) -> None:
    robot = corners_rstate((0.0, 0.0), 10.0, CORNERS)
    options = TriangulationOptions(pairing=pairing)
    for other, heading in [((0.8, 0.3), -20.0), ((-0.5, 1.2), 35.0), ((0.0, 0.0), 90.0)]:
        register = corners_rstate(other, heading, CORNERS)
        assert rstate_distance(robot, register, options) == pytest.approx(
            math.hypot(*other), abs=1e-9
        )


def test_rstate_distance_paper_method_uses_equations_1_to_4() -> None:
    robot = corners_rstate((0.0, 0.0), 0.0, CORNERS[:2])
    register = corners_rstate((0.8, 0.3), 0.0, CORNERS[:2])
    mine = element_values(robot, ("corners",)).values
    theirs = element_values(register, ("corners",)).values
    # Canonical order: front (3, 1) first, then left-front (2, 3); the nearer one is E.
    first, second = (1, 0) if mine[1, 0] < mine[0, 0] else (0, 1)
    expected = paper_distance(
        mine[first, 0], mine[second, 0], mine[second, 1] - mine[first, 1], theirs[first, 0]
    )
    options = TriangulationOptions(method=Method.PAPER)
    assert rstate_distance(robot, register, options) == pytest.approx(float(expected))


def test_one_shared_element_is_not_enough() -> None:
    robot = corners_rstate((0.0, 0.0), 0.0, CORNERS[:1])
    register = corners_rstate((0.5, 0.0), 0.0, CORNERS[:1])
    assert rstate_distance(robot, register) == math.inf
    # Two elements, but the register's are labelled differently: they do not correspond.
    robot = corners_rstate((0.0, 0.0), 0.0, CORNERS[:2])
    register = corners_rstate((0.5, 0.0), 0.0, CORNERS[:2], labels=LABELS[2:])
    assert rstate_distance(robot, register) == math.inf


def test_a_wrong_correspondence_fails_the_baseline_check() -> None:
    robot = corners_rstate((0.0, 0.0), 0.0, CORNERS[:2])
    # The register's robot saw a different second corner under the same label.
    moved = [CORNERS[0], (CORNERS[1][0] - 2.5, CORNERS[1][1])]
    register = corners_rstate((0.5, 0.0), 0.0, moved)
    assert rstate_distance(robot, register) == math.inf
    unchecked = TriangulationOptions(max_baseline_mismatch=math.inf)
    assert math.isfinite(rstate_distance(robot, register, unchecked))


def test_median_outvotes_one_wrong_element() -> None:
    # Five corners, one misplaced by 0.25 m (within the baseline check): the median of the 10
    # pairs stays close to the truth while the pairs through the misplaced one are off.
    points = [*CORNERS, (1.0, -2.5)]
    robot = corners_rstate((0.0, 0.0), 0.0, points)
    moved = list(points)
    moved[2] = (points[2][0] + 0.25, points[2][1])
    register = corners_rstate((0.6, 0.2), 15.0, moved)
    truth = math.hypot(0.6, 0.2)
    assert rstate_distance(robot, register) == pytest.approx(truth, abs=1e-9)
    # The pairs through the misplaced corner alone are off.
    elements = element_values(robot, ("corners",))
    mine, theirs = elements.values, element_values(register, ("corners",)).values
    moved_index = [label[1] for label in elements.labels].index(("right-front", "near"))
    others = [k for k in range(5) if k != moved_index]
    through = exact_distance(
        mine[moved_index, 0],
        mine[others, 0],
        mine[others, 1] - mine[moved_index, 1],
        theirs[moved_index, 0],
        theirs[others, 0],
        theirs[others, 1] - theirs[moved_index, 1],
    )
    assert np.abs(through - truth).max() > 0.05


def test_element_table_matches_rstate_distance() -> None:
    robot = corners_rstate((0.0, 0.0), 0.0, CORNERS)
    others = [
        corners_rstate((0.8, 0.3), -20.0, CORNERS),
        corners_rstate((0.2, -0.4), 5.0, CORNERS[:3]),
        corners_rstate((0.1, 0.1), 0.0, CORNERS[:1]),
        corners_rstate((0.1, 0.1), 0.0, CORNERS, labels=LABELS[1:] + LABELS[:1]),
    ]
    options = TriangulationOptions()
    table = ElementTable(others, options.kinds)
    expected = [rstate_distance(robot, other, options) for other in others]
    assert table.distances(robot, options) == pytest.approx(expected)
    assert expected[0] == pytest.approx(math.hypot(0.8, 0.3), abs=1e-9)
    assert expected[1] == pytest.approx(math.hypot(0.2, -0.4), abs=1e-9)
    assert expected[2] == math.inf
    assert len(table) == 4
    assert ElementTable([], options.kinds).distances(robot, options).shape == (0,)


def test_options_are_checked() -> None:
    with pytest.raises(ValueError, match="kinds"):
        TriangulationOptions(kinds=("goal",))
    with pytest.raises(ValueError, match="kinds"):
        TriangulationOptions(kinds=())
    with pytest.raises(ValueError, match="min_baseline"):
        TriangulationOptions(min_baseline=-1.0)
    with pytest.raises(ValueError, match="max_baseline_mismatch"):
        TriangulationOptions(max_baseline_mismatch=math.nan)
    with pytest.raises(ValueError, match="max_elements"):
        TriangulationOptions(max_elements=1)
    with pytest.raises(ValueError):
        TriangulationOptions(method="guess")
    assert TriangulationOptions(method="paper").method is Method.PAPER
