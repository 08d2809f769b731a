"""Teachers and the storing of taught pairs: the demonstrator's answers in the box room worked
out from its nominal style, the terminal prompt, frame numbering, and a process killed right
after a pair was stored."""

from __future__ import annotations

import io
import json
import math
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from tsrrlca.control.guidance import (
    AutomaticTeacher,
    GuidanceAbortedError,
    GuidanceRequest,
    GuidanceStore,
    PromptTeacher,
    executed_raction,
    guidance_trace,
)
from tsrrlca.learning.actions import ALL_RACTIONS
from tsrrlca.learning.episodes import Task
from tsrrlca.pipeline import goal_in_robot_frame, observe
from tsrrlca.relational.prolog import bridge
from tsrrlca.relational.rstate import Go, RActionKey, Turn
from tsrrlca.relational.trace_db import TraceDB
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.world import World
from tsrrlca.traces.demonstrator import Demonstrator

TESTS = Path(__file__).parent


@pytest.fixture(autouse=True)
def no_db_left_open():
    yield
    bridge().query_once("trace_db:trace_db_close")


def request_at(map_, pose: Pose, goal: tuple[float, float]) -> GuidanceRequest:
    """The guidance request of a navigation robot standing at ``pose`` (noise-free scan)."""
    world = World(map_, rng=np.random.default_rng(0))
    world.reset(pose)
    scan = world.scan()
    distance, bearing = goal_in_robot_frame(pose, goal)
    obs = observe(bridge(), scan, distance, bearing)
    return GuidanceRequest(
        obs.rstate, obs.percept, Task("navigate", pose, goal=goal), pose, distance, bearing
    )


# ------------------------------------------------------------------------------ the demonstrator


def test_teacher_drives_ahead_towards_a_goal_ahead(box_map) -> None:
    # Goal straight ahead: the nominal driver (accel 0.5 m/s^2) starts from rest at
    # 0.5 * 0.5 = 0.25 m/s and does not turn.
    teacher = AutomaticTeacher(Demonstrator(box_map), bridge())
    raction = teacher.guide(request_at(box_map, Pose(1.0, 2.0, 0.0), (5.0, 2.0)))
    assert raction is not None
    assert raction.key == RActionKey("front", "nil")
    assert raction.speed == pytest.approx(0.25, abs=0.01)


def test_teacher_turns_on_the_spot_towards_a_goal_behind(box_map) -> None:
    # Goal 170 degrees to the right: far beyond the nominal 60 degree turn-in-place
    # threshold, so it stands and turns as fast as it turns (90 deg/s, 45 deg per step).
    teacher = AutomaticTeacher(Demonstrator(box_map), bridge())
    raction = teacher.guide(request_at(box_map, Pose(3.0, 2.0, math.radians(170.0)), (5.5, 2.0)))
    assert raction is not None
    assert raction.key == RActionKey("nil", "right")
    assert raction.turn_deg == pytest.approx(-45.0, abs=0.5)


# ------------------------------------------------------------------------------ the prompt


def ask(answers: str, box_map) -> tuple[object, str]:
    out = io.StringIO()
    teacher = PromptTeacher(io.StringIO(answers), out, attempts=3)
    result = teacher.guide(request_at(box_map, Pose(1.0, 2.0, 0.0), (5.0, 2.0)))
    return result, out.getvalue()


def test_prompt_offers_the_eight_ractions(box_map) -> None:
    result, shown = ask("3\n", box_map)
    assert result == executed_raction(RActionKey("nil", "slight-right"))
    assert result.turn_deg == -45.0 and result.speed == 0.0
    for name in ("front", "back", "slight-right", "right", "far-right", "slight-left", "left"):
        assert name in shown
    assert "far-left" in shown and "place(" in shown  # the r-state is shown


def test_prompt_takes_names_and_asks_again(box_map) -> None:
    result, shown = ask("sideways\nfar-left\n", box_map)
    assert result.key == RActionKey("nil", "far-left")
    assert result.turn_deg == 135.0
    assert "'sideways' is not an r-action" in shown


def test_prompt_gives_up_after_bad_answers(box_map) -> None:
    result, _ = ask("9\n0\nx\n", box_map)
    assert result is None


