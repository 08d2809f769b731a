"""Fixed inputs of the continuous decision (LWR over triangulated registers), made by arithmetic.

``tests/data/lwr-reference.json`` holds what :func:`tsrrlca.control.lwr.continuous_action`
returned on these inputs at revision 2ab6bb5 (before the decision was vectorised with fewer
array operations); ``tests/test_lwr_reference.py`` checks that it still returns the same.
``python tests/lwr_cases.py`` prints the figures anew as JSON.

The registers are robots scattered within 2 m of the deciding robot among fixed doors, corners
and walls (numbers exact for each robot's pose), a third with one corner described
differently (partial correspondence), every seventh with a corner hidden, some with a corner
beyond the laser or on top of another, half with the chosen r-action; positions come from a
golden-ratio sequence, so the cases need no random generator.
"""

from __future__ import annotations

import json
import math

import numpy as np

from tsrrlca.control.lwr import (
    Combination,
    Kernel,
    LWROptions,
    Registers,
    RegisterSet,
    continuous_action,
)
from tsrrlca.control.triangulation import Baseline, Method, Pairing, TriangulationOptions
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
from tsrrlca.vocabulary import Place

CHOSEN = RActionKey("front", "slight-left")
DOORS = [(3.0, 1.5), (-2.5, -1.5)]
CORNERS = [(2.5, -1.0), (4.0, 2.5), (-1.0, 3.0), (1.2, 1.0)]
WALL_POINTS = [(3.5, 0.0), (0.0, 3.2), (-2.0, 0.5), (1.0, -2.0), (5.0, 1.0)]
ORIENTATIONS = list(Orientation)
GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def _polar(
    x: float, y: float, heading: float, point: tuple[float, float], noise: float = 0.0
) -> tuple[float, float]:
    """Bearing (deg) and distance (m) of ``point``, off by up to ``noise`` of the distance and
    ``100 noise`` degrees (a fixed function of the point and pose)."""
    bearing = math.degrees(math.atan2(point[1] - y, point[0] - x) - heading)
    wiggle = math.sin(7.0 * x + 5.0 * y + 3.0 * point[0] - 2.0 * point[1])
    bearing += 100.0 * noise * wiggle
    dist = math.hypot(point[0] - x, point[1] - y) * (1.0 + noise * math.cos(11.0 * wiggle))
    return (bearing + 180.0) % 360.0 - 180.0, dist


def rstate_at(x: float, y: float, heading: float, k: int, noise: float = 0.03) -> RState:
    """The r-state of a robot at ``(x, y)`` (m) heading ``heading`` (rad); ``k`` varies which
    elements it sees and how it describes them, ``noise`` its measurements (see ``_polar``)."""
    doors = tuple(
        Element(ORIENTATIONS[d], Distance.NEAR, *_polar(x, y, heading, p, noise))
        for d, p in enumerate(DOORS)
    )
    corners = []
    for c, p in enumerate(CORNERS):
        if k % 7 == 3 and c == 1:
            continue  # hidden
        angle, dist = _polar(x, y, heading, p, noise)
        if k % 11 == 5 and c == 2:
            dist = 2e6  # beyond any laser: unusable
        if k % 13 == 7 and c == 3:
            angle, dist = _polar(x, y, heading, CORNERS[0], noise)  # on top of another corner
        label = ORIENTATIONS[(c + (k % 3 == 0) * (c == 0)) % 8]
        corners.append(Element(label, Distance.NEAR, angle, dist))
    walls = tuple(
        WallElement(
            ORIENTATIONS[w % 8], Distance.NEAR, WallLength.MEDIUM, *_polar(x, y, heading, p, noise)
        )
        for w, p in enumerate(WALL_POINTS)
    )
    obstacles = (Element(Orientation.BACK, Distance.CLOSE, 170.0, 0.3 + 0.1 * (k % 5)),)
    return RState(
        Place.ROOM,
        doors,
        walls,
        tuple(corners),
        obstacles,
        (Orientation.FRONT, Distance.FAR),
        False,
    )


