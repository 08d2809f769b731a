"""Experiment measures on hand-computed paths, aggregation over seeds and tasks, and the claims'
rules on constructed results."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tsrrlca.experiments.metrics import (
    QE_POINTS,
    aggregate,
    compute_claims,
    describe,
    guidance_sequence,
    guidance_totals,
    median_iterations,
    paired,
    policy_type,
    quadratic_error,
    resample_by_arc_length,
    rms_deviation,
    run_measures,
    task_length,
)

# ------------------------------------------------------------------------------ paths


def straight(length: float, points: int = 5, y: float = 0.0) -> np.ndarray:
    return np.stack([np.linspace(0.0, length, points), np.full(points, y)], axis=1)


def test_resampling_spaces_points_evenly_by_arc_length() -> None:
    # an L-shaped path, 3 m along x then 1 m up: 5 points every 1 m
    path = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 1.0]])
    got = resample_by_arc_length(path, 5)
    np.testing.assert_allclose(got, [[0, 0], [1, 0], [2, 0], [3, 0], [3, 1]], atol=1e-12)


def test_resampling_ignores_how_the_points_were_spaced_and_repeated() -> None:
    uneven = np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.0], [3.7, 0.0], [4.0, 0.0]])
    np.testing.assert_allclose(resample_by_arc_length(uneven, 9), straight(4.0, 9), atol=1e-12)


def test_resampling_takes_poses_and_degenerate_paths() -> None:
    poses = np.array([[0.0, 0.0, 1.0], [2.0, 0.0, -1.0]])
    np.testing.assert_allclose(resample_by_arc_length(poses, 3), [[0, 0], [1, 0], [2, 0]])
    np.testing.assert_allclose(resample_by_arc_length([[1.0, 2.0]], 4), [[1.0, 2.0]] * 4)
    np.testing.assert_allclose(resample_by_arc_length([[1.0, 2.0]] * 3, 2), [[1.0, 2.0]] * 2)
    with pytest.raises(ValueError, match="expected"):
        resample_by_arc_length(np.zeros((0, 2)))
    with pytest.raises(ValueError, match="at least 2"):
        resample_by_arc_length(straight(1.0), 1)


def test_identical_paths_have_no_error() -> None:
    path = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 3.0], [5.0, 4.0]])
    assert quadratic_error(path, path) == 0.0
    # the same route sampled differently is the same path
    finer = np.vstack([path[:1], [[1.0, 0.0]], path[1:]])
    assert quadratic_error(finer, path) == pytest.approx(0.0, abs=1e-24)


@pytest.mark.parametrize(("h", "length"), [(0.1, 4.0), (0.5, 2.0), (1.0, 18.0)])
def test_a_parallel_offset_gives_h_over_l_squared(h: float, length: float) -> None:
    reference = straight(length)
    assert quadratic_error(straight(length, 7, y=h), reference) == pytest.approx((h / length) ** 2)
    assert rms_deviation((h / length) ** 2, length) == pytest.approx(h)


def test_a_robot_that_never_moved() -> None:
    # the robot stays at the start of a straight reference of length L: distances i L / (n - 1),
    # mean of (i / (n - 1))^2 = (2n - 1) / (6 (n - 1))
    n = QE_POINTS
    got = quadratic_error([[0.0, 0.0]], straight(3.0))
    assert got == pytest.approx((2 * n - 1) / (6 * (n - 1)))


def test_a_path_driven_backwards() -> None:
    # the same segment the other way: distances L |1 - 2i/(n - 1)|, mean (n + 1) / (3 (n - 1))
    for n in (3, QE_POINTS):
        got = quadratic_error(straight(5.0)[::-1], straight(5.0), n=n)
        assert got == pytest.approx((n + 1) / (3 * (n - 1)))


def test_the_error_is_normalised_by_the_references_length_only() -> None:
    # a reference of length 2 and a path twice as long on the same line: corresponding points
    # at s and 2s, distance s, so the error is the mean of (s_i / 2)^2 = (2n - 1) / (6 (n - 1))
    n = 11
    got = quadratic_error(straight(4.0), straight(2.0), n=n)
    assert got == pytest.approx((2 * n - 1) / (6 * (n - 1)))


def test_a_reference_without_length_has_no_error() -> None:
    assert quadratic_error(straight(2.0), [[1.0, 1.0]]) is None
    assert quadratic_error(straight(2.0), [[1.0, 1.0], [1.0, 1.0]]) is None
    with pytest.raises(ValueError):
        quadratic_error(straight(2.0), np.zeros((0, 2)))


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-20, 20), st.floats(-20, 20)), min_size=2, max_size=8, unique=True
    ),
    st.floats(0.1, 10.0),
    st.tuples(st.floats(-5, 5), st.floats(-5, 5)),
)
def test_the_error_does_not_change_with_scale_or_translation(points, scale, shift) -> None:
    reference = np.array(points)
    if np.linalg.norm(np.diff(reference, axis=0), axis=1).sum() < 1e-3:
        return
    path = reference[::-1] + np.array([0.3, -0.2])
    base = quadratic_error(path, reference)
    moved = quadratic_error(path * scale + shift, reference * scale + shift)
    assert base is not None and moved == pytest.approx(base, rel=1e-6, abs=1e-12)
    assert base >= 0.0


# ------------------------------------------------------------------------------ one saved run


def run_json(
    poses: list[list[float]], *, hit: list[bool] | None = None, success: bool = True
) -> dict:
    """A run's JSON with the fields the measures read, 0.5 s per step."""
    n = len(poses) - 1
    return {
        "format": "tsrrlca-run",
        "summary": {"success": success},
        "task": {"kind": "navigate", "start": poses[0], "goal": [3.0, 4.0], "target_path": None},
        "guidance": [
            {"step": 0, "raction": ["front", "nil"]},
            {"step": 1, "raction": None},  # asked, not answered: not counted
        ],
        "steps": {
            "pose": poses,
            "time": [0.5 * k for k in range(n + 1)],
            "penalty": [-3.0] + [-1.0] * n,
            "clearance": [0.5] + [1.5] * n,
            "executed": [[0.5, math.radians(10.0 * (k % 2))] for k in range(n)],
            "hit": hit if hit is not None else [False] * n,
        },
    }


