"""Policy executors in the box room: guidance stored and known afterwards, the policy's choice,
the paper's executed values, the continuous action at a taught r-state worked out by hand,
similar r-states, recomputation, step limits, following, saved runs."""

from __future__ import annotations

import dataclasses
import math
import shutil

import numpy as np
import pytest

from tsrrlca.control.executor import (
    Decision,
    ExecutorOptions,
    PolicyExecutor,
    Recompute,
    RunResult,
    Source,
    demonstrator_run,
    load_run_json,
    save_run,
)
from tsrrlca.control.guidance import AutomaticTeacher, GuidanceRequest
from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.actions import ALL_RACTIONS
from tsrrlca.learning.episodes import Task
from tsrrlca.learning.policy import Policy
from tsrrlca.learning.qtable import QTable
from tsrrlca.pipeline import goal_in_robot_frame, observe
from tsrrlca.relational.prolog import bridge
from tsrrlca.relational.rstate import (
    Distance,
    Element,
    Go,
    Orientation,
    RAction,
    RState,
    Turn,
)
from tsrrlca.relational.trace_db import Register, TraceDB
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.world import World
from tsrrlca.traces.demonstrator import Demonstrator

NAVIGATE = Task("navigate", Pose(1.0, 1.0, 0.0), goal=(5.0, 3.0))
#: Every command a discrete step can send: the paper's speeds and turns.
PAPER_SPEEDS = {0.5, 0.0, -0.5}
PAPER_TURNS = {0.0, 45.0, -45.0, 90.0, -90.0, 135.0, -135.0}


def empty_policy(task: str = "navigate") -> Policy:
    return Policy("tsrrlca", task, QTable())


class RecordingTeacher:
    """The automatic teacher, remembering every answer."""

    name = "auto"

    def __init__(self, map_) -> None:
        self.inner = AutomaticTeacher(Demonstrator(map_), bridge())
        self.answers: list[tuple[GuidanceRequest, RAction | None]] = []

    def guide(self, request: GuidanceRequest) -> RAction | None:
        answer = self.inner.guide(request)
        self.answers.append((request, answer))
        return answer


class SilentTeacher:
    """A teacher that must not be asked."""

    name = "silent"

    def guide(self, request: GuidanceRequest) -> RAction | None:
        raise AssertionError(f"asked for guidance at step {request.step}")


@pytest.fixture(scope="module")
def taught_run(tmp_path_factory, box_map):
    """A trace DB taught from empty by one discrete run of NAVIGATE (closed), and that run."""
    path = tmp_path_factory.mktemp("taught") / "db"
    with TraceDB(path) as db:
        teacher = RecordingTeacher(box_map)
        executor = PolicyExecutor(box_map, empty_policy(), db, teacher=teacher)
        result = executor.run(NAVIGATE, np.random.default_rng(7))
    return path, result, teacher


@pytest.fixture
def taught(taught_run, tmp_path):
    """A copy of the taught DB, open (one DB per process: each test opens its own)."""
    path, result, teacher = taught_run
    copy = tmp_path / "taught-db"
    shutil.copytree(path, copy, ignore=shutil.ignore_patterns("lock"))
    with TraceDB(copy) as db:
        yield db, result, teacher


@pytest.fixture
def fresh_db(tmp_path):
    with TraceDB(tmp_path / "db") as db:
        yield db


def test_first_run_asks_once_per_new_rstate_and_stores_each_answer(taught) -> None:
    db, result, teacher = taught
    assert result.success
    asked = [g for g in result.guidance if g.action is not None]
    assert result.guidance_count == len(asked) == len(teacher.answers) == len(db)
    assert len({g.key for g in asked}) == len(asked)  # never twice for one r-state
    assert [g.frame for g in asked] == list(range(len(asked)))
    assert {g.trace for g in asked} == {"guidance-auto-navigate-box"}
    assert set(db.rstate_keys()) == {g.key for g in asked}


