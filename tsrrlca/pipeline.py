"""One frame through the paper's pipeline: scan -> natural landmarks and place -> r-state, r-action.

Every part of the method sees a frame the same way, whether it comes from a recorded trace
(behavioural cloning), the simulator (rQ-learning, running a policy) or a person at the keyboard:

* the robot's readings (:class:`~tsrrlca.sim.sensors.Scan`),
* the goal as the robot perceives it — distance (m) and bearing (rad, robot frame) — which is what
  a localised robot knows (the paper computes it from [14]'s global localisation) and what a trace
  stores, never the simulator's true pose,
* the odometer over the control step taken from that frame (speed m/s, heading change rad).

The r-state predicates are evaluated with the robot at the origin of its own frame and the goal
at its perceived position, so ``goal_position`` and ``goal_reached`` depend only on what the robot
perceives.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

from tsrrlca.perception import Percept, PlaceClassifier, perceive
from tsrrlca.perception.percept import Analysis
from tsrrlca.relational.prolog import PrologBridge
from tsrrlca.relational.rstate import FrameFacts, RAction, RState
from tsrrlca.sim.geometry import Pose, wrap_angle
from tsrrlca.sim.sensors import Scan

#: The robot at the origin of its own frame.
ROBOT_ORIGIN = Pose(0.0, 0.0, 0.0)


@dataclass(frozen=True, slots=True)
class Observation:
    """One frame after the pipeline: what was perceived and the relational description."""

    percept: Percept
    facts: FrameFacts
    rstate: RState
    raction: RAction


def goal_in_robot_frame(robot: Pose, goal: tuple[float, float]) -> tuple[float, float]:
    """Distance (m) and bearing (rad, robot frame, CCW positive) from ``robot`` to ``goal``."""
    dx, dy = goal[0] - robot.x, goal[1] - robot.y
    return math.hypot(dx, dy), float(wrap_angle(math.atan2(dy, dx) - robot.theta))


def frame_facts(
    percept: Percept,
    goal_distance: float,
    goal_bearing: float,
    speed: float = 0.0,
    turn: float = 0.0,
) -> FrameFacts:
    """The facts the r-state predicates read: landmarks, place, the perceived goal, odometry.

    Args:
        percept: landmarks and place of the frame.
        goal_distance, goal_bearing: the goal as perceived (m, rad in the robot frame).
        speed, turn: the odometer over the step from this frame (m/s, rad).
    """
    goal = (goal_distance * math.cos(goal_bearing), goal_distance * math.sin(goal_bearing))
    return FrameFacts.from_odometer(
        percept.landmarks, percept.place, ROBOT_ORIGIN, goal, speed, turn, percept.wall_ends()
    )


def observe(
    bridge: PrologBridge,
    scan: Scan,
    goal_distance: float,
    goal_bearing: float,
    speed: float = 0.0,
    turn: float = 0.0,
    *,
    classifier: PlaceClassifier | None = None,
) -> Observation:
    """Run one frame through perception and the Prolog predicates (one bridge call)."""
    percept = perceive(scan, classifier=classifier)
    facts = frame_facts(percept, goal_distance, goal_bearing, speed, turn)
    rstate, raction = bridge.rstate_raction(facts)
    return Observation(percept, facts, rstate, raction)


def rstate_door_reader(bridge: PrologBridge) -> Callable[[Analysis], list[tuple[float, float]]]:
    """What ``eval-perception`` measures as a frame's doors by default
    (:func:`tsrrlca.perception.evaluation.evaluate_map`, ``door_source="prolog"``): a reader of
    the ``(distance m, angle deg)`` of the doors of the frame's r-state (robot frame).

    The frame's facts are built as :func:`frame_facts` builds them, with the wall segments
    perception fitted (their end points, m); the goal plays no part in the doors.
    """

    def doors(analysis: Analysis) -> list[tuple[float, float]]:
        facts = frame_facts(analysis.percept, goal_distance=0.0, goal_bearing=0.0)
        wall_segments = tuple(
            (float(s.start[0]), float(s.start[1]), float(s.end[0]), float(s.end[1]))
            for s in analysis.segments
        )
        rstate = bridge.rstate(dataclasses.replace(facts, wall_segments=wall_segments))
        return [(door.distance_m, door.angle_deg) for door in rstate.doors]

    return doors