def registers(n: int, offset: int = 0) -> list[Register]:
    """``n`` registers of robots within 2 m of the origin."""
    out = []
    for k in range(offset, offset + n):
        u, v = (k * GOLDEN) % 1.0, (k * GOLDEN * GOLDEN + 0.3) % 1.0
        radius, phi = 2.0 * math.sqrt(u), 2.0 * math.pi * v
        heading = 0.5 * math.sin(1.7 * k)
        state = rstate_at(radius * math.cos(phi), radius * math.sin(phi), heading, k)
        turn = Turn.SLIGHT_LEFT if k % 2 == 0 else Turn.NIL
        speed = 0.3 + 0.3 * ((k * 0.37) % 1.0)
        action = RAction(Go.FRONT, speed, turn, 40.0 * ((k * 0.71) % 1.0))
        out.append(Register(state, action, "case", k))
    return out


def robots() -> list[RState]:
    """The deciding robots: near the origin, and one that sees the elements of register 0."""
    return [
        rstate_at(0.0, 0.0, 0.0, 1),
        rstate_at(0.4, -0.3, 0.2, 3),
        rstate_at(-0.7, 0.9, -0.4, 0),
        rstate_at(1.5, 1.0, 1.0, 5),
    ]


def option_sets() -> dict[str, LWROptions]:
    """The options the cases are decided with."""
    return {
        "default": LWROptions(),
        "paper": LWROptions.paper(),
        "nearest": LWROptions(triangulation=TriangulationOptions(pairing=Pairing.NEAREST)),
        "own-baseline": LWROptions(triangulation=TriangulationOptions(baseline=Baseline.OWN)),
        "tricube-all": LWROptions(kernel=Kernel.TRICUBE, bandwidth=1.5, registers=Registers.ALL),
        "paper-method-prior": LWROptions(
            triangulation=TriangulationOptions(method=Method.PAPER, kinds=("doors", "corners"))
        ),
        "sum-exact": LWROptions(combination=Combination.PAPER, prior_weight=0.0),
        "loose": LWROptions(
            triangulation=TriangulationOptions(
                min_baseline=0.0, max_baseline_mismatch=math.inf, max_elements=8
            )
        ),
    }


SIZES = (0, 1, 10, 100, 1000)


def cases() -> list[dict]:
    """Every (size, options, robot) case and the decision's figures."""
    out = []
    for n in SIZES:
        regs = registers(n)
        for name, options in option_sets().items():
            if n == 1000 and name not in ("default", "paper"):
                continue
            prepared = RegisterSet.from_registers(regs, options)
            for r, robot in enumerate(robots()):
                action = continuous_action(robot, CHOSEN, prepared, options)
                out.append(
                    {
                        "registers": n,
                        "options": name,
                        "robot": r,
                        "speed": action.speed,
                        "turn_rad": action.turn_rad,
                        "n_used": action.n_used,
                        "clamped": action.clamped,
                        **summary(action.distances, action.weights),
                    }
                )
    return out


def summary(distances: np.ndarray, weights: np.ndarray) -> dict:
    """The per-register figures of a decision in a few numbers (all of them up to 10
    registers): sums over the finite distances and the weights, plain and by position, and
    the count of each kind of distance (finite, inf, NaN for registers left out)."""
    position = np.arange(1.0, len(distances) + 1.0)
    finite = np.isfinite(distances)
    out = {
        "finite": int(finite.sum()),
        "inf": int(np.isinf(distances).sum()),
        "nan": int(np.isnan(distances).sum()),
        "distance_sum": float(distances[finite].sum()),
        "distance_moment": float((distances[finite] * position[finite]).sum()),
        "weight_sum": float(weights.sum()),
        "weight_moment": float((weights * position).sum()),
    }
    if len(distances) <= 10:
        out["distances"] = [float(d) if math.isfinite(d) else repr(float(d)) for d in distances]
        out["weights"] = [float(w) for w in weights]
    return out


if __name__ == "__main__":
    print(json.dumps({"cases": cases()}, indent=0))
