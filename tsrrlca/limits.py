"""Bounds on what a file may ask for, and error text of bounded length.

Every size, range and count that comes from a file (a map, a trace, a saved baseline) is checked
against one of these bounds before anything is allocated for it, and a value over a bound is
refused with a message naming the file, the field and the bound (``docs/reliability.md``). The
bounds are far above anything the project's robot, maps and recordings need, and far below what
would exhaust a machine's memory.

Messages quote the offending value with :func:`shown`, never with a bare ``repr``: a YAML alias
bomb or a deeply nested JSON header has a ``repr`` of gigabytes or no ``repr`` at all.
"""

from __future__ import annotations

import math
import reprlib
from typing import Any

# ------------------------------------------------------------------------------ files

#: Largest map file (bytes). The bundled maps are 3-8 kB.
MAX_MAP_BYTES = 1 << 20
#: Largest side of a map (m), and largest area (m^2): the planner samples the map at 5 cm.
MAX_MAP_SIDE = 200.0
MAX_MAP_AREA = 10_000.0
#: Most wall segments, obstacles, regions, doors, goals and starts in one map, and most
#: polygon vertices in all (the bundled maps: at most 60 segments and 30 regions).
MAX_MAP_SEGMENTS = 2_000
MAX_MAP_ELEMENTS = 500
MAX_MAP_VERTICES = 10_000
#: Deepest nesting of a map's YAML or a trace header's JSON.
MAX_NESTING = 50

#: Largest trace file (bytes), and largest header (bytes of JSON).
MAX_TRACE_BYTES = 512 << 20
MAX_HEADER_BYTES = 1 << 20
#: Most frames in one trace (at the 0.5 s control period: about 14 hours).
MAX_TRACE_FRAMES = 100_000
#: Most laser (or sonar) values in one trace: frames x beams (100 MB of float32).
MAX_TRACE_VALUES = 25_000_000
#: Most laser beams and most sonars a trace's sensor set-up may have.
MAX_LASER_BEAMS = 4_096
MAX_SONARS = 64
#: Largest laser or sonar max range a trace may declare (m); real lasers reach 30-80 m.
MAX_SENSOR_RANGE = 1_000.0
#: The paper's laser (a SICK LMS200 set to 8 m): perception reads a longer-reaching laser as
#: this one, a reading beyond it as no echo.
PERCEPTION_LASER_RANGE = 8.0
#: Accepted control periods (s).
CONTROL_PERIOD_RANGE = (0.01, 10.0)
#: Largest goal distance a frame may hold (m); no building is that large.
MAX_GOAL_DISTANCE = 10_000.0
#: Largest |bearing| and |turn| a frame may hold (rad): bearings lie in [-pi, pi).
MAX_BEARING = math.pi + 1e-6
#: Largest |speed| (m/s) and |turn| (rad per control period) of a frame's odometry.
MAX_ODOMETRY_SPEED = 10.0
MAX_ODOMETRY_TURN = 2.0 * math.pi

#: Largest saved flat baseline (bytes).
MAX_BASELINE_BYTES = 256 << 20

# ------------------------------------------------------------------------------ messages

#: Longest quoted value in a message (characters).
SHOWN_CHARACTERS = 80

_REPR = reprlib.Repr()
_REPR.maxlevel = 3
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 6
_REPR.maxstring = _REPR.maxother = SHOWN_CHARACTERS
_REPR.maxlong = 40


def shown(value: Any, limit: int = SHOWN_CHARACTERS) -> str:
    """``value`` as a message quotes it: its ``repr`` cut to at most ``limit`` characters, nested
    containers shown three levels deep and six items wide, huge integers by their digit count.
    Never expands shared references (YAML aliases) and never recurses without bound."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 128:
        text = f"an integer of about {int(value.bit_length() * math.log10(2)) + 1} digits"
    else:
        try:
            text = _REPR.repr(value)
        except (RecursionError, ValueError, TypeError, MemoryError):
            text = f"a {type(value).__name__}"
    if len(text) > limit:
        text = text[: max(limit - 3, 1)] + "..."
    return text


def clipped(text: str, limit: int = 300) -> str:
    """``text`` cut to at most ``limit`` characters (an ellipsis marks the cut)."""
    return text if len(text) <= limit else text[: max(limit - 3, 1)] + "..."


def nesting_depth(value: Any, limit: int = MAX_NESTING) -> int:
    """How deep ``value`` nests lists and dicts, counted up to ``limit + 1`` (no recursion; each
    shared container counted once, so a YAML alias bomb costs its size on disk)."""
    depth, level, seen = 0, [value], set()
    while level and depth <= limit:
        children = []
        for item in level:
            if isinstance(item, (list, tuple, dict)) and id(item) not in seen:
                seen.add(id(item))
                children.extend(item.values() if isinstance(item, dict) else item)
                if isinstance(item, dict):
                    children.extend(item.keys())
        if not children:
            break
        depth += 1
        level = children
    return depth
