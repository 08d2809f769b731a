"""Stage 2 of TS-RRLCA (Section 6): triangulation against the DB's registers and locally
weighted regression of the discrete r-action into a continuous command.

>>> from tsrrlca.control.lwr import RegisterSet, continuous_action
>>> action = continuous_action(rstate, raction_key, db.registers(rstate))  # doctest: +SKIP
>>> action.speed, action.turn_rad                                        # doctest: +SKIP

The method, the choices the paper leaves open and their measured effect are in
``docs/continuous-actions.md``. The package itself imports nothing: its names are imported
from their modules (:mod:`tsrrlca.control.lwr`, :mod:`tsrrlca.control.triangulation`), so that
importing one submodule (a command module, say) does not load them all.
"""
