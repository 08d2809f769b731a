"""Learning-curve rows made by arithmetic, for the tests of the curves and of the report."""

from __future__ import annotations

from tsrrlca.learning.curves import CURVE_FIELDS


def curve_rows(
    successes: list[float | None],
    *,
    q0: float = -100.0,
    q_step: float = 7.25,
    pairs: int = 50,
    states: int = 40,
    seconds: float = 0.1,
    guidance: bool = True,
) -> list[dict]:
    """One row of :data:`CURVE_FIELDS` per held-out evaluation ``i`` = 1, 2, ...: ``1000 i``
    iterations, ``10 i`` episodes, accumulated Q ``q0 + q_step i``, ``pairs`` pairs and
    ``states`` r-states, success rate ``successes[i - 1]``, ``i`` guidance requests (none
    without ``guidance``) and ``seconds i`` of wall time."""
    out = []
    for i, success in enumerate(successes, start=1):
        row = dict.fromkeys(CURVE_FIELDS)
        row.update(
            iteration=1000 * i,
            episodes=10 * i,
            accumulated_q=q0 + q_step * i,
            pairs=pairs,
            states=states,
            success=success,
            guidance=i if guidance else None,
            wall_time=seconds * i,
        )
        out.append(row)
    return out
