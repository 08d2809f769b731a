"""Stage 2 per decision: triangulate a DB's registers and compute the continuous action.

Rows (fastest block of repeated calls, microseconds per decision):

- ``continuous_action`` with a prepared :class:`RegisterSet` of 10, 100 and 1,000 registers
  (what an executor that keeps one set per r-state pays at each decision), default options;
- the same from a plain list of registers (the set is built inside the call);
- the prepared case with the paper's options (equations 1-4, all registers, the sum);
- one simulated scan (laser + sonars, Map 1) timed in the same run, and the prepared default
  decision at 10 and 1,000 registers as a ratio to it (the goals: 0.05 ms and 0.15 ms, about
  0.25 and 0.7 of an unloaded scan's 0.21 ms).

The registers are synthetic but shaped like Map 1's r-states: 1 door, 3 corners, 5 walls and
4 sonar obstacles each, seen from robots within 2 m of the deciding robot, a third of them with
one corner described differently (so correspondence is partial), half with the chosen r-action.
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np
from timing import best_seconds

from tsrrlca.control.lwr import LWROptions, RegisterSet, continuous_action
from tsrrlca.relational.rstate import (
    Distance,
    Element,
    Go,
    Orientation,
    RAction,
    RActionKey,
    RState,
    Turn,
    WallElement,
    WallLength,
)
from tsrrlca.relational.trace_db import Register
from tsrrlca.sim.mapfile import bundled_map
from tsrrlca.sim.world import World
from tsrrlca.vocabulary import Place

SIZES = (10, 100, 1000)
CHOSEN = RActionKey("front", "slight-left")
DOOR = (3.0, 1.5)
CORNERS = [(2.5, -1.0), (4.0, 2.5), (-1.0, 3.0)]
WALL_POINTS = [(3.5, 0.0), (0.0, 3.2), (-2.0, 0.5), (1.0, -2.0), (5.0, 1.0)]
ORIENTATIONS = list(Orientation)


def _polar(x: float, y: float, heading: float, point: tuple[float, float]) -> tuple[float, float]:
    bearing = math.degrees(math.atan2(point[1] - y, point[0] - x) - heading)
    return (bearing + 180.0) % 360.0 - 180.0, math.hypot(point[0] - x, point[1] - y)


def rstate_at(
    x: float, y: float, heading: float, relabel: bool, rng: np.random.Generator
) -> RState:
    """A robot's r-state among the fixed elements (numbers exact, labels by element)."""
    door = Element(Orientation.FRONT, Distance.NEAR, *_polar(x, y, heading, DOOR))
    corners = tuple(
        Element(
            ORIENTATIONS[(k + relabel * (k == 0)) % 8], Distance.NEAR, *_polar(x, y, heading, p)
        )
        for k, p in enumerate(CORNERS)
    )
    walls = tuple(
        WallElement(
            ORIENTATIONS[k % 8], Distance.NEAR, WallLength.MEDIUM, *_polar(x, y, heading, p)
        )
        for k, p in enumerate(WALL_POINTS)
    )
    obstacles = tuple(
        Element(o, Distance.CLOSE, angle, float(rng.uniform(0.3, 2.0)))
        for o, angle in zip(
            (Orientation.BACK, Orientation.RIGHT_BACK, Orientation.LEFT_BACK, Orientation.BACK),
            (-170.0, -150.0, 150.0, 170.0),
            strict=True,
        )
    )
    return RState(
        Place.ROOM, (door,), walls, corners, obstacles, (Orientation.FRONT, Distance.FAR), False
    )


def registers(n: int, rng: np.random.Generator) -> list[Register]:
    out = []
    for k in range(n):
        radius, phi = 2.0 * math.sqrt(rng.uniform()), rng.uniform(0.0, 2.0 * math.pi)
        state = rstate_at(
            radius * math.cos(phi),
            radius * math.sin(phi),
            rng.uniform(-0.5, 0.5),
            relabel=k % 3 == 0,
            rng=rng,
        )
        turn = Turn.SLIGHT_LEFT if k % 2 == 0 else Turn.NIL
        action = RAction(Go.FRONT, float(rng.uniform(0.3, 0.6)), turn, float(rng.uniform(0, 40)))
        out.append(Register(state, action, "bench", k))
    return out


def one_scan_seconds(calls: int, repeats: int) -> float:
    """One simulated scan (laser + sonars) on Map 1, fastest block, seconds."""
    world_map = bundled_map("map1")
    world = World(world_map, rng=np.random.default_rng(0))
    world.reset(world_map.starts[sorted(world_map.starts)[0]])
    return best_seconds(world.scan, calls, repeats)


def run(quick: bool) -> list[dict]:
    rng = np.random.default_rng(0)
    robot = rstate_at(0.0, 0.0, 0.0, relabel=False, rng=rng)
    repeats = 3 if quick else 7
    scan = one_scan_seconds(100 if quick else 400, repeats)
    rows = []
    ratios = []
    for n in SIZES:
        regs = registers(n, rng)
        prepared = RegisterSet.from_registers(regs)
        calls = max(2, (200 if quick else 2000) // n)
        paper = LWROptions.paper()
        prepared_paper = RegisterSet.from_registers(regs, paper)
        decision = best_seconds(partial(continuous_action, robot, CHOSEN, prepared), calls, repeats)
        from_list = best_seconds(partial(continuous_action, robot, CHOSEN, regs), calls, repeats)
        paper_s = best_seconds(
            partial(continuous_action, robot, CHOSEN, prepared_paper, paper), calls, repeats
        )
        used = continuous_action(robot, CHOSEN, prepared).n_used
        if n in (10, 1000):
            ratios.append(
                _ratio(
                    f"continuous action, {n} registers (RegisterSet) / one scan",
                    decision / scan,
                    f"goal {0.05 if n == 10 else 0.15} ms",
                )
            )
        rows += [
            _row(
                f"continuous action, {n} registers (RegisterSet)",
                decision * 1e6,
                f"default options (exact, median over pairs, prior); {used} of {n} used",
            ),
            _row(
                f"continuous action, {n} registers (list)",
                from_list * 1e6,
                "the RegisterSet built inside the call",
            ),
            _row(
                f"continuous action, {n} registers, paper's options",
                paper_s * 1e6,
                "equations 1-4, all registers, the sum of equations 6-7 (RegisterSet)",
            ),
        ]
    scan_row = _row("one simulated scan (laser + sonars), Map 1", scan * 1e6, "same run")
    return [*rows, scan_row, *ratios]


def _ratio(benchmark: str, value: float, note: str) -> dict:
    return {"benchmark": benchmark, "value": round(value, 3), "unit": "x", "note": note}


def _row(benchmark: str, value: float, note: str) -> dict:
    return {
        "benchmark": benchmark,
        "value": round(value, 1),
        "unit": "us",
        "note": note + "; fastest block",
    }