def test_taught_action_is_the_choice_afterwards(taught) -> None:
    _, result, _ = taught
    taught_action = {g.key: g.action for g in result.guidance}
    asked_steps = {g.step for g in result.guidance}
    for step, source in enumerate(result.sources):
        assert source in (Source.GUIDANCE, Source.TAUGHT)
        assert (source == Source.GUIDANCE) == (step in asked_steps)
        assert result.discrete[step] is not None
    keys_by_step = {g.step: g.key for g in result.guidance}
    for step, key in keys_by_step.items():
        assert result.discrete[step] == taught_action[key]


def test_a_later_run_knows_what_was_taught(taught, box_map) -> None:
    db, first, _ = taught
    executor = PolicyExecutor(box_map, empty_policy(), db, teacher=SilentTeacher())
    again = executor.run(NAVIGATE, np.random.default_rng(7))
    assert again.guidance_count == 0
    assert set(again.sources) == {Source.DEMONSTRATED}
    np.testing.assert_array_equal(again.poses, first.poses)
    assert again.discrete == first.discrete


def test_discrete_steps_execute_the_papers_values(taught) -> None:
    _, result, _ = taught
    for speed, turn in result.commands:
        assert speed in PAPER_SPEEDS
        assert round(math.degrees(turn), 9) in PAPER_TURNS
    assert np.all(result.registers_used == 0)


def test_the_policy_chooses_in_a_known_rstate(taught, box_map) -> None:
    db, first, _ = taught
    key = first.guidance[0].key
    other = next(a for a in ALL_RACTIONS if a != first.guidance[0].action)
    qtable = QTable()
    qtable.add(key, [first.guidance[0].action, other])
    qtable.set(key, other, 5.0)
    policy = Policy("tsrrlca", "navigate", qtable)
    executor = PolicyExecutor(box_map, policy, db, teacher=SilentTeacher())
    decisions: list[Decision] = []
    result = executor.run(
        NAVIGATE, np.random.default_rng(7), max_steps=1, on_step=lambda _, d: decisions.append(d)
    )
    assert decisions[0].source == Source.POLICY
    assert result.discrete[0] == other


def test_continuous_action_at_a_just_taught_rstate(fresh_db, box_map) -> None:
    # The taught register is this very frame: triangulation gives d = 0 and the Gaussian
    # weight exp(0) = 1; with the discrete action as a prior of weight w0 the command is
    # (w0 * discrete + 1 * taught) / (w0 + 1), the discrete r-action's executed values and the
    # teacher's own numbers.
    teacher = RecordingTeacher(box_map)
    executor = PolicyExecutor(
        box_map,
        empty_policy(),
        fresh_db,
        teacher=teacher,
        options=ExecutorOptions(continuous=True),
    )
    result = executor.run(NAVIGATE, np.random.default_rng(3), max_steps=12)
    _, answer = teacher.answers[0]
    assert answer is not None and result.sources[0] == Source.GUIDANCE
    assert result.registers_used[0] == 1
    speed, turn = result.commands[0]
    w0 = executor.options.lwr.prior_weight
    assert speed == pytest.approx((w0 * Go(answer.go).speed + answer.speed) / (w0 + 1))
    assert math.degrees(turn) == pytest.approx(
        (w0 * Turn(answer.turn).degrees + answer.turn_deg) / (w0 + 1)
    )
    assert np.all(np.abs(result.commands[:, 0]) <= 0.7 + 1e-12)
    assert np.all(np.abs(np.degrees(result.commands[:, 1])) <= 150.0 + 1e-9)


def test_recomputing_on_a_new_rstate_only_holds_the_command(taught, box_map) -> None:
    db, _, _ = taught
    keys: list = []
    executor = PolicyExecutor(
        box_map,
        empty_policy(),
        db,
        teacher=RecordingTeacher(box_map),
        options=ExecutorOptions(continuous=True, recompute=Recompute.RSTATE),
    )
    result = executor.run(
        NAVIGATE, np.random.default_rng(7), max_steps=25, on_step=lambda _, d: keys.append(d.key)
    )
    held = [k for k in range(1, len(keys)) if keys[k] == keys[k - 1] and result.known[k]]
    assert held, "the run should stay in one known r-state for at least two steps"
    for k in held:
        np.testing.assert_array_equal(result.commands[k], result.commands[k - 1])
    changed = [k for k in range(1, len(keys)) if keys[k] != keys[k - 1]]
    assert changed, "the run should meet more than one r-state"


