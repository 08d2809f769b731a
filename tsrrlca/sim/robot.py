"""The differential-drive robot in the physics space: a disc driven by a kinematic control body.

The technique is the one of pymunk's top-down ``tank`` example. The robot is a dynamic disc; a
kinematic *control body* is tied to it by a :class:`pymunk.PivotJoint` (linear velocity) and a
:class:`pymunk.GearJoint` (angular velocity), both with ``max_bias = 0`` so that they act on
velocities only, and with finite ``max_force`` so that a contact, which the solver treats as
unbreakable, always wins over the drive. Before every physics substep the control body is given the
commanded velocity along the robot's heading; the joints pull the robot towards it, the contacts
keep it out of walls. The disc shape makes rotation collision-free, so turning is never blocked.

Chipmunk integrates positions with the velocity solved at the end of the previous substep. So that
a command takes effect from the first substep of its control period, :meth:`Robot.command` sets the
robot's velocity directly when it touches nothing; while it is in contact the new velocity arrives
through the joints one substep later, which keeps the disc from being pushed into a wall. The
joints are made afresh for every period, so that no push the solver remembers outlives the
command that caused it.

Units: metres, seconds, radians, kilograms.
"""

from __future__ import annotations

import math

import pymunk

from tsrrlca.sim.geometry import Pose, wrap_angle


class Robot:
    """The simulated robot's body, shape and drive in one pymunk space.

    Args:
        space: the space to add the bodies, the shape and the joints to.
        pose: the starting pose (map frame).
        radius: the disc's radius (m).
        mass: the disc's mass (kg).
        max_force: the drive's largest force (N), i.e. the pivot joint's ``max_force``.
        max_torque: the drive's largest torque (N m), i.e. the gear joint's ``max_force``.
    """

    def __init__(
        self,
        space: pymunk.Space,
        pose: Pose,
        *,
        radius: float,
        mass: float,
        max_force: float,
        max_torque: float,
    ) -> None:
        self.body = pymunk.Body(mass, pymunk.moment_for_circle(mass, 0.0, radius))
        self.body.position = (pose.x, pose.y)
        self.body.angle = pose.theta
        self.shape = pymunk.Circle(self.body, radius)
        self.shape.friction = 0.0
        self.control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.control.position = (pose.x, pose.y)
        self.control.angle = pose.theta
        space.add(self.body, self.shape, self.control)
        self._space = space
        self._max_force, self._max_torque = max_force, max_torque
        self._joints = self._attach_drive()
        self._speed = 0.0
        self._omega = 0.0

    def _attach_drive(self) -> tuple[pymunk.PivotJoint, pymunk.GearJoint]:
        """New velocity-only pivot and gear joints between the control body and the robot."""
        pivot = pymunk.PivotJoint(self.control, self.body, (0.0, 0.0), (0.0, 0.0))
        pivot.max_bias = 0.0
        pivot.max_force = self._max_force
        gear = pymunk.GearJoint(self.control, self.body, 0.0, 1.0)
        gear.max_bias = 0.0
        gear.max_force = self._max_torque
        self._space.add(pivot, gear)
        return pivot, gear

    @property
    def pose(self) -> Pose:
        """The robot's pose in the map frame, heading wrapped to [-pi, pi)."""
        x, y = self.body.position
        return Pose(x, y, wrap_angle(self.body.angle))

    @property
    def angle(self) -> float:
        """The body's heading (rad), not wrapped: differences give the turn made."""
        return self.body.angle

    @property
    def position(self) -> tuple[float, float]:
        x, y = self.body.position
        return (x, y)

    def touching(self) -> bool:
        """True if the disc is in contact with anything (any arbiter with contact points)."""
        found: list[bool] = []
        self.body.each_arbiter(
            lambda arbiter: found.append(len(arbiter.contact_point_set.points) > 0)
        )
        return any(found)

    def command(self, speed: float, omega: float, substep: float) -> None:
        """Start a control period: forward ``speed`` (m/s) and turn rate ``omega`` (rad/s).

        The caller has already applied the robot's limits. ``substep`` is the physics step (s).
        """
        self._speed, self._omega = speed, omega
        # Fresh joints: the solver warm-starts a joint with its last impulse, and against a wall
        # a drive that pushed at full force would otherwise keep pushing under a new command.
        self._space.remove(*self._joints)
        self._joints = self._attach_drive()
        self.body.angular_velocity = omega
        self.control.angular_velocity = omega
        # With velocity-only joints anchored at the centres the control body's position does
        # not matter; keeping it on the robot keeps the numbers small.
        self.control.position = self.body.position
        if not self.touching():
            heading = self.body.angle + 0.5 * omega * substep
            self.body.velocity = (speed * math.cos(heading), speed * math.sin(heading))

    def drive(self, substep: float, angle: float) -> None:
        """Set the control body before a physics substep of ``substep`` seconds, the robot's
        heading being ``angle`` (rad, unwrapped: :attr:`angle`).

        The velocity solved in this substep moves the robot during the next one, so the control
        body points along the heading at the middle of that next substep (a midpoint rule: the
        path of a constant command is the unicycle arc to within ``O(substep**2)``).
        """
        heading = angle + 1.5 * self._omega * substep
        self.control.velocity = (self._speed * math.cos(heading), self._speed * math.sin(heading))
