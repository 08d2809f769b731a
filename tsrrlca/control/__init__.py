"""Stage 2 of TS-RRLCA (Section 6): triangulation against the DB's registers and locally
weighted regression of the discrete r-action into a continuous command.

>>> from tsrrlca.control import RegisterSet, continuous_action
>>> action = continuous_action(rstate, raction_key, db.registers(rstate))  # doctest: +SKIP
>>> action.speed, action.turn_rad                                        # doctest: +SKIP

The method, the choices the paper leaves open and their measured effect are in
``docs/continuous-actions.md``.
"""

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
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

#: The module of each public name; it is imported when the name is first used, so that
#: importing a submodule (a command module, say) does not load them all.
_SOURCES = {
    "Combination": "tsrrlca.control.lwr",
    "ContinuousAction": "tsrrlca.control.lwr",
    "Kernel": "tsrrlca.control.lwr",
    "Limits": "tsrrlca.control.lwr",
    "LWROptions": "tsrrlca.control.lwr",
    "Registers": "tsrrlca.control.lwr",
    "RegisterSet": "tsrrlca.control.lwr",
    "combine": "tsrrlca.control.lwr",
    "continuous_action": "tsrrlca.control.lwr",
    "kernel_weights": "tsrrlca.control.lwr",
    "Baseline": "tsrrlca.control.triangulation",
    "ElementTable": "tsrrlca.control.triangulation",
    "Method": "tsrrlca.control.triangulation",
    "Pairing": "tsrrlca.control.triangulation",
    "TriangulationOptions": "tsrrlca.control.triangulation",
    "baseline_length": "tsrrlca.control.triangulation",
    "exact_distance": "tsrrlca.control.triangulation",
    "paper_distance": "tsrrlca.control.triangulation",
    "rstate_distance": "tsrrlca.control.triangulation",
}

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


def __getattr__(name: str) -> Any:
    if name not in _SOURCES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_SOURCES[name]), name)
    globals()[name] = value
    return value
