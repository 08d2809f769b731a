"""Demonstrations: trace files, a human-like demonstrator, teleoperation and recording.

* :mod:`tsrrlca.traces.format` -- the trace file (``.npz`` with a JSON header), :class:`Trace`,
  :class:`Frame` and its ground truth ``frame.truth`` (evaluation only), atomic writing and
  validating reading.
* :mod:`tsrrlca.traces.planner` -- A*/Dijkstra on an inflated occupancy grid with a clearance
  cost, and path smoothing.
* :mod:`tsrrlca.traces.demonstrator` -- the stand-in for a person with a joystick, for
  navigation and following, and the automatic teacher :func:`teacher_command`.
* :mod:`tsrrlca.traces.recording` -- sets of training traces (``tsrrlca record``).
* :mod:`tsrrlca.traces.teleop` -- driving the robot yourself (``tsrrlca teleop``, pygame-ce).

Importing this package loads only the trace format (numpy); the demonstrator, the recorder and
teleoperation are imported from their modules when needed.
"""

from tsrrlca.traces.format import (
    TRACE_VERSION,
    Command,
    Frame,
    FrameTruth,
    Odometry,
    SensorSetup,
    Trace,
    TraceHeader,
    TraceRecorder,
    TraceTruth,
    read_header,
    read_trace,
    read_traces,
    trace_files,
    write_trace,
)

__all__ = [
    "TRACE_VERSION",
    "Command",
    "Frame",
    "FrameTruth",
    "Odometry",
    "SensorSetup",
    "Trace",
    "TraceHeader",
    "TraceRecorder",
    "TraceTruth",
    "read_header",
    "read_trace",
    "read_traces",
    "trace_files",
    "write_trace",
]