def test_the_measures_of_a_saved_run() -> None:
    poses = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 2.0, 1.57], [3.0, 2.0, 0.0]]
    run = run_json(poses, hit=[False, True, False])
    shifted = run_json([[x, y + 0.5, t] for x, y, t in poses])
    m = run_measures(shifted, reference=run)
    assert m["time_s"] == 1.5
    assert m["path_length_m"] == pytest.approx(5.0)
    assert m["penalty"] == -6.0 and m["penalty_per_step"] == -1.5
    assert run_measures(run)["hits"] == 1 and m["hits"] == 0
    assert m["guidance"] == 1 and m["steps"] == 3
    assert m["quadratic_error"] == pytest.approx(0.25 / 25.0)
    assert m["smoothness"] == pytest.approx(10.0)  # turns 0, 10, 0 degrees: changes of 10
    assert run_measures(run)["manhattan_m"] == 7.0  # |3 - 0| + |4 - 0|
    assert m["manhattan_m"] == 6.5  # the shifted run starts at y = 0.5
    assert run_measures(run, reference=run)["quadratic_error"] == 0.0
    assert run_measures(run)["quadratic_error"] is None
    assert run_measures(run)["unknown_fraction"] == 0.0 == run_measures(run)["learned_fraction"]
    run["steps"]["known"] = [True, False, True]
    run["steps"]["source"] = ["policy", "similar", "learned"]
    assert run_measures(run)["unknown_fraction"] == pytest.approx(1 / 3)
    assert run_measures(run)["learned_fraction"] == pytest.approx(1 / 3)


