"""tsrrlca: two-stage relational reinforcement learning with continuous actions.

An implementation of TS-RRLCA (Zaragoza & Morales, 2010) for a simulated mobile robot: laser and
sonar readings become natural landmarks and a place, first-order predicates (SWI-Prolog) turn
them into relational states, human-like traces give a database of r-state/r-action pairs,
rQ-learning picks the best demonstrated action and locally weighted regression makes the discrete
actions continuous.

This module imports nothing beyond the standard library, so that ``python3 -m tsrrlca.bootstrap``
works before any dependency is installed.

The data the package runs on, the Prolog modules and the bundled maps, lie at the top of the
checkout (``prolog/``, ``maps/``); a wheel carries them inside the package, as ``tsrrlca/_data/``
(``pyproject.toml`` maps the two folders there). :data:`DATA_ROOT` is whichever of the two this
package was imported from, found through :mod:`importlib.resources`.
"""

from importlib import resources
from pathlib import Path

__version__ = "0.1.0"

#: The package's own folder (``tsrrlca/``), on disk.
PACKAGE_DIR = Path(str(resources.files(__name__))).resolve()
#: The folder that holds the package: the checkout, or ``site-packages`` for an installed wheel.
PROJECT_ROOT = PACKAGE_DIR.parent
#: Where a wheel puts ``prolog/`` and ``maps/``.
BUNDLED_DATA = PACKAGE_DIR / "_data"
#: The folder holding ``prolog/`` and ``maps/``: ``tsrrlca/_data`` in an installed wheel, else
#: the checkout. Map files are shown relative to it (``maps/map1.yaml`` either way).
DATA_ROOT = BUNDLED_DATA if BUNDLED_DATA.is_dir() else PROJECT_ROOT
PROLOG_DIR = DATA_ROOT / "prolog"
MAPS_DIR = DATA_ROOT / "maps"