def test_the_step_limit_ends_a_run_as_a_failure(taught, box_map) -> None:
    db, _, _ = taught
    executor = PolicyExecutor(box_map, empty_policy(), db, teacher=SilentTeacher())
    result = executor.run(NAVIGATE, np.random.default_rng(7), max_steps=2)
    assert not result.success
    assert result.steps == 2 and result.poses.shape == (3, 3)
    assert result.penalty.shape == (3,) and result.hits.shape == (2,)


def test_without_a_teacher_unknown_rstates_get_random_ractions(fresh_db, box_map) -> None:
    def run(seed: int) -> RunResult:
        executor = PolicyExecutor(box_map, empty_policy(), fresh_db)
        return executor.run(NAVIGATE, np.random.default_rng(seed), max_steps=10)

    a, b, c = run(5), run(5), run(6)
    assert set(a.sources) == {Source.UNKNOWN}
    assert a.guidance_count == 0 and len(fresh_db) == 0
    assert a.discrete == b.discrete
    np.testing.assert_array_equal(a.poses, b.poses)
    assert a.discrete != c.discrete


def first_frame_seen_with_a_door(db: TraceDB, map_) -> tuple[RState, RState, RAction]:
    """The r-state of NAVIGATE's first frame (seed 2), the same with a door added, and the
    r-action of the one register ``db`` is given: that door r-state turning left."""
    noise, _ = np.random.default_rng(2).spawn(2)
    world = World(map_, rng=noise)
    world.reset(NAVIGATE.start)
    distance, bearing = goal_in_robot_frame(NAVIGATE.start, NAVIGATE.goal)
    first = observe(bridge(), world.scan(), distance, bearing).rstate
    door = Element(Orientation.LEFT, Distance.NEAR, 90.0, 2.0)
    with_door = dataclasses.replace(first, doors=(door,))
    turn_left = RAction(Go.NIL, 0.05, Turn.LEFT, 60.0)
    db.add([Register(with_door, turn_left, "made", 0)])
    return first, with_door, turn_left


@pytest.mark.parametrize("continuous", [False, True])
def test_similar_rstates_answer_before_the_teacher(fresh_db, box_map, continuous: bool) -> None:
    # The DB holds one register: the robot's first frame with a door added, i.e. another
    # r-state (doors are in the key) with the same place and goal and every other
    # description shared. Met first, the robot's own r-state is unknown and the similar one
    # answers with its demonstrated r-action; nobody is asked. Continuous, the regression
    # runs over the similar r-state's register, which is this very frame seen with a door:
    # d = 0, weight 1, so the command is (w0 * (0, 90) + (0.05, 60)) / (w0 + 1).
    first, with_door, turn_left = first_frame_seen_with_a_door(fresh_db, box_map)
    decisions: list[Decision] = []
    executor = PolicyExecutor(
        box_map,
        empty_policy(),
        fresh_db,
        teacher=RecordingTeacher(box_map),
        options=ExecutorOptions(continuous=continuous, similar=True, min_shared=1),
    )
    result = executor.run(
        NAVIGATE, np.random.default_rng(2), max_steps=1, on_step=lambda _, d: decisions.append(d)
    )
    (decision,) = decisions
    assert decision.source == Source.SIMILAR
    assert decision.key == with_door.key != first.key
    assert decision.action == turn_left.key
    assert decision.shared == len(first.description.walls + first.description.corners) + len(
        first.obstacles
    )
    assert result.guidance_count == 0 and result.similar_steps == 1
    assert result.discrete[0] == turn_left.key
    assert result.shared.tolist() == [decision.shared]
    speed, turn = result.commands[0]
    if continuous:
        w0 = executor.options.lwr.prior_weight
        assert result.registers_used[0] == 1
        assert speed == pytest.approx(0.05 / (w0 + 1))
        assert math.degrees(turn) == pytest.approx((w0 * 90.0 + 60.0) / (w0 + 1))
    else:
        assert (speed, math.degrees(turn)) == (0.0, 90.0)