def test_penalties_come_from_the_clearance_when_not_stored() -> None:
    run = run_json([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    run["steps"]["penalty"] = None
    run["steps"]["clearance"] = [0.2, 0.9]
    assert run_measures(run)["penalty"] == -103.0


def test_the_length_of_a_following_task_is_the_targets_path() -> None:
    task = {"kind": "follow", "start": [0.0, 0.0, 0.0], "target_path": [[1, 1], [4, 5], [4, 7]]}
    assert task_length(task) == pytest.approx(7.0)
    assert task_length({"kind": "navigate", "start": [1.0, 1.0, 2.0], "goal": [-2, 3]}) == 5.0


# ------------------------------------------------------------------------------ aggregation


def test_describe_gives_mean_sample_std_and_range() -> None:
    s = describe([1.0, None, 3.0, 5.0, float("nan")])
    assert (s.n, s.mean, s.min, s.max) == (3, 3.0, 1.0, 5.0)
    assert s.std == pytest.approx(2.0)  # sqrt(((1-3)^2 + 0 + (5-3)^2) / 2)
    assert describe([4.0]).std == 0.0
    assert describe([None]).to_json() == {
        "n": 0,
        "mean": None,
        "std": None,
        "min": None,
        "max": None,
    }


def row(seed: int, index: int, policy: str = "discrete", **values) -> dict:
    base = {
        "map": "map1",
        "task": "navigate",
        "index": index,
        "seed": seed,
        "policy": policy,
        "success": True,
        "guidance": 0,
        "hits": 0,
        "time_s": 10.0,
        "quadratic_error": 0.01,
        "penalty": -10.0,
    }
    return base | values


def test_aggregation_by_map_task_and_policy_over_seeds_and_tasks() -> None:
    rows = [
        row(1, 0, time_s=10.0, guidance=2),
        row(1, 1, time_s=20.0, guidance=0),
        row(2, 0, time_s=30.0, guidance=1),
        row(2, 1, time_s=99.0, guidance=3, success=False),
        row(1, 0, "continuous", time_s=5.0),
        row(1, 0, "discrete", map="map2", time_s=7.0),
    ]
    groups = {tuple(g.key.values()): g for g in aggregate(rows)}
    assert list(groups) == [
        ("map1", "navigate", "continuous"),
        ("map1", "navigate", "discrete"),
        ("map2", "navigate", "discrete"),
    ]
    g = groups[("map1", "navigate", "discrete")]
    assert (g.runs, g.successes, g.success_rate, g.seeds) == (4, 3, 0.75, [1, 2])
    assert g.success_by_seed == {1: 1.0, 2: 0.5}
    # time over the successful runs only: 10, 20, 30
    t = g.measures["time_s"]
    assert (t.n, t.mean, t.min, t.max) == (3, 20.0, 10.0, 30.0)
    assert t.std == pytest.approx(10.0)
    # guidance over every run: 2, 0, 1, 3
    assert g.measures["guidance"].mean == 1.5 and g.measures["guidance"].n == 4
    # per-seed means: seed 1 (10 + 20) / 2 = 15, seed 2 30
    assert g.seed_measures["time_s"].mean == 22.5 and g.seed_measures["time_s"].n == 2
    everything = aggregate(rows, successful_only=False)[1]
    assert everything.measures["time_s"].max == 99.0
    assert g.to_json()["measures"]["time_s"]["mean"] == 20.0


def test_pairs_and_the_papers_acronyms() -> None:
    rows = [
        row(1, 0),
        row(1, 0, "continuous"),
        row(1, 1),
        row(1, 1, "continuous", success=False),
        row(2, 1, "continuous"),  # no discrete run of this task
    ]
    assert [(a["index"], b["index"]) for a, b in paired(rows)] == [(0, 0)]
    assert len(paired(rows, both_successful=False)) == 2
    assert policy_type("navigate", "discrete") == "NPDA"
    assert policy_type("follow", "continuous") == "FPCA"
    assert policy_type("follow", "flat") == "follow/flat"


def test_guidance_in_the_order_the_runs_were_made() -> None:
    rows = [
        row(1, 1, "continuous", guidance=5),
        row(1, 0, "demonstrator", guidance=9),  # not a TS-RRLCA run
        row(1, 1, "discrete", guidance=4),
        row(1, 0, "continuous", guidance=2),
        row(1, 0, "discrete", guidance=1),
        row(2, 0, "discrete", guidance=7),
    ]
    assert guidance_sequence(rows, "map1", "navigate", 1) == [1, 2, 4, 5]
    assert guidance_totals(rows) == {("navigate", "map1"): {1: 12, 2: 7}}


# ------------------------------------------------------------------------------ claims


def learning(**methods: list[int | None]) -> dict:
    return {"iterations_to_90": methods}


def results_with(**parts) -> dict:
    return {"experiments": [], **parts}


def test_median_iterations_counts_never_as_infinite() -> None:
    assert median_iterations([1000, 3000, 2000]) == 2000
    assert median_iterations([1000, None, None]) == math.inf
    assert median_iterations([1000, None, 2000]) == 2000


def test_learning_claims_compare_median_iterations_to_90_percent() -> None:
    nav = {
        "tsrrlca": {"iterations_to_90": [2000, 3000, None]},
        "rrl": {"iterations_to_90": [5000, None, None]},
        "rl": {"iterations_to_90": [None, None, None]},
    }
    follow = {
        "tsrrlca": {"iterations_to_90": [4000]},
        "rrl": {"iterations_to_90": [4000]},
    }
    claims = compute_claims(results_with(learning={"navigate": nav, "follow": follow}))
    assert claims["learning_navigate_tsrrlca_rrl"]["held"] is True  # 3,000 < never
    assert "never" in claims["learning_navigate_tsrrlca_rrl"]["ours"]
    assert claims["learning_navigate_rrl_rl"]["held"] is False  # neither reached it
    assert claims["learning_follow_tsrrlca_rrl"]["held"] is False  # equal is not fewer
    del nav["rl"]
    claim = compute_claims(results_with(learning={"navigate": nav}))["learning_navigate_rrl_rl"]
    assert claim["held"] is None and "RL not run" in claim["ours"]


@pytest.mark.parametrize(
    ("navigate", "follow", "held"),
    [(0.822, 0.554, True), (0.9, 0.9, False), (0.5, 0.7, False), (0.85, 0.85, True)],
)
def test_the_cloning_claim_wants_a_mean_reduction_around_75_percent(
    navigate: float, follow: float, held: bool
) -> None:
    bc = {"navigate": {"reduction": navigate}, "follow": {"reduction": follow}}
    assert compute_claims(results_with(bc=bc))["bc_reduction"]["held"] is held
    assert compute_claims(results_with())["bc_reduction"]["held"] is None


def test_continuous_claims_use_tasks_both_policies_completed_in_each_task_kind() -> None:
    rows = [
        row(1, 0, quadratic_error=0.04, penalty=-30.0, time_s=40.0),
        row(1, 0, "continuous", quadratic_error=0.01, penalty=-20.0, time_s=30.0),
        # a failed continuous run is left out of the comparison, however bad
        row(1, 1, quadratic_error=0.01, penalty=-5.0, time_s=10.0),
        row(1, 1, "continuous", success=False, quadratic_error=0.9, penalty=-900.0, time_s=99.0),
        row(1, 0, task="follow", quadratic_error=0.02, penalty=-10.0, time_s=20.0),
        row(1, 0, "continuous", task="follow", quadratic_error=0.03, penalty=-8.0, time_s=19.0),
    ]
    claims = compute_claims(results_with(experiments=rows))
    assert claims["continuous_quadratic_error"]["held"] is False  # following: 0.03 > 0.02
    assert claims["continuous_penalty"]["held"] is True  # -20 > -30 and -8 > -10
    assert claims["continuous_faster"]["held"] is True
    assert (
        "navigate: continuous 30 vs discrete 40 s (1 pair)" in claims["continuous_faster"]["ours"]
    )
    only_failures = [r | {"success": False} for r in rows]
    claim = compute_claims(results_with(experiments=only_failures))["continuous_faster"]
    assert claim["held"] is None


def test_transfer_needs_90_percent_on_each_unseen_map_and_task() -> None:
    rows = [row(1, i, p, map=m) for m in ("map2", "map3") for i in range(5) for p in ("discrete",)]
    rows += [row(1, i, "continuous", map=m) for m in ("map2", "map3") for i in range(5)]
    assert compute_claims(results_with(experiments=rows))["transfer"]["held"] is True
    rows[0]["success"] = False  # map2 navigation: 9 of 10 still passes
    assert compute_claims(results_with(experiments=rows))["transfer"]["held"] is True
    rows[1]["success"] = False  # 8 of 10
    claim = compute_claims(results_with(experiments=rows))["transfer"]
    assert claim["held"] is False and "map2 navigate 80% of 10" in claim["ours"]
    training_only = [row(1, 0), row(1, 0, "continuous")]
    assert compute_claims(results_with(experiments=training_only))["transfer"]["held"] is None


def guided(map_name: str, task: str, sequence: list[int], seed: int = 1) -> list[dict]:
    """Discrete then continuous runs of tasks 0, 1, ... asking ``sequence`` in that order."""
    rows = []
    for k, g in enumerate(sequence):
        policy = ("discrete", "continuous")[k % 2]
        rows.append(row(seed, k // 2, policy, map=map_name, task=task, guidance=g))
    return rows


def test_guidance_is_more_on_unseen_maps_as_in_table_3() -> None:
    rows = guided("map1", "navigate", [1, 0]) + guided("map2", "navigate", [3, 1])
    rows += guided("map3", "navigate", [5, 0])
    rows += guided("map1", "navigate", [3, 2], seed=2)  # map 1 mean (1 + 5) / 2 = 3 < 4, < 5
    claim = compute_claims(results_with(experiments=rows))["guidance_unseen_maps"]
    assert claim["held"] is True and "navigate 3 / 4 / 5" in claim["ours"]
    rows += guided("map1", "follow", [9]) + guided("map2", "follow", [9])
    rows += guided("map3", "follow", [12])
    assert compute_claims(results_with(experiments=rows))["guidance_unseen_maps"]["held"] is False
    table3 = {"navigate": {"map1": 2, "map2": 6, "map3": 14}}
    from_table = compute_claims(results_with(table3=table3))["guidance_unseen_maps"]
    assert from_table["held"] is True


def test_guidance_decreases_compares_the_first_and_second_half_of_the_runs() -> None:
    rows = guided("map2", "navigate", [3, 1, 5, 9, 0, 0, 1])  # 9 then 1, the middle 9 left out
    rows += guided("map2", "navigate", [2, 0, 0, 0], seed=2)  # 2 then 0
    rows += guided("map3", "follow", [4, 0, 1, 1])  # 4 then 2
    claim = compute_claims(results_with(experiments=rows))["guidance_decreases"]
    assert claim["held"] is True
    # without task lengths every run counts as 1 m: 5 runs in each half
    assert "map2 navigate: 11 over 5 m then 1 over 5 m (2.20 then 0.20 per m)" in claim["ours"]
    rows += guided("map3", "navigate", [0, 1])  # 0 then 1: did not decrease
    assert compute_claims(results_with(experiments=rows))["guidance_decreases"]["held"] is False
    none = guided("map2", "navigate", [0, 0]) + guided("map1", "navigate", [5, 0])
    assert compute_claims(results_with(experiments=none))["guidance_decreases"]["held"] is None


def test_guidance_decreases_per_metre_of_task() -> None:
    """Tasks come in order of length: 4 requests on a 2 m task, then 8 on a 16 m task, is
    2 per metre falling to 0.5 per metre, a decrease, though the count doubled."""
    rows = [
        row(1, 0, "discrete", map="map2", guidance=4, manhattan_m=2.0),
        row(1, 1, "discrete", map="map2", guidance=8, manhattan_m=16.0),
    ]
    claim = compute_claims(results_with(experiments=rows))["guidance_decreases"]
    assert claim["held"] is True
    assert "4 over 2 m then 8 over 16 m (2.00 then 0.50 per m)" in claim["ours"]
    rows[1]["guidance"] = 40  # 2.5 per metre: more
    assert compute_claims(results_with(experiments=rows))["guidance_decreases"]["held"] is False


def test_the_flat_baseline_claim_compares_success_on_unseen_maps() -> None:
    rows = [row(1, i, "continuous", map="map2") for i in range(4)]
    rows += [row(1, i, "flat", map="map3", success=i == 0) for i in range(4)]
    rows += [row(1, i, "flat", map="map1") for i in range(4)]  # the training map: not counted
    claim = compute_claims(results_with(experiments=rows))["flat_baseline"]
    assert claim["held"] is True and claim["ours"] == "continuous 100% of 4 vs flat 25% of 4"
    rows = [r | {"success": True} for r in rows]
    assert compute_claims(results_with(experiments=rows))["flat_baseline"]["held"] is False
    assert compute_claims(results_with())["flat_baseline"]["held"] is None


def test_the_no_teacher_claim_wants_80_percent_and_few_unknown_steps_everywhere() -> None:
    rows = [
        row(
            1,
            i,
            "alone",
            map=m,
            task=t,
            unknown_fraction=0.05,
            learned_fraction=0.2,
            success=i != 0,
        )
        for m in ("map2", "map3")
        for t in ("navigate", "follow")
        for i in range(5)
    ]  # 4 of 5 everywhere: 80%
    claim = compute_claims(results_with(experiments=rows))["alone"]
    assert claim["held"] is True
    assert "map2 navigate 80% (5% of steps never met, 20% met only while learning)" in claim["ours"]
    rows[-1] = rows[-1] | {"success": False}  # map3 following: 3 of 5
    assert compute_claims(results_with(experiments=rows))["alone"]["held"] is False
    rows = [r | {"success": True, "unknown_fraction": 0.2} for r in rows]
    assert compute_claims(results_with(experiments=rows))["alone"]["held"] is False
    assert compute_claims(results_with())["alone"]["held"] is None


def test_the_hits_claim_is_the_mean_over_the_continuous_runs() -> None:
    rows = [row(1, i, "continuous", hits=h) for i, h in enumerate((0, 1, 0, 0))]
    rows += [row(1, 9, "discrete", hits=50)]  # not counted
    claim = compute_claims(results_with(experiments=rows))["hits"]
    assert claim["held"] is True and claim["ours"] == "0.25 hits per run over 4 runs"
    rows[0] = rows[0] | {"hits": 2}
    assert compute_claims(results_with(experiments=rows))["hits"]["held"] is False


def test_every_claim_has_its_fields() -> None:
    claims = compute_claims({})
    assert len(claims) == 13
    for claim in claims.values():
        assert set(claim) == {"claim", "paper", "ours", "held"}
        assert claim["held"] is None