@pytest.mark.parametrize("answers", ["q\n", ""])
def test_prompt_stops_on_q_or_end_of_input(box_map, answers: str) -> None:
    with pytest.raises(GuidanceAbortedError):
        ask(answers, box_map)


def test_executed_values_are_the_papers() -> None:
    executed = {a: (executed_raction(a).speed, executed_raction(a).turn_deg) for a in ALL_RACTIONS}
    assert sorted(executed.values()) == sorted(
        [(0.5, 0.0), (-0.5, 0.0), (0.0, -45.0), (0.0, -90.0), (0.0, -135.0), (0.0, 45.0),
         (0.0, 90.0), (0.0, 135.0)]
    )  # fmt: skip
    assert Go("front").speed == 0.5 and Turn("far-right").degrees == -135.0


# ------------------------------------------------------------------------------ storing


def test_store_numbers_frames_on_from_the_db(tmp_path, box_map) -> None:
    request = request_at(box_map, Pose(1.0, 2.0, 0.0), (5.0, 2.0))
    raction = executed_raction(RActionKey("front", "nil"))
    trace = guidance_trace("auto", "navigate", "box")
    assert trace == "guidance-auto-navigate-box"
    with TraceDB(tmp_path / "db") as db:
        store = GuidanceStore(db, trace, bridge())
        assert store.next_frame == 0
        assert [store.add(request.rstate, raction).frame for _ in range(2)] == [0, 1]
    with TraceDB(tmp_path / "db") as db:
        assert GuidanceStore(db, trace, bridge()).next_frame == 2
        assert GuidanceStore(db, "guidance-prompt-navigate-box", bridge()).next_frame == 0
        registers = db.registers(request.rstate.key)
        assert [(r.trace, r.frame, r.raction.key) for r in registers] == [
            (trace, 0, raction.key),
            (trace, 1, raction.key),
        ]


KILLED_RUN = textwrap.dedent(
    """
    import json, os, signal, sys
    import numpy as np
    sys.path.insert(0, sys.argv[1])
    from conftest import build_box_map
    from tsrrlca.control import guidance
    from tsrrlca.control.executor import PolicyExecutor
    from tsrrlca.learning.episodes import Task
    from tsrrlca.learning.policy import Policy
    from tsrrlca.learning.qtable import QTable
    from tsrrlca.relational.prolog import bridge
    from tsrrlca.relational.trace_db import TraceDB
    from tsrrlca.sim.geometry import Pose
    from tsrrlca.traces.demonstrator import Demonstrator

    stored = guidance.GuidanceStore.add

    def add_then_die(self, rstate, raction):
        register = stored(self, rstate, raction)
        print(json.dumps([rstate.key.place, list(map(list, rstate.key.doors)),
                          list(rstate.key.goal_position), register.trace, register.frame]),
              flush=True)
        os.kill(os.getpid(), signal.SIGKILL)

    guidance.GuidanceStore.add = add_then_die
    box = build_box_map()
    db = TraceDB(sys.argv[2])
    teacher = guidance.AutomaticTeacher(Demonstrator(box), bridge())
    executor = PolicyExecutor(box, Policy("tsrrlca", "navigate", QTable()), db, teacher=teacher)
    executor.run(Task("navigate", Pose(1.0, 2.0, 0.0), goal=(5.0, 2.0)),
                 np.random.default_rng(1))
    """
)


def test_a_pair_survives_a_kill_right_after_it_was_stored(tmp_path) -> None:
    db_dir = tmp_path / "db"
    done = subprocess.run(
        [sys.executable, "-c", KILLED_RUN, str(TESTS), str(db_dir)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == -signal.SIGKILL, done.stderr
    place, doors, goal, trace, frame = json.loads(done.stdout.strip().splitlines()[-1])
    with TraceDB(db_dir) as db:
        assert db.recovered_bytes == 0  # the journal line was complete
        assert len(db) == 1
        (key,) = db.rstate_keys()
        assert (key.place, [list(d) for d in key.doors], list(key.goal_position)) == (
            place,
            doors,
            goal,
        )
        (register,) = db.registers(key)
        assert (
            (register.trace, register.frame)
            == (trace, frame)
            == (
                "guidance-auto-navigate-box",
                0,
            )
        )