@pytest.mark.parametrize("continuous", [False, True])
@pytest.mark.parametrize("learned", [True, False])
def test_rstates_met_while_learning_act_on_their_own_q_values(
    fresh_db, box_map, continuous: bool, learned: bool
) -> None:
    # The DB holds one register, of the first frame seen with a door (another r-state); the
    # policy's Q-table holds the robot's own first r-state (met while learning, offered the
    # similar r-state's r-actions) with going forward best. With ``learned`` the robot takes
    # the policy's choice there and the step counts as met; the regression runs over the
    # similar r-state's register. Without it the r-state is unknown and the similar one
    # answers with its demonstrated r-action.
    first, with_door, turn_left = first_frame_seen_with_a_door(fresh_db, box_map)
    forward = next(a for a in ALL_RACTIONS if a.go == "front" and a.turn == "nil")
    qtable = QTable()
    qtable.add(first.key, [turn_left.key, forward])
    qtable.set(first.key, forward, 3.0)
    decisions: list[Decision] = []
    executor = PolicyExecutor(
        box_map,
        Policy("tsrrlca", "navigate", qtable),
        fresh_db,
        teacher=SilentTeacher(),
        options=ExecutorOptions(continuous=continuous, similar=True, learned=learned),
    )
    result = executor.run(
        NAVIGATE, np.random.default_rng(2), max_steps=1, on_step=lambda _, d: decisions.append(d)
    )
    (decision,) = decisions
    # acted as: the similar r-state, or (learned, discrete: no registers needed) its own
    assert decision.key == (first.key if learned and not continuous else with_door.key)
    if learned:
        assert (decision.source, decision.action) == (Source.LEARNED, forward)
        assert result.known.tolist() == [True] and result.learned_steps == 1
        assert result.summary()["learned_steps"] == 1
    else:
        assert (decision.source, decision.action) == (Source.SIMILAR, turn_left.key)
        assert result.known.tolist() == [False] and result.learned_steps == 0
    if continuous:
        assert result.registers_used[0] == (0 if learned else 1)  # same-r-action registers


def test_following_records_the_target(fresh_db, box_map) -> None:
    path = np.array([[2.4, 2.0], [3.0, 2.0], [3.6, 2.0], [4.2, 2.0]])
    task = Task("follow", Pose(1.0, 2.0, 0.0), target_path=path, target_speed=0.3)
    executor = PolicyExecutor(
        box_map, empty_policy("follow"), fresh_db, teacher=RecordingTeacher(box_map)
    )
    result = executor.run(task, np.random.default_rng(4))
    assert result.target is not None and result.target.shape == (result.steps + 1, 2)
    np.testing.assert_allclose(result.target[0], path[0])
    follow = result.summary()["following"]
    assert 0.0 <= follow["in_band_fraction"] <= 1.0
    if result.success:
        gap = np.hypot(*(result.target[-1] - result.poses[-1, :2])) - 0.5
        assert gap <= 0.5 + 1e-9
        np.testing.assert_allclose(result.target[-1], path[-1], atol=1e-6)
    assert result.success  # the teacher drives wherever the DB knows nothing


def test_the_demonstrator_as_reference(box_map) -> None:
    result = demonstrator_run(box_map, NAVIGATE, np.random.default_rng(7))
    assert result.success and result.mode == "demonstrator"
    np.testing.assert_allclose(result.poses[0], [1.0, 1.0, 0.0])
    assert result.metrics.path_length_m >= math.hypot(4.0, 2.0) - 0.5


def test_a_saved_run_reads_back(taught, tmp_path) -> None:
    _, result, _ = taught
    path = save_run(result, tmp_path / "runs" / "nav.json")
    data = load_run_json(path)
    assert data["summary"] == result.summary()
    assert len(data["steps"]["pose"]) == result.steps + 1
    assert len(data["steps"]["penalty"]) == result.steps + 1
    assert data["steps"]["source"] == list(result.sources)
    assert data["guidance"][0]["register"] == ["guidance-auto-navigate-box", 0]
    assert [p.name for p in path.parent.iterdir()] == ["nav.json"]  # nothing half-written


