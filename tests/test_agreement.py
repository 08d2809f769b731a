"""Offline agreement of a policy with a real driver: the measures on a made-up case computed by
hand, the r-action of a command as the Prolog predicates give it, and ``tsrrlca agree`` end to
end on the real CARMEN drive of ``tests/data/aces-drive.log``."""

from __future__ import annotations

import json
import math
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from tsrrlca.cli import main
from tsrrlca.control.agreement import (
    Agreement,
    FrameChoice,
    confusion_table,
    flat_choices,
    flat_features_of,
    raction_of_command,
    ractions_agree,
)
from tsrrlca.relational.rstate import RActionKey

DRIVE = Path(__file__).parent / "data" / "aces-drive.log"


def _a(go: str, turn: str) -> RActionKey:
    return RActionKey(go, turn)


def test_the_measures_of_a_made_up_drive():
    choices = [
        # one turn class apart: agrees, not exactly; 0.1 m/s and 0.1 rad per 0.5 s off
        FrameChoice("d", 0, _a("front", "nil"), 0.5, 0.0, _a("front", "slight-left"), "policy",
                    True, 0.4, 0.1),
        # three classes apart: same go only; 1.2 rad per 0.5 s off
        FrameChoice("d", 1, _a("front", "left"), 0.3, 0.9, _a("front", "slight-right"), "policy",
                    True, 0.3, -0.3),
        # another go: no agreement; 0.2 m/s off
        FrameChoice("d", 2, _a("nil", "right"), 0.0, -0.9, _a("back", "right"), "policy", True,
                    -0.2, -0.9),
        # an r-state never met, and nothing similar: no choice
        FrameChoice("d", 3, _a("front", "nil"), 0.5, 0.0, None, "none", False),
        # an r-state never met, acting as a similar one: the same r-action; 0.05 m/s off
        FrameChoice("d", 4, _a("nil", "slight-right"), 0.0, -0.2, _a("nil", "slight-right"),
                    "similar", False, 0.05, -0.2),
    ]  # fmt: skip
    result = Agreement.of("hand", choices, control_period=0.5)
    assert (result.frames, result.agree, result.exact, result.same_go) == (5, 2, 1, 3)
    assert (result.unknown, result.no_choice) == (2, 1)
    assert result.speed_mae == pytest.approx((0.1 + 0.0 + 0.2 + 0.05) / 4)
    # turn errors 0.1, 1.2, 0, 0 rad per 0.5 s: 0.2, 2.4, 0, 0 rad/s
    assert result.turn_rate_mae == pytest.approx(math.degrees((0.2 + 2.4) / 4))
    assert result.confusion == Counter(
        {
            ("(front, nil)", "(front, slight-left)"): 1,
            ("(front, left)", "(front, slight-right)"): 1,
            ("(nil, right)", "(back, right)"): 1,
            ("(front, nil)", "none"): 1,
            ("(nil, slight-right)", "(nil, slight-right)"): 1,
        }
    )
    document = result.to_json()
    assert document["agreement"] == pytest.approx(0.4)
    assert document["unknown_share"] == pytest.approx(0.4)
    table = confusion_table(result, "go").splitlines()
    assert table[1].split() == ["front", "2", "0", "0", "1"]  # front -> front twice, none once


@pytest.mark.parametrize(
    ("policy", "driver", "agree"),
    [
        (("front", "far-left"), ("front", "left"), True),
        (("front", "far-left"), ("front", "slight-left"), False),
        (("nil", "slight-right"), ("nil", "slight-left"), False),  # two classes: across nil
        (("nil", "nil"), ("nil", "slight-left"), True),
        (("back", "nil"), ("front", "nil"), False),
    ],
)
def test_within_one_turn_class(policy, driver, agree):
    assert ractions_agree(_a(*policy), _a(*driver)) is agree


def test_the_r_action_of_a_command_is_the_predicates():
    from tsrrlca.relational.prolog import bridge
    from tsrrlca.relational.rstate import FrameFacts
    from tsrrlca.sim.geometry import Pose
    from tsrrlca.vocabulary import Place

    prolog = bridge()
    for speed in (-0.5, -0.1, -0.09, 0.0, 0.1, 0.11, 0.7):
        for turn_deg in (-150.0, -135.0, -100.0, -45.0, -44.0, -5.0, 0.0, 5.1, 45.0, 134.9, 135.0):
            facts = FrameFacts((), Place.ROOM, Pose(0.0, 0.0, 0.0), (1.0, 0.0), speed, turn_deg)
            _rstate, raction = prolog.rstate_raction(facts)
            assert raction_of_command(speed, math.radians(turn_deg)) == raction.key, (
                speed,
                turn_deg,
            )


