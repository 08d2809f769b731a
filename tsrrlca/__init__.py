"""tsrrlca: two-stage relational reinforcement learning with continuous actions.

An implementation of TS-RRLCA (Zaragoza & Morales, 2010) for a simulated mobile robot: laser and
sonar readings become natural landmarks and a place, first-order predicates (SWI-Prolog) turn
them into relational states, human-like traces give a database of r-state/r-action pairs,
rQ-learning picks the best demonstrated action and locally weighted regression makes the discrete
actions continuous.

This module imports nothing beyond the standard library, so that ``python3 -m tsrrlca.bootstrap``
works before any dependency is installed.
"""

from pathlib import Path

__version__ = "0.1.0"

#: The checkout (or installed tree) that holds ``prolog/`` and ``maps/``.
PROJECT_ROOT = Path(__file__).resolve().parent.parent
PROLOG_DIR = PROJECT_ROOT / "prolog"
MAPS_DIR = PROJECT_ROOT / "maps"