def test_bad_policies_and_tasks_are_refused(fresh_db, box_map) -> None:
    with pytest.raises(TsrrlcaError, match="grid-cell"):
        PolicyExecutor(box_map, Policy("rl", "navigate", QTable()), fresh_db)
    executor = PolicyExecutor(box_map, empty_policy("follow"), fresh_db)
    with pytest.raises(TsrrlcaError, match="learned for 'follow'"):
        executor.run(NAVIGATE, np.random.default_rng(0))


class SpinTeacher:
    """Teaches turning on the spot, (nil, left), wherever it is asked."""

    name = "spin"

    def guide(self, request: GuidanceRequest) -> RAction | None:
        from tsrrlca.control.guidance import executed_raction
        from tsrrlca.relational.rstate import RActionKey

        return executed_raction(RActionKey("nil", "left"))


def test_a_run_that_spins_on_the_spot_asks_when_stuck(fresh_db, box_map) -> None:
    from tsrrlca.control.stuck import StuckRule

    # Every r-state met while spinning at the start is known, with (nil, left) only.
    spinner = PolicyExecutor(box_map, empty_policy(), fresh_db, teacher=SpinTeacher())
    spun = spinner.run(NAVIGATE, np.random.default_rng(3), max_steps=16)
    assert not spun.success and spun.guidance_count >= 1
    assert np.ptp(spun.poses[:, 0]) < 1e-6  # it never moved
    known = len(fresh_db)

    def run(stuck: StuckRule | None) -> RunResult:
        teacher = RecordingTeacher(box_map)
        executor = PolicyExecutor(
            box_map,
            empty_policy(),
            fresh_db,
            teacher=teacher,
            options=ExecutorOptions(stuck=stuck),
        )
        return executor.run(NAVIGATE, np.random.default_rng(3), max_steps=40)

    alone = run(None)  # the paper's rule: nobody is asked in a known r-state
    assert alone.guidance_count == 0 and not alone.success
    assert np.ptp(alone.poses[:, 0]) < 1e-6

    rule = StuckRule(window=12, stretch=4)
    helped = run(rule)
    stuck = [g for g in helped.guidance if g.reason == "stuck"]
    assert helped.stuck_count >= 1 and stuck[0].step == rule.window
    # a stretch is one request: its first step asks, the next three continue
    assert [g.continued for g in stuck[:4]] == [False, True, True, True]
    assert helped.guidance_count == helped.stuck_count + sum(
        1 for g in helped.guidance if g.reason == "unknown" and g.action is not None
    )
    assert len(fresh_db) == known + helped.taught_count  # every taught step is stored
    assert np.ptp(helped.poses[:, 0]) > 0.3  # the teacher drove it off the spot
    assert helped.summary()["stuck"] == helped.stuck_count


class EveryState(QTable):
    """A Q-table that holds every r-state: each counts as met while learning."""

    def __contains__(self, state: object) -> bool:
        return True


@dataclasses.dataclass
class ScriptedPolicy(Policy):
    """A policy whose greedy r-actions are a script, one per decision, then its last one."""

    script: list = dataclasses.field(default_factory=list)
    calls: int = 0

    def choose(self, state):
        action = self.script[min(self.calls, len(self.script) - 1)]
        self.calls += 1
        return action


LEFT_ON_THE_SPOT = next(a for a in ALL_RACTIONS if a.go == "nil" and a.turn == "left")
RIGHT_ON_THE_SPOT = next(a for a in ALL_RACTIONS if a.go == "nil" and a.turn == "right")