@pytest.fixture(scope="module")
def drive(tmp_path_factory):
    """The real drive imported, cloned into a learning run's DB, and a policy that takes in
    each r-state the r-action the driver took there most often."""
    from tsrrlca.learning.actions import demonstrated_order
    from tsrrlca.learning.policy import Policy, relational_representation, save_policy
    from tsrrlca.learning.qtable import QTable
    from tsrrlca.relational.prolog import bridge
    from tsrrlca.relational.trace_db import TraceDB

    root = tmp_path_factory.mktemp("agree")
    traces = root / "traces"
    assert main(["import-log", str(DRIVE), "-o", str(traces)]) == 0
    run = root / "run"
    assert main(["clone", str(traces), "-o", str(run / "db"), "--quiet"]) == 0
    prolog = bridge()
    qtable = QTable(-1.0)
    frames_of: dict = {}
    with TraceDB(run / "db", prolog) as db:
        for key in db.rstate_keys():
            counts = db.ractions(key)
            best = demonstrated_order(counts)[0]
            for action in counts:
                qtable.set(key, action, 1.0 if action == best else 0.0, 1)
            frames_of[key] = (counts[best], sum(counts.values()))
    policy = Policy(
        "tsrrlca", "navigate", qtable, representation=relational_representation(prolog.settings())
    )
    save_policy(policy, run / "policy.json")
    return traces, run, frames_of


def test_agree_with_the_drivers_own_choices(drive, capsys):
    traces, run, frames_of = drive
    capsys.readouterr()
    assert main(["agree", "--policy", str(run), "--traces", str(traces), "--json"]) == 0
    (result,) = json.loads(capsys.readouterr().out)
    assert result["frames"] == 6
    assert result["unknown_share"] == 0.0 and result["no_choice_share"] == 0.0
    # in each r-state the policy takes the driver's most frequent r-action there
    best = sum(n for n, _ in frames_of.values())
    assert result["exact_agreement"] == pytest.approx(best / 6)
    assert result["agreement"] >= result["exact_agreement"]
    picture = traces.parent / "agree.png"
    args = ["agree", "--policy", str(run), "--traces", str(traces), "--markdown"]
    assert main([*args, "-o", str(picture)]) == 0
    rows = capsys.readouterr().out.splitlines()
    assert rows[0].startswith("| policy | frames | agreement |")
    assert rows[2].split("|")[2].strip() == "6"
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_going_straight_ahead_is_the_yardstick(drive):
    from tsrrlca.control.agreement import straight_choices
    from tsrrlca.traces.format import read_traces

    traces, _run, _ = drive
    (trace,) = read_traces(traces)
    result = Agreement.of("straight", straight_choices([trace]), 0.5)
    pairs = zip(trace.odometry_speed, trace.odometry_turn, strict=True)
    drivers = [raction_of_command(s, t) for s, t in pairs]
    # the driver's go front with a turn of nil or slight agrees with (front, nil)
    assert result.agree == sum(
        a.go == "front" and a.turn in ("nil", "slight-left", "slight-right") for a in drivers
    )
    assert result.speed_mae == pytest.approx(np.mean(np.abs(trace.odometry_speed - 0.5)))


def test_the_flat_baseline_on_its_own_frames_agrees_exactly(drive):
    from tsrrlca.learning.flat_bc import FlatPolicy, frame_features
    from tsrrlca.sim.world import SimConfig
    from tsrrlca.traces.format import read_traces

    traces, _run, _ = drive
    (trace,) = read_traces(traces)
    features = np.array(
        [
            frame_features(
                *flat_features_of(trace, j, 0),
                float(trace.goal_distance[j]),
                float(trace.goal_bearing[j]),
            )
            for j in range(len(trace))
        ]
    )
    commands = np.stack([trace.odometry_speed, trace.odometry_turn], axis=1)
    flat = FlatPolicy.fit_samples(features, commands, 1, SimConfig())
    result = Agreement.of("flat", flat_choices([trace], flat), 0.5)
    assert (result.frames, result.agree, result.exact, result.no_choice) == (6, 6, 6, 0)
    assert result.unknown is None
    assert result.speed_mae == pytest.approx(0.0, abs=1e-9)
    assert result.turn_rate_mae == pytest.approx(0.0, abs=1e-6)
