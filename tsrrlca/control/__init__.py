"""Stage 2 of TS-RRLCA (Section 6): triangulation against the DB's registers and locally
weighted regression of the discrete r-action into a continuous command.

>>> from tsrrlca.control import RegisterSet, continuous_action
>>> action = continuous_action(rstate, raction_key, db.registers(rstate))  # doctest: +SKIP
>>> action.speed, action.turn_rad                                        # doctest: +SKIP

The method, the choices the paper leaves open and their measured effect are in
``docs/continuous-actions.md``.
"""

from tsrrlca.control.lwr import (
    Combination,
    ContinuousAction,
    Kernel,
    Limits,
    LWROptions,
    Registers,
    RegisterSet,
    combine,
    continuous_action,
    kernel_weights,
)
from tsrrlca.control.triangulation import (
    Baseline,
    ElementTable,
    Method,
    Pairing,
    TriangulationOptions,
    baseline_length,
    exact_distance,
    paper_distance,
    rstate_distance,
)

__all__ = [
    "Baseline",
    "Combination",
    "ContinuousAction",
    "ElementTable",
    "Kernel",
    "LWROptions",
    "Limits",
    "Method",
    "Pairing",
    "RegisterSet",
    "Registers",
    "TriangulationOptions",
    "baseline_length",
    "combine",
    "continuous_action",
    "exact_distance",
    "kernel_weights",
    "paper_distance",
    "rstate_distance",
]