def test_held_turn_keeps_a_turn_on_the_spot_against_turning_back() -> None:
    from tsrrlca.control.executor import held_turn, turn_on_the_spot

    assert [turn_on_the_spot(a) for a in (LEFT_ON_THE_SPOT, RIGHT_ON_THE_SPOT)] == [1, -1]
    assert all(turn_on_the_spot(a) == 0 for a in ALL_RACTIONS if a.go != "nil" or a.turn == "nil")
    left = Decision(LEFT_ON_THE_SPOT, Source.POLICY, ("a",))
    right = Decision(RIGHT_ON_THE_SPOT, Source.SIMILAR, ("b",), shared=3)
    kept = held_turn(left, right)
    assert kept == Decision(LEFT_ON_THE_SPOT, Source.HELD, ("b",), shared=3)
    assert held_turn(None, right) is None
    assert held_turn(left, left) is None  # the same way: nothing to keep
    forward = next(a for a in ALL_RACTIONS if a.go == "front" and a.turn == "nil")
    assert held_turn(left, Decision(forward, Source.POLICY, ("b",))) is None
    assert held_turn(Decision(forward, Source.POLICY, ("a",)), right) is None
    for obeyed in (Source.GUIDANCE, Source.TAUGHT):  # the teacher's word stands
        assert held_turn(left, dataclasses.replace(right, source=obeyed)) is None


@pytest.mark.parametrize("hold", [0, 3])
def test_a_policy_that_turns_back_on_the_spot_keeps_turning_when_told(
    fresh_db, box_map, hold: int
) -> None:
    # The policy turns left on the spot once, then asks to turn right at every step. Held
    # for up to ``hold`` steps, the left turn goes on (90 degrees a step), then the policy's
    # right turn is taken and, being the same way as the next ones, stands.
    policy = ScriptedPolicy(
        "tsrrlca", "navigate", EveryState(), script=[LEFT_ON_THE_SPOT, RIGHT_ON_THE_SPOT]
    )
    executor = PolicyExecutor(
        box_map, policy, fresh_db, options=ExecutorOptions(learned=True, hold_turn=hold)
    )
    result = executor.run(NAVIGATE, np.random.default_rng(4), max_steps=7)
    turns = np.degrees(result.commands[:, 1])
    if hold == 0:
        assert result.sources == ["learned"] * 7
        assert turns.tolist() == [90.0] + [-90.0] * 6
    else:
        assert result.sources == [
            "learned",
            "held",
            "held",
            "held",
            "learned",
            "learned",
            "learned",
        ]
        assert turns.tolist() == [90.0] * 4 + [-90.0] * 3
    assert result.held_steps == result.summary()["held_steps"] == (3 if hold else 0)
    assert np.ptp(result.poses[:, 0]) < 1e-6  # on the spot throughout
    with pytest.raises(ValueError, match="hold_turn"):
        ExecutorOptions(hold_turn=-1)


def test_a_goal_behind_a_wall_gets_the_steps_of_its_route() -> None:
    """The step limit of navigation: 3x the steps of the longer of the Manhattan distance and
    the planned route, plus 40. In the planner tests' two rooms, (4, 0.8) to (8, 0.8) is 4 m
    Manhattan but the route climbs to the doors at y = 3: at least 2 * hypot(1, 2.2) + 2 =
    6.83 m. Across one open room the route is the diagonal, shorter than Manhattan."""
    from test_planner import two_rooms

    from tsrrlca.control.executor import run_step_limit
    from tsrrlca.traces.planner import Planner

    planner = Planner(two_rooms())
    options = ExecutorOptions()
    behind = Task("navigate", Pose(4.0, 0.8, 0.0), goal=(8.0, 0.8))
    manhattan = math.ceil(3 * 4.0 / 0.25) + 40
    assert run_step_limit(behind, options) == manhattan
    shortest = 2 * math.hypot(1.0, 2.2) + 2.0
    limit = run_step_limit(behind, options, planner=planner)
    steps = [math.ceil(3 * length / 0.25) + 40 for length in (shortest, 1.15 * shortest)]
    assert steps[0] <= limit <= steps[1]
    across = Task("navigate", Pose(1.0, 1.0, 0.0), goal=(4.0, 4.0))
    assert run_step_limit(across, options, planner=planner) == math.ceil(3 * 6.0 / 0.25) + 40
    follow = Task("follow", Pose(1.0, 1.0, 0.0), target_path=np.array([[2.0, 1.0], [4.0, 1.0]]))
    assert run_step_limit(follow, options, planner=planner) == run_step_limit(follow, options)
